//! One simulated world: a compiled model, its data, and the PD loop between policy and physics.

use crate::pd::{ActionMap, PdController};
use crate::robot::RobotIndex;
use crate::SimError;
use haic_core::robot::{DEFAULT_JOINT_POS, NUM_JOINTS};
use mujoco_rs::prelude::*;
use std::sync::Arc;

/// Control decimation: physics substeps per control step (200 Hz / 50 Hz).
pub const DECIMATION: usize = 4;

/// A compiled scene: the shared model plus the robot's indices. Cheap to clone (an `Arc`).
#[derive(Clone)]
pub struct Scene {
    /// Human-readable model name (for errors and logs).
    pub name: String,
    /// The compiled MuJoCo model, shared by every environment of this variant.
    pub model: Arc<MjModel>,
    /// Where the robot lives in `model`.
    pub robot: RobotIndex,
}

impl Scene {
    /// Compiles MJCF text.
    pub fn from_xml(name: &str, xml: &str) -> Result<Self, SimError> {
        let model = MjModel::from_xml_string(xml).map_err(|e| SimError::Load {
            model: name.to_string(),
            message: format!("{e:?}"),
        })?;
        let robot = RobotIndex::new(&model, name)?;
        Ok(Self { name: name.to_string(), model: Arc::new(model), robot })
    }

    /// The G1 alone on flat ground.
    pub fn g1_flat() -> Result<Self, SimError> {
        Self::from_xml("haic_g1_flat", &crate::mjcf::g1_scene_xml())
    }
}

/// One environment's physics: data, PD parameters and the held joint target.
pub struct Sim {
    /// The scene this world was made from.
    pub scene: Scene,
    /// MuJoCo state.
    pub data: MjData<Arc<MjModel>>,
    /// PD gains of this robot (randomizable).
    pub pd: PdController,
    /// Action → target rule.
    pub action_map: ActionMap,
    /// Joint targets held during the current control step, rad `[29]`.
    pub target: [f64; NUM_JOINTS],
    q: [f64; NUM_JOINTS],
    qd: [f64; NUM_JOINTS],
    tau: [f64; NUM_JOINTS],
}

impl Sim {
    /// A world at MuJoCo's initial state with default gains and targets at the default pose.
    pub fn new(scene: &Scene) -> Self {
        let data = MjData::new(scene.model.clone());
        Self {
            scene: scene.clone(),
            data,
            pd: PdController::default(),
            action_map: ActionMap::default(),
            target: DEFAULT_JOINT_POS,
            q: [0.0; NUM_JOINTS],
            qd: [0.0; NUM_JOINTS],
            tau: [0.0; NUM_JOINTS],
        }
    }

    /// Joint positions, rad, canonical order `[29]`.
    pub fn joint_pos(&self, out: &mut [f64; NUM_JOINTS]) {
        let qpos = self.data.qpos();
        for (j, &a) in self.scene.robot.joint_qpos.iter().enumerate() {
            out[j] = qpos[a];
        }
    }

    /// Joint velocities, rad/s, canonical order `[29]`.
    pub fn joint_vel(&self, out: &mut [f64; NUM_JOINTS]) {
        let qvel = self.data.qvel();
        for (j, &a) in self.scene.robot.joint_qvel.iter().enumerate() {
            out[j] = qvel[a];
        }
    }

    /// Places the robot: root position (m, world), root quaternion (w first), joints (rad,
    /// canonical order), with zero velocity; then runs forward kinematics.
    pub fn set_robot_pose(&mut self, root_pos: [f64; 3], root_quat: [f64; 4], joints: &[f64; NUM_JOINTS]) {
        let r = self.scene.robot.clone();
        {
            let qpos = self.data.qpos_mut();
            qpos[r.root_qpos..r.root_qpos + 3].copy_from_slice(&root_pos);
            qpos[r.root_qpos + 3..r.root_qpos + 7].copy_from_slice(&root_quat);
            for (j, &a) in r.joint_qpos.iter().enumerate() {
                qpos[a] = joints[j];
            }
        }
        let qvel = self.data.qvel_mut();
        qvel[r.root_qvel..r.root_qvel + 6].fill(0.0);
        for &a in r.joint_qvel.iter() {
            qvel[a] = 0.0;
        }
        self.data.forward();
    }

