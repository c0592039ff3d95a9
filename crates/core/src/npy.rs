//! NumPy `.npy` and `.npz` files, read and written without NumPy.
//!
//! Supported: format versions 1.0, 2.0 and 3.0 headers; C order only (`fortran_order: True` is
//! rejected); little-endian `<f4`, `<f8`, `<i4`, `<i8` and `|b1` (bool). `.npz` archives are zip files
//! whose entries are `.npy` files, stored or deflated (NumPy's `savez` stores, `savez_compressed`
//! deflates; the HAIC clips are stored, the HDMI clip is deflated).
//!
//! Writers emit version 1.0 headers (2.0 when the header would not fit), padded so that the data
//! starts at a multiple of 64 bytes, exactly as NumPy does. Every file is written atomically: to a
//! temporary file in the same folder, fsynced, then renamed over the target ([`write_atomic`]).

use std::collections::BTreeMap;
use std::fmt;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use crate::error::CoreError;

const MAGIC: &[u8; 6] = b"\x93NUMPY";
/// The data of a written file starts at a multiple of this many bytes (NumPy's choice).
const HEADER_ALIGN: usize = 64;

/// Element type of an array, by its NumPy `descr`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dtype {
    /// `<f4`
    F32,
    /// `<f8`
    F64,
    /// `<i4`
    I32,
    /// `<i8`
    I64,
    /// `|b1`
    Bool,
}

impl Dtype {
    /// The NumPy `descr` string, e.g. `"<f4"`.
    pub fn descr(self) -> &'static str {
        match self {
            Dtype::F32 => "<f4",
            Dtype::F64 => "<f8",
            Dtype::I32 => "<i4",
            Dtype::I64 => "<i8",
            Dtype::Bool => "|b1",
        }
    }

    /// Bytes per element.
    pub fn size(self) -> usize {
        match self {
            Dtype::F32 | Dtype::I32 => 4,
            Dtype::F64 | Dtype::I64 => 8,
            Dtype::Bool => 1,
        }
    }

    /// The dtype for a `descr` string, if supported.
    pub fn from_descr(descr: &str) -> Option<Dtype> {
        match descr {
            "<f4" => Some(Dtype::F32),
            "<f8" => Some(Dtype::F64),
            "<i4" => Some(Dtype::I32),
            "<i8" => Some(Dtype::I64),
            "|b1" | "<b1" | "?" => Some(Dtype::Bool),
            _ => None,
        }
    }
}

/// The elements of an array, flat, in C (row-major) order.
#[derive(Debug, Clone, PartialEq)]
pub enum NpyData {
    F32(Vec<f32>),
    F64(Vec<f64>),
    I32(Vec<i32>),
    I64(Vec<i64>),
    Bool(Vec<bool>),
}

/// An n-dimensional array: `shape` and flat C-order `data` (`data.len() == shape.iter().product()`).
#[derive(Debug, Clone, PartialEq)]
pub struct NpyArray {
    pub shape: Vec<usize>,
    pub data: NpyData,
}

impl NpyArray {
    /// A `<f8` array. Panics if `data.len()` is not the product of `shape`.
    pub fn from_f64(shape: Vec<usize>, data: Vec<f64>) -> Self {
        assert_eq!(
            shape.iter().product::<usize>(),
            data.len(),
            "shape {shape:?} vs {} elements",
            data.len()
        );
        NpyArray {
            shape,
            data: NpyData::F64(data),
        }
    }

    /// A `<f4` array. Panics if `data.len()` is not the product of `shape`.
    pub fn from_f32(shape: Vec<usize>, data: Vec<f32>) -> Self {
        assert_eq!(
            shape.iter().product::<usize>(),
            data.len(),
            "shape {shape:?} vs {} elements",
            data.len()
        );
        NpyArray {
            shape,
            data: NpyData::F32(data),
        }
    }

    /// The element type.
    pub fn dtype(&self) -> Dtype {
        match self.data {
            NpyData::F32(_) => Dtype::F32,
            NpyData::F64(_) => Dtype::F64,
            NpyData::I32(_) => Dtype::I32,
            NpyData::I64(_) => Dtype::I64,
            NpyData::Bool(_) => Dtype::Bool,
        }
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        match &self.data {
            NpyData::F32(v) => v.len(),
            NpyData::F64(v) => v.len(),
            NpyData::I32(v) => v.len(),
            NpyData::I64(v) => v.len(),
            NpyData::Bool(v) => v.len(),
        }
    }

