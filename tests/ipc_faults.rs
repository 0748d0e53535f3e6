//! Fail-safe behaviour of the joint IO with the real processes: the plant
//! process `rehab-sim` (rapier full-body plant) and the executive
//! `rehab-exec` over iceoryx2 shared memory, killed, restarted and fed bad
//! commands.
//!
//! Each test uses its own robot namespace; they run one at a time, and
//! the processes under SCHED_FIFO where the machine allows it. They hold
//! real deadlines, so `scripts/test.sh` runs them last, on a machine the
//! rest of the suite has left quiet: their names start with
//! `multi_process::`. This shared VM stalls a process for up to 20 ms now
//! and then, even under SCHED_FIFO: the deadlines a test does not study
//! are generous (50 ms late limits), and the latencies themselves are
//! measured by `rehab-hal check` and the benches, not asserted tightly.

mod common;

use std::time::Duration;

use common::procs::{namespace, Proc};

mod multi_process {
    use super::*;

    const LONG: Duration = Duration::from_secs(60);

    /// The tests share two cores: one pair of processes at a time, so that a
    /// test's deadlines measure the link, not the other tests.
    static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

    fn serial() -> std::sync::MutexGuard<'static, ()> {
        ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// A plant process started with `args`, once it is serving.
    fn ready_plant(args: &[&str]) -> Proc {
        let mut plant = Proc::spawn("rehab-sim", args);
        plant.wait_for("event", "ready", LONG).expect("plant ready");
        plant
    }

    /// An executive for `duration_s` (of standing after the walk with
    /// `--law walk`) that gives up on a silent plant after `late_limit_ms`,
    /// with `extra` arguments (the standing law unless they name another).
    fn executive(ns: &str, duration_s: &str, late_limit_ms: &str, extra: &[&str]) -> Proc {
        let mut args = vec![
            "--namespace",
            ns,
            "--duration-s",
            duration_s,
            "--late-limit-ms",
            late_limit_ms,
        ];
        args.extend_from_slice(extra);
        Proc::spawn("rehab-exec", &args)
    }

    /// [`executive`] with a generous late limit (50 ms): for the tests that
    /// do not study it, so that a stall of the shared machine is not taken
    /// for a lost plant.
    fn standing_executive(ns: &str, duration_s: &str) -> Proc {
        executive(ns, duration_s, "50", &[])
    }

    /// A plant whose pelvis is pushed with `force_n` ("x,y,z", N) for
    /// `push_s` seconds, 1 s into the run, with a command deadline of
    /// `deadline_ms`.
    fn pushed_plant(ns: &str, force_n: &str, push_s: &str, deadline_ms: &str) -> Proc {
        ready_plant(&[
            "--namespace",
            ns,
            "--push-n",
            force_n,
            "--push-at-s",
            "1.0",
            "--push-s",
            push_s,
            "--deadline-ms",
            deadline_ms,
        ])
    }

    /// Waits for an executive running a law: it finished without a faulted
    /// tick. Its summary and every line it printed.
    fn finished_run(exec: Proc) -> (serde_json::Value, Vec<serde_json::Value>) {
        let (code, lines) = exec.finish(LONG);
        let summary = lines.last().expect("executive summary").clone();
        assert_eq!(code, Some(0), "{summary}");
        assert_eq!(summary["law_fault_ticks"], 0, "{summary}");
        (summary, lines)
    }

    /// The safe end of a run: the executive has exited, and the plant, left
    /// alone for 3 s (its watchdog damps the joints; without the executive
    /// it steps in real time after 100 ms), still has the robot up, carried
    /// by its hoist. Stops the plant.
    fn assert_standing(plant: Proc) {
        std::thread::sleep(Duration::from_secs(3));
        let (summary, lines) = plant_lines(plant);
        assert_eq!(summary["fallen"], false, "{summary}");
        assert_eq!(summary["supported"], true, "{summary}");
        assert!(f(&summary, "pelvis_height_m") > 0.9, "{summary}");
        let requested = lines
            .iter()
            .any(|v| v["event"] == "support_request" && v["requested"] == true);
        assert!(requested, "{lines:?}");
    }

    /// The executive's summary tells the hand-over: it began, and the
    /// support came after it.
    fn assert_handed_over(summary: &serde_json::Value) {
        let began = f(summary, "hand_over_at_s");
        let supported = f(summary, "supported_at_s");
        assert!(supported > began, "{summary}");
    }

