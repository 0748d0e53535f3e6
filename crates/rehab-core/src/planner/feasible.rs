//! The set `T(x0, xf)` of Problem 1: the durations for which a CoP inside the
//! support polygon drives the LIP from `x0` to `xf`, in closed form.
//!
//! Per axis, with `E = exp(-omega T)`, `m = 1 - E`, the CoP normalised to
//! `v = (u - u_min) / D` in `[0, 1]` and the DCM `xi`, convergent component
//! `zeta` normalised the same way (`X0, Xf, Z0, Zf`), reaching `xf` in exactly
//! `T` is the pair of moment equations
//!
//! ```text
//! alpha = X0 - E Xf = omega int_0^T e^{-omega t}     v dt
//! beta  = Zf - E Z0 = omega int_0^T e^{-omega (T-t)} v dt
//! ```
//!
//! and `T` is feasible iff (the reachable set is bounded by the bang-bang
//! controls with one switch)
//!
//! ```text
//! g1 = alpha >= 0                 g2 = m - alpha >= 0
//! g3 = beta (1 - alpha) - E alpha >= 0    (u_max then u_min)
//! g4 = alpha - beta (E + alpha)   >= 0    (u_min then u_max)
//! ```
//!
//! Each `g_i` is a polynomial of degree <= 2 in `E`: its roots in `[0, 1]`
//! split the durations into pieces of constant verdict. Durations are in s.

use super::roots;
use crate::lip::AxisState;

/// Relative tolerance of the verdicts (`g1, g2 >= -TOL m`, `g3, g4 >= -TOL m^2`).
const TOL: f64 = 1e-9;
/// Absolute rounding allowance, times the magnitude of the numbers involved.
const ROUNDING: f64 = 4.0 * f64::EPSILON;
/// Most intervals the joint set can have with at most 18 breakpoints.
pub const MAX_INTERVALS: usize = 9;
/// Breakpoints: 2 axes x 4 polynomials x 2 roots, plus `E = 0` and `E = 1`.
const MAX_BREAKPOINTS: usize = 18;

/// A closed interval of durations `[lo, hi]` (s); `hi` may be infinite.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Interval {
    /// Lower end (s).
    pub lo: f64,
    /// Upper end (s), possibly `f64::INFINITY`.
    pub hi: f64,
}

impl Interval {
    /// Whether `t` lies in the interval (ends included).
    pub fn contains(&self, t: f64) -> bool {
        self.lo <= t && t <= self.hi
    }

    /// Distance from `t` to the interval (s), 0 inside.
    pub fn distance(&self, t: f64) -> f64 {
        (self.lo - t).max(t - self.hi).max(0.0)
    }

    /// The point of the interval nearest to `t`.
    pub fn nearest(&self, t: f64) -> f64 {
        t.clamp(self.lo, self.hi)
    }
}

/// A union of disjoint closed intervals of durations, ascending, with its
/// capacity in the type.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DurationSet {
    intervals: [Interval; MAX_INTERVALS],
    len: usize,
}

impl DurationSet {
    /// The intervals, ascending.
    pub fn as_slice(&self) -> &[Interval] {
        self.intervals.get(..self.len).unwrap_or(&[])
    }

    /// Whether no duration is feasible.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Whether `t` (s) is in the set.
    pub fn contains(&self, t: f64) -> bool {
        self.as_slice().iter().any(|i| i.contains(t))
    }

    /// The set intersected with `[lo, hi]`.
    pub fn clipped(&self, lo: f64, hi: f64) -> Self {
        let mut out = Self::default();
        for i in self.as_slice() {
            let c = Interval {
                lo: i.lo.max(lo),
                hi: i.hi.min(hi),
            };
            if c.lo <= c.hi {
                out.push(c);
            }
        }
        out
    }

    /// The duration of the set nearest to `t` (s); ties go to the shorter one.
    pub fn nearest(&self, t: f64) -> Option<f64> {
        let mut best: Option<(f64, f64)> = None;
        for i in self.as_slice() {
            let d = i.distance(t);
            if best.map_or(true, |(bd, _)| d < bd) {
                best = Some((d, i.nearest(t)));
            }
        }
        best.map(|(_, x)| x)
    }

