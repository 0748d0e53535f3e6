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
    walk_with(m, WalkGains::default())
}

fn walk_with(m: &Model, gains: WalkGains) -> (WholeBodyWalk, BalanceMeasurement) {
    walk_with_params(m, gains, ControllerParams::default())
}

fn walk_with_params(
    m: &Model,
    gains: WalkGains,
    params: ControllerParams,
) -> (WholeBodyWalk, BalanceMeasurement) {
    let cycle = periodic_cycle(&GaitParams::default()).unwrap();
    let samples = swing();
    let dt = cycle.params.single_support_s / 95.0;
    let controller = Controller::new(&cycle, 2, &samples, dt, params).unwrap();
    let q = m.standing_posture(0.01, 0.04).unwrap();
    let w = WholeBodyWalk::new(gains, controller, q).unwrap();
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

#[test]
fn targets_out_of_bounds_are_caught() {
    use super::{diverged_joint, MAX_TARGET_OVERSHOOT_RAD, MAX_TARGET_RATE_RAD_S};
    let model = crate::kinematics::fixture::model();
    let (lo, hi) = model.limits_rad();
    let mid: [f64; JOINT_COUNT] = core::array::from_fn(|j| 0.5 * (lo[j] + hi[j]));
    assert_eq!(diverged_joint(&model, &mid, &[0.0; JOINT_COUNT]), None);
    // Just inside every bound.
    let mut q = mid;
    q[3] = hi[3] + 0.9 * MAX_TARGET_OVERSHOOT_RAD;
    let mut qd = [0.0; JOINT_COUNT];
    qd[7] = -0.9 * MAX_TARGET_RATE_RAD_S;
    assert_eq!(diverged_joint(&model, &q, &qd), None);
    // Beyond them, and non-finite.
    q[3] = hi[3] + 1.1 * MAX_TARGET_OVERSHOOT_RAD;
    assert_eq!(diverged_joint(&model, &q, &qd), Some(3));
    q[3] = mid[3];
    qd[7] = -1.1 * MAX_TARGET_RATE_RAD_S;
    assert_eq!(diverged_joint(&model, &q, &qd), Some(7));
    qd[7] = 0.0;
    q[10] = f64::NAN;
    assert_eq!(diverged_joint(&model, &q, &qd), Some(10));
}

#[test]
fn on_toes_turns_the_sole_about_its_toe_edge_heel_up() {
    use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
    let flat = Isometry3::from_parts(
        Translation3::new(0.3, -0.08, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -0.14),
    );
    let toe_x = 0.2275;
    let (pitch, rate) = (0.1, 0.5);
    let f = super::on_toes(&flat, toe_x, pitch, rate);
    // The toe edge stays where it was.
    let toe = Point3::new(toe_x, 0.0, 0.0);
    assert!(((f.pose * toe) - (flat * toe)).norm() < 1e-12);
    // The heel rises by the heel-to-toe length times sin(pitch).
    let heel = Point3::new(-0.073, 0.0, 0.0);
    let rise = (f.pose * heel).z - (flat * heel).z;
    assert!(
        (rise - (toe_x + 0.073) * libm::sin(pitch)).abs() < 1e-12,
        "{rise}"
    );
    // Its heading is kept.
    let x = f.pose.rotation * Vector3::x();
    assert!((libm::atan2(x.y, x.x) + 0.14).abs() < 1e-12);
    // The twist is the finite difference of the pose in pitch.
    let h = 1e-6;
    let g = super::on_toes(&flat, toe_x, pitch + rate * h, rate);
    let v = (g.pose.translation.vector - f.pose.translation.vector) / h;
    for (k, vk) in v.iter().enumerate() {
        assert!(
            (f.velocity[k] - vk).abs() < 1e-6,
            "{k}: {} vs {vk}",
            f.velocity[k]
        );
    }
    let w = flat.rotation * Vector3::y() * rate;
    for k in 0..3 {
        assert!((f.velocity[3 + k] - w[k]).abs() < 1e-12);
    }
}

/// The swing leg's targets 40 ms after lift-off, and at the end of the
/// double support (rad).
fn swing_targets_after_lift_off(gains: WalkGains) -> ([f64; LEG_JOINTS], [f64; LEG_JOINTS]) {
    let m = model();
    let (mut w, meas) = walk_with(&m, gains);
    w.start(&m, &meas, 0.0).unwrap();
    let mut last = [0.0; JOINT_COUNT];
    for _ in 0..3000 {
        let out = w.step(&m, &meas, 1.0, 1e-3);
        assert_eq!(out.fault, None);
        if let Some(side) = out.swing {
            let o = side.index() * LEG_JOINTS;
            let before: [f64; LEG_JOINTS] = core::array::from_fn(|j| last[o + j]);
            let mut after = out.joint_position_target_rad;
            for _ in 0..40 {
                let out = w.step(&m, &meas, 1.0, 1e-3);
                assert_eq!(out.fault, None);
                after = out.joint_position_target_rad;
            }
            return (core::array::from_fn(|j| after[o + j]), before);
        }
        last = out.joint_position_target_rad;
    }
    panic!("no lift-off");
}

#[test]
fn with_the_swing_start_blend_the_leg_leaves_from_where_it_stands() {
    let dist = |a: &[f64; LEG_JOINTS], b: &[f64; LEG_JOINTS]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    let (jump, from) = swing_targets_after_lift_off(WalkGains {
        swing_start_blend: 0.0,
        ..WalkGains::default()
    });
    let (blend, from_b) = swing_targets_after_lift_off(WalkGains {
        swing_start_blend: 0.5,
        ..WalkGains::default()
    });
    // The same double support up to the lift-off ...
    assert!(dist(&from, &from_b) < 1e-12);
    // ... then, towards the path's start (0.2 rad of hip flexion and knee
    // away here), the targets have moved at least twice as far without.
    let (d_jump, d_blend) = (dist(&jump, &from), dist(&blend, &from));
    assert!(
        d_jump > 0.02 && d_blend < 0.5 * d_jump,
        "{d_jump} {d_blend}"
    );
}

/// The fixture's walk with `gains` run to its first touchdown: the model,
/// the walk, its static measurement, the landed side and that tick's
/// targets.
fn walk_to_touchdown(
    gains: WalkGains,
) -> (
    Model,
    WholeBodyWalk,
    BalanceMeasurement,
    Side,
    [f64; JOINT_COUNT],
) {
    let m = model();
    let (mut w, meas) = walk_with(&m, gains);
    w.start(&m, &meas, 0.0).unwrap();
    for _ in 0..4000 {
        let out = w.step(&m, &meas, 1.0, 1e-3);
        assert_eq!(out.fault, None);
        if let Some((landed, _)) = out.landed {
            return (m, w, meas, landed, out.joint_position_target_rad);
        }
    }
    panic!("no touchdown");
}

/// The landed sole's height relative to the other sole in the targets at
/// the end of the double support after a touchdown on which the landed
/// foot reports `force_n`.
fn landed_sole_height_after(gains: WalkGains, force_n: f64) -> f64 {
    let (m, mut w, meas, landed, mut q) = walk_to_touchdown(gains);
    let mut unloaded = meas;
    unloaded.foot_force_n[landed.index()] = force_n;
    for _ in 0..1000 {
        let out = w.step(&m, &unloaded, 1.0, 1e-3);
        assert_eq!(out.fault, None);
        if out.swing.is_some() {
            break;
        }
        q = out.joint_position_target_rad;
    }
    let kin = m.forward(&Isometry3::identity(), &q).unwrap();
    let support = landed.other();
    kin.foot_pose(landed).translation.z - kin.foot_pose(support).translation.z
}

#[test]
fn the_landing_search_sinks_an_unloaded_landed_sole_only() {
    // Without foot-force difference control, which moves the soles too.
    let plain_gains = WalkGains {
        landing_search_m_s: 0.0,
        foot_force_gain_m_per_n_s: 0.0,
        foot_force_gain_landing_m_per_n_s: 0.0,
        wbc: WbcGains {
            joint_limit_margin_rad: 0.03,
            ..WalkGains::default().wbc
        },
        ..WalkGains::default()
    };
    let search = WalkGains {
        landing_search_m_s: 0.3,
        ..plain_gains
    };
    let plain = landed_sole_height_after(plain_gains, 0.0);
    // Unloaded: over the 0.2 s double support the target sinks to its 3 cm
    // depth (0.1 s at 0.3 m/s), and the stack pulls the leg down after it.
    // (The fixture's static measurement leaves the landed leg far from its
    // anchor, so only the direction is checked.)
    let sunk = landed_sole_height_after(search, 0.0);
    assert!(plain - sunk > 0.01, "{plain} {sunk}");
    // Loaded: it stays where it landed.
    let loaded = landed_sole_height_after(search, 700.0);
    assert!((loaded - landed_sole_height_after(plain_gains, 700.0)).abs() < 1e-9);
}

#[test]
fn the_estimator_rests_on_loaded_soles_only_when_asked() {
    use Contact::{Both, Only};
    use Side::{Left, Right};
    // Off: the phase's soles, loaded or not.
    assert_eq!(loaded_contact(Both, &[0.0, 900.0], 0.0), Both);
    assert_eq!(loaded_contact(Only(Left), &[0.0, 900.0], 0.0), Only(Left));
    // A sole the phase puts down but that hovers is dropped ...
    assert_eq!(loaded_contact(Both, &[10.0, 900.0], 150.0), Only(Right));
    assert_eq!(loaded_contact(Both, &[900.0, 10.0], 150.0), Only(Left));
    assert_eq!(
        loaded_contact(Only(Left), &[10.0, 900.0], 150.0),
        Only(Right)
    );
    // ... unless the other carries nothing either (a jump, a bad sensor).
    assert_eq!(loaded_contact(Both, &[10.0, 20.0], 150.0), Both);
    assert_eq!(loaded_contact(Only(Left), &[10.0, 20.0], 150.0), Only(Left));
    assert_eq!(
        loaded_contact(Only(Right), &[f64::NAN, 900.0], 150.0),
        Only(Right)
    );
    assert_eq!(loaded_contact(Both, &[600.0, 800.0], 150.0), Both);
}

#[test]
fn an_estimator_threshold_that_is_not_a_force_is_refused() {
    let cycle = periodic_cycle(&GaitParams::default()).unwrap();
    let samples = swing();
    let dt = cycle.params.single_support_s / 95.0;
    for bad in [f64::NAN, -1.0, f64::INFINITY] {
        let controller =
            Controller::new(&cycle, 2, &samples, dt, ControllerParams::default()).unwrap();
        let gains = WalkGains {
            estimator_contact_n: bad,
            ..WalkGains::default()
        };
        let q = [0.0; JOINT_COUNT];
        assert_eq!(
            WholeBodyWalk::new(gains, controller, q).err(),
            Some(WalkError::InvalidGains),
            "{bad}"
        );
    }
}

#[test]
fn gains_out_of_range_are_refused_by_the_walk_and_in_range_walks_start() {
    let cycle = periodic_cycle(&GaitParams::default()).unwrap();
    let samples = swing();
    let dt = cycle.params.single_support_s / 95.0;
    let q = [0.0; JOINT_COUNT];
    let new = |gains: WalkGains| {
        let controller =
            Controller::new(&cycle, 2, &samples, dt, ControllerParams::default()).unwrap();
        WholeBodyWalk::new(gains, controller, q).err()
    };
    let bad: [(&str, fn(&mut WalkGains)); 3] = [
        ("foot_damping.gain_rad_per_m_s = -1", |g| {
            g.foot_damping.gain_rad_per_m_s = -1.0
        }),
        ("com_admittance_gain = inf", |g| {
            g.com_admittance_gain = f64::INFINITY
        }),
        ("handover_share = 0.3", |g| g.handover_share = 0.3),
    ];
    for (name, set) in bad {
        let mut gains = WalkGains::default();
        set(&mut gains);
        assert_eq!(new(gains), Some(WalkError::InvalidGains), "{name}");
    }
    let mut gains = WalkGains::default();
    gains.foot_damping.gain_rad_per_m_s = 20.0;
    assert_eq!(new(gains), None);
}

#[test]
fn the_cop_split_puts_the_combined_cop_on_u_d_moving_both_soles_alike() {
    let (l, r) = (
        nalgebra::Point3::new(0.3, 0.09, 0.0),
        nalgebra::Point3::new(0.14, -0.08, 0.0),
    );
    for cop in [[0.22, 0.0], [0.25, 0.03], [0.2, -0.05], [0.3, 0.09]] {
        let (share, [cl, cr]) = cop_split(&l, &r, cop);
        assert!((0.0..=1.0).contains(&share));
        for k in 0..2 {
            let combined = share * cl[k] + (1.0 - share) * cr[k];
            assert!((combined - cop[k]).abs() < 1e-12, "{cop:?}");
        }
        let (dl, dr) = ([cl[0] - l.x, cl[1] - l.y], [cr[0] - r.x, cr[1] - r.y]);
        assert!((dl[0] - dr[0]).abs() < 1e-12 && (dl[1] - dr[1]).abs() < 1e-12);
    }
    // On a sole centre: all the weight there, no offset.
    let (share, [cl, _]) = cop_split(&l, &r, [l.x, l.y]);
    assert!((share - 1.0).abs() < 1e-12 && (cl[0] - l.x).abs() < 1e-12);
}

/// The double support's foot damping, through a double support with both
/// soles' measured CoPs off their shares: both ankles turn, the sole on
/// its toe about the world roll axis only; off (gain 0), nothing turns.
#[test]
fn in_double_support_both_soles_are_damped_the_toe_sole_in_roll_only() {
    let run = |gain: f64| {
        let gains = WalkGains {
            foot_damping: FootDampingGains {
                double_support_gain_rad_per_m_s: gain,
                // No leak and no bound: what a tick adds stays.
                leak_s: 1e6,
                limit_rad: 10.0,
                ..WalkGains::default().foot_damping
            },
            // The rear sole on its toe from the double support's start.
            toe_off_s: 10.0,
            ..WalkGains::default()
        };
        // The fixture's loaded soles release the swing leg before the end
        // of its path; the double support follows.
        let (m, mut w, meas, landed, _) = walk_to_touchdown(gains);
        while w.step(&m, &meas, 1.0, 1e-3).telemetry.phase != Some(PhaseKind::Double) {}
        let start = w.double_support_damping_rad();
        // The soles' CoPs 2 cm apart outwards, their combined CoP (equal
        // loads) unchanged: the admittance sees the same CoP.
        let mut off = meas;
        off.foot_cop_m[0][1] += 0.02;
        off.foot_cop_m[1][1] -= 0.02;
        let mut pelvis = Isometry3::identity();
        for _ in 0..50 {
            let out = w.step(&m, &off, 1.0, 1e-3);
            assert_eq!(out.fault, None);
            assert_eq!(out.telemetry.phase, Some(PhaseKind::Double));
            pelvis = out.estimate.unwrap().pelvis;
        }
        let end = w.double_support_damping_rad();
        let added: [[f64; 2]; 2] =
            core::array::from_fn(|s| core::array::from_fn(|j| end[s][j] - start[s][j]));
        (m, meas, landed, added, pelvis)
    };
    let (_, _, _, zero, _) = run(0.0);
    assert_eq!(zero, [[0.0; 2]; 2]);
    let (m, meas, landed, added, pelvis) = run(5.0);
    // The ankle axes as the walk turned them (its estimate of the pelvis).
    let kin = m.forward(&pelvis, &meas.q_rad).unwrap();
    let turn = |side: Side| {
        let o = side.first_joint() + 4;
        let [a, b] = [kin.joint_axis(o).unwrap(), kin.joint_axis(o + 1).unwrap()];
        let d = added[side.index()];
        a * d[0] + b * d[1]
    };
    // The landed sole carries the next step; the other rises on its toe.
    let (front, toe) = (turn(landed), turn(landed.other()));
    assert!(front.x.abs() > 1e-4 && front.y.abs() > 1e-4, "{front:?}");
    assert!(toe.x.abs() > 1e-4, "{toe:?}");
    assert!(toe.y.abs() < 1e-3 * toe.x.abs(), "{toe:?}");
}

#[test]
fn after_a_lift_off_the_support_soles_double_support_offsets_leak_at_their_own_rate() {
    let (lift_off_leak, leak) = (0.1, 0.3);
    let gains = WalkGains {
        foot_damping: FootDampingGains {
            double_support_gain_rad_per_m_s: 5.0,
            leak_s: leak,
            lift_off_leak_s: lift_off_leak,
            limit_rad: 10.0,
            ..WalkGains::default().foot_damping
        },
        ..WalkGains::default()
    };
    let (m, mut w, meas, landed, _) = walk_to_touchdown(gains);
    // The soles' CoPs apart through the double support wind both offsets up.
    let mut off = meas;
    off.foot_cop_m[0][1] += 0.02;
    off.foot_cop_m[1][1] -= 0.02;
    let mut lifted = false;
    let mut double = false;
    for _ in 0..5000 {
        let out = w.step(&m, &off, 1.0, 1e-3);
        double |= out.telemetry.phase == Some(PhaseKind::Double);
        if !double {
            continue;
        }
        assert_eq!(out.fault, None);
        if out.telemetry.phase == Some(PhaseKind::Single) {
            lifted = true;
            break;
        }
    }
    assert!(lifted, "the next single support never came");
    // The rear sole in the air.
    let mut swinging = meas;
    swinging.foot_force_n[landed.other().index()] = 0.0;
    assert_eq!(w.step(&m, &swinging, 1.0, 1e-3).fault, None);
    let start = w.double_support_damping_rad();
    assert!(start.iter().flatten().all(|o| o.abs() > 1e-5), "{start:?}");
    let ticks = 100;
    for _ in 0..ticks {
        assert_eq!(w.step(&m, &swinging, 1.0, 1e-3).fault, None);
    }
    let end = w.double_support_damping_rad();
    // The landed sole carries the step: its offsets leak at their own
    // rate, the lifted sole's at the shared one.
    for (side, t_leak) in [(landed, lift_off_leak), (landed.other(), leak)] {
        let decay = (1.0 - 1e-3 / t_leak).powi(ticks);
        for j in 0..2 {
            let (a, b) = (start[side.index()][j], end[side.index()][j]);
            assert!(
                (b - a * decay).abs() < 1e-9,
                "{side:?} {j}: {a} -> {b}, decay {decay}"
            );
        }
    }
}

/// The height difference the foot-force control sets on the first tick of
/// the double support after a touchdown, with the landed sole unloaded.
fn first_landing_tick_height_difference(gains: WalkGains) -> f64 {
    let (m, mut w, meas, landed, _) = walk_to_touchdown(gains);
    let mut unloaded = meas;
    unloaded.foot_force_n[landed.index()] = 0.0;
    let out = w.step(&m, &unloaded, 1.0, 1e-3);
    assert_eq!(out.fault, None);
    assert_eq!(w.controller().telemetry().phase, Some(PhaseKind::Double));
    w.foot_dz_m
}

#[test]
fn the_foot_force_gain_starts_each_landing_from_its_landing_value() {
    // The fixture's static soles both carry 700 N: no measured touchdown,
    // the single support runs to its end.
    let gains = |landing| WalkGains {
        foot_force_gain_m_per_n_s: 2e-4,
        foot_force_gain_landing_m_per_n_s: landing,
        touchdown_force_n: 0.0,
        ..WalkGains::default()
    };
    // From 0 at the landing: one tick in, nothing has moved yet ...
    let ramp = first_landing_tick_height_difference(gains(0.0));
    // ... while the constant gain moves the soles at once: 1 ms at 2e-4
    // m/(N s) on an error of the order of the weight is a few tenths of
    // a millimetre.
    let constant = first_landing_tick_height_difference(gains(2e-4));
    assert!(ramp.abs() < 0.05 * constant.abs(), "{ramp} {constant}");
    assert!(constant.abs() > 1e-4, "{constant}");
}

/// Eq. (5) on the whole robot: a swing leg sitting on the stack's set point
/// `(q*, q*')`, sagging under its own weight by `tau_g / Kp` as the drives'
/// PD does, is read as on the path `(P(sigma*), sigma_dot* T(sigma*))`:
/// the stack's offset from the path and the sag are not the patient's push.
#[test]
fn a_swing_leg_on_its_set_point_reads_as_on_the_path() {
    let m = model();
    let (mut w, meas) = walk_with(
        &m,
        WalkGains {
            touchdown_force_n: 0.0,
            ..WalkGains::default()
        },
    );
    w.start(&m, &meas, 0.0).unwrap();
    let mut ticks_in_single = 0;
    for _ in 0..4000 {
        let out = w.step(&m, &meas, 1.0, 1e-3);
        assert_eq!(out.fault, None);
        if out.swing.is_some() {
            ticks_in_single += 1;
        }
        if ticks_in_single == 200 {
            break;
        }
    }
    let s = w.swing.expect("in single support");
    let kin = m.forward(&w.reference_pelvis, &w.target_q_rad).unwrap();
    let sag = m.static_torques(&kin, &[FootLoad::NONE; 2]);
    let kp = w.controller().params().guide.kp;
    let o = s.first_joint();
    let mut on_set_point = meas;
    for j in 0..LEG_JOINTS {
        on_set_point.q_rad[o + j] = w.target_q_rad[o + j] - sag[o + j] / kp[j];
        on_set_point.qd_rad_s[o + j] = w.target_qd_rad_s[o + j];
    }
    let (q, q_dot) = w.swing_leg_on_its_path(&m, &on_set_point);
    let t = w.controller().telemetry();
    let path = w.controller().path();
    let (p, v) = (path.point(t.sigma), path.tangent(t.sigma));
    let (p, v) = if s == Side::Right {
        (mirror_leg(&p), mirror_leg(&v))
    } else {
        (p, v)
    };
    for j in 0..LEG_JOINTS {
        assert!(
            (q[o + j] - p[j]).abs() < 1e-9,
            "joint {j}: {} {}",
            q[o + j],
            p[j]
        );
        let want = v[j] * t.planned_velocity;
        assert!((q_dot[o + j] - want).abs() < 1e-9, "joint {j}");
    }
    // The set point itself is off the path here (the blend's offset and
    // the stack's lag), and the sag is not nothing: the test means
    // something.
    let off: f64 = (0..LEG_JOINTS)
        .map(|j| (on_set_point.q_rad[o + j] - p[j]).abs())
        .fold(0.0, f64::max);
    assert!(off > 1e-3, "{off}");
    // The stance leg is read as measured.
    let stance = s.other().first_joint();
    assert_eq!(
        q[stance..stance + LEG_JOINTS],
        meas.q_rad[stance..stance + LEG_JOINTS]
    );
}

#[test]
fn landing_correction_handover_and_final_drop_gains_that_are_not_gains_are_refused() {
    let cycle = periodic_cycle(&GaitParams::default()).unwrap();
    let samples = swing();
    let dt = cycle.params.single_support_s / 95.0;
    let bad_gains = [
        WalkGains {
            handover_share: 0.4,
            ..WalkGains::default()
        },
        WalkGains {
            handover_share: f64::NAN,
            ..WalkGains::default()
        },
        WalkGains {
            landing_correction: LandingCorrectionGains {
                filter_s: f64::NAN,
                ..LandingCorrectionGains::default()
            },
            ..WalkGains::default()
        },
        WalkGains {
            final_com_drop_m: -0.02,
            ..WalkGains::default()
        },
        WalkGains {
            final_com_drop_m: f64::INFINITY,
            ..WalkGains::default()
        },
        WalkGains {
            landing_correction: LandingCorrectionGains {
                limit_rad: -0.1,
                ..LandingCorrectionGains::default()
            },
            ..WalkGains::default()
        },
    ];
    for gains in bad_gains {
        let controller =
            Controller::new(&cycle, 2, &samples, dt, ControllerParams::default()).unwrap();
        assert_eq!(
            WholeBodyWalk::new(gains, controller, [0.0; JOINT_COUNT]).err(),
            Some(WalkError::InvalidGains),
            "{gains:?}"
        );
    }
}

#[test]
fn a_rear_sole_rising_on_its_toe_keeps_its_toe_on_the_anchor() {
    let m = model();
    let (_, mut meas) = walk(&m);
    let toe_x = 0.2275;
    let anchor = Isometry3::from_parts(
        Translation3::new(0.3, 0.08, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.1),
    );
    for pitch in [0.0, 0.05, 0.1] {
        // The pelvis pitched back by `pitch`: the soles turn heel up.
        let imu = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), pitch);
        meas.imu_quaternion_wxyz = [imu.w, imu.i, imu.j, imu.k];
        let p = pivoted_on_toe(&m, &meas, &anchor, Side::Left, toe_x).unwrap();
        let toe = nalgebra::Point3::new(toe_x, 0.0, 0.0);
        assert!(((p * toe) - (anchor * toe)).norm() < 1e-12, "{pitch}");
        // Turned about the anchor's own y axis only: its heading is kept.
        let x = p.rotation * Vector3::x();
        let heading = anchor.rotation * Vector3::x();
        assert!((x.y.atan2(x.x) - heading.y.atan2(heading.x)).abs() < 1e-9);
    }
    meas.imu_quaternion_wxyz = [0.0; 4];
    assert!(pivoted_on_toe(&m, &meas, &anchor, Side::Left, toe_x).is_none());
}

