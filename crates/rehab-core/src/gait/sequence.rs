//! The phases of an N-step walk from standing to standing: an initial double
//! support from rest onto the first support foot, then single and double
//! supports alternating legs (the nominal cycle of `cycle`, mirrored on the
//! right foot), the last swing landing beside the support foot, and a final
//! double support back to rest between the feet.
//!
//! Launch: from rest, the convergent component `zeta = c - c'/omega` only
//! relaxes towards the CoP (`zeta' = -omega (zeta - u)`), so it cannot leave
//! the standing support. When the cycle's single-support start has `zeta`
//! outside it (the case when the cost origin sits near the heel, the CoM
//! then starting a step behind the ankle), the first single support starts
//! instead from the launch state: the same DCM `xi = c + c'/omega` (the same
//! divergent motion), `zeta` moved to [`LAUNCH_MARGIN_M`] inside the
//! standing support. It reaches the nominal end state like the others.
//!
//! Each phase is one instance of Problem 1, stated in its planning frame: a
//! world-aligned frame whose origin is the phase's CoP cost origin (see
//! `cycle`): the support foot's cost origin in single support, midway
//! between the two feet's cost origins in double support (standing: between
//! the feet side by side). Positions in m (world: `x` forward, `y` left),
//! durations in s.

use super::cycle::{mirrored, shifted, LipCycle};
use crate::kinematics::Side;
use crate::lip::{AxisState, LipState};
use crate::planner::{self, StepProblem};
use crate::polygon::SupportPolygon;

/// Most steps in one walk.
pub const MAX_STEPS: usize = 64;
/// Phases of a walk of `MAX_STEPS` steps.
const MAX_PHASES: usize = 2 * MAX_STEPS + 1;
/// Nominal duration of the initial and final double supports (s), and the
/// range they may be moved within to be feasible.
const TRANSFER_S: f64 = 1.0;
const TRANSFER_BOUNDS_S: [f64; 2] = [0.4, 4.0];
/// How far inside the standing support the launch state's convergent
/// component is put when the nominal one lies outside (m).
pub const LAUNCH_MARGIN_M: f64 = 0.01;

/// What the robot stands on during a phase.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PhaseKind {
    /// From standing at rest onto the first support foot.
    InitialDouble,
    /// One foot on the ground, the other swinging.
    Single,
    /// Both feet down, weight moving to the foot that just landed.
    Double,
    /// From the last single support back to standing at rest.
    FinalDouble,
}

/// One phase of the walk.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Phase {
    /// Its kind.
    pub kind: PhaseKind,
    /// Step number, 1-based (0 for the initial double support).
    pub step: usize,
    /// The support foot in single support; the foot taking the weight in
    /// double support.
    pub support: Side,
    /// World position of the planning frame's origin, the phase's CoP cost
    /// origin (m).
    pub origin: [f64; 2],
    /// Support rectangle, planning frame (m).
    pub polygon: SupportPolygon,
    /// Nominal start and end states, planning frame (m, m/s).
    pub initial: LipState,
    /// See `initial`.
    pub terminal: LipState,
    /// Nominal duration (s).
    pub duration: f64,
}

impl Phase {
    /// Problem 1 of this phase from `initial` with a target duration (s).
    pub fn problem(
        &self,
        initial: LipState,
        omega: f64,
        target_duration: f64,
        bounds: [f64; 2],
    ) -> StepProblem {
        StepProblem {
            initial,
            terminal: self.terminal,
            omega,
            polygon: self.polygon,
            target_duration,
            duration_bounds: bounds,
        }
    }

    /// A world point seen from the planning frame (m).
    pub fn to_local(&self, p: [f64; 2]) -> [f64; 2] {
        [p[0] - self.origin[0], p[1] - self.origin[1]]
    }

    /// A planning-frame point in the world (m).
    pub fn to_world(&self, p: [f64; 2]) -> [f64; 2] {
        [p[0] + self.origin[0], p[1] + self.origin[1]]
    }
}

/// Why a walk could not be scheduled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScheduleError {
    /// Zero steps, or more than [`MAX_STEPS`].
    StepCount,
    /// The transfer from or to standing has no feasible duration in
    /// `[0.4, 4]` s.
    NoTransfer,
}

impl core::fmt::Display for ScheduleError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ScheduleError::StepCount => write!(f, "the walk needs 1 to {MAX_STEPS} steps"),
            ScheduleError::NoTransfer => {
                write!(f, "no feasible transfer between standing and walking")
            }
        }
    }
}

impl core::error::Error for ScheduleError {}

