//! Problem 1 of the seed paper (section III-B): the step duration `T^opt`
//! nearest the patient's wish `T^t` (Eq. 11) for which a CoP inside the
//! support polygon drives the LIP (Eq. 6) from the current state `x0` to the
//! nominal end state `xf`, and the minimum-energy CoP `u^opt` at that
//! duration:
//!
//! ```text
//! T^opt = argmin_{T in T(x0, xf)} |T - T^t|
//! u^opt = argmin_{u in Omega(x0, xf, T^opt)} int_0^T u^2 dt
//! ```
//!
//! The feasible set `T(x0, xf)` comes out in closed form (`feasible`), the CoP
//! from a damped Newton method on a 2-D dual per axis (`energy`). Every call
//! does bounded work, allocates nothing and reports bad input as a
//! [`PlanError`]. States are in the support-foot frame (m, m/s), durations
//! in s, `omega` in rad/s; the cost `int u^2` depends on the CoP origin, so
//! pass a polygon centred on the foot.
//!
//! ```
//! use rehab_core::lip::LipState;
//! use rehab_core::planner::{plan, StepProblem};
//! use rehab_core::polygon::SupportPolygon;
//!
//! let problem = StepProblem {
//!     initial: LipState::from_array([-0.05, 0.06, 0.30, -0.12]),
//!     terminal: LipState::from_array([0.10, 0.06, 0.30, 0.12]),
//!     omega: 3.3,
//!     polygon: SupportPolygon::new([-0.10, -0.05], [0.15, 0.05]),
//!     target_duration: 0.3,
//!     duration_bounds: [0.0, f64::INFINITY],
//! };
//! let plan = plan(&problem).unwrap();
//! // 0.3 s is too short for these boundary conditions: the nearest feasible duration.
//! assert!((plan.duration() - 0.3969278868).abs() < 1e-8);
//! assert!(problem.polygon.contains(plan.cop(0.2)));
//! ```

mod energy;
mod feasible;
mod roots;

pub use energy::{AxisCop, Method, Segment, SegmentKind, MAX_EVALUATIONS};
pub use feasible::{DurationSet, Interval, MAX_INTERVALS};

use crate::lip::{AxisState, LipState};
use crate::polygon::SupportPolygon;
use energy::AxisProblem;
use feasible::AxisFeasibility;

/// The data of Problem 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepProblem {
    /// Current LIP state `x0` (m, m/s), support-foot frame.
    pub initial: LipState,
    /// Nominal end state `xf` (m, m/s), support-foot frame.
    pub terminal: LipState,
    /// LIP frequency `omega = sqrt(g / c_z)` (rad/s), > 0.
    pub omega: f64,
    /// Support polygon the CoP must stay in (m), support-foot frame.
    pub polygon: SupportPolygon,
    /// Target duration `T^t` to the end of the step (s), Eq. 11; finite, >= 0.
    pub target_duration: f64,
    /// Allowed durations `[T_min, T_max]` (s); `T_max` may be infinite.
    pub duration_bounds: [f64; 2],
}

/// Which input of a [`StepProblem`] is at fault.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    /// `initial` (`x0`).
    Initial,
    /// `terminal` (`xf`).
    Terminal,
    /// `omega`.
    Omega,
    /// `polygon` (`cop_min`, `cop_max`).
    Polygon,
    /// `target_duration`.
    TargetDuration,
    /// `duration_bounds`.
    DurationBounds,
}

impl Field {
    /// The name of the field as the Python API spells it.
    pub const fn name(self) -> &'static str {
        match self {
            Field::Initial => "x0",
            Field::Terminal => "xf",
            Field::Omega => "omega",
            Field::Polygon => "cop_min/cop_max",
            Field::TargetDuration => "target_duration",
            Field::DurationBounds => "duration_bounds",
        }
    }
}

