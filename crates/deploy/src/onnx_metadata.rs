//! The policy contract as ONNX `metadata_props`: what a deploy stack of another project needs to
//! run an exported model without our code (issue 28).
//!
//! Two forms side by side in every model [`crate::onnx`] writes:
//! - `haic_contract`: the whole [`PolicyContract`] as JSON (what `haic deploy` reads back).
//! - Flat keys, one value each, the spelling and layout mjlab's exporter writes
//!   (`mjlab/rl/exporter_utils.py`, `get_base_metadata` and `attach_metadata_to_onnx`: lists as
//!   comma-separated values), so that a loader written for mjlab or BeyondMimic policies finds
//!   `joint_names`, `joint_stiffness`, `joint_damping`, `default_joint_pos`, `action_scale` and
//!   `observation_names` where it looks. Numbers are written in Rust's shortest round-trip form
//!   (mjlab rounds to 3 decimals), so every value reads back bit-exact as f64.
//!
//! Orders: `joint_names`, `joint_stiffness` (N·m/rad), `joint_damping` (N·m·s/rad) and
//! `default_joint_pos` (rad) are `[29]` in the canonical order [`haic_core::robot::JOINT_NAMES`];
//! `action_joint_names` and `action_scale` (rad per unit action) are `[23]` in action order
//! ([`haic_core::robot::ACTION_JOINTS`]) — unlike mjlab, where every joint is an action joint.
//! `observation_names` / `observation_dims` list the `policy` group's terms in input order.

use crate::policy_contract::PolicyContract;

/// The key of the whole contract as JSON.
pub const CONTRACT_KEY: &str = "haic_contract";

/// Joins numbers as comma-separated shortest round-trip decimals (`1.5,-0.25,40`).
fn csv<T: std::fmt::Display>(values: impl IntoIterator<Item = T>) -> String {
    values
        .into_iter()
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join(",")
}

/// How a model's action becomes a joint target, in words, for `action_law`.
fn action_law(c: &PolicyContract) -> &'static str {
    match c.action_mapping {
        haic_core::contract::ActionMapping::DefaultOffset => {
            "target_rad[action_joint] = default_joint_pos[action_joint] + action_scale * action; \
             other joints hold default_joint_pos; PD torque = kp (target - q) - kd dq"
        }
        haic_core::contract::ActionMapping::Residual => {
            "target_rad[action_joint] = reference_joint_pos[frame][action_joint] + action_scale * \
             action (the clip's joints, haic_contract.reference); other joints hold \
             default_joint_pos; PD torque = kp (target - q) - kd dq"
        }
    }
}

/// The `(key, value)` pairs written as the model's `metadata_props`, in this order: the contract
/// JSON first, then the flat keys (module docs).
pub fn metadata_props(c: &PolicyContract) -> Vec<(String, String)> {
    let names = |idx: &[usize]| csv(idx.iter().map(|&j| c.joint_names[j].as_str()));
    let h = &c.history;
    let pairs: Vec<(&str, String)> = vec![
        (
            CONTRACT_KEY,
            serde_json::to_string(c).expect("the contract serializes"),
        ),
        ("format_version", c.format_version.to_string()),
        ("task", c.task.clone()),
        ("control_hz", c.control_hz.to_string()),
        ("joint_names", csv(c.joint_names.iter())),
        ("joint_stiffness", csv(c.kp.iter())),
        ("joint_damping", csv(c.kd.iter())),
        ("default_joint_pos", csv(c.default_joint_pos.iter())),
        ("action_joint_names", names(&c.action_joints)),
        ("action_joint_indices", csv(c.action_joints.iter())),
        ("action_scale", csv(c.action_scale.iter())),
        ("action_mapping", c.action_mapping.as_str().to_owned()),
        ("action_law", action_law(c).to_owned()),
        ("observation_dim", c.observation.dim.to_string()),
        (
            "observation_names",
            csv(c.observation.terms.iter().map(|t| t.name.as_str())),
        ),
        (
            "observation_dims",
            csv(c.observation.terms.iter().map(|t| t.size)),
        ),
        ("joint_pos_history", csv(h.joint_pos_history.iter())),
        ("prev_actions", h.prev_actions.to_string()),
        ("future_steps", csv(h.future_steps.iter())),
        ("normalizer_in_graph", c.normalizer.is_some().to_string()),
        ("reference_clip", c.reference.clip.clone()),
        ("reference_frames", c.reference.frames.to_string()),
    ];
    pairs.into_iter().map(|(k, v)| (k.to_owned(), v)).collect()
}

#[cfg(test)]
mod tests {
    use super::csv;

    #[test]
    fn csv_writes_shortest_round_trip_numbers() {
        assert_eq!(csv([1.5f64, -0.25, 40.0, 0.1]), "1.5,-0.25,40,0.1");
        let x = 0.1f64 + 0.2;
        assert_eq!(csv([x]).parse::<f64>().unwrap().to_bits(), x.to_bits());
        assert_eq!(csv(["a", "b"]), "a,b");
        assert_eq!(csv(Vec::<f64>::new()), "");
    }
}
