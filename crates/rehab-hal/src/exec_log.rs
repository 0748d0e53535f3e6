//! The executive's MCAP log: every valid state (`/joint_state`) and the
//! command that answered it (`/joint_command`), refusals and the outcome
//! (`/events`). Fed through the logger's bounded queues: the loop never
//! blocks on the disk.

use serde::Serialize;

use crate::exec::{ExecObserver, ExecOutcome};
use crate::log::{Event, EventKind, LogError, Logger, Producer, Record};
use crate::msg::{JointCommand, JointState, MessageError, JOINTS};

/// One state as logged.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct StateRecord {
    /// Plant time (ns).
    pub time_ns: u64,
    /// State sequence number.
    pub sequence: u64,
    /// Joint angles (rad).
    pub position_rad: [f64; JOINTS],
    /// Joint rates (rad/s).
    pub velocity_rad_s: [f64; JOINTS],
    /// Applied torques (N m).
    pub torque_nm: [f64; JOINTS],
    /// Pelvis orientation (w, x, y, z).
    pub imu_quaternion_wxyz: [f64; 4],
    /// Foot normal forces (N).
    pub foot_force_n: [f64; 2],
    /// Plant status bits.
    pub status: u32,
}

/// One command as logged.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct CommandRecord {
    /// Plant time of the state it answers (ns).
    pub time_ns: u64,
    /// The state it answers.
    pub state_sequence: u64,
    /// Mode code.
    pub mode: u32,
    /// Control code.
    pub control: u32,
    /// PD position targets (rad).
    pub position_rad: [f64; JOINTS],
    /// Feed-forward torques (N m).
    pub feedforward_nm: [f64; JOINTS],
}

fn array_schema(n: usize, unit: &str) -> String {
    format!(
        r#"{{"type": "array", "items": {{"type": "number"}}, "minItems": {n}, "maxItems": {n}, "description": "{unit}"}}"#
    )
}

