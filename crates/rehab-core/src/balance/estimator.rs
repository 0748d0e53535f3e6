//! Floating-base estimator in double support: pelvis pose and twist, CoM,
//! CoM velocity, DCM and measured CoP from the joint encoders, the IMU
//! (orientation, gyro) and the foot force sensors, with both soles assumed
//! flat on the ground at known world poses (the *anchor*).
//!
//! ```text
//! R      = R_imu                                  (pelvis orientation)
//! p      = mean_k (s_k^anchor - s_k(R, 0, q))     (pelvis position, m)
//! w      = R gyro                                 (world angular velocity, rad/s)
//! v      = argmin sum_k |J_k,lin (v, w, q')|^2 = -mean_k J_k,lin (0, w, q')
//! c, c'  = FK(p, R, q), J_c nu                    (m, m/s)
//! xi     = c_xy + c'_xy / omega                   (DCM, m)
//! u      = sum_k F_k u_k / sum_k F_k              (measured CoP, m)
//! ```
//!
//! `s_k(R, 0, q)` is the sole position given by the forward kinematics with
//! the pelvis at the origin; the linear rows of the contact constraint
//! `J_k nu = 0` have an identity block on `v`, so their least-squares
//! solution is the mean of the two feet's values (the angular rows do not
//! involve `v`; `w` is the gyro's).
//!
//! In single support ([`Contact::Only`]) the means run over the support
//! foot alone: the swinging sole's anchor is ignored until
//! [`FloatingBaseEstimator::set_anchor`] puts it where it landed.

use core::fmt;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::kinematics::{KinematicsError, Model, Side, DOF, JOINT_COUNT};

/// Smallest total normal force (N) for which a CoP is reported.
pub const MIN_COP_FORCE_N: f64 = 10.0;
/// Smallest normal force (N) for which a foot's CoP enters the mean.
pub const MIN_FOOT_FORCE_N: f64 = 1.0;

/// One tick of sensor data, as the device reports it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BalanceMeasurement {
    /// Joint angles (rad), model order.
    pub q_rad: [f64; JOINT_COUNT],
    /// Joint rates (rad/s).
    pub qd_rad_s: [f64; JOINT_COUNT],
    /// Pelvis orientation from the IMU, `(w, x, y, z)`, world z up.
    pub imu_quaternion_wxyz: [f64; 4],
    /// Gyroscope, pelvis frame (rad/s).
    pub gyro_rad_s: [f64; 3],
    /// Normal force of each foot (N), left then right.
    pub foot_force_n: [f64; 2],
    /// CoP of each foot (m, world x, y); may be NaN for an unloaded foot.
    pub foot_cop_m: [[f64; 2]; 2],
}

/// Why the estimator refused its input.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EstimatorError {
    /// Joint angles/rates, the IMU quaternion or the gyro hold a NaN or an
    /// infinity, or the quaternion has (almost) zero norm.
    NonFiniteMeasurement,
    /// `omega` is not finite or not > 0.
    InvalidOmega,
    /// An anchor pose is not finite.
    InvalidAnchor,
    /// Forward kinematics refused the configuration.
    Kinematics(KinematicsError),
    /// The estimate came out non-finite.
    NonFiniteEstimate,
}

impl fmt::Display for EstimatorError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFiniteMeasurement => write!(f, "measurement is not finite"),
            Self::InvalidOmega => write!(f, "omega must be finite and > 0"),
            Self::InvalidAnchor => write!(f, "anchor sole pose is not finite"),
            Self::Kinematics(e) => write!(f, "estimator kinematics: {e}"),
            Self::NonFiniteEstimate => write!(f, "estimate is not finite"),
        }
    }
}

impl core::error::Error for EstimatorError {}

impl From<KinematicsError> for EstimatorError {
    fn from(e: KinematicsError) -> Self {
        Self::Kinematics(e)
    }
}

/// The floating-base state of one tick (world frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FloatingBaseEstimate {
    /// Pelvis pose.
    pub pelvis: Isometry3<f64>,
    /// Generalized velocity (18): pelvis linear (m/s), angular (rad/s),
    /// both world frame, then the 12 joint rates (rad/s).
    pub nu: [f64; DOF],
    /// Whole-body CoM (m).
    pub com_m: [f64; 3],
    /// CoM velocity `J_c nu` (m/s).
    pub com_velocity_m_s: [f64; 3],
    /// DCM `xi = c + c'/omega` (m, x, y).
    pub dcm_m: [f64; 2],
    /// Measured CoP (m, x, y); `None` below [`MIN_COP_FORCE_N`].
    pub cop_m: Option<[f64; 2]>,
    /// Disagreement of the two feet on the pelvis position,
    /// `|(a_L - s_L) - (a_R - s_R)|` (m): 0 if both soles sit at their
    /// anchors; grows when a foot slips or rocks.
    pub sole_mismatch_m: f64,
    /// Disagreement of the two feet on the base velocity (m/s).
    pub velocity_mismatch_m_s: f64,
}

