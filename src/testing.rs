//! Helpers for the unit tests.

/// A 64-bit linear congruential generator (Knuth's MMIX constants): reproducible test
/// data without a dependency.
pub(crate) struct Lcg(pub u64);

impl Lcg {
    /// The next value, uniform in [0, 1) with 24 bits (exact in f32).
    pub(crate) fn next_f32(&mut self) -> f32 {
        self.step();
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }

    /// The next value, uniform in [0, 1) with 53 bits.
    pub(crate) fn next_f64(&mut self) -> f64 {
        self.step();
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    fn step(&mut self) {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
    }
}
