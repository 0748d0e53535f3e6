//! Swing-leg geometric path of the seed paper, section II-B.1:
//! `P = T_sw o s^-1`, with `s(t) = int_0^t ||T_sw'(tau)||_2 dtau` the
//! curvilinear abscissa of the nominal swing trajectory `T_sw` (6 joint
//! angles, rad) and `L_max = s(T_f)` the path length in joint space (rad).
//!
//! Construction from `n` samples of `T_sw` at a uniform step `dt` (s):
//!
//! - `T_sw` is interpolated by a cubic Hermite spline in time whose tangents
//!   at the samples are finite differences (centred inside, second-order
//!   one-sided at the ends; first-order when `n == 2`). The interpolant is
//!   C1, so the unit tangent `T(sigma)` is continuous across samples.
//! - `s` is integrated on each interval by an 8-point Gauss-Legendre rule and
//!   the cumulative lengths at the samples are stored.
//! - `s^-1(sigma)` is a binary search over the cumulative table followed by
//!   a Newton iteration safeguarded by bisection inside the interval.
//!
//! The inversion needs `||T_sw'|| > 0`: construction fails with
//! [`PathError::SpeedVanishes`] if the speed falls below [`MIN_SPEED_RAD_S`]
//! at a sample, an interval midpoint or a quadrature node.
//!
//! Out-of-range arguments are clamped: `sigma` into `[0, L_max]`, time into
//! `[0, T_f]`; a NaN argument maps to the start of the path (0).
//!
//! Storage is fixed: `Path<N>` holds up to `N` samples (about `112 N` bytes,
//! so a `Path<1024>` is ~115 kB; it is deliberately not `Copy`).

use core::fmt;

/// Number of joints of one leg.
pub const JOINTS: usize = 6;

/// Joint-space speed (rad/s) below which `T_sw` is said to stop: the path
/// then cannot be parametrised by arc length and construction fails.
pub const MIN_SPEED_RAD_S: f64 = 1e-6;

/// Gauss-Legendre nodes on `[-1, 1]` (8 points, exact to degree 15).
const GL_NODES: [f64; 8] = [
    -0.960_289_856_497_536_3,
    -0.796_666_477_413_626_7,
    -0.525_532_409_916_329,
    -0.183_434_642_495_649_8,
    0.183_434_642_495_649_8,
    0.525_532_409_916_329,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];

/// Gauss-Legendre weights matching [`GL_NODES`] (sum 2).
const GL_WEIGHTS: [f64; 8] = [
    0.101_228_536_290_376_3,
    0.222_381_034_453_374_5,
    0.313_706_645_877_887_3,
    0.362_683_783_378_362,
    0.362_683_783_378_362,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_5,
    0.101_228_536_290_376_3,
];

/// Maximum iterations of the binary search over the cumulative table.
const MAX_SEARCH_ITERATIONS: usize = 64;
/// Maximum iterations of the safeguarded Newton inversion of `s`.
const MAX_NEWTON_ITERATIONS: usize = 60;

/// Why a path could not be built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PathError {
    /// Fewer than 2 samples were given.
    TooFewSamples {
        /// Number of samples given.
        got: usize,
    },
    /// More samples than the capacity `N` of the type.
    TooManySamples {
        /// Number of samples given.
        got: usize,
        /// Capacity of the path type.
        capacity: usize,
    },
    /// A sample holds a NaN or infinite joint angle.
    NonFiniteSample {
        /// Index of the offending sample.
        index: usize,
    },
    /// The time step is not finite or not strictly positive.
    InvalidTimeStep,
    /// The speed `||T_sw'||` is below [`MIN_SPEED_RAD_S`] (or not finite) at
    /// this nominal time: `s` cannot be inverted.
    SpeedVanishes {
        /// Nominal time where it happens (s).
        time_s: f64,
    },
    /// The path length overflowed to a non-finite value.
    NonFiniteLength,
}