    /// Puts the robot in the default pose with its soles on the ground at `xy` and targets at the
    /// default pose. Returns the pelvis height used, m.
    pub fn reset_default_standing(&mut self, xy: [f64; 2]) -> f64 {
        self.data.reset();
        self.set_robot_pose([xy[0], xy[1], 1.0], [1.0, 0.0, 0.0, 0.0], &DEFAULT_JOINT_POS);
        let sole = self.lowest_sole_z();
        let z = 1.0 - sole;
        self.set_robot_pose([xy[0], xy[1], z], [1.0, 0.0, 0.0, 0.0], &DEFAULT_JOINT_POS);
        self.target = DEFAULT_JOINT_POS;
        z
    }

    /// Height of the lowest corner of either foot box, m (world z).
    pub fn lowest_sole_z(&self) -> f64 {
        let model = &self.scene.model;
        let mut lo = f64::INFINITY;
        for &g in &self.scene.robot.foot_geoms {
            let c = self.data.geom_xpos()[g];
            let m = self.data.geom_xmat()[g];
            let h = model.geom_size()[g];
            for sx in [-1.0, 1.0] {
                for sy in [-1.0, 1.0] {
                    for sz in [-1.0, 1.0] {
                        let l = [sx * h[0], sy * h[1], sz * h[2]];
                        let z = c[2] + m[6] * l[0] + m[7] * l[1] + m[8] * l[2];
                        lo = lo.min(z);
                    }
                }
            }
        }
        lo
    }

    /// Sets the held targets from a policy action `[23]` through [`ActionMap`].
    pub fn set_action(&mut self, action: &[f32]) {
        self.joint_pos_into_scratch();
        let q = self.q;
        self.action_map.targets(action, &q, &mut self.target);
    }

    fn joint_pos_into_scratch(&mut self) {
        let qpos = self.data.qpos();
        for (j, &a) in self.scene.robot.joint_qpos.iter().enumerate() {
            self.q[j] = qpos[a];
        }
    }

    /// Computes PD torques from the current state and writes them to `ctrl`.
    #[inline]
    pub fn apply_pd(&mut self) {
        {
            let r = &self.scene.robot;
            let qpos = self.data.qpos();
            let qvel = self.data.qvel();
            for j in 0..NUM_JOINTS {
                self.q[j] = qpos[r.joint_qpos[j]];
                self.qd[j] = qvel[r.joint_qvel[j]];
            }
        }
        self.pd.torques(&self.target, &self.q, &self.qd, &mut self.tau);
        let act = self.scene.robot.actuator;
        let ctrl = self.data.ctrl_mut();
        for j in 0..NUM_JOINTS {
            ctrl[act[j]] = self.tau[j];
        }
    }

    /// Last PD torques, N·m `[29]`.
    pub fn torques(&self) -> &[f64; NUM_JOINTS] {
        &self.tau
    }

    /// One 50 Hz control step: [`DECIMATION`] physics substeps, PD recomputed before each.
    pub fn control_step(&mut self) -> Result<(), SimError> {
        for _ in 0..DECIMATION {
            self.apply_pd();
            self.data.step();
        }
        let r = &self.scene.robot;
        if !self.data.qpos()[r.root_qpos + 2].is_finite() {
            return Err(SimError::Diverged { time_s: self.data.time() });
        }
        Ok(())
    }

    /// Pelvis height, m (world z).
    pub fn pelvis_height(&self) -> f64 {
        self.data.xpos()[self.scene.robot.pelvis][2]
    }

    /// Sum of contact normal forces on the left and right foot geoms, N.
    pub fn foot_contact_forces(&self) -> [f64; 2] {
        let mut f = [0.0; 2];
        let feet = self.scene.robot.foot_geoms;
        for (i, c) in self.data.contact().iter().enumerate() {
            for (k, &g) in feet.iter().enumerate() {
                if c.geom[0] as usize == g || c.geom[1] as usize == g {
                    f[k] += self.data.contact_force(i)[0].abs();
                }
            }
        }
        f
    }
}
