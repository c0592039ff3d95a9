//! The one error enum of `haic-sim`.

/// Failures while building or running a MuJoCo scene.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// MuJoCo rejected a model.
    #[error("MuJoCo could not load model `{model}`: {message}")]
    Load { model: String, message: String },
    /// A name the scene must contain is missing from the compiled model.
    #[error("model `{model}` has no {kind} named `{name}`")]
    MissingName {
        model: String,
        kind: &'static str,
        name: String,
    },
    /// A buffer handed in has the wrong length.
    #[error("{what}: expected length {expected}, found {found}")]
    Length {
        what: &'static str,
        expected: usize,
        found: usize,
    },
    /// An object the task brings (an MJCF file or the clip's points) could not be built.
    #[error("object `{object}` from {file}: {message}")]
    ObjectAsset {
        object: String,
        file: String,
        message: String,
    },
    /// The clip's object joints and the MJCF objects' joints differ (the message lists both).
    #[error("object joints do not match: {message}")]
    JointMismatch { message: String },
    /// A clip did not load or does not fit the scene.
    #[error(transparent)]
    Clip(#[from] haic_core::CoreError),
    /// The simulation produced non-finite numbers.
    #[error("simulation diverged (non-finite state) at t = {time_s} s")]
    Diverged { time_s: f64 },
    /// MuJoCo raised an instability warning during a step (see [`crate::SimWarning`]); after a
    /// bad position, velocity or acceleration it has reset its data, so the state no longer
    /// continues the previous one. `time_s` is the simulated time the step started at.
    #[error("simulation unstable in the step from t = {time_s} s: {warning}")]
    Unstable {
        warning: crate::SimWarning,
        time_s: f64,
    },
}
