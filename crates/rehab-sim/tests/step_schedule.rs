//! A rate per step injected on the full-body rapier plant (`rehab walk
//! --plant rapier --profile steps:rates=...`): the alternating patient's
//! wishes (nominal, 60 %, nominal, 70 %, ...: changes of pace of 40-67 %)
//! as a pre-recorded schedule, without the patient's push. Online planning
//! walks them ten steps and stands, each step lasting its nominal duration
//! over its rate; time rescaling falls after three steps: the seed's
//! contrast, on the whole robot, for the changes of pace of its 10-step
//! walk (docs/controller.md, "Online planner (Problem 1) and time rescaling").

mod common;

use rehab_core::controller::ControllerParams;
use rehab_core::reference::Strategy;
use rehab_core::walking::WalkGains;
use rehab_sim::lip::{Patient, WalkConfig, WalkReport};

const ALTERNATING: [f64; 10] = [1.0, 0.6, 1.0, 0.7, 1.0, 0.6, 0.9, 0.7, 1.0, 1.0];

/// The gradual patient: nominal down to 60 % by 10 % a step, and back.
const GRADUAL: [f64; 10] = [1.0, 0.9, 0.8, 0.7, 0.6, 0.6, 0.7, 0.8, 0.9, 1.0];

fn walk(strategy: Strategy) -> WalkReport {
    walk_schedule(strategy, &ALTERNATING, None)
}

fn walk_schedule(strategy: Strategy, rates: &[f64], noise_seed: Option<u64>) -> WalkReport {
    let cfg = WalkConfig {
        steps: 10,
        strategy,
        patient: Patient::Steps {
            rates: rates.to_vec(),
        },
        controller: ControllerParams::default(),
        sensor_noise_seed: noise_seed,
        ..WalkConfig::default()
    };
    rehab_sim::rapier::run_full_body_walk_with_gains(
        &cfg,
        &common::model(),
        &common::nominal_gait(),
        WalkGains::default(),
        &mut |_| {},
    )
    .expect("walk")
}

/// Measured: OP 0.95, 1.58, 0.95, 1.36, 0.95, 1.58, 1.06, 1.36, 0.95,
/// 0.95 s, ten steps and standing, end states within 2.8 cm; TR falls
/// after three steps.
#[test]
fn a_schedule_per_step_walks_ten_steps_with_online_planning_and_falls_with_time_rescaling() {
    let op = walk(Strategy::OnlinePlanning);
    let durations: Vec<f64> = op.steps.iter().map(|s| s.duration_s).collect();
    assert!(op.fall.is_none(), "OP fell: {durations:?}");
    assert_eq!(op.steps_completed, 10, "{durations:?}");
    common::assert_each_step_lasts_its_rate(&op, &ALTERNATING);
    for s in &op.steps {
        assert!(s.end_state_error < 0.05, "{:?}", op.steps);
    }
    let tr = walk(Strategy::TimeRescaling);
    assert!(tr.fall.is_some(), "TR walked: {:?}", tr.steps);
    assert!(tr.steps_completed < 10, "{:?}", tr.steps);
}

/// With the device's sensor noise (`SensorNoise::DEVICE`) the schedule of
/// gradual changes of pace still walks ten steps and stands, each step its
/// nominal duration over its rate (measured: seeds 1-3 all stand; so do
/// 1.0, 0.8, 0.6, 0.8, 1.0 and 0.65 then 1.0, while the abrupt alternation
/// above falls after 6-10 steps in every seed: docs/controller.md, "Under
/// sensor noise").
#[test]
fn with_sensor_noise_online_planning_walks_the_gradual_schedule_and_stands() {
    for seed in [1, 2] {
        let r = walk_schedule(Strategy::OnlinePlanning, &GRADUAL, Some(seed));
        let durations: Vec<f64> = r.steps.iter().map(|s| s.duration_s).collect();
        assert!(r.fall.is_none(), "seed {seed}: {durations:?}");
        assert_eq!(r.steps_completed, 10, "seed {seed}: {durations:?}");
        common::assert_each_step_lasts_its_rate(&r, &GRADUAL);
    }
}
