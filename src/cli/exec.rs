//! `rehab exec --plant rapier`: the executive and the full-body plant in
//! one process, over the in-process link of `rehab-hal` (the same
//! executive and plant-server code as `rehab-exec` + `rehab-sim` over
//! iceoryx2, without shared memory): the plant server runs on a thread,
//! the executive on the main thread, in lockstep. `--law walk` starts the
//! plant in the nominal gait's staggered stance.
//!
//! `rehab exec --plant lip`: the same `Controller::tick` on the reduced
//! plant, in-process (the walk of `rehab walk --plant lip`, nominal
//! profile, logged with `--log`): the reduced plant has no joints, so it
//! runs only the walking controller (`--law walk`).
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;

use clap::{Args, ValueEnum};
use rehab_control::executive::{ExecutiveLaw, LawKind};
use rehab_control::walk_law::WalkPlan;
use rehab_hal::clock::Clock;
use rehab_hal::exec::{device_limits, run_executive, ExecConfig, ExecOutcome, FallLimits, Silent};
use rehab_hal::exec_log::LogObserver;
use rehab_hal::io::local::local_link;
use rehab_hal::log::{install_interrupt_flag, LogConfig, Logger};
use rehab_hal::plant_side::serve;
use rehab_sim::rapier::{
    device_server_config, stance_config, standing_plant, FullBodyPlant, ScheduledPush, ServedPlant,
};

use super::walk::walk;
use rehab_walk::{summary_json, PlantKind, StrategyKind, WalkSpec};

/// Plants the executive can run in-process.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ExecPlant {
    /// The rapier full-body plant.
    Rapier,
    /// The reduced LIP plant (walking controller only).
    Lip,
}

#[derive(Args)]
pub struct ExecArgs {
    /// The plant.
    #[arg(long, value_enum, default_value = "rapier")]
    pub plant: ExecPlant,
    /// The robot's URDF.
    /// (Default: the committed model, built in.)
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// The control law.
    /// `standing`, `balance` or `walk`.
    #[arg(long, default_value = "balance")]
    pub law: LawKind,
    /// Pelvis push force (N, world) as FX,FY,FZ, 1 s into the run, for 0.2 s.
    #[arg(long, value_delimiter = ',', num_args = 1..)]
    pub push_n: Option<Vec<f64>>,
    /// Plant time to stand (s); with the walk law, the time it stands
    /// balancing after the walk.
    #[arg(long, default_value_t = 3.0)]
    pub duration_s: f64,
    /// MCAP log of the executive.
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// The nominal gait of `--law walk` (default: the committed gait, built
    /// in).
    #[arg(long)]
    pub gait: Option<PathBuf>,
    /// Steps of `--law walk`.
    #[arg(long, default_value_t = 10)]
    pub steps: usize,
    /// Strategy of `--law walk`.
    #[arg(long, value_enum, default_value_t = StrategyKind::Op)]
    pub strategy: StrategyKind,
}

/// The reduced plant's walk, through `rehab walk`'s code.
fn run_lip(a: &ExecArgs) -> Result<(), String> {
    if a.law != LawKind::Walk {
        return Err("--plant lip runs only the walking controller: use --law walk".into());
    }
    let spec = WalkSpec {
        plant: PlantKind::Lip,
        strategy: a.strategy,
        steps: a.steps,
        profile: "nominal".into(),
        loss_m: 0.0,
        planner_aware: false,
        reading: rehab_walk::Reading::Eq5,
        noise_seed: None,
        settings: rehab_control::Settings::default(),
        patient: None,
        pushes: Vec::new(),
    };
    let report = walk(&spec, a.log.as_deref(), true)?;
    println!("{}", summary_json(&spec, &report));
    match &report.fall {
        None => Ok(()),
        Some(f) => Err(format!("fell: {f:?}")),
    }
}

