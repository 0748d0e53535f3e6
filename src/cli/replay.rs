//! `rehab replay run.mcap`: builds the controller the log's `parameters`
//! describe, feeds it the logged `/sensors` tick by tick and compares its
//! outputs (commands and telemetry, every field of `/telemetry` except the
//! plant's, `plant_*`) with the logged ones. The largest
//! absolute difference is expected to be 0: the controller is a
//! deterministic function of its inputs, and JSON carries `f64` exactly.
use std::collections::BTreeMap;
use std::path::PathBuf;

use clap::Args;
use rehab_core::controller::{flags, Commands};
use rehab_hal::log::PARAMETERS_METADATA;
use rehab_sim::lip::{build_controller, PlantSample};
use serde_json::Value;

use rehab_walk::records::{SensorsRecord, TickRecord};
use rehab_walk::{PlantKind, WalkSpec};

#[derive(Args, Clone, Debug)]
pub struct ReplayArgs {
    /// The log of `rehab walk --log`.
    pub log: PathBuf,
    /// Print one JSON summary on stdout.
    #[arg(long)]
    pub json: bool,
}

/// What a replay found.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReplayReport {
    /// Ticks replayed.
    pub ticks: usize,
    /// Largest absolute difference over every numeric field (NaN against a
    /// number counts as infinite).
    pub max_abs_diff: f64,
    /// The field and tick of that difference.
    pub worst: Option<(String, usize)>,
    /// Text fields (phase, mode, swing, ...) that differ.
    pub text_mismatches: usize,
    /// Measured touchdowns replayed (full-body walks: the swing leg released
    /// before the end of its path, `Controller::touch_down`).
    pub touchdowns: usize,
}

fn compare(a: &Value, b: &Value, path: &str, tick: usize, r: &mut ReplayReport) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for (k, va) in x {
                if k.starts_with("plant_") {
                    continue;
                }
                match y.get(k) {
                    Some(vb) => compare(va, vb, k, tick, r),
                    None => r.text_mismatches += 1,
                }
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (va, vb) in x.iter().zip(y) {
                compare(va, vb, path, tick, r);
            }
        }
        (Value::String(x), Value::String(y)) => r.text_mismatches += usize::from(x != y),
        _ => {
            let num = |v: &Value| {
                if v.is_null() {
                    Some(f64::NAN)
                } else {
                    v.as_f64()
                }
            };
            let d = match (num(a), num(b)) {
                (Some(x), Some(y)) if x.is_nan() && y.is_nan() => 0.0,
                (Some(x), Some(y)) if x == y => 0.0,
                (Some(x), Some(y)) => (x - y).abs(),
                _ => f64::INFINITY,
            };
            let d = if d.is_nan() { f64::INFINITY } else { d };
            if d > r.max_abs_diff {
                r.max_abs_diff = d;
                r.worst = Some((path.to_string(), tick));
            }
        }
    }
}

/// The parameters metadata and the `/sensors` and `/telemetry` messages.
fn read(
    path: &std::path::Path,
) -> Result<(BTreeMap<String, String>, Vec<Value>, Vec<Value>), String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut params = None;
    for rec in mcap::read::LinearReader::new(&bytes)
        .map_err(|e| format!("{}: not an MCAP file: {e}", path.display()))?
    {
        if let Ok(mcap::records::Record::Metadata(m)) = rec {
            if m.name == PARAMETERS_METADATA {
                params = Some(m.metadata);
            }
        }
    }
    let params =
        params.ok_or_else(|| format!("{}: no '{PARAMETERS_METADATA}' metadata", path.display()))?;
    let (mut sensors, mut ticks) = (Vec::new(), Vec::new());
    for m in mcap::MessageStream::new(&bytes).map_err(|e| e.to_string())? {
        let m = m.map_err(|e| format!("{}: {e}", path.display()))?;
        let topic = m.channel.topic.as_str();
        if topic == "/sensors" || topic == "/telemetry" {
            let v: Value = serde_json::from_slice(&m.data).map_err(|e| format!("{topic}: {e}"))?;
            if topic == "/sensors" {
                sensors.push(v)
            } else {
                ticks.push(v)
            }
        }
    }
    Ok((params, sensors, ticks))
}

