//! The plant server while no executive has connected: every state it
//! publishes carries `HOLDING` (docs/hardware.md, Status bits), the first
//! one included; once a valid command drives the plant, `HOLDING` follows
//! the commanded mode (set after a `Hold` step, cleared after a `Run` one).
//! Runs `rehab_hal::plant_side::serve` over the in-process link, lockstep.

use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use rehab_hal::clock::Clock;
use rehab_hal::io::local::{local_link, LocalExecutive};
use rehab_hal::io::ExecutiveIo;
use rehab_hal::msg::{status, CommandLimits, JointCommand, JointState, Mode, JOINTS};
use rehab_hal::plant_side::{serve, Actuated, ServerConfig, ServerEvent};

/// One joint per slot, unit inertia, no gravity: `qdd = tau`.
struct Toy {
    q: [f64; JOINTS],
    qd: [f64; JOINTS],
}

impl Actuated for Toy {
    fn measure(&self, out: &mut JointState) {
        out.position_rad = self.q;
        out.velocity_rad_s = self.qd;
    }
    fn step(&mut self, tau: &[f64; JOINTS]) {
        for j in 0..JOINTS {
            self.qd[j] += tau[j] * 1e-3;
            self.q[j] += self.qd[j] * 1e-3;
        }
    }
    fn fallen(&self) -> bool {
        false
    }
}

/// Steps served once connected: a `Run`, a `Hold`, two `Run`.
const STEPS: u64 = 4;

fn config() -> ServerConfig {
    ServerConfig {
        clock: Clock::Lockstep,
        // Long: the answering thread shares two cores with other tests,
        // and a late answer would start the damping.
        command_deadline: Duration::from_secs(2),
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
        max_steps: Some(STEPS),
    }
}

fn next_state(exec: &mut LocalExecutive) -> JointState {
    exec.receive_state(Duration::from_secs(2))
        .expect("link")
        .expect("a state within 2 s")
}

fn answer(exec: &mut LocalExecutive, state: &JointState, mode: Mode) {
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
    let cfg = config();
    let server = std::thread::spawn(move || {
        let mut toy = Toy {
            q: [0.0; JOINTS],
            qd: [0.0; JOINTS],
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
