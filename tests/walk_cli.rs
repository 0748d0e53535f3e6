//! The `rehab walk`, `rehab replay` and `rehab stability` commands, run as
//! a user would (the built binary): argument errors, log determinism,
//! replay, and a small stability grid.
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn rehab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rehab"))
        .args(args)
        .output()
        .expect("run rehab")
}

/// `rehab walk --plant rapier ... --log log` with `args`; must succeed.
fn rapier_walk_logged(log: &Path, args: &[&str]) -> Output {
    let mut all = vec!["walk", "--plant", "rapier", "--log", log.to_str().unwrap()];
    all.extend_from_slice(args);
    let o = rehab(&all);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

/// The log holds `text` (its metadata's) and replays exactly.
fn metadata_has_and_replays(log: &Path, text: &str) {
    let bytes = std::fs::read(log).unwrap();
    assert!(
        String::from_utf8_lossy(&bytes).contains(text),
        "{}: no '{text}' in its metadata",
        log.display()
    );
    replayed_exactly(log);
}

/// One logged full-body step with `extra` arguments: its `--json` summary.
fn one_step_summary(log: &Path, extra: &[&str]) -> serde_json::Value {
    let mut args = vec!["--steps", "1", "--json"];
    args.extend_from_slice(extra);
    let o = rapier_walk_logged(log, &args);
    serde_json::from_slice(&o.stdout).unwrap()
}

/// `rehab replay log --json`: its summary; the replay must find no difference.
fn replayed_exactly(log: &Path) -> serde_json::Value {
    let o = rehab(&["replay", log.to_str().unwrap(), "--json"]);
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(
        o.status.success(),
        "{r} {}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(r["max_abs_diff"], 0.0, "{r}");
    assert_eq!(r["text_mismatches"], 0, "{r}");
    r
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rehab-walk-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn profile_and_plant_errors_exit_2_with_a_message() {
    for (args, want) in [
        (
            &["walk", "--profile", "square:level=zero"][..],
            "not a number",
        ),
        (&["walk", "--profile", "sine:level=0.5"][..], "unknown kind"),
        (
            &["walk", "--profile", "torque:gain=2"][..],
            "torque needs rates",
        ),
        (
            &["walk", "--profile", "steps:rates=1.0,0.6,gain=2"][..],
            "unknown steps field",
        ),
        (
            &["walk", "--plant", "rapier", "--loss", "0.01"][..],
            "feet are its own",
        ),
        (&["walk", "--noise-seed", "1"][..], "needs --plant rapier"),
        (
            &[
                "walk",
                "--set",
                "whole_body.foot_damping.gain_rad_per_m_s=20",
            ][..],
            "need --plant rapier",
        ),
        (
            &[
                "walk",
                "--plant",
                "rapier",
                "--set",
                "whole_body.no_such_gain=1",
            ][..],
            "the settings there are: whole_body.com_admittance_gain",
        ),
        (
            &[
                "walk",
                "--plant",
                "rapier",
                "--set",
                "whole_body.read_swing_inertia=2",
            ][..],
            "whole_body.read_swing_inertia takes true or false",
        ),
        (
            &[
                "walk",
                "--plant",
                "rapier",
                "--set",
                "whole_body.toe_off_rad",
            ][..],
            "expected PATH=VALUE",
        ),
        (
            &[
                "walk",
                "--plant",
                "rapier",
                "--config",
                "/nonexistent/walk.toml",
            ][..],
            "--config /nonexistent/walk.toml",
        ),
        (
            &["config", "--check", "/nonexistent/walk.toml"][..],
            "/nonexistent/walk.toml",
        ),
        (
            &[
                "walk",
                "--plant",
                "rapier",
                "--set",
                "whole_body.toe_off_rad=fast",
            ][..],
            "whole_body.toe_off_rad takes a number",
        ),
        (
            &[
                "walk",
                "--plant",
                "rapier",
                "--steps",
                "1",
                "--set",
                "whole_body.handover_share=0.2",
            ][..],
            "walk gains must be finite",
        ),
        (
            &[
                "stability",
                "--plant",
                "rapier",
                "--critical-cop-loss",
                "--out",
                "/tmp/x",
            ][..],
            "reduced-plant settings",
        ),
        (
            &["stability", "--levels", "1:0.5:0.1", "--out", "/tmp/x"][..],
            "first <= last",
        ),
        (&["replay", "/nonexistent/run.mcap"][..], "cannot read"),
        (
            &["walk", "--patient", "1.55,50"][..],
            "needs --plant rapier",
        ),
        (
            &["walk", "--plant", "rapier", "--patient", "1.55"][..],
            "expected HEIGHT,MASS[,STEP]",
        ),
        (
            &["walk", "--plant", "rapier", "--patient", "3.0,50"][..],
            "outside 1.4..2.1 m",
        ),
    ] {
        let o = rehab(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
    }
}

#[test]
fn same_command_same_log_bytes_and_replay_is_exact() {
    let d = scratch("log");
    let (a, b) = (d.join("a.mcap"), d.join("b.mcap"));
    for (path, json) in [(&a, true), (&b, false)] {
        let mut args = vec![
            "walk",
            "--strategy",
            "op",
            "--steps",
            "2",
            "--profile",
            "square:level=0.6,start=0.2,length=0.4",
            "--log",
            path.to_str().unwrap(),
        ];
        if json {
            args.push("--json");
        }
        let o = rehab(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        if json {
            let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
            assert_eq!(v["steps_completed"], 2);
            assert_eq!(v["end_state_errors_m"].as_array().unwrap().len(), 2);
            assert_eq!(v["step_durations_s"].as_array().unwrap().len(), 2);
            for key in [
                "fell",
                "fall_reason",
                "max_cop_excess_m",
                "tick_max_ns",
                "tick_median_ns",
            ] {
                assert!(v.get(key).is_some(), "{key} missing");
            }
            // The progress lines: one per step.
            assert_eq!(
                String::from_utf8_lossy(&o.stderr)
                    .matches("end-state error")
                    .count(),
                2
            );
        }
    }
    let (x, y) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert!(x.len() > 10_000, "{} bytes", x.len());
    assert!(x == y, "two runs of the same command wrote different logs");

    let o = rehab(&["replay", a.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["max_abs_diff"], 0.0);
    assert_eq!(v["text_mismatches"], 0);
    assert!(v["ticks"].as_u64().unwrap() > 2000);
}

#[test]
fn small_stability_grid_writes_a_well_formed_csv() {
    let d = scratch("grid");
    let o = rehab(&[
        "stability",
        "--strategy",
        "both",
        "--levels",
        "0.5:1.0:0.5",
        "--lengths",
        "0.3:1.0:0.7",
        "--steps",
        "2",
        "--jobs",
        "2",
        "--critical-cop-loss",
        "--no-png",
        "--out",
        d.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(d.join("stability.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some(
            "strategy,level,length_s,outcome,critical_cop_loss_unaware_m,critical_cop_loss_aware_m"
        )
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 8, "{csv}");
    let mut seen = Vec::new();
    for r in &rows {
        assert_eq!(r.len(), 6, "{r:?}");
        assert!(r[0] == "tr" || r[0] == "op");
        let (level, length): (f64, f64) = (r[1].parse().unwrap(), r[2].parse().unwrap());
        assert!(
            [0.5, 1.0].contains(&level) && [0.3, 1.0].contains(&length),
            "{r:?}"
        );
        seen.push((r[0], r[1], r[2]));
        if level * length > 0.95 {
            assert_eq!(r[3], "infeasible");
            assert_eq!((r[4], r[5]), ("", ""));
        } else {
            assert!(["stable", "helped", "fell"].contains(&r[3]), "{r:?}");
            for k in &r[4..] {
                let k: f64 = k.parse().unwrap();
                assert!((0.0..=0.05).contains(&k), "{r:?}");
            }
            // The outcome and the unaware bisection run the same walk at loss 0:
            // a cell that falls there has a critical loss of 0.
            if r[3] != "stable" {
                assert_eq!(r[4].parse::<f64>().unwrap(), 0.0, "{r:?}");
            }
        }
    }
    seen.sort();
    seen.dedup();
    assert_eq!(seen.len(), 8, "every cell once");
}

#[test]
fn the_full_body_plant_walks_one_step_logged_and_its_map_tells_nominal_from_half_speed() {
    // `rehab walk --plant rapier`: the executive's walk law on the rapier
    // plant, logged like a reduced-plant walk.
    let d = scratch("rapier");
    let log = d.join("one.mcap");
    let o = rapier_walk_logged(&log, &["--steps", "1", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["plant"], "rapier", "{v}");
    assert_eq!(v["steps_completed"], 1, "{v}");
    assert_eq!(v["fell"], false, "{v}");
    // The swing sole's drag mid-swing, one value per step: the nominal
    // step swings clear.
    assert_eq!(v["swing_drag_s"], serde_json::json!([0.0]), "{v}");
    assert_eq!(v["swing_drag_peak_n"], serde_json::json!([0.0]), "{v}");
    // The support sole on its edge, one value per step: only briefly, in
    // the lift-off's weight transfer.
    let edge = v["support_edge_s"][0].as_f64().unwrap();
    let longest = v["support_edge_longest_s"][0].as_f64().unwrap();
    assert!((0.0..0.1).contains(&edge) && longest <= edge, "{v}");
    // One landing, near its footstep (the 1 cm), and the last line
    // names it.
    let landings = v["landing_errors_m"].as_array().unwrap();
    assert_eq!(landings.len(), 1, "{v}");
    let e: Vec<f64> = landings[0]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(e.len() == 2 && e[0].hypot(e[1]) < 0.01, "{v}");
    let last = String::from_utf8_lossy(&o.stderr);
    assert!(last.contains("landings 1, the farthest"), "{last}");
    let bytes = std::fs::read(&log).unwrap();
    assert!(
        bytes.len() > 10_000 && bytes.starts_with(b"\x89MCAP"),
        "{}",
        bytes.len()
    );
    // The controller re-run on the logged sensors gives the logged outputs.
    let r = replayed_exactly(&log);
    assert!(r["ticks"].as_u64().unwrap() > 3000, "{r}");
    // The stability protocol on the full body: three steps at the nominal
    // rate hold; with the rate at half of it for the first 0.5 s of every
    // single support, online planning falls (docs/results.md, section 6;
    // at 0.9 s it stands since the walks stand after their end): the map
    // says so cell by cell.
    let out = d.join("map");
    let o = rehab(&[
        "stability",
        "--plant",
        "rapier",
        "--strategy",
        "op",
        "--levels",
        "0.5:1.0:0.5",
        "--lengths",
        "0.5:0.5:0.1",
        "--steps",
        "3",
        "--no-png",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("stability.csv")).unwrap();
    for row in ["op,0.5,0.5,fell", "op,1,0.5,stable"] {
        assert!(csv.lines().any(|l| l == row), "{row} not in\n{csv}");
    }
}

/// A full-body walk whose slowed step lands before the end of its path
/// (a measured touchdown, an event rather than a sensor) replays exactly:
/// the replay releases the swing leg on the tick the log flags. Before,
/// every such walk replayed with differences of 300 N m.
#[test]
fn a_full_body_walk_with_a_measured_touchdown_replays_exactly() {
    let log = scratch("touchdown").join("slow.mcap");
    rapier_walk_logged(&log, &["--steps", "2", "--profile", "steps:rates=1.0,0.6"]);
    let r = replayed_exactly(&log);
    assert!(r["touchdowns"].as_u64().unwrap() >= 1, "{r}");
}

/// A full-body walk with noisy sensors (`--noise-seed`): the seed is in the
/// summary and the log, the logged sensors are the noisy ones, and the
/// controller re-run on them gives the logged outputs exactly. The same
/// seed gives the same walk.
#[test]
fn a_walk_with_sensor_noise_is_seeded_and_replays_exactly() {
    let d = scratch("noise");
    let (a, b) = (d.join("a.mcap"), d.join("b.mcap"));
    for log in [&a, &b] {
        let o = rapier_walk_logged(log, &["--steps", "1", "--noise-seed", "3", "--json"]);
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["noise_seed"], 3, "{v}");
        assert_eq!(v["fell"], false, "{v}");
    }
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let r = replayed_exactly(&a);
    assert!(r["ticks"].as_u64().unwrap() > 3000, "{r}");
    // Another seed, other sensors: another log.
    let c = d.join("c.mcap");
    rapier_walk_logged(&c, &["--steps", "1", "--noise-seed", "4"]);
    assert_ne!(std::fs::read(&a).unwrap(), std::fs::read(&c).unwrap());
}

/// `--config FILE` and `--set PATH=VALUE` change the whole-body walk, and
/// the summary, the log's metadata and the replay keep them; the file that
/// `rehab config --defaults` prints walks exactly the defaults.
#[test]
fn settings_from_a_file_and_by_path_change_the_walk_and_the_log_keeps_them() {
    let d = scratch("settings");
    let (plain, defaults, tuned) = (
        d.join("plain.mcap"),
        d.join("defaults.mcap"),
        d.join("tuned.mcap"),
    );
    let a = one_step_summary(&plain, &[]);
    let printed = rehab(&["config", "--defaults"]);
    assert!(printed.status.success());
    let file = d.join("defaults.toml");
    std::fs::write(&file, &printed.stdout).unwrap();
    let same = one_step_summary(&defaults, &["--config", file.to_str().unwrap()]);
    for key in ["end_state_errors_m", "step_durations_s", "landing_errors_m"] {
        assert_eq!(
            a[key], same[key],
            "{key}: the defaults file walks the defaults"
        );
    }
    let tuned_file = d.join("tuned.toml");
    std::fs::write(
        &tuned_file,
        "[whole_body]\ncom_admittance_gain = 60\ntoe_off_rad = 0.05\n",
    )
    .unwrap();
    let b = one_step_summary(
        &tuned,
        &[
            "--config",
            tuned_file.to_str().unwrap(),
            "--set",
            "whole_body.toe_off_rad=0.04",
        ],
    );
    assert_eq!(a["settings"], serde_json::json!({}), "{a}");
    assert_eq!(
        b["settings"],
        serde_json::json!({"whole_body.com_admittance_gain": "60.0", "whole_body.toe_off_rad": "0.04"}),
        "{b}"
    );
    assert_eq!(b["fell"], false, "{b}");
    // Other settings, another walk of the same step.
    assert_ne!(a["end_state_errors_m"], b["end_state_errors_m"], "{a} {b}");
    metadata_has_and_replays(&tuned, "com_admittance_gain = 60.0");
    let checked = rehab(&["config", "--check", tuned_file.to_str().unwrap()]);
    assert!(checked.status.success());
    assert_eq!(
        String::from_utf8_lossy(&checked.stdout),
        "whole_body.com_admittance_gain = 60.0\n"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// `docs/settings.md` is what `rehab config --markdown` prints: the
/// reference of every setting cannot drift from the code.
#[test]
fn the_settings_reference_page_is_generated_from_the_code() {
    let o = rehab(&["config", "--markdown"]);
    assert!(o.status.success());
    let page = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/settings.md");
    let committed = std::fs::read_to_string(&page).unwrap_or_default();
    assert!(
        committed == String::from_utf8_lossy(&o.stdout),
        "docs/settings.md differs from `rehab config --markdown`: regenerate it with \
         `cargo run --bin rehab -- config --markdown > docs/settings.md`"
    );
}

/// `--patient HEIGHT,MASS,STEP`: the exoskeleton with another patient on
/// its own gait walks, and the summary, the log's metadata and the replay
/// keep it (the replay rebuilds the patient's gait).
#[test]
fn another_patient_walks_on_its_own_gait_and_the_log_keeps_it() {
    let d = scratch("patient");
    let (committed, small) = (d.join("committed.mcap"), d.join("small.mcap"));
    let a = one_step_summary(&committed, &[]);
    let b = one_step_summary(&small, &["--patient", "1.55,50,0.14"]);
    assert_eq!(a["patient"], serde_json::Value::Null, "{a}");
    assert_eq!(
        b["patient"],
        serde_json::json!({"height_m": 1.55, "mass_kg": 50.0, "step_m": 0.14}),
        "{b}"
    );
    assert_eq!(b["fell"], false, "{b}");
    assert_eq!(b["steps_completed"], 1, "{b}");
    // Another body: another walk of the same step.
    assert_ne!(a["end_state_errors_m"], b["end_state_errors_m"], "{a} {b}");
    metadata_has_and_replays(&small, "1.55,50.0,0.14");
}

/// `rehab gait` for another patient: a checked gait whose header carries
/// the patient's LIP, and a typed refusal where none exists.
#[test]
fn gait_for_another_patient_moves_the_lip_or_says_why_not() {
    let d = scratch("patient-gait");
    let out = d.join("gait.csv");
    let o = rehab(&[
        "gait",
        "--patient-height",
        "1.95",
        "--patient-mass",
        "110",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("patient 1.95 m / 110 kg"), "{err}");
    let text = std::fs::read_to_string(&out).unwrap();
    let height: f64 = text
        .lines()
        .find_map(|l| l.strip_prefix("# com_height_m = "))
        .and_then(|v| v.trim().parse().ok())
        .expect("a com_height_m header");
    // The heavier patient carries the CoM higher than the committed 0.9055 m.
    assert!(height > 0.93 && height < 0.97, "{height}");
    // At 0.16 m steps the small patient's legs cannot follow any LIP tried.
    let o = rehab(&[
        "gait",
        "--patient-height",
        "1.55",
        "--patient-mass",
        "50",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("no nominal gait for"), "{err}");
    // Out of range: the patient's own error.
    let o = rehab(&["gait", "--patient-height", "3.0", "--patient-mass", "75"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("outside"), "{err}");
}

/// The binaries carry the committed model and gait: copied outside the
/// checkout and run from there, `rehab` walks the full body and
/// `rehab-exec` loads its walk (and, with no plant, gives up with exit 3,
/// not a missing file's 2); no help text names the build tree.
#[test]
fn the_binaries_run_from_a_copy_outside_the_checkout() {
    let d = scratch("outside");
    let tree = env!("CARGO_MANIFEST_DIR");
    for (name, built) in [
        ("rehab", env!("CARGO_BIN_EXE_rehab")),
        ("rehab-exec", env!("CARGO_BIN_EXE_rehab-exec")),
    ] {
        let copy = d.join(name);
        // A hard link where the scratch folder shares the build's file
        // system (nothing written), else a copy.
        if std::fs::hard_link(built, &copy).is_err() {
            std::fs::copy(built, &copy).unwrap();
        }
        let help: Vec<&[&str]> = if name == "rehab" {
            vec![&["walk", "--help"], &["exec", "--help"]]
        } else {
            vec![&["--help"]]
        };
        for args in help {
            let o = Command::new(&copy)
                .args(args)
                .current_dir(&d)
                .output()
                .unwrap();
            let text = String::from_utf8_lossy(&o.stdout);
            assert!(o.status.success(), "{name} {args:?}");
            assert!(
                !text.contains(tree),
                "{name} {args:?} names the build tree:\n{text}"
            );
        }
    }
    let o = Command::new(d.join("rehab"))
        .args(["walk", "--plant", "rapier", "--steps", "1", "--json"])
        .current_dir(&d)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["steps_completed"], 1, "{v}");
    let o = Command::new(d.join("rehab-exec"))
        .args([
            "--law",
            "walk",
            "--namespace",
            &format!("nobody-{}", std::process::id()),
            "--connect-timeout-s",
            "0.2",
        ])
        .current_dir(&d)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let _ = std::fs::remove_dir_all(&d);
}
