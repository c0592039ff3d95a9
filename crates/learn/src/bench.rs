//! Benchmarks for `haic bench learn`: PPO update throughput at the paper's network sizes and
//! batch-1 actor latency. Timing targets belong here, never in unit tests.

use std::time::Instant;

use haic_nn::{bench_actor_latency, bench_update, BenchReport, LatencyReport, Rng};
use serde::Serialize;

use crate::algorithms::{Ppo, PpoConfig};
use crate::storage::MiniBatch;
use crate::threads::resolve_threads;

/// What to time.
#[derive(Clone, Debug)]
pub struct LearnBenchConfig {
    /// Actor input features (default 400).
    pub actor_in: usize,
    /// Critic input features (default 600).
    pub critic_in: usize,
    /// Mini-batch size (default 16384 = 4096 envs × 32 steps / 8 mini-batches).
    pub batch: usize,
    /// Threads (0 = all cores).
    pub threads: usize,
    /// Timed mini-batch steps (after one warm-up).
    pub iters: usize,
    /// Timed batch-1 actor forwards.
    pub latency_iters: usize,
}

impl Default for LearnBenchConfig {
    fn default() -> Self {
        LearnBenchConfig {
            actor_in: 400,
            critic_in: 600,
            batch: 16384,
            threads: 0,
            iters: 5,
            latency_iters: 2000,
        }
    }
}

/// Timing of this crate's PPO mini-batch step ([`Ppo::minibatch_loss`] with backward + [`Ppo::step`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PpoStepReport {
    /// Mini-batch size.
    pub batch: usize,
    /// Threads.
    pub threads: usize,
    /// Median seconds per mini-batch step.
    pub secs_per_step: f64,
    /// Fastest step.
    pub best_secs_per_step: f64,
    /// `batch / secs_per_step`.
    pub samples_per_sec: f64,
    /// Seconds of one full paper update (3 epochs × 8 mini-batches) at this rate.
    pub secs_per_update_4096x32: f64,
}

/// All numbers of `haic bench learn`.
#[derive(Clone, Debug)]
pub struct LearnBench {
    /// The full PPO mini-batch step of this crate (losses, KL, clipping, Adam).
    pub ppo: PpoStepReport,
    /// `haic_nn::bench_update`: the bare network update of the same shapes.
    pub nn_update: BenchReport,
    /// Batch-1 actor forward latency (`FrozenMlp`).
    pub latency: LatencyReport,
}

impl std::fmt::Display for LearnBench {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "ppo mini-batch step: batch {} threads {}: {:.0} samples/s (median {:.1} ms, best {:.1} ms); paper update (3×8 × 16384) ≈ {:.1} s",
            self.ppo.batch,
            self.ppo.threads,
            self.ppo.samples_per_sec,
            self.ppo.secs_per_step * 1e3,
            self.ppo.best_secs_per_step * 1e3,
            self.ppo.secs_per_update_4096x32
        )?;
        writeln!(f, "nn update: {}", self.nn_update)?;
        write!(f, "{}", self.latency)
    }
}

