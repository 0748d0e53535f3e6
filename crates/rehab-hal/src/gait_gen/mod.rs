//! The nominal gait of the exoskeleton: whole-body joint trajectories over
//! one step, from the periodic minimum-energy LIP cycle of the seed paper
//! (section II-C, Eq. 6: `c'' = omega^2 (c - u)`, `omega = sqrt(g / z_c)`),
//! a smooth swing-foot trajectory ([`swing`]) and the inverse kinematics of
//! both legs. Units: s, m, rad.
//!
//! # One step
//!
//! - Double support `t in [0, T_ds)`: the weight moves from the rear (right)
//!   foot to the front (left) foot, CoM and CoP from the cycle's double
//!   support plan (mirrored: the cycle is written for a left rear foot).
//! - Single support `t in [T_ds, T_ds + T_ss]` on the left foot: the right
//!   foot swings from `step_length_m` behind the left foot to
//!   `step_length_m` ahead of it (travel `2 L`), CoM and CoP from the cycle's
//!   single support plan. The last sample is the touchdown, the first
//!   sample of the next step.
//! - The next step is this one mirrored (`y -> -y`, legs swapped, see
//!   [`rehab_core::kinematics::mirror_configuration`]) and shifted by
//!   `step_length_m` along `x`.
//!
//! # Frames
//!
//! World: `x` forward, `y` left, `z` up, on the ground. The origin lies at
//! the CoP cost origin of the rear (right) foot along `x`
//! ([`GaitParams::cop_origin`]: `cop_origin_x_m` ahead of its sole origin),
//! and midway between the feet along `y`: the feet's cost origins are at
//! `(0, -w/2)` (right, rear), `(L, w/2)` (left) and `(2L, -w/2)` (right,
//! landed), with `w = step_width_m`, `L = step_length_m`. The feet keep the
//! model's yaw (the sole frames of `q = 0`), their soles flat on the ground
//! (`z = 0`) in contact.
//!
//! # Whole body
//!
//! The pelvis keeps a constant pitch ([`GaitShape::pelvis_pitch_rad`]), no
//! roll nor yaw. Its position is found
//! per sample by a fixed-point iteration on the whole-body CoM `c(q)` of the
//! model, with the legs re-solved by IK at every iterate:
//!
//! ```text
//! p_pelvis <- p_pelvis + (c_lip - c_fk(p_pelvis, q(p_pelvis)))
//! ```
//!
//! so that the model's CoM follows the LIP CoM in `x`, `y` and stays at the
//! LIP height `com_height_m` in `z` (the LIP assumes a constant CoM height;
//! the pelvis height then varies by millimetres as the swing leg folds).
//!
//! # The nominal parameters
//!
//! The model's legs leave little room for a 0.16 m step with flat feet:
//! hip extension stops at +5 deg, ankle flexion at -16 / +9 deg, and the
//! checks want 0.02 rad from every limit. With the LIP cycle's cost
//! centred on the foot rectangle (0.077 m ahead of the ankle) the CoM
//! swings so far forward that the rear leg cannot reach its foot (no gait
//! was found for pelvis pitches 0 to 26 deg and CoM heights 0.89 to
//! 0.91 m). The committed gait ([`nominal_params`],
//! [`GaitShape::default`], [`NOMINAL_RATE_HZ`]) combines:
//!
//! - the CoP cost origin `cop_origin_x_m = 0.021` m ahead of the ankle
//!   (the [`GaitParams`] default; the CoM swings 5.6 cm further back);
//! - a CoM height of [`NOMINAL_COM_HEIGHT_M`] = 0.9055 m (0.90 m
//!   bends the knees so much that the rear ankle reaches -16 deg; 0.91 m
//!   straightens the stance leg before it reaches the CoM);
//! - a forward pelvis pitch of 11 deg: it moves the trunk's CoM forward
//!   (so the hips sit further back over the rear foot) and turns the
//!   hip-extension range backwards;
//! - a swing clearance of 0.02 m peaking late (`swing_peak` 0.65) with a
//!   forward lead 6: the rear foot moves forward before it rises.
//!
//! Measured (`rehab gait` with its defaults, 1 kHz, 1151 samples): smallest
//! joint-limit margin 0.0232 rad (1.33 deg, right ankle flexion, the rear
//! leg in double support), smallest swing path speed 0.136 rad/s (path
//! length 1.216 rad), CoP margin 35.8 mm in the footprints (cycle CoP and
//! CoP of the generated CoM), IK residuals 3.3e-13 m and 8.2e-15 rad, CoM
//! error 1.5e-11 m, swing height 0 .. 0.020 m, mirror mismatch 2.1e-10
//! (positions) and 2.2e-4 (velocities). The neighbourhood is narrow: a
//! millimetre of CoM height or a degree of pitch either way loses the
//! margin or the IK (see `tests/gait_feasibility.rs`).
//!
//! # Other patients
//!
//! [`patient_gait`] builds another patient's gait on this one. It keeps
//! the leg motion and moves the LIP height and cost origin to that
//! patient's CoM, then tries the nearest heights and pitches (see the
//! module `patient`).

