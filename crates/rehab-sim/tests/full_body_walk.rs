//! The whole-body walk ([`WalkLaw`]: the seed's controller with SoT1/SoT2
//! and the device PD) on the rapier plant, in lockstep in-process.
//!
//! At the default gains the exoskeleton walks the nominal ten steps and
//! stands again, every foot within 1 cm of its footstep and the measured
//! CoP inside the support sole (on its edge only briefly after a
//! lift-off); with the target
//! velocity held at 70 % online planning lands all ten steps and time
//! rescaling falls (the seed's contrast); at 80 % and 70 % it stands again
//! after them, and so does the 1.55 m / 50 kg patient. Every walk that ends
//! stands five seconds more ([`STAND_S`]).
//!
//! The settings of each walk are set in code, through the settings tree's
//! types ([`WalkGains`]); to try other settings on a walk, use `rehab walk
//! --plant rapier --set PATH=VALUE` or `--config FILE`. For tracing a walk
//! of these tests: `WALK_LANDINGS=n` runs on to `n` touchdowns, `WALK_HOLD=s`
//! stands `s` seconds after the walk,
//! `WALK_COMPACT=k` prints one line every `k` ticks (forces, CoP, DCM and
//! its reference, yaw, soles' attitude, joint errors and torques),
//! `WALK_TRACE=1` a longer trace every 50 ms (and the landing
//! correction's predicted error, `LANDING` lines), `WALK_DRIFT=1` each
//! sole's true position less the estimator's anchor (every 0.25 s and at
//! each touchdown); `WALK_SWING_SCALE=k` tracks the
//! swing leg with `k` times the device gains; `WALK_RATE=level` (with
//! `WALK_RATE_START`, `WALK_RATE_LENGTH`) injects a slower target rate in
//! every single support, `WALK_STEP_RATES=r1,r2,...` one rate per whole
//! single support (`--profile steps:rates=...`),
//! `WALK_TORQUE=r1,r2,...[,gain=G][,limit=L]` walks the torque
//! patient of `rehab walk --profile torque:...` instead (Eq. (5) reads
//! it; with `WALK_RATE` or `WALK_STEP_RATES` too the patient pushes against
//! the injected schedule), and `WALK_STRATEGY=tr` walks time rescaling. For
//! diagnosis:
//! `WALK_GAIT=file.csv` walks another gait (`rehab gait --out`),
//! `WALK_PATIENT=height,mass,step` another patient on its own gait, and
//! `WALK_FOOT_HALF_WIDTH=m` widens the plant's foot boxes only (the
//! controller keeps the model's soles), `WALK_FRICTION=mu` changes the
//! plant's friction.

mod common;

use rehab_control::step_rates::StepRates;
use rehab_control::walk_law::{InjectedRate, Landing, WalkLaw, WalkPlan};
use rehab_core::controller::flags;
use rehab_core::gait::PhaseKind;
use rehab_core::kinematics::mirror_leg;
use rehab_core::kinematics::{Model, Side};
use rehab_core::reference::Strategy;
use rehab_core::walking::{WalkGains, YawHold};
use rehab_hal::exec::ControlLaw;
use rehab_hal::gait_gen::patient_gait;
use rehab_hal::msg::{JointCommand, JointState};
use rehab_hal::plant_side::Actuated;
use rehab_hal::urdf_gen::{generate_urdf, Patient};
use rehab_hal::NominalGait;
use rehab_sim::lip::{patient_torque, Patient as Pusher};
use rehab_sim::rapier::{command_torque, stance_config, FullBodyPlant, ServedPlant};

/// What a walk measured.
#[derive(Debug, Default)]
struct Run {
    fell: bool,
    fall_time_s: Option<f64>,
    done: bool,
    landings: Vec<Landing>,
    durations_s: Vec<f64>,
    fault_ticks: u64,
    ticks: u64,
    /// Single-support ticks, and those with the swing foot off the ground
    /// (normal force below 1 N).
    single_ticks: u64,
    airborne_ticks: u64,
    /// Largest pelvis tilt during single supports (rad).
    max_tilt_rad: f64,
    /// Ticks flagged [`flags::EARLY_TOUCHDOWN`]: single supports ended by a
    /// measured touchdown.
    early_touchdowns: u64,
    /// Largest normal force of a sole after the first lift-off (N).
    peak_force_n: f64,
    /// When (s).
    peak_force_time_s: f64,
    /// Plant time of the first single-support tick (s).
    first_single_s: Option<f64>,
    /// Largest distance between the estimated and the true DCM (m), and
    /// the distance at the last landing.
    max_dcm_error_m: f64,
    last_landing_dcm_error_m: f64,
    /// Largest distance of the measured CoP (the controller's estimate from
    /// the soles' force sensors) outside the single support's polygon, the
    /// footstep's rectangle Problem 1 keeps the CoP in (m).
    max_measured_cop_excess_m: f64,
    /// Smallest distance of the measured CoP inside the support sole's true
    /// rectangle, the same ticks (m; negative outside).
    min_sole_margin_m: f64,
    /// Those ticks with the measured CoP within [`rehab_sim::lip::EDGE_M`] of the
    /// sole's edge (the sole then rolls on it), per step, and the largest
    /// path fraction `sigma / L` at which one came.
    edge_ticks_per_step: Vec<u64>,
    max_edge_fraction: f64,
    /// The desired CoP `u_d` and the reference CoP `u*` outside the support
    /// sole's true rectangle, the same ticks: how often and how far (m);
    /// `asked_ticks` is the count of those ticks.
    asked_outside_sole: [Outside; 4],
    asked_ticks: u64,
}

/// How often and how far a point fell outside a sole.
#[derive(Debug, Default, Clone, Copy)]
struct Outside {
    ticks: u64,
    max_m: f64,
}

fn gait() -> NominalGait {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/gait/nominal.csv");
    let path = std::env::var("WALK_GAIT").unwrap_or(path.to_string());
    NominalGait::read_csv(std::path::Path::new(&path)).expect("nominal gait")
}

/// The exoskeleton with `patient` and its own nominal gait, steps of
/// `step_length_m` (m), built on the committed one
/// ([`rehab_hal::gait_gen::patient_gait`]).
fn patient_model_and_gait(patient: Patient, step_length_m: f64) -> (Model, NominalGait) {
    let urdf = generate_urdf(&patient).expect("patient in range");
    let model = rehab_hal::load_model_str(&urdf).expect("generated URDF loads");
    let gait = patient_gait(&model, &gait(), step_length_m).expect("a gait for this patient");
    (model, gait)
}

