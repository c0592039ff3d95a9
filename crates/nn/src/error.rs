//! The crate's single error type.

use thiserror::Error;

/// Errors from construction, checkpoint (de)serialization and file I/O.
///
/// Mismatched slice lengths in the hot compute paths (forward, backward, Adam) are
/// programming errors and panic instead; each such function documents it under `# Panics`.
#[derive(Debug, Error)]
pub enum NnError {
    /// A network or component was configured with invalid sizes or settings.
    #[error("invalid configuration: {0}")]
    InvalidConfig(String),
    /// The byte stream does not start with the checkpoint magic header.
    #[error("not a haic-nn checkpoint: bad magic header {found:?}")]
    BadMagic {
        /// The first bytes found.
        found: Vec<u8>,
    },
    /// The checkpoint was written by an unsupported format version.
    #[error(
        "unsupported checkpoint format version {found} (this build reads version {supported})"
    )]
    UnsupportedVersion {
        /// Version in the file.
        found: u32,
        /// Version this build reads.
        supported: u32,
    },
    /// The byte stream ended early.
    #[error(
        "checkpoint truncated: needed {needed} more bytes at offset {offset} while reading {what}"
    )]
    Truncated {
        /// What was being read.
        what: String,
        /// Byte offset where reading failed.
        offset: usize,
        /// Bytes still needed.
        needed: usize,
    },
    /// The stored checksum does not match the contents.
    #[error("checkpoint checksum mismatch: stored {stored:#018x}, computed {computed:#018x}")]
    Checksum {
        /// Checksum stored in the file.
        stored: u64,
        /// Checksum of the bytes read.
        computed: u64,
    },
    /// The checkpoint is structurally invalid (bad dtype tag, duplicate name, trailing bytes, ...).
    #[error("malformed checkpoint: {0}")]
    Malformed(String),
    /// A tensor required for loading is absent.
    #[error("tensor `{0}` missing from checkpoint")]
    MissingTensor(String),
    /// A tensor was stored with another element type than expected.
    #[error("tensor `{name}`: stored as {found}, expected {expected}")]
    DtypeMismatch {
        /// Tensor name.
        name: String,
        /// Expected dtype.
        expected: &'static str,
        /// Stored dtype.
        found: &'static str,
    },
    /// A tensor's shape differs from the shape of the object being loaded into.
    #[error("tensor `{name}`: shape {found:?} in checkpoint, expected {expected:?}")]
    ShapeMismatch {
        /// Tensor name.
        name: String,
        /// Shape of the receiving object.
        expected: Vec<usize>,
        /// Shape in the checkpoint.
        found: Vec<usize>,
    },
    /// A tensor with this name was already added to the checkpoint.
    #[error("tensor `{0}` added twice to checkpoint")]
    DuplicateTensor(String),
    /// File I/O failed.
    #[error("i/o error on {path}: {source}")]
    Io {
        /// File path.
        path: String,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
}

/// Result alias for this crate.
pub type Result<T, E = NnError> = std::result::Result<T, E>;
