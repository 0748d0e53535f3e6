//! The double support's foot damping on the full-body rapier plant
//! (`FootDampingGains::double_support_gain_rad_per_m_s`, off by default;
//! `rehab walk --plant rapier --set
//! whole_body.foot_damping.double_support_gain_rad_per_m_s=5`): both soles' ankles
//! steer each sole's own CoP to its share of `u_d`, the sole on its toe
//! about the roll axis only. Without it each double support ends with the
//! DCM 1.4-2.0 cm outside its reference, the robot's lateral margin at
//! lift-off; with it a weak patient read cleanly walks its changes of pace
//! under the device's sensor noise (docs/controller.md, "The double
//! support's soles").
//!
//! The patients here are the weak ones of `campaigns/patients_weak.toml`
//! (read by the dynamic reading): a push of gain 300 N m s/rad
//! bounded at 25 N m, read by the dynamic reading. Measured over noise
//! seeds 1-6: 45 of 48 walks of the eight wishes stand with the damping,
//! 27 of 48 without; the alternating wish 5 of 6 with it, none without.

mod common;

use rehab_core::controller::ControllerParams;
use rehab_core::walking::{FootDampingGains, WalkGains};
use rehab_sim::lip::{Patient, WalkConfig, WalkReport};

/// The alternating wish: changes of pace of 40-67 % at every step.
const ALTERNATING: [f64; 10] = [1.0, 0.6, 1.0, 0.7, 1.0, 0.6, 0.9, 0.7, 1.0, 1.0];
/// The gradual wish: nominal down to 60 % by 10 % a step, and back.
const GRADUAL: [f64; 10] = [1.0, 0.9, 0.8, 0.7, 0.6, 0.6, 0.7, 0.8, 0.9, 1.0];
/// The gain the measurements above were made with (rad/(s m)).
const GAIN: f64 = 5.0;

/// The walk gains of `rehab walk --reading dynamic`, the double support's
/// foot damping at `gain`.
fn gains(gain: f64) -> WalkGains {
    let d = WalkGains::default();
    WalkGains {
        read_swing_inertia: true,
        foot_damping: FootDampingGains {
            double_support_gain_rad_per_m_s: gain,
            ..d.foot_damping
        },
        ..d
    }
}

/// Ten steps of online planning by the weak patient wishing `rates`, the
/// sensors noisy from `seed` (None: exact).
fn weak_patient(rates: &[f64], seed: Option<u64>, gains: WalkGains) -> WalkReport {
    let cfg = WalkConfig {
        steps: 10,
        patient: Patient::Torque {
            rates: rates.to_vec(),
            gain: 300.0,
            effort_limit_nm: 25.0,
        },
        controller: ControllerParams {
            reading_filter_s: 0.05,
            ..ControllerParams::default()
        },
        sensor_noise_seed: seed,
        ..WalkConfig::default()
    };
    rehab_sim::rapier::run_full_body_walk_with_gains(
        &cfg,
        &common::model(),
        &common::nominal_gait(),
        gains,
        &mut |_| {},
    )
    .expect("walk")
}

fn stood(r: &WalkReport) -> bool {
    r.fall.is_none() && r.steps_completed == 10
}

/// The durations of the single supports (s), and the shortest and the
/// longest.
fn durations(r: &WalkReport) -> (Vec<f64>, f64, f64) {
    let d: Vec<f64> = r.steps.iter().map(|s| s.duration_s).collect();
    let (lo, hi) = d
        .iter()
        .fold((f64::INFINITY, 0.0_f64), |(l, h), x| (l.min(*x), h.max(*x)));
    (d, lo, hi)
}