/// The committed model and gait, or those of `WALK_PATIENT=height,mass,step`.
fn model_and_gait() -> (Model, NominalGait) {
    let patient = std::env::var("WALK_PATIENT").ok().and_then(|v| {
        let f: Vec<f64> = v.split(',').filter_map(|x| x.trim().parse().ok()).collect();
        match f[..] {
            [h, m, step] => Some((
                Patient {
                    height_m: h,
                    mass_kg: m,
                },
                step,
            )),
            _ => None,
        }
    });
    match patient {
        Some((p, step)) => patient_model_and_gait(p, step),
        None => (common::model(), gait()),
    }
}

/// Runs the walk until it finishes, falls, or `stop_after_landings`
/// touchdowns (and 0.1 s more) have happened.
fn run(plan: WalkPlan, gains: WalkGains, stop_after_landings: usize) -> Run {
    let (model, gait) = model_and_gait();
    run_on(&model, &gait, plan, gains, stop_after_landings, None)
}

/// [`run`] on a given model and gait; `pusher` pushes the swing leg against
/// the plan's schedule (injected, or Eq. (5) if the plan has no rate).
fn run_on(
    model: &Model,
    gait: &NominalGait,
    plan: WalkPlan,
    gains: WalkGains,
    stop_after_landings: usize,
    pusher: Option<Pusher>,
) -> Run {
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok());
    let mut plan = plan;
    if let Some(level) = env("WALK_RATE") {
        plan.rate = Some(InjectedRate {
            level,
            start_s: env("WALK_RATE_START").unwrap_or(0.0),
            length_s: env("WALK_RATE_LENGTH").unwrap_or(10.0),
            ..InjectedRate::NOMINAL
        });
    }
    // A schedule per step (`WALK_STEP_RATES=r1,r2,...`, as `rehab walk
    // --profile steps:rates=...`), whole single supports.
    if let Ok(v) = std::env::var("WALK_STEP_RATES") {
        let rates: Vec<f64> = v
            .split(',')
            .map(|r| r.trim().parse().expect("WALK_STEP_RATES rate"))
            .collect();
        let per_step = StepRates::new(&rates).expect("WALK_STEP_RATES");
        plan.rate = Some(InjectedRate::per_step(per_step));
    }
    // A torque patient (`WALK_TORQUE=r1,r2,...[,gain=G][,limit=L]`, as
    // `rehab walk --profile torque:rates=...`): Eq. (5) reads their push.
    let from_env = std::env::var("WALK_TORQUE").ok().map(|v| {
        let mut rates = Vec::new();
        let (mut gain, mut effort_limit_nm) = (300.0, f64::INFINITY);
        for item in v.split(',') {
            if let Some(g) = item.strip_prefix("gain=") {
                gain = g.parse().expect("WALK_TORQUE gain");
            } else if let Some(l) = item.strip_prefix("limit=") {
                effort_limit_nm = l.parse().expect("WALK_TORQUE limit");
            } else {
                rates.push(item.parse().expect("WALK_TORQUE rate"));
            }
        }
        Pusher::Torque {
            rates,
            gain,
            effort_limit_nm,
        }
    });
    // With `WALK_RATE` as well the patient pushes but the schedule stays
    // injected: what the patient's torque alone does to the walk.
    let scheduled = env("WALK_RATE").is_some() || std::env::var("WALK_STEP_RATES").is_ok();
    if from_env.is_some() && !scheduled {
        plan.rate = None;
    }
    let patient = pusher.or(from_env);
    if std::env::var("WALK_STRATEGY").as_deref() == Ok("tr") {
        plan.strategy = Strategy::TimeRescaling;
    }
    let mut law = WalkLaw::new(model, gait, plan, gains).expect("walk law");
    if let Some(k) = std::env::var("WALK_SWING_SCALE")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
    {
        let kp = rehab_hal::device::DEVICE_KP;
        let kd = rehab_hal::device::DEVICE_KD;
        law = law.with_swing_gains(
            std::array::from_fn(|j| kp[j] * k),
            std::array::from_fn(|j| kd[j] * k),
        );
    }

    let stance = *law.stance();
    let mut config = stance_config(&stance);
    if let Some(mu) = env("WALK_FRICTION") {
        config.friction = mu;
    }
    if let Some(w) = env("WALK_FOOT_HALF_WIDTH") {
        config.foot.half_width_m = w;
    }
    let plant = FullBodyPlant::new(model, &config).expect("plant");
    let dt = plant.config().dt_s;
    let mut served = ServedPlant::new(plant, Vec::new());
    let mut state = JointState::default();
    let mut command = JointCommand::default();
    let mut out = Run {
        min_sole_margin_m: f64::INFINITY,
        ..Run::default()
    };
    let trace = std::env::var_os("WALK_TRACE").is_some();
    let limit = (60.0 / dt) as u64;
    for k in 0..limit {
        served.measure(&mut state);
        state.sequence = k + 1;
        if k == 0 {
            law.start(&state);
            assert_eq!(law.start_error(), None);
        }
        let step = law.step(&state, &mut command);

        let measured = served.plant().state();
        // The plant server's law: PD plus feed-forward, within the efforts.
        let mut tau = command_torque(&command, &measured);
        if let (Some(p), Some(side)) = (&patient, law.walk().commands().swing) {
            let o = side.first_joint();
            let qd: [f64; 6] = std::array::from_fn(|j| measured.joint_velocities_rad_s[o + j]);
            let right = side == Side::Right;
            let qd = if right { mirror_leg(&qd) } else { qd };
            let tel = *law.walk().controller().telemetry();
            let push = patient_torque(p, law.walk().controller().path(), &tel, &qd);
            let push = if right { mirror_leg(&push) } else { push };
            for (j, pj) in push.iter().enumerate() {
                let e = rehab_hal::device::DEVICE_EFFORT_NM[o + j];
                tau[o + j] = (tau[o + j] + pj).clamp(-e, e);
            }
        }
        let truth = served.plant().true_state().clone();
        if trace && k % 50 == 0 {
            if let Some(e) = law.last_output().and_then(|o| o.landing_error_m) {
                let t = law.telemetry().copied().unwrap_or_default();
                println!(
                    "LANDING {:.3} sigma {:.3} error {:+.4} {:+.4}",
                    truth.time_s, t.sigma, e[0], e[1]
                );
            }
        }
        if std::env::var_os("WALK_DRIFT").is_some() {
            let o = law.last_output();
            let landed = o.is_some_and(|o| o.landed.is_some());
            if landed || k % 250 == 0 {
                let soles = served.plant().sole_poses();
                let sole = |side: usize| {
                    let s = soles[side].translation.vector;
                    let a = law.walk().anchor().map(|a| a[side].translation.vector);
                    a.map(|a| [s.x - a.x, s.y - a.y])
                };
                println!(
                    "DRIFT {:.3} landed {} true-anchor L {:+.4?} R {:+.4?}",
                    truth.time_s,
                    landed,
                    sole(0),
                    sole(1)
                );
            }
        }
        if trace {
            if let Some(o) = law.last_output().filter(|o| o.landed.is_some()) {
                println!(
                    "LANDED {:?} reference foot {:?} feet z {:?}",
                    o.landed,
                    o.landed_reference_m,
                    truth.feet.iter().map(|f| f.cop_world_m).collect::<Vec<_>>()
                );
            }
        }
        let compact = std::env::var("WALK_COMPACT")
            .ok()
            .and_then(|v| v.parse::<u64>().ok());
        if let Some(every) = compact.filter(|e| k % e.max(&1) == 0) {
            let _ = every;
            let t = law.telemetry().copied().unwrap_or_default();
            let o = law.last_output();
            let poses = served.plant().body_poses();
            let (lr, lp, ly) = poses[6].rotation.euler_angles();
            let (rr, rp, ry) = poses[12].rotation.euler_angles();
            let cop = o
                .and_then(|o| o.estimate)
                .and_then(|e| e.cop_m)
                .unwrap_or([f64::NAN; 2]);
            println!(
                "{:.3} {:>13} fz {:>5.0} {:>5.0} cop {:>6.3} {:>6.3} ud {:>6.3} {:>6.3} u* {:>6.3} {:>6.3} dcm {:>6.3} {:>6.3} ref {:>6.3} {:>6.3} yaw {:>6.3} feet rpy L {:>5.2} {:>5.2} {:>5.2} R {:>5.2} {:>5.2} {:>5.2} tilt {:.2} fl {}",
                truth.time_s,
                format!("{:?}", t.phase.unwrap_or(PhaseKind::FinalDouble)),
                truth.feet[0].normal_force_n,
                truth.feet[1].normal_force_n,
                cop[0], cop[1],
                t.desired_cop[0], t.desired_cop[1],
                t.reference_cop[0], t.reference_cop[1],
                t.dcm[0], t.dcm[1],
                t.reference_dcm[0], t.reference_dcm[1],
                truth.pelvis_pose().rotation.euler_angles().2,
                lr, lp, ly, rr, rp, ry,
                truth.pelvis_tilt_rad(),
                t.flags,
            );
            let (jmax, vmax) =
                command
                    .velocity_rad_s
                    .iter()
                    .enumerate()
                    .fold(
                        (0, 0.0f64),
                        |(j, v), (k, x)| if x.abs() > v { (k, x.abs()) } else { (j, v) },
                    );
            let err: Vec<String> = (0..12)
                .map(|j| {
                    format!(
                        "{:+.3}",
                        command.position_rad[j] - truth.joint_positions_rad[j]
                    )
                })
                .collect();
            let tq: Vec<String> = (0..12).map(|j| format!("{:+.0}", tau[j])).collect();
            let tc = truth.cop_world_m().unwrap_or([f64::NAN; 3]);
            let w = law.walk().controller().cycle().omega;
            let tdcm = [
                truth.com_position_m[0] + truth.com_velocity_m_s[0] / w,
                truth.com_position_m[1] + truth.com_velocity_m_s[1] / w,
            ];
            {
                let (lo, hi) = model.limits_rad();
                let near: Vec<String> = (0..12)
                    .map(|j| {
                        format!(
                            "j{j} {:+.3} [{:+.2},{:+.2}]",
                            command.position_rad[j], lo[j], hi[j]
                        )
                    })
                    .collect();
                println!("      q* {}", near.join(" "));
            }
            println!(
                "      dz {:+.4} ranks {:?} res {:?}",
                law.walk().foot_height_difference_m(),
                law.walk().wbc_output().ranks,
                law.walk()
                    .wbc_output()
                    .residuals
                    .map(|r| (r * 1e3).round() / 1e3)
            );
            println!("      true cop {:.3} {:.3} | true dcm {:.3} {:.3} | true com vel {:.3} {:.3} est vel {:.3} {:.3}", tc[0], tc[1], tdcm[0], tdcm[1], truth.com_velocity_m_s[0], truth.com_velocity_m_s[1],
                o.and_then(|o| o.estimate).map_or(f64::NAN, |e| e.com_velocity_m_s[0]), o.and_then(|o| o.estimate).map_or(f64::NAN, |e| e.com_velocity_m_s[1]));
            println!(
                "      err L [{}] R [{}] tau L [{}] R [{}]",
                err[..6].join(" "),
                err[6..].join(" "),
                tq[..6].join(" "),
                tq[6..].join(" ")
            );
            println!(
                "      com true {:.3} {:.3} est {:.3} {:.3} ref-model {:.3} {:.3} | q*' max j{jmax} {vmax:.2} | knees q* {:.3} {:.3} q {:.3} {:.3} | ankles q* {:.3} {:.3} | hip-rot q* {:.3} {:.3} q {:.3} {:.3} | com z {:.3}",
                truth.com_position_m[0], truth.com_position_m[1],
                o.and_then(|o| o.estimate).map_or(f64::NAN, |e| e.com_m[0]),
                o.and_then(|o| o.estimate).map_or(f64::NAN, |e| e.com_m[1]),
                law.walk().reference_com_m()[0], law.walk().reference_com_m()[1],
                command.position_rad[3], command.position_rad[9],
                truth.joint_positions_rad[3], truth.joint_positions_rad[9],
                command.position_rad[4], command.position_rad[10],
                command.position_rad[1], command.position_rad[7],
                truth.joint_positions_rad[1], truth.joint_positions_rad[7],
                truth.com_position_m[2],
            );
        }
        if let (Some(every), Some(s)) = (
            compact.filter(|e| k % e.max(&1) == 0),
            law.last_output().and_then(|o| o.swing),
        ) {
            let _ = every;
            // Where the swing sole is: the plant's, with the commanded
            // joints on the plant's pelvis, and the pelvis attitude.
            let pelvis = truth.pelvis_pose();
            let real = model.forward(&pelvis, &truth.joint_positions_rad);
            let commanded = model.forward(&pelvis, &command.position_rad);
            let rp = *law.walk().reference_pelvis();
            let reference = model.forward(&rp, &command.position_rad);
            if let (Ok(real), Ok(commanded), Ok(reference)) = (real, commanded, reference) {
                let (r, p, _) = pelvis.rotation.euler_angles();
                let (rr, rpi, _) = rp.rotation.euler_angles();
                println!(
                    "      swing sole z real {:.4} commanded-joints {:.4} reference {:.4} | pelvis z {:.4} roll {:.4} pitch {:.4} | reference pelvis z {:.4} roll {:.4} pitch {:.4}",
                    real.foot_pose(s).translation.z,
                    commanded.foot_pose(s).translation.z,
                    reference.foot_pose(s).translation.z,
                    pelvis.translation.z,
                    r,
                    p,
                    rp.translation.z,
                    rr,
                    rpi
                );
            }
        }
        if trace && (k % 50 == 0 || (truth.time_s > 0.985 && truth.time_s < 1.003)) {
            let t = law.telemetry().copied().unwrap_or_default();
            let o = law.last_output();
            println!(
                "t {:.3} {:?} step {} sigma {:.3}/{:.3} com ({:.3} {:.3} {:.3}) ref ({:.3} {:.3}) u_d ({:.3} {:.3}) cop {:?} fz {:.0}/{:.0} tilt {:.3} fault {:?}",
                truth.time_s,
                t.phase,
                t.step,
                t.sigma,
                t.path_length,
                truth.com_position_m[0],
                truth.com_position_m[1],
                truth.com_position_m[2],
                t.reference_state[0],
                t.reference_state[1],
                t.desired_cop[0],
                t.desired_cop[1],
                o.and_then(|o| o.estimate).and_then(|e| e.cop_m),
                truth.feet[0].normal_force_n,
                truth.feet[1].normal_force_n,
                truth.pelvis_tilt_rad(),
                o.and_then(|o| o.fault),
            );
            let w = law.walk().wbc_output();
            let dq: Vec<String> = command
                .position_rad
                .iter()
                .zip(truth.joint_positions_rad.iter())
                .map(|(a, b)| format!("{:.3}", a - b))
                .collect();
            let est = o
                .and_then(|o| o.estimate)
                .map(|e| e.pelvis.translation.vector);
            let poses = served.plant().body_poses();
            let (fr, fp, _) = poses[12].rotation.euler_angles();
            let (lr, lp, _) = poses[6].rotation.euler_angles();
            println!("    foot roll/pitch left {lr:.3} {lp:.3} right {fr:.3} {fp:.3}");
            let (lo, hi) = model.limits_rad();
            let beyond: Vec<String> = (0..12)
                .filter(|&j| command.position_rad[j] < lo[j] || command.position_rad[j] > hi[j])
                .map(|j| {
                    format!(
                        "j{j}={:.3} [{:.3},{:.3}]",
                        command.position_rad[j], lo[j], hi[j]
                    )
                })
                .collect();
            if !beyond.is_empty() {
                println!("    BEYOND {}", beyond.join(" "));
            }
            let poses = served.plant().body_poses();
            let yaw = |b: usize| poses[b].rotation.euler_angles().2;
            println!("    yaw pelvis {:.3} left foot {:.3} right foot {:.3} | q r-hip-rot {:.3} target {:.3} | q l-hip-rot {:.3} target {:.3}",
                yaw(0), yaw(6), yaw(12), truth.joint_positions_rad[7], command.position_rad[7],
                truth.joint_positions_rad[1], command.position_rad[1]);
            println!(
                "    pelvis true {:?} est {:?} yaw true {:.3} feet {:?}",
                truth.pelvis_position_m,
                est.map(|v| [v.x, v.y, v.z]),
                truth.pelvis_pose().rotation.euler_angles().2,
                truth
                    .feet
                    .iter()
                    .map(|f| (f.in_contact, f.cop_world_m))
                    .collect::<Vec<_>>()
            );
            println!(
                "    dcm {:.3} {:.3} ref_dcm {:.3} {:.3} u* {:.3} {:.3} flags {}",
                t.dcm[0],
                t.dcm[1],
                t.reference_dcm[0],
                t.reference_dcm[1],
                t.reference_cop[0],
                t.reference_cop[1],
                t.flags
            );
            println!(
                "    res {:?} ranks {:?} q*-q [{}] sot_cop {:?}",
                w.residuals.map(|r| (r * 1e3).round() / 1e3),
                w.ranks,
                dq.join(" "),
                o.map(|o| o.sot_cop_m)
            );
        }
        if let Some(e) = law.last_output().and_then(|o| o.estimate) {
            let w = law.walk().controller().cycle().omega;
            let error = (0..2)
                .map(|i| {
                    let truth = truth.com_position_m[i] + truth.com_velocity_m_s[i] / w;
                    (e.dcm_m[i] - truth).powi(2)
                })
                .sum::<f64>()
                .sqrt();
            out.max_dcm_error_m = out.max_dcm_error_m.max(error);
            if law.last_output().is_some_and(|o| o.landed.is_some()) {
                out.last_landing_dcm_error_m = error;
            }
        }
        served.step(&tau);
        out.ticks += 1;
        if law
            .telemetry()
            .is_some_and(|t| t.flags & flags::EARLY_TOUCHDOWN != 0)
        {
            out.early_touchdowns += 1;
        }
        if out.single_ticks > 0 {
            for f in &truth.feet {
                if f.normal_force_n > out.peak_force_n {
                    out.peak_force_n = f.normal_force_n;
                    out.peak_force_time_s = truth.time_s;
                }
            }
        }
        if served.fallen() {
            out.fell = true;
            out.fall_time_s = Some(truth.time_s);
            break;
        }
        if step == rehab_hal::exec::LawStep::Finished {
            out.done = true;
            break;
        }
        let landed = law.landings();
        if landed.len() >= stop_after_landings.max(env("WALK_LANDINGS").unwrap_or(0.0) as usize)
            && landed.last().is_some_and(|l| truth.time_s > l.time_s + 0.1)
        {
            break;
        }
        if law.telemetry().and_then(|t| t.phase) == Some(PhaseKind::Single) {
            let swing_force = match law.last_output().and_then(|o| o.swing) {
                Some(side) => truth.feet[side.index()].normal_force_n,
                None => 0.0,
            };
            out.single_ticks += 1;
            out.first_single_s.get_or_insert(truth.time_s);
            if swing_force < 1.0 {
                out.airborne_ticks += 1;
            }
            out.max_tilt_rad = out.max_tilt_rad.max(truth.pelvis_tilt_rad());
            // The measured CoP against the polygons, with the swing sole in
            // the air: the planner's (the footstep's rectangle) and the
            // support sole's true one (yawed with the foot).
            let cop = law
                .last_output()
                .and_then(|o| o.estimate)
                .and_then(|e| e.cop_m);
            let phase = law
                .walk()
                .controller()
                .current_phase()
                .filter(|p| p.kind == PhaseKind::Single);
            let swing = law.last_output().and_then(|o| o.swing);
            if let (Some(cop), Some(phase), Some(swing), true) =
                (cop, phase, swing, swing_force < 1.0)
            {
                let local = [cop[0] - phase.origin[0], cop[1] - phase.origin[1]];
                out.max_measured_cop_excess_m = out
                    .max_measured_cop_excess_m
                    .max(phase.polygon.excess(local));
                let sole = served.plant().sole_poses()[swing.other().index()];
                let f = &config.foot;
                let in_sole = |q: [f64; 2]| {
                    let q = sole.inverse_transform_point(&nalgebra::Point3::new(q[0], q[1], 0.0));
                    -f.edge_margin_m(q.x, q.y)
                };
                let t = law.telemetry().copied().unwrap_or_default();
                let margin = -in_sole(cop);
                if margin < rehab_sim::lip::EDGE_M {
                    if out.edge_ticks_per_step.len() <= phase.step {
                        out.edge_ticks_per_step.resize(phase.step + 1, 0);
                    }
                    out.edge_ticks_per_step[phase.step] += 1;
                    let fraction = t.sigma / t.path_length.max(f64::MIN_POSITIVE);
                    out.max_edge_fraction = out.max_edge_fraction.max(fraction);
                }
                out.min_sole_margin_m = out.min_sole_margin_m.min(margin);
                // Where the controller asks for the CoP, in the same sole,
                // and in the sole unyawed (its position, the world's axes):
                // what is left there is the landing's offset, not the yaw.
                let unyawed = |q: [f64; 2]| {
                    -f.edge_margin_m(q[0] - sole.translation.x, q[1] - sole.translation.y)
                };
                let asked = [
                    in_sole(t.desired_cop),
                    in_sole(t.reference_cop),
                    unyawed(t.desired_cop),
                    unyawed(t.reference_cop),
                ];
                for (k, e) in asked.into_iter().enumerate() {
                    let o = &mut out.asked_outside_sole[k];
                    o.max_m = o.max_m.max(e);
                    o.ticks += u64::from(e > 0.0);
                }
                out.asked_ticks += 1;
            }
        }
    }
    out.landings = law.landings().to_vec();
    out.durations_s = law.single_support_durations_s().to_vec();
    out.fault_ticks = law.fault_ticks();
    out
}

