//! Tests of the parent module, compiled only under `#[cfg(test)]`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use nalgebra::{Isometry3, SMatrix, SVector, Translation3, UnitQuaternion, Vector3};

use super::*;
use crate::kinematics::fixture::{model, Rng};
use crate::kinematics::{Side, DOF, LEG_JOINTS};

fn standing(m: &Model) -> [f64; JOINT_COUNT] {
    m.standing_posture(0.01, 0.04).unwrap()
}

fn measurement(
    q: [f64; JOINT_COUNT],
    qd: [f64; JOINT_COUNT],
    pelvis: &Isometry3<f64>,
    gyro: Vector3<f64>,
) -> BalanceMeasurement {
    let r = pelvis.rotation;
    BalanceMeasurement {
        q_rad: q,
        qd_rad_s: qd,
        imu_quaternion_wxyz: [r.w, r.i, r.j, r.k],
        gyro_rad_s: [gyro.x, gyro.y, gyro.z],
        foot_force_n: [700.0, 770.0],
        foot_cop_m: [[0.01, 0.1], [0.02, -0.1]],
    }
}

/// Joint rates keeping both soles still for a base twist `(v, w)`.
fn contact_rates(
    m: &Model,
    pelvis: &Isometry3<f64>,
    q: &[f64; JOINT_COUNT],
    v: Vector3<f64>,
    w: Vector3<f64>,
) -> [f64; JOINT_COUNT] {
    let kin = m.forward(pelvis, q).unwrap();
    let mut qd = [0.0; JOINT_COUNT];
    for side in [Side::Left, Side::Right] {
        let j = m.foot_jacobian(&kin, side);
        let base: SMatrix<f64, 6, 6> = j.fixed_view::<6, 6>(0, 0).into_owned();
        let leg: SMatrix<f64, 6, 6> = j.fixed_view::<6, 6>(0, 6 + side.first_joint()).into_owned();
        let twist = SVector::<f64, 6>::new(v.x, v.y, v.z, w.x, w.y, w.z);
        let rates = -(leg.try_inverse().unwrap() * (base * twist));
        for k in 0..LEG_JOINTS {
            qd[side.first_joint() + k] = rates[k];
        }
    }
    qd
}

/// The estimate's pelvis position and linear velocity are the truth's.
fn assert_base(e: &FloatingBaseEstimate, pelvis: &Isometry3<f64>, v: &Vector3<f64>) {
    assert!((e.pelvis.translation.vector - pelvis.translation.vector).norm() < 1e-12);
    for k in 0..3 {
        assert!(
            (e.nu[k] - v[k]).abs() < 1e-10,
            "v {k}: {} vs {}",
            e.nu[k],
            v[k]
        );
    }
}

#[test]
fn estimator_recovers_pose_twist_and_com() {
    let m = model();
    let mut rng = Rng::new(11);
    let q0 = standing(&m);
    for _ in 0..20 {
        let mut q = q0;
        for x in q.iter_mut() {
            *x += rng.range(-0.05, 0.05);
        }
        let pelvis = Isometry3::from_parts(
            Translation3::new(rng.range(-0.1, 0.1), rng.range(-0.1, 0.1), 1.0),
            UnitQuaternion::from_euler_angles(
                rng.range(-0.1, 0.1),
                rng.range(-0.1, 0.1),
                rng.range(-0.5, 0.5),
            ),
        );
        let kin = m.forward(&pelvis, &q).unwrap();
        let est = FloatingBaseEstimator::from_soles([
            *kin.foot_pose(Side::Left),
            *kin.foot_pose(Side::Right),
        ])
        .unwrap();
        let v = Vector3::new(
            rng.range(-0.2, 0.2),
            rng.range(-0.2, 0.2),
            rng.range(-0.1, 0.1),
        );
        let w = Vector3::new(
            rng.range(-0.3, 0.3),
            rng.range(-0.3, 0.3),
            rng.range(-0.3, 0.3),
        );
        let qd = contact_rates(&m, &pelvis, &q, v, w);
        let gyro = pelvis.rotation.inverse() * w;
        let e = est
            .estimate(&m, &measurement(q, qd, &pelvis, gyro), 3.3)
            .unwrap();
        assert_base(&e, &pelvis, &v);
        for k in 0..3 {
            assert!((e.nu[3 + k] - w[k]).abs() < 1e-12);
        }
        let mut nu = [0.0; DOF];
        nu[..3].copy_from_slice(v.as_slice());
        nu[3..6].copy_from_slice(w.as_slice());
        nu[6..].copy_from_slice(&qd);
        let cd = m.com_jacobian(&kin) * SVector::<f64, DOF>::from_row_slice(&nu);
        let c = kin.com();
        for k in 0..3 {
            assert!((e.com_m[k] - c[k]).abs() < 1e-12);
            assert!((e.com_velocity_m_s[k] - cd[k]).abs() < 1e-10);
        }
        assert!((e.dcm_m[0] - (c.x + cd.x / 3.3)).abs() < 1e-10);
        assert!(e.sole_mismatch_m < 1e-12 && e.velocity_mismatch_m_s < 1e-10);
        let cop = e.cop_m.unwrap();
        assert!((cop[0] - (700.0 * 0.01 + 770.0 * 0.02) / 1470.0).abs() < 1e-12);
    }
}

