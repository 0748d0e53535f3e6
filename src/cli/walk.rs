//! `rehab walk`: one walk of the controller on a plant (the reduced LIP
//! plant of `rehab_sim::lip`, or the full-body rapier plant of
//! `rehab_sim::rapier` with the executive's walk law), a progress line per
//! step on stderr (on the full body with the swing sole's drag, see
//! `rehab_sim::lip::SwingDrag`), an
//! optional JSON summary on stdout and an optional MCAP log (`--log`) of
//! every tick (`/telemetry`, `/sensors`, `/events`, see `records`) with
//! the run's parameters as metadata. The same command gives the same log
//! bytes: the log holds controller time only, never wall-clock time.
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;

use clap::{Args, ValueEnum};
use rehab_core::controller::flags;
use rehab_core::gait::GaitParams;
use rehab_core::reference::Strategy;
use rehab_core::walking::{GainError, WalkGains};
use rehab_hal::log::{Event, EventKind, LogConfig, Logger, Producer, Record};
use rehab_sim::lip::{run_walk_with, FallReason, TickData, WalkConfig, WalkReport};

use super::profile::parse_profile;
use super::records::{phase_name, time_ns, SensorsRecord, TickRecord};

/// Which plant runs the controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PlantKind {
    /// The reduced plant: LIP with the CoP saturated to the feet.
    Lip,
    /// The full-body rapier3d plant (the executive's walk law in-process).
    Rapier,
}

impl PlantKind {
    /// `lip` or `rapier`.
    pub fn name(self) -> &'static str {
        match self {
            PlantKind::Lip => "lip",
            PlantKind::Rapier => "rapier",
        }
    }
}

/// A file of the project's `assets/`: under the working directory when it
/// has one, else in the source tree this binary was built from.
pub fn asset(relative: &str) -> PathBuf {
    let here = PathBuf::from(relative);
    if here.exists() {
        here
    } else {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(relative)
    }
}

/// The robot's model and nominal gait, for the full-body plant.
pub fn full_body() -> Result<(rehab_core::kinematics::Model, rehab_hal::NominalGait), String> {
    let urdf = asset("assets/atalante.urdf");
    let model =
        rehab_hal::load_model_file(&urdf).map_err(|e| format!("{}: {e}", urdf.display()))?;
    let csv = asset("assets/gait/nominal.csv");
    let gait =
        rehab_hal::NominalGait::read_csv(&csv).map_err(|e| format!("{}: {e}", csv.display()))?;
    Ok((model, gait))
}

/// Runs the walk of `cfg` on `plant` with an observer per tick; on the
/// full body with the whole-body walk's `gains` (unused on the reduced
/// plant, which has none).
pub fn run_on(
    plant: PlantKind,
    gains: WalkGains,
    cfg: &WalkConfig,
    on_tick: &mut dyn FnMut(&TickData<'_>),
) -> Result<WalkReport, String> {
    match plant {
        PlantKind::Lip => run_walk_with(cfg, on_tick),
        PlantKind::Rapier => {
            let (model, gait) = full_body()?;
            rehab_sim::rapier::run_full_body_walk_with_gains(cfg, &model, &gait, gains, on_tick)
        }
    }
}

/// One `--gain NAME=VALUE`: a whole-body walk gain set by name
/// ([`WalkGains::set`]).
#[derive(Clone, Debug, PartialEq)]
pub struct GainOverride {
    /// The gain's name (its field path in [`WalkGains`]).
    pub name: String,
    /// Its value, in the field's units.
    pub value: f64,
}

impl GainOverride {
    /// `NAME=VALUE`, the name checked against [`WalkGains::names`].
    ///
    /// # Errors
    /// The text is not `NAME=VALUE`, the value is not a number, or the
    /// gain refuses it (an unknown name lists the known ones).
    pub fn parse(text: &str) -> Result<Self, String> {
        let (name, value) = text
            .split_once('=')
            .ok_or_else(|| format!("--gain {text}: expected NAME=VALUE"))?;
        let (name, value) = (name.trim(), value.trim());
        let value: f64 = value
            .parse()
            .map_err(|_| format!("--gain {name}: '{value}' is not a number"))?;
        let g = Self {
            name: name.to_string(),
            value,
        };
        g.apply(&mut WalkGains::default())?;
        Ok(g)
    }

    /// Sets the gain in `gains`.
    ///
    /// # Errors
    /// The gain's refusal, in words (an unknown name lists the known ones).
    pub fn apply(&self, gains: &mut WalkGains) -> Result<(), String> {
        gains.set(&self.name, self.value).map_err(|e| match e {
            GainError::UnknownName => format!(
                "--gain {}: {e}; the names are: {}",
                self.name,
                WalkGains::names().collect::<Vec<_>>().join(", ")
            ),
            _ => format!("--gain {}={}: {e}", self.name, self.value),
        })
    }
}

/// How the full body reads the patient's rate (Eq. 5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ReadingArg {
    /// The seed's Eq. (5) on the swing leg, less the drives' sag under the
    /// leg's weight.
    Eq5,
    /// Eq. (5) less, also, the torque that moves the leg's mass with the
    /// robot (Newton-Euler on the swing leg, floating base) and the drives'
    /// saturation, through a filter of [`DYNAMIC_READING_FILTER_S`]
    /// (`docs/controller.md`, "Reading the patient").
    Dynamic,
}

