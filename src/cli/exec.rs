//! `rehab exec --plant rapier`: the executive and the full-body plant in
//! one process, over the in-process link of `rehab-hal` (the same
//! executive and plant-server code as `rehab-exec` + `rehab-sim` over
//! iceoryx2, without shared memory): the plant server runs on a thread,
//! the executive on the main thread, in lockstep.
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;

use clap::{Args, ValueEnum};
use rehab_hal::balance_law::{ExecutiveLaw, LawKind};
use rehab_hal::clock::Clock;
use rehab_hal::exec::{device_limits, run_executive, ExecConfig, ExecOutcome, FallLimits, Silent};
use rehab_hal::exec_log::LogObserver;
use rehab_hal::io::local::local_link;
use rehab_hal::log::{install_interrupt_flag, LogConfig, Logger};
use rehab_hal::plant_side::serve;
use rehab_sim::rapier::{device_server_config, standing_plant, ScheduledPush, ServedPlant};

/// Plants the executive can run in-process.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum ExecPlant {
    /// The rapier full-body plant.
    Rapier,
}

#[derive(Args)]
pub struct ExecArgs {
    /// The plant.
    #[arg(long, value_enum, default_value = "rapier")]
    pub plant: ExecPlant,
    /// The robot's URDF.
    #[arg(long, default_value = "assets/atalante.urdf")]
    pub urdf: PathBuf,
    /// The control law.
    #[arg(long, value_enum, default_value = "balance")]
    pub law: LawKind,
    /// Pelvis push force (N, world) as FX,FY,FZ, 1 s into the run, for 0.2 s.
    #[arg(long, value_delimiter = ',', num_args = 1..)]
    pub push_n: Option<Vec<f64>>,
    /// Plant time to stand (s).
    #[arg(long, default_value_t = 3.0)]
    pub duration_s: f64,
    /// MCAP log of the executive.
    #[arg(long)]
    pub log: Option<PathBuf>,
}

pub fn run(a: &ExecArgs) -> Result<(), String> {
    if !(a.duration_s.is_finite() && a.duration_s > 0.0) {
        return Err("--duration-s must be positive".into());
    }
    let model =
        rehab_hal::load_model_file(&a.urdf).map_err(|e| format!("{}: {e}", a.urdf.display()))?;
    let ExecPlant::Rapier = a.plant;
    let plant = standing_plant(&model).map_err(|e| e.to_string())?;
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
    let mut law =
        ExecutiveLaw::device(a.law, &model, 0.5, a.duration_s).map_err(|e| e.to_string())?;
    let cfg = ExecConfig {
        connect_timeout: Duration::from_secs(10),
        // In-process and in lockstep: no wall-clock watchdog is meaningful
        // beyond a stuck thread.
        state_timeout: Duration::from_millis(500),
        late_limit: Duration::from_millis(500),
        limits: device_limits(&model),
        fall: FallLimits::default(),
        max_ticks: None,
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
