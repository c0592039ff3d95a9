//! One environment of a task.
//!
//! Step (50 Hz): the action `[23]` becomes joint targets (`ActionMap`); the targets reach the
//! PD loop after the episode's action delay (40–120 ms, in 5 ms substeps); 4 physics substeps
//! run with PD torques recomputed before each; a push, when due, acts on the pelvis. Then the
//! clip advances one frame, and the env computes its state snapshot, reward terms,
//! terminations (`terminations.rs`) and the three observation groups (`observations.rs`; contact
//! forces and labelled contacts in `contacts.rs`). Episodes reset at a random clip frame
//! with robot and objects at the clip's state there (positions and velocities); in a multi-clip
//! task (`crate::ClipSet`) a random reset first draws its clip (`ClipMix`, `Env::use_clip`).
//!
//! Nothing allocates per step once the env is built.

use crate::observations::{self, Noise, ObsInputs, ObsRows};
use crate::randomize::{randomize_held, DrConfig, DynParams};
use crate::reward::{self, RewardInputs, NUM_TERMS};
use crate::snapshot::Snapshot;
use crate::spec::TaskSpec;
use crate::start_sampling::StartDistribution;
use crate::terminations::Termination;
use haic_core::contract::{contact_mask, HISTORY_RING};
use haic_core::math::{quat_rotate_inv, quat_yaw_only, scale, sub, Quat, Vec3};
use haic_core::metrics::{EpisodeRecord, FrameState};
use haic_core::robot::{
    ACTION_JOINTS, DEFAULT_JOINT_POS, NUM_ACTIONS, NUM_JOINTS, NUM_TRACKED_BODIES,
};
use haic_sim::mujoco_rs::prelude::*;
use haic_sim::pd::PdController;
use haic_sim::DECIMATION;
use rand::{Rng, SeedableRng};
// rand 0.8's `StdRng` is this generator; named so that its state can be saved (env_state.rs).
use rand_chacha::ChaCha12Rng as StdRng;
use std::sync::Arc;

/// Ring length of the command history (covers 120 ms of delay at 50 Hz plus the current step).
pub(crate) const CMD_RING: usize = 8;

/// Statistics of one finished episode.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeInfo {
    /// Control steps.
    pub length: usize,
    /// Sum of weighted rewards.
    pub ret: f64,
    /// Per-term sums of *weighted* rewards, in [`reward::TERMS`] order.
    pub terms: [f64; NUM_TERMS],
    /// Ended by a termination (fall, tracking failure) rather than a time-out.
    pub terminated: bool,
    /// Which rule terminated it (`None` for a time-out).
    pub termination: Option<Termination>,
    /// Reached the clip's last frame.
    pub reached_end: bool,
    /// The clip frame the episode started at.
    pub start_frame: usize,
    /// Index of the episode's clip in a multi-clip task ([`crate::ClipSet`]); 0 otherwise.
    pub clip: usize,
    /// Longest stretch with a foot on the skateboard, s (skateboard task only, else 0).
    pub max_on_board_s: f64,
    /// The task's success: reached the clip's last frame without a termination; on the
    /// skateboard also "glide": a foot on the board for more than 1 s at a stretch.
    pub success: bool,
    /// Ended because MuJoCo reported an unstable substep (NaN, ±∞ or huge values in the state,
    /// its acceleration or the controls; see `haic_sim::SimWarning`). MuJoCo then resets its data
    /// by itself, so the last transition is not physics: it counts as a termination
    /// (`terminated` is set; `termination` holds a rule only if one also fired).
    pub sim_unstable: bool,
}

/// What a multi-clip env draws a random reset from: the clip distribution and each clip's start
/// distribution `[C]` (`None` = uniform over that clip's start frames); set between iterations.
#[derive(Debug, Clone, PartialEq)]
pub struct ClipMix {
    /// Which clip.
    pub clips: crate::ClipDistribution,
    /// Then which start frame of it.
    pub starts: Vec<Option<Arc<StartDistribution>>>,
}

