//! The nominal posture of the walk (rad, s): the target of the stacks'
//! lowest level (Appendix A's "standing posture"), taken from the nominal
//! gait's joint trajectories at the phase's nominal time instead of one
//! standing configuration.
//!
//! Why: in single support the support leg's six joints place the pelvis,
//! and the levels above the posture (CoM, pelvis roll and pitch) leave one
//! direction free, mostly the pelvis yaw. A fixed standing posture is
//! 0.3 rad away from the support leg's configuration at the end of a step,
//! and that error projected on the free direction turned the pelvis by
//! 0.5-0.75 rad on the rapier plant. The gait's own configuration is where
//! the levels above want the leg anyway, so the free direction stays put.
//!
//! Phases (the gait is one step: double support, then single support on
//! the left foot; a right support is its mirror):
//! - single support: the sample at the nominal time `tau` of the swing;
//! - double support between steps: the gait's double support at the same
//!   fraction of the phase;
//! - the launch: from the standing configuration to the gait's first
//!   single-support sample, smoothly (`3 r^2 - 2 r^3`);
//! - the final double support and standing: the standing configuration.

use crate::kinematics::{mirror_configuration, Side, JOINT_COUNT};

/// Most samples of both phases together (the committed gait, sampled every
/// 10 ms, has 21 + 96).
pub const MAX_POSTURE_SAMPLES: usize = 128;

/// Why a posture schedule was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PostureError {
    /// A phase has no sample, or both have more than
    /// [`MAX_POSTURE_SAMPLES`].
    SampleCount,
    /// The sample period is not finite and > 0.
    InvalidPeriod,
    /// A joint angle is not finite.
    NonFinite,
}

impl core::fmt::Display for PostureError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::SampleCount => write!(
                f,
                "each phase needs a posture sample, both at most {MAX_POSTURE_SAMPLES}"
            ),
            Self::InvalidPeriod => write!(f, "the posture sample period must be finite and > 0"),
            Self::NonFinite => write!(f, "a posture sample is not finite"),
        }
    }
}

impl core::error::Error for PostureError {}

/// Joint trajectories of one nominal step, left support (see the module
/// docs).
#[derive(Clone, Debug, PartialEq)]
pub struct PostureSchedule {
    /// The double support's samples, then the single support's.
    samples: [[f64; JOINT_COUNT]; MAX_POSTURE_SAMPLES],
    double_len: usize,
    single_len: usize,
    period_s: f64,
}

fn lerp(a: &[f64; JOINT_COUNT], b: &[f64; JOINT_COUNT], r: f64) -> [f64; JOINT_COUNT] {
    core::array::from_fn(|j| {
        let (x, y) = (
            a.get(j).copied().unwrap_or(0.0),
            b.get(j).copied().unwrap_or(0.0),
        );
        x + (y - x) * r
    })
}

impl PostureSchedule {
    /// The double-support samples then the single-support ones, `period_s`
    /// apart, of a step whose single support is on the left foot.
    ///
    /// # Errors
    /// See [`PostureError`].
    pub fn new(
        double: &[[f64; JOINT_COUNT]],
        single: &[[f64; JOINT_COUNT]],
        period_s: f64,
    ) -> Result<Self, PostureError> {
        if !(period_s.is_finite() && period_s > 0.0) {
            return Err(PostureError::InvalidPeriod);
        }
        if double.is_empty() || single.is_empty() {
            return Err(PostureError::SampleCount);
        }
        let mut samples = [[0.0; JOINT_COUNT]; MAX_POSTURE_SAMPLES];
        let all = double.iter().chain(single);
        if all.clone().count() > MAX_POSTURE_SAMPLES {
            return Err(PostureError::SampleCount);
        }
        for (o, s) in samples.iter_mut().zip(all) {
            if !s.iter().all(|v| v.is_finite()) {
                return Err(PostureError::NonFinite);
            }
            *o = *s;
        }
        Ok(Self {
            samples,
            double_len: double.len(),
            single_len: single.len(),
            period_s,
        })
    }

