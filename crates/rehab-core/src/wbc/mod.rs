//! Stack of tasks on the support leg: the admittance scheme of the seed
//! paper's Appendix A (adapted from Caron et al., ICRA 2019), turning the
//! desired CoP `u_d` of Eq. (7) into joint targets `(q*, q*')` tracked by
//! the high-gain PD of Eq. (8).
//!
//! The decision variable is the generalized acceleration `nu_dot` (18):
//! pelvis linear acceleration (m/s^2) and angular acceleration (rad/s^2),
//! both in the world frame, then the 12 joint accelerations (rad/s^2), left
//! leg first (see [`crate::kinematics`]). Each task is a set of rows
//! `J nu_dot = a_des - Jdot nu`, and the levels are solved in strict
//! priority ([`solver`]):
//!
//! | level | SoT1 (double support, [`DoubleSupportStack`]) | SoT2 (single support, [`SingleSupportStack`]) | rows |
//! |---|---|---|---|
//! | 0 | both soles, 6D pose + twist | support sole 6D + swing-leg joints to `P(sigma*)`, `sigma_dot* T(sigma*)` | 12 |
//! | 1 | CoM: `c_xy'' = omega^2 (c_xy - u_d)` (Eq. 6), height PD | same | 3 |
//! | 2 | pelvis roll and pitch (world angular acceleration x, y), and yaw if held ([`BalanceReference::pelvis_yaw_rad`]) | same | 2 or 3 |
//! | 3 | standing articular configuration (12 joints) | same | 12 |
//!
//! # Task accelerations
//!
//! - Sole (m, rad, world frame): `a_des = a_ref + Kp e + Kd (v_ref - v)`
//!   with `e = (p_ref - p, log(R_ref R^T))` (rotation vector, rad) and
//!   `v = J_sole nu` (linear m/s, angular rad/s).
//! - CoM: `c_xy'' = omega^2 (c_xy - u_d)` (LIP, Eq. 6, `omega` in rad/s,
//!   `u_d` the [`BalanceReference::desired_cop`] in m), and
//!   `c_z'' = kp (z_ref - c_z) + kd (z_ref' - c_z')`.
//! - Pelvis: target orientation `Rz(yaw) Ry(pitch_ref) Rx(roll_ref)` with the
//!   current yaw; `w_xy' = kp log(R_target R^T)_xy + kd (w_ref_xy - w_xy)`.
//! - Joints (swing leg, standing posture):
//!   `q'' = ff + kp (q_ref - q) + kd (q_ref' - q')`.
//!
//! # Drift term `Jdot nu`
//!
//! For the soles and the CoM, `Jdot nu` is the central difference of
//! `J nu` along the configuration curve `q(t) = q (+) t nu` (base moved by
//! `p + t v`, `exp(t [w]) R`, joints `q + t q'`), on which `nu` is
//! constant, so `d/dt (J nu) = Jdot nu` exactly:
//!
//! ```text
//! Jdot nu ~ (J(q (+) h nu) - J(q (-) h nu)) nu / (2 h),   h = DRIFT_STEP_S
//! ```
//!
//! Truncation error `O(h^2 |nu|^3)`, rounding `O(eps |J nu| / h)`: about
//! `1e-8` of the drift for `|nu| ~ 1` with `h = 1e-4 s` (a unit test checks
//! it against the second difference of the CoM position). The pelvis and
//! joint rows are constant selections: no drift.
//!
//! # Targets
//!
//! The 12 joint accelerations are integrated from the previous targets
//! (semi-implicit Euler, `dt` in s): `q*' += dt q''`, `q* += dt q*'`. In
//! single support the support-leg half feeds Eq. (8); the swing-leg half is
//! available but the swing leg is driven by the Virtual Guide (Eq. 3).
//!
//! # Failure
//!
//! Non-finite inputs, bad `omega`/`dt`/gains, a failed SVD or a non-finite
//! result return a [`WbcError`]; the targets and the output are then left
//! untouched so that the caller can hold the previous targets.
//!
//! # Gains ([`WbcGains`])
//!
//! | gain | default | effect |
//! |---|---|---|
//! | `sole_kp` | 400 1/s^2 | Stiffness of the sole pose tasks (level 0). With the feet on the ground the error stays near zero; higher rejects integration drift faster but amplifies pose noise. |
//! | `sole_kd` | 40 1/s | Damping of the sole tasks (critical for `sole_kp`: `2 sqrt(kp)`). |
//! | `swing_kp` | 400 1/s^2 | Stiffness of the swing-leg joint tracking of `P(sigma*)` (SoT2 level 0). |
//! | `swing_kd` | 40 1/s | Damping of the swing-leg joint tracking, towards `sigma_dot* T(sigma*)`. |
//! | `com_height_kp` | 100 1/s^2 | CoM height stiffness (level 1, z row). The x, y rows have no gain: they are the LIP Eq. (6) with `u_d`. |
//! | `com_height_kd` | 20 1/s | CoM height damping (critical). |
//! | `pelvis_kp` | 100 1/s^2 | Pelvis roll/pitch stiffness (level 2). Higher keeps the trunk upright harder, using the nullspace left by the CoM. |
//! | `pelvis_kd` | 20 1/s | Pelvis roll/pitch damping (critical). |
//! | `posture_kp` | 10 1/s^2 | Pull towards the standing configuration (level 3): only resolves the redundancy (about one DoF remains), low so it never fights the upper levels' numerics. |
//! | `posture_kd` | 6.3 1/s | Posture damping (about critical). |
//! | `joint_limit_margin_rad` | none | Joint ranges at level 0: a joint within this margin of a limit, or that would reach it while braking, gets a row there (at most 4, the closest first). Off by default (the strict Appendix A stack); the whole-body walk keeps 0.03 rad: without it the reference model stretched the rear knee past 0 and then bent the support knee backwards. |
//! | `joint_limit_kp`, `joint_limit_kd` | 400 1/s^2, 40 1/s | Push back out of the margin, and braking towards it. |
//! | `damping` | 1e-6 | Least-squares damping of each level: the strict hierarchy by default; the whole-body walk uses more, so that a stretched knee (a nearly singular leg) cannot ask for unbounded accelerations. |