/// The filter of `--reading dynamic` (s): a virtual inertia for the path
/// coordinate, without which the clean reading oscillates with a stiff
/// patient.
pub const DYNAMIC_READING_FILTER_S: f64 = 0.05;

impl ReadingArg {
    /// `eq5` or `dynamic`.
    pub fn name(self) -> &'static str {
        match self {
            ReadingArg::Eq5 => "eq5",
            ReadingArg::Dynamic => "dynamic",
        }
    }
}

/// TR or OP on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum StrategyArg {
    /// Online planning (Problem 1 at every tick).
    Op,
    /// Time rescaling of the nominal gait (Eqs. 9-10).
    Tr,
}

impl StrategyArg {
    /// The controller's strategy.
    pub fn strategy(self) -> Strategy {
        match self {
            StrategyArg::Op => Strategy::OnlinePlanning,
            StrategyArg::Tr => Strategy::TimeRescaling,
        }
    }
    /// `op` or `tr`.
    pub fn name(self) -> &'static str {
        match self {
            StrategyArg::Op => "op",
            StrategyArg::Tr => "tr",
        }
    }
}

#[derive(Args, Clone, Debug)]
pub struct WalkArgs {
    /// Plant: `lip` (reduced) or `rapier` (full body).
    #[arg(long, value_enum, default_value_t = PlantKind::Lip)]
    pub plant: PlantKind,
    /// Reference strategy.
    #[arg(long, value_enum, default_value_t = StrategyArg::Op)]
    pub strategy: StrategyArg,
    /// Number of steps.
    #[arg(long, default_value_t = 10)]
    pub steps: usize,
    /// `nominal`, `square:level=0.6,start=0.3,length=0.5` (the seed's
    /// protocol), `steps:rates=1.0,0.6,1.0` (one injected rate per step) or
    /// `torque:rates=0.6,1.3,0.9[,gain=G][,limit=L]` (a patient read by Eq. 5).
    #[arg(long, default_value = "nominal")]
    pub profile: String,
    /// Loss of reachable CoP per side of the plant's feet (m; negative: more reach).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub loss: f64,
    /// Shrink the controller's polygon by the loss too (the planner knows it).
    #[arg(long)]
    pub planner_aware: bool,
    /// How the full body reads a torque patient: `eq5` (the seed's) or
    /// `dynamic` (clean of the leg's and the robot's own motion).
    #[arg(long, value_enum, default_value_t = ReadingArg::Eq5)]
    pub reading: ReadingArg,
    /// Full body only: the sensors carry noise of the device's order
    /// (encoders 1e-4 rad, rates 0.01 rad/s, gyro 0.005 rad/s,
    /// accelerometer 0.05 m/s^2, foot force 5 N, CoP 2 mm, white per tick)
    /// drawn from this seed. Without it the sensors are exact.
    #[arg(long)]
    pub noise_seed: Option<u64>,
    /// Print one JSON summary on stdout.
    #[arg(long)]
    pub json: bool,
    /// Write an MCAP log of every tick.
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Full body only: set a gain of the whole-body walk, `NAME=VALUE`
    /// (repeatable; names and units in docs/controller.md, "Gains of the
    /// whole-body walk"; a wrong name lists them). Applied after
    /// `--reading`. The log and the JSON summary keep them.
    #[arg(long = "gain", value_name = "NAME=VALUE", value_parser = GainOverride::parse)]
    pub gains: Vec<GainOverride>,
}

