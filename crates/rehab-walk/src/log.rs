//! The MCAP log of a walk: every tick's `/telemetry` and `/sensors`
//! records ([`crate::records`]), the `/events` (phase changes, fallbacks,
//! the fall), the spec as metadata (`WalkSpec::metadata`) and the result.
//! Controller time only, never wall-clock time.
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use rehab_core::controller::flags;
use rehab_hal::log::{Event, EventKind, LogConfig, Logger, Producer, Record};
use rehab_sim::lip::{TickData, WalkReport};

use crate::records::{phase_name, time_ns, SensorsRecord, TickRecord};
use crate::run::fall_reason;
use crate::spec::WalkSpec;

/// A message of at most 64 bytes built on the stack.
struct StackText {
    buf: [u8; 64],
    len: usize,
}

impl std::fmt::Write for StackText {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        for &b in s.as_bytes() {
            if self.len < self.buf.len() {
                self.buf[self.len] = b;
                self.len += 1;
            }
        }
        Ok(())
    }
}

fn event(time_s: f64, kind: EventKind, args: std::fmt::Arguments<'_>) -> Event {
    let mut t = StackText {
        buf: [0; 64],
        len: 0,
    };
    let _ = t.write_fmt(args);
    Event::new(
        time_ns(time_s),
        kind,
        std::str::from_utf8(&t.buf[..t.len]).unwrap_or(""),
    )
}

/// Records each channel's queue holds.
const QUEUE_CAPACITY: usize = 8192;

/// Queues a record. The simulation is not real time, so a full queue waits
/// for the writer thread instead of dropping, and waits before `try_log`
/// so that no refusal is ever counted: the file (whose summary holds the
/// drop counts) must not depend on thread timing.
fn log<R: Record>(p: &mut Producer<R>, r: &R) -> bool {
    for _ in 0..10_000_000 {
        if p.pending() < QUEUE_CAPACITY {
            return p.try_log(r).is_ok();
        }
        std::thread::sleep(std::time::Duration::from_micros(20));
    }
    false
}

/// The MCAP side of a walk.
pub struct WalkLog {
    logger: Logger,
    ticks: Producer<TickRecord>,
    sensors: Producer<SensorsRecord>,
    events: Producer<Event>,
    last_phase: &'static str,
    last_fallback: u32,
    fell: bool,
    lost: bool,
}

impl WalkLog {
    /// A log at `path` for the walk of `spec`.
    ///
    /// # Errors
    /// A file or channel that cannot be made, in words.
    pub fn create(path: &Path, spec: &WalkSpec) -> Result<Self, String> {
        let config = LogConfig {
            queue_capacity: QUEUE_CAPACITY,
            metadata: spec.metadata(),
            ..LogConfig::default()
        };
        let logger = Logger::create(path, &config)
            .map_err(|e| format!("cannot log to {}: {e}", path.display()))?;
        let ticks = logger.channel::<TickRecord>().map_err(|e| e.to_string())?;
        let sensors = logger
            .channel::<SensorsRecord>()
            .map_err(|e| e.to_string())?;
        let events = logger.channel::<Event>().map_err(|e| e.to_string())?;
        Ok(Self {
            logger,
            ticks,
            sensors,
            events,
            last_phase: "",
            last_fallback: 0,
            fell: false,
            lost: false,
        })
    }

    /// Queues the records of one tick.
    pub fn tick(&mut self, d: &TickData<'_>) {
        let t = d.telemetry;
        let mut ok = log(&mut self.sensors, &SensorsRecord::new(t.time_s, d.sensors));
        ok &= log(&mut self.ticks, &TickRecord::new(t, d.commands, &d.plant));
        let phase = phase_name(t.phase);
        if phase != self.last_phase {
            let e = event(
                t.time_s,
                EventKind::PhaseChange,
                format_args!("step {} {} (support {:?})", t.step, phase, t.support),
            );
            ok &= log(&mut self.events, &e);
            self.last_phase = phase;
        }
        let fallback = t.flags
            & (flags::PLANNER_FALLBACK
                | flags::DOUBLE_SUPPORT_FALLBACK
                | flags::SENSOR_FAULT
                | flags::ADMITTANCE_FAULT);
        if fallback & !self.last_fallback != 0 {
            let e = event(
                t.time_s,
                EventKind::Fallback,
                format_args!("step {} flags {:#x}", t.step, fallback),
            );
            ok &= log(&mut self.events, &e);
        }
        self.last_fallback = fallback;
        if let (Some(f), false) = (d.fall, self.fell) {
            self.fell = true;
            ok &= log(
                &mut self.events,
                &event(t.time_s, EventKind::Fall, format_args!("{f:?}")),
            );
        }
        self.lost |= !ok;
    }

    /// Writes the result and closes the file.
    ///
    /// # Errors
    /// A file that cannot be finished, or records lost.
    pub fn finish(mut self, report: &WalkReport) -> Result<(), String> {
        if let (Some(f), false) = (report.fall, self.fell) {
            let t = report.ticks as f64 * 0.001;
            self.lost |= !log(
                &mut self.events,
                &event(t, EventKind::Fall, format_args!("{f:?}")),
            );
        }
        let mut result = BTreeMap::new();
        result.insert(
            "steps_completed".to_string(),
            report.steps_completed.to_string(),
        );
        result.insert("fell".to_string(), report.fell().to_string());
        result.insert(
            "fall_reason".to_string(),
            fall_reason(&report.fall).unwrap_or_default(),
        );
        result.insert(
            "max_cop_excess_m".to_string(),
            format!("{:?}", report.max_cop_excess_m),
        );
        result.insert("ticks".to_string(), report.ticks.to_string());
        self.logger
            .write_metadata("result", result)
            .map_err(|e| e.to_string())?;
        let summary = self.logger.finish().map_err(|e| e.to_string())?;
        if self.lost || summary.dropped() > 0 {
            return Err(format!("the log lost {} records", summary.dropped()));
        }
        Ok(())
    }
}
