//! The conformance checker run by `rehab-hal check` against any plant
//! process serving the joint IO services (the simulator or hardware). It
//! plays a careful executive and reports every violation of the contract
//! of `docs/hardware.md`:
//!
//! 1. **states**: each state validates (finite, ranges, quaternion norm,
//!    status bits), sequence numbers increase, plant time never goes back;
//! 2. **answers**: `Hold` commands answering each state; the round trip
//!    (command sent to next state received) is measured. A `DAMPING` state
//!    after an answer is the plant's violation only if the plant took the
//!    answer in time: when it refused that answer as late (its
//!    `rejected_commands` grows within [`LATE_ANSWER_WINDOW`] states, and
//!    the checker sends nothing else it could refuse), or when the checker
//!    found states queued behind a newer one (it read them too late to
//!    answer them), the miss is the checker's own, counted in [`CheckReport::checker_late_answers`] with
//!    the checker's own answer time, and not a violation: the verdict is
//!    the plant's, whatever the load of the machine;
//! 3. **refusals**: a command with a NaN torque, then a duplicate, must be
//!    refused (`rejected_commands` grows, `COMMAND_REJECTED` set) and not
//!    acted on;
//! 4. **deadline**: the checker falls silent; the plant must report
//!    `DAMPING` no earlier than its deadline and within the deadline plus
//!    5 ms, then obey again (`DAMPING` cleared) once answered.

use std::time::{Duration, Instant};

use crate::io::ExecutiveIo;
use crate::msg::{status, validate_state, JointCommand, JointState, Mode, SequenceCheck};

/// Settings of a check.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CheckConfig {
    /// Longest wait for the first state.
    pub connect_timeout: Duration,
    /// States answered in phase 2.
    pub answered_states: u32,
    /// The plant's command deadline.
    pub plant_deadline: Duration,
    /// Allowed delay of the damping fallback after the deadline.
    pub damping_allowance: Duration,
}

impl Default for CheckConfig {
    fn default() -> Self {
        Self {
            connect_timeout: Duration::from_secs(10),
            answered_states: 1000,
            plant_deadline: Duration::from_millis(2),
            damping_allowance: Duration::from_millis(5),
        }
    }
}

/// States after a `DAMPING` state within which the plant's refusal of the
/// checker's answer as late must show in `rejected_commands`: the refusal
/// happens while the plant waits for the next answer, and shows one state
/// later.
pub const LATE_ANSWER_WINDOW: u32 = 5;

/// What a check found.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CheckReport {
    /// Every violation of the plant, in order.
    pub violations: Vec<String>,
    /// States received.
    pub states: u64,
    /// Round trips measured (ns), sorted.
    pub round_trips_ns: Vec<u64>,
    /// The checker's own answer times (ns, from receiving a state to
    /// sending its answer), sorted.
    pub answer_times_ns: Vec<u64>,
    /// Damping states after an answer that the plant refused as late: the
    /// checker's own misses (a loaded machine), not the plant's.
    pub checker_late_answers: Vec<String>,
    /// Silence to the first `DAMPING` state (ms).
    pub damping_after_ms: Option<f64>,
}

impl CheckReport {
    /// Whether the plant conformed.
    pub fn passed(&self) -> bool {
        self.violations.is_empty()
    }
}

struct Session<'a, I: ExecutiveIo> {
    io: &'a mut I,
    sequence: SequenceCheck,
    last_time: f64,
    report: CheckReport,
    /// Valid states that the last [`Session::next`] found queued behind a
    /// newer one: states the checker read too late to answer.
    skipped: u32,
}

