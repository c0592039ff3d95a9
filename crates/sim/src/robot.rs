//! Where the G1's joints, bodies and geoms live inside a compiled MuJoCo model.

use crate::SimError;
use haic_core::robot::model::{FOOT_COLLIDERS, HAND_COLLIDERS, WRIST_COLLIDERS};
use haic_core::robot::{JOINT_NAMES, NUM_JOINTS, NUM_TRACKED_BODIES, TRACKED_BODY_NAMES};

use mujoco_rs::prelude::*;

/// Indices of the robot in a compiled model. Arrays are in the canonical joint order and the
/// clips' tracked-body order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RobotIndex {
    /// `qpos` address of the floating base (3 position + 4 quaternion, w first).
    pub root_qpos: usize,
    /// `qvel` address of the floating base (3 linear, world frame; 3 angular, body frame).
    pub root_qvel: usize,
    /// `qpos` address per joint `[29]`.
    pub joint_qpos: [usize; NUM_JOINTS],
    /// `qvel` address per joint `[29]`.
    pub joint_qvel: [usize; NUM_JOINTS],
    /// Actuator id per joint `[29]`.
    pub actuator: [usize; NUM_JOINTS],
    /// Body id per tracked body `[28]`.
    pub tracked_body: [usize; NUM_TRACKED_BODIES],
    /// Body id of the pelvis.
    pub pelvis: usize,
    /// Geom ids of the left and right foot soles.
    pub foot_geoms: [usize; 2],
    /// Geom ids of the left and right hands.
    pub hand_geoms: [usize; 2],
    /// Wrist collider geoms `[left, right]`.
    pub wrist_geoms: [usize; 2],
    /// Body ids of the left and right ankle-roll links.
    pub foot_bodies: [usize; 2],
    /// Every geom id that belongs to the robot (pelvis subtree).
    pub robot_geoms: Vec<usize>,
}

fn id(
    model: &MjModel,
    name: &str,
    obj: MjtObjBase,
    kind: &'static str,
    model_name: &str,
) -> Result<usize, SimError> {
    model
        .name_to_id(obj, name)
        .ok_or_else(|| SimError::MissingName {
            model: model_name.to_string(),
            kind,
            name: name.to_string(),
        })
}

impl RobotIndex {
    /// Looks every robot name up in `model`; fails naming the first one that is missing.
    pub fn new(model: &MjModel, model_name: &str) -> Result<Self, SimError> {
        let root = id(
            model,
            "floating_base_joint",
            MjtObjBase::mjOBJ_JOINT,
            "joint",
            model_name,
        )?;
        let mut joint_qpos = [0; NUM_JOINTS];
        let mut joint_qvel = [0; NUM_JOINTS];
        let mut actuator = [0; NUM_JOINTS];
        for (j, name) in JOINT_NAMES.iter().enumerate() {
            let jid = id(model, name, MjtObjBase::mjOBJ_JOINT, "joint", model_name)?;
            joint_qpos[j] = model.jnt_qposadr()[jid] as usize;
            joint_qvel[j] = model.jnt_dofadr()[jid] as usize;
            actuator[j] = id(
                model,
                name,
                MjtObjBase::mjOBJ_ACTUATOR,
                "actuator",
                model_name,
            )?;
        }
        let mut tracked_body = [0; NUM_TRACKED_BODIES];
        for (b, name) in TRACKED_BODY_NAMES.iter().enumerate() {
            tracked_body[b] = id(model, name, MjtObjBase::mjOBJ_BODY, "body", model_name)?;
        }
        let pelvis = tracked_body[0];
        let g = |n: &str| id(model, n, MjtObjBase::mjOBJ_GEOM, "geom", model_name);
        let foot_geoms = [g(FOOT_COLLIDERS[0])?, g(FOOT_COLLIDERS[1])?];
        let hand_geoms = [g(HAND_COLLIDERS[0])?, g(HAND_COLLIDERS[1])?];
        let wrist_geoms = [g(WRIST_COLLIDERS[0])?, g(WRIST_COLLIDERS[1])?];
        let foot_bodies = [tracked_body[6], tracked_body[12]];
        let rootid = model.body_rootid();
        let robot_geoms = (0..model.ffi().ngeom as usize)
            .filter(|&gi| rootid[model.geom_bodyid()[gi] as usize] as usize == pelvis)
            .collect();
        Ok(Self {
            root_qpos: model.jnt_qposadr()[root] as usize,
            root_qvel: model.jnt_dofadr()[root] as usize,
            joint_qpos,
            joint_qvel,
            actuator,
            tracked_body,
            pelvis,
            foot_geoms,
            hand_geoms,
            wrist_geoms,
            foot_bodies,
            robot_geoms,
        })
    }
}

/// Whether body `body` of `model` is `root` or one of its descendants.
pub fn in_subtree(model: &MjModel, body: usize, root: usize) -> bool {
    let parent = model.body_parentid();
    let mut x = body;
    loop {
        if x == root {
            return true;
        }
        if x == 0 {
            return false;
        }
        x = parent[x] as usize;
    }
}

/// The bodies of `model` in the subtree rooted at `root` (itself included), in body order.
pub fn body_subtree(model: &MjModel, root: usize) -> Vec<usize> {
    (0..model.ffi().nbody as usize)
        .filter(|&b| in_subtree(model, b, root))
        .collect()
}
