//! The two messages exchanged at 1 kHz between the executive and the plant
//! process (the rapier simulator or the hardware): [`JointState`] (plant to
//! executive) and [`JointCommand`] (executive to plant). Both are
//! `#[repr(C)]`, self-contained and `ZeroCopySend` with a stable type name,
//! so a C or C++ hardware process can serve the same iceoryx2 services
//! (layouts in `docs/hardware.md`).
//!
//! Units: SI throughout: rad, rad/s, N m, N, m, s; joints in the model's
//! order (left leg then right leg, each hip abduction, hip rotation, hip
//! flexion, knee, ankle flexion, ankle inversion). On the wire, enums are
//! `u32` codes: [`Mode::from_code`] and [`ControlKind::from_code`] turn them
//! back into types, and [`validate`] refuses any message that does not
//! decode, so the rest of the code never sees a raw code.

mod validate;

use iceoryx2::prelude::ZeroCopySend;

pub use validate::{
    validate_command, validate_state, CommandLimits, MessageError, RejectCounters, SequenceCheck,
    ValidCommand,
};

/// Number of actuated joints.
pub const JOINTS: usize = 12;

/// Bits of [`JointState::status`].
pub mod status {
    /// The plant damps its joints (`tau = -Kd qdot`): no valid command
    /// arrived before the deadline, or the executive asked for it.
    pub const DAMPING: u32 = 1 << 0;
    /// The plant holds its last position with its own PD.
    pub const HOLDING: u32 = 1 << 1;
    /// Motors off (`tau = 0`).
    pub const STOPPED: u32 = 1 << 2;
    /// The plant detected a fall (pelvis tilt or height past its limits).
    pub const FALLEN: u32 = 1 << 3;
    /// The last deadline of the executive was missed (cleared by the next
    /// valid command).
    pub const DEADLINE_MISSED: u32 = 1 << 4;
    /// At least one joint is at its range limit; outward torque is cut.
    pub const JOINT_LIMIT: u32 = 1 << 5;
    /// At least one torque was clamped to the joint's effort limit.
    pub const TORQUE_LIMIT: u32 = 1 << 6;
    /// The last command was rejected (non-finite, stale, out of order...).
    pub const COMMAND_REJECTED: u32 = 1 << 7;
    /// An external support carries the robot (a hoist, a frame, a seat),
    /// by the plant's own sensor. It is the only state in which the
    /// plant's `Hold`, `Damp` or `Stop` cannot drop the patient: the
    /// executive ends a run on it ([`super::request::SUPPORT`]).
    pub const SUPPORTED: u32 = 1 << 8;
    /// Every bit a plant may set.
    pub const ALL: u32 = (1 << 9) - 1;
}

/// Bits of [`JointCommand::request`]: what the executive asks of the
/// device beyond the joints. A plant keeps the last request of a valid
/// command until a valid command changes it, also while it damps.
pub mod request {
    /// Engage the external support (hoist, frame, seat): the executive's
    /// task is over and it balances until the plant reports
    /// [`super::status::SUPPORTED`]. On a device the request reaches the
    /// operator's panel or the hoist; `rehab-sim` engages its simulated
    /// hoist.
    pub const SUPPORT: u32 = 1 << 0;
    /// Every bit an executive may set.
    pub const ALL: u32 = (1 << 1) - 1;
}

/// The plant's measurements after one step, published once per tick.
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[type_name("rehab::JointState/1")]
#[repr(C)]
pub struct JointState {
    /// Strictly increasing, one per plant step, starting at 1.
    pub sequence: u64,
    /// Plant time (s) at the measurement.
    pub plant_time_s: f64,
    /// Joint angles (rad).
    pub position_rad: [f64; JOINTS],
    /// Joint rates (rad/s).
    pub velocity_rad_s: [f64; JOINTS],
    /// Torques applied during the last step (N m), after the plant's limits.
    pub torque_nm: [f64; JOINTS],
    /// Pelvis orientation from the IMU's attitude filter, unit quaternion
    /// `(w, x, y, z)`, world frame z up.
    pub imu_quaternion_wxyz: [f64; 4],
    /// Gyroscope, pelvis frame (rad/s).
    pub imu_gyro_rad_s: [f64; 3],
    /// Accelerometer (specific force), pelvis frame (m/s^2).
    pub imu_accelerometer_m_s2: [f64; 3],
    /// Normal force of each foot (N), left then right.
    pub foot_force_n: [f64; 2],
    /// Measured CoP of each foot (m, world x and y); NaN without contact.
    pub foot_cop_m: [[f64; 2]; 2],
    /// Bits of [`status`].
    pub status: u32,
    /// Commands rejected by the plant so far.
    pub rejected_commands: u32,
    /// Deadlines of the executive missed so far.
    pub missed_deadlines: u32,
    /// Reserved, zero.
    pub reserved: u32,
}

impl Default for JointState {
    fn default() -> Self {
        Self {
            sequence: 0,
            plant_time_s: 0.0,
            position_rad: [0.0; JOINTS],
            velocity_rad_s: [0.0; JOINTS],
            torque_nm: [0.0; JOINTS],
            imu_quaternion_wxyz: [1.0, 0.0, 0.0, 0.0],
            imu_gyro_rad_s: [0.0; 3],
            imu_accelerometer_m_s2: [0.0; 3],
            foot_force_n: [0.0; 2],
            foot_cop_m: [[f64::NAN; 2]; 2],
            status: 0,
            rejected_commands: 0,
            missed_deadlines: 0,
            reserved: 0,
        }
    }
}

