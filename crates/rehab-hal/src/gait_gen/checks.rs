//! Checks of a nominal gait against the model, measured from the samples
//! alone (so a gait read back from CSV is checked the same way):
//!
//! - joint limits, with the smallest margin `min(q - q_min, q_max - q)` (rad);
//! - the swing leg's joint-space speed `||T_sw'||` over the single support
//!   (rad/s), and [`rehab_core::path::Path`] accepting it (seed II-B.1: the
//!   arc length `s(t)` must be invertible);
//! - the CoP inside the support polygon (the real, yawed footprints; their
//!   convex hull in double support), both the cycle's CoP and the CoP of the
//!   generated CoM through the LIP (Eq. 6), `u = c - c'' / omega^2`, with
//!   `c''` by central differences;
//! - forward kinematics of `(pelvis, q)` reproducing the CoM and the feet
//!   (the IK residuals), contact feet flat and on the ground;
//! - left/right mirror: the last sample (touchdown) is the first one
//!   mirrored and shifted by one step length, values and velocities (all
//!   but the CoP, which jumps at the switch from single to double support).

use std::fmt;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rehab_core::kinematics::{mirror_configuration, Model, Side, JOINT_COUNT, JOINT_NAMES};
use rehab_core::lip::omega_from_height;
use rehab_core::path::{Path, PathError};

use super::{GaitPhase, GaitSample, NominalGait};

/// Capacity of the path the swing check builds (samples); a longer swing
/// is decimated to fit.
pub const PATH_CHECK_CAPACITY: usize = 2048;

/// What the checks demand.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CheckThresholds {
    /// Smallest distance of any joint to its limits (rad).
    pub limit_margin_rad: f64,
    /// Smallest swing-leg joint speed over the single support (rad/s).
    pub min_swing_speed_rad_s: f64,
    /// Smallest distance of the CoP inside the support polygon (m).
    pub cop_margin_m: f64,
    /// Largest CoM and foot position errors of the forward kinematics (m).
    pub position_tolerance_m: f64,
    /// Largest orientation error of a foot (rad).
    pub orientation_tolerance_rad: f64,
    /// Largest mirror mismatch of positions (m) and angles (rad).
    pub mirror_tolerance: f64,
    /// Largest mirror mismatch of velocities (m/s, rad/s).
    pub mirror_velocity_tolerance: f64,
}

impl Default for CheckThresholds {
    fn default() -> Self {
        Self {
            limit_margin_rad: 0.02,
            min_swing_speed_rad_s: 0.01,
            cop_margin_m: 0.0,
            position_tolerance_m: 1e-8,
            orientation_tolerance_rad: 1e-8,
            mirror_tolerance: 1e-6,
            mirror_velocity_tolerance: 2e-3,
        }
    }
}

/// The measured figures of a gait.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaitReport {
    /// Smallest joint-limit margin (rad) and the joint where it occurs.
    pub min_limit_margin_rad: f64,
    /// Index of that joint (see [`JOINT_NAMES`]).
    pub min_limit_margin_joint: usize,
    /// Smallest swing-leg joint speed between samples (rad/s).
    pub min_swing_speed_rad_s: f64,
    /// Swing path length `L_max` (rad).
    pub swing_path_length_rad: f64,
    /// Smallest distance of the cycle's CoP inside the footprints (m).
    pub min_cop_margin_m: f64,
    /// Smallest distance of the CoP of the generated CoM inside (m).
    pub min_com_cop_margin_m: f64,
    /// Largest gap between the CoP of the generated CoM and the cycle's (m),
    /// away from the phase switches where the CoP jumps.
    pub max_cop_mismatch_m: f64,
    /// Largest CoM error of forward kinematics vs the CoM column, and of the
    /// CoM height vs the LIP height (m).
    pub max_com_error_m: f64,
    /// Largest foot position error of forward kinematics vs the foot
    /// columns (m): the IK position residual.
    pub max_foot_position_error_m: f64,
    /// Largest angle between a sole (forward kinematics) and its flat,
    /// model-yawed orientation, over every sample and both feet (rad): the
    /// IK orientation residual.
    pub max_foot_orientation_error_rad: f64,
    /// Largest height of a contact foot above the ground (m, absolute).
    pub max_contact_height_m: f64,
    /// Lowest height of the swing foot (m); 0 at lift-off and touchdown.
    pub min_swing_height_m: f64,
    /// Highest height of the swing foot (m).
    pub max_swing_height_m: f64,
    /// Largest mismatch of the touchdown sample with the mirrored first
    /// sample (m and rad).
    pub max_mirror_error: f64,
    /// Largest mismatch of the velocities there (m/s and rad/s).
    pub max_mirror_velocity_error: f64,
}