/// One patient-driven tick (the rate read by Eq. (5)) in the middle of a
/// single support, past the lift-off blend and before the landing
/// correction fades in: the swing leg's output targets and the path point
/// of the tick.
fn patient_tick_mid_swing(gains: WalkGains) -> (WalkOutput, [f64; LEG_JOINTS], [f64; LEG_JOINTS]) {
    let m = model();
    let (mut w, meas) = walk_with(&m, gains);
    w.start(&m, &meas, 0.0).unwrap();
    for _ in 0..4000 {
        w.step(&m, &meas, 1.0, 1e-3);
        let t = w.controller().telemetry();
        if w.swing.is_some() && t.sigma > 0.4 * t.path_length {
            break;
        }
    }
    let out = w.step(&m, &meas, f64::NAN, 1e-3);
    assert_eq!(out.fault, None);
    let t = out.telemetry;
    let s = out.swing.expect("in single support");
    let path = w.controller().path();
    let (p, v) = (path.point(t.sigma), path.tangent(t.sigma));
    let v = core::array::from_fn(|j| v[j] * t.planned_velocity);
    if s == Side::Right {
        (out, mirror_leg(&p), mirror_leg(&v))
    } else {
        (out, p, v)
    }
}

#[test]
fn read_by_eq5_the_swing_leg_is_driven_by_eq3_itself() {
    let (out, p, v) = patient_tick_mid_swing(WalkGains::default());
    let o = out.swing.unwrap().first_joint();
    for j in 0..LEG_JOINTS {
        assert!(
            (out.joint_position_target_rad[o + j] - p[j]).abs() < 1e-12,
            "joint {j}"
        );
        assert!(
            (out.joint_velocity_target_rad_s[o + j] - v[j]).abs() < 1e-12,
            "joint {j}"
        );
    }
    // Through the stack's tracking the targets lag the path point.
    let (out, p, _) = patient_tick_mid_swing(WalkGains {
        drive_swing_on_path: false,
        ..WalkGains::default()
    });
    let lag = (0..LEG_JOINTS)
        .map(|j| (out.joint_position_target_rad[o + j] - p[j]).abs())
        .fold(0.0, f64::max);
    assert!(lag > 1e-6, "{lag}");
}