mod checks;
mod csv;
mod patient;
mod stance;
pub mod swing;

pub use checks::{check_gait, CheckFailure, CheckThresholds, GaitReport};
pub use csv::CsvError;
pub use patient::{patient_gait, patient_params};
pub use stance::StaggeredStance;

use std::fmt;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rehab_core::gait::{periodic_cycle, GaitError, GaitParams, LipCycle};
use rehab_core::kinematics::{
    join_legs, IkError, KinematicsError, Model, Side, JOINT_COUNT, LEG_JOINTS,
};

/// How the whole body is shaped around the LIP (beyond [`GaitParams`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaitShape {
    /// Swing-foot clearance at its highest (m).
    pub swing_clearance_m: f64,
    /// Fraction of the single support at which the swing foot is highest.
    pub swing_peak: f64,
    /// Forward lead of the swing foot (2 = minimum jerk; see
    /// [`swing::lead_blend`]).
    pub swing_lead: u32,
    /// Constant forward pitch of the pelvis (rad, positive leans forward).
    pub pelvis_pitch_rad: f64,
}

impl Default for GaitShape {
    /// The shape of the committed nominal gait (see the module docs).
    fn default() -> Self {
        Self {
            swing_clearance_m: NOMINAL_SWING_CLEARANCE_M,
            swing_peak: NOMINAL_SWING_PEAK,
            swing_lead: NOMINAL_SWING_LEAD,
            pelvis_pitch_rad: NOMINAL_PELVIS_PITCH_DEG.to_radians(),
        }
    }
}

/// Swing clearance of the nominal gait (m).
pub const NOMINAL_SWING_CLEARANCE_M: f64 = 0.02;
/// Peak of the nominal swing bump (fraction of the single support).
pub const NOMINAL_SWING_PEAK: f64 = 0.65;
/// Forward lead of the nominal swing foot.
pub const NOMINAL_SWING_LEAD: u32 = 6;
/// Forward pitch of the pelvis in the nominal gait (deg).
pub const NOMINAL_PELVIS_PITCH_DEG: f64 = 11.0;
/// CoM height of the nominal gait (m): the LIP height the legs of the
/// model reach best (see the module docs).
pub const NOMINAL_COM_HEIGHT_M: f64 = 0.9055;

/// The LIP and step figures of the committed nominal gait:
/// [`GaitParams::default`] with the CoM at [`NOMINAL_COM_HEIGHT_M`].
pub fn nominal_params() -> GaitParams {
    GaitParams {
        com_height_m: NOMINAL_COM_HEIGHT_M,
        cop_origin_x_m: NOMINAL_COP_ORIGIN_X_M,
        ..GaitParams::default()
    }
}

/// CoP cost origin of the committed gait, ahead of the ankle (m): with the
/// rectangle centre (the core default) the rear leg cannot reach.
pub const NOMINAL_COP_ORIGIN_X_M: f64 = 0.021;

