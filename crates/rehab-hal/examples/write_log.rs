//! Writes a synthetic run log, for the Python tests and as a throughput
//! benchmark of the writer thread.
//!
//! ```text
//! cargo run -p rehab-hal --example write_log -- OUT.mcap [--ticks N] [--bench]
//!     [--compression none|lz4|zstd]
//! ```
//!
//! Tick `k` (1 kHz, `t = k * 1e-3` s) logs a `/telemetry` and a
//! `/joint_state` record whose values are closed-form functions of `t`
//! (see `Telemetry::at`, `JointState::at`; `python/tests/test_log.py`
//! recomputes them), and an `/events` phase change every 500 ticks.
//! `--bench` retries on a full queue instead of dropping and prints the
//! records per second the writer sustained (each refused attempt counts
//! as a drop in the printed counts). Ctrl-C stops and finishes.

use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::sync::atomic::Ordering;
use std::time::Instant;

use rehab_hal::log::{
    install_interrupt_flag, Compression, Event, EventKind, LogConfig, Logger, Producer, Record,
};
use serde::Serialize;

const JOINTS: usize = 12;

#[derive(Clone, Copy, Debug, Serialize)]
#[serde(rename_all = "snake_case")]
enum Phase {
    DoubleSupport,
    SingleSupport,
}

#[derive(Clone, Copy, Debug, Serialize)]
struct Telemetry {
    time_ns: u64,
    tick: u64,
    phase: Phase,
    com_m: [f64; 3],
    dcm_m: [f64; 2],
    x_star: [f64; 4],
    fallback: bool,
}

impl Telemetry {
    fn at(k: u64) -> Self {
        let t = k as f64 * 1e-3;
        let w = 2.0 * PI * t;
        Self {
            time_ns: k * 1_000_000,
            tick: k,
            phase: if (k / 500) % 2 == 0 {
                Phase::DoubleSupport
            } else {
                Phase::SingleSupport
            },
            com_m: [0.1 * t, 0.02 * w.sin(), 0.9],
            dcm_m: [0.1 * t + 0.01, 0.02 * w.cos()],
            x_star: [t, 2.0 * t, 3.0 * t, 4.0 * t],
            fallback: k % 1000 == 999,
        }
    }
}

impl Record for Telemetry {
    const TOPIC: &'static str = "/telemetry";
    const SCHEMA_NAME: &'static str = "rehab.example.Telemetry";
    fn schema() -> &'static str {
        r#"{
  "$schema": "https://json-schema.org/draft/2020-12/schema",
  "title": "rehab.example.Telemetry",
  "type": "object",
  "properties": {
    "time_ns": {"type": "integer"},
    "tick": {"type": "integer"},
    "phase": {"type": "string", "enum": ["double_support", "single_support"]},
    "com_m": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
    "dcm_m": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2},
    "x_star": {"type": "array", "items": {"type": "number"}, "minItems": 4, "maxItems": 4},
    "fallback": {"type": "boolean"}
  }
}"#
    }
    fn log_time_ns(&self) -> u64 {
        self.time_ns
    }
}

#[derive(Clone, Copy, Debug, Serialize)]
struct JointState {
    time_ns: u64,
    q_rad: [f64; JOINTS],
    dq_rad_s: [f64; JOINTS],
    q_cmd_rad: [f64; JOINTS],
    tau_cmd_nm: [f64; JOINTS],
}

impl JointState {
    fn at(k: u64) -> Self {
        let t = k as f64 * 1e-3;
        let mut s = Self {
            time_ns: k * 1_000_000,
            q_rad: [0.0; JOINTS],
            dq_rad_s: [0.0; JOINTS],
            q_cmd_rad: [0.0; JOINTS],
            tau_cmd_nm: [0.0; JOINTS],
        };
        for i in 0..JOINTS {
            let phase = t + i as f64;
            s.q_rad[i] = 0.1 * phase.sin();
            s.dq_rad_s[i] = 0.1 * phase.cos();
            s.q_cmd_rad[i] = 0.1 * (phase + 0.01).sin();
            s.tau_cmd_nm[i] = 10.0 * i as f64 - t;
        }
        s
    }
}

