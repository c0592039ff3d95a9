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
use std::fmt;
use std::io::{Read, Write};
use std::path::Path;

use crate::error::CoreError;

const MAGIC: &[u8; 6] = b"\x93NUMPY";
/// The data of a written file starts at a multiple of this many bytes (NumPy's choice).
const HEADER_ALIGN: usize = 64;
/// Deepest nesting of tuples, lists and dicts accepted in a header (NumPy's own headers nest 2
/// deep); bounds the parser's recursion on untrusted bytes.
pub const MAX_HEADER_DEPTH: usize = 8;
/// The dtypes the reader accepts, as written in errors.
const SUPPORTED_DESCR: &str =
    "a plain numeric dtype: byte order '<', '>', '|' or '=' and one of f4, f8, i1, i2, i4, i8, u1, u2, u4, u8, b1 (or '?')";

/// Element type of an array, by its NumPy `descr` (the byte order of the file is not part of it:
/// arrays are held in this machine's order and written little-endian).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dtype {
    /// `<f4`
    F32,
    /// `<f8`
    F64,
    /// `|i1`
    I8,
    /// `<i2`
    I16,
    /// `<i4`
    I32,
    /// `<i8`
    I64,
    /// `|u1`
    U8,
    /// `<u2`
    U16,
    /// `<u4`
    U32,
    /// `<u8`
    U64,
    /// `|b1`
    Bool,
}

impl Dtype {
    /// The NumPy `descr` string the writer uses, e.g. `"<f4"`.
    pub fn descr(self) -> &'static str {
        match self {
            Dtype::F32 => "<f4",
            Dtype::F64 => "<f8",
            Dtype::I8 => "|i1",
            Dtype::I16 => "<i2",
            Dtype::I32 => "<i4",
            Dtype::I64 => "<i8",
            Dtype::U8 => "|u1",
            Dtype::U16 => "<u2",
            Dtype::U32 => "<u4",
            Dtype::U64 => "<u8",
            Dtype::Bool => "|b1",
        }
    }

    /// Bytes per element.
    pub fn size(self) -> usize {
        match self {
            Dtype::I8 | Dtype::U8 | Dtype::Bool => 1,
            Dtype::I16 | Dtype::U16 => 2,
            Dtype::F32 | Dtype::I32 | Dtype::U32 => 4,
            Dtype::F64 | Dtype::I64 | Dtype::U64 => 8,
        }
    }

    /// Whether this is `F32` or `F64`.
    pub fn is_float(self) -> bool {
        matches!(self, Dtype::F32 | Dtype::F64)
    }

    /// The dtype of a `descr` string in any byte order, if supported (see [`parse_descr`]).
    pub fn from_descr(descr: &str) -> Option<Dtype> {
        parse_descr(descr).ok().map(|(d, _)| d)
    }
}

/// Byte order of the elements in a file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ByteOrder {
    Little,
    Big,
}

impl ByteOrder {
    /// This machine's byte order (what NumPy's `=` means).
    pub fn native() -> ByteOrder {
        if cfg!(target_endian = "big") {
            ByteOrder::Big
        } else {
            ByteOrder::Little
        }
    }
}

/// Parses a NumPy `descr` string such as `'<f4'`, `'>i2'`, `'|b1'` or `'?'` into the dtype and the
/// byte order of the file's elements. The error names `descr`, what is accepted and, for the types
/// that are refused on purpose, why.
pub fn parse_descr(descr: &str) -> Result<(Dtype, ByteOrder), NpyFormatError> {
    if descr == "?" {
        return Ok((Dtype::Bool, ByteOrder::native()));
    }
    let refuse = |why: &str| format_err("descr", SUPPORTED_DESCR, format!("'{descr}' ({why})"));
    let (order, rest) = match descr.as_bytes().first() {
        Some(b'<') => (ByteOrder::Little, &descr[1..]),
        Some(b'>') => (ByteOrder::Big, &descr[1..]),
        Some(b'|') | Some(b'=') => (ByteOrder::native(), &descr[1..]),
        _ => (ByteOrder::native(), descr),
    };
    let Some(kind) = rest.chars().next() else {
        return Err(refuse("no type"));
    };
    let size = &rest[kind.len_utf8()..];
    let dtype = match (kind, size) {
        ('f', "4") => Dtype::F32,
        ('f', "8") => Dtype::F64,
        ('i', "1") => Dtype::I8,
        ('i', "2") => Dtype::I16,
        ('i', "4") => Dtype::I32,
        ('i', "8") => Dtype::I64,
        ('u', "1") => Dtype::U8,
        ('u', "2") => Dtype::U16,
        ('u', "4") => Dtype::U32,
        ('u', "8") => Dtype::U64,
        ('b', "1") | ('?', "") => Dtype::Bool,
        ('f', _) => return Err(refuse("half or extended precision floats are not read")),
        ('c', _) => {
            return Err(refuse(
                "complex numbers are not read: no clip quantity is complex",
            ))
        }
        ('O', _) => {
            return Err(refuse(
                "object arrays are pickles, refused as NumPy refuses them without allow_pickle",
            ))
        }
        ('U' | 'S' | 'a' | 'V', _) => return Err(refuse("strings and raw bytes are not numbers")),
        ('M' | 'm', _) => return Err(refuse("datetimes are not read")),
        _ => return Err(refuse("not a NumPy type string")),
    };
    Ok((dtype, order))
}

