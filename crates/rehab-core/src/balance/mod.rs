//! Full-body standing balance in double support: the seed paper's
//! support-leg chain of section II-C and Appendix A, with both feet on the
//! ground.
//!
//! Each tick ([`StandingBalance::step`]):
//!
//! 1. [`FloatingBaseEstimator`]: pelvis pose from the IMU orientation and
//!    the anchored soles, base twist from the contact constraint
//!    `J_foot nu = 0`, CoM `c` (m), `c' = J_c nu` (m/s), DCM
//!    `xi = c + c'/omega` (m), measured CoP (m).
//! 2. DCM admittance, Eq. (7) ([`DcmAdmittance`]), world frame: reference
//!    DCM `xi*` = reference CoP `u*` = the CoM's ground projection latched
//!    at [`StandingBalance::start`], `xi*' = 0`; the desired CoP `u_d` is
//!    clamped into the double-support polygon (bounding rectangle of both
//!    anchored soles, shrunk by [`BalanceGains::cop_margin_m`]).
//! 3. SoT1 ([`crate::wbc`], [`Stack::DoubleSupport`]) on the *reference
//!    model*: the joints at the SoT's own integrated targets `(q*, q*')`
//!    and the pelvis closing both legs' chains onto the anchored soles
//!    ([`reference_base`]), as in the whole-body admittance of Caron et
//!    al. (ICRA 2019, ref. 9 of the paper) that Appendix A adapts. Level
//!    0: both soles fixed at their anchors; level 1: the CoM row
//!    `c_xy'' = omega^2 (c_xy - u_sot)` (LIP, Eq. 6) and the CoM height
//!    held at its initial value; level 2: pelvis roll and pitch held;
//!    level 3: the standing configuration. The accelerations are
//!    integrated into `(q*, q*')` (rad, rad/s).
//! 4. The caller tracks `(q*, q*')` with the joint PD of Eq. (8) at the
//!    device gains (`tau = Kp (q* - q) + Kd (q*' - q')`).
//!
//! # CoM admittance (why `u_sot` is not `u_d`)
//!
//! The device PD is compliant: the fore-aft sway of the robot on its
//! ankle springs (ankle `Kp` 4500 N m/rad, `Kd` 15 N m s/rad) is a 1.2 Hz
//! mode with about 1.5 % damping. Handing `u_d` straight to the SoT's LIP
//! row makes the reference CoM move *with* `u_d` at that frequency
//! (`c* = omega^2 u_d / (omega_n^2 + omega^2)`), i.e. it feeds the mode
//! negative damping: measured on the rapier plant, the robot standing
//! still diverged in 2.5 s (both with the SoT on the measured state and on
//! the reference model; a linear one-mode model agrees, and no low-pass
//! on the DCM fixes it). As in Caron et al. (2019), the CoP the robot
//! actually produces is closed through a CoM admittance instead: the
//! reference CoM accelerates by
//!
//! ```text
//! c*'' = A (u_measured - u_d) - b c*'        (m/s^2, per axis x, y)
//! ```
//!
//! which the SoT's row realizes with `u_sot = c* - c*''/omega^2` (so
//! Eq. 6 is kept as written). When the measured CoP is missing (feet
//! unloaded), `u_measured = u_d`, leaving only the damping.
//!
//! `omega = sqrt(g / h)` (rad/s), `h` the initial CoM height above the
//! anchored ground (m), fixed for the run.
//!
//! # Failure
//!
//! Any failure (non-finite or unusable measurement, bad time step, a fault
//! of the admittance, an error of the stack of tasks) makes the tick hold
//! the last good targets, `q*` unchanged and `q*' = 0`, and is reported in
//! [`BalanceOutput::fault`]; the next good tick resumes from the stack's
//! own targets (left untouched by a failed call). Before
//! [`StandingBalance::start`] succeeds, the output holds the targets given
//! to [`StandingBalance::new`].
//!
//! # Gains ([`BalanceGains`])
//!
//! | gain | default | effect |
//! |---|---|---|
//! | `admittance.kp` | 3.0 1/s (x, y) | DCM error convergence rate of Eq. (7). Higher recovers from a push faster but moves the CoP further (saturates sooner) and amplifies DCM noise. |
//! | `admittance.ki` | 1.0 1/s^2 | Removes steady DCM offsets (model error, CoM bias). Too high oscillates. |
//! | `admittance.kd` | 0.0 s | DCM-rate feedback; must stay below `1/omega` (about 0.3 s). Off: `xi'` needs the CoM acceleration. |
//! | `admittance.integral_limit_m_s` | 0.05 m s | Anti-windup bound of the integral per axis. |
//! | `cop_margin_m` | 0.02 m | Distance kept between `u_d` and the edges of the double-support rectangle: the feet tip when the real CoP reaches an edge. |
//! | `foot` | heel -0.073 m, toe 0.2275 m, half width 0.0358 m | Contact rectangle of a sole (sole frame), from the model's URDF. |
//! | `com_admittance_gain` (`A`) | 50 1/s^2 | Reference-CoM acceleration per metre of CoP error: how hard the body moves to make the measured CoP follow `u_d`. 0 leaves `u_d` unrealized (only the PD's own stiffness acts). Much higher amplifies CoP noise. |
//! | `com_admittance_damping` (`b`) | 20 1/s | Damping of the reference CoM velocity; below about 5 1/s the sway mode is not damped enough at `kp` = 3 (linear model). |
//! | `wbc` | [`WbcGains::default`] | Task gains of the stack of tasks (see its table). |
//!
//! Bounded work: one estimate (two forward kinematics, three Jacobians),
//! the reference base (two forward kinematics, three Jacobians),
//! one admittance update, one SoT process (fixed-size SVDs); no loops
//! depend on the input.

