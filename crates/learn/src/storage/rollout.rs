//! Rollout storage (rsl_rl's `storage/rollout_storage.py`): one iteration's transitions
//! `[T·N, ·]` step-major ([`Rollout`]), generalized advantage estimation ([`compute_gae`]),
//! advantage normalization ([`AdvantageNorm`]), the mini-batch view the PPO losses read
//! ([`MiniBatch`]) and the random permutation that partitions a rollout ([`randperm`]).

use haic_nn::Rng;
use serde::{Deserialize, Serialize};

/// How advantages are normalized before the loss.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AdvantageNorm {
    /// Over the whole rollout, once per update (rsl_rl's default).
    Batch,
    /// Over each mini-batch (rsl_rl's `normalize_advantage_per_mini_batch = True`).
    MiniBatch,
    /// Not normalized.
    Off,
}

/// Generalized advantage estimation over a `[T, N]` (step-major) rollout.
///
/// `rewards`, `dones` (1.0 = the episode ended at this step: terminated or timed out),
/// `values` are `[T, N]`; `last_values` `[N]` is `V` of the observation after step `T−1`.
/// Writes `advantages` and `returns` `[T, N]`:
/// `δ_t = r_t + (1−d_t)·γ·V_{t+1} − V_t`, `A_t = δ_t + (1−d_t)·γλ·A_{t+1}`, `R_t = A_t + V_t`.
/// Accumulates in f64.
///
/// # Panics
/// On inconsistent lengths.
#[allow(clippy::too_many_arguments)]
pub fn compute_gae(
    rewards: &[f32],
    dones: &[f32],
    values: &[f32],
    last_values: &[f32],
    num_envs: usize,
    gamma: f32,
    lam: f32,
    advantages: &mut [f32],
    returns: &mut [f32],
) {
    let n = num_envs;
    assert!(
        n > 0 && rewards.len().is_multiple_of(n),
        "compute_gae: rewards are not [T, N={n}]"
    );
    let len = rewards.len();
    assert!(
        dones.len() == len
            && values.len() == len
            && advantages.len() == len
            && returns.len() == len,
        "compute_gae: length mismatch"
    );
    assert_eq!(last_values.len(), n, "compute_gae: last_values must be [N]");
    let t_len = len / n;
    let (g, gl) = (gamma as f64, gamma as f64 * lam as f64);
    for (i, &last_v) in last_values.iter().enumerate() {
        let mut adv = 0f64;
        for t in (0..t_len).rev() {
            let k = t * n + i;
            let next_v = if t + 1 == t_len {
                last_v
            } else {
                values[k + n]
            } as f64;
            let not_done = 1.0 - dones[k] as f64;
            let delta = rewards[k] as f64 + not_done * g * next_v - values[k] as f64;
            adv = delta + not_done * gl * adv;
            advantages[k] = adv as f32;
            returns[k] = (adv + values[k] as f64) as f32;
        }
    }
}

