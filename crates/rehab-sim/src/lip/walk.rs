//! A whole walk of the controller on the reduced plant, with the figures the
//! checks and the command line report.

use std::time::Instant;

use rehab_core::controller::{Commands, Controller, ControllerParams, Sensors, Telemetry};
use rehab_core::gait::{periodic_cycle, GaitParams, PhaseKind};
use rehab_core::kinematics::{mirror_leg, Side};
use rehab_core::reference::Strategy;

use super::drag::SwingDrag;
use super::edge::SoleEdge;
use super::patient::Patient;
use super::plant::{FallReason, LipPlant, LipPlantConfig};
use super::swing::synthetic_swing;

/// What to run.
#[derive(Clone, Debug)]
pub struct WalkConfig {
    /// Number of steps.
    pub steps: usize,
    /// TR or OP.
    pub strategy: Strategy,
    /// Who drives the swing leg.
    pub patient: Patient,
    /// Nominal gait.
    pub gait: GaitParams,
    /// Controller parameters (the strategy field is overridden by `strategy`).
    pub controller: ControllerParams,
    /// Reachable CoP loss per side of the plant's feet (m; the reduced
    /// plant's: the full body refuses any but 0).
    pub reachable_loss_m: f64,
    /// The full body's sensors noisy at the device's levels
    /// (`rehab_sim::rapier::SensorNoise::DEVICE`) drawn from this seed;
    /// `None`: exact sensors. The reduced plant has no sensors to make
    /// noisy and refuses it.
    pub sensor_noise_seed: Option<u64>,
    /// The full-body plant's own settings (its solver iterations); the
    /// reduced plant has none and refuses any but the defaults.
    pub plant: rehab_control::PlantSettings,
    /// The full body's planner settings (its polygon's margin); the
    /// reduced plant's margin is `gait.cop_margin_m`, and it refuses any
    /// but the defaults here.
    pub planner: rehab_control::PlannerSettings,
    /// Pushes of the full body's pelvis; the reduced plant refuses any.
    pub pushes: Vec<PelvisPush>,
    /// Keep every tick's telemetry and plant state in the report.
    pub record: bool,
}

impl Default for WalkConfig {
    fn default() -> Self {
        Self {
            steps: 10,
            strategy: Strategy::OnlinePlanning,
            patient: Patient::Nominal,
            gait: GaitParams::default(),
            controller: ControllerParams::default(),
            reachable_loss_m: 0.0,
            sensor_noise_seed: None,
            plant: rehab_control::PlantSettings::default(),
            planner: rehab_control::PlannerSettings::default(),
            pushes: Vec::new(),
            record: false,
        }
    }
}

/// A push of the full body's pelvis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PelvisPush {
    /// Start (s from the walk's start).
    pub at_s: f64,
    /// Force (N, world).
    pub force_n: [f64; 3],
    /// Duration (s).
    pub duration_s: f64,
}

/// One single support, as it happened.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepRecord {
    /// Step number (1-based).
    pub step: usize,
    /// Support foot.
    pub support: Side,
    /// Duration (s).
    pub duration_s: f64,
    /// Largest difference between the measured CoM state at the end of the
    /// single support and its nominal end state (m, m/s).
    pub end_state_error: f64,
    /// Largest excess of the reference CoP beyond the polygon during it (m).
    pub max_cop_excess_m: f64,
    /// The swing sole on the ground mid-swing (zero on the reduced plant,
    /// whose swing foot never touches the ground).
    pub swing_drag: SwingDrag,
    /// The support sole on its edge (zero on the reduced plant, which has
    /// no soles).
    pub support_edge: SoleEdge,
}

/// The plant's side of one tick, for figures.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantSample {
    /// CoM state (m, m/s, world).
    pub com: [f64; 4],
    /// Applied CoP (m, world).
    pub cop: [f64; 2],
    /// Bounding box `[min_x, min_y, max_x, max_y]` of the reachable CoP
    /// region of the feet on the ground (m, world): the stance foot's
    /// rectangle in single support.
    pub support_box: [f64; 4],
    /// Normal force on the left and the right sole (N): the rapier
    /// plant's measured contacts; NaN on the reduced plant, which has no
    /// contact forces.
    pub foot_force_n: [f64; 2],
}