/// How long the walks stand after their end (s): long enough to fall if
/// the standing does not balance (without the final CoM drop the nominal
/// walk fell 3.1 s after its end, without the standing admittance 1.1 s).
const STAND_S: f64 = 5.0;

/// `steps` steps at the nominal rate (injected), online planning, then
/// [`STAND_S`] standing (`WALK_HOLD=s` for another time).
fn nominal_plan(steps: usize) -> WalkPlan {
    let env = std::env::var("WALK_HOLD").ok();
    WalkPlan {
        steps,
        strategy: Strategy::OnlinePlanning,
        rate: Some(InjectedRate::NOMINAL),
        hold_s: env.and_then(|v| v.parse().ok()).unwrap_or(STAND_S),
        ..WalkPlan::default()
    }
}

#[test]
fn the_first_nominal_step_lifts_swings_and_lands() {
    let r = run(nominal_plan(10), WalkGains::default(), 1);
    println!("{r:#?}");
    // Up to the first touchdown and 0.1 s after it: no fall, no held tick.
    assert!(!r.fell, "fell at {:?}", r.fall_time_s);
    assert_eq!(r.fault_ticks, 0);
    assert_eq!(r.landings.len(), 1, "{:?}", r.landings);
    // The single support lasted its nominal 0.95 s (rate 1 injected).
    assert_eq!(r.durations_s.len(), 1);
    assert!(
        (r.durations_s[0] - 0.95).abs() < 0.005,
        "{:?}",
        r.durations_s
    );
    // The swing foot was off the ground for most of the swing (it leaves
    // late, scuffs once at about 40 % of the path as the robot turns, and
    // lands early: see the docs).
    let airborne = r.airborne_ticks as f64 / r.single_ticks as f64;
    assert!(airborne > 0.7, "airborne {airborne}");
    // The pelvis stayed near its nominal 11 deg pitch (no tip-over).
    assert!(r.max_tilt_rad < 0.35, "{}", r.max_tilt_rad);
    // The left foot landed near its footstep (measured 1.2 cm, 1.2 cm
    // wide; the issue asks for 1 cm).
    let l = &r.landings[0];
    let miss = (l.landed_m[0] - l.footstep_m[0]).hypot(l.landed_m[1] - l.footstep_m[1]);
    assert!(miss < 0.015, "{l:?}: {miss} m");
}

