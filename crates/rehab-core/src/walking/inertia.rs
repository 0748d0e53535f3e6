//! The torque that accelerates the swing leg (N m), Newton-Euler on the
//! leg's bodies with the pelvis held: with `p_b = m_b Jv_b q'` and
//! `L_b = I_b Jw_b q'` each body's momentum and angular momentum about its
//! CoM ([`Model::leg_body_jacobians`], world frame),
//!
//! ```text
//! tau_a = sum_b Jv_b^T dp_b/dt + Jw_b^T dL_b/dt  +  a qdd
//! ```
//!
//! the rates of momentum by finite differences over a tick, each through a
//! first-order filter of time constant `T_f`, and `a` the drives' armature
//! (rotor inertia reflected on each joint, kg m^2), which a URDF does not
//! carry. It is `M_leg qdd` plus the Coriolis and centrifugal torques
//! (`d(M_leg q')/dt - d(q'^T M_leg q' / 2)/dq`): when the knee swings at
//! 6 rad/s its centrifugal pull on the hip is tens of N m. Eq. (5) reads
//! the guide's resistance along the path as the patient's effort; part of
//! it only moves the leg's own mass, and the reading takes `tau_a` off as
//! it takes off the leg's weight ([`super::WalkGains::read_swing_inertia`]).
//! Reset at each lift-off.

use crate::kinematics::{Model, Side, JOINT_COUNT, LEG_JOINTS};
use nalgebra::{Isometry3, SVector, Vector3};

/// Per leg body, its momentum (3, N s) then angular momentum (3, N m s).
type BodyMomenta = [[f64; 6]; LEG_JOINTS];

/// The swing leg's momenta and the filtered torque that changes them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct SwingMomentum {
    /// The leg these figures are of, `None` before any swing.
    side: Option<Side>,
    /// The bodies' momenta at the last update.
    momenta: BodyMomenta,
    /// Their filtered rates of change (N, N m).
    rates: BodyMomenta,
    /// The joint velocities at the last update (rad/s).
    velocity: [f64; LEG_JOINTS],
    /// Their filtered rate (rad/s^2), for the armature.
    acceleration: [f64; LEG_JOINTS],
    /// `tau_a` (N m), the leg's joint order.
    torque: [f64; LEG_JOINTS],
}

