//! Patient models of the reduced plant.
//!
//! - [`SquareWave`]: the seed's stability protocol (section IV-A): a
//!   pre-recorded target rate, `level` during `[start, start + length)` of
//!   every single support and nominal (1) elsewhere, injected in place of
//!   Eq. (5).
//! - [`Patient::Steps`]: a pre-recorded target rate per whole single
//!   support, injected in place of Eq. (5): a torque patient's wishes
//!   without its push.
//! - [`Patient::Torque`]: a patient who pushes the swing leg along its path
//!   towards an intended rate, `tau_p = b T (r_i ds/dtau - T^T q_dot)`, so
//!   that Eq. (5) is exercised for real. The patient reads the path tangent
//!   at the guide's set point `sigma*` (the guide is stiff: the leg is there).
//!   Its push can be bounded by an effort limit (N m on every joint): a
//!   person gives of the order of 1 N m/kg at the hip, while the unbounded
//!   model pushes with `b r_i ds/dtau` at each lift-off, where the leg is
//!   still at rest (270 N m at the hip, gain 350, on the rapier robot).
//!
//! Rates are normalised velocities (1 = nominal); times in s; torques N m.

/// A square wave of the target rate inside each single support.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SquareWave {
    /// Rate during the wave (1 = nominal).
    pub level: f64,
    /// Start of the wave after the start of the single support (s).
    pub start_s: f64,
    /// Length of the wave (s).
    pub length_s: f64,
}

impl SquareWave {
    /// The rate `t` seconds into a single support.
    pub fn rate(&self, t: f64) -> f64 {
        if t >= self.start_s && t < self.start_s + self.length_s {
            self.level
        } else {
            1.0
        }
    }

    /// Parses `level=0.6,start=0.3,length=0.5` (any order; missing fields
    /// default to level 1, start 0, length 10 s).
    pub fn parse(spec: &str) -> Result<Self, String> {
        let mut w = SquareWave {
            level: 1.0,
            start_s: 0.0,
            length_s: 10.0,
        };
        for part in spec.split(',').filter(|p| !p.is_empty()) {
            let (k, v) = part
                .split_once('=')
                .ok_or_else(|| format!("'{part}': expected key=value"))?;
            let x: f64 = v
                .trim()
                .parse()
                .map_err(|_| format!("'{v}' is not a number (in '{part}')"))?;
            if !x.is_finite() {
                return Err(format!("'{part}': must be finite"));
            }
            match k.trim() {
                "level" if x > 0.0 => w.level = x,
                "level" => return Err(format!("level must be > 0, got {x}")),
                "start" if x >= 0.0 => w.start_s = x,
                "length" if x >= 0.0 => w.length_s = x,
                "start" | "length" => return Err(format!("{k} must be >= 0, got {x}")),
                other => {
                    return Err(format!(
                        "unknown square-wave field '{other}' (level, start, length)"
                    ))
                }
            }
        }
        Ok(w)
    }
}

/// Who drives the swing leg.
#[derive(Clone, Debug, PartialEq)]
pub enum Patient {
    /// Passive leg, nominal target (rate 1 injected).
    Nominal,
    /// The seed's protocol: an injected square wave of the target rate.
    Injected(SquareWave),
    /// A pre-recorded target rate per step, injected over each whole single
    /// support (the last value repeats): the wishes of a
    /// [`Patient::Torque`] without its push.
    Steps {
        /// Rate of each step, in order.
        rates: Vec<f64>,
    },
    /// A patient pushing along the path towards an intended rate per step
    /// (the last value repeats), with a gain `b` (N m s/rad).
    Torque {
        /// Intended rate of each step, in order.
        rates: Vec<f64>,
        /// Gain of the push along the path (N m s/rad).
        gain: f64,
        /// Bound of the push along the path (N m; infinite: none). The
        /// tangent is a unit vector, so no joint gets more.
        effort_limit_nm: f64,
    },
}

impl Patient {
    /// A [`Patient::Torque`] without an effort limit.
    pub fn pushing(rates: Vec<f64>, gain: f64) -> Self {
        Patient::Torque {
            rates,
            gain,
            effort_limit_nm: f64::INFINITY,
        }
    }

    /// The injected rate `t` s into the single support of step `step`
    /// (1-based; NaN: none, Eq. 5 is used).
    pub fn injected_rate(&self, step: usize, t: f64) -> f64 {
        match self {
            Patient::Nominal => 1.0,
            Patient::Injected(w) => w.rate(t),
            Patient::Steps { .. } => self.intended_rate(step),
            Patient::Torque { .. } => f64::NAN,
        }
    }

