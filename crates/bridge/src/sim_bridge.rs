//! [`SimBridge`]: our MuJoCo G1 behaving like the robot behind `rt/lowcmd` / `rt/lowstate`.
//!
//! **Rates.** One bridge step ([`SimBridge::step`], [`SimConfig::period_s`], default 2 ms = the
//! 500 Hz at which the G1 publishes its state) is [`SimConfig::substeps`] physics steps of
//! [`SimConfig::physics_dt_s`] (default 8 × 0.25 ms = 4 kHz). The bridge's model gets that
//! timestep; training's scenes keep [`haic_sim::mjcf::PHYSICS_DT_S`] = 5 ms (the bridge does not
//! share its model with `haic-env`). Before every physics step the latest accepted `LowCmd` is
//! applied as the Unitree motor law (note §2.1; unitree_mujoco's bridge, note §3.4)
//!
//! `τ_j = tau_j + kp_j·(q̂_j − q_j) + kd_j·(dq̂_j − dq_j)`, clamped to ± the joint's effort limit
//! ([`haic_core::robot::JOINT_MOTORS`]`[j].effort_limit_nm()`),
//!
//! **Why 4 kHz: the gains a command may carry.** The law is explicit: τ is computed from the state
//! at the start of a physics step and held through it. With joint inertia matrix `M` and time
//! step `h`, the damping term alone changes a joint velocity per step by the factor `1 − h·kd/I`,
//! where `I` is the joint's effective inertia; it flips the velocity's sign every step once
//! `h·kd/I > 1` and grows without bound beyond 2. `M` is the links' inertia plus the diagonal of
//! the rotor armatures `a_j`, so `I ≥ a_j` and a bound that holds for every pose is
//!
//! `kd_j ≤ a_j / h` (no overshoot in one step; [`kd_bound`]),
//!
//! and with stiffness, the semi-implicit Euler step stays stable while
//! `h²·kp_j/a_j + 2·h·kd_j/a_j < 4`. The lightest armature is the 5020's, 0.00361 kg·m² (shoulders,
//! elbows, wrist roll), then the 4010's, 0.00425 (wrist pitch, yaw). At 5 ms (one motor-law
//! evaluation per 200 Hz step, as before) the bound is kd ≤ 0.72 on those joints: kd = 3 already
//! chattered at the torque limit and deploy's Damping (kd = 8) flailed 19–20 joints (issue 14). At
//! 0.25 ms it is kd ≤ 14.4 on the 5020 joints, 17.0 on the 4010s, 28.9 on the ankles and waist
//! roll/pitch, 40.7 on hip pitch/yaw and waist yaw, 100 on hip roll and knees: above every gain
//! the deploy side sends (Damping kd 8, unitree_rl_lab's kd 10, the paper's PD kd ≤ 6.3), and the
//! stiffness condition holds for kp up to 2·a/h² ≥ 115 000 N·m/rad. A command above the bound is
//! still applied (the real motor board runs far faster); the test
//! `damping_sweep_is_calm_on_every_joint` sweeps kd ∈ {1, 3, 8, bound} on every joint.
//!
//! for the 29 joints in motor slots `0..29` (canonical order = SDK motor index, note §4); slots
//! `29..35` are ignored. The torques go to `ctrl[scene.robot.actuator[j]]`. A slot with
//! `mode == 0` (motor disabled) gives zero torque; before the first command every torque is zero
//! (a hoisted robot that was just switched on hangs limp). The latest command is held until the
//! next one, however long that takes (as unitree_mujoco does).
//!
//! Commands are accepted only with a valid CRC when `require_cmd_crc` (default true: unitree_mujoco
//! does not check it, but a controller that sends bad CRCs would be ignored by the robot's motor
//! board) and only with `mode_pr == 0` (PR, series pitch/roll: the AB mode of the parallel
//! linkages is not modelled).
//!
//! **MuJoCo's silent reset.** When a physics step produces a NaN, ±∞ or huge value in the state or
//! its acceleration, MuJoCo warns and resets its data (the robot back at its initial pose, time
//! 0), so a finite-state check would never fire. After every physics step the bridge reads
//! MuJoCo's warning counters ([`haic_sim::take_instability`]); on any warning it stops with
//! [`haic_sim::SimError::Unstable`] and counts it in [`BridgeStats::sim_unstable`].
//!
//! The `LowState` ([`SimBridge::state`]) carries, in slots `0..29`, joint `q` (rad), `dq` (rad/s),
//! `ddq` (rad/s², MuJoCo's `qacc`) and `tau_est` (the torque applied, N·m); the IMU is the pelvis
//! (the G1's `imu_state` is the pelvis IMU, note §2.1): quaternion `(w, x, y, z)` of the pelvis
//! free joint, gyroscope = the free joint's angular velocity, which MuJoCo keeps in the body frame
//! (`qvel[3..6]`), accelerometer = specific force in the body frame `Rᵀ(a − g)` with `a` the free
//! joint's world-frame linear acceleration, and roll/pitch/yaw (ZYX) of the quaternion.
//! `tick = round(time / 1 ms)` and `mode_machine = 5` (29-DoF G1), as unitree_mujoco's bridge.
//! The CRC is set on every state.
//!
//! **Virtual gantry.** A real G1 is started hoisted. With [`GantryConfig`] the scene gets a mocap
//! body and a `weld` equality constraint that holds the pelvis at a fixed pose (its initial one:
//! upright, soles `hoist_clearance_m` above the floor). MuJoCo's constraint solver makes the hold
//! implicit, so it is stable however light the pelvis (3.8 kg, ~0.01 kg·m²) and however limp the
//! limbs; `solref` sets its softness. [`SimBridge::release_gantry`] switches it off. This is
//! stiffer than unitree_mujoco's elastic band (a spring on position only) on purpose: the pelvis
//! IMU stays level, so the tip-over rule of the FSM does not fire while the robot is on the gantry.

