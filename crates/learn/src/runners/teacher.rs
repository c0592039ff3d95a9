//! The teacher training loop: rollouts on a [`VecEnv`], PPO updates, logging, checkpoints.
//!
//! Run folder layout:
//! ```text
//! <out>/config.toml                     resolved configuration (task config included)
//! <out>/log.csv                         one row per iteration, flushed each row
//! <out>/curves.png                      training curves, rewritten with each checkpoint
//! <out>/checkpoints/ckpt_000050.bin     weights, Adam, normalizers, counters, metadata
//! <out>/checkpoints/ckpt_000050.json    the metadata (contract, task config, PPO config, counters)
//! ```
//! The teacher's actor and critic both read `policy ++ privileged` (concatenated per row); with
//! `ppo.priv_encoder` the actor runs its `privileged` slice through the privileged encoder
//! first ([`crate::modules::TeacherActor`]). With `[observation] dynamics_to_actor = false` the
//! critic reads `policy ++ privileged ++ dynamics` (the paper's: dynamics parameters for the
//! critic only) and the rollout stores its inputs apart from the actor's.

use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Instant;

use haic_core::robot::NUM_ACTIONS;
use haic_env::reward::NUM_TERMS;
use haic_env::{episode_success, EpisodeInfo, TaskSpec, VecEnv};
use haic_nn::{splitmix64, Rng};
use serde::Serialize;

use crate::algorithms::{Ppo, UpdateStats};
use crate::checkpoint::{prune, PolicyContract, TrainState};
use crate::plot;
use crate::run_settings::RunSettings;
use crate::runners::best::keep_best;
use crate::runners::best::BestEval;
use crate::runners::config::TrainConfig;
use crate::runners::csv_log::CsvLog;
use crate::runners::csv_log::{csv_header, csv_header_stage1, IterLog};
use crate::runners::stage1::{Stage1, Stage1Log};
use crate::runners::stage2::Stage2;
use crate::storage::Rollout;
use crate::student_policy::StudentPolicy;
use crate::teacher_rows::TeacherRows;
use crate::LearnError;

mod save;
mod setup;

/// Why training stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The iteration target was reached.
    Iterations,
    /// The time budget ran out.
    TimeBudget,
    /// [`TrainConfig::cancel`] was set.
    Cancelled,
}

/// The outcome of [`train`].
#[derive(Clone, Debug, Serialize)]
pub struct TrainSummary {
    /// The run folder.
    pub run_dir: PathBuf,
    /// Iterations completed in total.
    pub iterations: u64,
    /// Iterations run by this call.
    pub iterations_this_run: u64,
    /// Environment steps in total.
    pub env_steps: u64,
    /// The last checkpoint written.
    pub checkpoint: PathBuf,
    /// The last iteration's log.
    pub last: Option<IterLog>,
    /// Wall seconds of this call.
    pub wall_s: f64,
    /// Mean env steps per second over this call's iterations.
    pub steps_per_s: f64,
    /// Total seconds in simulation / inference / learning in this call.
    pub sim_s: f64,
    /// See [`TrainSummary::sim_s`].
    pub infer_s: f64,
    /// See [`TrainSummary::sim_s`].
    pub learn_s: f64,
    /// Why it stopped.
    pub stopped: StopReason,
    /// Periodic results this call confirmed on more episodes before `best/` could take them
    /// ([`BestEval::CONFIRM_FACTOR`]; `runners/best.rs`).
    pub confirmations: u64,
    /// Wall seconds of those confirmations, part of [`TrainSummary::wall_s`].
    pub confirm_s: f64,
}

/// The learner's random stream of iteration `it` (action noise, mini-batch permutation).
pub fn iteration_rng(seed: u64, it: u64) -> Rng {
    let mut s = seed ^ it.wrapping_mul(0xD1B5_4A32_D192_ED03);
    Rng::new(splitmix64(&mut s))
}

/// Seed of the environments of a run (re)started after `iteration` completed iterations.
pub fn env_seed(seed: u64, iteration: u64) -> u64 {
    let mut s =
        seed.wrapping_add(0x5EED_0000_E17E_u64) ^ iteration.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    splitmix64(&mut s)
}

