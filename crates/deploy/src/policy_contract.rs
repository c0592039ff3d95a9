//! The deployable policy's **contract** ([`PolicyContract`]): everything a consumer must agree on
//! to feed the network and use its output (observation terms, history, joint order, action
//! mapping and scale, PD gains, network shape, normalizer, reference table, a student's world
//! model). Serialized as the artifact's `contract.json` tensor ([`crate::artifact`]) and as
//! `policy.json` beside the ONNX file ([`crate::onnx`]).

use haic_core::contract::{ActionMapping, ObsTerm, ReferenceObject};
use serde::{Deserialize, Serialize};

/// The `policy` observation group.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObservationSpec {
    /// Always `policy`.
    pub group: String,
    /// Total size (= the actor's input).
    pub dim: usize,
    /// The terms in order.
    pub terms: Vec<ObsTerm>,
    /// Offset of the first reference term (`ref_phase`) in the row.
    pub reference_offset: usize,
}

/// History configuration (haic-env `[observation]`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct HistorySpec {
    /// Joint-position history steps, 0 = now (paper: `[0, 1, 2, 3, 4, 8]`).
    pub joint_pos_history: Vec<usize>,
    /// Previous actions in the observation (paper: 3).
    pub prev_actions: usize,
    /// Future reference frames (HDMI: `[1, 2, 8, 16, 32]`).
    pub future_steps: Vec<usize>,
    /// History ring length: a step `h` reads `min(h, history_ring − 1)` back ([`haic_core::contract::HISTORY_RING`]).
    pub history_ring: usize,
}

/// The actor network's shape.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct NetworkSpec {
    /// `[in, h1, …, 23]`.
    pub sizes: Vec<usize>,
    /// `elu`.
    pub hidden_activation: String,
    /// `identity` (the output is the Gaussian's mean action).
    pub output_activation: String,
}

/// The observation normalizer: `x ← clamp((x − mean)/(std + eps), ±clip)`; mean and variance in
/// the `norm.*` tensors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NormalizerSpec {
    pub eps: f64,
    /// `None`: no clamp.
    pub clip: Option<f32>,
}

/// The reference table's description.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceSpec {
    /// The clip it was built from (e.g. `embedded:default`, `haic-motions/push_cart`).
    pub clip: String,
    /// Clip frames `T`.
    pub frames: usize,
    /// Frame-dependent values per frame (`reference.table` is `[T, dim]`).
    pub dim: usize,
    /// Frame-independent values (`reference.static`).
    pub static_dim: usize,
    /// Keypoint body names (informational; the table is already computed).
    pub keypoints: Vec<String>,
    /// The objects (informational).
    pub objects: Vec<ReferenceObject>,
}

/// Everything a consumer must agree on to feed the network and use its output. Serialized as
/// the `contract.json` tensor and as `policy.json` beside the ONNX file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyContract {
    /// [`crate::artifact::ARTIFACT_FORMAT`].
    pub format: String,
    /// [`crate::artifact::ARTIFACT_VERSION`].
    pub format_version: u32,
    /// The task the policy was trained on.
    pub task: String,
    /// Policy rate, Hz (50).
    pub control_hz: f64,
    pub observation: ObservationSpec,
    pub history: HistorySpec,
    /// Joint order of every `[29]` array (must equal `haic_core::robot::JOINT_NAMES`).
    pub joint_names: Vec<String>,
    /// Canonical indices of the 23 action joints, in action order (must equal `ACTION_JOINTS`).
    pub action_joints: Vec<usize>,
    pub action_mapping: ActionMapping,
    /// rad per unit action, action order `[23]`.
    pub action_scale: Vec<f64>,
    /// Default pose, rad `[29]` (observations are `q − default`; wrists target it).
    pub default_joint_pos: Vec<f64>,
    /// PD stiffness, N·m/rad `[29]`.
    pub kp: Vec<f64>,
    /// PD damping, N·m·s/rad `[29]`.
    pub kd: Vec<f64>,
    pub network: NetworkSpec,
    /// `None`: the network reads the raw observation.
    pub normalizer: Option<NormalizerSpec>,
    pub reference: ReferenceSpec,
    /// A student: its world model, which turns the normalized observation into the latent the
    /// actor reads after it (`network.sizes[0]` = `observation.dim + student.latent_dim`);
    /// absent for a policy that reads the observation alone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub student: Option<crate::student::StudentSpec>,
}

impl PolicyContract {
    /// The contract as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("the contract serializes")
    }
}
