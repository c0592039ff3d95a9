//! The one error enum of `haic-bridge`.

use haic_deploy::DeployError;
use haic_sim::SimError;

/// Failures of the sim bridge. Messages name the part that failed.
#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    /// Building or stepping the MuJoCo scene failed.
    #[error("sim bridge: simulation: {0}")]
    Sim(#[from] SimError),
    /// The robot-side link (DDS or loopback) failed.
    #[error("sim bridge: link: {0}")]
    Link(#[from] DeployError),
    /// A configuration value is out of range.
    #[error("sim bridge config: field `{field}`: {reason}")]
    Config { field: &'static str, reason: String },
}
