//! The 1 kHz path allocates nothing: a counting global allocator watches 10^4
//! cold and 10^4 warm plans, and 10^4 controller ticks on the reduced plant.
//! Allocations are counted per thread, so the tests may run in parallel.
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use rehab_core::lip::LipState;
use rehab_core::planner::{plan, Planner, StepProblem};
use rehab_core::polygon::SupportPolygon;

struct Counting;
thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

fn count() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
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
    let before = allocations();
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
    let after = allocations();
    assert!(sink.is_finite());
    assert_eq!(
        after - before,
        0,
        "the planner allocated {} times",
        after - before
    );
}

#[test]
fn controller_ticks_allocate_nothing() {
    use rehab_core::controller::{Commands, Controller, ControllerParams, Sensors};
    use rehab_core::gait::{periodic_cycle, GaitParams};
    use rehab_sim::lip::{synthetic_swing, LipPlant, LipPlantConfig};

    let cycle = periodic_cycle(&GaitParams::default()).unwrap();
    let swing = synthetic_swing(0.95, 0.01);
    let mut ctrl = Controller::new(&cycle, 10, &swing, 0.01, ControllerParams::default()).unwrap();
    let mut plant = LipPlant::new(
        LipPlantConfig {
            omega: cycle.omega,
            ..LipPlantConfig::default()
        },
        ctrl.schedule().footsteps(),
    );
    let mut cmd = Commands::default();
    let mut sensors = Sensors {
        injected_rate: 0.7,
        ..Sensors::default()
    };
    let mut inside = 0usize;
    let start = ctrl.path().point(0.0);
    let start_velocity = ctrl.path().nominal_velocity(0.0);
    for _ in 0..10_000 {
        let x = plant.state.to_array();
        sensors.com = [x[0], x[1]];
        sensors.com_velocity = [x[2], x[3]];
        sensors.cop = plant.cop;
        let before = allocations();
        ctrl.tick(&sensors, &mut cmd);
        inside += allocations() - before;
        plant.step(
            cmd.desired_cop,
            cmd.swing,
            &[0.0; 6],
            &[0.0; 6],
            (&start, &start_velocity),
        );
    }
    assert!(
        ctrl.telemetry().step >= 5,
        "the walk went on: step {}",
        ctrl.telemetry().step
    );
    assert_eq!(
        inside, 0,
        "the controller allocated {inside} times in 10^4 ticks"
    );
}
