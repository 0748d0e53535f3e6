//! Joint-space PD of the device's trajectory follower:
//! `tau = clamp(Kp (q* - q) + Kd (qd* - qd), -effort, effort)` (N m), with
//! the real device's gains (N m/rad, N m s/rad) and efforts (N m) per leg,
//! in the joint order hip abduction, hip rotation, hip flexion, knee, ankle
//! flexion, ankle inversion.

use rehab_core::kinematics::JOINT_COUNT;

use super::PlantState;

pub use rehab_hal::device::{DEVICE_EFFORT_NM, DEVICE_KD, DEVICE_KP};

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