    fn sample(samples: &[[f64; JOINT_COUNT]], fraction: f64) -> [f64; JOINT_COUNT] {
        let n = samples.len();
        let x = fraction.clamp(0.0, 1.0) * n.saturating_sub(1) as f64;
        let k = (x as usize).min(n.saturating_sub(1));
        let a = samples.get(k).copied().unwrap_or([0.0; JOINT_COUNT]);
        let b = samples.get(k + 1).copied().unwrap_or(a);
        lerp(&a, &b, x - k as f64)
    }

    fn oriented(q: [f64; JOINT_COUNT], support: Side) -> [f64; JOINT_COUNT] {
        match support {
            Side::Left => q,
            Side::Right => mirror_configuration(&q),
        }
    }

    /// The single-support posture on `support` at `fraction` in `[0, 1]`
    /// of the swing's nominal time.
    pub fn single(&self, support: Side, fraction: f64) -> [f64; JOINT_COUNT] {
        let end = self.double_len + self.single_len;
        let s = self.samples.get(self.double_len..end).unwrap_or(&[]);
        Self::oriented(Self::sample(s, fraction), support)
    }

    /// The double-support posture, the weight going to `support`, at
    /// `fraction` of the phase.
    pub fn double(&self, support: Side, fraction: f64) -> [f64; JOINT_COUNT] {
        let s = self.samples.get(..self.double_len).unwrap_or(&[]);
        Self::oriented(Self::sample(s, fraction), support)
    }

    /// The launch from `standing` to the first single support on
    /// `support`, at `fraction` of the launch.
    pub fn launch(
        &self,
        standing: &[f64; JOINT_COUNT],
        support: Side,
        fraction: f64,
    ) -> [f64; JOINT_COUNT] {
        let [s, _] = super::smoothstep(fraction);
        lerp(standing, &self.single(support, 0.0), s)
    }

    /// The sample period (s).
    pub fn period_s(&self) -> f64 {
        self.period_s
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn ramp(n: usize, from: f64) -> [[f64; JOINT_COUNT]; 3] {
        core::array::from_fn(|k| core::array::from_fn(|j| from + (k * n + j) as f64))
    }

    #[test]
    fn samples_interpolate_and_a_right_support_is_mirrored() {
        let s = PostureSchedule::new(&ramp(12, 0.0), &ramp(12, 100.0), 0.01).unwrap();
        assert_eq!(s.single(Side::Left, 0.0)[2], 102.0);
        assert_eq!(s.single(Side::Left, 1.0)[2], 126.0);
        assert!((s.single(Side::Left, 0.25)[2] - 108.0).abs() < 1e-12);
        assert_eq!(
            s.single(Side::Right, 0.5),
            mirror_configuration(&s.single(Side::Left, 0.5))
        );
        assert_eq!(s.double(Side::Left, 2.0), s.double(Side::Left, 1.0));
        let standing = [0.5; JOINT_COUNT];
        assert_eq!(s.launch(&standing, Side::Left, 0.0), standing);
        assert_eq!(
            s.launch(&standing, Side::Right, 1.0),
            s.single(Side::Right, 0.0)
        );
    }

    #[test]
    fn bad_schedules_are_refused() {
        let ok = ramp(12, 0.0);
        assert_eq!(
            PostureSchedule::new(&[], &ok, 0.01),
            Err(PostureError::SampleCount)
        );
        assert_eq!(
            PostureSchedule::new(&ok, &ok, 0.0),
            Err(PostureError::InvalidPeriod)
        );
        let mut bad = ok;
        bad[1][3] = f64::NAN;
        assert_eq!(
            PostureSchedule::new(&ok, &bad, 0.01),
            Err(PostureError::NonFinite)
        );
    }
}