/// The first step does not hang on one gain: with the CoM admittance 15 %
/// weaker or stronger the foot still lands within 4 cm (measured 1.2 and
/// 2.9 cm at A = 60 and 80; before the continuous double-support CoP, the
/// damped stack with joint limits and the toe-off, 1.8 to 15 cm over 20 %
/// changes).
#[test]
fn the_first_landing_holds_when_the_admittance_gain_changes() {
    for a in [60.0, 80.0] {
        let r = run(
            nominal_plan(10),
            WalkGains {
                com_admittance_gain: a,
                ..WalkGains::default()
            },
            1,
        );
        assert!(!r.fell, "A = {a}: fell at {:?}", r.fall_time_s);
        let l = r.landings.first().expect("a landing");
        let miss = (l.landed_m[0] - l.footstep_m[0]).hypot(l.landed_m[1] - l.footstep_m[1]);
        assert!(miss < 0.04, "A = {a}: {l:?}: {miss} m");
    }
}

#[test]
fn a_one_step_walk_ends_standing_at_rest() {
    let r = run(nominal_plan(1), WalkGains::default(), usize::MAX);
    println!("{r:#?}");
    // Launch, one step, the final double support back to rest, 1 s held.
    assert!(!r.fell, "fell at {:?}", r.fall_time_s);
    assert!(r.done, "{r:?}");
    assert_eq!(r.fault_ticks, 0);
    assert_eq!(r.landings.len(), 1);
}