use std::sync::Arc;

use haic_core::robot::{model, JOINT_MOTORS, NUM_JOINTS};
use haic_deploy::hg::{LowCmd, LowState, MODE_PR_PR, WIRELESS_REMOTE_LEN};
use haic_sim::mjcf::{scene_xml, SceneExtras};
use haic_sim::mujoco_rs::prelude::*;
use haic_sim::robot::RobotIndex;
use haic_sim::scene::{asset_body, default_placement, task_objects, Asset};
use haic_sim::{take_instability, Scene, Sim, SimError};

use crate::BridgeError;

/// `mode_machine` the bridge reports: 5 = 29-DoF G1 (unitree_mujoco, note §2.1).
pub const MODE_MACHINE_G1_29DOF: u8 = 5;

/// Name of the gantry's mocap body and weld constraint in the bridge's scene.
pub const GANTRY_NAME: &str = "haic_gantry";

/// Default bridge physics step, s (4 kHz; see the module doc for why).
pub const BRIDGE_PHYSICS_DT_S: f64 = 0.000_25;
/// Default physics steps per bridge step (8 × 0.25 ms = 2 ms, 500 Hz states).
pub const BRIDGE_SUBSTEPS: u32 = 8;

/// The largest kd, N·m·s/rad, per joint (canonical order) for which the explicit motor law at
/// physics step `dt_s` never reverses a joint's velocity within one step, whatever the pose:
/// `a_j / dt` with `a_j` the rotor armature (a lower bound of the joint's effective inertia).
pub fn kd_bound(dt_s: f64) -> [f64; NUM_JOINTS] {
    JOINT_MOTORS.map(|m| m.armature() / dt_s)
}

/// The virtual gantry: a weld of the pelvis to a fixed world pose.
#[derive(Debug, Clone, PartialEq)]
pub struct GantryConfig {
    /// MuJoCo `solref` of the weld: `[timeconst s, dampratio]` (default `[0.02, 1]`, MuJoCo's
    /// default; larger timeconst = softer). timeconst must be ≥ 2 physics steps.
    pub solref: [f64; 2],
}

impl Default for GantryConfig {
    fn default() -> Self {
        Self {
            solref: [0.02, 1.0],
        }
    }
}

