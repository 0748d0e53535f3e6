//! The tick side of the logger: a [`Producer`] pushes `Copy` records into a
//! preallocated bounded queue (`crossbeam_queue::ArrayQueue`), never
//! blocking and never allocating; a full queue drops and counts.
//!
//! Every accepted record takes a ticket from one counter shared by all
//! channels of a logger; the writer thread writes in ticket order, so the
//! file's message order is the order in which the records were logged and
//! the same records give the same bytes.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;

use crossbeam_queue::ArrayQueue;

use super::config::Dropped;
use super::record::Record;

/// A record with its global ticket.
#[derive(Clone, Copy)]
pub(crate) struct Slot<R> {
    pub ticket: u64,
    pub record: R,
}

/// State shared by the logger, its writer thread and its producers.
pub(crate) struct Shared {
    /// Next ticket: the global order of records and registrations.
    pub tickets: AtomicU64,
    /// Set by `finish` or by a writer error: `try_log` then drops.
    pub closed: AtomicBool,
}

/// One channel's queue and counters.
pub(crate) struct ChannelQueue<R> {
    pub queue: ArrayQueue<Slot<R>>,
    pub dropped: AtomicU64,
}

/// Sends records of type `R` to the writer thread. One producer per queue
/// (`try_log` takes `&mut self`); ask the logger for another channel of the
/// same type to log from a second thread.
pub struct Producer<R: Record> {
    pub(crate) channel: Arc<ChannelQueue<R>>,
    pub(crate) shared: Arc<Shared>,
}

impl<R: Record> Producer<R> {
    /// Queues a copy of `record` for the writer thread. Never blocks, never
    /// allocates. On a full queue (or a closed logger) the record is
    /// dropped, counted in [`Producer::dropped`], and reported.
    pub fn try_log(&mut self, record: &R) -> Result<(), Dropped> {
        if self.shared.closed.load(Ordering::Acquire) {
            self.channel.dropped.fetch_add(1, Ordering::Relaxed);
            return Err(Dropped::Closed);
        }
        // This producer is the only one pushing into this queue and the
        // writer only pops, so a queue that is not full now accepts the
        // push below: a ticket is never taken for a record that is lost.
        if self.channel.queue.is_full() {
            self.channel.dropped.fetch_add(1, Ordering::Relaxed);
            return Err(Dropped::QueueFull);
        }
        let ticket = self.shared.tickets.fetch_add(1, Ordering::AcqRel);
        match self.channel.queue.push(Slot {
            ticket,
            record: *record,
        }) {
            Ok(()) => Ok(()),
            Err(_) => {
                // Unreachable by the argument above; the writer skips the
                // hole after a short wait.
                self.channel.dropped.fetch_add(1, Ordering::Relaxed);
                Err(Dropped::QueueFull)
            }
        }
    }

    /// Records of this producer dropped so far.
    pub fn dropped(&self) -> u64 {
        self.channel.dropped.load(Ordering::Relaxed)
    }

    /// Records waiting in this producer's queue.
    pub fn pending(&self) -> usize {
        self.channel.queue.len()
    }

    /// The MCAP topic of this channel.
    pub fn topic(&self) -> &'static str {
        R::TOPIC
    }
}

/// The writer side of one queue, with the type erased.
pub(crate) trait Drain: Send {
    /// Ticket of the oldest queued record, popping it into a staging slot
    /// if needed; `None` if the queue is empty.
    fn head_ticket(&mut self) -> Option<u64>;
    /// Serialises the staged record into `buf` (cleared first), unstages
    /// it and returns its log time (ns). `None` if nothing was staged.
    fn take_head(&mut self, buf: &mut Vec<u8>) -> Option<Result<u64, serde_json::Error>>;
    /// Records dropped by the producer.
    fn dropped(&self) -> u64;
}

/// [`Drain`] of a `ChannelQueue<R>`.
pub(crate) struct QueueDrain<R: Record> {
    pub channel: Arc<ChannelQueue<R>>,
    pub staged: Option<Slot<R>>,
}

impl<R: Record> Drain for QueueDrain<R> {
    fn head_ticket(&mut self) -> Option<u64> {
        if self.staged.is_none() {
            self.staged = self.channel.queue.pop();
        }
        self.staged.as_ref().map(|s| s.ticket)
    }

    fn take_head(&mut self, buf: &mut Vec<u8>) -> Option<Result<u64, serde_json::Error>> {
        let slot = self.staged.take()?;
        buf.clear();
        Some(serde_json::to_writer(&mut *buf, &slot.record).map(|()| slot.record.log_time_ns()))
    }

    fn dropped(&self) -> u64 {
        self.channel.dropped.load(Ordering::Relaxed)
    }
}

#[cfg(test)]
mod tests {
    use super::super::record::{Event, EventKind};
    use super::*;

    fn producer(capacity: usize) -> Producer<Event> {
        Producer {
            channel: Arc::new(ChannelQueue {
                queue: ArrayQueue::new(capacity),
                dropped: AtomicU64::new(0),
            }),
            shared: Arc::new(Shared {
                tickets: AtomicU64::new(0),
                closed: AtomicBool::new(false),
            }),
        }
    }

    #[test]
    fn refused_records_take_no_ticket() {
        let mut p = producer(2);
        let e = Event::new(0, EventKind::Info, "x");
        assert_eq!(p.try_log(&e), Ok(()));
        assert_eq!(p.try_log(&e), Ok(()));
        assert_eq!(p.try_log(&e), Err(Dropped::QueueFull));
        // Two tickets for two accepted records: the writer never waits for
        // a ticket that no record carries.
        assert_eq!(p.shared.tickets.load(Ordering::SeqCst), 2);
        assert_eq!(p.dropped(), 1);
        p.shared.closed.store(true, Ordering::SeqCst);
        assert_eq!(p.try_log(&e), Err(Dropped::Closed));
        assert_eq!(p.shared.tickets.load(Ordering::SeqCst), 2);
        assert_eq!(p.dropped(), 2);
    }

    #[test]
    fn drain_yields_tickets_in_order_and_encodes_json() {
        let mut p = producer(4);
        p.try_log(&Event::new(7, EventKind::Fall, "a")).unwrap();
        p.try_log(&Event::new(9, EventKind::Fall, "b")).unwrap();
        let mut d = QueueDrain {
            channel: Arc::clone(&p.channel),
            staged: None,
        };
        let mut buf = Vec::new();
        assert_eq!(d.head_ticket(), Some(0));
        assert_eq!(d.head_ticket(), Some(0), "peeking does not pop");
        assert_eq!(d.take_head(&mut buf).unwrap().unwrap(), 7);
        assert_eq!(
            std::str::from_utf8(&buf).unwrap(),
            r#"{"time_ns":7,"kind":"fall","message":"a"}"#
        );
        assert_eq!(d.head_ticket(), Some(1));
        assert_eq!(d.take_head(&mut buf).unwrap().unwrap(), 9);
        assert_eq!(d.head_ticket(), None);
        assert!(d.take_head(&mut buf).is_none());
    }
}
