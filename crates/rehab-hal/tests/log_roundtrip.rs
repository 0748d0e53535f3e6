//! The logger's file read back with the `mcap` crate: topics, counts, JSON,
//! schemas, metadata, order, drops, determinism, exit paths.

mod common;

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use common::{temp_path, Impostor, Joints, Telemetry};
use rehab_hal::log::{
    Compression, Dropped, Event, EventKind, LogConfig, LogError, Logger, PARAMETERS_METADATA,
    SOFTWARE_METADATA, SOFTWARE_VERSION, SUMMARY_METADATA,
};
use serde_json::Value;

fn config() -> LogConfig {
    let mut metadata = BTreeMap::new();
    metadata.insert("gait".to_string(), "nominal".to_string());
    metadata.insert("dt_s".to_string(), "0.001".to_string());
    LogConfig {
        queue_capacity: 4096,
        chunk_size: 8 * 1024,
        chunk_duration_ns: 100_000_000,
        compression: Compression::Zstd,
        metadata,
    }
}

/// Logs `ticks` telemetry records, a joint record every other tick and an
/// event every 100 ticks, in that interleaving.
fn write_run(path: &std::path::Path, cfg: &LogConfig, ticks: u64) -> rehab_hal::log::LogSummary {
    let logger = Logger::create(path, cfg).unwrap();
    let mut tel = logger.channel::<Telemetry>().unwrap();
    let mut joints = logger.channel::<Joints>().unwrap();
    let mut events = logger.channel::<Event>().unwrap();
    for k in 0..ticks {
        tel.try_log(&Telemetry::at(k)).unwrap();
        if k % 2 == 0 {
            joints.try_log(&Joints::at(k)).unwrap();
        }
        if k % 100 == 0 {
            let e = Event::new(k * 1_000_000, EventKind::PhaseChange, "double -> single");
            events.try_log(&e).unwrap();
        }
        if k % 256 == 0 {
            // Let the writer catch up so the queues never fill.
            while tel.pending() > 0 {
                std::thread::yield_now();
            }
        }
    }
    logger.finish().unwrap()
}

/// (topic, schema name, schema encoding, schema text, message encoding,
/// sequence, log time, JSON) of every message, in file order.
type Row = (String, String, String, String, String, u32, u64, Value);

fn read_messages(bytes: &[u8]) -> Vec<Row> {
    mcap::MessageStream::new(bytes)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            let schema = m.channel.schema.clone().unwrap();
            (
                m.channel.topic.clone(),
                schema.name.clone(),
                schema.encoding.clone(),
                String::from_utf8(schema.data.to_vec()).unwrap(),
                m.channel.message_encoding.clone(),
                m.sequence,
                m.log_time,
                serde_json::from_slice(&m.data).unwrap(),
            )
        })
        .collect()
}

fn read_metadata(bytes: &[u8]) -> BTreeMap<String, BTreeMap<String, String>> {
    let summary = mcap::Summary::read(bytes).unwrap().expect("finished file");
    summary
        .metadata_indexes
        .iter()
        .map(|idx| {
            let m = mcap::read::metadata(bytes, idx).unwrap();
            (m.name, m.metadata)
        })
        .collect()
}