mod estimator;

#[cfg(test)]
mod tests;

use core::fmt;

use nalgebra::{Isometry3, Point3, SVector, Translation3, Vector3};

pub use estimator::{
    measured_cop, BalanceMeasurement, Contact, EstimatorError, FloatingBaseEstimate,
    FloatingBaseEstimator, MIN_COP_FORCE_N, MIN_FOOT_FORCE_N,
};

use crate::admittance::{
    AdmittanceError, AdmittanceFault, AdmittanceGains, AdmittanceInput, DcmAdmittance,
};
use crate::kinematics::{Model, Side, DOF, JOINT_COUNT};
use crate::lip::GRAVITY;
use crate::polygon::SupportPolygon;
use crate::wbc::{
    BalanceReference, DoubleSupportStack, FootReference, Stack, StackOfTasks, WbcError, WbcGains,
    WbcInput, WbcOutput,
};

/// Lowest CoM height above the ground (m) accepted at start: below it the
/// LIP frequency is meaningless for this robot.
pub const MIN_COM_HEIGHT_M: f64 = 0.3;

/// Contact rectangle of one sole, in its sole frame (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootGeometry {
    /// Heel edge (sole x, m), < `toe_m`.
    pub heel_m: f64,
    /// Toe edge (sole x, m).
    pub toe_m: f64,
    /// Half width (sole y, m), > 0.
    pub half_width_m: f64,
}

impl Default for FootGeometry {
    /// The model's contact rectangle: x -0.073..0.2275 m, y +-0.0358 m.
    fn default() -> Self {
        Self {
            heel_m: -0.073,
            toe_m: 0.2275,
            half_width_m: 0.0358,
        }
    }
}

/// Gains and settings of [`StandingBalance`] (see the module table).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BalanceGains {
    /// Eq. (7) gains.
    pub admittance: AdmittanceGains,
    /// Stack-of-tasks gains.
    pub wbc: WbcGains,
    /// Margin between `u_d` and the double-support rectangle's edges (m).
    pub cop_margin_m: f64,
    /// Sole contact rectangle.
    pub foot: FootGeometry,
    /// CoM admittance `A` (1/s^2): reference CoM acceleration per metre
    /// of CoP error `u_measured - u_d`.
    pub com_admittance_gain: f64,
    /// Damping `b` (1/s) of the reference CoM velocity.
    pub com_admittance_damping: f64,
}

impl Default for BalanceGains {
    fn default() -> Self {
        Self {
            admittance: AdmittanceGains {
                kp: [3.0; 2],
                ki: [1.0; 2],
                kd: [0.0; 2],
                integral_limit_m_s: 0.05,
            },
            wbc: WbcGains::default(),
            cop_margin_m: 0.02,
            foot: FootGeometry::default(),
            com_admittance_gain: 50.0,
            com_admittance_damping: 20.0,
        }
    }
}