/// One environment.
pub struct Env {
    pub(crate) spec: Arc<TaskSpec>,
    pub(crate) data: MjData<Box<MjModel>>,
    pub(crate) spare: Option<Box<MjModel>>,
    pub(crate) pd: PdController,
    pub(crate) dynp: DynParams,
    pub(crate) rng: StdRng,
    pub(crate) dr: DrConfig,
    /// The random stream as it stood before the last reset's domain randomization: what
    /// rebuilds that episode's model and [`DynParams`] on a resume (`env_state.rs`).
    pub(crate) dr_rng: StdRng,
    /// Current clip frame.
    pub(crate) frame: usize,
    pub(crate) start_frame: usize,
    pub(crate) steps: usize,
    pub(crate) delay_substeps: usize,
    pub(crate) cmd: [[f64; NUM_JOINTS]; CMD_RING],
    pub(crate) applied: [f64; NUM_JOINTS],
    pub(crate) tau: [f64; NUM_JOINTS],
    /// Actions, newest first: `actions[0]` = a_t, `actions[1]` = a_{t−1}, …
    pub(crate) actions: [[f64; NUM_ACTIONS]; 4],
    /// Proprioceptive rings, newest at `hist_head`.
    pub(crate) hist_q: [[f64; NUM_JOINTS]; HISTORY_RING],
    pub(crate) hist_w: [Vec3; HISTORY_RING],
    pub(crate) hist_g: [Vec3; HISTORY_RING],
    pub(crate) hist_head: usize,
    pub(crate) snap: Snapshot,
    pub(crate) prev_obj_lin: Vec<Vec3>,
    pub(crate) prev_obj_ang: Vec<Vec3>,
    pub(crate) air_time: [f64; 2],
    pub(crate) first_contact: [bool; 2],
    pub(crate) fail_steps: [usize; 6],
    pub(crate) next_push_step: usize,
    pub(crate) push_left: usize,
    pub(crate) push_force: Vec3,
    pub(crate) ep_terms: [f64; NUM_TERMS],
    pub(crate) board_run: usize,
    pub(crate) board_best: usize,
    /// Last step's weighted reward terms.
    pub(crate) last_terms: [f64; NUM_TERMS],
    recorder: Option<EpisodeRecord>,
    finished_record: Option<EpisodeRecord>,
    /// When set, (time inside `mj_step`, whole `step`) are accumulated here (benchmarks).
    pub timing: Option<(std::time::Duration, std::time::Duration)>,
    /// Adaptive start-frame distribution for random resets (`None` = uniform).
    start_dist: Option<Arc<StartDistribution>>,
    /// The clips of a multi-clip task (`None` = the one clip of `spec`); a random reset draws
    /// one from `clip_mix` (uniform while it is `None`) and `spec` becomes its task.
    pub(crate) clip_set: Option<Arc<crate::ClipSet>>,
    /// The clip distribution and each clip's start distribution (multi-clip).
    clip_mix: Option<Arc<ClipMix>>,
    /// Index of the current clip in `clip_set` (0 without one).
    pub(crate) clip: usize,
    pub(crate) last_termination: Option<Termination>,
}

impl Env {
    /// A new env of `spec`, seeded; call [`Env::reset`] before stepping.
    pub fn new(spec: Arc<TaskSpec>, seed: u64) -> Self {
        let base: &MjModel = &spec.scene.scene.model;
        let model = Box::new(base.clone());
        let spare = Some(Box::new(base.clone()));
        let data = MjData::new(model);
        let n_obj = spec.objects.len();
        let dr = if spec.cfg.events.randomize {
            spec.cfg.randomization.clone()
        } else {
            DrConfig::none()
        };
        let dynp = DynParams::nominal(&spec.dr);
        let snap = Snapshot {
            obj_pos: vec![[0.0; 3]; n_obj],
            obj_quat: vec![[1.0, 0.0, 0.0, 0.0]; n_obj],
            obj_lin: vec![[0.0; 3]; n_obj],
            obj_ang: vec![[0.0; 3]; n_obj],
            obj_lin_acc: vec![[0.0; 3]; n_obj],
            obj_ang_acc: vec![[0.0; 3]; n_obj],
            eef_force: vec![[0.0; 2]; n_obj],
            ..Default::default()
        };
        Self {
            spec,
            data,
            spare,
            pd: PdController::default(),
            dynp,
            rng: StdRng::seed_from_u64(seed),
            dr_rng: StdRng::seed_from_u64(seed),
            dr,
            frame: 0,
            start_frame: 0,
            steps: 0,
            delay_substeps: 0,
            cmd: [DEFAULT_JOINT_POS; CMD_RING],
            applied: DEFAULT_JOINT_POS,
            tau: [0.0; NUM_JOINTS],
            actions: [[0.0; NUM_ACTIONS]; 4],
            hist_q: [[0.0; NUM_JOINTS]; HISTORY_RING],
            hist_w: [[0.0; 3]; HISTORY_RING],
            hist_g: [[0.0; 3]; HISTORY_RING],
            hist_head: 0,
            snap,
            prev_obj_lin: vec![[0.0; 3]; n_obj],
            prev_obj_ang: vec![[0.0; 3]; n_obj],
            air_time: [0.0; 2],
            first_contact: [false; 2],
            fail_steps: [0; 6],
            next_push_step: usize::MAX,
            push_left: 0,
            push_force: [0.0; 3],
            ep_terms: [0.0; NUM_TERMS],
            board_run: 0,
            board_best: 0,
            last_terms: [0.0; NUM_TERMS],
            recorder: None,
            finished_record: None,
            timing: None,
            start_dist: None,
            clip_set: None,
            clip_mix: None,
            clip: 0,
            last_termination: None,
        }
    }