/// What the drives do with a [`JointCommand`]. Wire codes 0..=3.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Mode {
    /// Apply the command's torques or PD law.
    Run = 0,
    /// Damp every joint, `tau = -Kd qdot` with the plant's damping gains.
    Damp = 1,
    /// Hold the position the joints had when the hold began, with the
    /// plant's own PD gains.
    Hold = 2,
    /// Motors off, `tau = 0`.
    Stop = 3,
}

impl Mode {
    /// The mode of a wire code, `None` for an unknown code.
    pub const fn from_code(code: u32) -> Option<Mode> {
        match code {
            0 => Some(Mode::Run),
            1 => Some(Mode::Damp),
            2 => Some(Mode::Hold),
            3 => Some(Mode::Stop),
            _ => None,
        }
    }

    /// The wire code.
    pub const fn code(self) -> u32 {
        self as u32
    }
}

/// How the plant turns a [`Mode::Run`] command into torques. Wire codes 0..=1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ControlKind {
    /// `tau = feedforward_nm`.
    Torque = 0,
    /// `tau = kp (q* - q) + kd (qdot* - qdot) + feedforward_nm`, evaluated
    /// by the plant on its freshest measurement.
    Pd = 1,
}

impl ControlKind {
    /// The kind of a wire code, `None` for an unknown code.
    pub const fn from_code(code: u32) -> Option<ControlKind> {
        match code {
            0 => Some(ControlKind::Torque),
            1 => Some(ControlKind::Pd),
            _ => None,
        }
    }

    /// The wire code.
    pub const fn code(self) -> u32 {
        self as u32
    }
}

/// The executive's answer to one [`JointState`].
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[type_name("rehab::JointCommand/2")]
#[repr(C)]
pub struct JointCommand {
    /// The [`JointState::sequence`] this command answers.
    pub state_sequence: u64,
    /// [`Mode`] code.
    pub mode: u32,
    /// [`ControlKind`] code.
    pub control: u32,
    /// PD position targets (rad); ignored for [`ControlKind::Torque`].
    pub position_rad: [f64; JOINTS],
    /// PD velocity targets (rad/s); ignored for [`ControlKind::Torque`].
    pub velocity_rad_s: [f64; JOINTS],
    /// PD stiffness (N m/rad), `>= 0`.
    pub kp_nm_rad: [f64; JOINTS],
    /// PD damping (N m s/rad), `>= 0`.
    pub kd_nm_s_rad: [f64; JOINTS],
    /// Feed-forward torque (N m).
    pub feedforward_nm: [f64; JOINTS],
    /// Bits of [`request`].
    pub request: u32,
    /// Reserved, zero.
    pub reserved: u32,
}

impl JointCommand {
    /// A command of `mode` with no torque, answering `state_sequence`.
    pub fn passive(state_sequence: u64, mode: Mode) -> Self {
        Self {
            state_sequence,
            mode: mode.code(),
            control: ControlKind::Torque.code(),
            position_rad: [0.0; JOINTS],
            velocity_rad_s: [0.0; JOINTS],
            kp_nm_rad: [0.0; JOINTS],
            kd_nm_s_rad: [0.0; JOINTS],
            feedforward_nm: [0.0; JOINTS],
            request: 0,
            reserved: 0,
        }
    }

    /// Whether the command asks for the external support.
    pub fn requests_support(&self) -> bool {
        self.request & request::SUPPORT != 0
    }

    /// A PD command in [`Mode::Run`].
    pub fn pd(
        state_sequence: u64,
        position_rad: [f64; JOINTS],
        velocity_rad_s: [f64; JOINTS],
        kp_nm_rad: [f64; JOINTS],
        kd_nm_s_rad: [f64; JOINTS],
        feedforward_nm: [f64; JOINTS],
    ) -> Self {
        Self {
            state_sequence,
            mode: Mode::Run.code(),
            control: ControlKind::Pd.code(),
            position_rad,
            velocity_rad_s,
            kp_nm_rad,
            kd_nm_s_rad,
            feedforward_nm,
            request: 0,
            reserved: 0,
        }
    }
}

impl Default for JointCommand {
    fn default() -> Self {
        Self::passive(0, Mode::Damp)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layouts_are_stable() {
        // 2 x u64/f64 + 3 x 12 f64 + 4 + 3 + 3 + 2 + 4 f64 + 4 u32.
        assert_eq!(core::mem::size_of::<JointState>(), 8 * (2 + 36 + 16) + 16);
        assert_eq!(core::mem::align_of::<JointState>(), 8);
        assert_eq!(core::mem::size_of::<JointCommand>(), 8 + 8 + 8 * 60 + 8);
    }

    #[test]
    fn codes_round_trip_and_unknown_codes_are_refused() {
        for m in [Mode::Run, Mode::Damp, Mode::Hold, Mode::Stop] {
            assert_eq!(Mode::from_code(m.code()), Some(m));
        }
        assert_eq!(Mode::from_code(4), None);
        for c in [ControlKind::Torque, ControlKind::Pd] {
            assert_eq!(ControlKind::from_code(c.code()), Some(c));
        }
        assert_eq!(ControlKind::from_code(7), None);
    }

    #[test]
    fn type_names_carry_a_version() {
        // SAFETY-free: type_name is an unsafe fn of the trait only because
        // implementing it wrongly is unsafe; calling it is not.
        let state = unsafe { <JointState as ZeroCopySend>::type_name() };
        let command = unsafe { <JointCommand as ZeroCopySend>::type_name() };
        assert_eq!(state, "rehab::JointState/1");
        assert_eq!(command, "rehab::JointCommand/2");
    }
}
