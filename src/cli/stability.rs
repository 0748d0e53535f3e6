//! `rehab stability`: the seed's stability protocol (section IV-A, Fig. 6)
//! on the reduced plant. Each cell is a 10-step walk whose target rate is a
//! square wave of `level` (1 = nominal) lasting `length` s from `start` s
//! into every single support, injected in place of Eq. (5). Outcomes:
//!
//! - `stable`: no fall with the plant's reachable CoP (the feet shrunk by
//!   `--loss` per side, 0 by default);
//! - `helped`: falls there, but not when the plant may put its CoP
//!   [`HELP_REACH_M`] = 1 cm further on every side of each foot (loss
//!   `--loss - 0.01`), with the controller unaware of it: a bounded extra
//!   moment standing in for the practitioner's finger on each handle
//!   (about 150 kg x 9.81 x 0.01 m = 15 N m);
//! - `fell`: falls in both;
//! - `infeasible`: `level x length > T_ss - start` (the wave would outlast
//!   the nominal single support, `sigma* <= L_max` is broken: the seed's
//!   white cells); not run.
//!
//! Falls are the plant's criterion: the reduced plant's
//! (`rehab_sim::lip::LipPlant`: the DCM outside the feet at a touchdown or
//! at the end) or, with `--plant rapier`, the full body's (pelvis tilt above
//! 45 deg or pelvis below 0.5 m, `rehab_sim::rapier::run_full_body_walk`).
//! On the full body there is no `helped` class: its feet cannot be given
//! more reach, so a cell is `stable` or `fell`.
//!
//! `--critical-cop-loss` adds, per cell, the largest loss of reachable CoP
//! per side (m, bisection over [0, 5 cm] to 1 mm, assuming falling is
//! monotone in the loss) at which the walk still does not fall, twice:
//! `critical_cop_loss_unaware_m` with the controller's references assuming
//! the full polygon, and `critical_cop_loss_aware_m` with the controller's
//! polygon shrunk by the loss too (`GaitParams::cop_margin_m` + loss; a loss
//! for which no nominal cycle exists counts as a fall). A value of 0.05
//! means "at least 5 cm"; 0 means it falls without any loss.
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use clap::{Args, ValueEnum};
use rehab_core::gait::GaitParams;
use rehab_sim::lip::{run_walk, Patient, SquareWave, WalkConfig};

use rehab_walk::{PlantKind, StrategyKind};

/// Extra reachable CoP per side that stands in for the practitioner's help (m).
pub const HELP_REACH_M: f64 = 0.01;
/// Upper end of the critical-loss bisection (m).
pub const CRITICAL_MAX_M: f64 = 0.05;
/// Resolution of the critical-loss bisection (m).
pub const CRITICAL_TOL_M: f64 = 0.001;

/// Which strategies to map.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum StrategyChoice {
    /// Time rescaling only.
    Tr,
    /// Online planning only.
    Op,
    /// Both (TR left, OP right in the figure).
    Both,
}

#[derive(Args, Clone, Debug)]
pub struct StabilityArgs {
    /// Plant: `lip` (reduced) or `rapier` (full body, about 2-4 s of a core per walk in the dev profile).
    #[arg(long, value_enum, default_value_t = PlantKind::Lip)]
    pub plant: PlantKind,
    /// Strategies.
    #[arg(long, value_enum, default_value_t = StrategyChoice::Both)]
    pub strategy: StrategyChoice,
    /// Levels of the square wave, `first:last:step` (1 = nominal rate).
    #[arg(long, default_value = "0.4:1.0:0.05")]
    pub levels: String,
    /// Lengths of the square wave, `first:last:step` (s).
    #[arg(long, default_value = "0.1:1.0:0.1")]
    pub lengths: String,
    /// Start of the wave in each single support (s).
    #[arg(long, default_value_t = 0.0)]
    pub start: f64,
    /// Steps per walk.
    #[arg(long, default_value_t = 10)]
    pub steps: usize,
    /// Loss of reachable CoP per side of the plant's feet for the outcome (m).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub loss: f64,
    /// Output directory (stability.csv, stability.png).
    #[arg(long)]
    pub out: PathBuf,
    /// Also bisect the critical loss of reachable CoP per cell.
    #[arg(long)]
    pub critical_cop_loss: bool,
    /// Worker threads (default: the cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Do not draw stability.png.
    #[arg(long)]
    pub no_png: bool,
    /// Full body only: walk every cell under the device's sensor noise,
    /// seeds 1 to N, as a campaign (`rehab campaign`, docs/campaigns.md):
    /// OUT/campaign holds the walks (a rerun resumes) and its report the
    /// probability of standing per cell with its 95 % interval.
    #[arg(long, value_name = "N")]
    pub seeds: Option<u64>,
}

