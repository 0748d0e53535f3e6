//! Standing postures with flat feet: the model's
//! [`Model::standing_posture`] with the plant's error type.

use rehab_core::kinematics::{Model, PostureError, JOINT_COUNT};
pub use rehab_core::kinematics::{STANDING_PELVIS_FORWARD_M, STANDING_PELVIS_LOWERING_M};

use super::PlantError;

/// Joint angles (rad) standing with flat, level feet, the pelvis level,
/// lowered by `pelvis_lowering_m` and moved forward by `pelvis_forward_m`
/// from the `q = 0` stance (see [`Model::standing_posture`]).
pub fn standing_posture(
    model: &Model,
    pelvis_lowering_m: f64,
    pelvis_forward_m: f64,
) -> Result<[f64; JOINT_COUNT], PlantError> {
    model
        .standing_posture(pelvis_lowering_m, pelvis_forward_m)
        .map_err(|e| match e {
            PostureError::InvalidInput => PlantError::InvalidInput {
                what: "standing posture offsets",
            },
            PostureError::Kinematics(k) => PlantError::Kinematics(k),
            PostureError::Unreachable { side } => {
                PlantError::PostureUnreachable { side: side.index() }
            }
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Isometry3, Vector3};
    use rehab_core::kinematics::Side;

    #[test]
    fn soles_are_level_and_placed() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/atalante.urdf");
        let model = rehab_hal::load_model_file(path).unwrap();
        let q = standing_posture(&model, 0.015, 0.03).unwrap();
        let zero = model
            .forward(&Isometry3::identity(), &[0.0; JOINT_COUNT])
            .unwrap();
        let bent = model.forward(&Isometry3::identity(), &q).unwrap();
        for side in [Side::Left, Side::Right] {
            let a = zero.foot_pose(side);
            let b = bent.foot_pose(side);
            let d = b.translation.vector - a.translation.vector;
            assert!((d - Vector3::new(-0.03, 0.0, 0.015)).norm() < 1e-8, "{d:?}");
            assert!(a.rotation.angle_to(&b.rotation) < 1e-8);
        }
        // Knees bent: a positive knee angle on both legs.
        assert!(q[3] > 0.05 && q[9] > 0.05);
    }
}
