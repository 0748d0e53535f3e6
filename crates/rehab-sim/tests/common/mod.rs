//! Shared helpers of the plant tests.
#![allow(dead_code)]

use rehab_core::kinematics::{Model, JOINT_COUNT};
use rehab_sim::rapier::{
    joint_pd, standing_posture, FullBodyPlant, PlantConfig, PlantState, DEVICE_KD, DEVICE_KP,
    STANDING_PELVIS_FORWARD_M, STANDING_PELVIS_LOWERING_M,
};

/// The project's model.
pub fn model() -> Model {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/atalante.urdf");
    rehab_hal::load_model_file(path).expect("assets/atalante.urdf loads")
}

/// The committed nominal gait.
pub fn nominal_gait() -> rehab_hal::NominalGait {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/gait/nominal.csv");
    rehab_hal::NominalGait::read_csv(std::path::Path::new(path)).expect("assets/gait/nominal.csv")
}

/// Ten steps of online planning on the committed model and gait, driven
/// by `patient`, with the controller's `controller` parameters and the
/// walk's `gains`; `record` keeps every tick's telemetry.
pub fn ten_steps(
    patient: rehab_sim::lip::Patient,
    controller: rehab_core::controller::ControllerParams,
    gains: rehab_core::walking::WalkGains,
    record: bool,
) -> rehab_sim::lip::WalkReport {
    let cfg = rehab_sim::lip::WalkConfig {
        steps: 10,
        strategy: rehab_core::reference::Strategy::OnlinePlanning,
        patient,
        controller,
        record,
        ..rehab_sim::lip::WalkConfig::default()
    };
    rehab_sim::rapier::run_full_body_walk_with_gains(
        &cfg,
        &model(),
        &nominal_gait(),
        gains,
        &mut |_| {},
    )
    .expect("walk")
}

/// Every completed step of `r` lasted the nominal single support (0.95 s)
/// over its rate in `rates` (step `k` the `k`-th, the last repeating),
/// within 1 %.
pub fn assert_each_step_lasts_its_rate(r: &rehab_sim::lip::WalkReport, rates: &[f64]) {
    for s in &r.steps {
        let rate = rates
            .get(s.step - 1)
            .or(rates.last())
            .copied()
            .unwrap_or(1.0);
        let want = 0.95 / rate;
        assert!(
            (s.duration_s - want).abs() < 0.01 * want,
            "step {}: {} s, want {want}",
            s.step,
            s.duration_s
        );
    }
}

/// The default flat-foot standing posture (rad).
pub fn standing_q(model: &Model) -> [f64; JOINT_COUNT] {
    standing_posture(model, STANDING_PELVIS_LOWERING_M, STANDING_PELVIS_FORWARD_M)
        .expect("standing posture")
}

/// The default config standing in [`standing_q`].
pub fn standing_config(model: &Model) -> PlantConfig {
    PlantConfig {
        initial_q_rad: standing_q(model),
        ..PlantConfig::default()
    }
}

/// A plant standing in [`standing_q`].
pub fn standing_plant(model: &Model) -> FullBodyPlant {
    FullBodyPlant::new(model, &standing_config(model)).expect("plant builds")
}

/// One tick of the device PD holding `q_target`; the new true state.
pub fn pd_step(plant: &mut FullBodyPlant, q_target: &[f64; JOINT_COUNT]) -> PlantState {
    let s = plant.state();
    let tau = joint_pd(&DEVICE_KP, &DEVICE_KD, q_target, &[0.0; JOINT_COUNT], &s);
    plant.step(&tau);
    plant.true_state().clone()
}

/// One tick of the device PD on the true state (no noise, no delay).
pub fn pd_step_true(plant: &mut FullBodyPlant, q_target: &[f64; JOINT_COUNT]) -> PlantState {
    let tau = joint_pd(
        &DEVICE_KP,
        &DEVICE_KD,
        q_target,
        &[0.0; JOINT_COUNT],
        plant.true_state(),
    );
    plant.step(&tau);
    plant.true_state().clone()
}