/// Outcome of a cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// No fall.
    Stable,
    /// Falls, but not with the extra reach.
    Helped,
    /// Falls even with the extra reach.
    Fell,
    /// Not run: the wave outlasts the single support.
    Infeasible,
}

impl Outcome {
    /// CSV name.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Stable => "stable",
            Outcome::Helped => "helped",
            Outcome::Fell => "fell",
            Outcome::Infeasible => "infeasible",
        }
    }
}

/// One cell of the map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cell {
    /// Strategy.
    pub strategy: StrategyKind,
    /// Level of the wave.
    pub level: f64,
    /// Length of the wave (s).
    pub length_s: f64,
}

/// A mapped cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellResult {
    /// The cell.
    pub cell: Cell,
    /// Its outcome.
    pub outcome: Outcome,
    /// Critical losses (m): planner unaware, aware.
    pub critical_m: Option<[f64; 2]>,
}

/// The protocol's fixed settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Protocol {
    /// Start of the wave (s).
    pub start_s: f64,
    /// Steps per walk.
    pub steps: usize,
    /// Plant loss for the outcome (m).
    pub loss_m: f64,
    /// The plant the walks run on.
    pub plant: PlantKind,
}

/// `first:last:step` into values (at most 1000).
pub fn parse_range(spec: &str, what: &str) -> Result<Vec<f64>, String> {
    let parts: Vec<&str> = spec.split(':').collect();
    let nums: Result<Vec<f64>, _> = parts.iter().map(|p| p.trim().parse::<f64>()).collect();
    let bad = || format!("--{what} '{spec}': expected first:last:step, e.g. 0.4:1.0:0.05");
    let nums = nums.map_err(|_| bad())?;
    let [a, b, step] = nums[..] else {
        return Err(bad());
    };
    if !(a.is_finite() && b.is_finite() && step.is_finite() && a > 0.0 && b >= a && step > 0.0) {
        return Err(format!(
            "--{what} '{spec}': need 0 < first <= last and step > 0"
        ));
    }
    let n = ((b - a) / step + 1e-9).floor() as usize + 1;
    if n > 1000 {
        return Err(format!("--{what} '{spec}': {n} values, at most 1000"));
    }
    Ok((0..n)
        .map(|i| ((a + i as f64 * step) * 1e9).round() / 1e9)
        .collect())
}

fn config(c: &Cell, p: &Protocol, loss: f64, aware: bool) -> WalkConfig {
    let gait = GaitParams::default();
    let gait = if aware {
        GaitParams {
            cop_margin_m: gait.cop_margin_m + loss,
            ..gait
        }
    } else {
        gait
    };
    WalkConfig {
        steps: p.steps,
        strategy: c.strategy.strategy(),
        patient: Patient::Injected(SquareWave {
            level: c.level,
            start_s: p.start_s,
            length_s: c.length_s,
        }),
        gait,
        reachable_loss_m: loss,
        ..WalkConfig::default()
    }
}

/// Whether the walk of `c` falls with the plant's loss `loss` (a walk that
/// cannot be built counts as a fall).
pub fn falls(c: &Cell, p: &Protocol, loss: f64, aware: bool) -> bool {
    let cfg = config(c, p, loss, aware);
    match p.plant {
        PlantKind::Lip => run_walk(&cfg),
        PlantKind::Rapier => full_body()
            .and_then(|(model, gait)| rehab_sim::rapier::run_full_body_walk(&cfg, model, gait)),
    }
    .map(|r| r.fell())
    .unwrap_or(true)
}

/// The model and gait of the full-body plant, loaded once.
fn full_body() -> Result<
    (
        &'static rehab_core::kinematics::Model,
        &'static rehab_hal::NominalGait,
    ),
    String,
> {
    static BODY: std::sync::OnceLock<
        Result<(rehab_core::kinematics::Model, rehab_hal::NominalGait), String>,
    > = std::sync::OnceLock::new();
    match BODY.get_or_init(rehab_walk::full_body) {
        Ok((m, g)) => Ok((m, g)),
        Err(e) => Err(e.clone()),
    }
}

