//! The swing foot's nominal trajectory over the single support, as a
//! function of the normalised time `tau = (t - t_lift) / T_ss` in `[0, 1]`:
//!
//! ```text
//! p(tau) = p_lift + (p_land - p_lift) (10 tau^3 - 15 tau^4 + 6 tau^5)   (minimum jerk, x and y)
//! z(tau) = h * 64 tau^3 (1 - tau)^3                                      (clearance bump)
//! ```
//!
//! Both have zero velocity and acceleration at lift-off and touchdown, so
//! the foot leaves and reaches the ground flat and at rest; the bump peaks
//! at `h` (m) at mid-swing. Positions in m, `tau` dimensionless.

/// Minimum-jerk blend `10 tau^3 - 15 tau^4 + 6 tau^5`, `tau` clamped to `[0, 1]`.
pub fn minimum_jerk(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 + t * (-15.0 + 6.0 * t))
}

/// Forward blend with the velocity profile `tau^2 (1 - tau)^lead`
/// (normalised): the regularised incomplete beta function
/// `I_tau(3, lead + 1) = sum_{j=3}^{lead+3} C(lead+3, j) tau^j (1 - tau)^(lead+3-j)`.
/// `lead = 2` is [`minimum_jerk`]; a larger `lead` moves the foot forward
/// earlier (peak speed at `tau = 2 / (lead + 2)`). Zero velocity and
/// acceleration at both ends for `lead >= 2` (`lead` is clamped to 2..=12).
pub fn lead_blend(tau: f64, lead: u32) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    let n = lead.clamp(2, 12) + 3;
    let mut sum = 0.0;
    let mut binom = 1.0; // C(n, j), built up from j = 0
    for j in 0..=n {
        if j >= 3 {
            sum += binom * t.powi(j as i32) * (1.0 - t).powi((n - j) as i32);
        }
        binom = binom * f64::from(n - j) / f64::from(j + 1);
    }
    sum
}

/// Clearance bump `64 tau^3 (1 - tau)^3` (1 at `tau = 1/2`), `tau` clamped.
pub fn clearance_bump(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    let s = t * (1.0 - t);
    64.0 * s * s * s
}

/// Clearance bump peaking (at 1) at `tau = peak`, in `(0, 1)`:
/// `(tau / peak)^a ((1 - tau) / (1 - peak))^b` with `a / (a + b) = peak`
/// and the smaller exponent 3, so the height, vertical velocity and
/// acceleration vanish at both ends. `peak = 1/2` is [`clearance_bump`].
/// A peak outside `(0, 1)` or NaN falls back to 1/2.
pub fn skewed_bump(tau: f64, peak: f64) -> f64 {
    let p = if peak > 0.0 && peak < 1.0 { peak } else { 0.5 };
    let (a, b) = if p >= 0.5 {
        (3.0 * p / (1.0 - p), 3.0)
    } else {
        (3.0, 3.0 * (1.0 - p) / p)
    };
    let t = tau.clamp(0.0, 1.0);
    (t / p).powf(a) * ((1.0 - t) / (1.0 - p)).powf(b)
}

