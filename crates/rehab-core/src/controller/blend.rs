//! A continuous CoP through a double support (our addition to the seed's
//! LIP references; units m, m/s, s).
//!
//! The minimum-energy plans of Problem 1 hold the CoP near the centre of
//! each phase's rectangle, so `u*` jumps at every phase change: by the half
//! step width (8.6 cm laterally) when the weight leaves the rear foot. A LIP
//! follows that at once; a whole robot cannot, because the foot about to
//! lift still carries half the weight. [`CopBlend`] adds to the double
//! support's plan `(x*, u*)` a perturbation `(e, d)` of the same LIP,
//!
//! ```text
//! d(t) = d0 (1 - s0(t / Tw)) + d1 s1((t - T + Tw) / Tw),   s_i(r) = r + kappa_i r (1 - r), r clipped to [0, 1]
//! e''  = omega^2 (e - d),                                e(0) = e'(0) = 0
//! ```
//!
//! with `d0` the jump at the start (previous CoP minus the plan's first),
//! `d1` the jump at the end (the next phase's first CoP minus the plan's
//! last) and `Tw` the blending window (at most the phase's duration `T`), so
//! that `u* + d` is continuous at both ends. Each `kappa_i` is chosen so that
//! its window leaves the DCM unchanged at the end of the phase
//! (`int e^{-omega t} d_i dt = 0`; they depend on `omega`, `T`, `Tw` only);
//! the convergent component keeps a few millimetres, which the next plan
//! starts from. With `omega Tw = 0.66`, `kappa_1` is about -2.7: the CoP
//! first pushes a little away from where it is going (the anticipatory
//! push of gait initiation), then crosses. Between two steps (`d0 = -d1`,
//! `T = Tw`) the two windows add up to a monotone move from foot to foot. With the nominal gait the
//! CoM moves by at most 5 mm.

use crate::lip::LipState;

/// Simpson intervals for the moment integrals (even).
const SIMPSON: usize = 64;
/// Bound of `|kappa|`: the dip of the CoP is at most about a third of the
/// jump beyond its ends.
const KAPPA_MAX: f64 = 4.0;

/// `int_a^{a + w} e^{-omega t} f((t - a) / w) dt` by Simpson's rule.
fn moment(omega: f64, a: f64, w: f64, f: impl Fn(f64) -> f64) -> f64 {
    let h = w / SIMPSON as f64;
    let mut sum = 0.0;
    for k in 0..=SIMPSON {
        let weight = if k == 0 || k == SIMPSON {
            1.0
        } else if k % 2 == 1 {
            4.0
        } else {
            2.0
        };
        let r = k as f64 / SIMPSON as f64;
        sum += weight * libm::exp(-omega * (a + r * w)) * f(r);
    }
    sum * h / 3.0
}

/// The perturbation of one double support (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CopBlend {
    d0: [f64; 2],
    d1: [f64; 2],
    /// `kappa_0` (start window) and `kappa_1` (end window).
    kappa: [f64; 2],
    duration_s: f64,
    window_s: f64,
    /// The end window closes this long before the phase ends (s): the CoP
    /// is then on the next support while the robot catches up with it.
    lead_s: f64,
    /// `(e, e')` at the current time, both axes.
    state: LipState,
}

impl CopBlend {
    /// The blend of a phase of `duration_s` whose CoP must move by `d0` at
    /// its start and `d1` at its end (m, planning frame), each over
    /// `window_s`, the end window closing `lead_s` before the end (both cut
    /// to fit the duration). `None` if the inputs are not finite, a
    /// duration is not > 0 or the lead is negative.
    pub fn new(
        d0: [f64; 2],
        d1: [f64; 2],
        duration_s: f64,
        window_s: f64,
        lead_s: f64,
        omega: f64,
    ) -> Option<Self> {
        let finite = d0.iter().chain(&d1).all(|v| v.is_finite());
        let positive = |v: f64| v.is_finite() && v > 0.0;
        let lead_ok = lead_s.is_finite() && lead_s >= 0.0;
        if !(finite && positive(duration_s) && positive(window_s) && positive(omega) && lead_ok) {
            return None;
        }
        let lead = lead_s.min(0.5 * duration_s);
        let w = window_s.min(duration_s - lead);
        let late = duration_s - lead - w;
        let ratio = |num: f64, den: f64| {
            if den > 0.0 {
                (num / den).clamp(-KAPPA_MAX, KAPPA_MAX)
            } else {
                0.0
            }
        };
        // d0 (1 - s0): int e^{-wt} (1 - r) - kappa_0 int e^{-wt} r (1 - r) = 0.
        let kappa_head = ratio(
            moment(omega, 0.0, w, |r| 1.0 - r),
            moment(omega, 0.0, w, |r| r * (1.0 - r)),
        );
        // d1 s1: int e^{-wt} r + kappa_1 int e^{-wt} r (1 - r) = 0, with
        // s1 = 1 over the lead.
        let held = if lead > 0.0 {
            moment(omega, late + w, lead, |_| 1.0)
        } else {
            0.0
        };
        let kappa_tail = -ratio(
            moment(omega, late, w, |r| r) + held,
            moment(omega, late, w, |r| r * (1.0 - r)),
        );
        Some(Self {
            d0,
            d1,
            kappa: [kappa_head, kappa_tail],
            duration_s,
            window_s: w,
            lead_s: lead,
            state: LipState::default(),
        })
    }

    /// The CoP offset `d(t)` (m) at time `t_s` into the phase.
    pub fn cop(&self, t_s: f64) -> [f64; 2] {
        let w = self.window_s;
        let r0 = (t_s / w).clamp(0.0, 1.0);
        let r1 = ((t_s - self.duration_s + self.lead_s + w) / w).clamp(0.0, 1.0);
        let [k0, k1] = self.kappa;
        let s0 = r0 + k0 * r0 * (1.0 - r0);
        let s1 = r1 + k1 * r1 * (1.0 - r1);
        core::array::from_fn(|i| self.d0[i] * (1.0 - s0) + self.d1[i] * s1)
    }