/// Whether the wave fits in the nominal single support.
pub fn feasible(c: &Cell, p: &Protocol) -> bool {
    c.level * c.length_s <= GaitParams::default().single_support_s - p.start_s + 1e-9
}

/// The outcome of a cell.
pub fn outcome(c: &Cell, p: &Protocol) -> Outcome {
    if !feasible(c, p) {
        Outcome::Infeasible
    } else if !falls(c, p, p.loss_m, false) {
        Outcome::Stable
    } else if p.plant == PlantKind::Lip && !falls(c, p, p.loss_m - HELP_REACH_M, false) {
        Outcome::Helped
    } else {
        Outcome::Fell
    }
}

/// The largest loss in [0, CRITICAL_MAX_M] found not to fall (bisection).
pub fn critical_loss(c: &Cell, p: &Protocol, aware: bool) -> f64 {
    if falls(c, p, 0.0, aware) {
        return 0.0;
    }
    if !falls(c, p, CRITICAL_MAX_M, aware) {
        return CRITICAL_MAX_M;
    }
    let (mut lo, mut hi) = (0.0, CRITICAL_MAX_M);
    for _ in 0..32 {
        if hi - lo <= CRITICAL_TOL_M {
            break;
        }
        let mid = 0.5 * (lo + hi);
        if falls(c, p, mid, aware) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    lo
}

/// `f` over `items` on `jobs` threads, results in order, with a progress bar.
pub fn par_map<T: Sync, R: Send>(
    items: &[T],
    jobs: usize,
    label: &str,
    f: impl Fn(&T) -> R + Sync,
) -> Vec<R> {
    let bar = indicatif::ProgressBar::new(items.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg} [{bar:40}] {pos}/{len} cells, {elapsed} elapsed, eta {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar.set_message(label.to_string());
    let next = AtomicUsize::new(0);
    let out: Mutex<Vec<Option<R>>> = Mutex::new((0..items.len()).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..jobs.max(1) {
            let (next, out, f, bar) = (&next, &out, &f, &bar);
            // The controller is large: give each worker a roomy stack.
            let _ = std::thread::Builder::new()
                .stack_size(64 << 20)
                .spawn_scoped(s, move || loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(item) = items.get(i) else { break };
                    let r = f(item);
                    if let Ok(mut o) = out.lock() {
                        o[i] = Some(r);
                    }
                    bar.inc(1);
                });
        }
    });
    bar.finish_and_clear();
    out.into_inner()
        .unwrap_or_default()
        .into_iter()
        .flatten()
        .collect()
}

/// What a map took.
#[derive(Clone, Debug, Default)]
pub struct MapTiming {
    /// Wall time of the outcome grid (s).
    pub outcome_s: f64,
    /// Wall time of the critical-loss grid (s), if run.
    pub critical_s: Option<f64>,
    /// Threads.
    pub jobs: usize,
}

/// Maps the cells of `strategies` x `levels` x `lengths`.
pub fn map(
    strategies: &[StrategyKind],
    levels: &[f64],
    lengths: &[f64],
    p: &Protocol,
    critical: bool,
    jobs: usize,
) -> (Vec<CellResult>, MapTiming) {
    let mut cells = Vec::new();
    for &strategy in strategies {
        for &level in levels {
            for &length_s in lengths {
                cells.push(Cell {
                    strategy,
                    level,
                    length_s,
                });
            }
        }
    }
    let t0 = Instant::now();
    let outcomes = par_map(&cells, jobs, "outcomes", |c| outcome(c, p));
    let mut timing = MapTiming {
        outcome_s: t0.elapsed().as_secs_f64(),
        critical_s: None,
        jobs,
    };
    let criticals = if critical {
        let t1 = Instant::now();
        let runnable: Vec<(Cell, bool)> = cells
            .iter()
            .filter(|c| feasible(c, p))
            .flat_map(|c| [(*c, false), (*c, true)])
            .collect();
        let losses = par_map(&runnable, jobs, "critical CoP loss", |(c, aware)| {
            critical_loss(c, p, *aware)
        });
        timing.critical_s = Some(t1.elapsed().as_secs_f64());
        let mut it = losses.chunks(2);
        cells
            .iter()
            .map(|c| {
                if feasible(c, p) {
                    it.next().map(|l| [l[0], l[1]])
                } else {
                    None
                }
            })
            .collect()
    } else {
        vec![None; cells.len()]
    };
    let results = cells
        .iter()
        .zip(outcomes)
        .zip(criticals)
        .map(|((c, o), k)| CellResult {
            cell: *c,
            outcome: o,
            critical_m: k,
        })
        .collect();
    (results, timing)
}