/// What the simulated robot is and how it starts.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// `None`: the G1 alone on flat ground; `Some(task)`: the task's scene with its objects at
    /// their default placements (`haic_sim::scene::task_scene_default`).
    pub task: Option<String>,
    /// Hoist the robot on a virtual gantry (default on).
    pub gantry: Option<GantryConfig>,
    /// Joint positions at start, rad, canonical order `[29]` (default all 0: hanging straight).
    pub initial_joint_pos: [f64; NUM_JOINTS],
    /// Height of the lowest sole corner above the floor at start, m (default 0.10).
    pub hoist_clearance_m: f64,
    /// `LowState.mode_machine` (default 5).
    pub mode_machine: u8,
    /// Drop commands whose CRC is wrong (default true).
    pub require_cmd_crc: bool,
    /// Physics time step of the bridge's model, s (default [`BRIDGE_PHYSICS_DT_S`]); in
    /// (0, 0.005]. The motor law is evaluated before every physics step.
    pub physics_dt_s: f64,
    /// Physics steps per bridge step (default [`BRIDGE_SUBSTEPS`]); ≥ 1.
    pub substeps: u32,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            task: None,
            gantry: Some(GantryConfig::default()),
            initial_joint_pos: [0.0; NUM_JOINTS],
            hoist_clearance_m: 0.10,
            mode_machine: MODE_MACHINE_G1_29DOF,
            require_cmd_crc: true,
            physics_dt_s: BRIDGE_PHYSICS_DT_S,
            substeps: BRIDGE_SUBSTEPS,
        }
    }
}

impl SimConfig {
    /// Duration of one bridge step (one state published), s: `physics_dt_s · substeps`.
    pub fn period_s(&self) -> f64 {
        self.physics_dt_s * self.substeps as f64
    }

    /// Checks ranges; the error names the field.
    pub fn validate(&self) -> Result<(), BridgeError> {
        let bad = |field, reason: String| Err(BridgeError::Config { field, reason });
        if !(self.hoist_clearance_m.is_finite() && (0.0..=1.0).contains(&self.hoist_clearance_m)) {
            return bad(
                "hoist_clearance_m",
                format!("must be in [0, 1] m, got {}", self.hoist_clearance_m),
            );
        }
        if !(self.physics_dt_s.is_finite() && self.physics_dt_s > 0.0 && self.physics_dt_s <= 0.005)
        {
            return bad(
                "physics_dt_s",
                format!("must be in (0, 0.005] s, got {}", self.physics_dt_s),
            );
        }
        if self.substeps == 0 {
            return bad("substeps", "must be ≥ 1".into());
        }
        if let Some(g) = &self.gantry {
            let min = 2.0 * self.physics_dt_s;
            if !(g.solref[0] >= min && g.solref[1] > 0.0 && g.solref.iter().all(|v| v.is_finite()))
            {
                return bad(
                    "gantry.solref",
                    format!(
                        "need timeconst ≥ {min} s and dampratio > 0, got {:?}",
                        g.solref
                    ),
                );
            }
        }
        for (j, ([lo, hi], q)) in model::joint_ranges_rad()
            .iter()
            .zip(&self.initial_joint_pos)
            .enumerate()
        {
            if !(lo..=hi).contains(&q) {
                return bad(
                    "initial_joint_pos",
                    format!("joint {j}: {q} outside [{lo}, {hi}]"),
                );
            }
        }
        Ok(())
    }
}

/// Counters of one bridge.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BridgeStats {
    /// Bridge steps taken (each [`SimConfig::substeps`] physics steps).
    pub steps: u64,
    /// Physics steps taken.
    pub physics_steps: u64,
    /// Physics steps after which MuJoCo reported an instability (the bridge stops at the first).
    pub sim_unstable: u64,
    /// Commands accepted (applied from then on).
    pub cmds_accepted: u64,
    /// Commands dropped for a wrong CRC.
    pub cmds_bad_crc: u64,
    /// Commands dropped for `mode_pr != 0`.
    pub cmds_bad_mode_pr: u64,
    /// States published (counted by the run loop).
    pub states_published: u64,
    /// Times the real-time pacer fell behind by more than 5 steps and restarted its schedule.
    pub overruns: u64,
}

/// The simulated G1 with the Unitree low-level interface.
pub struct SimBridge {
    /// The MuJoCo world (its PD fields are unused: the bridge applies the LowCmd motor law).
    pub sim: Sim,
    cfg: SimConfig,
    effort_nm: [f64; NUM_JOINTS],
    gantry_eq: Option<usize>,
    cmd: LowCmd,
    have_cmd: bool,
    tau: [f64; NUM_JOINTS],
    state: LowState,
    remote: [u8; WIRELESS_REMOTE_LEN],
    stats: BridgeStats,
}

