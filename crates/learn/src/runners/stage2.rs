//! Stage 2 (paper Eq. 5): the student acts and learns by PPO; the world model keeps learning.
//!
//! The authors' `ppo_haic_finetune`, started from a stage-1 checkpoint (its iteration counter,
//! the critic and the adaptive learning rate carry over):
//!
//! ```text
//! policy ─► policy normalizer (the teacher's policy slice, frozen) ─► p̃ [n, P]
//! p̃ ─► EMA object adapter ─► ŝ ─► projection ─► EMA privilege adapter ─► ẑ [n, 256]
//! p̃ ++ ẑ ─► student actor ─► action mean (no residual)
//! policy ++ privileged ─► critic normalizer (frozen) ─► privileged critic (continued)
//! ```
//! (the critic reads `policy ++ privileged ++ dynamics` when the task has the critic-only
//! `dynamics` group, `[observation] dynamics_to_actor = false`).
//!
//! * **PPO sends no gradient into the world model**: the rollout stores `p̃ ++ ẑ` as the
//!   actor's input, so the surrogate's gradient stops at the student's first layer.
//! * After PPO, the world model learns on the rollout with [`PrivilegeInput::Predicted`]: the
//!   privilege adapter reads `ŝ` and its projection (online weights), and its loss reaches the
//!   object adapter through both; the target latent is the frozen stage-1 teacher's
//!   `priv_feature`. First-step rows are left out (no acceleration yet).
//! * Then the EMA copies move by the world model's `ema_rate` (0.04) per iteration.
//! * Normalizers are frozen (the authors freeze them in stage 2).
//!
//! Checkpoint tensors: `ac.*`/`adam.*` (the student as a plain actor, the critic, σ),
//! `wm.*`, `teacher.*` (the frozen stage-1 teacher, [`ActorCritic::save`]) and
//! `s2.policy_norm.*`; the [`Stage2Config`] is the metadata's `stage2`.

use haic_core::robot::NUM_ACTIONS;
use haic_env::{EpisodeInfo, VecEnv};
use haic_nn::{Checkpoint, Rng, RunningNorm};
use serde::{Deserialize, Serialize};

use crate::algorithms::{Ppo, PpoConfig};
use crate::modules::ActorCritic;
use crate::modules::TeacherActor;
use crate::rows::concat_rows;
use crate::runners::stage1::{Stage1, Stage1Log, WM_COLUMNS};
use crate::storage::{randperm, Rollout};
use crate::teacher_rows::TeacherRows;
use crate::world_model::{
    history, PrivilegeInput, ProprioHistory, Weights, WorldModel, WorldModelBatch, WorldModelConfig,
};
use crate::LearnError;

/// Stage-2 hyper-parameters; missing fields take the default, unknown ones are refused.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Stage2Config {
    /// The world model's hyper-parameters (a handover takes stage 1's).
    pub world_model: WorldModelConfig,
    /// World-model passes over the rollout per iteration. Default 2 (the authors'); 0 = PPO
    /// only (the world model is then left as it is, for tests and ablations).
    pub epochs: usize,
    /// Mini-batches per pass. Default 8 (the authors').
    pub mini_batches: usize,
    /// Whether the frozen stage-1 teacher's actions are residual (reference action + network).
    /// Recorded at the handover from the stage-1 contract (the stage-2 contract describes the
    /// student, which has none), so that the teacher can still be evaluated. Default true (the
    /// authors' teacher).
    pub teacher_residual_actions: bool,
    /// The frozen teacher's feedforward terms (its residual base's gravity compensation and
    /// grip, stage 1's contract `reference_gravity` / `reference_grip_n`), recorded at the
    /// handover for the same reason; the student acts without them. Absent (a checkpoint from
    /// before this field) = none.
    #[serde(default)]
    pub teacher_feedforward: haic_env::Feedforward,
    /// The student's action σ at the handover, action units: the authors' `ppo_haic_finetune`
    /// resets a loaded policy's σ to 0.5, whatever the distilled σ (the teacher's, which PPO may
    /// have shrunk far below it). `None` keeps the distilled σ. Default 0.5; used at the handover
    /// only (a resume keeps the run's σ).
    pub init_std: Option<f32>,
}

