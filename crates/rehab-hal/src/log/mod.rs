//! Run logger: an MCAP file written by its own thread, fed from the 1 kHz
//! tick through bounded, preallocated queues, so the tick never blocks or
//! allocates; a full queue drops and counts, never stalls.
//!
//! Messages are JSON with JSON Schemas (encoding `json`, schema encoding
//! `jsonschema`), so Foxglove plots them as they are and the Python `mcap`
//! package reads them (`rehab.read_log`). One channel per [`Record`] type:
//! telemetry of every tick, joint state and commands, [`Event`]s (phase
//! changes, fallbacks, falls). The run's parameters and the software
//! version are MCAP metadata records ([`PARAMETERS_METADATA`],
//! [`SOFTWARE_METADATA`]); `finish` adds [`SUMMARY_METADATA`] with the
//! counts. Times are nanoseconds of the controller clock, from the records.
//!
//! Exit paths: [`Logger::finish`] (or `Drop`, panics included) writes the
//! index; a CLI polls [`install_interrupt_flag`] to finish on Ctrl-C; a
//! killed process leaves a file readable up to its last closed chunk.

mod config;
mod interrupt;
mod logger;
mod queue;
mod record;
mod writer;

pub use config::{
    Compression, Dropped, LogConfig, LogError, LogSummary, TopicSummary, PARAMETERS_METADATA,
    SOFTWARE_METADATA, SUMMARY_METADATA,
};
pub use interrupt::install_interrupt_flag;
pub use logger::{Logger, MAX_CHUNK_SIZE, MAX_QUEUE_CAPACITY, SOFTWARE_VERSION};
pub use queue::Producer;
pub use record::{Event, EventKind, FixedStr, Record, EVENT_MESSAGE_BYTES};