/// A teacher training run set up (fresh or resumed) and steppable iteration by iteration.
pub struct Trainer {
    /// The learner.
    pub ppo: Ppo,
    /// The environments.
    pub venv: VecEnv,
    /// Counters.
    pub state: TrainState,
    /// The run folder.
    pub run_dir: PathBuf,
    /// The task's contract.
    pub contract: PolicyContract,
    rollout: Rollout,
    /// The teacher's and the critic's raw rows of the envs' current observations.
    rows: TeacherRows,
    /// Actions sent to the envs `[num_envs, 23]` (the sample, plus the reference if residual).
    env_actions: Vec<f32>,
    skateboard: bool,
    sampler: Option<haic_env::StartSampler>,
    /// A multi-clip run's clip and start samplers and `clips.csv`.
    clip_run: Option<crate::runners::clips::ClipRun>,
    /// The task under nominal physics, for the periodic evaluation.
    eval_spec: Arc<TaskSpec>,
    /// A multi-clip run's further clips (1, 2, …) under the same physics, for the periodic
    /// evaluation (empty for one clip).
    eval_more: Vec<Arc<TaskSpec>>,
    /// The run's settings (a resumed run's own, with its overrides and resume records).
    pub settings: RunSettings,
    /// Stage 1's learners (world model, student) when distilling.
    pub stage1: Option<Stage1>,
    /// Stage 2's state (world model, frozen teacher, policy normalizer) when fine-tuning; the
    /// student is then [`Trainer::ppo`]'s actor.
    pub stage2: Option<Stage2>,
}

impl Trainer {
    /// The task.
    pub fn spec(&self) -> &Arc<TaskSpec> {
        self.venv.spec()
    }

    /// The `log.csv` columns of this run.
    pub fn csv_header(&self) -> Vec<String> {
        if self.stage1.is_some() || self.stage2.is_some() {
            csv_header_stage1()
        } else {
            csv_header()
        }
    }

