//! `rehab walk`: one walk of the controller on a plant (the reduced LIP
//! plant of `rehab_sim::lip`, or the full-body rapier plant of
//! `rehab_sim::rapier` with the executive's walk law; the walk itself is
//! `rehab_walk`'s, shared with Python and the campaigns), a progress line
//! per step on stderr (on the full body with the swing sole's drag, see
//! `rehab_sim::lip::SwingDrag`), an optional JSON summary on stdout and an
//! optional MCAP log (`--log`) of every tick with the run's parameters as
//! metadata. The same command gives the same log bytes: the log holds
//! controller time only, never wall-clock time.
use std::path::{Path, PathBuf};

use clap::Args;
use rehab_control::Settings;
use rehab_sim::lip::WalkReport;
use rehab_walk::{
    fall_reason, summary_json, PatientBody, PlantKind, Push, Reading, StrategyKind, WalkSpec,
};

/// One `--set PATH=VALUE`: a setting of the tree
/// ([`rehab_control::Settings::set`]), checked when it is parsed.
#[derive(Clone, Debug, PartialEq)]
pub struct SetArg(pub String);

impl SetArg {
    /// `PATH=VALUE`, checked against the settings tree.
    ///
    /// # Errors
    /// Not an assignment, an unknown path (its neighbours listed) or a
    /// wrong type, in words.
    pub fn parse(text: &str) -> Result<Self, String> {
        Settings::default()
            .set(text)
            .map_err(|e| format!("--set {text}: {e}"))?;
        Ok(Self(text.to_string()))
    }
}

#[derive(Args, Clone, Debug)]
pub struct WalkArgs {
    /// Plant: `lip` (reduced) or `rapier` (full body).
    #[arg(long, value_enum, default_value_t = PlantKind::Lip)]
    pub plant: PlantKind,
    /// Reference strategy.
    #[arg(long, value_enum, default_value_t = StrategyKind::Op)]
    pub strategy: StrategyKind,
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
    #[arg(long, value_enum, default_value_t = Reading::Eq5)]
    pub reading: Reading,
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
    /// Full body only: a settings file (TOML, any subset of the tree that
    /// `rehab config --defaults` prints). Applied after `--reading`.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Full body only: one setting, `PATH=VALUE` (repeatable, applied
    /// after `--config`; e.g. `whole_body.toe_off_rad=0.04`; the paths and
    /// units are in docs/settings.md, a wrong path lists its neighbours).
    /// The log keeps the effective settings.
    #[arg(long = "set", value_name = "PATH=VALUE", value_parser = SetArg::parse)]
    pub set: Vec<SetArg>,
    /// Full body only: the exoskeleton with another patient,
    /// `HEIGHT,MASS[,STEP]` (m, kg, m; the step 0.16 m if not given), on
    /// its own nominal gait (docs/controller.md, "Other patients"). The log
    /// and the JSON summary keep it.
    #[arg(long, value_name = "HEIGHT,MASS[,STEP]", value_parser = parse_patient)]
    pub patient: Option<PatientBody>,
    /// Full body only: push the pelvis, `FORCE_N,DIRECTION_DEG,AT_S[,DURATION_S]`
    /// (horizontal, world frame: 0 deg forward, 90 deg to the left; from
    /// AT_S after the start, 0.2 s if no duration; repeatable).
    #[arg(long, value_name = "FORCE_N,DIRECTION_DEG,AT_S[,DURATION_S]", value_parser = parse_push)]
    pub push: Vec<Push>,
}

/// The spec of `rehab walk` arguments.
///
/// # Errors
/// A `--config` file that cannot be read or is refused, or a `--set`
/// the settings refuse.
pub fn spec_of_args(a: &WalkArgs) -> Result<WalkSpec, String> {
    let mut settings = Settings::default();
    settings.whole_body.read_swing_inertia = a.reading == Reading::Dynamic;
    if let Some(path) = &a.config {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("--config {}: {e}", path.display()))?;
        settings
            .merge_toml(&text, &format!("--config {}", path.display()))
            .map_err(|e| format!("--config {}: {e}", path.display()))?;
    }
    for SetArg(text) in &a.set {
        settings
            .set(text)
            .map_err(|e| format!("--set {text}: {e}"))?;
    }
    Ok(WalkSpec {
        plant: a.plant,
        strategy: a.strategy,
        steps: a.steps,
        profile: a.profile.clone(),
        loss_m: a.loss,
        planner_aware: a.planner_aware,
        reading: a.reading,
        noise_seed: a.noise_seed,
        settings,
        patient: a.patient,
        pushes: a.push.clone(),
    })
}

/// `--push`'s parser: [`Push::parse`] with the flag named.
fn parse_push(text: &str) -> Result<Push, String> {
    Push::parse(text).map_err(|e| format!("--push {text}: {e}"))
}

/// `--patient`'s parser: [`PatientBody::parse`] with the flag named.
fn parse_patient(text: &str) -> Result<PatientBody, String> {
    PatientBody::parse(text).map_err(|e| format!("--patient {text}: {e}"))
}

