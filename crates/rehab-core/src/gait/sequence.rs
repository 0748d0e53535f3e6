//! The phases of an N-step walk from standing to standing: an initial double
//! support from rest onto the first support foot, then single and double
//! supports alternating legs (the nominal cycle of `cycle`, mirrored on the
//! right foot), and a final double support back to rest. Two stances
//! ([`Stance`]) start and end the walk:
//!
//! - side by side ([`WalkSchedule::new`]): both feet at `x = 0`, the first
//!   swing travelling one step length `L`, the last landing beside the
//!   support foot, the standing double supports over the rectangle spanning
//!   both feet, from and to rest midway between them;
//! - staggered ([`WalkSchedule::staggered`]): the left foot at `x = 0`, the
//!   right one at `x = L`, every swing travelling `2 L` (footstep `k` at
//!   `k L`), the standing double supports in the nominal double support's
//!   frame and rectangle (rear foot left at the start, the last support foot
//!   at the end), from and to rest midway between the feet's cost origins.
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
//! between the two feet's cost origins in double support (standing, in
//! either stance, too). Positions in m (world: `x` forward, `y` left),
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

/// How the feet stand at the start and at the end of a walk.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Stance {
    /// Feet side by side at `x = 0`: the first swing travels one step
    /// length, the last lands beside the support foot, and the standing
    /// double supports use the rectangle spanning both feet.
    #[default]
    SideBySide,
    /// The left (rear) foot at `x = 0`, the right (front) foot one step
    /// length ahead: every swing travels two step lengths, as in the
    /// nominal cycle, the walk ends staggered too, and the standing double
    /// supports use the nominal double support's frame and rectangle.
    Staggered,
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

impl WalkSchedule {
    /// `steps` steps of the nominal cycle, the right foot supporting first
    /// (the left leg swings first), starting from standing at rest with the
    /// feet side by side ([`Stance::SideBySide`]).
    pub fn new(cycle: &LipCycle, steps: usize) -> Result<Self, ScheduleError> {
        Self::build(cycle, steps, Stance::SideBySide)
    }

    /// `steps` steps of the nominal cycle, the right foot supporting first,
    /// starting from standing at rest with the left foot one step length
    /// behind the right one ([`Stance::Staggered`]): every swing travels two
    /// step lengths and the walk ends staggered.
    pub fn staggered(cycle: &LipCycle, steps: usize) -> Result<Self, ScheduleError> {
        Self::build(cycle, steps, Stance::Staggered)
    }

