//! Records shared by the logger's integration tests.
#![allow(dead_code)]

use rehab_hal::log::Record;
use serde::Serialize;

/// A telemetry-like record: one per tick.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Telemetry {
    pub time_ns: u64,
    pub tick: u64,
    pub com_m: [f64; 3],
    pub fallback: bool,
}

impl Telemetry {
    /// The record of tick `k` at 1 kHz, with values derived from `k`.
    pub fn at(k: u64) -> Self {
        let t = k as f64 * 1e-3;
        Self {
            time_ns: k * 1_000_000,
            tick: k,
            com_m: [t, 0.5 * t, 0.9],
            fallback: k % 7 == 0,
        }
    }
}

impl Record for Telemetry {
    const TOPIC: &'static str = "/telemetry";
    const SCHEMA_NAME: &'static str = "test.Telemetry";
    fn schema() -> &'static str {
        r#"{"type":"object","properties":{"time_ns":{"type":"integer"},"tick":{"type":"integer"},"com_m":{"type":"array","items":{"type":"number"},"minItems":3,"maxItems":3},"fallback":{"type":"boolean"}}}"#
    }
    fn log_time_ns(&self) -> u64 {
        self.time_ns
    }
}

/// A joint-state-like record.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Joints {
    pub time_ns: u64,
    pub q_rad: [f64; 12],
}

impl Joints {
    pub fn at(k: u64) -> Self {
        let mut q_rad = [0.0; 12];
        for (i, q) in q_rad.iter_mut().enumerate() {
            *q = 0.01 * i as f64 + k as f64 * 1e-4;
        }
        Self {
            time_ns: k * 1_000_000,
            q_rad,
        }
    }
}

impl Record for Joints {
    const TOPIC: &'static str = "/joints";
    const SCHEMA_NAME: &'static str = "test.Joints";
    fn schema() -> &'static str {
        r#"{"type":"object","properties":{"time_ns":{"type":"integer"},"q_rad":{"type":"array","items":{"type":"number"}}}}"#
    }
    fn log_time_ns(&self) -> u64 {
        self.time_ns
    }
}

/// Same topic as [`Telemetry`], another schema.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Impostor {
    pub time_ns: u64,
}

impl Record for Impostor {
    const TOPIC: &'static str = "/telemetry";
    const SCHEMA_NAME: &'static str = "test.Impostor";
    fn schema() -> &'static str {
        r#"{"type":"object"}"#
    }
    fn log_time_ns(&self) -> u64 {
        self.time_ns
    }
}

/// A fresh path under the target's temp dir.
pub fn temp_path(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("rehab-log-tests-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}
