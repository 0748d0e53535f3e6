//! A whole walk of the seed's controller on the full-body rapier plant:
//! the executive's walk law ([`WalkLaw`]: `Controller::tick` inside the
//! whole-body walk of `rehab_core::walking`) and the plant in lockstep,
//! in-process, with the reduced plant's configuration and report types
//! ([`WalkConfig`], [`WalkReport`], [`TickData`]), so that `rehab walk`,
//! `rehab stability` and their logs and figures take either plant.
//!
//! The plant starts in the nominal gait's staggered stance, and a walk that
//! ends stands [`STAND_AFTER_S`] more. Each tick the
//! plant applies what its server would: the command's PD plus feed-forward
//! within the efforts, plus the patient's torque on the swing leg
//! ([`Patient::torque`], left-leg convention, mirrored for the right leg).
//! A fall is the plant's own criterion ([`FallReason::Body`]: pelvis tilt
//! above 45 deg or pelvis below 0.5 m). The reduced plant's figures of a
//! tick: the true CoM state (m, m/s), the measured CoP (m), the bounding
//! box of the soles in contact (m), each sole's normal force (N). With
//! [`WalkConfig::sensor_noise_seed`] the controller's sensors carry the
//! noise of the settings' `plant.noise` (by default the device's,
//! [`SensorNoise::DEVICE`]); the figures stay the truth.

use std::time::Instant;

use nalgebra::{Isometry3, Point3};
use rehab_control::step_rates::StepRates;
use rehab_control::walk_law::{InjectedRate, WalkLaw, WalkPlan};
use rehab_core::gait::PhaseKind;
use rehab_core::kinematics::{mirror_leg, Model, Side, JOINT_COUNT, LEG_JOINTS};
use rehab_core::walking::WalkGains;
use rehab_hal::device::DEVICE_EFFORT_NM;
use rehab_hal::exec::{ControlLaw, LawStep};
use rehab_hal::msg::{JointCommand, JointState};
use rehab_hal::plant_side::Actuated;
use rehab_hal::NominalGait;

use super::{
    joint_pd, stance_config, FootBox, FullBodyPlant, PlantState, ScheduledPush, SensorNoise,
    ServedPlant,
};
use crate::lip::{
    patient_torque, step_record, FallReason, Patient, PlantSample, SoleEdge, SwingDrag, TickData,
    WalkConfig, WalkReport,
};

/// What the plant server applies for a `Run` PD command on the measured
/// state: `Kp (q* - q) + Kd (q*' - q') + tau_ff`, within the efforts (N m).
pub fn command_torque(command: &JointCommand, measured: &PlantState) -> [f64; JOINT_COUNT] {
    let mut tau = joint_pd(
        &command.kp_nm_rad,
        &command.kd_nm_s_rad,
        &command.position_rad,
        &command.velocity_rad_s,
        measured,
    );
    for (j, t) in tau.iter_mut().enumerate() {
        let e = DEVICE_EFFORT_NM[j];
        *t = (*t + command.feedforward_nm[j]).clamp(-e, e);
    }
    tau
}

/// How long a walk stands after its final transfer to rest (s): the log
/// shows that it stands, not only that it arrived.
pub const STAND_AFTER_S: f64 = 3.0;

/// The walk plan of `cfg` for the walk law.
///
/// # Errors
/// A schedule per step the walk law cannot hold, as text.
fn plan_of(cfg: &WalkConfig) -> Result<WalkPlan, String> {
    Ok(WalkPlan {
        steps: cfg.steps,
        strategy: cfg.strategy,
        rate: match &cfg.patient {
            Patient::Nominal => Some(InjectedRate::NOMINAL),
            Patient::Injected(w) => Some(InjectedRate {
                level: w.level,
                start_s: w.start_s,
                length_s: w.length_s,
                ..InjectedRate::NOMINAL
            }),
            Patient::Steps { rates } => Some(InjectedRate::per_step(
                StepRates::new(rates).map_err(|e| e.to_string())?,
            )),
            Patient::Torque { .. } => None,
        },
        rate_bounds: cfg.controller.rate_bounds,
        reading_filter_s: cfg.controller.reading_filter_s,
        hold_s: STAND_AFTER_S,
        replan_margin_m: cfg.planner.replan_margin_m,
        replan_lateral_margin_m: cfg.planner.replan_lateral_margin_m,
    })
}