/// The footsteps and phases of a walk.
#[derive(Clone, Copy, Debug)]
pub struct WalkSchedule {
    phases: [Phase; MAX_PHASES],
    len: usize,
    /// Sole-frame origin of every footstep (m): the two standing feet
    /// (left, right), then one per step.
    footsteps: [[f64; 2]; MAX_STEPS + 2],
    steps: usize,
}

fn side_sign(side: Side) -> f64 {
    match side {
        Side::Left => 1.0,
        Side::Right => -1.0,
    }
}

fn other(side: Side) -> Side {
    match side {
        Side::Left => Side::Right,
        Side::Right => Side::Left,
    }
}

impl WalkSchedule {
    /// `steps` steps of the nominal cycle, the right foot supporting first
    /// (the left leg swings first), starting from standing at rest.
    pub fn new(cycle: &LipCycle, steps: usize) -> Result<Self, ScheduleError> {
        if steps == 0 || steps > MAX_STEPS {
            return Err(ScheduleError::StepCount);
        }
        let p = &cycle.params;
        let (l, w) = (p.step_length_m, p.step_width_m);
        let o = cycle.cop_origin_offset();
        let blank = Phase {
            kind: PhaseKind::Single,
            step: 0,
            support: Side::Right,
            origin: [0.0; 2],
            polygon: cycle.single_polygon,
            initial: LipState::default(),
            terminal: LipState::default(),
            duration: 0.0,
        };
        let mut s = Self {
            phases: [blank; MAX_PHASES],
            len: 0,
            footsteps: [[0.0; 2]; MAX_STEPS + 2],
            steps,
        };
        // Standing feet, then the footsteps: the swing foot lands `l` ahead of
        // the support foot, the last one beside it. The feet's cost origins
        // are `w` apart in `y` (the right foot's origin offset is the
        // mirror of the left's).
        let sole_y = |side: Side| side_sign(side) * (0.5 * w - o[1]);
        s.footsteps[0] = [0.0, sole_y(Side::Left)];
        s.footsteps[1] = [0.0, sole_y(Side::Right)];
        let mut support = Side::Right;
        for k in 1..=steps {
            let x = if k < steps {
                k as f64 * l
            } else {
                (k - 1) as f64 * l
            };
            let swing = other(support);
            if let Some(f) = s.footsteps.get_mut(k + 1) {
                *f = [x, sole_y(swing)];
            }
            support = swing;
        }

        // The cycle is written for a left support; mirror it for a right one.
        let oriented = |x: &LipState, side: Side| if side == Side::Left { *x } else { mirrored(x) };
        let oriented_polygon = |poly: &SupportPolygon, side: Side| {
            if side == Side::Left {
                *poly
            } else {
                SupportPolygon::new([poly.min[0], -poly.max[1]], [poly.max[0], -poly.min[1]])
            }
        };
        let footsteps = s.footsteps;
        // Cost origin of footstep `k` (world): its sole origin plus the
        // offset, mirrored in `y` for a right foot (footsteps 1, 3, ...
        // are right feet: the right foot supports first).
        let foot_origin = |k: usize| -> [f64; 2] {
            let f = footsteps.get(k).copied().unwrap_or([0.0; 2]);
            let sign = if k.is_multiple_of(2) { 1.0 } else { -1.0 };
            [f[0] + o[0], f[1] + sign * o[1]]
        };

        // Initial double support: from rest between the feet onto the first support.
        let stance_centre = [o[0], 0.0];
        let first = Side::Right;
        let first_centre = foot_origin(1);
        let start_single = shifted(&oriented(&cycle.single_start, first), [0.0, 0.0]);
        let transfer_polygon = SupportPolygon::new(
            [
                cycle.single_polygon.min[0],
                -0.5 * w + cycle.single_polygon.min[1],
            ],
            [
                cycle.single_polygon.max[0],
                0.5 * w + cycle.single_polygon.max[1],
            ],
        );
        let rest = LipState::default();
        let to_stance = [
            stance_centre[0] - first_centre[0],
            stance_centre[1] - first_centre[1],
        ];
        let target_in_stance = launch_state(
            &shifted(&start_single, to_stance),
            &transfer_polygon,
            cycle.omega,
        );
        let launch = shifted(&target_in_stance, [-to_stance[0], -to_stance[1]]);
        let initial = Phase {
            kind: PhaseKind::InitialDouble,
            step: 0,
            support: first,
            origin: stance_centre,
            polygon: transfer_polygon,
            initial: rest,
            terminal: target_in_stance,
            duration: transfer_duration(&rest, &target_in_stance, &transfer_polygon, cycle.omega)?,
        };
        s.push(initial);

        let mut support = first;
        for k in 1..=steps {
            let support_index = k; // footsteps[k] is the support foot of step k (k >= 1)
            let support_centre = if k == 1 {
                first_centre
            } else {
                foot_origin(support_index)
            };
            s.push(Phase {
                kind: PhaseKind::Single,
                step: k,
                support,
                origin: support_centre,
                polygon: oriented_polygon(&cycle.single_polygon, support),
                initial: if k == 1 {
                    launch
                } else {
                    oriented(&cycle.single_start, support)
                },
                terminal: oriented(&cycle.single_end, support),
                duration: p.single_support_s,
            });
            let swing = other(support);
            let landing_centre = foot_origin(k + 1);
            let end_single = oriented(&cycle.single_end, support);
            if k < steps {
                let dc = cycle.double_origin;
                let dc = if support == Side::Left {
                    dc
                } else {
                    [dc[0], -dc[1]]
                };
                let origin = [support_centre[0] + dc[0], support_centre[1] + dc[1]];
                let next_start = oriented(&cycle.single_start, swing);
                s.push(Phase {
                    kind: PhaseKind::Double,
                    step: k,
                    support: swing,
                    origin,
                    polygon: oriented_polygon(&cycle.double_polygon, support),
                    initial: shifted(&end_single, dc),
                    terminal: shifted(
                        &next_start,
                        [origin[0] - landing_centre[0], origin[1] - landing_centre[1]],
                    ),
                    duration: p.double_support_s,
                });
            } else {
                // Feet side by side: back to rest over the middle of both feet.
                let origin = [
                    support_centre[0],
                    0.5 * (support_centre[1] + landing_centre[1]),
                ];
                let from = shifted(
                    &end_single,
                    [origin[0] - support_centre[0], origin[1] - support_centre[1]],
                );
                s.push(Phase {
                    kind: PhaseKind::FinalDouble,
                    step: k,
                    support: swing,
                    origin,
                    polygon: transfer_polygon,
                    initial: from,
                    terminal: rest,
                    duration: transfer_duration(&from, &rest, &transfer_polygon, cycle.omega)?,
                });
            }
            support = swing;
        }
        Ok(s)
    }

