//! Tests of the parent module, compiled only under `#[cfg(test)]` (see its `mod tests;`).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use nalgebra::{Isometry3, SVector, Translation3, UnitQuaternion};
use proptest::prelude::*;
use std::format;

use super::tasks::displace;
use super::*;
use crate::kinematics::fixture::{model, Rng};
use crate::kinematics::{Model, Side, DOF, JOINT_COUNT, LEG_JOINTS};

/// A standing-like configuration: knees and hips bent, pelvis at the
/// origin, plus small random offsets.
fn configuration(rng: &mut Rng, spread: f64) -> (Isometry3<f64>, [f64; JOINT_COUNT]) {
    let leg = [0.0, 0.0, -0.3, 0.6, -0.3, 0.0];
    let mut q = [0.0; JOINT_COUNT];
    for (k, x) in q.iter_mut().enumerate() {
        *x = leg[k % LEG_JOINTS] + rng.range(-spread, spread);
    }
    let pelvis = Isometry3::from_parts(
        Translation3::new(rng.range(-0.1, 0.1), rng.range(-0.1, 0.1), 1.0),
        UnitQuaternion::from_euler_angles(
            rng.range(-0.1, 0.1),
            rng.range(-0.1, 0.1),
            rng.range(-1.0, 1.0),
        ),
    );
    (pelvis, q)
}

fn input(
    m: &Model,
    pelvis: Isometry3<f64>,
    q: [f64; JOINT_COUNT],
    nu: [f64; DOF],
    single: bool,
) -> WbcInput {
    let kin = m.forward(&pelvis, &q).unwrap();
    let c = kin.com();
    let stack = if single {
        let (_, r) = crate::kinematics::split_legs(&q);
        Stack::SingleSupport(SingleSupportStack {
            support: Side::Left,
            support_foot: FootReference::fixed(*kin.foot_pose(Side::Left)),
            swing_position_rad: r.map(|x| x + 0.05),
            swing_velocity_rad_s: [0.1; 6],
            swing_acceleration_rad_s2: [0.0; 6],
        })
    } else {
        Stack::DoubleSupport(DoubleSupportStack {
            left: FootReference::fixed(*kin.foot_pose(Side::Left)),
            right: FootReference::fixed(*kin.foot_pose(Side::Right)),
        })
    };
    WbcInput {
        pelvis,
        q,
        nu,
        stack,
        balance: BalanceReference {
            desired_cop: [c.x + 0.02, c.y - 0.01],
            omega: (9.81 / 0.9f64).sqrt(),
            com_height_m: c.z - 0.01,
            com_height_velocity_m_s: 0.0,
            pelvis_roll_pitch_rad: [0.02, -0.03],
            pelvis_rate_rad_s: [0.0; 2],
            pelvis_yaw_rad: None,
            standing_configuration_rad: [
                0.0, 0.0, -0.2, 0.4, -0.2, 0.0, 0.0, 0.0, -0.2, 0.4, -0.2, 0.0,
            ],
        },
        dt_s: 1e-3,
    }
}

fn random_nu(rng: &mut Rng, scale: f64) -> [f64; DOF] {
    let mut nu = [0.0; DOF];
    for x in nu.iter_mut() {
        *x = rng.range(-scale, scale);
    }
    nu
}

fn solve(m: &Model, inp: &WbcInput) -> (Tasks, HierarchySolution) {
    let mut tasks = Tasks::default();
    build_tasks(m, inp, &WbcGains::default(), &mut tasks).unwrap();
    let mut sol = HierarchySolution::default();
    solve_hierarchy(&tasks, &mut sol).unwrap();
    (tasks, sol)
}

fn task_values(tasks: &Tasks, x: &SVector<f64, DOF>, level: usize) -> SVector<f64, MAX_ROWS> {
    tasks.levels[level].jacobian * x
}