impl fmt::Display for PathError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooFewSamples { got } => write!(f, "path needs at least 2 samples, got {got}"),
            Self::TooManySamples { got, capacity } => {
                write!(f, "path capacity is {capacity} samples, got {got}")
            }
            Self::NonFiniteSample { index } => write!(f, "sample {index} is not finite"),
            Self::InvalidTimeStep => write!(f, "time step must be finite and > 0"),
            Self::SpeedVanishes { time_s } => write!(
                f,
                "swing trajectory speed below {MIN_SPEED_RAD_S} rad/s at t = {time_s} s"
            ),
            Self::NonFiniteLength => write!(f, "path length is not finite"),
        }
    }
}

/// Position, unit tangent and nominal time at one `sigma`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathPoint {
    /// `P(sigma)`: joint angles (rad).
    pub point: [f64; JOINTS],
    /// `T(sigma) = dP/dsigma`: unit tangent (dimensionless).
    pub tangent: [f64; JOINTS],
    /// `s^-1(sigma)`: nominal time (s).
    pub time_s: f64,
}

/// The swing-leg path `P(sigma)`, `sigma in [0, L_max]` (rad), from up to
/// `N` samples of the nominal swing trajectory.
#[derive(Clone, Debug)]
pub struct Path<const N: usize> {
    /// Samples of `T_sw` (rad); entries past `len` are zero.
    samples: [[f64; JOINTS]; N],
    /// Hermite tangents `T_sw'` at the samples (rad/s).
    velocities: [[f64; JOINTS]; N],
    /// `s(t_k)` at the samples (rad); `cumulative[0] = 0`.
    cumulative: [f64; N],
    /// Number of samples in use (2..=N).
    len: usize,
    /// Sample period (s).
    dt_s: f64,
}

impl<const N: usize> Path<N> {
    /// Builds the path from exactly `N` samples at step `dt_s` (s).
    pub fn from_samples(samples: &[[f64; JOINTS]; N], dt_s: f64) -> Result<Self, PathError> {
        Self::from_slice(samples, dt_s)
    }

    /// Builds the path from `2..=N` samples at step `dt_s` (s).
    pub fn from_slice(samples: &[[f64; JOINTS]], dt_s: f64) -> Result<Self, PathError> {
        validate(samples, dt_s, N)?;
        let mut path = Self {
            samples: [[0.0; JOINTS]; N],
            velocities: [[0.0; JOINTS]; N],
            cumulative: [0.0; N],
            len: 0,
            dt_s,
        };
        path.fill(samples, dt_s);
        Ok(path)
    }

    /// Rebuilds `self` in place from `2..=N` samples at step `dt_s` (s). On
    /// error `self` is left unchanged.
    pub fn rebuild(&mut self, samples: &[[f64; JOINTS]], dt_s: f64) -> Result<(), PathError> {
        validate(samples, dt_s, N)?;
        self.fill(samples, dt_s);
        Ok(())
    }

    /// Stores validated samples, tangents and cumulative lengths.
    fn fill(&mut self, samples: &[[f64; JOINTS]], dt_s: f64) {
        let n = samples.len().min(N);
        self.len = n;
        self.dt_s = dt_s;
        let mut s = 0.0;
        for k in 0..n {
            let y = samples.get(k).copied().unwrap_or([0.0; JOINTS]);
            let m = finite_difference(samples, k, dt_s);
            if k > 0 {
                let (y0, m0) = (
                    sample(samples, k - 1),
                    finite_difference(samples, k - 1, dt_s),
                );
                s += partial_length(&Segment::new(y0, y, m0, m, dt_s), 1.0);
            }
            if let Some(slot) = self.samples.get_mut(k) {
                *slot = y;
            }
            if let Some(slot) = self.velocities.get_mut(k) {
                *slot = m;
            }
            if let Some(slot) = self.cumulative.get_mut(k) {
                *slot = s;
            }
        }
        for k in n..N {
            if let Some(slot) = self.samples.get_mut(k) {
                *slot = [0.0; JOINTS];
            }
            if let Some(slot) = self.velocities.get_mut(k) {
                *slot = [0.0; JOINTS];
            }
            if let Some(slot) = self.cumulative.get_mut(k) {
                *slot = s;
            }
        }
    }

    /// `L_max`: path length in joint space (rad).
    pub fn length(&self) -> f64 {
        self.cumulative_at(self.len.saturating_sub(1))
    }