mod solver;
mod tasks;

#[cfg(test)]
mod tests;

use core::fmt;

use nalgebra::{Isometry3, SVector};

pub use solver::{
    solve_hierarchy, solve_hierarchy_damped, HierarchySolution, Level, Tasks, LEVELS,
    MAX_LIMIT_ROWS, MAX_ROWS, SVD_EPS, SVD_MAX_ITERATIONS, WBC_DAMPING, WBC_RANK_THRESHOLD,
};
pub use tasks::{build_tasks, DRIFT_STEP_S};

use crate::kinematics::{KinematicsError, Model, Side, DOF, JOINT_COUNT, LEG_JOINTS};

/// Why the stack of tasks refused its input or failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WbcError {
    /// The measured pelvis pose, joint angles or generalized velocity hold
    /// a NaN or an infinity.
    NonFiniteState,
    /// A reference (sole pose/twist/acceleration, CoP, CoM height, pelvis
    /// attitude, swing-leg or standing joint target) is not finite.
    NonFiniteReference,
    /// `omega` is not finite or not > 0.
    InvalidOmega,
    /// `dt` is not finite or not > 0.
    InvalidTimeStep,
    /// A gain is not finite or < 0.
    InvalidGains,
    /// Forward kinematics refused a (perturbed) configuration.
    Kinematics(KinematicsError),
    /// A task of this level has a non-finite Jacobian or target (overflow
    /// in the task construction).
    NonFiniteTask {
        /// Level 0 to 3.
        level: usize,
    },
    /// The eigenproblem of this level did not converge within
    /// [`SVD_MAX_ITERATIONS`].
    DecompositionFailed {
        /// Level 0 to 3.
        level: usize,
    },
    /// The accelerations, residuals or integrated targets are not finite.
    NonFiniteSolution,
}

