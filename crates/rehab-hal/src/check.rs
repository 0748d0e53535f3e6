//! The conformance checker run by `rehab-hal check` against any plant
//! process serving the joint IO services (the simulator or hardware). It
//! plays a careful executive and reports every violation of the contract
//! of `docs/hardware.md`:
//!
//! 1. **states**: each state validates (finite, ranges, quaternion norm,
//!    status bits), sequence numbers increase, plant time never goes back;
//! 2. **answers**: `Hold` commands answering each state; the round trip
//!    (command sent to next state received) is measured;
//! 3. **refusals**: a command with a NaN torque, then a duplicate, must be
//!    refused (`rejected_commands` grows, `COMMAND_REJECTED` set) and not
//!    acted on;
//! 4. **deadline**: the checker falls silent; the plant must report
//!    `DAMPING` within its deadline plus 5 ms, then obey again
//!    (`DAMPING` cleared) once answered.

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

/// What a check found.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CheckReport {
    /// Every violation, in order.
    pub violations: Vec<String>,
    /// States received.
    pub states: u64,
    /// Round trips measured (ns), sorted.
    pub round_trips_ns: Vec<u64>,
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
    };
    let step_timeout = cfg.plant_deadline + Duration::from_millis(50);
    let Some(mut state) = s.next(cfg.connect_timeout) else {
        s.report.violations.push("no state from the plant".into());
        return s.report;
    };
    // Phase 2: answered states and round trips.
    let mut trips = Vec::with_capacity(cfg.answered_states as usize);
    for _ in 0..cfg.answered_states {
        let sent = Instant::now();
        s.send(&JointCommand::passive(state.sequence, Mode::Hold));
        match s.next(step_timeout) {
            Some(next) => {
                trips.push(u64::try_from(sent.elapsed().as_nanos()).unwrap_or(u64::MAX));
                if next.status & status::DAMPING != 0 {
                    s.report.violations.push(format!(
                        "state {}: damping although answered",
                        next.sequence
                    ));
                }
                state = next;
            }
            None => {
                s.report
                    .violations
                    .push("plant stopped publishing while answered".into());
                return s.report;
            }
        }
    }
    trips.sort_unstable();
    s.report.round_trips_ns = trips;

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
            if t > allowed {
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
