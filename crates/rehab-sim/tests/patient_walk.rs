//! The patient-driven walk on the full-body rapier plant: the torque
//! patient (`rehab_sim::lip::Patient::Torque`) pushes the swing leg towards
//! an intended rate per step and Eq. (5) reads it. Not yet the ten
//! steps (docs/controller.md, known limits); these tests hold what reading
//! the whole robot's swing leg takes.

use rehab_core::reference::Strategy;
use rehab_core::walking::WalkGains;
use rehab_hal::NominalGait;
use rehab_sim::lip::{Patient, WalkConfig, WalkReport};
use rehab_sim::rapier::run_full_body_walk_with_gains;

/// A patient who wants the nominal rate, then 60 %, back to nominal, 70 %,
/// ... (variations of 40-67 %), with the gain that Eq. (5)'s reading keeps
/// stable on this path (below twice the guide's damping along it).
fn patient() -> Patient {
    Patient::Torque {
        rates: vec![1.0, 0.6, 1.0, 0.7, 1.0, 0.6, 0.9, 0.7, 1.0, 1.0],
        gain: 300.0,
    }
}

fn walk(gains: WalkGains) -> WalkReport {
    walk_of(patient(), gains)
}

fn walk_of(patient: Patient, gains: WalkGains) -> WalkReport {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets");
    let model = rehab_hal::load_model_file(format!("{dir}/atalante.urdf")).expect("model");
    let gait = NominalGait::read_csv(std::path::Path::new(&format!("{dir}/gait/nominal.csv")))
        .expect("gait");
    let cfg = WalkConfig {
        steps: 10,
        strategy: Strategy::OnlinePlanning,
        patient,
        ..WalkConfig::default()
    };
    run_full_body_walk_with_gains(&cfg, &model, &gait, gains, &mut |_| {}).expect("walk")
}

/// With the swing leg driven by Eq. (3) itself and Eq. (5) read past the
/// lift-off (the defaults), the patient's slow and nominal steps are
/// followed: measured five steps of 0.87, 1.65, 1.10, 1.45 and 1.18 s
/// before a fall in the sixth. Driven through the stack's tracking and
/// read from the lift-off, the same patient fell after three (0.96, 1.55,
/// 1.07 s).
#[test]
fn the_patient_sets_the_step_durations_until_the_walk_falls() {
    let r = walk(WalkGains::default());
    let durations: Vec<f64> = r.steps.iter().map(|s| s.duration_s).collect();
    println!("defaults: {durations:?}");
    assert!(r.steps_completed >= 4, "{durations:?}");
    // Slow steps are slow and nominal ones near nominal (0.95 s).
    let (lo, hi) = durations
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), d| (l.min(*d), h.max(*d)));
    assert!(hi / lo > 1.5, "{durations:?}");
    assert!(durations[1] > durations[0] + 0.4, "{durations:?}");
    assert!(durations[2] < durations[1] - 0.3, "{durations:?}");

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

/// A patient who walks the first step at the nominal rate and then wants
/// 60 %: the ten steps walk with no fall, the single supports going from
/// 0.87 s to 1.64-1.65 s (the rate from 1.09 to 0.58 of the nominal).
/// Fragile (measured, docs/controller.md): at gain 300, nominal then 70 %
/// walks the ten steps too, nominal then 80 % falls after its tenth, 90 %
/// then 60 % after two, and a constant wish of 1.0 or 0.7 after three;
/// nominal then 70 % at gains 200 and 400 falls within three steps.
#[test]
fn a_patient_who_slows_down_once_walks_ten_steps() {
    let once = Patient::Torque {
        rates: vec![1.0, 0.6],
        gain: 300.0,
    };
    let r = walk_of(once, WalkGains::default());
    let durations: Vec<f64> = r.steps.iter().map(|s| s.duration_s).collect();
    assert!(r.fall.is_none(), "{durations:?}");
    assert_eq!(r.steps_completed, 10, "{durations:?}");
    assert!(durations[0] < 0.95, "{durations:?}");
    for d in &durations[1..] {
        assert!(*d > 1.5, "{durations:?}");
    }
}