/// Why a tick (or the start) failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BalanceError {
    /// [`StandingBalance::step`] before a successful start.
    NotStarted,
    /// Invalid admittance gains.
    AdmittanceGains(AdmittanceError),
    /// Invalid margin, foot geometry or CoM admittance gains, or an empty
    /// support rectangle.
    InvalidSupport,
    /// The initial CoM is below [`MIN_COM_HEIGHT_M`] above the ground.
    InvalidComHeight,
    /// A standing configuration or initial target is not finite.
    NonFiniteReference,
    /// The time step is not finite or not > 0.
    InvalidTimeStep,
    /// The estimator refused the measurement.
    Estimator(EstimatorError),
    /// The admittance fell back on its reference.
    Admittance(AdmittanceFault),
    /// The stack of tasks failed.
    Wbc(WbcError),
}

impl fmt::Display for BalanceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotStarted => write!(f, "standing balance not started"),
            Self::AdmittanceGains(e) => write!(f, "{e}"),
            Self::InvalidSupport => write!(f, "invalid foot geometry or CoP margin"),
            Self::InvalidComHeight => write!(f, "initial CoM too low"),
            Self::NonFiniteReference => write!(f, "standing configuration is not finite"),
            Self::InvalidTimeStep => write!(f, "time step must be finite and > 0"),
            Self::Estimator(e) => write!(f, "{e}"),
            Self::Admittance(e) => write!(f, "{e}"),
            Self::Wbc(e) => write!(f, "stack of tasks: {e}"),
        }
    }
}

impl core::error::Error for BalanceError {}

/// What one tick produces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BalanceOutput {
    /// Joint position targets `q*` (rad) for the PD of Eq. (8).
    pub joint_position_target_rad: [f64; JOINT_COUNT],
    /// Joint velocity targets `q*'` (rad/s); 0 when holding.
    pub joint_velocity_target_rad_s: [f64; JOINT_COUNT],
    /// The estimate of this tick, if the estimator succeeded.
    pub estimate: Option<FloatingBaseEstimate>,
    /// `u_d` after the clamp (m, world x, y).
    pub desired_cop_m: [f64; 2],
    /// The clamp changed `u_d` on some axis.
    pub cop_saturated: bool,
    /// The CoP handed to the SoT's CoM row (m), encoding the CoM
    /// admittance acceleration (see the module docs).
    pub sot_cop_m: [f64; 2],
    /// `Some` when this tick held the last good targets.
    pub fault: Option<BalanceError>,
}

/// Latched at start: the references of the run.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Latched {
    estimator: FloatingBaseEstimator,
    polygon: SupportPolygon,
    omega: f64,
    /// `xi* = u*` (m).
    reference_xy_m: [f64; 2],
    com_height_m: f64,
    roll_pitch_rad: [f64; 2],
}

/// The standing balance controller (see the module docs).
#[derive(Clone, Debug)]
pub struct StandingBalance {
    gains: BalanceGains,
    standing_rad: [f64; JOINT_COUNT],
    admittance: DcmAdmittance,
    sot: StackOfTasks,
    wbc_out: WbcOutput,
    latched: Option<Latched>,
    held_q_rad: [f64; JOINT_COUNT],
    /// The SoT's integrated targets `(q*, q*')`, the reference model's
    /// joint state.
    target_q_rad: [f64; JOINT_COUNT],
    target_qd_rad_s: [f64; JOINT_COUNT],
    last_desired_cop_m: [f64; 2],
}

/// Pelvis pose and generalized velocity of the reference model: joints at
/// `(q*, q*')`, both soles at their anchors. Each leg's closed chain gives
/// a pelvis pose `a_k T_k(q*)^-1` and a base twist (sole twist zero); the
/// two are averaged (they agree while the SoT keeps level 0).
pub fn reference_base(
    model: &Model,
    anchor: &[Isometry3<f64>; 2],
    q_rad: &[f64; JOINT_COUNT],
    qd_rad_s: &[f64; JOINT_COUNT],
) -> Result<ReferenceBase, BalanceError> {
    reference_base_on(model, anchor, q_rad, qd_rad_s, Contact::Both)
}