/// What defines a walk (what the log's `parameters` metadata holds).
#[derive(Clone, Debug, PartialEq)]
pub struct WalkSpec {
    /// Plant.
    pub plant: PlantKind,
    /// Strategy.
    pub strategy: StrategyArg,
    /// Steps.
    pub steps: usize,
    /// Profile text.
    pub profile: String,
    /// Reachable CoP loss per side (m).
    pub loss_m: f64,
    /// Whether the controller's polygon is shrunk by the loss.
    pub planner_aware: bool,
    /// How the full body reads the patient.
    pub reading: ReadingArg,
    /// Seed of the full body's sensor noise (`None`: exact sensors).
    pub noise_seed: Option<u64>,
    /// Whole-body walk gains set by name, in order (full body only).
    pub gains: Vec<GainOverride>,
}

/// Most steps of a walk.
pub const MAX_STEPS: usize = 1000;

impl WalkSpec {
    /// The spec of `rehab walk` arguments.
    pub fn of_args(a: &WalkArgs) -> Self {
        Self {
            plant: a.plant,
            strategy: a.strategy,
            steps: a.steps,
            profile: a.profile.clone(),
            loss_m: a.loss,
            planner_aware: a.planner_aware,
            reading: a.reading,
            noise_seed: a.noise_seed,
            gains: a.gains.clone(),
        }
    }

    /// The whole-body walk's gains of this walk: the defaults, the
    /// `--reading`'s, then the overrides in order.
    ///
    /// # Errors
    /// An override the gains refuse.
    pub fn walk_gains(&self) -> Result<WalkGains, String> {
        let mut gains = WalkGains {
            read_swing_inertia: self.reading == ReadingArg::Dynamic,
            ..WalkGains::default()
        };
        for g in &self.gains {
            g.apply(&mut gains)?;
        }
        Ok(gains)
    }

    /// The walk's configuration, or why not. On the full-body plant the
    /// gait and the controller's parameters are the nominal gait's and the
    /// walk law's (see `rehab_sim::rapier::run_full_body_walk`), and no
    /// reachable-CoP loss applies.
    pub fn config(&self) -> Result<WalkConfig, String> {
        if self.plant == PlantKind::Rapier && (self.loss_m != 0.0 || self.planner_aware) {
            return Err(
                "--plant rapier: the full body's feet are its own; --loss and --planner-aware are reduced-plant settings"
                    .to_string(),
            );
        }
        if self.plant == PlantKind::Lip && self.noise_seed.is_some() {
            return Err(
                "--noise-seed makes the full body's sensors noisy: it needs --plant rapier"
                    .to_string(),
            );
        }
        if self.plant == PlantKind::Lip && !self.gains.is_empty() {
            return Err(
                "--gain sets the whole-body walk's gains: it needs --plant rapier".to_string(),
            );
        }
        if self.plant == PlantKind::Lip && self.reading != ReadingArg::Eq5 {
            return Err(
                "--reading dynamic reads the full body's swing leg: it needs --plant rapier"
                    .to_string(),
            );
        }
        if self.steps == 0 || self.steps > MAX_STEPS {
            return Err(format!(
                "--steps must be in 1..={MAX_STEPS}, got {}",
                self.steps
            ));
        }
        let patient = parse_profile(&self.profile)?;
        let gait = GaitParams::default();
        let half = 0.5 * (gait.foot.max[1] - gait.foot.min[1]);
        if !(self.loss_m.is_finite() && self.loss_m > -0.05 && self.loss_m < half) {
            return Err(format!(
                "--loss must be a number of metres in (-0.05, {half}), got {}",
                self.loss_m
            ));
        }
        let gait = if self.planner_aware {
            let margin = gait.cop_margin_m + self.loss_m;
            if margin < 0.0 {
                return Err(format!("--planner-aware with --loss {}: the controller's margin {} m would be negative", self.loss_m, margin));
            }
            GaitParams {
                cop_margin_m: margin,
                ..gait
            }
        } else {
            gait
        };
        let mut controller = WalkConfig::default().controller;
        if self.reading == ReadingArg::Dynamic {
            controller.reading_filter_s = DYNAMIC_READING_FILTER_S;
        }
        Ok(WalkConfig {
            steps: self.steps,
            strategy: self.strategy.strategy(),
            patient,
            gait,
            controller,
            reachable_loss_m: self.loss_m,
            sensor_noise_seed: self.noise_seed,
            ..WalkConfig::default()
        })
    }