/// Why [`plan`] returned no plan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlanError {
    /// A number is NaN or infinite where it must be finite.
    NonFinite {
        /// The input at fault.
        field: Field,
    },
    /// `omega <= 0`.
    NonPositiveOmega,
    /// A number beyond the physical range the planner accepts: positions,
    /// velocities and CoP bounds within `LIMIT` (m, m/s), `omega` up to
    /// `LIMIT` rad/s, durations up to `LIMIT` s.
    OutOfRange {
        /// The input at fault.
        field: Field,
    },
    /// The polygon is empty on some axis (`cop_min >= cop_max`).
    EmptyPolygon,
    /// `target_duration < 0`.
    NegativeTargetDuration,
    /// `T_min < 0`, `T_min > T_max` or `T_min` infinite.
    InvalidDurationBounds,
    /// No duration in the bounds lets the CoP stay in the polygon and reach
    /// `xf`. `least_infeasible_duration` (s, within the bounds) is where the
    /// constraints are least violated: a fallback for the controller.
    Infeasible {
        /// Duration where the worst normalised violation is smallest (s).
        least_infeasible_duration: f64,
    },
}

impl core::fmt::Display for PlanError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            PlanError::NonFinite { field } => write!(f, "{} must be finite", field.name()),
            PlanError::NonPositiveOmega => write!(f, "omega must be > 0"),
            PlanError::OutOfRange { field } => {
                write!(f, "{} is out of range (|value| must be <= {LIMIT})", field.name())
            }
            PlanError::EmptyPolygon => write!(f, "cop_min/cop_max: the support polygon is empty (need cop_min < cop_max on both axes)"),
            PlanError::NegativeTargetDuration => write!(f, "target_duration must be >= 0"),
            PlanError::InvalidDurationBounds => write!(f, "duration_bounds must satisfy 0 <= T_min <= T_max with T_min <= {LIMIT} s"),
            PlanError::Infeasible { least_infeasible_duration } => write!(
                f,
                "no feasible step duration within the bounds (least infeasible: {least_infeasible_duration} s)"
            ),
        }
    }
}

impl core::error::Error for PlanError {}

/// The answer to Problem 1: `T^opt`, the feasible durations and the
/// minimum-energy CoP of each axis, evaluable at any time in `[0, T^opt]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepPlan {
    duration: f64,
    target_duration: f64,
    feasible: DurationSet,
    bounds: [f64; 2],
    axes: [AxisCop; 2],
}

impl StepPlan {
    /// `T^opt` (s).
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// `T^t` the plan was asked for (s).
    pub fn target_duration(&self) -> f64 {
        self.target_duration
    }

    /// Whether the patient's wish was granted (`T^opt = T^t`).
    pub fn grants_target(&self) -> bool {
        self.duration == self.target_duration
    }

    /// The whole feasible set `T(x0, xf)` (s), without the duration bounds.
    pub fn feasible_durations(&self) -> &[Interval] {
        self.feasible.as_slice()
    }

    /// The feasible durations within the duration bounds (s).
    pub fn allowed_durations(&self) -> DurationSet {
        self.feasible.clipped(self.bounds[0], self.bounds[1])
    }

    /// `int_0^T |u|^2 dt` over both axes (m^2 s).
    pub fn energy(&self) -> f64 {
        self.axes[0].energy() + self.axes[1].energy()
    }

    /// The CoP of axis 0 (X) or 1 (Y).
    pub fn axis(&self, i: usize) -> &AxisCop {
        match i {
            0 => &self.axes[0],
            _ => &self.axes[1],
        }
    }

    /// Reference CoP `u*(t)` (m), `t` in s clamped to `[0, T^opt]`.
    pub fn cop(&self, t: f64) -> [f64; 2] {
        [self.axes[0].cop(t), self.axes[1].cop(t)]
    }

    /// Reference state `x*(t)` (m, m/s), `t` in s clamped to `[0, T^opt]`.
    pub fn state(&self, t: f64) -> LipState {
        LipState {
            axes: [self.axes[0].state(t), self.axes[1].state(t)],
        }
    }

    /// Largest mismatch of the reference with the boundary conditions (m):
    /// 0 up to rounding when both axes converged.
    pub fn residual(&self) -> f64 {
        self.axes
            .iter()
            .flat_map(|a| a.residual())
            .fold(0.0, |m, r| m.max(r.abs()))
    }