/// [`reference_base`] closing only the chains of `contact`: in single
/// support the pelvis hangs from the support sole alone.
pub fn reference_base_on(
    model: &Model,
    anchor: &[Isometry3<f64>; 2],
    q_rad: &[f64; JOINT_COUNT],
    qd_rad_s: &[f64; JOINT_COUNT],
    contact: Contact,
) -> Result<ReferenceBase, BalanceError> {
    let kin0 = model
        .forward(&Isometry3::identity(), q_rad)
        .map_err(|e| BalanceError::Wbc(WbcError::Kinematics(e)))?;
    let [al, ar] = *anchor;
    let pl = al * kin0.foot_pose(Side::Left).inverse();
    let pr = ar * kin0.foot_pose(Side::Right).inverse();
    let (rotation, translation) = match contact {
        Contact::Both => (
            pl.rotation.nlerp(&pr.rotation, 0.5),
            0.5 * (pl.translation.vector + pr.translation.vector),
        ),
        Contact::Only(Side::Left) => (pl.rotation, pl.translation.vector),
        Contact::Only(Side::Right) => (pr.rotation, pr.translation.vector),
    };
    let pelvis = Isometry3::from_parts(Translation3::from(translation), rotation);
    let kin = model
        .forward(&pelvis, q_rad)
        .map_err(|e| BalanceError::Wbc(WbcError::Kinematics(e)))?;
    let mut nu = [0.0; DOF];
    for (n, x) in nu.iter_mut().skip(6).zip(qd_rad_s.iter()) {
        *n = *x;
    }
    let nu_joints = SVector::<f64, DOF>::from_row_slice(&nu);
    let (mut v, mut w) = (Vector3::zeros(), Vector3::zeros());
    let (sides, share): (&[Side], f64) = match contact {
        Contact::Both => (&[Side::Left, Side::Right], 0.5),
        Contact::Only(Side::Left) => (&[Side::Left], 1.0),
        Contact::Only(Side::Right) => (&[Side::Right], 1.0),
    };
    for &side in sides {
        let t = model.foot_jacobian(&kin, side) * nu_joints;
        let wk = -Vector3::new(t[3], t[4], t[5]);
        let r = kin.foot_pose(side).translation.vector - translation;
        let vk = -Vector3::new(t[0], t[1], t[2]) - wk.cross(&r);
        v += share * vk;
        w += share * wk;
    }
    for (n, x) in nu.iter_mut().zip(v.iter().chain(w.iter())) {
        *n = *x;
    }
    let c = kin.com();
    let cd = model.com_jacobian(&kin) * SVector::<f64, DOF>::from_row_slice(&nu);
    if !(nu
        .iter()
        .chain(c.iter())
        .chain(cd.iter())
        .all(|x| x.is_finite()))
    {
        return Err(BalanceError::Wbc(WbcError::NonFiniteState));
    }
    Ok(ReferenceBase {
        pelvis,
        nu,
        com_m: [c.x, c.y, c.z],
        com_velocity_m_s: [cd.x, cd.y, cd.z],
    })
}

/// The reference model's floating base and CoM ([`reference_base`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceBase {
    /// Pelvis pose (world).
    pub pelvis: Isometry3<f64>,
    /// Generalized velocity (18).
    pub nu: [f64; DOF],
    /// CoM (m).
    pub com_m: [f64; 3],
    /// CoM velocity (m/s).
    pub com_velocity_m_s: [f64; 3],
}

impl StandingBalance {
    /// A controller whose standing configuration (posture task reference)
    /// is `standing_rad` and whose targets start at `initial_targets_rad`
    /// (e.g. the posture the plant was held in).
    ///
    /// # Errors
    /// Invalid gains, geometry or non-finite configurations.
    pub fn new(
        gains: BalanceGains,
        standing_rad: [f64; JOINT_COUNT],
        initial_targets_rad: [f64; JOINT_COUNT],
    ) -> Result<Self, BalanceError> {
        let admittance =
            DcmAdmittance::new(gains.admittance).map_err(BalanceError::AdmittanceGains)?;
        let f = &gains.foot;
        let admittance_ok = [gains.com_admittance_gain, gains.com_admittance_damping]
            .iter()
            .all(|v| v.is_finite() && *v >= 0.0);
        if !admittance_ok {
            return Err(BalanceError::InvalidSupport);
        }
        let geometry_ok = [f.heel_m, f.toe_m, f.half_width_m, gains.cop_margin_m]
            .iter()
            .all(|v| v.is_finite())
            && f.heel_m < f.toe_m
            && f.half_width_m > 0.0
            && gains.cop_margin_m >= 0.0;
        if !geometry_ok {
            return Err(BalanceError::InvalidSupport);
        }
        if !standing_rad
            .iter()
            .chain(initial_targets_rad.iter())
            .all(|v| v.is_finite())
        {
            return Err(BalanceError::NonFiniteReference);
        }
        let sot = StackOfTasks::new(gains.wbc, &initial_targets_rad, &[0.0; JOINT_COUNT])
            .map_err(BalanceError::Wbc)?;
        Ok(Self {
            gains,
            standing_rad,
            admittance,
            sot,
            wbc_out: WbcOutput::default(),
            latched: None,
            held_q_rad: initial_targets_rad,
            target_q_rad: initial_targets_rad,
            target_qd_rad_s: [0.0; JOINT_COUNT],
            last_desired_cop_m: [0.0; 2],
        })
    }

