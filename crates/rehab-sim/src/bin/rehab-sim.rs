//! `rehab-sim`: the full-body plant process. Builds the rapier plant from
//! the project's URDF, standing, and serves it over iceoryx2 (the plant
//! side of `rehab-hal`: deadlines, damping fallback, limits). Prints one
//! JSON line per event on stdout (`connected`, `damping` with the delay
//! after the missed deadline, `resumed`, `rejected`, `fell`,
//! `support_request`, `support`) and a `summary` line at the end.
//!
//! ```text
//! rehab-sim [--namespace atalante] [--clock lockstep|realtime]
//!           [--deadline-ms 2] [--duration-s 10] [--push-n FX,FY,FZ --push-at-s T --push-s D]
//!           [--noise Q,QD,GYRO,ACC,FORCE,COP --noise-seed S] [--delay-ticks N]
//!           [--stance standing|staggered [--gait assets/gait/nominal.csv]]
//!           [--support hoist|none --support-delay-s 1]
//! ```
//! The hoist answers the executive's request for a support at the end of
//! its run (`rehab_sim::rapier::Hoist`): it grips the pelvis
//! `--support-delay-s` after the request and carries the robot 0.5 s later,
//! when the states report `SUPPORTED`.
//! `--stance staggered` starts the robot in the nominal gait's staggered
//! stance, the one `rehab-exec --law walk` walks from.
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use clap::{Parser, ValueEnum};
use rehab_hal::clock::{request_real_time, Clock};
use rehab_hal::io::ipc::{IpcPlant, DEFAULT_NAMESPACE};
use rehab_hal::log::install_interrupt_flag;
use rehab_hal::plant_side::{serve, ServerEvent};
use rehab_sim::rapier::{
    device_server_config, stance_config, standing_posture, FullBodyPlant, HoistConfig, PlantConfig,
    ScheduledPush, SensorNoise, ServedPlant, STANDING_PELVIS_FORWARD_M, STANDING_PELVIS_LOWERING_M,
};
use serde_json::json;

#[derive(Clone, Copy, Debug, ValueEnum)]
enum ClockArg {
    /// Step when the command for the last state has arrived.
    Lockstep,
    /// Step every millisecond of wall time.
    Realtime,
}