    /// Bounds `(min, max)` of the path velocity (rad/s, or the unit of
    /// `remaining_length` per second) that keep the step feasible, for
    /// `remaining_length = L_max - sigma` still to travel: the black curves
    /// of the seed's Fig. 7. `(0, inf)` bounds mean any slower / faster.
    pub fn velocity_bounds(&self, remaining_length: f64) -> (f64, f64) {
        let allowed = self.allowed_durations();
        let s = allowed.as_slice();
        match (s.first(), s.last()) {
            (Some(first), Some(last)) => {
                let lo = if last.hi.is_finite() && last.hi > 0.0 {
                    remaining_length / last.hi
                } else {
                    0.0
                };
                let hi = if first.lo > 0.0 {
                    remaining_length / first.lo
                } else {
                    f64::INFINITY
                };
                (lo, hi)
            }
            _ => (0.0, 0.0),
        }
    }
}

/// Largest magnitude accepted for any input (m, m/s, rad/s, s): far beyond
/// any robot, small enough that no intermediate overflows.
pub const LIMIT: f64 = 1e3;

fn check(problem: &StepProblem) -> Result<(), PlanError> {
    let within = |v: f64| v.abs() <= LIMIT;
    let finite = |x: &LipState| x.is_finite();
    if !finite(&problem.initial) {
        return Err(PlanError::NonFinite {
            field: Field::Initial,
        });
    }
    if !finite(&problem.terminal) {
        return Err(PlanError::NonFinite {
            field: Field::Terminal,
        });
    }
    if !problem.omega.is_finite() {
        return Err(PlanError::NonFinite {
            field: Field::Omega,
        });
    }
    if !(problem.omega > 0.0) {
        return Err(PlanError::NonPositiveOmega);
    }
    let p = &problem.polygon;
    if !(p.min.iter().chain(&p.max).all(|v| v.is_finite())) {
        return Err(PlanError::NonFinite {
            field: Field::Polygon,
        });
    }
    if !p.is_valid() {
        return Err(PlanError::EmptyPolygon);
    }
    let ranges = [
        (
            Field::Initial,
            problem.initial.to_array().iter().all(|v| within(*v)),
        ),
        (
            Field::Terminal,
            problem.terminal.to_array().iter().all(|v| within(*v)),
        ),
        (Field::Omega, within(problem.omega)),
        (
            Field::Polygon,
            p.min.iter().chain(&p.max).all(|v| within(*v)),
        ),
    ];
    if let Some((field, _)) = ranges.iter().find(|(_, ok)| !ok) {
        return Err(PlanError::OutOfRange { field: *field });
    }
    if !problem.target_duration.is_finite() {
        return Err(PlanError::NonFinite {
            field: Field::TargetDuration,
        });
    }
    if problem.target_duration < 0.0 {
        return Err(PlanError::NegativeTargetDuration);
    }
    if !within(problem.target_duration) {
        return Err(PlanError::OutOfRange {
            field: Field::TargetDuration,
        });
    }
    let [lo, hi] = problem.duration_bounds;
    if lo.is_nan() || hi.is_nan() {
        return Err(PlanError::NonFinite {
            field: Field::DurationBounds,
        });
    }
    if !(lo >= 0.0 && lo <= LIMIT && lo <= hi) {
        return Err(PlanError::InvalidDurationBounds);
    }
    Ok(())
}

fn axes_of(problem: &StepProblem) -> [AxisFeasibility; 2] {
    let p = &problem.polygon;
    let one = |i: usize, a: &AxisState, b: &AxisState| {
        AxisFeasibility::new(a, b, problem.omega, p.min[i], p.max[i])
    };
    let (x0, xf) = (&problem.initial.axes, &problem.terminal.axes);
    [one(0, &x0[0], &xf[0]), one(1, &x0[1], &xf[1])]
}

/// The whole feasible set `T(x0, xf)` of durations (s), ignoring
/// `target_duration` and `duration_bounds`. O(1): closed form.
pub fn feasible_durations(problem: &StepProblem) -> Result<DurationSet, PlanError> {
    check(problem)?;
    Ok(feasible::duration_set(&axes_of(problem), problem.omega))
}

/// Solves Problem 1 from scratch.
pub fn plan(problem: &StepProblem) -> Result<StepPlan, PlanError> {
    solve(problem, None)
}