impl Default for Stage2Config {
    fn default() -> Self {
        Stage2Config {
            world_model: WorldModelConfig::default(),
            epochs: 2,
            mini_batches: 8,
            teacher_residual_actions: true,
            teacher_feedforward: haic_env::Feedforward::NONE,
            init_std: Some(0.5),
        }
    }
}

impl Stage2Config {
    /// Checks every value's domain.
    ///
    /// # Errors
    /// [`LearnError::Config`] naming the field.
    pub fn validate(&self) -> Result<(), LearnError> {
        self.world_model.validate()?;
        if self.mini_batches == 0 {
            return Err(LearnError::Config(
                "stage 2: `mini_batches` must be ≥ 1".into(),
            ));
        }
        if let Some(s) = self.init_std {
            if !(s.is_finite() && s > 0.0) {
                return Err(LearnError::Config(format!("stage 2: `init_std` = {s}: expected a σ > 0 in action units (or none: keep the distilled σ)")));
            }
        }
        Ok(())
    }
}

/// What one stage-2 rollout produced.
#[derive(Debug, Default)]
pub struct RolloutStats {
    /// Episodes finished.
    pub episodes: Vec<EpisodeInfo>,
    /// Sum of the step rewards.
    pub reward_sum: f64,
    /// Seconds stepping the envs.
    pub sim_s: f64,
    /// Seconds in normalization, the world model and the networks.
    pub infer_s: f64,
}

/// The stage-2 state besides the student's PPO learner.
#[derive(Clone, Debug)]
pub struct Stage2 {
    cfg: Stage2Config,
    /// The world model (online weights trained, EMA weights driving the rollout).
    pub world_model: WorldModel,
    /// The frozen stage-1 teacher (actor with its encoder, its normalizers): the target latent.
    pub teacher: ActorCritic,
    /// Normalizer of the `policy` group `[P]` (the teacher's, sliced; frozen).
    pub policy_norm: RunningNorm,
    teacher_tape: crate::modules::ActorTape,
    /// Normalized `policy` per rollout row `[T·N, P]`.
    policy: Vec<f32>,
    /// `world_model` targets per row `[T·N, W]`.
    targets: Vec<f32>,
    /// The teacher's latent per row `[T·N, L]`.
    latents: Vec<f32>,
    /// 1 where the row is an episode's first observation `[T·N]`.
    first: Vec<u8>,
    env_first: Vec<u8>,
    /// The `rma` variant's per-env history ring (built at the first rollout).
    history: Option<ProprioHistory>,
    /// Its rows per rollout row `[T·N, H·87]` (empty for the other variants).
    history_rows: Vec<f32>,
    /// The frozen teacher's and the critic's raw rows of the envs' current observations.
    rows: TeacherRows,
}

/// The `policy` slice `[..P]` of a normalizer over `policy ++ privileged`, with its eps and clip.
pub(crate) fn slice_norm(n: &RunningNorm, p: usize) -> RunningNorm {
    let mut out = RunningNorm::new(p).with_eps(n.eps()).with_clip(n.clip());
    out.merge_stats(n.count(), &n.mean()[..p], &n.var()[..p]);
    out
}

impl Stage2 {
    /// The per-env state this stage carries across iterations (which env's next observation
    /// starts an episode, the `rma` variant's history rings), for an exact resume.
    pub fn per_env_state(&self) -> crate::resume_state::PerEnvState {
        crate::resume_state::PerEnvState {
            env_first: self.env_first.clone(),
            history: self.history.clone(),
        }
    }

    /// Restores [`Stage2::per_env_state`].
    pub fn set_per_env_state(&mut self, s: crate::resume_state::PerEnvState) {
        self.env_first = s.env_first;
        self.history = s.history;
    }

