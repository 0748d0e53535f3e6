//! Deterministic Gaussian noise for the simulated sensors: splitmix64
//! uniform draws and the Box-Muller transform `n = sqrt(-2 ln u1) cos(2 pi u2)`
//! (unit standard deviation, scaled by the caller's std-dev).

/// A seeded source of standard normal draws (same seed, same sequence).
#[derive(Clone, Debug)]
pub struct Gaussian {
    state: u64,
}

impl Gaussian {
    /// A generator from its seed.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in (0, 1].
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }

    /// One standard normal draw.
    pub fn standard(&mut self) -> f64 {
        let u1 = self.uniform();
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * core::f64::consts::PI * u2).cos()
    }

    /// `x + std_dev * n`; no draw when `std_dev` is zero (so that zero noise
    /// leaves the measurement bit-identical).
    pub fn perturb(&mut self, x: f64, std_dev: f64) -> f64 {
        if std_dev > 0.0 {
            x + std_dev * self.standard()
        } else {
            x
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moments_of_many_draws() {
        let mut g = Gaussian::new(7);
        let n = 200_000;
        let (mut s, mut s2) = (0.0, 0.0);
        for _ in 0..n {
            let x = g.standard();
            s += x;
            s2 += x * x;
        }
        let mean = s / n as f64;
        let var = s2 / n as f64 - mean * mean;
        // Standard errors: 1/sqrt(n) = 0.0022 for the mean, sqrt(2/n) = 0.0032 for the variance.
        assert!(mean.abs() < 0.01, "{mean}");
        assert!((var - 1.0).abs() < 0.015, "{var}");
    }

    #[test]
    fn same_seed_same_sequence_and_zero_std_is_exact() {
        let (mut a, mut b) = (Gaussian::new(42), Gaussian::new(42));
        for _ in 0..10 {
            assert_eq!(a.standard().to_bits(), b.standard().to_bits());
        }
        assert_eq!(a.perturb(1.25, 0.0), 1.25);
    }
}