fn scene_with_gantry(cfg: &SimConfig) -> Result<Scene, BridgeError> {
    let (name, mut extras) = match &cfg.task {
        None => ("haic_g1_flat_bridge".to_string(), SceneExtras::default()),
        Some(task) => {
            let objs = task_objects(task).ok_or_else(|| SimError::MissingName {
                model: "task registry".into(),
                kind: "task",
                name: task.clone(),
            })?;
            let mut e = SceneExtras::default();
            for o in objs {
                let asset = Asset::from_body_name(o).expect("registry names known assets");
                e.worldbody
                    .push_str(&asset_body(asset, default_placement(asset)));
            }
            (format!("haic_{task}_bridge"), e)
        }
    };
    let mut xml;
    if let Some(g) = &cfg.gantry {
        // The mocap body sits at the pelvis's reference pose (qpos0), so the weld's relative pose
        // (taken from qpos0) is the identity: the weld pulls the pelvis onto the mocap body.
        let p = model::body("pelvis").expect("pelvis in the model");
        extras.worldbody.push_str(&format!(
            "    <body name=\"{GANTRY_NAME}\" mocap=\"true\" pos=\"{} {} {}\" quat=\"{} {} {} {}\"/>\n",
            p.pos_m[0], p.pos_m[1], p.pos_m[2], p.quat[0], p.quat[1], p.quat[2], p.quat[3]
        ));
        xml = scene_xml(&name, &extras);
        let eq = format!(
            "  <equality>\n    <weld name=\"{GANTRY_NAME}\" body1=\"{GANTRY_NAME}\" body2=\"pelvis\" solref=\"{} {}\"/>\n  </equality>\n",
            g.solref[0], g.solref[1]
        );
        let at = xml
            .find("  <actuator>")
            .expect("scene_xml writes an <actuator> section");
        xml.insert_str(at, &eq);
    } else {
        xml = scene_xml(&name, &extras);
    }
    let mut scene = Scene::from_xml(&name, &xml)?;
    // The bridge's own model: nothing else holds it yet.
    Arc::get_mut(&mut scene.model)
        .expect("a freshly compiled model has one owner")
        .opt_mut()
        .timestep = cfg.physics_dt_s;
    Ok(scene)
}

