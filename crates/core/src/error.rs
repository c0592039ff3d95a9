//! The one error enum of `haic-core`.

use std::path::PathBuf;

/// Every failure `haic-core` reports. Messages name the file, the field (or key) and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum CoreError {
    /// Reading or writing a file failed at the OS level.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A file was read but its content is not what was expected.
    #[error("{path}: field `{field}`: expected {expected}, found {found}")]
    Invalid {
        path: PathBuf,
        field: String,
        expected: String,
        found: String,
    },
    /// An entry (array key) of an archive such as a `.npz` file is missing or not what was expected.
    #[error("{path}: key `{key}`: expected {expected}, found {found}")]
    InvalidKey {
        path: PathBuf,
        key: String,
        expected: String,
        found: String,
    },
    /// A name (joint, body) is not part of the model it was looked up in.
    #[error("unknown {kind} name `{name}` (known: {known})")]
    UnknownName {
        kind: &'static str,
        name: String,
        known: String,
    },
}