    /// Appends an interval above the last one, merging if they touch. Beyond
    /// the capacity (impossible for the sets built here) the last interval
    /// is widened, so the set only ever grows conservatively.
    fn push(&mut self, i: Interval) {
        if let Some(last) = self
            .len
            .checked_sub(1)
            .and_then(|k| self.intervals.get_mut(k))
        {
            if i.lo <= last.hi {
                last.hi = last.hi.max(i.hi);
                return;
            }
        }
        match self.intervals.get_mut(self.len) {
            Some(slot) => {
                *slot = i;
                self.len += 1;
            }
            None => {
                if let Some(last) = self.intervals.last_mut() {
                    last.hi = last.hi.max(i.hi);
                }
            }
        }
    }
}

/// One axis of Problem 1 in normalised coordinates.
#[derive(Clone, Copy, Debug)]
pub(crate) struct AxisFeasibility {
    x0: f64,
    xf: f64,
    z0: f64,
    zf: f64,
    /// `X0 - Xf` and `Zf - Z0`, computed before normalisation (exact near T = 0).
    dx: f64,
    dz: f64,
    /// Magnitude of the numbers, for the rounding allowance.
    mag: f64,
}

impl AxisFeasibility {
    pub fn new(
        initial: &AxisState,
        terminal: &AxisState,
        omega: f64,
        umin: f64,
        umax: f64,
    ) -> Self {
        let d = umax - umin;
        let (xi0, xif) = (initial.dcm(omega), terminal.dcm(omega));
        let (z0, zf) = (initial.zeta(omega), terminal.zeta(omega));
        let n = |v: f64| (v - umin) / d;
        let (x0, xf, z0n, zfn) = (n(xi0), n(xif), n(z0), n(zf));
        Self {
            x0,
            xf,
            z0: z0n,
            zf: zfn,
            dx: (xi0 - xif) / d,
            dz: (zf - z0) / d,
            mag: 1.0 + x0.abs() + xf.abs() + z0n.abs() + zfn.abs(),
        }
    }

    /// The normalised moments `(alpha, beta)` at `E`, `m = 1 - E`.
    pub fn moments(&self, e: f64, m: f64) -> (f64, f64) {
        if m < 0.5 {
            (self.dx + m * self.xf, self.dz + m * self.z0)
        } else {
            (self.x0 - e * self.xf, self.zf - e * self.z0)
        }
    }

    /// `g1..g4` at `E`, `m = 1 - E`.
    pub fn constraints(&self, e: f64, m: f64) -> [f64; 4] {
        let (a, b) = self.moments(e, m);
        [a, m - a, b * (1.0 - a) - e * a, a - b * (e + a)]
    }

    /// The constraints divided by their scales (`m`, `m`, `m^2`, `m^2`):
    /// negative means violated, 0 on the boundary.
    pub fn normalised(&self, e: f64, m: f64) -> [f64; 4] {
        let g = self.constraints(e, m);
        let (s1, s2) = (m.max(f64::MIN_POSITIVE), (m * m).max(f64::MIN_POSITIVE));
        [g[0] / s1, g[1] / s1, g[2] / s2, g[3] / s2]
    }

    /// Whether the axis admits a CoP in the box at `E` (tolerant verdict).
    pub fn feasible(&self, e: f64, m: f64) -> bool {
        let g = self.constraints(e, m);
        let t1 = TOL * m + ROUNDING * self.mag;
        let t2 = TOL * m * m + ROUNDING * self.mag * self.mag;
        g[0] >= -t1 && g[1] >= -t1 && g[2] >= -t2 && g[3] >= -t2
    }

    /// How far the axis is from feasible at `E` (0 if feasible): the largest
    /// normalised violation.
    pub fn violation(&self, e: f64, m: f64) -> f64 {
        self.normalised(e, m)
            .iter()
            .fold(0.0_f64, |acc, g| acc.max(-g))
    }

    /// Coefficients `(k0, k1, k2)` of `g1..g4` as polynomials in `E`.
    fn polynomials(&self) -> [[f64; 3]; 4] {
        let (x0, xf, z0, zf) = (self.x0, self.xf, self.z0, self.zf);
        [
            [x0, -xf, 0.0],
            [1.0 - x0, xf - 1.0, 0.0],
            [
                zf * (1.0 - x0),
                zf * xf - z0 + z0 * x0 - x0,
                xf * (1.0 - z0),
            ],
            [
                x0 * (1.0 - zf),
                z0 * x0 - xf - zf + zf * xf,
                z0 * (1.0 - xf),
            ],
        ]
    }
}