#[test]
fn single_support_estimate_rests_on_the_support_sole_only() {
    let m = model();
    let mut rng = Rng::new(5);
    let mut q = standing(&m);
    for x in q.iter_mut() {
        *x += rng.range(-0.05, 0.05);
    }
    let pelvis = Isometry3::from_parts(
        Translation3::new(0.05, -0.02, 1.0),
        UnitQuaternion::from_euler_angles(0.03, 0.1, 0.2),
    );
    let kin = m.forward(&pelvis, &q).unwrap();
    let mut est = FloatingBaseEstimator::from_soles([
        *kin.foot_pose(Side::Left),
        *kin.foot_pose(Side::Right),
    ])
    .unwrap();
    // The right (swing) leg moves at will; the left sole stays put.
    let v = Vector3::new(0.1, -0.05, 0.02);
    let w = Vector3::new(0.1, 0.2, -0.1);
    let mut qd = contact_rates(&m, &pelvis, &q, v, w);
    for k in 0..LEG_JOINTS {
        qd[Side::Right.first_joint() + k] = rng.range(-1.0, 1.0);
    }
    // Its anchor is stale (it lifted 5 cm and moved on).
    est.set_anchor(
        Side::Right,
        Isometry3::translation(0.3, -0.2, 0.05) * *kin.foot_pose(Side::Right),
    )
    .unwrap();
    let meas = measurement(q, qd, &pelvis, pelvis.rotation.inverse() * w);
    let e = est
        .estimate_on(&m, &meas, 3.3, Contact::Only(Side::Left))
        .unwrap();
    assert_base(&e, &pelvis, &v);
    // Resting on both would be off by half the stale anchor's offset.
    let both = est.estimate(&m, &meas, 3.3).unwrap();
    assert!((both.pelvis.translation.x - pelvis.translation.x - 0.15).abs() < 1e-9);
    // A non-finite anchor is refused and the old one kept.
    let before = *est.anchor();
    assert_eq!(
        est.set_anchor(Side::Left, Isometry3::translation(f64::NAN, 0.0, 0.0)),
        Err(EstimatorError::InvalidAnchor)
    );
    assert_eq!(*est.anchor(), before);
}

#[test]
fn anchor_lays_the_soles_flat_on_the_ground() {
    let m = model();
    let q = standing(&m);
    let pelvis = Isometry3::translation(0.3, -0.2, 0.0);
    let meas = measurement(q, [0.0; JOINT_COUNT], &pelvis, Vector3::zeros());
    let est = FloatingBaseEstimator::anchored(&m, &meas, [0.3, -0.2], 0.0).unwrap();
    for s in est.anchor() {
        assert!(s.translation.z.abs() < 1e-15);
        let z = s.rotation * Vector3::z();
        assert!((z.z - 1.0).abs() < 1e-12);
    }
    let e = est.estimate(&m, &meas, 3.0).unwrap();
    assert!((e.pelvis.translation.x - 0.3).abs() < 1e-4);
    assert!((e.pelvis.translation.y + 0.2).abs() < 1e-4);
    assert!(e.pelvis.translation.z > 0.5);
}

