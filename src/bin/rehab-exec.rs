//! `rehab-exec`: the executive process. Connects to a plant process (the
//! simulator `rehab-sim`, or hardware) over iceoryx2, runs the control law
//! at the plant's pace, logs to MCAP, and exits with the code of its
//! outcome (0 finished with the robot supported, 3 plant lost or never
//! connected, 4 fall, 5 IO error, 130 emergency stop; 2 bad arguments).
//! Prints one JSON summary line on stdout, last; a `hand_over` line when
//! the task is over (or the first Ctrl-C ended it) and the executive
//! balances until the plant reports the robot supported; with
//! `--law walk`, a JSON line per phase change and touchdown. A second
//! Ctrl-C is the emergency stop: it damps, supported or not.
//!
//! ```text
//! rehab-exec [--namespace atalante] [--urdf FILE.urdf]
//!            [--law standing|balance|walk] [--duration-s 5] [--log run.mcap] [--state-timeout-ms 1.5]
//!            [--gait FILE.csv --steps 10 --strategy op|tr]
//! ```
//! Without `--urdf` and `--gait`, the committed model and gait, built in.
//! `--law walk` runs the seed's controller (`Controller::tick` inside the
//! whole-body walk of `rehab_control::walk_law`) on the nominal gait; start the
//! plant in its stance (`rehab-sim --stance staggered`). It finishes 1 s
//! after the schedule.
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use clap::Parser;
use rehab_control::executive::{ExecutiveLaw, LawKind};
use rehab_hal::clock::request_real_time;
use rehab_hal::exec::{
    device_limits, run_executive, ExecConfig, ExecObserver, ExecOutcome, FallLimits, HandOverCause,
    Silent,
};
use rehab_hal::exec_log::LogObserver;
use rehab_hal::io::ipc::{IpcExecutive, DEFAULT_NAMESPACE};
use rehab_hal::log::{install_interrupt_flag, LogConfig, Logger};
use rehab_hal::msg::{JointCommand, JointState, MessageError};

