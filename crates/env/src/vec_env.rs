//! `N` environments of one task, stepped in parallel over flat `f32` buffers.
//!
//! Buffers (row `i` belongs to env `i`):
//! * `policy` `[num_envs, policy_dim]`, `privileged` `[num_envs, privileged_dim]`,
//!   `world_model` `[num_envs, wm_dim]`, the critic-only `dynamics` `[num_envs, dynamics_dim]`
//!   (empty unless `[observation] dynamics_to_actor = false`) — layouts in [`crate::obs`];
//! * `rewards` `[num_envs]`, `terminated` / `time_outs` `[num_envs]` (0 or 1).
//!
//! After a step, rows of envs whose episode ended hold the first observation of the next
//! episode (auto-reset); `terminated` marks failures, `time_outs` marks the end of the clip or of
//! `max_steps` (bootstrap the value there). Each env has its own RNG seeded from
//! `(seed, env index)`, so results do not depend on the thread count.

use crate::env::{Env, EpisodeInfo};
use crate::spec::TaskSpec;
use crate::EnvError;
use haic_core::robot::NUM_ACTIONS;
use std::sync::Arc;

/// The environments and their buffers.
pub struct VecEnv {
    envs: Vec<Env>,
    spec: Arc<TaskSpec>,
    threads: usize,
    pub policy: Vec<f32>,
    pub privileged: Vec<f32>,
    pub world_model: Vec<f32>,
    /// The critic-only dynamics parameters `[num_envs, dynamics_dim]` (empty by default).
    pub dynamics: Vec<f32>,
    pub rewards: Vec<f32>,
    pub terminated: Vec<u8>,
    pub time_outs: Vec<u8>,
    /// Each env's reference action for its next step `[num_envs, 23]` ([`Env::reference_action`]);
    /// a residual teacher adds it to its network's output.
    pub ref_actions: Vec<f32>,
    finished: Vec<Option<EpisodeInfo>>,
    episodes: Vec<EpisodeInfo>,
}

