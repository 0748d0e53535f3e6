//! Figures of the real device's joint trajectory follower, per leg in the
//! joint order hip abduction, hip rotation, hip flexion, knee, ankle
//! flexion, ankle inversion, both legs (the device's published gains).

use rehab_core::kinematics::JOINT_COUNT;

/// Device position gains, both legs (N m/rad).
pub const DEVICE_KP: [f64; JOINT_COUNT] = [
    41000.0, 16000.0, 16000.0, 32000.0, 4500.0, 3500.0, //
    41000.0, 16000.0, 16000.0, 32000.0, 4500.0, 3500.0,
];
/// Device velocity gains, both legs (N m s/rad).
pub const DEVICE_KD: [f64; JOINT_COUNT] = [
    500.0, 160.0, 120.0, 270.0, 15.0, 20.0, //
    500.0, 160.0, 120.0, 270.0, 15.0, 20.0,
];
/// Device torque limits, both legs (N m), as in the model.
pub const DEVICE_EFFORT_NM: [f64; JOINT_COUNT] = [
    350.0, 180.0, 219.0, 219.0, 184.0, 82.0, //
    350.0, 180.0, 219.0, 219.0, 184.0, 82.0,
];
