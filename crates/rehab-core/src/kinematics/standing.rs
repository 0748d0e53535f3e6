//! Standing postures with flat feet, by the model's inverse kinematics:
//! the soles keep their `q = 0` pose relative to the ground while the
//! pelvis (kept level) is lowered by `dz` and moved forward by `dx` (m),
//! i.e. the sole targets in the pelvis frame are `T(-dx, 0, dz) T_sole(0)`.
//!
//! Bending the knees with the sagittal angles alone (hip `-a`, knee `2a`,
//! ankle `-a`) does not keep the feet flat on this model: the ankle-flexion
//! axis is yawed 8 deg with the foot, so the foot rolls (about 0.8 deg at
//! a = 0.1 rad) and stands on its inner edge.

use core::fmt;

use nalgebra::{Isometry3, Translation3};

use super::{join_legs, KinematicsError, Model, Side, IK_MAX_ITERATIONS, JOINT_COUNT, LEG_JOINTS};

/// Default pelvis lowering of the standing posture (m): slightly bent knees.
pub const STANDING_PELVIS_LOWERING_M: f64 = 0.01;
/// Default forward pelvis shift of the standing posture (m): brings the
/// CoM from 3.5 cm behind the ankles to 0.7 cm ahead of them, for margin
/// against backward pushes (the heel edge is 7.3 cm behind the ankle, the
/// toe 22.75 cm ahead). The ankle flexion is then -11.3 deg, 4.7 deg from
/// its limit: the ankle range (-16..+9 deg) bounds the feasible crouch
/// (e.g. 3 cm lowering with 2 cm forward shift is out of reach).
pub const STANDING_PELVIS_FORWARD_M: f64 = 0.04;

/// Initial guess of one leg for the IK: bent knee.
const GUESS: [f64; LEG_JOINTS] = [0.0, 0.0, -0.2, 0.4, -0.2, 0.0];

/// Why no standing posture was found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PostureError {
    /// An offset is NaN or infinite.
    InvalidInput,
    /// The forward kinematics of `q = 0` failed.
    Kinematics(KinematicsError),
    /// The inverse kinematics did not reach the sole target of a leg.
    Unreachable {
        /// The leg.
        side: Side,
    },
}

impl fmt::Display for PostureError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PostureError::InvalidInput => write!(f, "standing posture offsets must be finite"),
            PostureError::Kinematics(e) => write!(f, "standing posture: {e}"),
            PostureError::Unreachable { side } => {
                write!(f, "standing posture out of reach of the {side:?} leg")
            }
        }
    }
}

impl core::error::Error for PostureError {}

impl Model {
    /// Joint angles (rad) standing with flat, level feet, the pelvis level,
    /// lowered by `pelvis_lowering_m` and moved forward by
    /// `pelvis_forward_m` from the `q = 0` stance.
    pub fn standing_posture(
        &self,
        pelvis_lowering_m: f64,
        pelvis_forward_m: f64,
    ) -> Result<[f64; JOINT_COUNT], PostureError> {
        if !(pelvis_lowering_m.is_finite() && pelvis_forward_m.is_finite()) {
            return Err(PostureError::InvalidInput);
        }
        let kin = self
            .forward(&Isometry3::identity(), &[0.0; JOINT_COUNT])
            .map_err(PostureError::Kinematics)?;
        let shift = Translation3::new(-pelvis_forward_m, 0.0, pelvis_lowering_m);
        let mut legs = [[0.0; LEG_JOINTS]; 2];
        for (side, leg) in [Side::Left, Side::Right].into_iter().zip(legs.iter_mut()) {
            let target = shift * kin.foot_pose(side);
            let solution = self
                .inverse_kinematics(side, &target, &GUESS, IK_MAX_ITERATIONS)
                .map_err(|_| PostureError::Unreachable { side })?;
            *leg = solution.q;
        }
        Ok(join_legs(&legs[0], &legs[1]))
    }
}