    /// One iteration: rollout of `steps_per_env × N` steps, GAE, PPO update. Returns its log
    /// (`wall_s` is filled by the caller).
    ///
    /// # Errors
    /// Environment failures, divergence.
    pub fn iteration(&mut self) -> Result<IterLog, LearnError> {
        if self.stage2.is_some() {
            return self.iteration_finetune();
        }
        let t_start = Instant::now();
        let it = self.state.iteration + 1;
        let mut rng = iteration_rng(self.state.seed, it);
        let n = self.venv.num_envs();
        let (p, q, _) = self.venv.dims();
        let d = p + q;
        // The critic also reads the `dynamics` group (K columns, 0 by default).
        let k = self.venv.spec().layout.dynamics.dim();
        let dc = d + k;
        // The actor reads `policy ++ privileged` (teacher) or `policy` alone (deployable).
        let da = self.ppo.ac.actor_in();
        let steps = self.ppo.cfg.steps_per_env;
        let gamma = self.ppo.cfg.gamma;
        let (mut sim_s, mut infer_s) = (0f64, 0f64);
        let mut reward_sum = 0f64;
        let mut episodes: Vec<EpisodeInfo> = Vec::new();
        self.rollout.sigma = self.ppo.ac.dist.std();
        let shared = self.ppo.ac.actor_norm == self.ppo.ac.critic_norm;
        if shared != self.rollout.shared_obs {
            self.rollout.set_shared_obs(shared);
        }
        let ro = &mut self.rollout;
        for t in 0..steps {
            let t0 = Instant::now();
            self.rows.fill(&self.venv);
            let critic_raw = self.rows.critic();
            let (ro_a, ro_c) = (t * n * da..(t + 1) * n * da, t * n * dc..(t + 1) * n * dc);
            let (r1, ra) = (
                t * n..(t + 1) * n,
                t * n * NUM_ACTIONS..(t + 1) * n * NUM_ACTIONS,
            );
            let actor_raw: &[f32] = if da == p {
                &self.venv.policy
            } else {
                self.rows.teacher()
            };
            self.ppo
                .ac
                .normalize_actor(actor_raw, true, &mut ro.actor_obs[ro_a.clone()]);
            if shared {
                // Same features and normalizer state: the critic's view is the actor's.
                self.ppo.ac.observe_critic(critic_raw);
            } else {
                self.ppo
                    .ac
                    .normalize_critic(critic_raw, true, &mut ro.critic_obs[ro_c.clone()]);
            }
            let critic_obs = if shared {
                &ro.actor_obs[ro_c]
            } else {
                &ro.critic_obs[ro_c]
            };
            self.ppo.act(
                &ro.actor_obs[ro_a],
                critic_obs,
                n,
                &mut rng,
                &mut ro.actions[ra.clone()],
                &mut ro.mu[ra.clone()],
                &mut ro.log_probs[r1.clone()],
                &mut ro.values[r1],
            );
            let sample = &ro.actions[ra];
            let env_act: &[f32] = if self.contract.residual_actions {
                for ((o, a), r) in self
                    .env_actions
                    .iter_mut()
                    .zip(sample)
                    .zip(&self.venv.ref_actions)
                {
                    *o = a + r;
                }
                self.venv
                    .add_feedforward(self.contract.feedforward(), &mut self.env_actions);
                &self.env_actions
            } else {
                sample
            };
            if let Some(s1) = self.stage1.as_mut() {
                s1.record(
                    t,
                    steps,
                    &self.venv,
                    self.contract.feedforward(),
                    &ro.actor_obs[t * n * da..(t + 1) * n * da],
                    da,
                );
            }
            let t1 = Instant::now();
            self.venv.step(env_act)?;
            if let Some(s1) = self.stage1.as_mut() {
                s1.after_step(&self.venv);
            }
            sim_s += t1.elapsed().as_secs_f64();
            infer_s += (t1 - t0).as_secs_f64();
            reward_sum += self.venv.rewards.iter().map(|&r| r as f64).sum::<f64>();
            ro.store_step(
                t,
                &self.venv.rewards,
                &self.venv.terminated,
                &self.venv.time_outs,
                gamma,
            );
            episodes.extend(self.venv.drain_episodes());
        }
        let t0 = Instant::now();
        self.rows.fill(&self.venv);
        let critic_raw = self.rows.critic();
        let mut last_c = vec![0f32; n * dc];
        self.ppo.ac.normalize_critic(critic_raw, false, &mut last_c);
        let mut last_v = vec![0f32; n];
        self.ppo.values(&last_c, n, &mut last_v);
        infer_s += t0.elapsed().as_secs_f64();
        let t_learn = Instant::now();
        let cfg = &self.ppo.cfg;
        ro.compute_returns(&last_v, cfg.gamma, cfg.lam, cfg.advantage_norm);
        let st: UpdateStats = self
            .ppo
            .update(&self.rollout, &mut rng)
            .map_err(|e| match e {
                LearnError::Diverged { message, .. } => LearnError::Diverged {
                    iteration: it,
                    message,
                },
                e => e,
            })?;
        if self.ppo.ac.flat_params().iter().any(|x| !x.is_finite()) {
            return Err(LearnError::Diverged {
                iteration: it,
                message: "non-finite parameters after the update".into(),
            });
        }
        let stage1 = match self.stage1.as_mut() {
            Some(s1) => {
                let mut r = iteration_rng(self.state.seed ^ 0x5747_0001_D157_11ED, it);
                Some(s1.update(
                    &mut self.ppo,
                    &self.rollout,
                    self.contract.residual_actions,
                    &mut r,
                )?)
            }
            None => None,
        };
        let learn_s = t_learn.elapsed().as_secs_f64();
        let times = (sim_s, infer_s, learn_s);
        self.finish(it, t_start, episodes, reward_sum, times, st, stage1)
    }