    /// Intended rate at step `step` (1-based), for the torque model and the
    /// schedule per step (the last value repeats; 1 for the others).
    pub fn intended_rate(&self, step: usize) -> f64 {
        match self {
            Patient::Torque { rates, .. } | Patient::Steps { rates } => rates
                .get(step.saturating_sub(1))
                .or(rates.last())
                .copied()
                .unwrap_or(1.0),
            _ => 1.0,
        }
    }

    /// The patient's torque on the swing leg (N m).
    pub fn torque(
        &self,
        step: usize,
        tangent: &[f64; 6],
        path_speed: f64,
        q_dot: &[f64; 6],
    ) -> [f64; 6] {
        let Patient::Torque {
            gain,
            effort_limit_nm,
            ..
        } = self
        else {
            return [0.0; 6];
        };
        let along: f64 = tangent.iter().zip(q_dot).map(|(t, v)| t * v).sum();
        let push = gain * (self.intended_rate(step) * path_speed - along);
        // `max`/`min` rather than `clamp`: a NaN limit must not panic.
        let push = push.min(*effort_limit_nm).max(-*effort_limit_nm);
        std::array::from_fn(|j| push * tangent[j])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_wave_and_parse() {
        let w = SquareWave::parse("level=0.6,start=0.3,length=0.5").unwrap();
        assert_eq!(
            w,
            SquareWave {
                level: 0.6,
                start_s: 0.3,
                length_s: 0.5
            }
        );
        assert_eq!(w.rate(0.29), 1.0);
        assert_eq!(w.rate(0.3), 0.6);
        assert_eq!(w.rate(0.79), 0.6);
        assert_eq!(w.rate(0.8), 1.0);
        assert!(SquareWave::parse("level=0").is_err());
        assert!(SquareWave::parse("speed=2")
            .unwrap_err()
            .contains("unknown"));
        assert!(SquareWave::parse("level=x")
            .unwrap_err()
            .contains("not a number"));
    }

    #[test]
    fn a_schedule_per_step_is_injected_and_does_not_push() {
        let p = Patient::Steps {
            rates: vec![1.0, 0.6, 0.8],
        };
        assert_eq!(p.injected_rate(1, 0.5), 1.0);
        assert_eq!(p.injected_rate(2, 0.0), 0.6);
        assert_eq!(p.injected_rate(2, 1.5), 0.6);
        assert_eq!(p.injected_rate(9, 0.5), 0.8);
        assert_eq!(p.intended_rate(3), 0.8);
        let t = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        assert_eq!(p.torque(2, &t, 1.0, &[0.0; 6]), [0.0; 6]);
        // The torque patient's rates are not injected.
        assert!(Patient::pushing(vec![0.6], 10.0)
            .injected_rate(1, 0.0)
            .is_nan());
    }

    #[test]
    fn torque_pushes_along_the_tangent() {
        let p = Patient::Torque {
            rates: vec![0.5, 1.5],
            gain: 10.0,
            effort_limit_nm: f64::INFINITY,
        };
        let t = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let tau = p.torque(2, &t, 1.0, &[1.0, 5.0, 0.0, 0.0, 0.0, 0.0]);
        assert!((tau[0] - 5.0).abs() < 1e-12 && tau[1] == 0.0);
        assert_eq!(p.intended_rate(7), 1.5);
    }

    #[test]
    fn the_effort_limit_bounds_the_push_both_ways() {
        let p = |limit| Patient::Torque {
            rates: vec![1.0],
            gain: 100.0,
            effort_limit_nm: limit,
        };
        let s = 0.5_f64.sqrt();
        let t = [s, s, 0.0, 0.0, 0.0, 0.0];
        let at_rest = [0.0; 6];
        // Unbounded: 100 N m along the tangent, 70.7 N m a joint.
        let free = p(f64::INFINITY).torque(1, &t, 1.0, &at_rest);
        assert!((free[0] - 100.0 * s).abs() < 1e-9);
        // Bounded at 20 N m along the tangent, pushing and holding back.
        let pushed = p(20.0).torque(1, &t, 1.0, &at_rest);
        assert!((pushed[0] - 20.0 * s).abs() < 1e-9 && (pushed[1] - 20.0 * s).abs() < 1e-9);
        let fast = [3.0 * s, 3.0 * s, 0.0, 0.0, 0.0, 0.0];
        let held = p(20.0).torque(1, &t, 1.0, &fast);
        assert!((held[0] + 20.0 * s).abs() < 1e-9);
        // Below the limit the push is the model's own.
        let near = [0.9 * s, 0.9 * s, 0.0, 0.0, 0.0, 0.0];
        let small = p(20.0).torque(1, &t, 1.0, &near);
        assert!((small[0] - 10.0 * s).abs() < 1e-9);
    }
}