/// Seeds 2 and 3 of the alternating and the gradual wish: each falls
/// without the damping (measured after 5 and 4, and 7 and 8 steps) and
/// walks ten steps and stands with it.
#[test]
fn under_sensor_noise_the_weak_patient_walks_its_changes_of_pace_with_the_damping_only() {
    for (name, rates) in [("alternating", &ALTERNATING), ("gradual", &GRADUAL)] {
        for seed in [2, 3] {
            let without = weak_patient(rates, Some(seed), gains(0.0));
            assert!(
                !stood(&without),
                "{name}, seed {seed}: stood without the damping"
            );
            let with = weak_patient(rates, Some(seed), gains(GAIN));
            let (durations, lo, hi) = durations(&with);
            assert!(
                stood(&with),
                "{name}, seed {seed}: fell after {} ({durations:?})",
                with.steps_completed
            );
            // The patient sets the pace: the slowest step lasts over a
            // third more than the fastest (the wish's 0.6 to 1.0).
            assert!(hi > 1.35 * lo, "{name}, seed {seed}: {durations:?}");
        }
    }
}

/// What the damping costs the nominal walk, noiseless: it still lands ten
/// steps and stands, but each swing sole brushes the ground early in its
/// swing (measured 0.02-0.05 s at up to 660 N in the drag window; the drags
/// before falls last 0.13-0.25 s), and the feet land up to 1.3 cm from
/// their footsteps (1 cm without). That is why it is off by default.
#[test]
fn with_the_damping_the_nominal_walk_still_walks_but_brushes_its_soles() {
    let r = common::ten_steps(
        Patient::Nominal,
        ControllerParams::default(),
        gains(GAIN),
        false,
    );
    assert!(stood(&r), "{:?}", r.steps);
    let mut brushed = 0;
    for s in &r.steps {
        assert!(s.end_state_error < 0.03, "{:?}", r.steps);
        assert!(s.swing_drag.seconds < 0.08, "{:?}", r.steps);
        brushed += usize::from(s.swing_drag.seconds > 0.0);
    }
    assert!(brushed >= 5, "{:?}", r.steps);
}

/// The patient-driven walk, noiseless, as `rehab results` and the
/// demo walk it: the weak patient wishing the alternating paces, read
/// clean, with the damping, drives ten single supports whose durations
/// span more than 50 % (measured 0.96-1.47 s: rates 0.65-0.99 of
/// nominal) and stands. Without the damping the same walk falls (measured
/// after five steps).
#[test]
fn noiseless_the_weak_patient_drives_ten_steps_of_paces_fifty_percent_apart_and_stands() {
    let with = weak_patient(&ALTERNATING, None, gains(GAIN));
    let (durations, lo, hi) = durations(&with);
    assert!(
        stood(&with),
        "fell after {} ({durations:?})",
        with.steps_completed
    );
    assert!(hi > 1.5 * lo, "{durations:?}");
    assert_eq!(
        with.landing_errors_m.len(),
        10,
        "{:?}",
        with.landing_errors_m
    );
    let without = weak_patient(&ALTERNATING, None, gains(0.0));
    assert!(!stood(&without), "stood without the damping");
}

/// Where the damping puts the nominal walk's feet, and why
/// (`FootDampingGains::lift_off_leak_s`, docs/controller.md, "The double
/// support's offsets after the lift-off"): the landed ankle's offsets lean
/// the robot forward through the next swing and every foot lands ahead of
/// its footstep (measured +0.9 to +1.9 cm at the default leak of 0.3 s);
/// leaked away at 0.15 s instead, the feet land within the 1 cm.
#[test]
fn the_damping_lands_the_feet_ahead_and_a_fast_lift_off_leak_brings_them_back() {
    let ahead = common::ten_steps(
        Patient::Nominal,
        ControllerParams::default(),
        gains(GAIN),
        false,
    );
    assert!(stood(&ahead), "{:?}", ahead.steps);
    let forward: Vec<f64> = ahead.landing_errors_m.iter().map(|e| e[0]).collect();
    assert_eq!(forward.len(), 10, "{forward:?}");
    assert!(forward.iter().skip(2).all(|x| *x > 0.005), "{forward:?}");
    assert!(ahead.max_landing_error_m() > 0.01, "{forward:?}");
    let mut fast = gains(GAIN);
    fast.foot_damping.lift_off_leak_s = 0.15;
    let back = common::ten_steps(Patient::Nominal, ControllerParams::default(), fast, false);
    assert!(stood(&back), "{:?}", back.steps);
    assert_eq!(back.landing_errors_m.len(), 10);
    assert!(
        back.max_landing_error_m() < 0.01,
        "{:?}",
        back.landing_errors_m
    );
}