/// The soles the estimate rests on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Contact {
    /// Both soles on their anchors (double support).
    Both,
    /// Only this sole on its anchor (single support).
    Only(Side),
}

/// The anchored estimator (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FloatingBaseEstimator {
    anchor: [Isometry3<f64>; 2],
}

/// The pelvis rotation of a measurement, or why not.
pub(crate) fn imu_rotation(m: &BalanceMeasurement) -> Result<UnitQuaternion<f64>, EstimatorError> {
    let [w, x, y, z] = m.imu_quaternion_wxyz;
    let quat = nalgebra::Quaternion::new(w, x, y, z);
    let norm = quat.norm();
    if !(norm.is_finite() && norm > 1e-6) {
        return Err(EstimatorError::NonFiniteMeasurement);
    }
    Ok(UnitQuaternion::new_normalize(quat))
}

fn measurement_is_finite(m: &BalanceMeasurement) -> bool {
    m.q_rad
        .iter()
        .chain(m.qd_rad_s.iter())
        .chain(m.gyro_rad_s.iter())
        .chain(m.imu_quaternion_wxyz.iter())
        .all(|v| v.is_finite())
}

/// Yaw-only rotation with the heading of `r`'s x axis.
fn level(r: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    let x = r * Vector3::x();
    let yaw = if x.x.abs() + x.y.abs() > 1e-9 {
        libm::atan2(x.y, x.x)
    } else {
        0.0
    };
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
}

impl FloatingBaseEstimator {
    /// An estimator with given world sole poses (left, right).
    ///
    /// # Errors
    /// [`EstimatorError::InvalidAnchor`] for a non-finite pose.
    pub fn from_soles(soles: [Isometry3<f64>; 2]) -> Result<Self, EstimatorError> {
        let finite = soles.iter().all(|s| {
            s.translation.vector.iter().all(|v| v.is_finite())
                && s.rotation.coords.iter().all(|v| v.is_finite())
        });
        if !finite {
            return Err(EstimatorError::InvalidAnchor);
        }
        Ok(Self { anchor: soles })
    }

    /// Latches the anchor from a first measurement: the soles' FK with the
    /// IMU orientation and the pelvis at `(x, y) = pelvis_xy_m`, then laid
    /// flat on the ground `z = ground_z_m` (heading kept, roll and pitch
    /// zeroed).
    ///
    /// # Errors
    /// Non-finite measurement or offsets, kinematics.
    pub fn anchored(
        model: &Model,
        m: &BalanceMeasurement,
        pelvis_xy_m: [f64; 2],
        ground_z_m: f64,
    ) -> Result<Self, EstimatorError> {
        if !(measurement_is_finite(m)
            && pelvis_xy_m.iter().all(|v| v.is_finite())
            && ground_z_m.is_finite())
        {
            return Err(EstimatorError::NonFiniteMeasurement);
        }
        let r = imu_rotation(m)?;
        let pelvis =
            Isometry3::from_parts(Translation3::new(pelvis_xy_m[0], pelvis_xy_m[1], 0.0), r);
        let kin = model.forward(&pelvis, &m.q_rad)?;
        let flat = |side: Side| {
            let s = kin.foot_pose(side);
            let t = s.translation.vector;
            Isometry3::from_parts(Translation3::new(t.x, t.y, ground_z_m), level(&s.rotation))
        };
        Self::from_soles([flat(Side::Left), flat(Side::Right)])
    }

    /// The anchored sole poses (left, right), world frame.
    pub fn anchor(&self) -> &[Isometry3<f64>; 2] {
        &self.anchor
    }

    /// One estimate; `omega` (rad/s) defines the DCM.
    ///
    /// # Errors
    /// See [`EstimatorError`].
    pub fn estimate(
        &self,
        model: &Model,
        m: &BalanceMeasurement,
        omega: f64,
    ) -> Result<FloatingBaseEstimate, EstimatorError> {
        self.estimate_on(model, m, omega, Contact::Both)
    }

    /// Moves the anchor of `side` to `sole` (world), e.g. where a swing
    /// foot landed.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidAnchor`] for a non-finite pose; the anchor
    /// is then unchanged.
    pub fn set_anchor(&mut self, side: Side, sole: Isometry3<f64>) -> Result<(), EstimatorError> {
        let finite = sole.translation.vector.iter().all(|v| v.is_finite())
            && sole.rotation.coords.iter().all(|v| v.is_finite());
        if !finite {
            return Err(EstimatorError::InvalidAnchor);
        }
        if let Some(a) = self.anchor.get_mut(side.index()) {
            *a = sole;
        }
        Ok(())
    }