    /// The state offset `(e, e')` at the current time.
    pub fn state(&self) -> LipState {
        self.state
    }

    /// Advances the state offset from `t_s` by `dt_s` (the CoP offset held
    /// at its mid-tick value: the exact LIP transition otherwise) and
    /// returns the new one.
    pub fn advance(&mut self, t_s: f64, dt_s: f64, omega: f64) -> LipState {
        self.state = self.state.advance(self.cop(t_s + 0.5 * dt_s), omega, dt_s);
        self.state
    }
}

/// The sum of two LIP states (m, m/s).
pub fn add(a: &LipState, b: &LipState) -> LipState {
    let x = a.to_array();
    let y = b.to_array();
    LipState::from_array(core::array::from_fn(|i| {
        x.get(i).copied().unwrap_or(0.0) + y.get(i).copied().unwrap_or(0.0)
    }))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    const W: f64 = 3.29;

    fn run(b: &mut CopBlend, t: f64, dt: f64) -> LipState {
        let n = (t / dt).round() as usize;
        for k in 0..n {
            b.advance(k as f64 * dt, dt, W);
        }
        b.state()
    }

    #[test]
    fn the_cop_starts_and_ends_on_the_jumps_and_moves_monotonically() {
        let b = CopBlend::new([-0.08, -0.0858], [0.08, 0.0858], 0.2, 0.2, 0.0, W).unwrap();
        assert_eq!(b.cop(0.0), [-0.08, -0.0858]);
        let end = b.cop(0.2);
        assert!((end[0] - 0.08).abs() < 1e-12 && (end[1] - 0.0858).abs() < 1e-12);
        let mut last = b.cop(0.0);
        for k in 1..=200 {
            let u = b.cop(k as f64 * 0.001);
            assert!(
                u[0] >= last[0] && u[1] >= last[1],
                "{k}: {u:?} after {last:?}"
            );
            last = u;
        }
    }

    #[test]
    fn the_dcm_is_unchanged_at_the_end_and_the_com_barely_moves() {
        let mut b = CopBlend::new([-0.08, -0.0858], [0.08, 0.0858], 0.2, 0.2, 0.0, W).unwrap();
        let mut worst: f64 = 0.0;
        for k in 0..200 {
            let s = b.advance(k as f64 * 0.001, 0.001, W);
            worst = worst.max(s.com()[1].abs());
        }
        let dcm = b.state().dcm(W);
        assert!(dcm[0].abs() < 2e-5 && dcm[1].abs() < 2e-5, "{dcm:?}");
        assert!(worst < 0.006, "{worst}");
        // Without the tilts (a linear ramp) the DCM would be 8.7 mm off.
        let mut ramp = b;
        ramp.kappa = [0.0; 2];
        ramp.state = LipState::default();
        let off = run(&mut ramp, 0.2, 0.001).dcm(W);
        assert!(off[1] > 0.008, "{off:?}");
    }

    #[test]
    fn a_launch_from_rest_pushes_first_then_crosses_and_keeps_the_dcm() {
        // A 1 s launch: the CoP starts under the CoM and must end 8.6 cm
        // to the right, on the support foot, within the last 0.2 s.
        // The plan starts 7 and 12 mm from the CoM at rest (as in the
        // committed gait's launch).
        let mut b = CopBlend::new([0.007, 0.012], [0.077, -0.0858], 1.0, 0.2, 0.0, W).unwrap();
        assert_eq!(b.cop(0.5), [0.0; 2]);
        let dip = (800..1000)
            .map(|k| b.cop(k as f64 * 0.001)[1])
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            dip > 0.005 && dip < 0.04,
            "push towards the swing foot {dip}"
        );
        assert!((b.cop(1.0)[1] + 0.0858).abs() < 1e-12);
        assert_eq!(b.cop(0.0), [0.007, 0.012]);
        let dcm = run(&mut b, 1.0, 0.001).dcm(W);
        assert!(dcm[0].abs() < 1e-4 && dcm[1].abs() < 1e-4, "{dcm:?}");
    }

    #[test]
    fn with_a_lead_the_cop_is_on_the_next_support_early_and_the_dcm_kept() {
        let mut b = CopBlend::new([0.0; 2], [0.0, -0.0858], 1.0, 0.45, 0.05, W).unwrap();
        for k in 950..=1000 {
            assert_eq!(b.cop(k as f64 * 0.001), [0.0, -0.0858]);
        }
        assert!(b.cop(0.9)[1] > -0.0858);
        let dcm = run(&mut b, 1.0, 0.001).dcm(W);
        assert!(dcm[1].abs() < 1e-4, "{dcm:?}");
    }

    #[test]
    fn no_jump_no_offset_and_bad_input_is_refused() {
        let mut b = CopBlend::new([0.0; 2], [0.0; 2], 0.3, 0.2, 0.0, W).unwrap();
        assert_eq!(run(&mut b, 0.3, 0.001), LipState::default());
        assert!(CopBlend::new([f64::NAN, 0.0], [0.0; 2], 0.3, 0.2, 0.0, W).is_none());
        assert!(CopBlend::new([0.0; 2], [0.0; 2], 0.0, 0.2, 0.0, W).is_none());
        assert!(CopBlend::new([0.0; 2], [0.0; 2], 0.3, 0.2, 0.0, 0.0).is_none());
        assert!(CopBlend::new([0.0; 2], [0.0; 2], 0.3, 0.2, -0.1, W).is_none());
    }
}
