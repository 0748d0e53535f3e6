//! Joint-space inertia of one leg with the pelvis held (kg m^2): for the
//! leg's bodies `b` (thigh to foot), their mass `m_b`, world inertia about
//! their CoM `I_b = R_b I_b^body R_b^T` and the Jacobians of their CoM
//! (`Jv_b`, m/rad) and of their rotation (`Jw_b`, 1/1) in the leg's six
//! joint velocities,
//!
//! ```text
//! M_leg = sum_b  m_b Jv_b^T Jv_b + Jw_b^T I_b Jw_b
//! Jv_b[:, i] = a_i x (c_b - p_i),   Jw_b[:, i] = a_i   (joint i proximal to b)
//! ```
//!
//! with `a_i` the axis of joint `i` (world, unit) through its child frame's
//! origin `p_i`. `qd^T M_leg qd / 2` is the leg's kinetic energy when the
//! pelvis does not move. The walk uses it to tell the torque that
//! accelerates the swing leg from the patient's push (Eq. 5 reads both).

use nalgebra::{Matrix3, SMatrix, Vector3};

use super::{Kinematics, Model, Side, LEG_JOINTS};

/// A leg's 6 x 6 joint-space inertia (kg m^2), rows and columns proximal
/// to distal.
pub type LegInertia = SMatrix<f64, LEG_JOINTS, LEG_JOINTS>;

/// The Jacobians of one leg body in the leg's joint velocities: of its CoM
/// (`Jv`, m/rad) and of its rotation (`Jw`, world frame), pelvis held.
pub type BodyJacobian = (SMatrix<f64, 3, LEG_JOINTS>, SMatrix<f64, 3, LEG_JOINTS>);

impl Model {
    /// `(Jv_b, Jw_b)` of the leg's six bodies, thigh to foot (module docs).
    pub fn leg_body_jacobians(&self, kin: &Kinematics, side: Side) -> [BodyJacobian; LEG_JOINTS] {
        let first = side.first_joint();
        core::array::from_fn(|k| {
            let mut jv = SMatrix::<f64, 3, LEG_JOINTS>::zeros();
            let mut jw = SMatrix::<f64, 3, LEG_JOINTS>::zeros();
            let Some(com) = kin.body_com(first + k + 1) else {
                return (jv, jw);
            };
            for i in 0..=k {
                let (Some(axis), Some(origin)) = (
                    kin.joint_axis(first + i),
                    kin.bodies()
                        .get(first + i + 1)
                        .map(|p| p.translation.vector),
                ) else {
                    continue;
                };
                let lever: Vector3<f64> = com - origin;
                jv.set_column(i, &axis.cross(&lever));
                jw.set_column(i, axis);
            }
            (jv, jw)
        })
    }

    /// The world inertia about its CoM (kg m^2) of leg body `k` (0: thigh
    /// to 5: foot) of `side`, `R_b I_b^body R_b^T`.
    pub fn leg_body_inertia(&self, kin: &Kinematics, side: Side, k: usize) -> Matrix3<f64> {
        let body = side.first_joint() + k + 1;
        match (self.bodies().get(body), kin.bodies().get(body)) {
            (Some(inertia), Some(pose)) => {
                let r = pose.rotation.to_rotation_matrix();
                r.matrix() * inertia.inertia_kg_m2 * r.matrix().transpose()
            }
            _ => Matrix3::zeros(),
        }
    }

    /// `M_leg` of `side` in the configuration `kin` (module docs).
    /// Symmetric and positive semi-definite; non-finite inputs give
    /// non-finite entries: the caller checks.
    pub fn leg_inertia(&self, kin: &Kinematics, side: Side) -> LegInertia {
        let mut m = LegInertia::zeros();
        for (k, (jv, jw)) in self.leg_body_jacobians(kin, side).iter().enumerate() {
            let mass = self
                .bodies()
                .get(side.first_joint() + k + 1)
                .map_or(0.0, |b| b.mass_kg);
            let world = self.leg_body_inertia(kin, side, k);
            m += jv.transpose() * jv * mass + jw.transpose() * world * jw;
        }
        m
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use crate::kinematics::fixture::{model, Rng};

    /// `qd^T M qd / 2` is the kinetic energy of the leg's bodies, each
    /// moving at the velocity finite differences of forward kinematics give.
    #[test]
    fn the_inertia_gives_the_legs_kinetic_energy() {
        let m = model();
        let mut rng = Rng::new(11);
        for _ in 0..20 {
            let pelvis = rng.pelvis();
            let q = rng.configuration(&m, 0.1);
            for side in [Side::Left, Side::Right] {
                let qd: [f64; LEG_JOINTS] = core::array::from_fn(|_| rng.range(-3.0, 3.0));
                let h = 1e-6;
                let mut q2 = q;
                for (j, v) in qd.iter().enumerate() {
                    q2[side.first_joint() + j] += v * h;
                }
                let (k1, k2) = (
                    m.forward(&pelvis, &q).unwrap(),
                    m.forward(&pelvis, &q2).unwrap(),
                );
                let mut energy = 0.0;
                for k in 0..LEG_JOINTS {
                    let b = side.first_joint() + k + 1;
                    let body = &m.bodies()[b];
                    let v = (k2.body_com(b).unwrap() - k1.body_com(b).unwrap()) / h;
                    let (r1, r2) = (k1.bodies()[b].rotation, k2.bodies()[b].rotation);
                    let w = (r2 * r1.inverse()).scaled_axis() / h;
                    let r = r1.to_rotation_matrix();
                    let world = r.matrix() * body.inertia_kg_m2 * r.matrix().transpose();
                    energy += 0.5 * body.mass_kg * v.norm_squared() + 0.5 * w.dot(&(world * w));
                }
                let inertia = m.leg_inertia(&k1, side);
                let v = SMatrix::<f64, LEG_JOINTS, 1>::from_column_slice(&qd);
                let from_matrix = 0.5 * (v.transpose() * inertia * v)[(0, 0)];
                assert!(
                    (from_matrix - energy).abs() <= 1e-4 * energy.max(1e-3),
                    "{from_matrix} vs {energy}"
                );
                assert!((inertia - inertia.transpose()).norm() < 1e-12);
            }
        }
    }
}