    /// The handover from stage 1: the student becomes the PPO actor (a plain actor over
    /// `P + L` inputs, its σ), the teacher's critic and critic normalizer continue, the teacher
    /// itself is kept frozen, the policy normalizer is the teacher's `policy` slice, and the
    /// PPO optimizer starts fresh at the teacher's adapted learning rate. Returns the student's
    /// learner and the stage-2 state.
    ///
    /// # Errors
    /// [`LearnError::Config`] on an invalid config.
    pub fn handover(
        cfg: Stage2Config,
        teacher: Ppo,
        s1: Stage1,
        threads: usize,
    ) -> Result<(Ppo, Self), LearnError> {
        cfg.validate()?;
        let p = s1.world_model.policy_dim();
        let mut student = s1.distiller.student;
        if let Some(s) = cfg.init_std {
            student.dist.log_std.values.fill(s.ln());
        }
        let lr = teacher.adam.lr;
        let ac = ActorCritic {
            actor: TeacherActor {
                mlp: student.mlp,
                encoder: None,
            },
            critic: teacher.ac.critic.clone(),
            dist: student.dist,
            actor_norm: RunningNorm::new(p + student_latent(&s1.world_model)),
            critic_norm: teacher.ac.critic_norm.clone(),
            normalize: teacher.ac.normalize,
        };
        // Stage 2 leaves out the first five steps of each episode from PPO (the authors' code: the
        // world model reads a history that is still filling).
        let ppo_cfg = PpoConfig {
            priv_encoder: None,
            actor_output_gain: 1.0,
            ignore_steps_upto: Some(5),
            ..teacher.cfg.clone()
        };
        let mut ppo = Ppo::from_parts(ppo_cfg, ac, threads);
        ppo.adam.lr = lr;
        let policy_norm = slice_norm(&teacher.ac.actor_norm, p);
        Ok((
            ppo,
            Self::from_parts(cfg, s1.world_model, teacher.ac, policy_norm, threads),
        ))
    }

    fn from_parts(
        cfg: Stage2Config,
        world_model: WorldModel,
        teacher: ActorCritic,
        policy_norm: RunningNorm,
        threads: usize,
    ) -> Self {
        Stage2 {
            cfg,
            world_model,
            teacher,
            policy_norm,
            teacher_tape: crate::modules::ActorTape::new(threads),
            policy: Vec::new(),
            targets: Vec::new(),
            latents: Vec::new(),
            first: Vec::new(),
            env_first: Vec::new(),
            history: None,
            history_rows: Vec::new(),
            rows: TeacherRows::default(),
        }
    }

    /// The hyper-parameters.
    pub fn config(&self) -> &Stage2Config {
        &self.cfg
    }