/// `m = 1 - E = -expm1(-omega T)` and `E`, without forming `exp(+omega T)`.
pub(crate) fn decay(omega: f64, t: f64) -> (f64, f64) {
    let m = -libm::expm1(-omega * t);
    (1.0 - m, m)
}

/// The duration (s) of `E`: `T = -ln(E) / omega`, infinite at `E = 0`.
fn duration_of(e: f64, omega: f64) -> f64 {
    if e <= 0.0 {
        f64::INFINITY
    } else {
        (-libm::log(e) / omega).max(0.0)
    }
}

/// Whether both axes are feasible at `E`.
fn joint_feasible(axes: &[AxisFeasibility; 2], e: f64) -> bool {
    let m = 1.0 - e;
    axes.iter().all(|a| a.feasible(e, m))
}

/// The sorted breakpoints in `E`, `0` and `1` included.
fn breakpoints(axes: &[AxisFeasibility; 2]) -> ([f64; MAX_BREAKPOINTS], usize) {
    let mut pts = [0.0; MAX_BREAKPOINTS];
    let mut n = 0;
    let mut push = |x: f64| {
        if let Some(slot) = pts.get_mut(n) {
            *slot = x;
            n += 1;
        }
    };
    push(0.0);
    push(1.0);
    for axis in axes {
        for k in axis.polynomials() {
            for &r in roots::quadratic(k[0], k[1], k[2]).as_slice() {
                if r > 0.0 && r < 1.0 {
                    push(r);
                }
            }
        }
    }
    let slice = pts.get_mut(..n).unwrap_or(&mut []);
    slice.sort_unstable_by(f64::total_cmp);
    (pts, n)
}

/// The joint feasible set of durations of both axes (no duration bounds).
pub(crate) fn duration_set(axes: &[AxisFeasibility; 2], omega: f64) -> DurationSet {
    let (pts, n) = breakpoints(axes);
    let pts = pts.get(..n).unwrap_or(&[]);
    // Intervals in E, ascending in E (so descending in T).
    let mut in_e = [Interval::default(); MAX_INTERVALS];
    let mut k = 0usize;
    let mut open: Option<f64> = None;
    let mut last_feasible_point: Option<f64> = None;
    let close = |lo: f64, hi: f64, in_e: &mut [Interval; MAX_INTERVALS], k: &mut usize| {
        if let Some(slot) = in_e.get_mut(*k) {
            *slot = Interval { lo, hi };
            *k += 1;
        } else if let Some(last) = in_e.last_mut() {
            last.hi = hi;
        }
    };
    for (j, &p) in pts.iter().enumerate() {
        let next = pts.get(j + 1).copied();
        let gap = next.map(|q| joint_feasible(axes, 0.5 * (p + q)));
        let point = joint_feasible(axes, p) || gap == Some(true) || last_feasible_point == Some(p);
        if point && open.is_none() {
            open = Some(p);
        }
        match (open, gap) {
            (Some(lo), Some(false)) | (Some(lo), None) => {
                close(lo, p, &mut in_e, &mut k);
                open = None;
            }
            _ => {}
        }
        // A feasible gap makes its upper end feasible (the set is closed).
        last_feasible_point = if gap == Some(true) { next } else { None };
        if !point {
            open = None;
        }
    }
    let mut set = DurationSet::default();
    for i in in_e.get(..k).unwrap_or(&[]).iter().rev() {
        set.push(Interval {
            lo: duration_of(i.hi, omega),
            hi: duration_of(i.lo, omega),
        });
    }
    set
}

