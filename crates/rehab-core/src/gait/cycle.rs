//! The periodic nominal LIP cycle: single support on one foot for
//! `single_support_s`, then double support for `double_support_s` while the
//! weight moves to the foot that landed `step_length_m` ahead, mirrored from
//! step to step. The boundary states minimise the CoP energy `int u^2` of
//! both phases (Problem 1's cost), found by a bounded Nelder-Mead search over
//! the four numbers a symmetric step leaves free:
//!
//! ```text
//! single-support start  x_a = (-a, -b, v,  s)     (left support, cost frame)
//! single-support end    x_b = ( a, -b, v, -s)     (time-reversal symmetry)
//! ```
//!
//! The cost frame of a foot has its origin at the CoP cost origin
//! ([`GaitParams::cop_origin`]): `x = cop_origin_x_m` in the sole frame
//! (near the ankle, where the standing CoM is), `y` the rectangle's centre.
//! The cost `int u^2` is measured from that point, so the CoM swings about
//! it; the support rectangle, seen from it, need not be symmetric in `x`.
//! The double support's cost frame has its origin midway between the two
//! feet's cost origins.
//!
//! Units: m, m/s, s, rad/s.

use crate::lip::{omega_from_height, LipState};
use crate::planner::{self, StepPlan, StepProblem};
use crate::polygon::SupportPolygon;

/// Figures of the nominal walk (defaults: the exoskeleton's nominal gait).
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
    /// CoP cost origin along `x` in the sole frame (m, `x` forward from the
    /// ankle): the point the cost `int u^2` is measured from, about which
    /// the CoM swings (its `y` is the rectangle's centre). It must lie
    /// strictly inside the shrunk rectangle. The rectangle's centre
    /// (0.077 m ahead of the ankle for Atalante) puts the CoM so far
    /// forward that the rear leg cannot reach its foot in the full-body
    /// gait; the committed nominal gait uses 0.021 m (5.6 cm further back,
    /// `rehab_hal::gait_gen::NOMINAL_COP_ORIGIN_X_M`). The default is the
    /// rectangle centre (0.07725 m), on which the reduced plant's checks were
    /// established; with 0.021 m the patient-torque walk of the reduced plant
    /// diverges at 60 % (the launch from standing is too short): open. Below about 0.012 m the
    /// double-support rectangle (front heel to rear toe) no longer holds
    /// its own cost origin and no periodic cycle is found.
    pub cop_origin_x_m: f64,
}

impl GaitParams {
    /// The CoP cost origin in a left foot's sole frame (m): `x` is
    /// `cop_origin_x_m`, `y` the centre of the foot rectangle (mirror `y`
    /// for the right foot).
    pub fn cop_origin(&self) -> [f64; 2] {
        [self.cop_origin_x_m, self.foot.centre()[1]]
    }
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
            cop_origin_x_m: 0.07725,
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
    /// `cop_origin_x_m` is not finite or not strictly inside the shrunk
    /// foot rectangle along `x`.
    CopOriginOutsideFoot,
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
            GaitError::CopOriginOutsideFoot => write!(
                f,
                "cop_origin_x_m must lie strictly inside the shrunk foot rectangle"
            ),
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
    /// Single-support rectangle (shrunk by the margin), cost frame of the
    /// support foot (m).
    pub single_polygon: SupportPolygon,
    /// Single-support start and end states, same frame (m, m/s).
    pub single_start: LipState,
    /// See `single_start`.
    pub single_end: LipState,
    /// Double-support rectangle in the double support's cost frame (m).
    pub double_polygon: SupportPolygon,
    /// Origin of the double support's cost frame (midway between the two
    /// feet's cost origins) in the cost frame of the rear (previous
    /// support) foot (m).
    pub double_origin: [f64; 2],
    /// Nominal single-support plan (at `single_support_s`).
    pub single_plan: StepPlan,
    /// Nominal double-support plan (at `double_support_s`), in the double
    /// support's cost frame.
    pub double_plan: StepPlan,
}

