//! Tests of the parent module, compiled only under `#[cfg(test)]` (see its `mod tests;`).
//! Unit tests of the kinematics on the note's joint table (fixture model).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use nalgebra::{Isometry3, Matrix3, SMatrix, Translation3, UnitQuaternion, Vector3};

use super::fixture::{model, Rng};
use super::*;

const H: f64 = 1e-6;

/// Pelvis pose perturbed along base coordinate `i` (0..3 translation, 3..6
/// world-frame rotation) by `h`.
fn perturb_base(pelvis: &Isometry3<f64>, i: usize, h: f64) -> Isometry3<f64> {
    let mut e = Vector3::zeros();
    e[i % 3] = h;
    if i < 3 {
        Isometry3::from_parts(
            Translation3::from(pelvis.translation.vector + e),
            pelvis.rotation,
        )
    } else {
        Isometry3::from_parts(
            pelvis.translation,
            UnitQuaternion::from_scaled_axis(e) * pelvis.rotation,
        )
    }
}

/// Configurations `(pelvis, q)` perturbed by `+-h` along coordinate `k` of nu.
fn perturbed(
    pelvis: &Isometry3<f64>,
    q: &[f64; JOINT_COUNT],
    k: usize,
    h: f64,
) -> (Isometry3<f64>, [f64; JOINT_COUNT]) {
    if k < 6 {
        (perturb_base(pelvis, k, h), *q)
    } else {
        let mut qp = *q;
        qp[k - 6] += h;
        (*pelvis, qp)
    }
}

#[test]
fn zero_pose_soles_are_1_0155_below_the_hips() {
    let m = model();
    let kin = m.forward(&Isometry3::identity(), &[0.0; 12]).unwrap();
    // y: 0.089 + 0.169 + 0.0028 - 0.169 = 0.0918 (hand-summed origins)
    let l = kin.foot_pose(Side::Left).translation.vector;
    let r = kin.foot_pose(Side::Right).translation.vector;
    assert!(
        (l - Vector3::new(0.0, 0.0918, -1.0155)).norm() < 1e-12,
        "{l}"
    );
    assert!(
        (r - Vector3::new(0.0, -0.0918, -1.0155)).norm() < 1e-12,
        "{r}"
    );
    // Feet yawed 8 degrees outwards.
    let (_, _, yaw) = kin.foot_pose(Side::Left).rotation.euler_angles();
    assert!((yaw - 8f64.to_radians()).abs() < 1e-12);
}

#[test]
fn knee_bend_moves_the_sole_on_a_circle() {
    let m = model();
    let theta = 0.7;
    let mut q = [0.0; 12];
    q[3] = theta;
    let kin = m.forward(&Isometry3::identity(), &q).unwrap();
    let l = kin.foot_pose(Side::Left).translation.vector;
    let lower = 0.418 + 0.1545;
    let expected = Vector3::new(-lower * theta.sin(), 0.0918, -0.443 - lower * theta.cos());
    assert!((l - expected).norm() < 1e-12, "{l} vs {expected}");
}

#[test]
fn com_jacobian_matches_finite_differences() {
    let m = model();
    let mut rng = Rng::new(7);
    for _ in 0..20 {
        let pelvis = rng.pelvis();
        let q = rng.configuration(&m, 0.0);
        let kin = m.forward(&pelvis, &q).unwrap();
        let jac = m.com_jacobian(&kin);
        for k in 0..DOF {
            let (pp, qp) = perturbed(&pelvis, &q, k, H);
            let (pm, qm) = perturbed(&pelvis, &q, k, -H);
            let fd = (m.com(&pp, &qp).unwrap() - m.com(&pm, &qm).unwrap()) / (2.0 * H);
            let col = jac.column(k).into_owned();
            assert!((fd - col).norm() < 1e-7, "column {k}: fd {fd} vs {col}");
        }
    }
}

#[test]
fn foot_jacobians_match_finite_differences() {
    let m = model();
    let mut rng = Rng::new(11);
    for _ in 0..20 {
        let pelvis = rng.pelvis();
        let q = rng.configuration(&m, 0.0);
        let kin = m.forward(&pelvis, &q).unwrap();
        for side in [Side::Left, Side::Right] {
            let jac = m.foot_jacobian(&kin, side);
            for k in 0..DOF {
                let (pp, qp) = perturbed(&pelvis, &q, k, H);
                let (pm, qm) = perturbed(&pelvis, &q, k, -H);
                let sp = *m.forward(&pp, &qp).unwrap().foot_pose(side);
                let sm = *m.forward(&pm, &qm).unwrap().foot_pose(side);
                let v = (sp.translation.vector - sm.translation.vector) / (2.0 * H);
                let w = (sp.rotation * sm.rotation.inverse()).scaled_axis() / (2.0 * H);
                let col = jac.column(k).into_owned();
                let fd = SMatrix::<f64, 6, 1>::new(v.x, v.y, v.z, w.x, w.y, w.z);
                assert!(
                    (fd - col).norm() < 1e-7,
                    "{side:?} column {k}: fd {fd} vs {col}"
                );
            }
        }
    }
}