/// Sample rate of the committed nominal gait (Hz).
pub const NOMINAL_RATE_HZ: f64 = 1000.0;
/// Iterations of the pelvis fixed point per sample (maximum).
pub const PELVIS_MAX_ITERATIONS: usize = 60;
/// CoM tolerance of the pelvis fixed point (m).
pub const COM_TOLERANCE_M: f64 = 1e-10;
/// IK iterations per solve (maximum, warm started from the previous sample).
pub const IK_ITERATIONS: usize = 200;
/// IK residual accepted (m and rad): the solver's own tolerance is 1e-10.
pub const IK_ACCEPT: f64 = 1e-9;
/// Initial leg guess of the first sample (rad): knee bent, foot flat.
const LEG_GUESS_RAD: [f64; LEG_JOINTS] = [0.0, 0.0, -0.15, 0.3, -0.15, 0.0];
/// Pelvis height above the CoM used as the first guess (m).
const PELVIS_ABOVE_COM_GUESS_M: f64 = 0.1;
/// Pelvis position ahead of the CoM used as the first guess (m).
const PELVIS_AHEAD_OF_COM_GUESS_M: f64 = 0.035;

/// Which support a sample belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GaitPhase {
    /// Both feet on the ground (CSV code 0).
    Double,
    /// Left foot on the ground, right foot swinging (CSV code 1).
    Single,
}

impl GaitPhase {
    /// The CSV code: 0 double, 1 single.
    pub fn code(self) -> u8 {
        match self {
            GaitPhase::Double => 0,
            GaitPhase::Single => 1,
        }
    }
}

/// One sample of the nominal gait (world frame of the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaitSample {
    /// Time since the start of the step (s).
    pub t_s: f64,
    /// Support phase.
    pub phase: GaitPhase,
    /// The 12 joint angles (rad), [`rehab_core::kinematics::JOINT_NAMES`] order.
    pub q: [f64; JOINT_COUNT],
    /// Pelvis frame origin (m); the pelvis keeps the shape's pitch.
    pub pelvis_m: [f64; 3],
    /// Whole-body CoM of the model (forward kinematics) (m).
    pub com_m: [f64; 3],
    /// Reference CoP of the LIP cycle (m, on the ground).
    pub cop_m: [f64; 2],
    /// Sole frame origins `[left, right]` (m): the IK targets.
    pub feet_m: [[f64; 3]; 2],
}

/// The nominal gait over one step (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct NominalGait {
    /// The LIP and step figures it was built from.
    pub params: GaitParams,
    /// Sample rate (Hz): sample `k` is at `t = k / rate_hz`.
    pub rate_hz: f64,
    /// The swing and pelvis shape.
    pub shape: GaitShape,
    /// The samples, `t = 0` to `T_ds + T_ss` inclusive.
    pub samples: Vec<GaitSample>,
}

impl NominalGait {
    /// Sample period (s).
    pub fn dt_s(&self) -> f64 {
        1.0 / self.rate_hz
    }

    /// Samples of the single support (lift-off to touchdown, inclusive).
    pub fn single_support(&self) -> &[GaitSample] {
        let first = self
            .samples
            .iter()
            .position(|s| s.phase == GaitPhase::Single)
            .unwrap_or(self.samples.len());
        &self.samples[first..]
    }

    /// The right (swing) leg's 6 joint angles over the single support (rad):
    /// the samples of the Virtual Guides path `T_sw`.
    pub fn swing_leg(&self) -> Vec<[f64; LEG_JOINTS]> {
        self.single_support()
            .iter()
            .map(|s| {
                let mut leg = [0.0; LEG_JOINTS];
                leg.copy_from_slice(&s.q[LEG_JOINTS..]);
                leg
            })
            .collect()
    }
}

