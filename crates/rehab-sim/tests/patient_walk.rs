//! The patient-driven walk on the full-body rapier plant: the torque
//! patient (`rehab_sim::lip::Patient::Torque`) pushes the swing leg towards
//! an intended rate per step and Eq. (5) reads it. A patient who alternates
//! slow and nominal steps is followed through ten single supports and falls
//! in the tenth, one who wants 70 % throughout walks the ten steps
//! (docs/controller.md, known limits); these tests hold what reading the
//! whole robot's swing leg takes, and what the walk's report measures.

mod common;

use rehab_core::controller::ControllerParams;
use rehab_core::walking::WalkGains;
use rehab_sim::lip::{Patient, SwingDrag, WalkReport};

/// A patient who wants the nominal rate, then 60 %, back to nominal, 70 %,
/// ... (variations of 40-67 %), with the gain that Eq. (5)'s reading keeps
/// stable on this path (below twice the guide's damping along it).
fn patient() -> Patient {
    Patient::pushing(
        vec![1.0, 0.6, 1.0, 0.7, 1.0, 0.6, 0.9, 0.7, 1.0, 1.0],
        300.0,
    )
}

fn walk(gains: WalkGains) -> WalkReport {
    walk_of(patient(), gains)
}

fn walk_of(patient: Patient, gains: WalkGains) -> WalkReport {
    common::ten_steps(patient, ControllerParams::default(), gains, false)
}

/// With the swing leg driven by Eq. (3) itself, Eq. (5) read past the
/// lift-off and the previous step's pace held until then (the defaults),
/// the patient's slow and nominal steps are followed: measured ten single
/// supports of 0.91, 1.40, 0.94, 1.25, 0.92, 1.42, 1.05, 1.25, 0.98 and
/// 0.87 s, and a fall in the tenth. Before the pace was held (each lift-off
/// held the bound 0.3 read on its first tick) it walked five; driven
/// through the stack's tracking and read from the lift-off, three.
#[test]
fn the_patient_sets_the_step_durations_until_the_walk_falls() {
    let r = walk(WalkGains::default());
    let durations: Vec<f64> = r.steps.iter().map(|s| s.duration_s).collect();
    println!("defaults: {durations:?}");
    assert!(r.steps_completed >= 8, "{durations:?}");
    // Slow steps are slow and nominal ones near nominal (0.95 s).
    let (lo, hi) = durations
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), d| (l.min(*d), h.max(*d)));
    assert!(hi / lo > 1.5, "{durations:?}");
    assert!(durations[1] > durations[0] + 0.4, "{durations:?}");
    assert!(durations[2] < durations[1] - 0.3, "{durations:?}");
    // Before the fall the support sole rolls on its edge: measured 0.61 s
    // at once in the last single support, where the nominal walk's soles
    // roll at most 0.072 s (the test below).
    let last = r.steps.last().map(|s| s.support_edge.longest_s);
    println!(
        "support edge, longest per step: {:?}",
        r.steps
            .iter()
            .map(|s| s.support_edge.longest_s)
            .collect::<Vec<_>>()
    );
    assert!(r.fall.is_some() && last > Some(0.3), "{:?}", r.steps);

    let stack = WalkGains {
        drive_swing_on_path: false,
        read_from_fraction: 0.0,
        ..WalkGains::default()
    };
    let stacked = walk(stack);
    println!("stack: {:?}", stacked.steps);
    assert!(
        stacked.steps_completed + 2 <= r.steps_completed,
        "{:?}",
        stacked.steps
    );
    assert!(stacked.fall.is_some());
}

/// A patient who wants 70 % of the nominal rate in every step walks the
/// ten steps and stands again, each single support read at that pace
/// (measured 1.28-1.34 s against the nominal 0.95 s; 0.95 / 0.7 = 1.36 s).
/// Fragile, like every patient-driven walk on this plant
/// (docs/controller.md): 80 % walks too, a patient who walks a nominal step
/// and then wants 60 % falls after seven, one who wants 90 % then 60 %
/// after two.
#[test]
fn a_patient_who_wants_seventy_percent_walks_ten_steps_at_that_pace() {
    let steady = Patient::pushing(vec![0.7], 300.0);
    let r = walk_of(steady, WalkGains::default());
    let durations: Vec<f64> = r.steps.iter().map(|s| s.duration_s).collect();
    assert!(r.fall.is_none(), "{durations:?}");
    assert_eq!(r.steps_completed, 10, "{durations:?}");
    for d in &durations {
        assert!((1.2..1.45).contains(d), "{durations:?}");
    }
}

/// The report compares each single support's end with that phase's own
/// nominal end state (the true CoM against the LIP's): at the nominal rate
/// every step ends within 3 cm of it (measured 0.9-1.7 cm; the offset is
/// the robot's CoM against the LIP's). The report used to take the phase
/// after the tick, the double support that had just begun: it read
/// 4.5-4.9 cm for every step and 21 cm for the last, compared with the
/// rest state of the final transfer. The same walk swings every foot
/// clear of the ground from 30 % to 85 % of its path (the report's
/// `swing_drag`): the patient walks that fall drag a sole mid-swing for
/// 0.13-0.25 s one or two steps before (docs/controller.md, "How the walk falls").
#[test]
fn each_step_is_compared_with_its_own_nominal_end_state() {
    let r = walk_of(Patient::Nominal, WalkGains::default());
    assert!(r.fall.is_none());
    assert_eq!(r.steps.len(), 10);
    for s in &r.steps {
        assert!(s.end_state_error < 0.03, "{:?}", r.steps);
        assert_eq!(s.swing_drag, SwingDrag::default(), "{:?}", r.steps);
        // The support sole rolls on its edge only in the lift-off's weight
        // transfer (measured at most 0.072 s at once, 0.074 s in a step).
        assert!(s.support_edge.seconds < 0.1, "{:?}", r.steps);
    }
}

/// The patient-driven walk with velocity changes of more than 50 %
/// (the alternating patient: 60 % to nominal is +67 %) walked to the end:
/// pushing with a gain of 350 instead of 300, the patient is followed
/// through ten steps (measured 0.88-1.43 s single supports, -7 % to
/// +51 % of the nominal 0.95 s), back to rest and standing. One gain of
/// seven: at 200, 250, 300, 325, 375 and 400 the same wish falls after 3,
/// 8, 10, 7, 8 and 7 single supports (`docs/results.md`, section 6).
/// It is a noiseless draw: with the device's sensor noise
/// (`--noise-seed 1` to `3`) the same patient falls after 9, 3 and 8
/// (docs/controller.md, "Under sensor noise").
#[test]
fn pushing_at_350_the_alternating_patient_walks_ten_steps_and_stands() {
    let p = Patient::pushing(
        vec![1.0, 0.6, 1.0, 0.7, 1.0, 0.6, 0.9, 0.7, 1.0, 1.0],
        350.0,
    );
    let r = walk_of(p, WalkGains::default());
    let durations: Vec<f64> = r.steps.iter().map(|s| s.duration_s).collect();
    assert!(r.fall.is_none(), "{durations:?}");
    assert_eq!(r.steps_completed, 10, "{durations:?}");
    // The slow wishes (60 % and 70 %, steps 2, 4, 6 and 8) are slow, the
    // nominal ones near nominal.
    for (k, d) in durations.iter().enumerate() {
        if [1, 3, 5, 7].contains(&k) {
            assert!(*d > 1.2, "{durations:?}");
        } else {
            assert!(*d < 1.1, "{durations:?}");
        }
    }
}
