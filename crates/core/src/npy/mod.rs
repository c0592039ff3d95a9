//! NumPy `.npy` and `.npz` files, read and written without NumPy.
//!
//! **Read** (checked against the NumPy format specification, `numpy/lib/format.py`, format
//! versions 1.0, 2.0 and 3.0): the header dict `{'descr', 'fortran_order', 'shape'}` in any key
//! order (Python 2 `3L` integers too); C or Fortran order (`fortran_order: True` is converted to C,
//! row-major, order on load, so every [`NpyArray`] is C order); little-endian (`<`), big-endian
//! (`>`), native (`=` or no prefix: this machine's order) or not-applicable (`|`) byte order; the
//! dtypes `f4`, `f8`, `i1`, `i2`, `i4`, `i8`, `u1`, `u2`, `u4`, `u8` and `b1`/`?` (bool). `.npz`
//! archives are zip files whose entries are `.npy` files, stored or deflated (NumPy's `savez` stores,
//! `savez_compressed` deflates; the HAIC clips are stored, the HDMI clip is deflated).
//!
//! **Still refused**, each with an error naming the field: object arrays (`|O`: they are pickles,
//! which NumPy itself refuses without `allow_pickle=True`, and which would run code); structured or
//! record dtypes (a list `descr`: a clip stores one plain array per key); complex (`c8`, `c16`: no
//! clip quantity is complex); half and extended floats (`f2`, `f12`, `f16`: no writer of these clips
//! uses them); strings, bytes, void, datetime and timedelta (`U`, `S`, `V`, `M`, `m`: not numbers);
//! bool bytes other than 0 or 1; a payload longer or shorter than `shape × itemsize` (NumPy
//! writes exactly that many bytes, so a difference means a broken file); headers nested more than
//! [`MAX_HEADER_DEPTH`] deep; zip entries compressed other than stored or deflated.
//!
//! **Untrusted input.** Nothing is allocated from a size a header declares before the bytes are
//! known to be there: the element count is a checked product of the shape, and the payload must
//! hold exactly `count × itemsize` bytes before an array is built; a zip entry's buffer is
//! preallocated to at most the archive's length and read to at most its declared size. A robustness test mutates real clips
//! thousands of times and checks that every case ends in an `Err` or a valid clip.
//!
//! **Why hand-written, not the `npyz` crate.** We tried `npyz` 0.9.1 (the maintained fork of
//! `npy-rs`) on the cases above before extending this reader: it returns Fortran-order data in file
//! order (the transpose would be ours anyway), its `npz` feature pulls in `zip` 0.6 with default
//! features (bzip2 and zstd C libraries) next to the `zip` 2 this crate uses, it ignores bytes after
//! the payload, its errors are `io::Error` strings without the field, and it takes the element count
//! as an unchecked `u64` product of the shape: a header with shape `(2**32, 2**32)` and no data
//! reads as `Ok` with zero elements in release builds and panics (overflow) in debug builds. Byte
//! swapping and more integer widths are a few lines here.
//!
//! Writers emit little-endian C-order version 1.0 headers (2.0 when the header would not fit),
//! padded so that the data starts at a multiple of 64 bytes, exactly as NumPy does. Every file is
//! written atomically: to a temporary file in the same folder, fsynced, then renamed over the
//! target, and the folder fsynced ([`crate::fs::write_atomic`]).

use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::path::Path;

use crate::error::CoreError;

mod format;
mod header;
#[cfg(test)]
mod tests;

use format::*;
pub use format::{
    parse_descr, ByteOrder, Dtype, NpyArray, NpyData, NpyFormatError, MAX_HEADER_DEPTH,
};
use header::parse_header;

// ---------------------------------------------------------------------------------------------
// Decoding and encoding.

/// The elements of a Fortran-order payload (first index fastest) rearranged into C order (last
/// index fastest), `esize` bytes each. `payload.len()` must be `shape.iter().product() × esize`.
fn fortran_to_c(payload: &[u8], shape: &[usize], esize: usize) -> Vec<u8> {
    let count = payload.len() / esize;
    if shape.len() < 2 || count == 0 {
        return payload.to_vec();
    }
    // Element offset of a unit step along axis k in the Fortran layout (no overflow: the product
    // of all dimensions is `count`).
    let mut fstride = Vec::with_capacity(shape.len());
    let mut s = 1usize;
    for &d in shape {
        fstride.push(s);
        s *= d;
    }
    let mut out = Vec::with_capacity(payload.len());
    let mut index = vec![0usize; shape.len()];
    let mut src = 0usize;
    for _ in 0..count {
        out.extend_from_slice(&payload[src * esize..(src + 1) * esize]);
        // Next C-order index: the last axis runs fastest.
        for k in (0..shape.len()).rev() {
            index[k] += 1;
            src += fstride[k];
            if index[k] < shape[k] {
                break;
            }
            src -= fstride[k] * shape[k];
            index[k] = 0;
        }
    }
    out
}

