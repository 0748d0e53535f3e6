//! The committed model `assets/atalante.urdf` through the loader
//! (rehab-hal) and the kinematics (rehab-core): the note's standing figures,
//! finite-difference Jacobians, IK round trips and left/right symmetry.

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use rehab::core::kinematics::{join_legs, mirror_configuration, split_legs, Side, DOF};

mod common;

use common::fixture::{model, Rng};

#[test]
fn standing_com_matches_the_note() {
    let m = model();
    // Note: total about 150 kg (exoskeleton about 75 kg, patient 75 kg).
    assert!(
        (m.total_mass_kg() - 150.0).abs() < 1.0,
        "{}",
        m.total_mass_kg()
    );
    let kin = m.forward(&Isometry3::identity(), &[0.0; 12]).unwrap();
    let com = kin.com();
    let soles_z =
        0.5 * (kin.foot_pose(Side::Left).translation.z + kin.foot_pose(Side::Right).translation.z);
    let ankle_x = 0.5 * (kin.bodies()[6].translation.x + kin.bodies()[12].translation.x);
    let height = com.z - soles_z;
    let behind = ankle_x - com.x;
    println!(
        "standing CoM: {height:.4} m above the soles, {behind:.4} m behind the ankles, y {:.2e}",
        com.y
    );
    // Note: 0.918 m above the sole frame, 0.035 m behind the ankles (2 cm).
    assert!((height - 0.918).abs() < 0.02, "height {height}");
    assert!((behind - 0.035).abs() < 0.02, "behind {behind}");
    assert!(com.y.abs() < 1e-9);
    // Note: soles 1.0155 m below the hip axes at q = 0.
    assert!((soles_z + 1.0155).abs() < 1e-9);
}

fn perturbed(p: &Isometry3<f64>, q: &[f64; 12], k: usize, h: f64) -> (Isometry3<f64>, [f64; 12]) {
    let mut e = Vector3::zeros();
    let mut q = *q;
    match k {
        0..=2 => {
            e[k] = h;
            (
                Isometry3::from_parts(Translation3::from(p.translation.vector + e), p.rotation),
                q,
            )
        }
        3..=5 => {
            e[k - 3] = h;
            (
                Isometry3::from_parts(
                    p.translation,
                    UnitQuaternion::from_scaled_axis(e) * p.rotation,
                ),
                q,
            )
        }
        _ => {
            q[k - 6] += h;
            (*p, q)
        }
    }
}

#[test]
fn jacobians_of_the_asset_match_finite_differences() {
    let m = model();
    let mut rng = Rng(99);
    let h = 1e-6;
    for _ in 0..10 {
        let pelvis = Isometry3::from_parts(
            Translation3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), 1.0),
            UnitQuaternion::from_euler_angles(
                rng.range(-0.3, 0.3),
                rng.range(-0.3, 0.3),
                rng.range(-3.0, 3.0),
            ),
        );
        let q = rng.q(&m, 0.0);
        let kin = m.forward(&pelvis, &q).unwrap();
        let jc = m.com_jacobian(&kin);
        let jl = m.foot_jacobian(&kin, Side::Left);
        let jr = m.foot_jacobian(&kin, Side::Right);
        for k in 0..DOF {
            let (pp, qp) = perturbed(&pelvis, &q, k, h);
            let (pm, qm) = perturbed(&pelvis, &q, k, -h);
            let (kp, km) = (m.forward(&pp, &qp).unwrap(), m.forward(&pm, &qm).unwrap());
            let dc = (kp.com() - km.com()) / (2.0 * h);
            assert!((dc - jc.column(k)).norm() < 1e-7, "CoM column {k}");
            for (side, j) in [(Side::Left, &jl), (Side::Right, &jr)] {
                let (a, b) = (kp.foot_pose(side), km.foot_pose(side));
                let v = (a.translation.vector - b.translation.vector) / (2.0 * h);
                let w = (a.rotation * b.rotation.inverse()).scaled_axis() / (2.0 * h);
                assert!(
                    (v - j.fixed_view::<3, 1>(0, k)).norm() < 1e-7,
                    "{side:?} linear column {k}"
                );
                assert!(
                    (w - j.fixed_view::<3, 1>(3, k)).norm() < 1e-7,
                    "{side:?} angular column {k}"
                );
            }
        }
    }
}

#[test]
fn ik_round_trips_on_the_asset() {
    let m = model();
    let mut rng = Rng(2024);
    let mut worst: f64 = 0.0;
    let mut iterations = 0;
    for _ in 0..100 {
        let q = rng.q(&m, 0.1);
        let kin = m.forward(&Isometry3::identity(), &q).unwrap();
        let (ql, qr) = split_legs(&q);
        for (side, leg) in [(Side::Left, ql), (Side::Right, qr)] {
            let target = *kin.foot_pose(side);
            let start = leg.map(|x| x + rng.range(-0.2, 0.2));
            let sol = m.inverse_kinematics(side, &target, &start, 100).unwrap();
            let qs = match side {
                Side::Left => join_legs(&sol.q, &qr),
                Side::Right => join_legs(&ql, &sol.q),
            };
            let reached = *m
                .forward(&Isometry3::identity(), &qs)
                .unwrap()
                .foot_pose(side);
            let dp = (reached.translation.vector - target.translation.vector).norm();
            assert!(dp < 1e-6 && reached.rotation.angle_to(&target.rotation) < 1e-6);
            worst = worst.max(dp);
            iterations = iterations.max(sol.iterations);
        }
    }
    println!("IK round trips: worst {worst:.1e} m, at most {iterations} iterations");
}

#[test]
fn left_and_right_legs_mirror() {
    let m = model();
    let mm = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0));
    let mut rng = Rng(7);
    for _ in 0..20 {
        let q = rng.q(&m, 0.0);
        let a = m.forward(&Isometry3::identity(), &q).unwrap();
        let b = m
            .forward(&Isometry3::identity(), &mirror_configuration(&q))
            .unwrap();
        for side in [Side::Left, Side::Right] {
            let (pa, pb) = (a.foot_pose(side), b.foot_pose(side.other()));
            assert!((mm * pa.translation.vector - pb.translation.vector).norm() < 1e-12);
            let ra = mm * pa.rotation.to_rotation_matrix().into_inner() * mm;
            assert!((ra - pb.rotation.to_rotation_matrix().into_inner()).norm() < 1e-12);
        }
        assert!((mm * a.com() - b.com()).norm() < 1e-12);
    }
}