    /// One rollout of `steps` steps: the student acts through the EMA world model (see the
    /// module docs); fills `ro` (actor input `p̃ ++ ẑ`, critic input normalized, actions, log
    /// probabilities, values, rewards) and the world model's training rows.
    ///
    /// # Errors
    /// Environment failures.
    pub fn rollout(
        &mut self,
        ppo: &mut Ppo,
        venv: &mut VecEnv,
        ro: &mut Rollout,
        rng: &mut Rng,
    ) -> Result<RolloutStats, LearnError> {
        let (n, steps) = (venv.num_envs(), ro.steps);
        let (p, q, _) = venv.dims();
        let (w, l) = (
            haic_core::contract::OBJECT_STATE_DIM * self.world_model.num_objects(),
            self.world_model.latent_dim(),
        );
        // The critic also reads the `dynamics` group (K columns, 0 by default).
        let k = venv.spec().layout.dynamics.dim();
        let (da, dc) = (p + l, p + q + k);
        let hd = self.world_model.history_dim();
        if self.first.len() != steps * n {
            self.history_rows = vec![0.0; steps * n * hd];
            self.policy = vec![0.0; steps * n * p];
            self.targets = vec![0.0; steps * n * w];
            self.latents = vec![0.0; steps * n * l];
            self.first = vec![0; steps * n];
        }
        if self.env_first.len() != n {
            self.env_first = vec![1; n];
        }
        if ro.shared_obs {
            ro.set_shared_obs(false);
        }
        ro.sigma = ppo.ac.dist.std();
        let mut out = RolloutStats::default();
        let mut tnorm = vec![0f32; n * (p + q)];
        let (mut pn, mut s_hat, mut z_hat) =
            (vec![0f32; n * p], vec![0f32; n * w], vec![0f32; n * l]);
        let gamma = ppo.cfg.gamma;
        for t in 0..steps {
            let t0 = std::time::Instant::now();
            self.rows.fill(venv);
            ppo.ac.normalize_critic(
                self.rows.critic(),
                false,
                &mut ro.critic_obs[t * n * dc..(t + 1) * n * dc],
            );
            pn.copy_from_slice(&venv.policy);
            if ppo.ac.normalize {
                self.policy_norm.normalize(&mut pn);
            }
            let hist = history::push_into(
                &mut self.history,
                self.world_model.history(),
                &pn,
                p,
                &self.env_first,
            );
            self.history_rows[t * n * hd..(t + 1) * n * hd].copy_from_slice(hist);
            self.world_model
                .infer(&pn, hist, n, Weights::Ema, &mut s_hat, &mut z_hat)?;
            concat_rows(
                &pn,
                p,
                &z_hat,
                l,
                &mut ro.actor_obs[t * n * da..(t + 1) * n * da],
            );
            // The world model's training rows: the teacher's latent is the privilege target.
            self.teacher
                .normalize_actor(self.rows.teacher(), false, &mut tnorm);
            let z = self
                .teacher
                .actor
                .priv_feature(&mut self.teacher_tape, &tnorm, n)
                .ok_or_else(|| {
                    LearnError::Config(
                        "stage 2: the stage-1 teacher has no privileged encoder".into(),
                    )
                })?;
            self.latents[t * n * l..(t + 1) * n * l].copy_from_slice(z);
            self.policy[t * n * p..(t + 1) * n * p].copy_from_slice(&pn);
            self.targets[t * n * w..(t + 1) * n * w].copy_from_slice(&venv.world_model);
            self.first[t * n..(t + 1) * n].copy_from_slice(&self.env_first);
            let (ra, r1) = (
                t * n * NUM_ACTIONS..(t + 1) * n * NUM_ACTIONS,
                t * n..(t + 1) * n,
            );
            ppo.act(
                &ro.actor_obs[t * n * da..(t + 1) * n * da],
                &ro.critic_obs[t * n * dc..(t + 1) * n * dc],
                n,
                rng,
                &mut ro.actions[ra.clone()],
                &mut ro.mu[ra.clone()],
                &mut ro.log_probs[r1.clone()],
                &mut ro.values[r1],
            );
            let t1 = std::time::Instant::now();
            venv.step(&ro.actions[ra])?;
            out.sim_s += t1.elapsed().as_secs_f64();
            out.infer_s += (t1 - t0).as_secs_f64();
            out.reward_sum += venv.rewards.iter().map(|&r| r as f64).sum::<f64>();
            ro.store_step(t, &venv.rewards, &venv.terminated, &venv.time_outs, gamma);
            for (f, (&te, &to)) in self
                .env_first
                .iter_mut()
                .zip(venv.terminated.iter().zip(&venv.time_outs))
            {
                *f = (te != 0 || to != 0) as u8;
            }
            out.episodes.extend(venv.drain_episodes());
        }
        Ok(out)
    }

    /// The critic's normalized input of the envs' current observations `[N, P + Q + K]`
    /// (`policy ++ privileged ++ dynamics`, K = 0 by default; for the bootstrap value).
    pub fn critic_input(&mut self, ppo: &mut Ppo, venv: &VecEnv, out: &mut [f32]) {
        self.rows.fill(venv);
        ppo.ac.normalize_critic(self.rows.critic(), false, out);
    }

