//! Whole-body walking: the seed paper's full tick on a floating-base robot.
//! The [`Controller`] (gait phases, Virtual Guides Eqs. 3-5, the planner of
//! Problem 1 or time rescaling, DCM admittance Eq. 7) decides the swing
//! leg's path point `P(sigma*)`, its velocity `sigma_dot* T(sigma*)` and the
//! desired CoP `u_d`; the stacks of tasks of Appendix A turn `u_d` into
//! support-leg joint targets for the PD of Eq. (8).
//!
//! Each tick ([`WholeBodyWalk::step`]):
//!
//! 1. Estimate ([`FloatingBaseEstimator`]) on the soles in contact: both
//!    in double support, the support sole in single support
//!    ([`Contact::Only`]), with [`WalkGains::estimator_contact_n`] only
//!    those that carry load; after a touchdown the rear sole, turned about
//!    its toe, until the landed one takes the weight
//!    ([`WalkGains::anchor_at_handover`]); CoM `c` (m), `c'` (m/s), DCM,
//!    measured CoP (m).
//! 2. [`Controller::tick`] with these sensors: phase, `sigma*`,
//!    `sigma_dot*`, reference LIP state `x*` and CoP `u*`, `u_d` (world).
//! 3. Touchdown (the swing leg of the last tick is no longer swinging: its
//!    path ended, or with [`WalkGains::touchdown_force_n`] its sole was
//!    measured on the ground and the controller released it):
//!    the landed sole's anchors are moved where it landed, flat on the
//!    ground: the measured pose for the estimator, the reference model's
//!    pose for the stacks of tasks.
//! 4. The reference model ([`reference_base_on`]): joints at the stack's
//!    own targets `(q*, q*')`, the pelvis hanging from the anchored soles
//!    in contact. Its CoM follows the reference LIP plus the CoM
//!    admittance of [`crate::balance`] (Caron et al. 2019):
//!
//!    ```text
//!    c*'' = omega^2 (x* - u*) + A (u_measured - u_d) - b (c*' - x*')   (m/s^2, x and y)
//!    ```
//!
//!    realized by the stack's LIP row `c'' = omega^2 (c - u_sot)` with
//!    `u_sot = c* - c*''/omega^2` (Eq. 6 as written). Standing still
//!    (`x*' = 0`, `x* = u*`) it is the standing balance's law.
//! 5. SoT1 ([`Stack::DoubleSupport`], both soles at their anchors; in
//!    the last [`WalkGains::toe_off_s`] before a step the rear sole's
//!    target turns heel up about its toe) or SoT2
//!    ([`Stack::SingleSupport`], support sole at its anchor, swing joints
//!    to `P(sigma*)` at `sigma_dot* T(sigma*)`, plus the landing correction
//!    of [`LandingCorrection`]), with joint-limit rows at
//!    level 0 and the walk's damping; then CoM, pelvis roll and pitch (and
//!    the yaw as [`WalkGains::yaw_hold`] says), and
//!    the posture: the nominal gait's joints at the phase's nominal time
//!    ([`PostureSchedule`]) when given, else the standing configuration.
//!    The accelerations are integrated into `(q*, q*')`.
//! 6. The targets are checked ([`diverged_joint`]); out of bounds, the
//!    last good ones are held ([`WalkError::Diverged`]). With
//!    [`WalkGains::foot_damping`] on, the support ankle's output targets
//!    then get the damping offsets ([`FootDamping`]).
//! 7. Output: `(q*, q*')` for every joint. On the swing leg these are the
//!    stack's integrated tracking of `(P(sigma*), sigma_dot* T(sigma*))`
//!    (SoT2 level 0), tracked with the Virtual Guide's gains: Eq. (3)
//!    with its targets reached through a critically damped second-order
//!    response (`swing_kp`, `swing_kd`) instead of at once. Measured on
//!    the rapier plant: the lift-off configuration `P(0)` of the nominal
//!    gait is up to 0.14 rad (knee) from the leg's configuration at the
//!    end of the double support, and Eq. (3) with the device gains then
//!    pressed the lifting foot into the ground with 3 kN and spun the
//!    robot 50 deg about the support foot.
//!
//! # World frame
//!
//! The controller's: `x` forward, `y` left, the schedule's standing feet
//! at [`WalkSchedule::footsteps`]`[0..2]`. At [`WholeBodyWalk::start`] the
//! anchors are the measured soles laid flat on the ground, translated so
//! that their mean lies on the mean of the standing footsteps (the
//! heading is the measured one: walk straight from where you stand).
//!
//! # After the walk
//!
//! The controller stands ([`crate::controller::Mode::Stand`]): its DCM
//! admittance keeps running about the rest point of the final stance, and
//! the stacks run SoT1 on the standing posture with the reference CoM
//! [`WalkGains::final_com_drop_m`] lower than at the start.
//!
//! # Failure
//!
//! A failed tick (bad time step, refused measurement, a stack-of-tasks
//! error) holds the last good targets with zero velocity and reports the
//! reason in [`WalkOutput::fault`]; the next good tick resumes. The
//! controller's own faults (sensor fault: `Mode::Hold`, planner
//! fallbacks) are in its telemetry.
//!
//! # Gains ([`WalkGains`])
//!
//! | gain | default | effect |
//! |---|---|---|
//! | `com_admittance_gain` (`A`) | 70 1/s^2 | Reference-CoM acceleration per metre of CoP error: how hard the body moves so that the measured CoP follows `u_d`. 60 walks the nominal ten steps too, 80 lands them but falls at the end. The 1.95 m / 110 kg patient walks ten steps with 60 and `b` = 7, the landing correction off, foot damping 20, foot-force gain 3e-4, toe-off 0.06 rad (a setting found by search for that patient; docs/controller.md, "Other patients"). |
//! | `com_admittance_damping` (`b`) | 10 1/s | Damping of the reference CoM velocity about `x*'`. 7 and 15 land the ten steps but fall at the end. |
//! | `desired_cop_filter_s` | 0.02 s | Filter of `u_d` in the admittance term. `u_d` jumps by up to 16 cm at a lift-off; unfiltered, `A (u_m - u_d)` asked 8.6 m/s^2 of the reference CoM. With the other defaults 0.03 s walks too, 0.04 s falls in the second step. |
//! | `foot_force_gain_m_per_n_s`, `foot_force_leak_s`, `foot_height_limit_m` | 2e-4 m/(N s), 0.5 s, 0.03 m | Foot-force difference control in double support: the soles' height targets part so that the measured `f_l - f_r` follows the split that puts the CoP at `u_d`. It is what unloads the rear foot before a lift-off (300-600 N left on it without). 1.5e-4 walks too; 3e-4 lands the ten steps and falls standing. Above about 5e-4 the loop (the legs are of the order of 1e7 N/m stiff vertically) bounces the landed sole at 20 Hz. |
//! | `foot_force_gain_landing_m_per_n_s` | 0 | The gain at the start of a double support after a step; it rises linearly to `foot_force_gain_m_per_n_s` at the lift-off. With the full gain from the touchdown the landed sole bounced (0 / 2 kN / 0); with the ramp the ten steps walk, with a constant gain they land but the walk falls at the end. |
//! | `final_com_drop_m` | 0.02 m | The reference CoM height lowered over the final transfer to rest (linearly) and kept lowered while standing after the walk. The transfer carries the CoM over the front sole and back: without it both knees met their limit rows, which left the pelvis orientation (level 2) no direction, the pelvis turned in yaw while standing, and the nominal walk fell 3.1 s after its end. 0.015 and 0.025 m stand too (nine walks: 60-90 %, TR at 80-90 %, the 1.55 m patient), 0.03 m stands with the ankles on their rows. |
//! | `toe_off_rad`, `toe_off_s` | 0.05 rad, 0.2 s | The rear sole turns heel up about its toe before a step. Without it the reference model's rear knee sat on its limit row and the CoM task turned the pelvis instead. The walk is sensitive to it: 0.04 and 0.06 rad walk, 0.03 and 0.08 rad fall in the second step (0.1 rad with the other defaults: the rear sole stands on its toe edge, where it pivots in yaw). |
//! | `swing_start_blend` | 0.3 | Fraction of the swing path over which the swing leg's offset from `P(0)` at lift-off fades out (smoothstep in `sigma`). It removes the lift-off yank: the swing hip abduction pushed with 330 N m, and the support hip saturated at 350 N m. 0.2 and 0.4 walk too. |
//! | `foot_damping` | 30 rad/(s m) (leak 0.3 s, limit 0.05 rad) | Foot damping control of the support sole in single support ([`FootDamping`]): the ankle targets turn so that the measured CoP follows `u_d`; it follows to 1 cm, where it lagged by 3-5 cm, and the sole stays flat. 20 and 45 walk too. One forward kinematics a tick. |
//! | `landing_search_m_s`, `landing_load_n`, `landing_depth_m` | 0.05 m/s, 200 N, 0.03 m | After a touchdown, the landed sole's double-support target sinks at this rate while the sole carries less than the load, at most the depth below the ground. It lets a foot that is in the air at the controller's touchdown take its weight. 0.3 m/s slams it (9 kN peaks); 0.03 and 0.1 m/s walk, 0.2 m/s falls. |
//! | `touchdown_force_n`, `touchdown_min_fraction` | 300 N, 0.85 | Measured touchdown ([`Controller::touch_down`]): once the swing sole carries this force past this fraction of the path, the swing leg is released and the stack holds both soles, while the LIP reference runs its single support to the end. At the nominal rate it does not fire; in slowed steps the end of the path skims the ground for longer and the sole lands early: at 60 % the walk falls after four landings without it, walks ten with it. |
//! | `estimator_contact_n` | 0 N (off) | The estimator rests only on soles carrying this force: a sole the phase puts down but that hovers (it moves) is dropped while the other carries load. Without it, the toe-off at the start of a double support left the estimator on a landed sole still in the air, and the estimated DCM jumped by 18 cm. |
//! | `yaw_hold` | [`YawHold::Always`] | A pelvis-yaw row at level 2 in every phase. At 80 %, without one the walk falls after five landings, with one in single support only after seven. |
//! | `anchor_at_handover`, `handover_share` | on, 0.6 | After a touchdown the estimator rests on the rear sole until the landed one carries this share of the weight, then anchors the landed one where it is. A landed sole slides 4-5 mm after a slowed step's touchdown: off, the estimate lags 3.3 cm after ten steps at 80 % and the final transfer falls. |
//! | `drive_swing_on_path`, `read_from_fraction` | on, 0.15 | Only when Eq. (5) is read: the swing leg's drive targets are Eq. (3)'s own `(P(sigma*), sigma_dot* T(sigma*))`, and over the first 15 % of the path the previous single support's pace is held (the leg is still leaving the ground). Off and 0, the full-body patient who alternates slow and nominal steps walks 3 steps instead of 10. |
//! | `read_swing_inertia`, `swing_inertia_filter_s`, `swing_armature_kg_m2` | off, 3 ms, 0.08 kg m^2 | Only when Eq. (5) is read: the reading also takes off the torque that moves the swing leg's mass with the robot (Newton-Euler on the leg's bodies, floating base from the estimate, rates of momentum filtered over 3 ms, the drives' armature), the part of the drives' PD their effort limit clips, and half a tick more of the set point's advance; the weight is taken at the measured posture. A leg nobody pushes then reads the schedule's rate (RMS 4 %, against 38 % and a 16 % bias by Eq. 5 alone). It needs `ControllerParams::reading_filter_s` (50 ms): without that virtual inertia the reading of a stiff patient oscillates. Off by default: with it as many patient walks stand (4 of 18 against 3), not the same ones (docs/controller.md, "Reading the patient"). One forward kinematics a tick. |
//! | `landing_correction` | [`LandingCorrectionGains`] | The swing leg's targets corrected onto the footstep ([`LandingCorrection`]): the nominal walk lands within 0.2-0.8 cm, 0.7-1.8 cm without. |
//! | `wbc` | [`WbcGains`] with `damping` 0.01 and `joint_limit_margin_rad` 0.015 | Task gains of the stacks (see [`crate::wbc`]). Strict (1e-6, no limits): the reference model's rear knee passed 0 rad at the end of the launch and its targets diverged. The committed gait has its rear ankle 0.023 rad from its limit in double support, so 0.03 rad rows were active there and took away the direction the pelvis roll needed (the reference pelvis left the launch rolled 0.1 rad). 0.01 walks too; 0.02 falls after eight landings. |
//!
//! The DCM admittance (Eq. 7), the guide's gains and the planner are the
//! controller's ([`crate::controller::ControllerParams`]).

