//! `rehab results --out docs/results.md`: runs the experiments of the
//! seed's section IV on the reduced plant and writes the comparison page,
//! with the logs, the CSVs and the figures in `--dir`. Nothing in the page
//! is typed by hand: every number comes from the runs below.
//!
//! 1. TR and OP at 60 % of the nominal rate over the whole single support
//!    (seed Figs. 3 and 5): reference CoP excess, end-state errors, falls.
//! 2. A 10-step OP walk driven by the torque patient (Figs. 7 and 9).
//! 3. Determinism (the same walk logged twice, byte for byte) and replay.
//! 4. The stability map (Fig. 6), timed, and with `--critical-cop-loss`
//!    the critical loss of reachable CoP per cell.
//! 5. The same experiments on the full-body rapier plant (the executive's
//!    walk law in-process): nominal, 60 % under TR and OP, the patient
//!    walk, and the stability map on `--rapier-levels` x `--rapier-lengths`.
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;
use rehab_sim::lip::WalkReport;

use super::python;
use super::replay::replay;
use super::stability::{self, CellResult, Outcome, Protocol};
use rehab_control::Settings;

use super::walk::walk;
use rehab_walk::{PlantKind, StrategyKind, WalkSpec};

/// The profile of the 60 % walks: the whole single support at 0.6.
pub const SIXTY: &str = "square:level=0.6,start=0,length=10";
/// The intended rates of the patient walk (the last repeats).
pub const PATIENT: &str = "torque:rates=1.0,0.6,1.5,0.8,1.4,0.6,1.2,0.7,1.5,1.0,gain=1000";
/// The patient of the full-body walk: no step faster than nominal (the
/// whole robot falls in those) and a gain under twice the guide's damping
/// along the path, for which Eq. (5)'s reading is stable.
pub const RAPIER_PATIENT: &str = "torque:rates=1.0,0.6,1.0,0.7,1.0,0.6,0.9,0.7,1.0,1.0,gain=300";
/// A full-body patient who slows down once: nominal, then 60 % for the
/// other nine steps.
pub const RAPIER_PATIENT_ONCE: &str = "torque:rates=1.0,0.6,gain=300";
/// A full-body patient who wants 70 % of the nominal rate throughout.
pub const RAPIER_PATIENT_STEADY: &str = "torque:rates=0.7,gain=300";
/// The intended rates of [`RAPIER_PATIENT`], walked again at each of
/// [`RAPIER_PATIENT_GAINS`]: how the patient-driven walk depends on how
/// hard the patient pushes.
pub const RAPIER_PATIENT_RATES: &str = "1.0,0.6,1.0,0.7,1.0,0.6,0.9,0.7,1.0,1.0";
/// Push gains of the full-body patient's sweep (N m s/rad).
pub const RAPIER_PATIENT_GAINS: [f64; 7] = [200.0, 250.0, 300.0, 325.0, 350.0, 375.0, 400.0];
/// Seeds of the device's sensor noise the full-body walks are repeated
/// with (`rehab walk --noise-seed`).
pub const NOISE_SEEDS: [u64; 3] = [1, 2, 3];
/// A schedule of gradual changes of pace, nominal to 60 % and back.
pub const GRADUAL_RATES: &str = "1.0,0.9,0.8,0.7,0.6,0.6,0.7,0.8,0.9,1.0";

#[derive(Args, Clone, Debug)]
pub struct ResultsArgs {
    /// The page to write.
    #[arg(long, default_value = "docs/results.md")]
    pub out: PathBuf,
    /// Where the logs, CSVs and figures go (figures linked from the page).
    #[arg(long, default_value = "docs/results")]
    pub dir: PathBuf,
    /// Where the walk logs go (large: not for the repository).
    #[arg(long, default_value = "out/results/logs")]
    pub logs: PathBuf,
    /// Torque-patient profile of the 10-step walk.
    #[arg(long, default_value = PATIENT)]
    pub patient: String,
    /// Also map the stability at this plant loss of reachable CoP (m).
    #[arg(long, default_value_t = 0.02)]
    pub extra_loss: f64,
    /// Skip the critical-loss map (the slowest part).
    #[arg(long)]
    pub no_critical: bool,
    /// Levels and lengths of the maps.
    #[arg(long, default_value = "0.4:1.0:0.05")]
    pub levels: String,
    /// See `levels`.
    #[arg(long, default_value = "0.1:1.0:0.1")]
    pub lengths: String,
    /// Worker threads.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Levels of the full-body map.
    #[arg(long, default_value = "0.5:1.0:0.1")]
    pub rapier_levels: String,
    /// Lengths of the full-body map (s).
    #[arg(long, default_value = "0.1:0.9:0.2")]
    pub rapier_lengths: String,
    /// Torque-patient profile of the full-body 10-step walk.
    #[arg(long, default_value = RAPIER_PATIENT)]
    pub rapier_patient: String,
    /// Skip the full-body plant.
    #[arg(long)]
    pub no_rapier: bool,
    /// Print section 7 alone (the committed campaigns' reports under
    /// `--dir`/campaigns; it runs nothing) and exit.
    #[arg(long)]
    pub campaigns_section: bool,
}

fn spec(strategy: StrategyKind, profile: &str) -> WalkSpec {
    spec_on(PlantKind::Lip, strategy, profile)
}

fn spec_on(plant: PlantKind, strategy: StrategyKind, profile: &str) -> WalkSpec {
    WalkSpec {
        plant,
        strategy,
        steps: 10,
        profile: profile.to_string(),
        loss_m: 0.0,
        planner_aware: false,
        reading: rehab_walk::Reading::Eq5,
        noise_seed: None,
        settings: Settings::default(),
        patient: None,
        pushes: Vec::new(),
    }
}

fn cm(x: f64) -> String {
    format!("{:.2} cm", 100.0 * x)
}