    /// The periodic evaluation of `pol`: [`RunSettings::eval_episodes`] deterministic episodes
    /// from frame 0 of the eval task under [`RunSettings::eval_physics`], side by side, seeded by
    /// the run's seed (a multi-clip run: on every clip, pooled): `[success rate, mean length in
    /// control steps, mean E_mpbpe in mm]`.
    fn eval_frame0(&self, pol: &mut dyn crate::policy::EvalPolicy) -> Result<[f64; 3], LearnError> {
        self.eval_frame0_on(pol, self.settings.eval_episodes.max(1), self.state.seed)
    }

    /// [`Self::eval_frame0`] on `n` episodes (per clip) seeded by `seed`.
    fn eval_frame0_on(
        &self,
        pol: &mut dyn crate::policy::EvalPolicy,
        n: usize,
        seed: u64,
    ) -> Result<[f64; 3], LearnError> {
        let (mut infos, mut records) =
            crate::policy::run_episodes(pol, &self.eval_spec, n, n, seed, 1)?;
        // A multi-clip run: the same episodes on each further clip, pooled.
        for spec in &self.eval_more {
            let (i, r) = crate::policy::run_episodes(pol, spec, n, n, seed, 1)?;
            infos.extend(i);
            records.extend(r);
        }
        let (mut succ, mut len) = (f64::NAN, f64::NAN);
        if !infos.is_empty() {
            let k = infos.len() as f64;
            succ = infos
                .iter()
                .filter(|i| episode_success(i, self.skateboard))
                .count() as f64
                / k;
            len = infos.iter().map(|i| i.length as f64).sum::<f64>() / k;
        }
        let m = haic_core::metrics::MetricSummary::from_episodes(&records);
        let mpbpe = m
            .stats
            .iter()
            .find(|s| s.name == "E_mpbpe")
            .map_or(f64::NAN, |s| s.mean);
        Ok([succ, len, mpbpe])
    }

    /// The teacher as it stands, for the periodic evaluation: the policy `haic eval` builds from
    /// a checkpoint written now (deterministic, with the run's feedforward).
    fn teacher_eval_policy(&self) -> crate::teacher_policy::TeacherPolicy {
        let mut pol = crate::teacher_policy::TeacherPolicy::from_actor_critic(
            &self.ppo.ac,
            self.contract.residual_actions,
            1,
        );
        pol.feedforward = self.contract.feedforward();
        pol
    }

    /// `periodic`, a periodic result that beats `best/`, pooled with its confirmation
    /// ([`BestEval::pooled`]): the acting policy (the teacher; stage 2's student) on
    /// [`BestEval::CONFIRM_FACTOR`] times the periodic episodes more, from frame 0 under the same
    /// physics, seeded by the run's seed plus [`BestEval::CONFIRM_SEED_OFFSET`].
    fn confirm_best(&self, periodic: &BestEval) -> Result<BestEval, LearnError> {
        let more = self.settings.eval_episodes.max(1) * BestEval::CONFIRM_FACTOR;
        let seed = self.state.seed.wrapping_add(BestEval::CONFIRM_SEED_OFFSET);
        // The policy whose periodic figures `best/` keeps: the student in stage 2, else the
        // teacher (stage 1's student figures are logged apart).
        let figures = match self.student_policy()? {
            Some(mut student) if self.stage2.is_some() => {
                self.eval_frame0_on(&mut student, more, seed)?
            }
            _ => self.eval_frame0_on(&mut self.teacher_eval_policy(), more, seed)?,
        };
        Ok(periodic.pooled(figures, more))
    }

    /// The student as it stands, for the periodic evaluation (`None` in a teacher run): the
    /// same policy `haic eval` builds from a checkpoint written now (stage 1: the distilled
    /// actor on the teacher's `policy` normalizer, with the EMA adapters a checkpoint would
    /// hard-copy from the online ones, here in a copy; stage 2: the PPO-trained actor, the
    /// frozen normalizer and the EMA adapters).
    fn student_policy(&self) -> Result<Option<StudentPolicy>, LearnError> {
        let ac = &self.ppo.ac;
        if let Some(s2) = &self.stage2 {
            let pol = StudentPolicy::from_parts(
                ac.actor.mlp.clone(),
                s2.policy_norm.clone(),
                ac.normalize,
                s2.world_model.clone(),
                2,
                1,
            )?;
            return Ok(Some(pol));
        }
        let Some(s1) = &self.stage1 else {
            return Ok(None);
        };
        let mut wm = s1.world_model.clone();
        wm.hard_copy_ema()?;
        let norm = crate::runners::stage2::slice_norm(&ac.actor_norm, wm.policy_dim());
        let pol = StudentPolicy::from_parts(
            s1.distiller.student.mlp.clone(),
            norm,
            ac.normalize,
            wm,
            1,
            1,
        )?;
        Ok(Some(pol))
    }