mod damping;
mod inertia;
mod landing;
mod posture;
#[cfg(test)]
mod tests;

pub use damping::{FootDamping, FootDampingGains};
pub use landing::{LandingCorrection, LandingCorrectionGains};
pub use posture::{PostureError, PostureSchedule, MAX_POSTURE_SAMPLES};

use inertia::SwingMomentum;

use core::fmt;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::balance::{
    reference_base_on, BalanceError, BalanceMeasurement, Contact, EstimatorError,
    FloatingBaseEstimate, FloatingBaseEstimator, ReferenceBase, MIN_COM_HEIGHT_M,
};
use crate::controller::{Commands, Controller, Sensors, Telemetry};
use crate::gait::PhaseKind;
use crate::kinematics::{
    mirror_configuration, mirror_leg, FootLoad, Kinematics, Model, Side, JOINT_COUNT, LEG_JOINTS,
};
use crate::wbc::{
    BalanceReference, DoubleSupportStack, FootReference, SingleSupportStack, Stack, StackOfTasks,
    WbcError, WbcGains, WbcInput, WbcOutput,
};

/// Gains of [`WholeBodyWalk`] (see the module table).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "settings",
    derive(serde::Serialize, serde::Deserialize, schemars::JsonSchema),
    serde(deny_unknown_fields)
)]
pub struct WalkGains {
    /// CoM admittance `A` (1/s^2).
    pub com_admittance_gain: f64,
    /// Damping `b` (1/s) of the reference CoM velocity about `x*'`.
    pub com_admittance_damping: f64,
    /// Time constant (s) of the first-order filter on `u_d` in the
    /// admittance term (0: none): `u_d` jumps at every phase change
    /// (the reference CoP moves to the next support at once), the measured
    /// CoP cannot.
    pub desired_cop_filter_s: f64,
    /// Foot-force difference control in double support (Caron et al.
    /// 2019): the rate (m/s per N) at which the soles' height targets part
    /// when the measured `f_left - f_right` differs from the one that puts
    /// the CoP at `u_d` (0: off).
    pub foot_force_gain_m_per_n_s: f64,
    /// Time constant (s) with which that height difference returns to zero.
    pub foot_force_leak_s: f64,
    /// Foot-force difference gain at the start of a double support after a
    /// step (m/(N s)); it rises linearly to `foot_force_gain_m_per_n_s` at
    /// the lift-off. Gentle while the landed sole takes the weight, strong
    /// while the rear one gives it up. Equal to `foot_force_gain_m_per_n_s`
    /// for a constant gain; the launch's double support uses the full gain.
    pub foot_force_gain_landing_m_per_n_s: f64,
    /// Bound of the height difference (m).
    pub foot_height_limit_m: f64,
    /// How far (m) the reference CoM height is lowered over the final
    /// transfer to rest (linearly in its phase fraction), and kept lowered
    /// while standing after the walk (0: off).
    pub final_com_drop_m: f64,
    /// Toe-off: at the end of a double support followed by a step, the
    /// rear sole's target turns about its toe edge, heel up, to this pitch
    /// (rad; 0: off). The rear leg of the committed gait is straight to
    /// 0.055 rad of knee at lift-off; flat, the reference model's rear
    /// knee met its limit and the CoM task then turned the pelvis instead.
    pub toe_off_rad: f64,
    /// Duration of the toe-off, ending with the double support (s).
    pub toe_off_s: f64,
    /// Fraction of the swing path (0: off) over which the swing leg's
    /// offset from `P(0)` at lift-off fades out: the swing starts where
    /// the double support left the leg instead of jumping to `P(0)`.
    pub swing_start_blend: f64,
    /// Foot damping control of the support sole in single support (see
    /// [`FootDamping`]; off by default).
    pub foot_damping: FootDampingGains,
    /// Landing search: after a touchdown, the landed sole's target sinks
    /// at this rate (m/s; 0: off) while its measured force is below
    /// `landing_load_n`, at most `landing_depth_m` below the ground.
    pub landing_search_m_s: f64,
    /// Force (N) at which the landed sole counts as carrying load.
    pub landing_load_n: f64,
    /// Deepest target of the landing search below the ground (m).
    pub landing_depth_m: f64,
    /// Measured touchdown: the swing leg is released when its sole carries
    /// more than this force (N; 0: off, the path's end alone lands it)
    /// once `sigma` has passed [`Self::touchdown_min_fraction`] of the
    /// path (see [`Controller::touch_down`]).
    pub touchdown_force_n: f64,
    /// Fraction of the swing path before which a swing-sole force is not a
    /// touchdown (a scuff at lift-off).
    pub touchdown_min_fraction: f64,
    /// The estimator rests only on soles that carry at least this force
    /// (N; 0: on the soles the phase says, loaded or not), see
    /// [`WholeBodyWalk::step`].
    pub estimator_contact_n: f64,
    /// Which phases hold the pelvis heading with a yaw row at level 2 of
    /// the stacks (Appendix A lists roll and pitch only).
    pub yaw_hold: YawHold,
    /// After a touchdown the estimator rests on the sole that carried the
    /// step (turned about its toe as it rises on it) until the landed sole
    /// carries [`Self::handover_share`] of the weight or the rear one lifts
    /// off; the landed sole is then anchored again where the kinematics
    /// put it, and carries the estimate. On rapier a landed sole slides 4-5
    /// mm forward in the 0.25 s after the touchdown of a slowed step;
    /// anchored at the touchdown, the estimate drifted that much back each
    /// step. Off: the estimate rests on the landed sole from the
    /// touchdown.
    pub anchor_at_handover: bool,
    /// Share of the measured weight (0.5 to 1) on the landed sole at which
    /// it takes the estimate over from the rear one.
    pub handover_share: f64,
    /// When Eq. (5) is read (the rate is not injected), the swing leg's
    /// drive targets are Eq. (3)'s own `(P(sigma*), sigma_dot* T(sigma*))`
    /// (with the lift-off blend and the landing correction) instead of the
    /// stack's second-order tracking of them: the drive then pushes along
    /// the path only as Eq. (4) allows, and the leg is free along it.
    pub drive_swing_on_path: bool,
    /// Fraction of the swing path before which Eq. (5) is not read: the
    /// rate planned at the end of the previous single support (the
    /// patient's last pace; nominal before the first step) is held. Over
    /// the first 10 % of the path the swing sole leaves the ground and the
    /// lift-off blend fades, and the reading sat on its bounds (0.3 or 2).
    pub read_from_fraction: f64,
    /// When Eq. (5) is read, the torque that moves the swing leg's mass
    /// with the robot (Newton-Euler on its bodies with the floating base,
    /// `walking::inertia`) and the part of the drives' PD their effort
    /// clips are taken off the guide's resistance before it is read as the
    /// patient's effort, as the leg's weight is.
    pub read_swing_inertia: bool,
    /// Time constant (s) of the filter on that torque.
    pub swing_inertia_filter_s: f64,
    /// The drives' armature (kg m^2, rotor inertia reflected on each
    /// joint) added to `M_leg`: the URDF does not carry it.
    pub swing_armature_kg_m2: f64,
    /// Landing correction of the swing leg onto the footstep
    /// ([`LandingCorrection`]).
    pub landing_correction: LandingCorrectionGains,
    /// Stack-of-tasks gains.
    pub wbc: WbcGains,
}