impl SimBridge {
    /// Builds the scene and places the robot: upright at the origin, joints at
    /// `initial_joint_pos`, lowest sole `hoist_clearance_m` above the floor, at rest; the
    /// gantry (if any) holds that pose.
    pub fn new(cfg: &SimConfig) -> Result<Self, BridgeError> {
        cfg.validate()?;
        let scene = scene_with_gantry(cfg)?;
        let mut sim = Sim::new(&scene);
        sim.data.reset();
        sim.set_robot_pose(
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 0.0, 0.0],
            &cfg.initial_joint_pos,
        );
        let z = 1.0 - sim.lowest_sole_z() + cfg.hoist_clearance_m;
        sim.set_robot_pose([0.0, 0.0, z], [1.0, 0.0, 0.0, 0.0], &cfg.initial_joint_pos);
        let mut gantry_eq = None;
        if cfg.gantry.is_some() {
            let model = &scene.model;
            let body = model
                .name_to_id(MjtObjBase::mjOBJ_BODY, GANTRY_NAME)
                .expect("gantry body was added");
            let mocap = model.body_mocapid()[body] as usize;
            sim.data.mocap_pos_mut()[mocap] = [0.0, 0.0, z];
            sim.data.mocap_quat_mut()[mocap] = [1.0, 0.0, 0.0, 0.0];
            gantry_eq = model.name_to_id(MjtObjBase::mjOBJ_EQUALITY, GANTRY_NAME);
            debug_assert!(gantry_eq.is_some());
            sim.data.forward();
        }
        let mut b = Self {
            sim,
            cfg: cfg.clone(),
            effort_nm: JOINT_MOTORS.map(|m| m.effort_limit_nm()),
            gantry_eq,
            cmd: LowCmd::default(),
            have_cmd: false,
            tau: [0.0; NUM_JOINTS],
            state: LowState::default(),
            remote: [0; WIRELESS_REMOTE_LEN],
            stats: BridgeStats::default(),
        };
        b.fill_state();
        Ok(b)
    }

    /// A bridge on a model someone else built (sim2sim: the env's clip scene, with its objects
    /// and terrain, possibly randomized): `model` is copied and given `cfg.physics_dt_s`, `robot`
    /// says where the G1 is in it. No gantry (`cfg.gantry` must be `None`); the state is
    /// MuJoCo's initial one until [`SimBridge::set_state`].
    pub fn on_model(
        name: &str,
        model: &MjModel,
        robot: &RobotIndex,
        cfg: &SimConfig,
    ) -> Result<Self, BridgeError> {
        cfg.validate()?;
        if cfg.gantry.is_some() {
            return Err(BridgeError::Config {
                field: "gantry",
                reason: "a bridge on a given model has no gantry".into(),
            });
        }
        let mut m = model.clone();
        m.opt_mut().timestep = cfg.physics_dt_s;
        let scene = Scene {
            name: format!("{name}_bridge"),
            model: Arc::new(m),
            robot: robot.clone(),
        };
        let mut sim = Sim::new(&scene);
        sim.data.reset();
        sim.data.forward();
        let mut b = Self {
            sim,
            cfg: cfg.clone(),
            effort_nm: JOINT_MOTORS.map(|m| m.effort_limit_nm()),
            gantry_eq: None,
            cmd: LowCmd::default(),
            have_cmd: false,
            tau: [0.0; NUM_JOINTS],
            state: LowState::default(),
            remote: [0; WIRELESS_REMOTE_LEN],
            stats: BridgeStats::default(),
        };
        b.fill_state();
        Ok(b)
    }

    /// Sets the whole MuJoCo state (`qpos`, `qvel` of this model; velocities zero for
    /// the actuators' history), runs forward kinematics and refreshes the state.
    ///
    /// # Panics
    /// When the slices do not have the model's sizes.
    pub fn set_state(&mut self, qpos: &[f64], qvel: &[f64]) {
        self.sim.data.qpos_mut().copy_from_slice(qpos);
        self.sim.data.qvel_mut().copy_from_slice(qvel);
        self.sim.data.forward();
        self.fill_state();
    }

    /// Takes a received command; returns whether it was accepted (see the module doc).
    pub fn accept_cmd(&mut self, cmd: &LowCmd) -> bool {
        if self.cfg.require_cmd_crc && cmd.crc != cmd.compute_crc() {
            self.stats.cmds_bad_crc += 1;
            return false;
        }
        if cmd.mode_pr != MODE_PR_PR {
            self.stats.cmds_bad_mode_pr += 1;
            return false;
        }
        self.cmd = *cmd;
        self.have_cmd = true;
        self.stats.cmds_accepted += 1;
        true
    }

    /// One bridge step: [`SimConfig::substeps`] times the motor law from the latest command →
    /// `ctrl`, then `mj_step`; then the state is refreshed. Fails with
    /// [`SimError::Unstable`] as soon as MuJoCo reports an instability (it has reset its data;
    /// the step is counted in [`BridgeStats::sim_unstable`]), or with [`SimError::Diverged`] if
    /// the root became non-finite.
    pub fn step(&mut self) -> Result<(), BridgeError> {
        for _ in 0..self.cfg.substeps {
            self.physics_step()?;
        }
        self.stats.steps += 1;
        self.fill_state();
        Ok(())
    }

    fn physics_step(&mut self) -> Result<(), BridgeError> {
        {
            let r = &self.sim.scene.robot;
            let qpos = self.sim.data.qpos();
            let qvel = self.sim.data.qvel();
            for j in 0..NUM_JOINTS {
                let m = &self.cmd.motor_cmd[j];
                self.tau[j] = if self.have_cmd && m.mode != 0 {
                    let q = qpos[r.joint_qpos[j]];
                    let dq = qvel[r.joint_qvel[j]];
                    let t = m.tau as f64
                        + m.kp as f64 * (m.q as f64 - q)
                        + m.kd as f64 * (m.dq as f64 - dq);
                    // NaN (a corrupt command) gives no torque rather than poisoning the physics.
                    if t.is_finite() {
                        t.clamp(-self.effort_nm[j], self.effort_nm[j])
                    } else {
                        0.0
                    }
                } else {
                    0.0
                };
            }
        }
        let act = self.sim.scene.robot.actuator;
        let ctrl = self.sim.data.ctrl_mut();
        for j in 0..NUM_JOINTS {
            ctrl[act[j]] = self.tau[j];
        }
        let time_s = self.sim.data.time();
        self.sim.data.step();
        self.stats.physics_steps += 1;
        if let Some(warning) = take_instability(&mut self.sim.data) {
            self.stats.sim_unstable += 1;
            return Err(SimError::Unstable { warning, time_s }.into());
        }
        let root = self.sim.scene.robot.root_qpos;
        if !self.sim.data.qpos()[root..root + 7]
            .iter()
            .all(|v| v.is_finite())
        {
            return Err(SimError::Diverged {
                time_s: self.sim.data.time(),
            }
            .into());
        }
        Ok(())
    }

    fn fill_state(&mut self) {
        let r = &self.sim.scene.robot;
        let d = &self.sim.data;
        let (qpos, qvel, qacc) = (d.qpos(), d.qvel(), d.qacc());
        let s = &mut self.state;
        s.version = [0, 0];
        s.mode_pr = MODE_PR_PR;
        s.mode_machine = self.cfg.mode_machine;
        s.tick = (d.time() * 1000.0).round() as u32;
        let qw = [
            qpos[r.root_qpos + 3],
            qpos[r.root_qpos + 4],
            qpos[r.root_qpos + 5],
            qpos[r.root_qpos + 6],
        ];
        let n = qw.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-12);
        let [w, x, y, z] = qw.map(|v| v / n);
        let imu = &mut s.imu_state;
        imu.quaternion = [w, x, y, z].map(|v| v as f32);
        for k in 0..3 {
            imu.gyroscope[k] = qvel[r.root_qvel + 3 + k] as f32;
        }
        // Specific force in the body frame: Rᵀ (a − g).
        let g = self.sim.scene.model.opt().gravity;
        let a = [
            qacc[r.root_qvel] - g[0],
            qacc[r.root_qvel + 1] - g[1],
            qacc[r.root_qvel + 2] - g[2],
        ];
        let rot = quat_to_mat([w, x, y, z]);
        imu.accelerometer = std::array::from_fn(|k| {
            (rot[0][k] * a[0] + rot[1][k] * a[1] + rot[2][k] * a[2]) as f32
        });
        let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
        let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
        let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
        imu.rpy = [roll as f32, pitch as f32, yaw as f32];
        for j in 0..NUM_JOINTS {
            let m = &mut s.motor_state[j];
            m.mode = if self.have_cmd {
                self.cmd.motor_cmd[j].mode
            } else {
                0
            };
            m.q = qpos[r.joint_qpos[j]] as f32;
            m.dq = qvel[r.joint_qvel[j]] as f32;
            m.ddq = qacc[r.joint_qvel[j]] as f32;
            m.tau_est = self.tau[j] as f32;
        }
        s.wireless_remote = self.remote;
        s.set_crc();
    }

    /// The state after the last step (CRC set). `[35]` motor slots, `0..29` canonical joints.
    pub fn state(&self) -> &LowState {
        &self.state
    }

    /// Sets the `wireless_remote` bytes reported from the next state on (see
    /// `haic_deploy::remote`), so a script or a keyboard can stand in for the remote.
    pub fn set_remote(&mut self, bytes: [u8; WIRELESS_REMOTE_LEN]) {
        self.remote = bytes;
        self.fill_state();
    }

    /// Switches the gantry off (the robot drops onto the floor). No-op without a gantry.
    pub fn release_gantry(&mut self) {
        if let Some(e) = self.gantry_eq.take() {
            self.sim.data.eq_active_mut()[e] = false;
        }
    }

    /// Whether the gantry holds the robot.
    pub fn on_gantry(&self) -> bool {
        self.gantry_eq.is_some()
    }

    /// Torques applied in the last physics step, N·m, canonical order `[29]`.
    pub fn torques(&self) -> &[f64; NUM_JOINTS] {
        &self.tau
    }

    /// The latest accepted command, if any.
    pub fn current_cmd(&self) -> Option<&LowCmd> {
        self.have_cmd.then_some(&self.cmd)
    }

    /// Simulated time, s.
    pub fn time_s(&self) -> f64 {
        self.sim.data.time()
    }

    /// Duration of one [`SimBridge::step`], s.
    pub fn period_s(&self) -> f64 {
        self.cfg.period_s()
    }

    /// The configuration this bridge was built with.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }

    /// Counters.
    pub fn stats(&self) -> BridgeStats {
        self.stats
    }
    pub(crate) fn stats_mut(&mut self) -> &mut BridgeStats {
        &mut self.stats
    }
}

/// Rotation matrix (rows) of a unit quaternion `[w, x, y, z]` (body → world).
fn quat_to_mat([w, x, y, z]: [f64; 4]) -> [[f64; 3]; 3] {
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}
