//! The planner allocates nothing: a counting global allocator watches 10^4
//! cold and 10^4 warm plans.
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use rehab_core::lip::LipState;
use rehab_core::planner::{plan, Planner, StepProblem};
use rehab_core::polygon::SupportPolygon;

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn step(target: f64) -> StepProblem {
    StepProblem {
        initial: LipState::from_array([-0.05, 0.06, 0.30, -0.12]),
        terminal: LipState::from_array([0.10, 0.06, 0.30, 0.12]),
        omega: 3.3,
        polygon: SupportPolygon::new([-0.10, -0.05], [0.15, 0.05]),
        target_duration: target,
        duration_bounds: [0.0, f64::INFINITY],
    }
}

#[test]
fn planner_allocates_nothing() {
    let problems: Vec<StepProblem> = (0..10_000)
        .map(|k| step(0.1 + 1.5 * (k % 97) as f64 / 97.0))
        .collect();
    let mut planner = Planner::new();
    let mut sink = 0.0;
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for p in &problems {
        if let Ok(cold) = plan(p) {
            sink += cold.energy() + cold.cop(0.1)[0] + cold.state(0.2).com()[1];
        }
    }
    // Warm: a 1 kHz replanning sequence, re-started at each step's end.
    let mut p = step(0.9);
    for _ in 0..10_000 {
        match planner.plan(&p, 0.001) {
            Ok(w) if w.duration() > 0.01 => {
                sink += w.energy();
                p.initial = w.state(0.001);
                p.target_duration = w.duration() - 0.001;
            }
            _ => {
                planner.reset();
                p = step(0.9);
            }
        }
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert!(sink.is_finite());
    assert_eq!(
        after - before,
        0,
        "the planner allocated {} times",
        after - before
    );
}