/// Sole-origin position (m, world) of the swing foot at `tau`, from
/// `lift` to `land` (both on the ground, `z = 0`) with clearance `height_m`
/// reached at `tau = peak` (see [`skewed_bump`]), moving forward with
/// [`lead_blend`].
pub fn swing_position(
    lift: [f64; 2],
    land: [f64; 2],
    height_m: f64,
    peak: f64,
    lead: u32,
    tau: f64,
) -> [f64; 3] {
    let b = lead_blend(tau, lead);
    [
        lift[0] + (land[0] - lift[0]) * b,
        lift[1] + (land[1] - lift[1]) * b,
        height_m * skewed_bump(tau, peak),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central finite difference of `f` at `t` with step `h`.
    fn d(f: impl Fn(f64) -> f64, t: f64, h: f64) -> f64 {
        (f(t + h) - f(t - h)) / (2.0 * h)
    }

    #[test]
    fn ends_and_peak() {
        assert_eq!(minimum_jerk(0.0), 0.0);
        assert_eq!(minimum_jerk(1.0), 1.0);
        assert_eq!(minimum_jerk(0.5), 0.5);
        assert_eq!(clearance_bump(0.0), 0.0);
        assert_eq!(clearance_bump(1.0), 0.0);
        assert_eq!(clearance_bump(0.5), 1.0);
        // Clamped outside [0, 1].
        assert_eq!(minimum_jerk(2.0), 1.0);
        assert_eq!(clearance_bump(-1.0), 0.0);
    }

    #[test]
    fn rest_at_lift_off_and_touchdown() {
        // Velocity and acceleration vanish at both ends (derivatives of the
        // polynomials by hand: 30 t^2 (1 - t)^2 and 192 t^2 (1 - t)^2 (1 - 2t)).
        for t in [0.0, 1.0] {
            let mj_v = 30.0 * t * t * (1.0 - t) * (1.0 - t);
            let bump_v = 192.0 * t * t * (1.0 - t) * (1.0 - t) * (1.0 - 2.0 * t);
            assert_eq!(mj_v, 0.0);
            assert_eq!(bump_v, 0.0);
        }
        // The hand derivatives match finite differences inside.
        for k in 1..10 {
            let t = k as f64 / 10.0;
            let mj_v = 30.0 * t * t * (1.0 - t) * (1.0 - t);
            let bump_v = 192.0 * t * t * (1.0 - t) * (1.0 - t) * (1.0 - 2.0 * t);
            assert!((d(minimum_jerk, t, 1e-5) - mj_v).abs() < 1e-8);
            assert!((d(clearance_bump, t, 1e-5) - bump_v).abs() < 1e-8);
            // Forward progress everywhere inside.
            assert!(mj_v > 0.0);
        }
    }

    #[test]
    fn skewed_bump_peaks_where_asked_and_rests_at_the_ends() {
        for peak in [0.3, 0.5, 0.7] {
            assert!((skewed_bump(peak, peak) - 1.0).abs() < 1e-15);
            // Maximum at the peak: the derivative changes sign there.
            let h = 1e-4;
            assert!(skewed_bump(peak - h, peak) < 1.0 && skewed_bump(peak + h, peak) < 1.0);
            // Height O(tau^3) at the ends (so velocity and acceleration
            // vanish): halving the distance to an end divides it by 8 or more.
            for (near, far) in [(1e-3, 2e-3), (1.0 - 1e-3, 1.0 - 2e-3)] {
                let ratio = skewed_bump(far, peak) / skewed_bump(near, peak);
                assert!(ratio > 7.9, "{peak} {ratio}");
            }
        }
        for k in 0..=20 {
            let t = k as f64 / 20.0;
            assert!((skewed_bump(t, 0.5) - clearance_bump(t)).abs() < 1e-12);
        }
        assert_eq!(skewed_bump(0.5, f64::NAN), 1.0);
    }

    #[test]
    fn lead_blend_is_minimum_jerk_at_two_and_leads_above() {
        for k in 0..=20 {
            let t = k as f64 / 20.0;
            assert!((lead_blend(t, 2) - minimum_jerk(t)).abs() < 1e-14, "{t}");
        }
        for lead in [3, 6] {
            assert!(lead_blend(0.0, lead).abs() < 1e-15);
            assert!((lead_blend(1.0, lead) - 1.0).abs() < 1e-14);
            assert!(lead_blend(0.3, lead) > minimum_jerk(0.3));
            // Velocity proportional to tau^2 (1 - tau)^lead: its ratio at two
            // points matches the hand formula.
            let v = |t: f64| d(|x| lead_blend(x, lead), t, 1e-6);
            let f = |t: f64| t * t * (1.0 - t).powi(lead as i32);
            let (a, b) = (0.2, 0.6);
            assert!((v(a) / v(b) - f(a) / f(b)).abs() < 1e-6);
        }
    }

    #[test]
    fn swing_goes_from_lift_to_land() {
        let (a, b) = ([-0.1, -0.09], [0.22, -0.09]);
        assert_eq!(swing_position(a, b, 0.05, 0.5, 2, 0.0), [a[0], a[1], 0.0]);
        assert_eq!(swing_position(a, b, 0.05, 0.5, 2, 1.0), [b[0], b[1], 0.0]);
        let mid = swing_position(a, b, 0.05, 0.5, 2, 0.5);
        assert!((mid[0] - 0.06).abs() < 1e-15 && (mid[2] - 0.05).abs() < 1e-15);
    }
}
