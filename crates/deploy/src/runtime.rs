//! The robot-side policy runtime: raw robot state → `policy` observation → network → joint
//! targets, at the policy rate (50 Hz), allocation-free per tick.
//!
//! [`PolicyRuntime::tick`] does what haic-env does between two control steps of training, from
//! the robot's sensors alone:
//!
//! 1. joint-position history: the ring of the last [`HISTORY_RING`] measured `q` (after
//!    [`PolicyRuntime::reset`] the first tick fills it with that tick's `q`, as the env fills its
//!    ring at an episode's reset);
//! 2. the observation, term by term in the contract's order: IMU gyro (body frame), projected
//!    gravity `R(q_imu)ᵀ·(0, 0, −1)`, `q − default` at each history step, `dq`, the previous
//!    actions newest first, then the artifact's reference row for the frame and its static tail;
//! 3. normalization (`haic_nn::RunningNorm::normalize`), for a student its world model
//!    ([`crate::student::StudentChain`]: the actor reads `x ++ ẑ`), the actor
//!    ([`FrozenMlp::forward_one`]);
//! 4. targets: `default` (or the measured `q` for `residual`) `+ scale·a` on the 23 action joints,
//!    wrists at default. A non-finite action entry is stored as 0 in the previous actions (as the
//!    env does) but makes the targets NaN, so that the deploy FSM damps ([`crate::DampReason`]).
//!
//! Frames: [`PolicyRuntime::tick`] takes the clip frame explicitly; [`PolicyRuntime::tick_next`]
//! uses the runtime's own counter (set by `reset`, advanced by one per tick and held at the last
//! frame, like the env's clip clock).

use std::time::Instant;

use haic_core::math::{projected_gravity, quat_normalize};
use haic_core::robot::{ACTION_JOINTS, NUM_ACTIONS, NUM_JOINTS};
use haic_nn::{FrozenMlp, RunningNorm};

use crate::artifact::{ArtifactError, PolicyArtifact};
use crate::fsm::FsmConfig;
use crate::hg::LowState;
use haic_core::contract::{ActionMapping, HISTORY_RING};

/// The raw robot state the runtime needs (all in the canonical joint order).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotState {
    /// Joint positions, rad `[29]`.
    pub q: [f64; NUM_JOINTS],
    /// Joint velocities, rad/s `[29]`.
    pub dq: [f64; NUM_JOINTS],
    /// Pelvis IMU orientation, `[w, x, y, z]`, body → world (normalized here).
    pub imu_quat: [f64; 4],
    /// Pelvis IMU angular velocity, body frame, rad/s.
    pub gyro: [f64; 3],
}

impl Default for RobotState {
    fn default() -> Self {
        Self {
            q: [0.0; NUM_JOINTS],
            dq: [0.0; NUM_JOINTS],
            imu_quat: [1.0, 0.0, 0.0, 0.0],
            gyro: [0.0; 3],
        }
    }
}

impl RobotState {
    /// From a `LowState_` (motor slots `0..29`, the IMU).
    pub fn from_low_state(s: &LowState) -> Self {
        let mut r = Self::default();
        for j in 0..NUM_JOINTS {
            r.q[j] = s.motor_state[j].q as f64;
            r.dq[j] = s.motor_state[j].dq as f64;
        }
        r.imu_quat = s.imu_state.quaternion.map(|x| x as f64);
        r.gyro = s.imu_state.gyroscope.map(|x| x as f64);
        r
    }
}

/// The policy runtime. Build once ([`PolicyRuntime::new`]); every tick reuses its buffers.
pub struct PolicyRuntime {
    net: FrozenMlp,
    /// A student's world model and the actor input it fills (`x ++ ẑ`).
    student: Option<(crate::student::StudentChain, Vec<f32>)>,
    norm: Option<RunningNorm>,
    table: Vec<f32>,
    ref_dim: usize,
    static_part: Vec<f32>,
    frames: usize,
    ref_offset: usize,
    hist_steps: Vec<usize>,
    mapping: ActionMapping,
    scale: [f64; NUM_ACTIONS],
    default: [f64; NUM_JOINTS],
    kp: [f64; NUM_JOINTS],
    kd: [f64; NUM_JOINTS],
    ring: [[f64; NUM_JOINTS]; HISTORY_RING],
    head: usize,
    primed: bool,
    /// Previous actions, newest first (`prev[0]` = the last tick's action).
    prev: Vec<[f64; NUM_ACTIONS]>,
    obs: Vec<f32>,
    x: Vec<f32>,
    action: [f32; NUM_ACTIONS],
    targets: [f64; NUM_JOINTS],
    frame: usize,
    ticks: u64,
}

