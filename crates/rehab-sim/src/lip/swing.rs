//! A synthetic nominal swing trajectory of the left leg over the single
//! support, for the reduced plant until the generated nominal gait is used:
//! the hip flexes from 0.25 rad behind to 0.35 rad ahead (flexion < 0), the
//! knee bends to 0.95 rad at mid-swing, the ankle dorsiflexes for clearance.
//! The hip's linear term keeps the path speed above zero everywhere (the
//! Virtual Guides need an invertible arc length).

use std::f64::consts::PI;

/// Samples of the six joints (rad) every `dt_s` over `duration_s` (both ends included).
pub fn synthetic_swing(duration_s: f64, dt_s: f64) -> Vec<[f64; 6]> {
    let n = (duration_s / dt_s).round() as usize;
    (0..=n)
        .map(|k| {
            let s = k as f64 / n as f64;
            let bump = (PI * s).sin().powi(2);
            [
                0.02 * bump,
                0.0,
                0.25 - 0.6 * s - 0.05 * (2.0 * PI * s).sin(),
                0.15 + 0.8 * bump,
                -0.1 * bump,
                0.0,
            ]
        })
        .collect()
}