    /// Random resets draw the clip (and its start frame) from `m` (multi-clip tasks).
    pub fn set_clip_mix(&mut self, m: Option<Arc<ClipMix>>) {
        self.clip_mix = m;
    }

    /// Index of the current episode's clip in a multi-clip task (0 otherwise).
    pub fn clip_index(&self) -> usize {
        self.clip
    }

    /// Makes clip `c` of the clip set the env's task: its spec, and copies of its scene's model
    /// as the data's and the spare (the layouts are equal: [`crate::clip_set::check_same_kind`]).
    /// Nothing happens without a clip set, for an index out of range, or for the current clip.
    pub(crate) fn use_clip(&mut self, c: usize) {
        let Some(set) = self.clip_set.clone() else {
            return;
        };
        let Some(spec) = set.specs.get(c) else {
            return;
        };
        self.clip = c;
        if Arc::ptr_eq(spec, &self.spec) {
            return;
        }
        self.spec = spec.clone();
        let base: &MjModel = &spec.scene.scene.model;
        self.spare = Some(Box::new(base.clone()));
        let _ = self.data.swap_model(Box::new(base.clone()));
    }

    /// Random resets draw their start frame from `d` (adaptive sampling) instead of uniformly.
    pub fn set_start_distribution(&mut self, d: Option<Arc<StartDistribution>>) {
        self.start_dist = d;
    }

    /// Frames a random reset may start at: `[0, T − min_remaining_frames)` (at least 1).
    pub fn start_frames(&self) -> usize {
        self.spec.start_frames()
    }

    /// The reference joint positions of the frame this step moves to (`t + 1`, clamped), in
    /// action units `[23]`: the action whose joint targets are the reference. With the
    /// `default_offset` mapping `(q_ref − q_default)/scale`, with `residual` `(q_ref − q)/scale`.
    /// A residual teacher's action is this plus its network's output (the authors' code, HDMI).
    pub fn reference_action(&self, out: &mut [f32]) {
        let spec = &self.spec;
        let jp = spec.clip.joint_pos((self.frame + 1).min(spec.frames() - 1));
        let map = &spec.action_map;
        for (a, &j) in ACTION_JOINTS.iter().enumerate() {
            let base = match map.mapping {
                haic_core::contract::ActionMapping::DefaultOffset => DEFAULT_JOINT_POS[j],
                haic_core::contract::ActionMapping::Residual => self.snap.q[j],
            };
            out[a] = ((jp[j] - base) / map.scale[a]) as f32;
        }
    }

    /// The task.
    pub fn spec(&self) -> &Arc<TaskSpec> {
        &self.spec
    }

    /// Control steps taken in the current episode (0 right after a reset).
    pub fn episode_steps(&self) -> usize {
        self.steps
    }

    /// Current clip frame.
    pub fn frame(&self) -> usize {
        self.frame
    }

    /// The robot's readings as a real G1 reports them (what the deploy runtime gets): joint
    /// encoders q `[29]` rad (with the episode's calibration offsets), dq `[29]` rad/s, the
    /// pelvis IMU orientation `[w, x, y, z]` and its angular velocity in the body frame, rad/s.
    pub fn raw_robot_state(&self) -> ([f64; NUM_JOINTS], [f64; NUM_JOINTS], Quat, Vec3) {
        (
            self.snap.q,
            self.snap.qd,
            self.snap.body_quat[0],
            self.snap.root_ang_local,
        )
    }

    /// Contact force magnitude on each end effector of each object at the last step, N
    /// `[num_objects][2]` (hands, or feet for the skateboard; object order of the clip).
    pub fn end_effector_forces(&self) -> &[[f64; 2]] {
        &self.snap.eef_force
    }

