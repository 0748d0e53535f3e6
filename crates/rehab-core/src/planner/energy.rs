//! The minimum-energy CoP of one axis at a fixed feasible duration `T`
//! (inner problem of Problem 1): `min int_0^T u^2 dt` over `u in [u_min, u_max]`
//! driving the LIP from `x0` to `xf`.
//!
//! Optimality (KKT) gives `u(t) = clamp(mu1 e^{-omega t} + mu2 e^{-omega (T-t)})`:
//! `[0, T]` splits into at most 5 segments of kind {`u_min`, `u_max`, free}.
//! The multipliers `mu` (m) maximise the concave, C1 dual
//!
//! ```text
//! q(mu) = mu . R + int ( u^2 / 2 - u (mu . f) ) dt,   f = (e^{-omega t}, e^{-omega (T-t)})
//! ```
//!
//! whose gradient is the moment residual `R - int f u` and whose Hessian is
//! minus the Gram matrix of `f` over the free segments; it is solved by a
//! damped (Levenberg-Marquardt) Newton method with a bounded number of
//! evaluations. At an end of the feasible set of durations the control is
//! unique and bang-bang with one switch; it is computed directly.
//!
//! Times in s, CoP and multipliers in m, energy in m^2 s.

use super::feasible::AxisFeasibility;
use crate::lip::AxisState;

/// Most dual evaluations per solve (each is a handful of exponentials).
pub const MAX_EVALUATIONS: usize = 96;
/// Most segments of the CoP over `[0, T]`.
const MAX_SEGMENTS: usize = 5;
/// Normalised boundary closeness below which the bang-bang control is used.
const BOUNDARY: f64 = 1e-9;

/// What the CoP does on a segment.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SegmentKind {
    /// Held at the lower bound `u_min`.
    #[default]
    Min,
    /// Held at the upper bound `u_max`.
    Max,
    /// Unconstrained: `mu1 e^{-omega t} + mu2 e^{-omega (T-t)}`.
    Free,
}

/// A piece `[start, end]` (s) of the CoP trajectory.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Segment {
    /// Start time (s).
    pub start: f64,
    /// End time (s).
    pub end: f64,
    /// What the CoP does on it.
    pub kind: SegmentKind,
}

/// How the CoP of an axis was obtained.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Method {
    /// Zero duration: nothing to control.
    #[default]
    Empty,
    /// The damped Newton method on the dual converged.
    Newton,
    /// Bang-bang with one switch, at an end of the feasible set.
    BangBang,
    /// Neither converged within the budget: the better of the two is kept
    /// (its residual is reported).
    BestEffort,
}

/// The minimum-energy CoP of one axis over `[0, T]`, evaluable in closed form.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AxisCop {
    omega: f64,
    duration: f64,
    decay: f64,
    umin: f64,
    umax: f64,
    /// Multipliers (m); zero for a bang-bang control.
    mu: [f64; 2],
    segments: [Segment; MAX_SEGMENTS],
    len: usize,
    /// DCM at `T` and convergent component at 0 (m): the stable directions.
    xi_end: f64,
    zeta_start: f64,
    energy: f64,
    /// Moment residual times omega (m): the DCM mismatch at 0 and the
    /// convergent-component mismatch at `T` of the reference.
    residual: [f64; 2],
    method: Method,
    evaluations: u16,
}

/// Moments, Gram matrix and dual value of a candidate `mu`.
#[derive(Clone, Copy, Debug, Default)]
struct Evaluation {
    segments: [Segment; MAX_SEGMENTS],
    len: usize,
    moments: [f64; 2],
    gram: [f64; 3],
    dual: f64,
    energy: f64,
}

/// Closed-form integrals over `[a, b]` of `[0, T]`.
struct Integrals {
    i1: f64,
    i2: f64,
    i11: f64,
    i22: f64,
    i12: f64,
}