/// Which phases of the walk hold the pelvis heading ([`WalkGains::yaw_hold`]).
///
/// Appendix A's stacks control the pelvis roll and pitch; its yaw is left
/// to the posture level. On the rapier plant that yaw drifts: the CoM task
/// turns the pelvis when a joint-limit row takes a direction away, and the
/// robot then spins about a rear sole standing on its toe edge (0.15-0.3
/// rad by the end of a double support).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(
    feature = "settings",
    derive(serde::Serialize, serde::Deserialize, schemars::JsonSchema),
    serde(rename_all = "snake_case")
)]
pub enum YawHold {
    /// Appendix A as written: no yaw row.
    Never,
    /// A yaw row in single support only.
    SingleSupport,
    /// A yaw row in every phase.
    Always,
}

impl Default for WalkGains {
    fn default() -> Self {
        Self {
            com_admittance_gain: 70.0,
            com_admittance_damping: 10.0,
            desired_cop_filter_s: 0.02,
            foot_force_gain_m_per_n_s: 2e-4,
            foot_force_leak_s: 0.5,
            foot_force_gain_landing_m_per_n_s: 0.0,
            foot_height_limit_m: 0.03,
            final_com_drop_m: 0.02,
            toe_off_rad: 0.05,
            toe_off_s: 0.2,
            swing_start_blend: 0.3,
            foot_damping: FootDampingGains {
                gain_rad_per_m_s: 30.0,
                ..FootDampingGains::default()
            },
            landing_search_m_s: 0.05,
            landing_load_n: 200.0,
            landing_depth_m: 0.03,
            touchdown_force_n: 300.0,
            touchdown_min_fraction: 0.85,
            estimator_contact_n: 0.0,
            yaw_hold: YawHold::Always,
            anchor_at_handover: true,
            drive_swing_on_path: true,
            read_from_fraction: 0.15,
            read_swing_inertia: false,
            swing_inertia_filter_s: 0.003,
            swing_armature_kg_m2: 0.08,
            handover_share: 0.6,
            landing_correction: LandingCorrectionGains::default(),
            wbc: WbcGains {
                damping: 0.01,
                joint_limit_margin_rad: 0.015,
                ..WbcGains::default()
            },
        }
    }
}

/// Why a tick (or the start) of the walk failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WalkError {
    /// [`WholeBodyWalk::step`] before a successful start.
    NotStarted,
    /// A gain is not finite or negative.
    InvalidGains,
    /// The time step is not finite or not > 0.
    InvalidTimeStep,
    /// The initial CoM is below [`MIN_COM_HEIGHT_M`] above the ground.
    InvalidComHeight,
    /// The estimator refused the measurement.
    Estimator(EstimatorError),
    /// The reference model could not be closed on the anchors.
    ReferenceModel(BalanceError),
    /// The stack of tasks failed.
    Wbc(WbcError),
    /// The new targets left what a joint can do: a rate above
    /// [`MAX_TARGET_RATE_RAD_S`] or an angle more than
    /// [`MAX_TARGET_OVERSHOOT_RAD`] beyond its range (the stack of tasks
    /// has diverged; the last good targets are held).
    Diverged {
        /// The first joint out of bounds.
        joint: usize,
    },
}

/// Largest joint target rate the walk emits (rad/s). The device's fastest
/// joint is rated 5.2 rad/s; the nominal swing peaks near 4.
pub const MAX_TARGET_RATE_RAD_S: f64 = 20.0;
/// Largest excursion of a joint target beyond the joint's range (rad).
pub const MAX_TARGET_OVERSHOOT_RAD: f64 = 0.5;

/// The first joint whose target `(q, qd)` is out of the bounds above, if
/// any (non-finite values are out of bounds).
pub fn diverged_joint(
    model: &Model,
    q: &[f64; JOINT_COUNT],
    qd: &[f64; JOINT_COUNT],
) -> Option<usize> {
    let (lo, hi) = model.limits_rad();
    (0..JOINT_COUNT).find(|&j| {
        let (Some(q), Some(qd), Some(l), Some(h)) = (q.get(j), qd.get(j), lo.get(j), hi.get(j))
        else {
            return true;
        };
        let inside = *q >= l - MAX_TARGET_OVERSHOOT_RAD && *q <= h + MAX_TARGET_OVERSHOOT_RAD;
        !(inside && qd.abs() <= MAX_TARGET_RATE_RAD_S)
    })
}

impl fmt::Display for WalkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotStarted => write!(f, "walk not started"),
            Self::InvalidGains => write!(f, "walk gains must be finite and >= 0"),
            Self::InvalidTimeStep => write!(f, "time step must be finite and > 0"),
            Self::InvalidComHeight => write!(f, "initial CoM too low"),
            Self::Estimator(e) => write!(f, "{e}"),
            Self::ReferenceModel(e) => write!(f, "reference model: {e}"),
            Self::Wbc(e) => write!(f, "stack of tasks: {e}"),
            Self::Diverged { joint } => write!(
                f,
                "joint {joint}'s target left its bounds: the stack of tasks diverged"
            ),
        }
    }
}

impl core::error::Error for WalkError {}

/// What one tick produces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WalkOutput {
    /// Joint position targets `q*` (rad); on the swing leg, tracking
    /// `P(sigma*)`.
    pub joint_position_target_rad: [f64; JOINT_COUNT],
    /// Joint velocity targets `q*'` (rad/s); on the swing leg, tracking
    /// `sigma_dot* T(sigma*)`.
    pub joint_velocity_target_rad_s: [f64; JOINT_COUNT],
    /// Feed-forward joint torques (N m): the static torques of the
    /// reference model with the weight on the support foot at `u_d` (single
    /// support) or shared by the feet (double support).
    pub feedforward_nm: [f64; JOINT_COUNT],
    /// The leg under the Virtual Guide this tick (track it with the
    /// guide's gains), if any.
    pub swing: Option<Side>,
    /// The controller's record of the tick.
    pub telemetry: Telemetry,
    /// The estimate of the tick, if the estimator accepted it.
    pub estimate: Option<FloatingBaseEstimate>,
    /// The CoP handed to the stack's LIP row (m, world).
    pub sot_cop_m: [f64; 2],
    /// A touchdown at this tick: the foot and its sole origin where it
    /// landed (m, world `x`, `y`, measured).
    pub landed: Option<(Side, [f64; 2])>,
    /// At a touchdown, the landed sole origin of the reference model before
    /// it is laid flat (m, world): how far the reference foot was from the
    /// ground and from the measured one.
    pub landed_reference_m: Option<[f64; 3]>,
    /// In single support, the predicted landing error of the swing sole
    /// (m, world `x`, `y`: footstep minus prediction, see
    /// [`LandingCorrection`]).
    pub landing_error_m: Option<[f64; 2]>,
    /// Why the tick held its targets, if it did.
    pub fault: Option<WalkError>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Latched {
    estimator: FloatingBaseEstimator,
    /// Anchors of the reference model (world).
    sot_anchor: [Isometry3<f64>; 2],
    ground_z_m: f64,
    com_height_m: f64,
    roll_pitch_rad: [f64; 2],
    /// Pelvis heading held by the stacks (rad).
    yaw_rad: f64,
    posture_rad: [f64; JOINT_COUNT],
}

/// The whole-body walk (see the module docs).
#[derive(Clone, Debug)]
pub struct WholeBodyWalk {
    gains: WalkGains,
    controller: Controller,
    sot: StackOfTasks,
    wbc_out: WbcOutput,
    latched: Option<Latched>,
    target_q_rad: [f64; JOINT_COUNT],
    target_qd_rad_s: [f64; JOINT_COUNT],
    commands: Commands,
    swing: Option<Side>,
    /// `u_d` through the filter of [`WalkGains::desired_cop_filter_s`].
    filtered_cop_m: Option<[f64; 2]>,
    /// Height of the left sole's target above the right one's in double
    /// support (m): foot-force difference control.
    foot_dz_m: f64,
    /// The nominal posture of the stacks' lowest level, if given (else the
    /// standing configuration).
    posture: Option<PostureSchedule>,
    /// The reference model's CoM of the last tick (m, world).
    reference_com_m: [f64; 3],
    /// The reference model's pelvis of the last tick (world).
    reference_pelvis: Isometry3<f64>,
    /// The foot rising on its toes at the last tick, if any.
    toe_off: Option<Side>,
    /// The swing leg's targets minus `P(0)` at lift-off (rad, the left
    /// leg's convention, see [`WalkGains::swing_start_blend`]).
    swing_offset_rad: [f64; LEG_JOINTS],
    /// The support ankle's damping offsets.
    foot_damping: FootDamping,
    /// Both soles' foot damping in double support (left, right).
    double_damping: [FootDamping; 2],
    /// The sole searching for the ground after its touchdown, and how far
    /// its target has sunk (m).
    landing: Option<(Side, f64)>,
    /// The swing leg's landing correction.
    landing_correction: LandingCorrection,
    /// In a double support after a touchdown, the sole the estimate rests
    /// on ([`WalkGains::anchor_at_handover`]).
    carrier: Option<Side>,
    /// The controller's inputs of the last tick.
    sensors: Sensors,
    /// The joint targets of the last output (rad, rad/s): what the drives
    /// track.
    drive_q_rad: [f64; JOINT_COUNT],
    drive_qd_rad_s: [f64; JOINT_COUNT],
    /// The rate planned at the last single-support tick (1 = nominal):
    /// what the next lift-off holds until Eq. (5) is read.
    pace_rate: f64,
    /// The swing leg's momentum and the torque accelerating it.
    swing_momentum: SwingMomentum,
}

