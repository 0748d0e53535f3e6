//! Foot damping control of the support sole in single support (after
//! Caron et al. 2019, HRP-4 stair climbing); units m, rad, s.
//!
//! The stack of tasks places the CoP only through the whole body (the CoM
//! admittance); the measured CoP then lags `u_d` by centimetres when the
//! DCM needs it fast. Here the support ankle's two joint targets (flexion
//! and inversion) get an offset `dq` that turns the sole's target about
//! the world `x` and `y` axes, so that the ankle PD presses the edge the
//! CoP must move to:
//!
//! ```text
//! w   = k (-(u_d - u)_y, (u_d - u)_x)           (rad/s, world roll and pitch)
//! dq' = M^-1 w - dq / T_leak,   |dq_j| <= dq_max
//! ```
//!
//! with `u_d` clamped into the support sole less a margin, `u` the sole's
//! measured CoP and `M` the `x`, `y` components of the two ankle axes in
//! the world. Only the output targets move: the reference model keeps its
//! flat sole.
//!
//! In double support (`double_support_gain_rad_per_m_s`, our addition; off
//! by default) the same law runs on each loaded sole, one [`FootDamping`]
//! per sole, with `u_d` split between them: the weight shared by where
//! `u_d` lies between the sole centres, both soles' CoPs moved by the same
//! offset so that the combined CoP is `u_d`, each clamped into its sole.
//! The sole rising on its toe (the toe-off) is turned about the roll axis
//! only (`u_x := u_x` measured): its CoP stays on the toe edge. On the
//! rapier plant it removes the lateral DCM error each double support left
//! (1.4-2.0 cm at every lift-off) and a weak patient walks its changes of
//! pace under sensor noise; it costs the nominal walk landing precision
//! (feet up to 1.3 cm from their footsteps) and a brush of each swing sole
//! on the ground early in its swing (docs/controller.md, "The double
//! support's soles").
//!
//! | gain | default | effect |
//! |---|---|---|
//! | `gain_rad_per_m_s` | 0 here, 30 in `WalkGains` | the single support's `k`. |
//! | `double_support_gain_rad_per_m_s` | 0 | the double support's `k`. 5 (measured best of 2, 3, 5, 7, 10): weak patients under noise 45 of 48 walks stand, against 27 of 48 off; 10, fewer (38 of 48). On both axes of the toe sole too (measured at 15 and 20), the toe-off is undone, every swing sole drags and nearly every patient falls. |
//! | `leak_s`, `limit_rad`, `margin_m`, `min_force_n` | 0.3 s, 0.05 rad, 5 mm, 100 N | shared by both. |
//! | `lift_off_leak_s` | 0.3 s | `T_leak` of the double support's offsets on the support sole once the single support starts (the lifted sole's leak at `leak_s`). With the double support's damping at 5 it sets where the feet land: the offsets lean the robot forward through the next swing, and the feet land ahead of their footsteps (up to 3.7 cm at 1 s, 2.0 cm at 0.3 s, 1.5 cm at 0.2 s, 0.65 cm at 0.15 s, and at 0.1 s 1.5 cm behind and a fall). The same lean walks the weak patients: 0.15 s stands 24 of their 48 noisy walks, 0.2 s 42, 0.5 s 44 (docs/controller.md, "The double support's offsets after the lift-off"). |

use crate::kinematics::{Kinematics, Side, LEG_JOINTS};

/// Gains of [`FootDamping`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "settings",
    derive(serde::Serialize, serde::Deserialize, schemars::JsonSchema),
    serde(deny_unknown_fields)
)]
pub struct FootDampingGains {
    /// `k` (rad/s per m of CoP error) of the support sole in single
    /// support; 0: off.
    pub gain_rad_per_m_s: f64,
    /// `k` of both soles in double support, each towards its share of
    /// `u_d` (the sole on its toe about the roll axis only); 0: off.
    pub double_support_gain_rad_per_m_s: f64,
    /// `T_leak` (s): how fast the offset returns to zero.
    pub leak_s: f64,
    /// `T_leak` (s) of the double support's offsets on the support sole in
    /// single support (the lifted sole's leak at `leak_s`).
    pub lift_off_leak_s: f64,
    /// `dq_max` (rad).
    pub limit_rad: f64,
    /// Margin kept from the sole's edges by the clamped `u_d` (m).
    pub margin_m: f64,
    /// Normal force below which the sole's CoP is not used (N).
    pub min_force_n: f64,
}

