//! The seeded actions of `haic task check` and the Python tests ([`check_actions`]); the
//! observation fingerprint they hash is `haic_core::fnv::Fnv1a`.

/// The seeded actions of `haic task check --actions random` (and of the Python binding's
/// `check_actions`) at control step `step` into `out` `[n, 23]`: SplitMix64's finalizer of
/// (seed, step, index), mapped to [−1, 1).
pub fn check_actions(out: &mut [f32], step: u64, seed: u64) {
    for (i, a) in out.iter_mut().enumerate() {
        let mut z = seed
            ^ step.wrapping_mul(0x9E37_79B9_7F4A_7C15)
            ^ (i as u64).wrapping_mul(0xD1B5_4A32_D192_ED03);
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
    fn actions_are_seeded_and_in_range() {
        let (mut a, mut b) = ([0.0f32; 46], [0.0f32; 46]);
        check_actions(&mut a, 3, 7);
        check_actions(&mut b, 3, 7);
        assert_eq!(a, b);
        assert!(a.iter().all(|x| (-1.0..1.0).contains(x)));
        check_actions(&mut b, 4, 7);
        assert_ne!(a, b);
    }
}