    /// The world model's pass over the last rollout (predicted inputs, see the module docs),
    /// then one EMA step. Returns the losses and errors (the distillation columns NaN).
    ///
    /// # Errors
    /// Divergence of the world model.
    pub fn update(&mut self, rng: &mut Rng) -> Result<Stage1Log, LearnError> {
        let t0 = std::time::Instant::now();
        let rows = self.first.len();
        let (p, w, l) = (
            self.world_model.policy_dim(),
            haic_core::contract::OBJECT_STATE_DIM * self.world_model.num_objects(),
            self.world_model.latent_dim(),
        );
        let hd = self.world_model.history_dim();
        let keep: Vec<usize> = (0..rows).filter(|&r| self.first[r] == 0).collect();
        let mut acc = [0f64; WM_COLUMNS];
        let mut batches = 0usize;
        if !keep.is_empty() && self.cfg.epochs > 0 {
            let nb = self.cfg.mini_batches.min(keep.len());
            let (mut pol, mut tgt, mut lat, mut hist) =
                (Vec::new(), Vec::new(), Vec::new(), Vec::new());
            for _ in 0..self.cfg.epochs {
                let perm = randperm(keep.len(), rng);
                for chunk in perm.chunks(keep.len().div_ceil(nb)) {
                    pol.clear();
                    tgt.clear();
                    lat.clear();
                    hist.clear();
                    for &k in chunk {
                        let r = keep[k];
                        pol.extend_from_slice(&self.policy[r * p..(r + 1) * p]);
                        tgt.extend_from_slice(&self.targets[r * w..(r + 1) * w]);
                        lat.extend_from_slice(&self.latents[r * l..(r + 1) * l]);
                        hist.extend_from_slice(&self.history_rows[r * hd..(r + 1) * hd]);
                    }
                    let b = WorldModelBatch {
                        rows: chunk.len(),
                        policy: &pol,
                        history: &hist,
                        object_state: &tgt,
                        target_latent: &lat,
                    };
                    let st = self.world_model.update(&b, PrivilegeInput::Predicted)?;
                    for (s, v) in acc.iter_mut().zip(Stage1Log::wm_values(&st)) {
                        *s += v;
                    }
                    batches += 1;
                }
            }
        }
        self.world_model.ema_step()?;
        Ok(Stage1Log::from_sums(
            &acc,
            batches,
            keep.len(),
            t0.elapsed().as_secs_f64(),
        ))
    }

    /// Writes `wm.*`, `teacher.*` and `s2.policy_norm.*`.
    ///
    /// # Errors
    /// Duplicate tensor names.
    pub fn save(&self, ckpt: &mut Checkpoint) -> Result<(), LearnError> {
        self.world_model.save(ckpt, "wm")?;
        self.teacher.save(ckpt, "teacher")?;
        self.policy_norm.save(ckpt, "s2.policy_norm")?;
        Ok(())
    }

    /// Restores the state written by [`Stage2::save`] under `cfg`.
    ///
    /// # Errors
    /// Missing or mis-shaped tensors.
    pub fn load(cfg: Stage2Config, ckpt: &Checkpoint, threads: usize) -> Result<Self, LearnError> {
        cfg.validate()?;
        let wm = WorldModel::load(cfg.world_model.clone(), ckpt, "wm", threads)?;
        let teacher = ActorCritic::from_checkpoint(ckpt, "teacher")?;
        let mut policy_norm = RunningNorm::new(wm.policy_dim());
        policy_norm.load(ckpt, "s2.policy_norm")?;
        Ok(Self::from_parts(cfg, wm, teacher, policy_norm, threads))
    }
}

fn student_latent(wm: &WorldModel) -> usize {
    wm.latent_dim()
}

#[cfg(test)]
mod tests {
    use std::path::{Path, PathBuf};

    use super::*;
    use crate::checkpoint::LoadedCheckpoint;
    use crate::runners::config::TrainConfig;
    use crate::runners::stage1::Stage1Config;
    use crate::runners::teacher::{train, Trainer};

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("haic_stage2_{name}_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    fn base(out: &Path, iterations: u64) -> TrainConfig {
        let mut c = TrainConfig {
            num_envs: 4,
            iterations: Some(iterations),
            seed: 5,
            checkpoint_every: 1,
            threads: 1,
            residual_actions: true,
            ..TrainConfig::new("default", out)
        };
        c.ppo.priv_encoder = Some(crate::modules::EncoderConfig::default());
        c
    }

    fn finetune(from: &Path, out: &Path, iterations: u64, epochs: usize) -> TrainConfig {
        TrainConfig {
            finetune_from: Some(from.to_path_buf()),
            stage2: Some(Stage2Config {
                epochs,
                ..Default::default()
            }),
            ..base(out, iterations)
        }
    }

    fn flat(m: &haic_nn::Mlp) -> Vec<u32> {
        m.params.values.iter().map(|v| v.to_bits()).collect()
    }

