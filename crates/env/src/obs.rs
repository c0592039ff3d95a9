//! The observation layout: three flat `f32` groups (four with `dynamics_to_actor = false`),
//! each a list of named terms.
//!
//! * `policy` — what the deployed student may see (paper table, "Proprioception"): noisy
//!   proprioception (IMU angular velocity and gravity, joint encoders), previous actions,
//!   reference phase, future reference joints and keypoint positions, reference contact
//!   positions with their masks, canonical point clouds. Every term is computable on the robot
//!   from the IMU, the encoders, the last actions and the clip: reference positions are in the
//!   *reference* frame (origin under the reference root at the current frame, z = 0, axes by the
//!   reference heading), as HDMI does. `[num_envs, policy_dim]`.
//! * `privileged` — what only the simulator knows (paper table, "Privileged"): clean histories,
//!   root linear velocity, key body velocities and heights, future reference root state, current
//!   vs reference differences, each object's state relative to the robot root (with linear and
//!   angular acceleration), with `privileged_object_points` each object's points posed by its true
//!   pose in the root frame, applied actions and torques, randomized dynamics parameters (with
//!   `[observation] dynamics_to_actor`, the default). The teacher's actor reads
//!   `policy ++ privileged`, the critic `policy ++ privileged ++ dynamics`.
//!   `[num_envs, privileged_dim]`.
//! * `dynamics` — the critic's only (`dynamics_to_actor = false`: the paper's "implicitly
//!   observed by the critic", the authors' privileged group has none): the episode's randomized
//!   dynamics parameters, `dynamics_params` `[num_envs, n_dyn]`, noise-free, in
//!   `haic_env::randomize::DrTargets::privileged_names` order. Without terms (width 0) by
//!   default, where `privileged` ends with them instead.
//! * `world_model` — the regression target of the dynamics-aware world model: per object, its
//!   state in the robot root frame, clean. `[num_envs, 21 · num_objects]`.
//!
//! Frames: "yaw frame" = origin at the robot's pelvis, axes rotated by the pelvis heading only;
//! "root frame" = the pelvis frame (full orientation). Rotations as 6 numbers are the first two
//! columns of the rotation matrix. Joint arrays are in the canonical order; action arrays in the
//! action order (`haic_core::robot::ACTION_JOINTS`).

use crate::config::TaskConfig;
use haic_core::contract::{proprio_terms, reference_terms};
use haic_core::robot::{NUM_ACTIONS, NUM_JOINTS};
use serde::Serialize;

// The contract's numbers and term type, defined once in `haic_core::contract` (re-exported here
// for the crates that name them through haic-env).
use haic_core::contract::{ObsTerm, OBJECT_STATE_DIM, POINTS_PER_OBJECT};

/// A group: ordered terms.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ObsGroup {
    pub name: &'static str,
    pub terms: Vec<ObsTerm>,
}

impl ObsGroup {
    /// Total size.
    pub fn dim(&self) -> usize {
        self.terms.iter().map(|t| t.size).sum()
    }

    /// Whether the group has no terms (the default `dynamics` group).
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }
}

/// The groups of a task.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ObsLayout {
    pub policy: ObsGroup,
    pub privileged: ObsGroup,
    pub world_model: ObsGroup,
    /// The critic-only dynamics parameters; no terms unless `dynamics_to_actor = false`.
    #[serde(skip_serializing_if = "ObsGroup::is_empty")]
    pub dynamics: ObsGroup,
}

fn t(name: impl Into<String>, size: usize) -> ObsTerm {
    ObsTerm {
        name: name.into(),
        size,
    }
}

impl ObsLayout {
    /// The layout for a config, `n_obj` clip objects (dynamic and static), `k` keypoints and
    /// `n_dyn` randomized dynamics parameters.
    pub fn new(cfg: &TaskConfig, n_obj: usize, k: usize, n_dyn: usize) -> Self {
        let o = &cfg.observation;
        let f = o.future_steps.len();
        let h = o.privileged_history;
        // The deployable group: the contract's terms (the artifact lists the same).
        let mut policy = proprio_terms(o.joint_pos_history.len(), o.prev_actions);
        policy.extend(reference_terms(f, k, n_obj, o.point_cloud));
        let mut privileged = vec![
            t("clean_ang_vel_history", 3 * h),
            t("clean_gravity_history", 3 * h),
            t("clean_joint_pos_history", NUM_JOINTS * h),
            t("clean_joint_vel", NUM_JOINTS),
            t("root_lin_vel", 3),
            t("feet_lin_vel", 6),
            t("body_heights", 4),
            t("ref_root_future_global", 9 * f),
            t("ref_diff_local", 12 * k),
        ];
        for i in 0..n_obj {
            privileged.push(t(format!("object_state_{i}"), OBJECT_STATE_DIM));
        }
        if o.privileged_object_points {
            for i in 0..n_obj {
                privileged.push(t(format!("object_points_{i}"), 3 * POINTS_PER_OBJECT));
            }
        }
        privileged.push(t("applied_torque", NUM_JOINTS));
        privileged.push(t("applied_action", NUM_ACTIONS));
        let mut dynamics = Vec::new();
        if o.dynamics_to_actor {
            privileged.push(t("dynamics_params", n_dyn));
        } else {
            dynamics.push(t("dynamics_params", n_dyn));
        }
        let world_model = (0..n_obj)
            .map(|i| t(format!("object_state_{i}"), OBJECT_STATE_DIM))
            .collect();
        Self {
            policy: ObsGroup {
                name: "policy",
                terms: policy,
            },
            privileged: ObsGroup {
                name: "privileged",
                terms: privileged,
            },
            world_model: ObsGroup {
                name: "world_model",
                terms: world_model,
            },
            dynamics: ObsGroup {
                name: "dynamics",
                terms: dynamics,
            },
        }
    }

    /// The task's groups in layout order, what a listing shows: `policy`, `privileged` and
    /// `world_model` always (a task without objects has an empty `world_model`), then `dynamics`
    /// only where `dynamics_to_actor = false` gives it terms (as the layout's JSON does).
    pub fn groups(&self) -> Vec<&ObsGroup> {
        let mut g = vec![&self.policy, &self.privileged, &self.world_model];
        if !self.dynamics.is_empty() {
            g.push(&self.dynamics);
        }
        g
    }
}

/// Sequential writer of one group's row that checks term sizes in debug builds.
pub(crate) struct Writer<'a> {
    buf: &'a mut [f32],
    pos: usize,
}

impl<'a> Writer<'a> {
    pub(crate) fn new(buf: &'a mut [f32]) -> Self {
        Self { buf, pos: 0 }
    }
    #[inline]
    pub(crate) fn push(&mut self, x: f64) {
        self.buf[self.pos] = x as f32;
        self.pos += 1;
    }
    #[inline]
    pub(crate) fn push3(&mut self, v: [f64; 3]) {
        self.push(v[0]);
        self.push(v[1]);
        self.push(v[2]);
    }
    pub(crate) fn finish(self, what: &str) {
        assert_eq!(
            self.pos,
            self.buf.len(),
            "{what}: wrote {} of {} values",
            self.pos,
            self.buf.len()
        );
    }
}