impl Default for FootDampingGains {
    fn default() -> Self {
        Self {
            gain_rad_per_m_s: 0.0,
            double_support_gain_rad_per_m_s: 0.0,
            leak_s: 0.3,
            lift_off_leak_s: 0.3,
            limit_rad: 0.05,
            margin_m: 0.005,
            min_force_n: 100.0,
        }
    }
}

/// The ankle offsets of the last support sole.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FootDamping {
    /// `dq` of (flexion, inversion).
    offset_rad: [f64; 2],
    /// The leg they belong to (the last [`FootDamping::update`]'s).
    side: Option<Side>,
}

/// Index of the ankle flexion within a leg; the inversion follows it.
const ANKLE_FLEXION: usize = 4;

impl FootDamping {
    /// The current offsets (flexion, inversion), rad.
    pub fn offset_rad(&self) -> [f64; 2] {
        self.offset_rad
    }

    /// Leaks the offsets towards zero over `dt_s`.
    pub fn relax(&mut self, g: &FootDampingGains, dt_s: f64) {
        let decay = if g.leak_s > 0.0 {
            (1.0 - dt_s / g.leak_s).clamp(0.0, 1.0)
        } else {
            0.0
        };
        for o in self.offset_rad.iter_mut() {
            *o *= decay;
        }
    }

    /// One tick on the `support` sole: `desired` (world, already clamped
    /// into the sole) and `measured` CoP (m), the kinematics `kin` for the
    /// ankle axes. A singular axis pair or a non-finite input leaves the
    /// offsets leaking only.
    pub fn update(
        &mut self,
        g: &FootDampingGains,
        kin: &Kinematics,
        support: Side,
        desired: [f64; 2],
        measured: [f64; 2],
        dt_s: f64,
    ) {
        self.relax(g, dt_s);
        if self.side != Some(support) {
            // A new support sole starts from zero: the last sole's offsets
            // belong to the other ankle.
            self.offset_rad = [0.0; 2];
            self.side = Some(support);
        }
        let o = support.index() * LEG_JOINTS + ANKLE_FLEXION;
        let (Some(a), Some(b)) = (kin.joint_axis(o), kin.joint_axis(o + 1)) else {
            return;
        };
        let e = [desired[0] - measured[0], desired[1] - measured[1]];
        if !(e[0].is_finite() && e[1].is_finite()) {
            return;
        }
        let w = [-g.gain_rad_per_m_s * e[1], g.gain_rad_per_m_s * e[0]];
        let det = a.x * b.y - a.y * b.x;
        if !(det.abs() > 1e-3) {
            return;
        }
        let rate = [
            (w[0] * b.y - w[1] * b.x) / det,
            (a.x * w[1] - a.y * w[0]) / det,
        ];
        for (o, r) in self.offset_rad.iter_mut().zip(rate) {
            *o = (*o + r * dt_s).clamp(-g.limit_rad, g.limit_rad);
        }
    }

