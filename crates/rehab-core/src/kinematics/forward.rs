//! Forward kinematics (`T_child = T_parent * T_origin * Rot(axis, q)`), the
//! whole-body CoM `c = sum m_b c_b / M` (m) and the Jacobians `c' = J_c nu`,
//! `(v_sole, w_sole) = J_sole nu` (m/s, rad/s), with `nu` the 18-vector of
//! the module docs (base linear and angular velocity in the world frame,
//! then joint velocities).

use core::fmt;
use nalgebra::{Isometry3, SMatrix, Unit, UnitQuaternion, Vector3};

use super::{parent_body, Model, Side, BODY_COUNT, DOF, JOINT_COUNT, LEG_JOINTS};

/// Why forward kinematics refuses its input.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KinematicsError {
    /// The pelvis pose holds a NaN or an infinity.
    NonFinitePelvis,
    /// A joint angle is NaN or infinite.
    NonFiniteJoint {
        /// Joint index (see [`super::JOINT_NAMES`]).
        joint: usize,
    },
}

impl fmt::Display for KinematicsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinitePelvis => write!(f, "pelvis pose is not finite"),
            Self::NonFiniteJoint { joint } => write!(
                f,
                "joint angle of {} is not finite",
                super::JOINT_NAMES.get(*joint).copied().unwrap_or("?")
            ),
        }
    }
}

/// Every frame of one configuration, in the world frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Kinematics {
    bodies: [Isometry3<f64>; BODY_COUNT],
    soles: [Isometry3<f64>; 2],
    /// Joint axes in the world frame (unit).
    axes: [Vector3<f64>; JOINT_COUNT],
    /// Body CoMs in the world frame (m).
    body_coms: [Vector3<f64>; BODY_COUNT],
    /// Whole-body CoM in the world frame (m).
    com: Vector3<f64>,
}

impl Kinematics {
    /// World poses of the 13 bodies, in [`super::BODY_NAMES`] order.
    pub fn bodies(&self) -> &[Isometry3<f64>; BODY_COUNT] {
        &self.bodies
    }

    /// World pose of the pelvis.
    pub fn pelvis(&self) -> &Isometry3<f64> {
        &self.bodies[0]
    }

    /// World pose of a foot's sole frame.
    pub fn foot_pose(&self, side: Side) -> &Isometry3<f64> {
        &self.soles[side.index()]
    }

    /// World-frame axis (unit) of joint `j`, if `j < 12`.
    pub fn joint_axis(&self, j: usize) -> Option<&Vector3<f64>> {
        self.axes.get(j)
    }

    /// World CoM of body `b` (m), if `b < 13`.
    pub fn body_com(&self, b: usize) -> Option<&Vector3<f64>> {
        self.body_coms.get(b)
    }

    /// Whole-body CoM in the world frame (m).
    pub fn com(&self) -> Vector3<f64> {
        self.com
    }
}

fn isometry_is_finite(iso: &Isometry3<f64>) -> bool {
    iso.translation.vector.iter().all(|x| x.is_finite())
        && iso.rotation.coords.iter().all(|x| x.is_finite())
}

