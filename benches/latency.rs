//! `cargo bench --bench latency`: worst-case and median latency of the 1 kHz
//! path, one line per measured function, times in nanoseconds:
//!
//! ```text
//! planner_cold: n=1000000 min=… median=… p99=… p999=… max=…
//! sot: n=100000 min=… median=… p99=… p999=… max=…
//! walk_tick: n=100000 min=… median=… p99=… p999=… max=…
//! walk_tick_read_eq5: n=100000 min=… median=… p99=… p999=… max=…
//! walk_tick_read_dynamic: n=100000 min=… median=… p99=… p999=… max=…
//! fullbody_rtf: solver_iterations=4 n=3 simulated_s=… wall_s=… rtf=… controller=…% plant=…%
//! ```
//!
//! `walk_tick` is the whole-body tick of the executive's walk law: the
//! floating-base estimate, `Controller::tick` (planner, guides, Eq. 7),
//! the reference model and SoT1/SoT2, on a measurement standing in the
//! staggered stance while the schedule runs through its phases. The
//! `walk_tick_read_*` lines read the rate from the patient instead of
//! injecting it: by Eq. (5) (`eq5`), or clean of the swing leg's dynamics
//! (`dynamic`: Newton-Euler on the swing leg every tick).
//!
//! Each sample is one call timed with `Instant` (about 20 ns of overhead
//! included). The machine is named at the top: compare figures only across
//! runs on the same machine.
use std::hint::black_box;
use std::time::Instant;

use rehab_core::lip::LipState;
use rehab_core::planner::{plan, Planner, StepProblem};
use rehab_core::polygon::SupportPolygon;

mod ipc;

#[path = "../tests/common/qp.rs"]
#[allow(dead_code)]
mod qp;

/// The nominal ten-step walk on the full-body plant, `runs` times at each
/// of rapier's solver iterations in `iterations`, one core: simulated
/// seconds per wall second (the median run), and the shares of the
/// controller's ticks and of the rest (the plant's step, the walk's
/// bookkeeping) in the wall time.
fn bench_fullbody_rtf(iterations: &[u32], runs: usize) {
    for &it in iterations {
        let mut spec = rehab_walk::WalkSpec {
            plant: rehab_walk::PlantKind::Rapier,
            ..rehab_walk::WalkSpec::default()
        };
        spec.settings.plant.solver_iterations = it;
        let mut results = Vec::with_capacity(runs);
        for _ in 0..runs {
            let t0 = Instant::now();
            let report = match rehab_walk::walk(&spec, None, &mut |_| {}) {
                Ok(r) => r,
                Err(e) => {
                    println!("fullbody_rtf: solver_iterations={it} failed: {e}");
                    return;
                }
            };
            let wall = t0.elapsed().as_secs_f64();
            let simulated = report.ticks as f64 * 1e-3;
            results.push((
                simulated / wall,
                simulated,
                wall,
                report.tick_total_ns as f64 * 1e-9,
            ));
        }
        results.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (rtf, simulated, wall, controller) = results[results.len() / 2];
        println!(
            "fullbody_rtf: solver_iterations={it} n={runs} simulated_s={simulated:.1} wall_s={wall:.2} rtf={rtf:.2} controller={:.0}% plant={:.0}%",
            100.0 * controller / wall,
            100.0 * (1.0 - controller / wall)
        );
    }
}

/// Summary of a set of samples (ns).
struct Stats {
    n: usize,
    min: u64,
    median: u64,
    p99: u64,
    p999: u64,
    max: u64,
}

fn stats(mut v: Vec<u64>) -> Stats {
    v.sort_unstable();
    let q = |f: f64| v[((v.len() - 1) as f64 * f).round() as usize];
    Stats {
        n: v.len(),
        min: v[0],
        median: q(0.5),
        p99: q(0.99),
        p999: q(0.999),
        max: v[v.len() - 1],
    }
}

fn report(name: &str, s: &Stats) {
    println!(
        "{name}: n={} min={} median={} p99={} p999={} max={}",
        s.n, s.min, s.median, s.p99, s.p999, s.max
    );
}

fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    format!("{cpu}, {cores} cores")
}

/// A single-support step in the support-foot frame (CoP box centred on the
/// foot, 0.25 m x 0.10 m), the patient asking for `target` seconds.
fn step(target: f64) -> StepProblem {
    StepProblem {
        initial: LipState::from_array([-0.05, 0.06, 0.30, -0.12]),
        terminal: LipState::from_array([0.10, 0.06, 0.30, 0.12]),
        omega: 3.3,
        polygon: SupportPolygon::new([-0.10, -0.05], [0.15, 0.05]),
        target_duration: target,
        duration_bounds: [0.0, f64::INFINITY],
    }
}