/// One row of a walk table. `full_body`: the reference CoP excess over
/// the single supports only (the full body's double supports blend the CoP
/// from sole to sole, outside their rectangle by design), and a column of
/// the farthest landing from its footstep (the reduced plant puts its feet
/// on their footsteps).
fn walk_row(name: &str, r: &WalkReport, full_body: bool) -> String {
    let excess = if full_body {
        r.steps
            .iter()
            .map(|s| s.max_cop_excess_m)
            .fold(0.0, f64::max)
    } else {
        r.max_cop_excess_m
    };
    let errs: Vec<f64> = r.steps.iter().map(|s| s.end_state_error).collect();
    let max_err = errs.iter().copied().fold(0.0, f64::max);
    let durs: Vec<String> = r
        .steps
        .iter()
        .map(|s| format!("{:.2}", s.duration_s))
        .collect();
    let landing = if full_body {
        format!(" {} |", cm(r.max_landing_error_m()))
    } else {
        String::new()
    };
    format!(
        "| {name} | {} | {} | {} | {} |{landing} {} |\n",
        r.steps_completed,
        rehab_walk::fall_reason(&r.fall).unwrap_or_else(|| "no".into()),
        cm(excess),
        cm(max_err),
        durs.join(", ")
    )
}

fn map_table(results: &[CellResult], s: StrategyKind, levels: &[f64], lengths: &[f64]) -> String {
    let mut t = String::from("| level \\ length (s) |");
    for l in lengths {
        let _ = write!(t, " {l} |");
    }
    t.push_str("\n|---|");
    t.push_str(&"---|".repeat(lengths.len()));
    t.push('\n');
    for lv in levels.iter().rev() {
        let _ = write!(t, "| {lv} |");
        for ln in lengths {
            let c = results
                .iter()
                .find(|r| r.cell.strategy == s && r.cell.level == *lv && r.cell.length_s == *ln);
            let mark = match c.map(|c| c.outcome) {
                Some(Outcome::Stable) => "S",
                Some(Outcome::Helped) => "**H**",
                Some(Outcome::Fell) => "**F**",
                Some(Outcome::Infeasible) | None => "-",
            };
            let _ = write!(t, " {mark} |");
        }
        t.push('\n');
    }
    t
}

fn critical_table(
    results: &[CellResult],
    s: StrategyKind,
    aware: usize,
    levels: &[f64],
    lengths: &[f64],
) -> String {
    let mut t = String::from("| level \\ length (s) |");
    for l in lengths {
        let _ = write!(t, " {l} |");
    }
    t.push_str("\n|---|");
    t.push_str(&"---|".repeat(lengths.len()));
    t.push('\n');
    for lv in levels.iter().rev() {
        let _ = write!(t, "| {lv} |");
        for ln in lengths {
            let c = results
                .iter()
                .find(|r| r.cell.strategy == s && r.cell.level == *lv && r.cell.length_s == *ln);
            match c.and_then(|c| c.critical_m) {
                Some(k) => {
                    let _ = write!(t, " {:.0} |", 1000.0 * k[aware]);
                }
                None => t.push_str(" - |"),
            }
        }
        t.push('\n');
    }
    t
}

fn counts(results: &[CellResult], s: StrategyKind) -> String {
    let n = |o: Outcome| {
        results
            .iter()
            .filter(|r| r.cell.strategy == s && r.outcome == o)
            .count()
    };
    format!(
        "{} stable, {} helped, {} fell, {} infeasible",
        n(Outcome::Stable),
        n(Outcome::Helped),
        n(Outcome::Fell),
        n(Outcome::Infeasible)
    )
}

/// Lowest level at which every feasible cell of a strategy is stable, and
/// the same restricted to lengths <= 0.3 s.
fn boundary(results: &[CellResult], s: StrategyKind, max_len: f64) -> Option<f64> {
    let mut levels: Vec<f64> = results
        .iter()
        .filter(|r| r.cell.strategy == s)
        .map(|r| r.cell.level)
        .collect();
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    let stable_at = |lv: f64| {
        results
            .iter()
            .filter(|r| {
                r.cell.strategy == s
                    && r.cell.level >= lv - 1e-9
                    && r.cell.length_s <= max_len + 1e-9
            })
            .all(|r| matches!(r.outcome, Outcome::Stable | Outcome::Infeasible))
    };
    levels.into_iter().find(|&lv| stable_at(lv))
}

fn rel(p: &Path, base: &Path) -> String {
    let b = base.parent().unwrap_or(Path::new(""));
    p.strip_prefix(b).unwrap_or(p).display().to_string()
}