    /// The gains.
    pub fn gains(&self) -> &BalanceGains {
        &self.gains
    }

    /// Whether [`Self::start`] succeeded.
    pub fn is_started(&self) -> bool {
        self.latched.is_some()
    }

    /// The anchored sole poses, once started.
    pub fn anchor(&self) -> Option<&[Isometry3<f64>; 2]> {
        self.latched.as_ref().map(|l| l.estimator.anchor())
    }

    /// The double-support rectangle `u_d` is clamped into, once started.
    pub fn support_polygon(&self) -> Option<SupportPolygon> {
        self.latched.map(|l| l.polygon)
    }

    /// `xi* = u*` (m), once started.
    pub fn reference_xy_m(&self) -> Option<[f64; 2]> {
        self.latched.map(|l| l.reference_xy_m)
    }

    /// `omega` (rad/s), once started.
    pub fn omega(&self) -> Option<f64> {
        self.latched.map(|l| l.omega)
    }

    /// The last stack-of-tasks output (residuals, ranks, accelerations).
    pub fn wbc_output(&self) -> &WbcOutput {
        &self.wbc_out
    }

    /// Latches the anchor (soles flat on `z = ground_z_m`, pelvis at
    /// `pelvis_xy_m`), the CoM reference, `omega`, the pelvis attitude and
    /// the support rectangle from a first measurement; zeroes the
    /// admittance integral.
    ///
    /// # Errors
    /// See [`BalanceError`]; the controller then stays (or becomes) not
    /// started.
    pub fn start(
        &mut self,
        model: &Model,
        m: &BalanceMeasurement,
        pelvis_xy_m: [f64; 2],
        ground_z_m: f64,
    ) -> Result<(), BalanceError> {
        self.latched = None;
        let estimator = FloatingBaseEstimator::anchored(model, m, pelvis_xy_m, ground_z_m)
            .map_err(BalanceError::Estimator)?;
        // omega does not change c: any positive value gives the CoM.
        let e = estimator
            .estimate(model, m, 1.0)
            .map_err(BalanceError::Estimator)?;
        let height = e.com_m[2] - ground_z_m;
        if !(height.is_finite() && height >= MIN_COM_HEIGHT_M) {
            return Err(BalanceError::InvalidComHeight);
        }
        let omega = libm::sqrt(GRAVITY / height);
        let polygon = self.polygon(estimator.anchor())?;
        let reference = reference_base(
            model,
            estimator.anchor(),
            &self.target_q_rad,
            &self.target_qd_rad_s,
        )?;
        let (roll, pitch, _) = reference.pelvis.rotation.euler_angles();
        self.admittance.reset();
        self.latched = Some(Latched {
            estimator,
            polygon,
            omega,
            reference_xy_m: [e.com_m[0], e.com_m[1]],
            com_height_m: reference.com_m[2],
            roll_pitch_rad: [roll, pitch],
        });
        self.last_desired_cop_m = [e.com_m[0], e.com_m[1]];
        Ok(())
    }

    /// Bounding rectangle of both soles' contact rectangles, shrunk.
    fn polygon(&self, soles: &[Isometry3<f64>; 2]) -> Result<SupportPolygon, BalanceError> {
        let f = &self.gains.foot;
        let mut min = [f64::INFINITY; 2];
        let mut max = [f64::NEG_INFINITY; 2];
        for sole in soles {
            for (x, y) in [
                (f.heel_m, -f.half_width_m),
                (f.heel_m, f.half_width_m),
                (f.toe_m, -f.half_width_m),
                (f.toe_m, f.half_width_m),
            ] {
                let p = sole.transform_point(&Point3::new(x, y, 0.0));
                min = [min[0].min(p.x), min[1].min(p.y)];
                max = [max[0].max(p.x), max[1].max(p.y)];
            }
        }
        SupportPolygon::new(min, max)
            .shrunk(self.gains.cop_margin_m)
            .ok_or(BalanceError::InvalidSupport)
    }

