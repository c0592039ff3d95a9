//! How a 23-D action becomes 29 joint targets: the rule the simulator's PD actuation
//! (`haic_sim::pd::ActionMap`) and the robot-side runtime apply, and the artifact states.

use serde::{Deserialize, Serialize};

/// How a 23-D action becomes 29 joint targets.
///
/// * `DefaultOffset` — `q_target = q_default + scale ⊙ a` (HDMI, BeyondMimic and the HAIC
///   authors' MuJoCo deploy script `deploy_haic.py`, whose action is mapped back to 29 joints with
///   `target = action·scale + default`). This is what the paper's code implies, and our default.
/// * `Residual` — `q_target = q_t + scale ⊙ a`, with `q_t` the measured joint positions at the
///   start of the control step: the formula the paper's text writes ("Action Space").
///
/// Wrist joints (not commanded) always target their default. Serialized (artifact JSON) as
/// `default_offset` / `residual`, the config spelling.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionMapping {
    #[default]
    DefaultOffset,
    Residual,
}

impl ActionMapping {
    /// Parses `default_offset` or `residual` (haic-env's `sim.action_mapping`).
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "default_offset" => Some(Self::DefaultOffset),
            "residual" => Some(Self::Residual),
            _ => None,
        }
    }
    /// The config spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::DefaultOffset => "default_offset",
            Self::Residual => "residual",
        }
    }
}
