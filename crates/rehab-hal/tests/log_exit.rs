//! Exit paths in a child process (this test binary re-run with an
//! environment variable): a crash (`abort`, no destructor runs) leaves a
//! file readable up to its last chunk; Ctrl-C through
//! `install_interrupt_flag` ends in a finished, indexed file.

mod common;

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::Duration;

use common::{temp_path, Telemetry};
use rehab_hal::log::{install_interrupt_flag, Compression, Event, EventKind, LogConfig, Logger};

const CHILD_MODE: &str = "REHAB_LOG_CHILD_MODE";
const CHILD_PATH: &str = "REHAB_LOG_CHILD_PATH";
const CRASH_RECORDS: u64 = 3000;
const CHUNK_BYTES: u64 = 4096;

fn child_config() -> LogConfig {
    LogConfig {
        queue_capacity: 8192,
        chunk_size: CHUNK_BYTES,
        // Long: only the size closes chunks in the crash test.
        chunk_duration_ns: u64::MAX,
        compression: Compression::Zstd,
        ..LogConfig::default()
    }
}

/// The child's body; a no-op when run as an ordinary test.
#[test]
fn child() {
    let (Ok(mode), Ok(path)) = (std::env::var(CHILD_MODE), std::env::var(CHILD_PATH)) else {
        return;
    };
    let logger = Logger::create(&path, &child_config()).unwrap();
    let mut tel = logger.channel::<Telemetry>().unwrap();
    match mode.as_str() {
        "crash" => {
            for k in 0..CRASH_RECORDS {
                tel.try_log(&Telemetry::at(k)).unwrap();
            }
            // Let the writer drain the queue into closed chunks, then die
            // without finishing anything.
            while tel.pending() > 0 {
                std::thread::sleep(Duration::from_millis(1));
            }
            std::thread::sleep(Duration::from_millis(100));
            std::process::abort();
        }
        "interrupt" => {
            let flag = install_interrupt_flag().unwrap();
            // Same flag on a second call.
            assert!(std::sync::Arc::ptr_eq(
                &flag,
                &install_interrupt_flag().unwrap()
            ));
            let mut events = logger.channel::<Event>().unwrap();
            println!("READY");
            let mut k = 0;
            while !flag.load(std::sync::atomic::Ordering::SeqCst) {
                let _ = tel.try_log(&Telemetry::at(k));
                k += 1;
                std::thread::sleep(Duration::from_micros(500));
            }
            let _ = events.try_log(&Event::new(k * 1_000_000, EventKind::Info, "interrupted"));
            logger.finish().unwrap();
        }
        other => panic!("unknown child mode {other}"),
    }
}

fn spawn_child(mode: &str, path: &std::path::Path) -> std::process::Child {
    Command::new(std::env::current_exe().unwrap())
        .args(["child", "--exact", "--nocapture", "--test-threads=1"])
        .env(CHILD_MODE, mode)
        .env(CHILD_PATH, path)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

#[test]
fn crashed_run_is_readable_up_to_its_last_chunk() {
    let path = temp_path("crash.mcap");
    let status = spawn_child("crash", &path).wait().unwrap();
    assert!(!status.success(), "the child must die");

    let bytes = std::fs::read(&path).unwrap();
    // No footer, no index: the ordinary reader refuses the file...
    assert!(mcap::read::footer(&bytes).is_err());
    assert!(mcap::Summary::read(&bytes).is_err() || mcap::Summary::read(&bytes).unwrap().is_none());
    // ...a stream that ignores the missing end reads every closed chunk.
    let stream =
        mcap::MessageStream::new_with_options(&bytes, mcap::read::Options::IgnoreEndMagic.into())
            .unwrap();
    let mut ticks = Vec::new();
    for m in stream {
        let Ok(m) = m else { break };
        assert_eq!(m.channel.topic, "/telemetry");
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        ticks.push(v["tick"].as_u64().unwrap());
    }
    assert_eq!(
        ticks,
        (0..ticks.len() as u64).collect::<Vec<_>>(),
        "in order, no gap"
    );
    // A record is ~90 bytes of JSON + 31 of header: a 4 KiB chunk holds
    // fewer than 50, so at most that many are lost with the open chunk.
    let lost = CRASH_RECORDS - ticks.len() as u64;
    eprintln!("crash: recovered {} of {CRASH_RECORDS}", ticks.len());
    assert!(lost < 50, "lost {lost} of {CRASH_RECORDS}");
    // The metadata written at creation survived too.
    let names: Vec<String> = mcap::read::LinearReader::new_with_options(
        &bytes,
        mcap::read::Options::IgnoreEndMagic.into(),
    )
    .unwrap()
    .map_while(Result::ok)
    .filter_map(|r| match r {
        mcap::records::Record::Metadata(m) => Some(m.name),
        _ => None,
    })
    .collect();
    assert_eq!(names, ["software", "parameters"]);
}

#[test]
fn ctrl_c_finishes_the_file() {
    let path = temp_path("interrupt.mcap");
    let mut child = spawn_child("interrupt", &path);
    let stdout = child.stdout.take().unwrap();
    // Keep draining the child's stdout after READY (a closed pipe would
    // fail its later prints).
    let (tx, rx) = std::sync::mpsc::channel();
    let reader = std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if line.trim_end().ends_with("READY") {
                let _ = tx.send(());
            }
        }
    });
    rx.recv_timeout(Duration::from_secs(30))
        .expect("child never got ready");
    std::thread::sleep(Duration::from_millis(200));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    assert!(status.success(), "child status {status:?}");
    reader.join().unwrap();

    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("indexed file");
    let stats = summary.stats.unwrap();
    assert!(stats.message_count > 10, "{} messages", stats.message_count);
    let last = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(Result::unwrap)
        .last()
        .unwrap();
    assert_eq!(last.channel.topic, "/events");
    let v: serde_json::Value = serde_json::from_slice(&last.data).unwrap();
    assert_eq!(v["message"], "interrupted");
}