#[test]
fn round_trip_topics_counts_json_schemas_metadata() {
    let path = temp_path("round_trip.mcap");
    let ticks = 1000;
    let summary = write_run(&path, &config(), ticks);
    assert_eq!(summary.topic("/telemetry").unwrap().written, ticks);
    assert_eq!(summary.topic("/joints").unwrap().written, ticks / 2);
    assert_eq!(summary.topic("/events").unwrap().written, ticks / 100);
    assert_eq!(summary.dropped(), 0);
    assert!(summary.chunks > 1, "8 KiB chunks: expected several");

    let bytes = std::fs::read(&path).unwrap();
    let rows = read_messages(&bytes);
    assert_eq!(rows.len() as u64, ticks + ticks / 2 + ticks / 100);

    let tel: Vec<&Row> = rows.iter().filter(|r| r.0 == "/telemetry").collect();
    assert_eq!(tel.len() as u64, ticks);
    for (k, row) in tel.iter().enumerate() {
        let k = k as u64;
        // serde_json's default parser is not exact to the last bit: compare
        // floats to 1 ulp-ish, integers and booleans exactly.
        let expected = Telemetry::at(k);
        assert_eq!(row.7["tick"], k);
        assert_eq!(row.7["time_ns"], expected.time_ns);
        assert_eq!(row.7["fallback"], expected.fallback);
        let com = row.7["com_m"].as_array().unwrap();
        assert_eq!(com.len(), 3);
        for (got, want) in com.iter().zip(expected.com_m) {
            assert!((got.as_f64().unwrap() - want).abs() <= 1e-15);
        }
        assert_eq!(row.1, "test.Telemetry");
        assert_eq!(row.2, "jsonschema");
        assert_eq!(row.3, <Telemetry as rehab_hal::log::Record>::schema());
        assert_eq!(row.4, "json");
        assert_eq!(row.5 as u64, k, "per-topic sequence");
        assert_eq!(row.6, k * 1_000_000, "log time from the record");
    }
    let joints: Vec<&Row> = rows.iter().filter(|r| r.0 == "/joints").collect();
    let q11 = joints[3].7["q_rad"][11].as_f64().unwrap();
    assert!((q11 - (0.11 + 6e-4)).abs() < 1e-15, "q11 {q11}");
    let events: Vec<&Row> = rows.iter().filter(|r| r.0 == "/events").collect();
    assert_eq!(events.len(), 10);
    assert_eq!(events[2].7["kind"], "phase_change");
    assert_eq!(events[2].7["message"], "double -> single");
    assert_eq!(events[2].6, 200_000_000);
    assert_eq!(events[2].1, "rehab.Event");

    let meta = read_metadata(&bytes);
    assert_eq!(meta[PARAMETERS_METADATA], config().metadata);
    assert_eq!(meta[SOFTWARE_METADATA]["rehab_hal"], SOFTWARE_VERSION);
    assert_eq!(meta[SUMMARY_METADATA]["/telemetry.written"], "1000");
    assert_eq!(meta[SUMMARY_METADATA]["/joints.dropped"], "0");

    let stats = mcap::Summary::read(&bytes).unwrap().unwrap().stats.unwrap();
    assert_eq!(stats.message_count, rows.len() as u64);
    assert_eq!(stats.channel_count, 3);
    assert_eq!(stats.metadata_count, 3);
}

#[test]
fn file_order_is_logging_order_across_channels() {
    let path = temp_path("order.mcap");
    write_run(&path, &config(), 300);
    let rows = read_messages(&std::fs::read(&path).unwrap());
    // Per tick k: telemetry, then joints if k even, then event if k%100==0.
    let mut expected = Vec::new();
    for k in 0..300u64 {
        expected.push(("/telemetry", k * 1_000_000));
        if k % 2 == 0 {
            expected.push(("/joints", k * 1_000_000));
        }
        if k % 100 == 0 {
            expected.push(("/events", k * 1_000_000));
        }
    }
    let got: Vec<(&str, u64)> = rows.iter().map(|r| (r.0.as_str(), r.6)).collect();
    assert_eq!(got, expected);
}