    /// Stage 2's iteration: the student's rollout through the EMA world model, PPO on the
    /// student and the privileged critic, the world model's pass ([`Stage2::update`]).
    fn iteration_finetune(&mut self) -> Result<IterLog, LearnError> {
        let t_start = Instant::now();
        let it = self.state.iteration + 1;
        let mut rng = iteration_rng(self.state.seed, it);
        let n = self.venv.num_envs();
        let (p, q, _) = self.venv.dims();
        let k = self.venv.spec().layout.dynamics.dim();
        let s2 = self.stage2.as_mut().expect("called in stage 2");
        let rs = s2.rollout(&mut self.ppo, &mut self.venv, &mut self.rollout, &mut rng)?;
        let t0 = Instant::now();
        let mut last_c = vec![0f32; n * (p + q + k)];
        s2.critic_input(&mut self.ppo, &self.venv, &mut last_c);
        let mut last_v = vec![0f32; n];
        self.ppo.values(&last_c, n, &mut last_v);
        let infer_s = rs.infer_s + t0.elapsed().as_secs_f64();
        let t_learn = Instant::now();
        let cfg = &self.ppo.cfg;
        self.rollout
            .compute_returns(&last_v, cfg.gamma, cfg.lam, cfg.advantage_norm);
        let st = self
            .ppo
            .update(&self.rollout, &mut rng)
            .map_err(|e| match e {
                LearnError::Diverged { message, .. } => LearnError::Diverged {
                    iteration: it,
                    message,
                },
                e => e,
            })?;
        if self.ppo.ac.flat_params().iter().any(|x| !x.is_finite()) {
            return Err(LearnError::Diverged {
                iteration: it,
                message: "non-finite parameters after the update".into(),
            });
        }
        let mut r2 = iteration_rng(self.state.seed ^ 0x5747_0002_F1E7_0E5E, it);
        let wm = s2.update(&mut r2)?;
        let times = (rs.sim_s, infer_s, t_learn.elapsed().as_secs_f64());
        self.finish(it, t_start, rs.episodes, rs.reward_sum, times, st, Some(wm))
    }