impl<I: ExecutiveIo> Session<'_, I> {
    /// Next state that validates, within `timeout`; violations recorded.
    fn next(&mut self, timeout: Duration) -> Option<JointState> {
        let start = Instant::now();
        loop {
            let left = timeout.saturating_sub(start.elapsed());
            let s = match self.io.receive_state(left) {
                Ok(Some(s)) => s,
                Ok(None) => return None,
                Err(e) => {
                    self.report.violations.push(format!("transport: {e}"));
                    return None;
                }
            };
            // The newest of the queued states: answering an older one
            // would (rightly) be refused by the plant as late.
            let mut newest = None;
            let mut next = Some(s);
            self.skipped = 0;
            while let Some(s) = next {
                self.report.states += 1;
                match validate_state(&s, &mut self.sequence) {
                    Ok(()) => {
                        if s.plant_time_s < self.last_time {
                            self.report.violations.push(format!(
                                "state {}: plant time went back from {} to {}",
                                s.sequence, self.last_time, s.plant_time_s
                            ));
                        }
                        self.last_time = s.plant_time_s;
                        if newest.is_some() {
                            self.skipped += 1;
                        }
                        newest = Some(s);
                    }
                    Err(e) => self.report.violations.push(format!("state refused: {e}")),
                }
                next = self.io.receive_state(Duration::ZERO).unwrap_or(None);
            }
            if newest.is_some() {
                return newest;
            }
        }
    }

    fn send(&mut self, c: &JointCommand) {
        if let Err(e) = self.io.send_command(c) {
            self.report.violations.push(format!("transport: {e}"));
        }
    }
}

