//! Validation of every received message before use: finite numbers,
//! decodable codes, ranges, and the sequence (duplicates, out of order,
//! answers to a state that is not the latest). A message that fails is
//! counted ([`RejectCounters`]) and never acted on; the only way to obtain
//! a [`ValidCommand`] is [`validate_command`].

use core::fmt;

use super::{status, ControlKind, JointCommand, JointState, Mode, JOINTS};

/// Why a message was refused. Each variant names the first check that
/// failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MessageError {
    /// A field holds NaN or an infinity (CoPs of unloaded feet excepted).
    NonFinite {
        /// The field.
        field: &'static str,
    },
    /// A value is outside its documented range.
    OutOfRange {
        /// The field.
        field: &'static str,
        /// Index in the field's array (0 for scalars).
        index: usize,
        /// The value received.
        value: f64,
    },
    /// [`JointCommand::mode`] is not a [`Mode`] code.
    UnknownMode {
        /// The code received.
        code: u32,
    },
    /// [`JointCommand::control`] is not a [`ControlKind`] code.
    UnknownControl {
        /// The code received.
        code: u32,
    },
    /// [`JointCommand::request`] has a bit outside
    /// [`super::request::ALL`].
    UnknownRequest {
        /// The bits received.
        bits: u32,
    },
    /// The same sequence number was already accepted.
    Duplicate {
        /// The repeated sequence number.
        sequence: u64,
    },
    /// The sequence number is older than the last one accepted.
    OutOfOrder {
        /// Last accepted sequence number.
        last: u64,
        /// Sequence number received.
        received: u64,
    },
    /// A command answers a state older than the latest one published: it
    /// arrived too late to be used.
    Stale {
        /// The state it answers.
        answers: u64,
        /// The latest state published.
        latest: u64,
    },
    /// A command answers a state that was never published.
    Unsolicited {
        /// The state it claims to answer.
        answers: u64,
        /// The latest state published.
        latest: u64,
    },
}

impl fmt::Display for MessageError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MessageError::NonFinite { field } => write!(f, "non-finite value in `{field}`"),
            MessageError::OutOfRange {
                field,
                index,
                value,
            } => write!(f, "`{field}[{index}]` = {value} is out of range"),
            MessageError::UnknownMode { code } => write!(f, "unknown mode code {code}"),
            MessageError::UnknownControl { code } => write!(f, "unknown control code {code}"),
            MessageError::UnknownRequest { bits } => write!(f, "unknown request bits {bits:#x}"),
            MessageError::Duplicate { sequence } => write!(f, "duplicate sequence {sequence}"),
            MessageError::OutOfOrder { last, received } => {
                write!(f, "sequence {received} after {last}: out of order")
            }
            MessageError::Stale { answers, latest } => write!(
                f,
                "command answers state {answers} but state {latest} is the latest: too late"
            ),
            MessageError::Unsolicited { answers, latest } => write!(
                f,
                "command answers state {answers}, never published (latest {latest})"
            ),
        }
    }
}

impl std::error::Error for MessageError {}

/// Counts of refused messages, by reason.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RejectCounters {
    /// [`MessageError::NonFinite`].
    pub non_finite: u32,
    /// [`MessageError::OutOfRange`], unknown codes and request bits
    /// included.
    pub out_of_range: u32,
    /// [`MessageError::Duplicate`].
    pub duplicate: u32,
    /// [`MessageError::OutOfOrder`].
    pub out_of_order: u32,
    /// [`MessageError::Stale`] and [`MessageError::Unsolicited`].
    pub late: u32,
}

impl RejectCounters {
    /// Counts one refusal.
    pub fn record(&mut self, error: &MessageError) {
        let slot = match error {
            MessageError::NonFinite { .. } => &mut self.non_finite,
            MessageError::OutOfRange { .. }
            | MessageError::UnknownMode { .. }
            | MessageError::UnknownControl { .. }
            | MessageError::UnknownRequest { .. } => &mut self.out_of_range,
            MessageError::Duplicate { .. } => &mut self.duplicate,
            MessageError::OutOfOrder { .. } => &mut self.out_of_order,
            MessageError::Stale { .. } | MessageError::Unsolicited { .. } => &mut self.late,
        };
        *slot = slot.saturating_add(1);
    }

