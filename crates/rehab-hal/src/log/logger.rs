//! [`Logger`]: creates the MCAP file, owns the writer thread, hands out
//! [`Producer`]s and finishes the file (index, footer) on every exit path.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{self, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use crossbeam_queue::ArrayQueue;
use mcap::records::Metadata;

use super::config::{
    Compression, LogConfig, LogError, LogSummary, PARAMETERS_METADATA, SOFTWARE_METADATA,
};
use super::queue::{ChannelQueue, Producer, QueueDrain, Shared};
use super::record::Record;
use super::writer::{ChunkLimits, Command, WriterState};

/// Largest accepted [`LogConfig::chunk_size`] (bytes): the writer keeps a
/// buffer of twice this size.
pub const MAX_CHUNK_SIZE: u64 = 256 * 1024 * 1024;
/// Largest accepted [`LogConfig::queue_capacity`] (records per channel).
pub const MAX_QUEUE_CAPACITY: usize = 1 << 24;

/// Version of this crate, written in the [`SOFTWARE_METADATA`] record.
pub const SOFTWARE_VERSION: &str = env!("CARGO_PKG_VERSION");

/// An MCAP run log written by its own thread.
///
/// Dropping a logger finishes it (errors are then lost: call
/// [`Logger::finish`] to see them).
pub struct Logger {
    shared: Arc<Shared>,
    stop: Arc<AtomicBool>,
    tx: Sender<Command>,
    thread: Option<JoinHandle<Result<LogSummary, LogError>>>,
    queue_capacity: usize,
    /// Topic -> schema text, to refuse a topic with two schemas.
    schemas: Mutex<BTreeMap<&'static str, &'static str>>,
}

impl Logger {
    /// Creates (truncates) the file at `path`, writes the header and the
    /// metadata records [`SOFTWARE_METADATA`] and [`PARAMETERS_METADATA`],
    /// and starts the writer thread.
    pub fn create(path: impl AsRef<Path>, config: &LogConfig) -> Result<Logger, LogError> {
        if config.queue_capacity == 0 || config.queue_capacity > MAX_QUEUE_CAPACITY {
            return Err(LogError::InvalidConfig("queue_capacity"));
        }
        if config.chunk_size == 0 || config.chunk_size > MAX_CHUNK_SIZE {
            return Err(LogError::InvalidConfig("chunk_size"));
        }
        if config.chunk_duration_ns == 0 {
            return Err(LogError::InvalidConfig("chunk_duration_ns"));
        }
        let compression = match config.compression {
            Compression::None => None,
            Compression::Zstd => Some(mcap::Compression::Zstd),
            Compression::Lz4 => Some(mcap::Compression::Lz4),
        };
        let file = File::create(path)?;
        // Whole chunks are buffered in memory (no seeking back into a
        // half-written chunk), so a killed process leaves complete records.
        // The writer closes chunks itself at `chunk_size`; mcap's own limit
        // is a backstop above it.
        let options = mcap::WriteOptions::new()
            .compression(compression)
            .profile("")
            .library(format!("rehab-hal {SOFTWARE_VERSION}"))
            .chunk_size(Some(config.chunk_size.saturating_mul(2)))
            .disable_seeking(true)
            .compression_threads(0);
        let mut mcap = options.create(BufWriter::with_capacity(64 * 1024, file))?;

        let mut software = BTreeMap::new();
        software.insert("rehab_hal".to_string(), SOFTWARE_VERSION.to_string());
        software.insert("mcap".to_string(), "0.26.0".to_string());
        mcap.write_metadata(&Metadata {
            name: SOFTWARE_METADATA.to_string(),
            metadata: software,
        })?;
        mcap.write_metadata(&Metadata {
            name: PARAMETERS_METADATA.to_string(),
            metadata: config.metadata.clone(),
        })?;
        mcap.flush()?;

        let shared = Arc::new(Shared {
            tickets: AtomicU64::new(0),
            closed: AtomicBool::new(false),
        });
        let stop = Arc::new(AtomicBool::new(false));
        let (tx, rx) = mpsc::channel();
        let state = WriterState::new(
            mcap,
            rx,
            ChunkLimits {
                bytes: config.chunk_size,
                duration_ns: config.chunk_duration_ns,
            },
            2,
        );
        let (thread_shared, thread_stop) = (Arc::clone(&shared), Arc::clone(&stop));
        let thread = std::thread::Builder::new()
            .name("rehab-log".to_string())
            .spawn(move || state.run(thread_shared, thread_stop))
            .map_err(LogError::Spawn)?;
        Ok(Logger {
            shared,
            stop,
            tx,
            thread: Some(thread),
            queue_capacity: config.queue_capacity,
            schemas: Mutex::new(BTreeMap::new()),
        })
    }

    /// Registers the channel of `R` (topic `R::TOPIC`, JSON Schema
    /// `R::schema()`) and returns a producer with its own preallocated
    /// queue. Calling it again for the same `R` gives a second queue on the
    /// same MCAP channel (for a second thread). Allocates: call it before
    /// the real-time loop.
    pub fn channel<R: Record>(&self) -> Result<Producer<R>, LogError> {
        {
            let mut schemas = self.schemas.lock().map_err(|_| LogError::WriterPanicked)?;
            match schemas.get(R::TOPIC) {
                Some(&known) if known != R::schema() => {
                    return Err(LogError::TopicConflict(R::TOPIC))
                }
                Some(_) => {}
                None => {
                    schemas.insert(R::TOPIC, R::schema());
                }
            }
        }
        let channel = Arc::new(ChannelQueue {
            queue: ArrayQueue::new(self.queue_capacity),
            dropped: AtomicU64::new(0),
        });
        let ticket = self.shared.tickets.fetch_add(1, Ordering::AcqRel);
        self.tx
            .send(Command::Register {
                ticket,
                topic: R::TOPIC,
                schema_name: R::SCHEMA_NAME,
                schema: R::schema(),
                drain: Box::new(QueueDrain {
                    channel: Arc::clone(&channel),
                    staged: None,
                }),
            })
            .map_err(|_| LogError::WriterGone)?;
        Ok(Producer {
            channel,
            shared: Arc::clone(&self.shared),
        })
    }

    /// Queues an extra metadata record (e.g. results of the run), written
    /// in order with the messages. Allocates: not for the real-time loop.
    pub fn write_metadata(
        &self,
        name: &str,
        map: BTreeMap<String, String>,
    ) -> Result<(), LogError> {
        let ticket = self.shared.tickets.fetch_add(1, Ordering::AcqRel);
        self.tx
            .send(Command::Metadata {
                ticket,
                name: name.to_string(),
                map,
            })
            .map_err(|_| LogError::WriterGone)
    }

    /// Stops accepting records, writes everything queued, the
    /// [`super::SUMMARY_METADATA`] record, the index and the footer, syncs
    /// the file and returns the counts.
    pub fn finish(mut self) -> Result<LogSummary, LogError> {
        self.finish_inner()
    }

    fn finish_inner(&mut self) -> Result<LogSummary, LogError> {
        let Some(thread) = self.thread.take() else {
            return Err(LogError::WriterGone);
        };
        self.shared.closed.store(true, Ordering::Release);
        self.stop.store(true, Ordering::Release);
        thread.thread().unpark();
        thread.join().map_err(|_| LogError::WriterPanicked)?
    }
}

impl Drop for Logger {
    fn drop(&mut self) {
        if self.thread.is_some() {
            let _ = self.finish_inner();
        }
    }
}
