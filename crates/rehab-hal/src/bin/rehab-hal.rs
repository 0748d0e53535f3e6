//! `rehab-hal`: tools of the hardware abstraction layer.
//!
//! ```text
//! rehab-hal check [--namespace atalante] [--states 1000] [--deadline-ms 2]
//! rehab-hal echo  [--namespace atalante] [--idle-exit-s 1]
//! ```
//! `echo` answers every state at once with a `Hold` command and nothing
//! else: the far end of the `ipc_roundtrip` benchmark. It exits after
//! `idle-exit-s` without a state.
//! `check` runs the conformance checker (`rehab_hal::check`) against the
//! plant process serving `namespace`, prints a JSON report, and exits 0
//! when the plant conforms, 1 when it does not, 2 on bad arguments or when
//! the services cannot be opened. The report tells the plant's violations
//! (`violations`) from the checker's own late answers on a loaded machine
//! (`checker_late_answers`, with `checker_answer_ns`), which do not fail
//! the plant.
use std::process::ExitCode;
use std::time::Duration;

use clap::{Parser, Subcommand};
use rehab_hal::check::{check_plant, CheckConfig};
use rehab_hal::io::ipc::{IpcExecutive, DEFAULT_NAMESPACE};
use rehab_hal::io::ExecutiveIo;
use rehab_hal::msg::{JointCommand, Mode};

#[derive(Parser, Debug)]
#[command(version, about = "rehab hardware-abstraction tools")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Check a running plant process against the joint IO contract.
    Check {
        /// Robot namespace of the iceoryx2 services.
        #[arg(long, default_value = DEFAULT_NAMESPACE)]
        namespace: String,
        /// States answered while measuring round trips.
        #[arg(long, default_value_t = 1000)]
        states: u32,
        /// The plant's command deadline (ms).
        #[arg(long, default_value_t = 2.0)]
        deadline_ms: f64,
        /// Longest wait for the plant (s).
        #[arg(long, default_value_t = 10.0)]
        connect_timeout_s: f64,
    },
    /// Answer every state at once (the far end of the round-trip benchmark).
    Echo {
        /// Robot namespace of the iceoryx2 services.
        #[arg(long, default_value = DEFAULT_NAMESPACE)]
        namespace: String,
        /// Exit after this long without a state (s).
        #[arg(long, default_value_t = 1.0)]
        idle_exit_s: f64,
    },
}

fn echo(namespace: &str, idle_exit_s: f64) -> ExitCode {
    if !(idle_exit_s.is_finite() && idle_exit_s > 0.0) {
        eprintln!("rehab-hal: --idle-exit-s must be positive");
        return ExitCode::from(2);
    }
    let mut io = match IpcExecutive::connect(namespace, "rehab-hal-echo") {
        Ok(io) => io,
        Err(e) => {
            eprintln!("rehab-hal: {e}");
            return ExitCode::from(2);
        }
    };
    let idle = Duration::from_secs_f64(idle_exit_s);
    let mut answered = 0u64;
    loop {
        match io.receive_state(idle) {
            Ok(Some(s)) => {
                let c = JointCommand::passive(s.sequence, Mode::Hold);
                if let Err(e) = io.send_command(&c) {
                    eprintln!("rehab-hal: {e}");
                    return ExitCode::from(5);
                }
                answered += 1;
            }
            Ok(None) => break,
            Err(e) => {
                eprintln!("rehab-hal: {e}");
                return ExitCode::from(5);
            }
        }
    }
    println!("{}", serde_json::json!({"answered": answered}));
    ExitCode::SUCCESS
}

fn main() -> ExitCode {
    rehab_hal::io::ipc::log_errors_only();
    let (namespace, states, deadline_ms, connect_timeout_s) = match Cli::parse().command {
        Command::Echo {
            namespace,
            idle_exit_s,
        } => return echo(&namespace, idle_exit_s),
        Command::Check {
            namespace,
            states,
            deadline_ms,
            connect_timeout_s,
        } => (namespace, states, deadline_ms, connect_timeout_s),
    };
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if !(positive(deadline_ms) && positive(connect_timeout_s)) {
        eprintln!("rehab-hal: --deadline-ms and --connect-timeout-s must be positive");
        return ExitCode::from(2);
    }
    let mut io = match IpcExecutive::connect(&namespace, "rehab-hal-check") {
        Ok(io) => io,
        Err(e) => {
            eprintln!("rehab-hal: {e}");
            return ExitCode::from(2);
        }
    };
    let cfg = CheckConfig {
        connect_timeout: Duration::from_secs_f64(connect_timeout_s),
        answered_states: states,
        plant_deadline: Duration::from_secs_f64(deadline_ms * 1e-3),
        ..CheckConfig::default()
    };
    let report = check_plant(&mut io, &cfg);
    let q = |v: &[u64], f: f64| -> u64 {
        if v.is_empty() {
            0
        } else {
            v[((v.len() - 1) as f64 * f).round() as usize]
        }
    };
    let (trips, answers) = (&report.round_trips_ns, &report.answer_times_ns);
    println!(
        "{}",
        serde_json::json!({
            "passed": report.passed(),
            "violations": report.violations,
            "states": report.states,
            "round_trip_ns": {"n": trips.len(), "min": q(trips, 0.0), "median": q(trips, 0.5),
                              "p99": q(trips, 0.99), "max": q(trips, 1.0)},
            "checker_answer_ns": {"n": answers.len(), "median": q(answers, 0.5),
                                  "p99": q(answers, 0.99), "max": q(answers, 1.0)},
            "checker_late_answers": report.checker_late_answers,
            "damping_after_ms": report.damping_after_ms,
        })
    );
    if report.passed() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}