    /// Counters, start sampling, the periodic evaluation (teacher runs only) and the log row.
    #[allow(clippy::too_many_arguments)]
    fn finish(
        &mut self,
        it: u64,
        t_start: Instant,
        episodes: Vec<EpisodeInfo>,
        reward_sum: f64,
        (sim_s, infer_s, learn_s): (f64, f64, f64),
        st: UpdateStats,
        stage1: Option<Stage1Log>,
    ) -> Result<IterLog, LearnError> {
        let n = self.venv.num_envs();
        let steps = self.ppo.cfg.steps_per_env;
        self.state.iteration = it;
        self.state.env_steps += (steps * n) as u64;
        let ne = episodes.len();
        let mean = |f: &dyn Fn(&EpisodeInfo) -> f64| {
            if ne == 0 {
                f64::NAN
            } else {
                episodes.iter().map(f).sum::<f64>() / ne as f64
            }
        };
        let mut terms = [f64::NAN; NUM_TERMS];
        for (k, term) in terms.iter_mut().enumerate() {
            *term = mean(&|e| e.terms[k]);
        }
        // Start-frame statistics, then the next iteration's distribution.
        let (mut s_ent, mut s_bin, mut s_p) = (f64::NAN, f64::NAN, f64::NAN);
        if let Some(smp) = self.sampler.as_mut() {
            for e in &episodes {
                smp.record(e.start_frame, e.length, e.terminated);
            }
            smp.update();
            self.venv.set_start_distribution(Some(smp.distribution()));
            self.state.start_failures = smp.state();
            s_ent = smp.normalized_entropy();
            let (b, p) = smp.top1();
            (s_bin, s_p) = (b as f64, p);
        }
        if let Some(cr) = self.clip_run.as_mut() {
            cr.after_iteration(it, &episodes, self.skateboard, &mut self.venv)?;
            self.state.clip_failures = cr.state();
            self.state.env_clips = self.venv.clip_indices();
        }
        let (mut e_succ, mut e_len, mut e_mpbpe) = (f64::NAN, f64::NAN, f64::NAN);
        let mut e_student = [f64::NAN; 3];
        if self.settings.eval_every > 0 && it.is_multiple_of(self.settings.eval_every) {
            if let Some(mut pol) = self.student_policy()? {
                e_student = self.eval_frame0(&mut pol)?;
            }
            if self.stage2.is_none() {
                [e_succ, e_len, e_mpbpe] = self.eval_frame0(&mut self.teacher_eval_policy())?;
            } else {
                // Stage 2's acting policy is the student.
                [e_succ, e_len, e_mpbpe] = e_student;
            }
        }
        let sb = self.skateboard;
        let std = self.ppo.ac.dist.std();
        let wall = t_start.elapsed().as_secs_f64();
        Ok(IterLog {
            iteration: it,
            env_steps: self.state.env_steps,
            steps_per_s: (steps * n) as f64 / wall,
            sim_s,
            infer_s,
            learn_s,
            wall_s: 0.0,
            mean_reward: reward_sum / (steps * n) as f64,
            mean_episode_length: mean(&|e| e.length as f64),
            mean_episode_return: mean(&|e| e.ret),
            episodes: ne,
            success_rate: mean(&|e| episode_success(e, sb) as u8 as f64),
            value_loss: st.value,
            surrogate_loss: st.surrogate,
            entropy: st.entropy,
            kl: st.kl,
            lr: st.lr as f64,
            action_std: std.iter().map(|&s| s as f64).sum::<f64>() / std.len() as f64,
            clip_fraction: st.clip_fraction,
            grad_norm: st.grad_norm,
            eval_success: e_succ,
            eval_episode_length: e_len,
            eval_mpbpe_mm: e_mpbpe,
            eval_student: e_student,
            start_entropy: s_ent,
            start_top1_bin: s_bin,
            start_top1_p: s_p,
            terminations: std::array::from_fn(|k| {
                mean(&|e| (e.termination == Some(haic_env::Termination::ALL[k])) as u8 as f64)
            }),
            terms,
            stage1,
        })
    }
}