    /// Interrupts the plant; its `summary` line and every line it printed.
    fn plant_lines(plant: Proc) -> (serde_json::Value, Vec<serde_json::Value>) {
        plant.interrupt();
        let (code, lines) = plant.finish(LONG);
        assert_eq!(code, Some(0), "plant exit: {lines:?}");
        let summary = lines
            .iter()
            .find(|v| v["event"] == "summary")
            .expect("plant summary")
            .clone();
        (summary, lines)
    }

    /// Interrupts the plant and returns its `summary` line.
    fn plant_summary(plant: Proc) -> serde_json::Value {
        plant_lines(plant).0
    }

    fn f(v: &serde_json::Value, key: &str) -> f64 {
        v[key].as_f64().unwrap_or_else(|| panic!("{key} in {v}"))
    }

    /// SIGKILLs the executive and checks the plant damps within 5 ms of the
    /// deadline it then misses.
    fn kill_and_expect_damping(plant: &mut Proc, mut exec: Proc) {
        exec.child.kill().expect("SIGKILL the executive");
        let (code, _) = exec.finish(LONG);
        assert_eq!(code, None, "killed by a signal");
        let damping = plant
            .wait_for("event", "damping", Duration::from_secs(5))
            .expect("the plant damps");
        let after = f(&damping, "after_deadline_ms");
        assert!(after < 5.0, "damping {after} ms after the missed deadline");
    }

    #[test]
    fn a_killed_executive_gets_damping_within_5_ms_and_a_restarted_one_resumes() {
        let _serial = serial();
        let ns = namespace("killexec");
        let mut plant = ready_plant(&["--namespace", &ns]);
        // This test is about the plant's watchdog: a generous late limit.
        let exec = executive(&ns, "30", "50", &["--ramp-s", "0.2"]);
        plant
            .wait_for("event", "connected", LONG)
            .expect("executive connected");
        std::thread::sleep(Duration::from_millis(400));
        kill_and_expect_damping(&mut plant, exec);

        // A new executive: stale resources of the killed one are cleaned, it
        // connects, ramps back to the standing posture and holds.
        let restarted = executive(&ns, "1.5", "50", &["--ramp-s", "0.5"]);
        plant
            .wait_for("event", "resumed", Duration::from_secs(20))
            .expect("the plant obeys the restarted executive");
        let (code, lines) = restarted.finish(LONG);
        let summary = lines.last().expect("executive summary").clone();
        assert_eq!(code, Some(0), "{summary}");
        assert_eq!(summary["outcome"], "finished");
        assert!(f(&summary, "ticks") > 1000.0, "{summary}");

        let summary = &plant_summary(plant);
        assert_eq!(summary["fallen"], false, "{summary}");
        assert!(f(summary, "pelvis_height_m") > 0.9, "{summary}");
        assert!(f(summary, "damping_episodes") >= 1.0);
    }