#[test]
fn cop_needs_load_and_finite_points() {
    let mut meas = measurement(
        [0.0; JOINT_COUNT],
        [0.0; JOINT_COUNT],
        &Isometry3::identity(),
        Vector3::zeros(),
    );
    meas.foot_force_n = [5.0, 0.0];
    assert_eq!(measured_cop(&meas), None);
    meas.foot_force_n = [100.0, 100.0];
    meas.foot_cop_m[1] = [f64::NAN; 2];
    assert_eq!(measured_cop(&meas), Some([0.01, 0.1]));
}

fn started() -> (Model, StandingBalance, BalanceMeasurement) {
    let m = model();
    let q = standing(&m);
    let mut b = StandingBalance::new(BalanceGains::default(), q, q).unwrap();
    let meas = measurement(
        q,
        [0.0; JOINT_COUNT],
        &Isometry3::identity(),
        Vector3::zeros(),
    );
    b.start(&m, &meas, [0.0, 0.0], 0.0).unwrap();
    // Standing still: the CoP under the CoM.
    let mut meas = meas;
    let c = b.reference_xy_m().unwrap();
    meas.foot_cop_m = [c, c];
    (m, b, meas)
}

#[test]
fn standing_still_keeps_targets_and_cop_inside() {
    let (m, mut b, meas) = started();
    let poly = b.support_polygon().unwrap();
    let q = meas.q_rad;
    for _ in 0..50 {
        let out = b.step(&m, &meas, 1e-3);
        assert_eq!(out.fault, None);
        assert!(poly.contains(out.desired_cop_m));
        for (t, q) in out.joint_position_target_rad.iter().zip(q.iter()) {
            assert!((t - q).abs() < 1e-3, "{t} vs {q}");
        }
    }
    assert_eq!(b.wbc_output().ranks[0], 12);
}

#[test]
fn failures_hold_the_last_good_targets() {
    let (m, mut b, meas) = started();
    let good = b.step(&m, &meas, 1e-3);
    assert_eq!(good.fault, None);
    let mut bad = meas;
    bad.q_rad[3] = f64::NAN;
    let out = b.step(&m, &bad, 1e-3);
    assert!(matches!(out.fault, Some(BalanceError::Estimator(_))));
    assert_eq!(
        out.joint_position_target_rad,
        good.joint_position_target_rad
    );
    assert_eq!(out.joint_velocity_target_rad_s, [0.0; JOINT_COUNT]);
    let out = b.step(&m, &meas, f64::NAN);
    assert_eq!(out.fault, Some(BalanceError::InvalidTimeStep));
    bad = meas;
    bad.imu_quaternion_wxyz = [0.0; 4];
    assert!(b.step(&m, &bad, 1e-3).fault.is_some());
    // Recovers.
    assert_eq!(b.step(&m, &meas, 1e-3).fault, None);
}

#[test]
fn not_started_and_bad_settings_are_refused() {
    let m = model();
    let q = standing(&m);
    let mut b = StandingBalance::new(BalanceGains::default(), q, q).unwrap();
    let meas = measurement(
        q,
        [0.0; JOINT_COUNT],
        &Isometry3::identity(),
        Vector3::zeros(),
    );
    let out = b.step(&m, &meas, 1e-3);
    assert_eq!(out.fault, Some(BalanceError::NotStarted));
    assert_eq!(out.joint_position_target_rad, q);
    let g = BalanceGains {
        cop_margin_m: f64::NAN,
        ..BalanceGains::default()
    };
    assert_eq!(
        StandingBalance::new(g, q, q).err(),
        Some(BalanceError::InvalidSupport)
    );
    let g = BalanceGains {
        cop_margin_m: 0.2,
        ..BalanceGains::default()
    };
    let mut b = StandingBalance::new(g, q, q).unwrap();
    assert_eq!(
        b.start(&m, &meas, [0.0; 2], 0.0),
        Err(BalanceError::InvalidSupport)
    );
    let g = BalanceGains {
        com_admittance_damping: -1.0,
        ..BalanceGains::default()
    };
    assert_eq!(
        StandingBalance::new(g, q, q).err(),
        Some(BalanceError::InvalidSupport)
    );
    let mut qn = q;
    qn[0] = f64::INFINITY;
    assert_eq!(
        StandingBalance::new(BalanceGains::default(), qn, q).err(),
        Some(BalanceError::NonFiniteReference)
    );
}
