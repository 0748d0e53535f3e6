//! Figures of the real device's joint trajectory follower, per leg in the
//! joint order hip abduction, hip rotation, hip flexion, knee, ankle
//! flexion, ankle inversion, both legs (the device's published gains).

use rehab_core::kinematics::JOINT_COUNT;

/// The same per-leg figures on both legs.
const fn both_legs(leg: [f64; 6]) -> [f64; JOINT_COUNT] {
    let mut out = [0.0; JOINT_COUNT];
    let mut j = 0;
    while j < JOINT_COUNT {
        out[j] = leg[j % 6];
        j += 1;
    }
    out
}

/// Device position gains, both legs (N m/rad): the controller's per-leg
/// [`rehab_core::controller::DEVICE_KP`].
pub const DEVICE_KP: [f64; JOINT_COUNT] = both_legs(rehab_core::controller::DEVICE_KP);
/// Device velocity gains, both legs (N m s/rad): the controller's per-leg
/// [`rehab_core::controller::DEVICE_KD`].
pub const DEVICE_KD: [f64; JOINT_COUNT] = both_legs(rehab_core::controller::DEVICE_KD);
/// Device torque limits, both legs (N m), as in the model.
pub const DEVICE_EFFORT_NM: [f64; JOINT_COUNT] = [
    350.0, 180.0, 219.0, 219.0, 184.0, 82.0, //
    350.0, 180.0, 219.0, 219.0, 184.0, 82.0,
];
