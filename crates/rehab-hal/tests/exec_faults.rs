//! The executive against a misbehaving plant over the in-process link:
//! late, duplicated, out-of-order and non-finite states are refused and
//! counted, never answered; a vanished plant ends the run as `PlantLost`;
//! commands leave with their targets and torques inside the limits.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use rehab_hal::exec::{
    device_limits, run_executive, ControlLaw, ExecConfig, ExecOutcome, FallLimits, LawStep, Silent,
};
use rehab_hal::io::local::local_link;
use rehab_hal::io::PlantIo;
use rehab_hal::msg::{request, status, JointCommand, JointState, Mode};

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
    }
}

/// Runs `law` against the plant end of `exec`'s link.
fn run(
    exec: &mut rehab_hal::io::local::LocalExecutive,
    law: &mut Greedy,
    model: &rehab_core::kinematics::Model,
) -> (ExecOutcome, rehab_hal::exec::ExecSummary) {
    run_interruptible(exec, law, model, &AtomicBool::new(false))
}

/// [`run`] with the operator's `interrupt` flag.
fn run_interruptible(
    exec: &mut rehab_hal::io::local::LocalExecutive,
    law: &mut Greedy,
    model: &rehab_core::kinematics::Model,
    interrupt: &AtomicBool,
) -> (ExecOutcome, rehab_hal::exec::ExecSummary) {
    run_executive(exec, law, model, &config(model), interrupt, &mut Silent)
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
        // The task is over after three good states: the run ends on the
        // first state that reports the robot supported.
        (supported(good(6)), true),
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
    let last = answers.last().expect("answers");
    assert_eq!(
        (last.state_sequence, last.mode, last.request),
        (6, Mode::Hold.code(), request::SUPPORT)
    );
}

/// `state` reporting the robot carried by an external support.
fn supported(mut state: JointState) -> JointState {
    state.status |= status::SUPPORTED;
    state
}

/// Publishes each state once the previous one is answered (or after
/// 200 ms), setting `interrupt` after the answer to the states listed in
/// `interrupt_after`; every command received, in order.
fn feed(
    mut plant: rehab_hal::io::local::LocalPlant,
    states: Vec<JointState>,
    interrupt: Arc<AtomicBool>,
    interrupt_after: &'static [u64],
) -> std::thread::JoinHandle<Vec<JointCommand>> {
    std::thread::spawn(move || {
        let mut answers = Vec::new();
        for s in states {
            if plant.publish_state(&s).is_err() {
                break;
            }
            if let Ok(Some(c)) = plant.receive_command(Duration::from_millis(200)) {
                answers.push(c);
            }
            if interrupt_after.contains(&s.sequence) {
                interrupt.store(true, Ordering::SeqCst);
            }
        }
        std::thread::sleep(Duration::from_millis(20));
        while let Ok(Some(c)) = plant.receive_command(Duration::ZERO) {
            answers.push(c);
        }
        answers
    })
}

// A finished task does not end the run: the executive keeps its law
// running and asks for the support in every command, and stops only on the
// first state that reports the robot supported, answered with `Hold`.
// (Before the safe end of run it held and exited after its task, and the
// plant's watchdog then damped the robot into a fall.)
#[test]
fn a_finished_task_hands_over_and_the_run_ends_only_on_a_supported_state() {
    let model = model();
    let (mut exec, plant) = local_link();
    let mut states: Vec<_> = (1..=10).map(|k| standing_state(&model, k)).collect();
    states.push(supported(standing_state(&model, 11)));
    let interrupt = Arc::new(AtomicBool::new(false));
    let feeder = feed(plant, states, Arc::clone(&interrupt), &[]);
    let mut law = Greedy {
        ticks: 3,
        seen: Vec::new(),
    };
    let (outcome, summary) = run_interruptible(&mut exec, &mut law, &model, &interrupt);
    let answers = feeder.join().unwrap();
    assert_eq!(outcome, ExecOutcome::Finished);
    assert_eq!(outcome.exit_code(), 0);
    // The law ran on every state but the supported one.
    assert_eq!(law.seen, (1..=10).collect::<Vec<_>>());
    let requests: Vec<_> = answers
        .iter()
        .map(|c| (c.state_sequence, c.request))
        .collect();
    let expected: Vec<_> = (1..=11)
        .map(|k| (k, if k > 3 { request::SUPPORT } else { 0 }))
        .collect();
    assert_eq!(requests, expected);
    assert!(answers[..10].iter().all(|c| c.mode == Mode::Run.code()));
    assert_eq!(answers[10].mode, Mode::Hold.code());
    assert_eq!(
        summary.hand_over_at_s,
        standing_state(&model, 3).plant_time_s
    );
    assert_eq!(
        summary.supported_at_s,
        standing_state(&model, 11).plant_time_s
    );
}

// The operator's first interrupt ends the task, not the balance: the law
// keeps running with the support requested. The second is the emergency
// stop: the next state is answered with `Damp`, exit 130.
#[test]
fn a_first_interrupt_hands_over_and_a_second_one_damps() {
    let model = model();
    let (mut exec, plant) = local_link();
    let states: Vec<_> = (1..=12).map(|k| standing_state(&model, k)).collect();
    let interrupt = Arc::new(AtomicBool::new(false));
    let feeder = feed(plant, states, Arc::clone(&interrupt), &[3, 7]);
    let mut law = Greedy {
        ticks: 1000,
        seen: Vec::new(),
    };
    let (outcome, summary) = run_interruptible(&mut exec, &mut law, &model, &interrupt);
    let answers = feeder.join().unwrap();
    assert_eq!(outcome, ExecOutcome::Interrupted);
    assert_eq!(outcome.exit_code(), 130);
    // Each interrupt is seen before the next state is answered: 4 to 7 are
    // answered by the law with the support requested, 8 with `Damp`.
    let seen: Vec<_> = answers
        .iter()
        .map(|c| (c.state_sequence, c.mode, c.request))
        .collect();
    let mut expected: Vec<_> = (1..=7)
        .map(|k| {
            let r = if k > 3 { request::SUPPORT } else { 0 };
            (k, Mode::Run.code(), r)
        })
        .collect();
    expected.push((8, Mode::Damp.code(), 0));
    assert_eq!(seen, expected);
    assert_eq!(
        summary.hand_over_at_s,
        standing_state(&model, 4).plant_time_s
    );
    assert!(summary.supported_at_s.is_nan());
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
