//! The plant side of the link, shared by every plant process (the rapier
//! simulator and a hardware process): publish the state, wait for the
//! command that answers it, enforce the limits, fall back when the
//! executive is late or gone.
//!
//! | situation | what the plant does | reported as |
//! |---|---|---|
//! | no executive yet | publishes its state every period without stepping (a simulator stays frozen; hardware keeps its brakes) | `HOLDING` |
//! | valid command in time | applies it | - |
//! | command refused (non-finite, duplicate, out of order, late) | ignores it, counts it | `COMMAND_REJECTED`, `rejected_commands` |
//! | no valid command by the deadline | damps, `tau = -Kd_damp qdot`, at once; in lockstep the damped plant still waits up to the deadline for the answer to each state, so an executive that answers in time again resumes at its first answer; after [`GONE_EXECUTIVE`] without any command it steps in real time | `DAMPING`, `DEADLINE_MISSED`, [`ServerEvent::Damping`] |
//! | `Hold` / `Stop` / `Damp` commanded | holds the position it had / motors off / damps | `HOLDING` / `STOPPED` / `DAMPING` |
//! | the support requested ([`crate::msg::request::SUPPORT`]) | forwards the request to the plant ([`Actuated::request_support`]), kept until a valid command changes it | `SUPPORTED` once the plant's support carries the robot |
//! | joint at a range limit | cuts the torque that pushes further out | `JOINT_LIMIT` |
//! | torque beyond the effort limit | clamps it | `TORQUE_LIMIT` |
//! | fall detected | damps, latched | `FALLEN`, [`ServerEvent::Fell`] |
//!
//! Deadlines: in lockstep a command must arrive within
//! [`ServerConfig::command_deadline`] of the state's publication; in real
//! time it must arrive before the next step, and the last good command is
//! reused for at most `command_deadline` of missing answers, never longer.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crate::clock::{Clock, PeriodStats, Periodic};
use crate::io::PlantIo;
use crate::msg::{
    status, validate_command, CommandLimits, ControlKind, JointState, MessageError, Mode,
    RejectCounters, SequenceCheck, ValidCommand, JOINTS,
};

/// A plant the server can drive: a simulator or the hardware's drives.
pub trait Actuated {
    /// Fills the measurement fields of `out` (joints, IMU, feet); the
    /// server owns `sequence`, `status` and the counters.
    fn measure(&self, out: &mut JointState);
    /// Applies `torque_nm` (already limited by the server) for one tick.
    fn step(&mut self, torque_nm: &[f64; JOINTS]);
    /// Whether the robot has fallen.
    fn fallen(&self) -> bool;
    /// The executive's request for the external support (hoist, frame,
    /// seat), as the last valid command said it
    /// ([`crate::msg::request::SUPPORT`]). A plant without a support of its
    /// own forwards it to the operator, or ignores it.
    fn request_support(&mut self, _requested: bool) {}
    /// Whether an external support carries the robot, by the plant's own
    /// sensor ([`status::SUPPORTED`]). A plant that cannot tell says `false`,
    /// and an executive then never leaves it.
    fn supported(&self) -> bool {
        false
    }
}

/// Settings of the plant server.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServerConfig {
    /// Pacing.
    pub clock: Clock,
    /// Longest wait for a command (lockstep), or longest reuse of the last
    /// good one (real time).
    pub command_deadline: Duration,
    /// Command ranges; also the joint range and effort limits enforced.
    pub limits: CommandLimits,
    /// Damping of the fallback (N m s/rad).
    pub damping_kd: [f64; JOINTS],
    /// Stiffness of `Hold` (N m/rad).
    pub hold_kp: [f64; JOINTS],
    /// Damping of `Hold` (N m s/rad).
    pub hold_kd: [f64; JOINTS],
    /// Stop after this many steps (`None`: until interrupted).
    pub max_steps: Option<u64>,
}