/// Runs the walk of `spec`, logging to `log` if given, with a progress line
/// per step on stderr if `progress`.
///
/// # Errors
/// See [`rehab_walk::walk`].
pub fn walk(spec: &WalkSpec, log: Option<&Path>, progress: bool) -> Result<WalkReport, String> {
    let cfg = spec.config()?;
    let nominal = cfg.gait.single_support_s;
    rehab_walk::walk(spec, log, &mut |d| {
        if let (Some(s), true) = (d.step_done, progress) {
            let (g, e) = (s.swing_drag, s.support_edge);
            let drag = clause(g.seconds, || {
                format!(
                    ", swing sole on the ground {:.3} s mid-swing (up to {:.0} N)",
                    g.seconds, g.peak_n
                )
            });
            let edge = clause(e.seconds, || {
                format!(
                    ", support sole on its edge {:.3} s (at most {:.3} s at once)",
                    e.seconds, e.longest_s
                )
            });
            eprintln!(
                "step {:>3}/{}: {:.3} s ({:+.0} % of nominal), end-state error {:.4}{drag}{edge}",
                s.step,
                cfg.steps,
                s.duration_s,
                100.0 * (s.duration_s / nominal - 1.0),
                s.end_state_error
            );
        }
    })
}

/// A progress line's clause about a time of the step (s): the text when
/// the time is positive, nothing otherwise.
fn clause(seconds: f64, text: impl FnOnce() -> String) -> String {
    if seconds > 0.0 {
        text()
    } else {
        String::new()
    }
}

pub fn run(a: &WalkArgs) -> Result<(), String> {
    let spec = spec_of_args(a)?;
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
        let s = spec_of_args(&cli.walk)?;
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
        assert_eq!(s.strategy, StrategyKind::Tr);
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
        assert_eq!(s.reading, Reading::Dynamic);
        assert_eq!(
            s.config().unwrap().controller.reading_filter_s,
            rehab_walk::spec::DYNAMIC_READING_FILTER_S
        );
        let mut m = s.metadata();
        assert_eq!(WalkSpec::from_metadata(&m).unwrap(), s);
        let eq5 = spec(&["--plant", "rapier"]).unwrap();
        assert_eq!(eq5.config().unwrap().controller.reading_filter_s, 0.0);
        m.remove("reading");
        assert_eq!(WalkSpec::from_metadata(&m).unwrap().reading, Reading::Eq5);
        m.insert("reading".into(), "clean".into());
        assert!(WalkSpec::from_metadata(&m)
            .unwrap_err()
            .contains("unknown reading"));
    }

    /// `--config` then `--set`, in that order, after the reading's; the log
    /// keeps the effective tree and gives it back; a log of the gains by
    /// name (before the tree) reads into the same settings.
    #[test]
    fn settings_come_from_the_file_then_the_sets_and_the_log_keeps_them() {
        let dir = std::env::temp_dir().join(format!("rehab-walk-settings-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("walk.toml");
        std::fs::write(
            &file,
            "[whole_body]\ntoe_off_rad = 0.04\n[whole_body.foot_damping]\ndouble_support_gain_rad_per_m_s = 5\n",
        )
        .unwrap();
        let s = spec(&[
            "--plant",
            "rapier",
            "--reading",
            "dynamic",
            "--config",
            file.to_str().unwrap(),
            "--set",
            "whole_body.toe_off_rad=0.03",
        ])
        .unwrap();
        let g = s.walk_gains();
        assert_eq!(g.toe_off_rad, 0.03, "--set after --config");
        assert_eq!(g.foot_damping.double_support_gain_rad_per_m_s, 5.0);
        assert!(g.read_swing_inertia, "the reading's, kept");
        assert_eq!(s.settings_changed().len(), 2, "{:?}", s.settings_changed());
        let mut m = s.metadata();
        assert_eq!(WalkSpec::from_metadata(&m).unwrap(), s);
        m.remove("settings");
        m.insert(
            "gains".into(),
            "toe_off_rad=0.03,foot_damping.double_support_gain_rad_per_ms=5.0".into(),
        );
        assert_eq!(
            WalkSpec::from_metadata(&m).unwrap(),
            s,
            "a log of gains by name"
        );
        m.insert("gains".into(), "no_such=1".into());
        assert!(WalkSpec::from_metadata(&m).unwrap_err().contains("no_such"));

        assert!(spec(&["--set", "whole_body.toe_off_rad=0.03"])
            .unwrap_err()
            .contains("need --plant rapier"));
        assert!(spec(&["--plant", "rapier", "--set", "whole_body.toe_of=1"])
            .unwrap_err()
            .contains("whole_body.toe_off_rad"));
        assert!(
            spec(&["--plant", "rapier", "--config", "/nonexistent.toml"])
                .unwrap_err()
                .contains("--config /nonexistent.toml")
        );
        std::fs::write(&file, "[whole_body]\ntoe_off = 1\n").unwrap();
        assert!(
            spec(&["--plant", "rapier", "--config", file.to_str().unwrap()])
                .unwrap_err()
                .contains("whole_body.toe_off")
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