/// Why no nominal gait was generated.
#[derive(Clone, Debug, PartialEq)]
pub enum GaitGenError {
    /// The rate is not finite and positive, or a phase is not a whole
    /// number of samples at this rate.
    InvalidRate(f64),
    /// A [`GaitShape`] figure is out of range (its name).
    InvalidShape(&'static str),
    /// No periodic LIP cycle for these parameters.
    Cycle(GaitError),
    /// Forward kinematics refused a configuration.
    Kinematics(KinematicsError),
    /// A leg's IK failed or left a residual above [`IK_ACCEPT`].
    Ik {
        /// Time of the sample (s).
        t_s: f64,
        /// The leg.
        side: Side,
        /// The solver's error (the best iterate when not converged).
        error: IkError,
    },
    /// The pelvis fixed point did not bring the CoM within
    /// [`COM_TOLERANCE_M`] in [`PELVIS_MAX_ITERATIONS`] iterations.
    ComNotReached {
        /// Time of the sample (s).
        t_s: f64,
        /// Remaining CoM error (m).
        residual_m: f64,
    },
    /// The generated gait fails a check.
    Check(CheckFailure),
}

impl fmt::Display for GaitGenError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidRate(r) => write!(
                f,
                "rate {r} Hz must be finite, > 0 and give each phase a whole number of samples"
            ),
            Self::InvalidShape(n) => write!(f, "gait shape: {n} is out of range"),
            Self::Cycle(e) => write!(f, "LIP cycle: {e}"),
            Self::Kinematics(e) => write!(f, "kinematics: {e}"),
            Self::Ik { t_s, side, error } => write!(f, "{side:?} leg at t = {t_s} s: {error}"),
            Self::ComNotReached { t_s, residual_m } => write!(
                f,
                "pelvis fixed point at t = {t_s} s left a CoM error of {residual_m:e} m"
            ),
            Self::Check(e) => write!(f, "check failed: {e}"),
        }
    }
}

impl std::error::Error for GaitGenError {}

/// The number of samples of a phase of `duration_s` at `rate_hz`, if whole.
fn whole_samples(duration_s: f64, rate_hz: f64) -> Option<usize> {
    let n = (duration_s * rate_hz).round();
    let whole = n >= 1.0 && (n - duration_s * rate_hz).abs() < 1e-6 && n < 1e8;
    whole.then_some(n as usize)
}

/// Footsteps and flat sole orientations of the step (world frame).
struct Footsteps {
    /// Left sole origin (m, ground).
    left: [f64; 2],
    /// Right sole origin before the step (rear) and after it (landed) (m).
    right_rear: [f64; 2],
    right_front: [f64; 2],
    /// Flat sole orientations `[left, right]`: the model's yaw at `q = 0`.
    rotation: [UnitQuaternion<f64>; 2],
}

impl Footsteps {
    fn new(model: &Model, p: &GaitParams) -> Result<Self, GaitGenError> {
        let kin = model
            .forward(&Isometry3::identity(), &[0.0; JOINT_COUNT])
            .map_err(GaitGenError::Kinematics)?;
        let rotation = [
            kin.foot_pose(Side::Left).rotation,
            kin.foot_pose(Side::Right).rotation,
        ];
        let c = p.cop_origin();
        // Cost origin -> sole origin: subtract the yawed offset.
        let sole = |origin: [f64; 2], r: &UnitQuaternion<f64>, offset: [f64; 2]| {
            let o = r * Vector3::new(offset[0], offset[1], 0.0);
            [origin[0] - o.x, origin[1] - o.y]
        };
        let (l, w) = (p.step_length_m, p.step_width_m);
        let right_offset = [c[0], -c[1]];
        Ok(Self {
            left: sole([l, 0.5 * w], &rotation[0], c),
            right_rear: sole([0.0, -0.5 * w], &rotation[1], right_offset),
            right_front: sole([2.0 * l, -0.5 * w], &rotation[1], right_offset),
            rotation,
        })
    }
}