/// The outcome of a walk.
#[derive(Clone, Debug)]
pub struct WalkReport {
    /// Single supports completed.
    pub steps_completed: usize,
    /// Whether the walk fell, and why.
    pub fall: Option<FallReason>,
    /// Per single support.
    pub steps: Vec<StepRecord>,
    /// Largest excess of the reference CoP beyond the polygon (m).
    pub max_cop_excess_m: f64,
    /// Ticks run.
    pub ticks: usize,
    /// Controller tick times (ns): median and maximum.
    pub tick_median_ns: u64,
    /// See `tick_median_ns`.
    pub tick_max_ns: u64,
    /// The controller's time summed over every tick (ns).
    pub tick_total_ns: u64,
    /// Ticks whose telemetry had a fallback flag.
    pub fallback_ticks: usize,
    /// Every tick's telemetry and plant sample, if `record`.
    pub telemetry: Vec<(Telemetry, PlantSample)>,
    /// Each touchdown's sole origin less its footstep (m, world `x`, `y`),
    /// in the order of the landings: the full-body plant's measured
    /// landings; empty on the reduced plant, which puts its feet on their
    /// footsteps.
    pub landing_errors_m: Vec<[f64; 2]>,
}

impl WalkReport {
    /// A report of nothing yet, room for `steps` steps.
    pub fn empty(steps: usize) -> Self {
        Self {
            steps_completed: 0,
            fall: None,
            steps: Vec::with_capacity(steps),
            max_cop_excess_m: 0.0,
            ticks: 0,
            tick_median_ns: 0,
            tick_max_ns: 0,
            tick_total_ns: 0,
            fallback_ticks: 0,
            telemetry: Vec::new(),
            landing_errors_m: Vec::new(),
        }
    }

    /// The largest landing error (m, the horizontal distance), 0 if no
    /// foot landed or on the reduced plant.
    pub fn max_landing_error_m(&self) -> f64 {
        self.landing_errors_m
            .iter()
            .fold(0.0_f64, |m, e| m.max(e[0].hypot(e[1])))
    }

    /// Counts the fallbacks and the reference-CoP excess of a tick.
    pub fn count_tick(&mut self, tel: &Telemetry) {
        use rehab_core::controller::flags;
        if tel.flags & (flags::PLANNER_FALLBACK | flags::DOUBLE_SUPPORT_FALLBACK) != 0 {
            self.fallback_ticks += 1;
        }
        self.max_cop_excess_m = self.max_cop_excess_m.max(tel.reference_cop_excess_m);
    }

    /// Sets `ticks`, `tick_median_ns` and `tick_max_ns` from every tick's
    /// controller time (ns).
    pub fn set_tick_times(&mut self, mut times: Vec<u64>) {
        self.ticks = times.len();
        self.tick_max_ns = times.iter().copied().max().unwrap_or(0);
        self.tick_total_ns = times.iter().sum();
        times.sort_unstable();
        self.tick_median_ns = times.get(times.len() / 2).copied().unwrap_or(0);
    }

    /// Whether the walk fell.
    pub fn fell(&self) -> bool {
        self.fall.is_some()
    }
}

/// What one tick of [`run_walk_with`] saw and did, handed to its observer
/// after the plant has moved.
#[derive(Clone, Copy, Debug)]
pub struct TickData<'a> {
    /// The controller's inputs of the tick.
    pub sensors: &'a Sensors,
    /// Its outputs.
    pub commands: &'a Commands,
    /// Its record of the tick.
    pub telemetry: &'a Telemetry,
    /// The plant after the tick.
    pub plant: PlantSample,
    /// The plant's fall, if any (set from the tick the fall was detected on).
    pub fall: Option<FallReason>,
    /// The single support that ended at this tick, if one did.
    pub step_done: Option<StepRecord>,
}

/// The controller `run_walk` uses for `cfg` (the nominal cycle of
/// `cfg.gait`, the synthetic swing sampled at 100 Hz, `cfg.controller` with
/// `cfg.strategy`): a replay builds the same one.
pub fn build_controller(cfg: &WalkConfig) -> Result<Controller, String> {
    let cycle = periodic_cycle(&cfg.gait).map_err(|e| e.to_string())?;
    let params = ControllerParams {
        strategy: cfg.strategy,
        ..cfg.controller
    };
    let swing_dt = 0.01;
    let swing = synthetic_swing(cfg.gait.single_support_s, swing_dt);
    Controller::new(&cycle, cfg.steps, &swing, swing_dt, params).map_err(|e| e.to_string())
}

