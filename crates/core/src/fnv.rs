//! FNV-1a (64-bit): the checksum of haic-nn's checkpoint files and the observation fingerprint
//! that two runs (the CLI's `haic task check --json`, the Python binding) compare to show they
//! saw the same numbers. Constants from the FNV specification (Fowler, Noll, Vo: offset basis
//! 0xcbf29ce484222325, prime 0x100000001b3).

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

    /// Adds every byte of `bytes`.
    pub fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.byte(b);
        }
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

/// FNV-1a 64 of `bytes`.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h = Fnv1a::new();
    h.bytes(bytes);
    h.finish()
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
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        // 1.0f32 = 00 00 80 3f little-endian.
        let (mut a, mut b) = (Fnv1a::new(), Fnv1a::new());
        a.f32(1.0);
        for x in [0x00, 0x00, 0x80, 0x3f] {
            b.byte(x);
        }
        assert_eq!(a.finish(), b.finish());
    }
}