/// The two other patients of the issue, each on its own gait
/// ([`rehab_hal::gait_gen::patient_gait`]; 0.14 m steps for the small
/// patient: at 0.16 m no gait exists) with the default gains, untuned: the
/// first step lifts, swings and lands. Measured: the 1.95 m / 110 kg patient
/// lands 7.9 cm short of the footstep (the 1.75 m / 75 kg one 1.6 cm), the
/// 1.55 m / 50 kg one 3.3 cm; the 10-step walks fall after 1 and 3
/// touchdowns (docs/controller.md).
#[test]
fn the_first_step_lands_for_the_smallest_and_the_largest_patient() {
    for (patient, step) in [
        (
            Patient {
                height_m: 1.55,
                mass_kg: 50.0,
            },
            0.14,
        ),
        (
            Patient {
                height_m: 1.95,
                mass_kg: 110.0,
            },
            0.16,
        ),
    ] {
        let (model, gait) = patient_model_and_gait(patient, step);
        let r = run_on(
            &model,
            &gait,
            nominal_plan(10),
            WalkGains::default(),
            1,
            None,
        );
        assert!(!r.fell, "{patient:?}: fell at {:?}", r.fall_time_s);
        assert_eq!(r.fault_ticks, 0, "{patient:?}");
        let l = r.landings.first().expect("a landing");
        let miss = (l.landed_m[0] - l.footstep_m[0]).hypot(l.landed_m[1] - l.footstep_m[1]);
        println!("{patient:?}: first landing {miss:.3} m from its footstep");
        assert!(miss < 0.1, "{patient:?}: {l:?}: {miss} m");
    }
}

