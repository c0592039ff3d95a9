//! Hand-written encoders for the two byte layouts of an `unitree_hg` message.
//!
//! * **Plain CDR (XCDR1)**, the DDS wire format (note §1.5, §2, §5): a 4-byte encapsulation header
//!   (`00 01 00 00` = CDR_LE; `00 00 00 00` = CDR_BE is accepted on input) followed by the payload,
//!   in which every primitive is aligned to its own size relative to the start of the payload
//!   (the byte after the header). Structs add no alignment or padding of their own; fixed IDL
//!   arrays have no length prefix.
//! * **The C/C++ in-memory layout** (note §2.2), the input of the SDK's CRC: natural alignment,
//!   little-endian, and in addition every struct starts at and is padded to a multiple of its
//!   alignment (4 for every `unitree_hg` struct used here).
//!
//! One [`Encode`] description per type serves both layouts: [`Enc::begin_struct`] /
//! [`Enc::end_struct`] are no-ops in CDR mode and align to 4 in C mode. Nothing here allocates
//! except the `Vec` convenience in [`to_cdr`].

use crate::DeployError;

/// The encapsulation header written on output: CDR_LE, options 0.
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Which byte layout an [`Enc`] produces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// CDR payload (no header), little-endian.
    Cdr,
    /// C struct layout, little-endian, struct alignment 4.
    C,
}

/// Writes primitives into a byte slice at aligned offsets. Padding bytes are written as zero.
///
/// Writes past the end of the slice are counted but dropped, so [`Enc::pos`] after encoding is the
/// size the value needs; callers check it against the slice length.
pub struct Enc<'a> {
    buf: &'a mut [u8],
    pos: usize,
    layout: Layout,
}

impl<'a> Enc<'a> {
    /// An encoder writing from `buf[0]`, which is the payload start (CDR) or the struct start (C).
    pub fn new(buf: &'a mut [u8], layout: Layout) -> Self {
        Self {
            buf,
            pos: 0,
            layout,
        }
    }
    /// Bytes written (or needed) so far.
    pub fn pos(&self) -> usize {
        self.pos
    }
    fn align(&mut self, n: usize) {
        while !self.pos.is_multiple_of(n) {
            self.put(&[0]);
        }
    }
    fn put(&mut self, bytes: &[u8]) {
        if let Some(dst) = self.buf.get_mut(self.pos..self.pos + bytes.len()) {
            dst.copy_from_slice(bytes);
        }
        self.pos += bytes.len();
    }
    /// Start of a nested or top-level struct (C: align to 4).
    pub fn begin_struct(&mut self) {
        if self.layout == Layout::C {
            self.align(4);
        }
    }
    /// End of a struct (C: pad its size to a multiple of 4).
    pub fn end_struct(&mut self) {
        if self.layout == Layout::C {
            self.align(4);
        }
    }
    pub fn u8(&mut self, v: u8) {
        self.put(&[v]);
    }
    pub fn i16(&mut self, v: i16) {
        self.align(2);
        self.put(&v.to_le_bytes());
    }
    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.put(&v.to_le_bytes());
    }
    pub fn f32(&mut self, v: f32) {
        self.align(4);
        self.put(&v.to_le_bytes());
    }
}

/// Reads primitives from a CDR payload (after the header) at aligned offsets.
pub struct Dec<'a> {
    buf: &'a [u8],
    pos: usize,
    little_endian: bool,
}

impl<'a> Dec<'a> {
    /// A decoder over a payload whose size was already checked to be sufficient.
    pub fn new(payload: &'a [u8], little_endian: bool) -> Self {
        Self {
            buf: payload,
            pos: 0,
            little_endian,
        }
    }
    fn take<const N: usize>(&mut self) -> [u8; N] {
        self.pos = self.pos.next_multiple_of(N.max(1));
        let mut b = [0u8; N];
        // In range: `decode` checks the payload length against the type's exact size first.
        b.copy_from_slice(&self.buf[self.pos..self.pos + N]);
        self.pos += N;
        if !self.little_endian {
            b.reverse();
        }
        b
    }
    pub fn u8(&mut self) -> u8 {
        self.take::<1>()[0]
    }
    pub fn i16(&mut self) -> i16 {
        i16::from_le_bytes(self.take())
    }
    pub fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take())
    }
    pub fn f32(&mut self) -> f32 {
        f32::from_le_bytes(self.take())
    }
}

