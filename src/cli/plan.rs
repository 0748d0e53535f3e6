//! `rehab plan`: one nominal single-support step replanned at 1 kHz by the
//! online planner (seed section III-B) while the patient's target velocity
//! drops, printing the feasible velocity bounds (seed Fig. 7) and the solve
//! times. The path abscissa is normalised: `sigma` in `[0, 1]`, nominal
//! velocity `1 / T_single`.
use std::time::Instant;

use clap::Args;
use rehab_core::gait::{periodic_cycle, GaitParams};
use rehab_core::planner::{Planner, StepProblem};
use serde::Serialize;

#[derive(Args)]
pub struct PlanArgs {
    /// Target velocity after the drop, as a fraction of nominal.
    #[arg(long, default_value_t = 0.6)]
    pub level: f64,
    /// Time of the drop from the start of the single support (s).
    #[arg(long, default_value_t = 0.3)]
    pub drop_at: f64,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct Row {
    t_s: f64,
    sigma: f64,
    target_velocity: f64,
    planned_velocity: f64,
    velocity_min: f64,
    velocity_max: f64,
    duration_s: f64,
}

#[derive(Serialize)]
struct Summary {
    ticks: usize,
    step_duration_s: f64,
    nominal_duration_s: f64,
    end_state_error_m: f64,
    max_cop_excess_m: f64,
    solve_ns_median: u64,
    solve_ns_p99: u64,
    solve_ns_max: u64,
    rows: Vec<Row>,
}

pub fn run(a: &PlanArgs) -> Result<(), String> {
    if !(a.level.is_finite() && a.level > 0.0 && a.level <= 3.0) {
        return Err(format!("--level must be in (0, 3], got {}", a.level));
    }
    if !(a.drop_at.is_finite() && a.drop_at >= 0.0) {
        return Err(format!("--drop-at must be >= 0 s, got {}", a.drop_at));
    }
    let cycle = periodic_cycle(&GaitParams::default()).map_err(|e| e.to_string())?;
    let nominal = cycle.params.single_support_s;
    let nominal_velocity = 1.0 / nominal;
    let dt = 0.001;
    let mut planner = Planner::new();
    let mut problem = StepProblem {
        initial: cycle.single_start,
        terminal: cycle.single_end,
        omega: cycle.omega,
        polygon: cycle.single_polygon,
        target_duration: nominal,
        duration_bounds: [0.0, f64::INFINITY],
    };
    let (mut sigma, mut t) = (0.0_f64, 0.0_f64);
    let mut times = Vec::new();
    let mut rows = Vec::new();
    let mut max_excess = 0.0_f64;
    let mut last_end = cycle.single_end;
    while sigma < 1.0 - 1e-9 && t < 10.0 * nominal {
        let level = if t < a.drop_at { 1.0 } else { a.level };
        let target_velocity = level * nominal_velocity;
        problem.target_duration = (1.0 - sigma) / target_velocity;
        let t0 = Instant::now();
        let plan = planner
            .plan(&problem, dt)
            .map_err(|e| format!("tick {}: {e}", times.len()))?;
        times.push(t0.elapsed().as_nanos() as u64);
        max_excess = max_excess.max(problem.polygon.excess(plan.cop(0.0)));
        let planned_velocity = if plan.duration() > 0.0 {
            (1.0 - sigma) / plan.duration()
        } else {
            0.0
        };
        if times.len() % 50 == 1 {
            let (lo, hi) = plan.velocity_bounds(1.0 - sigma);
            rows.push(Row {
                t_s: t,
                sigma,
                target_velocity: level,
                planned_velocity: planned_velocity / nominal_velocity,
                velocity_min: lo / nominal_velocity,
                velocity_max: hi / nominal_velocity,
                duration_s: plan.duration(),
            });
        }
        last_end = plan.state(plan.duration());
        if plan.duration() <= dt {
            t += plan.duration();
            break;
        }
        sigma += planned_velocity * dt;
        problem.initial = plan.state(dt);
        t += dt;
    }
    let err = last_end
        .to_array()
        .iter()
        .zip(cycle.single_end.to_array())
        .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
    let mut sorted = times.clone();
    sorted.sort_unstable();
    let q = |f: f64| {
        sorted
            .get(((sorted.len().saturating_sub(1)) as f64 * f) as usize)
            .copied()
            .unwrap_or(0)
    };
    let summary = Summary {
        ticks: times.len(),
        step_duration_s: t,
        nominal_duration_s: nominal,
        end_state_error_m: err,
        max_cop_excess_m: max_excess,
        solve_ns_median: q(0.5),
        solve_ns_p99: q(0.99),
        solve_ns_max: sorted.last().copied().unwrap_or(0),
        rows,
    };
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?
        );
        return Ok(());
    }
    println!(
        "Single support replanned at 1 kHz (Problem 1); target velocity drops to {:.0} % at t = {:.2} s.",
        100.0 * a.level,
        a.drop_at
    );
    println!("Velocities in % of nominal; [min, max] is the feasible range (seed Fig. 7).\n");
    println!(
        "{:>7} {:>6} {:>7} {:>8} {:>8} {:>8} {:>7}",
        "t (s)", "sigma", "target", "planned", "min", "max", "T (s)"
    );
    for r in &summary.rows {
        let hi = if r.velocity_max.is_finite() {
            format!("{:8.1}", 100.0 * r.velocity_max)
        } else {
            "     inf".into()
        };
        println!(
            "{:7.3} {:6.3} {:7.1} {:8.1} {:8.1} {} {:7.3}",
            r.t_s,
            r.sigma,
            100.0 * r.target_velocity,
            100.0 * r.planned_velocity,
            100.0 * r.velocity_min,
            hi,
            r.duration_s
        );
    }
    println!(
        "\nstep lasted {:.3} s (nominal {:.3} s); end state off nominal by {:.2e} m; reference CoP outside the polygon by {:.2e} m",
        summary.step_duration_s, nominal, summary.end_state_error_m, summary.max_cop_excess_m
    );
    println!(
        "solve time over {} ticks: median {} ns, p99 {} ns, worst {} ns",
        summary.ticks, summary.solve_ns_median, summary.solve_ns_p99, summary.solve_ns_max
    );
    Ok(())
}