#[test]
fn level_zero_is_met_and_ranks_are_full() {
    let m = model();
    let mut rng = Rng::new(3);
    for single in [false, true] {
        for _ in 0..50 {
            let (p, q) = configuration(&mut rng, 0.2);
            let inp = input(&m, p, q, random_nu(&mut rng, 0.5), single);
            let (_, sol) = solve(&m, &inp);
            assert!(sol.residuals[0] < 1e-9, "{:?}", sol.residuals);
            // Levels 1 and 2 are feasible too; the damping (1e-6) costs a
            // relative error lambda^2 / s^2, larger on the CoM level.
            assert!(sol.residuals[1] < 1e-8, "{:?}", sol.residuals);
            assert!(sol.residuals[2] < 1e-8, "{:?}", sol.residuals);
            assert_eq!(sol.ranks, [12, 3, 2, 1], "{single}");
        }
    }
}

#[test]
fn lower_levels_do_not_disturb_higher_ones() {
    let m = model();
    let mut rng = Rng::new(4);
    for single in [false, true] {
        for _ in 0..30 {
            let (p, q) = configuration(&mut rng, 0.2);
            let base = input(&m, p, q, random_nu(&mut rng, 0.5), single);
            let (t0, s0) = solve(&m, &base);
            // Change level 3's target: levels 0..2 unchanged.
            let mut b3 = base;
            b3.balance.standing_configuration_rad[3] += 0.5;
            b3.balance.standing_configuration_rad[7] -= 0.3;
            let (t3, s3) = solve(&m, &b3);
            for k in 0..3 {
                assert!((s0.residuals[k] - s3.residuals[k]).abs() < 1e-9);
                let d =
                    task_values(&t0, &s0.acceleration, k) - task_values(&t3, &s3.acceleration, k);
                assert!(d.norm() < 1e-8, "level {k}: {}", d.norm());
            }
            assert!((s0.acceleration - s3.acceleration).norm() > 1e-6);
            // Change level 2's target: levels 0, 1 unchanged.
            let mut b2 = base;
            b2.balance.pelvis_roll_pitch_rad = [-0.1, 0.1];
            let (t2, s2) = solve(&m, &b2);
            for k in 0..2 {
                let d =
                    task_values(&t0, &s0.acceleration, k) - task_values(&t2, &s2.acceleration, k);
                assert!(d.norm() < 1e-8, "level {k}: {}", d.norm());
            }
            // Change level 1's target: level 0 unchanged.
            let mut b1 = base;
            b1.balance.desired_cop[0] += 0.05;
            let (t1, s1) = solve(&m, &b1);
            let d = task_values(&t0, &s0.acceleration, 0) - task_values(&t1, &s1.acceleration, 0);
            assert!(d.norm() < 1e-8, "{}", d.norm());
        }
    }
}

/// Central difference drift against the second difference of the CoM
/// position along `q (+) t nu`.
#[test]
fn com_drift_matches_second_difference() {
    let m = model();
    let mut rng = Rng::new(5);
    for _ in 0..20 {
        let (p, q) = configuration(&mut rng, 0.3);
        let nu = SVector::<f64, DOF>::from(random_nu(&mut rng, 1.0));
        let inp = input(&m, p, q, nu.into(), false);
        let mut tasks = Tasks::default();
        // Zero gains, omega tiny: level-1 target is -Jdot nu (+ omega^2 term).
        let gains = WbcGains {
            com_height_kp: 0.0,
            com_height_kd: 0.0,
            ..WbcGains::default()
        };
        build_tasks(&m, &inp, &gains, &mut tasks).unwrap();
        let c = m.forward(&p, &q).unwrap().com();
        let w2 = inp.balance.omega * inp.balance.omega;
        let drift_z = -tasks.levels[1].target[2];
        let drift_x = w2 * (c.x - inp.balance.desired_cop[0]) - tasks.levels[1].target[0];
        let h = 1e-3;
        let (pp, qp) = displace(&p, &q, &nu, h);
        let (pm, qm) = displace(&p, &q, &nu, -h);
        let cp = m.forward(&pp, &qp).unwrap().com();
        let cm = m.forward(&pm, &qm).unwrap().com();
        let second = (cp - 2.0 * c + cm) / (h * h);
        assert!(
            (second.z - drift_z).abs() < 1e-4 * (1.0 + second.z.abs()),
            "{} {}",
            second.z,
            drift_z
        );
        assert!(
            (second.x - drift_x).abs() < 1e-4 * (1.0 + second.x.abs()),
            "{} {}",
            second.x,
            drift_x
        );
    }
}