/// Parses the bytes of a `.npy` file into a C-order array.
pub fn decode_npy(bytes: &[u8]) -> Result<NpyArray, NpyFormatError> {
    if bytes.len() < 10 || &bytes[..6] != MAGIC {
        let head: Vec<u8> = bytes.iter().take(6).copied().collect();
        return Err(format_err(
            "magic",
            "the bytes \\x93NUMPY",
            format!("{head:?}"),
        ));
    }
    let (major, minor) = (bytes[6], bytes[7]);
    let (len_bytes, header_start) = match (major, minor) {
        (1, 0) => (2, 10),
        (2, 0) | (3, 0) => (4, 12),
        _ => {
            return Err(format_err(
                "version",
                "1.0, 2.0 or 3.0",
                format!("{major}.{minor}"),
            ))
        }
    };
    if bytes.len() < header_start {
        return Err(format_err("header", "a header length", "end of file"));
    }
    let header_len = bytes[8..8 + len_bytes]
        .iter()
        .rev()
        .fold(0usize, |acc, &b| (acc << 8) | usize::from(b));
    let data_start = header_start + header_len;
    if bytes.len() < data_start {
        return Err(format_err(
            "header",
            format!("{header_len} header bytes"),
            format!("{}", bytes.len() - header_start),
        ));
    }
    let header = parse_header(&bytes[header_start..data_start])?;
    let esize = header.dtype.size();
    // The byte size the header claims, checked against what is there before anything is allocated.
    let want = header
        .shape
        .iter()
        .try_fold(1usize, |acc, &d| acc.checked_mul(d))
        .and_then(|count| count.checked_mul(esize));
    let payload = &bytes[data_start..];
    let Some(want) = want else {
        return Err(format_err(
            "shape",
            format!(
                "dimensions whose product × {esize} bytes fits in memory ({} bytes follow the header)",
                payload.len()
            ),
            format!("{:?}", header.shape),
        ));
    };
    if payload.len() != want {
        return Err(format_err(
            "data",
            format!(
                "{want} bytes ({} × {esize} bytes for shape {:?})",
                want / esize,
                header.shape
            ),
            format!("{} bytes", payload.len()),
        ));
    }
    if header.dtype == Dtype::Bool {
        if let Some(pos) = payload.iter().position(|&b| b > 1) {
            return Err(format_err(
                "data",
                "bool bytes 0 or 1",
                format!("{} at element {pos}", payload[pos]),
            ));
        }
    }
    let data = if header.fortran {
        NpyData::decode(
            header.dtype,
            &fortran_to_c(payload, &header.shape, esize),
            header.order,
        )
    } else {
        NpyData::decode(header.dtype, payload, header.order)
    };
    Ok(NpyArray {
        shape: header.shape,
        data,
    })
}

/// The header dict text NumPy writes, without padding.
fn header_text(array: &NpyArray) -> String {
    let dims: Vec<String> = array.shape.iter().map(|d| d.to_string()).collect();
    let shape = match dims.len() {
        1 => format!("({},)", dims[0]),
        _ => format!("({})", dims.join(", ")),
    };
    format!(
        "{{'descr': '{}', 'fortran_order': False, 'shape': {}, }}",
        array.dtype().descr(),
        shape
    )
}

/// The bytes of a `.npy` file holding `array`. Panics if `array.data` does not hold
/// `shape.iter().product()` elements.
pub fn encode_npy(array: &NpyArray) -> Vec<u8> {
    assert_eq!(
        array.shape.iter().product::<usize>(),
        array.len(),
        "NpyArray shape {:?} vs {} elements",
        array.shape,
        array.len()
    );
    let text = header_text(array);
    // Header = dict + spaces + '\n', so that preamble + header is a multiple of HEADER_ALIGN.
    let unpadded_v1 = 10 + text.len() + 1;
    let v1 = unpadded_v1.div_ceil(HEADER_ALIGN) * HEADER_ALIGN - 10 <= usize::from(u16::MAX);
    let preamble = if v1 { 10 } else { 12 };
    let total = (preamble + text.len() + 1).div_ceil(HEADER_ALIGN) * HEADER_ALIGN;
    let header_len = total - preamble;
    let mut out = Vec::with_capacity(total + array.len() * array.dtype().size());
    out.extend_from_slice(MAGIC);
    if v1 {
        out.extend_from_slice(&[1, 0]);
        out.extend_from_slice(&(header_len as u16).to_le_bytes());
    } else {
        out.extend_from_slice(&[2, 0]);
        out.extend_from_slice(&(header_len as u32).to_le_bytes());
    }
    out.extend_from_slice(text.as_bytes());
    out.resize(total - 1, b' ');
    out.push(b'\n');
    encode_payload(&array.data, &mut out);
    out
}

fn encode_payload(data: &NpyData, out: &mut Vec<u8>) {
    each_data!(data, v => v.iter().for_each(|x| x.write_le(out)))
}

// ---------------------------------------------------------------------------------------------
// Files.