/// What the server reports as it runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ServerEvent {
    /// The first valid command arrived: the plant starts stepping.
    Connected {
        /// Plant step count.
        step: u64,
    },
    /// The fallback started: no valid command by the deadline.
    Damping {
        /// Plant step count.
        step: u64,
        /// From the missed deadline to the damping torque handed to the
        /// plant.
        after_deadline: Duration,
    },
    /// A valid command arrived while damping: the plant obeys again.
    Resumed {
        /// Plant step count.
        step: u64,
    },
    /// A command was refused.
    Rejected {
        /// Plant step count.
        step: u64,
        /// Why.
        error: MessageError,
    },
    /// The plant fell; damping is latched.
    Fell {
        /// Plant step count.
        step: u64,
    },
    /// A valid command changed the request for the support.
    SupportRequest {
        /// Plant step count.
        step: u64,
        /// Whether the support is now requested.
        requested: bool,
    },
    /// The plant's support began (or ceased) to carry the robot.
    Support {
        /// Plant step count.
        step: u64,
        /// Whether it carries the robot now.
        carries: bool,
    },
}

/// Counts of a finished run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ServerSummary {
    /// Steps taken.
    pub steps: u64,
    /// States published.
    pub states: u64,
    /// Valid commands applied.
    pub commands: u64,
    /// Deadlines missed.
    pub missed_deadlines: u64,
    /// Times the fallback started.
    pub damping_episodes: u64,
    /// Refusals by reason.
    pub rejected: RejectCounters,
    /// Period of the real-time pacing, with [`Clock::RealTime`] only
    /// (empty in lockstep).
    pub period: PeriodStats,
    /// Whether the run ended fallen.
    pub fallen: bool,
}

/// Why the server stopped.
#[derive(Debug)]
pub enum ServerError {
    /// Publishing a state failed.
    Send(crate::io::SendError),
    /// Receiving commands failed.
    Receive(crate::io::ReceiveError),
}

impl core::fmt::Display for ServerError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ServerError::Send(e) => write!(f, "plant server: {e}"),
            ServerError::Receive(e) => write!(f, "plant server: {e}"),
        }
    }
}

impl std::error::Error for ServerError {}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Active {
    Waiting,
    Command(ValidCommand),
    Damping,
    Fallen,
}

/// Torques of one tick from the active law, then the plant's limits; sets
/// the status bits.
fn torques(
    active: &Active,
    hold_q: &[f64; JOINTS],
    state: &JointState,
    cfg: &ServerConfig,
    status_bits: &mut u32,
) -> [f64; JOINTS] {
    let q = &state.position_rad;
    let qd = &state.velocity_rad_s;
    let damp = |j: usize| -cfg.damping_kd[j] * qd[j];
    let mut tau = [0.0; JOINTS];
    for (j, t) in tau.iter_mut().enumerate() {
        *t = match active {
            Active::Waiting => 0.0,
            Active::Damping | Active::Fallen => damp(j),
            Active::Command(c) => {
                let m = c.command();
                match (c.mode(), c.control()) {
                    (Mode::Damp, _) => damp(j),
                    (Mode::Stop, _) => 0.0,
                    (Mode::Hold, _) => cfg.hold_kp[j] * (hold_q[j] - q[j]) - cfg.hold_kd[j] * qd[j],
                    (Mode::Run, ControlKind::Torque) => m.feedforward_nm[j],
                    (Mode::Run, ControlKind::Pd) => {
                        m.kp_nm_rad[j] * (m.position_rad[j] - q[j])
                            + m.kd_nm_s_rad[j] * (m.velocity_rad_s[j] - qd[j])
                            + m.feedforward_nm[j]
                    }
                }
            }
        };
    }
    match active {
        Active::Waiting => *status_bits |= status::HOLDING,
        Active::Damping => *status_bits |= status::DAMPING,
        Active::Fallen => *status_bits |= status::DAMPING | status::FALLEN,
        Active::Command(c) => match c.mode() {
            Mode::Damp => *status_bits |= status::DAMPING,
            Mode::Hold => *status_bits |= status::HOLDING,
            Mode::Stop => *status_bits |= status::STOPPED,
            Mode::Run => {}
        },
    }
    let lim = &cfg.limits;
    for (j, t) in tau.iter_mut().enumerate() {
        if !t.is_finite() {
            *t = 0.0;
        }
        let outward = (q[j] >= lim.position_max_rad[j] && *t > 0.0)
            || (q[j] <= lim.position_min_rad[j] && *t < 0.0);
        if outward {
            *t = 0.0;
            *status_bits |= status::JOINT_LIMIT;
        }
        let e = lim.effort_nm[j];
        if t.abs() > e {
            *t = t.clamp(-e, e);
            *status_bits |= status::TORQUE_LIMIT;
        }
    }
    tau
}