impl fmt::Display for WbcError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFiniteState => write!(f, "measured state is not finite"),
            Self::NonFiniteReference => write!(f, "a task reference is not finite"),
            Self::InvalidOmega => write!(f, "omega must be finite and > 0"),
            Self::InvalidTimeStep => write!(f, "time step must be finite and > 0"),
            Self::InvalidGains => write!(f, "gains must be finite and >= 0"),
            Self::Kinematics(e) => write!(f, "kinematics: {e}"),
            Self::NonFiniteTask { level } => write!(f, "level {level} task is not finite"),
            Self::DecompositionFailed { level } => {
                write!(f, "decomposition of level {level} did not converge")
            }
            Self::NonFiniteSolution => write!(f, "solution is not finite"),
        }
    }
}

impl core::error::Error for WbcError {}

impl From<KinematicsError> for WbcError {
    fn from(e: KinematicsError) -> Self {
        Self::Kinematics(e)
    }
}

/// PD gains of the tasks (see the table in the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "settings",
    derive(serde::Serialize, serde::Deserialize, schemars::JsonSchema),
    serde(deny_unknown_fields)
)]
pub struct WbcGains {
    /// Sole pose stiffness (1/s^2), linear and angular rows.
    pub sole_kp: f64,
    /// Sole damping (1/s).
    pub sole_kd: f64,
    /// Swing-leg joint stiffness (1/s^2).
    pub swing_kp: f64,
    /// Swing-leg joint damping (1/s).
    pub swing_kd: f64,
    /// CoM height stiffness (1/s^2).
    pub com_height_kp: f64,
    /// CoM height damping (1/s).
    pub com_height_kd: f64,
    /// Pelvis roll/pitch stiffness (1/s^2).
    pub pelvis_kp: f64,
    /// Pelvis roll/pitch damping (1/s).
    pub pelvis_kd: f64,
    /// Standing-configuration stiffness (1/s^2).
    pub posture_kp: f64,
    /// Standing-configuration damping (1/s).
    pub posture_kd: f64,
    /// Damping `lambda` of each level's least squares (see
    /// [`solve_hierarchy_damped`]; default [`WBC_DAMPING`], the strict
    /// hierarchy).
    pub damping: f64,
    /// Joint ranges kept at level 0 (rad inside the model's limits;
    /// infinite: none): a joint closer than this to a limit, or that would
    /// reach it while braking at `joint_limit_kd`, gets a row at level 0.
    pub joint_limit_margin_rad: f64,
    /// Stiffness (1/s^2) of a joint-limit row, pushing back out of the
    /// margin.
    pub joint_limit_kp: f64,
    /// Damping (1/s) of a joint-limit row: its braking.
    pub joint_limit_kd: f64,
}

impl Default for WbcGains {
    fn default() -> Self {
        Self {
            sole_kp: 400.0,
            sole_kd: 40.0,
            swing_kp: 400.0,
            swing_kd: 40.0,
            com_height_kp: 100.0,
            com_height_kd: 20.0,
            pelvis_kp: 100.0,
            pelvis_kd: 20.0,
            posture_kp: 10.0,
            posture_kd: 6.3,
            damping: WBC_DAMPING,
            joint_limit_margin_rad: f64::INFINITY,
            joint_limit_kp: 400.0,
            joint_limit_kd: 40.0,
        }
    }
}

impl WbcGains {
    fn is_valid(&self) -> bool {
        [
            self.sole_kp,
            self.sole_kd,
            self.swing_kp,
            self.swing_kd,
            self.com_height_kp,
            self.com_height_kd,
            self.pelvis_kp,
            self.pelvis_kd,
            self.posture_kp,
            self.posture_kd,
            self.damping,
            self.joint_limit_kp,
            self.joint_limit_kd,
        ]
        .iter()
        .all(|g| g.is_finite() && *g >= 0.0)
            && (self.joint_limit_margin_rad >= 0.0)
    }
}

/// Reference of one sole frame (world frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootReference {
    /// Sole pose.
    pub pose: Isometry3<f64>,
    /// Sole twist: linear (m/s) then angular (rad/s) velocity.
    pub velocity: [f64; 6],
    /// Feedforward acceleration: linear (m/s^2) then angular (rad/s^2).
    pub acceleration: [f64; 6],
}

impl FootReference {
    /// A sole held still at `pose`.
    pub fn fixed(pose: Isometry3<f64>) -> Self {
        Self {
            pose,
            velocity: [0.0; 6],
            acceleration: [0.0; 6],
        }
    }