impl PolicyRuntime {
    /// A runtime for a validated artifact (validated again here), reset at frame 0.
    pub fn new(a: &PolicyArtifact) -> Result<Self, ArtifactError> {
        a.validate("<runtime>")?;
        let k = &a.contract;
        let dim = k.observation.dim;
        let arr29 = |v: &[f64]| -> [f64; NUM_JOINTS] { std::array::from_fn(|j| v[j]) };
        let mut rt = Self {
            net: FrozenMlp::new(&a.actor),
            student: a.student.as_ref().map(|st| {
                (
                    crate::student::StudentChain::new(st),
                    vec![0.0; a.actor.in_dim()],
                )
            }),
            norm: a.norm.clone(),
            table: a.reference.table.clone(),
            ref_dim: a.reference.dim,
            static_part: a.reference.static_part.clone(),
            frames: a.reference.frames,
            ref_offset: k.observation.reference_offset,
            hist_steps: k.history.joint_pos_history.clone(),
            mapping: k.action_mapping,
            scale: std::array::from_fn(|i| k.action_scale[i]),
            default: arr29(&k.default_joint_pos),
            kp: arr29(&k.kp),
            kd: arr29(&k.kd),
            ring: [[0.0; NUM_JOINTS]; HISTORY_RING],
            head: 0,
            primed: false,
            prev: vec![[0.0; NUM_ACTIONS]; k.history.prev_actions],
            obs: vec![0.0; dim],
            x: vec![0.0; dim],
            action: [0.0; NUM_ACTIONS],
            targets: arr29(&k.default_joint_pos),
            frame: 0,
            ticks: 0,
        };
        rt.reset(0);
        Ok(rt)
    }

    /// Starts a new episode at clip frame `start_frame` (clamped to the clip): previous actions
    /// zero, the history ring refilled by the next tick. Allocates nothing.
    pub fn reset(&mut self, start_frame: usize) {
        self.frame = start_frame.min(self.frames - 1);
        self.primed = false;
        for p in self.prev.iter_mut() {
            *p = [0.0; NUM_ACTIONS];
        }
        self.action = [0.0; NUM_ACTIONS];
        self.targets = self.default;
    }

    /// One policy step at clip `frame` (clamped to the last frame): returns the joint targets,
    /// rad `[29]`. Allocates nothing. The runtime's own frame counter becomes `frame + 1`.
    pub fn tick(&mut self, state: &RobotState, frame: usize) -> &[f64; NUM_JOINTS] {
        let frame = frame.min(self.frames - 1);
        self.push_history(&state.q);
        self.assemble(state, frame);
        self.x.copy_from_slice(&self.obs);
        if let Some(n) = &self.norm {
            n.normalize(&mut self.x);
        }
        let out = match &mut self.student {
            Some((chain, xa)) => {
                chain.actor_input(&self.x, xa);
                self.net.forward_one(xa)
            }
            None => self.net.forward_one(&self.x),
        };
        self.action.copy_from_slice(&out[..NUM_ACTIONS]);
        let finite = self.action.iter().all(|v| v.is_finite());
        // Previous actions, newest first; non-finite entries count as 0 (haic-env's rule).
        if !self.prev.is_empty() {
            self.prev.rotate_right(1);
            for a in 0..NUM_ACTIONS {
                let v = self.action[a] as f64;
                self.prev[0][a] = if v.is_finite() { v } else { 0.0 };
            }
        }
        self.targets = self.default;
        for (a, &j) in ACTION_JOINTS.iter().enumerate() {
            let base = match self.mapping {
                ActionMapping::DefaultOffset => self.default[j],
                ActionMapping::Residual => state.q[j],
            };
            self.targets[j] = if finite {
                base + self.scale[a] * self.action[a] as f64
            } else {
                f64::NAN
            };
        }
        self.frame = (frame + 1).min(self.frames - 1);
        self.ticks += 1;
        &self.targets
    }

    /// [`PolicyRuntime::tick`] at the runtime's own frame counter.
    pub fn tick_next(&mut self, state: &RobotState) -> &[f64; NUM_JOINTS] {
        self.tick(state, self.frame)
    }

    /// [`PolicyRuntime::tick_next`] on a `LowState_`, with the targets written as f32 into
    /// `out` (what [`crate::run_deploy`]'s policy callback fills).
    pub fn tick_low_state(&mut self, s: &LowState, out: &mut [f32; NUM_JOINTS]) {
        let st = RobotState::from_low_state(s);
        let t = self.tick_next(&st);
        for j in 0..NUM_JOINTS {
            out[j] = t[j] as f32;
        }
    }

    fn push_history(&mut self, q: &[f64; NUM_JOINTS]) {
        if self.primed {
            self.head = (self.head + 1) % HISTORY_RING;
            self.ring[self.head] = *q;
        } else {
            self.ring = [*q; HISTORY_RING];
            self.head = 0;
            self.primed = true;
        }
    }