/// Times the PPO mini-batch step on random data at the given sizes, plus `haic_nn`'s bare
/// update and the batch-1 actor latency.
pub fn bench_learn(cfg: &LearnBenchConfig) -> LearnBench {
    let threads = resolve_threads(cfg.threads);
    let act = haic_nn::ACTOR_OUT;
    let mut ppo = Ppo::new(
        PpoConfig::default(),
        cfg.actor_in,
        cfg.critic_in,
        act,
        1,
        threads,
    )
    .expect("valid sizes");
    let b = cfg.batch.max(1);
    let mut rng = Rng::new(3);
    let mut ao = vec![0f32; b * cfg.actor_in];
    let mut co = vec![0f32; b * cfg.critic_in];
    rng.fill_normal(&mut ao);
    rng.fill_normal(&mut co);
    let (mut actions, mut mu, mut logp, mut v) = (
        vec![0f32; b * act],
        vec![0f32; b * act],
        vec![0f32; b],
        vec![0f32; b],
    );
    ppo.act(
        &ao,
        &co,
        b,
        &mut rng,
        &mut actions,
        &mut mu,
        &mut logp,
        &mut v,
    );
    let mut adv = vec![0f32; b];
    let mut ret = vec![0f32; b];
    rng.fill_normal(&mut adv);
    rng.fill_normal(&mut ret);
    let sigma = ppo.ac.dist.std();
    let mb = MiniBatch {
        batch: b,
        actor_obs: &ao,
        critic_obs: &co,
        actions: &actions,
        old_log_probs: &logp,
        old_mu: &mu,
        old_sigma: &sigma,
        old_values: &v,
        advantages: &adv,
        returns: &ret,
        weights: None,
    };
    let mut times = Vec::new();
    for i in 0..=cfg.iters {
        let t = Instant::now();
        let parts = ppo.minibatch_loss(&mb, true);
        ppo.step(parts.kl as f32);
        if i > 0 || cfg.iters == 0 {
            times.push(t.elapsed().as_secs_f64());
        }
    }
    times.sort_by(|a, b| a.total_cmp(b));
    let med = times[times.len() / 2];
    let ppo_rep = PpoStepReport {
        batch: b,
        threads,
        secs_per_step: med,
        best_secs_per_step: times[0],
        samples_per_sec: b as f64 / med,
        secs_per_update_4096x32: 24.0 * 16384.0 / (b as f64 / med),
    };
    LearnBench {
        ppo: ppo_rep,
        nn_update: bench_update(cfg.actor_in, cfg.critic_in, b, threads, cfg.iters),
        latency: bench_actor_latency(cfg.actor_in, cfg.latency_iters),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn bench_runs_on_small_sizes() {
        let r = super::bench_learn(&super::LearnBenchConfig {
            actor_in: 8,
            critic_in: 9,
            batch: 64,
            threads: 1,
            iters: 2,
            latency_iters: 10,
        });
        assert!(
            r.ppo.samples_per_sec > 0.0
                && r.nn_update.samples_per_sec > 0.0
                && r.latency.p50_us > 0.0
        );
        assert!(r.to_string().contains("samples/s"));
    }
}

/// Settings of [`bench_train`].
#[derive(Clone, Debug)]
pub struct TrainBenchConfig {
    /// Task name or `.toml` path.
    pub task: String,
    /// Parallel environments.
    pub num_envs: usize,
    /// Timed training iterations (after one warm-up iteration).
    pub iterations: u64,
    /// PPO mini-batches per epoch.
    pub mini_batches: usize,
    /// Threads (0 = all cores).
    pub threads: usize,
    /// Clip data root.
    pub data_root: std::path::PathBuf,
    /// The actor with the authors' privileged encoder ([`crate::modules::EncoderConfig::default`]).
    pub priv_encoder: bool,
}

/// Figures of `haic bench train`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrainBenchReport {
    /// Task measured.
    pub task: String,
    /// Environments.
    pub num_envs: usize,
    /// Timed iterations.
    pub iterations: u64,
    /// Env steps per second of whole training iterations (rollout + update).
    pub train_env_steps_per_s: f64,
    /// Env steps per second of the same envs stepping without learning (fixed actions: the
    /// reference action, as an untrained residual teacher sends), same run.
    pub sim_env_steps_per_s: f64,
    /// `train_env_steps_per_s / sim_env_steps_per_s`: the share of the simulator's speed that
    /// training keeps.
    pub ratio: f64,
    /// Shares of a training iteration's wall time: env stepping, rollout inference, update.
    pub sim_share: f64,
    /// See [`TrainBenchReport::sim_share`].
    pub inference_share: f64,
    /// See [`TrainBenchReport::sim_share`].
    pub update_share: f64,
    /// Actor input width (features).
    pub actor_in: usize,
    /// Whether the actor has the privileged encoder.
    pub priv_encoder: bool,
    /// Threads.
    pub threads: usize,
    /// Matrix-product work of one iteration's rollout inference (actor and critic forward on
    /// every env step, and the critic on the last observation), GFLOP.
    pub inference_gflop_per_iteration: f64,
    /// Matrix-product work of one iteration's update (epochs × rows × forward + backward of
    /// actor, encoder and critic), GFLOP.
    pub update_gflop_per_iteration: f64,
    /// `inference_gflop_per_iteration` over the inference's measured time, GFLOP/s.
    pub inference_gflop_per_s: f64,
    /// `update_gflop_per_iteration` over the update's measured time, GFLOP/s.
    pub update_gflop_per_s: f64,
    /// What `threads` threads of the same `gemm` reach on 1024² products in this run
    /// ([`haic_nn::gemm_peak_gflop_per_s`]), GFLOP/s.
    pub gemm_peak_gflop_per_s: f64,
    /// The `ratio` if inference and update ran at `gemm_peak_gflop_per_s` and the env stepping
    /// took the time it took here: the most a faster learner could give at these network
    /// and input widths on this machine.
    pub ratio_bound: f64,
}

