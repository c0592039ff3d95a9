//! The `.npy` format's vocabulary: its constants, the element types ([`Dtype`], [`ByteOrder`],
//! `descr` parsing), arrays ([`NpyArray`], [`NpyData`]) and [`NpyFormatError`].

use std::fmt;

pub(super) const MAGIC: &[u8; 6] = b"\x93NUMPY";
/// The data of a written file starts at a multiple of this many bytes (NumPy's choice).
pub(super) const HEADER_ALIGN: usize = 64;
/// Deepest nesting of tuples, lists and dicts accepted in a header (NumPy's own headers nest 2
/// deep); bounds the parser's recursion on untrusted bytes.
pub const MAX_HEADER_DEPTH: usize = 8;
/// The dtypes the reader accepts, as written in errors.
pub(super) const SUPPORTED_DESCR: &str =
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
pub(super) trait Elem: Copy {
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

pub(super) fn read_elems<T: Elem>(payload: &[u8], order: ByteOrder) -> Vec<T> {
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
pub(super) use each_data;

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
    pub(super) fn decode(dtype: Dtype, payload: &[u8], order: ByteOrder) -> NpyData {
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

pub(super) fn format_err(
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