    fn assemble(&mut self, s: &RobotState, frame: usize) {
        let o = &mut self.obs;
        let mut i = 0;
        let mut push = |o: &mut [f32], v: f64| {
            o[i] = v as f32;
            i += 1;
        };
        for k in 0..3 {
            push(o, s.gyro[k]);
        }
        for g in projected_gravity(quat_normalize(s.imu_quat)) {
            push(o, g);
        }
        for &h in &self.hist_steps {
            let idx = (self.head + HISTORY_RING - h.min(HISTORY_RING - 1)) % HISTORY_RING;
            for j in 0..NUM_JOINTS {
                push(o, self.ring[idx][j] - self.default[j]);
            }
        }
        for j in 0..NUM_JOINTS {
            push(o, s.dq[j]);
        }
        for p in &self.prev {
            for &v in p {
                push(o, v);
            }
        }
        debug_assert_eq!(i, self.ref_offset);
        let (r0, r1) = (self.ref_offset, self.ref_offset + self.ref_dim);
        o[r0..r1].copy_from_slice(&self.table[frame * self.ref_dim..(frame + 1) * self.ref_dim]);
        o[r1..].copy_from_slice(&self.static_part);
    }

    /// The raw `policy` observation assembled by the last tick `[policy_dim]`.
    pub fn observation(&self) -> &[f32] {
        &self.obs
    }
    /// A student's object-state estimate `ŝ` of the last tick `[21·O]` (`None` for a policy
    /// without a world model).
    pub fn state_estimate(&self) -> Option<&[f32]> {
        self.student.as_ref().map(|(c, _)| c.state_estimate())
    }
    /// The normalized observation the network read on the last tick.
    pub fn normalized_observation(&self) -> &[f32] {
        &self.x
    }
    /// The last action (the network's mean action) `[23]`.
    pub fn action(&self) -> &[f32; NUM_ACTIONS] {
        &self.action
    }
    /// The last targets, rad `[29]` (the default pose before the first tick).
    pub fn targets(&self) -> &[f64; NUM_JOINTS] {
        &self.targets
    }
    /// The frame the next [`PolicyRuntime::tick_next`] uses.
    pub fn frame(&self) -> usize {
        self.frame
    }
    /// Clip frames `T`.
    pub fn frames(&self) -> usize {
        self.frames
    }
    /// Ticks since construction.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }
    /// The observation size.
    pub fn policy_dim(&self) -> usize {
        self.obs.len()
    }
    /// The deploy FSM's configuration with the artifact's default pose and PD gains (other
    /// fields at their defaults).
    pub fn fsm_config(&self) -> FsmConfig {
        // The clamp of the policy's targets follows the artifact's gains.
        FsmConfig::with_pose_and_gains(&self.default, &self.kp, &self.kd)
    }
}

/// Batch-1 latency of whole runtime ticks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickLatency {
    pub iters: usize,
    pub p50_us: f64,
    pub p99_us: f64,
    pub mean_us: f64,
    pub max_us: f64,
}

/// Times `iters` ticks (after `iters / 10 + 10` warm-up ticks) of `rt` on the calling thread,
/// on a synthetic state near the default pose that changes every tick and frames that cycle
/// through the clip. Resets `rt` before and after.
pub fn bench_ticks(rt: &mut PolicyRuntime, iters: usize) -> TickLatency {
    let iters = iters.max(1);
    let mut st = RobotState {
        q: rt.default,
        ..RobotState::default()
    };
    let mut times = vec![0f64; iters];
    let warm = iters / 10 + 10;
    rt.reset(0);
    for k in 0..warm + iters {
        let ph = k as f64 * 0.02;
        for j in 0..NUM_JOINTS {
            st.q[j] = rt.default[j] + 0.05 * (ph + j as f64).sin();
            st.dq[j] = 0.3 * (ph * 1.3 + j as f64).cos();
        }
        st.gyro = [0.1 * ph.sin(), 0.05 * ph.cos(), 0.02];
        st.imu_quat = [1.0, 0.01 * ph.sin(), 0.01 * ph.cos(), 0.0];
        let frame = k % rt.frames;
        let t0 = Instant::now();
        let t = rt.tick(&st, frame);
        std::hint::black_box(t);
        let dt = t0.elapsed().as_secs_f64() * 1e6;
        if k >= warm {
            times[k - warm] = dt;
        }
    }
    rt.reset(0);
    let mean_us = times.iter().sum::<f64>() / iters as f64;
    times.sort_by(|a, b| a.total_cmp(b));
    let q = |p: f64| times[((iters as f64 * p).ceil() as usize).clamp(1, iters) - 1];
    TickLatency {
        iters,
        p50_us: q(0.50),
        p99_us: q(0.99),
        mean_us,
        max_us: times[iters - 1],
    }
}
