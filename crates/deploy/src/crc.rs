//! The CRC32 that unitree_sdk2 puts in every `LowCmd_` / `LowState_` (note §2.2).
//!
//! `crc32_core(uint32_t* ptr, uint32_t len)` (G1 examples, `dds_wrapper/common/crc.h`,
//! `cpp_g1/utilities.cpp`): polynomial `0x04C11DB7`, init `0xFFFFFFFF`, no reflection, no final
//! XOR, fed 32-bit words MSB first. That equals CRC-32/MPEG-2 over the words written big-endian.
//! The words are the message's **C struct layout** (little-endian, natural alignment), all words
//! except the last one (the `crc` field itself): 250 words for `LowCmd_` (1004 B), 522 for
//! `LowState_` (2092 B). See [`crate::cdr::write_c_layout`].

/// CRC-32/MPEG-2 table (poly 0x04C11DB7, MSB first).
const TABLE: [u32; 256] = {
    let mut t = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = (i as u32) << 24;
        let mut k = 0;
        while k < 8 {
            c = if c & 0x8000_0000 != 0 {
                (c << 1) ^ 0x04C1_1DB7
            } else {
                c << 1
            };
            k += 1;
        }
        t[i] = c;
        i += 1;
    }
    t
};

/// `crc32_core` over `words`: each word is fed most-significant byte first.
pub fn crc32_core(words: impl IntoIterator<Item = u32>) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for w in words {
        for b in w.to_be_bytes() {
            crc = (crc << 8) ^ TABLE[((crc >> 24) as u8 ^ b) as usize];
        }
    }
    crc
}

/// The SDK CRC of a C-layout image `c_bytes` (length a multiple of 4): all little-endian words
/// but the last.
pub fn sdk_crc(c_bytes: &[u8]) -> u32 {
    debug_assert!(c_bytes.len().is_multiple_of(4) && !c_bytes.is_empty());
    let n = c_bytes.len() / 4 - 1;
    crc32_core(
        c_bytes[..4 * n]
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The SDK's bit-by-bit `crc32_core`, transcribed from the note's description.
    fn crc32_core_bitwise(words: &[u32]) -> u32 {
        let mut crc = 0xFFFF_FFFFu32;
        for &data in words {
            let mut xbit = 1u32 << 31;
            for _ in 0..32 {
                crc = if crc & 0x8000_0000 != 0 {
                    (crc << 1) ^ 0x04C1_1DB7
                } else {
                    crc << 1
                };
                if data & xbit != 0 {
                    crc ^= 0x04C1_1DB7;
                }
                xbit >>= 1;
            }
        }
        crc
    }

    #[test]
    fn table_crc_equals_the_sdk_bitwise_loop() {
        let mut x = 0x1234_5678u32;
        let words: Vec<u32> = (0..300)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 17;
                x ^= x << 5;
                x
            })
            .collect();
        for n in [0, 1, 2, 7, 250, 300] {
            assert_eq!(
                crc32_core(words[..n].iter().copied()),
                crc32_core_bitwise(&words[..n]),
                "n={n}"
            );
        }
    }

    #[test]
    fn mpeg2_check_value() {
        // CRC-32/MPEG-2("123456789") = 0x0376E6E7; "12345678" as two BE words, "9" needs bytes,
        // so check the byte-level table path through a 9-byte feed.
        let mut crc = 0xFFFF_FFFFu32;
        for &b in b"123456789" {
            crc = (crc << 8) ^ TABLE[((crc >> 24) as u8 ^ b) as usize];
        }
        assert_eq!(crc, 0x0376_E6E7);
    }
}