pub fn run(a: &ResultsArgs) -> Result<(), String> {
    if a.campaigns_section {
        print!("{}", super::results_campaigns::section(&a.dir));
        return Ok(());
    }
    let dir = &a.dir;
    let logs = a.logs.clone();
    std::fs::create_dir_all(&logs).map_err(|e| format!("cannot create {}: {e}", logs.display()))?;
    if let Some(p) = a.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(p).map_err(|e| format!("cannot create {}: {e}", p.display()))?;
    }
    let jobs = a.jobs.unwrap_or_else(stability::default_jobs);
    let mut md = String::new();
    let _ = writeln!(md, "# Results on the reduced and the full-body plants\n");
    let _ = writeln!(
        md,
        "Generated by `rehab results --out {} --dir {}` (rehab {}, {} build); do not edit by hand. \
         Plant: the reduced LIP plant of `rehab_sim::lip` (LIP with the CoP saturated to the \
         feet, six-joint swing leg, fall = DCM outside the feet at a touchdown or at the end, or \
         more than 0.5 m away). Sections 1 to 5 are the reduced plant's; section 6 runs the same \
         protocols on the full-body rapier plant (the executive's walk law: the controller inside the \
         whole-body walk of `rehab_core::walking`; fall = pelvis tilt above 45 deg or pelvis below \
         0.5 m), which walks the nominal ten steps.\n",
        a.out.display(),
        dir.display(),
        env!("CARGO_PKG_VERSION"),
        if cfg!(debug_assertions) { "debug" } else { "release" }
    );

    // 1. 60 % walks.
    eprintln!("== 60 % walks");
    let tr60 = walk(
        &spec(StrategyKind::Tr, SIXTY),
        Some(&logs.join("tr_60.mcap")),
        false,
    )?;
    let op60 = walk(
        &spec(StrategyKind::Op, SIXTY),
        Some(&logs.join("op_60.mcap")),
        false,
    )?;
    // 2. Patient walk.
    eprintln!("== patient walk");
    let pat = walk(
        &spec(StrategyKind::Op, &a.patient),
        Some(&logs.join("op_patient.mcap")),
        false,
    )?;
    // 3. Determinism and replay.
    eprintln!("== determinism and replay");
    let twice = logs.join("op_60_again.mcap.tmp");
    walk(&spec(StrategyKind::Op, SIXTY), Some(&twice), false)?;
    let same = std::fs::read(logs.join("op_60.mcap")).map_err(|e| e.to_string())?
        == std::fs::read(&twice).map_err(|e| e.to_string())?;
    let _ = std::fs::remove_file(&twice);
    let rep_op = replay(&logs.join("op_60.mcap"))?;
    let rep_tr = replay(&logs.join("tr_60.mcap"))?;
    let rep_pat = replay(&logs.join("op_patient.mcap"))?;

    // 4. Maps.
    let levels = stability::parse_range(&a.levels, "levels")?;
    let lengths = stability::parse_range(&a.lengths, "lengths")?;
    let both = [StrategyKind::Tr, StrategyKind::Op];
    let p0 = Protocol {
        start_s: 0.0,
        steps: 10,
        loss_m: 0.0,
        plant: PlantKind::Lip,
    };
    eprintln!("== stability map, loss 0");
    let t0 = Instant::now();
    let (map0, timing0) = stability::map(&both, &levels, &lengths, &p0, !a.no_critical, jobs);
    let total0 = t0.elapsed().as_secs_f64();
    let d0 = dir.join("stability");
    std::fs::create_dir_all(&d0).map_err(|e| e.to_string())?;
    stability::write_csv(&d0.join("stability.csv"), &map0, !a.no_critical)?;
    eprintln!("== stability map, loss {}", a.extra_loss);
    let p1 = Protocol {
        loss_m: a.extra_loss,
        ..p0
    };
    let (map1, timing1) = stability::map(&both, &levels, &lengths, &p1, false, jobs);
    let d1 = dir.join(format!(
        "stability_loss_{}mm",
        (1000.0 * a.extra_loss).round()
    ));
    std::fs::create_dir_all(&d1).map_err(|e| e.to_string())?;
    stability::write_csv(&d1.join("stability.csv"), &map1, false)?;

    // Figures.
    eprintln!("== figures");
    let figs = dir.join("figures");
    let drawn = python::figures(&[&python::arg(&logs), "--out", &python::arg(&figs)])?
        & python::figures(&["stability", &python::arg(&d0)])?
        & python::figures(&["stability", &python::arg(&d1)])?;

    // The page.
    let _ = writeln!(
        md,
        "## 1. TR vs OP at 60 % of the nominal velocity (seed Figs. 3 and 5)\n"
    );
    let _ = writeln!(
        md,
        "Profile `{SIXTY}` (target rate 0.6 over every whole single support), 10 steps, no loss of reachable CoP.\n\n\
         Seed: with TR the reference CoP leaves the support polygon, the step ends 8 cm from the nominal \
         final state and the robot falls; with OP the reference CoP stays inside and the final state is met.\n"
    );
    md.push_str("| strategy | steps completed | fall | max reference CoP excess | max end-state error | single-support durations (s) |\n|---|---|---|---|---|---|\n");
    md.push_str(&walk_row("TR", &tr60, false));
    md.push_str(&walk_row("OP", &op60, false));
    let _ = writeln!(
        md,
        "\nEnd-state error: largest component of |measured CoM state - nominal end state| at the end of each single \
         support (m and m/s mixed, shown in cm). Ours: TR's reference CoP leaves the sole by {} at most, OP's never \
         does; the end-state error of TR is {} at most (the seed's 8 cm is a whole-robot number), OP's {}.\n",
        cm(tr60.max_cop_excess_m),
        cm(tr60.steps.iter().map(|s| s.end_state_error).fold(0.0, f64::max)),
        cm(op60.steps.iter().map(|s| s.end_state_error).fold(0.0, f64::max)),
    );
    if drawn {
        let _ = writeln!(
            md,
            "![Figs. 3 and 5]({})\n\n![Fig. 8]({})\n",
            rel(&figs.join("fig3_5_cop_com_y.png"), &a.out),
            rel(&figs.join("fig8_com_xy.png"), &a.out)
        );
    }

    let _ = writeln!(md, "## 2. Stability map (seed Fig. 6)\n");
    let _ = writeln!(
        md,
        "Protocol: 10 steps; in every single support the target rate is `level` for `length` s from its start, \
         1 elsewhere (injected in place of Eq. 5, as the seed's pre-recorded signals). `S` stable (no fall), \
         `H` helped (falls, but not when the plant may put its CoP 1 cm further on every side of each foot, \
         unknown to the controller: the stand-in for the practitioner's fingers, about 15 N m at 150 kg), \
         `F` fell (falls even so), `-` infeasible (`level x length > 0.95 s`: the wave outlasts the nominal \
         single support, the seed's white cells; not run).\n\n\
         Seed: OP stable down to about 70 % of the nominal velocity, and down to 50 % for drops of at most \
         300 ms; TR unstable below about 90 %.\n"
    );
    for (name, res, p) in [
        ("no loss of reachable CoP", &map0, &p0),
        ("plant loss of reachable CoP", &map1, &p1),
    ] {
        let _ = writeln!(md, "### {name}: {:.0} mm per side\n", 1000.0 * p.loss_m);
        for s in both {
            let b = boundary(res, s, 10.0)
                .map(|b| format!("{b}"))
                .unwrap_or_else(|| "none".into());
            let b3 = boundary(res, s, 0.3)
                .map(|b| format!("{b}"))
                .unwrap_or_else(|| "none".into());
            let _ = writeln!(
                md,
                "**{}**: {}; every cell stable from level {b} up (from {b3} up for lengths <= 0.3 s).\n",
                s.name().to_uppercase(),
                counts(res, s)
            );
            md.push_str(&map_table(res, s, &levels, &lengths));
            md.push('\n');
        }
        let d = if p.loss_m == 0.0 { &d0 } else { &d1 };
        if drawn {
            let _ = writeln!(
                md,
                "![stability map]({})\n",
                rel(&d.join("stability.png"), &a.out)
            );
        }
    }

    if !a.no_critical {
        let _ = writeln!(md, "## 3. Critical loss of reachable CoP (mm per side)\n");
        let _ = writeln!(
            md,
            "Per cell, the largest loss of the reachable CoP on every side of each foot (bisection over 0..50 mm \
             to 1 mm, assuming falls are monotone in the loss) with which the 10-step walk still does not fall. \
             *Unaware*: the controller's references assume the full polygon (its usual 5 mm margin). *Aware*: the \
             controller's polygon is shrunk by the loss too (`GaitParams::cop_margin_m` + loss; a loss leaving no \
             nominal cycle counts as a fall). 50 means at least 50 mm.\n"
        );
        for s in both {
            for (i, label) in [(0, "unaware"), (1, "aware")] {
                let ks: Vec<f64> = map0
                    .iter()
                    .filter(|r| r.cell.strategy == s)
                    .filter_map(|r| r.critical_m.map(|k| k[i]))
                    .collect();
                let (lo, hi) = (
                    ks.iter().copied().fold(f64::INFINITY, f64::min),
                    ks.iter().copied().fold(0.0, f64::max),
                );
                let _ = writeln!(
                    md,
                    "**{}, planner {label}** (from {:.0} to {:.0} mm):\n",
                    s.name().to_uppercase(),
                    1000.0 * lo,
                    1000.0 * hi
                );
                md.push_str(&critical_table(&map0, s, i, &levels, &lengths));
                md.push('\n');
            }
        }
        // Largest loss for which an aware controller exists at all.
        let builds = |loss: f64| {
            let sp = WalkSpec {
                loss_m: loss,
                planner_aware: true,
                ..spec(StrategyKind::Op, SIXTY)
            };
            sp.config()
                .and_then(|c| rehab_sim::lip::build_controller(&c))
                .is_ok()
        };
        let (mut lo, mut hi) = (0.0, stability::CRITICAL_MAX_M);
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if builds(mid) {
                lo = mid
            } else {
                hi = mid
            }
        }
        let pairs: Vec<(f64, f64)> = map0
            .iter()
            .filter(|r| r.cell.strategy == StrategyKind::Tr)
            .filter_map(|r| {
                let op = map0.iter().find(|o| {
                    o.cell.strategy == StrategyKind::Op
                        && o.cell.level == r.cell.level
                        && o.cell.length_s == r.cell.length_s
                })?;
                Some((r.critical_m?[0], op.critical_m?[0]))
            })
            .collect();
        let op_more = pairs.iter().filter(|(t, o)| o > &(t + 1e-4)).count();
        let tr_more = pairs.iter().filter(|(t, o)| t > &(o + 1e-4)).count();
        let _ = writeln!(
            md,
            "Reading: with the planner aware, a controller exists only up to a loss of {:.1} mm (beyond it the schedule \
             has no feasible transfer between standing and walking, `rehab walk --planner-aware --loss` refuses to start): \
             aware values at that limit mean the walk never fell while a gait existed. With the planner unaware, OP \
             tolerates more loss than TR in {op_more} cells, TR more than OP in {tr_more}, equal (to 0.1 mm) in {} \
             of {} feasible cells.\n",
            1000.0 * lo,
            pairs.len() - op_more - tr_more,
            pairs.len()
        );
        if drawn {
            let _ = writeln!(
                md,
                "![critical loss]({})\n",
                rel(&d0.join("critical_cop_loss.png"), &a.out)
            );
        }
    }

    let _ = writeln!(
        md,
        "## 4. A 10-step walk driven by the patient's torque (seed Figs. 7 and 9)\n"
    );
    let nominal = 0.95;
    let durs: Vec<f64> = pat.steps.iter().map(|s| s.duration_s).collect();
    let (dmin, dmax) = (
        durs.iter().copied().fold(f64::INFINITY, f64::min),
        durs.iter().copied().fold(0.0, f64::max),
    );
    let rates: Vec<f64> = match rehab_walk::profile::parse_profile(&a.patient)? {
        rehab_sim::lip::Patient::Torque { rates, .. } => rates,
        _ => Vec::new(),
    };
    let (rmin, rmax) = (
        rates.iter().copied().fold(f64::INFINITY, f64::min),
        rates.iter().copied().fold(0.0, f64::max),
    );
    let _ = writeln!(
        md,
        "Profile `{}`: the patient pushes the swing leg along its path towards an intended rate per step \
         (Eq. 5 is evaluated for real, nothing is injected). OP, no loss.\n\n\
         Seed: a 10-step walk with user-driven velocity variations of more than 50 %, step durations varying by +-50 %.\n\n\
         Ours: intended rates from {rmin} to {rmax} ({:+.0} % to {:+.0} % of nominal); {} steps completed, {}; \
         single-support durations from {dmin:.3} s to {dmax:.3} s ({:+.0} % to {:+.0} % of the nominal {nominal} s): {}. \
         Reference CoP excess {}; max end-state error {}.\n",
        a.patient,
        100.0 * (rmin - 1.0),
        100.0 * (rmax - 1.0),
        pat.steps_completed,
        rehab_walk::fall_reason(&pat.fall).unwrap_or_else(|| "no fall".into()),
        100.0 * (dmin / nominal - 1.0),
        100.0 * (dmax / nominal - 1.0),
        durs.iter().map(|d| format!("{d:.2}")).collect::<Vec<_>>().join(", "),
        cm(pat.max_cop_excess_m),
        cm(pat.steps.iter().map(|s| s.end_state_error).fold(0.0, f64::max)),
    );
    if drawn {
        let _ = writeln!(
            md,
            "![Fig. 7]({})\n\n![Fig. 9]({})\n",
            rel(&figs.join("fig7_rates.png"), &a.out),
            rel(&figs.join("fig9_planned_rate.png"), &a.out)
        );
    }

    let _ = writeln!(md, "## 5. Determinism, replay and timing\n");
    let _ = writeln!(
        md,
        "- The same `rehab walk --strategy op --profile {SIXTY} --log` twice: the two MCAP files are {}.\n\
         - `rehab replay` (controller re-run on the logged sensors): largest difference {:e} over {} ticks (OP 60 %), \
         {:e} over {} (TR 60 %), {:e} over {} (patient walk); text mismatches {}.\n\
         - Controller tick on this machine (build profile of this binary, {}): median {} ns, max {} ns (OP 60 % walk); \
         median {} ns, max {} ns (patient walk). Tick times are wall-clock and vary with the load.\n\
         - Stability grid, both strategies, {} x {} cells each (1 walk per stable cell, 2 otherwise), {} threads: \
         **{:.1} s** wall (target: < 60 s); with the second map at {} mm: {:.1} s.{}\n",
        if same { "byte-identical" } else { "DIFFERENT" },
        rep_op.max_abs_diff,
        rep_op.ticks,
        rep_tr.max_abs_diff,
        rep_tr.ticks,
        rep_pat.max_abs_diff,
        rep_pat.ticks,
        rep_op.text_mismatches + rep_tr.text_mismatches + rep_pat.text_mismatches,
        if cfg!(debug_assertions) { "debug" } else { "release" },
        op60.tick_median_ns,
        op60.tick_max_ns,
        pat.tick_median_ns,
        pat.tick_max_ns,
        levels.len(),
        lengths.len(),
        timing0.jobs,
        timing0.outcome_s,
        (1000.0 * a.extra_loss).round(),
        timing1.outcome_s,
        timing0.critical_s.map(|c| format!(" Critical-loss bisection of the loss-0 map: {c:.1} s (all of section 2-3: {total0:.1} s).")).unwrap_or_default()
    );
    let body = if a.no_rapier {
        None
    } else {
        Some(full_body_section(a, &mut md, jobs)?)
    };
    md.push_str(&super::results_campaigns::section(dir));
    claims_table(
        &mut md,
        &Claims {
            map: &map0,
            tr60: &tr60,
            pat: &pat,
            pat_note: "",
        },
        body.as_ref()
            .map(|b| Claims {
                map: &b.map,
                tr60: &b.tr60,
                pat: &b.pat,
                pat_note: &b.gains_note,
            })
            .as_ref(),
    );
    let _ = writeln!(
        md,
        "\n## What this shows and what it does not\n\n\
         The reduced plant reproduces the reference-level claims (TR's reference CoP leaves the sole when the \
         patient slows down, OP's never does and OP ends every step on its nominal state). Whether it reproduces \
         the stability boundaries is read off the maps above as they came out; the plant has no ankle-torque \
         limit, no angular momentum and no task priorities, which the notes expect to matter for the boundaries.\n"
    );
    std::fs::write(&a.out, md).map_err(|e| format!("cannot write {}: {e}", a.out.display()))?;
    eprintln!("wrote {}", a.out.display());
    Ok(())
}

