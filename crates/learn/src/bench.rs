//! Benchmarks for `haic bench learn`: PPO update throughput at the paper's network sizes and
//! batch-1 actor latency. Timing targets belong here, never in unit tests.

use std::time::Instant;

use haic_nn::{bench_actor_latency, bench_update, BenchReport, LatencyReport, Rng};
use serde::Serialize;

use crate::ppo::{MiniBatch, Ppo, PpoConfig};
use crate::train::resolve_threads;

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