    #[test]
    fn a_killed_plant_is_detected_within_the_late_limit_and_the_log_is_flushed() {
        let _serial = serial();
        let ns = namespace("killplant");
        let dir = std::env::temp_dir().join(format!("rehab-ipc-{ns}"));
        std::fs::create_dir_all(&dir).unwrap();
        let log = dir.join("exec.mcap");
        let log_arg = log.to_string_lossy().to_string();
        let mut plant = ready_plant(&["--namespace", &ns]);
        let exec = executive(&ns, "30", "20", &["--log", &log_arg]);
        plant
            .wait_for("event", "connected", LONG)
            .expect("connected");
        std::thread::sleep(Duration::from_millis(300));
        plant.child.kill().expect("SIGKILL the plant");
        let _ = plant.finish(LONG);

        let (code, lines) = exec.finish(LONG);
        let summary = lines.last().expect("executive summary").clone();
        assert_eq!(code, Some(3), "distinct exit code: {summary}");
        assert_eq!(summary["outcome"], "plant_lost");
        // Usually 2.4-3.6 ms: the state timeout, then iceoryx2 no longer
        // lists the plant's node. Where it still does (seen once in about
        // ten runs), the late limit ends the wait: 20 ms is the guarantee.
        let silent = f(&summary, "silent_for_ms");
        assert!(silent < 22.0, "detected after {silent} ms of silence");

        // The log is complete: states, commands and the final event.
        let bytes = std::fs::read(&log).expect("log written");
        let mut topics = std::collections::BTreeMap::<String, usize>::new();
        let mut last_event = String::new();
        for message in mcap::MessageStream::new(&bytes).expect("valid MCAP") {
            let message = message.expect("readable message");
            *topics.entry(message.channel.topic.clone()).or_default() += 1;
            if message.channel.topic == "/events" {
                last_event = String::from_utf8_lossy(&message.data).to_string();
            }
        }
        assert!(topics["/joint_state"] > 100, "{topics:?}");
        assert_eq!(topics["/joint_state"], topics["/joint_command"]);
        assert!(last_event.contains("plant lost"), "{last_event}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_conformance_checker_passes_the_simulator_and_bad_commands_are_refused() {
        let _serial = serial();
        let ns = namespace("check");
        // A 20 ms deadline (the default is 2): the checker counts every
        // answer the plant damps, and this shared VM stalls a process for up
        // to 20 ms now and then, even under SCHED_FIFO (one round trip in a
        // few hundred takes 2.7 ms). The 2 ms default is what the
        // killed-executive test runs with.
        let deadline_ms = 20.0;
        let deadline = deadline_ms.to_string();
        let plant = ready_plant(&["--namespace", &ns, "--deadline-ms", &deadline]);
        let check = Proc::spawn(
            "rehab-hal",
            &[
                "check",
                "--namespace",
                &ns,
                "--states",
                "500",
                "--deadline-ms",
                &deadline,
            ],
        );
        let (code, lines) = check.finish(LONG);
        let report = lines.last().expect("report").clone();
        assert_eq!(code, Some(0), "{report}");
        assert_eq!(report["passed"], true);
        assert!(
            f(&report, "damping_after_ms") < deadline_ms + 5.0 + 1.0,
            "{report}"
        );

        let (summary, lines) = plant_lines(plant);
        let summary = &summary;
        // The NaN command and the duplicate were refused, by reason.
        assert!(f(summary, "rejected_non_finite") >= 1.0, "{summary}");
        assert!(f(summary, "rejected_duplicate") >= 1.0, "{summary}");
        let rejected: Vec<_> = lines.iter().filter(|v| v["event"] == "rejected").collect();
        assert!(rejected
            .iter()
            .any(|v| v["error"].as_str().unwrap_or("").contains("non-finite")));
    }

    #[test]
    fn a_fall_stops_the_run_with_damping() {
        let _serial = serial();
        let ns = namespace("fall");
        // A 400 N push for 0.5 s from behind, 1 s into the run: beyond what
        // the standing PD can reject (the 15 N s push of the plant tests is
        // survived; this one is 200 N s).
        let plant = pushed_plant(&ns, "400,0,0", "0.5", "2");
        let exec = standing_executive(&ns, "20");
        let (code, lines) = exec.finish(LONG);
        let summary = lines.last().expect("executive summary").clone();
        assert_eq!(code, Some(4), "{summary}");
        assert_eq!(summary["outcome"], "fell");
        // The executive's last command was `Damp`; then its silence, or the
        // plant's own fall detection, latches the plant's damping.
        plant.interrupt();
        let (_, lines) = plant.finish(LONG);
        assert!(
            lines
                .iter()
                .any(|v| v["event"] == "damping" || v["event"] == "fell"),
            "{lines:?}"
        );
    }

    #[test]
    fn the_real_time_plant_reports_its_measured_period() {
        let _serial = serial();
        let ns = namespace("realtime");
        let plant = ready_plant(&[
            "--namespace",
            &ns,
            "--clock",
            "realtime",
            "--duration-s",
            "2.5",
            "--support-delay-s",
            "0.2",
        ]);
        let exec = standing_executive(&ns, "1.0");
        let (code, lines) = exec.finish(LONG);
        assert_eq!(code, Some(0), "{lines:?}");
        let (code, lines) = plant.finish(LONG);
        assert_eq!(code, Some(0));
        let summary = lines
            .iter()
            .find(|v| v["event"] == "summary")
            .expect("plant summary");
        // The plant ran out its --duration-s by itself. Absolute deadlines: the mean period cannot be shorter than 1 ms.
        let mean = f(summary, "period_mean_ms");
        assert!(mean >= 0.99, "mean period {mean} ms");
        assert!(f(summary, "steps") >= 2400.0, "{summary}");
    }

    #[test]
    fn the_balance_law_over_iceoryx2_rejects_a_50_n_push() {
        let _serial = serial();
        let ns = namespace("balance");
        // The stack-of-tasks controller (DCM admittance + SoT1) in the
        // executive process, the rapier plant in its own, a 50 N push of
        // 0.2 s at the pelvis from behind, 1 s in.
        // This test is about balance, not the watchdog: under CI load an
        // answer can be 16 ms late, and a 2 ms deadline would damp (and
        // advance plant time without the law) for those steps.
        let plant = pushed_plant(&ns, "50,0,0", "0.2", "50");
        let exec = executive(&ns, "3", "50", &["--law", "balance"]);
        let (summary, _) = finished_run(exec);
        assert!(f(&summary, "ticks") >= 3000.0, "{summary}");
        assert_handed_over(&summary);
        let summary = &plant_summary(plant);
        assert_eq!(summary["fallen"], false, "{summary}");
        assert!(f(summary, "pelvis_tilt_rad") < 0.05, "{summary}");
    }

    /// The plant in the gait's staggered stance with a command deadline of
    /// `deadline_ms`, ready, and an executive walking one step on it.
    fn one_step_walk(ns: &str, deadline_ms: &str) -> (Proc, Proc) {
        walk(ns, deadline_ms, "1", "1")
    }

    /// [`one_step_walk`] with `steps` steps, then `stand_s` standing.
    fn walk(ns: &str, deadline_ms: &str, steps: &str, stand_s: &str) -> (Proc, Proc) {
        walk_with(ns, deadline_ms, steps, stand_s, &[])
    }

    /// [`walk`] with `extra` arguments for the executive.
    fn walk_with(
        ns: &str,
        deadline_ms: &str,
        steps: &str,
        stand_s: &str,
        extra: &[&str],
    ) -> (Proc, Proc) {
        let plant = ready_plant(&[
            "--namespace",
            ns,
            "--stance",
            "staggered",
            "--deadline-ms",
            deadline_ms,
        ]);
        let mut args = vec!["--law", "walk", "--steps", steps];
        args.extend_from_slice(extra);
        let exec = executive(ns, stand_s, "50", &args);
        (plant, exec)
    }

    #[test]
    fn the_walk_law_over_iceoryx2_takes_a_step_and_stands() {
        let _serial = serial();
        let ns = namespace("walk");
        // The seed's controller (Controller::tick inside the whole-body walk)
        // in the executive process; the plant starts in the gait's stance. One
        // step: the one the full body holds today (docs/controller.md).
        let (plant, exec) = one_step_walk(&ns, "50");
        let (_, lines) = finished_run(exec);
        let phases: Vec<_> = lines
            .iter()
            .filter(|v| v["event"] == "phase")
            .map(|v| v["phase"].as_str().unwrap_or("").to_string())
            .collect();
        assert_eq!(
            phases,
            ["InitialDouble", "Single", "FinalDouble", "done"],
            "{lines:?}"
        );
        let touchdown = lines
            .iter()
            .find(|v| v["event"] == "touchdown")
            .expect("a touchdown");
        for k in 0..2 {
            let landed = touchdown["landed_m"][k].as_f64().unwrap();
            let footstep = touchdown["footstep_m"][k].as_f64().unwrap();
            assert!((landed - footstep).abs() < 0.05, "{touchdown}");
        }
        // The walk law's start (longer than the waiting plant's 1 ms) does
        // not make the first command late: the executive answers a state
        // published after the start (its answer comes within the period).
        let summary = plant_summary(plant);
        assert_eq!(summary["rejected_late"], 0, "{summary}");
        assert_eq!(summary["fallen"], false, "{summary}");
        assert!(f(&summary, "pelvis_height_m") > 0.9, "{summary}");
    }

    // The operator's Ctrl-C in the middle of a step ends the task, not the
    // balance: the walk finishes its step, the executive hands over to the
    // plant's hoist and exits 0; the robot is still up 3 s later. (Before
    // the safe end of run the first Ctrl-C damped the robot at once.)
    #[test]
    fn an_interrupted_walk_finishes_its_step_and_hands_over() {
        let _serial = serial();
        let ns = namespace("interrupt");
        let (plant, mut exec) = walk(&ns, "50", "1", "30");
        exec.wait_for("phase", "Single", LONG)
            .expect("the executive reaches the single support");
        exec.interrupt();
        let (summary, lines) = finished_run(exec);
        assert_eq!(summary["outcome"], "finished", "{summary}");
        assert_handed_over(&summary);
        let cause: Vec<_> = lines
            .iter()
            .filter(|v| v["event"] == "hand_over")
            .map(|v| v["cause"].clone())
            .collect();
        assert_eq!(cause, ["interrupted"], "{lines:?}");
        assert!(
            lines.iter().any(|v| v["event"] == "touchdown"),
            "the step was finished: {lines:?}"
        );
        // The 30 s of standing after the walk were cut short by the
        // interrupt: 2.1 s of walk, 1.5 s of hand-over.
        assert!(f(&summary, "supported_at_s") < 10.0, "{summary}");
        assert_standing(plant);
    }

    /// A schedule per step over two processes (`rehab-exec --step-rates`):
    /// the nominal step, then one at 60 %, whose single support lasts
    /// 0.95 s / 0.6 = 1.58 s of plant time (the phase events' times), and
    /// the robot stands after it. A rate that is not > 0 is refused before
    /// anything connects.
    #[test]
    fn the_walk_law_over_iceoryx2_walks_a_rate_per_step() {
        let _serial = serial();
        let ns = namespace("steps");
        let (plant, exec) = walk_with(&ns, "50", "2", "1", &["--step-rates", "1.0,0.6"]);
        let (summary, lines) = finished_run(exec);
        assert_eq!(summary["outcome"], "finished", "{summary}");
        let phases: Vec<(String, f64)> = lines
            .iter()
            .filter(|v| v["event"] == "phase")
            .map(|v| {
                let name = v["phase"].as_str().unwrap_or("").to_string();
                (name, f(v, "plant_time_s"))
            })
            .collect();
        let singles: Vec<f64> = phases
            .windows(2)
            .filter(|w| w[0].0 == "Single")
            .map(|w| w[1].1 - w[0].1)
            .collect();
        assert_eq!(singles.len(), 2, "{phases:?}");
        assert!((singles[0] - 0.95).abs() < 0.01, "{singles:?}");
        assert!((singles[1] - 0.95 / 0.6).abs() < 0.02, "{singles:?}");
        assert_standing(plant);

        let o = std::process::Command::new(common::procs::bin("rehab-exec"))
            .args(["--namespace", &namespace("bad-steps"), "--law", "walk"])
            .args(["--step-rates", "1.0,0"])
            .output()
            .expect("rehab-exec runs");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains("--step-rates"), "{err}");
    }