/// Small deterministic generator for the benchmark's inputs.
struct SplitMix(u64);
impl SplitMix {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Cold plans over varied problems: perturbed states, targets from 0.1 to 2 s.
fn cold_problems(count: usize) -> Vec<StepProblem> {
    let mut rng = SplitMix(7);
    (0..count)
        .map(|_| {
            let mut p = step(0.1 + 1.9 * rng.next());
            let mut x = p.initial.to_array();
            for v in &mut x {
                *v += 0.04 * (rng.next() - 0.5);
            }
            p.initial = LipState::from_array(x);
            p
        })
        .collect()
}

fn bench_cold(n: usize) -> Stats {
    let problems = cold_problems(4096);
    let mut samples = Vec::with_capacity(n);
    for k in 0..n {
        let p = &problems[k % problems.len()];
        let t0 = Instant::now();
        let r = plan(black_box(p));
        let dt = t0.elapsed();
        black_box(&r);
        samples.push(dt.as_nanos() as u64);
    }
    stats(samples)
}

/// 1 kHz replanning over whole steps: the reference state advances exactly
/// along the previous plan, the patient's velocity follows square waves
/// between 40 % and 140 % of nominal, `T^t = (L_max - sigma) / sigma_dot^t`.
fn bench_warm(n: usize, keep_every: usize) -> (Stats, Vec<StepProblem>) {
    let dt = 0.001;
    let nominal = 0.9; // s for a whole step at nominal velocity
    let mut rng = SplitMix(11);
    let mut samples = Vec::with_capacity(n);
    let mut planner = Planner::new();
    let (mut p, mut sigma, mut level, mut switch_at) = (step(nominal), 0.0, 1.0, 0.3);
    let mut t = 0.0;
    let mut kept = Vec::new();
    while samples.len() < n {
        if samples.len() % keep_every == 0 {
            kept.push(p);
        }
        if t >= switch_at {
            level = 0.4 + rng.next();
            switch_at = t + 0.1 + 0.5 * rng.next();
        }
        let velocity = level / nominal; // path length normalised to 1
        p.target_duration = (1.0 - sigma) / velocity;
        let t0 = Instant::now();
        let r = planner.plan(black_box(&p), dt);
        let el = t0.elapsed();
        samples.push(el.as_nanos() as u64);
        match r {
            Ok(plan) if plan.duration() > dt => {
                sigma += (1.0 - sigma) / plan.duration() * dt;
                p.initial = plan.state(dt);
                t += dt;
            }
            _ => {
                // End of the step: start the next one.
                planner.reset();
                p = step(nominal);
                sigma = 0.0;
                t = 0.0;
                switch_at = 0.3;
            }
        }
    }
    (stats(samples), kept)
}

/// The same problems the generic way: the discretised minimum-energy QP
/// (N = 300, exact zero-order hold) solved by Clarabel at the target, and a
/// scan plus bisection on the QP's feasibility when the target is not
/// feasible (`tests/common/qp.rs::generic_plan`).
fn bench_clarabel(problems: &[StepProblem]) -> Stats {
    let mut samples = Vec::with_capacity(problems.len());
    for p in problems {
        let t0 = Instant::now();
        let r = qp::generic_plan(
            p.initial.to_array(),
            p.terminal.to_array(),
            p.omega,
            p.polygon.min,
            p.polygon.max,
            p.target_duration.max(0.01),
            (0.01, 3.0),
            300,
        );
        samples.push(t0.elapsed().as_nanos() as u64);
        black_box(r);
    }
    stats(samples)
}

/// The whole controller tick (OP) on the reduced plant's inputs: walks of
/// 10 steps, the target rate in square waves inside each single support.
fn bench_tick(n: usize) -> Stats {
    use rehab_core::controller::{Commands, Controller, ControllerParams, Sensors};
    use rehab_core::gait::{periodic_cycle, GaitParams};
    use rehab_sim::lip::{synthetic_swing, LipPlant, LipPlantConfig, SquareWave};

    let cycle = periodic_cycle(&GaitParams::default()).expect("nominal cycle");
    let swing = synthetic_swing(cycle.params.single_support_s, 0.01);
    let mut rng = SplitMix(5);
    let mut samples = Vec::with_capacity(n);
    while samples.len() < n {
        let mut ctrl = Controller::new(&cycle, 10, &swing, 0.01, ControllerParams::default())
            .expect("controller");
        let mut plant = LipPlant::new(
            LipPlantConfig {
                omega: cycle.omega,
                ..LipPlantConfig::default()
            },
            ctrl.schedule().footsteps(),
        );
        let wave = SquareWave {
            level: 0.5 + 0.8 * rng.next(),
            start_s: 0.5 * rng.next(),
            length_s: 0.1 + 0.6 * rng.next(),
        };
        let start = ctrl.path().point(0.0);
        let start_velocity = ctrl.path().nominal_velocity(0.0);
        let (mut cmd, mut sensors, mut ss_time) = (Commands::default(), Sensors::default(), 0.0);
        while !ctrl.is_done() && samples.len() < n {
            let x = plant.state.to_array();
            sensors.com = [x[0], x[1]];
            sensors.com_velocity = [x[2], x[3]];
            sensors.cop = plant.cop;
            sensors.injected_rate = wave.rate(ss_time);
            let t0 = Instant::now();
            ctrl.tick(black_box(&sensors), &mut cmd);
            samples.push(t0.elapsed().as_nanos() as u64);
            ss_time = if cmd.swing.is_some() {
                ss_time + 0.001
            } else {
                0.0
            };
            plant.step(
                cmd.desired_cop,
                cmd.swing,
                &[0.0; 6],
                &[0.0; 6],
                (&start, &start_velocity),
            );
        }
    }
    stats(samples)
}

/// One solve of SoT2 (single support, `StackOfTasks::process`: task
/// construction with the drift by central differences, four bounded SVDs,
/// target integration) on the committed model, at varied configurations.
fn bench_sot(n: usize) -> Stats {
    use rehab_core::kinematics::{split_legs, Side, DOF, JOINT_COUNT};
    use rehab_core::wbc::{
        BalanceReference, FootReference, SingleSupportStack, Stack, StackOfTasks, WbcGains,
        WbcInput, WbcOutput,
    };
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/atalante.urdf");
    let model = rehab_hal::load_model_file(path).expect("model");
    let (lo, hi) = model.limits_rad();
    let mut rng = SplitMix(11);
    let mut inputs = Vec::with_capacity(1000);
    while inputs.len() < 1000 {
        let q: [f64; JOINT_COUNT] =
            std::array::from_fn(|j| lo[j] + (hi[j] - lo[j]) * (0.1 + 0.8 * rng.next()));
        let pelvis = nalgebra::Isometry3::from_parts(
            nalgebra::Translation3::new(0.0, 0.0, 1.0),
            nalgebra::UnitQuaternion::from_euler_angles(
                0.2 * rng.next() - 0.1,
                0.2 * rng.next() - 0.1,
                rng.next(),
            ),
        );
        let nu: [f64; DOF] = std::array::from_fn(|_| rng.next() - 0.5);
        let kin = model.forward(&pelvis, &q).expect("kinematics");
        let support = if inputs.len() % 2 == 0 {
            Side::Left
        } else {
            Side::Right
        };
        let (l, r) = split_legs(&q);
        let c = kin.com();
        inputs.push(WbcInput {
            pelvis,
            q,
            nu,
            stack: Stack::SingleSupport(SingleSupportStack {
                support,
                support_foot: FootReference::fixed(*kin.foot_pose(support)),
                swing_position_rad: if support == Side::Left { r } else { l },
                swing_velocity_rad_s: [0.1; 6],
                swing_acceleration_rad_s2: [0.0; 6],
            }),
            balance: BalanceReference {
                desired_cop: [c.x + 0.01, c.y],
                omega: 3.3,
                com_height_m: c.z,
                com_height_velocity_m_s: 0.0,
                pelvis_roll_pitch_rad: [0.0; 2],
                pelvis_rate_rad_s: [0.0; 2],
                pelvis_yaw_rad: None,
                standing_configuration_rad: q,
            },
            dt_s: 1e-3,
        });
    }
    let mut sot = StackOfTasks::new(
        WbcGains::default(),
        &[0.0; JOINT_COUNT],
        &[0.0; JOINT_COUNT],
    )
    .expect("stack");
    let mut out = WbcOutput::default();
    let mut samples = Vec::with_capacity(n);
    for k in 0..n {
        let input = &inputs[k % inputs.len()];
        let t0 = Instant::now();
        let r = sot.process(&model, black_box(input), &mut out);
        samples.push(t0.elapsed().as_nanos() as u64);
        black_box(&r);
        black_box(&out);
    }
    stats(samples)
}

fn bench_walk_tick(n: usize) -> Stats {
    bench_walk_tick_with(n, None)
}

/// The walk law's tick with the rate read from the patient (Eq. 5) rather
/// than injected: `dynamic` reads it clean of the swing leg's dynamics
/// (`WalkGains::read_swing_inertia`, `rehab walk --reading dynamic`).
fn bench_walk_tick_read(n: usize, dynamic: bool) -> Stats {
    bench_walk_tick_with(n, Some(dynamic))
}

fn bench_walk_tick_with(n: usize, read: Option<bool>) -> Stats {
    use rehab_control::walk_law::{WalkLaw, WalkPlan};
    use rehab_hal::exec::{ControlLaw, LawStep};
    use rehab_hal::msg::{JointCommand, JointState};
    let dir = env!("CARGO_MANIFEST_DIR");
    let model = rehab_hal::load_model_file(format!("{dir}/assets/atalante.urdf")).expect("model");
    let gait = rehab_hal::NominalGait::read_csv(std::path::Path::new(&format!(
        "{dir}/assets/gait/nominal.csv"
    )))
    .expect("gait");
    let mut samples = Vec::with_capacity(n);
    let mut command = JointCommand::default();
    while samples.len() < n {
        let plan = match read {
            None => WalkPlan::default(),
            Some(dynamic) => WalkPlan {
                rate: None,
                reading_filter_s: if dynamic { 0.05 } else { 0.0 },
                ..WalkPlan::default()
            },
        };
        let gains = rehab_core::walking::WalkGains {
            read_swing_inertia: read == Some(true),
            ..Default::default()
        };
        let mut law = WalkLaw::new(&model, &gait, plan, gains).expect("walk law");
        let pitch = nalgebra::UnitQuaternion::from_axis_angle(
            &nalgebra::Vector3::y_axis(),
            law.stance().pelvis_pitch_rad,
        );
        let mut state = JointState {
            sequence: 1,
            position_rad: law.stance().q_rad,
            imu_quaternion_wxyz: [pitch.w, pitch.i, pitch.j, pitch.k],
            foot_force_n: [735.0, 735.0],
            foot_cop_m: [[0.05, 0.09], [0.2, -0.09]],
            ..JointState::default()
        };
        law.start(&state);
        loop {
            let t0 = Instant::now();
            let step = law.step(black_box(&state), &mut command);
            samples.push(t0.elapsed().as_nanos() as u64);
            black_box(&command);
            state.sequence += 1;
            state.plant_time_s += 1e-3;
            if step == LawStep::Finished || samples.len() >= n {
                break;
            }
        }
    }
    stats(samples)
}

fn main() {
    // `cargo bench` passes `--bench`; a filter argument selects lines.
    let filter: Option<String> = std::env::args().skip(1).find(|a| !a.starts_with('-'));
    let on = |name: &str| filter.as_deref().map_or(true, |f| name.contains(f));
    println!("machine: {}", machine());
    if on("planner_cold") {
        report("planner_cold", &bench_cold(1_000_000));
    }
    if on("tick") {
        report("tick", &bench_tick(300_000));
    }
    if on("sot") {
        report("sot", &bench_sot(100_000));
    }
    if on("walk_tick") {
        report("walk_tick", &bench_walk_tick(100_000));
    }
    if on("walk_tick_read") {
        report("walk_tick_read_eq5", &bench_walk_tick_read(100_000, false));
        report(
            "walk_tick_read_dynamic",
            &bench_walk_tick_read(100_000, true),
        );
    }
    if on("fullbody_rtf") {
        bench_fullbody_rtf(&[4, 2], 3);
    }
    if on("planner_warm") || on("planner_clarabel") {
        let (warm, problems) = bench_warm(1_000_000, 2_000);
        report("planner_warm", &warm);
        if on("planner_clarabel") {
            let generic = bench_clarabel(&problems);
            report("planner_clarabel", &generic);
            println!(
                "planner_clarabel / planner_warm (medians): {:.0}",
                generic.median as f64 / warm.median.max(1) as f64
            );
        }
    }
    if on("ipc_roundtrip") {
        match ipc::roundtrip(100_000) {
            Some(samples) => report("ipc_roundtrip", &stats(samples)),
            None => println!("ipc_roundtrip: could not start `rehab-hal echo`"),
        }
    }
    if on("rt_period") {
        let seconds = std::env::var("REHAB_RT_SECONDS")
            .ok()
            .and_then(|s| s.parse::<f64>().ok())
            .unwrap_or(60.0);
        let (periods, overruns) = ipc::real_time_periods(seconds);
        report("rt_period", &stats(periods));
        println!("rt_period: overruns={overruns} over {seconds} s");
    }
}