/// What section 6 ran, for the claims table.
struct FullBody {
    map: Vec<CellResult>,
    tr60: WalkReport,
    pat: WalkReport,
    /// The push-gain sweep of the patient, for the claims table.
    gains_note: String,
}

/// The runs a plant's column of the claims table reads.
struct Claims<'a> {
    map: &'a [CellResult],
    tr60: &'a WalkReport,
    pat: &'a WalkReport,
    /// Appended to the patient walk's cell (the full body's push gains).
    pat_note: &'a str,
}

fn level_text(b: Option<f64>) -> String {
    b.map_or("at no level of the map".into(), |v| {
        format!("from {:.0} % up", 100.0 * v)
    })
}

/// `N of 10 steps, no fall` or `..., fell`.
fn walk_outcome(r: &WalkReport) -> String {
    let fell = rehab_walk::fall_reason(&r.fall).map_or("no fall", |_| "fell");
    format!("{} of 10 steps, {fell}", r.steps_completed)
}

/// The single supports' durations against the nominal 0.95 s:
/// `-8 % to +50 %`.
fn duration_span(r: &WalkReport) -> String {
    let durs: Vec<f64> = r.steps.iter().map(|s| s.duration_s).collect();
    if durs.is_empty() {
        return "no step completed".to_string();
    }
    let lo = durs.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = durs.iter().copied().fold(0.0, f64::max);
    format!(
        "{:+.0} % to {:+.0} %",
        100.0 * (lo / 0.95 - 1.0),
        100.0 * (hi / 0.95 - 1.0)
    )
}