    /// The nominal walk over two processes: ten steps, each foot within
    /// 1 cm of its footstep (measured 0.2-0.8 cm, the in-process walk's
    /// landings), back to rest, 3 s of standing balance, then the hand-over
    /// to the plant's hoist; the robot is still up 3 s after the executive
    /// exited.
    #[test]
    fn the_walk_law_over_iceoryx2_walks_ten_steps_and_stands() {
        let _serial = serial();
        let ns = namespace("walk10");
        let (plant, exec) = walk(&ns, "50", "10", "3");
        let (summary, lines) = finished_run(exec);
        assert_eq!(summary["outcome"], "finished", "{summary}");
        assert_handed_over(&summary);
        let touchdowns: Vec<_> = lines.iter().filter(|v| v["event"] == "touchdown").collect();
        assert_eq!(touchdowns.len(), 10, "{lines:?}");
        for t in &touchdowns {
            let d = |k: usize| {
                t["landed_m"][k].as_f64().unwrap() - t["footstep_m"][k].as_f64().unwrap()
            };
            assert!(d(0).hypot(d(1)) < 0.01, "{t}");
        }
        // 13.3 s of walk and 3 s of standing, at 1 kHz.
        assert!(f(&summary, "ticks") >= 16_000.0, "{summary}");
        assert_standing(plant);
    }

    #[test]
    fn an_executive_killed_mid_step_gets_damping_within_5_ms() {
        let _serial = serial();
        let ns = namespace("killstep");
        let (mut plant, mut exec) = one_step_walk(&ns, "5");
        exec.wait_for("phase", "Single", LONG)
            .expect("the executive reaches the single support");
        std::thread::sleep(Duration::from_millis(100));
        kill_and_expect_damping(&mut plant, exec);
        let _ = plant_summary(plant);
    }
}
