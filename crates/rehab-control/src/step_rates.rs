//! A target rate per step (1 = the nominal velocity of Eq. 9), as a
//! pre-recorded protocol injects it in place of Eq. (5): step `k` (1-based)
//! walks `rates[k - 1]`, the last repeating. Fixed capacity
//! ([`MAX_STEP_RATES`], a walk's most steps), `Copy`, no allocation: it
//! travels inside a [`crate::walk_law::WalkPlan`].

use rehab_core::gait::MAX_STEPS;

/// Most rates a [`StepRates`] holds: the most steps a walk has.
pub const MAX_STEP_RATES: usize = MAX_STEPS;

/// Why rates could not make a [`StepRates`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepRatesError {
    /// More rates than [`MAX_STEP_RATES`].
    TooMany {
        /// How many were given.
        given: usize,
    },
    /// A rate is NaN, infinite or not > 0.
    NotPositive {
        /// Its index (0-based).
        index: usize,
        /// Its value.
        value: f64,
    },
}

impl core::fmt::Display for StepRatesError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            StepRatesError::TooMany { given } => {
                write!(f, "{given} step rates, at most {MAX_STEP_RATES}")
            }
            StepRatesError::NotPositive { index, value } => {
                write!(
                    f,
                    "step rate {} is {value}: it must be finite and > 0",
                    index + 1
                )
            }
        }
    }
}

impl std::error::Error for StepRatesError {}

/// A target rate per step, the last repeating; empty: none.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepRates {
    rates: [f64; MAX_STEP_RATES],
    len: usize,
}

impl StepRates {
    /// No rate per step.
    pub const EMPTY: Self = Self {
        rates: [1.0; MAX_STEP_RATES],
        len: 0,
    };

    /// The rates of steps 1, 2, ... in order.
    ///
    /// # Errors
    /// [`StepRatesError`]: too many, or one not finite and > 0.
    pub fn new(rates: &[f64]) -> Result<Self, StepRatesError> {
        if rates.len() > MAX_STEP_RATES {
            return Err(StepRatesError::TooMany { given: rates.len() });
        }
        let mut out = Self::EMPTY;
        for (index, (slot, &value)) in out.rates.iter_mut().zip(rates).enumerate() {
            if !(value.is_finite() && value > 0.0) {
                return Err(StepRatesError::NotPositive { index, value });
            }
            *slot = value;
        }
        out.len = rates.len();
        Ok(out)
    }

    /// The rates given.
    pub fn as_slice(&self) -> &[f64] {
        self.rates.get(..self.len).unwrap_or(&[])
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The rate of step `step` (1-based; step 0 reads the first), the last
    /// one past the end; `None` if empty.
    pub fn at(&self, step: usize) -> Option<f64> {
        let s = self.as_slice();
        s.get(step.saturating_sub(1)).or(s.last()).copied()
    }
}

impl Default for StepRates {
    fn default() -> Self {
        Self::EMPTY
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_step_reads_its_rate_and_the_last_repeats() {
        let r = StepRates::new(&[1.0, 0.6, 0.8]).unwrap();
        assert_eq!(r.as_slice(), &[1.0, 0.6, 0.8]);
        assert_eq!(r.at(1), Some(1.0));
        assert_eq!(r.at(2), Some(0.6));
        assert_eq!(r.at(3), Some(0.8));
        assert_eq!(r.at(9), Some(0.8));
        assert_eq!(r.at(0), Some(1.0));
        assert_eq!(StepRates::EMPTY.at(1), None);
        assert!(StepRates::default().is_empty());
    }

    #[test]
    fn bad_rates_are_refused_with_their_place() {
        assert_eq!(
            StepRates::new(&[1.0, 0.0]),
            Err(StepRatesError::NotPositive {
                index: 1,
                value: 0.0
            })
        );
        assert!(matches!(
            StepRates::new(&[f64::NAN]),
            Err(StepRatesError::NotPositive { index: 0, .. })
        ));
        let many = [1.0; MAX_STEP_RATES + 1];
        assert_eq!(
            StepRates::new(&many),
            Err(StepRatesError::TooMany {
                given: MAX_STEP_RATES + 1
            })
        );
        assert_eq!(
            StepRates::new(&many[1..]).unwrap().as_slice().len(),
            MAX_STEP_RATES
        );
        let e = StepRates::new(&[1.0, -2.0]).unwrap_err().to_string();
        assert!(e.contains("step rate 2") && e.contains("> 0"), "{e}");
    }
}