/// A swing sole carrying less normal force than this is in the air (N).
const SWING_IN_AIR_N: f64 = 1.0;

/// Bounding box `[min_x, min_y, max_x, max_y]` of the soles in contact
/// (m, world), from the true sole poses `soles` (left, right) and the foot
/// box; the last box when none is.
fn contact_box(
    foot: &FootBox,
    soles: &[Isometry3<f64>; 2],
    state: &PlantState,
    last: [f64; 4],
) -> [f64; 4] {
    let mut b = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    for side in [Side::Left, Side::Right] {
        if !state.feet[side.index()].in_contact {
            continue;
        }
        let sole = soles[side.index()];
        for (x, y) in [
            (foot.x_min_m, -foot.half_width_m),
            (foot.x_min_m, foot.half_width_m),
            (foot.x_max_m, -foot.half_width_m),
            (foot.x_max_m, foot.half_width_m),
        ] {
            let p = sole.transform_point(&Point3::new(x, y, 0.0));
            b = [b[0].min(p.x), b[1].min(p.y), b[2].max(p.x), b[3].max(p.y)];
        }
    }
    if b[0].is_finite() {
        b
    } else {
        last
    }
}

/// Runs the walk of `cfg` on `model` with the nominal `gait`; see the module
/// docs. `cfg.gait` and `cfg.controller` are not used (the gait's figures
/// and the walk law's parameters are), and a reachable-CoP loss is refused:
/// the full body's feet are its own.
///
/// # Errors
/// A refused configuration or a plant that cannot be built, as text.
pub fn run_full_body_walk_with(
    cfg: &WalkConfig,
    model: &Model,
    gait: &NominalGait,
    on_tick: &mut dyn FnMut(&TickData<'_>),
) -> Result<WalkReport, String> {
    run_full_body_walk_with_gains(cfg, model, gait, WalkGains::default(), on_tick)
}

/// [`run_full_body_walk_with`] with the whole-body walk's `gains`.
///
/// # Errors
/// As [`run_full_body_walk_with`], and refused gains.
pub fn run_full_body_walk_with_gains(
    cfg: &WalkConfig,
    model: &Model,
    gait: &NominalGait,
    gains: WalkGains,
    on_tick: &mut dyn FnMut(&TickData<'_>),
) -> Result<WalkReport, String> {
    if cfg.reachable_loss_m != 0.0 {
        return Err("the full-body plant takes no reachable-CoP loss".into());
    }
    let mut law = WalkLaw::new(model, gait, plan_of(cfg)?, gains).map_err(|e| e.to_string())?;
    let mut plant_config = stance_config(law.stance());
    plant_config.solver_iterations = cfg.plant.solver_iterations as usize;
    if let Some(seed) = cfg.sensor_noise_seed {
        plant_config.noise = SensorNoise::of(&cfg.plant.noise);
        plant_config.noise_seed = seed;
    }
    let plant = FullBodyPlant::new(model, &plant_config).map_err(|e| e.to_string())?;
    let dt = plant.config().dt_s;
    let pushes = cfg
        .pushes
        .iter()
        .map(|p| ScheduledPush {
            at_step: (p.at_s / dt).round() as u64,
            force_n: p.force_n,
            duration_s: p.duration_s,
        })
        .collect();
    let mut served = ServedPlant::new(plant, pushes);
    let mut state = JointState::default();
    let mut command = JointCommand::default();
    let mut report = WalkReport::empty(cfg.steps);
    let limit = 4.0 * law.walk().controller().schedule().duration() + 10.0;
    let mut times = Vec::with_capacity((limit / dt) as usize + 2);
    let (mut ss_time, mut ss_excess) = (0.0_f64, 0.0_f64);
    let mut ss_drag = SwingDrag::default();
    let mut ss_edge = SoleEdge::default();
    let mut support_box = [0.0; 4];
    let mut in_single_before = false;
    let mut phase_before = None;
    let mut k: u64 = 0;
    loop {
        served.measure(&mut state);
        state.sequence = k + 1;
        if k == 0 {
            law.start(&state);
            if let Some(e) = law.start_error() {
                return Err(format!("walk start: {e}"));
            }
        }
        // The phase this tick runs in: a single support that ends at this
        // tick is compared with its own nominal end state below.
        let phase = law.walk().controller().current_phase().copied();
        let t0 = Instant::now();
        let step = law.step(&state, &mut command);
        times.push(t0.elapsed().as_nanos() as u64);
        let measured = served.plant().state();
        let mut tau = [0.0; JOINT_COUNT];
        let walk = law.walk();
        let tel = *walk.controller().telemetry();
        let commands = *walk.commands();
        if let Some(side) = commands.swing {
            let o = side.first_joint();
            let qd: [f64; LEG_JOINTS] =
                std::array::from_fn(|j| measured.joint_velocities_rad_s[o + j]);
            let right = side == Side::Right;
            let qd = if right { mirror_leg(&qd) } else { qd };
            let p = patient_torque(&cfg.patient, walk.controller().path(), &tel, &qd);
            let p = if right { mirror_leg(&p) } else { p };
            for (j, pj) in p.iter().enumerate() {
                tau[o + j] += pj;
            }
        }
        let drive = command_torque(&command, &measured);
        for (j, t) in tau.iter_mut().enumerate() {
            let e = DEVICE_EFFORT_NM[j];
            *t = (*t + drive[j]).clamp(-e, e);
        }
        report.count_tick(&tel);
        let sensors = *walk.sensors();
        served.step(&tau);
        k += 1;
        let truth = served.plant().true_state().clone();
        // The true soles, read once a tick: the support box and the edge.
        let soles = served.plant().sole_poses();
        let foot = served.plant().config().foot;
        support_box = contact_box(&foot, &soles, &truth, support_box);
        let cop = truth.cop_world_m().map_or([f64::NAN; 2], |c| [c[0], c[1]]);
        let sample = PlantSample {
            com: [
                truth.com_position_m[0],
                truth.com_position_m[1],
                truth.com_velocity_m_s[0],
                truth.com_velocity_m_s[1],
            ],
            cop,
            support_box,
            foot_force_n: [
                truth.feet[Side::Left.index()].normal_force_n,
                truth.feet[Side::Right.index()].normal_force_n,
            ],
        };
        if cfg.record {
            report.telemetry.push((tel, sample));
        }
        let in_single = tel.phase == Some(PhaseKind::Single);
        if in_single {
            ss_time += dt;
            ss_excess = ss_excess.max(tel.reference_cop_excess_m);
            if let Some(side) = commands.swing {
                let fraction = tel.sigma / tel.path_length;
                let swing_force = truth.feet[side.index()].normal_force_n;
                ss_drag.observe(fraction, swing_force, dt);
                // The measured CoP in the support sole's true frame.
                let sole = soles[side.other().index()];
                let p = sole.inverse_transform_point(&Point3::new(cop[0], cop[1], 0.0));
                let margin = foot.edge_margin_m(p.x, p.y);
                ss_edge.observe(margin, swing_force < SWING_IN_AIR_N, dt);
            }
        }
        // End of a single support: the true CoM state against the nominal
        // end state of the phase that ended.
        let mut step_done = None;
        if in_single_before && !in_single {
            if let Some(p) = phase_before {
                let record = step_record(&p, &sample.com, ss_time, ss_excess, ss_drag, ss_edge);
                report.steps.push(record);
                report.steps_completed += 1;
                step_done = Some(record);
            }
            ss_time = 0.0;
            ss_excess = 0.0;
            ss_drag = SwingDrag::default();
            ss_edge = SoleEdge::default();
        }
        in_single_before = in_single;
        if in_single {
            phase_before = phase;
        }
        if truth.fallen {
            report.fall = Some(FallReason::Body);
        }
        on_tick(&TickData {
            sensors: &sensors,
            commands: &commands,
            telemetry: &tel,
            plant: sample,
            fall: report.fall,
            step_done,
        });
        if report.fall.is_some() || step == LawStep::Finished || truth.time_s >= limit {
            break;
        }
    }
    report.landing_errors_m = law
        .landings()
        .iter()
        .map(|l| {
            [
                l.landed_m[0] - l.footstep_m[0],
                l.landed_m[1] - l.footstep_m[1],
            ]
        })
        .collect();
    report.set_tick_times(times);
    Ok(report)
}

/// [`run_full_body_walk_with`] without an observer.
///
/// # Errors
/// See [`run_full_body_walk_with`].
pub fn run_full_body_walk(
    cfg: &WalkConfig,
    model: &Model,
    gait: &NominalGait,
) -> Result<WalkReport, String> {
    run_full_body_walk_with(cfg, model, gait, &mut |_| {})
}