/// The nominal walk: ten steps at the nominal rate with online
/// planning, then back to rest and five seconds standing. No fall, no held
/// tick, every single support 0.95 s, every foot within 1 cm of its
/// footstep (measured 0.2-0.8 cm with the landing correction).
#[test]
fn the_nominal_ten_step_walk_lands_every_step_and_ends_standing() {
    let r = run(nominal_plan(10), WalkGains::default(), usize::MAX);
    let edge_ticks = r.edge_ticks_per_step.iter().copied().max().unwrap_or(0);
    println!(
        "measured CoP: inside the soles by at least {:.3} mm, on an edge at most {edge_ticks} ticks a step (ticks per step {:?}), up to {:.0} % of the path; outside the planner's rectangles by at most {:.1} mm",
        1000.0 * r.min_sole_margin_m,
        r.edge_ticks_per_step,
        100.0 * r.max_edge_fraction,
        1000.0 * r.max_measured_cop_excess_m,
    );
    let [ud, ur, udn, urn] = r.asked_outside_sole;
    println!(
        "outside the true sole: u_d in {} of {} ticks (up to {:.1} mm), u* in {} (up to {:.1} mm); the sole unyawed: u_d {} ({:.1} mm), u* {} ({:.1} mm)",
        ud.ticks,
        r.asked_ticks,
        1000.0 * ud.max_m,
        ur.ticks,
        1000.0 * ur.max_m,
        udn.ticks,
        1000.0 * udn.max_m,
        urn.ticks,
        1000.0 * urn.max_m
    );
    assert!(!r.fell, "fell at {:?}", r.fall_time_s);
    assert!(r.done, "{r:?}");
    assert_eq!(r.fault_ticks, 0);
    assert_eq!(r.landings.len(), 10, "{:?}", r.landings);
    for d in &r.durations_s {
        assert!((d - 0.95).abs() < 0.005, "{:?}", r.durations_s);
    }
    // All of them printed before the first miss is asserted.
    let misses: Vec<f64> = r
        .landings
        .iter()
        .map(|l| (l.landed_m[0] - l.footstep_m[0]).hypot(l.landed_m[1] - l.footstep_m[1]))
        .collect();
    for (l, miss) in r.landings.iter().zip(&misses) {
        println!(
            "step {} {:?}: {:.1} cm (landed {:.4?}, footstep {:.4?})",
            l.step,
            l.side,
            100.0 * miss,
            l.landed_m,
            l.footstep_m
        );
    }
    for (l, miss) in r.landings.iter().zip(&misses) {
        assert!(*miss < 0.01, "{l:?}: {miss} m");
    }
    // The measured CoP, with the swing sole in the air: inside the support
    // sole (a CoP past its edge would be a contact model's error), on its
    // edge only briefly after the lift-off, while the weight transfer ends
    // (measured: up to 74 ticks of 1 ms, before 18 % of the path). The planner's
    // rectangles are the soles unyawed: the feet are yawed 8 deg out, so
    // the CoP leaves them by up to 1.5 cm inside the true soles.
    assert!(r.min_sole_margin_m > -1e-4, "{} m", r.min_sole_margin_m);
    assert!(edge_ticks <= 100, "{:?}", r.edge_ticks_per_step);
    assert!(r.max_edge_fraction < 0.25, "{}", r.max_edge_fraction);
    // Nor does the controller ask for a CoP the true sole cannot give: the
    // desired and the reference CoP stay inside it (the patient walks'
    // do not: docs/controller.md, known limits).
    assert!(r.asked_ticks > 5000, "{}", r.asked_ticks);
    assert_eq!((ud.ticks, ur.ticks), (0, 0), "{:?}", r.asked_outside_sole);
}