pub fn run(a: &ExecArgs) -> Result<(), String> {
    if !(a.duration_s.is_finite() && a.duration_s > 0.0) {
        return Err("--duration-s must be positive".into());
    }
    let model = rehab_hal::assets::model(a.urdf.as_deref())?;
    if a.plant == ExecPlant::Lip {
        return run_lip(a);
    }
    let mut law = match a.law {
        LawKind::Walk => {
            let gait = rehab_hal::assets::gait(a.gait.as_deref())?;
            let plan = WalkPlan {
                steps: a.steps,
                strategy: a.strategy.strategy(),
                hold_s: a.duration_s,
                ..WalkPlan::default()
            };
            ExecutiveLaw::walk(&model, &gait, plan).map_err(|e| e.to_string())?
        }
        kind => ExecutiveLaw::device(kind, &model, 0.5, a.duration_s).map_err(|e| e.to_string())?,
    };
    let plant = match &law {
        ExecutiveLaw::Walk(w) => FullBodyPlant::new(&model, &stance_config(w.stance())),
        _ => standing_plant(&model),
    }
    .map_err(|e| e.to_string())?;
    let pushes = match a.push_n.as_deref() {
        None => Vec::new(),
        Some([x, y, z]) if x.is_finite() && y.is_finite() && z.is_finite() => vec![ScheduledPush {
            at_step: 1000,
            force_n: [*x, *y, *z],
            duration_s: 0.2,
        }],
        Some(_) => return Err("--push-n takes three finite numbers".into()),
    };
    let server_cfg = device_server_config(&model, Clock::Lockstep, Duration::from_millis(50), None);
    let (mut exec_io, mut plant_io) = local_link();
    let stop = Arc::new(AtomicBool::new(false));
    let plant_stop = Arc::clone(&stop);
    let server = std::thread::spawn(move || {
        let mut served = ServedPlant::new(plant, pushes);
        let summary = serve(&mut plant_io, &mut served, &server_cfg, &plant_stop, |_| {});
        (summary, served.plant().true_state().clone())
    });
    let interrupt = install_interrupt_flag().map_err(|e| e.to_string())?;
    let cfg = ExecConfig {
        connect_timeout: Duration::from_secs(10),
        // In-process and in lockstep: no wall-clock watchdog is meaningful
        // beyond a stuck thread.
        state_timeout: Duration::from_millis(500),
        late_limit: Duration::from_millis(500),
        limits: device_limits(&model),
        fall: FallLimits::default(),
    };
    let started = std::time::Instant::now();
    let (outcome, summary) = match &a.log {
        Some(path) => {
            let logger = Logger::create(path, &LogConfig::default()).map_err(|e| e.to_string())?;
            let mut observer = LogObserver::new(&logger).map_err(|e| e.to_string())?;
            let r = run_executive(
                &mut exec_io,
                &mut law,
                &model,
                &cfg,
                &interrupt,
                &mut observer,
            );
            drop(observer);
            logger.finish().map_err(|e| e.to_string())?;
            r
        }
        None => run_executive(
            &mut exec_io,
            &mut law,
            &model,
            &cfg,
            &interrupt,
            &mut Silent,
        ),
    };
    let wall = started.elapsed().as_secs_f64();
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let (server_summary, truth) = server
        .join()
        .map_err(|_| "plant thread panicked".to_string())?;
    drop(exec_io);
    let server_summary = server_summary.map_err(|e| e.to_string())?;
    println!(
        "{}",
        serde_json::json!({
            "outcome": format!("{outcome:?}"),
            "ticks": summary.ticks,
            "plant_steps": server_summary.steps,
            "law": format!("{:?}", a.law).to_lowercase(),
            "law_fault_ticks": law.fault_ticks(),
            "landings": match &law {
                ExecutiveLaw::Walk(w) => serde_json::json!(w
                    .landings()
                    .iter()
                    .map(|l| serde_json::json!({
                        "step": l.step,
                        "landed_m": l.landed_m,
                        "footstep_m": l.footstep_m,
                    }))
                    .collect::<Vec<_>>()),
                _ => serde_json::Value::Null,
            },
            "fallen": truth.fallen,
            "pelvis_height_m": truth.pelvis_position_m[2],
            "real_time_factor": truth.time_s / wall,
        })
    );
    match outcome {
        ExecOutcome::Finished => Ok(()),
        other => Err(format!("executive: {other:?}")),
    }
}