    /// Whether the array has no elements.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The elements converted to `f64` (bool → 0/1; `i64` beyond 2⁵³ loses precision).
    pub fn to_f64_vec(&self) -> Vec<f64> {
        match &self.data {
            NpyData::F32(v) => v.iter().map(|&x| f64::from(x)).collect(),
            NpyData::F64(v) => v.clone(),
            NpyData::I32(v) => v.iter().map(|&x| f64::from(x)).collect(),
            NpyData::I64(v) => v.iter().map(|&x| x as f64).collect(),
            NpyData::Bool(v) => v.iter().map(|&x| if x { 1.0 } else { 0.0 }).collect(),
        }
    }

    /// The same values as a float array of `dtype` ([`Dtype::F32`] or [`Dtype::F64`]; other
    /// dtypes give `<f8`). Converting to `<f4` rounds.
    pub fn to_float(&self, dtype: Dtype) -> NpyArray {
        let v = self.to_f64_vec();
        match dtype {
            Dtype::F32 => {
                NpyArray::from_f32(self.shape.clone(), v.iter().map(|&x| x as f32).collect())
            }
            _ => NpyArray::from_f64(self.shape.clone(), v),
        }
    }
}

/// Why bytes are not a valid `.npy` file: which part, what was expected, what was found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NpyFormatError {
    /// The part of the file: `magic`, `version`, `header`, `descr`, `fortran_order`, `shape`, `data`.
    pub part: &'static str,
    pub expected: String,
    pub found: String,
}

impl fmt::Display for NpyFormatError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            ".npy {}: expected {}, found {}",
            self.part, self.expected, self.found
        )
    }
}

impl std::error::Error for NpyFormatError {}

fn format_err(
    part: &'static str,
    expected: impl Into<String>,
    found: impl Into<String>,
) -> NpyFormatError {
    NpyFormatError {
        part,
        expected: expected.into(),
        found: found.into(),
    }
}

// ---------------------------------------------------------------------------------------------
// Header: a Python dict literal such as `{'descr': '<f4', 'fortran_order': False, 'shape': (3, 4), }`.

/// The values that occur in `.npy` headers.
#[derive(Debug, Clone, PartialEq)]
enum PyValue {
    Str(String),
    Bool(bool),
    Int(u64),
    None,
    /// A tuple or a list.
    Seq(Vec<PyValue>),
    Dict(Vec<(String, PyValue)>),
}

struct HeaderParser<'a> {
    s: &'a [u8],
    i: usize,
}

impl<'a> HeaderParser<'a> {
    fn skip_ws(&mut self) {
        while self.i < self.s.len() && (self.s[self.i] as char).is_ascii_whitespace() {
            self.i += 1;
        }
    }

    fn peek(&mut self) -> Option<u8> {
        self.skip_ws();
        self.s.get(self.i).copied()
    }

    fn err(&self, expected: &str) -> NpyFormatError {
        let rest = String::from_utf8_lossy(&self.s[self.i.min(self.s.len())..]);
        let rest: String = rest.chars().take(30).collect();
        format_err(
            "header",
            format!("{expected} at byte {}", self.i),
            format!("`{rest}`"),
        )
    }

    fn expect(&mut self, c: u8) -> Result<(), NpyFormatError> {
        if self.peek() == Some(c) {
            self.i += 1;
            Ok(())
        } else {
            Err(self.err(&format!("`{}`", c as char)))
        }
    }

    fn value(&mut self) -> Result<PyValue, NpyFormatError> {
        match self.peek() {
            Some(b'\'') | Some(b'"') => self.string().map(PyValue::Str),
            Some(b'(') => self.seq(b'(', b')'),
            Some(b'[') => self.seq(b'[', b']'),
            Some(b'{') => self.dict(),
            Some(c) if c.is_ascii_digit() => self.int(),
            Some(c) if c.is_ascii_alphabetic() => self.word(),
            _ => Err(self.err("a value")),
        }
    }

    fn string(&mut self) -> Result<String, NpyFormatError> {
        let quote = self.s[self.i];
        self.i += 1;
        let start = self.i;
        while self.i < self.s.len() && self.s[self.i] != quote {
            self.i += 1;
        }
        if self.i >= self.s.len() {
            return Err(self.err("a closing quote"));
        }
        let text = String::from_utf8_lossy(&self.s[start..self.i]).into_owned();
        self.i += 1;
        Ok(text)
    }

