//! The executive's loop, the same against any [`ExecutiveIo`]: wait for a
//! state, validate it, check for a fall, run the [`ControlLaw`], enforce
//! the command limits, answer, log.
//!
//! | situation | what the executive does | outcome, exit code |
//! |---|---|---|
//! | no first state within `connect_timeout` | nothing was commanded | [`ExecOutcome::NeverConnected`], 3 |
//! | no valid state for `state_timeout`, and no plant serves the link any more (its process is gone) | stops commanding, logs, flushes | [`ExecOutcome::PlantLost`], 3 |
//! | no valid state for `state_timeout`, the plant still there | waits, checking every 0.5 ms, up to `late_limit`; counts a late state | then [`ExecOutcome::PlantLost`], 3 |
//! | state refused (non-finite, duplicate, out of order, bad ranges) | ignores it, counts it, logs a warning | - |
//! | plant reports `FALLEN`, or pelvis tilt / CoM height past [`FallLimits`] | commands `Damp`, logs the fall | [`ExecOutcome::Fell`], 4 |
//! | the law finishes, or the first interrupt (SIGINT, SIGTERM) of the run | the hand-over: the law goes on (a walk keeps to its schedule, then balances) and every command asks for the support ([`request::SUPPORT`]) | - |
//! | handing over, the plant reports `SUPPORTED` | answers that state with `Hold` and stops | [`ExecOutcome::Finished`], 0 |
//! | the second interrupt (the operator's emergency stop), or an interrupt before the first state | commands `Damp` (after the first state): an unsupported robot falls | [`ExecOutcome::Interrupted`], 130 |
//! | transport error | stops | [`ExecOutcome::Io`], 5 |
//!
//! Before a command leaves, PD targets are clamped into the joint range and
//! feed-forward torques into the effort limits, so the plant's own checks
//! are a second line, not the only one.
//!
//! A safe end of run: joint PD does not balance this robot, and a plant
//! whose executive has gone damps it, so an executive that stopped after
//! its task would leave the robot to fall. It never does: it stops only on
//! a state that reports the robot carried by an external support
//! (`SUPPORTED`), on a fall, on a lost plant, or on the operator's second
//! interrupt. A plant that cannot report a support keeps its executive
//! balancing until the operator stops it.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Quaternion, UnitQuaternion, Vector3};
use rehab_core::kinematics::{Model, Side};

use crate::io::ExecutiveIo;
use crate::msg::{
    request, status, validate_state, CommandLimits, JointCommand, JointState, MessageError, Mode,
    RejectCounters, SequenceCheck, JOINTS,
};

/// What a [`ControlLaw`] says after a tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LawStep {
    /// Keep going.
    Continue,
    /// The task is done: the executive holds.
    Finished,
}

/// A control law run by the executive once per valid state. `step` writes
/// into a preallocated command and must not allocate.
///
/// After `step` has returned [`LawStep::Finished`] the executive keeps
/// calling it until the robot is supported: a law whose task is done keeps
/// its robot where the task left it (the standing and balance laws their
/// posture, the walk law its balance in double support).
pub trait ControlLaw {
    /// Called once with the first valid state, before any `step`.
    fn start(&mut self, first: &JointState);
    /// One tick: fill `command` (mode, control, targets, gains, torques;
    /// the executive sets `state_sequence`).
    fn step(&mut self, state: &JointState, command: &mut JointCommand) -> LawStep;
}

/// Fall thresholds of the executive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FallLimits {
    /// Largest pelvis tilt from the vertical (rad), from the IMU.
    pub max_tilt_rad: f64,
    /// Smallest CoM height above the lower sole (m), from the IMU's
    /// orientation and the leg kinematics.
    pub min_com_height_m: f64,
}

impl Default for FallLimits {
    /// 45 deg of tilt; 0.6 m of CoM height (standing: about 0.92 m; the
    /// deepest crouch of the gait keeps it above 0.85 m).
    fn default() -> Self {
        Self {
            max_tilt_rad: core::f64::consts::FRAC_PI_4,
            min_com_height_m: 0.6,
        }
    }
}