/// The soles the robot stands on: the support one while the other swings
/// or rises on its toes, else both.
fn contact_of(swing: Option<Side>, toe_off: Option<Side>) -> Contact {
    match swing.or(toe_off) {
        Some(s) => Contact::Only(s.other()),
        None => Contact::Both,
    }
}

/// The soles of `planned` that the estimator may rest on: a sole of it
/// that carries less than `min_n` (N) while the other sole carries more is
/// replaced by the other (a foot the schedule says is down but that hovers
/// or bounces moves, and an estimate resting on it is wrong); `min_n` 0:
/// `planned` as it is.
fn loaded_contact(planned: Contact, force_n: &[f64; 2], min_n: f64) -> Contact {
    if !(min_n > 0.0) {
        return planned;
    }
    let loaded = |s: Side| force_n.get(s.index()).is_some_and(|f| *f >= min_n);
    match planned {
        Contact::Both => match (loaded(Side::Left), loaded(Side::Right)) {
            (false, true) => Contact::Only(Side::Right),
            (true, false) => Contact::Only(Side::Left),
            _ => Contact::Both,
        },
        Contact::Only(s) if !loaded(s) && loaded(s.other()) => Contact::Only(s.other()),
        c => c,
    }
}

/// The measured share of the weight on the left sole (0 to 1), if the
/// soles carry at least [`crate::balance::MIN_COP_FORCE_N`] together.
fn force_share(force_n: &[f64; 2]) -> Option<f64> {
    let [l, r] = *force_n;
    let (l, r) = (l.max(0.0), r.max(0.0));
    let total = l + r;
    (total >= crate::balance::MIN_COP_FORCE_N).then(|| l / total)
}

/// The share of the weight on the left sole (0 to 1) that puts the CoP at
/// `cop` (m, world): where `cop` projects on the segment between the sole
/// centres `left` and `right`.
fn left_share(left: &nalgebra::Point3<f64>, right: &nalgebra::Point3<f64>, cop: [f64; 2]) -> f64 {
    let d = Vector3::new(left.x - right.x, left.y - right.y, 0.0);
    let u = Vector3::new(cop[0] - right.x, cop[1] - right.y, 0.0);
    let n = d.norm_squared();
    if n > 1e-9 {
        (u.dot(&d) / n).clamp(0.0, 1.0)
    } else {
        0.5
    }
}

/// What the foot damping of one tick reads: the model, the measurement
/// and the estimate, the latched anchors, the swing leg, `u_d` (m, world)
/// and the time step (s).
struct SoleTick<'a> {
    model: &'a Model,
    m: &'a BalanceMeasurement,
    e: &'a FloatingBaseEstimate,
    l: &'a Latched,
    swing: Option<Side>,
    desired_cop: [f64; 2],
    dt_s: f64,
}

impl SoleTick<'_> {
    /// The measured kinematics (estimated pelvis, measured joints).
    fn kinematics(&self) -> Result<Kinematics, WalkError> {
        self.model
            .forward(&self.e.pelvis, &self.m.q_rad)
            .map_err(|k| WalkError::Estimator(EstimatorError::Kinematics(k)))
    }

    /// The measured CoP of the sole of `side` (m, world; NaN unknown).
    fn measured_cop(&self, side: Side) -> [f64; 2] {
        self.m
            .foot_cop_m
            .get(side.index())
            .copied()
            .unwrap_or([f64::NAN; 2])
    }
}

/// Where each sole's own CoP must be for the soles' combined CoP to be
/// `cop` (m, world `x`, `y`): the weight split by [`left_share`] between
/// the sole centres `left` and `right`, and both soles' CoPs moved by the
/// same offset from their centres (left, right; the split's share is the
/// first value).
fn cop_split(
    left: &nalgebra::Point3<f64>,
    right: &nalgebra::Point3<f64>,
    cop: [f64; 2],
) -> (f64, [[f64; 2]; 2]) {
    let share = left_share(left, right, cop);
    let dx = cop[0] - (share * left.x + (1.0 - share) * right.x);
    let dy = cop[1] - (share * left.y + (1.0 - share) * right.y);
    (
        share,
        [[left.x + dx, left.y + dy], [right.x + dx, right.y + dy]],
    )
}

/// How far the phase of `tel` has run, 0 to 1 (its elapsed time over its
/// elapsed plus remaining time; 1 for a phase of no length).
fn phase_fraction(tel: &Telemetry) -> f64 {
    let total = tel.phase_time_s + tel.duration_s;
    if total > 0.0 {
        (tel.phase_time_s / total).clamp(0.0, 1.0)
    } else {
        1.0
    }
}

/// The smoothstep `3 r^2 - 2 r^3` of `r` clipped to `[0, 1]`, and its
/// derivative in `r` (0 outside).
pub(crate) fn smoothstep(r: f64) -> [f64; 2] {
    if !(r > 0.0) {
        return [0.0, 0.0];
    }
    if r >= 1.0 {
        return [1.0, 0.0];
    }
    [r * r * (3.0 - 2.0 * r), 6.0 * r * (1.0 - r)]
}

/// The sole target `flat` turned heel up by `pitch` (rad) about its toe
/// edge `x = toe_x_m` (sole frame), turning at `rate` (rad/s).
fn on_toes(flat: &Isometry3<f64>, toe_x_m: f64, pitch: f64, rate: f64) -> FootReference {
    let toe = Vector3::new(toe_x_m, 0.0, 0.0);
    let turn = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), pitch);
    // Sole origin o' = toe - R(pitch) toe, in the sole frame.
    let local = Isometry3::from_parts(Translation3::from(toe - turn * toe), turn);
    let pose = flat * local;
    // Twist: angular rate about the sole's y axis through the toe.
    let axis = flat.rotation * Vector3::y();
    let w = axis * rate;
    let toe_world = flat * nalgebra::Point3::from(toe);
    let v = w.cross(&(pose.translation.vector - toe_world.coords));
    FootReference {
        pose,
        velocity: [v.x, v.y, v.z, w.x, w.y, w.z],
        acceleration: [0.0; 6],
    }
}

/// The pose of the sole of `side` anchored flat at `anchor` (world) but
/// turned heel up about its toe edge `x = toe_x_m` (sole frame) by the
/// pitch the IMU and the joints measure: the toe stays where the anchor
/// put it. `None` if the IMU quaternion or the kinematics are not
/// usable.
fn pivoted_on_toe(
    model: &Model,
    m: &BalanceMeasurement,
    anchor: &Isometry3<f64>,
    side: Side,
    toe_x_m: f64,
) -> Option<Isometry3<f64>> {
    let [w, x, y, z] = m.imu_quaternion_wxyz;
    let q = nalgebra::Quaternion::new(w, x, y, z);
    if !(q.norm() > 1e-6 && q.coords.iter().all(|c| c.is_finite())) {
        return None;
    }
    let pelvis =
        Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_quaternion(q));
    let kin = model.forward(&pelvis, &m.q_rad).ok()?;
    // Only the heel-up pitch relative to the anchor: the toe edge stays on
    // the ground along the anchor's `y`.
    let (_, pitch, _) = (anchor.rotation.inverse() * kin.foot_pose(side).rotation).euler_angles();
    let turn = anchor.rotation * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), pitch);
    let toe = Vector3::new(toe_x_m, 0.0, 0.0);
    let toe_world = anchor * nalgebra::Point3::from(toe);
    let origin = toe_world.coords - turn * toe;
    origin
        .iter()
        .all(|v| v.is_finite())
        .then(|| Isometry3::from_parts(Translation3::from(origin), turn))
}

/// `sole` laid flat on the ground `z = ground_z_m`, its heading kept.
fn flat(sole: &Isometry3<f64>, ground_z_m: f64) -> Isometry3<f64> {
    let x = sole.rotation * Vector3::x();
    let yaw = if x.x.abs() + x.y.abs() > 1e-9 {
        libm::atan2(x.y, x.x)
    } else {
        0.0
    };
    let t = sole.translation.vector;
    Isometry3::from_parts(
        Translation3::new(t.x, t.y, ground_z_m),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
    )
}

