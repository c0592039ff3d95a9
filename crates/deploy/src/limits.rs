//! G1 joint position limits for clamping commanded targets.
//!
//! Source: the `range` attribute of each hinge in mjlab's `g1.xml` (Apache-2.0; Unitree's
//! `g1_29dof_rev_1_0` model; reference copy `shared/assets/reference/g1-mjlab/g1.xml`). The same
//! numbers are in unitree_mujoco `g1_29dof.xml` (note §4). Canonical joint order
//! ([`haic_core::robot::JOINT_NAMES`]).

use haic_core::robot::NUM_JOINTS;

/// `(lower, upper)` position limit per joint, rad, canonical order. `[29]`.
#[allow(clippy::approx_constant)] // the MJCF's rounded figures, not π/6 or π/3
pub const JOINT_LIMITS_RAD: [(f64, f64); NUM_JOINTS] = [
    (-2.5307, 2.8798),   // left_hip_pitch
    (-0.5236, 2.9671),   // left_hip_roll
    (-2.7576, 2.7576),   // left_hip_yaw
    (-0.087267, 2.8798), // left_knee
    (-0.87267, 0.5236),  // left_ankle_pitch
    (-0.2618, 0.2618),   // left_ankle_roll
    (-2.5307, 2.8798),   // right_hip_pitch
    (-2.9671, 0.5236),   // right_hip_roll
    (-2.7576, 2.7576),   // right_hip_yaw
    (-0.087267, 2.8798), // right_knee
    (-0.87267, 0.5236),  // right_ankle_pitch
    (-0.2618, 0.2618),   // right_ankle_roll
    (-2.618, 2.618),     // waist_yaw
    (-0.52, 0.52),       // waist_roll
    (-0.52, 0.52),       // waist_pitch
    (-3.0892, 2.6704),   // left_shoulder_pitch
    (-1.5882, 2.2515),   // left_shoulder_roll
    (-2.618, 2.618),     // left_shoulder_yaw
    (-1.0472, 2.0944),   // left_elbow
    (-1.97222, 1.97222), // left_wrist_roll
    (-1.61443, 1.61443), // left_wrist_pitch
    (-1.61443, 1.61443), // left_wrist_yaw
    (-3.0892, 2.6704),   // right_shoulder_pitch
    (-2.2515, 1.5882),   // right_shoulder_roll
    (-2.618, 2.618),     // right_shoulder_yaw
    (-1.0472, 2.0944),   // right_elbow
    (-1.97222, 1.97222), // right_wrist_roll
    (-1.61443, 1.61443), // right_wrist_pitch
    (-1.61443, 1.61443), // right_wrist_yaw
];

#[cfg(test)]
mod tests {
    use super::*;
    use haic_core::robot::{DEFAULT_JOINT_POS, JOINT_NAMES};

    #[test]
    fn default_pose_is_inside_the_limits() {
        for j in 0..NUM_JOINTS {
            let (lo, hi) = JOINT_LIMITS_RAD[j];
            assert!(lo < hi && (lo..=hi).contains(&DEFAULT_JOINT_POS[j]), "{}", JOINT_NAMES[j]);
        }
    }

    /// Cross-check against the reference MJCF when the shared assets are present (skipped otherwise).
    #[test]
    fn table_matches_the_reference_mjcf() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/assets/reference/g1-mjlab/g1.xml");
        let Ok(xml) = std::fs::read_to_string(path) else {
            eprintln!("skipped: {path} not present");
            return;
        };
        for (j, name) in JOINT_NAMES.iter().enumerate() {
            let at = xml.find(&format!("<joint name=\"{name}\"")).unwrap_or_else(|| panic!("{name} not in {path}"));
            let tag = &xml[at..at + xml[at..].find('>').unwrap()];
            let r = &tag[tag.find("range=\"").unwrap() + 7..];
            let r: Vec<f64> = r[..r.find('"').unwrap()].split_whitespace().map(|v| v.parse().unwrap()).collect();
            assert_eq!((r[0], r[1]), JOINT_LIMITS_RAD[j], "{name}");
        }
    }
}