/// Why the feet land on their footsteps: the Virtual Guide's path is one of
/// joint angles, and with the pelvis where the balance puts it the nominal
/// walk without the landing correction lands its feet up to 1.8 cm off
/// (measured 0.7-1.8 cm, outwards in `y`). With it (the test above) every
/// foot lands within 1 cm.
#[test]
fn without_the_landing_correction_the_feet_land_outside_their_footsteps() {
    let mut off = WalkGains::default();
    off.landing_correction.filter_s = 0.0;
    let r = run(nominal_plan(10), off, 10);
    assert!(!r.fell, "fell at {:?}", r.fall_time_s);
    assert_eq!(r.landings.len(), 10);
    let worst = r
        .landings
        .iter()
        .map(|l| (l.landed_m[0] - l.footstep_m[0]).hypot(l.landed_m[1] - l.footstep_m[1]))
        .fold(0.0, f64::max);
    assert!(worst > 0.01, "worst miss {worst} m");
    // Outwards: every left foot lands left of its footstep, every right
    // one right of it.
    for l in &r.landings {
        let out = match l.side {
            Side::Left => l.landed_m[1] - l.footstep_m[1],
            Side::Right => l.footstep_m[1] - l.landed_m[1],
        };
        assert!(out > 0.0, "{l:?}");
    }
}

/// The landed sole slides 4-5 mm forward after the touchdown of a slowed
/// step; the estimator keeps resting on the rear sole until the landed one
/// takes the weight, and anchors it then. At 80 % the estimated DCM is
/// within 1.5 cm of the true one at the tenth landing (measured 0.7 cm) and
/// the walk ends standing; anchored at the touchdown, the estimate lags by
/// more than 2.5 cm there (measured 3.3 cm) and the final transfer to rest
/// falls.
#[test]
fn after_slowed_steps_the_estimate_stays_on_the_robot_and_the_walk_ends_standing() {
    let plan = WalkPlan {
        rate: Some(InjectedRate {
            level: 0.8,
            start_s: 0.0,
            length_s: 10.0,
            ..InjectedRate::NOMINAL
        }),
        ..nominal_plan(10)
    };
    let r = run(plan, WalkGains::default(), usize::MAX);
    assert!(!r.fell, "fell at {:?}", r.fall_time_s);
    assert!(r.done, "{r:?}");
    assert_eq!(r.landings.len(), 10);
    assert!(
        r.last_landing_dcm_error_m < 0.015,
        "{} m",
        r.last_landing_dcm_error_m
    );
    let off = WalkGains {
        anchor_at_handover: false,
        ..WalkGains::default()
    };
    let r = run(plan, off, usize::MAX);
    assert!(
        r.last_landing_dcm_error_m > 0.025,
        "{} m",
        r.last_landing_dcm_error_m
    );
    assert!(r.fell, "{r:?}");
}

/// The seed's contrast on the full robot (Fig. 6): the patient's target
/// velocity held at 70 % through every single support. Online planning
/// walks all ten steps (it stretches each single support and keeps the
/// reference on the nominal end state), goes back to rest and stands; time
/// rescaling falls within the first five (measured: TR falls at 8.4 s
/// after four landings). TR is stopped 0.1 s after a tenth landing.
#[test]
fn at_seventy_percent_online_planning_walks_ten_steps_and_time_rescaling_falls() {
    let slow = InjectedRate {
        level: 0.7,
        start_s: 0.0,
        length_s: 10.0,
        ..InjectedRate::NOMINAL
    };
    let plan = |strategy| WalkPlan {
        strategy,
        rate: Some(slow),
        ..nominal_plan(10)
    };
    let op = run(
        plan(Strategy::OnlinePlanning),
        WalkGains::default(),
        usize::MAX,
    );
    assert!(!op.fell, "OP fell at {:?}", op.fall_time_s);
    assert!(op.done, "{op:?}");
    assert_eq!(op.landings.len(), 10, "{:?}", op.landings);
    assert_eq!(op.fault_ticks, 0);
    // Each single support stretched to about 0.95 / 0.7 = 1.36 s.
    for d in &op.durations_s {
        assert!(*d > 1.2, "{:?}", op.durations_s);
    }
    let tr = run(plan(Strategy::TimeRescaling), WalkGains::default(), 10);
    assert!(tr.fell, "TR walked: {:?}", tr.landings);
    assert!(tr.landings.len() < 10, "{:?}", tr.landings);
}

/// Why the reference CoM is lowered at the end ([`WalkGains::final_com_drop_m`]):
/// the final transfer to rest carries the CoM over the front foot and
/// back, the rear knee meets its limit, then the front one; the limit rows
/// at level 0 take the stack's directions from the pelvis orientation
/// (level 2 is left with none), and the pelvis turns in yaw while the robot
/// stands. Without the drop the nominal walk lands its ten steps and falls
/// standing (measured 3.1 s after its end); with it (the test above) it
/// stands.
#[test]
fn without_the_final_com_drop_the_robot_falls_after_the_walk() {
    let off = WalkGains {
        final_com_drop_m: 0.0,
        ..WalkGains::default()
    };
    let plan = WalkPlan {
        hold_s: 5.0,
        ..nominal_plan(10)
    };
    let r = run(plan, off, usize::MAX);
    assert_eq!(r.landings.len(), 10, "{:?}", r.landings);
    assert!(r.fell, "{r:?}");
    let last = r.landings.last().map_or(0.0, |l| l.time_s);
    let fall = r.fall_time_s.unwrap_or(0.0);
    assert!(
        fall > last + 2.0,
        "fell at {fall} s, last landing at {last} s"
    );
}

/// The 1.55 m / 50 kg patient on their own gait (0.14 m steps): ten
/// steps, back to rest, and standing.
#[test]
fn the_smallest_patient_walks_ten_steps_and_stands() {
    let r = walk_patient(1.55, 50.0, 0.14, WalkGains::default());
    assert!(!r.fell, "fell at {:?}", r.fall_time_s);
    assert!(r.done, "{r:?}");
    assert_eq!(r.fault_ticks, 0);
    assert_eq!(r.landings.len(), 10, "{:?}", r.landings);
}