/// Integrate the whole body (base and joints) with the stack's
/// accelerations: both soles must stay where they are.
#[test]
fn double_support_keeps_both_feet_fixed() {
    let m = model();
    let mut rng = Rng::new(6);
    let (mut pelvis, mut q) = configuration(&mut rng, 0.1);
    let kin0 = m.forward(&pelvis, &q).unwrap();
    let feet = [*kin0.foot_pose(Side::Left), *kin0.foot_pose(Side::Right)];
    let c0 = kin0.com();
    let mut nu = SVector::<f64, DOF>::zeros();
    let mut sot = StackOfTasks::new(WbcGains::default(), &q, &[0.0; JOINT_COUNT]).unwrap();
    let mut out = WbcOutput::default();
    let dt = 1e-3;
    let mut max_err: f64 = 0.0;
    for _ in 0..400 {
        let mut inp = input(&m, pelvis, q, nu.into(), false);
        inp.stack = Stack::DoubleSupport(DoubleSupportStack {
            left: FootReference::fixed(feet[0]),
            right: FootReference::fixed(feet[1]),
        });
        // Move the CoM towards a CoP 3 cm ahead (Eq. 6 then accelerates it
        // away from u_d; keep u_d slightly behind the CoM target).
        inp.balance.desired_cop = [c0.x - 0.01, c0.y];
        inp.balance.com_height_m = c0.z - 0.02;
        sot.process(&m, &inp, &mut out).unwrap();
        assert!(out.residuals[0] < 1e-8, "{:?}", out.residuals);
        let a = SVector::<f64, DOF>::from(out.acceleration);
        nu += a * dt;
        let (p2, q2) = displace(&pelvis, &q, &nu, dt);
        pelvis = p2;
        q = q2;
        // The integrated joint targets are the integrated joint state.
        for (qt, qj) in out.joint_position_target_rad.iter().zip(q.iter()) {
            assert!((qt - qj).abs() < 1e-9);
        }
        let kin = m.forward(&pelvis, &q).unwrap();
        for (side, f) in [Side::Left, Side::Right].iter().zip(feet.iter()) {
            let p = kin.foot_pose(*side);
            let e = (p.translation.vector - f.translation.vector).norm()
                + (p.rotation * f.rotation.inverse()).angle();
            max_err = max_err.max(e);
        }
    }
    let c = m.forward(&pelvis, &q).unwrap().com();
    // The body did move (CoM ran forward and down).
    assert!((c - c0).norm() > 1e-3, "{}", (c - c0).norm());
    // Each step meets level 0 to 1e-8; what remains is the O(dt^2) error
    // of the 1 ms Euler integration of the whole body, held by the sole PD
    // (measured: 8.6e-6 m + rad over 0.4 s while the CoM moves centimetres).
    assert!(max_err < 2e-5, "feet moved by {max_err}");
}

