//! `Producer::try_log` never allocates: a counting global allocator counts
//! the allocations of the logging thread only (the writer thread allocates
//! freely while encoding).

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

use common::{temp_path, Joints, Telemetry};
use rehab_hal::log::{Event, EventKind, LogConfig, Logger};

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

fn note() {
    // try_with: the thread-local may be gone while a thread exits.
    if COUNTING.try_with(|c| c.get()).unwrap_or(false) {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        note();
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations (and frees) made by this thread while running `f`.
fn allocations_in(f: impl FnOnce()) -> u64 {
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.load(Ordering::Relaxed) - before
}

#[test]
fn try_log_does_not_allocate() {
    // The counter works: a Vec counts.
    assert!(allocations_in(|| drop(std::hint::black_box(vec![1u8; 16]))) >= 1);

    let cfg = LogConfig {
        queue_capacity: 64,
        ..LogConfig::default()
    };
    let logger = Logger::create(temp_path("alloc.mcap"), &cfg).unwrap();
    let mut tel = logger.channel::<Telemetry>().unwrap();
    let mut joints = logger.channel::<Joints>().unwrap();
    let mut events = logger.channel::<Event>().unwrap();
    let (mut ok, mut refused) = (0u64, 0u64);
    let count = allocations_in(|| {
        for k in 0..20_000u64 {
            // Accepted and refused pushes both run here: 64 slots overflow.
            for r in [
                tel.try_log(&Telemetry::at(k)),
                joints.try_log(&Joints::at(k)),
                events.try_log(&Event::new(k, EventKind::Fallback, "guard hit")),
            ] {
                match r {
                    Ok(()) => ok += 1,
                    Err(_) => refused += 1,
                }
            }
        }
    });
    assert_eq!(count, 0, "try_log allocated {count} times");
    assert!(ok > 0);
    let summary = logger.finish().unwrap();
    assert_eq!(summary.written(), ok);
    assert_eq!(summary.dropped(), refused);
    // A closed logger refuses without allocating either.
    assert_eq!(
        allocations_in(|| {
            let _ = tel.try_log(&Telemetry::at(0));
        }),
        0
    );
}