/// Why a gait fails its checks.
#[derive(Clone, Debug, PartialEq)]
pub enum CheckFailure {
    /// Fewer than 3 samples, or no single support: nothing to check.
    TooShort,
    /// Forward kinematics refused a sample (its index).
    Kinematics(usize),
    /// [`Path`] rejects the swing leg's trajectory.
    SwingPath(PathError),
    /// A measured figure is beyond its threshold.
    Threshold {
        /// Which figure (a [`GaitReport`] field name).
        figure: &'static str,
        /// Its value.
        value: f64,
        /// The threshold.
        limit: f64,
    },
}

impl fmt::Display for CheckFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooShort => write!(f, "the gait has too few samples or no single support"),
            Self::Kinematics(k) => write!(f, "sample {k}: forward kinematics failed"),
            Self::SwingPath(e) => write!(f, "swing path: {e}"),
            Self::Threshold {
                figure,
                value,
                limit,
            } => write!(f, "{figure} = {value:e} is beyond its limit {limit:e}"),
        }
    }
}

impl std::error::Error for CheckFailure {}

impl GaitReport {
    /// Every figure within `th`, or the first that is not.
    pub fn verify(&self, th: &CheckThresholds) -> Result<(), CheckFailure> {
        let at_least = [
            (
                "min_limit_margin_rad",
                self.min_limit_margin_rad,
                th.limit_margin_rad,
            ),
            (
                "min_swing_speed_rad_s",
                self.min_swing_speed_rad_s,
                th.min_swing_speed_rad_s,
            ),
            ("min_cop_margin_m", self.min_cop_margin_m, th.cop_margin_m),
            (
                "min_com_cop_margin_m",
                self.min_com_cop_margin_m,
                th.cop_margin_m,
            ),
            (
                "min_swing_height_m",
                self.min_swing_height_m,
                -th.position_tolerance_m,
            ),
        ];
        let at_most = [
            (
                "max_com_error_m",
                self.max_com_error_m,
                th.position_tolerance_m,
            ),
            (
                "max_foot_position_error_m",
                self.max_foot_position_error_m,
                th.position_tolerance_m,
            ),
            (
                "max_foot_orientation_error_rad",
                self.max_foot_orientation_error_rad,
                th.orientation_tolerance_rad,
            ),
            (
                "max_contact_height_m",
                self.max_contact_height_m,
                th.position_tolerance_m,
            ),
            (
                "max_mirror_error",
                self.max_mirror_error,
                th.mirror_tolerance,
            ),
            (
                "max_mirror_velocity_error",
                self.max_mirror_velocity_error,
                th.mirror_velocity_tolerance,
            ),
        ];
        for (figure, value, limit) in at_least {
            // `!(>=)` also rejects NaN.
            if !(value >= limit) {
                return Err(CheckFailure::Threshold {
                    figure,
                    value,
                    limit,
                });
            }
        }
        for (figure, value, limit) in at_most {
            if !(value <= limit) {
                return Err(CheckFailure::Threshold {
                    figure,
                    value,
                    limit,
                });
            }
        }
        Ok(())
    }