#[test]
fn non_finite_inputs_are_errors() {
    let m = model();
    let mut rng = Rng::new(7);
    let (p, q) = configuration(&mut rng, 0.1);
    let base = input(&m, p, q, [0.0; DOF], true);
    let mut sot = StackOfTasks::new(WbcGains::default(), &q, &[0.0; JOINT_COUNT]).unwrap();
    let mut out = WbcOutput::default();
    let mut bad = base;
    bad.q[4] = f64::NAN;
    assert_eq!(
        sot.process(&m, &bad, &mut out),
        Err(WbcError::NonFiniteState)
    );
    let mut bad = base;
    bad.nu[2] = f64::INFINITY;
    assert_eq!(
        sot.process(&m, &bad, &mut out),
        Err(WbcError::NonFiniteState)
    );
    let mut bad = base;
    bad.balance.desired_cop[1] = f64::NAN;
    assert_eq!(
        sot.process(&m, &bad, &mut out),
        Err(WbcError::NonFiniteReference)
    );
    let mut bad = base;
    bad.balance.omega = f64::NAN;
    assert_eq!(sot.process(&m, &bad, &mut out), Err(WbcError::InvalidOmega));
    let mut bad = base;
    bad.dt_s = 0.0;
    assert_eq!(
        sot.process(&m, &bad, &mut out),
        Err(WbcError::InvalidTimeStep)
    );
    let mut bad = base;
    if let Stack::SingleSupport(s) = &mut bad.stack {
        s.swing_velocity_rad_s[0] = f64::NAN;
    }
    assert_eq!(
        sot.process(&m, &bad, &mut out),
        Err(WbcError::NonFiniteReference)
    );
    assert_eq!(out, WbcOutput::default(), "output untouched on error");
    let gains = WbcGains {
        pelvis_kp: f64::NAN,
        ..WbcGains::default()
    };
    assert_eq!(
        StackOfTasks::new(gains, &q, &[0.0; JOINT_COUNT]),
        Err(WbcError::InvalidGains)
    );
    // A NaN task is refused by the solver.
    let mut tasks = Tasks::default();
    tasks.levels[2].target[0] = f64::NAN;
    let mut sol = HierarchySolution::default();
    assert_eq!(
        solve_hierarchy(&tasks, &mut sol),
        Err(WbcError::NonFiniteTask { level: 2 })
    );
    // And the valid input still works afterwards.
    assert!(sot.process(&m, &base, &mut out).is_ok());
    use std::string::ToString;
    let e: &dyn core::error::Error = &WbcError::DecompositionFailed { level: 3 };
    assert!(e.to_string().contains("level 3"));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn random_finite_inputs_never_panic(
        seed in 1u64..u64::MAX,
        scale in prop_oneof![Just(1e-3), Just(1.0), Just(1e3), Just(1e150)],
        single in any::<bool>(),
        omega in prop_oneof![Just(1e-300), Just(3.3), Just(1e200), -1.0f64..10.0],
    ) {
        let m = model();
        let mut rng = Rng::new(seed);
        let mut q = [0.0; JOINT_COUNT];
        for x in q.iter_mut() {
            *x = rng.range(-scale, scale);
        }
        let pelvis = Isometry3::from_parts(
            Translation3::new(rng.range(-scale, scale), rng.range(-scale, scale), rng.range(-scale, scale)),
            UnitQuaternion::from_euler_angles(rng.range(-4.0, 4.0), rng.range(-4.0, 4.0), rng.range(-4.0, 4.0)),
        );
        let nu = random_nu(&mut rng, scale);
        let Ok(kin) = m.forward(&pelvis, &q) else { return Ok(()); };
        let mut inp = input(&m, pelvis, q, nu, single);
        inp.balance.omega = omega;
        inp.balance.desired_cop = [rng.range(-scale, scale), rng.range(-scale, scale)];
        if let Stack::SingleSupport(s) = &mut inp.stack {
            s.swing_position_rad = [rng.range(-scale, scale); 6];
            s.support = if rng.uniform() < 0.5 { Side::Left } else { Side::Right };
            s.support_foot = FootReference::fixed(*kin.foot_pose(s.support));
        }
        let mut sot = StackOfTasks::new(WbcGains::default(), &q, &[0.0; JOINT_COUNT]).unwrap();
        let mut out = WbcOutput::default();
        match sot.process(&m, &inp, &mut out) {
            Ok(()) => {
                prop_assert!(out.acceleration.iter().all(|v| v.is_finite()));
                prop_assert!(out.residuals.iter().all(|v| v.is_finite()));
            }
            Err(e) => prop_assert_eq!(out, WbcOutput::default(), "{}", e),
        }
    }
}