/// Read by Eq. (5), a step holds the pace of the previous single support
/// (the nominal rate before the first step) from its very first tick over
/// the first `read_from_fraction` of the path, and only then reads the leg.
/// The first tick of a single support used to read Eq. (5) on a leg still
/// leaving the ground (0.3, the lower bound) and hold that for the whole
/// lift-off: slowed lift-offs the patient pushed against, then jumps to 2.
#[test]
fn a_patient_driven_lift_off_holds_the_pace_until_the_leg_is_read() {
    let m = model();
    let (mut w, meas) = walk(&m);
    w.start(&m, &meas, 0.0).unwrap();
    let (mut held, mut first_read) = (0usize, None);
    for _ in 0..4000 {
        let out = w.step(&m, &meas, f64::NAN, 1e-3);
        let t = out.telemetry;
        if t.phase != Some(PhaseKind::Single) {
            continue;
        }
        if t.sigma < w.gains.read_from_fraction * t.path_length {
            assert_eq!(out.fault, None);
            assert_eq!(t.target_rate, 1.0, "sigma {}", t.sigma);
            held += 1;
        } else {
            first_read = Some(t.target_rate);
            break;
        }
    }
    assert!(held > 50, "{held} ticks held");
    assert!(first_read.is_some_and(f64::is_finite), "{first_read:?}");
}