/// Replays the log at `path`.
pub fn replay(path: &std::path::Path) -> Result<ReplayReport, String> {
    let (params, sensors, ticks) = read(path)?;
    if sensors.len() != ticks.len() || ticks.is_empty() {
        return Err(format!(
            "{}: {} sensor and {} telemetry records",
            path.display(),
            sensors.len(),
            ticks.len()
        ));
    }
    let spec = WalkSpec::from_metadata(&params)?;
    let cfg = spec.config()?;
    let mut ctrl = match spec.plant {
        PlantKind::Lip => build_controller(&cfg)?,
        PlantKind::Rapier => {
            let (_, gait) = rehab_walk::full_body_of(spec.patient.as_ref())?;
            let plan = rehab_control::walk_law::WalkPlan {
                steps: cfg.steps,
                strategy: cfg.strategy,
                rate_bounds: cfg.controller.rate_bounds,
                reading_filter_s: cfg.controller.reading_filter_s,
                replan_margin_m: cfg.planner.replan_margin_m,
                replan_lateral_margin_m: cfg.planner.replan_lateral_margin_m,
                ..Default::default()
            };
            rehab_control::walk_law::walk_controller(&gait, &plan).map_err(|e| e.to_string())?
        }
    };
    let mut out = Commands::default();
    let mut report = ReplayReport::default();
    let plant = PlantSample::default();
    for (i, (s, logged)) in sensors.iter().zip(&ticks).enumerate() {
        let input = SensorsRecord::from_json(s)?;
        // A measured touchdown (the full body's walk) is an event, not a
        // sensor: the tick it released the swing leg carries its flag.
        let flags = logged.get("flags").and_then(|f| f.as_u64()).unwrap_or(0);
        if flags & u64::from(flags::EARLY_TOUCHDOWN) != 0 && ctrl.touch_down() {
            report.touchdowns += 1;
        }
        ctrl.tick(&input, &mut out);
        let again = serde_json::to_value(TickRecord::new(ctrl.telemetry(), &out, &plant))
            .map_err(|e| e.to_string())?;
        compare(&again, logged, "", i, &mut report);
        report.ticks += 1;
    }
    Ok(report)
}

pub fn run(a: &ReplayArgs) -> Result<(), String> {
    let r = replay(&a.log)?;
    let worst = r
        .worst
        .as_ref()
        .map(|(f, t)| format!(" (field {f}, tick {t})"))
        .unwrap_or_default();
    eprintln!(
        "replayed {} ticks ({} measured touchdowns): largest difference {:e}{worst}, {} text mismatches",
        r.ticks, r.touchdowns, r.max_abs_diff, r.text_mismatches
    );
    if a.json {
        println!(
            "{}",
            serde_json::json!({"ticks": r.ticks, "max_abs_diff": r.max_abs_diff, "text_mismatches": r.text_mismatches,
                               "touchdowns": r.touchdowns,
                               "worst_field": r.worst.as_ref().map(|w| w.0.clone()), "worst_tick": r.worst.as_ref().map(|w| w.1)})
        );
    }
    if r.max_abs_diff != 0.0 || r.text_mismatches != 0 {
        eprintln!("the replay differs from the log");
        std::process::exit(1);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compare_finds_the_largest_difference_and_skips_the_plant() {
        let a = serde_json::json!({"x": 1.0, "v": [1.0, 2.0], "phase": "single", "plant_com": [9.0], "r": null});
        let mut r = ReplayReport::default();
        compare(&a, &a, "", 0, &mut r);
        assert_eq!(
            (r.max_abs_diff, r.text_mismatches),
            (0.0, 0),
            "NaN (null) equals NaN"
        );
        let b = serde_json::json!({"x": 1.0, "v": [1.0, 2.5], "phase": "double", "plant_com": [0.0], "r": null});
        compare(&a, &b, "", 7, &mut r);
        assert_eq!(r.max_abs_diff, 0.5);
        assert_eq!(r.worst, Some(("v".to_string(), 7)));
        assert_eq!(r.text_mismatches, 1);
        let c = serde_json::json!({"x": 1.0, "v": [1.0, 2.0], "phase": "single", "plant_com": [9.0], "r": 3.0});
        let mut r = ReplayReport::default();
        compare(&a, &c, "", 1, &mut r);
        assert_eq!(r.max_abs_diff, f64::INFINITY, "null against a number");
    }
}