impl SwingMomentum {
    /// One tick: `swing` the leg in the air (`None`: nothing swings, the
    /// estimate is cleared), `q` and `q_dot` the measured joints, `dt_s`
    /// the tick, `filter_s` the filter's time constant `T_f` (s) and
    /// `armature_kg_m2` each joint's armature. A configuration forward
    /// kinematics refuses clears it too.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn update(
        &mut self,
        model: &Model,
        swing: Option<Side>,
        pelvis: &Isometry3<f64>,
        base_twist: &[f64; 6],
        q: &[f64; JOINT_COUNT],
        q_dot: &[f64; JOINT_COUNT],
        dt_s: f64,
        filter_s: f64,
        armature_kg_m2: f64,
    ) {
        let Some(side) = swing else {
            *self = Self::default();
            return;
        };
        let Ok(kin) = model.forward(pelvis, q) else {
            *self = Self::default();
            return;
        };
        let o = side.first_joint();
        let velocity: [f64; LEG_JOINTS] =
            core::array::from_fn(|j| q_dot.get(o + j).copied().unwrap_or(0.0));
        let v = SVector::<f64, LEG_JOINTS>::from(velocity);
        let jacobians = model.leg_body_jacobians(&kin, side);
        let mut momenta = [[0.0; 6]; LEG_JOINTS];
        let [vx, vy, vz, wx, wy, wz] = *base_twist;
        let (base_v, base_w) = (Vector3::new(vx, vy, vz), Vector3::new(wx, wy, wz));
        let origin = pelvis.translation.vector;
        for (k, ((jv, jw), h)) in jacobians.iter().zip(momenta.iter_mut()).enumerate() {
            let body = o + k + 1;
            let mass = model.bodies().get(body).map_or(0.0, |b| b.mass_kg);
            let lever = kin.body_com(body).map_or(Vector3::zeros(), |c| c - origin);
            let p: Vector3<f64> = (jv * v + base_v + base_w.cross(&lever)) * mass;
            let l: Vector3<f64> = model.leg_body_inertia(&kin, side, k) * (jw * v + base_w);
            *h = [p.x, p.y, p.z, l.x, l.y, l.z];
        }
        let finite = momenta
            .iter()
            .flatten()
            .chain(velocity.iter())
            .all(|x| x.is_finite());
        if !finite {
            *self = Self::default();
            return;
        }
        if self.side == Some(side) && dt_s > 0.0 {
            let alpha = dt_s / (filter_s.max(0.0) + dt_s);
            let follow = |rate: &mut f64, now: f64, before: f64| {
                *rate += alpha * ((now - before) / dt_s - *rate);
            };
            for (rates, (now, before)) in self
                .rates
                .iter_mut()
                .zip(momenta.iter().zip(self.momenta.iter()))
            {
                for (r, (n, b)) in rates.iter_mut().zip(now.iter().zip(before.iter())) {
                    follow(r, *n, *b);
                }
            }
            for (a, (n, b)) in self
                .acceleration
                .iter_mut()
                .zip(velocity.iter().zip(self.velocity.iter()))
            {
                follow(a, *n, *b);
            }
        } else {
            self.rates = [[0.0; 6]; LEG_JOINTS];
            self.acceleration = [0.0; LEG_JOINTS];
        }
        let mut torque = SVector::<f64, LEG_JOINTS>::from_fn(|j, _| {
            armature_kg_m2 * self.acceleration.get(j).copied().unwrap_or(0.0)
        });
        for ((jv, jw), r) in jacobians.iter().zip(self.rates.iter()) {
            torque += jv.transpose() * Vector3::new(r[0], r[1], r[2])
                + jw.transpose() * Vector3::new(r[3], r[4], r[5]);
        }
        self.side = Some(side);
        self.momenta = momenta;
        self.velocity = velocity;
        self.torque = core::array::from_fn(|j| torque[j]);
    }

    /// `tau_a` of `side` (N m), zero for the other leg or before an update.
    pub(crate) fn torque(&self, side: Side) -> [f64; LEG_JOINTS] {
        if self.side == Some(side) {
            self.torque
        } else {
            [0.0; LEG_JOINTS]
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use crate::kinematics::fixture::model;

    /// A leg spun up at a constant joint acceleration from rest, in a fixed
    /// configuration: the filtered torque settles on `(M_leg + a) qdd`, and
    /// a new swing (the other leg) starts from zero.
    #[test]
    fn a_constant_acceleration_reads_as_the_inertia_times_it() {
        let m = model();
        let q = [0.0; JOINT_COUNT];
        let qdd = [0.5, -0.2, 2.0, -3.0, 1.0, 0.1];
        let (dt, armature) = (1e-3, 0.08);
        let held = Isometry3::identity();
        let mut s = SwingMomentum::default();
        for k in 0..400 {
            let mut qd = [0.0; JOINT_COUNT];
            for j in 0..LEG_JOINTS {
                qd[j] = qdd[j] * k as f64 * dt;
            }
            s.update(
                &m,
                Some(Side::Left),
                &held,
                &[0.0; 6],
                &q,
                &qd,
                dt,
                0.01,
                armature,
            );
        }
        let kin = m.forward(&Isometry3::identity(), &q).unwrap();
        let v = SVector::<f64, LEG_JOINTS>::from(qdd);
        let expected = m.leg_inertia(&kin, Side::Left) * v + v * armature;
        let got = s.torque(Side::Left);
        for j in 0..LEG_JOINTS {
            assert!(
                (got[j] - expected[j]).abs() < 1e-6 * (1.0 + expected[j].abs()),
                "{got:?} {expected:?}"
            );
        }
        assert!(expected.norm() > 0.1);
        assert_eq!(s.torque(Side::Right), [0.0; LEG_JOINTS]);
        // A new swing, then none: nothing is carried over.
        for swing in [Some(Side::Right), None] {
            s.update(
                &m,
                swing,
                &held,
                &[0.0; 6],
                &q,
                &[1.0; JOINT_COUNT],
                dt,
                0.01,
                armature,
            );
            assert_eq!(s.torque(Side::Right), [0.0; LEG_JOINTS]);
        }
    }

    /// At constant joint velocities the torque is the Lagrangian's
    /// velocity terms, `d(M qd)/dt - d(qd^T M qd / 2)/dq`, both by finite
    /// differences of [`Model::leg_inertia`] (unfiltered, `T_f = 0`).
    #[test]
    fn constant_joint_velocities_read_as_the_coriolis_and_centrifugal_torques() {
        let m = model();
        let side = Side::Right;
        let o = side.first_joint();
        let qd_leg = [0.3, -0.4, 2.5, -6.0, 1.5, 0.5];
        let mut qd = [0.0; JOINT_COUNT];
        qd[o..o + LEG_JOINTS].copy_from_slice(&qd_leg);
        let mut q0 = [0.0; JOINT_COUNT];
        q0[o + 2] = -0.4;
        q0[o + 3] = 0.9;
        let dt = 1e-5;
        let at = |t: f64| -> [f64; JOINT_COUNT] { core::array::from_fn(|j| q0[j] + qd[j] * t) };
        let held = Isometry3::identity();
        let mut s = SwingMomentum::default();
        let steps = 10;
        for k in 0..=steps {
            s.update(
                &m,
                Some(side),
                &held,
                &[0.0; 6],
                &at(k as f64 * dt),
                &qd,
                dt,
                0.0,
                0.0,
            );
        }
        // The torque of the last difference, at its midpoint.
        let t_mid = (steps as f64 - 0.5) * dt;
        let v = SVector::<f64, LEG_JOINTS>::from(qd_leg);
        let inertia = |q: &[f64; JOINT_COUNT]| {
            m.leg_inertia(&m.forward(&Isometry3::identity(), q).unwrap(), side)
        };
        let h = 1e-6;
        let dm = (inertia(&at(t_mid + h)) - inertia(&at(t_mid - h))) / (2.0 * h);
        let mut expected = dm * v;
        for i in 0..LEG_JOINTS {
            let (mut plus, mut minus) = (at(t_mid), at(t_mid));
            plus[o + i] += h;
            minus[o + i] -= h;
            let dmi = (inertia(&plus) - inertia(&minus)) / (2.0 * h);
            expected[i] -= 0.5 * (v.transpose() * dmi * v)[(0, 0)];
        }
        let got = s.torque(side);
        for j in 0..LEG_JOINTS {
            assert!(
                (got[j] - expected[j]).abs() < 1e-3 * (1.0 + expected.norm()),
                "{got:?} {expected:?}"
            );
        }
        assert!(expected.norm() > 1.0, "{expected:?}");
    }

    /// A rigid leg on a pelvis accelerating upwards at `g` needs what
    /// holds it under gravity: its static torques
    /// ([`Model::static_torques`], no foot load). The base's motion is
    /// most of what the swing leg's drives fight on the walking robot.
    #[test]
    fn a_pelvis_accelerating_upwards_at_g_reads_as_the_legs_weight() {
        use crate::kinematics::FootLoad;
        use nalgebra::Translation3;
        let m = model();
        let side = Side::Left;
        let mut q = [0.0; JOINT_COUNT];
        q[2] = -0.5;
        q[3] = 1.0;
        q[4] = -0.3;
        let dt = 1e-3;
        let g = crate::lip::GRAVITY;
        let mut s = SwingMomentum::default();
        for k in 0..200 {
            let t = k as f64 * dt;
            let pelvis = Isometry3::from_parts(
                Translation3::new(0.1, -0.2, 0.9 + 0.5 * g * t * t),
                nalgebra::UnitQuaternion::from_euler_angles(0.05, -0.1, 0.3),
            );
            s.update(
                &m,
                Some(side),
                &pelvis,
                &[0.0, 0.0, g * t, 0.0, 0.0, 0.0],
                &q,
                &[0.0; JOINT_COUNT],
                dt,
                0.005,
                0.08,
            );
        }
        let kin = m
            .forward(
                &Isometry3::from_parts(
                    Translation3::identity(),
                    nalgebra::UnitQuaternion::from_euler_angles(0.05, -0.1, 0.3),
                ),
                &q,
            )
            .unwrap();
        let weight = m.static_torques(&kin, &[FootLoad::NONE; 2]);
        let got = s.torque(side);
        for j in 0..LEG_JOINTS {
            assert!(
                (got[j] - weight[j]).abs() < 1e-6 * (1.0 + weight[j].abs()),
                "{got:?} {weight:?}"
            );
        }
        assert!(weight[2].abs() > 1.0, "{weight:?}");
    }
}
