//! FNV-1a (64-bit) over the bits of observation buffers: a fingerprint that two runs (the CLI's
//! `haic task check --json`, the Python binding) compare to show they saw the same numbers.
//! Constants from the FNV specification (Fowler, Noll, Vo: offset basis 0xcbf29ce484222325,
//! prime 0x100000001b3).

/// A running FNV-1a hash.
#[derive(Debug, Clone, Copy)]
pub struct Fnv1a(u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Self::new()
    }
}

impl Fnv1a {
    /// The empty hash (the offset basis).
    pub fn new() -> Self {
        Fnv1a(0xcbf2_9ce4_8422_2325)
    }

    /// Adds one byte.
    pub fn byte(&mut self, b: u8) {
        self.0 ^= b as u64;
        self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
    }

    /// Adds the 4 little-endian bytes of `v`.
    pub fn f32(&mut self, v: f32) {
        for b in v.to_le_bytes() {
            self.byte(b);
        }
    }

    /// Adds every value of `vs`.
    pub fn f32s(&mut self, vs: &[f32]) {
        for &v in vs {
            self.f32(v);
        }
    }

    /// The hash so far.
    pub fn finish(&self) -> u64 {
        self.0
    }
}

/// The seeded actions of `haic task check --actions random` (and of the Python binding's
/// `check_actions`) at control step `step` into `out` `[n, 23]`: SplitMix64's finalizer of
/// (seed, step, index), mapped to [−1, 1).
pub fn check_actions(out: &mut [f32], step: u64, seed: u64) {
    for (i, a) in out.iter_mut().enumerate() {
        let mut z = seed ^ step.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (i as u64).wrapping_mul(0xD1B5_4A32_D192_ED03);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        *a = ((z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) as f32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_published_test_vectors() {
        // FNV-1a 64 of "" and "a" (the FNV reference test suite).
        assert_eq!(Fnv1a::new().finish(), 0xcbf2_9ce4_8422_2325);
        let mut h = Fnv1a::new();
        h.byte(b'a');
        assert_eq!(h.finish(), 0xaf63_dc4c_8601_ec8c);
        // 1.0f32 = 00 00 80 3f little-endian.
        let (mut a, mut b) = (Fnv1a::new(), Fnv1a::new());
        a.f32(1.0);
        for x in [0x00, 0x00, 0x80, 0x3f] {
            b.byte(x);
        }
        assert_eq!(a.finish(), b.finish());
    }
}