    /// Adds the offsets to their leg's ankle targets (nothing before the
    /// first update).
    pub fn apply(&self, q: &mut [f64]) {
        let Some(side) = self.side else {
            return;
        };
        let o = side.index() * LEG_JOINTS + ANKLE_FLEXION;
        for (k, d) in self.offset_rad.iter().enumerate() {
            if let Some(v) = q.get_mut(o + k) {
                *v += d;
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::kinematics::fixture::model;
    use nalgebra::{Isometry3, Vector3};

    fn kin() -> Kinematics {
        let m = model();
        let q = m.standing_posture(0.01, 0.04).unwrap();
        m.forward(&Isometry3::identity(), &q).unwrap()
    }

    /// The world rotation the ankle offsets turn the sole's target by.
    fn turn(k: &Kinematics, side: Side, d: &FootDamping) -> Vector3<f64> {
        let o = side.index() * LEG_JOINTS + ANKLE_FLEXION;
        let [a, b] = [k.joint_axis(o).unwrap(), k.joint_axis(o + 1).unwrap()];
        a * d.offset_rad()[0] + b * d.offset_rad()[1]
    }

    fn on(g: FootDampingGains) -> FootDampingGains {
        FootDampingGains {
            gain_rad_per_m_s: 30.0,
            ..g
        }
    }

    #[test]
    fn the_sole_target_turns_to_press_the_edge_the_cop_must_reach() {
        let k = kin();
        let g = on(FootDampingGains::default());
        for side in [Side::Left, Side::Right] {
            // The CoP must move 1 cm to the left: press the left edge down
            // (a negative roll of the target).
            let mut d = FootDamping::default();
            d.update(&g, &k, side, [0.0, 0.01], [0.0, 0.0], 1e-3);
            let w = turn(&k, side, &d);
            assert!(w.x < 0.0 && w.y.abs() < 1e-9, "{side:?}: {w:?}");
            assert!((w.x + 30.0 * 0.01 * 1e-3).abs() < 1e-9, "{w:?}");
            // Forwards: toe down (a positive pitch).
            let mut d = FootDamping::default();
            d.update(&g, &k, side, [0.01, 0.0], [0.0, 0.0], 1e-3);
            let w = turn(&k, side, &d);
            assert!(w.y > 0.0 && w.x.abs() < 1e-9, "{side:?}: {w:?}");
        }
    }

    #[test]
    fn the_offsets_stay_bounded_and_leak_away() {
        let k = kin();
        let g = on(FootDampingGains::default());
        let mut d = FootDamping::default();
        for _ in 0..5000 {
            d.update(&g, &k, Side::Left, [0.05, 0.03], [0.0, 0.0], 1e-3);
        }
        assert!(d.offset_rad().iter().all(|o| o.abs() <= g.limit_rad));
        assert!(d.offset_rad().iter().any(|o| o.abs() > 0.5 * g.limit_rad));
        let before = d.offset_rad();
        for _ in 0..1000 {
            d.relax(&g, 1e-3);
        }
        // 1 s at a 0.3 s leak: under 4 % is left.
        for (a, b) in d.offset_rad().iter().zip(before) {
            assert!(a.abs() < 0.04 * b.abs() + 1e-12, "{a} from {b}");
        }
    }

    #[test]
    fn a_new_support_sole_starts_from_zero() {
        let k = kin();
        let g = on(FootDampingGains::default());
        let mut d = FootDamping::default();
        for _ in 0..100 {
            d.update(&g, &k, Side::Left, [0.0, 0.01], [0.0, 0.0], 1e-3);
        }
        assert!(d.offset_rad().iter().any(|o| o.abs() > 1e-4));
        // One tick on the right sole with no CoP error: nothing carried over.
        d.update(&g, &k, Side::Right, [0.0, 0.0], [0.0, 0.0], 1e-3);
        assert_eq!(d.offset_rad(), [0.0; 2]);
        let mut q = [0.0; 12];
        d.apply(&mut q);
        assert_eq!(q, [0.0; 12]);
    }

    #[test]
    fn a_missing_cop_only_leaks() {
        let k = kin();
        let g = on(FootDampingGains::default());
        let mut d = FootDamping::default();
        d.update(&g, &k, Side::Right, [0.0, 0.01], [0.0, 0.0], 1e-3);
        let before = d.offset_rad();
        d.update(&g, &k, Side::Right, [0.0, 0.01], [f64::NAN; 2], 1e-3);
        let decay = 1.0 - 1e-3 / g.leak_s;
        for (a, b) in d.offset_rad().iter().zip(before) {
            assert!((a - b * decay).abs() < 1e-15);
        }
        let mut q = [0.0; 12];
        FootDamping::default().apply(&mut q);
        assert_eq!(q, [0.0; 12]);
        d.apply(&mut q);
        assert_eq!(&q[..10], &[0.0; 10]);
        assert_eq!([q[10], q[11]], d.offset_rad());
    }
}
