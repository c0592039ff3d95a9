//! G1 joint position limits for clamping commanded targets.
//!
//! One source of truth: [`haic_core::robot::model::joint_ranges_rad`], the hinge ranges of the
//! robot model the simulator is built from (Unitree's `g1_29dof_rev_1_0`, as in mjlab's `g1.xml`;
//! the same numbers are in unitree_mujoco `g1_29dof.xml`, note §4). This module only adapts them
//! to `(lower, upper)` pairs and cross-checks them against the reference MJCF when it is present.
//! Canonical joint order ([`haic_core::robot::JOINT_NAMES`]).

use haic_core::robot::model::joint_ranges_rad;
use haic_core::robot::NUM_JOINTS;

/// `(lower, upper)` position limit per joint, rad, canonical order. `[29]`.
pub fn joint_limits_rad() -> [(f64, f64); NUM_JOINTS] {
    joint_ranges_rad().map(|[lo, hi]| (lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;
    use haic_core::robot::{DEFAULT_JOINT_POS, JOINT_NAMES};

    #[test]
    fn default_pose_is_inside_the_limits() {
        let lim = joint_limits_rad();
        for j in 0..NUM_JOINTS {
            let (lo, hi) = lim[j];
            assert!(
                lo < hi && (lo..=hi).contains(&DEFAULT_JOINT_POS[j]),
                "{}",
                JOINT_NAMES[j]
            );
        }
    }

    /// Cross-check against the reference MJCF when the shared assets are present (skipped otherwise).
    #[test]
    fn table_matches_the_reference_mjcf() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../../shared/assets/reference/g1-mjlab/g1.xml"
        );
        let Ok(xml) = std::fs::read_to_string(path) else {
            eprintln!("skipped: {path} not present");
            return;
        };
        let lim = joint_limits_rad();
        for (j, name) in JOINT_NAMES.iter().enumerate() {
            let at = xml
                .find(&format!("<joint name=\"{name}\""))
                .unwrap_or_else(|| panic!("{name} not in {path}"));
            let tag = &xml[at..at + xml[at..].find('>').unwrap()];
            let r = &tag[tag.find("range=\"").unwrap() + 7..];
            let r: Vec<f64> = r[..r.find('"').unwrap()]
                .split_whitespace()
                .map(|v| v.parse().unwrap())
                .collect();
            assert_eq!((r[0], r[1]), lim[j], "{name}");
        }
    }
}