    /// The metadata of a log of this walk.
    pub fn metadata(&self) -> BTreeMap<String, String> {
        let mut m = BTreeMap::new();
        m.insert("plant".into(), self.plant.name().into());
        m.insert("strategy".into(), self.strategy.name().into());
        m.insert("steps".into(), self.steps.to_string());
        m.insert("profile".into(), self.profile.clone());
        m.insert("loss_m".into(), format!("{:?}", self.loss_m));
        m.insert("planner_aware".into(), self.planner_aware.to_string());
        m.insert("reading".into(), self.reading.name().into());
        if let Some(seed) = self.noise_seed {
            m.insert("noise_seed".into(), seed.to_string());
        }
        if !self.gains.is_empty() {
            let list: Vec<String> = self
                .gains
                .iter()
                .map(|g| format!("{}={:?}", g.name, g.value))
                .collect();
            m.insert("gains".into(), list.join(","));
        }
        m.insert("rehab_version".into(), env!("CARGO_PKG_VERSION").into());
        m.insert("dt_s".into(), "0.001".into());
        m
    }

    /// Back from a log's metadata.
    pub fn from_metadata(m: &BTreeMap<String, String>) -> Result<Self, String> {
        let get = |k: &str| m.get(k).ok_or_else(|| format!("log metadata has no '{k}'"));
        let strategy = match get("strategy")?.as_str() {
            "op" => StrategyArg::Op,
            "tr" => StrategyArg::Tr,
            s => return Err(format!("log metadata: unknown strategy '{s}'")),
        };
        let plant = match get("plant")?.as_str() {
            "lip" => PlantKind::Lip,
            "rapier" => PlantKind::Rapier,
            p => return Err(format!("log metadata: unknown plant '{p}'")),
        };
        Ok(Self {
            plant,
            strategy,
            steps: get("steps")?
                .parse()
                .map_err(|_| "log metadata: bad steps")?,
            profile: get("profile")?.clone(),
            loss_m: get("loss_m")?
                .parse()
                .map_err(|_| "log metadata: bad loss_m")?,
            planner_aware: get("planner_aware")? == "true",
            // Logs written before `--reading` read Eq. (5).
            reading: match m.get("reading").map(String::as_str) {
                None | Some("eq5") => ReadingArg::Eq5,
                Some("dynamic") => ReadingArg::Dynamic,
                Some(r) => return Err(format!("log metadata: unknown reading '{r}'")),
            },
            // Logs without it had exact sensors.
            noise_seed: match m.get("noise_seed") {
                None => None,
                Some(s) => Some(
                    s.parse()
                        .map_err(|_| format!("log metadata: bad noise_seed '{s}'"))?,
                ),
            },
            // Logs without it walked the default gains.
            gains: match m.get("gains") {
                None => Vec::new(),
                Some(list) => list
                    .split(',')
                    .map(|g| GainOverride::parse(g).map_err(|e| format!("log metadata: {e}")))
                    .collect::<Result<_, _>>()?,
            },
        })
    }
}

/// A fall in words.
pub fn fall_reason(f: &Option<FallReason>) -> Option<String> {
    f.map(|f| match f {
        FallReason::TouchdownCapture(d) => {
            format!("touchdown_capture: DCM {d:.4} m outside the feet at touchdown")
        }
        FallReason::FinalCapture(d) => {
            format!("final_capture: DCM {d:.4} m outside the feet at the end")
        }
        FallReason::Diverged => "diverged: DCM more than 0.5 m from the support".to_string(),
        FallReason::Body => "body: pelvis tilted over 45 deg or below 0.5 m".to_string(),
    })
}

