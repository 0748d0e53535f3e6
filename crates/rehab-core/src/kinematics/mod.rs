//! Whole-body kinematics of the exoskeleton with its patient: a fixed-size
//! tree of 13 rigid bodies (floating pelvis + 12 revolute joints) and two
//! fixed sole frames.
//!
//! The seed paper's stack of tasks (Appendix A) needs the CoM `c` (m), its
//! Jacobian `J_c` (`c' = J_c nu`), the sole poses and their Jacobians; this
//! module computes them with the product of exponentials of the joint
//! screws:
//!
//! ```text
//! T_child = T_parent * T_origin * Rot(axis, q)      (forward kinematics)
//! c       = sum_b m_b c_b / sum_b m_b              (whole-body CoM, m)
//! ```
//!
//! # Order and conventions
//!
//! - Joints, in [`JOINT_NAMES`] order: left leg then right leg, each
//!   proximal to distal (hip abduction, hip rotation, hip flexion, knee,
//!   ankle flexion, ankle inversion). Joint `j` moves body `j + 1`; body 0
//!   is the pelvis (see [`BODY_NAMES`]).
//! - The pelvis frame (the note's "hip frame") lies midway between the two
//!   hip-abduction joints, at the height of the hip axes, x forward, z up.
//!   Each sole frame lies 0.1545 m below its ankle, yawed with the foot.
//! - Angles in rad, lengths in m, masses in kg, inertias in kg m^2.
//! - Generalized velocity `nu` (18): pelvis origin linear velocity in the
//!   world frame (3), pelvis angular velocity in the world frame (3), then
//!   the 12 joint velocities. A base "twist" `(v, w)` moves the pelvis pose
//!   `(p, R)` as `p' = v`, `R' = [w]x R` (world-frame, left perturbation).
//! - Spatial Jacobians (6 x 18) stack the linear velocity of the frame's
//!   origin (world frame) over its angular velocity (world frame).
//! - Left/right mirror: the right leg's origins are the left's with
//!   `y -> -y` (and the opposite foot yaw), its axes are the same vectors, so
//!   the mirrored configuration flips the signs of hip abduction, hip
//!   rotation and ankle inversion ([`mirror_leg`]).

mod forward;
mod ik;
mod inertia;
mod model;
mod standing;
mod statics;

#[cfg(test)]
pub(crate) mod fixture;
#[cfg(test)]
mod tests;

pub use forward::{Kinematics, KinematicsError};
pub use ik::{
    IkError, IkSolution, IK_DAMPING, IK_MAX_ITERATIONS, IK_TOLERANCE_M, IK_TOLERANCE_RAD,
};
pub use inertia::{BodyJacobian, LegInertia};
pub use model::{BodyInertia, JointModel, Model, ModelValidationError};
pub use standing::{PostureError, STANDING_PELVIS_FORWARD_M, STANDING_PELVIS_LOWERING_M};
pub use statics::FootLoad;

/// Number of actuated revolute joints.
pub const JOINT_COUNT: usize = 12;
/// Joints per leg.
pub const LEG_JOINTS: usize = 6;
/// Number of rigid bodies: the pelvis and one per joint.
pub const BODY_COUNT: usize = 13;
/// Degrees of freedom of the generalized velocity: 6 floating-base + 12.
pub const DOF: usize = 18;

/// Joint names, in the model's order (the URDF must use these names).
pub const JOINT_NAMES: [&str; JOINT_COUNT] = [
    "left_hip_abduction",
    "left_hip_rotation",
    "left_hip_flexion",
    "left_knee",
    "left_ankle_flexion",
    "left_ankle_inversion",
    "right_hip_abduction",
    "right_hip_rotation",
    "right_hip_flexion",
    "right_knee",
    "right_ankle_flexion",
    "right_ankle_inversion",
];

/// Body (link) names, in the model's order: body `j + 1` is moved by joint `j`.
pub const BODY_NAMES: [&str; BODY_COUNT] = [
    "pelvis",
    "left_hip_abduction_link",
    "left_hip_rotation_link",
    "left_thigh",
    "left_shank",
    "left_ankle_flexion_link",
    "left_foot",
    "right_hip_abduction_link",
    "right_hip_rotation_link",
    "right_thigh",
    "right_shank",
    "right_ankle_flexion_link",
    "right_foot",
];

/// Names of the two fixed sole-frame links (left, right), children of the feet.
pub const SOLE_NAMES: [&str; 2] = ["left_sole", "right_sole"];

/// A leg.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// Left leg (`+y` side of the pelvis).
    Left,
    /// Right leg (`-y` side of the pelvis).
    Right,
}

impl Side {
    /// 0 for the left leg, 1 for the right leg.
    pub const fn index(self) -> usize {
        match self {
            Side::Left => 0,
            Side::Right => 1,
        }
    }

    /// Index of the leg's first joint in the 12-joint order.
    pub const fn first_joint(self) -> usize {
        self.index() * LEG_JOINTS
    }

    /// Index of the leg's foot body (the body of the ankle-inversion joint).
    pub const fn foot_body(self) -> usize {
        self.first_joint() + LEG_JOINTS
    }

    /// The other leg.
    pub const fn other(self) -> Side {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }
}

/// Parent body of joint `j`: the pelvis for the hip-abduction joints, else
/// the body of the previous joint (which is body `j`).
pub const fn parent_body(joint: usize) -> usize {
    match joint {
        0 | LEG_JOINTS => 0,
        j => j,
    }
}

/// The mirrored leg configuration: a leg angle vector of one side expressed
/// for the other side so that the poses mirror (`y -> -y`). Flips hip
/// abduction, hip rotation and ankle inversion; keeps the sagittal angles.
pub fn mirror_leg(q: &[f64; LEG_JOINTS]) -> [f64; LEG_JOINTS] {
    [-q[0], -q[1], q[2], q[3], q[4], -q[5]]
}

/// The whole configuration mirrored: legs swapped and each mirrored.
pub fn mirror_configuration(q: &[f64; JOINT_COUNT]) -> [f64; JOINT_COUNT] {
    let (l, r) = split_legs(q);
    let (ml, mr) = (mirror_leg(&r), mirror_leg(&l));
    join_legs(&ml, &mr)
}

/// The two legs' angles `(left, right)` of a configuration.
pub fn split_legs(q: &[f64; JOINT_COUNT]) -> ([f64; LEG_JOINTS], [f64; LEG_JOINTS]) {
    let mut l = [0.0; LEG_JOINTS];
    let mut r = [0.0; LEG_JOINTS];
    l.copy_from_slice(&q[..LEG_JOINTS]);
    r.copy_from_slice(&q[LEG_JOINTS..]);
    (l, r)
}

/// A configuration from the two legs' angles.
pub fn join_legs(left: &[f64; LEG_JOINTS], right: &[f64; LEG_JOINTS]) -> [f64; JOINT_COUNT] {
    let mut q = [0.0; JOINT_COUNT];
    q[..LEG_JOINTS].copy_from_slice(left);
    q[LEG_JOINTS..].copy_from_slice(right);
    q
}
