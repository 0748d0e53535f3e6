//! Closed loop on the reduced plant: the checks of the controller's issue.
mod common;

use rehab_core::reference::Strategy;
use rehab_sim::lip::{run_walk, Patient, SquareWave, WalkConfig};

fn walk(strategy: Strategy, patient: Patient) -> rehab_sim::lip::WalkReport {
    run_walk(&WalkConfig {
        steps: 10,
        strategy,
        patient,
        ..WalkConfig::default()
    })
    .unwrap()
}

#[test]
fn nominal_ten_steps() {
    for strategy in [Strategy::OnlinePlanning, Strategy::TimeRescaling] {
        let r = walk(strategy, Patient::Nominal);
        assert!(!r.fell(), "{strategy:?}: {:?}", r.fall);
        assert_eq!(r.steps_completed, 10);
        assert_eq!(r.max_cop_excess_m, 0.0, "{strategy:?}");
        for s in &r.steps {
            assert!(
                s.end_state_error < 1e-3,
                "{strategy:?} step {}: {}",
                s.step,
                s.end_state_error
            );
            assert!(
                (s.duration_s - 0.95).abs() < 2e-3,
                "{strategy:?} step {}: {}",
                s.step,
                s.duration_s
            );
        }
        assert_eq!(r.fallback_ticks, 0);
    }
}

#[test]
fn sixty_percent_tr_leaves_the_polygon_op_does_not() {
    let wave = Patient::Injected(SquareWave {
        level: 0.6,
        start_s: 0.0,
        length_s: 10.0,
    });
    let tr = walk(Strategy::TimeRescaling, wave.clone());
    let op = walk(Strategy::OnlinePlanning, wave);
    println!(
        "TR excess {:.4} m, OP excess {:.4} m",
        tr.max_cop_excess_m, op.max_cop_excess_m
    );
    assert!(
        tr.max_cop_excess_m > 1e-3,
        "TR reference CoP stays inside: {}",
        tr.max_cop_excess_m
    );
    assert_eq!(op.max_cop_excess_m, 0.0);
    assert!(!op.fell(), "{:?}", op.fall);
    for s in &op.steps {
        assert!(
            s.end_state_error < 1e-3,
            "OP step {}: {}",
            s.step,
            s.end_state_error
        );
    }
    // OP slows the steps down as asked: single supports about 1/0.6 longer.
    let mid = &op.steps[4];
    assert!(mid.duration_s > 1.3 * 0.95, "{}", mid.duration_s);
}

#[test]
fn patient_torque_is_read_by_eq5() {
    // A patient pushing along the path towards 60 % and then 130 % of the
    // nominal velocity: Eq. (5), divided by the nominal path speed, reads the
    // intended rate back while the planner grants it.
    for intended in [0.6, 1.3] {
        let r = run_walk(&WalkConfig {
            steps: 4,
            strategy: Strategy::OnlinePlanning,
            patient: Patient::pushing(vec![intended], 400.0),
            record: true,
            ..WalkConfig::default()
        })
        .unwrap();
        assert!(!r.fell(), "{intended}: {:?}", r.fall);
        // Single-support ticks past the first 0.2 s (the leg starts at rest),
        // where the plan grants the target.
        let samples: Vec<f64> = r
            .telemetry
            .iter()
            .filter(|(t, _)| {
                t.phase == Some(rehab_core::gait::PhaseKind::Single) && t.phase_time_s > 0.2
            })
            .filter(|(t, _)| {
                t.flags & rehab_core::controller::flags::TARGET_OVERRIDDEN == 0 && t.tau_s < 0.9
            })
            .map(|(t, _)| t.target_rate)
            .collect();
        assert!(samples.len() > 500, "{intended}: {} samples", samples.len());
        let mean = samples.iter().sum::<f64>() / samples.len() as f64;
        let worst = samples
            .iter()
            .fold(0.0_f64, |m, s| m.max((s - intended).abs() / intended));
        println!("intended {intended}: mean read {mean:.4}, worst relative error {worst:.4}");
        assert!(
            (mean - intended).abs() / intended < 0.05,
            "{intended}: mean {mean}"
        );
        // The steps last about nominal / intended.
        let d = r.steps[2].duration_s;
        assert!(
            (d * intended / 0.95 - 1.0).abs() < 0.1,
            "{intended}: step lasted {d}"
        );
    }
}