#[derive(Parser, Debug)]
#[command(
    version,
    about = "rehab plant process: the rapier full-body simulator over iceoryx2"
)]
struct Args {
    /// Robot namespace of the iceoryx2 services.
    #[arg(long, default_value = DEFAULT_NAMESPACE)]
    namespace: String,
    /// The robot's URDF (default: the committed model, built in).
    #[arg(long)]
    urdf: Option<PathBuf>,
    /// Pacing of the plant.
    #[arg(long, value_enum, default_value = "lockstep")]
    clock: ClockArg,
    /// Command deadline (ms), see `rehab_hal::plant_side`.
    #[arg(long, default_value_t = 2.0)]
    deadline_ms: f64,
    /// Stop after this much plant time (s); runs until interrupted if absent.
    #[arg(long)]
    duration_s: Option<f64>,
    /// Pelvis push force (N, world), as FX,FY,FZ.
    #[arg(long, value_delimiter = ',', num_args = 1..)]
    push_n: Option<Vec<f64>>,
    /// Plant time of the push (s).
    #[arg(long, default_value_t = 1.0)]
    push_at_s: f64,
    /// Push duration (s).
    #[arg(long, default_value_t = 0.2)]
    push_s: f64,
    /// Sensor noise standard deviations: joint angle (rad), joint rate
    /// (rad/s), gyro (rad/s), accelerometer (m/s^2), foot force (N), CoP (m).
    #[arg(long, value_delimiter = ',', num_args = 1..)]
    noise: Option<Vec<f64>>,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 1)]
    noise_seed: u64,
    /// Sensor delay (plant steps).
    #[arg(long, default_value_t = 0)]
    delay_ticks: usize,
    /// Ask for SCHED_FIFO at this priority and mlockall (when permitted).
    #[arg(long)]
    realtime_priority: Option<i32>,
    /// The initial posture.
    #[arg(long, value_enum, default_value = "standing")]
    stance: StanceArg,
    /// The external support that answers the executive's request at the
    /// end of a run.
    #[arg(long, value_enum, default_value = "hoist")]
    support: SupportArg,
    /// From the request to the hoist's grip (s); its wrench then ramps in
    /// over 0.5 s, after which the plant reports `SUPPORTED`.
    #[arg(long, default_value_t = 1.0)]
    support_delay_s: f64,
    /// The nominal gait whose stance `--stance staggered` takes.
    /// (Default: the committed gait, built in.)
    #[arg(long)]
    gait: Option<PathBuf>,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum SupportArg {
    /// A hoist takes the robot's weight at the pelvis when asked.
    Hoist,
    /// No support: the plant never reports one, and an executive that
    /// keeps the contract never leaves it.
    None,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum StanceArg {
    /// Feet side by side, the device's standing posture.
    Standing,
    /// The walk's staggered stance (left foot behind).
    Staggered,
}

fn fail(message: &str) -> ExitCode {
    eprintln!("rehab-sim: {message}");
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let args = Args::parse();
    rehab_hal::io::ipc::log_errors_only();
    if !(args.deadline_ms.is_finite() && args.deadline_ms > 0.0) {
        return fail("--deadline-ms must be positive");
    }
    let model = match rehab_hal::assets::model(args.urdf.as_deref()) {
        Ok(m) => m,
        Err(e) => return fail(&e),
    };
    let noise = match args.noise.as_deref() {
        None => SensorNoise::default(),
        Some([a, b, c, d, e, f]) => SensorNoise {
            joint_position_rad: *a,
            joint_velocity_rad_s: *b,
            gyro_rad_s: *c,
            accelerometer_m_s2: *d,
            foot_force_n: *e,
            cop_m: *f,
        },
        Some(_) => return fail("--noise takes six standard deviations"),
    };
    let posture = match args.stance {
        StanceArg::Standing => standing_posture(
            &model,
            STANDING_PELVIS_LOWERING_M,
            STANDING_PELVIS_FORWARD_M,
        )
        .map(|q| PlantConfig {
            initial_q_rad: q,
            ..PlantConfig::default()
        })
        .map_err(|e| e.to_string()),
        StanceArg::Staggered => rehab_hal::assets::gait(args.gait.as_deref()).and_then(|g| {
            g.staggered_stance()
                .map(|s| stance_config(&s))
                .ok_or_else(|| "the gait has no double support".to_string())
        }),
    };
    let posture = match posture {
        Ok(p) => p,
        Err(e) => return fail(&e),
    };
    let config = PlantConfig {
        noise,
        noise_seed: args.noise_seed,
        sensor_delay_ticks: args.delay_ticks,
        ..posture
    };
    // The plant validates the settings (non-negative finite noise, delay
    // within its buffer) and says which one is wrong.
    let plant = match FullBodyPlant::new(&model, &config) {
        Ok(p) => p,
        Err(e) => return fail(&e.to_string()),
    };
    let dt = plant.config().dt_s;
    let mut pushes = Vec::new();
    if let Some(f) = &args.push_n {
        let ok = f.len() == 3
            && f.iter().all(|v| v.is_finite())
            && args.push_at_s.is_finite()
            && args.push_at_s >= 0.0
            && args.push_s.is_finite()
            && args.push_s >= 0.0;
        if !ok {
            return fail("--push-n needs three finite numbers, and push times >= 0");
        }
        pushes.push(ScheduledPush {
            at_step: (args.push_at_s / dt).round() as u64,
            force_n: [f[0], f[1], f[2]],
            duration_s: args.push_s,
        });
    }
    if !(args.support_delay_s.is_finite() && args.support_delay_s >= 0.0) {
        return fail("--support-delay-s must be finite and >= 0");
    }
    let support = match args.support {
        SupportArg::Hoist => Some(HoistConfig {
            engage_delay_s: args.support_delay_s,
            ..HoistConfig::default()
        }),
        SupportArg::None => None,
    };
    let mut served = ServedPlant::with_support(plant, pushes, support);
    let interrupt = match install_interrupt_flag() {
        Ok(f) => f,
        Err(e) => return fail(&e.to_string()),
    };
    if let Some(p) = args.realtime_priority {
        let got = request_real_time(p);
        eprintln!(
            "rehab-sim: SCHED_FIFO {} mlockall {}",
            got.fifo, got.mlockall
        );
    }
    let mut io = match IpcPlant::connect(&args.namespace, "rehab-sim") {
        Ok(io) => io,
        Err(e) => return fail(&e.to_string()),
    };
    let clock = match args.clock {
        ClockArg::Lockstep => Clock::Lockstep,
        ClockArg::Realtime => Clock::RealTime {
            period: Duration::from_secs_f64(dt),
        },
    };
    let cfg = device_server_config(
        &model,
        clock,
        Duration::from_secs_f64(args.deadline_ms * 1e-3),
        args.duration_s.map(|d| (d.max(0.0) / dt).round() as u64),
    );
    println!("{}", json!({"event": "ready", "namespace": args.namespace}));
    let result = serve(&mut io, &mut served, &cfg, &interrupt, |e| {
        let line = match e {
            ServerEvent::Connected { step } => json!({"event": "connected", "step": step}),
            ServerEvent::Damping {
                step,
                after_deadline,
            } => json!({"event": "damping", "step": step,
                        "after_deadline_ms": after_deadline.as_secs_f64() * 1e3}),
            ServerEvent::Resumed { step } => json!({"event": "resumed", "step": step}),
            ServerEvent::Rejected { step, error } => {
                json!({"event": "rejected", "step": step, "error": error.to_string()})
            }
            ServerEvent::Fell { step } => json!({"event": "fell", "step": step}),
            ServerEvent::SupportRequest { step, requested } => {
                json!({"event": "support_request", "step": step, "requested": requested})
            }
            ServerEvent::Support { step, carries } => {
                json!({"event": "support", "step": step, "carries": carries})
            }
        };
        println!("{line}");
    });
    match result {
        Ok(s) => {
            let state = served.plant().true_state();
            println!(
                "{}",
                json!({
                    "event": "summary",
                    "steps": s.steps,
                    "states": s.states,
                    "commands": s.commands,
                    "missed_deadlines": s.missed_deadlines,
                    "damping_episodes": s.damping_episodes,
                    "rejected": s.rejected.total(),
                    "rejected_non_finite": s.rejected.non_finite,
                    "rejected_duplicate": s.rejected.duplicate,
                    "rejected_out_of_order": s.rejected.out_of_order,
                    "rejected_late": s.rejected.late,
                    "rejected_out_of_range": s.rejected.out_of_range,
                    "fallen": s.fallen || state.fallen,
                    "supported": rehab_hal::plant_side::Actuated::supported(&served),
                    "pelvis_height_m": state.pelvis_position_m[2],
                    "pelvis_tilt_rad": state.pelvis_tilt_rad(),
                    "period_mean_ms": s.period.mean_s() * 1e3,
                    "period_max_ms": s.period.max_s * 1e3,
                    "period_rms_jitter_us": s.period.rms_jitter_s() * 1e6,
                    "overruns": s.period.overruns,
                })
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("rehab-sim: {e}");
            ExitCode::from(5)
        }
    }
}
