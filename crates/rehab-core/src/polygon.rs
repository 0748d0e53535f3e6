//! The support polygon `U` of the seed paper (section II-C): the rectangle in
//! which the CoP `u` lies by definition, expressed in the support-foot frame
//! (m). The planner's cost `int u^2` depends on the origin, so the controller
//! hands the planner a rectangle centred on the foot (see `planner`).

/// Axis-aligned rectangle `[min_x, max_x] x [min_y, max_y]` (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SupportPolygon {
    /// Lower corner `(x, y)` (m).
    pub min: [f64; 2],
    /// Upper corner `(x, y)` (m).
    pub max: [f64; 2],
}

impl SupportPolygon {
    /// A rectangle from its corners (m). Not validated: see [`Self::is_valid`].
    pub const fn new(min: [f64; 2], max: [f64; 2]) -> Self {
        Self { min, max }
    }

    /// Finite corners with `min < max` on both axes.
    pub fn is_valid(&self) -> bool {
        (0..2).all(|i| {
            self.min[i].is_finite() && self.max[i].is_finite() && self.min[i] < self.max[i]
        })
    }

    /// Width along axis `i` (m).
    pub fn width(&self, axis: usize) -> f64 {
        match axis {
            0 => self.max[0] - self.min[0],
            _ => self.max[1] - self.min[1],
        }
    }

    /// Centre `(x, y)` (m).
    pub fn centre(&self) -> [f64; 2] {
        [
            0.5 * (self.min[0] + self.max[0]),
            0.5 * (self.min[1] + self.max[1]),
        ]
    }

    /// The rectangle shrunk by `margin_m` on every side; `None` if that empties it.
    pub fn shrunk(&self, margin_m: f64) -> Option<Self> {
        let s = Self::new(
            [self.min[0] + margin_m, self.min[1] + margin_m],
            [self.max[0] - margin_m, self.max[1] - margin_m],
        );
        s.is_valid().then_some(s)
    }

    /// The rectangle shrunk by `margin_x_m` on its two sides along `x` and
    /// by `margin_y_m` on its two sides along `y`; `None` if nothing is
    /// left.
    pub fn shrunk_xy(&self, margin_x_m: f64, margin_y_m: f64) -> Option<Self> {
        let s = Self::new(
            [self.min[0] + margin_x_m, self.min[1] + margin_y_m],
            [self.max[0] - margin_x_m, self.max[1] - margin_y_m],
        );
        s.is_valid().then_some(s)
    }

    /// The rectangle moved by `offset` (m).
    pub fn translated(&self, offset: [f64; 2]) -> Self {
        Self::new(
            [self.min[0] + offset[0], self.min[1] + offset[1]],
            [self.max[0] + offset[0], self.max[1] + offset[1]],
        )
    }

    /// The rectangle mirrored across the `x` axis (`y -> -y`): a left
    /// foot's rectangle as the right foot's.
    pub fn mirrored(&self) -> Self {
        Self::new([self.min[0], -self.max[1]], [self.max[0], -self.min[1]])
    }

    /// The point clamped into the rectangle (m). NaN coordinates map to the
    /// centre. Never panics, even on an invalid rectangle (then the result is
    /// only as good as the rectangle).
    pub fn clamp(&self, p: [f64; 2]) -> [f64; 2] {
        let c = self.centre();
        let one = |i: usize| {
            if p[i].is_nan() {
                c[i]
            } else {
                p[i].max(self.min[i]).min(self.max[i])
            }
        };
        [one(0), one(1)]
    }

    /// How far the point lies outside the rectangle (m), 0 inside; the larger
    /// of the two axes' excesses.
    pub fn excess(&self, p: [f64; 2]) -> f64 {
        let one = |i: usize| (self.min[i] - p[i]).max(p[i] - self.max[i]).max(0.0);
        one(0).max(one(1))
    }

    /// Whether the point is inside, boundary included.
    pub fn contains(&self, p: [f64; 2]) -> bool {
        self.excess(p) == 0.0 && p[0].is_finite() && p[1].is_finite()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn clamp_excess_contains() {
        let r = SupportPolygon::new([-0.1, -0.03], [0.2, 0.03]);
        assert!(r.is_valid());
        assert_eq!(r.clamp([0.5, -0.5]), [0.2, -0.03]);
        assert!((r.excess([0.25, 0.0]) - 0.05).abs() < 1e-15);
        assert!(r.contains([0.0, 0.0]) && !r.contains([0.0, 0.04]));
        assert_eq!(r.clamp([f64::NAN, 0.0]), [0.05, 0.0]);
        assert!(r.shrunk(0.04).is_none());
        let s = r.shrunk(0.01).unwrap();
        assert!((s.width(1) - 0.04).abs() < 1e-15);
    }
}
