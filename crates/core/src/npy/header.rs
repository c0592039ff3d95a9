//! The `.npy` header: a Python dict literal such as
//! `{'descr': '<f4', 'fortran_order': False, 'shape': (3, 4), }`, parsed into [`Header`].

use super::format::*;

/// The values that occur in `.npy` headers.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum PyValue {
    Str(String),
    Bool(bool),
    Int(u64),
    None,
    /// A tuple or a list.
    Seq(Vec<PyValue>),
    Dict(Vec<(String, PyValue)>),
}

pub(super) struct HeaderParser<'a> {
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
pub(super) struct Header {
    pub(super) dtype: Dtype,
    pub(super) order: ByteOrder,
    pub(super) fortran: bool,
    pub(super) shape: Vec<usize>,
}

pub(super) fn parse_header(text: &[u8]) -> Result<Header, NpyFormatError> {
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
