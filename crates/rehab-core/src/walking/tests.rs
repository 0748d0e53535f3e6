//! Tests of the parent module, compiled only under `#[cfg(test)]`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use super::*;
use crate::controller::ControllerParams;
use crate::gait::{periodic_cycle, GaitParams};
use crate::kinematics::fixture::model;

fn swing() -> [[f64; LEG_JOINTS]; 96] {
    core::array::from_fn(|k| {
        let s = k as f64 / 95.0;
        [
            0.0,
            0.0,
            0.2 - 0.5 * s,
            0.2 + 0.3 * (s * (1.0 - s)),
            -0.1,
            0.0,
        ]
    })
}

fn walk(m: &Model) -> (WholeBodyWalk, BalanceMeasurement) {
    let cycle = periodic_cycle(&GaitParams::default()).unwrap();
    let samples = swing();
    let dt = cycle.params.single_support_s / 95.0;
    let controller = Controller::new(&cycle, 2, &samples, dt, ControllerParams::default()).unwrap();
    let q = m.standing_posture(0.01, 0.04).unwrap();
    let w = WholeBodyWalk::new(WalkGains::default(), controller, q).unwrap();
    let meas = BalanceMeasurement {
        q_rad: q,
        qd_rad_s: [0.0; JOINT_COUNT],
        imu_quaternion_wxyz: [1.0, 0.0, 0.0, 0.0],
        gyro_rad_s: [0.0; 3],
        foot_force_n: [700.0, 700.0],
        foot_cop_m: [[0.0, 0.0858], [0.0, -0.0858]],
    };
    (w, meas)
}

#[test]
fn a_walk_refuses_to_step_before_its_start_and_holds() {
    let m = model();
    let (mut w, meas) = walk(&m);
    let out = w.step(&m, &meas, 1.0, 1e-3);
    assert_eq!(out.fault, Some(WalkError::NotStarted));
    assert_eq!(out.joint_position_target_rad, meas.q_rad);
    assert_eq!(out.joint_velocity_target_rad_s, [0.0; JOINT_COUNT]);
}

#[test]
fn start_lays_the_feet_on_the_standing_footsteps() {
    let m = model();
    let (mut w, meas) = walk(&m);
    w.start(&m, &meas, 0.0).unwrap();
    let feet = w.controller().schedule().footsteps();
    let a = w.anchor().unwrap();
    let mean_x = 0.5 * (a[0].translation.x + a[1].translation.x);
    let mean_y = 0.5 * (a[0].translation.y + a[1].translation.y);
    assert!((mean_x - 0.5 * (feet[0][0] + feet[1][0])).abs() < 1e-12);
    assert!((mean_y - 0.5 * (feet[0][1] + feet[1][1])).abs() < 1e-12);
    for s in a {
        assert!(s.translation.z.abs() < 1e-15);
    }
}

#[test]
fn a_standing_tick_keeps_the_targets_near_the_posture() {
    let m = model();
    let (mut w, meas) = walk(&m);
    w.start(&m, &meas, 0.0).unwrap();
    for _ in 0..20 {
        let out = w.step(&m, &meas, 1.0, 1e-3);
        assert_eq!(out.fault, None);
        assert_eq!(out.swing, None);
        assert!(out.estimate.is_some());
        for (t, q) in out.joint_position_target_rad.iter().zip(meas.q_rad.iter()) {
            assert!((t - q).abs() < 0.01, "{t} vs {q}");
        }
    }
}

#[test]
fn bad_ticks_hold_the_last_targets() {
    let m = model();
    let (mut w, meas) = walk(&m);
    w.start(&m, &meas, 0.0).unwrap();
    let good = w.step(&m, &meas, 1.0, 1e-3);
    assert_eq!(good.fault, None);
    let held = good.joint_position_target_rad;
    let out = w.step(&m, &meas, 1.0, 0.0);
    assert_eq!(out.fault, Some(WalkError::InvalidTimeStep));
    assert_eq!(out.joint_position_target_rad, held);
    let mut bad = meas;
    bad.q_rad[3] = f64::NAN;
    let out = w.step(&m, &bad, 1.0, 1e-3);
    assert!(
        matches!(out.fault, Some(WalkError::Estimator(_))),
        "{:?}",
        out.fault
    );
    assert_eq!(out.joint_position_target_rad, held);
    assert_eq!(out.joint_velocity_target_rad_s, [0.0; JOINT_COUNT]);
    // And it resumes.
    assert_eq!(w.step(&m, &meas, 1.0, 1e-3).fault, None);
}