#[test]
fn same_records_give_identical_bytes() {
    for compression in [Compression::Zstd, Compression::Lz4, Compression::None] {
        let cfg = LogConfig {
            compression,
            ..config()
        };
        let a = temp_path(&format!("det_a_{compression:?}.mcap"));
        let b = temp_path(&format!("det_b_{compression:?}.mcap"));
        write_run(&a, &cfg, 2000);
        write_run(&b, &cfg, 2000);
        let (a, b) = (std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
        assert!(a.len() > 1000);
        assert!(a == b, "{compression:?}: files differ");
    }
}

#[test]
fn full_queue_drops_and_counts_without_blocking() {
    let path = temp_path("full.mcap");
    let cfg = LogConfig {
        queue_capacity: 2,
        ..config()
    };
    let logger = Logger::create(&path, &cfg).unwrap();
    let mut tel = logger.channel::<Telemetry>().unwrap();
    let n = 200_000u64;
    let (mut refused, mut slowest) = (0u64, Duration::ZERO);
    for k in 0..n {
        let start = Instant::now();
        let result = tel.try_log(&Telemetry::at(k));
        slowest = slowest.max(start.elapsed());
        match result {
            Ok(()) => {}
            Err(Dropped::QueueFull) => refused += 1,
            Err(Dropped::Closed) => panic!("logger is open"),
        }
    }
    assert!(refused > 0, "a 2-slot queue must overflow");
    assert_eq!(tel.dropped(), refused);
    // Generous bound for a shared CI machine: a blocked push would wait for
    // the writer's 1 ms poll over and over.
    assert!(slowest < Duration::from_millis(50), "slowest {slowest:?}");
    let summary = logger.finish().unwrap();
    let t = summary.topic("/telemetry").unwrap();
    assert_eq!(t.dropped, refused);
    assert_eq!(t.written + t.dropped, n);
    let rows = read_messages(&std::fs::read(&path).unwrap());
    assert_eq!(rows.len() as u64, t.written);
    // Survivors keep their order.
    assert!(rows.windows(2).all(|w| w[0].6 < w[1].6));

    // After finish the producer refuses, and counts.
    assert_eq!(tel.try_log(&Telemetry::at(0)), Err(Dropped::Closed));
    assert_eq!(tel.dropped(), refused + 1);
}

#[test]
fn drop_finishes_the_file() {
    let path = temp_path("dropped_logger.mcap");
    {
        let logger = Logger::create(&path, &config()).unwrap();
        let mut tel = logger.channel::<Telemetry>().unwrap();
        for k in 0..50 {
            tel.try_log(&Telemetry::at(k)).unwrap();
        }
    }
    let bytes = std::fs::read(&path).unwrap();
    assert!(
        mcap::Summary::read(&bytes).unwrap().is_some(),
        "index written"
    );
    assert_eq!(read_messages(&bytes).len(), 50);
}

#[test]
fn second_queue_on_a_topic_shares_the_channel() {
    let path = temp_path("two_queues.mcap");
    let logger = Logger::create(&path, &config()).unwrap();
    let mut a = logger.channel::<Event>().unwrap();
    let mut b = logger.channel::<Event>().unwrap();
    let handle = std::thread::spawn(move || {
        for k in 0..100 {
            b.try_log(&Event::new(k, EventKind::Info, "b")).unwrap();
        }
    });
    for k in 0..100 {
        a.try_log(&Event::new(k, EventKind::Fall, "a")).unwrap();
    }
    handle.join().unwrap();
    let summary = logger.finish().unwrap();
    assert_eq!(summary.topics.len(), 1);
    assert_eq!(summary.topic("/events").unwrap().written, 200);
    let rows = read_messages(&std::fs::read(&path).unwrap());
    let seq: Vec<u32> = rows.iter().map(|r| r.5).collect();
    assert_eq!(seq, (0..200).collect::<Vec<u32>>());
}

#[test]
fn extra_metadata_is_written() {
    let path = temp_path("extra_meta.mcap");
    let logger = Logger::create(&path, &config()).unwrap();
    let mut results = BTreeMap::new();
    results.insert("steps".to_string(), "12".to_string());
    logger.write_metadata("results", results.clone()).unwrap();
    logger.finish().unwrap();
    let meta = read_metadata(&std::fs::read(&path).unwrap());
    assert_eq!(meta["results"], results);
}

#[test]
fn topic_with_two_schemas_is_refused() {
    let logger = Logger::create(temp_path("conflict.mcap"), &config()).unwrap();
    let _tel = logger.channel::<Telemetry>().unwrap();
    assert!(matches!(
        logger.channel::<Impostor>(),
        Err(LogError::TopicConflict("/telemetry"))
    ));
}

#[test]
fn invalid_config_is_refused() {
    let path = temp_path("invalid.mcap");
    for (cfg, field) in [
        (
            LogConfig {
                queue_capacity: 0,
                ..config()
            },
            "queue_capacity",
        ),
        (
            LogConfig {
                chunk_size: 0,
                ..config()
            },
            "chunk_size",
        ),
        (
            LogConfig {
                chunk_duration_ns: 0,
                ..config()
            },
            "chunk_duration_ns",
        ),
    ] {
        match Logger::create(&path, &cfg) {
            Err(LogError::InvalidConfig(f)) => assert_eq!(f, field),
            other => panic!("expected InvalidConfig({field}), got {:?}", other.err()),
        }
    }
    let err = Logger::create("/nonexistent-dir/x.mcap", &config())
        .err()
        .unwrap();
    assert!(matches!(err, LogError::Io(_)));
    assert!(!err.to_string().is_empty());
}