/// The duration in `[t_min, t_max]` (s) where the worst normalised constraint
/// violation of both axes is smallest: what the controller falls back on
/// when no duration is feasible. Bounded work: the breakpoints, a 48-point
/// grid in `E` and 40 golden-section steps.
pub(crate) fn least_infeasible(
    axes: &[AxisFeasibility; 2],
    omega: f64,
    t_min: f64,
    t_max: f64,
) -> f64 {
    let worst = |e: f64| {
        let m = 1.0 - e;
        axes.iter()
            .fold(0.0_f64, |acc, a| acc.max(a.violation(e, m)))
    };
    let e_hi = decay(omega, t_min).0; // shortest duration, largest E
    let e_lo = if t_max.is_finite() {
        decay(omega, t_max).0
    } else {
        0.0
    };
    let (mut best_e, mut best_v) = (e_hi, worst(e_hi));
    let mut consider = |e: f64| {
        if e >= e_lo && e <= e_hi {
            let v = worst(e);
            if v < best_v {
                best_v = v;
                best_e = e;
            }
        }
    };
    consider(e_lo);
    let (pts, n) = breakpoints(axes);
    for &p in pts.get(..n).unwrap_or(&[]) {
        consider(p);
    }
    const GRID: usize = 48;
    let step = (e_hi - e_lo) / GRID as f64;
    for j in 1..GRID {
        consider(e_lo + step * j as f64);
    }
    // Golden-section refinement around the best candidate.
    let (mut a, mut b) = ((best_e - step).max(e_lo), (best_e + step).min(e_hi));
    let r = 0.5 * (libm::sqrt(5.0) - 1.0);
    for _ in 0..40 {
        let (c, d) = (b - r * (b - a), a + r * (b - a));
        if worst(c) < worst(d) {
            b = d;
        } else {
            a = c;
        }
    }
    let mid = 0.5 * (a + b);
    if worst(mid) < best_v {
        best_e = mid;
    }
    duration_of(best_e, omega).clamp(t_min, t_max)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axis(x0: (f64, f64), xf: (f64, f64), w: f64, lo: f64, hi: f64) -> AxisFeasibility {
        AxisFeasibility::new(
            &AxisState::new(x0.0, x0.1),
            &AxisState::new(xf.0, xf.1),
            w,
            lo,
            hi,
        )
    }

    /// An axis at rest at 0 in a box around 0: feasible for every T > 0.
    fn idle(w: f64) -> AxisFeasibility {
        axis((0.0, 0.0), (0.0, 0.0), w, -1.0, 1.0)
    }

    #[test]
    fn tv1_constraint_values() {
        // planner.md TV1 at T = 0.6.
        let a = axis((-0.05, 0.30), (0.10, 0.30), 3.3, -0.10, 0.15);
        let (e, m) = decay(3.3, 0.6);
        let g = a.constraints(e, m);
        let want = [0.4029739784, 0.4589567843, 0.2183708332, 0.1546585240];
        for (x, y) in g.iter().zip(want) {
            assert!((x - y).abs() < 1e-9, "{g:?}");
        }
    }

    #[test]
    fn tv4_has_a_gap() {
        let a = axis((-0.05, 0.40), (0.05, 0.40), 3.3, -0.10, 0.15);
        let s = duration_set(&[a, idle(3.3)], 3.3);
        let v = s.as_slice();
        assert_eq!(v.len(), 2, "{v:?}");
        assert!((v[0].lo - 0.2214641766).abs() < 1e-9);
        assert!((v[0].hi - 0.4619816128).abs() < 1e-9);
        assert!((v[1].lo - 0.6435606244).abs() < 1e-9 && v[1].hi.is_infinite());
    }

    #[test]
    fn clipping_and_nearest() {
        let mut s = DurationSet::default();
        s.push(Interval { lo: 0.2, hi: 0.4 });
        s.push(Interval {
            lo: 0.6,
            hi: f64::INFINITY,
        });
        assert_eq!(s.nearest(0.45), Some(0.4));
        assert_eq!(s.nearest(0.55), Some(0.6));
        assert_eq!(s.nearest(0.3), Some(0.3));
        let c = s.clipped(0.3, 0.7);
        assert_eq!(
            c.as_slice(),
            &[Interval { lo: 0.3, hi: 0.4 }, Interval { lo: 0.6, hi: 0.7 }]
        );
        assert!(s.clipped(0.45, 0.5).is_empty());
    }

    #[test]
    fn least_infeasible_is_inside_bounds() {
        let a = axis((0.1, 0.5), (0.12, 0.0), 3.3, -0.10, 0.15);
        let s = duration_set(&[a, idle(3.3)], 3.3);
        assert!(s.is_empty());
        let t = least_infeasible(&[a, idle(3.3)], 3.3, 0.1, 2.0);
        assert!((0.1..=2.0).contains(&t));
    }
}
