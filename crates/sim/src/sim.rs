//! One simulated world: a compiled model, its data, and the PD loop between policy and physics.

use crate::pd::{ActionMap, PdController};
use crate::robot::RobotIndex;
use crate::SimError;
use haic_core::robot::{DEFAULT_JOINT_POS, NUM_JOINTS};
use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_model::traits::ModelType;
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
        Ok(Self {
            name: name.to_string(),
            model: Arc::new(model),
            robot,
        })
    }

    /// Wraps an already compiled model (e.g. from an mjSpec with attached objects).
    pub fn from_model(name: &str, model: MjModel) -> Result<Self, SimError> {
        let robot = RobotIndex::new(&model, name)?;
        Ok(Self {
            name: name.to_string(),
            model: Arc::new(model),
            robot,
        })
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
    pub fn set_robot_pose(
        &mut self,
        root_pos: [f64; 3],
        root_quat: [f64; 4],
        joints: &[f64; NUM_JOINTS],
    ) {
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
        self.set_robot_pose(
            [xy[0], xy[1], 1.0],
            [1.0, 0.0, 0.0, 0.0],
            &DEFAULT_JOINT_POS,
        );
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
        self.pd
            .torques(&self.target, &self.q, &self.qd, &mut self.tau);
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
    /// Fails with [`SimError::Unstable`] when MuJoCo warned of a bad state or control in one of
    /// them (and reset its data), with [`SimError::Diverged`] when the root went non-finite.
    pub fn control_step(&mut self) -> Result<(), SimError> {
        for _ in 0..DECIMATION {
            self.apply_pd();
            let time_s = self.data.time();
            self.data.step();
            if let Some(warning) = take_instability(&mut self.data) {
                return Err(SimError::Unstable { warning, time_s });
            }
        }
        let r = &self.scene.robot;
        if !self.data.qpos()[r.root_qpos + 2].is_finite() {
            return Err(SimError::Diverged {
                time_s: self.data.time(),
            });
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

/// MuJoCo's warnings that mean a step's physics cannot be trusted, as counted in
/// `mjData.warning` since the counters were last cleared (see [`take_instability`]).
///
/// When `mj_step` finds a NaN, ±∞ or huge value (|x| > 1e10) in `qpos`, `qvel` or `qacc` it prints
/// a warning ("Nan, Inf or huge value in QACC at DOF …. The simulation is unstable.") and, unless
/// the model disables auto-reset, calls `mj_resetData`: the robot is back at its initial pose with
/// time 0, and a check on finite positions never fires. The counter of that warning is increased
/// after the reset, so it survives it. A bad value in `ctrl` makes MuJoCo zero every control for
/// that step (no reset).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SimWarning {
    /// `mjWARN_BADQPOS` count (bad position: data reset).
    pub bad_qpos: u32,
    /// `mjWARN_BADQVEL` count (bad velocity: data reset).
    pub bad_qvel: u32,
    /// `mjWARN_BADQACC` count (bad acceleration, the usual sign of an unstable step: data reset).
    pub bad_qacc: u32,
    /// `mjWARN_BADCTRL` count (bad control: all controls zeroed for the step, no reset).
    pub bad_ctrl: u32,
    /// The DOF (or actuator, for `bad_ctrl`) MuJoCo named in the most recent of these warnings.
    pub last_index: i32,
}

impl SimWarning {
    /// Whether MuJoCo reset its data (a bad position, velocity or acceleration).
    pub fn reset(&self) -> bool {
        self.bad_qpos + self.bad_qvel + self.bad_qacc > 0
    }
}

impl std::fmt::Display for SimWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut parts = Vec::new();
        for (n, what) in [
            (self.bad_qpos, "QPOS"),
            (self.bad_qvel, "QVEL"),
            (self.bad_qacc, "QACC"),
            (self.bad_ctrl, "CTRL"),
        ] {
            if n > 0 {
                parts.push(format!("{n}× NaN/Inf/huge value in {what}"));
            }
        }
        write!(
            f,
            "MuJoCo: {} (last at index {})",
            parts.join(", "),
            self.last_index
        )?;
        if self.reset() {
            write!(
                f,
                "; the simulation was unstable and MuJoCo reset its state"
            )?;
        }
        Ok(())
    }
}

/// Reads MuJoCo's instability warnings (bad `qpos`, `qvel`, `qacc`, `ctrl`) from `data` and clears
/// their counters; `None` when none was raised since the last call (or the last reset). Call it
/// after `mj_step`: a reported reset means `data` no longer continues the previous state. Reads
/// and writes four pairs of integers; allocates nothing.
pub fn take_instability<M: ModelType>(data: &mut MjData<M>) -> Option<SimWarning> {
    const KINDS: [MjtWarning; 4] = [
        MjtWarning::mjWARN_BADQPOS,
        MjtWarning::mjWARN_BADQVEL,
        MjtWarning::mjWARN_BADQACC,
        MjtWarning::mjWARN_BADCTRL,
    ];
    let w = data.warning();
    let n = KINDS.map(|k| w[k as usize].number.max(0) as u32);
    if n.iter().all(|&c| c == 0) {
        return None;
    }
    // The index of the last kind raised, in the order MuJoCo checks them within a step
    // (position, velocity, control, acceleration).
    let last = [2, 3, 1, 0]
        .iter()
        .map(|&i| KINDS[i])
        .find(|&k| w[k as usize].number > 0)
        .map_or(-1, |k| w[k as usize].lastinfo);
    let out = SimWarning {
        bad_qpos: n[0],
        bad_qvel: n[1],
        bad_qacc: n[2],
        bad_ctrl: n[3],
        last_index: last,
    };
    let w = data.warning_mut();
    for k in KINDS {
        w[k as usize].number = 0;
        w[k as usize].lastinfo = 0;
    }
    Some(out)
}