/// Settings of the executive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExecConfig {
    /// Longest wait for the first state.
    pub connect_timeout: Duration,
    /// Silence of the plant after which the executive checks whether the
    /// plant is still there (its process alive).
    pub state_timeout: Duration,
    /// Longest silence of a plant that is still there.
    pub late_limit: Duration,
    /// Ranges enforced on every command.
    pub limits: CommandLimits,
    /// Fall thresholds.
    pub fall: FallLimits,
}

/// How the executive's run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum ExecOutcome {
    /// The task is over and the plant reported the robot supported; the
    /// state that said so was answered with `Hold`.
    Finished,
    /// No first state arrived.
    NeverConnected,
    /// The plant fell silent.
    PlantLost {
        /// Silence measured when the executive gave up.
        silent_for: Duration,
    },
    /// A fall was detected.
    Fell {
        /// What tripped.
        reason: String,
    },
    /// Stopped by the operator's second interrupt (an emergency stop): the
    /// robot was damped, supported or not.
    Interrupted,
    /// A transport error.
    Io(String),
}

impl ExecOutcome {
    /// The process exit code documented in the module table.
    pub fn exit_code(&self) -> i32 {
        match self {
            ExecOutcome::Finished => 0,
            ExecOutcome::NeverConnected | ExecOutcome::PlantLost { .. } => 3,
            ExecOutcome::Fell { .. } => 4,
            ExecOutcome::Io(_) => 5,
            ExecOutcome::Interrupted => 130,
        }
    }
}

/// Why the executive hands over.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HandOverCause {
    /// The law finished its task.
    TaskDone,
    /// The operator interrupted the task (first SIGINT or SIGTERM).
    Interrupted,
}

/// What the executive reports as it runs (to a log, a terminal).
pub trait ExecObserver {
    /// A valid state and the command that answered it.
    fn tick(&mut self, state: &JointState, command: &JointCommand);
    /// The hand-over began after `state` was answered: the law keeps
    /// balancing and the commands ask for the support.
    fn handing_over(&mut self, _state: &JointState, _cause: HandOverCause) {}
    /// A refused state.
    fn rejected(&mut self, error: &MessageError);
    /// The run ended.
    fn finished(&mut self, outcome: &ExecOutcome);
}

/// An observer that ignores everything.
pub struct Silent;

impl ExecObserver for Silent {
    fn tick(&mut self, _: &JointState, _: &JointCommand) {}
    fn rejected(&mut self, _: &MessageError) {}
    fn finished(&mut self, _: &ExecOutcome) {}
}

/// Counts of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExecSummary {
    /// Commands sent.
    pub ticks: u64,
    /// States refused, by reason.
    pub rejected: RejectCounters,
    /// Longest wait for a state (s) after the first.
    pub max_state_gap_s: f64,
    /// States that came after `state_timeout` from a plant still there.
    pub late_states: u64,
    /// Valid states skipped because a newer one was already queued.
    pub skipped_states: u64,
    /// Plant time (s) at which the hand-over began; NaN without one.
    pub hand_over_at_s: f64,
    /// Plant time (s) of the first state reporting the robot supported
    /// during the hand-over; NaN if none came.
    pub supported_at_s: f64,
}

impl Default for ExecSummary {
    fn default() -> Self {
        Self {
            ticks: 0,
            rejected: RejectCounters::default(),
            max_state_gap_s: 0.0,
            late_states: 0,
            skipped_states: 0,
            hand_over_at_s: f64::NAN,
            supported_at_s: f64::NAN,
        }
    }
}

/// Fall test from a state: the plant's flag, the IMU tilt, and the CoM
/// height above the lower sole by the leg kinematics.
pub fn detect_fall(model: &Model, state: &JointState, limits: &FallLimits) -> Option<String> {
    if state.status & status::FALLEN != 0 {
        return Some("plant reports a fall".into());
    }
    let [w, x, y, z] = state.imu_quaternion_wxyz;
    let rotation = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z));
    let up = rotation * Vector3::z();
    let tilt = up.z.clamp(-1.0, 1.0).acos();
    if tilt > limits.max_tilt_rad {
        return Some(format!("pelvis tilt {:.1} deg", tilt.to_degrees()));
    }
    let pelvis = Isometry3::from_parts(nalgebra::Translation3::identity(), rotation);
    let Ok(kin) = model.forward(&pelvis, &state.position_rad) else {
        return Some("kinematics failed on the measured joints".into());
    };
    let lowest = kin
        .foot_pose(Side::Left)
        .translation
        .z
        .min(kin.foot_pose(Side::Right).translation.z);
    let height = kin.com().z - lowest;
    if height < limits.min_com_height_m {
        return Some(format!("CoM height {height:.3} m"));
    }
    None
}