    /// The env's MuJoCo model and state (its own model copy, randomized at each reset), read-only:
    /// what a renderer draws.
    pub fn mj_data(&self) -> &MjData<Box<MjModel>> {
        &self.data
    }

    /// Records every step of the coming episodes for the metrics (evaluation).
    pub fn set_recording(&mut self, on: bool) {
        self.recorder = on.then(|| EpisodeRecord::new(1.0 / haic_core::contract::CONTROL_HZ));
    }

    /// The record of the last finished episode, if recording.
    pub fn take_record(&mut self) -> Option<EpisodeRecord> {
        self.finished_record.take()
    }

    /// Starts an episode at `start` (or at a uniformly random frame) and writes its first
    /// observations.
    pub fn reset(
        &mut self,
        start: Option<usize>,
        policy: &mut [f32],
        privileged: &mut [f32],
        wm: &mut [f32],
    ) {
        // A multi-clip task draws the episode's clip first (one number from the env's stream).
        let multi = self.clip_set.as_ref().is_some_and(|s| s.len() > 1);
        if start.is_none() && multi {
            let u: f64 = self.rng.gen();
            let c = match &self.clip_mix {
                Some(m) => m.clips.sample(u),
                None => {
                    crate::ClipDistribution::uniform(self.clip_set.as_ref().map_or(1, |s| s.len()))
                        .sample(u)
                }
            };
            self.use_clip(c);
        }
        let spec = self.spec.clone();
        let t_n = spec.frames();
        let hi = spec.start_frames();
        let start_dist = match &self.clip_mix {
            Some(m) if multi => m.starts.get(self.clip).cloned().flatten(),
            _ => self.start_dist.clone(),
        };
        let f0 = match (start, &start_dist) {
            (Some(f), _) => f,
            (None, Some(d)) => {
                let (u, v): (f64, f64) = (self.rng.gen(), self.rng.gen());
                d.sample(u, v)
            }
            (None, None) => self.rng.gen_range(0..hi),
        }
        .min(t_n - 1);
        // Domain randomization on a spare copy of the model, swapped in. An object held at the
        // start frame keeps its nominal size: scaling it about its centre would start the hands
        // inside it or off it.
        self.dr_rng = self.rng.clone();
        self.randomize_episode(f0);
        self.data.reset();
        self.set_clip_state(f0);
        if spec.cfg.episode.reset_depenetration {
            self.depenetrate_arms();
        }
        self.frame = f0;
        self.start_frame = f0;
        self.steps = 0;
        let q0 = self.joint_pos_true();
        self.cmd = [q0; CMD_RING];
        self.applied = q0;
        self.actions = [[0.0; NUM_ACTIONS]; 4];
        self.air_time = [0.0; 2];
        self.fail_steps = [0; 6];
        self.ep_terms = [0.0; NUM_TERMS];
        self.board_run = 0;
        self.board_best = 0;
        self.push_left = 0;
        self.schedule_push();
        self.refresh_kinematics();
        self.snapshot(true);
        for k in 0..HISTORY_RING {
            self.hist_q[k] = self.snap.q;
            self.hist_w[k] = self.snap.root_ang_local;
            self.hist_g[k] = self.snap.gravity_local;
        }
        if let Some(r) = &mut self.recorder {
            *r = EpisodeRecord::new(r.dt());
        }
        self.record_frame();
        self.write_obs(policy, privileged, wm);
    }

    /// The episode's domain randomization from `self.rng`, for an episode starting at clip frame
    /// `f0`: a model drawn on the spare copy and swapped in, the PD gains and the action delay.
    /// A resume calls it again on the saved stream to rebuild the same model bit for bit.
    pub(crate) fn randomize_episode(&mut self, f0: usize) {
        let spec = self.spec.clone();
        let held: Vec<bool> = spec
            .objects
            .iter()
            .map(|o| contact_mask(&spec.clip, &o.reference(), f0) != [0.0, 0.0])
            .collect();
        let mut m = self.spare.take().expect("spare model");
        self.dynp = randomize_held(
            &mut m,
            &spec.scene.scene.model,
            &spec.dr,
            &self.dr,
            &mut self.rng,
            &held,
        );
        let old = self.data.swap_model(m);
        self.spare = Some(old);
        self.pd = PdController::default();
        for j in 0..NUM_JOINTS {
            self.pd.kp[j] *= self.dynp.kp_scale[j];
            self.pd.kd[j] *= self.dynp.kd_scale[j];
        }
        self.delay_substeps =
            (self.dynp.action_delay_s / haic_sim::mjcf::PHYSICS_DT_S).round() as usize;
    }

