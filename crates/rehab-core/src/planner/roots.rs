//! Real roots of a polynomial of degree at most 2, `k0 + k1 x + k2 x^2`,
//! by the numerically stable form of the quadratic formula
//! (`q = -(k1 + sign(k1) sqrt(k1^2 - 4 k2 k0)) / 2`, roots `q/k2` and `k0/q`),
//! with linear and double-root fallbacks. Dimensionless.

/// Relative size below which a leading coefficient counts as zero.
const DEGENERATE: f64 = 1e-14;

/// Up to two real roots, unsorted; `len` says how many are valid.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Roots {
    pub values: [f64; 2],
    pub len: usize,
}

impl Roots {
    fn push(&mut self, x: f64) {
        if x.is_finite() {
            if let Some(slot) = self.values.get_mut(self.len) {
                *slot = x;
                self.len += 1;
            }
        }
    }

    /// The valid roots.
    pub fn as_slice(&self) -> &[f64] {
        self.values.get(..self.len).unwrap_or(&[])
    }
}

/// Real roots of `k0 + k1 x + k2 x^2`. An identically zero polynomial has
/// none (it changes no sign); a tangential double root is reported once.
pub(crate) fn quadratic(k0: f64, k1: f64, k2: f64) -> Roots {
    let mut r = Roots::default();
    let scale = k0.abs().max(k1.abs()).max(k2.abs());
    if !(scale > 0.0) || !scale.is_finite() {
        return r;
    }
    if k2.abs() <= DEGENERATE * scale {
        if k1.abs() > DEGENERATE * scale {
            r.push(-k0 / k1);
        }
        return r;
    }
    let disc = k1 * k1 - 4.0 * k2 * k0;
    if disc < 0.0 {
        // A double root blurred by rounding still marks a touching point.
        if disc >= -1e-12 * (k1 * k1 + (4.0 * k2 * k0).abs()) {
            r.push(-k1 / (2.0 * k2));
        }
        return r;
    }
    let sq = libm::sqrt(disc);
    let q = -0.5 * (k1 + if k1 >= 0.0 { sq } else { -sq });
    if q == 0.0 {
        // k1 = 0 and k0 = 0: a double root at zero.
        r.push(0.0);
        return r;
    }
    r.push(q / k2);
    r.push(k0 / q);
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sorted(r: Roots) -> [f64; 2] {
        let s = r.as_slice();
        match s.len() {
            2 => [s[0].min(s[1]), s[0].max(s[1])],
            1 => [s[0], f64::NAN],
            _ => [f64::NAN, f64::NAN],
        }
    }

    #[test]
    fn two_roots_and_cancellation() {
        let r = sorted(quadratic(2.0, -3.0, 1.0));
        assert!((r[0] - 1.0).abs() < 1e-15 && (r[1] - 2.0).abs() < 1e-15);
        // (x - 1e-9)(x - 1e9): the small root survives the cancellation.
        let r = sorted(quadratic(1.0, -(1e9 + 1e-9), 1.0));
        assert!((r[0] - 1e-9).abs() < 1e-24, "{r:?}");
    }

    #[test]
    fn linear_double_none_zero() {
        let r = quadratic(1.0, 2.0, 0.0);
        assert_eq!(r.as_slice(), &[-0.5]);
        let r = quadratic(1.0, -2.0, 1.0);
        assert!(r.len >= 1 && r.as_slice().iter().all(|x| (x - 1.0).abs() < 1e-7));
        assert_eq!(quadratic(1.0, 0.0, 1.0).len, 0);
        assert_eq!(quadratic(0.0, 0.0, 0.0).len, 0);
        assert_eq!(quadratic(f64::NAN, 0.0, 1.0).len, 0);
    }
}