    fn push(&mut self, phase: Phase) {
        if let Some(slot) = self.phases.get_mut(self.len) {
            *slot = phase;
            self.len += 1;
        }
    }

    /// The phases in order.
    pub fn phases(&self) -> &[Phase] {
        self.phases.get(..self.len).unwrap_or(&[])
    }

    /// Number of steps.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Sole-frame origins of the footsteps (m): standing left, standing
    /// right, then one per step.
    pub fn footsteps(&self) -> &[[f64; 2]] {
        self.footsteps.get(..self.steps + 2).unwrap_or(&[])
    }

    /// Total nominal duration (s).
    pub fn duration(&self) -> f64 {
        self.phases().iter().map(|p| p.duration).sum()
    }
}

/// `x` with, on each axis, its convergent component `zeta` moved to at
/// least [`LAUNCH_MARGIN_M`] inside `polygon` and its DCM kept (see the
/// module docs); `x` itself when `zeta` is already inside or `omega` is not
/// positive.
fn launch_state(x: &LipState, polygon: &SupportPolygon, omega: f64) -> LipState {
    if !(omega > 0.0) {
        return *x;
    }
    let mut out = *x;
    for (i, axis) in out.axes.iter_mut().enumerate() {
        let (lo, hi) = match (polygon.min.get(i), polygon.max.get(i)) {
            (Some(lo), Some(hi)) => (lo + LAUNCH_MARGIN_M, hi - LAUNCH_MARGIN_M),
            _ => continue,
        };
        let zeta = axis.zeta(omega);
        if lo < hi && (zeta < lo || zeta > hi) {
            *axis = AxisState::from_components(axis.dcm(omega), zeta.clamp(lo, hi), omega);
        }
    }
    out
}

/// The feasible duration nearest [`TRANSFER_S`] for a transfer.
fn transfer_duration(
    from: &LipState,
    to: &LipState,
    polygon: &SupportPolygon,
    omega: f64,
) -> Result<f64, ScheduleError> {
    let problem = StepProblem {
        initial: *from,
        terminal: *to,
        omega,
        polygon: *polygon,
        target_duration: TRANSFER_S,
        duration_bounds: TRANSFER_BOUNDS_S,
    };
    planner::plan(&problem)
        .map(|p| p.duration())
        .map_err(|_| ScheduleError::NoTransfer)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::panic)]
mod tests {
    use super::*;
    use crate::gait::{periodic_cycle, GaitParams};

