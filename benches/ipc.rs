//! The IPC lines of `cargo bench --bench latency`:
//!
//! - `ipc_roundtrip`: a state published by this process (the plant's
//!   role) to the command received back from a second, real process
//!   (`rehab-hal echo`, the executive's role, answering at once) over
//!   iceoryx2, event wake-ups included (ns);
//! - `rt_period`: the measured period of the 1 kHz absolute-deadline loop
//!   of `rehab_hal::clock::Periodic` over `REHAB_RT_SECONDS` (default 60 s),
//!   with its overruns (ns).
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use rehab_hal::clock::Periodic;
use rehab_hal::io::ipc::IpcPlant;
use rehab_hal::io::PlantIo;
use rehab_hal::msg::JointState;

/// `target/<profile>` of this benchmark binary.
fn bin_dir() -> std::path::PathBuf {
    let exe = std::env::current_exe().expect("bench binary path");
    exe.parent()
        .and_then(|d| d.parent())
        .expect("target/<profile>")
        .to_path_buf()
}

/// Round trips through a second process; `None` if it cannot be started.
pub fn roundtrip(n: usize) -> Option<Vec<u64>> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let status = Command::new(cargo)
        .args(["build", "--release", "-p", "rehab-hal", "--bins"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .status()
        .ok()?;
    if !status.success() {
        return None;
    }
    let ns = format!("bench-{}", std::process::id());
    let mut plant = IpcPlant::connect(&ns, "bench-plant").ok()?;
    let mut echo = Command::new(bin_dir().join("rehab-hal"))
        .args(["echo", "--namespace", &ns, "--idle-exit-s", "2"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .ok()?;
    let mut state = JointState::default();
    // Until the echo process answers.
    let start = Instant::now();
    let mut connected = false;
    while start.elapsed() < Duration::from_secs(20) {
        state.sequence += 1;
        plant.publish_state(&state).ok()?;
        if let Ok(Some(c)) = plant.receive_command(Duration::from_millis(10)) {
            if c.state_sequence == state.sequence {
                connected = true;
                break;
            }
        }
    }
    if !connected {
        let _ = echo.kill();
        return None;
    }
    let mut samples = Vec::with_capacity(n);
    while samples.len() < n {
        state.sequence += 1;
        let t0 = Instant::now();
        plant.publish_state(&state).ok()?;
        loop {
            match plant.receive_command(Duration::from_millis(100)) {
                Ok(Some(c)) if c.state_sequence == state.sequence => {
                    samples.push(u64::try_from(t0.elapsed().as_nanos()).unwrap_or(u64::MAX));
                    break;
                }
                Ok(Some(_)) => continue,
                _ => break, // lost: retry with the next state
            }
        }
    }
    let _ = echo.wait();
    Some(samples)
}

/// Measured periods (ns) of the 1 kHz loop over `seconds`, and its overruns.
pub fn real_time_periods(seconds: f64) -> (Vec<u64>, u64) {
    let ticks = (seconds * 1000.0) as usize;
    let mut timer = Periodic::new(Duration::from_millis(1));
    let mut periods = Vec::with_capacity(ticks);
    let mut last = Instant::now();
    timer.wait();
    for _ in 0..ticks {
        timer.wait();
        let now = Instant::now();
        periods.push(u64::try_from((now - last).as_nanos()).unwrap_or(u64::MAX));
        last = now;
    }
    // The first period includes the start-up: drop it.
    periods.remove(0);
    (periods, timer.stats().overruns)
}
