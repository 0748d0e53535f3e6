//! Why the full-body plant cannot be built.

use std::fmt;

use rehab_core::kinematics::{KinematicsError, JOINT_NAMES};

/// Why [`super::FullBodyPlant::new`] fails.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlantError {
    /// A [`super::PlantConfig`] field is out of range (named).
    InvalidConfig {
        /// The field at fault.
        field: &'static str,
    },
    /// An initial joint angle lies outside the model's limits.
    InitialOutOfLimits {
        /// Joint index (see `JOINT_NAMES`).
        joint: usize,
    },
    /// Forward kinematics of the initial configuration failed.
    Kinematics(KinematicsError),
    /// Rapier refused a multibody joint (it would close a loop).
    JointRejected {
        /// Joint index.
        joint: usize,
    },
    /// [`super::standing_posture`]: the inverse kinematics of a leg did not
    /// reach its flat-foot target.
    PostureUnreachable {
        /// Side index (0 left, 1 right).
        side: usize,
    },
    /// A runtime input is not finite or out of range (named).
    InvalidInput {
        /// The input at fault.
        what: &'static str,
    },
    /// The multibody or one of its links is missing after construction
    /// (internal inconsistency, should not happen).
    MissingMultibody,
}

impl fmt::Display for PlantError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = |j: &usize| JOINT_NAMES.get(*j).copied().unwrap_or("?");
        match self {
            Self::InvalidConfig { field } => write!(f, "plant config: {field} is out of range"),
            Self::InitialOutOfLimits { joint } => {
                write!(f, "initial angle of {} is outside its limits", name(joint))
            }
            Self::Kinematics(e) => write!(f, "initial configuration: {e}"),
            Self::JointRejected { joint } => {
                write!(f, "rapier refused the multibody joint {}", name(joint))
            }
            Self::PostureUnreachable { side } => write!(
                f,
                "standing posture: the {} leg cannot reach its flat-foot target",
                if *side == 0 { "left" } else { "right" }
            ),
            Self::InvalidInput { what } => write!(f, "{what} is not finite or out of range"),
            Self::MissingMultibody => write!(f, "the rapier multibody is missing a link"),
        }
    }
}

impl std::error::Error for PlantError {}

impl From<KinematicsError> for PlantError {
    fn from(e: KinematicsError) -> Self {
        Self::Kinematics(e)
    }
}