    fn int(&mut self) -> Result<PyValue, NpyFormatError> {
        let start = self.i;
        while self.i < self.s.len() && self.s[self.i].is_ascii_digit() {
            self.i += 1;
        }
        // Python 2 headers may write `3L`.
        let digits = std::str::from_utf8(&self.s[start..self.i]).unwrap_or("");
        if self.s.get(self.i) == Some(&b'L') {
            self.i += 1;
        }
        digits
            .parse()
            .map(PyValue::Int)
            .map_err(|_| self.err("an integer"))
    }

    fn word(&mut self) -> Result<PyValue, NpyFormatError> {
        let start = self.i;
        while self.i < self.s.len() && self.s[self.i].is_ascii_alphanumeric() {
            self.i += 1;
        }
        match &self.s[start..self.i] {
            b"True" => Ok(PyValue::Bool(true)),
            b"False" => Ok(PyValue::Bool(false)),
            b"None" => Ok(PyValue::None),
            _ => {
                self.i = start;
                Err(self.err("True, False or None"))
            }
        }
    }

    fn seq(&mut self, open: u8, close: u8) -> Result<PyValue, NpyFormatError> {
        self.expect(open)?;
        let mut items = Vec::new();
        loop {
            if self.peek() == Some(close) {
                self.i += 1;
                return Ok(PyValue::Seq(items));
            }
            items.push(self.value()?);
            match self.peek() {
                Some(b',') => self.i += 1,
                Some(c) if c == close => {}
                _ => return Err(self.err(&format!("`,` or `{}`", close as char))),
            }
        }
    }

    fn dict(&mut self) -> Result<PyValue, NpyFormatError> {
        self.expect(b'{')?;
        let mut items = Vec::new();
        loop {
            match self.peek() {
                Some(b'}') => {
                    self.i += 1;
                    return Ok(PyValue::Dict(items));
                }
                Some(b'\'') | Some(b'"') => {}
                _ => return Err(self.err("a quoted key or `}`")),
            }
            let key = self.string()?;
            self.expect(b':')?;
            let value = self.value()?;
            items.push((key, value));
            match self.peek() {
                Some(b',') => self.i += 1,
                Some(b'}') => {}
                _ => return Err(self.err("`,` or `}`")),
            }
        }
    }
}

/// The three header fields.
struct Header {
    dtype: Dtype,
    shape: Vec<usize>,
}

fn parse_header(text: &[u8]) -> Result<Header, NpyFormatError> {
    let mut p = HeaderParser { s: text, i: 0 };
    let dict = match p.value()? {
        PyValue::Dict(d) => d,
        other => return Err(format_err("header", "a dict", format!("{other:?}"))),
    };
    let get = |k: &str| dict.iter().find(|(key, _)| key == k).map(|(_, v)| v);
    let descr = match get("descr") {
        Some(PyValue::Str(s)) => s.clone(),
        Some(other) => {
            return Err(format_err(
                "descr",
                "a simple dtype string such as '<f4'",
                format!("{other:?}"),
            ))
        }
        None => return Err(format_err("descr", "a `descr` entry", "none")),
    };
    let dtype = Dtype::from_descr(&descr).ok_or_else(|| {
        format_err(
            "descr",
            "one of '<f4', '<f8', '<i4', '<i8', '|b1' (little-endian)",
            format!("'{descr}'"),
        )
    })?;
    match get("fortran_order") {
        Some(PyValue::Bool(false)) => {}
        Some(PyValue::Bool(true)) => {
            return Err(format_err(
                "fortran_order",
                "False (C order; Fortran-order arrays are not supported, save with np.ascontiguousarray)",
                "True",
            ))
        }
        other => return Err(format_err("fortran_order", "True or False", format!("{other:?}"))),
    }
    let shape = match get("shape") {
        Some(PyValue::Seq(items)) => items
            .iter()
            .map(|v| match v {
                PyValue::Int(n) => Ok(*n as usize),
                other => Err(format_err(
                    "shape",
                    "a tuple of non-negative integers",
                    format!("{other:?}"),
                )),
            })
            .collect::<Result<Vec<_>, _>>()?,
        other => {
            return Err(format_err(
                "shape",
                "a tuple of non-negative integers",
                format!("{other:?}"),
            ))
        }
    };
    Ok(Header { dtype, shape })
}

// ---------------------------------------------------------------------------------------------
// Decoding and encoding.