impl WholeBodyWalk {
    /// A walk of `controller`'s schedule with `gains`; the stack's targets
    /// start at `initial_targets_rad` (the posture the robot stands in).
    ///
    /// # Errors
    /// [`WalkError::InvalidGains`], or the stack's refusal of the targets.
    pub fn new(
        gains: WalkGains,
        controller: Controller,
        initial_targets_rad: [f64; JOINT_COUNT],
    ) -> Result<Self, WalkError> {
        let ok = [
            gains.com_admittance_gain,
            gains.com_admittance_damping,
            gains.toe_off_rad,
            gains.toe_off_s,
            gains.swing_start_blend,
            gains.desired_cop_filter_s,
            gains.foot_force_gain_m_per_n_s,
            gains.foot_force_leak_s,
            gains.foot_force_gain_landing_m_per_n_s,
            gains.foot_height_limit_m,
            gains.final_com_drop_m,
            gains.foot_damping.gain_rad_per_m_s,
            gains.foot_damping.double_support_gain_rad_per_m_s,
            gains.foot_damping.leak_s,
            gains.foot_damping.lift_off_leak_s,
            gains.foot_damping.limit_rad,
            gains.foot_damping.margin_m,
            gains.foot_damping.min_force_n,
            gains.landing_search_m_s,
            gains.landing_load_n,
            gains.landing_depth_m,
            gains.touchdown_force_n,
            gains.touchdown_min_fraction,
            gains.estimator_contact_n,
            gains.landing_correction.filter_s,
            gains.landing_correction.from_fraction,
            gains.landing_correction.damping,
            gains.landing_correction.limit_rad,
            gains.landing_correction.forward_share,
            gains.landing_correction.min_rate,
            gains.read_from_fraction,
            gains.swing_inertia_filter_s,
            gains.swing_armature_kg_m2,
        ]
        .iter()
        .all(|g| g.is_finite() && *g >= 0.0)
            && (0.5..=1.0).contains(&gains.handover_share);
        if !ok {
            return Err(WalkError::InvalidGains);
        }
        let sot = StackOfTasks::new(gains.wbc, &initial_targets_rad, &[0.0; JOINT_COUNT])
            .map_err(WalkError::Wbc)?;
        Ok(Self {
            gains,
            controller,
            sot,
            wbc_out: WbcOutput::default(),
            latched: None,
            target_q_rad: initial_targets_rad,
            target_qd_rad_s: [0.0; JOINT_COUNT],
            commands: Commands::default(),
            swing: None,
            filtered_cop_m: None,
            foot_dz_m: 0.0,
            posture: None,
            reference_com_m: [0.0; 3],
            reference_pelvis: Isometry3::identity(),
            toe_off: None,
            swing_offset_rad: [0.0; LEG_JOINTS],
            foot_damping: FootDamping::default(),
            double_damping: [FootDamping::default(); 2],
            landing: None,
            landing_correction: LandingCorrection::default(),
            carrier: None,
            drive_q_rad: initial_targets_rad,
            drive_qd_rad_s: [0.0; JOINT_COUNT],
            pace_rate: 1.0,
            swing_momentum: SwingMomentum::default(),
            sensors: Sensors::default(),
        })
    }

    /// Makes the stacks' posture level follow the nominal gait's joint
    /// trajectories (see [`PostureSchedule`]).
    pub fn with_posture(mut self, posture: PostureSchedule) -> Self {
        self.posture = Some(posture);
        self
    }

    /// The controller (schedule, path, telemetry).
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The controller's inputs of the last tick.
    pub fn sensors(&self) -> &Sensors {
        &self.sensors
    }

    /// The controller's outputs of the last tick.
    pub fn commands(&self) -> &Commands {
        &self.commands
    }

    /// The gains.
    pub fn gains(&self) -> &WalkGains {
        &self.gains
    }

    /// Whether the walk has started.
    pub fn is_started(&self) -> bool {
        self.latched.is_some()
    }

    /// Whether the schedule is over (the robot then stands).
    pub fn is_done(&self) -> bool {
        self.controller.is_done()
    }

    /// The estimator's anchors (left, right; world).
    pub fn anchor(&self) -> Option<&[Isometry3<f64>; 2]> {
        self.latched.as_ref().map(|l| l.estimator.anchor())
    }

    /// The reference model's CoM of the last tick (m, world).
    pub fn reference_com_m(&self) -> [f64; 3] {
        self.reference_com_m
    }

    /// The reference model's pelvis of the last tick (world).
    pub fn reference_pelvis(&self) -> &Isometry3<f64> {
        &self.reference_pelvis
    }

    /// The soles' height difference of the foot-force difference control
    /// (left minus right, m; 0 in single support).
    pub fn foot_height_difference_m(&self) -> f64 {
        self.foot_dz_m
    }

    /// The stack's last output.
    pub fn wbc_output(&self) -> &WbcOutput {
        &self.wbc_out
    }

    /// Latches the anchors from a first measurement, standing with both
    /// feet flat on the ground `z = ground_z_m` (see the module docs).
    ///
    /// # Errors
    /// A refused measurement, a CoM too low, or a reference model that
    /// cannot be closed; the walk then stays unstarted.
    pub fn start(
        &mut self,
        model: &Model,
        m: &BalanceMeasurement,
        ground_z_m: f64,
    ) -> Result<(), WalkError> {
        self.latched = None;
        let probe = FloatingBaseEstimator::anchored(model, m, [0.0; 2], ground_z_m)
            .map_err(WalkError::Estimator)?;
        let feet = self.controller.schedule().footsteps();
        let mean = |k: usize| {
            let l = feet
                .first()
                .map_or(0.0, |f| f.get(k).copied().unwrap_or(0.0));
            let r = feet
                .get(1)
                .map_or(0.0, |f| f.get(k).copied().unwrap_or(0.0));
            0.5 * (l + r)
        };
        let [al, ar] = *probe.anchor();
        let shift = Vector3::new(
            mean(0) - 0.5 * (al.translation.x + ar.translation.x),
            mean(1) - 0.5 * (al.translation.y + ar.translation.y),
            0.0,
        );
        let moved = |a: Isometry3<f64>| {
            Isometry3::from_parts(Translation3::from(a.translation.vector + shift), a.rotation)
        };
        let anchor = [moved(al), moved(ar)];
        let estimator = FloatingBaseEstimator::from_soles(anchor).map_err(WalkError::Estimator)?;
        let omega = self.controller.cycle().omega;
        let e = estimator
            .estimate(model, m, omega)
            .map_err(WalkError::Estimator)?;
        if !(e.com_m[2] - ground_z_m).is_finite() || e.com_m[2] - ground_z_m < MIN_COM_HEIGHT_M {
            return Err(WalkError::InvalidComHeight);
        }
        let r = reference_base_on(
            model,
            &anchor,
            &self.target_q_rad,
            &self.target_qd_rad_s,
            Contact::Both,
        )
        .map_err(WalkError::ReferenceModel)?;
        let (roll, pitch, yaw) = r.pelvis.rotation.euler_angles();
        self.latched = Some(Latched {
            estimator,
            sot_anchor: anchor,
            ground_z_m,
            com_height_m: r.com_m[2],
            roll_pitch_rad: [roll, pitch],
            yaw_rad: yaw,
            posture_rad: self.target_q_rad,
        });
        self.swing = None;
        self.filtered_cop_m = None;
        self.foot_dz_m = 0.0;
        self.toe_off = None;
        self.carrier = None;
        self.drive_q_rad = self.target_q_rad;
        self.drive_qd_rad_s = [0.0; JOINT_COUNT];
        self.pace_rate = 1.0;
        self.swing_momentum = SwingMomentum::default();
        self.swing_offset_rad = [0.0; LEG_JOINTS];
        self.foot_damping = FootDamping::default();
        self.landing = None;
        Ok(())
    }

    /// One tick of `dt_s` (s) on the measurement `m`; `injected_rate`
    /// replaces Eq. (5) when finite (the seed's protocol), NaN reads the
    /// patient through Eq. (5). Never fails: see [`WalkOutput::fault`].
    pub fn step(
        &mut self,
        model: &Model,
        m: &BalanceMeasurement,
        injected_rate: f64,
        dt_s: f64,
    ) -> WalkOutput {
        let mut out = WalkOutput {
            joint_position_target_rad: self.target_q_rad,
            joint_velocity_target_rad_s: [0.0; JOINT_COUNT],
            feedforward_nm: [0.0; JOINT_COUNT],
            swing: self.swing,
            telemetry: *self.controller.telemetry(),
            estimate: None,
            sot_cop_m: [0.0; 2],
            landed: None,
            landed_reference_m: None,
            landing_error_m: None,
            fault: None,
        };
        if let Err(e) = self.try_step(model, m, injected_rate, dt_s, &mut out) {
            out.joint_position_target_rad = self.target_q_rad;
            out.joint_velocity_target_rad_s = [0.0; JOINT_COUNT];
            out.fault = Some(e);
        }
        self.drive_q_rad = out.joint_position_target_rad;
        self.drive_qd_rad_s = out.joint_velocity_target_rad_s;
        out
    }