/// A message of at most 64 bytes built on the stack.
struct StackText {
    buf: [u8; 64],
    len: usize,
}

impl std::fmt::Write for StackText {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        for &b in s.as_bytes() {
            if self.len < self.buf.len() {
                self.buf[self.len] = b;
                self.len += 1;
            }
        }
        Ok(())
    }
}

fn event(time_s: f64, kind: EventKind, args: std::fmt::Arguments<'_>) -> Event {
    let mut t = StackText {
        buf: [0; 64],
        len: 0,
    };
    let _ = t.write_fmt(args);
    Event::new(
        time_ns(time_s),
        kind,
        std::str::from_utf8(&t.buf[..t.len]).unwrap_or(""),
    )
}

/// Records each channel's queue holds.
const QUEUE_CAPACITY: usize = 8192;

/// Queues a record. The simulation is not real time, so a full queue waits
/// for the writer thread instead of dropping, and waits before `try_log`
/// so that no refusal is ever counted: the file (whose summary holds the
/// drop counts) must not depend on thread timing.
fn log<R: Record>(p: &mut Producer<R>, r: &R) -> bool {
    for _ in 0..10_000_000 {
        if p.pending() < QUEUE_CAPACITY {
            return p.try_log(r).is_ok();
        }
        std::thread::sleep(std::time::Duration::from_micros(20));
    }
    false
}

/// The MCAP side of a walk.
struct WalkLog {
    logger: Logger,
    ticks: Producer<TickRecord>,
    sensors: Producer<SensorsRecord>,
    events: Producer<Event>,
    last_phase: &'static str,
    last_fallback: u32,
    fell: bool,
    lost: bool,
}

impl WalkLog {
    fn create(path: &std::path::Path, spec: &WalkSpec) -> Result<Self, String> {
        let config = LogConfig {
            queue_capacity: QUEUE_CAPACITY,
            metadata: spec.metadata(),
            ..LogConfig::default()
        };
        let logger = Logger::create(path, &config)
            .map_err(|e| format!("cannot log to {}: {e}", path.display()))?;
        let ticks = logger.channel::<TickRecord>().map_err(|e| e.to_string())?;
        let sensors = logger
            .channel::<SensorsRecord>()
            .map_err(|e| e.to_string())?;
        let events = logger.channel::<Event>().map_err(|e| e.to_string())?;
        Ok(Self {
            logger,
            ticks,
            sensors,
            events,
            last_phase: "",
            last_fallback: 0,
            fell: false,
            lost: false,
        })
    }

    fn tick(&mut self, d: &TickData<'_>) {
        let t = d.telemetry;
        let mut ok = log(&mut self.sensors, &SensorsRecord::new(t.time_s, d.sensors));
        ok &= log(&mut self.ticks, &TickRecord::new(t, d.commands, &d.plant));
        let phase = phase_name(t.phase);
        if phase != self.last_phase {
            let e = event(
                t.time_s,
                EventKind::PhaseChange,
                format_args!("step {} {} (support {:?})", t.step, phase, t.support),
            );
            ok &= log(&mut self.events, &e);
            self.last_phase = phase;
        }
        let fallback = t.flags
            & (flags::PLANNER_FALLBACK
                | flags::DOUBLE_SUPPORT_FALLBACK
                | flags::SENSOR_FAULT
                | flags::ADMITTANCE_FAULT);
        if fallback & !self.last_fallback != 0 {
            let e = event(
                t.time_s,
                EventKind::Fallback,
                format_args!("step {} flags {:#x}", t.step, fallback),
            );
            ok &= log(&mut self.events, &e);
        }
        self.last_fallback = fallback;
        if let (Some(f), false) = (d.fall, self.fell) {
            self.fell = true;
            ok &= log(
                &mut self.events,
                &event(t.time_s, EventKind::Fall, format_args!("{f:?}")),
            );
        }
        self.lost |= !ok;
    }

