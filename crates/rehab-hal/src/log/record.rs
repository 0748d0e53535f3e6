//! What can be logged: the [`Record`] trait (one MCAP channel per record
//! type, JSON message + JSON Schema), a fixed-capacity string that needs no
//! heap, and the [`Event`] record (phase changes, fallbacks, falls).
//!
//! Times are nanoseconds of the controller clock (`*_ns`), taken from the
//! record itself and never from the wall clock, so that the same records
//! give the same file.

use serde::{Serialize, Serializer};

/// A plain value that the logger can carry from the tick to the file.
///
/// Implementors are `Copy` structs of `f64`, `u64`, `bool`, fixed arrays
/// and unit enums: moving one through the queue never allocates. The
/// writer thread serialises it to JSON with `serde_json`.
pub trait Record: Serialize + Copy + Send + 'static {
    /// MCAP topic, e.g. `"/telemetry"`.
    const TOPIC: &'static str;
    /// Schema name shown by Foxglove, e.g. `"rehab.Telemetry"`.
    const SCHEMA_NAME: &'static str;
    /// JSON Schema (draft 2020-12 or 7) of the serialised message, as text.
    fn schema() -> &'static str;
    /// Log time of the record (ns, controller clock): the MCAP `log_time`.
    fn log_time_ns(&self) -> u64;
}

/// A UTF-8 string of at most `N` bytes stored inline (no heap), serialised
/// as a JSON string.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct FixedStr<const N: usize> {
    bytes: [u8; N],
    len: usize,
}

impl<const N: usize> FixedStr<N> {
    /// The empty string.
    pub const fn new() -> Self {
        Self {
            bytes: [0; N],
            len: 0,
        }
    }

    /// Copies `text`, truncated to at most `N` bytes on a character
    /// boundary (the result stays valid UTF-8).
    pub fn from_str_truncated(text: &str) -> Self {
        let mut end = text.len().min(N);
        // A UTF-8 character is at most 4 bytes: at most 3 steps back.
        for _ in 0..4 {
            if text.is_char_boundary(end) {
                break;
            }
            end = end.saturating_sub(1);
        }
        let mut out = Self::new();
        if let (Some(src), Some(dst)) = (text.as_bytes().get(..end), out.bytes.get_mut(..end)) {
            dst.copy_from_slice(src);
            out.len = end;
        }
        out
    }

    /// The stored text.
    pub fn as_str(&self) -> &str {
        self.bytes
            .get(..self.len)
            .and_then(|b| core::str::from_utf8(b).ok())
            .unwrap_or("")
    }
}

impl<const N: usize> Default for FixedStr<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> core::fmt::Debug for FixedStr<N> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        core::fmt::Debug::fmt(self.as_str(), f)
    }
}

impl<const N: usize> Serialize for FixedStr<N> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.as_str())
    }
}

/// What happened, for an [`Event`]. Serialised as a snake_case string.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// The gait phase changed (double support, single support, ...).
    PhaseChange,
    /// A law fell back to a safe default (planner infeasible, guard hit).
    Fallback,
    /// A fall was detected.
    Fall,
    /// Start, stop, operator action.
    Info,
    /// Something unexpected that did not stop the run.
    Warning,
    /// Something that stopped the run.
    Error,
}

impl EventKind {
    /// All kinds, in schema order.
    pub const ALL: [EventKind; 6] = [
        EventKind::PhaseChange,
        EventKind::Fallback,
        EventKind::Fall,
        EventKind::Info,
        EventKind::Warning,
        EventKind::Error,
    ];
}

/// Capacity of [`Event::message`] in bytes.
pub const EVENT_MESSAGE_BYTES: usize = 64;

/// A discrete event of the run, on topic `/events`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Event {
    /// Time of the event (ns, controller clock).
    pub time_ns: u64,
    /// What happened.
    pub kind: EventKind,
    /// Free text, at most [`EVENT_MESSAGE_BYTES`] bytes.
    pub message: FixedStr<EVENT_MESSAGE_BYTES>,
}

impl Event {
    /// An event with `message` truncated to [`EVENT_MESSAGE_BYTES`] bytes.
    pub fn new(time_ns: u64, kind: EventKind, message: &str) -> Self {
        Self {
            time_ns,
            kind,
            message: FixedStr::from_str_truncated(message),
        }
    }
}

const EVENT_SCHEMA: &str = r#"{
  "$schema": "https://json-schema.org/draft/2020-12/schema",
  "title": "rehab.Event",
  "description": "A discrete event of the run: phase change, fallback, fall.",
  "type": "object",
  "properties": {
    "time_ns": {"type": "integer", "minimum": 0, "description": "controller time (ns)"},
    "kind": {"type": "string", "enum": ["phase_change", "fallback", "fall", "info", "warning", "error"]},
    "message": {"type": "string", "maxLength": 64}
  },
  "required": ["time_ns", "kind", "message"]
}"#;

impl Record for Event {
    const TOPIC: &'static str = "/events";
    const SCHEMA_NAME: &'static str = "rehab.Event";
    fn schema() -> &'static str {
        EVENT_SCHEMA
    }
    fn log_time_ns(&self) -> u64 {
        self.time_ns
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_str_truncates_on_char_boundary() {
        // "é" is 2 bytes: 3 of them are 6 bytes; a 5-byte string keeps 2.
        let s = FixedStr::<5>::from_str_truncated("ééé");
        assert_eq!(s.as_str(), "éé");
        let t = FixedStr::<8>::from_str_truncated("fall");
        assert_eq!(t.as_str(), "fall");
        assert_eq!(FixedStr::<0>::from_str_truncated("x").as_str(), "");
    }

    #[test]
    fn event_serialises_as_json_strings() {
        let e = Event::new(1_500, EventKind::PhaseChange, "double -> single");
        let json = serde_json::to_string(&e).unwrap();
        assert_eq!(
            json,
            r#"{"time_ns":1500,"kind":"phase_change","message":"double -> single"}"#
        );
    }

    #[test]
    fn event_schema_is_json_and_lists_every_kind() {
        let schema: serde_json::Value = serde_json::from_str(Event::schema()).unwrap();
        let kinds = schema["properties"]["kind"]["enum"].as_array().unwrap();
        assert_eq!(kinds.len(), EventKind::ALL.len());
        for kind in EventKind::ALL {
            let name = serde_json::to_value(kind).unwrap();
            assert!(kinds.contains(&name), "{name} missing from the schema");
        }
    }
}
