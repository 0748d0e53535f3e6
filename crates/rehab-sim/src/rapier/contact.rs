//! Measured foot contact from rapier's solver contacts: normal force
//! `F = sum_i p_i / dt` (N) from the normal impulses `p_i` (N s, summed over
//! the substeps) and centre of pressure `CoP = sum_i p_i x_i / sum_i p_i`
//! (m, world frame), `x_i` the midpoint of the two bodies' contact points.

use rapier3d_f64::prelude::{ColliderHandle, PhysicsWorld};

use super::convert::vec_from_glam;

/// Contact of one foot with the ground.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootContact {
    /// Any solver contact carries a positive normal impulse.
    pub in_contact: bool,
    /// Normal force (N), >= 0.
    pub normal_force_n: f64,
    /// Centre of pressure (m, world frame); the foot box's bottom centre
    /// when not in contact.
    pub cop_world_m: [f64; 3],
    /// Number of active solver contact points (a box foot has at most 4).
    pub contact_points: usize,
}

/// Measures the contact between `foot` and `ground` after a step of
/// duration `dt_s`; `fallback_cop` is reported when there is no contact.
pub(crate) fn measure_foot(
    world: &PhysicsWorld,
    foot: ColliderHandle,
    ground: ColliderHandle,
    dt_s: f64,
    fallback_cop: [f64; 3],
) -> FootContact {
    let mut impulse_sum = 0.0;
    let mut weighted = nalgebra::Vector3::zeros();
    let mut points = 0usize;
    if let Some(pair) = world.narrow_phase.contact_pair(foot, ground) {
        for manifold in pair.solver_manifolds() {
            for sc in &manifold.data.solver_contacts {
                let Ok(index) = usize::try_from(sc.contact_indices()[0]) else {
                    continue;
                };
                let Some(point) = manifold.points.get(index) else {
                    continue;
                };
                let impulse = point.data.impulse;
                if !(impulse.is_finite() && impulse > 0.0) {
                    continue;
                }
                let (p1, p2) = manifold.data.solver_contact_world_points(sc, &world.bodies);
                let mid = vec_from_glam((p1 + p2) * 0.5);
                impulse_sum += impulse;
                weighted += mid * impulse;
                points += 1;
            }
        }
    }
    if impulse_sum > 0.0 && dt_s > 0.0 {
        let cop = weighted / impulse_sum;
        FootContact {
            in_contact: true,
            normal_force_n: impulse_sum / dt_s,
            cop_world_m: [cop.x, cop.y, cop.z],
            contact_points: points,
        }
    } else {
        FootContact {
            in_contact: false,
            normal_force_n: 0.0,
            cop_world_m: fallback_cop,
            contact_points: 0,
        }
    }
}

/// Combined CoP of both feet (m, world frame), force-weighted; `None`
/// without contact.
pub fn combined_cop(feet: &[FootContact; 2]) -> Option<[f64; 3]> {
    let total: f64 = feet.iter().map(|f| f.normal_force_n).sum();
    if total <= 0.0 {
        return None;
    }
    let mut c = [0.0; 3];
    for f in feet {
        for (ci, pi) in c.iter_mut().zip(f.cop_world_m.iter()) {
            *ci += pi * f.normal_force_n / total;
        }
    }
    Some(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combined_cop_is_force_weighted() {
        let a = FootContact {
            in_contact: true,
            normal_force_n: 300.0,
            cop_world_m: [0.0, 0.1, 0.0],
            contact_points: 4,
        };
        let b = FootContact {
            normal_force_n: 100.0,
            cop_world_m: [0.4, -0.1, 0.0],
            ..a
        };
        let c = combined_cop(&[a, b]).unwrap();
        assert!((c[0] - 0.1).abs() < 1e-15 && (c[1] - 0.05).abs() < 1e-15);
        let none = FootContact {
            in_contact: false,
            normal_force_n: 0.0,
            ..a
        };
        assert!(combined_cop(&[none, none]).is_none());
    }
}