fn object_schema(title: &str, fields: &[(&str, String)]) -> String {
    let props: Vec<String> = fields
        .iter()
        .map(|(k, v)| format!(r#""{k}": {v}"#))
        .collect();
    let required: Vec<String> = fields.iter().map(|(k, _)| format!(r#""{k}""#)).collect();
    format!(
        r#"{{"$schema": "https://json-schema.org/draft/2020-12/schema", "title": "{title}", "type": "object", "properties": {{{}}}, "required": [{}]}}"#,
        props.join(", "),
        required.join(", ")
    )
}

static STATE_SCHEMA: std::sync::OnceLock<String> = std::sync::OnceLock::new();
static COMMAND_SCHEMA: std::sync::OnceLock<String> = std::sync::OnceLock::new();

impl Record for StateRecord {
    const TOPIC: &'static str = "/joint_state";
    const SCHEMA_NAME: &'static str = "rehab.JointState";
    fn schema() -> &'static str {
        STATE_SCHEMA.get_or_init(|| {
            let int = r#"{"type": "integer", "minimum": 0}"#.to_string();
            object_schema(
                "rehab.JointState",
                &[
                    ("time_ns", int.clone()),
                    ("sequence", int.clone()),
                    ("position_rad", array_schema(JOINTS, "rad")),
                    ("velocity_rad_s", array_schema(JOINTS, "rad/s")),
                    ("torque_nm", array_schema(JOINTS, "N m")),
                    ("imu_quaternion_wxyz", array_schema(4, "unit quaternion")),
                    ("foot_force_n", array_schema(2, "N")),
                    ("status", int),
                ],
            )
        })
    }
    fn log_time_ns(&self) -> u64 {
        self.time_ns
    }
}

impl Record for CommandRecord {
    const TOPIC: &'static str = "/joint_command";
    const SCHEMA_NAME: &'static str = "rehab.JointCommand";
    fn schema() -> &'static str {
        COMMAND_SCHEMA.get_or_init(|| {
            let int = r#"{"type": "integer", "minimum": 0}"#.to_string();
            object_schema(
                "rehab.JointCommand",
                &[
                    ("time_ns", int.clone()),
                    ("state_sequence", int.clone()),
                    ("mode", int.clone()),
                    ("control", int),
                    ("position_rad", array_schema(JOINTS, "rad")),
                    ("feedforward_nm", array_schema(JOINTS, "N m")),
                ],
            )
        })
    }
    fn log_time_ns(&self) -> u64 {
        self.time_ns
    }
}

fn ns(t_s: f64) -> u64 {
    if t_s.is_finite() && t_s > 0.0 {
        (t_s * 1e9).round() as u64
    } else {
        0
    }
}

/// Logs the executive's run into an open [`Logger`].
pub struct LogObserver {
    states: Producer<StateRecord>,
    commands: Producer<CommandRecord>,
    events: Producer<Event>,
    last_time_ns: u64,
    rejected_logged: u32,
}

/// Refusals logged one by one before the log only counts them.
pub const MAX_REJECTIONS_LOGGED: u32 = 100;

impl LogObserver {
    /// Opens the three channels on `logger`.
    pub fn new(logger: &Logger) -> Result<Self, LogError> {
        Ok(Self {
            states: logger.channel()?,
            commands: logger.channel()?,
            events: logger.channel()?,
            last_time_ns: 0,
            rejected_logged: 0,
        })
    }

    /// Logs an event at the last state's time.
    pub fn event(&mut self, kind: EventKind, message: &str) {
        let _ = self
            .events
            .try_log(&Event::new(self.last_time_ns, kind, message));
    }
}

impl ExecObserver for LogObserver {
    fn tick(&mut self, s: &JointState, c: &JointCommand) {
        let time_ns = ns(s.plant_time_s);
        self.last_time_ns = time_ns;
        let _ = self.states.try_log(&StateRecord {
            time_ns,
            sequence: s.sequence,
            position_rad: s.position_rad,
            velocity_rad_s: s.velocity_rad_s,
            torque_nm: s.torque_nm,
            imu_quaternion_wxyz: s.imu_quaternion_wxyz,
            foot_force_n: s.foot_force_n,
            status: s.status,
        });
        let _ = self.commands.try_log(&CommandRecord {
            time_ns,
            state_sequence: c.state_sequence,
            mode: c.mode,
            control: c.control,
            position_rad: c.position_rad,
            feedforward_nm: c.feedforward_nm,
        });
    }

    fn rejected(&mut self, error: &MessageError) {
        if self.rejected_logged < MAX_REJECTIONS_LOGGED {
            self.rejected_logged += 1;
            self.event(EventKind::Warning, &format!("state refused: {error}"));
        }
    }

    fn handing_over(&mut self, _state: &JointState, cause: crate::exec::HandOverCause) {
        let why = match cause {
            crate::exec::HandOverCause::TaskDone => "task done",
            crate::exec::HandOverCause::Interrupted => "interrupted",
        };
        self.event(
            EventKind::Info,
            &format!("hand-over ({why}): balancing until the plant reports SUPPORTED"),
        );
    }

    fn finished(&mut self, outcome: &ExecOutcome) {
        let (kind, text) = match outcome {
            ExecOutcome::Finished => (
                EventKind::Info,
                "finished: the robot supported, holding".to_string(),
            ),
            ExecOutcome::NeverConnected => (EventKind::Error, "no plant connected".to_string()),
            ExecOutcome::PlantLost { silent_for } => (
                EventKind::Error,
                format!(
                    "plant lost after {:.2} ms of silence",
                    silent_for.as_secs_f64() * 1e3
                ),
            ),
            ExecOutcome::Fell { reason } => (EventKind::Fall, format!("fall: {reason}")),
            ExecOutcome::Interrupted => (
                EventKind::Warning,
                "emergency stop (second interrupt): damping".to_string(),
            ),
            ExecOutcome::Io(e) => (EventKind::Error, format!("io: {e}")),
        };
        self.event(kind, &text);
    }
}