/// Clamps PD targets into the joint range and torques into the efforts.
pub fn enforce_limits(command: &mut JointCommand, limits: &CommandLimits) {
    for j in 0..JOINTS {
        command.position_rad[j] =
            command.position_rad[j].clamp(limits.position_min_rad[j], limits.position_max_rad[j]);
        let v = limits.velocity_max_rad_s[j];
        command.velocity_rad_s[j] = command.velocity_rad_s[j].clamp(-v, v);
        command.kp_nm_rad[j] = command.kp_nm_rad[j].clamp(0.0, limits.kp_max_nm_rad[j]);
        command.kd_nm_s_rad[j] = command.kd_nm_s_rad[j].clamp(0.0, limits.kd_max_nm_s_rad[j]);
        let e = limits.effort_nm[j];
        command.feedforward_nm[j] = command.feedforward_nm[j].clamp(-e, e);
    }
}

/// Longest wait, after a law's start, for a state newer than those queued
/// during it (two periods of a plant that waits for its first command).
pub const FRESH_STATE_WAIT: Duration = Duration::from_millis(2);

/// Validates `state` in sequence; a refusal is counted and reported.
fn accept_state<O: ExecObserver>(
    state: &JointState,
    states: &mut SequenceCheck,
    summary: &mut ExecSummary,
    observer: &mut O,
) -> bool {
    match validate_state(state, states) {
        Ok(()) => true,
        Err(e) => {
            summary.rejected.record(&e);
            observer.rejected(&e);
            false
        }
    }
}

/// Where a run of the executive is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum RunPhase {
    /// No valid state yet: the law has not started.
    Connecting,
    /// The law's task.
    Task,
    /// The task is over: the law keeps balancing, every command asks for
    /// the support, and the run ends on the first state reporting it.
    HandOver,
}