fn io_err(path: &Path, source: std::io::Error) -> CoreError {
    CoreError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// [`crate::fs::write_atomic`] with the error naming `path`.
pub(crate) fn write_file(path: &Path, bytes: &[u8]) -> Result<(), CoreError> {
    crate::fs::write_atomic(path, bytes).map_err(|e| io_err(path, e))
}

fn npy_error(path: &Path, e: NpyFormatError) -> CoreError {
    CoreError::Invalid {
        path: path.to_path_buf(),
        field: e.part.to_string(),
        expected: e.expected,
        found: e.found,
    }
}

/// Reads a `.npy` file.
pub fn read_npy(path: &Path) -> Result<NpyArray, CoreError> {
    let bytes = std::fs::read(path).map_err(|e| io_err(path, e))?;
    decode_npy(&bytes).map_err(|e| npy_error(path, e))
}

/// Writes a `.npy` file atomically.
pub fn write_npy(path: &Path, array: &NpyArray) -> Result<(), CoreError> {
    write_file(path, &encode_npy(array))
}

/// How `.npz` entries are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NpzCompression {
    /// Uncompressed, like `np.savez`.
    #[default]
    Stored,
    /// Deflate, like `np.savez_compressed`.
    Deflated,
}

/// Reads every array of a `.npz` archive, keyed by entry name without the `.npy` suffix.
/// Errors name the archive and the key.
pub fn read_npz(path: &Path) -> Result<BTreeMap<String, NpyArray>, CoreError> {
    let bytes = std::fs::read(path).map_err(|e| io_err(path, e))?;
    decode_npz(path, &bytes)
}

/// Decodes the bytes of a `.npz` archive like [`read_npz`]; `path` only names the archive in errors.
pub fn decode_npz(path: &Path, bytes: &[u8]) -> Result<BTreeMap<String, NpyArray>, CoreError> {
    let file = std::io::Cursor::new(bytes);
    let file_len = bytes.len() as u64;
    let zip_err = |key: &str, e: zip::result::ZipError| CoreError::InvalidKey {
        path: path.to_path_buf(),
        key: key.to_string(),
        expected: "a readable zip entry (stored or deflated)".into(),
        found: e.to_string(),
    };
    let mut archive = zip::ZipArchive::new(file).map_err(|e| CoreError::Invalid {
        path: path.to_path_buf(),
        field: "zip archive".into(),
        expected: "a zip file (.npz)".into(),
        found: e.to_string(),
    })?;
    let mut arrays = BTreeMap::new();
    for i in 0..archive.len() {
        let mut entry = archive
            .by_index(i)
            .map_err(|e| zip_err(&format!("#{i}"), e))?;
        if entry.is_dir() {
            continue;
        }
        let name = entry.name().to_string();
        let key = name.strip_suffix(".npy").unwrap_or(&name).to_string();
        // The sizes in a zip header are untrusted: preallocate no more than the archive's own
        // length (a larger deflated entry grows as its bytes arrive), and read no more than the
        // declared size (one byte beyond it marks a lying header).
        let declared = entry.size();
        let mut bytes = Vec::with_capacity(declared.min(file_len) as usize);
        (&mut entry)
            .take(declared.saturating_add(1))
            .read_to_end(&mut bytes)
            .map_err(|e| CoreError::InvalidKey {
                path: path.to_path_buf(),
                key: key.clone(),
                expected: "a readable zip entry (stored or deflated)".into(),
                found: e.to_string(),
            })?;
        if bytes.len() as u64 != declared {
            return Err(CoreError::InvalidKey {
                path: path.to_path_buf(),
                key,
                expected: format!("{declared} bytes, the size its zip header declares"),
                found: format!("{} bytes or more", bytes.len()),
            });
        }
        let array = decode_npy(&bytes).map_err(|e| CoreError::InvalidKey {
            path: path.to_path_buf(),
            key: key.clone(),
            expected: format!("a valid .npy entry ({}: {})", e.part, e.expected),
            found: e.found,
        })?;
        arrays.insert(key, array);
    }
    Ok(arrays)
}

/// The bytes of a `.npz` archive holding `arrays` (entry names `<key>.npy`, in the given order).
pub fn encode_npz(
    arrays: &[(&str, &NpyArray)],
    compression: NpzCompression,
) -> Result<Vec<u8>, zip::result::ZipError> {
    let method = match compression {
        NpzCompression::Stored => zip::CompressionMethod::Stored,
        NpzCompression::Deflated => zip::CompressionMethod::Deflated,
    };
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(method)
        .large_file(false);
    let mut writer = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for (key, array) in arrays {
        let bytes = encode_npy(array);
        let opts = if bytes.len() as u64 >= u64::from(u32::MAX) {
            options.large_file(true)
        } else {
            options
        };
        writer.start_file(format!("{key}.npy"), opts)?;
        writer.write_all(&bytes)?;
    }
    Ok(writer.finish()?.into_inner())
}

/// Writes a `.npz` archive atomically.
pub fn write_npz(
    path: &Path,
    arrays: &[(&str, &NpyArray)],
    compression: NpzCompression,
) -> Result<(), CoreError> {
    let bytes = encode_npz(arrays, compression).map_err(|e| CoreError::Invalid {
        path: path.to_path_buf(),
        field: "zip archive".into(),
        expected: "a writable archive".into(),
        found: e.to_string(),
    })?;
    write_file(path, &bytes)
}