/// The reference CoM height is lowered over the final transfer only,
/// linearly in the phase's fraction, and stays lowered once the walk is
/// over: untouched while walking.
#[test]
fn the_final_com_drop_ramps_over_the_final_transfer_and_holds() {
    let m = model();
    let (w, _) = walk(&m);
    let drop = w.gains().final_com_drop_m;
    assert!(drop > 0.0);
    let at = |phase: Option<PhaseKind>, phase_time_s: f64, duration_s: f64| Telemetry {
        phase,
        phase_time_s,
        duration_s,
        ..Telemetry::default()
    };
    for kind in [
        PhaseKind::InitialDouble,
        PhaseKind::Single,
        PhaseKind::Double,
    ] {
        assert_eq!(w.final_com_drop(&at(Some(kind), 0.5, 0.5)), 0.0);
    }
    let final_double = Some(PhaseKind::FinalDouble);
    assert_eq!(w.final_com_drop(&at(final_double, 0.0, 1.0)), 0.0);
    assert!((w.final_com_drop(&at(final_double, 0.25, 0.75)) - 0.25 * drop).abs() < 1e-15);
    assert_eq!(w.final_com_drop(&at(final_double, 1.0, 0.0)), drop);
    assert_eq!(w.final_com_drop(&at(None, 0.0, 0.0)), drop);
}