    /// All refusals.
    pub fn total(&self) -> u32 {
        self.non_finite
            .saturating_add(self.out_of_range)
            .saturating_add(self.duplicate)
            .saturating_add(self.out_of_order)
            .saturating_add(self.late)
    }
}

/// Strictly increasing sequence numbers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SequenceCheck {
    last: Option<u64>,
}

impl SequenceCheck {
    /// Nothing accepted yet.
    pub const fn new() -> Self {
        Self { last: None }
    }

    /// The last accepted sequence number.
    pub fn last(&self) -> Option<u64> {
        self.last
    }

    /// Whether `sequence` would be accepted, without accepting it.
    pub fn check(&self, sequence: u64) -> Result<(), MessageError> {
        match self.last {
            Some(last) if sequence == last => Err(MessageError::Duplicate { sequence }),
            Some(last) if sequence < last => Err(MessageError::OutOfOrder {
                last,
                received: sequence,
            }),
            _ => Ok(()),
        }
    }

    /// Accepts `sequence` if it is newer than the last one.
    pub fn accept(&mut self, sequence: u64) -> Result<(), MessageError> {
        self.check(sequence)?;
        self.last = Some(sequence);
        Ok(())
    }

    /// Forgets the history (a new peer).
    pub fn reset(&mut self) {
        self.last = None;
    }
}

fn finite(field: &'static str, values: &[f64]) -> Result<(), MessageError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(MessageError::NonFinite { field })
    }
}

fn within(field: &'static str, values: &[f64], lo: &[f64], hi: &[f64]) -> Result<(), MessageError> {
    for (index, ((v, l), h)) in values.iter().zip(lo).zip(hi).enumerate() {
        if !(*v >= *l && *v <= *h) {
            return Err(MessageError::OutOfRange {
                field,
                index,
                value: *v,
            });
        }
    }
    Ok(())
}

/// Largest joint angle magnitude a plant may report (rad): any revolute
/// joint of the model stays well inside it.
pub const STATE_ANGLE_LIMIT_RAD: f64 = 2.0 * core::f64::consts::PI;
/// Largest joint rate a plant may report (rad/s).
pub const STATE_RATE_LIMIT_RAD_S: f64 = 100.0;
/// Tolerance on the IMU quaternion's norm.
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-3;

/// Checks a state from the plant and accepts its sequence number.
pub fn validate_state(
    state: &JointState,
    sequence: &mut SequenceCheck,
) -> Result<(), MessageError> {
    finite("plant_time_s", &[state.plant_time_s])?;
    finite("position_rad", &state.position_rad)?;
    finite("velocity_rad_s", &state.velocity_rad_s)?;
    finite("torque_nm", &state.torque_nm)?;
    finite("imu_quaternion_wxyz", &state.imu_quaternion_wxyz)?;
    finite("imu_gyro_rad_s", &state.imu_gyro_rad_s)?;
    finite("imu_accelerometer_m_s2", &state.imu_accelerometer_m_s2)?;
    finite("foot_force_n", &state.foot_force_n)?;
    for (foot, cop) in state.foot_cop_m.iter().enumerate() {
        let loaded = state.foot_force_n.get(foot).copied().unwrap_or(0.0) > 0.0;
        if loaded {
            finite("foot_cop_m", cop)?;
        }
    }
    let angle = [STATE_ANGLE_LIMIT_RAD; JOINTS];
    let rate = [STATE_RATE_LIMIT_RAD_S; JOINTS];
    within(
        "position_rad",
        &state.position_rad,
        &angle.map(|a| -a),
        &angle,
    )?;
    within(
        "velocity_rad_s",
        &state.velocity_rad_s,
        &rate.map(|a| -a),
        &rate,
    )?;
    within(
        "foot_force_n",
        &state.foot_force_n,
        &[0.0; 2],
        &[f64::MAX; 2],
    )?;
    let norm = state
        .imu_quaternion_wxyz
        .iter()
        .map(|v| v * v)
        .sum::<f64>()
        .sqrt();
    if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
        return Err(MessageError::OutOfRange {
            field: "imu_quaternion_wxyz",
            index: 0,
            value: norm,
        });
    }
    if state.status & !status::ALL != 0 {
        return Err(MessageError::OutOfRange {
            field: "status",
            index: 0,
            value: f64::from(state.status),
        });
    }
    if state.sequence == 0 {
        return Err(MessageError::OutOfRange {
            field: "sequence",
            index: 0,
            value: 0.0,
        });
    }
    sequence.accept(state.sequence)
}