    fn schedule_push(&mut self) {
        let e = &self.spec.cfg.events;
        self.next_push_step = if e.push {
            let s = self.rng.gen_range(
                e.push_min_interval_s..=e.push_max_interval_s.max(e.push_min_interval_s),
            );
            self.steps + (s * haic_core::contract::CONTROL_HZ).round() as usize
        } else {
            usize::MAX
        };
    }

    fn joint_pos_true(&self) -> [f64; NUM_JOINTS] {
        let qpos = self.data.qpos();
        let mut q = [0.0; NUM_JOINTS];
        for (j, &a) in self.spec.scene.scene.robot.joint_qpos.iter().enumerate() {
            q[j] = qpos[a];
        }
        q
    }

    /// Robot and objects to clip frame `t`, with the clip's velocities.
    fn set_clip_state(&mut self, t: usize) {
        let spec = self.spec.clone();
        let cs = &spec.scene;
        cs.write_qpos(self.data.qpos_mut(), &spec.clip, t);
        let qpos = self.data.qpos_mut();
        for (i, o) in cs.objects.iter().enumerate() {
            if let Some(a) = o.free_qpos {
                // A scaled object is raised so that it rests where the unscaled one did.
                qpos[a + 2] += self.dynp.object_rest_lift_m.get(i).copied().unwrap_or(0.0);
            }
        }
        cs.write_qvel(self.data.qvel_mut(), &spec.clip, t);
        self.data.forward();
    }

    /// Positions and velocities of bodies for the current state (after `mj_step` they describe
    /// the state before the last substep).
    fn refresh_kinematics(&mut self) {
        self.data.kinematics();
        self.data.com_pos();
        self.data.com_vel();
    }

    fn ground_height(&mut self, p: Vec3) -> f64 {
        if !self.spec.has_terrain {
            return 0.0;
        }
        let from = [p[0], p[1], p[2] + 0.5];
        let groups: [u8; 6] = [1, 0, 0, 0, 0, 0];
        match self
            .data
            .ray(&from, &[0.0, 0.0, -1.0], Some(&groups), true, None, None)
        {
            (Some(_), d) if d >= 0.0 => from[2] - d,
            _ => 0.0,
        }
    }

    /// Fills [`Snapshot`] from the simulator. `reset` zeroes finite-difference accelerations.
    fn snapshot(&mut self, reset: bool) {
        let spec = self.spec.clone();
        let r = &spec.scene.scene.robot;
        let s = &mut self.snap;
        for (k, &b) in r.tracked_body.iter().enumerate() {
            s.body_pos[k] = self.data.xpos()[b];
            s.body_quat[k] = self.data.xquat()[b];
            let v = self.data.object_velocity(MjtObjBase::mjOBJ_XBODY, b, false);
            s.body_ang[k] = [v[0], v[1], v[2]];
            s.body_lin[k] = [v[3], v[4], v[5]];
        }
        let (qpos, qvel) = (self.data.qpos(), self.data.qvel());
        for j in 0..NUM_JOINTS {
            s.q[j] = qpos[r.joint_qpos[j]] + self.dynp.joint_offset[j];
            s.qd[j] = qvel[r.joint_qvel[j]];
        }
        s.root_ang_local = [
            qvel[r.root_qvel + 3],
            qvel[r.root_qvel + 4],
            qvel[r.root_qvel + 5],
        ];
        s.gravity_local = quat_rotate_inv(s.body_quat[0], [0.0, 0.0, -1.0]);
        s.yaw = quat_yaw_only(s.body_quat[0]);
        let dt = 1.0 / haic_core::contract::CONTROL_HZ;
        for (i, o) in spec.scene.objects.iter().enumerate() {
            s.obj_pos[i] = self.data.xpos()[o.body];
            s.obj_quat[i] = self.data.xquat()[o.body];
            let v = self
                .data
                .object_velocity(MjtObjBase::mjOBJ_XBODY, o.body, false);
            s.obj_ang[i] = [v[0], v[1], v[2]];
            s.obj_lin[i] = [v[3], v[4], v[5]];
            if reset {
                s.obj_lin_acc[i] = [0.0; 3];
                s.obj_ang_acc[i] = [0.0; 3];
            } else {
                s.obj_lin_acc[i] = scale(sub(s.obj_lin[i], self.prev_obj_lin[i]), 1.0 / dt);
                s.obj_ang_acc[i] = scale(sub(s.obj_ang[i], self.prev_obj_ang[i]), 1.0 / dt);
            }
            self.prev_obj_lin[i] = s.obj_lin[i];
            self.prev_obj_ang[i] = s.obj_ang[i];
        }
        // Contact forces from the last substep's contacts.
        crate::contacts::contact_forces(&self.data, &spec, s);
        let pts = [s.body_pos[0], s.body_pos[13], s.body_pos[6], s.body_pos[12]];
        for (k, p) in pts.into_iter().enumerate() {
            let g = self.ground_height(p);
            self.snap.ground[k] = g;
        }
    }