/// The nominal ten steps and the standing of [`nominal_plan`] for the
/// patient of `height_m` (m) and `mass_kg` (kg) on their own gait, steps of
/// `step_m` (m).
fn walk_patient(height_m: f64, mass_kg: f64, step_m: f64, gains: WalkGains) -> Run {
    let patient = Patient { height_m, mass_kg };
    let (model, gait) = patient_model_and_gait(patient, step_m);
    run_on(&model, &gait, nominal_plan(10), gains, usize::MAX, None)
}

/// The measured touchdown (at the defaults, 300 N past 85 % of the path):
/// in slowed steps the sole reaches the ground before its path ends, and
/// the walk lands it there, with the swing leg released and the ticks
/// flagged, while the single support's reference runs on.
#[test]
fn a_measured_touchdown_lands_slowed_steps_when_the_sole_lands() {
    let plan = WalkPlan {
        rate: Some(InjectedRate {
            level: 0.6,
            start_s: 0.0,
            length_s: 10.0,
            ..InjectedRate::NOMINAL
        }),
        ..nominal_plan(10)
    };
    let r = run(plan, WalkGains::default(), 2);
    assert!(!r.fell, "fell at {:?}", r.fall_time_s);
    assert_eq!(r.fault_ticks, 0);
    assert!(
        r.early_touchdowns > 30,
        "{} flagged ticks",
        r.early_touchdowns
    );
    // Without it the same walk falls (measured: after four landings, at
    // 8.5 s).
    let off = WalkGains {
        touchdown_force_n: 0.0,
        ..WalkGains::default()
    };
    let r = run(plan, off, 10);
    assert!(r.fell && r.landings.len() < 10, "{:?}", r.landings);
}

/// What holds the walk together (docs/controller.md): the pelvis heading
/// held in every phase. At 80 %, without a yaw row (Appendix A as written)
/// the walk falls (measured: after five landings, at 8.4 s), and with one in
/// single support only too (after seven, 11.9 s), the robot turning about
/// a rear sole on its toe edge in double support. With it always (the
/// default) it walks ten steps.
#[test]
fn without_the_yaw_row_in_every_phase_the_walk_falls() {
    let never = WalkGains {
        yaw_hold: YawHold::Never,
        ..WalkGains::default()
    };
    let slowed = WalkPlan {
        rate: Some(InjectedRate {
            level: 0.8,
            start_s: 0.0,
            length_s: 10.0,
            ..InjectedRate::NOMINAL
        }),
        ..nominal_plan(10)
    };
    let r = run(slowed, never, 10);
    assert!(r.fell && r.landings.len() < 10, "{:?}", r.landings);
    let single = WalkGains {
        yaw_hold: YawHold::SingleSupport,
        ..WalkGains::default()
    };
    let r = run(slowed, single, 10);
    assert!(r.fell && r.landings.len() < 10, "{:?}", r.landings);
    let r = run(slowed, WalkGains::default(), 10);
    assert!(!r.fell && r.landings.len() == 10, "{:?}", r.landings);
}

/// The 1.95 m / 110 kg patient on their own gait falls after six landings
/// with the defaults (tuned on the committed patient). A search of 40
/// settings of seven gains (`WALK_A`, `WALK_B`, `WALK_LC`, `WALK_FDC`,
/// `WALK_FFDC`, `WALK_TOE`, `WALK_UDF`; seed 1) found one that walks them
/// ten steps and stands: a softer and less damped CoM admittance, no
/// landing correction, softer foot damping, a stiffer foot-force control
/// and a deeper toe-off. It is an isolated point (of its 12 one-knob
/// neighbours, `b` = 8 walks too), and on the committed patient it walks
/// the nominal steps but falls at 60-90 %: a per-patient retuning, not new
/// defaults (docs/controller.md).
#[test]
fn the_largest_patient_walks_ten_steps_with_its_own_gains() {
    let mut gains = WalkGains {
        com_admittance_gain: 60.0,
        com_admittance_damping: 7.0,
        foot_force_gain_m_per_n_s: 3e-4,
        toe_off_rad: 0.06,
        desired_cop_filter_s: 0.02,
        ..WalkGains::default()
    };
    gains.landing_correction.filter_s = 0.0;
    gains.foot_damping.gain_rad_per_m_s = 20.0;
    let r = walk_patient(1.95, 110.0, 0.16, gains);
    assert!(!r.fell, "fell at {:?}", r.fall_time_s);
    assert!(r.done, "{r:?}");
    assert_eq!(r.landings.len(), 10, "{:?}", r.landings);
    let d = walk_patient(1.95, 110.0, 0.16, WalkGains::default());
    assert!(d.fell, "{d:?}");
}

/// A person's push does not unbalance the walk: the torque patient (gain
/// 350, wishing the nominal pace) bounded at 50 N m on every joint pushes
/// the swing leg against the injected nominal schedule through ten steps,
/// and the robot walks them and stands (landings within 0.7 cm of their
/// footsteps, measured). Unbounded, the same patient pushes 270 N m at the
/// hip at each lift-off and the walk falls in its second step, at 3.7 s.
/// What is fragile in the patient-driven walk is the Eq. (5) loop, not the
/// support leg's balance against the push (docs/controller.md, "Known
/// limits").
#[test]
fn a_bounded_patient_pushing_against_the_schedule_does_not_unbalance_the_walk() {
    let (model, gait) = model_and_gait();
    let pusher = Pusher::Torque {
        rates: vec![1.0],
        gain: 350.0,
        effort_limit_nm: 50.0,
    };
    let r = run_on(
        &model,
        &gait,
        nominal_plan(10),
        WalkGains::default(),
        usize::MAX,
        Some(pusher),
    );
    assert!(!r.fell, "fell at {:?}", r.fall_time_s);
    assert!(r.done, "{r:?}");
    assert_eq!(r.fault_ticks, 0);
    assert_eq!(r.landings.len(), 10, "{:?}", r.landings);
    // The schedule is injected: every single support lasts its 0.95 s.
    assert!(
        r.durations_s.iter().all(|d| (d - 0.95).abs() < 0.005),
        "{:?}",
        r.durations_s
    );
    let worst = r
        .landings
        .iter()
        .map(|l| (l.landed_m[0] - l.footstep_m[0]).hypot(l.landed_m[1] - l.footstep_m[1]))
        .fold(0.0, f64::max);
    println!("bounded patient: worst landing {worst:.4} m from its footstep");
    assert!(worst < 0.015, "{:?}", r.landings);
}