    fn is_finite(&self) -> bool {
        self.pose.translation.vector.iter().all(|v| v.is_finite())
            && self.pose.rotation.coords.iter().all(|v| v.is_finite())
            && self.velocity.iter().all(|v| v.is_finite())
            && self.acceleration.iter().all(|v| v.is_finite())
    }
}

/// SoT1 level 0: both soles tracked (the support foot and the foot about
/// to swing or just landed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DoubleSupportStack {
    /// Left sole reference.
    pub left: FootReference,
    /// Right sole reference.
    pub right: FootReference,
}

/// SoT2 level 0: the support sole and the swing leg's joints.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SingleSupportStack {
    /// The support leg.
    pub support: Side,
    /// Support sole reference.
    pub support_foot: FootReference,
    /// Swing-leg joint position `P(sigma*)` (rad), in leg joint order.
    pub swing_position_rad: [f64; LEG_JOINTS],
    /// Swing-leg joint velocity `sigma_dot* T(sigma*)` (rad/s).
    pub swing_velocity_rad_s: [f64; LEG_JOINTS],
    /// Feedforward swing-leg joint acceleration (rad/s^2), e.g.
    /// `sigma_ddot* T + sigma_dot*^2 dT/dsigma`; zeros if unknown.
    pub swing_acceleration_rad_s2: [f64; LEG_JOINTS],
}

/// Which stack, with its level-0 references.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stack {
    /// SoT1.
    DoubleSupport(DoubleSupportStack),
    /// SoT2.
    SingleSupport(SingleSupportStack),
}

/// References of levels 1 to 3, common to both stacks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BalanceReference {
    /// `u_d`, the CoP asked by the admittance, Eq. (7) (m, world x, y).
    pub desired_cop: [f64; 2],
    /// LIP frequency `omega = sqrt(g / c_z)` (rad/s), > 0.
    pub omega: f64,
    /// CoM height reference (m, world z).
    pub com_height_m: f64,
    /// CoM vertical velocity reference (m/s).
    pub com_height_velocity_m_s: f64,
    /// Pelvis roll and pitch references (rad, ZYX Euler angles).
    pub pelvis_roll_pitch_rad: [f64; 2],
    /// Reference world angular velocity of the pelvis, x and y (rad/s).
    pub pelvis_rate_rad_s: [f64; 2],
    /// Pelvis yaw held at level 2 (rad, ZYX), or `None` to leave it free
    /// (Appendix A's roll and pitch only). In single support a free yaw
    /// is the cheapest way for the CoM row to move the CoM (the support
    /// hip's rotation swings the whole body): measured on the rapier
    /// plant, it turned the pelvis 0.7 rad in one step.
    pub pelvis_yaw_rad: Option<f64>,
    /// Standing articular configuration (rad), from the nominal gait.
    pub standing_configuration_rad: [f64; JOINT_COUNT],
}

/// Everything one call of [`StackOfTasks::process`] needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WbcInput {
    /// Estimated pelvis pose (world).
    pub pelvis: Isometry3<f64>,
    /// Measured joint angles (rad).
    pub q: [f64; JOINT_COUNT],
    /// Generalized velocity `nu` (18, see [`crate::kinematics`]).
    pub nu: [f64; DOF],
    /// The stack and its level-0 references.
    pub stack: Stack,
    /// Levels 1 to 3 references.
    pub balance: BalanceReference,
    /// Integration step of the targets (s), > 0.
    pub dt_s: f64,
}

/// What one call of [`StackOfTasks::process`] produces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WbcOutput {
    /// Target generalized acceleration `nu_dot` (18).
    pub acceleration: [f64; DOF],
    /// Joint position targets `q*` (rad) after this step.
    pub joint_position_target_rad: [f64; JOINT_COUNT],
    /// Joint velocity targets `q*'` (rad/s) after this step.
    pub joint_velocity_target_rad_s: [f64; JOINT_COUNT],
    /// `||J_k nu_dot - r_k||` of levels 0 to 3 (mixed units).
    pub residuals: [f64; LEVELS],
    /// Rank used at each level.
    pub ranks: [usize; LEVELS],
}