    /// Steps with `action` `[23]` and writes the next observations (after an automatic reset
    /// when the episode ended). Returns (weighted reward, terminated, time_out, finished episode).
    pub fn step(
        &mut self,
        action: &[f32],
        policy: &mut [f32],
        privileged: &mut [f32],
        wm: &mut [f32],
    ) -> (f64, bool, bool, Option<EpisodeInfo>) {
        let t0 = self.timing.map(|_| std::time::Instant::now());
        let out = self.step_inner(action, policy, privileged, wm);
        if let (Some(t0), Some((_, total))) = (t0, self.timing.as_mut()) {
            *total += t0.elapsed();
        }
        out
    }

    fn step_inner(
        &mut self,
        action: &[f32],
        policy: &mut [f32],
        privileged: &mut [f32],
        wm: &mut [f32],
    ) -> (f64, bool, bool, Option<EpisodeInfo>) {
        let spec = self.spec.clone();
        // Actions: non-finite entries count as 0.
        self.actions.copy_within(0..3, 1);
        for a in 0..NUM_ACTIONS {
            let x = action[a] as f64;
            self.actions[0][a] = if x.is_finite() { x } else { 0.0 };
        }
        let a32: [f32; NUM_ACTIONS] = std::array::from_fn(|a| self.actions[0][a] as f32);
        let mut target = [0.0; NUM_JOINTS];
        spec.action_map.targets(&a32, &self.snap.q, &mut target);
        self.cmd[self.steps % CMD_RING] = target;
        // Pushes.
        if self.steps >= self.next_push_step {
            let e = &spec.cfg.events;
            let weight = if self.dynp.robot_mass_kg > 0.0 {
                self.dynp.robot_mass_kg * 9.81
            } else {
                spec.robot_weight_n
            };
            self.push_force =
                crate::randomize::sample_push(&mut self.rng, e.push_force_fraction, weight);
            self.push_left = (e.push_duration_s / haic_sim::mjcf::PHYSICS_DT_S).round() as usize;
            self.schedule_push();
        }
        let r = &spec.scene.scene.robot;
        for k in 0..DECIMATION {
            // The command issued at control step n reaches the motors `delay` substeps later.
            let s = (self.steps * DECIMATION + k) as isize - self.delay_substeps as isize;
            let n = if s < 0 {
                None
            } else {
                Some(s as usize / DECIMATION)
            };
            if let Some(n) = n {
                if self.steps - n < CMD_RING {
                    self.applied = self.cmd[n % CMD_RING];
                }
            }
            {
                let qpos = self.data.qpos();
                let qvel = self.data.qvel();
                let mut q = [0.0; NUM_JOINTS];
                let mut qd = [0.0; NUM_JOINTS];
                for j in 0..NUM_JOINTS {
                    q[j] = qpos[r.joint_qpos[j]] + self.dynp.joint_offset[j];
                    qd[j] = qvel[r.joint_qvel[j]];
                }
                self.pd.torques(&self.applied, &q, &qd, &mut self.tau);
            }
            {
                let ctrl = self.data.ctrl_mut();
                for j in 0..NUM_JOINTS {
                    ctrl[r.actuator[j]] = self.tau[j];
                }
            }
            let f = if self.push_left > 0 {
                self.push_left -= 1;
                self.push_force
            } else {
                [0.0; 3]
            };
            self.data.xfrc_applied_mut()[r.pelvis][..3].copy_from_slice(&f);
            match self.timing.as_mut() {
                Some((phys, _)) => {
                    let t = std::time::Instant::now();
                    self.data.step();
                    *phys += t.elapsed();
                }
                None => self.data.step(),
            }
        }
        // MuJoCo silently resets its data after an unstable substep: end the episode instead.
        let sim_unstable = haic_sim::take_instability(&mut self.data).is_some();
        self.finish_step(sim_unstable, policy, privileged, wm)
    }