#[test]
fn a_held_yaw_adds_a_third_pelvis_row_that_drives_the_heading() {
    let m = model();
    let mut rng = Rng::new(8);
    let (p, q) = configuration(&mut rng, 0.2);
    let mut inp = input(&m, p, q, [0.0; DOF], true);
    let (_, _, yaw) = p.rotation.euler_angles();
    // Free yaw: two rows, no heading acceleration asked.
    let (tasks, _) = solve(&m, &inp);
    assert_eq!(tasks.levels[2].rows, 2);
    // Held 0.1 rad to the left of the current heading, at rest: the third
    // row asks w_z' = kp * 0.1, and single support has the room for it.
    inp.balance.pelvis_yaw_rad = Some(yaw + 0.1);
    let (tasks, sol) = solve(&m, &inp);
    assert_eq!(tasks.levels[2].rows, 3);
    assert_eq!(tasks.levels[2].jacobian[(2, 5)], 1.0);
    let kp = WbcGains::default().pelvis_kp;
    assert!((tasks.levels[2].target[2] - kp * 0.1).abs() < 1e-3 * kp);
    assert!(sol.residuals[2] < 1e-6, "{:?}", sol.residuals);
    assert!(
        (sol.acceleration[5] - kp * 0.1).abs() < 1e-2 * kp,
        "{}",
        sol.acceleration[5]
    );
    // A non-finite heading is refused.
    inp.balance.pelvis_yaw_rad = Some(f64::NAN);
    let mut t = Tasks::default();
    assert!(build_tasks(&m, &inp, &WbcGains::default(), &mut t).is_err());
}

/// A configuration with the left knee `knee_rad` from its lower limit,
/// closing at `rate_rad_s`.
fn near_knee_limit(m: &Model, knee_rad: f64, rate_rad_s: f64) -> WbcInput {
    let mut rng = Rng::new(11);
    let (p, _) = configuration(&mut rng, 0.0);
    // Every joint mid-range, the left knee near its lower limit.
    let (lo, hi) = m.limits_rad();
    let mut q: [f64; JOINT_COUNT] = core::array::from_fn(|j| 0.5 * (lo[j] + hi[j]));
    q[3] = lo[3] + knee_rad;
    let mut nu = [0.0; DOF];
    nu[6 + 3] = rate_rad_s;
    input(m, p, q, nu, false)
}

fn solve_with(m: &Model, inp: &WbcInput, gains: &WbcGains) -> (Tasks, HierarchySolution) {
    let mut tasks = Tasks::default();
    build_tasks(m, inp, gains, &mut tasks).unwrap();
    let mut sol = HierarchySolution::default();
    solve_hierarchy_damped(&tasks, gains.damping, &mut sol).unwrap();
    (tasks, sol)
}

#[test]
fn joint_limit_rows_appear_only_near_a_limit_and_push_back() {
    let m = model();
    let gains = WbcGains {
        joint_limit_margin_rad: 0.03,
        ..WbcGains::default()
    };
    // Far from every limit: level 0 is the soles alone, as without limits.
    let far = near_knee_limit(&m, 0.5, 0.0);
    let (tasks, _) = solve_with(&m, &far, &gains);
    assert_eq!(tasks.levels[0].rows, 12);
    // Inside the margin: one more row, on the knee, pushing it out.
    let inside = near_knee_limit(&m, 0.01, 0.0);
    let (tasks, sol) = solve_with(&m, &inside, &gains);
    assert_eq!(tasks.levels[0].rows, 13);
    assert_eq!(tasks.levels[0].jacobian[(12, 6 + 3)], 1.0);
    let expected = gains.joint_limit_kp * (0.03 - 0.01);
    assert!((tasks.levels[0].target[12] - expected).abs() < 1e-9);
    assert!(sol.residuals[0] < 1e-6, "{:?}", sol.residuals);
    assert!(
        sol.acceleration[6 + 3] > 0.9 * expected,
        "{}",
        sol.acceleration[6 + 3]
    );
    // Outside the margin but closing fast enough to cross it while
    // braking: a braking row (no spring).
    let closing = near_knee_limit(&m, 0.05, -2.0);
    let (tasks, sol) = solve_with(&m, &closing, &gains);
    assert_eq!(tasks.levels[0].rows, 13);
    assert!((tasks.levels[0].target[12] - gains.joint_limit_kd * 2.0).abs() < 1e-9);
    assert!(sol.acceleration[6 + 3] > 0.0);
    // Off by default (the strict stack of Appendix A).
    let (tasks, _) = solve_with(&m, &inside, &WbcGains::default());
    assert_eq!(tasks.levels[0].rows, 12);
}

