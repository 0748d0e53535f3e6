//! The support sole on its edge, over one single support (s): a measure of
//! the full-body walk, not of the seed. With the swing sole in the air the
//! measured CoP (the `u` that Eq. (7)'s admittance steers towards `u_d`)
//! lies inside the support sole; where it reaches the sole's edge the sole
//! rolls about that edge and the CoP can go no further. A short roll after
//! the lift-off is the weight transfer ending; a long one is the DCM
//! running out over the edge, the start of a sideways fall.

/// How close to the sole's edge the measured CoP counts as on it (m).
pub const EDGE_M: f64 = 5e-4;

/// The support sole on its edge over one single support (s).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SoleEdge {
    /// Time the measured CoP spent within [`EDGE_M`] of the support sole's
    /// edge with the swing sole in the air (s).
    pub seconds: f64,
    /// The longest of those stretches, without a break (s).
    pub longest_s: f64,
    /// The stretch running now (s).
    current_s: f64,
}

impl SoleEdge {
    /// One tick of `dt_s`: `margin_m` is the distance of the measured CoP
    /// inside the support sole's rectangle (m; negative outside),
    /// `swing_in_air` whether the swing sole carries no load. A tick with
    /// the swing sole loaded, or a non-finite margin, ends a stretch and
    /// counts as off the edge.
    pub fn observe(&mut self, margin_m: f64, swing_in_air: bool, dt_s: f64) {
        let on_edge = swing_in_air && margin_m.is_finite() && margin_m < EDGE_M;
        if on_edge && dt_s > 0.0 && dt_s.is_finite() {
            self.seconds += dt_s;
            self.current_s += dt_s;
            self.longest_s = self.longest_s.max(self.current_s);
        } else {
            self.current_s = 0.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_an_edge_with_the_swing_sole_in_the_air_counts() {
        let mut e = SoleEdge::default();
        // Inside the sole, or the swing sole on the ground: nothing.
        e.observe(0.01, true, 0.001);
        e.observe(0.0, false, 0.001);
        assert_eq!(e, SoleEdge::default());
        // Two stretches, 3 and 1 ticks, broken by one tick inside.
        for m in [0.0, 1e-4, -1e-5] {
            e.observe(m, true, 0.001);
        }
        e.observe(0.002, true, 0.001);
        e.observe(0.0, true, 0.001);
        assert!((e.seconds - 0.004).abs() < 1e-12, "{e:?}");
        assert!((e.longest_s - 0.003).abs() < 1e-12, "{e:?}");
    }

    #[test]
    fn non_finite_inputs_count_as_off_the_edge() {
        let mut e = SoleEdge::default();
        e.observe(f64::NAN, true, 0.001);
        e.observe(0.0, true, f64::NAN);
        e.observe(0.0, true, -0.001);
        assert_eq!(e.seconds, 0.0);
        assert_eq!(e.longest_s, 0.0);
    }
}