/// Trains a teacher: per iteration a rollout of 32 steps × `num_envs`, the PPO update, one
/// `log.csv` row and a call of `progress`; a checkpoint (and `curves.png`) every
/// `checkpoint_every` iterations and at the end. Resumes from `cfg.resume` if set.
///
/// # Errors
/// Task, I/O, checkpoint-contract and divergence errors; neither `iterations` nor `minutes`
/// given.
pub fn train(
    cfg: TrainConfig,
    progress: &mut dyn FnMut(&IterLog),
) -> Result<TrainSummary, LearnError> {
    if cfg.iterations.is_none() && cfg.minutes.is_none() {
        return Err(LearnError::Config(
            "give an iteration target or a time budget in minutes".into(),
        ));
    }
    let t_run = Instant::now();
    let mut tr = Trainer::new(&cfg)?;
    let ckpt_dir = tr.run_dir.join("checkpoints");
    let (mut log, mut hist) = CsvLog::open(
        &tr.run_dir.join("log.csv"),
        tr.csv_header(),
        cfg.resume.as_ref().map(|_| tr.state.iteration),
    )?;
    let wall0 = tr.state.wall_s;
    let start_it = tr.state.iteration;
    let mut last: Option<IterLog> = None;
    let mut last_ckpt: Option<(u64, PathBuf)> = None;
    let (mut sim, mut inf, mut learn) = (0f64, 0f64, 0f64);
    let (mut confirmations, mut confirm_s) = (0u64, 0f64);
    // A teacher run keeps its best periodic evaluation in `RUN/best/`, and so does stage 2 (the
    // student's); stage 1 does not: its save also hard-copies the EMA adapters, which an extra
    // save would change.
    let best_dir = tr.run_dir.join("best");
    let keeps_best = tr.stage1.is_none();
    let mut best = if keeps_best {
        BestEval::load(&best_dir)?
    } else {
        None
    };
    let stopped = loop {
        if cfg.iterations.is_some_and(|n| tr.state.iteration >= n) {
            break StopReason::Iterations;
        }
        if cfg
            .minutes
            .is_some_and(|m| t_run.elapsed().as_secs_f64() >= m * 60.0)
        {
            break StopReason::TimeBudget;
        }
        if cfg
            .cancel
            .as_ref()
            .is_some_and(|c| c.load(Ordering::Relaxed))
        {
            break StopReason::Cancelled;
        }
        let mut row = tr.iteration()?;
        tr.state.wall_s = wall0 + t_run.elapsed().as_secs_f64();
        row.wall_s = tr.state.wall_s;
        sim += row.sim_s;
        inf += row.infer_s;
        learn += row.learn_s;
        let line = row.csv_row();
        log.push(&line)?;
        hist.push_csv_row(&line);
        progress(&row);
        if keeps_best && row.eval_episode_length.is_finite() {
            let periodic = BestEval {
                iteration: row.iteration,
                env_steps: tr.state.env_steps,
                eval_success: row.eval_success,
                eval_episode_length: row.eval_episode_length,
                eval_mpbpe_mm: row.eval_mpbpe_mm,
                episodes: tr.settings.eval_episodes.max(1),
            };
            // A periodic result that beats `best/` is confirmed on more episodes first: the
            // pool of both must beat it too (`runners/best.rs` says why).
            if best.as_ref().is_none_or(|b| periodic.beats(b)) {
                let t_confirm = Instant::now();
                let rec = tr.confirm_best(&periodic)?;
                confirmations += 1;
                confirm_s += t_confirm.elapsed().as_secs_f64();
                if best
                    .as_ref()
                    .is_none_or(|b| BestEval::replaces(&rec, &periodic, b))
                {
                    let p = tr.save()?;
                    keep_best(&p, &best_dir, &rec)?;
                    best = Some(rec);
                    last_ckpt = Some((row.iteration, p));
                    prune(&ckpt_dir, tr.settings.keep_checkpoints)?;
                }
            }
        }
        let every = tr.settings.checkpoint_every;
        if every > 0 && row.iteration.is_multiple_of(every) {
            last_ckpt = Some((row.iteration, tr.save()?));
            plot::write_curves(&tr.run_dir.join("curves.png"), &hist)?;
            prune(&ckpt_dir, tr.settings.keep_checkpoints)?;
        }
        last = Some(row);
    };
    let checkpoint = match last_ckpt {
        Some((i, p)) if i == tr.state.iteration => p,
        _ => {
            let p = tr.save()?;
            plot::write_curves(&tr.run_dir.join("curves.png"), &hist)?;
            prune(&ckpt_dir, tr.settings.keep_checkpoints)?;
            p
        }
    };
    let n_run = tr.state.iteration - start_it;
    let busy = sim + inf + learn;
    Ok(TrainSummary {
        run_dir: tr.run_dir.clone(),
        iterations: tr.state.iteration,
        iterations_this_run: n_run,
        env_steps: tr.state.env_steps,
        checkpoint,
        last,
        wall_s: t_run.elapsed().as_secs_f64(),
        steps_per_s: if busy > 0.0 {
            (n_run as usize * tr.ppo.cfg.steps_per_env * tr.venv.num_envs()) as f64 / busy
        } else {
            0.0
        },
        sim_s: sim,
        infer_s: inf,
        learn_s: learn,
        stopped,
        confirmations,
        confirm_s,
    })
}

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_overrides;