/// LIP CoM (m) and CoP (m) at step time `t` (world frame).
fn lip_at(cycle: &LipCycle, t: f64, phase: GaitPhase) -> ([f64; 2], [f64; 2]) {
    let p = &cycle.params;
    match phase {
        GaitPhase::Double => {
            // Cycle frame: the double support's cost frame, its origin given
            // in the cost frame of a LEFT rear foot. Mirror to a right rear
            // foot, then move to its cost origin (0, -w/2).
            let d = cycle.double_origin;
            let c = cycle.double_plan.state(t).com();
            let u = cycle.double_plan.cop(t);
            let world = |a: [f64; 2]| [a[0] + d[0], -(a[1] + d[1]) - 0.5 * p.step_width_m];
            (world(c), world(u))
        }
        GaitPhase::Single => {
            let tau = t - p.double_support_s;
            let c = cycle.single_plan.state(tau).com();
            let u = cycle.single_plan.cop(tau);
            let world = |a: [f64; 2]| [a[0] + p.step_length_m, a[1] + 0.5 * p.step_width_m];
            (world(c), world(u))
        }
    }
}

/// The nominal gait of `model` for `params` at `rate_hz` with the default
/// [`GaitShape`], checked with [`CheckThresholds::default`].
pub fn generate_nominal_gait(
    model: &Model,
    params: &GaitParams,
    rate_hz: f64,
) -> Result<NominalGait, GaitGenError> {
    generate_with_shape(model, params, &GaitShape::default(), rate_hz)
}

/// [`generate_nominal_gait`] with a given shape.
pub fn generate_with_shape(
    model: &Model,
    params: &GaitParams,
    shape: &GaitShape,
    rate_hz: f64,
) -> Result<NominalGait, GaitGenError> {
    let gait = build(model, params, shape, rate_hz)?;
    let report = check_gait(&gait, model).map_err(GaitGenError::Check)?;
    report
        .verify(&CheckThresholds::default())
        .map_err(GaitGenError::Check)?;
    Ok(gait)
}

/// The gait without the checks (they are [`check_gait`]).
pub fn build(
    model: &Model,
    params: &GaitParams,
    shape: &GaitShape,
    rate_hz: f64,
) -> Result<NominalGait, GaitGenError> {
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(GaitGenError::InvalidRate(rate_hz));
    }
    if !(shape.swing_clearance_m.is_finite() && shape.swing_clearance_m > 0.0) {
        return Err(GaitGenError::InvalidShape("swing_clearance_m"));
    }
    if !(shape.swing_peak > 0.0 && shape.swing_peak < 1.0) {
        return Err(GaitGenError::InvalidShape("swing_peak"));
    }
    if !(shape.pelvis_pitch_rad.abs() < 0.5) {
        return Err(GaitGenError::InvalidShape("pelvis_pitch_rad"));
    }
    let cycle = periodic_cycle(params).map_err(GaitGenError::Cycle)?;
    let n_double = whole_samples(params.double_support_s, rate_hz)
        .ok_or(GaitGenError::InvalidRate(rate_hz))?;
    let n_single = whole_samples(params.single_support_s, rate_hz)
        .ok_or(GaitGenError::InvalidRate(rate_hz))?;
    let steps = Footsteps::new(model, params)?;
    let pitch = UnitQuaternion::from_euler_angles(0.0, shape.pelvis_pitch_rad, 0.0);
    let n = n_double + n_single + 1;
    // Solve from mid-stance (legs nearly vertical, far from the limits)
    // forward to the touchdown, then backward to the start: each IK is warm
    // started from its neighbour, so it follows one branch of solutions.
    let mid = n_double + n_single / 2;
    let order = (mid..n).chain((0..mid).rev());
    let mut solved: Vec<Option<GaitSample>> = vec![None; n];
    let mut warm: Option<(Vector3<f64>, [[f64; LEG_JOINTS]; 2])> = None;
    let mut mid_warm = None;
    for k in order {
        if k + 1 == mid {
            warm = mid_warm;
        }
        let t = k as f64 / rate_hz;
        let phase = if k < n_double {
            GaitPhase::Double
        } else {
            GaitPhase::Single
        };
        let (com_xy, cop) = lip_at(&cycle, t, phase);
        let right = if k <= n_double {
            [steps.right_rear[0], steps.right_rear[1], 0.0]
        } else {
            let tau = (k - n_double) as f64 / n_single as f64;
            swing::swing_position(
                steps.right_rear,
                steps.right_front,
                shape.swing_clearance_m,
                shape.swing_peak,
                shape.swing_lead,
                tau,
            )
        };
        let feet = [[steps.left[0], steps.left[1], 0.0], right];
        let com = Vector3::new(com_xy[0], com_xy[1], params.com_height_m);
        let (start, mut legs) = warm.unwrap_or((
            com + Vector3::new(PELVIS_AHEAD_OF_COM_GUESS_M, 0.0, PELVIS_ABOVE_COM_GUESS_M),
            [LEG_GUESS_RAD, LEG_GUESS_RAD],
        ));
        let (p, q) = solve_sample(model, &steps, &feet, &com, start, &pitch, &mut legs, t)?;
        let com_fk = model
            .com(&pelvis_pose(&p, &pitch), &q)
            .map_err(GaitGenError::Kinematics)?;
        warm = Some((p, legs));
        if k == mid {
            mid_warm = warm;
        }
        if let Some(slot) = solved.get_mut(k) {
            *slot = Some(GaitSample {
                t_s: t,
                phase,
                q,
                pelvis_m: [p.x, p.y, p.z],
                com_m: [com_fk.x, com_fk.y, com_fk.z],
                cop_m: cop,
                feet_m: feet,
            });
        }
    }
    let samples: Vec<GaitSample> = solved.into_iter().flatten().collect();
    Ok(NominalGait {
        params: *params,
        rate_hz,
        shape: *shape,
        samples,
    })
}