/// Writes `stability.csv`.
pub fn write_csv(path: &Path, results: &[CellResult], critical: bool) -> Result<(), String> {
    let mut s = String::from("strategy,level,length_s,outcome");
    if critical {
        s.push_str(",critical_cop_loss_unaware_m,critical_cop_loss_aware_m");
    }
    s.push('\n');
    for r in results {
        s.push_str(&format!(
            "{},{},{},{}",
            r.cell.strategy.name(),
            r.cell.level,
            r.cell.length_s,
            r.outcome.name()
        ));
        if critical {
            match r.critical_m {
                Some([u, a]) => s.push_str(&format!(",{u:.4},{a:.4}")),
                None => s.push_str(",,"),
            }
        }
        s.push('\n');
    }
    let mut f =
        std::fs::File::create(path).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    f.write_all(s.as_bytes())
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// The strategies of a choice, TR first.
pub fn strategies(c: StrategyChoice) -> Vec<StrategyKind> {
    match c {
        StrategyChoice::Tr => vec![StrategyKind::Tr],
        StrategyChoice::Op => vec![StrategyKind::Op],
        StrategyChoice::Both => vec![StrategyKind::Tr, StrategyKind::Op],
    }
}

/// Default worker count: the cores.
pub fn default_jobs() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
}

/// Checks the arguments into a protocol and grid.
pub fn prepare(a: &StabilityArgs) -> Result<(Protocol, Vec<f64>, Vec<f64>), String> {
    if a.plant == PlantKind::Rapier && (a.loss != 0.0 || a.critical_cop_loss) {
        return Err(
            "--plant rapier: --loss and --critical-cop-loss are reduced-plant settings (the full body's feet are its own)"
                .into(),
        );
    }
    let levels = parse_range(&a.levels, "levels")?;
    let lengths = parse_range(&a.lengths, "lengths")?;
    if !(a.start.is_finite() && a.start >= 0.0) {
        return Err(format!("--start must be >= 0, got {}", a.start));
    }
    if a.steps == 0 || a.steps > rehab_walk::MAX_STEPS {
        return Err(format!("--steps must be in 1..={}", rehab_walk::MAX_STEPS));
    }
    if !(a.loss.is_finite() && a.loss > -0.02 && a.loss < 0.03) {
        return Err(format!("--loss must be in (-0.02, 0.03) m, got {}", a.loss));
    }
    if a.jobs == Some(0) {
        return Err("--jobs must be >= 1".into());
    }
    Ok((
        Protocol {
            start_s: a.start,
            steps: a.steps,
            loss_m: a.loss,
            plant: a.plant,
        },
        levels,
        lengths,
    ))
}

/// The campaign of the map over noise seeds `1..=seeds`: one row per
/// feasible cell, times the seeds.
pub fn campaign_spec(
    a: &StabilityArgs,
    p: &Protocol,
    levels: &[f64],
    lengths: &[f64],
    seeds: u64,
) -> String {
    let mut t = format!(
        "# rehab stability --plant {} --seeds {seeds}: the seed's Fig. 6 protocol\n\
         # (the rate at a level for a length from {:?} s into every single support)\n\
         # under the device's sensor noise.\n\
         [campaign]\nname = \"stability-{}\"\ntimeout_s = 900\n\n\
         [walk]\nplant = \"{}\"\nsteps = {}\nprofile = \"square:start={:?}\"\n\n\
         [factors]\nnoise_seed = {{ first = 1, count = {seeds} }}\n",
        a.plant.name(),
        p.start_s,
        a.plant.name(),
        a.plant.name(),
        p.steps,
        p.start_s,
    );
    for s in strategies(a.strategy) {
        for &level in levels {
            for &length_s in lengths {
                let c = Cell {
                    strategy: s,
                    level,
                    length_s,
                };
                if feasible(&c, p) {
                    t.push_str(&format!(
                        "\n[[rows]]\nstrategy = \"{}\"\n\"profile.level\" = {level:?}\n\"profile.length\" = {length_s:?}\n",
                        s.name()
                    ));
                }
            }
        }
    }
    t
}