    /// Number of samples in use.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Always false: a built path has at least 2 samples.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Sample period (s).
    pub fn dt(&self) -> f64 {
        self.dt_s
    }

    /// `T_f`: nominal duration of the swing (s).
    pub fn duration(&self) -> f64 {
        self.dt_s * self.len.saturating_sub(1) as f64
    }

    /// `P(sigma)` (rad); `sigma` (rad) clamped into `[0, L_max]`.
    pub fn point(&self, sigma: f64) -> [f64; JOINTS] {
        self.evaluate(sigma).point
    }

    /// `T(sigma)`: unit tangent `dP/dsigma`; `sigma` clamped into `[0, L_max]`.
    pub fn tangent(&self, sigma: f64) -> [f64; JOINTS] {
        self.evaluate(sigma).tangent
    }

    /// `s^-1(sigma)`: nominal time (s) at which `T_sw` reaches `sigma` (rad);
    /// `sigma` clamped into `[0, L_max]`.
    pub fn time_at(&self, sigma: f64) -> f64 {
        let (i, u) = self.locate(sigma);
        self.dt_s * (i as f64 + u)
    }

    /// `s(t)`: arc length (rad) reached at nominal time `time_s` (s), clamped
    /// into `[0, T_f]`.
    pub fn sigma_at(&self, time_s: f64) -> f64 {
        let (i, u) = self.interval_of_time(time_s);
        self.cumulative_at(i) + partial_length(&self.segment(i), u)
    }

    /// `T_sw(t)`: the interpolated nominal trajectory (rad) at `time_s` (s),
    /// clamped into `[0, T_f]`.
    pub fn nominal_point(&self, time_s: f64) -> [f64; JOINTS] {
        let (i, u) = self.interval_of_time(time_s);
        self.segment(i).position(u)
    }

    /// `T_sw'(t)`: the interpolated nominal joint velocity (rad/s).
    pub fn nominal_velocity(&self, time_s: f64) -> [f64; JOINTS] {
        let (i, u) = self.interval_of_time(time_s);
        self.segment(i).velocity(u)
    }

    /// `P(sigma)`, `T(sigma)` and `s^-1(sigma)` with a single inversion.
    pub fn evaluate(&self, sigma: f64) -> PathPoint {
        let (i, u) = self.locate(sigma);
        let seg = self.segment(i);
        let v = seg.velocity(u);
        let tangent = match normalised(&v) {
            Some(t) => t,
            // Speed was checked at 9+ points per interval; if it still
            // vanishes between them, fall back on the chord direction.
            None => normalised(&sub(&seg.y1, &seg.y0)).unwrap_or(seg_fallback(&seg)),
        };
        PathPoint {
            point: seg.position(u),
            tangent,
            time_s: self.dt_s * (i as f64 + u),
        }
    }

    fn cumulative_at(&self, k: usize) -> f64 {
        self.cumulative.get(k).copied().unwrap_or(0.0)
    }

    fn segment(&self, i: usize) -> Segment {
        let get = |a: &[[f64; JOINTS]; N], k: usize| a.get(k).copied().unwrap_or([0.0; JOINTS]);
        Segment::new(
            get(&self.samples, i),
            get(&self.samples, i + 1),
            get(&self.velocities, i),
            get(&self.velocities, i + 1),
            self.dt_s,
        )
    }

    /// Interval index and local parameter `u in [0, 1]` of a nominal time.
    fn interval_of_time(&self, time_s: f64) -> (usize, f64) {
        let last = self.len.saturating_sub(2);
        let t = clamp_nan_low(time_s, 0.0, self.duration());
        let x = if self.dt_s > 0.0 { t / self.dt_s } else { 0.0 };
        let i = (libm::floor(x) as usize).min(last);
        (i, clamp_nan_low(x - i as f64, 0.0, 1.0))
    }