/// One column of the claims table.
fn claim_cells(c: &Claims<'_>) -> [String; 5] {
    let span = duration_span(c.pat);
    [
        format!(
            "TR stable {}",
            level_text(boundary(c.map, StrategyKind::Tr, 10.0))
        ),
        format!(
            "OP stable {}; {} for drops <= 0.3 s",
            level_text(boundary(c.map, StrategyKind::Op, 10.0)),
            level_text(boundary(c.map, StrategyKind::Op, 0.3))
        ),
        format!(
            "{} after the first step, {} at most ({})",
            c.tr60
                .steps
                .first()
                .map_or("no step".to_string(), |s| cm(s.end_state_error)),
            cm(c.tr60
                .steps
                .iter()
                .map(|s| s.end_state_error)
                .fold(0.0, f64::max)),
            walk_outcome(c.tr60)
        ),
        format!("{}{}", walk_outcome(c.pat), c.pat_note),
        span,
    ]
}

/// The seed's claims beside each plant's, from the runs above.
fn claims_table(md: &mut String, reduced: &Claims<'_>, body: Option<&Claims<'_>>) {
    let seed = [
        "TR unstable below about 90 % of the nominal velocity",
        "OP stable down to about 70 %, and to 50 % for drops of 300 ms or less",
        "TR ends a 60 % step 8 cm from the nominal final state",
        "a 10-step walk with user-driven velocity changes of more than 50 %",
        "step durations varied by +-50 %",
    ];
    let r = claim_cells(reduced);
    let b = body.map(claim_cells);
    let _ = writeln!(md, "## Claims, side by side\n");
    md.push_str("| seed | reduced plant | full-body plant |\n|---|---|---|\n");
    for (k, claim) in seed.iter().enumerate() {
        let full = b.as_ref().map_or("not run", |b| b[k].as_str());
        let _ = writeln!(md, "| {claim} | {} | {full} |", r[k]);
    }
    md.push('\n');
}