/// Ranges a command must respect, from the robot's model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CommandLimits {
    /// Lower joint limits (rad).
    pub position_min_rad: [f64; JOINTS],
    /// Upper joint limits (rad).
    pub position_max_rad: [f64; JOINTS],
    /// Largest velocity target (rad/s).
    pub velocity_max_rad_s: [f64; JOINTS],
    /// Largest stiffness accepted (N m/rad).
    pub kp_max_nm_rad: [f64; JOINTS],
    /// Largest damping accepted (N m s/rad).
    pub kd_max_nm_s_rad: [f64; JOINTS],
    /// Torque limits (N m): torques are clamped to them when applied, and
    /// a feed-forward beyond twice the limit is refused as a bug.
    pub effort_nm: [f64; JOINTS],
}

/// A command that passed [`validate_command`]: its codes are decoded and
/// every number is finite and in range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValidCommand {
    mode: Mode,
    control: ControlKind,
    command: JointCommand,
}

impl ValidCommand {
    /// The decoded mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }
    /// The decoded control kind.
    pub fn control(&self) -> ControlKind {
        self.control
    }
    /// The message itself.
    pub fn command(&self) -> &JointCommand {
        &self.command
    }
}

/// Checks a command against the limits and the latest published state,
/// and accepts its sequence number.
pub fn validate_command(
    command: &JointCommand,
    latest_state: u64,
    limits: &CommandLimits,
    sequence: &mut SequenceCheck,
) -> Result<ValidCommand, MessageError> {
    let mode =
        Mode::from_code(command.mode).ok_or(MessageError::UnknownMode { code: command.mode })?;
    let control = ControlKind::from_code(command.control).ok_or(MessageError::UnknownControl {
        code: command.control,
    })?;
    if command.request & !super::request::ALL != 0 {
        return Err(MessageError::UnknownRequest {
            bits: command.request,
        });
    }
    finite("position_rad", &command.position_rad)?;
    finite("velocity_rad_s", &command.velocity_rad_s)?;
    finite("kp_nm_rad", &command.kp_nm_rad)?;
    finite("kd_nm_s_rad", &command.kd_nm_s_rad)?;
    finite("feedforward_nm", &command.feedforward_nm)?;
    if control == ControlKind::Pd {
        within(
            "position_rad",
            &command.position_rad,
            &limits.position_min_rad,
            &limits.position_max_rad,
        )?;
        within(
            "velocity_rad_s",
            &command.velocity_rad_s,
            &limits.velocity_max_rad_s.map(|v| -v),
            &limits.velocity_max_rad_s,
        )?;
        within(
            "kp_nm_rad",
            &command.kp_nm_rad,
            &[0.0; JOINTS],
            &limits.kp_max_nm_rad,
        )?;
        within(
            "kd_nm_s_rad",
            &command.kd_nm_s_rad,
            &[0.0; JOINTS],
            &limits.kd_max_nm_s_rad,
        )?;
    }
    let twice = limits.effort_nm.map(|e| 2.0 * e);
    within(
        "feedforward_nm",
        &command.feedforward_nm,
        &twice.map(|e| -e),
        &twice,
    )?;
    sequence.check(command.state_sequence)?;
    if command.state_sequence < latest_state {
        return Err(MessageError::Stale {
            answers: command.state_sequence,
            latest: latest_state,
        });
    }
    if command.state_sequence > latest_state {
        return Err(MessageError::Unsolicited {
            answers: command.state_sequence,
            latest: latest_state,
        });
    }
    sequence.accept(command.state_sequence)?;
    Ok(ValidCommand {
        mode,
        control,
        command: *command,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> CommandLimits {
        CommandLimits {
            position_min_rad: [-1.0; JOINTS],
            position_max_rad: [1.0; JOINTS],
            velocity_max_rad_s: [5.0; JOINTS],
            kp_max_nm_rad: [1e5; JOINTS],
            kd_max_nm_s_rad: [1e3; JOINTS],
            effort_nm: [100.0; JOINTS],
        }
    }

    fn state(sequence: u64) -> JointState {
        JointState {
            sequence,
            foot_force_n: [700.0, 0.0],
            foot_cop_m: [[0.1, 0.1], [f64::NAN, f64::NAN]],
            ..JointState::default()
        }
    }

    #[test]
    fn a_good_state_passes_and_its_repeat_is_a_duplicate() {
        let mut seq = SequenceCheck::new();
        validate_state(&state(1), &mut seq).unwrap();
        validate_state(&state(2), &mut seq).unwrap();
        assert_eq!(
            validate_state(&state(2), &mut seq),
            Err(MessageError::Duplicate { sequence: 2 })
        );
        assert_eq!(
            validate_state(&state(1), &mut seq),
            Err(MessageError::OutOfOrder {
                last: 2,
                received: 1
            })
        );
        assert_eq!(seq.last(), Some(2));
    }

    #[test]
    fn non_finite_states_are_refused_without_moving_the_sequence() {
        let mut seq = SequenceCheck::new();
        let mut s = state(1);
        s.velocity_rad_s[3] = f64::NAN;
        assert_eq!(
            validate_state(&s, &mut seq),
            Err(MessageError::NonFinite {
                field: "velocity_rad_s"
            })
        );
        let mut s = state(1);
        s.foot_cop_m[0][1] = f64::INFINITY; // loaded foot: must be finite
        assert!(validate_state(&s, &mut seq).is_err());
        let mut s = state(1);
        s.imu_quaternion_wxyz = [0.5, 0.0, 0.0, 0.0];
        assert!(matches!(
            validate_state(&s, &mut seq),
            Err(MessageError::OutOfRange { .. })
        ));
        assert_eq!(seq.last(), None);
    }

    #[test]
    fn commands_must_answer_the_latest_state_exactly_once() {
        let mut seq = SequenceCheck::new();
        let c = JointCommand::passive(5, Mode::Damp);
        assert_eq!(
            validate_command(&c, 6, &limits(), &mut seq),
            Err(MessageError::Stale {
                answers: 5,
                latest: 6
            })
        );
        assert_eq!(
            validate_command(&c, 4, &limits(), &mut seq),
            Err(MessageError::Unsolicited {
                answers: 5,
                latest: 4
            })
        );
        let ok = validate_command(&c, 5, &limits(), &mut seq).unwrap();
        assert_eq!(ok.mode(), Mode::Damp);
        assert_eq!(
            validate_command(&c, 5, &limits(), &mut seq),
            Err(MessageError::Duplicate { sequence: 5 })
        );
    }

    #[test]
    fn bad_codes_ranges_and_numbers_are_refused() {
        let mut seq = SequenceCheck::new();
        let mut c = JointCommand::pd(
            1,
            [0.0; JOINTS],
            [0.0; JOINTS],
            [10.0; JOINTS],
            [1.0; JOINTS],
            [0.0; JOINTS],
        );
        c.mode = 9;
        assert_eq!(
            validate_command(&c, 1, &limits(), &mut seq),
            Err(MessageError::UnknownMode { code: 9 })
        );
        c.mode = Mode::Run.code();
        c.position_rad[4] = 1.5;
        assert!(matches!(
            validate_command(&c, 1, &limits(), &mut seq),
            Err(MessageError::OutOfRange {
                field: "position_rad",
                index: 4,
                ..
            })
        ));
        c.position_rad[4] = 0.0;
        c.kd_nm_s_rad[0] = -1.0;
        assert!(validate_command(&c, 1, &limits(), &mut seq).is_err());
        c.kd_nm_s_rad[0] = 1.0;
        c.feedforward_nm[11] = f64::NAN;
        assert_eq!(
            validate_command(&c, 1, &limits(), &mut seq),
            Err(MessageError::NonFinite {
                field: "feedforward_nm"
            })
        );
        c.feedforward_nm[11] = 0.0;
        assert!(validate_command(&c, 1, &limits(), &mut seq).is_ok());
    }

    #[test]
    fn counters_sort_refusals() {
        let mut n = RejectCounters::default();
        n.record(&MessageError::NonFinite { field: "x" });
        n.record(&MessageError::Duplicate { sequence: 1 });
        n.record(&MessageError::Stale {
            answers: 1,
            latest: 2,
        });
        assert_eq!((n.non_finite, n.duplicate, n.late, n.total()), (1, 1, 1, 3));
    }
}