#[derive(Parser, Debug)]
#[command(version, about = "rehab executive: control law over iceoryx2 joint IO")]
struct Args {
    /// Robot namespace of the iceoryx2 services.
    #[arg(long, default_value = DEFAULT_NAMESPACE)]
    namespace: String,
    /// The robot's URDF (default: the committed model, built in).
    #[arg(long)]
    urdf: Option<PathBuf>,
    /// Plant time to stand (s) before finishing; with the walk law, the
    /// time it stands balancing after the walk.
    #[arg(long, default_value_t = 5.0)]
    duration_s: f64,
    /// The control law.
    /// `standing`, `balance` or `walk`.
    #[arg(long, default_value = "standing")]
    law: LawKind,
    /// Ramp from the measured posture to the standing posture (s).
    #[arg(long, default_value_t = 0.5)]
    ramp_s: f64,
    /// MCAP log of the run.
    #[arg(long)]
    log: Option<PathBuf>,
    /// Silence of the plant (ms) after which the executive checks that the
    /// plant process is still there; a dead plant is given up at once.
    #[arg(long, default_value_t = 1.5)]
    state_timeout_ms: f64,
    /// Longest silence (ms) of a plant that is still there.
    #[arg(long, default_value_t = 20.0)]
    late_limit_ms: f64,
    /// Longest wait for the plant to appear (s).
    #[arg(long, default_value_t = 10.0)]
    connect_timeout_s: f64,
    /// Ask for SCHED_FIFO at this priority and mlockall (when permitted).
    #[arg(long)]
    realtime_priority: Option<i32>,
    /// The nominal gait of `--law walk`.
    /// (Default: the committed gait, built in.)
    #[arg(long)]
    gait: Option<PathBuf>,
    /// Steps of `--law walk`.
    #[arg(long, default_value_t = 10)]
    steps: usize,
    /// Strategy of `--law walk`.
    #[arg(long, value_enum, default_value = "op")]
    strategy: StrategyArg,
    /// Target rate of each step of `--law walk` (comma-separated, 1 =
    /// nominal, the last repeating), injected over each whole single
    /// support in place of Eq. (5); default: the nominal rate.
    #[arg(long, value_delimiter = ',')]
    step_rates: Vec<f64>,
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum StrategyArg {
    /// Online planning (Problem 1).
    Op,
    /// Time rescaling.
    Tr,
}

/// Forwards to `O`, and prints the hand-over as a JSON line.
struct Announced<O>(O);

impl<O: ExecObserver> ExecObserver for Announced<O> {
    fn tick(&mut self, state: &JointState, command: &JointCommand) {
        self.0.tick(state, command);
    }
    fn rejected(&mut self, error: &MessageError) {
        self.0.rejected(error);
    }
    fn handing_over(&mut self, state: &JointState, cause: HandOverCause) {
        self.0.handing_over(state, cause);
        let cause = match cause {
            HandOverCause::TaskDone => "task_done",
            HandOverCause::Interrupted => "interrupted",
        };
        println!(
            "{}",
            serde_json::json!({"event": "hand_over", "cause": cause,
                               "plant_time_s": state.plant_time_s})
        );
    }
    fn finished(&mut self, outcome: &ExecOutcome) {
        self.0.finished(outcome);
    }
}

fn fail(message: &str) -> ExitCode {
    eprintln!("rehab-exec: {message}");
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let args = Args::parse();
    rehab_hal::io::ipc::log_errors_only();
    let valid_time = |v: f64| v.is_finite() && v > 0.0;
    let times_ok = valid_time(args.state_timeout_ms)
        && valid_time(args.connect_timeout_s)
        && valid_time(args.late_limit_ms);
    let durations_ok = args.duration_s.is_finite() && args.ramp_s.is_finite();
    if !times_ok || !durations_ok {
        return fail("timeouts must be positive and durations finite");
    }
    let model = match rehab_hal::assets::model(args.urdf.as_deref()) {
        Ok(m) => m,
        Err(e) => return fail(&e),
    };
    let built = match args.law {
        LawKind::Walk => rehab_hal::assets::gait(args.gait.as_deref()).and_then(|gait| {
            let rate = if args.step_rates.is_empty() {
                rehab_control::walk_law::InjectedRate::NOMINAL
            } else {
                let rates = rehab_control::step_rates::StepRates::new(&args.step_rates)
                    .map_err(|e| format!("--step-rates: {e}"))?;
                rehab_control::walk_law::InjectedRate::per_step(rates)
            };
            let plan = rehab_control::walk_law::WalkPlan {
                rate: Some(rate),
                steps: args.steps,
                strategy: match args.strategy {
                    StrategyArg::Op => rehab_core::reference::Strategy::OnlinePlanning,
                    StrategyArg::Tr => rehab_core::reference::Strategy::TimeRescaling,
                },
                hold_s: args.duration_s,
                ..Default::default()
            };
            ExecutiveLaw::walk(&model, &gait, plan).map_err(|e| e.to_string())
        }),
        kind => ExecutiveLaw::device(kind, &model, args.ramp_s, args.duration_s)
            .map_err(|e| e.to_string()),
    };
    let mut law = match built {
        Ok(l) => l,
        Err(e) => return fail(&e),
    };
    if let ExecutiveLaw::Walk(w) = &mut law {
        w.set_phase_events(true);
    }
    let interrupt = match install_interrupt_flag() {
        Ok(f) => f,
        Err(e) => return fail(&e.to_string()),
    };
    if let Some(p) = args.realtime_priority {
        let got = request_real_time(p);
        eprintln!(
            "rehab-exec: SCHED_FIFO {} mlockall {}",
            got.fifo, got.mlockall
        );
    }
    let cfg = ExecConfig {
        connect_timeout: Duration::from_secs_f64(args.connect_timeout_s),
        state_timeout: Duration::from_secs_f64(args.state_timeout_ms * 1e-3),
        late_limit: Duration::from_secs_f64(args.late_limit_ms * 1e-3),
        limits: device_limits(&model),
        fall: FallLimits::default(),
    };
    let mut io = match IpcExecutive::connect(&args.namespace, "rehab-exec") {
        Ok(io) => io,
        Err(e) => return fail(&e.to_string()),
    };
    let (outcome, summary) = match &args.log {
        Some(path) => {
            let mut config = LogConfig::default();
            config
                .metadata
                .insert("program".into(), "rehab-exec".into());
            config
                .metadata
                .insert("namespace".into(), args.namespace.clone());
            config
                .metadata
                .insert("duration_s".into(), args.duration_s.to_string());
            let logger = match Logger::create(path, &config) {
                Ok(l) => l,
                Err(e) => return fail(&format!("{}: {e}", path.display())),
            };
            let mut observer = match LogObserver::new(&logger) {
                Ok(o) => Announced(o),
                Err(e) => return fail(&e.to_string()),
            };
            let result = run_executive(&mut io, &mut law, &model, &cfg, &interrupt, &mut observer);
            drop(observer);
            if let Err(e) = logger.finish() {
                eprintln!("rehab-exec: log: {e}");
            }
            result
        }
        None => run_executive(
            &mut io,
            &mut law,
            &model,
            &cfg,
            &interrupt,
            &mut Announced(Silent),
        ),
    };
    let silent_ms = match &outcome {
        ExecOutcome::PlantLost { silent_for } => silent_for.as_secs_f64() * 1e3,
        _ => 0.0,
    };
    let name = match &outcome {
        ExecOutcome::Finished => "finished".to_string(),
        ExecOutcome::NeverConnected => "never_connected".into(),
        ExecOutcome::PlantLost { .. } => "plant_lost".into(),
        ExecOutcome::Fell { .. } => "fell".into(),
        ExecOutcome::Interrupted => "interrupted".into(),
        ExecOutcome::Io(e) => format!("io: {e}"),
    };
    println!(
        "{}",
        serde_json::json!({
            "outcome": name,
            "exit_code": outcome.exit_code(),
            "ticks": summary.ticks,
            "rejected_states": summary.rejected.total(),
            "max_state_gap_ms": summary.max_state_gap_s * 1e3,
            "late_states": summary.late_states,
            "skipped_states": summary.skipped_states,
            "law_fault_ticks": law.fault_ticks(),
            "silent_for_ms": silent_ms,
            "hand_over_at_s": summary.hand_over_at_s,
            "supported_at_s": summary.supported_at_s,
        })
    );
    ExitCode::from(u8::try_from(outcome.exit_code()).unwrap_or(1))
}