/// `1-3`: the noise seeds, as a range.
fn seeds_text() -> String {
    match (NOISE_SEEDS.first(), NOISE_SEEDS.last()) {
        (Some(a), Some(b)) => format!("{a}-{b}"),
        _ => "none".into(),
    }
}

/// Every step walked (10) and no fall: on the rapier plant, standing again.
fn stood(r: &WalkReport) -> bool {
    !r.fell() && r.steps_completed == 10
}

/// `stands` or `falls after N`.
fn short_outcome(r: &WalkReport) -> String {
    if stood(r) {
        "stands".into()
    } else {
        format!("falls after {}", r.steps_completed)
    }
}

/// The double support's foot damping of the weak patient's noisy rows
/// (rad/(s m), `FootDampingGains::double_support_gain_rad_per_m_s`).
const DOUBLE_SUPPORT_DAMPING: f64 = 5.0;

/// The alternating wishes of a weak patient: the push bounded at 25 N m.
fn weak_patient() -> String {
    format!("torque:rates={RAPIER_PATIENT_RATES},gain=300,limit=25")
}

/// The settings of the weak patient read clean (`--reading dynamic`) with
/// `--set whole_body.foot_damping.double_support_gain_rad_per_m_s=`[`DOUBLE_SUPPORT_DAMPING`].
fn double_support_damped() -> Settings {
    let mut s = WalkSpec::default_settings(rehab_walk::Reading::Dynamic);
    s.whole_body.foot_damping.double_support_gain_rad_per_m_s = DOUBLE_SUPPORT_DAMPING;
    s
}

/// The full-body walks again, under the device's sensor noise, one per
/// seed of [`NOISE_SEEDS`]: a table, and the claims' note on the
/// patient-driven walk (how many seeds the pushing patient and its
/// injected wishes stand).
fn noise_table(md: &mut String, scheduled: &str) -> Result<String, String> {
    eprintln!("== full body: under sensor noise");
    let pushing = format!("torque:rates={RAPIER_PATIENT_RATES},gain=350");
    let gradual = format!("steps:rates={GRADUAL_RATES}");
    let weak = weak_patient();
    let damped = double_support_damped();
    let dynamic = rehab_walk::Reading::Dynamic;
    let eq5 = rehab_walk::Reading::Eq5;
    let plain = WalkSpec::default_settings;
    // (row, strategy, profile, reading, settings, how the claims' note
    // names it, if it does)
    let walks = [
        (
            "OP, nominal",
            StrategyKind::Op,
            "nominal",
            eq5,
            plain(eq5),
            None,
        ),
        ("TR, 60 %", StrategyKind::Tr, SIXTY, eq5, plain(eq5), None),
        ("OP, 60 %", StrategyKind::Op, SIXTY, eq5, plain(eq5), None),
        (
            "OP, the alternating patient pushing at 350",
            StrategyKind::Op,
            pushing.as_str(),
            eq5,
            plain(eq5),
            Some("the patient pushing at 350 stands"),
        ),
        (
            "OP, its wishes injected per step",
            StrategyKind::Op,
            scheduled,
            eq5,
            plain(eq5),
            Some("its wishes injected"),
        ),
        (
            "OP, gradual changes of pace injected per step",
            StrategyKind::Op,
            gradual.as_str(),
            eq5,
            plain(eq5),
            None,
        ),
        (
            "OP, the same wishes by a weak patient (gain 300, 25 N m), read clean",
            StrategyKind::Op,
            weak.as_str(),
            dynamic,
            plain(dynamic),
            Some("a weak patient (300, 25 N m) read clean"),
        ),
        (
            "the same, with the double support's foot damping",
            StrategyKind::Op,
            weak.as_str(),
            dynamic,
            damped,
            Some("the same with the double support's foot damping"),
        ),
    ];
    let n = rehab_sim::rapier::SensorNoise::DEVICE;
    let _ = writeln!(
        md,
        "\nThe same walks with the device's sensor noise (`rehab walk --noise-seed S`: encoders \
         {:e} rad, joint rates {} rad/s, gyroscope {} rad/s, accelerometer {} m/s^2, foot \
         force {} N, CoP {} mm, white per tick), seeds {}. Noiseless, each row above is one draw of a \
         chaotic plant; this is how the draws vary. The gradual schedule is `{gradual}`. The last \
         two rows are the alternating wishes of a weak patient, `{weak}` read by `--reading \
         dynamic`, without and with `--set whole_body.foot_damping.double_support_gain_rad_per_m_s={}` \
         (`docs/controller.md`, \"The double support's soles\"; off by default, and off in every \
         other row).\n",
        n.joint_position_rad,
        n.joint_velocity_rad_s,
        n.gyro_rad_s,
        n.accelerometer_m_s2,
        n.foot_force_n,
        1e3 * n.cop_m,
        seeds_text(),
        DOUBLE_SUPPORT_DAMPING
    );
    let heads: Vec<String> = NOISE_SEEDS.iter().map(|s| format!("seed {s}")).collect();
    let _ = writeln!(md, "| walk | {} | stand |", heads.join(" | "));
    let _ = writeln!(md, "|---|{}---|", "---|".repeat(NOISE_SEEDS.len()));
    let mut note = Vec::new();
    for (name, strategy, profile, reading, settings, noted) in walks {
        let mut cells = Vec::new();
        let mut count = 0;
        for seed in NOISE_SEEDS {
            let spec = WalkSpec {
                noise_seed: Some(seed),
                reading,
                settings,
                ..spec_on(PlantKind::Rapier, strategy, profile)
            };
            let r = walk(&spec, None, false)?;
            count += usize::from(stood(&r));
            cells.push(short_outcome(&r));
        }
        let _ = writeln!(
            md,
            "| {name} | {} | {count} of {} |",
            cells.join(" | "),
            NOISE_SEEDS.len()
        );
        if let Some(label) = noted {
            note.push(format!("{label} {count} of {}", NOISE_SEEDS.len()));
        }
    }
    Ok(note.join(", "))
}

