//! The periodic nominal LIP cycle: single support on one foot for
//! `single_support_s`, then double support for `double_support_s` while the
//! weight moves to the foot that landed `step_length_m` ahead, mirrored from
//! step to step. The boundary states minimise the CoP energy `int u^2` of
//! both phases (Problem 1's cost), found by a bounded Nelder-Mead search over
//! the four numbers a symmetric step leaves free:
//!
//! ```text
//! single-support start  x_a = (-a, -b, v,  s)     (left support, centred frame)
//! single-support end    x_b = ( a, -b, v, -s)     (time-reversal symmetry)
//! ```
//!
//! Units: m, m/s, s, rad/s.

use crate::lip::{omega_from_height, LipState};
use crate::planner::{self, StepPlan, StepProblem};
use crate::polygon::SupportPolygon;

/// Figures of the nominal walk (defaults from `notes/exoskeleton.md`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaitParams {
    /// Distance between consecutive footsteps along `x` (m).
    pub step_length_m: f64,
    /// Lateral distance between the feet centres (m).
    pub step_width_m: f64,
    /// Single-support duration (s).
    pub single_support_s: f64,
    /// Double-support duration (s).
    pub double_support_s: f64,
    /// CoM height of the LIP (m).
    pub com_height_m: f64,
    /// Support rectangle of the left foot in its sole frame (m); the right
    /// foot's is its mirror.
    pub foot: SupportPolygon,
    /// Margin removed from every side of the rectangles the references
    /// assume (m): the CoP a real foot reaches is smaller than its sole.
    pub cop_margin_m: f64,
}

impl Default for GaitParams {
    fn default() -> Self {
        Self {
            step_length_m: 0.16,
            step_width_m: 0.1716,
            single_support_s: 0.95,
            double_support_s: 0.2,
            com_height_m: 0.90,
            foot: SupportPolygon::new([-0.073, -0.0358], [0.2275, 0.0358]),
            cop_margin_m: 0.005,
        }
    }
}

/// Why no nominal cycle could be built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GaitError {
    /// A parameter is not finite or not positive (its name).
    InvalidParameter(&'static str),
    /// The margin empties the foot rectangle.
    MarginTooLarge,
    /// The feet do not overlap along `x`: no rectangle fits the double
    /// support hull.
    StepTooLong,
    /// No boundary states make both phases feasible.
    NoPeriodicCycle,
}

impl core::fmt::Display for GaitError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            GaitError::InvalidParameter(p) => {
                write!(f, "gait parameter {p} must be finite and > 0")
            }
            GaitError::MarginTooLarge => write!(f, "the CoP margin empties the foot rectangle"),
            GaitError::StepTooLong => write!(
                f,
                "the step is longer than a foot: no double-support rectangle"
            ),
            GaitError::NoPeriodicCycle => {
                write!(f, "no periodic cycle keeps the CoP inside the support")
            }
        }
    }
}

impl core::error::Error for GaitError {}

/// The nominal cycle, for a left single support (the right one mirrors `y`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LipCycle {
    /// The parameters it was built from.
    pub params: GaitParams,
    /// LIP frequency (rad/s).
    pub omega: f64,
    /// Single-support rectangle, centred frame of the support foot (m).
    pub single_polygon: SupportPolygon,
    /// Single-support start and end states, same frame (m, m/s).
    pub single_start: LipState,
    /// See `single_start`.
    pub single_end: LipState,
    /// Double-support rectangle in the frame centred on it (m).
    pub double_polygon: SupportPolygon,
    /// Centre of the double-support rectangle in the centred frame of the
    /// rear (previous support) foot (m).
    pub double_centre: [f64; 2],
    /// Nominal single-support plan (at `single_support_s`).
    pub single_plan: StepPlan,
    /// Nominal double-support plan (at `double_support_s`), in the frame
    /// centred on the double-support rectangle.
    pub double_plan: StepPlan,
}

impl LipCycle {
    /// Centre of a foot's support rectangle relative to its sole frame (m).
    pub fn foot_centre_offset(&self) -> [f64; 2] {
        self.params.foot.centre()
    }
}

/// A state seen from a frame translated by `offset` (m).
pub fn shifted(x: &LipState, offset: [f64; 2]) -> LipState {
    let mut a = x.to_array();
    a[0] -= offset[0];
    a[1] -= offset[1];
    LipState::from_array(a)
}

/// A state mirrored across the sagittal plane (`y -> -y`).
pub fn mirrored(x: &LipState) -> LipState {
    let a = x.to_array();
    LipState::from_array([a[0], -a[1], a[2], -a[3]])
}