    /// `steps` steps of the nominal cycle from and to standing in `stance`.
    fn build(cycle: &LipCycle, steps: usize, stance: Stance) -> Result<Self, ScheduleError> {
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
        // the support foot (side by side: the last one beside it). The feet's
        // cost origins are `w` apart in `y` (the right foot's origin offset
        // is the mirror of the left's). Staggered, footstep `k` is at `k l`
        // for every `k`: every swing travels `2 l`.
        let sole_y = |side: Side| side_sign(side) * (0.5 * w - o[1]);
        s.footsteps[0] = [0.0, sole_y(Side::Left)];
        let right_x = match stance {
            Stance::SideBySide => 0.0,
            Stance::Staggered => l,
        };
        s.footsteps[1] = [right_x, sole_y(Side::Right)];
        let mut support = Side::Right;
        for k in 1..=steps {
            let x = match stance {
                Stance::Staggered => (k + 1) as f64 * l,
                Stance::SideBySide if k < steps => k as f64 * l,
                Stance::SideBySide => (k - 1) as f64 * l,
            };
            let swing = support.other();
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
                poly.mirrored()
            }
        };
        // Origin of the double support's cost frame in the cost frame of the
        // rear foot `rear` (midway to the front foot `l` ahead).
        let double_origin = |rear: Side| {
            let dc = cycle.double_origin;
            if rear == Side::Left {
                dc
            } else {
                [dc[0], -dc[1]]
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

        // Standing side by side: the rectangle spanning both feet.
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
        // Initial double support: from rest over the standing support onto
        // the first support foot. Side by side, between the feet; staggered,
        // the double support of a left rear foot.
        let (stance_centre, stance_polygon) = match stance {
            Stance::SideBySide => ([o[0], 0.0], transfer_polygon),
            Stance::Staggered => {
                let rear = foot_origin(0);
                let dc = double_origin(Side::Left);
                (
                    [rear[0] + dc[0], rear[1] + dc[1]],
                    oriented_polygon(&cycle.double_polygon, Side::Left),
                )
            }
        };
        let first = Side::Right;
        let first_centre = foot_origin(1);
        let start_single = oriented(&cycle.single_start, first);
        let rest = LipState::default();
        let to_stance = [
            stance_centre[0] - first_centre[0],
            stance_centre[1] - first_centre[1],
        ];
        let target_in_stance = launch_state(
            &shifted(&start_single, to_stance),
            &stance_polygon,
            cycle.omega,
        );
        let launch = shifted(&target_in_stance, [-to_stance[0], -to_stance[1]]);
        let initial = Phase {
            kind: PhaseKind::InitialDouble,
            step: 0,
            support: first,
            origin: stance_centre,
            polygon: stance_polygon,
            initial: rest,
            terminal: target_in_stance,
            duration: transfer_duration(&rest, &target_in_stance, &stance_polygon, cycle.omega)?,
        };
        s.push(initial);

        let mut support = first;
        for k in 1..=steps {
            // footsteps[k] is the support foot of step k (k >= 1).
            let support_centre = foot_origin(k);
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
            let swing = support.other();
            let landing_centre = foot_origin(k + 1);
            let end_single = oriented(&cycle.single_end, support);
            let dc = double_origin(support);
            let double_centre = [support_centre[0] + dc[0], support_centre[1] + dc[1]];
            let double_polygon = oriented_polygon(&cycle.double_polygon, support);
            if k < steps {
                let next_start = oriented(&cycle.single_start, swing);
                s.push(Phase {
                    kind: PhaseKind::Double,
                    step: k,
                    support: swing,
                    origin: double_centre,
                    polygon: double_polygon,
                    initial: shifted(&end_single, dc),
                    terminal: shifted(
                        &next_start,
                        [
                            double_centre[0] - landing_centre[0],
                            double_centre[1] - landing_centre[1],
                        ],
                    ),
                    duration: p.double_support_s,
                });
            } else {
                // Back to rest over the standing support: side by side, over
                // the middle of both feet; staggered, the double support's
                // frame and rectangle (the landed foot is `l` ahead).
                let (origin, polygon) = match stance {
                    Stance::SideBySide => (
                        [
                            support_centre[0],
                            0.5 * (support_centre[1] + landing_centre[1]),
                        ],
                        transfer_polygon,
                    ),
                    Stance::Staggered => (double_centre, double_polygon),
                };
                let from = shifted(
                    &end_single,
                    [origin[0] - support_centre[0], origin[1] - support_centre[1]],
                );
                s.push(Phase {
                    kind: PhaseKind::FinalDouble,
                    step: k,
                    support: swing,
                    origin,
                    polygon,
                    initial: from,
                    terminal: rest,
                    duration: transfer_duration(&from, &rest, &polygon, cycle.omega)?,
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
        // world, is the start of the next; each is feasible as planned.
        assert_chained(&s, cycle.omega);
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

    /// Consecutive phases meet in the world, and each nominal phase is
    /// feasible at its nominal duration.
    fn assert_chained(s: &WalkSchedule, omega: f64) {
        for pair in s.phases().windows(2) {
            let (a, b) = (&pair[0], &pair[1]);
            let end = a.terminal.to_array();
            let start = b.initial.to_array();
            let end_w = a.to_world([end[0], end[1]]);
            let start_w = b.to_world([start[0], start[1]]);
            for i in 0..2 {
                assert!(
                    (end_w[i] - start_w[i]).abs() < 1e-9,
                    "{:?} -> {:?} step {}",
                    a.kind,
                    b.kind,
                    a.step
                );
                assert!((end[2 + i] - start[2 + i]).abs() < 1e-9);
            }
        }
        for a in s.phases() {
            let q = a.problem(a.initial, omega, a.duration, [a.duration, a.duration]);
            assert!(planner::plan(&q).is_ok(), "{:?} step {}", a.kind, a.step);
        }
    }

    /// Cost origin of footstep `k` (world): standing left, standing right,
    /// then alternating from the left (the right foot supports first).
    fn cost_origin(s: &WalkSchedule, cycle: &LipCycle, k: usize) -> [f64; 2] {
        let f = s.footsteps()[k];
        let o = cycle.cop_origin_offset();
        let sign = if k.is_multiple_of(2) { 1.0 } else { -1.0 };
        [f[0] + o[0], f[1] + sign * o[1]]
    }

    /// Midpoint of the cost origins of the footsteps `a` and `b` (world).
    fn cost_midpoint(s: &WalkSchedule, cycle: &LipCycle, a: usize, b: usize) -> [f64; 2] {
        let (p, q) = (cost_origin(s, cycle, a), cost_origin(s, cycle, b));
        [0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])]
    }

    /// Whether two points are within `1e-12` m on both axes.
    fn near(a: [f64; 2], b: [f64; 2]) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
    }

    #[test]
    fn staggered_ten_steps_chain_up() {
        let cycle = periodic_cycle(&GaitParams::default()).unwrap();
        let s = WalkSchedule::staggered(&cycle, 10).unwrap();
        let phases = s.phases();
        assert_eq!(phases.len(), 1 + 10 + 9 + 1);
        assert_eq!(phases[0].kind, PhaseKind::InitialDouble);
        assert_eq!(phases.last().unwrap().kind, PhaseKind::FinalDouble);
        assert_chained(&s, cycle.omega);
        // Single supports of the nominal duration, the right foot first,
        // then alternating, each on its footstep's cost origin.
        let mut expected = Side::Right;
        let mut count = 0;
        for ph in phases.iter().filter(|p| p.kind == PhaseKind::Single) {
            count += 1;
            assert_eq!(ph.duration, cycle.params.single_support_s);
            assert_eq!(ph.support, expected, "step {}", ph.step);
            assert_eq!(ph.step, count);
            let c = cost_origin(&s, &cycle, ph.step);
            assert!(near(ph.origin, c), "step {}", ph.step);
            expected = expected.other();
        }
        assert_eq!(count, 10);
        // The nominal double supports are those of the nominal cycle.
        for ph in phases.iter().filter(|p| p.kind == PhaseKind::Double) {
            assert_eq!(ph.duration, cycle.params.double_support_s);
        }
    }

    #[test]
    fn staggered_footsteps_travel_two_step_lengths() {
        let cycle = periodic_cycle(&GaitParams::default()).unwrap();
        let l = cycle.params.step_length_m;
        let s = WalkSchedule::staggered(&cycle, 10).unwrap();
        let f = s.footsteps();
        assert_eq!(f.len(), 12);
        // Standing: left (rear) at x = 0, right (front) `l` ahead, the feet
        // `step_width_m` apart between their cost origins.
        assert_eq!(f[0][0], 0.0);
        assert!((f[1][0] - f[0][0] - l).abs() < 1e-12);
        assert!(f[0][1] > 0.0 && f[1][1] < 0.0);
        assert!((f[0][1] + f[1][1]).abs() < 1e-12);
        let (a, b) = (cost_origin(&s, &cycle, 0), cost_origin(&s, &cycle, 1));
        assert!((a[1] - b[1] - cycle.params.step_width_m).abs() < 1e-12);
        // Every landing, the last one too, is `2 l` from the previous one of
        // the same foot and `l` ahead of the other foot.
        for k in 2..f.len() {
            assert!((f[k][0] - f[k - 2][0] - 2.0 * l).abs() < 1e-12, "{k}");
            assert!((f[k][0] - f[k - 1][0] - l).abs() < 1e-12, "{k}");
            assert_eq!(f[k][1], f[k - 2][1], "{k}");
        }
    }

    #[test]
    fn staggered_transfers_start_and_end_at_rest_between_the_feet() {
        let cycle = periodic_cycle(&GaitParams::default()).unwrap();
        let s = WalkSchedule::staggered(&cycle, 10).unwrap();
        let phases = s.phases();
        // From rest over the middle of the standing feet's cost origins,
        // inside the (left rear) double-support rectangle.
        let first = phases[0];
        assert_eq!(first.initial, LipState::default());
        assert_eq!(first.support, Side::Right);
        assert_eq!(first.polygon, cycle.double_polygon);
        let start = first.to_world(first.initial.com());
        let m = cost_midpoint(&s, &cycle, 0, 1);
        assert!(near(start, m), "{start:?} vs {m:?}");
        assert!(first.polygon.contains(first.to_local(m)));
        let bounds = TRANSFER_BOUNDS_S[0]..=TRANSFER_BOUNDS_S[1];
        assert!(bounds.contains(&first.duration), "{}", first.duration);
        // Back to rest over the middle of the last two feet's cost origins.
        let last = *phases.last().unwrap();
        assert_eq!(last.terminal, LipState::default());
        let end = last.to_world(last.terminal.com());
        let n = s.footsteps().len();
        let m = cost_midpoint(&s, &cycle, n - 2, n - 1);
        assert!(near(end, m), "{end:?} vs {m:?}");
        assert!(last.polygon.contains(last.to_local(m)));
        // Ten steps: the last support is the left foot (step 10), the
        // rectangle that of a left rear foot.
        assert_eq!(last.polygon, cycle.double_polygon);
        assert!(bounds.contains(&last.duration), "{}", last.duration);
    }

    #[test]
    fn staggered_walks_of_any_length_chain_up() {
        // Odd and even step counts end on either foot; the cost origin near
        // the ankle of the committed gait needs the launch state.
        for x in [0.07725, 0.021] {
            let p = GaitParams {
                cop_origin_x_m: x,
                ..GaitParams::default()
            };
            let cycle = periodic_cycle(&p).unwrap();
            for steps in [1, 2, 3, 7] {
                let s = WalkSchedule::staggered(&cycle, steps).unwrap();
                assert_eq!(s.phases().len(), 2 * steps + 1);
                assert_chained(&s, cycle.omega);
                let last = s.phases().last().unwrap();
                let n = s.footsteps().len();
                let m = cost_midpoint(&s, &cycle, n - 2, n - 1);
                assert!(near(last.origin, m), "{x} {steps}");
            }
        }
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
        assert!(matches!(
            WalkSchedule::staggered(&cycle, 0),
            Err(ScheduleError::StepCount)
        ));
    }
}