    /// One tick over `dt_s` (s); always returns targets (see the module's
    /// "Failure").
    pub fn step(&mut self, model: &Model, m: &BalanceMeasurement, dt_s: f64) -> BalanceOutput {
        let mut out = BalanceOutput {
            joint_position_target_rad: self.held_q_rad,
            joint_velocity_target_rad_s: [0.0; JOINT_COUNT],
            estimate: None,
            desired_cop_m: self.last_desired_cop_m,
            cop_saturated: false,
            sot_cop_m: self.last_desired_cop_m,
            fault: None,
        };
        if let Err(e) = self.try_step(model, m, dt_s, &mut out) {
            out.joint_position_target_rad = self.held_q_rad;
            out.joint_velocity_target_rad_s = [0.0; JOINT_COUNT];
            out.fault = Some(e);
        }
        out
    }

    fn try_step(
        &mut self,
        model: &Model,
        m: &BalanceMeasurement,
        dt_s: f64,
        out: &mut BalanceOutput,
    ) -> Result<(), BalanceError> {
        let l = self.latched.ok_or(BalanceError::NotStarted)?;
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(BalanceError::InvalidTimeStep);
        }
        let e = l
            .estimator
            .estimate(model, m, l.omega)
            .map_err(BalanceError::Estimator)?;
        out.estimate = Some(e);
        let adm = self.admittance.update(
            &AdmittanceInput {
                reference_dcm: l.reference_xy_m,
                reference_dcm_rate: [0.0; 2],
                reference_cop: l.reference_xy_m,
                dcm: e.dcm_m,
                dcm_rate: [0.0; 2],
                omega: l.omega,
                support_polygon: l.polygon,
            },
            dt_s,
        );
        if let Some(fault) = adm.fault {
            return Err(BalanceError::Admittance(fault));
        }
        out.desired_cop_m = adm.desired_cop;
        out.cop_saturated = adm.is_saturated();
        self.last_desired_cop_m = adm.desired_cop;
        let anchor = l.estimator.anchor();
        let r = reference_base(model, anchor, &self.target_q_rad, &self.target_qd_rad_s)?;
        // CoM admittance: the reference CoM accelerates towards the
        // measured CoP error, damped; encoded as the CoP of the SoT's LIP
        // row `c'' = omega^2 (c - u)`.
        let measured = e.cop_m.unwrap_or(adm.desired_cop);
        let g = &self.gains;
        let mut sot_cop = [0.0; 2];
        for (k, u) in sot_cop.iter_mut().enumerate() {
            let (um, ud) = (get(&measured, k), get(&adm.desired_cop, k));
            let (c, cd) = (get3(&r.com_m, k), get3(&r.com_velocity_m_s, k));
            let a = g.com_admittance_gain * (um - ud) - g.com_admittance_damping * cd;
            *u = c - a / (l.omega * l.omega);
        }
        out.sot_cop_m = sot_cop;
        let (pelvis, nu) = (r.pelvis, r.nu);
        let [left, right] = *anchor;
        let input = WbcInput {
            pelvis,
            q: self.target_q_rad,
            nu,
            stack: Stack::DoubleSupport(DoubleSupportStack {
                left: FootReference::fixed(left),
                right: FootReference::fixed(right),
            }),
            balance: BalanceReference {
                desired_cop: sot_cop,
                omega: l.omega,
                com_height_m: l.com_height_m,
                com_height_velocity_m_s: 0.0,
                pelvis_roll_pitch_rad: l.roll_pitch_rad,
                pelvis_rate_rad_s: [0.0; 2],
                pelvis_yaw_rad: None,
                standing_configuration_rad: self.standing_rad,
            },
            dt_s,
        };
        self.sot
            .process(model, &input, &mut self.wbc_out)
            .map_err(BalanceError::Wbc)?;
        self.held_q_rad = self.wbc_out.joint_position_target_rad;
        self.target_q_rad = self.wbc_out.joint_position_target_rad;
        self.target_qd_rad_s = self.wbc_out.joint_velocity_target_rad_s;
        out.joint_position_target_rad = self.wbc_out.joint_position_target_rad;
        out.joint_velocity_target_rad_s = self.wbc_out.joint_velocity_target_rad_s;
        Ok(())
    }
}

fn get(v: &[f64; 2], k: usize) -> f64 {
    v.get(k).copied().unwrap_or(0.0)
}

fn get3(v: &[f64; 3], k: usize) -> f64 {
    v.get(k).copied().unwrap_or(0.0)
}