    /// Interval index and local parameter `u in [0, 1]` with `s = sigma`.
    fn locate(&self, sigma: f64) -> (usize, f64) {
        let sigma = clamp_nan_low(sigma, 0.0, self.length());
        // Largest i in [0, len - 2] with cumulative[i] <= sigma.
        let (mut lo, mut hi) = (0usize, self.len.saturating_sub(1));
        for _ in 0..MAX_SEARCH_ITERATIONS {
            if hi <= lo + 1 {
                break;
            }
            let mid = lo + (hi - lo) / 2;
            if self.cumulative_at(mid) <= sigma {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let seg = self.segment(lo);
        let target = sigma - self.cumulative_at(lo);
        let span = self.cumulative_at(lo + 1) - self.cumulative_at(lo);
        (lo, invert_segment(&seg, target, span, self.length()))
    }
}

/// Solves `partial_length(seg, u) = target` for `u in [0, 1]`: Newton steps,
/// replaced by bisection whenever they leave the bracket.
fn invert_segment(seg: &Segment, target: f64, span: f64, total: f64) -> f64 {
    if target <= 0.0 || span <= 0.0 {
        return 0.0;
    }
    if target >= span {
        return 1.0;
    }
    let tol = 4.0 * f64::EPSILON * total.max(1.0);
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    let mut u = target / span;
    for _ in 0..MAX_NEWTON_ITERATIONS {
        let g = partial_length(seg, u) - target;
        if g.abs() <= tol {
            break;
        }
        if g < 0.0 {
            lo = u;
        } else {
            hi = u;
        }
        if hi - lo <= f64::EPSILON {
            break;
        }
        let slope = seg.dt * norm(&seg.velocity(u));
        let newton = if slope > 0.0 { u - g / slope } else { f64::NAN };
        u = if newton.is_finite() && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
    }
    u
}

/// One Hermite interval `[t_i, t_i + dt]` in the local parameter `u in [0, 1]`.
struct Segment {
    y0: [f64; JOINTS],
    y1: [f64; JOINTS],
    m0: [f64; JOINTS],
    m1: [f64; JOINTS],
    dt: f64,
}

impl Segment {
    fn new(
        y0: [f64; JOINTS],
        y1: [f64; JOINTS],
        m0: [f64; JOINTS],
        m1: [f64; JOINTS],
        dt: f64,
    ) -> Self {
        Self { y0, y1, m0, m1, dt }
    }

    /// Position (rad) at local parameter `u`.
    fn position(&self, u: f64) -> [f64; JOINTS] {
        let (u2, u3) = (u * u, u * u * u);
        let h00 = 2.0 * u3 - 3.0 * u2 + 1.0;
        let h10 = u3 - 2.0 * u2 + u;
        let h01 = -2.0 * u3 + 3.0 * u2;
        let h11 = u3 - u2;
        core::array::from_fn(|j| {
            let (y0, y1, m0, m1) = (
                at(&self.y0, j),
                at(&self.y1, j),
                at(&self.m0, j),
                at(&self.m1, j),
            );
            h00 * y0 + h10 * self.dt * m0 + h01 * y1 + h11 * self.dt * m1
        })
    }

    /// Time derivative (rad/s) at local parameter `u`.
    fn velocity(&self, u: f64) -> [f64; JOINTS] {
        let u2 = u * u;
        let d00 = 6.0 * u2 - 6.0 * u;
        let d10 = 3.0 * u2 - 4.0 * u + 1.0;
        let d11 = 3.0 * u2 - 2.0 * u;
        core::array::from_fn(|j| {
            let (y0, y1, m0, m1) = (
                at(&self.y0, j),
                at(&self.y1, j),
                at(&self.m0, j),
                at(&self.m1, j),
            );
            d00 * (y0 - y1) / self.dt + d10 * m0 + d11 * m1
        })
    }
}

fn seg_fallback(seg: &Segment) -> [f64; JOINTS] {
    normalised(&seg.m0).unwrap_or([0.0; JOINTS])
}

/// `int_{t_i}^{t_i + u dt} ||T_sw'|| dt` (rad) by Gauss-Legendre.
fn partial_length(seg: &Segment, u: f64) -> f64 {
    let half = 0.5 * u;
    let mut acc = 0.0;
    for (x, w) in GL_NODES.iter().zip(GL_WEIGHTS.iter()) {
        acc += w * norm(&seg.velocity(half * (1.0 + x)));
    }
    acc * half * seg.dt
}

/// Checks samples and step, and that the speed stays above the threshold.
fn validate(samples: &[[f64; JOINTS]], dt_s: f64, capacity: usize) -> Result<(), PathError> {
    let n = samples.len();
    if n < 2 {
        return Err(PathError::TooFewSamples { got: n });
    }
    if n > capacity {
        return Err(PathError::TooManySamples { got: n, capacity });
    }
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(PathError::InvalidTimeStep);
    }
    if let Some(index) = samples
        .iter()
        .position(|y| y.iter().any(|a| !a.is_finite()))
    {
        return Err(PathError::NonFiniteSample { index });
    }
    let slow = |v: &[f64; JOINTS]| {
        let s = norm(v);
        !(s.is_finite() && s >= MIN_SPEED_RAD_S)
    };
    let mut total = 0.0;
    for i in 0..n - 1 {
        let t0 = dt_s * i as f64;
        let seg = Segment::new(
            sample(samples, i),
            sample(samples, i + 1),
            finite_difference(samples, i, dt_s),
            finite_difference(samples, i + 1, dt_s),
            dt_s,
        );
        for u in [0.0, 0.5, 1.0] {
            if slow(&seg.velocity(u)) {
                return Err(PathError::SpeedVanishes {
                    time_s: t0 + u * dt_s,
                });
            }
        }
        for x in GL_NODES {
            let u = 0.5 * (1.0 + x);
            if slow(&seg.velocity(u)) {
                return Err(PathError::SpeedVanishes {
                    time_s: t0 + u * dt_s,
                });
            }
        }
        total += partial_length(&seg, 1.0);
    }
    if !total.is_finite() {
        return Err(PathError::NonFiniteLength);
    }
    Ok(())
}

fn sample(samples: &[[f64; JOINTS]], k: usize) -> [f64; JOINTS] {
    samples.get(k).copied().unwrap_or([0.0; JOINTS])
}

/// Tangent of `T_sw` at sample `k` (rad/s): centred difference inside,
/// second-order one-sided at the ends (first-order with 2 samples).
fn finite_difference(samples: &[[f64; JOINTS]], k: usize, dt_s: f64) -> [f64; JOINTS] {
    let n = samples.len();
    let y = |i: usize| sample(samples, i);
    let combine = |a: [f64; JOINTS],
                   b: [f64; JOINTS],
                   c: [f64; JOINTS],
                   ka: f64,
                   kb: f64,
                   kc: f64,
                   den: f64| {
        core::array::from_fn(|j| (ka * at(&a, j) + kb * at(&b, j) + kc * at(&c, j)) / den)
    };
    if n < 3 {
        combine(y(1), y(0), y(0), 1.0, -1.0, 0.0, dt_s)
    } else if k == 0 {
        combine(y(0), y(1), y(2), -3.0, 4.0, -1.0, 2.0 * dt_s)
    } else if k + 1 >= n {
        combine(y(n - 1), y(n - 2), y(n - 3), 3.0, -4.0, 1.0, 2.0 * dt_s)
    } else {
        combine(y(k + 1), y(k - 1), y(k - 1), 1.0, -1.0, 0.0, 2.0 * dt_s)
    }
}

fn at(v: &[f64; JOINTS], j: usize) -> f64 {
    v.get(j).copied().unwrap_or(0.0)
}

fn sub(a: &[f64; JOINTS], b: &[f64; JOINTS]) -> [f64; JOINTS] {
    core::array::from_fn(|j| at(a, j) - at(b, j))
}

fn norm(v: &[f64; JOINTS]) -> f64 {
    libm::sqrt(v.iter().map(|a| a * a).sum())
}

fn normalised(v: &[f64; JOINTS]) -> Option<[f64; JOINTS]> {
    let n = norm(v);
    (n.is_finite() && n > 0.0).then(|| core::array::from_fn(|j| at(v, j) / n))
}

/// `x` clamped into `[lo, hi]`, NaN mapped to `lo`; never panics.
fn clamp_nan_low(x: f64, lo: f64, hi: f64) -> f64 {
    if x.is_nan() || x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests;
