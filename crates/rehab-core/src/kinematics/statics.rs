//! Static joint torques: the torques (N m) that hold a configuration still
//! under gravity `g = 9.81 m/s^2` (world `-z`) with given vertical ground
//! reactions under the feet. For joint `j` of a leg, with `D` the bodies
//! distal to it (its child and beyond, down to the foot), axis `a_j`
//! (world, unit) through the child frame's origin `p_j`:
//!
//! ```text
//! tau_j = -a_j . [ (c_D - p_j) x (-m_D g z) + (r - p_j) x (F z) ]
//! ```
//!
//! the torque the joint applies on its child so that `D` is in moment
//! equilibrium about the axis, `F` (N, upward) the foot's reaction at the
//! point `r` (m, world). A swing leg has `F = 0`; the loads of the support
//! feet sum to the weight when the configuration is to stand still.
//! Used as the feed-forward of the joint PD: without it the device PD's
//! static deflection (ankle `Kp` 4500 N m/rad: 0.02 rad, 2 cm at the CoM,
//! per 100 N m) is left to the feedback.

use nalgebra::Vector3;

use super::{Kinematics, Model, Side, JOINT_COUNT, LEG_JOINTS};
use crate::lip::GRAVITY;

/// A vertical ground reaction under one foot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootLoad {
    /// Upward force (N), >= 0.
    pub force_n: f64,
    /// Point of application (m, world).
    pub point_m: [f64; 3],
}

impl FootLoad {
    /// No contact.
    pub const NONE: Self = Self {
        force_n: 0.0,
        point_m: [0.0; 3],
    };
}

impl Model {
    /// The static joint torques of `kin` with the feet `loads` (left,
    /// right), see the module docs. Non-finite inputs give non-finite
    /// torques: the caller checks.
    pub fn static_torques(&self, kin: &Kinematics, loads: &[FootLoad; 2]) -> [f64; JOINT_COUNT] {
        let mut tau = [0.0; JOINT_COUNT];
        let up = Vector3::z();
        for side in [Side::Left, Side::Right] {
            let first = side.first_joint();
            let load = loads.get(side.index()).copied().unwrap_or(FootLoad::NONE);
            let r = Vector3::from(load.point_m);
            for j in 0..LEG_JOINTS {
                let joint = first + j;
                let (Some(axis), Some(child)) =
                    (kin.joint_axis(joint), kin.bodies().get(joint + 1))
                else {
                    continue;
                };
                let p = child.translation.vector;
                // Distal bodies: the child of this joint down to the foot.
                let mut moment = Vector3::zeros();
                for b in (joint + 1)..=(first + LEG_JOINTS) {
                    let (Some(c), Some(inertia)) = (kin.body_com(b), self.bodies().get(b)) else {
                        continue;
                    };
                    moment += (c - p).cross(&(-inertia.mass_kg * GRAVITY * up));
                }
                moment += (r - p).cross(&(load.force_n * up));
                if let Some(t) = tau.get_mut(joint) {
                    *t = -axis.dot(&moment);
                }
            }
        }
        tau
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use nalgebra::{Isometry3, SVector, Translation3, UnitQuaternion};

    use super::*;
    use crate::kinematics::fixture::{model, Rng};
    use crate::kinematics::DOF;

    /// Virtual work: for any joint velocity with the support foot fixed
    /// (base moving so that the foot stays), the power of the static
    /// torques balances the power of gravity and of the ground reaction.
    #[test]
    fn static_torques_balance_gravity_by_virtual_work() {
        let m = model();
        let mut rng = Rng::new(21);
        for _ in 0..20 {
            let mut q = m.standing_posture(0.02, 0.03).unwrap();
            for x in q.iter_mut() {
                *x += rng.range(-0.1, 0.1);
            }
            let pelvis = Isometry3::from_parts(
                Translation3::new(0.0, 0.0, 1.0),
                UnitQuaternion::from_euler_angles(rng.range(-0.1, 0.1), rng.range(-0.1, 0.1), 0.3),
            );
            let kin = m.forward(&pelvis, &q).unwrap();
            // All the weight on the left foot at the CoM's projection.
            let c = kin.com();
            let weight = m.total_mass_kg() * GRAVITY;
            let loads = [
                FootLoad {
                    force_n: weight,
                    point_m: [c.x, c.y, kin.foot_pose(Side::Left).translation.z],
                },
                FootLoad::NONE,
            ];
            let tau = m.static_torques(&kin, &loads);
            // Random joint rates; the base twist keeping the left sole still.
            let mut nu = [0.0; DOF];
            for x in nu.iter_mut().skip(6) {
                *x = rng.range(-1.0, 1.0);
            }
            let j_foot = m.foot_jacobian(&kin, Side::Left);
            let base = j_foot.fixed_view::<6, 6>(0, 0).into_owned();
            let rest = j_foot.fixed_view::<6, 12>(0, 6).into_owned();
            let qd = SVector::<f64, 12>::from_row_slice(&nu[6..]);
            let twist = -(base.try_inverse().unwrap() * (rest * qd));
            for k in 0..6 {
                nu[k] = twist[k];
            }
            let nu_v = SVector::<f64, DOF>::from_row_slice(&nu);
            let cd = m.com_jacobian(&kin) * nu_v;
            // Power of the joint torques = rate of potential energy (the
            // reaction at a fixed foot does no work).
            let joint_power: f64 = tau.iter().zip(qd.iter()).map(|(t, v)| t * v).sum();
            let gravity_power = weight * cd.z;
            assert!(
                (joint_power - gravity_power).abs() < 1e-6 * weight,
                "{joint_power} vs {gravity_power}"
            );
        }
    }
}
