//! The model: joint origins, axes and limits, body mass properties, and the
//! sole frames, validated once at construction (`Model::new`).
//!
//! Units: m, rad, kg, kg m^2, N m, rad/s.

use core::fmt;
use nalgebra::{Isometry3, Matrix3, Vector3};

use super::{BODY_COUNT, JOINT_COUNT};

/// Tolerance on the norm of a joint axis (must be a unit vector).
const AXIS_NORM_TOLERANCE: f64 = 1e-9;
/// Relative tolerance on the symmetry and triangle inequalities of an inertia.
const INERTIA_TOLERANCE: f64 = 1e-9;

/// One revolute joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointModel {
    /// Pose of the joint frame in the parent body frame at `q = 0`.
    pub origin: Isometry3<f64>,
    /// Unit rotation axis in the joint (= child body) frame.
    pub axis: Vector3<f64>,
    /// Lower position limit (rad).
    pub lower_rad: f64,
    /// Upper position limit (rad).
    pub upper_rad: f64,
    /// Maximum torque (N m).
    pub effort_nm: f64,
    /// Maximum speed (rad/s).
    pub velocity_rad_s: f64,
}

/// Mass properties of one rigid body, in the body frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyInertia {
    /// Mass (kg).
    pub mass_kg: f64,
    /// Centre of mass in the body frame (m).
    pub com_m: Vector3<f64>,
    /// Inertia tensor about the CoM, axes of the body frame (kg m^2).
    pub inertia_kg_m2: Matrix3<f64>,
}

/// Why a model is rejected by [`Model::validate`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelValidationError {
    /// A joint origin, axis or limit holds a NaN or an infinity.
    NonFiniteJoint {
        /// Joint index (see [`super::JOINT_NAMES`]).
        joint: usize,
    },
    /// A joint axis is not a unit vector (zero, or not normalised).
    AxisNotUnit {
        /// Joint index.
        joint: usize,
    },
    /// A joint's lower limit exceeds its upper limit.
    InvertedLimits {
        /// Joint index.
        joint: usize,
    },
    /// A joint's effort or velocity limit is not positive.
    NonPositiveEffortOrVelocity {
        /// Joint index.
        joint: usize,
    },
    /// A body's mass, CoM or inertia holds a NaN or an infinity.
    NonFiniteBody {
        /// Body index (see [`super::BODY_NAMES`]).
        body: usize,
    },
    /// A body's mass is zero or negative.
    NonPositiveMass {
        /// Body index.
        body: usize,
    },
    /// A body's inertia is not symmetric, has a non-positive principal
    /// moment, or violates the triangle inequality `Ixx + Iyy >= Izz` (and
    /// permutations).
    InvalidInertia {
        /// Body index.
        body: usize,
    },
    /// A sole frame holds a NaN or an infinity.
    NonFiniteSole {
        /// Side index (0 left, 1 right).
        side: usize,
    },
}

impl fmt::Display for ModelValidationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use super::{BODY_NAMES, JOINT_NAMES, SOLE_NAMES};
        let joint = |j: &usize| JOINT_NAMES.get(*j).copied().unwrap_or("?");
        let body = |b: &usize| BODY_NAMES.get(*b).copied().unwrap_or("?");
        match self {
            Self::NonFiniteJoint { joint: j } => {
                write!(f, "joint {}: non-finite origin, axis or limit", joint(j))
            }
            Self::AxisNotUnit { joint: j } => {
                write!(f, "joint {}: axis is not a unit vector", joint(j))
            }
            Self::InvertedLimits { joint: j } => {
                write!(f, "joint {}: lower limit above upper limit", joint(j))
            }
            Self::NonPositiveEffortOrVelocity { joint: j } => {
                write!(
                    f,
                    "joint {}: effort and velocity limits must be positive",
                    joint(j)
                )
            }
            Self::NonFiniteBody { body: b } => {
                write!(f, "body {}: non-finite mass, CoM or inertia", body(b))
            }
            Self::NonPositiveMass { body: b } => {
                write!(f, "body {}: mass must be positive", body(b))
            }
            Self::InvalidInertia { body: b } => write!(
                f,
                "body {}: inertia must be symmetric, positive and satisfy the triangle inequality",
                body(b)
            ),
            Self::NonFiniteSole { side } => write!(
                f,
                "sole frame {}: non-finite pose",
                SOLE_NAMES.get(*side).copied().unwrap_or("?")
            ),
        }
    }
}

/// The validated kinematic and inertial model (see the module docs of
/// [`super`] for the order and conventions).
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    joints: [JointModel; JOINT_COUNT],
    bodies: [BodyInertia; BODY_COUNT],
    soles: [Isometry3<f64>; 2],
    total_mass_kg: f64,
}