fn integrals(w: f64, t: f64, e: f64, a: f64, b: f64) -> Integrals {
    let h = (b - a).max(0.0);
    let m1 = -libm::expm1(-w * h);
    let m2 = -libm::expm1(-2.0 * w * h);
    let (ea, eb) = (libm::exp(-w * a), libm::exp(-w * (t - b)));
    Integrals {
        i1: ea * m1 / w,
        i2: eb * m1 / w,
        i11: ea * ea * m2 / (2.0 * w),
        i22: eb * eb * m2 / (2.0 * w),
        i12: e * h,
    }
}

impl AxisCop {
    /// Duration `T` (s).
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// `int_0^T u^2 dt` (m^2 s).
    pub fn energy(&self) -> f64 {
        self.energy
    }

    /// The segments of the CoP, in time order.
    pub fn segments(&self) -> &[Segment] {
        self.segments.get(..self.len).unwrap_or(&[])
    }

    /// Dual multipliers `(mu1, mu2)` (m).
    pub fn multipliers(&self) -> [f64; 2] {
        self.mu
    }

    /// How the CoP was obtained.
    pub fn method(&self) -> Method {
        self.method
    }

    /// Dual evaluations spent.
    pub fn evaluations(&self) -> u16 {
        self.evaluations
    }

    /// Mismatch of the reference with the boundary conditions (m): DCM at 0
    /// and convergent component at `T` (both 0 for an exact solution).
    pub fn residual(&self) -> [f64; 2] {
        self.residual
    }

    /// `|residual[0]| + |residual[1]|` (m): how far the CoP misses the
    /// boundary conditions.
    pub fn residual_norm(&self) -> f64 {
        self.residual[0].abs() + self.residual[1].abs()
    }

    fn free_value(&self, t: f64) -> f64 {
        let w = self.omega;
        self.mu[0] * libm::exp(-w * t) + self.mu[1] * libm::exp(-w * (self.duration - t))
    }

    /// CoP at time `t` (s), clamped to `[0, T]` (m).
    pub fn cop(&self, t: f64) -> f64 {
        let t = if t.is_nan() {
            0.0
        } else {
            t.clamp(0.0, self.duration)
        };
        let seg = self
            .segments()
            .iter()
            .find(|s| t <= s.end)
            .or_else(|| self.segments().last());
        match seg.map(|s| s.kind) {
            Some(SegmentKind::Min) => self.umin,
            Some(SegmentKind::Max) => self.umax,
            Some(SegmentKind::Free) => self.free_value(t).clamp(self.umin, self.umax),
            None => 0.5 * (self.umin + self.umax),
        }
    }

    /// Reference state at `t` (s), clamped to `[0, T]`: the DCM integrated
    /// backward from `T` and the convergent component forward from 0 (both
    /// stable directions), so the state reaches `xf` at `T` exactly.
    pub fn state(&self, t: f64) -> AxisState {
        let w = self.omega;
        let tt = self.duration;
        let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, tt) };
        let mut xi = libm::exp(-w * (tt - t)) * self.xi_end;
        let mut zeta = libm::exp(-w * t) * self.zeta_start;
        for s in self.segments() {
            // Backward DCM: w int_{max(a,t)}^{b} e^{-w (s - t)} u ds.
            let a = s.start.max(t);
            if s.end > a {
                xi += self.backward_piece(s.kind, t, a, s.end);
            }
            // Forward convergent component: w int_a^{min(b,t)} e^{-w (t - s)} u ds.
            let b = s.end.min(t);
            if b > s.start {
                zeta += self.forward_piece(s.kind, t, s.start, b);
            }
        }
        AxisState::from_components(xi, zeta, w)
    }

    fn backward_piece(&self, kind: SegmentKind, t: f64, a: f64, b: f64) -> f64 {
        let w = self.omega;
        let h = b - a;
        match kind {
            SegmentKind::Min | SegmentKind::Max => {
                let c = if kind == SegmentKind::Min {
                    self.umin
                } else {
                    self.umax
                };
                c * libm::exp(-w * (a - t)) * -libm::expm1(-w * h)
            }
            SegmentKind::Free => {
                0.5 * self.mu[0] * libm::exp(-w * (2.0 * a - t)) * -libm::expm1(-2.0 * w * h)
                    + w * self.mu[1] * libm::exp(-w * (self.duration - t)) * h
            }
        }
    }

    fn forward_piece(&self, kind: SegmentKind, t: f64, a: f64, b: f64) -> f64 {
        let w = self.omega;
        let h = b - a;
        match kind {
            SegmentKind::Min | SegmentKind::Max => {
                let c = if kind == SegmentKind::Min {
                    self.umin
                } else {
                    self.umax
                };
                c * libm::exp(-w * (t - b)) * -libm::expm1(-w * h)
            }
            SegmentKind::Free => {
                w * self.mu[0] * libm::exp(-w * t) * h
                    + 0.5
                        * self.mu[1]
                        * libm::exp(-w * (t + self.duration - 2.0 * b))
                        * -libm::expm1(-2.0 * w * h)
            }
        }
    }
}