/// `(x − mean) / (std + 1e-8)` in place, with the unbiased std (`torch.std`). No-op for < 2 values.
pub fn normalize_advantages(x: &mut [f32]) {
    let n = x.len();
    if n < 2 {
        return;
    }
    let mean = x.iter().map(|&v| v as f64).sum::<f64>() / n as f64;
    let var = x.iter().map(|&v| (v as f64 - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    let inv = 1.0 / (var.sqrt() + 1e-8);
    for v in x {
        *v = ((*v as f64 - mean) * inv) as f32;
    }
}

/// One iteration's transitions, step-major: row `t·N + i` is env `i` at step `t`.
#[derive(Clone, Debug, PartialEq)]
pub struct Rollout {
    /// Steps per env `T`.
    pub steps: usize,
    /// Environments `N`.
    pub num_envs: usize,
    /// Actor input features.
    pub actor_dim: usize,
    /// Critic input features.
    pub critic_dim: usize,
    /// Action dimensions.
    pub act_dim: usize,
    /// Normalized actor inputs `[T·N, actor_dim]`.
    pub actor_obs: Vec<f32>,
    /// Normalized critic inputs `[T·N, critic_dim]`; empty while [`Rollout::shared_obs`].
    pub critic_obs: Vec<f32>,
    /// The critic's normalized input equals the actor's (same features, same normalizer
    /// state — the teacher's case): `critic_obs` is not stored and [`Rollout::critic_obs`]
    /// returns `actor_obs` (saves `T·N·dim` floats, 1.1 GB at 4096 envs).
    pub shared_obs: bool,
    /// Sampled actions `[T·N, act_dim]`.
    pub actions: Vec<f32>,
    /// Action means `[T·N, act_dim]`.
    pub mu: Vec<f32>,
    /// Action σ during the rollout `[act_dim]` (state-independent, fixed within a rollout).
    pub sigma: Vec<f32>,
    /// `log π(a|o)` at acting time `[T·N]`.
    pub log_probs: Vec<f32>,
    /// `V(o_c)` at acting time `[T·N]`.
    pub values: Vec<f32>,
    /// Rewards incl. time-out bootstrap `[T·N]`.
    pub rewards: Vec<f32>,
    /// 1.0 where the episode ended at this step (terminated or timed out) `[T·N]`.
    pub dones: Vec<f32>,
    /// GAE advantages `[T·N]` (normalized per [`AdvantageNorm::Batch`] when so configured).
    pub advantages: Vec<f32>,
    /// Returns `A + V` `[T·N]` (from the unnormalized advantages).
    pub returns: Vec<f32>,
    /// Steps the row's episode had taken when the row was observed (0 right after a reset)
    /// `[T·N]`, written by [`Rollout::store_step`].
    pub episode_steps: Vec<u32>,
    /// Per env: steps since its last reset, carried across rollouts `[N]` (0 at creation: the
    /// envs start freshly reset).
    pub env_steps: Vec<u32>,
}

impl Rollout {
    /// Zeroed storage.
    pub fn new(
        steps: usize,
        num_envs: usize,
        actor_dim: usize,
        critic_dim: usize,
        act_dim: usize,
    ) -> Self {
        let n = steps * num_envs;
        Rollout {
            steps,
            num_envs,
            actor_dim,
            critic_dim,
            act_dim,
            actor_obs: vec![0.0; n * actor_dim],
            critic_obs: vec![0.0; n * critic_dim],
            shared_obs: false,
            actions: vec![0.0; n * act_dim],
            mu: vec![0.0; n * act_dim],
            sigma: vec![1.0; act_dim],
            log_probs: vec![0.0; n],
            values: vec![0.0; n],
            rewards: vec![0.0; n],
            dones: vec![0.0; n],
            advantages: vec![0.0; n],
            returns: vec![0.0; n],
            episode_steps: vec![0; n],
            env_steps: vec![0; num_envs],
        }
    }

    /// Samples `T·N`.
    pub fn len(&self) -> usize {
        self.steps * self.num_envs
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Rows of step `t` of a per-sample buffer with `width` values per sample.
    pub fn step_range(&self, t: usize, width: usize) -> std::ops::Range<usize> {
        t * self.num_envs * width..(t + 1) * self.num_envs * width
    }

    /// Stores step `t`'s rewards `[N]` and done flags (`terminated`, `time_outs` `[N]`, 0/1),
    /// adding rsl_rl's time-out bootstrap `γ·V(s_t)·time_out` (see the module docs), and the
    /// rows' episode step counts ([`Rollout::episode_steps`]).
    pub fn store_step(
        &mut self,
        t: usize,
        rewards: &[f32],
        terminated: &[u8],
        time_outs: &[u8],
        gamma: f32,
    ) {
        let n = self.num_envs;
        assert!(
            rewards.len() == n && terminated.len() == n && time_outs.len() == n,
            "store_step: not [N]"
        );
        for i in 0..n {
            let k = t * n + i;
            let to = time_outs[i] != 0;
            self.rewards[k] = rewards[i] + if to { gamma * self.values[k] } else { 0.0 };
            let done = terminated[i] != 0 || to;
            self.dones[k] = done as u8 as f32;
            self.episode_steps[k] = self.env_steps[i];
            self.env_steps[i] = if done {
                0
            } else {
                self.env_steps[i].saturating_add(1)
            };
        }
    }

    /// PPO loss weights `[T·N]`: 0 for rows with [`Rollout::episode_steps`] ≤ `ignore_steps_upto`,
    /// else 1 (all 1 for `None`).
    pub fn loss_weights(&self, ignore_steps_upto: Option<u32>, out: &mut Vec<f32>) {
        out.clear();
        out.extend(self.episode_steps.iter().map(|&s| match ignore_steps_upto {
            Some(k) if s <= k => 0.0,
            _ => 1.0,
        }));
    }

    /// Switches between storing the critic input and sharing the actor's (see
    /// [`Rollout::shared_obs`]); allocates or frees `critic_obs`.
    ///
    /// # Panics
    /// Sharing with `critic_dim != actor_dim`.
    pub fn set_shared_obs(&mut self, shared: bool) {
        assert!(
            !shared || self.critic_dim == self.actor_dim,
            "shared critic input needs critic_dim == actor_dim"
        );
        self.shared_obs = shared;
        if shared {
            self.critic_obs = Vec::new();
        } else {
            self.critic_obs.resize(self.len() * self.critic_dim, 0.0);
        }
    }

    /// Normalized critic inputs `[T·N, critic_dim]`.
    pub fn critic_obs(&self) -> &[f32] {
        if self.shared_obs {
            &self.actor_obs
        } else {
            &self.critic_obs
        }
    }

    /// The whole rollout as one mini-batch (evaluation of the loss on all samples).
    pub fn as_minibatch(&self) -> MiniBatch<'_> {
        MiniBatch {
            batch: self.len(),
            actor_obs: &self.actor_obs,
            critic_obs: self.critic_obs(),
            actions: &self.actions,
            old_log_probs: &self.log_probs,
            old_mu: &self.mu,
            old_sigma: &self.sigma,
            old_values: &self.values,
            advantages: &self.advantages,
            returns: &self.returns,
            weights: None,
        }
    }

    /// GAE ([`compute_gae`]) with `last_values` `[N]`, then batch advantage normalization if
    /// `norm == Batch`.
    pub fn compute_returns(
        &mut self,
        last_values: &[f32],
        gamma: f32,
        lam: f32,
        norm: AdvantageNorm,
    ) {
        compute_gae(
            &self.rewards,
            &self.dones,
            &self.values,
            last_values,
            self.num_envs,
            gamma,
            lam,
            &mut self.advantages,
            &mut self.returns,
        );
        if norm == AdvantageNorm::Batch {
            normalize_advantages(&mut self.advantages);
        }
    }
}

/// One mini-batch of `batch` samples (row-major slices).
#[derive(Clone, Copy, Debug)]
pub struct MiniBatch<'a> {
    /// Samples.
    pub batch: usize,
    /// Normalized actor inputs `[B, actor_in]`.
    pub actor_obs: &'a [f32],
    /// Normalized critic inputs `[B, critic_in]`.
    pub critic_obs: &'a [f32],
    /// Actions `[B, act]`.
    pub actions: &'a [f32],
    /// `log π_old` `[B]`.
    pub old_log_probs: &'a [f32],
    /// `μ_old` `[B, act]`.
    pub old_mu: &'a [f32],
    /// `σ_old` `[act]`.
    pub old_sigma: &'a [f32],
    /// `V_old` `[B]`.
    pub old_values: &'a [f32],
    /// Advantages `[B]`.
    pub advantages: &'a [f32],
    /// Returns `[B]`.
    pub returns: &'a [f32],
    /// Per-row loss weights `[B]` (0 or 1, [`crate::algorithms::PpoConfig::ignore_steps_upto`]); the losses are means
    /// over the weighted rows. `None` = every row weighs 1.
    pub weights: Option<&'a [f32]>,
}

/// A uniformly random permutation of `0..n` (Fisher–Yates on `rng`).
pub fn randperm(n: usize, rng: &mut Rng) -> Vec<usize> {
    let mut p: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = ((rng.uniform_f64() * (i + 1) as f64) as usize).min(i);
        p.swap(i, j);
    }
    p
}