/// Parses the bytes of a `.npy` file.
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
    let (len_bytes, header_start) = match major {
        1 => (2, 10),
        2 | 3 => (4, 12),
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
    let count: usize = header.shape.iter().product();
    let payload = &bytes[data_start..];
    let want = count * header.dtype.size();
    if payload.len() != want {
        return Err(format_err(
            "data",
            format!(
                "{want} bytes ({count} × {} for shape {:?})",
                header.dtype.descr(),
                header.shape
            ),
            format!("{} bytes", payload.len()),
        ));
    }
    let data = decode_payload(header.dtype, payload)?;
    Ok(NpyArray {
        shape: header.shape,
        data,
    })
}

fn decode_payload(dtype: Dtype, p: &[u8]) -> Result<NpyData, NpyFormatError> {
    Ok(match dtype {
        Dtype::F32 => NpyData::F32(
            p.chunks_exact(4)
                .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
                .collect(),
        ),
        Dtype::F64 => NpyData::F64(
            p.chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
                .collect(),
        ),
        Dtype::I32 => NpyData::I32(
            p.chunks_exact(4)
                .map(|c| i32::from_le_bytes(c.try_into().unwrap()))
                .collect(),
        ),
        Dtype::I64 => NpyData::I64(
            p.chunks_exact(8)
                .map(|c| i64::from_le_bytes(c.try_into().unwrap()))
                .collect(),
        ),
        Dtype::Bool => {
            if let Some(pos) = p.iter().position(|&b| b > 1) {
                return Err(format_err(
                    "data",
                    "bool bytes 0 or 1",
                    format!("{} at element {pos}", p[pos]),
                ));
            }
            NpyData::Bool(p.iter().map(|&b| b == 1).collect())
        }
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
    match data {
        NpyData::F32(v) => v
            .iter()
            .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        NpyData::F64(v) => v
            .iter()
            .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        NpyData::I32(v) => v
            .iter()
            .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        NpyData::I64(v) => v
            .iter()
            .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        NpyData::Bool(v) => out.extend(v.iter().map(|&b| u8::from(b))),
    }
}

// ---------------------------------------------------------------------------------------------
// Files.

fn io_err(path: &Path, source: std::io::Error) -> CoreError {
    CoreError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder is written, fsynced and
/// renamed over `path`, so a reader sees either the old file or the whole new one. The folder must exist.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CoreError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.subsec_nanos())
        .unwrap_or(0);
    let tmp = dir.join(format!(".{name}.tmp-{}-{nanos}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(io_err(path, e));
    }
    // Make the rename itself durable (best effort: not every platform can open a folder).
    if let Ok(d) = std::fs::File::open(&dir) {
        let _ = d.sync_all();
    }
    Ok(())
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
    write_atomic(path, &encode_npy(array))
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
    let file = std::fs::File::open(path).map_err(|e| io_err(path, e))?;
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
        let mut bytes = Vec::with_capacity(entry.size() as usize);
        entry
            .read_to_end(&mut bytes)
            .map_err(|e| CoreError::InvalidKey {
                path: path.to_path_buf(),
                key: key.clone(),
                expected: "a readable zip entry (stored or deflated)".into(),
                found: e.to_string(),
            })?;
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
    write_atomic(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_is_padded_to_64() {
        let a = NpyArray::from_f32(vec![2, 3], vec![0.0; 6]);
        let b = encode_npy(&a);
        assert_eq!(&b[..8], b"\x93NUMPY\x01\x00");
        let hl = u16::from_le_bytes([b[8], b[9]]) as usize;
        assert_eq!((10 + hl) % 64, 0);
        assert_eq!(b[10 + hl - 1], b'\n');
        let text = std::str::from_utf8(&b[10..10 + hl]).unwrap();
        assert!(
            text.starts_with("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }"),
            "{text}"
        );
    }

    #[test]
    fn one_and_zero_dimensional_shapes() {
        let a = NpyArray::from_f64(vec![3], vec![1.0, 2.0, 3.0]);
        assert!(header_text(&a).contains("'shape': (3,)"));
        let s = NpyArray::from_f64(vec![], vec![7.0]);
        assert!(header_text(&s).contains("'shape': ()"));
        assert_eq!(decode_npy(&encode_npy(&s)).unwrap(), s);
    }

    #[test]
    fn parses_python2_style_and_reordered_header() {
        let text = b"{'shape': (2L, 1L), 'fortran_order': False, 'descr': '<i8'}";
        let h = parse_header(text).unwrap();
        assert_eq!(h.shape, vec![2, 1]);
        assert_eq!(h.dtype, Dtype::I64);
    }
}