fn check(p: &GaitParams) -> Result<(), GaitError> {
    let pos = |v: f64| v.is_finite() && v > 0.0;
    let named = [
        ("step_length_m", p.step_length_m),
        ("step_width_m", p.step_width_m),
        ("single_support_s", p.single_support_s),
        ("double_support_s", p.double_support_s),
        ("com_height_m", p.com_height_m),
    ];
    if let Some((n, _)) = named.iter().find(|(_, v)| !pos(*v)) {
        return Err(GaitError::InvalidParameter(n));
    }
    if !p.foot.is_valid() {
        return Err(GaitError::InvalidParameter("foot"));
    }
    if !(p.cop_margin_m.is_finite() && p.cop_margin_m >= 0.0) {
        return Err(GaitError::InvalidParameter("cop_margin_m"));
    }
    Ok(())
}

/// Geometry of a left single support followed by the double support onto
/// the right foot `step_length_m` ahead, all in the left foot's centred frame.
struct Geometry {
    single: SupportPolygon,
    double: SupportPolygon,
    double_centre: [f64; 2],
    /// Centre of the right (front) foot's rectangle in the left centred frame.
    front_centre: [f64; 2],
}

fn geometry(p: &GaitParams) -> Result<Geometry, GaitError> {
    let shrunk = p
        .foot
        .shrunk(p.cop_margin_m)
        .ok_or(GaitError::MarginTooLarge)?;
    let c = shrunk.centre();
    let single = shrunk.translated([-c[0], -c[1]]);
    let front_centre = [p.step_length_m, -p.step_width_m];
    let front = single.translated(front_centre);
    // Largest axis-aligned rectangle inside the hull of two offset feet: the
    // overlap along x, the whole span along y.
    let (x_lo, x_hi) = (
        single.min[0].max(front.min[0]),
        single.max[0].min(front.max[0]),
    );
    if !(x_hi > x_lo) {
        return Err(GaitError::StepTooLong);
    }
    let (y_lo, y_hi) = (front.min[1], single.max[1]);
    let double_centre = [0.5 * (x_lo + x_hi), 0.5 * (y_lo + y_hi)];
    let double = SupportPolygon::new(
        [x_lo - double_centre[0], y_lo - double_centre[1]],
        [x_hi - double_centre[0], y_hi - double_centre[1]],
    );
    Ok(Geometry {
        single,
        double,
        double_centre,
        front_centre,
    })
}

fn fixed(
    initial: LipState,
    terminal: LipState,
    omega: f64,
    polygon: SupportPolygon,
    t: f64,
) -> StepProblem {
    StepProblem {
        initial,
        terminal,
        omega,
        polygon,
        target_duration: t,
        duration_bounds: [t, t],
    }
}

/// The single- and double-support problems of boundary parameters `z = (a, b, v, s)`.
fn problems(z: &[f64; 4], g: &Geometry, p: &GaitParams, omega: f64) -> (StepProblem, StepProblem) {
    let [a, b, v, s] = *z;
    let start = LipState::from_array([-a, -b, v, s]);
    let end = LipState::from_array([a, -b, v, -s]);
    // The next single support starts at the mirror of `start`, around the front foot.
    let next = shifted(&mirrored(&start), [-g.front_centre[0], -g.front_centre[1]]);
    let single = fixed(start, end, omega, g.single, p.single_support_s);
    let double = fixed(
        shifted(&end, g.double_centre),
        shifted(&next, g.double_centre),
        omega,
        g.double,
        p.double_support_s,
    );
    (single, double)
}

/// Cost of a candidate: the energy when both phases are feasible, else a
/// penalty above any energy that grows with the distance to feasibility.
fn cost(z: &[f64; 4], g: &Geometry, p: &GaitParams, omega: f64) -> f64 {
    let (single, double) = problems(z, g, p, omega);
    let mut total = 0.0;
    let mut penalty = 0.0;
    for q in [single, double] {
        match planner::plan(&q) {
            Ok(plan) => total += plan.energy(),
            Err(_) => {
                let t = q.target_duration;
                let d = planner::feasible_durations(&q)
                    .ok()
                    .and_then(|set| set.nearest(t))
                    .map_or(10.0, |n| (n - t).abs());
                penalty += 1.0 + d;
            }
        }
    }
    if penalty > 0.0 {
        penalty
    } else {
        total
    }
}

