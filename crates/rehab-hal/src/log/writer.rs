//! The writer thread: merges the channel queues in ticket order, encodes
//! each record as JSON and writes it to the MCAP file in chunks.
//!
//! A chunk is closed and flushed to the OS when its uncompressed size
//! reaches `chunk_size` bytes or its log-time span reaches
//! `chunk_duration_ns` ns. Both tests depend only on the records, never on
//! the wall clock, so chunk boundaries (and the file) are reproducible.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Receiver;
use std::sync::Arc;
use std::time::{Duration, Instant};

use mcap::records::{MessageHeader, Metadata};

use super::config::{LogError, LogSummary, TopicSummary, SUMMARY_METADATA};
use super::queue::{Drain, Shared};

/// Writer thread's sleep when every queue is empty.
const POLL: Duration = Duration::from_millis(1);
/// How long the writer waits for a missing ticket (a push in flight on
/// another thread) before skipping it.
const HOLE_WAIT: Duration = Duration::from_millis(20);
/// Bytes of an MCAP message record besides its data (opcode, length,
/// channel id, sequence, log and publish times).
const MESSAGE_OVERHEAD_BYTES: u64 = 1 + 8 + 2 + 4 + 8 + 8;

/// Work sent from the [`super::Logger`] to the writer thread.
pub(crate) enum Command {
    /// A new channel: its schema, topic and queue.
    Register {
        ticket: u64,
        topic: &'static str,
        schema_name: &'static str,
        schema: &'static str,
        drain: Box<dyn Drain>,
    },
    /// A metadata record.
    Metadata {
        ticket: u64,
        name: String,
        map: BTreeMap<String, String>,
    },
}

impl Command {
    fn ticket(&self) -> u64 {
        match self {
            Command::Register { ticket, .. } | Command::Metadata { ticket, .. } => *ticket,
        }
    }
}

struct TopicState {
    topic: &'static str,
    channel_id: u16,
    sequence: u32,
    written: u64,
}

struct Lane {
    drain: Box<dyn Drain>,
    topic: usize,
}

enum Source {
    Lane(usize),
    Command,
}

/// Chunking limits.
pub(crate) struct ChunkLimits {
    pub bytes: u64,
    pub duration_ns: u64,
}

pub(crate) struct WriterState {
    mcap: mcap::Writer<BufWriter<File>>,
    topics: Vec<TopicState>,
    lanes: Vec<Lane>,
    commands: BTreeMap<u64, Command>,
    rx: Receiver<Command>,
    next_ticket: u64,
    buf: Vec<u8>,
    limits: ChunkLimits,
    chunk_bytes: u64,
    chunk_start_ns: Option<u64>,
    metadata_records: u64,
    hole_since: Option<Instant>,
}

impl WriterState {
    pub(crate) fn new(
        mcap: mcap::Writer<BufWriter<File>>,
        rx: Receiver<Command>,
        limits: ChunkLimits,
        metadata_records: u64,
    ) -> Self {
        Self {
            mcap,
            topics: Vec::new(),
            lanes: Vec::new(),
            commands: BTreeMap::new(),
            rx,
            next_ticket: 0,
            buf: Vec::with_capacity(4096),
            limits,
            chunk_bytes: 0,
            chunk_start_ns: None,
            metadata_records,
            hole_since: None,
        }
    }

    /// Writes every record that is next in ticket order. Returns whether
    /// anything is still pending (queued, staged or waiting on a hole).
    fn step(&mut self) -> Result<bool, LogError> {
        loop {
            while let Ok(cmd) = self.rx.try_recv() {
                self.commands.insert(cmd.ticket(), cmd);
            }
            let mut best: Option<(u64, Source)> = None;
            for (i, lane) in self.lanes.iter_mut().enumerate() {
                if let Some(t) = lane.drain.head_ticket() {
                    if best.as_ref().is_none_or(|(b, _)| t < *b) {
                        best = Some((t, Source::Lane(i)));
                    }
                }
            }
            if let Some((&t, _)) = self.commands.first_key_value() {
                if best.as_ref().is_none_or(|(b, _)| t < *b) {
                    best = Some((t, Source::Command));
                }
            }
            let Some((ticket, source)) = best else {
                self.hole_since = None;
                return Ok(false);
            };
            if ticket > self.next_ticket {
                // A lower ticket is still being pushed by another thread.
                let since = *self.hole_since.get_or_insert_with(Instant::now);
                if since.elapsed() < HOLE_WAIT {
                    return Ok(true);
                }
            }
            self.hole_since = None;
            self.next_ticket = self.next_ticket.max(ticket.saturating_add(1));
            match source {
                Source::Lane(i) => self.write_lane(i)?,
                Source::Command => {
                    if let Some((_, cmd)) = self.commands.pop_first() {
                        self.run_command(cmd)?;
                    }
                }
            }
        }
    }