    /// A human-readable summary, one figure a line.
    pub fn summary(&self) -> String {
        format!(
            "joint-limit margin   {:.4} rad ({:.2} deg) at {}\n\
             swing speed min      {:.4} rad/s (path length {:.4} rad)\n\
             CoP margin           {:.2} mm (cycle CoP), {:.2} mm (CoP of the generated CoM)\n\
             CoP mismatch         {:.3} mm\n\
             CoM error            {:.2e} m\n\
             IK residual          {:.2e} m, {:.2e} rad\n\
             contact height       {:.2e} m\n\
             swing height         {:.4} .. {:.4} m\n\
             mirror mismatch      {:.2e} (m, rad), {:.2e} (m/s, rad/s)",
            self.min_limit_margin_rad,
            self.min_limit_margin_rad.to_degrees(),
            JOINT_NAMES
                .get(self.min_limit_margin_joint)
                .copied()
                .unwrap_or("?"),
            self.min_swing_speed_rad_s,
            self.swing_path_length_rad,
            1e3 * self.min_cop_margin_m,
            1e3 * self.min_com_cop_margin_m,
            1e3 * self.max_cop_mismatch_m,
            self.max_com_error_m,
            self.max_foot_position_error_m,
            self.max_foot_orientation_error_rad,
            self.max_contact_height_m,
            self.min_swing_height_m,
            self.max_swing_height_m,
            self.max_mirror_error,
            self.max_mirror_velocity_error,
        )
    }
}

/// Corners of a foot's support rectangle on the ground (m, world), from
/// the sole position and yaw.
fn footprint(
    gait: &NominalGait,
    side: Side,
    sole: &[f64; 3],
    rot: &UnitQuaternion<f64>,
) -> [[f64; 2]; 4] {
    let r = gait.params.foot;
    let flip = if side == Side::Left { 1.0 } else { -1.0 };
    let local = [
        [r.min[0], r.min[1]],
        [r.max[0], r.min[1]],
        [r.max[0], r.max[1]],
        [r.min[0], r.max[1]],
    ];
    local.map(|[x, y]| {
        let w = rot * Vector3::new(x, flip * y, 0.0);
        [sole[0] + w.x, sole[1] + w.y]
    })
}

fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// Convex hull, counter-clockwise (Andrew's monotone chain).
fn convex_hull(points: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut p = points.to_vec();
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let mut hull: Vec<[f64; 2]> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        for &q in &p {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
        if pass == 0 {
            p.reverse();
        }
    }
    hull
}

/// Signed distance of `u` inside a counter-clockwise convex polygon (m):
/// positive inside, negative outside (the worst edge).
fn inside_margin(polygon: &[[f64; 2]], u: [f64; 2]) -> f64 {
    let n = polygon.len();
    (0..n)
        .map(|i| {
            let (a, b) = (polygon[i], polygon[(i + 1) % n]);
            let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
            if len > 0.0 {
                cross(a, b, u) / len
            } else {
                f64::INFINITY
            }
        })
        .fold(f64::INFINITY, f64::min)
}

/// Whether the right foot is on the ground at sample `k`.
fn right_in_contact(samples: &[GaitSample], k: usize) -> bool {
    let first_single = samples.iter().position(|s| s.phase == GaitPhase::Single);
    match samples.get(k).map(|s| s.phase) {
        Some(GaitPhase::Double) => true,
        _ => Some(k) == first_single || k + 1 == samples.len(),
    }
}