#[test]
fn ik_round_trip_recovers_the_foot_pose() {
    let m = model();
    let mut rng = Rng::new(3);
    for _ in 0..50 {
        let q = rng.configuration(&m, 0.1);
        let kin = m.forward(&Isometry3::identity(), &q).unwrap();
        let (ql, qr) = split_legs(&q);
        for (side, q_leg) in [(Side::Left, ql), (Side::Right, qr)] {
            let target = *kin.foot_pose(side);
            let mut start = q_leg;
            for s in start.iter_mut() {
                *s += rng.range(-0.15, 0.15);
            }
            let sol = m.inverse_kinematics(side, &target, &start, 200).unwrap();
            let qs = match side {
                Side::Left => join_legs(&sol.q, &qr),
                Side::Right => join_legs(&ql, &sol.q),
            };
            let reached = *m
                .forward(&Isometry3::identity(), &qs)
                .unwrap()
                .foot_pose(side);
            let dp = (reached.translation.vector - target.translation.vector).norm();
            let dr = reached.rotation.angle_to(&target.rotation);
            assert!(
                dp < 1e-6 && dr < 1e-6,
                "{side:?}: {dp} m {dr} rad after {}",
                sol.iterations
            );
            assert!(sol.position_residual_m <= IK_TOLERANCE_M);
        }
    }
}

#[test]
fn ik_respects_limits_and_reports_unreachable_targets() {
    let m = model();
    let target = Isometry3::translation(0.0, 0.09, -3.0);
    let err = m
        .inverse_kinematics(Side::Left, &target, &[0.0; 6], 100)
        .unwrap_err();
    let IkError::NotConverged { best } = err else {
        panic!("expected NotConverged, got {err:?}");
    };
    assert!(best.iterations == 100);
    assert!(
        (best.position_residual_m - (3.0 - 1.0155)).abs() < 1e-3,
        "{best:?}"
    );
    let (lo, hi) = m.limits_rad();
    for k in 0..6 {
        assert!(best.q[k] >= lo[k] && best.q[k] <= hi[k]);
    }
    // Capped by IK_MAX_ITERATIONS whatever is asked.
    let IkError::NotConverged { best } = m
        .inverse_kinematics(Side::Left, &target, &[0.0; 6], usize::MAX)
        .unwrap_err()
    else {
        panic!()
    };
    assert_eq!(best.iterations, IK_MAX_ITERATIONS);
    let nan = Isometry3::translation(f64::NAN, 0.0, 0.0);
    assert_eq!(
        m.inverse_kinematics(Side::Left, &nan, &[0.0; 6], 10),
        Err(IkError::NonFiniteTarget)
    );
}

/// Reflection `y -> -y` of a pose: `M T M`.
fn mirror(iso: &Isometry3<f64>) -> Isometry3<f64> {
    let mm = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0));
    let r = mm * iso.rotation.to_rotation_matrix().into_inner() * mm;
    let t = mm * iso.translation.vector;
    Isometry3::from_parts(Translation3::from(t), UnitQuaternion::from_matrix(&r))
}

#[test]
fn mirrored_configuration_gives_mirrored_feet_and_com() {
    let m = model();
    let mut rng = Rng::new(5);
    for _ in 0..20 {
        let q = rng.configuration(&m, 0.0);
        let kin = m.forward(&Isometry3::identity(), &q).unwrap();
        let kin_m = m
            .forward(&Isometry3::identity(), &mirror_configuration(&q))
            .unwrap();
        for side in [Side::Left, Side::Right] {
            let a = mirror(kin.foot_pose(side));
            let b = kin_m.foot_pose(side.other());
            assert!((a.translation.vector - b.translation.vector).norm() < 1e-12);
            assert!(a.rotation.angle_to(&b.rotation) < 1e-9);
        }
        let c = kin.com();
        let cm = kin_m.com();
        assert!((Vector3::new(c.x, -c.y, c.z) - cm).norm() < 1e-12);
    }
}

#[test]
fn forward_rejects_non_finite_input() {
    let m = model();
    let mut q = [0.0; 12];
    q[4] = f64::NAN;
    assert_eq!(
        m.forward(&Isometry3::identity(), &q),
        Err(KinematicsError::NonFiniteJoint { joint: 4 })
    );
    let p = Isometry3::translation(f64::INFINITY, 0.0, 0.0);
    assert_eq!(
        m.forward(&p, &[0.0; 12]),
        Err(KinematicsError::NonFinitePelvis)
    );
}

#[test]
fn validate_rejects_broken_models() {
    let good = model();
    let rebuild = |f: &dyn Fn(&mut [JointModel; 12], &mut [BodyInertia; 13])| {
        let mut j = *good.joints();
        let mut b = *good.bodies();
        f(&mut j, &mut b);
        Model::new(
            j,
            b,
            [
                *good.sole_in_foot(Side::Left),
                *good.sole_in_foot(Side::Right),
            ],
        )
    };
    assert_eq!(
        rebuild(&|j, _| j[3].axis = Vector3::zeros()),
        Err(ModelValidationError::AxisNotUnit { joint: 3 })
    );
    assert_eq!(
        rebuild(&|_, b| b[5].mass_kg = -1.0),
        Err(ModelValidationError::NonPositiveMass { body: 5 })
    );
    assert_eq!(
        rebuild(&|_, b| b[2].com_m.x = f64::NAN),
        Err(ModelValidationError::NonFiniteBody { body: 2 })
    );
    assert_eq!(
        rebuild(&|j, _| j[7].lower_rad = 1.0),
        Err(ModelValidationError::InvertedLimits { joint: 7 })
    );
    assert_eq!(
        rebuild(&|_, b| b[1].inertia_kg_m2 = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 3.0))),
        Err(ModelValidationError::InvalidInertia { body: 1 })
    );
    assert!(good.validate().is_ok());
    assert!((good.total_mass_kg() - 149.8).abs() < 1e-9);
}
