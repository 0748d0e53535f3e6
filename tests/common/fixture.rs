//! The committed model and a small deterministic generator, shared by the
//! model and stack-of-tasks tests.
#![allow(dead_code)]

use rehab::core::kinematics::{Model, JOINT_COUNT};

/// `assets/atalante.urdf` through the project's loader.
pub fn model() -> Model {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/atalante.urdf");
    rehab_hal::load_model_file(path).unwrap()
}

/// xorshift64*: deterministic uniform numbers in [lo, hi).
pub struct Rng(pub u64);

impl Rng {
    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let u = (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }

    /// A configuration inside the joint ranges, `margin` (fraction of each
    /// range) away from the limits.
    pub fn q(&mut self, m: &Model, margin: f64) -> [f64; JOINT_COUNT] {
        let (lo, hi) = m.limits_rad();
        std::array::from_fn(|j| {
            let d = (hi[j] - lo[j]) * margin;
            self.range(lo[j] + d, hi[j] - d)
        })
    }
}