/// Runs a walk from standing to standing (or to the fall).
pub fn run_walk(cfg: &WalkConfig) -> Result<WalkReport, String> {
    run_walk_with(cfg, &mut |_| {})
}

/// [`run_walk`] with an observer called once per tick. The loop itself
/// allocates nothing per tick unless `cfg.record` is set (the tick-time
/// buffer is reserved up front); the observer must not either if the 1 kHz
/// path is to stay allocation-free.
pub fn run_walk_with(
    cfg: &WalkConfig,
    on_tick: &mut dyn FnMut(&TickData<'_>),
) -> Result<WalkReport, String> {
    if let Patient::Steps { rates } = &cfg.patient {
        rehab_control::step_rates::StepRates::new(rates).map_err(|e| e.to_string())?;
    }
    if cfg.sensor_noise_seed.is_some() {
        return Err(
            "the reduced plant has no sensors to make noisy (sensor noise is the full body's)"
                .into(),
        );
    }
    if !cfg.pushes.is_empty() {
        return Err("the reduced plant takes no push (pushes are the full body's)".into());
    }
    if cfg.plant != rehab_control::PlantSettings::default()
        || cfg.planner != rehab_control::PlannerSettings::default()
    {
        return Err("the reduced plant has no plant settings (they are the full body's)".into());
    }
    let mut ctrl = build_controller(cfg)?;
    let cycle = *ctrl.cycle();
    let dt = ctrl.params().dt_s;
    let plant_cfg = LipPlantConfig {
        omega: cycle.omega,
        dt_s: dt,
        foot: cfg.gait.foot,
        reachable_loss_m: cfg.reachable_loss_m,
        standing_com_x_m: cfg.gait.cop_origin_x_m,
        ..LipPlantConfig::default()
    };
    let mut plant = LipPlant::new(plant_cfg, ctrl.schedule().footsteps());
    // The leg about to lift sits at the path's start moving at its nominal
    // start velocity, so that Eq. (5) reads the nominal rate from the first
    // tick of a single support (a leg re-seated at rest read as a target
    // rate at the lower bound, then a 25 ms transient).
    let swing_start = ctrl.path().point(0.0);
    let swing_start_velocity = ctrl.path().nominal_velocity(0.0);
    let mut cmd = Commands::default();
    let mut sensors = Sensors::default();
    let mut report = WalkReport::empty(cfg.steps);
    let (mut ss_time, mut ss_excess) = (0.0_f64, 0.0_f64);
    let limit = 4.0 * ctrl.schedule().duration() + 10.0;
    let mut times = Vec::with_capacity((limit / dt) as usize + 2);
    report.steps.reserve(cfg.steps);
    while !ctrl.is_done() && plant.fall.is_none() && plant.time_s < limit {
        let phase = ctrl.current_phase().copied();
        let in_single = phase.map(|p| p.kind) == Some(PhaseKind::Single);
        // Sensors from the plant.
        let x = plant.state.to_array();
        sensors.com = [x[0], x[1]];
        sensors.com_velocity = [x[2], x[3]];
        sensors.cop = plant.cop;
        // Legs on the ground read as ready to lift (the reduced plant has
        // no support-leg joints); the swinging one as it moves.
        for side in [Side::Left, Side::Right] {
            let (q, qd) = if plant.swing == Some(side) {
                (plant.q, plant.q_dot)
            } else {
                (swing_start, swing_start_velocity)
            };
            let (q, qd) = if side == Side::Right {
                (mirror_leg(&q), mirror_leg(&qd))
            } else {
                (q, qd)
            };
            let o = side.index() * 6;
            sensors.q[o..o + 6].copy_from_slice(&q);
            sensors.q_dot[o..o + 6].copy_from_slice(&qd);
        }
        sensors.injected_rate = cfg
            .patient
            .injected_rate(report.steps_completed + 1, ss_time);
        let t0 = Instant::now();
        ctrl.tick(&sensors, &mut cmd);
        times.push(t0.elapsed().as_nanos() as u64);
        let tel = *ctrl.telemetry();
        report.count_tick(&tel);
        // The swing leg's torques in the left-leg convention, and the patient's.
        let (torque, patient) = match cmd.swing {
            Some(side) => {
                let o = side.index() * 6;
                let mut t = [0.0; 6];
                t.copy_from_slice(&cmd.torque[o..o + 6]);
                let t = if side == Side::Right {
                    mirror_leg(&t)
                } else {
                    t
                };
                let p = patient_torque(&cfg.patient, ctrl.path(), &tel, &plant.q_dot);
                (t, p)
            }
            None => ([0.0; 6], [0.0; 6]),
        };
        plant.step(
            cmd.desired_cop,
            cmd.swing,
            &torque,
            &patient,
            (&swing_start, &swing_start_velocity),
        );
        let sample = PlantSample {
            com: plant.state.to_array(),
            cop: plant.cop,
            support_box: support_box(&plant),
            foot_force_n: [f64::NAN; 2],
        };
        if cfg.record {
            report.telemetry.push((tel, sample));
        }
        let mut step_done = None;
        if in_single {
            ss_time += dt;
            ss_excess = ss_excess.max(tel.reference_cop_excess_m);
        }
        // End of a single support: compare with the nominal end state.
        if in_single && ctrl.current_phase().map(|p| p.kind) != Some(PhaseKind::Single) {
            if let Some(p) = phase {
                let record = step_record(
                    &p,
                    &plant.state.to_array(),
                    ss_time,
                    ss_excess,
                    SwingDrag::default(),
                    SoleEdge::default(),
                );
                report.steps.push(record);
                report.steps_completed += 1;
                step_done = Some(record);
            }
            ss_time = 0.0;
            ss_excess = 0.0;
        }
        on_tick(&TickData {
            sensors: &sensors,
            commands: &cmd,
            telemetry: &tel,
            plant: sample,
            fall: plant.fall,
            step_done,
        });
    }
    if plant.fall.is_none() {
        plant.check_capture(true);
    }
    report.fall = plant.fall;
    report.set_tick_times(times);
    Ok(report)
}

/// The record of the single support `p` that just ended: `com` the CoM
/// state `[x, y, vx, vy]` (m, m/s, world) against the phase's nominal end
/// state, `duration_s` its duration, `max_cop_excess_m` its largest
/// reference-CoP excess, `swing_drag` and `support_edge` what the soles did.
pub fn step_record(
    p: &rehab_core::gait::Phase,
    com: &[f64; 4],
    duration_s: f64,
    max_cop_excess_m: f64,
    swing_drag: SwingDrag,
    support_edge: SoleEdge,
) -> StepRecord {
    let nominal = p.terminal.to_array();
    let pos = p.to_world([nominal[0], nominal[1]]);
    let want = [pos[0], pos[1], nominal[2], nominal[3]];
    let err = com
        .iter()
        .zip(want)
        .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
    StepRecord {
        step: p.step,
        support: p.support,
        duration_s,
        end_state_error: err,
        max_cop_excess_m,
        swing_drag,
        support_edge,
    }
}

/// The bounding box of the plant's reachable support, without allocating.
fn support_box(plant: &LipPlant) -> [f64; 4] {
    let boxes = match plant.swing {
        Some(Side::Left) => [plant.foot_polygon(Side::Right); 2],
        Some(Side::Right) => [plant.foot_polygon(Side::Left); 2],
        None => [
            plant.foot_polygon(Side::Left),
            plant.foot_polygon(Side::Right),
        ],
    };
    let [a, b] = boxes;
    [
        a.min[0].min(b.min[0]),
        a.min[1].min(b.min[1]),
        a.max[0].max(b.max[0]),
        a.max[1].max(b.max[1]),
    ]
}

/// The patient's torque on the swing leg at the guide's set point
/// `sigma*` of `tel` (left-leg convention: `q_dot` in it, the torque out).
pub fn patient_torque<const N: usize>(
    patient: &Patient,
    path: &rehab_core::path::Path<N>,
    tel: &Telemetry,
    q_dot: &[f64; 6],
) -> [f64; 6] {
    let at = path.evaluate(tel.sigma);
    let speed = norm(&path.nominal_velocity(at.time_s));
    patient.torque(tel.step, &at.tangent, speed, q_dot)
}

fn norm(v: &[f64; 6]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}
