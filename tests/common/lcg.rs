//! A deterministic pseudo-random generator (64-bit LCG, Knuth's MMIX constants), for
//! reproducible test data.

use nalgebra::Vector3;

/// The generator; its state is the seed.
pub struct Lcg(pub u64);

impl Lcg {
    /// Uniform in [0, 1).
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [-1, 1).
    pub fn signed(&mut self) -> f64 {
        self.next() * 2.0 - 1.0
    }

    /// Each component uniform in [-1, 1).
    pub fn vec(&mut self) -> Vector3<f64> {
        Vector3::new(self.signed(), self.signed(), self.signed())
    }
}