/// Runs real training iterations of the residual teacher (the CLI's defaults) into a temporary
/// run folder, then steps the same envs without learning for as many env steps.
///
/// # Errors
/// Task or environment problems.
pub fn bench_train(c: &TrainBenchConfig) -> Result<TrainBenchReport, crate::LearnError> {
    let dir = std::env::temp_dir().join(format!("haic_bench_train_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut cfg = crate::runners::config::TrainConfig::new(c.task.clone(), &dir);
    cfg.data_root = c.data_root.clone();
    cfg.num_envs = c.num_envs;
    cfg.threads = c.threads;
    cfg.ppo.num_mini_batches = c.mini_batches;
    cfg.ppo.priv_encoder = c.priv_encoder.then(Default::default);
    cfg.residual_actions = true;
    cfg.start_sampling = Some(haic_env::StartSamplingConfig::default());
    let mut tr = crate::runners::teacher::Trainer::new(&cfg)?;
    tr.iteration()?; // warm-up
    let (mut sim, mut inf, mut learn, mut wall) = (0.0, 0.0, 0.0, 0.0);
    for _ in 0..c.iterations.max(1) {
        let t = Instant::now();
        let l = tr.iteration()?;
        wall += t.elapsed().as_secs_f64();
        sim += l.sim_s;
        inf += l.infer_s;
        learn += l.learn_s;
    }
    let steps = (c.iterations.max(1) as usize * tr.ppo.cfg.steps_per_env * c.num_envs) as f64;
    let t = Instant::now();
    let mut act = vec![0f32; c.num_envs * haic_core::robot::NUM_ACTIONS];
    for _ in 0..c.iterations.max(1) as usize * tr.ppo.cfg.steps_per_env {
        act.copy_from_slice(&tr.venv.ref_actions);
        tr.venv.step(&act)?;
        tr.venv.drain_episodes();
    }
    let sim_only = t.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(&dir);
    let train_sps = steps / wall;
    let sim_sps = steps / sim_only;
    let threads = resolve_threads(c.threads);
    let (inf_gflop, upd_gflop) = learner_gflop(&tr.ppo, c.num_envs);
    let its = c.iterations.max(1) as f64;
    let peak = haic_nn::gemm_peak_gflop_per_s(threads, 1.0);
    let bound_wall = sim + its * (inf_gflop + upd_gflop) / peak;
    Ok(TrainBenchReport {
        task: tr.spec().name.clone(),
        num_envs: c.num_envs,
        iterations: c.iterations.max(1),
        train_env_steps_per_s: train_sps,
        sim_env_steps_per_s: sim_sps,
        ratio: train_sps / sim_sps,
        sim_share: sim / wall,
        inference_share: inf / wall,
        update_share: learn / wall,
        actor_in: tr.ppo.ac.actor_in(),
        priv_encoder: tr.ppo.ac.actor.encoder.is_some(),
        threads,
        inference_gflop_per_iteration: inf_gflop,
        update_gflop_per_iteration: upd_gflop,
        inference_gflop_per_s: its * inf_gflop / inf,
        update_gflop_per_s: its * upd_gflop / learn,
        gemm_peak_gflop_per_s: peak,
        ratio_bound: steps / bound_wall / sim_sps,
    })
}

/// Matrix-product GFLOP of one training iteration of `ppo` with `num_envs` envs: (rollout
/// inference, update). Inference: actor (and encoder) and critic forward on every env step,
/// plus the critic on the last observation. Update: `num_epochs` passes over the rollout,
/// each row forward and backward through actor, encoder and critic; the backward computes no
/// input gradient of the first layers except the latent columns of the actor MLP behind an
/// encoder (see `TeacherActor::backward`).
pub fn learner_gflop(ppo: &Ppo, num_envs: usize) -> (f64, f64) {
    let rows = ppo.cfg.steps_per_env * num_envs;
    let (actor, critic) = (&ppo.ac.actor, &ppo.ac.critic);
    let (mut fwd, mut bwd) = (
        actor.mlp.forward_flop(1) + critic.forward_flop(1),
        critic.backward_flop(1, 0),
    );
    match &actor.encoder {
        Some(e) => {
            fwd += e.mlp.forward_flop(1);
            bwd += e.mlp.backward_flop(1, 0) + actor.mlp.backward_flop(1, e.mlp.out_dim());
        }
        None => bwd += actor.mlp.backward_flop(1, 0),
    }
    let inference = fwd * rows as f64 + critic.forward_flop(num_envs);
    let update = (fwd + bwd) * (ppo.cfg.num_epochs * rows) as f64;
    (inference / 1e9, update / 1e9)
}

/// Thread scaling of one [`bench_train`] run against a baseline run (normally 1 thread): each
/// figure is `throughput(N) / throughput(base)` of that part, a part's throughput being env steps
/// per second of the time spent in it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrainScaling {
    /// Threads of this run.
    pub threads: usize,
    /// Whole training iterations.
    pub train: f64,
    /// Env stepping inside training.
    pub sim: f64,
    /// Rollout inference.
    pub inference: f64,
    /// The PPO update.
    pub update: f64,
    /// The envs stepping without learning.
    pub sim_only: f64,
}

/// [`TrainScaling`] of `r` against `base`.
pub fn train_scaling(base: &TrainBenchReport, r: &TrainBenchReport) -> TrainScaling {
    // Seconds per env step in a part = share / (env steps per second of the whole).
    let part = |share: f64, sps: f64| share / sps;
    let ratio = |b: f64, x: f64| if x > 0.0 { b / x } else { f64::NAN };
    TrainScaling {
        threads: r.threads,
        train: r.train_env_steps_per_s / base.train_env_steps_per_s,
        sim: ratio(
            part(base.sim_share, base.train_env_steps_per_s),
            part(r.sim_share, r.train_env_steps_per_s),
        ),
        inference: ratio(
            part(base.inference_share, base.train_env_steps_per_s),
            part(r.inference_share, r.train_env_steps_per_s),
        ),
        update: ratio(
            part(base.update_share, base.train_env_steps_per_s),
            part(r.update_share, r.train_env_steps_per_s),
        ),
        sim_only: r.sim_env_steps_per_s / base.sim_env_steps_per_s,
    }
}

#[cfg(test)]
mod scaling_tests {
    use super::*;

    #[test]
    fn scaling_by_hand() {
        let base = TrainBenchReport {
            task: "t".into(),
            num_envs: 8,
            iterations: 1,
            train_env_steps_per_s: 1000.0,
            sim_env_steps_per_s: 2000.0,
            ratio: 0.5,
            sim_share: 0.5,
            inference_share: 0.2,
            update_share: 0.3,
            actor_in: 10,
            priv_encoder: false,
            threads: 1,
            inference_gflop_per_iteration: 1.0,
            update_gflop_per_iteration: 1.0,
            inference_gflop_per_s: 1.0,
            update_gflop_per_s: 1.0,
            gemm_peak_gflop_per_s: 1.0,
            ratio_bound: 1.0,
        };
        // Twice the throughput; the sim part takes 0.5/2000 s per step (was 0.5/1000): 2×;
        // the update 0.45/2000 (was 0.3/1000): 1.33×.
        let r = TrainBenchReport {
            train_env_steps_per_s: 2000.0,
            sim_env_steps_per_s: 3600.0,
            sim_share: 0.5,
            inference_share: 0.05,
            update_share: 0.45,
            threads: 2,
            ..base.clone()
        };
        let s = train_scaling(&base, &r);
        assert_eq!((s.threads, s.train), (2, 2.0));
        assert!(
            (s.sim - 2.0).abs() < 1e-12 && (s.update - 0.3 / 0.225).abs() < 1e-12,
            "{s:?}"
        );
        assert!((s.inference - 8.0).abs() < 1e-12 && (s.sim_only - 1.8).abs() < 1e-12);
    }

    #[test]
    fn learner_gflop_by_hand() {
        let cfg = PpoConfig {
            actor_hidden: vec![4],
            critic_hidden: vec![5],
            steps_per_env: 32,
            num_epochs: 3,
            ..PpoConfig::default()
        };
        let ppo = Ppo::new(cfg, 3, 3, 2, 0, 1).unwrap();
        // 2 envs × 32 steps = 64 rows. Actor [3, 4, 2]: forward 2·(12 + 8) = 40 FLOP per row,
        // backward 40 + 2·8 (the second layer's input gradient) = 56. Critic [3, 5, 1]:
        // forward 2·(15 + 5) = 40, backward 40 + 2·5 = 50. Inference: 80 · 64 + the critic's
        // 40 on the 2 last observations = 5200; update: 3 epochs · 64 rows · (80 + 106) = 35712.
        let (inf, upd) = learner_gflop(&ppo, 2);
        assert!(
            (inf * 1e9 - 5200.0).abs() < 1e-6 && (upd * 1e9 - 35712.0).abs() < 1e-6,
            "{inf} {upd}"
        );
    }
}
