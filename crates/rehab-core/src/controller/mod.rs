//! The rehabilitation controller of the seed's Fig. 2 as one 1 kHz tick:
//!
//! ```text
//! sensors -> phase of the walk (gait::WalkSchedule)
//!   single support:  swing leg  Eq. (5) target velocity -> OP (Problem 1) or TR -> sigma*
//!                               Eq. (3) Virtual-Guide torque along P(sigma*)
//!                    support    Eq. (7) DCM admittance -> desired CoP u^d
//!   double support:  reference planned once at its start (OP, mean velocity
//!                    of the previous step: footnote 3), Eq. (7) on both feet
//! -> commands, telemetry
//! ```
//!
//! `Controller::tick` writes into a preallocated [`Commands`] and keeps a
//! [`Telemetry`] record; it allocates nothing and never panics. Positions in
//! the world frame (m, `x` forward, `y` left) at its interface; each phase
//! works in its own planning frame (`gait::sequence`). Times in s.
//!
//! # Fallbacks (each flagged in [`Telemetry::flags`])
//!
//! | failure | what the tick does |
//! |---|---|
//! | a sensor is NaN or infinite | `Mode::Hold`: the patient's input is ignored (the previous rate is kept), the reference goes on, `u^d = u*` clamped to the polygon, swing torque 0 (the drives hold) |
//! | Eq. (5) fails (guide error) | the previous rate is kept as the target |
//! | Problem 1 has no feasible duration, or its solver misses the initial state by more than `MAX_PLAN_RESIDUAL_M` | the last feasible plan is followed (shifted in time); when it is used up, the time-rescaled nominal with its CoP clamped to the polygon |
//! | the double-support plan is infeasible | the nominal double support is followed from its nominal start |
//! | the admittance cannot be applied | its own fallback: `u*` clamped to the polygon |

pub mod blend;
mod params;
mod tick;

pub use params::{ControllerError, ControllerParams, DoubleSupportCop, DEVICE_KD, DEVICE_KP};
pub use tick::{Controller, MAX_PLAN_RESIDUAL_M};

use crate::gait::PhaseKind;
use crate::kinematics::{Side, JOINT_COUNT};

/// What the drives should do.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Mode {
    /// Follow the torques and the desired CoP.
    #[default]
    Run,
    /// Hold the current posture (the controller distrusts its inputs).
    Hold,
    /// The walk is over: stand still.
    Stand,
}

/// Inputs of one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensors {
    /// Joint positions (rad): left leg then right leg, proximal to distal.
    pub q: [f64; JOINT_COUNT],
    /// Joint velocities (rad/s), same order.
    pub q_dot: [f64; JOINT_COUNT],
    /// Estimated CoM position `(x, y)` (m, world).
    pub com: [f64; 2],
    /// Estimated CoM velocity (m/s, world).
    pub com_velocity: [f64; 2],
    /// Measured CoP (m, world); NaN when unknown.
    pub cop: [f64; 2],
    /// A target rate (normalised velocity) imposed from outside, replacing
    /// Eq. (5), as the seed's pre-recorded stability protocol does; NaN for
    /// none.
    pub injected_rate: f64,
}

impl Default for Sensors {
    fn default() -> Self {
        Self {
            q: [0.0; JOINT_COUNT],
            q_dot: [0.0; JOINT_COUNT],
            com: [0.0; 2],
            com_velocity: [0.0; 2],
            cop: [f64::NAN; 2],
            injected_rate: f64::NAN,
        }
    }
}

/// Outputs of one tick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Commands {
    /// What the drives should do.
    pub mode: Mode,
    /// Joint torques (N m), same order as [`Sensors::q`]: the Virtual-Guide
    /// torque (Eq. 3) on the swing leg, 0 elsewhere (the support leg follows
    /// the desired CoP through the stack of tasks).
    pub torque: [f64; JOINT_COUNT],
    /// Desired CoP `u^d` (m, world), inside the support polygon.
    pub desired_cop: [f64; 2],
    /// The swinging leg, if any.
    pub swing: Option<Side>,
}

