//! The crate's error type.

use std::path::PathBuf;

/// Failures of training, checkpointing, evaluation.
#[derive(Debug, thiserror::Error)]
pub enum LearnError {
    /// The task could not be built or stepped.
    #[error(transparent)]
    Env(#[from] haic_env::EnvError),
    /// Network construction or checkpoint (de)serialization failed.
    #[error(transparent)]
    Nn(#[from] haic_nn::NnError),
    /// File I/O failed.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A configuration value is out of its domain.
    #[error("invalid configuration: {0}")]
    Config(String),
    /// A checkpoint does not fit the task or this build (names the differing item).
    #[error("checkpoint {path}: {message}")]
    Contract {
        /// The checkpoint.
        path: PathBuf,
        /// What differs.
        message: String,
    },
    /// No checkpoint where one was expected.
    #[error("no checkpoint found in {0}")]
    NoCheckpoint(PathBuf),
    /// A metadata document could not be (de)serialized.
    #[error("{what}: {message}")]
    Format {
        /// Which document.
        what: String,
        /// The parser's message.
        message: String,
    },
    /// Training diverged (non-finite loss or parameters).
    #[error("training diverged at iteration {iteration}: {message}")]
    Diverged {
        /// Iteration.
        iteration: u64,
        /// What became non-finite.
        message: String,
    },
}

impl LearnError {
    pub(crate) fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> LearnError {
        let path = path.into();
        move |source| LearnError::Io { path, source }
    }
}
