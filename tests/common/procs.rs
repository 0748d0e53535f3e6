//! Real processes for the multi-process tests: the plant process
//! `rehab-sim`, the executive `rehab-exec` and the checker `rehab-hal`,
//! built once per test binary by `cargo build --workspace --bins --tests`
//! (a no-op after `cargo test --workspace`; they belong to other
//! packages, so Cargo does not build them for the root package's tests),
//! with their JSON stdout lines collected on a channel.
#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::os::unix::process::CommandExt;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

use serde_json::Value;

/// The directory holding the binaries of this build profile.
fn bin_dir() -> PathBuf {
    // target/<profile>/deps/<test binary>
    let exe = std::env::current_exe().expect("test binary path");
    exe.parent()
        .and_then(|d| d.parent())
        .expect("target/<profile>")
        .to_path_buf()
}

/// Path of a workspace binary, built on first use.
pub fn bin(name: &str) -> PathBuf {
    static BUILT: OnceLock<()> = OnceLock::new();
    BUILT.get_or_init(|| {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let profile_dir = bin_dir();
        let release = profile_dir.file_name().is_some_and(|n| n == "release");
        let mut cmd = Command::new(cargo);
        // The same target selection as `cargo test --workspace` (dev-dependencies
        // on), so that features unify the same way and nothing is rebuilt.
        cmd.args(["build", "--workspace", "--bins", "--tests"])
            .current_dir(env!("CARGO_MANIFEST_DIR"));
        if release {
            cmd.arg("--release");
        }
        let status = cmd
            .status()
            .expect("cargo build of the plant and executive");
        assert!(
            status.success(),
            "cargo build --workspace --bins --tests failed"
        );
    });
    let built = bin_dir().join(name);
    assert!(built.exists(), "{} missing", built.display());
    // Run a copy outside the checkout, as on a robot's computer: the
    // binaries carry their model and gait (`rehab_hal::assets`). Copied
    // once per test process (a rename: a copy another test process runs
    // keeps its file), into one folder that later runs overwrite.
    static COPIED: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let copy = outside_dir().join(name);
    let mut copied = COPIED.lock().unwrap_or_else(|e| e.into_inner());
    if !copied.iter().any(|n| n == name) {
        let part = outside_dir().join(format!("{name}.{}.part", std::process::id()));
        let _ = std::fs::remove_file(&part);
        // A hard link where the folder shares the build's file system
        // (nothing to write); else a copy, flushed before any deadline is
        // measured (the multi-process tests hold 5-50 ms deadlines, and a
        // 100 MB write back stalled them).
        if std::fs::hard_link(&built, &part).is_err() {
            std::fs::copy(&built, &part).expect("copy the binary outside the checkout");
            std::fs::File::open(&part)
                .and_then(|f| f.sync_all())
                .expect("flush the copied binary");
        }
        std::fs::rename(&part, &copy).expect("the copied binary");
        // A rename onto a link of the same file does nothing: drop the name.
        let _ = std::fs::remove_file(&part);
        copied.push(name.to_string());
    }
    copy
}

/// The folder outside the checkout where the binaries run from (and their
/// working directory).
pub fn outside_dir() -> PathBuf {
    let d = std::env::temp_dir().join("rehab-bins");
    std::fs::create_dir_all(&d).expect("a folder for the binaries");
    d
}

/// A unique namespace per test and process.
pub fn namespace(test: &str) -> String {
    format!("t{}-{test}", std::process::id())
}

/// A child process whose stdout JSON lines arrive on a channel.
pub struct Proc {
    pub child: Child,
    lines: Receiver<Value>,
    pub seen: Vec<Value>,
}

impl Proc {
    /// Starts `name` with `args`, under SCHED_FIFO when the machine allows
    /// it (as docs/hardware.md asks of a deployment): the deadlines under
    /// test then measure the link, not whatever else shares the two cores.
    /// Without the privilege the child runs with the normal policy.
    pub fn spawn(name: &str, args: &[&str]) -> Proc {
        let mut command = Command::new(bin(name));
        // SAFETY: the hook runs in the forked child before exec and calls
        // only `sched_setscheduler`, which is async-signal-safe; its
        // failure (no privilege) is ignored on purpose.
        unsafe {
            command.pre_exec(|| {
                let param = libc::sched_param { sched_priority: 40 };
                let _ = libc::sched_setscheduler(0, libc::SCHED_FIFO, &param);
                Ok(())
            });
        }
        let mut child = command
            .current_dir(outside_dir())
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| panic!("spawn {name}: {e}"));
        let stdout = child.stdout.take().expect("piped stdout");
        let (tx, rx) = channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                if let Ok(v) = serde_json::from_str::<Value>(&line) {
                    if tx.send(v).is_err() {
                        break;
                    }
                }
            }
        });
        Proc {
            child,
            lines: rx,
            seen: Vec::new(),
        }
    }

    /// Waits up to `timeout` for a line whose `key` equals `value`.
    pub fn wait_for(&mut self, key: &str, value: &str, timeout: Duration) -> Option<Value> {
        if let Some(v) = self.seen.iter().find(|v| v[key] == value) {
            return Some(v.clone());
        }
        let start = Instant::now();
        loop {
            let left = timeout.checked_sub(start.elapsed())?;
            match self.lines.recv_timeout(left) {
                Ok(v) => {
                    self.seen.push(v.clone());
                    if v[key] == value {
                        return Some(v);
                    }
                }
                Err(RecvTimeoutError::Timeout) | Err(RecvTimeoutError::Disconnected) => {
                    return None
                }
            }
        }
    }

    /// Waits for the process to exit (killing it after `timeout`); its exit
    /// code (`None` when killed by a signal) and every line it printed.
    pub fn finish(mut self, timeout: Duration) -> (Option<i32>, Vec<Value>) {
        let start = Instant::now();
        let code = loop {
            if let Some(status) = self.child.try_wait().expect("wait") {
                break status.code();
            }
            if start.elapsed() > timeout {
                let _ = self.child.kill();
                let _ = self.child.wait();
                panic!(
                    "process did not exit within {timeout:?}; lines: {:?}",
                    self.seen
                );
            }
            std::thread::sleep(Duration::from_millis(5));
        };
        while let Ok(v) = self.lines.recv_timeout(Duration::from_millis(200)) {
            self.seen.push(v);
        }
        (code, std::mem::take(&mut self.seen))
    }

    /// Sends SIGINT (a clean stop).
    pub fn interrupt(&self) {
        // SAFETY: signalling our own child by its pid.
        unsafe {
            libc::kill(self.child.id() as i32, libc::SIGINT);
        }
    }
}

impl Drop for Proc {
    /// A failed test must not leave its processes running.
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}