    /// Ends a control step whose physics ran somewhere else (sim2sim: the bridge's own model, see
    /// `haic-eval`'s `sim2sim`): `action` `[23]` is what the policy sent, `qpos` / `qvel` the
    /// state reached (this env's model layout). The state is copied in, kinematics and contacts
    /// recomputed, and the step ends exactly as [`Env::step`] ends one: clip clock, histories,
    /// rewards, terminations, success, recording, reset after the end. No physics, push or
    /// action delay runs here.
    ///
    /// # Panics
    /// When `qpos` / `qvel` do not have this model's sizes.
    pub fn step_external(
        &mut self,
        action: &[f32],
        qpos: &[f64],
        qvel: &[f64],
        policy: &mut [f32],
        privileged: &mut [f32],
        wm: &mut [f32],
    ) -> (f64, bool, bool, Option<EpisodeInfo>) {
        self.actions.copy_within(0..3, 1);
        for a in 0..NUM_ACTIONS {
            let x = action[a] as f64;
            self.actions[0][a] = if x.is_finite() { x } else { 0.0 };
        }
        self.data.qpos_mut().copy_from_slice(qpos);
        self.data.qvel_mut().copy_from_slice(qvel);
        self.data.forward();
        self.finish_step(false, policy, privileged, wm)
    }

    fn finish_step(
        &mut self,
        sim_unstable: bool,
        policy: &mut [f32],
        privileged: &mut [f32],
        wm: &mut [f32],
    ) -> (f64, bool, bool, Option<EpisodeInfo>) {
        let spec = self.spec.clone();
        self.steps += 1;
        self.frame = (self.frame + 1).min(spec.frames() - 1);
        self.refresh_kinematics();
        self.snapshot(false);
        // Histories.
        self.hist_head = (self.hist_head + 1) % HISTORY_RING;
        self.hist_q[self.hist_head] = self.snap.q;
        self.hist_w[self.hist_head] = self.snap.root_ang_local;
        self.hist_g[self.hist_head] = self.snap.gravity_local;
        // Feet air time.
        let dt = 1.0 / haic_core::contract::CONTROL_HZ;
        for k in 0..2 {
            self.first_contact[k] = self.snap.foot_contact[k] && self.air_time[k] > 0.0;
            if self.snap.foot_contact[k] {
                // keep air_time until rewarded below
            } else {
                self.air_time[k] += dt;
            }
        }
        let w = reward::compute(
            &spec,
            &RewardInputs {
                snap: &self.snap,
                frame: self.frame,
                joint_offset: &self.dynp.joint_offset,
                tau: &self.tau,
                actions: &self.actions,
                air_time: self.air_time,
                first_contact: self.first_contact,
            },
        );
        for k in 0..2 {
            if self.snap.foot_contact[k] {
                self.air_time[k] = 0.0;
            }
        }
        if self.snap.on_board {
            self.board_run += 1;
            self.board_best = self.board_best.max(self.board_run);
        } else {
            self.board_run = 0;
        }
        let total: f64 = w.iter().sum();
        self.last_terms = w;
        for (acc, x) in self.ep_terms.iter_mut().zip(w.iter()) {
            *acc += x;
        }
        self.last_termination = if sim_unstable {
            Some(Termination::SimUnstable)
        } else {
            crate::terminations::check(&spec, &self.snap, self.frame, &mut self.fail_steps)
        };
        let terminated = self.last_termination.is_some();
        let reached_end = self.frame >= spec.frames() - 1;
        let time_out = !terminated && (reached_end || self.steps >= spec.cfg.episode.max_steps);
        self.record_frame();
        if terminated || time_out {
            let info = EpisodeInfo {
                length: self.steps,
                ret: self.ep_terms.iter().sum(),
                terms: self.ep_terms,
                terminated,
                termination: self.last_termination,
                reached_end: reached_end && !terminated,
                start_frame: self.start_frame,
                clip: self.clip,
                max_on_board_s: self.board_best as f64 * dt,
                success: reached_end
                    && !terminated
                    && (!spec
                        .objects
                        .iter()
                        .any(|o| o.asset == haic_sim::scene::Asset::Skateboard)
                        || self.board_best as f64 * dt > 1.0),
                sim_unstable,
            };
            if let Some(rec) = &mut self.recorder {
                self.finished_record = Some(std::mem::replace(rec, EpisodeRecord::new(dt)));
            }
            self.reset(None, policy, privileged, wm);
            return (total, terminated, time_out, Some(info));
        }
        self.write_obs(policy, privileged, wm);
        (total, false, false, None)
    }