    fn write_lane(&mut self, lane: usize) -> Result<(), LogError> {
        let Some(lane) = self.lanes.get_mut(lane) else {
            return Ok(());
        };
        let Some(encoded) = lane.drain.take_head(&mut self.buf) else {
            return Ok(());
        };
        let log_time = encoded?;
        let Some(topic) = self.topics.get_mut(lane.topic) else {
            return Ok(());
        };
        self.mcap.write_to_known_channel(
            &MessageHeader {
                channel_id: topic.channel_id,
                sequence: topic.sequence,
                log_time,
                publish_time: log_time,
            },
            &self.buf,
        )?;
        topic.sequence = topic.sequence.wrapping_add(1);
        topic.written += 1;
        self.chunk_bytes += self.buf.len() as u64 + MESSAGE_OVERHEAD_BYTES;
        let start = *self.chunk_start_ns.get_or_insert(log_time);
        if self.chunk_bytes >= self.limits.bytes
            || log_time.saturating_sub(start) >= self.limits.duration_ns
        {
            self.close_chunk()?;
        }
        Ok(())
    }

    /// Closes the open chunk and hands it to the OS.
    fn close_chunk(&mut self) -> Result<(), LogError> {
        self.mcap.flush()?;
        self.chunk_bytes = 0;
        self.chunk_start_ns = None;
        Ok(())
    }

    fn run_command(&mut self, cmd: Command) -> Result<(), LogError> {
        match cmd {
            Command::Register {
                topic,
                schema_name,
                schema,
                drain,
                ..
            } => {
                let index = match self.topics.iter().position(|t| t.topic == topic) {
                    Some(index) => index,
                    None => {
                        let schema_id =
                            self.mcap
                                .add_schema(schema_name, "jsonschema", schema.as_bytes())?;
                        let channel_id =
                            self.mcap
                                .add_channel(schema_id, topic, "json", &BTreeMap::new())?;
                        self.topics.push(TopicState {
                            topic,
                            channel_id,
                            sequence: 0,
                            written: 0,
                        });
                        self.topics.len() - 1
                    }
                };
                self.lanes.push(Lane {
                    drain,
                    topic: index,
                });
            }
            Command::Metadata { name, map, .. } => self.write_metadata(name, map)?,
        }
        Ok(())
    }

    fn write_metadata(
        &mut self,
        name: String,
        metadata: BTreeMap<String, String>,
    ) -> Result<(), LogError> {
        // write_metadata closes the open chunk first.
        self.mcap.write_metadata(&Metadata { name, metadata })?;
        self.close_chunk()?;
        self.metadata_records += 1;
        Ok(())
    }

    fn topic_summaries(&self) -> Vec<TopicSummary> {
        self.topics
            .iter()
            .enumerate()
            .map(|(i, t)| TopicSummary {
                topic: t.topic.to_string(),
                written: t.written,
                dropped: self
                    .lanes
                    .iter()
                    .filter(|l| l.topic == i)
                    .map(|l| l.drain.dropped())
                    .sum(),
            })
            .collect()
    }

    /// Drains everything, writes the summary metadata, the index and the
    /// footer, and syncs the file.
    fn finish(mut self) -> Result<LogSummary, LogError> {
        while self.step()? {
            std::thread::sleep(POLL);
        }
        let topics = self.topic_summaries();
        let mut counts = BTreeMap::new();
        for t in &topics {
            counts.insert(format!("{}.written", t.topic), t.written.to_string());
            counts.insert(format!("{}.dropped", t.topic), t.dropped.to_string());
        }
        self.write_metadata(SUMMARY_METADATA.to_string(), counts)?;
        let summary = self.mcap.finish()?;
        let chunks = summary.chunk_indexes.len() as u64;
        let file = self
            .mcap
            .into_inner()
            .into_inner()
            .map_err(|e| LogError::Io(e.into_error()))?;
        file.sync_all()?;
        Ok(LogSummary {
            topics,
            metadata_records: self.metadata_records,
            chunks,
        })
    }

    /// The thread body: write until `stop`, then finish. On an error the
    /// logger is closed, so producers drop instead of filling up.
    pub(crate) fn run(
        mut self,
        shared: Arc<Shared>,
        stop: Arc<AtomicBool>,
    ) -> Result<LogSummary, LogError> {
        let result = (|| loop {
            let stopping = stop.load(Ordering::Acquire);
            let pending = self.step()?;
            if stopping && !pending {
                return Ok(());
            }
            std::thread::park_timeout(POLL);
        })();
        match result.and_then(|()| self.finish()) {
            Ok(summary) => Ok(summary),
            Err(e) => {
                shared.closed.store(true, Ordering::Release);
                Err(e)
            }
        }
    }
}