/// `--seeds`: the map as a campaign, run by the campaign engine.
fn run_seeded(
    a: &StabilityArgs,
    p: &Protocol,
    levels: &[f64],
    lengths: &[f64],
    seeds: u64,
) -> Result<(), String> {
    if a.plant != PlantKind::Rapier {
        return Err("--seeds draws the full body's sensor noise: it needs --plant rapier".into());
    }
    if seeds == 0 {
        return Err("--seeds must be >= 1".into());
    }
    let spec = a.out.join("campaign.toml");
    std::fs::write(&spec, campaign_spec(a, p, levels, lengths, seeds))
        .map_err(|e| format!("cannot write {}: {e}", spec.display()))?;
    let mut args = vec![
        "run".to_string(),
        spec.display().to_string(),
        "--out".to_string(),
        a.out.join("campaign").display().to_string(),
    ];
    if let Some(j) = a.jobs {
        args.extend(["--workers".to_string(), j.to_string()]);
    }
    let probe = "import pyarrow, tqdm, rehab._rehab, rehab.campaign";
    match super::python::module("rehab.campaign", probe, &args)? {
        None => Err("--seeds runs a campaign: no python with the rehab wheel, pyarrow and tqdm found (`pip install .[campaign]`, or set REHAB_PYTHON)".into()),
        Some(0) => Ok(()),
        Some(code) => Err(format!("the campaign ended with exit status {code} (its table is in {})", a.out.join("campaign").display())),
    }
}

pub fn run(a: &StabilityArgs) -> Result<(), String> {
    let (p, levels, lengths) = prepare(a)?;
    std::fs::create_dir_all(&a.out)
        .map_err(|e| format!("cannot create {}: {e}", a.out.display()))?;
    if let Some(seeds) = a.seeds {
        return run_seeded(a, &p, &levels, &lengths, seeds);
    }
    let jobs = a.jobs.unwrap_or_else(default_jobs);
    let (results, timing) = map(
        &strategies(a.strategy),
        &levels,
        &lengths,
        &p,
        a.critical_cop_loss,
        jobs,
    );
    let csv = a.out.join("stability.csv");
    write_csv(&csv, &results, a.critical_cop_loss)?;
    for s in strategies(a.strategy) {
        let count = |o: Outcome| {
            results
                .iter()
                .filter(|r| r.cell.strategy == s && r.outcome == o)
                .count()
        };
        eprintln!(
            "{}: {} stable, {} helped, {} fell, {} infeasible",
            s.name().to_uppercase(),
            count(Outcome::Stable),
            count(Outcome::Helped),
            count(Outcome::Fell),
            count(Outcome::Infeasible)
        );
    }
    eprintln!(
        "{} cells on {} threads: outcomes in {:.1} s{}; wrote {}",
        results.len(),
        jobs,
        timing.outcome_s,
        timing
            .critical_s
            .map(|t| format!(", critical losses in {t:.1} s"))
            .unwrap_or_default(),
        csv.display()
    );
    if !a.no_png {
        super::python::figures(&[
            "stability",
            &super::python::arg(&a.out),
            "--plant",
            a.plant.name(),
        ])?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges() {
        assert_eq!(parse_range("0.4:1.0:0.05", "levels").unwrap().len(), 13);
        assert_eq!(
            parse_range("0.1:1.0:0.1", "lengths").unwrap(),
            vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
        );
        assert_eq!(parse_range("0.5:0.5:0.1", "levels").unwrap(), vec![0.5]);
        for bad in [
            "0.4:1.0",
            "a:1:0.1",
            "1.0:0.4:0.1",
            "0.4:1.0:0",
            "0:1:0.1",
            "0.1:1000:0.1",
        ] {
            assert!(parse_range(bad, "levels").is_err(), "{bad}");
        }
    }

    #[test]
    fn infeasible_cells_are_the_waves_longer_than_the_step() {
        let p = Protocol {
            start_s: 0.0,
            steps: 10,
            loss_m: 0.0,
            plant: PlantKind::Lip,
        };
        let c = |level, length_s| Cell {
            strategy: StrategyKind::Op,
            level,
            length_s,
        };
        assert!(feasible(&c(0.9, 1.0), &p));
        assert!(!feasible(&c(1.0, 1.0), &p));
        assert_eq!(outcome(&c(1.0, 1.0), &p), Outcome::Infeasible);
        assert!(!feasible(&c(0.9, 1.0), &Protocol { start_s: 0.2, ..p }));
    }
}