    /// Writes the three observation groups of the current step (`observations.rs`), drawing the
    /// observation noise from the env's RNG.
    fn write_obs(&mut self, policy: &mut [f32], privileged: &mut [f32], wm: &mut [f32]) {
        observations::write(
            &self.spec,
            &ObsInputs {
                snap: &self.snap,
                frame: self.frame,
                hist_q: &self.hist_q,
                hist_w: &self.hist_w,
                hist_g: &self.hist_g,
                hist_head: self.hist_head,
                actions: &self.actions,
                tau: &self.tau,
                applied: &self.applied,
                dynamics: &self.dynp.privileged,
            },
            &mut Noise::new(&mut self.rng),
            ObsRows {
                policy,
                privileged,
                world_model: wm,
            },
        );
    }

    /// Writes the critic-only `dynamics` group of the current episode into `row` (width
    /// `spec.layout.dynamics`: empty unless `[observation] dynamics_to_actor = false`).
    pub fn write_dynamics(&self, row: &mut [f32]) {
        observations::write_dynamics(&self.spec, &self.dynp.privileged, row);
    }

    /// Whether an end effector that the clip labels in contact at the current frame is farther
    /// than `max_dist_m` from its contact target (the reference end effector's position on the
    /// object, carried by the object's current pose: the contact reward's target, Eq. 7) or
    /// presses its object with less than `min_force_n` newtons.
    pub fn contact_lost(&self, max_dist_m: f64, min_force_n: f64) -> bool {
        crate::contacts::contact_lost(&self.spec, &self.snap, self.frame, max_dist_m, min_force_n)
    }
}

impl Env {
    fn record_frame(&mut self) {
        if self.recorder.is_none() {
            return;
        }
        let spec = self.spec.clone();
        let t = self.frame;
        let clip = &spec.clip;
        let s = &self.snap;
        let dyn_objs: Vec<usize> = spec
            .objects
            .iter()
            .filter(|o| o.asset.is_dynamic())
            .map(|o| o.index)
            .collect();
        let actual = FrameState {
            body_pos: s.body_pos.to_vec(),
            body_quat: s.body_quat.to_vec(),
            body_lin_vel: s.body_lin.to_vec(),
            body_ang_vel: s.body_ang.to_vec(),
            // The 23 commanded joints (wrists are held, not tracked; as the paper and HDMI).
            joint_pos: ACTION_JOINTS
                .iter()
                .map(|&j| s.q[j] - self.dynp.joint_offset[j])
                .collect(),
            joint_vel: ACTION_JOINTS.iter().map(|&j| s.qd[j]).collect(),
            object_pos: dyn_objs.iter().map(|&i| s.obj_pos[i]).collect(),
            object_quat: dyn_objs.iter().map(|&i| s.obj_quat[i]).collect(),
            object_lin_vel: dyn_objs.iter().map(|&i| s.obj_lin[i]).collect(),
            object_ang_vel: dyn_objs.iter().map(|&i| s.obj_ang[i]).collect(),
        };
        let b = NUM_TRACKED_BODIES;
        let reference = FrameState {
            body_pos: clip.body_pos_w(t)[..b].to_vec(),
            body_quat: clip.body_quat_w(t)[..b].to_vec(),
            body_lin_vel: clip.body_lin_vel_w(t)[..b].to_vec(),
            body_ang_vel: clip.body_ang_vel_w(t)[..b].to_vec(),
            joint_pos: ACTION_JOINTS
                .iter()
                .map(|&j| clip.joint_pos(t)[j])
                .collect(),
            joint_vel: ACTION_JOINTS
                .iter()
                .map(|&j| clip.joint_vel(t)[j])
                .collect(),
            object_pos: dyn_objs
                .iter()
                .map(|&i| clip.body_pos_w(t)[b + i])
                .collect(),
            object_quat: dyn_objs
                .iter()
                .map(|&i| clip.body_quat_w(t)[b + i])
                .collect(),
            object_lin_vel: dyn_objs
                .iter()
                .map(|&i| clip.body_lin_vel_w(t)[b + i])
                .collect(),
            object_ang_vel: dyn_objs
                .iter()
                .map(|&i| clip.body_ang_vel_w(t)[b + i])
                .collect(),
        };
        if let Some(r) = &mut self.recorder {
            r.push(actual, reference)
                .expect("frame sizes are fixed per task");
        }
    }
}