/// A type with a fixed-size `unitree_hg` encoding.
pub trait Encode: Sized {
    /// IDL type name on the wire, e.g. `unitree_hg::msg::dds_::LowCmd_`.
    const TYPE_NAME: &'static str;
    /// CDR payload size in bytes (without the 4-byte header).
    const CDR_PAYLOAD_SIZE: usize;
    /// C `sizeof`, bytes.
    const C_SIZE: usize;
    /// Writes the fields in IDL order.
    fn encode(&self, e: &mut Enc<'_>);
    /// Reads the fields in IDL order (CDR only).
    fn decode(d: &mut Dec<'_>) -> Self;
}

/// Serializes `v` as a CDR_LE sample (header + payload) into `out`; returns the bytes written
/// (`4 + T::CDR_PAYLOAD_SIZE`).
pub fn write_cdr<T: Encode>(v: &T, out: &mut [u8]) -> Result<usize, DeployError> {
    let needed = 4 + T::CDR_PAYLOAD_SIZE;
    if out.len() < needed {
        return Err(DeployError::BufferTooSmall {
            type_name: T::TYPE_NAME,
            needed,
            got: out.len(),
        });
    }
    out[..4].copy_from_slice(&CDR_LE_HEADER);
    let mut e = Enc::new(&mut out[4..needed], Layout::Cdr);
    v.encode(&mut e);
    debug_assert_eq!(e.pos(), T::CDR_PAYLOAD_SIZE);
    Ok(needed)
}

/// Serializes `v` as a CDR_LE sample into a new `Vec` (convenience; not for the real-time path).
pub fn to_cdr<T: Encode>(v: &T) -> Vec<u8> {
    let mut out = vec![0u8; 4 + T::CDR_PAYLOAD_SIZE];
    write_cdr(v, &mut out).expect("buffer sized from the type");
    out
}

/// Parses a CDR sample (header + payload). Accepts CDR_LE and CDR_BE; trailing bytes (DDS
/// alignment padding) are ignored.
pub fn from_cdr<T: Encode>(bytes: &[u8]) -> Result<T, DeployError> {
    let needed = 4 + T::CDR_PAYLOAD_SIZE;
    if bytes.len() < needed {
        return Err(DeployError::CdrTooShort {
            type_name: T::TYPE_NAME,
            needed,
            got: bytes.len(),
        });
    }
    let little_endian = match [bytes[0], bytes[1]] {
        [0x00, 0x01] => true,
        [0x00, 0x00] => false,
        found => {
            return Err(DeployError::CdrEncapsulation {
                type_name: T::TYPE_NAME,
                found,
            })
        }
    };
    Ok(T::decode(&mut Dec::new(&bytes[4..needed], little_endian)))
}

/// Writes the CDR payload of `v` (no encapsulation header) into `out`, which must be at least
/// `T::CDR_PAYLOAD_SIZE` bytes; returns the bytes written. What a DDS serializer adapter hands to
/// the middleware, which writes the header itself.
pub fn write_cdr_payload<T: Encode>(v: &T, out: &mut [u8]) -> Result<usize, DeployError> {
    let needed = T::CDR_PAYLOAD_SIZE;
    if out.len() < needed {
        return Err(DeployError::BufferTooSmall {
            type_name: T::TYPE_NAME,
            needed,
            got: out.len(),
        });
    }
    let mut e = Enc::new(&mut out[..needed], Layout::Cdr);
    v.encode(&mut e);
    debug_assert_eq!(e.pos(), needed);
    Ok(needed)
}

/// Parses a CDR payload whose encapsulation header the middleware already read
/// (`little_endian` from it). Trailing bytes are ignored.
pub fn from_cdr_payload<T: Encode>(payload: &[u8], little_endian: bool) -> Result<T, DeployError> {
    let needed = T::CDR_PAYLOAD_SIZE;
    if payload.len() < needed {
        // Report the size with the header, as `from_cdr` does.
        return Err(DeployError::CdrTooShort {
            type_name: T::TYPE_NAME,
            needed: needed + 4,
            got: payload.len() + 4,
        });
    }
    Ok(T::decode(&mut Dec::new(&payload[..needed], little_endian)))
}

/// Writes the C in-memory layout of `v` into `out` (which must be `T::C_SIZE` bytes or longer);
/// returns the bytes written.
pub fn write_c_layout<T: Encode>(v: &T, out: &mut [u8]) -> usize {
    let mut e = Enc::new(out, Layout::C);
    v.encode(&mut e);
    e.end_struct();
    debug_assert_eq!(e.pos(), T::C_SIZE);
    e.pos()
}