    fn finish(mut self, report: &WalkReport) -> Result<(), String> {
        if let (Some(f), false) = (report.fall, self.fell) {
            let t = report.ticks as f64 * 0.001;
            self.lost |= !log(
                &mut self.events,
                &event(t, EventKind::Fall, format_args!("{f:?}")),
            );
        }
        let mut result = BTreeMap::new();
        result.insert(
            "steps_completed".to_string(),
            report.steps_completed.to_string(),
        );
        result.insert("fell".to_string(), report.fell().to_string());
        result.insert(
            "fall_reason".to_string(),
            fall_reason(&report.fall).unwrap_or_default(),
        );
        result.insert(
            "max_cop_excess_m".to_string(),
            format!("{:?}", report.max_cop_excess_m),
        );
        result.insert("ticks".to_string(), report.ticks.to_string());
        self.logger
            .write_metadata("result", result)
            .map_err(|e| e.to_string())?;
        let summary = self.logger.finish().map_err(|e| e.to_string())?;
        if self.lost || summary.dropped() > 0 {
            return Err(format!("the log lost {} records", summary.dropped()));
        }
        Ok(())
    }
}

/// Runs a walk of `spec`, logging to `log` if given, with a progress line
/// per step on stderr if `progress`.
pub fn walk(
    spec: &WalkSpec,
    log: Option<&std::path::Path>,
    progress: bool,
) -> Result<WalkReport, String> {
    let cfg = spec.config()?;
    let mut sink = match log {
        Some(p) => Some(WalkLog::create(p, spec)?),
        None => None,
    };
    let gains = spec.walk_gains()?;
    let nominal = cfg.gait.single_support_s;
    let report = run_on(spec.plant, gains, &cfg, &mut |d| {
        if let Some(s) = sink.as_mut() {
            s.tick(d);
        }
        if let (Some(s), true) = (d.step_done, progress) {
            let drag = if s.swing_drag.seconds > 0.0 {
                format!(
                    ", swing sole on the ground {:.3} s mid-swing (up to {:.0} N)",
                    s.swing_drag.seconds, s.swing_drag.peak_n
                )
            } else {
                String::new()
            };
            eprintln!(
                "step {:>3}/{}: {:.3} s ({:+.0} % of nominal), end-state error {:.4}{drag}",
                s.step,
                cfg.steps,
                s.duration_s,
                100.0 * (s.duration_s / nominal - 1.0),
                s.end_state_error
            );
        }
    })?;
    if let Some(s) = sink {
        s.finish(&report)?;
    }
    Ok(report)
}

/// The `--json` summary.
pub fn summary_json(spec: &WalkSpec, r: &WalkReport) -> serde_json::Value {
    serde_json::json!({
        "plant": spec.plant.name(),
        "strategy": spec.strategy.name(),
        "profile": spec.profile,
        "loss_m": spec.loss_m,
        "planner_aware": spec.planner_aware,
        "reading": spec.reading.name(),
        "noise_seed": spec.noise_seed,
        "gains": spec
            .gains
            .iter()
            .map(|g| (g.name.clone(), serde_json::json!(g.value)))
            .collect::<serde_json::Map<_, _>>(),
        "steps_requested": spec.steps,
        "steps_completed": r.steps_completed,
        "fell": r.fell(),
        "fall_reason": fall_reason(&r.fall),
        "max_cop_excess_m": r.max_cop_excess_m,
        "end_state_errors_m": r.steps.iter().map(|s| s.end_state_error).collect::<Vec<_>>(),
        "step_durations_s": r.steps.iter().map(|s| s.duration_s).collect::<Vec<_>>(),
        "step_cop_excess_m": r.steps.iter().map(|s| s.max_cop_excess_m).collect::<Vec<_>>(),
        "swing_drag_s": r.steps.iter().map(|s| s.swing_drag.seconds).collect::<Vec<_>>(),
        "swing_drag_peak_n": r.steps.iter().map(|s| s.swing_drag.peak_n).collect::<Vec<_>>(),
        "landing_errors_m": r.landing_errors_m,
        "ticks": r.ticks,
        "fallback_ticks": r.fallback_ticks,
        "tick_max_ns": r.tick_max_ns,
        "tick_median_ns": r.tick_median_ns,
    })
}

