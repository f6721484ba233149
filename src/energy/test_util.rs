//! Test helpers: a small deterministic random number generator and random matrices.

use crate::math::{Mat3, Vec3};

/// SplitMix64: deterministic, good enough for sampling test configurations.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1B5_4A32_D192_ED03)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    pub fn vec3(&mut self, half_width: f64) -> Vec3 {
        Vec3::new(
            self.range(-half_width, half_width),
            self.range(-half_width, half_width),
            self.range(-half_width, half_width),
        )
    }

    pub fn mat3(&mut self, half_width: f64) -> Mat3 {
        Mat3::from_columns(&[self.vec3(half_width), self.vec3(half_width), self.vec3(half_width)])
    }

    /// A uniformly random rotation (from a normalised random quaternion).
    pub fn rotation(&mut self) -> Mat3 {
        loop {
            let q = nalgebra::Vector4::new(
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            );
            let n = q.norm();
            if n > 0.1 && n <= 1.0 {
                let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]));
                return q.to_rotation_matrix().into_inner();
            }
        }
    }

    /// A random proper deformation gradient near the identity: R (I + eps A), det > 0 if eps small.
    pub fn near_identity(&mut self, eps: f64) -> Mat3 {
        self.rotation() * (Mat3::identity() + self.mat3(eps))
    }

    /// U diag(s) V^T with random rotations U, V.
    pub fn with_singular_values(&mut self, s: Vec3) -> Mat3 {
        self.rotation() * Mat3::from_diagonal(&s) * self.rotation().transpose()
    }
}