/// Bounded Nelder-Mead minimisation in 4-D (`iterations` steps).
fn nelder_mead(
    f: impl Fn(&[f64; 4]) -> f64,
    start: [f64; 4],
    step: [f64; 4],
    iterations: usize,
) -> [f64; 4] {
    let mut simplex = [start; 5];
    for (k, v) in simplex.iter_mut().skip(1).enumerate() {
        if let (Some(x), Some(d)) = (v.get_mut(k), step.get(k)) {
            *x += d;
        }
    }
    let mut values = simplex.map(|v| f(&v));
    let lerp = |a: &[f64; 4], b: &[f64; 4], t: f64| -> [f64; 4] {
        core::array::from_fn(|i| a[i] + t * (b[i] - a[i]))
    };
    for _ in 0..iterations {
        // Order the vertices by value (insertion sort of 5).
        for i in 1..5 {
            let mut j = i;
            while j > 0 && values[j] < values[j - 1] {
                values.swap(j, j - 1);
                simplex.swap(j, j - 1);
                j -= 1;
            }
        }
        let centroid: [f64; 4] =
            core::array::from_fn(|i| simplex[..4].iter().map(|v| v[i]).sum::<f64>() / 4.0);
        let worst = simplex[4];
        let reflected = lerp(&centroid, &worst, -1.0);
        let fr = f(&reflected);
        if fr < values[0] {
            let expanded = lerp(&centroid, &worst, -2.0);
            let fe = f(&expanded);
            if fe < fr {
                simplex[4] = expanded;
                values[4] = fe;
            } else {
                simplex[4] = reflected;
                values[4] = fr;
            }
        } else if fr < values[3] {
            simplex[4] = reflected;
            values[4] = fr;
        } else {
            let contracted = lerp(&centroid, &worst, 0.5);
            let fc = f(&contracted);
            if fc < values[4] {
                simplex[4] = contracted;
                values[4] = fc;
            } else {
                let best = simplex[0];
                for k in 1..5 {
                    simplex[k] = lerp(&best, &simplex[k], 0.5);
                    values[k] = f(&simplex[k]);
                }
            }
        }
    }
    let mut best = 0;
    for k in 1..5 {
        if values[k] < values[best] {
            best = k;
        }
    }
    simplex[best]
}

/// The periodic nominal cycle of `params`. Deterministic, bounded work
/// (about 2000 plans, a few milliseconds): build it once, not in the loop.
pub fn periodic_cycle(params: &GaitParams) -> Result<LipCycle, GaitError> {
    check(params)?;
    let g = geometry(params)?;
    let omega = omega_from_height(params.com_height_m);
    let speed = params.step_length_m / (params.single_support_s + params.double_support_s);
    let f = |z: &[f64; 4]| cost(z, &g, params, omega);
    let start = [
        0.25 * params.step_length_m,
        0.5 * params.step_width_m * 0.6,
        speed,
        0.1,
    ];
    let scale = [0.02, 0.01, 0.05, 0.05];
    let mut z = nelder_mead(f, start, scale, 400);
    // Restart once from the optimum: Nelder-Mead stalls on ridges.
    z = nelder_mead(f, z, [0.005, 0.003, 0.01, 0.01], 300);
    let (single, double) = problems(&z, &g, params, omega);
    let (Ok(single_plan), Ok(double_plan)) = (planner::plan(&single), planner::plan(&double))
    else {
        return Err(GaitError::NoPeriodicCycle);
    };
    Ok(LipCycle {
        params: *params,
        omega,
        single_polygon: g.single,
        single_start: single.initial,
        single_end: single.terminal,
        double_polygon: g.double,
        double_centre: g.double_centre,
        single_plan,
        double_plan,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::panic)]
mod tests {
    use super::*;

    #[test]
    fn default_cycle_is_feasible_and_periodic() {
        let c = periodic_cycle(&GaitParams::default()).unwrap();
        // Both phases have their nominal durations and keep the CoP inside.
        assert_eq!(c.single_plan.duration(), 0.95);
        assert_eq!(c.double_plan.duration(), 0.2);
        for k in 0..=100 {
            assert!(c
                .single_polygon
                .contains(c.single_plan.cop(0.95 * k as f64 / 100.0)));
            assert!(c
                .double_polygon
                .contains(c.double_plan.cop(0.2 * k as f64 / 100.0)));
        }
        // Symmetric step: the CoM crosses the middle of the foot at mid-stance.
        let mid = c.single_plan.state(0.475).to_array();
        assert!(mid[0].abs() < 1e-6, "{mid:?}");
        assert!(mid[3].abs() < 1e-6, "{mid:?}");
        // The end of the double support, mirrored, is the start of the next single support.
        let g = geometry(&c.params).unwrap();
        let end = shifted(
            &c.double_plan.state(0.2),
            [-c.double_centre[0], -c.double_centre[1]],
        );
        let next = mirrored(&shifted(&end, g.front_centre));
        for (x, y) in next.to_array().iter().zip(c.single_start.to_array()) {
            assert!((x - y).abs() < 1e-6, "{next:?} vs {:?}", c.single_start);
        }
        // The CoM moves forward on average at step length / cycle time.
        let v = c.single_start.to_array()[2];
        assert!(v > 0.05 && v < 0.4, "{v}");
    }

    #[test]
    fn bad_parameters_are_named() {
        let p = GaitParams {
            single_support_s: -1.0,
            ..GaitParams::default()
        };
        assert_eq!(
            periodic_cycle(&p),
            Err(GaitError::InvalidParameter("single_support_s"))
        );
        let p = GaitParams {
            step_length_m: 0.5,
            ..GaitParams::default()
        };
        assert_eq!(periodic_cycle(&p), Err(GaitError::StepTooLong));
        let p = GaitParams {
            cop_margin_m: 0.05,
            ..GaitParams::default()
        };
        assert_eq!(periodic_cycle(&p), Err(GaitError::MarginTooLarge));
    }
}