impl LipCycle {
    /// The CoP cost origin of a left foot relative to its sole frame (m):
    /// [`GaitParams::cop_origin`].
    pub fn cop_origin_offset(&self) -> [f64; 2] {
        self.params.cop_origin()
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

/// The shrunk foot rectangle, and the cost origin checked to lie inside it.
fn shrunk_foot(p: &GaitParams) -> Result<(SupportPolygon, [f64; 2]), GaitError> {
    let shrunk = p
        .foot
        .shrunk(p.cop_margin_m)
        .ok_or(GaitError::MarginTooLarge)?;
    let o = p.cop_origin();
    let inside = o[0] > shrunk.min[0] && o[0] < shrunk.max[0];
    if !(o[0].is_finite() && inside) {
        return Err(GaitError::CopOriginOutsideFoot);
    }
    Ok((shrunk, o))
}

/// Geometry of a left single support followed by the double support onto
/// the right foot `step_length_m` ahead, all in the left foot's cost frame.
struct Geometry {
    single: SupportPolygon,
    double: SupportPolygon,
    double_origin: [f64; 2],
    /// Cost origin of the right (front) foot in the left cost frame.
    front_origin: [f64; 2],
}

fn geometry(p: &GaitParams) -> Result<Geometry, GaitError> {
    let (shrunk, o) = shrunk_foot(p)?;
    let single = shrunk.translated([-o[0], -o[1]]);
    // The cost origin's `y` is the rectangle's centre, so the rectangle is
    // symmetric in `y` about it and the right foot's (the mirror) has the
    // same extent in its own cost frame.
    let front_origin = [p.step_length_m, -p.step_width_m];
    let front = single.translated(front_origin);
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
    let double_origin = [0.5 * front_origin[0], 0.5 * front_origin[1]];
    let double = SupportPolygon::new(
        [x_lo - double_origin[0], y_lo - double_origin[1]],
        [x_hi - double_origin[0], y_hi - double_origin[1]],
    );
    Ok(Geometry {
        single,
        double,
        double_origin,
        front_origin,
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
    let next = shifted(&mirrored(&start), [-g.front_origin[0], -g.front_origin[1]]);
    let single = fixed(start, end, omega, g.single, p.single_support_s);
    let double = fixed(
        shifted(&end, g.double_origin),
        shifted(&next, g.double_origin),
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
        double_origin: g.double_origin,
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
        // Symmetric step: the CoM crosses the cost origin at mid-stance.
        let mid = c.single_plan.state(0.475).to_array();
        assert!(mid[0].abs() < 1e-6, "{mid:?}");
        assert!(mid[3].abs() < 1e-6, "{mid:?}");
        // The end of the double support, mirrored, is the start of the next single support.
        let g = geometry(&c.params).unwrap();
        let end = shifted(
            &c.double_plan.state(0.2),
            [-c.double_origin[0], -c.double_origin[1]],
        );
        let next = mirrored(&shifted(&end, g.front_origin));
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
        // The cost origin must lie strictly inside the shrunk rectangle
        // (x from -0.068 to 0.2225 m with the default foot and margin).
        for x in [-0.068, 0.2225, 0.3, f64::NAN] {
            let p = GaitParams {
                cop_origin_x_m: x,
                ..GaitParams::default()
            };
            assert_eq!(
                periodic_cycle(&p),
                Err(GaitError::CopOriginOutsideFoot),
                "{x}"
            );
        }
    }

    #[test]
    fn rectangles_are_seen_from_the_cost_origin() {
        let p = GaitParams::default();
        let c = periodic_cycle(&p).unwrap();
        let o = p.cop_origin_x_m;
        // Shrunk sole rectangle (-0.068 .. 0.2225, -0.0308 .. 0.0308) minus the origin.
        let s = c.single_polygon;
        assert!((s.min[0] - (-0.068 - o)).abs() < 1e-12, "{s:?}");
        assert!((s.max[0] - (0.2225 - o)).abs() < 1e-12, "{s:?}");
        assert!((s.min[1] + 0.0308).abs() < 1e-12 && (s.max[1] - 0.0308).abs() < 1e-12);
        // Double support: origin midway between the feet's cost origins;
        // x from the front foot's heel (L - 0.068) to the rear foot's toe
        // (0.2225), y from the front foot's outer edge to the rear one's.
        let (l, w) = (p.step_length_m, p.step_width_m);
        assert_eq!(c.double_origin, [0.5 * l, -0.5 * w]);
        let d = c.double_polygon;
        assert!(
            (d.min[0] - (l - 0.068 - o - 0.5 * l)).abs() < 1e-12,
            "{d:?}"
        );
        assert!((d.max[0] - (0.2225 - o - 0.5 * l)).abs() < 1e-12, "{d:?}");
        assert!((d.max[1] - (0.0308 + 0.5 * w)).abs() < 1e-12, "{d:?}");
        assert!((d.min[1] + (0.0308 + 0.5 * w)).abs() < 1e-12, "{d:?}");
    }

    #[test]
    fn moving_the_cost_origin_moves_the_com() {
        // The CoM crosses the cost origin at mid-stance: in the sole frame
        // it sits at `cop_origin_x_m`, so moving the origin back by 5 cm
        // moves the mid-stance CoM back by 5 cm.
        let mid_in_sole = |x: f64| {
            let p = GaitParams {
                cop_origin_x_m: x,
                ..GaitParams::default()
            };
            let c = periodic_cycle(&p).unwrap();
            c.single_plan.state(0.5 * p.single_support_s).to_array()[0] + x
        };
        let (front, back) = (mid_in_sole(0.07), mid_in_sole(0.02));
        assert!((front - 0.07).abs() < 1e-6, "{front}");
        assert!((back - 0.02).abs() < 1e-6, "{back}");
    }
}