/// The rates a patient-driven walk reads on a leg that tracks its drive
/// targets exactly (the measurement is the last output's targets), from
/// the first tick Eq. (5) is read: `(raw reading, target rate, the rate
/// planned at the tick before)`, the raw reading normalised by the nominal
/// path speed.
fn rates_read_on_a_perfect_tracker(params: ControllerParams) -> std::vec::Vec<(f64, f64, f64)> {
    let m = model();
    let (mut w, mut meas) = walk_with_params(&m, WalkGains::default(), params);
    w.start(&m, &meas, 0.0).unwrap();
    let mut read = std::vec::Vec::new();
    let mut before = 1.0;
    for _ in 0..3000 {
        let out = w.step(&m, &meas, f64::NAN, 1e-3);
        assert_eq!(out.fault, None);
        meas.q_rad = out.joint_position_target_rad;
        meas.qd_rad_s = out.joint_velocity_target_rad_s;
        let t = out.telemetry;
        if t.phase == Some(PhaseKind::Single)
            && t.sigma >= w.gains.read_from_fraction * t.path_length
        {
            let v = w.controller().path().nominal_velocity(t.tau_s);
            let speed = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            read.push((t.target_velocity / speed, t.target_rate, before));
            if read.len() == 200 {
                break;
            }
        }
        if t.phase == Some(PhaseKind::Single) {
            before = t.planned_rate;
        }
    }
    read
}