/// In lockstep, a damping plant that has received no command at all (valid
/// or refused) for this long takes its executive for gone and steps in real
/// time, so that the robot's motion goes on at its own pace; the first
/// command that comes back restores the lockstep wait.
pub const GONE_EXECUTIVE: Duration = Duration::from_millis(100);

/// Serves one plant over `io` until `max_steps`, an interrupt, or an IO
/// failure. `on_event` sees every [`ServerEvent`] as it happens (it runs
/// inside the loop: keep it short).
pub fn serve<P: PlantIo, A: Actuated>(
    io: &mut P,
    plant: &mut A,
    cfg: &ServerConfig,
    interrupt: &AtomicBool,
    mut on_event: impl FnMut(&ServerEvent),
) -> Result<ServerSummary, ServerError> {
    let period = match cfg.clock {
        Clock::RealTime { period } => period,
        Clock::Lockstep => Duration::from_millis(1),
    };
    let mut pacer = Periodic::new(period);
    let mut paced = false;
    let mut summary = ServerSummary::default();
    let mut commands = SequenceCheck::new();
    let mut active = Active::Waiting;
    let mut last_valid = Instant::now();
    let mut last_heard = Instant::now();
    let mut hold_q = [0.0; JOINTS];
    let mut sequence = 0u64;
    // The bits of the next state. The plant starts waiting, so the first
    // state already reports `HOLDING` (see the waiting branch below).
    let mut status_bits = status::HOLDING;
    let mut state = JointState::default();
    let mut support_requested = false;
    let mut supported = false;
    while !interrupt.load(Ordering::Relaxed) {
        if cfg.max_steps.is_some_and(|m| summary.steps >= m) {
            break;
        }
        plant.measure(&mut state);
        sequence += 1;
        state.sequence = sequence;
        state.status = status_bits;
        if plant.supported() != supported {
            supported = !supported;
            on_event(&ServerEvent::Support {
                step: summary.steps,
                carries: supported,
            });
        }
        if supported {
            state.status |= status::SUPPORTED;
        }
        state.rejected_commands = summary.rejected.total();
        state.missed_deadlines = u32::try_from(summary.missed_deadlines).unwrap_or(u32::MAX);
        io.publish_state(&state).map_err(ServerError::Send)?;
        summary.states += 1;
        status_bits = 0;

        // Wait for the answer to this state. In lockstep a damping plant
        // waits too: stepping it in real time would refuse, as late, every
        // answer slower than one period, and one missed deadline would
        // cascade into damping for as long as the executive stays slower
        // than the period.
        // An executive from which no command at all (valid or refused) came
        // for [`GONE_EXECUTIVE`] is gone: the plant then steps in real time.
        let executive_heard = match active {
            Active::Damping => last_heard.elapsed() < GONE_EXECUTIVE,
            _ => true,
        };
        let lockstep_wait = matches!(cfg.clock, Clock::Lockstep)
            && executive_heard
            && !matches!(active, Active::Waiting | Active::Fallen);
        let deadline = if lockstep_wait {
            Instant::now() + cfg.command_deadline
        } else {
            Instant::now() + pacer.remaining()
        };
        let mut answer = None;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let Some(raw) = io.receive_command(left).map_err(ServerError::Receive)? else {
                break;
            };
            last_heard = Instant::now();
            match validate_command(&raw, sequence, &cfg.limits, &mut commands) {
                Ok(valid) => {
                    answer = Some(valid);
                    break;
                }
                Err(error) => {
                    summary.rejected.record(&error);
                    status_bits |= status::COMMAND_REJECTED;
                    on_event(&ServerEvent::Rejected {
                        step: summary.steps,
                        error,
                    });
                }
            }
        }
        let now = Instant::now();
        match answer {
            Some(valid) => {
                summary.commands += 1;
                last_valid = now;
                match active {
                    Active::Waiting => on_event(&ServerEvent::Connected {
                        step: summary.steps,
                    }),
                    Active::Damping => on_event(&ServerEvent::Resumed {
                        step: summary.steps,
                    }),
                    _ => {}
                }
                let entering_hold = valid.mode() == Mode::Hold
                    && !matches!(active, Active::Command(c) if c.mode() == Mode::Hold);
                if entering_hold {
                    hold_q = state.position_rad;
                }
                let requested = valid.command().requests_support();
                plant.request_support(requested);
                if requested != support_requested {
                    support_requested = requested;
                    on_event(&ServerEvent::SupportRequest {
                        step: summary.steps,
                        requested,
                    });
                }
                if !matches!(active, Active::Fallen) {
                    active = Active::Command(valid);
                }
            }
            None => {
                if matches!(active, Active::Command(_)) {
                    summary.missed_deadlines += 1;
                    status_bits |= status::DEADLINE_MISSED;
                    let expired = match cfg.clock {
                        Clock::Lockstep => true,
                        Clock::RealTime { .. } => {
                            now.duration_since(last_valid) > cfg.command_deadline
                        }
                    };
                    if expired {
                        let missed_at = match cfg.clock {
                            Clock::Lockstep => deadline,
                            Clock::RealTime { .. } => last_valid + cfg.command_deadline,
                        };
                        active = Active::Damping;
                        summary.damping_episodes += 1;
                        on_event(&ServerEvent::Damping {
                            step: summary.steps,
                            after_deadline: Instant::now().saturating_duration_since(missed_at),
                        });
                    }
                }
            }
        }
        if matches!(active, Active::Waiting) {
            // Nobody drives the plant yet: do not step, keep publishing.
            // `torques` (which sets the law's bit) is skipped, so the
            // waiting plant's `HOLDING` is set here; a refusal during this
            // wait keeps its `COMMAND_REJECTED`.
            status_bits |= status::HOLDING;
            pacer.wait();
            paced = true;
            continue;
        }
        let tau = torques(&active, &hold_q, &state, cfg, &mut status_bits);
        plant.step(&tau);
        summary.steps += 1;
        if plant.fallen() && !matches!(active, Active::Fallen) {
            active = Active::Fallen;
            summary.fallen = true;
            on_event(&ServerEvent::Fell {
                step: summary.steps,
            });
        }
        let real_time = matches!(cfg.clock, Clock::RealTime { .. })
            || matches!(active, Active::Fallen)
            || !lockstep_wait;
        if real_time {
            pacer.wait();
            paced = true;
        }
    }
    // Only a real-time clock has a period to report: in lockstep the paced
    // phases (waiting, damping) would mix with the unpaced steps.
    if paced && matches!(cfg.clock, Clock::RealTime { .. }) {
        summary.period = *pacer.stats();
    }
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::local::local_link;
    use crate::io::ExecutiveIo;
    use crate::msg::JointCommand;

    /// One joint per slot, unit inertia, no gravity: `qdd = tau`.
    struct Toy {
        q: [f64; JOINTS],
        qd: [f64; JOINTS],
        last_tau: [f64; JOINTS],
    }

    impl Actuated for Toy {
        fn measure(&self, out: &mut JointState) {
            out.position_rad = self.q;
            out.velocity_rad_s = self.qd;
            out.torque_nm = self.last_tau;
        }
        fn step(&mut self, tau: &[f64; JOINTS]) {
            for j in 0..JOINTS {
                self.qd[j] += tau[j] * 1e-3;
                self.q[j] += self.qd[j] * 1e-3;
            }
            self.last_tau = *tau;
        }
        fn fallen(&self) -> bool {
            false
        }
    }

    /// Serves a [`Toy`] at rest over `plant_io`: the run's result, its
    /// events and the toy.
    fn serve_toy(
        plant_io: &mut crate::io::local::LocalPlant,
        cfg: &ServerConfig,
    ) -> (Result<ServerSummary, ServerError>, Vec<ServerEvent>, Toy) {
        let mut toy = Toy {
            q: [0.0; JOINTS],
            qd: [0.0; JOINTS],
            last_tau: [0.0; JOINTS],
        };
        let mut events = Vec::new();
        let summary = serve(plant_io, &mut toy, cfg, &AtomicBool::new(false), |e| {
            events.push(*e)
        });
        (summary, events, toy)
    }

    fn config() -> ServerConfig {
        ServerConfig {
            clock: Clock::Lockstep,
            command_deadline: Duration::from_millis(2),
            limits: CommandLimits {
                position_min_rad: [-1.0; JOINTS],
                position_max_rad: [1.0; JOINTS],
                velocity_max_rad_s: [10.0; JOINTS],
                kp_max_nm_rad: [1e5; JOINTS],
                kd_max_nm_s_rad: [1e3; JOINTS],
                effort_nm: [50.0; JOINTS],
            },
            damping_kd: [10.0; JOINTS],
            hold_kp: [100.0; JOINTS],
            hold_kd: [10.0; JOINTS],
            max_steps: Some(20),
        }
    }

    #[test]
    fn commands_are_applied_limited_and_a_silent_executive_gets_damping() {
        let (mut exec, mut plant_io) = local_link();
        // A 50 ms deadline: the answering thread shares two cores with the
        // other tests, and a fresh-clone CI run once had it 2 ms late (6 of
        // 10 commands applied). The damping delay is still checked below.
        let cfg = ServerConfig {
            command_deadline: Duration::from_millis(50),
            ..config()
        };
        // The executive runs on another thread, answering 10 states with a
        // torque beyond the effort limit, then falls silent.
        let handle = std::thread::spawn(move || {
            let mut answered = 0;
            while answered < 10 {
                if let Some(s) = exec.receive_state(Duration::from_secs(2)).unwrap() {
                    let mut c = JointCommand::passive(s.sequence, Mode::Run);
                    c.feedforward_nm = [80.0; JOINTS];
                    exec.send_command(&c).unwrap();
                    answered += 1;
                }
            }
            // Keep the link open while the plant damps.
            std::thread::sleep(Duration::from_millis(100));
            exec
        });
        let (summary, events, toy) = serve_toy(&mut plant_io, &cfg);
        let summary = summary.unwrap();
        let _ = handle.join();
        // Every answer reached the plant: applied, or (on a loaded machine,
        // while the waiting plant publishes every 1 ms) refused as late.
        assert_eq!(summary.commands + u64::from(summary.rejected.late), 10);
        assert!(summary.commands >= 1, "{summary:?}");
        assert_eq!(summary.steps, 20);
        assert_eq!(summary.damping_episodes, 1);
        assert!(matches!(events[0], ServerEvent::Connected { .. }));
        let damping = events
            .iter()
            .find_map(|e| match e {
                ServerEvent::Damping { after_deadline, .. } => Some(*after_deadline),
                _ => None,
            })
            .expect("a damping event");
        assert!(damping < Duration::from_millis(5), "{damping:?}");
        // Damping opposes the motion built up under the clamped torque.
        assert!(toy.last_tau.iter().all(|t| *t < 0.0 && *t > -50.0));
    }

    #[test]
    fn limits_cut_outward_torque_and_clamp_efforts() {
        let cfg = config();
        let mut state = JointState::default();
        state.position_rad[0] = 1.0; // at the upper limit
        let mut c = JointCommand::passive(1, Mode::Run);
        c.feedforward_nm = [60.0; JOINTS];
        c.feedforward_nm[1] = -10.0;
        let valid = validate_command(&c, 1, &cfg.limits, &mut SequenceCheck::new()).unwrap();
        let mut bits = 0;
        let tau = torques(
            &Active::Command(valid),
            &[0.0; JOINTS],
            &state,
            &cfg,
            &mut bits,
        );
        assert_eq!(tau[0], 0.0);
        assert_eq!(tau[1], -10.0);
        assert_eq!(tau[2], 50.0);
        assert_ne!(bits & status::JOINT_LIMIT, 0);
        assert_ne!(bits & status::TORQUE_LIMIT, 0);
    }

    // A waiting plant: every state it publishes carries `HOLDING`
    // (docs/hardware.md, Status bits), the first one included; once a valid
    // command drives the plant, `HOLDING` follows the commanded mode.
    /// Steps served once connected: a `Run`, a `Hold`, two `Run`.
    const STEPS: u64 = 4;

    /// The server of [`config`] for the connected [`STEPS`], with a long
    /// deadline: the answering thread shares two cores with other tests, and a
    /// late answer would start the damping.
    fn waiting_config() -> ServerConfig {
        ServerConfig {
            command_deadline: Duration::from_secs(2),
            max_steps: Some(STEPS),
            ..config()
        }
    }

    fn next_state(exec: &mut crate::io::local::LocalExecutive) -> JointState {
        exec.receive_state(Duration::from_secs(2))
            .expect("link")
            .expect("a state within 2 s")
    }

    fn answer(exec: &mut crate::io::local::LocalExecutive, state: &JointState, mode: Mode) {
        exec.send_command(&JointCommand::passive(state.sequence, mode))
            .expect("link");
    }

    /// The bits a waiting plant may publish: `HOLDING`, and `COMMAND_REJECTED`
    /// after a refused (here: late) answer.
    fn assert_waiting(s: &JointState) {
        assert_eq!(
            s.status & !status::COMMAND_REJECTED,
            status::HOLDING,
            "state {} published while waiting has status {:#x}",
            s.sequence,
            s.status
        );
    }

    #[test]
    fn a_waiting_plant_reports_holding_until_a_command_drives_it() {
        let (mut exec, mut plant_io) = local_link();
        let cfg = waiting_config();
        let server = std::thread::spawn(move || {
            let mut toy = Toy {
                q: [0.0; JOINTS],
                qd: [0.0; JOINTS],
                last_tau: [0.0; JOINTS],
            };
            let mut events = Vec::new();
            let summary = serve(
                &mut plant_io,
                &mut toy,
                &cfg,
                &AtomicBool::new(false),
                |e| events.push(*e),
            );
            (summary, events)
        });

        // Unanswered: the plant waits and publishes; the first state is 1 (a
        // full in-process channel drops the newest state, never the oldest).
        for k in 1..=5 {
            let s = next_state(&mut exec);
            assert_eq!(s.sequence, k);
            assert_eq!(
                s.status,
                status::HOLDING,
                "state {k} published while waiting has status {:#x}",
                s.status
            );
        }

        // Connect with `Run`: answer the newest state until an answer comes in
        // time (while waiting the plant publishes every 1 ms, and an answer to
        // an older state is refused as late). The state after the first step
        // no longer carries `HOLDING`.
        let give_up = Instant::now() + Duration::from_secs(5);
        let connected = loop {
            assert!(Instant::now() < give_up, "no answer accepted in 5 s");
            let mut s = next_state(&mut exec);
            while s.status & status::HOLDING != 0 {
                assert_waiting(&s);
                match exec.receive_state(Duration::ZERO).expect("link") {
                    Some(newer) => s = newer,
                    None => break,
                }
            }
            if s.status & status::HOLDING == 0 {
                break s;
            }
            answer(&mut exec, &s, Mode::Run);
        };
        // A `Run` step with no limit reached sets no bit; a late answer sent
        // before the accepted one may still show as `COMMAND_REJECTED`.
        assert_eq!(
            connected.status & !status::COMMAND_REJECTED,
            0,
            "state {} after the first Run step has status {:#x}",
            connected.sequence,
            connected.status
        );

        // Driven by `Hold`: `HOLDING` again; then by `Run`: cleared.
        answer(&mut exec, &connected, Mode::Hold);
        let held = next_state(&mut exec);
        assert_eq!(held.sequence, connected.sequence + 1);
        assert_eq!(held.status, status::HOLDING, "after a Hold step");
        answer(&mut exec, &held, Mode::Run);
        let run = next_state(&mut exec);
        assert_eq!(run.sequence, held.sequence + 1);
        assert_eq!(run.status, 0, "after a Run step");
        answer(&mut exec, &run, Mode::Run);

        let (summary, events) = server.join().expect("server thread");
        let summary = summary.expect("server run");
        assert_eq!(summary.steps, STEPS);
        assert_eq!(summary.commands, STEPS);
        assert_eq!(summary.missed_deadlines, 0);
        assert_eq!(
            events
                .iter()
                .filter(|e| matches!(e, ServerEvent::Connected { step: 0 }))
                .count(),
            1,
            "{events:?}"
        );
        assert!(
            !events
                .iter()
                .any(|e| matches!(e, ServerEvent::Damping { .. })),
            "{events:?}"
        );
    }

    /// The newest queued state, waiting up to 2 s for one; `None` once the
    /// plant has stopped.
    fn newest_state(exec: &mut crate::io::local::LocalExecutive) -> Option<JointState> {
        let mut newest = exec.receive_state(Duration::from_secs(2)).ok()??;
        while let Ok(Some(s)) = exec.receive_state(Duration::ZERO) {
            newest = s;
        }
        Some(newest)
    }

    // In lockstep, an executive slower than the period (5 ms answers, the
    // period 1 ms) that misses one deadline resumes at its next answer: the
    // damping plant waits for it. Stepping the damped plant in real time
    // refused every later answer as late, and the damping never ended.
    #[test]
    fn in_lockstep_one_missed_deadline_is_one_damped_step() {
        let (mut exec, mut plant_io) = local_link();
        let cfg = ServerConfig {
            command_deadline: Duration::from_millis(50),
            max_steps: Some(30),
            ..config()
        };
        let executive = std::thread::spawn(move || {
            // Driven states seen (a waiting plant's states carry `HOLDING`,
            // and are answered at once so that the plant connects).
            let mut driven = 0;
            while let Some(s) = newest_state(&mut exec) {
                if s.status & status::HOLDING == 0 {
                    driven += 1;
                    // The third driven state is never answered: the plant
                    // misses its deadline.
                    if driven == 3 {
                        continue;
                    }
                    std::thread::sleep(Duration::from_millis(5));
                }
                if exec
                    .send_command(&JointCommand::passive(s.sequence, Mode::Run))
                    .is_err()
                {
                    break;
                }
            }
        });
        let (summary, events, _) = serve_toy(&mut plant_io, &cfg);
        let summary = summary.expect("server run");
        drop(plant_io);
        executive.join().expect("executive thread");
        assert_eq!(summary.missed_deadlines, 1, "{summary:?}");
        assert_eq!(summary.damping_episodes, 1, "{summary:?}");
        // No answer of the connected plant was refused (a waiting plant may
        // refuse a connecting answer as late: it publishes every 1 ms).
        let refused: Vec<_> = events
            .iter()
            .filter(|e| matches!(e, ServerEvent::Rejected { step, .. } if *step > 0))
            .collect();
        assert!(refused.is_empty(), "{refused:?}");
        // Every step but the damped one was driven by an answer.
        assert_eq!(summary.commands, summary.steps - 1, "{summary:?}");
        let resumed = events
            .iter()
            .filter(|e| matches!(e, ServerEvent::Resumed { .. }))
            .count();
        assert_eq!(resumed, 1, "{events:?}");
    }

    /// [`Toy`] with a support that carries it two steps after it is
    /// requested.
    struct Supported {
        toy: Toy,
        requested_at: Option<u64>,
        steps: u64,
    }

    impl Actuated for Supported {
        fn measure(&self, out: &mut JointState) {
            self.toy.measure(out);
        }
        fn step(&mut self, tau: &[f64; JOINTS]) {
            self.toy.step(tau);
            self.steps += 1;
        }
        fn fallen(&self) -> bool {
            false
        }
        fn request_support(&mut self, requested: bool) {
            self.requested_at = match (requested, self.requested_at) {
                (true, None) => Some(self.steps),
                (true, at) => at,
                (false, _) => None,
            };
        }
        fn supported(&self) -> bool {
            self.requested_at.is_some_and(|at| self.steps >= at + 2)
        }
    }

    // The request bit of a valid command reaches the plant, is kept while
    // the executive is silent (the damping steps), and the plant's support
    // shows as `SUPPORTED` in the states; a command without the bit
    // withdraws it.
    #[test]
    fn a_requested_support_is_forwarded_kept_and_reported() {
        let (mut exec, mut plant_io) = local_link();
        let cfg = ServerConfig {
            command_deadline: Duration::from_millis(20),
            max_steps: Some(12),
            ..config()
        };
        let server = std::thread::spawn(move || {
            let mut plant = Supported {
                toy: Toy {
                    q: [0.0; JOINTS],
                    qd: [0.0; JOINTS],
                    last_tau: [0.0; JOINTS],
                },
                requested_at: None,
                steps: 0,
            };
            serve(
                &mut plant_io,
                &mut plant,
                &cfg,
                &AtomicBool::new(false),
                |_| {},
            )
        });
        // (driven state, SUPPORTED) of every driven state; a waiting
        // plant's states carry `HOLDING` and are answered at once.
        let mut supported = Vec::new();
        let mut driven = 0u64;
        while let Some(s) = newest_state(&mut exec) {
            let mut c = JointCommand::passive(s.sequence, Mode::Run);
            if s.status & status::HOLDING == 0 {
                driven += 1;
                supported.push((driven, s.status & status::SUPPORTED != 0));
                // Requested in the answers to driven states 2 to 8, none
                // to 6 and 7, withdrawn from 9 on.
                if (2..9).contains(&driven) {
                    c.request = crate::msg::request::SUPPORT;
                }
                if (6..8).contains(&driven) {
                    continue;
                }
            }
            if exec.send_command(&c).is_err() {
                break;
            }
        }
        server.join().expect("server thread").expect("server run");
        let at = |k: u64| {
            supported
                .iter()
                .find(|(seq, _)| *seq == k)
                .map(|(_, s)| *s)
                .unwrap_or_else(|| panic!("state {k} in {supported:?}"))
        };
        // Requested with the answer to driven state 2 (after step 2),
        // carried from step 4 on: driven state 4 is the first measured after
        // it; kept through the silence, withdrawn with the answer to 9.
        assert!(!at(3), "{supported:?}");
        for k in 4..=9 {
            assert!(at(k), "state {k}: {supported:?}");
        }
        assert!(!at(10), "{supported:?}");
    }
}
