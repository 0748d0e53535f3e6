//! The executive against a misbehaving plant over the in-process link:
//! late, duplicated, out-of-order and non-finite states are refused and
//! counted, never answered; a vanished plant ends the run as `PlantLost`;
//! commands leave with their targets and torques inside the limits.

use std::sync::atomic::AtomicBool;
use std::time::Duration;

use rehab_hal::exec::{
    device_limits, run_executive, ControlLaw, ExecConfig, ExecOutcome, FallLimits, LawStep, Silent,
};
use rehab_hal::io::local::local_link;
use rehab_hal::io::PlantIo;
use rehab_hal::msg::{JointCommand, JointState, Mode};

fn model() -> rehab_core::kinematics::Model {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/atalante.urdf");
    rehab_hal::load_model_file(path).expect("model")
}

/// A law that asks for too much: targets past the joint range and
/// torques past the efforts, for `ticks` ticks.
struct Greedy {
    ticks: u32,
    seen: Vec<u64>,
}

impl ControlLaw for Greedy {
    fn start(&mut self, _: &JointState) {}
    fn step(&mut self, state: &JointState, command: &mut JointCommand) -> LawStep {
        self.seen.push(state.sequence);
        *command = JointCommand::pd(
            state.sequence,
            [10.0; 12],
            [100.0; 12],
            [1e9; 12],
            [1e9; 12],
            [1e4; 12],
        );
        if self.seen.len() as u32 >= self.ticks {
            LawStep::Finished
        } else {
            LawStep::Continue
        }
    }
}

fn standing_state(model: &rehab_core::kinematics::Model, sequence: u64) -> JointState {
    let q = model
        .standing_posture(
            rehab_core::kinematics::STANDING_PELVIS_LOWERING_M,
            rehab_core::kinematics::STANDING_PELVIS_FORWARD_M,
        )
        .unwrap();
    JointState {
        sequence,
        plant_time_s: sequence as f64 * 1e-3,
        position_rad: q,
        foot_force_n: [700.0, 700.0],
        foot_cop_m: [[0.05, 0.09], [0.05, -0.09]],
        ..JointState::default()
    }
}

fn config(model: &rehab_core::kinematics::Model) -> ExecConfig {
    ExecConfig {
        connect_timeout: Duration::from_secs(5),
        state_timeout: Duration::from_millis(200),
        late_limit: Duration::from_millis(200),
        limits: device_limits(model),
        fall: FallLimits::default(),
        max_ticks: None,
    }
}

/// Runs `law` against the plant end of `exec`'s link.
fn run(
    exec: &mut rehab_hal::io::local::LocalExecutive,
    law: &mut Greedy,
    model: &rehab_core::kinematics::Model,
) -> (ExecOutcome, rehab_hal::exec::ExecSummary) {
    run_executive(
        exec,
        law,
        model,
        &config(model),
        &AtomicBool::new(false),
        &mut Silent,
    )
}

#[test]
fn bad_states_are_refused_counted_and_never_answered() {
    let model = model();
    let (mut exec, mut plant) = local_link();
    let good = |k| standing_state(&model, k);
    let mut nan = good(3);
    nan.velocity_rad_s[5] = f64::NAN;
    let mut bad_quaternion = good(4);
    bad_quaternion.imu_quaternion_wxyz = [2.0, 0.0, 0.0, 0.0];
    // (state, answered?): a good state is answered before the next one is
    // sent, so the executive never sees two queued good states (it would
    // answer only the newest).
    let sent = [
        (good(1), true),
        (good(1), false),        // duplicate
        (nan, false),            // non-finite
        (bad_quaternion, false), // out of range
        (good(2), true),
        (good(1), false), // out of order
        (good(5), true),
    ];
    let feeder = std::thread::spawn(move || {
        let mut answers = Vec::new();
        for (s, answered) in sent {
            plant.publish_state(&s).unwrap();
            let wait = if answered {
                Duration::from_secs(5)
            } else {
                Duration::from_millis(2)
            };
            if let Ok(Some(c)) = plant.receive_command(wait) {
                answers.push(c);
            }
        }
        std::thread::sleep(Duration::from_millis(20));
        while let Ok(Some(c)) = plant.receive_command(Duration::ZERO) {
            answers.push(c);
        }
        answers
    });
    let mut law = Greedy {
        ticks: 3,
        seen: Vec::new(),
    };
    let (outcome, summary) = run(&mut exec, &mut law, &model);
    let answers = feeder.join().unwrap();
    assert_eq!(outcome, ExecOutcome::Finished);
    // The law saw only the good states, in order.
    assert_eq!(law.seen, vec![1, 2, 5]);
    assert_eq!(summary.rejected.duplicate, 1);
    assert_eq!(summary.rejected.non_finite, 1);
    assert_eq!(summary.rejected.out_of_range, 1);
    assert_eq!(summary.rejected.out_of_order, 1);
    // Every answer is to a good state, inside the limits.
    let limits = device_limits(&model);
    for c in answers.iter().filter(|c| c.mode == Mode::Run.code()) {
        assert!(
            [1, 2, 5].contains(&c.state_sequence),
            "{}",
            c.state_sequence
        );
        for j in 0..12 {
            assert!(c.position_rad[j] <= limits.position_max_rad[j]);
            assert!(c.feedforward_nm[j].abs() <= limits.effort_nm[j]);
            assert!(c.kp_nm_rad[j] <= limits.kp_max_nm_rad[j]);
            assert!(c.velocity_rad_s[j].abs() <= limits.velocity_max_rad_s[j]);
        }
    }
    assert_eq!(
        answers
            .iter()
            .filter(|c| c.mode == Mode::Run.code())
            .count(),
        3
    );
}

#[test]
fn a_vanished_plant_ends_the_run_as_plant_lost() {
    let model = model();
    let (mut exec, mut plant) = local_link();
    plant.publish_state(&standing_state(&model, 1)).unwrap();
    let feeder = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(20));
        drop(plant);
    });
    let mut law = Greedy {
        ticks: 1000,
        seen: Vec::new(),
    };
    let (outcome, summary) = run(&mut exec, &mut law, &model);
    feeder.join().unwrap();
    assert!(
        matches!(outcome, ExecOutcome::PlantLost { .. }),
        "{outcome:?}"
    );
    assert_eq!(outcome.exit_code(), 3);
    assert_eq!(summary.ticks, 1);
}

#[test]
fn a_tilted_pelvis_is_a_fall_and_gets_damping() {
    let model = model();
    let (mut exec, mut plant) = local_link();
    let mut s = standing_state(&model, 1);
    // 60 deg about x.
    let half = 30f64.to_radians();
    s.imu_quaternion_wxyz = [half.cos(), half.sin(), 0.0, 0.0];
    plant.publish_state(&s).unwrap();
    let mut law = Greedy {
        ticks: 10,
        seen: Vec::new(),
    };
    let (outcome, _) = run(&mut exec, &mut law, &model);
    assert!(matches!(outcome, ExecOutcome::Fell { .. }), "{outcome:?}");
    assert!(
        law.seen.is_empty(),
        "the law must not run on a fallen robot"
    );
    let c = plant
        .receive_command(Duration::from_millis(10))
        .unwrap()
        .unwrap();
    assert_eq!(c.mode, Mode::Damp.code());
    assert_eq!(c.state_sequence, 1);
}