/// `reading_filter_s` moves the target rate by `dt / (T + dt)` of the
/// distance from the last planned rate to Eq. (5)'s reading at each tick
/// (T = 50 ms, dt = 1 ms: 1/51); 0 passes the reading through.
#[test]
fn a_filtered_reading_moves_the_rate_by_dt_over_t_plus_dt_of_its_error() {
    let unfiltered = rates_read_on_a_perfect_tracker(ControllerParams::default());
    assert_eq!(unfiltered.len(), 200);
    for (raw, target, _) in &unfiltered {
        assert!(
            (target - raw.clamp(0.3, 2.0)).abs() < 1e-9,
            "{raw} {target}"
        );
    }
    let params = ControllerParams {
        reading_filter_s: 0.05,
        ..ControllerParams::default()
    };
    let filtered = rates_read_on_a_perfect_tracker(params);
    assert_eq!(filtered.len(), 200);
    let alpha = 1e-3 / (0.05 + 1e-3);
    let mut moved = 0;
    for (raw, target, before) in &filtered {
        let expected = (before + alpha * (raw - before)).clamp(0.3, 2.0);
        assert!((target - expected).abs() < 1e-9, "{raw} {target} {before}");
        moved += usize::from((target - raw).abs() > 1e-3 && target.abs() < 2.0 && *target > 0.3);
    }
    assert!(moved > 100, "{moved}");
}