/// Runs `law` over `io` until the task is over and the robot supported,
/// the plant is lost or falls, or the operator interrupts twice.
pub fn run_executive<I: ExecutiveIo, L: ControlLaw, O: ExecObserver>(
    io: &mut I,
    law: &mut L,
    model: &Model,
    cfg: &ExecConfig,
    interrupt: &AtomicBool,
    observer: &mut O,
) -> (ExecOutcome, ExecSummary) {
    let mut summary = ExecSummary::default();
    let mut states = SequenceCheck::new();
    let mut command = JointCommand::default();
    let mut phase = RunPhase::Connecting;
    let mut interrupted_once = false;
    let mut last_valid = Instant::now();
    let outcome = loop {
        // Before the first state nothing was commanded: the plant still
        // waits, holding, and an interrupt ends the run at once.
        if phase == RunPhase::Connecting && interrupt.load(Ordering::Relaxed) {
            break ExecOutcome::Interrupted;
        }
        let started = phase != RunPhase::Connecting;
        let silence = last_valid.elapsed();
        if !started && silence >= cfg.connect_timeout {
            break ExecOutcome::NeverConnected;
        }
        let overdue = started && silence >= cfg.state_timeout;
        if overdue && (silence >= cfg.late_limit || !io.plant_present()) {
            break ExecOutcome::PlantLost {
                silent_for: last_valid.elapsed(),
            };
        }
        let wait = if !started {
            // Short waits, so that an interrupt is seen within 50 ms.
            cfg.connect_timeout
                .saturating_sub(silence)
                .min(Duration::from_millis(50))
        } else if overdue {
            Duration::from_micros(500)
        } else {
            cfg.state_timeout.saturating_sub(silence)
        };
        let received = match io.receive_state(wait) {
            Ok(r) => r,
            Err(crate::io::ReceiveError::Disconnected) if started => {
                break ExecOutcome::PlantLost {
                    silent_for: last_valid.elapsed(),
                }
            }
            Err(e) => break ExecOutcome::Io(e.to_string()),
        };
        // Every queued state is validated in order (so that refusals are
        // counted), and only the newest valid one is answered: answering an
        // older one would be refused by the plant as late.
        let mut newest = None;
        let mut next = received;
        while let Some(s) = next {
            if accept_state(&s, &mut states, &mut summary, observer) {
                if newest.is_some() {
                    summary.skipped_states += 1;
                }
                newest = Some(s);
            }
            next = io.receive_state(Duration::ZERO).unwrap_or(None);
        }
        let Some(state) = newest else {
            continue;
        };
        if started {
            let gap = last_valid.elapsed();
            summary.max_state_gap_s = summary.max_state_gap_s.max(gap.as_secs_f64());
            if gap >= cfg.state_timeout {
                summary.late_states += 1;
            }
        }
        last_valid = Instant::now();
        let mut state = state;
        if phase == RunPhase::Connecting {
            law.start(&state);
            phase = RunPhase::Task;
            // A law's start may take longer than the plant's period (the
            // walk law builds its controller, over 1 ms): the state it
            // started from is stale by then, and so may be the states queued
            // meanwhile; an answer to either would be refused as late. So
            // the queue is dropped (each state validated and counted) and
            // the first state published after it is answered, as soon as it
            // comes; if none comes within [`FRESH_STATE_WAIT`], the newest
            // queued one. A plant that waits for its first command holds
            // still, so the law starts from the robot it will command.
            let mut queued = None;
            while let Some(s) = io.receive_state(Duration::ZERO).unwrap_or(None) {
                if accept_state(&s, &mut states, &mut summary, observer) {
                    queued = Some(s);
                }
            }
            // A waiting plant publishes every 1 ms: wait two periods at most.
            let fresh = match io.receive_state(cfg.state_timeout.min(FRESH_STATE_WAIT)) {
                Ok(Some(s)) if accept_state(&s, &mut states, &mut summary, observer) => Some(s),
                Err(crate::io::ReceiveError::Disconnected) => {
                    break ExecOutcome::PlantLost {
                        silent_for: last_valid.elapsed(),
                    }
                }
                _ => None,
            };
            // Each newer state skips the one before it.
            for s in [queued, fresh].into_iter().flatten() {
                summary.skipped_states += 1;
                state = s;
            }
            last_valid = Instant::now();
        }
        // Read just before the answer, so that the state answered is the
        // first after the interrupt; cleared when read, so that a second
        // one is seen.
        if interrupt.swap(false, Ordering::Relaxed) {
            if interrupted_once {
                // The second interrupt: the operator's emergency stop.
                let damp = JointCommand::passive(state.sequence, Mode::Damp);
                let _ = io.send_command(&damp);
                observer.tick(&state, &damp);
                summary.ticks += 1;
                break ExecOutcome::Interrupted;
            }
            // The first ends the task, not the balance.
            interrupted_once = true;
            if phase == RunPhase::Task {
                phase = RunPhase::HandOver;
            }
        }
        if let Some(reason) = detect_fall(model, &state, &cfg.fall) {
            let damp = JointCommand::passive(state.sequence, Mode::Damp);
            let _ = io.send_command(&damp);
            observer.tick(&state, &damp);
            summary.ticks += 1;
            break ExecOutcome::Fell { reason };
        }
        if phase == RunPhase::HandOver {
            if summary.hand_over_at_s.is_nan() {
                summary.hand_over_at_s = state.plant_time_s;
                observer.handing_over(&state, HandOverCause::Interrupted);
            }
            if state.status & status::SUPPORTED != 0 {
                // Carried by the support: the plant's hold cannot drop the
                // robot any more, and the request stays on.
                summary.supported_at_s = state.plant_time_s;
                let mut hold = JointCommand::passive(state.sequence, Mode::Hold);
                hold.request = request::SUPPORT;
                if let Err(e) = io.send_command(&hold) {
                    break ExecOutcome::Io(e.to_string());
                }
                observer.tick(&state, &hold);
                summary.ticks += 1;
                break ExecOutcome::Finished;
            }
        }
        // The law runs in every phase: after its task it keeps its robot
        // balanced (see [`ControlLaw`]).
        let step = law.step(&state, &mut command);
        enforce_limits(&mut command, &cfg.limits);
        command.state_sequence = state.sequence;
        command.request = match phase {
            RunPhase::HandOver => request::SUPPORT,
            RunPhase::Connecting | RunPhase::Task => 0,
        };
        if let Err(e) = io.send_command(&command) {
            break ExecOutcome::Io(e.to_string());
        }
        observer.tick(&state, &command);
        summary.ticks += 1;
        if step == LawStep::Finished && phase == RunPhase::Task {
            phase = RunPhase::HandOver;
            summary.hand_over_at_s = state.plant_time_s;
            observer.handing_over(&state, HandOverCause::TaskDone);
        }
    };
    observer.finished(&outcome);
    (outcome, summary)
}

