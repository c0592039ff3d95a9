//! G1 joint position limits for clamping commanded targets.
//!
//! One source of truth: [`haic_core::robot::model::joint_ranges_rad`], the hinge ranges of the
//! robot model the simulator is built from (Unitree's `g1_29dof_rev_1_0`, as in mjlab's `g1.xml`;
//! the same numbers are in unitree_mujoco `g1_29dof.xml`, note §4). This module only adapts them
//! to `(lower, upper)` pairs and cross-checks them against the reference MJCF when it is present.
//! Canonical joint order ([`haic_core::robot::JOINT_NAMES`]).

use haic_core::robot::model::joint_ranges_rad;
use haic_core::robot::{JOINT_MOTORS, NUM_JOINTS};

/// `(lower, upper)` position limit per joint, rad, canonical order. `[29]`.
pub fn joint_limits_rad() -> [(f64, f64); NUM_JOINTS] {
    joint_ranges_rad().map(|[lo, hi]| (lo, hi))
}

/// `(lower, upper)` range a policy's position target is clamped to, rad, canonical order `[29]`:
/// each joint's limits widened by `2·effort/kp` (`kp` N·m/rad, canonical order; the joint's limits
/// alone where `kp ≤ 0`).
///
/// Training applies no clamp: the PD law `τ = kp·(q̂ − q) − kd·q̇`, clamped to ± the effort limit
/// `E`, acts on whatever target the policy sets, and a policy that grips an object sets targets
/// past a joint's limit to press it (the `default` student's box slips out of its hands at the lift
/// when its targets are clamped to the joint limits: docs/experiments/table_protocol_teachers.md).
/// This range still bounds every target, and for a joint inside its limits whose damping torque
/// is at most `E` (`|kd·q̇| ≤ E`) it applies the same torque as the target unclamped: a target
/// `q̂ ≥ hi + 2E/kp` gives `kp·(q̂ − q) − kd·q̇ ≥ 2E − E = E` before the torque clamp, clamped or
/// not, so `+E` after it (and symmetrically below `lo`).
pub fn policy_target_limits_rad(kp: &[f64; NUM_JOINTS]) -> [(f64, f64); NUM_JOINTS] {
    let lim = joint_limits_rad();
    std::array::from_fn(|j| {
        let (lo, hi) = lim[j];
        if kp[j] > 0.0 {
            let m = 2.0 * JOINT_MOTORS[j].effort_limit_nm() / kp[j];
            (lo - m, hi + m)
        } else {
            (lo, hi)
        }
    })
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

    /// The widened range by hand on one joint, and the torque it applies: the same as the
    /// unclamped target's wherever the joint is inside its limits and `|kd·q̇| ≤ E`.
    #[test]
    fn a_policy_target_clamp_leaves_the_pd_torque_unchanged() {
        use haic_core::robot::PD_GAINS;
        let kp = PD_GAINS.map(|g| g.kp);
        let (lim, wide) = (joint_limits_rad(), policy_target_limits_rad(&kp));
        // Hand value: joint 0 with kp = 40 and an effort limit E gives lo − E/20, hi + E/20.
        let mut k = kp;
        k[0] = 40.0;
        let e0 = JOINT_MOTORS[0].effort_limit_nm();
        let w0 = policy_target_limits_rad(&k)[0];
        assert!((w0.0 - (lim[0].0 - e0 / 20.0)).abs() < 1e-12);
        assert!((w0.1 - (lim[0].1 + e0 / 20.0)).abs() < 1e-12);
        // kp = 0: the joint's limits.
        k[0] = 0.0;
        assert_eq!(policy_target_limits_rad(&k)[0], lim[0]);
        for j in 0..NUM_JOINTS {
            let (e, kd) = (JOINT_MOTORS[j].effort_limit_nm(), PD_GAINS[j].kd);
            let tau = |qt: f64, q: f64, qd: f64| (kp[j] * (qt - q) - kd * qd).clamp(-e, e);
            let (lo, hi) = lim[j];
            for f in [0.0, 0.3, 0.7, 1.0] {
                let q = lo + f * (hi - lo);
                for s in [-1.0, -0.5, 0.0, 0.5, 1.0] {
                    let qd = s * e / kd.max(1e-9);
                    for qt in [hi + 10.0, hi + 1e3, lo - 10.0, lo - 1e3] {
                        let c = qt.clamp(wide[j].0, wide[j].1);
                        let (a, b) = (tau(c, q, qd), tau(qt, q, qd));
                        // Equal up to rounding at the boundary |kd·q̇| = E.
                        assert!(
                            (a - b).abs() <= 1e-9 * e,
                            "joint {j} q {q} qd {qd} target {qt}: {a} vs {b}"
                        );
                    }
                }
            }
            // Inside the joint's limits nothing changes.
            assert_eq!(
                ((lo + hi) / 2.0).clamp(wide[j].0, wide[j].1),
                (lo + hi) / 2.0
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