/// The data of one axis at a fixed duration.
pub(crate) struct AxisProblem<'a> {
    pub initial: &'a AxisState,
    pub terminal: &'a AxisState,
    pub feasibility: &'a AxisFeasibility,
    pub omega: f64,
    pub umin: f64,
    pub umax: f64,
}

impl AxisProblem<'_> {
    /// The minimum-energy CoP at duration `t` (s), warm-started from `mu`
    /// when given.
    pub fn solve(&self, t: f64, warm: Option<[f64; 2]>) -> AxisCop {
        let w = self.omega;
        let (e, m) = super::feasible::decay(w, t);
        let mut out = AxisCop {
            omega: w,
            duration: t,
            decay: e,
            umin: self.umin,
            umax: self.umax,
            xi_end: self.terminal.dcm(w),
            zeta_start: self.initial.zeta(w),
            ..AxisCop::default()
        };
        if !(t > 0.0) || m <= 0.0 {
            return out;
        }
        // Targets of int f u: R1 = (xi0 - E xif)/w, R2 = (zetaf - E zeta0)/w.
        let target = [
            (self.initial.dcm(w) - e * out.xi_end) / w,
            (self.terminal.zeta(w) - e * out.zeta_start) / w,
        ];
        let g = self.feasibility.normalised(e, m);
        let near_boundary = g[2].min(g[3]) < BOUNDARY;
        if near_boundary {
            out.apply_bang_bang(self.feasibility, e, m, target);
            if out.converged(target) {
                out.method = Method::BangBang;
                return out;
            }
        }
        let bang = out;
        out.newton(target, warm);
        if out.method != Method::Newton && near_boundary {
            let better = |a: &AxisCop| a.residual[0].abs() + a.residual[1].abs();
            if better(&bang) < better(&out) {
                out = AxisCop {
                    method: Method::BestEffort,
                    evaluations: out.evaluations,
                    ..bang
                };
            }
        }
        out
    }
}

impl AxisCop {
    fn tolerance(&self, target: [f64; 2]) -> f64 {
        let d = self.umax - self.umin;
        let s = self
            .umin
            .abs()
            .max(self.umax.abs())
            .max(self.omega * (target[0].abs() + target[1].abs()));
        1e-11 * d + 64.0 * f64::EPSILON * s
    }

    fn converged(&self, target: [f64; 2]) -> bool {
        let tol = self.tolerance(target);
        self.residual[0].abs() <= tol && self.residual[1].abs() <= tol
    }

    /// Bang-bang with one switch, matched on the first moment.
    fn apply_bang_bang(&mut self, f: &AxisFeasibility, e: f64, m: f64, target: [f64; 2]) {
        let w = self.omega;
        let (alpha, _) = f.moments(e, m);
        let g = f.normalised(e, m);
        let t = self.duration;
        let (first, second, switch) = if g[2] <= g[3] {
            // u_max then u_min: alpha = 1 - e^{-w s}.
            (
                SegmentKind::Max,
                SegmentKind::Min,
                -libm::log1p(-alpha.clamp(0.0, 1.0)) / w,
            )
        } else {
            // u_min then u_max: alpha = e^{-w s} - E.
            let x = (alpha + e).clamp(f64::MIN_POSITIVE, 1.0);
            (SegmentKind::Min, SegmentKind::Max, -libm::log(x) / w)
        };
        let s = if switch.is_finite() {
            switch.clamp(0.0, t)
        } else {
            t
        };
        self.mu = [0.0, 0.0];
        self.segments = [Segment::default(); MAX_SEGMENTS];
        self.len = 0;
        for (a, b, k) in [(0.0, s, first), (s, t, second)] {
            if b > a {
                if let Some(slot) = self.segments.get_mut(self.len) {
                    *slot = Segment {
                        start: a,
                        end: b,
                        kind: k,
                    };
                    self.len += 1;
                }
            }
        }
        let ev = self.evaluate_segments(target);
        self.energy = ev.energy;
        self.residual = [
            w * (target[0] - ev.moments[0]),
            w * (target[1] - ev.moments[1]),
        ];
    }