fn solve(problem: &StepProblem, warm: Option<(&StepPlan, f64)>) -> Result<StepPlan, PlanError> {
    check(problem)?;
    let axes = axes_of(problem);
    let w = problem.omega;
    let [t_min, t_max] = problem.duration_bounds;
    let feasible = feasible::duration_set(&axes, w);
    let allowed = feasible.clipped(t_min, t_max);
    let Some(duration) = allowed.nearest(problem.target_duration.clamp(t_min, t_max)) else {
        return Err(PlanError::Infeasible {
            least_infeasible_duration: feasible::least_infeasible(&axes, w, t_min, t_max),
        });
    };
    let warm = warm.and_then(|(prev, elapsed)| warm_start(prev, w, elapsed, duration));
    let p = &problem.polygon;
    let cop = |i: usize| {
        let (x0, xf) = (&problem.initial.axes, &problem.terminal.axes);
        let (Some(a), Some(b), Some(f)) = (x0.get(i), xf.get(i), axes.get(i)) else {
            return AxisCop::default();
        };
        let umin = p.min.get(i).copied().unwrap_or(0.0);
        let umax = p.max.get(i).copied().unwrap_or(0.0);
        let ap = AxisProblem {
            initial: a,
            terminal: b,
            feasibility: f,
            omega: w,
            umin,
            umax,
        };
        let warmed = ap.solve(duration, warm.and_then(|m| m.get(i).copied()));
        if warmed.method() == Method::BestEffort && warm.is_some() {
            // A warm start far from the new duration's multipliers can leave
            // the damped Newton method short of its budget: start cold.
            let cold = ap.solve(duration, None);
            if cold.residual_norm() < warmed.residual_norm() {
                return cold;
            }
        }
        warmed
    };
    Ok(StepPlan {
        duration,
        target_duration: problem.target_duration,
        feasible,
        bounds: problem.duration_bounds,
        axes: [cop(0), cop(1)],
    })
}

/// Problem 1 re-solved every tick, warm-started from the previous plan: the
/// multipliers are shifted to the new time origin (`mu1 *= e^{-omega dt}`,
/// `mu2 *= e^{-omega (T_prev - dt - T_new)}`). Holds no more than one plan.
#[derive(Clone, Copy, Debug, Default)]
pub struct Planner {
    previous: Option<StepPlan>,
}

impl Planner {
    /// A planner with no history: the first call is a cold start.
    pub const fn new() -> Self {
        Self { previous: None }
    }

    /// Forgets the previous plan (at a new step).
    pub fn reset(&mut self) {
        self.previous = None;
    }

    /// The last plan returned.
    pub fn previous(&self) -> Option<&StepPlan> {
        self.previous.as_ref()
    }

    /// Solves Problem 1, `elapsed` (s) after the previous call. A failed call
    /// keeps the previous plan.
    pub fn plan(&mut self, problem: &StepProblem, elapsed: f64) -> Result<StepPlan, PlanError> {
        let result = solve(problem, self.previous.as_ref().map(|prev| (prev, elapsed)));
        if let Ok(p) = &result {
            self.previous = Some(*p);
        }
        result
    }
}

/// The previous multipliers moved to the new time origin, if sensible.
fn warm_start(prev: &StepPlan, w: f64, elapsed: f64, duration: f64) -> Option<[[f64; 2]; 2]> {
    if !elapsed.is_finite() || elapsed < 0.0 {
        return None;
    }
    let shift2 = prev.duration - elapsed - duration;
    let (a, b) = (-w * elapsed, -w * shift2);
    if a < -40.0 || b.abs() > 40.0 {
        return None;
    }
    let (f1, f2) = (libm::exp(a), libm::exp(b));
    let one = |c: &AxisCop| {
        let m = c.multipliers();
        [m[0] * f1, m[1] * f2]
    };
    let usable = |c: &AxisCop| c.method() == Method::Newton;
    (usable(&prev.axes[0]) && usable(&prev.axes[1]))
        .then(|| [one(&prev.axes[0]), one(&prev.axes[1])])
}

#[cfg(test)]
mod tests;