/// Runs the four phases against the plant behind `io`.
pub fn check_plant<I: ExecutiveIo>(io: &mut I, cfg: &CheckConfig) -> CheckReport {
    let mut s = Session {
        io,
        sequence: SequenceCheck::new(),
        last_time: f64::NEG_INFINITY,
        report: CheckReport::default(),
        skipped: 0,
    };
    let step_timeout = cfg.plant_deadline + Duration::from_millis(50);
    let Some(mut state) = s.next(cfg.connect_timeout) else {
        s.report.violations.push("no state from the plant".into());
        return s.report;
    };
    // Phase 2: answered states and round trips.
    let mut trips = Vec::with_capacity(cfg.answered_states as usize);
    let mut answer_times = Vec::with_capacity(cfg.answered_states as usize);
    let mut received_at = Instant::now();
    // A `DAMPING` state after an answer, not yet told apart: (its sequence,
    // the refusals counted before the answer, the answer's time, the states
    // seen since).
    let mut open: Option<(u64, u32, Duration, u32)> = None;
    for _ in 0..cfg.answered_states {
        let sent = Instant::now();
        s.send(&JointCommand::passive(state.sequence, Mode::Hold));
        let answered_in = received_at.elapsed();
        answer_times.push(u64::try_from(answered_in.as_nanos()).unwrap_or(u64::MAX));
        let Some(next) = s.next(step_timeout) else {
            s.report
                .violations
                .push("plant stopped publishing while answered".into());
            return s.report;
        };
        received_at = Instant::now();
        trips.push(u64::try_from(sent.elapsed().as_nanos()).unwrap_or(u64::MAX));
        if let Some((damped, before, took, seen)) = open {
            if next.rejected_commands > before {
                s.report.checker_late_answers.push(format!(
                    "state {damped}: the checker's answer came late (sent {:.2} ms after its state arrived) and the plant refused it",
                    took.as_secs_f64() * 1e3
                ));
                open = None;
            } else if seen + 1 >= LATE_ANSWER_WINDOW {
                s.report.violations.push(format!(
                    "state {damped}: damping although answered, and the answer was not refused as late"
                ));
                open = None;
            } else {
                open = Some((damped, before, took, seen + 1));
            }
        }
        if next.status & status::DAMPING != 0 && open.is_none() {
            if s.skipped > 0 {
                // States came that the checker read only after a newer one:
                // it never answered them, and the plant rightly damped.
                s.report.checker_late_answers.push(format!(
                    "state {}: the checker read {} state(s) too late to answer them",
                    next.sequence, s.skipped
                ));
            } else {
                open = Some((next.sequence, state.rejected_commands, answered_in, 0));
            }
        }
        state = next;
    }
    if let Some((damped, ..)) = open {
        s.report.violations.push(format!(
            "state {damped}: damping although answered, and the answer was not refused as late"
        ));
    }
    trips.sort_unstable();
    answer_times.sort_unstable();
    s.report.round_trips_ns = trips;
    s.report.answer_times_ns = answer_times;

    // Phase 3: a NaN command, then a duplicate of a good one.
    let rejected_before = state.rejected_commands;
    let mut bad = JointCommand::passive(state.sequence, Mode::Run);
    bad.feedforward_nm[3] = f64::NAN;
    s.send(&bad);
    s.send(&JointCommand::passive(state.sequence, Mode::Hold));
    s.send(&JointCommand::passive(state.sequence, Mode::Hold));
    // The refusals show in the states that follow.
    let mut seen_rejections = false;
    for _ in 0..20 {
        let Some(next) = s.next(step_timeout) else {
            break;
        };
        s.send(&JointCommand::passive(next.sequence, Mode::Hold));
        if next.rejected_commands >= rejected_before + 2 {
            seen_rejections = true;
            state = next;
            break;
        }
        state = next;
    }
    if !seen_rejections {
        s.report.violations.push(format!(
            "a NaN command and a duplicate were not both counted as rejected (count {} -> {})",
            rejected_before, state.rejected_commands
        ));
    }

    // Phase 4: silence, then answer again.
    let silent_from = Instant::now();
    let mut damping_at = None;
    while silent_from.elapsed() < Duration::from_millis(100) {
        let Some(next) = s.next(step_timeout) else {
            s.report
                .violations
                .push("plant stopped publishing when the checker fell silent".into());
            return s.report;
        };
        state = next;
        if next.status & status::DAMPING != 0 {
            damping_at = Some(silent_from.elapsed());
            break;
        }
    }
    match damping_at {
        None => s
            .report
            .violations
            .push("no DAMPING within 100 ms of silence".into()),
        Some(t) => {
            s.report.damping_after_ms = Some(t.as_secs_f64() * 1e3);
            // The damping state is published after the step that damped,
            // one period after the deadline at most.
            let allowed = cfg.plant_deadline + cfg.damping_allowance + Duration::from_millis(1);
            // The unanswered state was published after the silence began,
            // so a plant that keeps its deadline damps after it.
            if t < cfg.plant_deadline {
                s.report.violations.push(format!(
                    "DAMPING after {:.2} ms of silence, before the deadline of {:.2} ms",
                    t.as_secs_f64() * 1e3,
                    cfg.plant_deadline.as_secs_f64() * 1e3
                ));
            }
            if t > allowed && s.skipped > 0 {
                // The damping state came with older ones queued: the checker
                // read it late, and `t` includes its own delay.
                s.report.checker_late_answers.push(format!(
                    "DAMPING seen after {:.2} ms of silence, read with {} older state(s) queued: the delay is the checker's too, not judged",
                    t.as_secs_f64() * 1e3,
                    s.skipped
                ));
            } else if t > allowed {
                s.report.violations.push(format!(
                    "DAMPING after {:.2} ms of silence (allowed {:.2} ms)",
                    t.as_secs_f64() * 1e3,
                    allowed.as_secs_f64() * 1e3
                ));
            }
        }
    }
    let mut resumed = false;
    for _ in 0..50 {
        s.send(&JointCommand::passive(state.sequence, Mode::Hold));
        let Some(next) = s.next(step_timeout) else {
            break;
        };
        state = next;
        if next.status & status::DAMPING == 0 {
            resumed = true;
            break;
        }
    }
    if !resumed {
        s.report
            .violations
            .push("plant still damping 50 answered states after the silence".into());
    }
    s.report
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::AtomicBool;
    use std::sync::Arc;

    use super::*;
    use crate::clock::Clock;
    use crate::io::local::local_link;
    use crate::io::{PlantIo, ReceiveError, SendError};
    use crate::msg::{CommandLimits, JointState, JOINTS};
    use crate::plant_side::{serve, Actuated, ServerConfig};

    /// A joint that does not move.
    struct Still;

    impl Actuated for Still {
        fn measure(&self, _: &mut JointState) {}
        fn step(&mut self, _: &[f64; JOINTS]) {}
        fn fallen(&self) -> bool {
            false
        }
    }

    /// The checker's link, with one answer sent `delay` late: a checker
    /// stalled by a loaded machine.
    struct StalledOnce<I> {
        inner: I,
        sends: u32,
        stall_at: u32,
        delay: Duration,
    }

    impl<I: ExecutiveIo> ExecutiveIo for StalledOnce<I> {
        fn receive_state(&mut self, timeout: Duration) -> Result<Option<JointState>, ReceiveError> {
            self.inner.receive_state(timeout)
        }
        fn send_command(&mut self, command: &JointCommand) -> Result<(), SendError> {
            self.sends += 1;
            if self.sends == self.stall_at {
                std::thread::sleep(self.delay);
            }
            self.inner.send_command(command)
        }
    }

    fn server_config(deadline: Duration) -> ServerConfig {
        ServerConfig {
            clock: Clock::Lockstep,
            command_deadline: deadline,
            limits: CommandLimits {
                position_min_rad: [-1.0; JOINTS],
                position_max_rad: [1.0; JOINTS],
                velocity_max_rad_s: [10.0; JOINTS],
                kp_max_nm_rad: [1e5; JOINTS],
                kd_max_nm_s_rad: [1e3; JOINTS],
                effort_nm: [50.0; JOINTS],
            },
            damping_kd: [1.0; JOINTS],
            hold_kp: [1.0; JOINTS],
            hold_kd: [1.0; JOINTS],
            max_steps: None,
        }
    }

    fn check_config(deadline: Duration) -> CheckConfig {
        CheckConfig {
            connect_timeout: Duration::from_secs(5),
            answered_states: 200,
            plant_deadline: deadline,
            // Generous: this test is about telling the checker's own miss
            // from the plant's, on a machine shared with other tests.
            damping_allowance: Duration::from_millis(50),
        }
    }

    // A checker that stalls once past the plant's deadline sees the plant
    // damp, and the plant refuse its late answer: the checker's own miss,
    // reported as such, and the plant passes. (The checker used to call it
    // "damping although answered", and failed a conforming plant under
    // load.)
    #[test]
    fn the_checkers_own_late_answer_is_not_the_plants_violation() {
        let deadline = Duration::from_millis(20);
        let (exec, mut plant_io) = local_link();
        let stop = Arc::new(AtomicBool::new(false));
        let plant_stop = Arc::clone(&stop);
        let cfg = server_config(deadline);
        let server =
            std::thread::spawn(move || serve(&mut plant_io, &mut Still, &cfg, &plant_stop, |_| {}));
        let mut io = StalledOnce {
            inner: exec,
            sends: 0,
            stall_at: 100,
            delay: 3 * deadline,
        };
        let report = check_plant(&mut io, &check_config(deadline));
        stop.store(true, std::sync::atomic::Ordering::Relaxed);
        drop(io);
        let _ = server.join();
        assert!(report.passed(), "{report:?}");
        assert!(!report.checker_late_answers.is_empty(), "{report:?}");
        let slowest = *report.answer_times_ns.last().expect("answer times");
        assert!(
            slowest as f64 >= 3.0 * deadline.as_nanos() as f64,
            "{report:?}"
        );
    }

    // A plant that damps although it took the answer in time (it never
    // refuses anything) is in violation.
    #[test]
    fn damping_although_answered_in_time_is_a_violation() {
        let (mut exec, mut plant_io) = local_link();
        let plant = std::thread::spawn(move || {
            for k in 1..=400u64 {
                let state = JointState {
                    sequence: k,
                    plant_time_s: k as f64 * 1e-3,
                    status: if k == 50 { status::DAMPING } else { 0 },
                    ..JointState::default()
                };
                if plant_io.publish_state(&state).is_err() {
                    break;
                }
                if plant_io
                    .receive_command(Duration::from_millis(200))
                    .is_err()
                {
                    break;
                }
            }
        });
        let report = check_plant(&mut exec, &check_config(Duration::from_millis(20)));
        drop(exec);
        let _ = plant.join();
        assert!(
            report
                .violations
                .iter()
                .any(|v| v.starts_with("state 50: damping although answered")),
            "{report:?}"
        );
        assert!(report.checker_late_answers.is_empty(), "{report:?}");
    }
}