/// Holds the standing posture: PD targets move from the measured joints
/// to `target` along a smooth ramp (`ramp_s`), then stay; finished after
/// `duration_s` of plant time.
#[derive(Clone, Debug)]
pub struct StandingLaw {
    target: [f64; JOINTS],
    kp: [f64; JOINTS],
    kd: [f64; JOINTS],
    ramp_s: f64,
    duration_s: f64,
    from: [f64; JOINTS],
    t0: f64,
}

impl StandingLaw {
    /// A law holding `target` (rad) with gains `kp`, `kd`.
    pub fn new(
        target: [f64; JOINTS],
        kp: [f64; JOINTS],
        kd: [f64; JOINTS],
        ramp_s: f64,
        duration_s: f64,
    ) -> Self {
        Self {
            target,
            kp,
            kd,
            ramp_s: ramp_s.max(0.0),
            duration_s,
            from: target,
            t0: 0.0,
        }
    }
}

impl ControlLaw for StandingLaw {
    fn start(&mut self, first: &JointState) {
        self.from = first.position_rad;
        self.t0 = first.plant_time_s;
    }

    fn step(&mut self, state: &JointState, command: &mut JointCommand) -> LawStep {
        let t = state.plant_time_s - self.t0;
        let s = if self.ramp_s > 0.0 {
            (t / self.ramp_s).clamp(0.0, 1.0)
        } else {
            1.0
        };
        // Smoothstep: zero velocity at both ends of the ramp.
        let blend = s * s * (3.0 - 2.0 * s);
        let mut q = [0.0; JOINTS];
        for (j, qj) in q.iter_mut().enumerate() {
            *qj = self.from[j] + (self.target[j] - self.from[j]) * blend;
        }
        *command = JointCommand::pd(
            state.sequence,
            q,
            [0.0; JOINTS],
            self.kp,
            self.kd,
            [0.0; JOINTS],
        );
        if t >= self.duration_s {
            LawStep::Finished
        } else {
            LawStep::Continue
        }
    }
}

/// The standing law with the device's gains: ramps to the model's default
/// standing posture in `ramp_s`, finishes after `duration_s`.
pub fn device_standing_law(
    model: &Model,
    ramp_s: f64,
    duration_s: f64,
) -> Result<StandingLaw, rehab_core::kinematics::PostureError> {
    use rehab_core::kinematics::{STANDING_PELVIS_FORWARD_M, STANDING_PELVIS_LOWERING_M};
    let q = model.standing_posture(STANDING_PELVIS_LOWERING_M, STANDING_PELVIS_FORWARD_M)?;
    Ok(StandingLaw::new(
        q,
        crate::device::DEVICE_KP,
        crate::device::DEVICE_KD,
        ramp_s,
        duration_s,
    ))
}

/// [`model_limits`] with gains up to 4x the device's.
pub fn device_limits(model: &Model) -> CommandLimits {
    model_limits(
        model,
        crate::device::DEVICE_KP.map(|k| 4.0 * k),
        crate::device::DEVICE_KD.map(|k| 4.0 * k),
    )
}

/// Command limits from the model: its joint ranges and efforts, velocity
/// targets up to the model's rate limits, gains up to 4x the device's.
pub fn model_limits(model: &Model, kp_max: [f64; JOINTS], kd_max: [f64; JOINTS]) -> CommandLimits {
    let (lo, hi) = model.limits_rad();
    let mut effort = [0.0; JOINTS];
    let mut velocity = [0.0; JOINTS];
    for (j, joint) in model.joints().iter().enumerate() {
        effort[j] = joint.effort_nm;
        velocity[j] = joint.velocity_rad_s;
    }
    CommandLimits {
        position_min_rad: lo,
        position_max_rad: hi,
        velocity_max_rad_s: velocity,
        kp_max_nm_rad: kp_max,
        kd_max_nm_s_rad: kd_max,
        effort_nm: effort,
    }
}