impl Model {
    /// A model from its joints, bodies and the two sole frames (pose of the
    /// left/right sole frame in the left/right foot body frame); rejected if
    /// [`Model::validate`] fails.
    pub fn new(
        joints: [JointModel; JOINT_COUNT],
        bodies: [BodyInertia; BODY_COUNT],
        soles: [Isometry3<f64>; 2],
    ) -> Result<Self, ModelValidationError> {
        let total_mass_kg = bodies.iter().map(|b| b.mass_kg).sum();
        let model = Self {
            joints,
            bodies,
            soles,
            total_mass_kg,
        };
        model.validate()?;
        Ok(model)
    }

    /// Checks every number: finite values, unit axes, ordered limits,
    /// positive efforts, velocities and masses, physical inertias.
    pub fn validate(&self) -> Result<(), ModelValidationError> {
        for (j, joint) in self.joints.iter().enumerate() {
            validate_joint(j, joint)?;
        }
        for (b, body) in self.bodies.iter().enumerate() {
            validate_body(b, body)?;
        }
        for (side, sole) in self.soles.iter().enumerate() {
            if !isometry_is_finite(sole) {
                return Err(ModelValidationError::NonFiniteSole { side });
            }
        }
        Ok(())
    }

    /// The joints, in [`super::JOINT_NAMES`] order.
    pub fn joints(&self) -> &[JointModel; JOINT_COUNT] {
        &self.joints
    }

    /// The bodies' mass properties, in [`super::BODY_NAMES`] order.
    pub fn bodies(&self) -> &[BodyInertia; BODY_COUNT] {
        &self.bodies
    }

    /// Pose of a sole frame in its foot body frame.
    pub fn sole_in_foot(&self, side: super::Side) -> &Isometry3<f64> {
        match side {
            super::Side::Left => &self.soles[0],
            super::Side::Right => &self.soles[1],
        }
    }

    /// Total mass (kg), positive.
    pub fn total_mass_kg(&self) -> f64 {
        self.total_mass_kg
    }

    /// Lower and upper limits (rad) of every joint.
    pub fn limits_rad(&self) -> ([f64; JOINT_COUNT], [f64; JOINT_COUNT]) {
        let mut lo = [0.0; JOINT_COUNT];
        let mut hi = [0.0; JOINT_COUNT];
        for ((l, h), j) in lo.iter_mut().zip(hi.iter_mut()).zip(self.joints.iter()) {
            *l = j.lower_rad;
            *h = j.upper_rad;
        }
        (lo, hi)
    }
}

fn isometry_is_finite(iso: &Isometry3<f64>) -> bool {
    iso.translation.vector.iter().all(|x| x.is_finite())
        && iso.rotation.coords.iter().all(|x| x.is_finite())
}

fn validate_joint(j: usize, joint: &JointModel) -> Result<(), ModelValidationError> {
    let finite = isometry_is_finite(&joint.origin)
        && joint.axis.iter().all(|x| x.is_finite())
        && [
            joint.lower_rad,
            joint.upper_rad,
            joint.effort_nm,
            joint.velocity_rad_s,
        ]
        .iter()
        .all(|x| x.is_finite());
    if !finite {
        return Err(ModelValidationError::NonFiniteJoint { joint: j });
    }
    if (joint.axis.norm() - 1.0).abs() > AXIS_NORM_TOLERANCE {
        return Err(ModelValidationError::AxisNotUnit { joint: j });
    }
    if joint.lower_rad > joint.upper_rad {
        return Err(ModelValidationError::InvertedLimits { joint: j });
    }
    if joint.effort_nm <= 0.0 || joint.velocity_rad_s <= 0.0 {
        return Err(ModelValidationError::NonPositiveEffortOrVelocity { joint: j });
    }
    Ok(())
}

fn validate_body(b: usize, body: &BodyInertia) -> Result<(), ModelValidationError> {
    let finite = body.mass_kg.is_finite()
        && body.com_m.iter().all(|x| x.is_finite())
        && body.inertia_kg_m2.iter().all(|x| x.is_finite());
    if !finite {
        return Err(ModelValidationError::NonFiniteBody { body: b });
    }
    if body.mass_kg <= 0.0 {
        return Err(ModelValidationError::NonPositiveMass { body: b });
    }
    if !inertia_is_physical(&body.inertia_kg_m2) {
        return Err(ModelValidationError::InvalidInertia { body: b });
    }
    Ok(())
}

/// Symmetric, positive definite (Sylvester's criterion) and the triangle
/// inequality on the diagonal moments (which holds in any frame for a real
/// mass distribution). Closed form: no iteration.
fn inertia_is_physical(i: &Matrix3<f64>) -> bool {
    let scale = i.trace().abs().max(f64::MIN_POSITIVE);
    let tol = INERTIA_TOLERANCE * scale;
    if (i - i.transpose()).amax() > tol {
        return false;
    }
    let (a, b, c) = (i[(0, 0)], i[(1, 1)], i[(2, 2)]);
    let minor2 = a * b - i[(0, 1)] * i[(1, 0)];
    let positive = a > 0.0 && minor2 > 0.0 && i.determinant() > 0.0;
    positive && a + b + tol >= c && b + c + tol >= a && a + c + tol >= b
}