/// The pelvis pose at `p` (m) with orientation `r`.
pub fn pelvis_pose(p: &Vector3<f64>, r: &UnitQuaternion<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::from(*p), *r)
}

/// Pelvis position and joint angles putting the feet at `feet` and the
/// CoM at `com` (fixed point of the module docs). `legs` is the warm start,
/// updated to the solution.
#[allow(clippy::too_many_arguments)]
fn solve_sample(
    model: &Model,
    steps: &Footsteps,
    feet: &[[f64; 3]; 2],
    com: &Vector3<f64>,
    start: Vector3<f64>,
    pitch: &UnitQuaternion<f64>,
    legs: &mut [[f64; LEG_JOINTS]; 2],
    t_s: f64,
) -> Result<(Vector3<f64>, [f64; JOINT_COUNT]), GaitGenError> {
    let mut p = start;
    let mut residual = f64::INFINITY;
    for _ in 0..PELVIS_MAX_ITERATIONS {
        let pelvis = pelvis_pose(&p, pitch);
        // The IK may miss while the pelvis is still far off: keep its best
        // iterate, and demand convergence only at the fixed point.
        let mut misses = [None, None];
        for side in [Side::Left, Side::Right] {
            let i = side.index();
            let f = feet[i];
            let foot =
                Isometry3::from_parts(Translation3::new(f[0], f[1], f[2]), steps.rotation[i]);
            let target = pelvis.inverse() * foot;
            match model.inverse_kinematics(side, &target, &legs[i], IK_ITERATIONS) {
                Ok(sol) => legs[i] = sol.q,
                Err(IkError::NotConverged { best }) => {
                    legs[i] = best.q;
                    if best.position_residual_m > IK_ACCEPT
                        || best.orientation_residual_rad > IK_ACCEPT
                    {
                        misses[i] = Some(IkError::NotConverged { best });
                    }
                }
                Err(error) => return Err(GaitGenError::Ik { t_s, side, error }),
            }
        }
        let q = join_legs(&legs[0], &legs[1]);
        let c = model.com(&pelvis, &q).map_err(GaitGenError::Kinematics)?;
        let e = com - c;
        residual = e.norm();
        if residual <= COM_TOLERANCE_M {
            for side in [Side::Left, Side::Right] {
                if let Some(error) = misses[side.index()] {
                    return Err(GaitGenError::Ik { t_s, side, error });
                }
            }
            return Ok((p, q));
        }
        p += e;
    }
    Err(GaitGenError::ComNotReached {
        t_s,
        residual_m: residual,
    })
}