    /// Moments and energy of the current segments (any kind).
    fn evaluate_segments(&self, _target: [f64; 2]) -> Evaluation {
        let mut ev = Evaluation {
            segments: self.segments,
            len: self.len,
            ..Evaluation::default()
        };
        accumulate(self, &mut ev);
        ev
    }

    /// Segments of `clamp(mu . f)` over `[0, T]`.
    fn segments_of(&self, mu: [f64; 2]) -> ([Segment; MAX_SEGMENTS], usize) {
        let w = self.omega;
        let t = self.duration;
        let e = self.decay;
        let mut cuts = [0.0; 6];
        let mut n = 0;
        let mut push = |x: f64| {
            if x > 0.0 && x < t {
                if let Some(slot) = cuts.get_mut(n) {
                    *slot = x;
                    n += 1;
                }
            }
        };
        for level in [self.umin, self.umax] {
            // mu1 s + mu2 r = level with s = e^{-w t}, r = e^{-w (T - t)}, s r = E.
            let disc = level * level - 4.0 * mu[0] * mu[1] * e;
            if disc >= 0.0 {
                let sq = libm::sqrt(disc);
                let q = 0.5 * (level + if level >= 0.0 { sq } else { -sq });
                if q != 0.0 {
                    if mu[0] != 0.0 {
                        let s = q / mu[0];
                        if s > 0.0 {
                            push(-libm::log(s) / w);
                        }
                    }
                    if mu[1] != 0.0 {
                        let r = q / mu[1];
                        if r > 0.0 {
                            push(t + libm::log(r) / w);
                        }
                    }
                }
            }
        }
        let cuts = cuts.get_mut(..n).unwrap_or(&mut []);
        cuts.sort_unstable_by(f64::total_cmp);
        let mut segs = [Segment::default(); MAX_SEGMENTS];
        let mut len = 0usize;
        let mut start = 0.0;
        for k in 0..=cuts.len() {
            let end = cuts.get(k).copied().unwrap_or(t);
            if end <= start {
                continue;
            }
            let mid = 0.5 * (start + end);
            let p = mu[0] * libm::exp(-w * mid) + mu[1] * libm::exp(-w * (t - mid));
            let kind = if p >= self.umax {
                SegmentKind::Max
            } else if p <= self.umin {
                SegmentKind::Min
            } else {
                SegmentKind::Free
            };
            match len.checked_sub(1).and_then(|j| segs.get_mut(j)) {
                Some(last) if last.kind == kind => last.end = end,
                _ => {
                    if let Some(slot) = segs.get_mut(len) {
                        *slot = Segment { start, end, kind };
                        len += 1;
                    } else if let Some(last) = segs.last_mut() {
                        last.end = end;
                    }
                }
            }
            start = end;
        }
        (segs, len)
    }

    fn evaluate(&self, mu: [f64; 2], target: [f64; 2]) -> Evaluation {
        let (segments, len) = self.segments_of(mu);
        let probe = AxisCop {
            mu,
            segments,
            len,
            ..*self
        };
        let mut ev = Evaluation {
            segments,
            len,
            ..Evaluation::default()
        };
        accumulate(&probe, &mut ev);
        ev.dual += mu[0] * target[0] + mu[1] * target[1];
        ev
    }