/// Skew-symmetric cross-product matrix: `skew(a) b = a x b`.
fn skew(a: &Vector3<f64>) -> nalgebra::Matrix3<f64> {
    nalgebra::Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

impl Model {
    /// Forward kinematics of every body and sole frame for the pelvis pose
    /// (world frame) and the 12 joint angles (rad).
    pub fn forward(
        &self,
        pelvis: &Isometry3<f64>,
        q: &[f64; JOINT_COUNT],
    ) -> Result<Kinematics, KinematicsError> {
        if !isometry_is_finite(pelvis) {
            return Err(KinematicsError::NonFinitePelvis);
        }
        if let Some(joint) = q.iter().position(|x| !x.is_finite()) {
            return Err(KinematicsError::NonFiniteJoint { joint });
        }
        let mut bodies = [*pelvis; BODY_COUNT];
        let mut axes = [Vector3::zeros(); JOINT_COUNT];
        for (j, (joint, angle)) in self.joints().iter().zip(q.iter()).enumerate() {
            let rotation =
                UnitQuaternion::from_axis_angle(&Unit::new_unchecked(joint.axis), *angle);
            let pose = bodies[parent_body(j)] * joint.origin * rotation;
            axes[j] = pose.rotation * joint.axis;
            bodies[j + 1] = pose;
        }
        let soles = [
            bodies[Side::Left.foot_body()] * self.sole_in_foot(Side::Left),
            bodies[Side::Right.foot_body()] * self.sole_in_foot(Side::Right),
        ];
        let mut body_coms = [Vector3::zeros(); BODY_COUNT];
        let mut weighted = Vector3::zeros();
        for ((c, pose), body) in body_coms
            .iter_mut()
            .zip(bodies.iter())
            .zip(self.bodies().iter())
        {
            *c = pose
                .transform_point(&nalgebra::Point3::from(body.com_m))
                .coords;
            weighted += *c * body.mass_kg;
        }
        let total = self.total_mass_kg();
        let com = if total > 0.0 {
            weighted / total
        } else {
            pelvis.translation.vector
        };
        Ok(Kinematics {
            bodies,
            soles,
            axes,
            body_coms,
            com,
        })
    }

    /// Whole-body CoM (m, world frame) of a configuration.
    pub fn com(
        &self,
        pelvis: &Isometry3<f64>,
        q: &[f64; JOINT_COUNT],
    ) -> Result<Vector3<f64>, KinematicsError> {
        Ok(self.forward(pelvis, q)?.com())
    }

    /// CoM Jacobian (3 x 18): `c' = J nu`, `nu` = (base linear velocity,
    /// base angular velocity, both world frame; 12 joint velocities).
    pub fn com_jacobian(&self, kin: &Kinematics) -> SMatrix<f64, 3, DOF> {
        let mut jac = SMatrix::<f64, 3, DOF>::zeros();
        let p = kin.pelvis().translation.vector;
        jac.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&nalgebra::Matrix3::identity());
        jac.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(-skew(&(kin.com - p))));
        let total = self.total_mass_kg();
        if total <= 0.0 {
            return jac;
        }
        for side in [Side::Left, Side::Right] {
            let first = side.first_joint();
            // Accumulate the subtree mass and first moment from the foot up.
            let mut mass = 0.0;
            let mut moment = Vector3::zeros();
            for k in (0..LEG_JOINTS).rev() {
                let j = first + k;
                let b = j + 1;
                let m = self.bodies()[b].mass_kg;
                mass += m;
                moment += kin.body_coms[b] * m;
                let origin = kin.bodies[b].translation.vector;
                let column = kin.axes[j].cross(&(moment - origin * mass)) / total;
                jac.fixed_view_mut::<3, 1>(0, 6 + j).copy_from(&column);
            }
        }
        jac
    }

    /// Sole-frame Jacobian (6 x 18) of one foot: rows are the world-frame
    /// linear velocity of the sole origin over the world-frame angular
    /// velocity; columns as in [`Model::com_jacobian`].
    pub fn foot_jacobian(&self, kin: &Kinematics, side: Side) -> SMatrix<f64, 6, DOF> {
        let mut jac = SMatrix::<f64, 6, DOF>::zeros();
        let p = kin.pelvis().translation.vector;
        let s = kin.foot_pose(side).translation.vector;
        let eye = nalgebra::Matrix3::identity();
        jac.fixed_view_mut::<3, 3>(0, 0).copy_from(&eye);
        jac.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(-skew(&(s - p))));
        jac.fixed_view_mut::<3, 3>(3, 3).copy_from(&eye);
        let first = side.first_joint();
        for j in first..first + LEG_JOINTS {
            let a = kin.axes[j];
            let o = kin.bodies[j + 1].translation.vector;
            jac.fixed_view_mut::<3, 1>(0, 6 + j)
                .copy_from(&a.cross(&(s - o)));
            jac.fixed_view_mut::<3, 1>(3, 6 + j).copy_from(&a);
        }
        jac
    }
}
