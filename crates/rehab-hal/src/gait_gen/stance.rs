//! The staggered stance a full-body walk starts and ends in: the nominal
//! gait's double-support sample whose CoM is nearest the middle of the two
//! feet's CoP cost origins, mirrored so that the left foot is behind and
//! the right one a step length ahead, in the frame of
//! [`rehab_core::gait::WalkSchedule::staggered`] (sole origin of the rear
//! left foot at `x = 0`; the gait's own frame has the rear foot's cost
//! origin there). Units: m, rad.

use rehab_core::kinematics::{mirror_configuration, JOINT_COUNT};

use super::{GaitPhase, NominalGait};

/// Joints and pelvis placement of the staggered stance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaggeredStance {
    /// Joint angles (rad), model order.
    pub q_rad: [f64; JOINT_COUNT],
    /// Pelvis frame origin `(x, y)` (m, schedule frame).
    pub pelvis_xy_m: [f64; 2],
    /// Pelvis pitch (rad, positive leans forward).
    pub pelvis_pitch_rad: f64,
}

impl NominalGait {
    /// The staggered stance (see the module docs); `None` for a gait
    /// without double-support samples.
    pub fn staggered_stance(&self) -> Option<StaggeredStance> {
        let middle = 0.5 * self.params.step_length_m;
        let sample = self
            .samples
            .iter()
            .filter(|s| s.phase == GaitPhase::Double)
            .min_by(|a, b| {
                (a.com_m[0] - middle)
                    .abs()
                    .total_cmp(&(b.com_m[0] - middle).abs())
            })?;
        Some(StaggeredStance {
            q_rad: mirror_configuration(&sample.q),
            pelvis_xy_m: [
                sample.pelvis_m[0] + self.params.cop_origin_x_m,
                -sample.pelvis_m[1],
            ],
            pelvis_pitch_rad: self.shape.pelvis_pitch_rad,
        })
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
    use rehab_core::kinematics::Side;

    use super::*;

    #[test]
    fn the_stance_has_the_left_foot_behind_flat_on_the_ground() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets");
        let gait = NominalGait::read_csv(std::path::Path::new(&format!("{dir}/gait/nominal.csv")))
            .unwrap();
        let model = crate::load_model_file(format!("{dir}/atalante.urdf")).unwrap();
        let s = gait.staggered_stance().unwrap();
        let pitch = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), s.pelvis_pitch_rad);
        // The height the gait put the pelvis at.
        let z = gait
            .samples
            .iter()
            .filter(|g| g.phase == GaitPhase::Double)
            .map(|g| g.pelvis_m[2])
            .fold(f64::NAN, f64::max);
        let pelvis = Isometry3::from_parts(
            Translation3::new(s.pelvis_xy_m[0], s.pelvis_xy_m[1], z),
            pitch,
        );
        let kin = model.forward(&pelvis, &s.q_rad).unwrap();
        let (l, r) = (kin.foot_pose(Side::Left), kin.foot_pose(Side::Right));
        let step = gait.params.step_length_m;
        assert!(
            l.translation.x.abs() < 0.01,
            "rear left sole at x = {}",
            l.translation.x
        );
        assert!(
            (r.translation.x - step).abs() < 0.01,
            "front right sole at {}",
            r.translation.x
        );
        assert!(l.translation.y > 0.05 && r.translation.y < -0.05);
        for sole in [l, r] {
            let up = sole.rotation * Vector3::z();
            assert!(up.z > 0.9999, "sole tilted: {up:?}");
        }
        // The CoM stands between the feet's cost origins.
        let c = kin.com();
        let o = gait.params.cop_origin_x_m;
        assert!((c.x - (0.5 * step + o)).abs() < 0.01, "CoM x {}", c.x);
        assert!(c.y.abs() < 0.01, "CoM y {}", c.y);
    }
}