    /// Damped Newton on the dual.
    fn newton(&mut self, target: [f64; 2], warm: Option<[f64; 2]>) {
        let w = self.omega;
        let t = self.duration;
        let full = integrals(w, t, self.decay, 0.0, t);
        let scale = full.i11.max(full.i22).max(f64::MIN_POSITIVE);
        let cold =
            solve2([full.i11, full.i12, full.i22], 1e-12 * scale, target).unwrap_or([0.0, 0.0]);
        let start = match warm {
            Some(m) if m[0].is_finite() && m[1].is_finite() => m,
            _ => cold,
        };
        let mut mu = start;
        let mut ev = self.evaluate(mu, target);
        let mut evaluations = 1usize;
        let mut lambda = if ev.gram[0] + ev.gram[2] > 0.0 {
            0.0
        } else {
            1.0
        };
        let tol = self.tolerance(target);
        let mut method = Method::BestEffort;
        while evaluations < MAX_EVALUATIONS {
            let r = [target[0] - ev.moments[0], target[1] - ev.moments[1]];
            if (w * r[0]).abs() <= tol && (w * r[1]).abs() <= tol {
                method = Method::Newton;
                break;
            }
            let step = solve2(ev.gram, lambda * scale, r);
            let Some(d) = step else {
                lambda = (lambda * 8.0).max(1e-6);
                evaluations += 1;
                continue;
            };
            let cand = [mu[0] + d[0], mu[1] + d[1]];
            let cev = self.evaluate(cand, target);
            evaluations += 1;
            let rn = norm2(target, cev.moments);
            if cev.dual > ev.dual || rn < norm2(target, ev.moments) {
                mu = cand;
                ev = cev;
                lambda = if lambda < 1e-9 { 0.0 } else { lambda * 0.25 };
            } else {
                lambda = (lambda * 8.0).max(1e-6);
            }
        }
        self.mu = mu;
        self.segments = ev.segments;
        self.len = ev.len;
        self.energy = ev.energy;
        self.residual = [
            w * (target[0] - ev.moments[0]),
            w * (target[1] - ev.moments[1]),
        ];
        self.method = method;
        self.evaluations = evaluations.min(u16::MAX as usize) as u16;
    }
}

/// Adds the moments, Gram matrix, dual terms and energy of `cop`'s segments.
fn accumulate(cop: &AxisCop, ev: &mut Evaluation) {
    let (w, t, e) = (cop.omega, cop.duration, cop.decay);
    for s in cop.segments() {
        let i = integrals(w, t, e, s.start, s.end);
        let h = (s.end - s.start).max(0.0);
        match s.kind {
            SegmentKind::Min | SegmentKind::Max => {
                let c = if s.kind == SegmentKind::Min {
                    cop.umin
                } else {
                    cop.umax
                };
                ev.moments[0] += c * i.i1;
                ev.moments[1] += c * i.i2;
                ev.energy += c * c * h;
                ev.dual += 0.5 * c * c * h - c * (cop.mu[0] * i.i1 + cop.mu[1] * i.i2);
            }
            SegmentKind::Free => {
                let [m1, m2] = cop.mu;
                ev.moments[0] += m1 * i.i11 + m2 * i.i12;
                ev.moments[1] += m1 * i.i12 + m2 * i.i22;
                ev.gram[0] += i.i11;
                ev.gram[1] += i.i12;
                ev.gram[2] += i.i22;
                let quad = m1 * m1 * i.i11 + 2.0 * m1 * m2 * i.i12 + m2 * m2 * i.i22;
                ev.energy += quad;
                ev.dual -= 0.5 * quad;
            }
        }
    }
}

fn norm2(target: [f64; 2], moments: [f64; 2]) -> f64 {
    let (a, b) = (target[0] - moments[0], target[1] - moments[1]);
    a * a + b * b
}

/// Solves `([g0 g1; g1 g2] + damping I) x = r`; `None` if singular.
fn solve2(g: [f64; 3], damping: f64, r: [f64; 2]) -> Option<[f64; 2]> {
    let (a, b, c) = (g[0] + damping, g[1], g[2] + damping);
    let det = a * c - b * b;
    let x = [(c * r[0] - b * r[1]) / det, (a * r[1] - b * r[0]) / det];
    (det.abs() > 0.0 && x[0].is_finite() && x[1].is_finite()).then_some(x)
}