/// Mirror of a point across the sagittal plane, shifted one step forward.
fn mirror_point(p: &[f64], step: f64) -> Vec<f64> {
    p.iter()
        .enumerate()
        .map(|(i, v)| match i {
            0 => v + step,
            1 => -v,
            _ => *v,
        })
        .collect()
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Everything a sample is compared on in the mirror check (q, pelvis, CoM,
/// CoP, feet), mirrored into the next step when `mirror` is set.
fn mirror_vector(s: &GaitSample, step: f64, mirror: bool) -> Vec<f64> {
    let mut v = Vec::with_capacity(JOINT_COUNT + 14);
    if mirror {
        v.extend(mirror_configuration(&s.q));
        v.extend(mirror_point(&s.pelvis_m, step));
        v.extend(mirror_point(&s.com_m, step));
        v.extend(mirror_point(&s.cop_m, step));
        v.extend(mirror_point(&s.feet_m[1], step));
        v.extend(mirror_point(&s.feet_m[0], step));
    } else {
        v.extend(s.q);
        v.extend(s.pelvis_m);
        v.extend(s.com_m);
        v.extend(s.cop_m);
        v.extend(s.feet_m[0]);
        v.extend(s.feet_m[1]);
    }
    v
}

/// Measures every figure of [`GaitReport`] on `gait` for `model`.
pub fn check_gait(gait: &NominalGait, model: &Model) -> Result<GaitReport, CheckFailure> {
    let samples = &gait.samples;
    let n = samples.len();
    let dt = gait.dt_s();
    let swing = gait.swing_leg();
    if n < 3 || swing.len() < 3 || !(dt > 0.0) {
        return Err(CheckFailure::TooShort);
    }
    let flat = {
        let kin = model
            .forward(&Isometry3::identity(), &[0.0; JOINT_COUNT])
            .map_err(|_| CheckFailure::Kinematics(0))?;
        [
            kin.foot_pose(Side::Left).rotation,
            kin.foot_pose(Side::Right).rotation,
        ]
    };
    let pitch = UnitQuaternion::from_euler_angles(0.0, gait.shape.pelvis_pitch_rad, 0.0);
    let (lo, hi) = model.limits_rad();
    let mut r = GaitReport {
        min_limit_margin_rad: f64::INFINITY,
        min_limit_margin_joint: 0,
        min_swing_speed_rad_s: f64::INFINITY,
        swing_path_length_rad: 0.0,
        min_cop_margin_m: f64::INFINITY,
        min_com_cop_margin_m: f64::INFINITY,
        max_cop_mismatch_m: 0.0,
        max_com_error_m: 0.0,
        max_foot_position_error_m: 0.0,
        max_foot_orientation_error_rad: 0.0,
        max_contact_height_m: 0.0,
        min_swing_height_m: f64::INFINITY,
        max_swing_height_m: f64::NEG_INFINITY,
        max_mirror_error: 0.0,
        max_mirror_velocity_error: 0.0,
    };
    let switch = samples
        .iter()
        .position(|s| s.phase == GaitPhase::Single)
        .ok_or(CheckFailure::TooShort)?;
    let mut polygons = Vec::with_capacity(n);
    for (k, s) in samples.iter().enumerate() {
        for j in 0..JOINT_COUNT {
            let m = (s.q[j] - lo[j]).min(hi[j] - s.q[j]);
            if m < r.min_limit_margin_rad {
                r.min_limit_margin_rad = m;
                r.min_limit_margin_joint = j;
            }
        }
        let pelvis = Isometry3::from_parts(
            Translation3::new(s.pelvis_m[0], s.pelvis_m[1], s.pelvis_m[2]),
            pitch,
        );
        let kin = model
            .forward(&pelvis, &s.q)
            .map_err(|_| CheckFailure::Kinematics(k))?;
        let c = kin.com();
        let com_err = max_abs_diff(&[c.x, c.y, c.z], &s.com_m)
            .max((s.com_m[2] - gait.params.com_height_m).abs());
        r.max_com_error_m = r.max_com_error_m.max(com_err);
        let right_contact = right_in_contact(samples, k);
        for side in [Side::Left, Side::Right] {
            let i = side.index();
            let pose = kin.foot_pose(side);
            let p = pose.translation.vector;
            r.max_foot_position_error_m = r
                .max_foot_position_error_m
                .max(max_abs_diff(&[p.x, p.y, p.z], &s.feet_m[i]));
            r.max_foot_orientation_error_rad = r
                .max_foot_orientation_error_rad
                .max(pose.rotation.angle_to(&flat[i]));
            if side == Side::Left || right_contact {
                r.max_contact_height_m = r.max_contact_height_m.max(p.z.abs());
            }
        }
        if s.phase == GaitPhase::Single {
            r.min_swing_height_m = r.min_swing_height_m.min(s.feet_m[1][2]);
            r.max_swing_height_m = r.max_swing_height_m.max(s.feet_m[1][2]);
        }
        // The support polygon: the left foot, plus the right one in contact.
        let mut corners = footprint(gait, Side::Left, &s.feet_m[0], &flat[0]).to_vec();
        if s.phase == GaitPhase::Double || k == switch {
            corners.extend(footprint(gait, Side::Right, &s.feet_m[1], &flat[1]));
        }
        let hull = convex_hull(&corners);
        r.min_cop_margin_m = r.min_cop_margin_m.min(inside_margin(&hull, s.cop_m));
        polygons.push(hull);
    }
    // CoP of the generated CoM (Eq. 6), central differences inside.
    let omega2 = omega_from_height(gait.params.com_height_m).powi(2);
    for k in 1..n - 1 {
        let (a, b, c) = (&samples[k - 1], &samples[k], &samples[k + 1]);
        let u: [f64; 2] = core::array::from_fn(|i| {
            let acc = (a.com_m[i] - 2.0 * b.com_m[i] + c.com_m[i]) / (dt * dt);
            b.com_m[i] - acc / omega2
        });
        r.min_com_cop_margin_m = r.min_com_cop_margin_m.min(inside_margin(&polygons[k], u));
        if k != switch {
            r.max_cop_mismatch_m = r.max_cop_mismatch_m.max(max_abs_diff(&u, &b.cop_m));
        }
    }
    // The swing leg: speed between samples, and the path of the guides.
    for w in swing.windows(2) {
        let d: f64 = (0..6)
            .map(|j| (w[1][j] - w[0][j]).powi(2))
            .sum::<f64>()
            .sqrt();
        r.min_swing_speed_rad_s = r.min_swing_speed_rad_s.min(d / dt);
    }
    let stride = (swing.len() - 1).div_ceil(PATH_CHECK_CAPACITY - 1).max(1);
    let decimated: Vec<_> = swing.iter().step_by(stride).copied().collect();
    let path = Path::<PATH_CHECK_CAPACITY>::from_slice(&decimated, dt * stride as f64)
        .map_err(CheckFailure::SwingPath)?;
    r.swing_path_length_rad = path.length();
    // Mirror: the touchdown is the first sample of the next step.
    let step = gait.params.step_length_m;
    let first = mirror_vector(&samples[0], step, true);
    let last = mirror_vector(&samples[n - 1], step, false);
    // Everything but the CoP: the first sample's CoP is the double
    // support's, the touchdown's the single support's, and the LIP's CoP
    // jumps at the switch (the weight moves to the landed foot), so it is
    // periodic only on each side of the switch. The CoP is checked inside
    // the footprints and against the CoM's own CoP instead.
    let skip_cop = |x: &[f64]| -> Vec<f64> {
        x.iter()
            .enumerate()
            .filter(|(i, _)| !(JOINT_COUNT + 6..JOINT_COUNT + 8).contains(i))
            .map(|(_, v)| *v)
            .collect()
    };
    r.max_mirror_error = max_abs_diff(&skip_cop(&first), &skip_cop(&last));
    // Second-order one-sided velocities on both sides of the junction.
    let v = |a: &[f64], b: &[f64], c: &[f64], sign: f64| -> Vec<f64> {
        (0..a.len())
            .map(|i| sign * (-3.0 * a[i] + 4.0 * b[i] - c[i]) / (2.0 * dt))
            .collect()
    };
    let after = v(
        &first,
        &mirror_vector(&samples[1], step, true),
        &mirror_vector(&samples[2], step, true),
        1.0,
    );
    let before = v(
        &last,
        &mirror_vector(&samples[n - 2], step, false),
        &mirror_vector(&samples[n - 3], step, false),
        -1.0,
    );
    // Positions and velocities only: the CoP may jump at the switch.
    r.max_mirror_velocity_error = max_abs_diff(&skip_cop(&after), &skip_cop(&before));
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_and_margin_of_two_squares() {
        // Two unit squares side by side: the hull is the 2 x 1 rectangle.
        let pts = [
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
            [1.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [1.0, 1.0],
        ];
        let h = convex_hull(&pts);
        assert_eq!(h.len(), 4, "{h:?}");
        assert!((inside_margin(&h, [1.0, 0.5]) - 0.5).abs() < 1e-15);
        assert!((inside_margin(&h, [0.1, 0.5]) - 0.1).abs() < 1e-15);
        assert!((inside_margin(&h, [2.5, 0.5]) + 0.5).abs() < 1e-15);
        // A diagonal hull: distance to the slanted edge.
        let tri = convex_hull(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]);
        let m = inside_margin(&tri, [0.25, 0.25]);
        assert!((m - 0.25).abs() < 1e-15, "{m}");
        let m = inside_margin(&tri, [0.4, 0.4]);
        assert!((m - 0.2 / 2f64.sqrt()).abs() < 1e-15, "{m}");
    }

    #[test]
    fn mirror_point_flips_y_and_shifts_x() {
        assert_eq!(mirror_point(&[0.1, 0.2, 0.3], 0.16), vec![0.26, -0.2, 0.3]);
    }
}
