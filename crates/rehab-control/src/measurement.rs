//! The wire state as the core controller's measurement, and the nominal
//! control period (1 kHz), shared by every law.

use rehab_core::balance::BalanceMeasurement;
use rehab_hal::msg::JointState;

/// Nominal control period (s), used for the first tick.
pub const NOMINAL_PERIOD_S: f64 = 1e-3;

/// The measurement of the core controller from a wire state.
pub fn balance_measurement(state: &JointState) -> BalanceMeasurement {
    BalanceMeasurement {
        q_rad: state.position_rad,
        qd_rad_s: state.velocity_rad_s,
        imu_quaternion_wxyz: state.imu_quaternion_wxyz,
        gyro_rad_s: state.imu_gyro_rad_s,
        foot_force_n: state.foot_force_n,
        foot_cop_m: state.foot_cop_m,
    }
}