/// A SplitMix64 step: decorrelated per-env seeds from one run seed.
fn mix(seed: u64, i: u64) -> u64 {
    let mut z = seed ^ (i.wrapping_add(1)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl VecEnv {
    /// `num_envs` environments of `spec`, reset, stepped on `threads` threads (0 = all cores).
    pub fn new(
        spec: Arc<TaskSpec>,
        num_envs: usize,
        seed: u64,
        threads: usize,
    ) -> Result<Self, EnvError> {
        Self::build(spec, None, num_envs, seed, threads)
    }

    /// `num_envs` environments over the clips of `set`: each random reset draws its clip
    /// (uniformly until [`VecEnv::set_clip_mix`]) and then its start frame. With one clip, the
    /// same envs as [`VecEnv::new`] of it.
    pub fn with_clips(
        set: Arc<crate::ClipSet>,
        num_envs: usize,
        seed: u64,
        threads: usize,
    ) -> Result<Self, EnvError> {
        let Some(spec) = set.specs.first().cloned() else {
            return Err(EnvError::Invalid {
                task: "?".into(),
                field: "clips".into(),
                expected: "at least one clip".into(),
                found: "none".into(),
            });
        };
        let set = (set.len() > 1).then_some(set);
        Self::build(spec, set, num_envs, seed, threads)
    }

    fn build(
        spec: Arc<TaskSpec>,
        set: Option<Arc<crate::ClipSet>>,
        num_envs: usize,
        seed: u64,
        threads: usize,
    ) -> Result<Self, EnvError> {
        if num_envs == 0 {
            return Err(EnvError::Invalid {
                task: spec.name.clone(),
                field: "num_envs".into(),
                expected: "≥ 1".into(),
                found: "0".into(),
            });
        }
        let threads = if threads == 0 {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        } else {
            threads
        };
        let (p, q, w) = (
            spec.layout.policy.dim(),
            spec.layout.privileged.dim(),
            spec.layout.world_model.dim(),
        );
        let k = spec.layout.dynamics.dim();
        let mut v = Self {
            envs: (0..num_envs)
                .map(|i| {
                    let mut e = Env::new(spec.clone(), mix(seed, i as u64));
                    e.clip_set = set.clone();
                    e
                })
                .collect(),
            spec,
            threads,
            policy: vec![0.0; num_envs * p],
            privileged: vec![0.0; num_envs * q],
            world_model: vec![0.0; num_envs * w],
            dynamics: vec![0.0; num_envs * k],
            rewards: vec![0.0; num_envs],
            terminated: vec![0; num_envs],
            time_outs: vec![0; num_envs],
            ref_actions: vec![0.0; num_envs * NUM_ACTIONS],
            finished: vec![None; num_envs],
            episodes: Vec::new(),
        };
        v.reset_all(None);
        Ok(v)
    }

    /// The task.
    pub fn spec(&self) -> &Arc<TaskSpec> {
        &self.spec
    }
    /// Number of environments.
    pub fn num_envs(&self) -> usize {
        self.envs.len()
    }
    /// Sizes of the policy, privileged and world-model groups.
    pub fn dims(&self) -> (usize, usize, usize) {
        (
            self.spec.layout.policy.dim(),
            self.spec.layout.privileged.dim(),
            self.spec.layout.world_model.dim(),
        )
    }
    /// The environments, read-only (rendering).
    pub fn envs(&self) -> &[Env] {
        &self.envs
    }
    /// The environments (for evaluation: recording, frames).
    pub fn envs_mut(&mut self) -> &mut [Env] {
        &mut self.envs
    }

    /// Resets every env, at frame `start` or at random frames.
    pub fn reset_all(&mut self, start: Option<usize>) {
        let (p, q, w) = self.dims();
        for (i, e) in self.envs.iter_mut().enumerate() {
            e.reset(
                start,
                &mut self.policy[i * p..(i + 1) * p],
                &mut self.privileged[i * q..(i + 1) * q],
                &mut self.world_model[i * w..(i + 1) * w],
            );
        }
        self.refresh_ref_actions();
        self.refresh_dynamics();
    }

    /// Every env's [`Env::gravity_action`] into `out` `[N, 23]`.
    pub fn gravity_actions(&self, out: &mut [f32]) {
        for (e, g) in self.envs.iter().zip(out.chunks_mut(NUM_ACTIONS)) {
            e.gravity_action(g);
        }
    }

    /// Adds every env's feedforward terms ([`Env::add_feedforward`]: gravity compensation, grip)
    /// to `out` `[N, 23]` in place (a residual teacher's action base with `--gravity-ff on` /
    /// `--grip-ff N`); allocates nothing.
    pub fn add_feedforward(&self, ff: crate::Feedforward, out: &mut [f32]) {
        if !ff.any() {
            return;
        }
        for (e, o) in self.envs.iter().zip(out.chunks_mut(NUM_ACTIONS)) {
            e.add_feedforward(ff, o);
        }
    }

    fn refresh_ref_actions(&mut self) {
        for (e, r) in self
            .envs
            .iter()
            .zip(self.ref_actions.chunks_mut(NUM_ACTIONS))
        {
            e.reference_action(r);
        }
    }

    /// Every env's `dynamics` row ([`Env::write_dynamics`]; nothing when the group is empty).
    pub(crate) fn refresh_dynamics(&mut self) {
        let k = self.spec.layout.dynamics.dim();
        if k == 0 {
            return;
        }
        for (e, r) in self.envs.iter().zip(self.dynamics.chunks_mut(k)) {
            e.write_dynamics(r);
        }
    }

    /// Frames random resets may start at (`[0, T − min_remaining_frames)`).
    pub fn start_frames(&self) -> usize {
        self.envs[0].start_frames()
    }

    /// Random resets of every env draw their start frame from `d` (`None` = uniform).
    pub fn set_start_distribution(&mut self, d: Option<crate::start_sampling::StartDistribution>) {
        let d = d.map(Arc::new);
        for e in &mut self.envs {
            e.set_start_distribution(d.clone());
        }
    }

    /// Random resets of a multi-clip task draw their clip and start frame from `m`.
    pub fn set_clip_mix(&mut self, m: Option<crate::env::ClipMix>) {
        let m = m.map(Arc::new);
        for e in &mut self.envs {
            e.set_clip_mix(m.clone());
        }
    }

    /// Each env's current clip index `[num_envs]` (all 0 for a one-clip task).
    pub fn clip_indices(&self) -> Vec<usize> {
        self.envs.iter().map(Env::clip_index).collect()
    }

    /// Puts env `i` on clip `clips[i]` (before [`VecEnv::restore_state`] of a multi-clip run,
    /// whose saved episodes each belong to a clip); ignored without a clip set.
    ///
    /// # Errors
    /// [`EnvError::Size`] when `clips` does not have one entry per env.
    pub fn set_clip_indices(&mut self, clips: &[usize]) -> Result<(), EnvError> {
        if clips.len() != self.envs.len() {
            return Err(EnvError::Size {
                what: "clip indices [num_envs]",
                expected: self.envs.len(),
                found: clips.len(),
            });
        }
        for (e, &c) in self.envs.iter_mut().zip(clips) {
            e.use_clip(c);
        }
        Ok(())
    }

    /// Steps every env with `actions` `[num_envs, 23]`.
    pub fn step(&mut self, actions: &[f32]) -> Result<(), EnvError> {
        let n = self.envs.len();
        if actions.len() != n * NUM_ACTIONS {
            return Err(EnvError::Size {
                what: "actions [num_envs, 23]",
                expected: n * NUM_ACTIONS,
                found: actions.len(),
            });
        }
        let (p, q, w) = self.dims();
        let work = |envs: &mut [Env],
                    act: &[f32],
                    pol: &mut [f32],
                    prv: &mut [f32],
                    wm: &mut [f32],
                    rew: &mut [f32],
                    term: &mut [u8],
                    to: &mut [u8],
                    fin: &mut [Option<EpisodeInfo>]| {
            for (k, e) in envs.iter_mut().enumerate() {
                let (r, t, o, info) = e.step(
                    &act[k * NUM_ACTIONS..(k + 1) * NUM_ACTIONS],
                    &mut pol[k * p..(k + 1) * p],
                    &mut prv[k * q..(k + 1) * q],
                    &mut wm[k * w..(k + 1) * w],
                );
                rew[k] = r as f32;
                term[k] = t as u8;
                to[k] = o as u8;
                fin[k] = info;
            }
        };
        if self.threads <= 1 || n == 1 {
            work(
                &mut self.envs,
                actions,
                &mut self.policy,
                &mut self.privileged,
                &mut self.world_model,
                &mut self.rewards,
                &mut self.terminated,
                &mut self.time_outs,
                &mut self.finished,
            );
        } else {
            // Small chunks handed out on demand: envs whose robots lie on the ground cost two to
            // three times more than standing ones, so fixed halves would leave a core idle.
            let per = n.div_ceil(self.threads * 8).max(1);
            let items: Vec<_> = self
                .envs
                .chunks_mut(per)
                .zip(actions.chunks(per * NUM_ACTIONS))
                .zip(self.policy.chunks_mut(per * p))
                .zip(self.privileged.chunks_mut(per * q))
                // A task without objects has no world-model target: empty rows, not a short zip.
                .zip(
                    self.world_model
                        .chunks_mut((per * w).max(1))
                        .chain(std::iter::repeat_with(|| -> &mut [f32] { &mut [] })),
                )
                .zip(self.rewards.chunks_mut(per))
                .zip(self.terminated.chunks_mut(per))
                .zip(self.time_outs.chunks_mut(per))
                .zip(self.finished.chunks_mut(per))
                .collect();
            let queue = std::sync::Mutex::new(items.into_iter());
            std::thread::scope(|s| {
                for _ in 0..self.threads {
                    s.spawn(|| loop {
                        let next = queue
                            .lock()
                            .expect("no worker panics while holding the queue")
                            .next();
                        let Some(((((((((envs, act), pol), prv), wm), rew), term), to), fin)) =
                            next
                        else {
                            break;
                        };
                        work(envs, act, pol, prv, wm, rew, term, to, fin);
                    });
                }
            });
        }
        for f in self.finished.iter_mut() {
            if let Some(info) = f.take() {
                self.episodes.push(info);
            }
        }
        self.refresh_ref_actions();
        self.refresh_dynamics();
        Ok(())
    }

    /// Episodes finished since the last call.
    pub fn drain_episodes(&mut self) -> Vec<EpisodeInfo> {
        std::mem::take(&mut self.episodes)
    }

    /// Starts (or stops) accumulating per-env timing: (time in `mj_step`, whole step).
    pub fn set_timing(&mut self, on: bool) {
        for e in &mut self.envs {
            e.timing = on.then_some((std::time::Duration::ZERO, std::time::Duration::ZERO));
        }
    }

    /// Sum over envs of (time in `mj_step`, whole step), if timing.
    pub fn timing(&self) -> Option<(std::time::Duration, std::time::Duration)> {
        let mut acc = None;
        for e in &self.envs {
            if let Some((a, b)) = e.timing {
                let (x, y) = acc.unwrap_or((std::time::Duration::ZERO, std::time::Duration::ZERO));
                acc = Some((x + a, y + b));
            }
        }
        acc
    }

    /// Last step's weighted reward terms of env `i`.
    pub fn last_terms(&self, i: usize) -> &[f64] {
        &self.envs[i].last_terms
    }
}