impl Record for JointState {
    const TOPIC: &'static str = "/joint_state";
    const SCHEMA_NAME: &'static str = "rehab.example.JointState";
    fn schema() -> &'static str {
        r#"{
  "$schema": "https://json-schema.org/draft/2020-12/schema",
  "title": "rehab.example.JointState",
  "type": "object",
  "properties": {
    "time_ns": {"type": "integer"},
    "q_rad": {"type": "array", "items": {"type": "number"}, "minItems": 12, "maxItems": 12},
    "dq_rad_s": {"type": "array", "items": {"type": "number"}, "minItems": 12, "maxItems": 12},
    "q_cmd_rad": {"type": "array", "items": {"type": "number"}, "minItems": 12, "maxItems": 12},
    "tau_cmd_nm": {"type": "array", "items": {"type": "number"}, "minItems": 12, "maxItems": 12}
  }
}"#
    }
    fn log_time_ns(&self) -> u64 {
        self.time_ns
    }
}

/// Logs `record`; in bench mode waits for room instead of dropping.
fn log<R: Record>(producer: &mut Producer<R>, record: &R, bench: bool) {
    while producer.try_log(record).is_err() && bench {
        std::thread::yield_now();
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let mut out = None;
    let mut ticks: Option<u64> = None;
    let mut bench = false;
    let mut compression = Compression::Zstd;
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--ticks" => ticks = Some(args.next().ok_or("--ticks needs a value")?.parse()?),
            "--bench" => bench = true,
            "--compression" => {
                compression = match args.next().as_deref() {
                    Some("none") => Compression::None,
                    Some("lz4") => Compression::Lz4,
                    Some("zstd") => Compression::Zstd,
                    _ => return Err("--compression needs none, lz4 or zstd".into()),
                }
            }
            _ if out.is_none() => out = Some(arg),
            _ => return Err(format!("unexpected argument {arg}").into()),
        }
    }
    let out = out.ok_or("usage: write_log OUT.mcap [--ticks N] [--bench]")?;
    let ticks = ticks.unwrap_or(if bench { 200_000 } else { 2_000 });

    let mut metadata = BTreeMap::new();
    metadata.insert("ticks".to_string(), ticks.to_string());
    metadata.insert("dt_s".to_string(), "0.001".to_string());
    metadata.insert("source".to_string(), "write_log example".to_string());
    let config = LogConfig {
        metadata,
        compression,
        ..LogConfig::default()
    };
    let interrupted = install_interrupt_flag()?;
    let logger = Logger::create(&out, &config)?;
    let mut telemetry = logger.channel::<Telemetry>()?;
    let mut joints = logger.channel::<JointState>()?;
    let mut events = logger.channel::<Event>()?;

    let start = Instant::now();
    for k in 0..ticks {
        if interrupted.load(Ordering::SeqCst) {
            log(
                &mut events,
                &Event::new(k * 1_000_000, EventKind::Info, "interrupted"),
                bench,
            );
            break;
        }
        log(&mut telemetry, &Telemetry::at(k), bench);
        log(&mut joints, &JointState::at(k), bench);
        if k % 500 == 0 {
            let message = if (k / 500) % 2 == 0 {
                "single_support -> double_support"
            } else {
                "double_support -> single_support"
            };
            log(
                &mut events,
                &Event::new(k * 1_000_000, EventKind::PhaseChange, message),
                bench,
            );
        }
        if !bench && k % 256 == 0 {
            // Not real time: let the writer keep up so nothing drops.
            while telemetry.pending() > 0 || joints.pending() > 0 {
                std::thread::yield_now();
            }
        }
    }
    let summary = logger.finish()?;
    let elapsed = start.elapsed().as_secs_f64();
    let bytes = std::fs::metadata(&out)?.len();
    for t in &summary.topics {
        println!("{}: written {}, dropped {}", t.topic, t.written, t.dropped);
    }
    println!(
        "{} records, {} chunks, {} bytes, {:.3} s, {:.0} records/s",
        summary.written(),
        summary.chunks,
        bytes,
        elapsed,
        summary.written() as f64 / elapsed.max(1e-9)
    );
    Ok(())
}