    fn try_step(
        &mut self,
        model: &Model,
        m: &BalanceMeasurement,
        injected_rate: f64,
        dt_s: f64,
        out: &mut WalkOutput,
    ) -> Result<(), WalkError> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(WalkError::InvalidTimeStep);
        }
        let Some(mut l) = self.latched else {
            return Err(WalkError::NotStarted);
        };
        let omega = self.controller.cycle().omega;
        let planned = match self.carrier {
            Some(c) if self.swing.is_none() => Contact::Only(c),
            _ => contact_of(self.swing, self.toe_off),
        };
        let contact = loaded_contact(planned, &m.foot_force_n, self.gains.estimator_contact_n);
        // The rear sole carries the estimate while it rises on its toe.
        let mut estimator = l.estimator;
        let rising = self
            .carrier
            .filter(|rear| contact == Contact::Only(*rear) && self.toe_off == Some(*rear));
        let toe_x = self.controller.cycle().params.foot.max[0];
        if let Some((rear, pivoted)) = rising.and_then(|rear| {
            let anchor = l.estimator.anchor().get(rear.index())?;
            Some((rear, pivoted_on_toe(model, m, anchor, rear, toe_x)?))
        }) {
            estimator
                .set_anchor(rear, pivoted)
                .map_err(WalkError::Estimator)?;
        }
        let e = estimator
            .estimate_on(model, m, omega, contact)
            .map_err(WalkError::Estimator)?;
        out.estimate = Some(e);
        // Handover: the landed sole, settled and loaded, carries the
        // estimate from here, anchored where the kinematics put it.
        if let (Some(c), None) = (self.carrier, self.swing) {
            let landed = c.other();
            let share = force_share(&m.foot_force_n).map(|left| match landed {
                Side::Left => left,
                Side::Right => 1.0 - left,
            });
            if share.is_some_and(|s| s >= self.gains.handover_share) {
                self.reanchor(model, m, &e, &mut l, landed)?;
                self.latched = Some(l);
                self.carrier = None;
            }
        }
        // Eq. (5) reads the swing leg only when the rate is not injected,
        // and only past the lift-off: before, the pace of the previous single
        // support is held. In double support the next tick may be the
        // lift-off, so the pace is passed too (the controller reads a rate
        // in single support only).
        let last = self.controller.telemetry();
        if self.swing.is_some() && last.planned_rate > 0.0 {
            self.pace_rate = last.planned_rate;
        }
        // The leg's momentum is followed from the lift-off when the patient
        // is read, so that its filter has settled when the reading starts.
        let reading = !injected_rate.is_finite() && self.gains.read_swing_inertia;
        let lifting = self.swing.is_none()
            || (last.path_length > 0.0
                && last.sigma < self.gains.read_from_fraction * last.path_length);
        let injected_rate = if !injected_rate.is_finite() && lifting {
            self.pace_rate
        } else {
            injected_rate
        };
        let twist: [f64; 6] = core::array::from_fn(|i| e.nu.get(i).copied().unwrap_or(0.0));
        self.swing_momentum.update(
            model,
            self.swing.filter(|_| reading),
            &e.pelvis,
            &twist,
            &m.q_rad,
            &m.qd_rad_s,
            self.controller.params().dt_s,
            self.gains.swing_inertia_filter_s,
            self.gains.swing_armature_kg_m2,
        );
        let (q, q_dot) = if injected_rate.is_finite() {
            (m.q_rad, m.qd_rad_s)
        } else {
            self.swing_leg_on_its_path(model, m)
        };
        let sensors = Sensors {
            q,
            q_dot,
            com: [e.com_m[0], e.com_m[1]],
            com_velocity: [e.com_velocity_m_s[0], e.com_velocity_m_s[1]],
            cop: e.cop_m.unwrap_or([f64::NAN; 2]),
            injected_rate,
        };
        self.sensors = sensors;
        if self.touched_down_early(m) {
            self.controller.touch_down();
        }
        self.controller.tick(&sensors, &mut self.commands);
        let tel = *self.controller.telemetry();
        out.telemetry = tel;
        let swing = self.commands.swing;
        out.swing = swing;

        // Touchdown: the foot that swung lands where it is.
        if let Some(landed) = self.swing.filter(|s| swing != Some(*s)) {
            let sole = self.reanchor(model, m, &e, &mut l, landed)?;
            let r = self.reference(model, &l, contact_of(self.swing, None))?;
            let reference = model
                .forward(&r.pelvis, &self.target_q_rad)
                .map_err(|k| WalkError::Wbc(WbcError::Kinematics(k)))?;
            let t = reference.foot_pose(landed).translation;
            out.landed_reference_m = Some([t.x, t.y, t.z]);
            if let Some(a) = l.sot_anchor.get_mut(landed.index()) {
                *a = flat(reference.foot_pose(landed), l.ground_z_m);
            }
            out.landed = Some((landed, [sole.translation.x, sole.translation.y]));
            self.carrier = self.gains.anchor_at_handover.then_some(landed.other());
            self.landing = (self.gains.landing_search_m_s > 0.0).then_some((landed, 0.0));
        }
        // The phase and the anchors are the plant's facts: kept even if the
        // stack fails below (a landing is counted once).
        self.latched = Some(l);
        let lifted_off = swing.is_some() && self.swing != swing;
        if let Some(lifting) = swing.filter(|_| lifted_off) {
            // Lifting off before the handover: the landed sole takes the
            // estimate now.
            if self.carrier.take() == Some(lifting) {
                self.reanchor(model, m, &e, &mut l, lifting.other())?;
                self.latched = Some(l);
            }
        }
        self.swing = swing;

        let toe = self.toe_off_of(&tel);
        self.toe_off = toe.map(|t| t.0);
        let r = self.reference(model, &l, contact_of(swing, self.toe_off))?;
        self.reference_com_m = r.com_m;
        self.reference_pelvis = r.pelvis;
        // CoM: reference LIP plus the CoM admittance, as the LIP row's CoP.
        let x = tel.reference_state;
        let measured = e.cop_m.unwrap_or(tel.desired_cop);
        let g = self.gains;
        let w2 = omega * omega;
        let alpha = if g.desired_cop_filter_s > 0.0 {
            (dt_s / (g.desired_cop_filter_s + dt_s)).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let filtered = match self.filtered_cop_m {
            Some(f) => core::array::from_fn(|k| {
                let (fk, dk) = (
                    f.get(k).copied().unwrap_or(0.0),
                    tel.desired_cop.get(k).copied().unwrap_or(0.0),
                );
                fk + alpha * (dk - fk)
            }),
            None => tel.desired_cop,
        };
        self.filtered_cop_m = Some(filtered);
        let mut sot_cop = [0.0; 2];
        for (k, u) in sot_cop.iter_mut().enumerate() {
            let xs = x.get(k).copied().unwrap_or(0.0);
            let vs = x.get(k + 2).copied().unwrap_or(0.0);
            let us = tel.reference_cop.get(k).copied().unwrap_or(xs);
            let ud = filtered.get(k).copied().unwrap_or(us);
            let um = measured.get(k).copied().unwrap_or(ud);
            let c = r.com_m.get(k).copied().unwrap_or(0.0);
            let cd = r.com_velocity_m_s.get(k).copied().unwrap_or(0.0);
            let admittance = g.com_admittance_gain * (um - ud);
            let a = w2 * (xs - us) + admittance - g.com_admittance_damping * (cd - vs);
            *u = c - a / w2;
        }
        out.sot_cop_m = sot_cop;

        let path = self.controller.path();
        if let Some(s) = swing.filter(|_| lifted_off) {
            let o = s.index() * LEG_JOINTS;
            let leg: [f64; LEG_JOINTS] =
                core::array::from_fn(|j| self.target_q_rad.get(o + j).copied().unwrap_or(0.0));
            let leg = if s == Side::Right {
                mirror_leg(&leg)
            } else {
                leg
            };
            let p0 = path.point(0.0);
            self.swing_offset_rad = core::array::from_fn(|j| {
                leg.get(j).copied().unwrap_or(0.0) - p0.get(j).copied().unwrap_or(0.0)
            });
            self.landing_correction.reset();
        }
        // How far along its path the swing leg is, and the landing
        // correction's fade-in there with its rate in `sigma / L`.
        let fraction = if tel.path_length > 0.0 {
            tel.sigma / tel.path_length
        } else {
            1.0
        };
        let [weight, weight_rate] = g.landing_correction.weight(fraction);
        if tel.planned_rate < g.landing_correction.min_rate {
            self.landing_correction.reset();
        } else if let Some(s) = swing {
            let footstep = self.controller.schedule().footsteps().get(tel.step + 1);
            let support = s.other();
            let sole = l.estimator.anchor().get(support.index());
            if let (Some(footstep), Some(posture), Some(sole)) =
                (footstep, self.posture.as_ref(), sole)
            {
                self.landing_correction
                    .update(
                        model,
                        &g.landing_correction,
                        &m.q_rad,
                        &posture.single(support, fraction),
                        &posture.single(support, 1.0),
                        s,
                        weight,
                        sole,
                        *footstep,
                        dt_s,
                    )
                    .map_err(|k| WalkError::Estimator(EstimatorError::Kinematics(k)))?;
                out.landing_error_m = Some(self.landing_correction.error_m());
            }
        }
        let (swing_q, swing_qd) = match swing {
            Some(s) => {
                let p = path.point(tel.sigma);
                let t = path.tangent(tel.sigma);
                let span = g.swing_start_blend * tel.path_length;
                let (fade, fade_rate) = if span > 0.0 {
                    let [s, ds] = smoothstep(tel.sigma / span);
                    (1.0 - s, -ds / span * tel.planned_velocity)
                } else {
                    (0.0, 0.0)
                };
                let p: [f64; LEG_JOINTS] = core::array::from_fn(|j| {
                    p.get(j).copied().unwrap_or(0.0)
                        + fade * self.swing_offset_rad.get(j).copied().unwrap_or(0.0)
                });
                let v: [f64; LEG_JOINTS] = core::array::from_fn(|j| {
                    t.get(j).copied().unwrap_or(0.0) * tel.planned_velocity
                        + fade_rate * self.swing_offset_rad.get(j).copied().unwrap_or(0.0)
                });
                let (mut p, mut v) = if s == Side::Right {
                    (mirror_leg(&p), mirror_leg(&v))
                } else {
                    (p, v)
                };
                // The landing correction, faded in along the path.
                if tel.path_length > 0.0 {
                    let rate = weight_rate * tel.planned_velocity / tel.path_length;
                    let dq = self.landing_correction.delta_rad();
                    for ((pj, vj), d) in p.iter_mut().zip(v.iter_mut()).zip(dq.iter()) {
                        *pj += weight * d;
                        *vj += rate * d;
                    }
                }
                (p, v)
            }
            None => ([0.0; LEG_JOINTS], [0.0; LEG_JOINTS]),
        };
        let stack = match swing {
            Some(s) => {
                let support = s.other();
                let anchor = l
                    .sot_anchor
                    .get(support.index())
                    .copied()
                    .unwrap_or_else(Isometry3::identity);
                Stack::SingleSupport(SingleSupportStack {
                    support,
                    support_foot: FootReference::fixed(anchor),
                    swing_position_rad: swing_q,
                    swing_velocity_rad_s: swing_qd,
                    swing_acceleration_rad_s2: [0.0; LEG_JOINTS],
                })
            }
            None => {
                let [left, right] = l.sot_anchor;
                self.foot_dz_m = self.foot_height_difference(&l, m, tel.desired_cop, dt_s)?;
                let raised = |a: Isometry3<f64>, dz: f64| {
                    Isometry3::from_parts(
                        Translation3::from(a.translation.vector + Vector3::new(0.0, 0.0, dz)),
                        a.rotation,
                    )
                };
                let mut feet = [
                    FootReference::fixed(raised(left, 0.5 * self.foot_dz_m)),
                    FootReference::fixed(raised(right, -0.5 * self.foot_dz_m)),
                ];
                // Landing search: the landed sole sinks until it carries load.
                if let Some((side, depth)) = self.landing {
                    let load = m.foot_force_n.get(side.index()).copied().unwrap_or(0.0);
                    let depth = if load < g.landing_load_n {
                        (depth + g.landing_search_m_s * dt_s).min(g.landing_depth_m)
                    } else {
                        depth
                    };
                    self.landing = Some((side, depth));
                    if let Some(f) = feet.get_mut(side.index()) {
                        *f = FootReference::fixed(raised(f.pose, -depth));
                    }
                }
                if let Some((rear, pitch, rate)) = toe {
                    let toe_x = self.controller.cycle().params.foot.max[0];
                    if let Some(f) = feet.get_mut(rear.index()) {
                        *f = on_toes(&f.pose, toe_x, pitch, rate);
                    }
                }
                let [left, right] = feet;
                Stack::DoubleSupport(DoubleSupportStack { left, right })
            }
        };
        if swing.is_some() {
            self.foot_dz_m = 0.0;
            self.landing = None;
        }
        let input = WbcInput {
            pelvis: r.pelvis,
            q: self.target_q_rad,
            nu: r.nu,
            stack,
            balance: BalanceReference {
                desired_cop: sot_cop,
                omega,
                com_height_m: l.com_height_m - self.final_com_drop(&tel),
                com_height_velocity_m_s: 0.0,
                pelvis_roll_pitch_rad: l.roll_pitch_rad,
                pelvis_rate_rad_s: [0.0; 2],
                pelvis_yaw_rad: match g.yaw_hold {
                    YawHold::Always => Some(l.yaw_rad),
                    YawHold::SingleSupport => swing.is_some().then_some(l.yaw_rad),
                    YawHold::Never => None,
                },
                standing_configuration_rad: self.posture_target(&l, &tel),
            },
            dt_s,
        };
        self.sot
            .process(model, &input, &mut self.wbc_out)
            .map_err(WalkError::Wbc)?;
        let (q_new, qd_new) = (
            self.wbc_out.joint_position_target_rad,
            self.wbc_out.joint_velocity_target_rad_s,
        );
        if let Some(joint) = diverged_joint(model, &q_new, &qd_new) {
            // Back to the last good targets, at rest, for the next tick.
            self.sot
                .reset(&self.target_q_rad, &[0.0; JOINT_COUNT])
                .map_err(WalkError::Wbc)?;
            self.target_qd_rad_s = [0.0; JOINT_COUNT];
            return Err(WalkError::Diverged { joint });
        }
        self.target_q_rad = q_new;
        self.target_qd_rad_s = qd_new;
        out.joint_position_target_rad = self.target_q_rad;
        out.joint_velocity_target_rad_s = self.target_qd_rad_s;
        if let Some(s) = swing.filter(|_| g.drive_swing_on_path && !injected_rate.is_finite()) {
            // Eq. (3) itself on the swing leg.
            let o = s.first_joint();
            for j in 0..LEG_JOINTS {
                if let (Some(q), Some(qd), Some(p), Some(v)) = (
                    out.joint_position_target_rad.get_mut(o + j),
                    out.joint_velocity_target_rad_s.get_mut(o + j),
                    swing_q.get(j),
                    swing_qd.get(j),
                ) {
                    *q = *p;
                    *qd = *v;
                }
            }
        }
        let sole_tick = SoleTick {
            model,
            m,
            e: &e,
            l: &l,
            swing,
            desired_cop: tel.desired_cop,
            dt_s,
        };
        self.damp_support_sole(&sole_tick, out)?;
        Ok(())
    }

    /// Anchors the estimator's `side` sole flat where the estimate `e` and
    /// the joints put it (at a touchdown, and at the handover of
    /// [`WalkGains::anchor_at_handover`]), and returns that anchor.
    fn reanchor(
        &self,
        model: &Model,
        m: &BalanceMeasurement,
        e: &FloatingBaseEstimate,
        l: &mut Latched,
        side: Side,
    ) -> Result<Isometry3<f64>, WalkError> {
        let measured = model
            .forward(&e.pelvis, &m.q_rad)
            .map_err(|k| WalkError::Estimator(EstimatorError::Kinematics(k)))?;
        let sole = flat(measured.foot_pose(side), l.ground_z_m);
        l.estimator
            .set_anchor(side, sole)
            .map_err(WalkError::Estimator)?;
        Ok(sole)
    }

    /// The measured joints as Eq. (5) must read them. The drives track the
    /// stack's swing targets `(q*, q*')`, not `(P(sigma*), sigma_dot*
    /// T(sigma*))`: the stack pulls the leg onto the path (level 0 at
    /// `swing_kp`, `swing_kd`) and adds the fading lift-off offset of
    /// [`WalkGains::swing_start_blend`]. The swing leg is read less that
    /// difference (the previous tick's), so that Eq. (5) sees only what
    /// deflects the leg from its set point. Without this it read the
    /// offset (0.15-0.2 rad at a lift-off, through the guide's `Kp`) as the
    /// patient's push, and the patient-driven walk fell in its first step.
    ///
    /// The drives also hold the leg up: their PD sags by `tau_g / Kp` under
    /// the leg's weight (its static torques, [`Model::static_torques`]),
    /// which Eq. (5) would read as the patient holding the leg back. The
    /// sag is added back too.
    fn swing_leg_on_its_path(
        &self,
        model: &Model,
        m: &BalanceMeasurement,
    ) -> ([f64; JOINT_COUNT], [f64; JOINT_COUNT]) {
        let (mut q, mut q_dot) = (m.q_rad, m.qd_rad_s);
        let Some(s) = self.swing else {
            return (q, q_dot);
        };
        let dynamic = self.gains.read_swing_inertia;
        let dt = self.controller.params().dt_s;
        // The weight at the measured posture for the dynamic reading, at
        // the targets for Eq. (5) as it was tuned.
        let kin = if dynamic {
            let [w, x, y, z] = m.imu_quaternion_wxyz;
            let attitude = Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z)),
            );
            model.forward(&attitude, &m.q_rad)
        } else {
            model.forward(&self.reference_pelvis, &self.target_q_rad)
        };
        let weight = kin
            .map(|kin| model.static_torques(&kin, &[FootLoad::NONE; 2]))
            .ok()
            .filter(|t| t.iter().all(|x| x.is_finite()))
            .unwrap_or([0.0; JOINT_COUNT]);
        let (kp, kd) = (
            self.controller.params().guide.kp,
            self.controller.params().guide.kd,
        );
        let t = self.controller.telemetry();
        let path = self.controller.path();
        let (p, v) = (path.point(t.sigma), path.tangent(t.sigma));
        let v: [f64; LEG_JOINTS] =
            core::array::from_fn(|j| v.get(j).copied().unwrap_or(0.0) * t.planned_velocity);
        let (p, v) = if s == Side::Right {
            (mirror_leg(&p), mirror_leg(&v))
        } else {
            (p, v)
        };
        let inertia = self.swing_momentum.torque(s);
        let o = s.first_joint();
        for j in 0..LEG_JOINTS {
            let (Some(qj), Some(vj), Some(tq), Some(tv), Some(pj), Some(pv)) = (
                q.get_mut(o + j),
                q_dot.get_mut(o + j),
                self.drive_q_rad.get(o + j),
                self.drive_qd_rad_s.get(o + j),
                p.get(j),
                v.get(j),
            ) else {
                continue;
            };
            // What the drive gives: its PD clamped at the joint's effort.
            let k = kp.get(j).copied().unwrap_or(0.0);
            let d = kd.get(j).copied().unwrap_or(0.0);
            let pd = k * (tq - *qj) + d * (tv - *vj);
            let effort = model
                .joints()
                .get(o + j)
                .map_or(f64::INFINITY, |jm| jm.effort_nm);
            let clipped = if dynamic && effort > 0.0 {
                pd - pd.clamp(-effort, effort)
            } else {
                0.0
            };
            *qj -= tq - pj;
            *vj -= tv - pv;
            if dynamic {
                *qj -= 0.5 * dt * pv;
            }
            if k > 0.0 {
                *qj += clipped / k;
                *qj += weight.get(o + j).copied().unwrap_or(0.0) / k;
                *qj += inertia.get(j).copied().unwrap_or(0.0) / k;
            }
        }
        (q, q_dot)
    }

    /// Whether the swing sole has landed before the end of its path
    /// ([`WalkGains::touchdown_force_n`]).
    fn touched_down_early(&self, m: &BalanceMeasurement) -> bool {
        let g = &self.gains;
        let t = self.controller.telemetry();
        self.swing.is_some_and(|s| {
            g.touchdown_force_n > 0.0
                && t.phase == Some(PhaseKind::Single)
                && t.sigma >= g.touchdown_min_fraction * t.path_length
                && m.foot_force_n
                    .get(s.index())
                    .is_some_and(|f| *f > g.touchdown_force_n)
        })
    }

    /// Foot damping control ([`FootDamping`]) of the support sole in single
    /// support; in double support the offsets leak away on the last support.
    /// Then both soles' in double support ([`Self::damp_double_support`]).
    fn damp_support_sole(
        &mut self,
        t: &SoleTick<'_>,
        out: &mut WalkOutput,
    ) -> Result<(), WalkError> {
        self.damp_double_support(t, out)?;
        let g = self.gains.foot_damping;
        if !(g.gain_rad_per_m_s > 0.0) {
            return Ok(());
        }
        let loaded = t.swing.map(Side::other).filter(|s| {
            t.m.foot_force_n
                .get(s.index())
                .is_some_and(|f| *f > g.min_force_n)
        });
        match loaded {
            Some(s) => {
                let kin = t.kinematics()?;
                let d = self.inside_sole(t.l, s, t.desired_cop, g.margin_m);
                self.foot_damping
                    .update(&g, &kin, s, d, t.measured_cop(s), t.dt_s);
            }
            None => self.foot_damping.relax(&g, t.dt_s),
        }
        self.foot_damping.apply(&mut out.joint_position_target_rad);
        Ok(())
    }

    /// `point` (m, world `x`, `y`) clamped into the sole of `side` at its
    /// stack anchor, `margin_m` inside its edges.
    fn inside_sole(&self, l: &Latched, side: Side, point: [f64; 2], margin_m: f64) -> [f64; 2] {
        let anchor = l
            .sot_anchor
            .get(side.index())
            .copied()
            .unwrap_or_else(Isometry3::identity);
        let local = anchor.inverse_transform_point(&nalgebra::Point3::new(
            point[0],
            point[1],
            anchor.translation.z,
        ));
        // The right sole's rectangle is the left one's mirror.
        let foot = match side {
            Side::Left => self.controller.cycle().params.foot,
            Side::Right => self.controller.cycle().params.foot.mirrored(),
        };
        let sole = foot.shrunk(margin_m).unwrap_or(foot);
        let [x, y] = sole.clamp([local.x, local.y]);
        let d = anchor.transform_point(&nalgebra::Point3::new(x, y, 0.0));
        [d.x, d.y]
    }

    /// Foot damping of both soles in double support
    /// ([`FootDampingGains::double_support_gain_rad_per_m_s`]; see
    /// [`FootDamping`]): `u_d` split between the soles ([`cop_split`], the
    /// sole centres at their stack anchors), and each loaded sole's ankle
    /// targets turned so that its own measured CoP moves to its share. The
    /// sole rising on its toe turns about the roll axis only (its CoP
    /// stays on the toe edge, where the toe-off put it). Outside a double
    /// support with both soles loaded the offsets leak away, the single
    /// support's sole at [`FootDampingGains::lift_off_leak_s`].
    fn damp_double_support(
        &mut self,
        t: &SoleTick<'_>,
        out: &mut WalkOutput,
    ) -> Result<(), WalkError> {
        let g = self.gains.foot_damping;
        let gd = FootDampingGains {
            gain_rad_per_m_s: g.double_support_gain_rad_per_m_s,
            ..g
        };
        if !(gd.gain_rad_per_m_s > 0.0) {
            return Ok(());
        }
        let both = t.swing.is_none() && t.m.foot_force_n.iter().all(|f| *f > g.min_force_n);
        if both {
            let kin = t.kinematics()?;
            let c = self.controller.cycle().params.foot.centre();
            let centre = |side: Side| {
                let y = if side == Side::Left { c[1] } else { -c[1] };
                t.l.sot_anchor
                    .get(side.index())
                    .copied()
                    .unwrap_or_else(Isometry3::identity)
                    .transform_point(&nalgebra::Point3::new(c[0], y, 0.0))
            };
            let (_, shares) = cop_split(&centre(Side::Left), &centre(Side::Right), t.desired_cop);
            for (side, share) in [Side::Left, Side::Right].into_iter().zip(shares) {
                let target = self.inside_sole(t.l, side, share, g.margin_m);
                let measured = t.measured_cop(side);
                let target = if self.toe_off == Some(side) {
                    [measured[0], target[1]]
                } else {
                    target
                };
                if let Some(d) = self.double_damping.get_mut(side.index()) {
                    d.update(&gd, &kin, side, target, measured, t.dt_s);
                }
            }
        } else {
            let tel = self.controller.telemetry();
            let single_support =
                (tel.phase == Some(PhaseKind::Single)).then_some(tel.support.index());
            let on_support = FootDampingGains {
                leak_s: g.lift_off_leak_s,
                ..gd
            };
            for (k, d) in self.double_damping.iter_mut().enumerate() {
                let gains = if single_support == Some(k) {
                    &on_support
                } else {
                    &gd
                };
                d.relax(gains, t.dt_s);
            }
        }
        for d in &self.double_damping {
            d.apply(&mut out.joint_position_target_rad);
        }
        Ok(())
    }

    /// The double support's foot damping offsets (rad, flexion then
    /// inversion), left then right sole.
    pub fn double_support_damping_rad(&self) -> [[f64; 2]; 2] {
        self.double_damping.map(|d| d.offset_rad())
    }

    /// The toe-off of this tick: the rear foot, its pitch (rad) and pitch
    /// rate (rad/s), in the last [`WalkGains::toe_off_s`] of a double
    /// support that a step follows.
    fn toe_off_of(&self, tel: &Telemetry) -> Option<(Side, f64, f64)> {
        let g = self.gains;
        let stepping = matches!(
            tel.phase,
            Some(PhaseKind::Double) | Some(PhaseKind::InitialDouble)
        );
        if !(stepping && g.toe_off_rad > 0.0 && g.toe_off_s > 0.0) {
            return None;
        }
        let end = tel.phase_time_s + tel.duration_s;
        let r = ((tel.phase_time_s - (end - g.toe_off_s)) / g.toe_off_s).clamp(0.0, 1.0);
        if r <= 0.0 {
            return None;
        }
        let pitch = g.toe_off_rad * r * r * (3.0 - 2.0 * r);
        let rate = g.toe_off_rad * 6.0 * r * (1.0 - r) / g.toe_off_s;
        Some((tel.support.other(), pitch, rate))
    }

    /// The posture level's target this tick (see [`PostureSchedule`]).
    fn posture_target(&self, l: &Latched, tel: &Telemetry) -> [f64; JOINT_COUNT] {
        let Some(p) = self.posture.as_ref() else {
            return l.posture_rad;
        };
        let ss = self.controller.cycle().params.single_support_s;
        match tel.phase {
            Some(PhaseKind::Single) if ss > 0.0 => p.single(tel.support, tel.tau_s / ss),
            Some(PhaseKind::Double) => p.double(tel.support, phase_fraction(tel)),
            Some(PhaseKind::InitialDouble) => {
                p.launch(&l.posture_rad, tel.support, phase_fraction(tel))
            }
            // The final transfer and standing: the standing stance, legs
            // swapped after an odd number of steps (the rear foot is then
            // the other one).
            _ => {
                let steps = self
                    .controller
                    .schedule()
                    .phases()
                    .last()
                    .map_or(0, |p| p.step);
                if steps % 2 == 1 {
                    mirror_configuration(&l.posture_rad)
                } else {
                    l.posture_rad
                }
            }
        }
    }

    /// The lowering of the reference CoM height at the end of the walk
    /// (m, see [`WalkGains::final_com_drop_m`]).
    fn final_com_drop(&self, tel: &Telemetry) -> f64 {
        match tel.phase {
            None => self.gains.final_com_drop_m,
            Some(PhaseKind::FinalDouble) => self.gains.final_com_drop_m * phase_fraction(tel),
            _ => 0.0,
        }
    }

    /// Foot-force difference control: the new height difference of the
    /// soles' targets (left minus right, m), from the measured forces and
    /// the split that puts the CoP at `desired_cop` (the share of the
    /// weight on each sole from where `u_d` lies between the sole centres).
    fn foot_height_difference(
        &self,
        l: &Latched,
        m: &BalanceMeasurement,
        desired_cop: [f64; 2],
        dt_s: f64,
    ) -> Result<f64, WalkError> {
        let g = self.gains;
        if g.foot_force_gain_m_per_n_s <= 0.0 {
            return Ok(0.0);
        }
        let [fl, fr] = m.foot_force_n;
        let total = fl + fr;
        if !(fl.is_finite() && fr.is_finite()) || total <= 0.0 {
            return Ok(self.foot_dz_m);
        }
        let foot = self.controller.cycle().params.foot;
        let c = foot.centre();
        let centre = |side: Side| {
            let y = if side == Side::Left { c[1] } else { -c[1] };
            l.estimator
                .anchor()
                .get(side.index())
                .map(|a| a.transform_point(&nalgebra::Point3::new(c[0], y, 0.0)))
        };
        let (Some(pl), Some(pr)) = (centre(Side::Left), centre(Side::Right)) else {
            return Ok(self.foot_dz_m);
        };
        let left = left_share(&pl, &pr, desired_cop);
        let error = (fl - fr) - (2.0 * left - 1.0) * total;
        let leak = if g.foot_force_leak_s > 0.0 {
            self.foot_dz_m / g.foot_force_leak_s
        } else {
            0.0
        };
        let tel = self.controller.telemetry();
        let gain = if tel.phase == Some(PhaseKind::Double) {
            let r = phase_fraction(tel);
            g.foot_force_gain_landing_m_per_n_s
                + r * (g.foot_force_gain_m_per_n_s - g.foot_force_gain_landing_m_per_n_s)
        } else {
            g.foot_force_gain_m_per_n_s
        };
        let dz = self.foot_dz_m + dt_s * (gain * error - leak);
        Ok(dz.clamp(-g.foot_height_limit_m, g.foot_height_limit_m))
    }

    fn reference(
        &self,
        model: &Model,
        l: &Latched,
        contact: Contact,
    ) -> Result<ReferenceBase, WalkError> {
        reference_base_on(
            model,
            &l.sot_anchor,
            &self.target_q_rad,
            &self.target_qd_rad_s,
            contact,
        )
        .map_err(WalkError::ReferenceModel)
    }
}