/// One element type of [`NpyData`]: its size and how it is read and written.
trait Elem: Copy {
    const SIZE: usize;
    /// Reads one element from exactly `SIZE` bytes in `order`.
    fn read(bytes: &[u8], order: ByteOrder) -> Self;
    /// Appends the element little-endian.
    fn write_le(self, out: &mut Vec<u8>);
    fn to_f64(self) -> f64;
}

macro_rules! numeric_elem {
    ($($t:ty),*) => {$(
        impl Elem for $t {
            const SIZE: usize = std::mem::size_of::<$t>();
            fn read(bytes: &[u8], order: ByteOrder) -> Self {
                let mut a = [0u8; std::mem::size_of::<$t>()];
                a.copy_from_slice(bytes);
                match order {
                    ByteOrder::Little => <$t>::from_le_bytes(a),
                    ByteOrder::Big => <$t>::from_be_bytes(a),
                }
            }
            fn write_le(self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
            fn to_f64(self) -> f64 {
                self as f64
            }
        }
    )*};
}
numeric_elem!(f32, f64, i8, i16, i32, i64, u8, u16, u32, u64);

impl Elem for bool {
    const SIZE: usize = 1;
    fn read(bytes: &[u8], _: ByteOrder) -> Self {
        bytes[0] == 1
    }
    fn write_le(self, out: &mut Vec<u8>) {
        out.push(u8::from(self));
    }
    fn to_f64(self) -> f64 {
        if self {
            1.0
        } else {
            0.0
        }
    }
}

fn read_elems<T: Elem>(payload: &[u8], order: ByteOrder) -> Vec<T> {
    payload
        .chunks_exact(T::SIZE)
        .map(|c| T::read(c, order))
        .collect()
}

/// The elements of an array, flat, in C (row-major) order.
#[derive(Debug, Clone, PartialEq)]
pub enum NpyData {
    F32(Vec<f32>),
    F64(Vec<f64>),
    I8(Vec<i8>),
    I16(Vec<i16>),
    I32(Vec<i32>),
    I64(Vec<i64>),
    U8(Vec<u8>),
    U16(Vec<u16>),
    U32(Vec<u32>),
    U64(Vec<u64>),
    Bool(Vec<bool>),
}

/// Applies `$e` to the vector `$v` of every variant of an [`NpyData`] (an expression of one type).
macro_rules! each_data {
    ($data:expr, $v:ident => $e:expr) => {
        match $data {
            NpyData::F32($v) => $e,
            NpyData::F64($v) => $e,
            NpyData::I8($v) => $e,
            NpyData::I16($v) => $e,
            NpyData::I32($v) => $e,
            NpyData::I64($v) => $e,
            NpyData::U8($v) => $e,
            NpyData::U16($v) => $e,
            NpyData::U32($v) => $e,
            NpyData::U64($v) => $e,
            NpyData::Bool($v) => $e,
        }
    };
}

/// Maps every variant's vector `$v` through `$e` into the same variant.
macro_rules! map_data {
    ($data:expr, $v:ident => $e:expr) => {
        match $data {
            NpyData::F32($v) => NpyData::F32($e),
            NpyData::F64($v) => NpyData::F64($e),
            NpyData::I8($v) => NpyData::I8($e),
            NpyData::I16($v) => NpyData::I16($e),
            NpyData::I32($v) => NpyData::I32($e),
            NpyData::I64($v) => NpyData::I64($e),
            NpyData::U8($v) => NpyData::U8($e),
            NpyData::U16($v) => NpyData::U16($e),
            NpyData::U32($v) => NpyData::U32($e),
            NpyData::U64($v) => NpyData::U64($e),
            NpyData::Bool($v) => NpyData::Bool($e),
        }
    };
}

impl NpyData {
    /// The elements of `dtype` read from `payload` (a whole number of elements) in `order`.
    fn decode(dtype: Dtype, payload: &[u8], order: ByteOrder) -> NpyData {
        match dtype {
            Dtype::F32 => NpyData::F32(read_elems(payload, order)),
            Dtype::F64 => NpyData::F64(read_elems(payload, order)),
            Dtype::I8 => NpyData::I8(read_elems(payload, order)),
            Dtype::I16 => NpyData::I16(read_elems(payload, order)),
            Dtype::I32 => NpyData::I32(read_elems(payload, order)),
            Dtype::I64 => NpyData::I64(read_elems(payload, order)),
            Dtype::U8 => NpyData::U8(read_elems(payload, order)),
            Dtype::U16 => NpyData::U16(read_elems(payload, order)),
            Dtype::U32 => NpyData::U32(read_elems(payload, order)),
            Dtype::U64 => NpyData::U64(read_elems(payload, order)),
            Dtype::Bool => NpyData::Bool(read_elems(payload, order)),
        }
    }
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
            NpyData::I8(_) => Dtype::I8,
            NpyData::I16(_) => Dtype::I16,
            NpyData::I32(_) => Dtype::I32,
            NpyData::I64(_) => Dtype::I64,
            NpyData::U8(_) => Dtype::U8,
            NpyData::U16(_) => Dtype::U16,
            NpyData::U32(_) => Dtype::U32,
            NpyData::U64(_) => Dtype::U64,
            NpyData::Bool(_) => Dtype::Bool,
        }
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        each_data!(&self.data, v => v.len())
    }

    /// Whether the array has no elements.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The elements converted to `f64` (bool → 0/1; 64-bit integers beyond 2⁵³ lose precision).
    pub fn to_f64_vec(&self) -> Vec<f64> {
        each_data!(&self.data, v => v.iter().map(|&x| x.to_f64()).collect())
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

    /// Rows `rows` along the first axis (same dtype; shape `[rows.len(), …]`). `None` for a
    /// 0-dimensional array or rows outside `0..shape[0]`.
    pub fn slice_rows(&self, rows: std::ops::Range<usize>) -> Option<NpyArray> {
        let first = *self.shape.first()?;
        if rows.start > rows.end || rows.end > first {
            return None;
        }
        let width: usize = self.shape[1..].iter().product();
        let mut shape = self.shape.clone();
        shape[0] = rows.len();
        let (a, b) = (rows.start * width, rows.end * width);
        Some(NpyArray {
            shape,
            data: map_data!(&self.data, v => v[a..b].to_vec()),
        })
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
    /// Open tuples, lists and dicts around the current position.
    depth: usize,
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
        if matches!(self.peek(), Some(b'(' | b'[' | b'{')) && self.depth >= MAX_HEADER_DEPTH {
            return Err(self.err(&format!("at most {MAX_HEADER_DEPTH} nested brackets")));
        }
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
        self.depth += 1;
        let mut items = Vec::new();
        loop {
            if self.peek() == Some(close) {
                self.i += 1;
                self.depth -= 1;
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
        self.depth += 1;
        let mut items = Vec::new();
        loop {
            match self.peek() {
                Some(b'}') => {
                    self.i += 1;
                    self.depth -= 1;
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
    order: ByteOrder,
    fortran: bool,
    shape: Vec<usize>,
}

fn parse_header(text: &[u8]) -> Result<Header, NpyFormatError> {
    let mut p = HeaderParser {
        s: text,
        i: 0,
        depth: 0,
    };
    let dict = match p.value()? {
        PyValue::Dict(d) => d,
        other => return Err(format_err("header", "a dict", format!("{other:?}"))),
    };
    let get = |k: &str| dict.iter().find(|(key, _)| key == k).map(|(_, v)| v);
    let (dtype, order) = match get("descr") {
        Some(PyValue::Str(s)) => parse_descr(s)?,
        Some(PyValue::Seq(_)) => {
            return Err(format_err(
                "descr",
                SUPPORTED_DESCR,
                "a list (a structured or record dtype; save each field as its own array)",
            ))
        }
        Some(other) => return Err(format_err("descr", SUPPORTED_DESCR, format!("{other:?}"))),
        None => return Err(format_err("descr", "a `descr` entry", "none")),
    };
    let fortran = match get("fortran_order") {
        Some(PyValue::Bool(b)) => *b,
        other => {
            return Err(format_err(
                "fortran_order",
                "True or False",
                format!("{other:?}"),
            ))
        }
    };
    let shape = match get("shape") {
        Some(PyValue::Seq(items)) => items
            .iter()
            .map(|v| match v {
                PyValue::Int(n) => usize::try_from(*n).map_err(|_| {
                    format_err("shape", "dimensions that fit in usize", n.to_string())
                }),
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
    Ok(Header {
        dtype,
        order,
        fortran,
        shape,
    })
}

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