/// Section 6: the experiments on the full-body rapier plant.
fn full_body_section(a: &ResultsArgs, md: &mut String, jobs: usize) -> Result<FullBody, String> {
    let logs = a.logs.join("rapier");
    std::fs::create_dir_all(&logs).map_err(|e| format!("cannot create {}: {e}", logs.display()))?;
    let on = |s, profile, name: &str| {
        walk(
            &spec_on(PlantKind::Rapier, s, profile),
            Some(&logs.join(format!("{name}.mcap"))),
            false,
        )
    };
    eprintln!("== full body: walks");
    let nominal = on(StrategyKind::Op, "nominal", "op_nominal")?;
    let tr60 = on(StrategyKind::Tr, SIXTY, "tr_60")?;
    let op60 = on(StrategyKind::Op, SIXTY, "op_60")?;
    let pat = on(StrategyKind::Op, &a.rapier_patient, "op_patient")?;
    let pat_once = on(StrategyKind::Op, RAPIER_PATIENT_ONCE, "op_patient_once")?;
    let pat_steady = on(StrategyKind::Op, RAPIER_PATIENT_STEADY, "op_patient_steady")?;
    // The patient's wishes as a schedule per step, without the push.
    let scheduled = format!("steps:rates={RAPIER_PATIENT_RATES}");
    let op_steps = on(StrategyKind::Op, &scheduled, "op_steps")?;
    let tr_steps = on(StrategyKind::Tr, &scheduled, "tr_steps")?;
    // The same wishes by a weak patient, read clean, with the double
    // support's foot damping (the demo's patient walk, noiseless).
    let weak = walk(
        &WalkSpec {
            reading: rehab_walk::Reading::Dynamic,
            settings: double_support_damped(),
            ..spec_on(PlantKind::Rapier, StrategyKind::Op, &weak_patient())
        },
        Some(&logs.join("op_weak_damped.mcap")),
        false,
    )?;
    eprintln!("== full body: stability map");
    let levels = stability::parse_range(&a.rapier_levels, "rapier-levels")?;
    let lengths = stability::parse_range(&a.rapier_lengths, "rapier-lengths")?;
    let both = [StrategyKind::Tr, StrategyKind::Op];
    let p = Protocol {
        start_s: 0.0,
        steps: 10,
        loss_m: 0.0,
        plant: PlantKind::Rapier,
    };
    let (map, timing) = stability::map(&both, &levels, &lengths, &p, false, jobs);
    let d = a.dir.join("stability_rapier");
    std::fs::create_dir_all(&d).map_err(|e| e.to_string())?;
    stability::write_csv(&d.join("stability.csv"), &map, false)?;
    let figs = a.dir.join("figures_rapier");
    let drawn = python::figures(&[&python::arg(&logs), "--out", &python::arg(&figs)])?
        & python::figures(&["stability", &python::arg(&d), "--plant", "rapier"])?;

    let _ = writeln!(md, "## 6. The full-body plant (rapier)\n");
    let _ = writeln!(
        md,
        "The same protocols on the full-body plant (`--plant rapier`), 10 steps each, from the nominal gait's \
         staggered stance; a walk that ends stands {stand} s more. The walk lands the nominal ten steps \
         within 1 cm of their footsteps and stands again. With the target velocity held through every \
         whole single support, online planning walks the ten steps and stands again at 90, 80, 70 and \
         60 %, and time rescaling falls at 70 % and below \
         (`crates/rehab-sim/tests/full_body_walk.rs`). The map's drops are partial: the rate is `level` \
         for the first `length` seconds of each single support and nominal after. There time rescaling \
         is the sturdier one on this plant, the reverse of the seed: after a drop, online planning \
         re-plans the rest of the step at the nominal rate, a shorter remaining time from a CoM that the \
         drop held back, and this robot does not walk steps faster than its nominal gait (a target rate \
         of 120 % held over every step falls after four landings, 110 % after nine); time rescaling \
         only stretches its \
         reference. The patient-driven walk is not the reduced plant's patient: with its gain of 1000 \
         N m s/rad against the guide's damping along the path (`T^T Kd T`, 80-210 N m s/rad) each \
         tick's Eq. (5) reading over-corrects the last (it falls in its second step), and its 150 % \
         steps are faster than this robot walks. The full-body patient is `{}`: Eq. (5) read on the \
         whole robot sets the step durations (slow steps slow, nominal ones nominal) through ten single \
         supports, and the walk falls in the tenth (at a push gain of 350 instead of 300 the same wish \
         walks the ten steps and stands: the second table); `{}`, who wants 70 % throughout, walks the ten steps \
         and stands again; `{}`, who slows down once, falls after seven. In the alternating patient's \
         traced fall the DCM overshoots sideways in the double supports before steps, the eighth and \
         ninth landings miss their footsteps by 3.8 cm outwards and 4.7 cm inwards, and the support \
         polygon stays on the footsteps: in the last single support `u_d` sits on an edge 4.6 cm \
         outside the real sole, which rolls over. The same wishes injected as a schedule, one rate \
         per whole single support and no push (`{scheduled}`), are the two rows after them: what the planner \
         does with the changes of pace alone. The last row is the demo's patient walk: the same wishes \
         by a weak patient, the push bounded at 25 N m (`{weak}`), read clean (`--reading dynamic`), \
         with the double support's foot damping (`--set \
         whole_body.foot_damping.double_support_gain_rad_per_m_s={DOUBLE_SUPPORT_DAMPING}`; `docs/controller.md`, \
         \"The double support's soles\"), which is off in every other row. The landing column is each \
         walk's farthest touchdown from its footstep (`landing_errors_m` of `rehab walk --json`). \
         `docs/controller.md` (\"Whole-body walk\") has the measurements and the known limits. These \
         rows are what the plant shows, not a tuning of it. The end-state error is the true CoM state \
         against the LIP's nominal end state of each single support (about 1-2 cm at the nominal rate: \
         the robot's CoM is not the LIP's); the double supports' reference CoP is blended from sole to \
         sole, outside their rectangle by design, so the excess column is over single supports.\n",
        a.rapier_patient,
        RAPIER_PATIENT_STEADY,
        RAPIER_PATIENT_ONCE,
        stand = rehab_sim::rapier::STAND_AFTER_S,
        weak = weak_patient(),
    );
    md.push_str("| walk | steps completed | fall | max reference CoP excess, single supports | max end-state error | farthest landing from its footstep | single-support durations (s) |\n|---|---|---|---|---|---|---|\n");
    md.push_str(&walk_row("OP, nominal", &nominal, true));
    md.push_str(&walk_row("TR, 60 %", &tr60, true));
    md.push_str(&walk_row("OP, 60 %", &op60, true));
    md.push_str(&walk_row("OP, patient torque", &pat, true));
    md.push_str(&walk_row(
        "OP, patient torque, 70 % throughout",
        &pat_steady,
        true,
    ));
    md.push_str(&walk_row(
        "OP, patient torque, slowing once",
        &pat_once,
        true,
    ));
    md.push_str(&walk_row(
        "OP, the patient's wishes injected per step",
        &op_steps,
        true,
    ));
    md.push_str(&walk_row(
        "TR, the patient's wishes injected per step",
        &tr_steps,
        true,
    ));
    md.push_str(&walk_row(
        "OP, the same wishes by a weak patient (gain 300, 25 N m), read clean, with the double support's foot damping",
        &weak,
        true,
    ));
    eprintln!("== full body: the patient's push gains");
    let _ = writeln!(
        md,
        "\nThe alternating patient (rates `{RAPIER_PATIENT_RATES}`) at other push gains: \
         the same wish, pushed harder or softer. Chaotic, as every walk on this plant: which gains \
         walk is not monotone.\n"
    );
    md.push_str("| push gain (N m s/rad) | steps completed | fall | max end-state error | single-support durations (s) |\n|---|---|---|---|---|\n");
    let mut walked = Vec::new();
    for g in RAPIER_PATIENT_GAINS {
        let profile = format!("torque:rates={RAPIER_PATIENT_RATES},gain={g}");
        let r = walk(
            &spec_on(PlantKind::Rapier, StrategyKind::Op, &profile),
            None,
            false,
        )?;
        let durs: Vec<String> = r
            .steps
            .iter()
            .map(|s| format!("{:.2}", s.duration_s))
            .collect();
        let _ = writeln!(
            md,
            "| {g} | {} | {} | {} | {} |",
            r.steps_completed,
            rehab_walk::fall_reason(&r.fall).unwrap_or_else(|| "no".into()),
            cm(r.steps
                .iter()
                .map(|s| s.end_state_error)
                .fold(0.0, f64::max)),
            durs.join(", ")
        );
        if stood(&r) {
            walked.push(format!("{g}"));
        }
    }
    let noise = noise_table(md, &scheduled)?;
    let gains_note = format!(
        "; pushing at gains of {}: {} of {} walk the ten steps and stand{}; the same wishes injected \
         per step, no push: OP {}, TR {}; by a weak patient (300, 25 N m) read clean with the double \
         support's foot damping: {} (single supports {}); under the device's sensor noise (seeds {}): {}",
        RAPIER_PATIENT_GAINS
            .iter()
            .map(|g| format!("{g}"))
            .collect::<Vec<_>>()
            .join(", "),
        walked.len(),
        RAPIER_PATIENT_GAINS.len(),
        if walked.is_empty() {
            String::new()
        } else {
            format!(" (at {})", walked.join(", "))
        },
        walk_outcome(&op_steps),
        walk_outcome(&tr_steps),
        walk_outcome(&weak),
        duration_span(&weak),
        seeds_text(),
        noise
    );
    let _ = writeln!(
        md,
        "\nStability map, {} x {} cells per strategy, {} threads, {:.1} s wall. `S` stable, `F` fell \
         (no `helped` class on the full body: its feet cannot be given more reach).\n",
        levels.len(),
        lengths.len(),
        timing.jobs,
        timing.outcome_s
    );
    for (s, name) in [(StrategyKind::Tr, "TR"), (StrategyKind::Op, "OP")] {
        let _ = writeln!(md, "**{name}**: {}\n", counts(&map, s));
        md.push_str(&map_table(&map, s, &levels, &lengths));
        md.push('\n');
    }
    if drawn {
        let _ = writeln!(
            md,
            "![full-body stability map]({})\n\n![full-body Figs. 3 and 5]({})\n\n\
             ![feet loads and the lateral CoP of the full-body patient walk]({})\n",
            rel(&d.join("stability.png"), &a.out),
            rel(&figs.join("fig3_5_cop_com_y.png"), &a.out),
            rel(&figs.join("feet_loads.png"), &a.out)
        );
    }
    Ok(FullBody {
        map,
        tr60,
        pat,
        gains_note,
    })
}
