//! Joint-space PD of the device's trajectory follower:
//! `tau = clamp(Kp (q* - q) + Kd (qd* - qd), -effort, effort)` (N m), with
//! the real device's gains (N m/rad, N m s/rad) and efforts (N m) per leg,
//! in the joint order hip abduction, hip rotation, hip flexion, knee, ankle
//! flexion, ankle inversion.

use rehab_core::kinematics::JOINT_COUNT;

use super::PlantState;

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

/// `tau_j = clamp(kp_j (q*_j - q_j) + kd_j (qd*_j - qd_j), +-DEVICE_EFFORT_NM_j)`
/// from the measured joint state; a non-finite result gives 0 N m.
pub fn joint_pd(
    kp: &[f64; JOINT_COUNT],
    kd: &[f64; JOINT_COUNT],
    q_target_rad: &[f64; JOINT_COUNT],
    qd_target_rad_s: &[f64; JOINT_COUNT],
    state: &PlantState,
) -> [f64; JOINT_COUNT] {
    let mut tau = [0.0; JOINT_COUNT];
    for (j, t) in tau.iter_mut().enumerate() {
        let raw = kp[j] * (q_target_rad[j] - state.joint_positions_rad[j])
            + kd[j] * (qd_target_rad_s[j] - state.joint_velocities_rad_s[j]);
        let limit = DEVICE_EFFORT_NM[j];
        *t = if raw.is_finite() {
            raw.clamp(-limit, limit)
        } else {
            0.0
        };
    }
    tau
}
