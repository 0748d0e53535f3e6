//! Behaviour pinned across refactors: walks on both plants whose `--json`
//! summaries and per-tick log records must not change when the code around
//! the laws is reorganised.
//!
//! Each case is a `rehab walk` command line. Its summary (every field but
//! the wall-clock tick times and the echo of the settings given) and a
//! digest of its `/telemetry` and `/sensors` records (FNV-1a over every
//! message's bytes, in log order) are compared with the files in
//! `tests/golden/` (recorded with `REHAB_GOLDEN_RECORD=1`). The digests pin
//! the floating-point bits of rapier and of the system's `libm`: another
//! architecture or libm may need its own recording.
//!
//! A change that is meant to move a walk regenerates them:
//! `REHAB_GOLDEN_RECORD=1 cargo test --test golden_walks`, and says why in
//! its commit. The full-body walks are single draws of a chaotic plant:
//! these files pin the arithmetic, they are not claims about the robot.
use std::path::{Path, PathBuf};
use std::process::Command;

/// The name of each case and its `rehab walk` arguments.
const CASES: [(&str, &[&str]); 10] = [
    (
        "lip_tr_60",
        &[
            "--strategy",
            "tr",
            "--profile",
            "square:level=0.6,start=0,length=10",
        ],
    ),
    (
        "lip_op_60",
        &[
            "--strategy",
            "op",
            "--profile",
            "square:level=0.6,start=0,length=10",
        ],
    ),
    (
        "lip_torque_patient",
        &[
            "--profile",
            "torque:rates=1.0,0.6,1.5,0.8,1.4,0.6,1.2,0.7,1.5,1.0,gain=1000",
        ],
    ),
    (
        "lip_loss_20mm",
        &[
            "--profile",
            "square:level=0.5,start=0,length=0.3",
            "--loss",
            "0.02",
        ],
    ),
    ("rapier_nominal_op", &["--plant", "rapier"]),
    (
        "rapier_tr_60",
        &[
            "--plant",
            "rapier",
            "--strategy",
            "tr",
            "--profile",
            "square:level=0.6,start=0,length=10",
        ],
    ),
    (
        "rapier_alternating_350",
        &[
            "--plant",
            "rapier",
            "--profile",
            "torque:rates=1.0,0.6,1.0,0.7,1.0,0.6,0.9,0.7,1.0,1.0,gain=350",
        ],
    ),
    (
        "rapier_weak_damped_noise2",
        &[
            "--plant",
            "rapier",
            "--profile",
            "torque:rates=1.0,0.6,1.0,0.7,1.0,0.6,0.9,0.7,1.0,1.0,gain=300,limit=25",
            "--reading",
            "dynamic",
            "--set",
            "whole_body.foot_damping.double_support_gain_rad_per_m_s=5",
            "--noise-seed",
            "2",
        ],
    ),
    (
        "rapier_gradual_noise1",
        &[
            "--plant",
            "rapier",
            "--profile",
            "steps:rates=1.0,0.9,0.8,0.7,0.6,0.6,0.7,0.8,0.9,1.0",
            "--noise-seed",
            "1",
        ],
    ),
    (
        "rapier_patient_155_50",
        &["--plant", "rapier", "--patient", "1.55,50,0.14"],
    ),
];

/// Summary fields that are not behaviour: wall-clock tick times, and the
/// echo of the settings the command gave (their spelling is the
/// interface's, their effect is in every other field).
const NOT_BEHAVIOUR: [&str; 4] = ["tick_max_ns", "tick_median_ns", "gains", "settings"];

fn golden_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

/// FNV-1a, 64 bits.
fn fnv1a(hash: &mut u64, bytes: &[u8]) {
    for b in bytes {
        *hash ^= u64::from(*b);
        *hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
}

/// The digest of a log's per-tick records and how many there are.
fn records_digest(log: &Path) -> serde_json::Value {
    let bytes = std::fs::read(log).expect("the walk's log");
    let mut digests = serde_json::Map::new();
    for topic in ["/telemetry", "/sensors"] {
        let mut hash = 0xcbf2_9ce4_8422_2325_u64;
        let mut count = 0_u64;
        for message in mcap::MessageStream::new(&bytes).expect("valid MCAP") {
            let message = message.expect("a readable message");
            if message.channel.topic == topic {
                fnv1a(&mut hash, &message.data);
                count += 1;
            }
        }
        digests.insert(
            topic.to_string(),
            serde_json::json!({"records": count, "fnv1a": format!("{hash:016x}")}),
        );
    }
    serde_json::Value::Object(digests)
}

/// Runs one case: its behaviour (summary without [`NOT_BEHAVIOUR`], and
/// the records' digests).
fn behaviour(name: &str, args: &[&str]) -> serde_json::Value {
    let dir = std::env::temp_dir().join(format!("rehab-golden-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join(format!("{name}.mcap"));
    let _ = std::fs::remove_file(&log);
    let out = Command::new(env!("CARGO_BIN_EXE_rehab"))
        .arg("walk")
        .args(args)
        .args(["--json", "--log", log.to_str().unwrap()])
        .output()
        .expect("run rehab walk");
    assert!(
        out.status.success(),
        "{name}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut summary: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("a JSON summary");
    let map = summary.as_object_mut().expect("an object");
    for key in NOT_BEHAVIOUR {
        map.remove(key);
    }
    let records = records_digest(&log);
    let _ = std::fs::remove_file(&log);
    let _ = std::fs::remove_dir(&dir);
    serde_json::json!({"summary": summary, "records": records})
}

#[test]
fn walks_keep_their_summaries_and_per_tick_records() {
    let record = std::env::var_os("REHAB_GOLDEN_RECORD").is_some();
    let mut differ = Vec::new();
    for (name, args) in CASES {
        let now = behaviour(name, args);
        let path = golden_dir().join(format!("{name}.json"));
        if record {
            std::fs::create_dir_all(golden_dir()).unwrap();
            let text = serde_json::to_string_pretty(&now).unwrap() + "\n";
            std::fs::write(&path, text).unwrap();
            continue;
        }
        let text = std::fs::read_to_string(&path)
            .unwrap_or_else(|e| panic!("{}: {e} (record it first)", path.display()));
        let then: serde_json::Value = serde_json::from_str(&text).unwrap();
        if then != now {
            differ.push(format!("{name}:\n  recorded {then}\n  now      {now}"));
        }
    }
    assert!(
        differ.is_empty(),
        "{} of {} walks changed:\n{}",
        differ.len(),
        CASES.len(),
        differ.join("\n")
    );
}
