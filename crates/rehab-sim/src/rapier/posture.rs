//! Standing postures with flat feet, by the model's inverse kinematics:
//! the soles keep their `q = 0` pose relative to the ground while the
//! pelvis (kept level) is lowered by `dz` and moved forward by `dx` (m),
//! i.e. the sole targets in the pelvis frame are `T(-dx, 0, dz) T_sole(0)`.
//!
//! Bending the knees with the sagittal angles alone (hip `-a`, knee `2a`,
//! ankle `-a`) does not keep the feet flat on this model: the ankle-flexion
//! axis is yawed 8 deg with the foot, so the foot rolls (about 0.8 deg at
//! a = 0.1 rad) and stands on its inner edge.

use nalgebra::{Isometry3, Translation3};
use rehab_core::kinematics::{join_legs, Model, Side, IK_MAX_ITERATIONS, JOINT_COUNT};

use super::PlantError;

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
const GUESS: [f64; 6] = [0.0, 0.0, -0.2, 0.4, -0.2, 0.0];

/// Joint angles (rad) standing with flat, level feet, the pelvis level,
/// lowered by `pelvis_lowering_m` and moved forward by `pelvis_forward_m`
/// from the `q = 0` stance.
pub fn standing_posture(
    model: &Model,
    pelvis_lowering_m: f64,
    pelvis_forward_m: f64,
) -> Result<[f64; JOINT_COUNT], PlantError> {
    if !(pelvis_lowering_m.is_finite() && pelvis_forward_m.is_finite()) {
        return Err(PlantError::InvalidInput {
            what: "standing posture offsets",
        });
    }
    let kin = model.forward(&Isometry3::identity(), &[0.0; JOINT_COUNT])?;
    let shift = Translation3::new(-pelvis_forward_m, 0.0, pelvis_lowering_m);
    let mut legs = [[0.0; 6]; 2];
    for (side, leg) in [Side::Left, Side::Right].into_iter().zip(legs.iter_mut()) {
        let target = shift * kin.foot_pose(side);
        let solution = model
            .inverse_kinematics(side, &target, &GUESS, IK_MAX_ITERATIONS)
            .map_err(|_| PlantError::PostureUnreachable { side: side.index() })?;
        *leg = solution.q;
    }
    Ok(join_legs(&legs[0], &legs[1]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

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