    #[test]
    fn handover_keeps_normalizers_and_counters_and_ppo_leaves_the_adapters_alone() {
        let (s1, s2, s2b) = (tmp("s1"), tmp("s2"), tmp("s2b"));
        train(
            TrainConfig {
                stage1: Some(Stage1Config::default()),
                ..base(&s1, 1)
            },
            &mut |_| {},
        )
        .unwrap();
        let lc = LoadedCheckpoint::open(&s1).unwrap();
        let teacher = lc.learner(1).unwrap();
        let st1 = Stage1::load(lc.meta.stage1.clone().unwrap(), &lc.ckpt, 1).unwrap();
        let p = st1.world_model.policy_dim();

        // The handover: counters, normalizers, critic, student, learning rate.
        let tr = Trainer::new(&finetune(&s1, &s2, 3, 0)).unwrap();
        assert_eq!(
            (tr.state.iteration, tr.state.env_steps),
            (lc.meta.state.iteration, lc.meta.state.env_steps)
        );
        let s = tr.stage2.as_ref().unwrap();
        assert_eq!(tr.ppo.ac.critic_norm, teacher.ac.critic_norm);
        assert_eq!(tr.ppo.ac.critic, teacher.ac.critic);
        assert_eq!(s.teacher.actor_norm, teacher.ac.actor_norm);
        assert_eq!(s.policy_norm.count(), teacher.ac.actor_norm.count());
        assert_eq!(s.policy_norm.mean(), &teacher.ac.actor_norm.mean()[..p]);
        assert_eq!(s.policy_norm.var(), &teacher.ac.actor_norm.var()[..p]);
        assert_eq!(tr.ppo.ac.actor.mlp, st1.distiller.student.mlp);
        // σ is reset to the authors' 0.5 (the distilled one is the teacher's).
        assert!(
            tr.ppo.ac.dist.std().iter().all(|&s| (s - 0.5).abs() < 1e-6),
            "{:?}",
            tr.ppo.ac.dist.std()
        );
        assert_ne!(
            st1.distiller.student.dist.log_std.values,
            tr.ppo.ac.dist.log_std.values
        );
        let kept = Trainer::new(&TrainConfig {
            stage2: Some(Stage2Config {
                init_std: None,
                ..Default::default()
            }),
            ..finetune(&s1, &tmp("s2_kept"), 3, 0)
        })
        .unwrap();
        assert_eq!(
            kept.ppo.ac.dist.log_std.values,
            st1.distiller.student.dist.log_std.values
        );
        drop(kept);
        let bad = Stage2Config {
            init_std: Some(0.0),
            ..Default::default()
        };
        assert!(bad.validate().unwrap_err().to_string().contains("init_std"));
        assert!(tr.ppo.ac.actor.encoder.is_none());
        assert_eq!(tr.ppo.ac.actor_in(), p + 256);
        assert_eq!(tr.ppo.adam.lr, teacher.adam.lr);
        assert_eq!(
            flat(&s.world_model.object.mlp),
            flat(&st1.world_model.object.mlp)
        );
        let (obj0, priv0) = (
            flat(&s.world_model.object.mlp),
            flat(&s.world_model.privilege.mlp),
        );
        let (eobj0, epriv0) = (
            flat(&s.world_model.ema_object.mlp),
            flat(&s.world_model.ema_privilege.mlp),
        );
        assert_eq!(obj0, eobj0, "stage 1 saved its EMA as a hard copy");
        let student0 = flat(&tr.ppo.ac.actor.mlp);
        drop(tr);

        // PPO only (no world-model pass): two iterations move the student, not the adapters
        // (online nor EMA), and the normalizers stay frozen.
        let mut rows = Vec::new();
        let out = train(finetune(&s1, &s2, 3, 0), &mut |r| rows.push(r.clone())).unwrap();
        assert_eq!(
            rows.iter().map(|r| r.iteration).collect::<Vec<_>>(),
            vec![2, 3]
        );
        assert!(rows
            .iter()
            .all(|r| r.value_loss.is_finite() && r.kl.is_finite()));
        let lc2 = LoadedCheckpoint::open(&out.checkpoint).unwrap();
        assert!(lc2.meta.stage2.is_some() && lc2.meta.stage1.is_none());
        let st2 = Stage2::load(lc2.meta.stage2.clone().unwrap(), &lc2.ckpt, 1).unwrap();
        let ppo2 = Ppo::load(lc2.meta.ppo.clone(), &lc2.ckpt, 1).unwrap();
        assert_eq!(flat(&st2.world_model.object.mlp), obj0);
        assert_eq!(flat(&st2.world_model.privilege.mlp), priv0);
        assert_eq!(flat(&st2.world_model.ema_object.mlp), eobj0);
        assert_eq!(flat(&st2.world_model.ema_privilege.mlp), epriv0);
        assert_ne!(
            flat(&ppo2.ac.actor.mlp),
            student0,
            "PPO trained the student"
        );
        assert_eq!(ppo2.ac.critic_norm, teacher.ac.critic_norm, "frozen");
        assert_eq!(st2.policy_norm.mean(), &teacher.ac.actor_norm.mean()[..p]);

        // With the world-model pass: the adapters learn on predicted inputs, the EMA follows,
        // the log has the world-model columns.
        let mut rows = Vec::new();
        let out = train(finetune(&s1, &s2b, 2, 2), &mut |r| rows.push(r.clone())).unwrap();
        let r = rows[0].stage1.expect("world-model columns");
        assert!(r.wm_total_loss.is_finite() && r.wm_pos_m > 0.0 && r.distill_loss.is_nan());
        let lc3 = LoadedCheckpoint::open(&out.checkpoint).unwrap();
        let st3 = Stage2::load(lc3.meta.stage2.clone().unwrap(), &lc3.ckpt, 1).unwrap();
        assert_ne!(flat(&st3.world_model.object.mlp), obj0);
        assert_ne!(flat(&st3.world_model.ema_object.mlp), eobj0);
        assert_ne!(
            flat(&st3.world_model.ema_object.mlp),
            flat(&st3.world_model.object.mlp)
        );
        assert_eq!(
            st3.world_model.updates(),
            16 + 16,
            "stage 1's 2 × 8 steps, then one stage-2 iteration's 2 × 8"
        );
        let log = std::fs::read_to_string(s2b.join("log.csv")).unwrap();
        assert!(log.lines().next().unwrap().contains("wm/pos_m"));

        // Resume of stage 2: learner and world model bit for bit, and it continues.
        let resumed = Trainer::new(&TrainConfig {
            resume: Some(s2b.clone()),
            ..base(&tmp("unused"), 3)
        })
        .unwrap();
        assert_eq!(resumed.ppo.ac, ppo_of(&lc3));
        assert_eq!(
            resumed.ppo.adam,
            Ppo::load(lc3.meta.ppo.clone(), &lc3.ckpt, 1).unwrap().adam
        );
        let mut ck = Checkpoint::new();
        resumed.stage2.as_ref().unwrap().save(&mut ck).unwrap();
        // Debug text: exact for floats (shortest round trip) and equal for the NaN that marks an
        // absent normalizer clip, which `==` would not be.
        let pick = |c: &Checkpoint| -> Vec<String> {
            c.tensors()
                .iter()
                .filter(|t| {
                    t.name.starts_with("wm.")
                        || t.name.starts_with("teacher.")
                        || t.name.starts_with("s2.")
                })
                .map(|t| format!("{t:?}"))
                .collect()
        };
        assert_eq!(pick(&ck), pick(&lc3.ckpt));
        drop(resumed);
        let s = train(
            TrainConfig {
                resume: Some(s2b.clone()),
                ..base(&tmp("unused"), 3)
            },
            &mut |_| {},
        )
        .unwrap();
        assert_eq!(s.iterations, 3);
        // A teacher run cannot be fine-tuned.
        let e = Trainer::new(&finetune(&out_teacher(), &tmp("unused3"), 2, 2))
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("stage-1"), "{e}");
        for d in [
            s1,
            s2,
            s2b,
            tmp("unused"),
            tmp("unused3"),
            tmp("teacher_only"),
        ] {
            std::fs::remove_dir_all(d).ok();
        }
    }

    fn ppo_of(lc: &LoadedCheckpoint) -> ActorCritic {
        Ppo::load(lc.meta.ppo.clone(), &lc.ckpt, 1).unwrap().ac
    }

    fn out_teacher() -> PathBuf {
        let d = tmp("teacher_only");
        train(base(&d, 1), &mut |_| {}).unwrap();
        d
    }
}