    /// [`Self::estimate`] resting on the soles of `contact` only. The
    /// mismatch figures compare both feet whatever `contact` is.
    ///
    /// # Errors
    /// As [`Self::estimate`].
    pub fn estimate_on(
        &self,
        model: &Model,
        m: &BalanceMeasurement,
        omega: f64,
        contact: Contact,
    ) -> Result<FloatingBaseEstimate, EstimatorError> {
        let left_weight = match contact {
            Contact::Both => 0.5,
            Contact::Only(Side::Left) => 1.0,
            Contact::Only(Side::Right) => 0.0,
        };
        self.estimate_resting(model, m, omega, left_weight)
    }

    /// The estimate with the share `w` (0 to 1) on the left sole.
    fn estimate_resting(
        &self,
        model: &Model,
        m: &BalanceMeasurement,
        omega: f64,
        w: f64,
    ) -> Result<FloatingBaseEstimate, EstimatorError> {
        if !(omega.is_finite() && omega > 0.0) {
            return Err(EstimatorError::InvalidOmega);
        }
        if !measurement_is_finite(m) {
            return Err(EstimatorError::NonFiniteMeasurement);
        }
        let r = imu_rotation(m)?;
        // Position: soles' FK with the pelvis at the origin.
        let at_origin = Isometry3::from_parts(Translation3::identity(), r);
        let kin0 = model.forward(&at_origin, &m.q_rad)?;
        let offset = |side: Side| {
            let k = side.index();
            let a = self
                .anchor
                .get(k)
                .map_or(Vector3::zeros(), |a| a.translation.vector);
            a - kin0.foot_pose(side).translation.vector
        };
        let (dl, dr) = (offset(Side::Left), offset(Side::Right));
        let mean = |l: Vector3<f64>, r: Vector3<f64>| l * w + r * (1.0 - w);
        let p = mean(dl, dr);
        let pelvis = Isometry3::from_parts(Translation3::from(p), r);
        let kin = model.forward(&pelvis, &m.q_rad)?;

        // Velocity: world angular rate from the gyro, linear by least
        // squares on the linear contact rows.
        let w = r * Vector3::from(m.gyro_rad_s);
        let mut nu = [0.0; DOF];
        for (n, x) in nu.iter_mut().skip(3).zip(w.iter()) {
            *n = *x;
        }
        for (n, x) in nu.iter_mut().skip(6).zip(m.qd_rad_s.iter()) {
            *n = *x;
        }
        let nu_vec = nalgebra::SVector::<f64, DOF>::from_row_slice(&nu);
        let foot_linear = |side: Side| {
            let twist = model.foot_jacobian(&kin, side) * nu_vec;
            Vector3::new(twist[0], twist[1], twist[2])
        };
        let (vl, vr) = (foot_linear(Side::Left), foot_linear(Side::Right));
        let v = -mean(vl, vr);
        for (n, x) in nu.iter_mut().zip(v.iter()) {
            *n = *x;
        }
        let nu_vec = nalgebra::SVector::<f64, DOF>::from_row_slice(&nu);
        let c = kin.com();
        let cd = model.com_jacobian(&kin) * nu_vec;
        let dcm = [c.x + cd.x / omega, c.y + cd.y / omega];

        let cop = measured_cop(m);
        let estimate = FloatingBaseEstimate {
            pelvis,
            nu,
            com_m: [c.x, c.y, c.z],
            com_velocity_m_s: [cd.x, cd.y, cd.z],
            dcm_m: dcm,
            cop_m: cop,
            sole_mismatch_m: (dl - dr).norm(),
            velocity_mismatch_m_s: (vl - vr).norm(),
        };
        let finite = p.iter().all(|x| x.is_finite())
            && nu.iter().all(|x| x.is_finite())
            && estimate.com_m.iter().all(|x| x.is_finite())
            && estimate.com_velocity_m_s.iter().all(|x| x.is_finite())
            && dcm.iter().all(|x| x.is_finite());
        if !finite {
            return Err(EstimatorError::NonFiniteEstimate);
        }
        Ok(estimate)
    }
}

/// Force-weighted mean of the loaded feet's CoPs (m); `None` if the total
/// force of feet with finite CoPs is below [`MIN_COP_FORCE_N`].
pub fn measured_cop(m: &BalanceMeasurement) -> Option<[f64; 2]> {
    let mut total = 0.0;
    let mut sum = [0.0; 2];
    for (f, u) in m.foot_force_n.iter().zip(m.foot_cop_m.iter()) {
        if f.is_finite() && *f >= MIN_FOOT_FORCE_N && u.iter().all(|x| x.is_finite()) {
            total += f;
            sum[0] += f * u[0];
            sum[1] += f * u[1];
        }
    }
    if total.is_finite() && total >= MIN_COP_FORCE_N {
        let cop = [sum[0] / total, sum[1] / total];
        cop.iter().all(|x| x.is_finite()).then_some(cop)
    } else {
        None
    }
}
