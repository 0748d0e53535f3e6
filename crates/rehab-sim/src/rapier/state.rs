//! The plant's state as the controller sees it: joint encoders (rad,
//! rad/s), applied torques (N m), pelvis pose and twist, an IMU on the
//! pelvis, foot forces (N) and CoPs (m), the whole-body CoM (m, m/s) and a
//! fall flag. World frame: z up, ground at z = 0.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rehab_core::kinematics::JOINT_COUNT;

use super::contact::{combined_cop, FootContact};

/// Pelvis tilt (angle between the pelvis z axis and the vertical) above
/// which the robot counts as fallen (rad): 45 deg.
pub const FALL_TILT_RAD: f64 = core::f64::consts::FRAC_PI_4;
/// Pelvis height (m, pelvis frame origin above the ground) below which the
/// robot counts as fallen. Standing, the pelvis is about 1.02 m high; a
/// 110 deg knee flexion on both legs still keeps it above 0.6 m.
pub const FALL_PELVIS_HEIGHT_M: f64 = 0.5;

/// An IMU on the pelvis frame origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Imu {
    /// Gyroscope: angular velocity in the pelvis frame (rad/s).
    pub gyro_rad_s: [f64; 3],
    /// Accelerometer: specific force `R^T (a - g)` in the pelvis frame
    /// (m/s^2); standing still it reads `+9.81` along the pelvis z.
    pub accelerometer_m_s2: [f64; 3],
    /// Linear acceleration of the pelvis origin in the world frame, gravity
    /// excluded (m/s^2), by finite difference over one tick.
    pub linear_acceleration_world_m_s2: [f64; 3],
}

/// The plant's state after a step.
#[derive(Clone, Debug, PartialEq)]
pub struct PlantState {
    /// Simulated time (s).
    pub time_s: f64,
    /// Steps taken.
    pub tick: u64,
    /// Joint angles (rad), model order.
    pub joint_positions_rad: [f64; JOINT_COUNT],
    /// Joint rates (rad/s), from the multibody's generalized velocity.
    pub joint_velocities_rad_s: [f64; JOINT_COUNT],
    /// Torques applied during the last step (N m), after clamping.
    pub applied_torques_nm: [f64; JOINT_COUNT],
    /// Pelvis frame origin (m, world).
    pub pelvis_position_m: [f64; 3],
    /// Pelvis orientation, unit quaternion `(w, x, y, z)`.
    pub pelvis_quaternion_wxyz: [f64; 4],
    /// Pelvis origin linear velocity (m/s, world).
    pub pelvis_linear_velocity_m_s: [f64; 3],
    /// Pelvis angular velocity (rad/s, world).
    pub pelvis_angular_velocity_rad_s: [f64; 3],
    /// The pelvis IMU.
    pub imu: Imu,
    /// Foot contacts (left, right).
    pub feet: [FootContact; 2],
    /// Whole-body CoM (m, world), from the model's FK.
    pub com_position_m: [f64; 3],
    /// Whole-body CoM velocity (m/s, world), from the model's CoM Jacobian.
    pub com_velocity_m_s: [f64; 3],
    /// Pelvis tilt above [`FALL_TILT_RAD`] or height below
    /// [`FALL_PELVIS_HEIGHT_M`].
    pub fallen: bool,
}

impl PlantState {
    /// The pelvis pose as an isometry.
    pub fn pelvis_pose(&self) -> Isometry3<f64> {
        let [w, x, y, z] = self.pelvis_quaternion_wxyz;
        Isometry3::from_parts(
            Translation3::from(Vector3::from(self.pelvis_position_m)),
            UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
        )
    }

    /// Sum of both feet's normal forces (N).
    pub fn total_normal_force_n(&self) -> f64 {
        self.feet.iter().map(|f| f.normal_force_n).sum()
    }

    /// Force-weighted CoP of both feet (m, world); `None` in flight.
    pub fn cop_world_m(&self) -> Option<[f64; 3]> {
        combined_cop(&self.feet)
    }

    /// Pelvis tilt: angle between its z axis and the vertical (rad).
    pub fn pelvis_tilt_rad(&self) -> f64 {
        let z = self.pelvis_pose().rotation * Vector3::z();
        z.z.clamp(-1.0, 1.0).acos()
    }
}

/// The fall test of [`PlantState::fallen`].
pub fn is_fallen(pelvis: &Isometry3<f64>) -> bool {
    let z = pelvis.rotation * Vector3::z();
    z.z.clamp(-1.0, 1.0).acos() > FALL_TILT_RAD || pelvis.translation.z < FALL_PELVIS_HEIGHT_M
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fall_thresholds() {
        let up = Isometry3::translation(0.0, 0.0, 1.0);
        assert!(!is_fallen(&up));
        assert!(is_fallen(&Isometry3::translation(0.0, 0.0, 0.49)));
        let tilt = |a: f64| {
            Isometry3::from_parts(
                Translation3::new(0.0, 0.0, 1.0),
                UnitQuaternion::from_axis_angle(&Vector3::y_axis(), a),
            )
        };
        assert!(!is_fallen(&tilt(0.7)));
        assert!(is_fallen(&tilt(0.8)));
    }
}