impl Default for WbcOutput {
    fn default() -> Self {
        Self {
            acceleration: [0.0; DOF],
            joint_position_target_rad: [0.0; JOINT_COUNT],
            joint_velocity_target_rad_s: [0.0; JOINT_COUNT],
            residuals: [0.0; LEVELS],
            ranks: [0; LEVELS],
        }
    }
}

/// The stack of tasks with its integrated joint targets.
#[derive(Clone, Debug, PartialEq)]
pub struct StackOfTasks {
    gains: WbcGains,
    position_target_rad: [f64; JOINT_COUNT],
    velocity_target_rad_s: [f64; JOINT_COUNT],
    tasks: Tasks,
    solution: HierarchySolution,
}

impl StackOfTasks {
    /// A stack whose targets start at `(q0, qd0)` (rad, rad/s).
    ///
    /// # Errors
    /// [`WbcError::InvalidGains`] or [`WbcError::NonFiniteState`].
    pub fn new(
        gains: WbcGains,
        q0: &[f64; JOINT_COUNT],
        qd0: &[f64; JOINT_COUNT],
    ) -> Result<Self, WbcError> {
        if !gains.is_valid() {
            return Err(WbcError::InvalidGains);
        }
        let mut s = Self {
            gains,
            position_target_rad: [0.0; JOINT_COUNT],
            velocity_target_rad_s: [0.0; JOINT_COUNT],
            tasks: Tasks::default(),
            solution: HierarchySolution::default(),
        };
        s.reset(q0, qd0)?;
        Ok(s)
    }

    /// Restarts the integration of the targets from `(q0, qd0)`.
    ///
    /// # Errors
    /// [`WbcError::NonFiniteState`]; the targets are then unchanged.
    pub fn reset(
        &mut self,
        q0: &[f64; JOINT_COUNT],
        qd0: &[f64; JOINT_COUNT],
    ) -> Result<(), WbcError> {
        if !q0.iter().chain(qd0.iter()).all(|v| v.is_finite()) {
            return Err(WbcError::NonFiniteState);
        }
        self.position_target_rad = *q0;
        self.velocity_target_rad_s = *qd0;
        Ok(())
    }

    /// The gains.
    pub fn gains(&self) -> &WbcGains {
        &self.gains
    }

    /// The tasks of the last successful or attempted call (for telemetry
    /// and the oracle test).
    pub fn tasks(&self) -> &Tasks {
        &self.tasks
    }

    /// Builds the tasks of `input`, solves the hierarchy and integrates the
    /// joint targets into `out`. Bounded work, no allocation.
    ///
    /// # Errors
    /// See [`WbcError`]; on error the targets and `out` are unchanged.
    pub fn process(
        &mut self,
        model: &Model,
        input: &WbcInput,
        out: &mut WbcOutput,
    ) -> Result<(), WbcError> {
        if !(input.dt_s.is_finite() && input.dt_s > 0.0) {
            return Err(WbcError::InvalidTimeStep);
        }
        build_tasks(model, input, &self.gains, &mut self.tasks)?;
        solve_hierarchy_damped(&self.tasks, self.gains.damping, &mut self.solution)?;
        let acc: SVector<f64, DOF> = self.solution.acceleration;
        let mut q_t = self.position_target_rad;
        let mut qd_t = self.velocity_target_rad_s;
        for ((q, qd), a) in q_t.iter_mut().zip(qd_t.iter_mut()).zip(acc.iter().skip(6)) {
            *qd += input.dt_s * a;
            *q += input.dt_s * *qd;
        }
        if !q_t.iter().chain(qd_t.iter()).all(|v| v.is_finite()) {
            return Err(WbcError::NonFiniteSolution);
        }
        self.position_target_rad = q_t;
        self.velocity_target_rad_s = qd_t;
        for (o, a) in out.acceleration.iter_mut().zip(acc.iter()) {
            *o = *a;
        }
        out.joint_position_target_rad = q_t;
        out.joint_velocity_target_rad_s = qd_t;
        out.residuals = self.solution.residuals;
        out.ranks = self.solution.ranks;
        Ok(())
    }
}
