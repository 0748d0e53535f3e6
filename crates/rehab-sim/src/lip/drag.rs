//! The swing sole on the ground mid-swing, over one single support (s, N):
//! a measure of the full-body walk, not of the seed. The Virtual Guide
//! keeps the swing leg on its joint-space path `P(sigma)` (Eq. 3), so where
//! the sole passes depends on how the support leg holds the pelvis; a body
//! that leans or sinks drags the swinging sole on the ground.

/// The swing sole carrying load mid-swing, over one single support: the
/// foot dragging on the ground instead of swinging over it.
///
/// Counted between [`SwingDrag::FROM`] and [`SwingDrag::TO`] of the swing
/// path (`sigma / L_max`). Before, a loaded sole is the lift-off: the
/// committed gait moves the rear foot forward before it rises, its sole
/// within 2.1 mm of the ground up to 30 % of the path. After, it is the
/// landing (a measured touchdown may release the leg from 85 %,
/// `WalkGains::touchdown_min_fraction`). Times in s, forces in N.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SwingDrag {
    /// Time the swing sole carried a normal force inside the window (s).
    pub seconds: f64,
    /// Largest normal force on the swing sole inside the window (N).
    pub peak_n: f64,
}

impl SwingDrag {
    /// Start of the window, as a fraction of the swing path.
    pub const FROM: f64 = 0.3;
    /// End of the window, as a fraction of the swing path.
    pub const TO: f64 = 0.85;

    /// One tick of `dt_s` with the swing path at `path_fraction` and the
    /// swing sole carrying `normal_force_n` (0: in the air). Non-finite
    /// inputs count as in the air.
    pub fn observe(&mut self, path_fraction: f64, normal_force_n: f64, dt_s: f64) {
        let inside = path_fraction >= Self::FROM && path_fraction <= Self::TO;
        let loaded = normal_force_n > 0.0 && normal_force_n.is_finite();
        if inside && loaded && dt_s > 0.0 && dt_s.is_finite() {
            self.seconds += dt_s;
            self.peak_n = self.peak_n.max(normal_force_n);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_a_loaded_sole_inside_the_window_counts() {
        let mut d = SwingDrag::default();
        // The lift-off and the landing are not a drag.
        d.observe(0.1, 500.0, 0.001);
        d.observe(0.9, 800.0, 0.001);
        assert_eq!(d, SwingDrag::default());
        // In the air mid-swing: nothing either.
        d.observe(0.5, 0.0, 0.001);
        assert_eq!(d, SwingDrag::default());
        d.observe(SwingDrag::FROM, 120.0, 0.001);
        d.observe(0.5, 300.0, 0.001);
        d.observe(SwingDrag::TO, 200.0, 0.001);
        assert!((d.seconds - 0.003).abs() < 1e-12, "{d:?}");
        assert_eq!(d.peak_n, 300.0);
    }

    #[test]
    fn non_finite_inputs_count_as_in_the_air() {
        let mut d = SwingDrag::default();
        d.observe(f64::NAN, 500.0, 0.001);
        d.observe(0.5, f64::NAN, 0.001);
        d.observe(0.5, f64::INFINITY, f64::NAN);
        assert_eq!(d, SwingDrag::default());
    }
}