/// Bits of [`Telemetry::flags`].
pub mod flags {
    /// Problem 1 was infeasible (or its plan missed its initial state by
    /// more than [`super::MAX_PLAN_RESIDUAL_M`]): the fallback reference
    /// was used.
    pub const PLANNER_FALLBACK: u32 = 1 << 0;
    /// A sensor was not finite: `Mode::Hold`.
    pub const SENSOR_FAULT: u32 = 1 << 1;
    /// Eq. (5) could not be evaluated.
    pub const GUIDE_FAULT: u32 = 1 << 2;
    /// The patient's rate was saturated to the rate bounds.
    pub const TARGET_SATURATED: u32 = 1 << 3;
    /// The desired CoP was clamped to the polygon.
    pub const COP_SATURATED: u32 = 1 << 4;
    /// The admittance fell back to the reference CoP.
    pub const ADMITTANCE_FAULT: u32 = 1 << 5;
    /// The double-support plan was infeasible: nominal double support.
    pub const DOUBLE_SUPPORT_FALLBACK: u32 = 1 << 6;
    /// The patient's wish was not granted (`T^opt != T^t`).
    pub const TARGET_OVERRIDDEN: u32 = 1 << 7;
    /// The swing sole landed before the end of its path
    /// ([`super::Controller::touch_down`]): the swing leg is released for
    /// the rest of the single support.
    pub const EARLY_TOUCHDOWN: u32 = 1 << 8;
}

/// What happened in one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Telemetry {
    /// Controller time since the start (s).
    pub time_s: f64,
    /// Phase of the walk; `None` once the walk is over.
    pub phase: Option<PhaseKind>,
    /// Step number (1-based; 0 in the initial double support).
    pub step: usize,
    /// Support foot (single support) or foot taking the weight (double).
    pub support: Side,
    /// Time since the start of the phase (s).
    pub phase_time_s: f64,
    /// Nominal time of the single support reached (s).
    pub tau_s: f64,
    /// `sigma*` (rad) and the path length `L_max` (rad).
    pub sigma: f64,
    /// See `sigma`.
    pub path_length: f64,
    /// `sigma_dot^t` (rad/s): the patient's target velocity (Eq. 5).
    pub target_velocity: f64,
    /// `sigma_dot^opt` (rad/s): the velocity the reference follows.
    pub planned_velocity: f64,
    /// The same two as rates (normalised velocities, 1 = nominal).
    pub target_rate: f64,
    /// See `target_rate`.
    pub planned_rate: f64,
    /// Feasible rates `[min, max]` at this tick (seed Fig. 7; OP only).
    pub rate_bounds: [f64; 2],
    /// `T^t` and `T^opt` (s) to the end of the phase.
    pub target_duration_s: f64,
    /// See `target_duration_s`.
    pub duration_s: f64,
    /// `x*` (m, m/s, world).
    pub reference_state: [f64; 4],
    /// `u*` (m, world).
    pub reference_cop: [f64; 2],
    /// How far `u*` lies outside the phase's support polygon (m): 0 for OP.
    pub reference_cop_excess_m: f64,
    /// `u^d` (m, world).
    pub desired_cop: [f64; 2],
    /// Measured DCM and reference DCM (m, world).
    pub dcm: [f64; 2],
    /// See `dcm`.
    pub reference_dcm: [f64; 2],
    /// Bits of [`flags`].
    pub flags: u32,
}

impl Default for Telemetry {
    fn default() -> Self {
        Self {
            time_s: 0.0,
            phase: None,
            step: 0,
            support: Side::Right,
            phase_time_s: 0.0,
            tau_s: 0.0,
            sigma: 0.0,
            path_length: 0.0,
            target_velocity: 0.0,
            planned_velocity: 0.0,
            target_rate: 0.0,
            planned_rate: 0.0,
            rate_bounds: [0.0; 2],
            target_duration_s: 0.0,
            duration_s: 0.0,
            reference_state: [0.0; 4],
            reference_cop: [0.0; 2],
            reference_cop_excess_m: 0.0,
            desired_cop: [0.0; 2],
            dcm: [0.0; 2],
            reference_dcm: [0.0; 2],
            flags: 0,
        }
    }
}
