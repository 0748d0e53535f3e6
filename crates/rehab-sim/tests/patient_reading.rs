//! Reading the patient on the full-body rapier plant: what Eq. (5) reads on
//! a swing leg the patient does not push, with and without the swing leg's
//! dynamics taken off (`WalkGains::read_swing_inertia`, `rehab walk
//! --reading dynamic`), and how faithfully a pushing patient's wish then
//! sets the step durations (docs/controller.md, "Reading the patient").

mod common;

use rehab_core::controller::ControllerParams;
use rehab_core::gait::PhaseKind;
use rehab_core::walking::WalkGains;
use rehab_sim::lip::{Patient, WalkReport};

/// The filter `rehab walk --reading dynamic` reads through (s).
const READING_FILTER_S: f64 = 0.05;

fn walk(patient: Patient, controller: ControllerParams, dynamic: bool, record: bool) -> WalkReport {
    let gains = WalkGains {
        read_swing_inertia: dynamic,
        ..WalkGains::default()
    };
    common::ten_steps(patient, controller, gains, record)
}

/// Eq. (5)'s reading (normalised by the nominal path speed) on every
/// single-support tick from 20 % to 95 % of the path, from the second step
/// on, of a walk whose rate is pinned at 1 (`rate_bounds` [1, 1]) while a
/// patient who does not push (gain 1e-3 N m s/rad) swings: its mean and its
/// RMS distance to 1.
fn passive_reading(dynamic: bool) -> (f64, f64) {
    let controller = ControllerParams {
        rate_bounds: [1.0, 1.0],
        ..ControllerParams::default()
    };
    let r = walk(Patient::pushing(vec![1.0], 1e-3), controller, dynamic, true);
    assert!(r.fall.is_none(), "{:?}", r.steps);
    let readings: Vec<f64> = r
        .telemetry
        .iter()
        .map(|(t, _)| t)
        .filter(|t| t.phase == Some(PhaseKind::Single) && t.step >= 2 && t.path_length > 0.0)
        .filter(|t| (0.2..=0.95).contains(&(t.sigma / t.path_length)))
        .filter(|t| t.planned_rate > 0.0)
        .map(|t| t.target_velocity / (t.planned_velocity / t.planned_rate))
        .collect();
    assert!(readings.len() > 5000, "{}", readings.len());
    let n = readings.len() as f64;
    let mean = readings.iter().sum::<f64>() / n;
    let rms = (readings.iter().map(|x| (x - 1.0) * (x - 1.0)).sum::<f64>() / n).sqrt();
    (mean, rms)
}

/// Read by the seed's Eq. (5), a swing leg that nobody pushes looks pushed:
/// the guide's resistance also moves the leg's mass with the swaying
/// robot. Measured: mean 1.16, RMS 0.38 (per tick 0.005 to 3.3). Taken off
/// by Newton-Euler on the swing leg (floating base, the drives'
/// saturation), the reading is the schedule's rate: mean 0.993, RMS 0.041.
#[test]
fn a_passive_leg_reads_as_the_schedule_once_its_dynamics_are_taken_off() {
    let (mean, rms) = passive_reading(false);
    println!("eq5: mean {mean:.3} rms {rms:.3}");
    assert!(mean > 1.08 && rms > 0.25, "mean {mean} rms {rms}");
    let (mean, rms) = passive_reading(true);
    println!("dynamic: mean {mean:.3} rms {rms:.3}");
    assert!(
        (mean - 1.0).abs() < 0.03 && rms < 0.08,
        "mean {mean} rms {rms}"
    );
}

/// A patient who slows gradually from the nominal pace to 60 % and back
/// (+67 %), pushing at 350 N m s/rad: read clean of the leg's dynamics
/// (through the 50 ms filter) each single support lasts its wish, the
/// nominal 0.95 s over the wished rate, within 6 % (measured: mean
/// deviation 2.3 %, 1.54 and 1.56 s for the two 60 % steps), and the walk
/// stands after its ten steps. Read by Eq. (5) the same wish comes out
/// flattened (mean deviation 5.9 %, 1.47 and 1.49 s) and the walk falls
/// while standing after them.
#[test]
fn read_clean_of_its_dynamics_a_gradual_patient_gets_the_durations_it_wishes() {
    let wish = vec![1.0, 0.9, 0.8, 0.7, 0.6, 0.6, 0.7, 0.8, 0.9, 1.0];
    let deviation = |r: &WalkReport| -> Vec<f64> {
        r.steps
            .iter()
            .zip(&wish)
            .map(|(s, w)| (s.duration_s / (0.95 / w) - 1.0).abs())
            .collect()
    };
    let mean = |d: &[f64]| d.iter().sum::<f64>() / d.len() as f64;
    let filtered = ControllerParams {
        reading_filter_s: READING_FILTER_S,
        ..ControllerParams::default()
    };
    let clean = walk(Patient::pushing(wish.clone(), 350.0), filtered, true, false);
    let d = deviation(&clean);
    println!(
        "dynamic: {:?} {d:?}",
        clean.steps.iter().map(|s| s.duration_s).collect::<Vec<_>>()
    );
    assert!(clean.fall.is_none(), "{:?}", clean.steps);
    assert_eq!(clean.steps_completed, 10);
    assert!(d.iter().all(|x| *x < 0.06) && mean(&d) < 0.035, "{d:?}");

    let seed = walk(
        Patient::pushing(wish.clone(), 350.0),
        ControllerParams::default(),
        false,
        false,
    );
    let e = deviation(&seed);
    println!(
        "eq5: {:?} {e:?}",
        seed.steps.iter().map(|s| s.duration_s).collect::<Vec<_>>()
    );
    assert_eq!(seed.steps.len(), 10, "{:?}", seed.steps);
    assert!(mean(&e) > mean(&d) + 0.02, "{e:?} vs {d:?}");
}
