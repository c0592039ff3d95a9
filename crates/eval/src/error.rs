//! The errors of `haic-eval`.

use std::path::PathBuf;

use thiserror::Error;

/// The Debian / Ubuntu packages of Mesa's headless EGL stack (software rendering included).
pub const GL_PACKAGES: &str = "libegl1 libegl-mesa0 libgl1-mesa-dri";

/// Everything that can go wrong while evaluating, rendering or sweeping a policy.
#[derive(Debug, Error)]
pub enum EvalError {
    /// Checkpoint, task or evaluation problems.
    #[error(transparent)]
    Learn(#[from] haic_learn::LearnError),
    /// Environment problems.
    #[error(transparent)]
    Env(#[from] haic_env::EnvError),
    /// No offscreen OpenGL context could be opened.
    #[error(
        "cannot open an offscreen OpenGL context through EGL ({detail}); install Mesa's EGL \
         stack (Debian/Ubuntu: `apt-get install {GL_PACKAGES}`), which renders in software \
         when there is no GPU"
    )]
    NoGl {
        /// What EGL / glutin reported.
        detail: String,
    },
    /// MuJoCo's renderer failed after the context was open.
    #[error("rendering failed: {0}")]
    Render(String),
    /// A file could not be written or read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The video encoder failed.
    #[error("video encoder {encoder}: {message}")]
    Encoder {
        /// `ffmpeg` or `gif`.
        encoder: &'static str,
        /// What went wrong.
        message: String,
    },
    /// A folder given as a training run is not one, or one of its files is malformed.
    #[error("{}: {message}", path.display())]
    Run {
        /// The folder or file.
        path: PathBuf,
        /// What was expected and found.
        message: String,
    },
    /// An option out of range.
    #[error("{what}: {message}")]
    Invalid {
        /// The option.
        what: String,
        /// What was expected and found.
        message: String,
    },
}

impl EvalError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        EvalError::Io {
            path: path.into(),
            source,
        }
    }
    pub(crate) fn invalid(what: impl Into<String>, message: impl Into<String>) -> Self {
        EvalError::Invalid {
            what: what.into(),
            message: message.into(),
        }
    }
}
