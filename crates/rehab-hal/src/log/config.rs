//! Configuration, errors and the end-of-run summary of the logger.

use std::collections::BTreeMap;
use std::fmt;

/// Chunk compression of the MCAP file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Compression {
    /// No compression (fastest, largest).
    None,
    /// Zstandard (default; best ratio).
    Zstd,
    /// LZ4 (fast).
    Lz4,
}

/// How the logger writes its file.
#[derive(Clone, Debug, PartialEq)]
pub struct LogConfig {
    /// Records each channel's queue holds before `try_log` drops (> 0).
    /// At 1 kHz, 4096 is 4 s of slack for the writer thread.
    pub queue_capacity: usize,
    /// Uncompressed bytes after which a chunk is closed and flushed to the
    /// OS (> 0). A killed process loses at most the open chunk.
    pub chunk_size: u64,
    /// Log-time span (ns) after which a chunk is closed and flushed even if
    /// it is small, so a slow channel is on disk within that span (> 0).
    pub chunk_duration_ns: u64,
    /// Chunk compression.
    pub compression: Compression,
    /// Parameters of the run, written as the MCAP metadata record
    /// [`PARAMETERS_METADATA`]. Sorted by key, so the file is reproducible.
    pub metadata: BTreeMap<String, String>,
}

/// Name of the metadata record holding [`LogConfig::metadata`].
pub const PARAMETERS_METADATA: &str = "parameters";
/// Name of the metadata record holding the software versions.
pub const SOFTWARE_METADATA: &str = "software";
/// Name of the metadata record written by `finish` with, per topic,
/// `<topic>.written` and `<topic>.dropped`.
pub const SUMMARY_METADATA: &str = "log_summary";

impl Default for LogConfig {
    fn default() -> Self {
        Self {
            queue_capacity: 4096,
            chunk_size: 256 * 1024,
            chunk_duration_ns: 1_000_000_000,
            compression: Compression::Zstd,
            metadata: BTreeMap::new(),
        }
    }
}

/// Counts of one topic at the end of a run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TopicSummary {
    /// MCAP topic.
    pub topic: String,
    /// Messages written to the file.
    pub written: u64,
    /// Records refused by `try_log` (queue full or logger closed).
    pub dropped: u64,
}

/// What `finish` wrote.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct LogSummary {
    /// Per topic, in registration order.
    pub topics: Vec<TopicSummary>,
    /// Metadata records written (parameters, software, summary, others).
    pub metadata_records: u64,
    /// Chunks written.
    pub chunks: u64,
}

impl LogSummary {
    /// Messages written over all topics.
    pub fn written(&self) -> u64 {
        self.topics.iter().map(|t| t.written).sum()
    }
    /// Records dropped over all topics.
    pub fn dropped(&self) -> u64 {
        self.topics.iter().map(|t| t.dropped).sum()
    }
    /// The counts of `topic`, if it was registered.
    pub fn topic(&self, topic: &str) -> Option<&TopicSummary> {
        self.topics.iter().find(|t| t.topic == topic)
    }
}

/// Why the logger failed.
#[derive(Debug)]
pub enum LogError {
    /// A [`LogConfig`] field is out of range (named in the payload).
    InvalidConfig(&'static str),
    /// The output file could not be created, written or synced.
    Io(std::io::Error),
    /// The MCAP writer failed (header, chunk, index or footer).
    Mcap(mcap::McapError),
    /// A record could not be serialised to JSON.
    Serialize(serde_json::Error),
    /// A topic was registered twice with different schemas.
    TopicConflict(&'static str),
    /// The writer thread stopped (after an earlier error) and takes no
    /// more channels; `finish` reports the original error.
    WriterGone,
    /// The writer thread panicked; the file may lack its index.
    WriterPanicked,
    /// The writer thread could not be spawned.
    Spawn(std::io::Error),
    /// The Ctrl-C handler could not be installed.
    Interrupt(ctrlc::Error),
}

impl fmt::Display for LogError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LogError::InvalidConfig(what) => write!(f, "invalid log config: {what}"),
            LogError::Io(e) => write!(f, "log file i/o: {e}"),
            LogError::Mcap(e) => write!(f, "mcap writer: {e}"),
            LogError::Serialize(e) => write!(f, "record serialisation: {e}"),
            LogError::TopicConflict(t) => {
                write!(f, "topic {t} registered twice with different schemas")
            }
            LogError::WriterGone => write!(f, "log writer thread has stopped"),
            LogError::WriterPanicked => write!(f, "log writer thread panicked"),
            LogError::Spawn(e) => write!(f, "cannot spawn the log writer thread: {e}"),
            LogError::Interrupt(e) => write!(f, "cannot install the Ctrl-C handler: {e}"),
        }
    }
}

impl std::error::Error for LogError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            LogError::Io(e) | LogError::Spawn(e) => Some(e),
            LogError::Mcap(e) => Some(e),
            LogError::Serialize(e) => Some(e),
            LogError::Interrupt(e) => Some(e),
            _ => None,
        }
    }
}

impl From<std::io::Error> for LogError {
    fn from(e: std::io::Error) -> Self {
        LogError::Io(e)
    }
}

impl From<mcap::McapError> for LogError {
    fn from(e: mcap::McapError) -> Self {
        LogError::Mcap(e)
    }
}

impl From<serde_json::Error> for LogError {
    fn from(e: serde_json::Error) -> Self {
        LogError::Serialize(e)
    }
}

/// Why `try_log` refused a record (it was counted in `dropped`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dropped {
    /// The channel's queue is full: the writer thread is behind.
    QueueFull,
    /// The logger was finished, or its writer stopped on an error.
    Closed,
}

impl fmt::Display for Dropped {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Dropped::QueueFull => write!(f, "log queue full, record dropped"),
            Dropped::Closed => write!(f, "logger closed, record dropped"),
        }
    }
}

impl std::error::Error for Dropped {}