#[test]
fn eq5_reads_the_nominal_rate_from_the_first_tick_of_a_single_support() {
    // A patient pushing at the nominal rate: the leg lifts moving at the
    // path's start velocity, so Eq. (5) reads about 1 from lift-off on. A
    // leg re-seated at rest read 2.0 then 0.3 (the rate bounds) over the
    // first 10 ms of every single support.
    let r = run_walk(&WalkConfig {
        steps: 4,
        strategy: Strategy::OnlinePlanning,
        patient: Patient::pushing(vec![1.0], 400.0),
        record: true,
        ..WalkConfig::default()
    })
    .unwrap();
    assert!(!r.fell(), "{:?}", r.fall);
    let single: Vec<_> = r
        .telemetry
        .iter()
        .filter(|(t, _)| t.phase == Some(rehab_core::gait::PhaseKind::Single))
        .collect();
    assert!(single.len() > 3000, "{} single-support ticks", single.len());
    let first_ticks = single.iter().filter(|(t, _)| t.phase_time_s < 0.05).count();
    assert!(first_ticks >= 4 * 40, "{first_ticks}");
    // Never at a bound; within 5 % once the first 20 ms have passed (the
    // first step, launched from standing, has a 1.2 blip at 1 ms).
    for (t, _) in &single {
        let tolerance = if t.phase_time_s < 0.02 { 0.25 } else { 0.05 };
        assert!(
            (t.target_rate - 1.0).abs() < tolerance,
            "step {} at {:.3} s: target rate {}",
            t.step,
            t.phase_time_s,
            t.target_rate
        );
    }
}

/// A schedule of one rate per step (`--profile steps:rates=...`) on the
/// reduced plant: each step lasts its nominal duration over its rate, under
/// both strategies, and OP ends every step on its nominal state while TR's
/// slow steps end away from it.
#[test]
fn a_rate_per_step_sets_each_step_duration() {
    let rates = vec![1.0, 0.6, 1.0, 0.7, 1.0];
    let patient = Patient::Steps {
        rates: rates.clone(),
    };
    let op = walk(Strategy::OnlinePlanning, patient.clone());
    let tr = walk(Strategy::TimeRescaling, patient);
    for r in [&op, &tr] {
        assert!(!r.fell(), "{:?}", r.fall);
        assert_eq!(r.steps_completed, 10);
        common::assert_each_step_lasts_its_rate(r, &rates);
    }
    let worst = |r: &rehab_sim::lip::WalkReport| {
        r.steps
            .iter()
            .map(|s| s.end_state_error)
            .fold(0.0_f64, f64::max)
    };
    assert!(worst(&op) < 1e-3, "OP: {}", worst(&op));
    assert!(worst(&tr) > 0.02, "TR: {}", worst(&tr));
}

/// A schedule with a rate that is not > 0 is refused with its value, on
/// both plants, before anything walks.
#[test]
fn the_reduced_plant_refuses_sensor_noise() {
    let cfg = WalkConfig {
        steps: 1,
        sensor_noise_seed: Some(1),
        ..WalkConfig::default()
    };
    let err = run_walk(&cfg).unwrap_err();
    assert!(err.contains("no sensors to make noisy"), "{err}");
}

#[test]
fn a_schedule_with_a_bad_rate_is_refused() {
    for bad in [0.0, -0.5, f64::NAN] {
        let cfg = WalkConfig {
            steps: 3,
            patient: Patient::Steps {
                rates: vec![1.0, bad],
            },
            ..WalkConfig::default()
        };
        let err = run_walk(&cfg).unwrap_err();
        assert!(err.contains("must be finite and > 0"), "{bad}: {err}");
        let err = rehab_sim::rapier::run_full_body_walk_with_gains(
            &cfg,
            &common::model(),
            &common::nominal_gait(),
            rehab_core::walking::WalkGains::default(),
            &mut |_| {},
        )
        .unwrap_err();
        assert!(err.contains("must be finite and > 0"), "{bad}: {err}");
    }
}

/// OP's replanning margin keeps the planned CoP that much further inside
/// the support sole in every single support, and the walk still walks.
#[test]
fn the_replanning_margin_keeps_the_planned_cop_off_the_sole_edges() {
    use rehab_core::controller::ControllerParams;
    use rehab_core::gait::{GaitParams, PhaseKind};
    let gait = GaitParams::default();
    let lateral_reach = |margin: f64| {
        let r = run_walk(&WalkConfig {
            steps: 6,
            strategy: Strategy::OnlinePlanning,
            patient: Patient::Injected(SquareWave {
                level: 0.6,
                start_s: 0.3,
                length_s: 0.5,
            }),
            controller: ControllerParams {
                replan_margin_m: margin,
                ..ControllerParams::default()
            },
            record: true,
            ..WalkConfig::default()
        })
        .unwrap();
        assert!(!r.fell(), "margin {margin}: {:?}", r.fall);
        // The planned CoP's farthest distance from the support sole's
        // centre line, over the single supports' planned ticks.
        r.telemetry
            .iter()
            .filter(|(t, _)| t.phase == Some(PhaseKind::Single) && t.duration_s.is_finite())
            .map(|(t, p)| {
                let centre = 0.5 * (p.support_box[1] + p.support_box[3]);
                (t.reference_cop[1] - centre).abs()
            })
            .fold(0.0_f64, f64::max)
    };
    let half_width = 0.5 * (gait.foot.max[1] - gait.foot.min[1]);
    let (wide, narrow) = (lateral_reach(0.0), lateral_reach(0.02));
    assert!(wide <= half_width - gait.cop_margin_m + 1e-9, "{wide}");
    assert!(
        narrow <= half_width - gait.cop_margin_m - 0.02 + 1e-9,
        "{narrow} of {half_width}"
    );
    assert!(narrow < wide - 0.01, "{narrow} vs {wide}");
}