pub fn run(a: &WalkArgs) -> Result<(), String> {
    let spec = WalkSpec::of_args(a);
    let report = walk(&spec, a.log.as_deref(), true)?;
    let landed = if report.landing_errors_m.is_empty() {
        String::new()
    } else {
        format!(
            "; landings {}, the farthest {:.4} m from its footstep",
            report.landing_errors_m.len(),
            report.max_landing_error_m()
        )
    };
    eprintln!(
        "{} steps of {}, {}; max reference CoP excess {:.4} m{landed}; tick median {} ns, max {} ns",
        report.steps_completed,
        spec.steps,
        fall_reason(&report.fall).unwrap_or_else(|| "no fall".into()),
        report.max_cop_excess_m,
        report.tick_median_ns,
        report.tick_max_ns
    );
    if a.json {
        println!("{}", summary_json(&spec, &report));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        walk: WalkArgs,
    }

    fn spec(args: &[&str]) -> Result<WalkSpec, String> {
        let cli = Cli::try_parse_from(std::iter::once("walk").chain(args.iter().copied()))
            .map_err(|e| e.to_string())?;
        let s = WalkSpec::of_args(&cli.walk);
        s.config()?;
        Ok(s)
    }

    #[test]
    fn parses_a_walk() {
        let s = spec(&[
            "--strategy",
            "tr",
            "--steps",
            "3",
            "--profile",
            "square:level=0.6,start=0.3,length=0.5",
            "--loss",
            "-0.01",
        ])
        .unwrap();
        assert_eq!(s.strategy, StrategyArg::Tr);
        assert_eq!(s.steps, 3);
        assert_eq!(s.loss_m, -0.01);
        assert_eq!(WalkSpec::from_metadata(&s.metadata()).unwrap(), s);
    }

    #[test]
    fn bad_arguments_are_explained() {
        assert!(spec(&["--plant", "rapier"]).is_ok());
        assert!(spec(&["--plant", "rapier", "--loss", "0.01"])
            .unwrap_err()
            .contains("feet are its own"));
        assert!(spec(&["--plant", "mujoco"]).is_err());
        assert!(spec(&["--strategy", "fast"]).is_err());
        assert!(spec(&["--steps", "0"]).unwrap_err().contains("--steps"));
        assert!(spec(&["--loss", "0.2"]).unwrap_err().contains("--loss"));
        assert!(spec(&["--loss", "-0.01", "--planner-aware"])
            .unwrap_err()
            .contains("negative"));
        assert!(spec(&["--profile", "square:level=0"])
            .unwrap_err()
            .contains("level must be > 0"));
        assert!(spec(&["--profile", "torque:rates="])
            .unwrap_err()
            .contains("not a number"));
        assert!(spec(&["--reading", "dynamic"])
            .unwrap_err()
            .contains("needs --plant rapier"));
        assert!(spec(&["--reading", "clean"]).is_err());
    }

    /// `--reading dynamic` turns the reading filter on and is kept in the
    /// log's metadata; a log from before the option reads Eq. (5).
    #[test]
    fn the_dynamic_reading_filters_and_is_logged() {
        let s = spec(&["--plant", "rapier", "--reading", "dynamic"]).unwrap();
        assert_eq!(s.reading, ReadingArg::Dynamic);
        assert_eq!(
            s.config().unwrap().controller.reading_filter_s,
            DYNAMIC_READING_FILTER_S
        );
        let mut m = s.metadata();
        assert_eq!(WalkSpec::from_metadata(&m).unwrap(), s);
        let eq5 = spec(&["--plant", "rapier"]).unwrap();
        assert_eq!(eq5.config().unwrap().controller.reading_filter_s, 0.0);
        m.remove("reading");
        assert_eq!(
            WalkSpec::from_metadata(&m).unwrap().reading,
            ReadingArg::Eq5
        );
        m.insert("reading".into(), "clean".into());
        assert!(WalkSpec::from_metadata(&m)
            .unwrap_err()
            .contains("unknown reading"));
    }
}