    #[test]
    fn ten_steps_chain_up() {
        let cycle = periodic_cycle(&GaitParams::default()).unwrap();
        let s = WalkSchedule::new(&cycle, 10).unwrap();
        let phases = s.phases();
        assert_eq!(phases.len(), 1 + 10 + 9 + 1);
        assert_eq!(phases[0].kind, PhaseKind::InitialDouble);
        assert_eq!(phases.last().unwrap().kind, PhaseKind::FinalDouble);
        // Consecutive phases meet in the world: the end of one, seen from the
        // world, is the start of the next.
        for pair in phases.windows(2) {
            let (a, b) = (&pair[0], &pair[1]);
            let end = a.terminal.to_array();
            let start = b.initial.to_array();
            let end_w = a.to_world([end[0], end[1]]);
            let start_w = b.to_world([start[0], start[1]]);
            for i in 0..2 {
                assert!(
                    (end_w[i] - start_w[i]).abs() < 1e-9,
                    "{:?} -> {:?}",
                    a.kind,
                    b.kind
                );
                assert!((end[2 + i] - start[2 + i]).abs() < 1e-9);
            }
            // Each nominal phase is feasible at its nominal duration.
            let q = a.problem(a.initial, cycle.omega, a.duration, [a.duration, a.duration]);
            assert!(planner::plan(&q).is_ok(), "{:?} step {}", a.kind, a.step);
        }
        // Supports alternate, the right foot first; footsteps advance by the step length.
        let mut singles = phases.iter().filter(|p| p.kind == PhaseKind::Single);
        assert_eq!(singles.next().unwrap().support, Side::Right);
        assert_eq!(singles.next().unwrap().support, Side::Left);
        let f = s.footsteps();
        assert!((f[3][0] - f[2][0] - 0.16).abs() < 1e-12);
        assert!(
            (f[11][0] - f[10][0]).abs() < 1e-12,
            "last step lands beside"
        );
        assert!((f[11][1] + f[10][1]).abs() < 1e-12);
    }

    #[test]
    fn planning_frames_sit_on_the_cost_origins() {
        let p = GaitParams {
            cop_origin_x_m: 0.03,
            ..GaitParams::default()
        };
        let cycle = periodic_cycle(&p).unwrap();
        let s = WalkSchedule::new(&cycle, 3).unwrap();
        let f = s.footsteps();
        let phases = s.phases();
        // Standing: rest between the feet, 0.03 m ahead of the ankles.
        assert_eq!(phases[0].origin, [0.03, 0.0]);
        assert_eq!(phases[0].initial, LipState::default());
        // Single supports: on the support foot's cost origin.
        let mut singles = phases.iter().filter(|p| p.kind == PhaseKind::Single);
        let first = *singles.clone().next().unwrap();
        for (ph, k) in singles.by_ref().zip([1, 2, 3]) {
            assert_eq!(ph.origin, [f[k][0] + 0.03, f[k][1]], "step {k}");
        }
        assert!(singles.next().is_none());
        // Double supports: midway between the two feet's cost origins.
        let d = phases.iter().find(|p| p.kind == PhaseKind::Double).unwrap();
        let mid = [0.5 * (f[1][0] + f[2][0]) + 0.03, 0.5 * (f[1][1] + f[2][1])];
        for i in 0..2 {
            assert!(
                (d.origin[i] - mid[i]).abs() < 1e-12,
                "{:?} vs {mid:?}",
                d.origin
            );
        }
        // The rectangles, back in the world, are the soles shrunk by the margin.
        let single = first;
        let lo = single.to_world(single.polygon.min);
        let hi = single.to_world(single.polygon.max);
        assert!((lo[0] - (f[1][0] - 0.068)).abs() < 1e-12);
        assert!((hi[0] - (f[1][0] + 0.2225)).abs() < 1e-12);
        assert!((lo[1] - (f[1][1] - 0.0308)).abs() < 1e-12);
        // The final rest is between the last two feet, on their cost origins.
        let last = phases.last().unwrap();
        assert_eq!(last.terminal, LipState::default());
        assert!((last.origin[0] - (f[4][0] + 0.03)).abs() < 1e-12);
        assert!((last.origin[1] - 0.5 * (f[3][1] + f[4][1])).abs() < 1e-12);
    }

    #[test]
    fn step_count_is_checked() {
        let cycle = periodic_cycle(&GaitParams::default()).unwrap();
        assert!(matches!(
            WalkSchedule::new(&cycle, 0),
            Err(ScheduleError::StepCount)
        ));
        assert!(matches!(
            WalkSchedule::new(&cycle, MAX_STEPS + 1),
            Err(ScheduleError::StepCount)
        ));
    }
}