#[test]
fn at_most_four_limit_rows_the_deepest_first() {
    let m = model();
    let gains = WbcGains {
        joint_limit_margin_rad: 0.03,
        ..WbcGains::default()
    };
    let mut inp = near_knee_limit(&m, 0.001, 0.0);
    let (lo, _) = m.limits_rad();
    // Six joints inside their margins, the deepest the left knee (0.029
    // deep) and the right ankle flexion (0.025 deep).
    for (j, depth) in [(2, 0.01), (4, 0.005), (8, 0.012), (9, 0.015), (10, 0.025)] {
        inp.q[j] = lo[j] + 0.03 - depth;
    }
    let (tasks, _) = solve_with(&m, &inp, &gains);
    assert_eq!(tasks.levels[0].rows, 12 + MAX_LIMIT_ROWS);
    let joints: std::vec::Vec<usize> = (12..16)
        .map(|r| {
            (0..JOINT_COUNT)
                .find(|j| tasks.levels[0].jacobian[(r, 6 + j)] == 1.0)
                .unwrap()
        })
        .collect();
    for j in [3, 10, 9, 8] {
        assert!(joints.contains(&j), "{joints:?}");
    }
}

#[test]
fn damping_bounds_the_acceleration_of_a_stretched_knee() {
    // Both knees straight: the soles' rows are nearly singular along the
    // legs, and a 2 cm CoM-height error asks for a large knee acceleration
    // of the strict hierarchy; more damping, less of it.
    let m = model();
    let mut rng = Rng::new(12);
    let (p, mut q) = configuration(&mut rng, 0.0);
    for j in [2, 3, 4, 8, 9, 10] {
        q[j] = if j % 6 == 3 { 1e-4 } else { 0.0 };
    }
    let mut inp = input(&m, p, q, [0.0; DOF], false);
    inp.balance.com_height_m += 0.02;
    let strict = solve_with(&m, &inp, &WbcGains::default()).1;
    let damped = solve_with(
        &m,
        &inp,
        &WbcGains {
            damping: 0.01,
            ..WbcGains::default()
        },
    )
    .1;
    let knee = |s: &HierarchySolution| s.acceleration[6 + 3].abs().max(s.acceleration[6 + 9].abs());
    // Measured: 1461 rad/s^2 strict, 813 with 0.01, 161 with 0.03: the
    // legs' smallest singular value here is about 0.01.
    assert!(
        knee(&damped) < 0.6 * knee(&strict),
        "{} vs {}",
        knee(&damped),
        knee(&strict)
    );
    let mut last = knee(&strict);
    for lambda in [0.003, 0.01, 0.03, 0.1] {
        let d = solve_with(
            &m,
            &inp,
            &WbcGains {
                damping: lambda,
                ..WbcGains::default()
            },
        )
        .1;
        assert!(
            knee(&d) < last,
            "lambda {lambda}: {} after {last}",
            knee(&d)
        );
        last = knee(&d);
    }
    assert!(damped.acceleration.iter().all(|a| a.is_finite()));
}
