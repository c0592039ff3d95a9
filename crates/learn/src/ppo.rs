//! Proximal Policy Optimization as rsl_rl implements it (`algorithms/ppo.py`,
//! `storage/rollout_storage.py`, v2.3–v5), with the HAIC paper's hyper-parameters
//! (Table "Hyperparameters related to PPO and Network Architecture").
//!
//! Everything here is independent of the environment: a [`Rollout`] is filled by the caller
//! (see [`mod@crate::train`]) with *normalized* observations, actions, log-probabilities, values,
//! rewards and dones; [`Rollout::compute_returns`] runs GAE; [`Ppo::update`] runs the epochs of
//! clipped-surrogate updates. Gradients are derived by hand and back-propagated through
//! `haic-nn`'s MLPs (no autodiff).
//!
//! ## The algorithm, step by step (what rsl_rl does, and where we differ)
//! * **Acting:** `a ~ N(μ(o), diag σ²)` with a state-independent learnable `log σ`
//!   (rsl_rl's default parameterizes σ itself, "scalar"; we learn `log σ`, which keeps σ > 0
//!   without clamping; same initial σ = 1.0). The value `V(o_c)`, `log π(a|o)`, μ and σ are
//!   stored with the transition.
//! * **Time-out bootstrapping:** `r_t += γ · V(s_t) · time_out_t`, exactly rsl_rl's
//!   `rewards += gamma * values * time_outs` with `values` the stored value of the *current*
//!   state `s_t`. It stands in for `V(s_{t+1})`, the value of the state the time-out cut off:
//!   after an auto-reset the environment's next observation belongs to the *new* episode,
//!   so it is no estimate of `s_{t+1}`; `V(s_t)` is the closest available one (one step off).
//! * **GAE** ([`compute_gae`]): `δ_t = r_t + (1−d_t) γ V_{t+1} − V_t`,
//!   `A_t = δ_t + (1−d_t) γ λ A_{t+1}`, `R_t = A_t + V_t`, with `d_t` = terminated **or** time-out
//!   and `V_T` the value of the observation after the last step.
//! * **Advantage normalization:** `(A − mean) / (std + 1e-8)` (unbiased std, as `torch.std`)
//!   over the whole batch — rsl_rl's default (`normalize_advantage_per_mini_batch = False`) —
//!   or per mini-batch ([`AdvantageNorm`]).
//! * **Mini-batches:** one random permutation of the `T·N` samples per update, split into
//!   `num_mini_batches` chunks of `⌊T·N / num_mini_batches⌋`, the same partition reused by all
//!   epochs (rsl_rl's `mini_batch_generator`).
//! * **Loss** per mini-batch: `ratio = exp(log π − log π_old)`,
//!   `L_surr = mean max(−A·ratio, −A·clip(ratio, 1±ε))`;
//!   clipped value loss `L_V = mean max((V−R)², (V_old + clip(V−V_old, ±ε) − R)²)`;
//!   `L = L_surr + c_V·L_V − c_H·mean H[π]`.
//! * **Adaptive learning rate** (per mini-batch, before its optimizer step):
//!   `KL = mean_b Σ_j ln(σ_new/σ_old + 1e-5) + (σ_old² + (μ_old−μ_new)²)/(2σ_new²) − ½`
//!   (rsl_rl's formula incl. its 1e-5 guard); `KL > 2·KL*` ⇒ `lr = max(lr_min, lr/1.5)`,
//!   `0 < KL < KL*/2` ⇒ `lr = min(lr_max, lr·1.5)` ([`adaptive_lr`]).
//! * **Step:** global gradient-norm clipping over actor + log σ + critic (+ the privileged
//!   encoder when configured) (rsl_rl v2's `clip_grad_norm_(policy.parameters())`), one Adam
//!   over all groups ([`ActorCritic::groups`]).
//! * **Observation normalization:** rsl_rl's `EmpiricalNormalization` (eps 1e-2 on the std,
//!   frozen after `until` = 1e8 samples), separately for the actor and the critic input,
//!   updated on every rollout observation batch before it is normalized and used (each
//!   observation counted once); the rollout stores the normalized observations (rsl_rl v2
//!   stores them too), so the update sees exactly what the policy acted on.
//!
//! ## Gradients (per sample b of a mini-batch of B, `g = dL/d·`)
//! * surrogate: `dL/d log π_b = −A_b·ratio_b / B` where the unclipped term is the max or the
//!   ratio lies inside `[1−ε, 1+ε]` (the clipped term's gradient is 0 outside); ties split the
//!   gradient half/half like `torch.max`. Then [`Gaussian::log_prob_backward`] gives `dL/dμ`
//!   and adds `dL/d log σ`; the actor MLP back-propagates `dL/dμ` (with a privileged encoder,
//!   its input gradient on the latent columns then goes through the encoder:
//!   [`crate::modules::TeacherActor::backward`]).
//! * entropy: `dL/d log σ_j −= c_H` ([`Gaussian::entropy_backward`]).
//! * value: `dL/dV_b = c_V·2(V_b−R_b)/B` where the unclipped square is the max, else
//!   `c_V·2(V_clip,b−R_b)/B` if `|V_b−V_old,b| ≤ ε` (0 outside: the clip is flat); ties split.

use haic_nn::{
    clip_grad_norm, kl_diag_gaussian, Activation, Adam, Checkpoint, Gaussian, Mlp, Params, Rng,
    RunningNorm, Tape,
};
use serde::{Deserialize, Serialize};

use crate::modules::{ActorTape, EncoderConfig, TeacherActor};
use crate::LearnError;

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

/// Learning-rate schedule.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum LrSchedule {
    /// Constant learning rate.
    Fixed,
    /// rsl_rl's adaptive-KL rule, see [`adaptive_lr`].
    Adaptive {
        /// Target KL(old‖new) per mini-batch (paper: 0.01).
        desired_kl: f32,
        /// Lower bound of the learning rate (rsl_rl: 1e-5).
        min_lr: f32,
        /// Upper bound of the learning rate (rsl_rl: 1e-2).
        max_lr: f32,
    },
}

/// PPO hyper-parameters. [`Default`] = the paper's table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PpoConfig {
    /// Rollout horizon, steps per env per iteration (paper: 32).
    pub steps_per_env: usize,
    /// Mini-batches per epoch (paper: 8).
    pub num_mini_batches: usize,
    /// Epochs per update (paper: 3).
    pub num_epochs: usize,
    /// Discount γ (paper: 0.99).
    pub gamma: f32,
    /// GAE λ (paper: 0.95).
    pub lam: f32,
    /// Clip ε of the ratio and of the value (paper: 0.2).
    pub clip: f32,
    /// Entropy coefficient c_H (paper: 0.001).
    pub entropy_coef: f32,
    /// Value loss coefficient c_V (paper: 1.0).
    pub value_coef: f32,
    /// Clipped value loss (rsl_rl default: true).
    pub clipped_value_loss: bool,
    /// Global gradient-norm bound (paper: 1.0).
    pub max_grad_norm: f32,
    /// Initial Adam learning rate (paper: 3e-4).
    pub learning_rate: f32,
    /// Learning-rate schedule (paper: adaptive, desired KL 0.01).
    pub schedule: LrSchedule,
    /// Advantage normalization.
    pub advantage_norm: AdvantageNorm,
    /// Initial action noise σ (paper: 1.0).
    pub init_noise_std: f32,
    /// Actor hidden widths (paper: [512, 256, 256]), ELU.
    pub actor_hidden: Vec<usize>,
    /// Critic hidden widths (paper: [512, 256, 128]), ELU.
    pub critic_hidden: Vec<usize>,
    /// Running-mean observation normalization of actor and critic inputs.
    pub normalize_obs: bool,
    /// eps added to the running std (rsl_rl: 1e-2).
    pub norm_eps: f64,
    /// Freeze the normalizers after this many samples (rsl_rl runner: 1e8); `None` = never.
    pub norm_until: Option<u64>,
    /// Factor on the actor's output-layer weights and bias after init. 1 = PyTorch's default;
    /// a residual teacher uses 0.01 (the authors' code initializes every layer orthogonally with
    /// gain 0.01), so its untrained mean is the reference action itself. Absent = 1.
    #[serde(default = "unit_gain")]
    pub actor_output_gain: f32,
    /// The authors' privileged encoder in front of the actor (`encoder_priv`, `ppo_haic.py`):
    /// the `privileged` slice of the actor input → [`EncoderConfig::hidden`] (ELU) → a linear
    /// `priv_feature` of [`EncoderConfig::latent`] features; the actor MLP reads
    /// `policy ++ priv_feature`. The authors' sizes are [`EncoderConfig::default`] ([256] →
    /// 256). Absent/`None` = no encoder (the actor reads `policy ++ privileged` directly).
    #[serde(default)]
    pub priv_encoder: Option<EncoderConfig>,
    /// `Some(k)`: rollout rows observed when their episode had taken at most `k` steps (0 = the
    /// observation right after a reset) are left out of the PPO losses — their history buffers
    /// and finite-difference accelerations are not filled yet. The authors' code: `k = 1` in
    /// stage 1 (the teacher), `5` in stage 2 (the student, whose world model reads the history).
    /// `None`: every row counts (rsl_rl; what a `config.toml` written before this field means).
    /// Default `Some(1)`.
    #[serde(default = "no_mask")]
    pub ignore_steps_upto: Option<u32>,
}

fn no_mask() -> Option<u32> {
    None
}

fn unit_gain() -> f32 {
    1.0
}

impl Default for PpoConfig {
    fn default() -> Self {
        PpoConfig {
            steps_per_env: 32,
            num_mini_batches: 8,
            num_epochs: 3,
            gamma: 0.99,
            lam: 0.95,
            clip: 0.2,
            entropy_coef: 0.001,
            value_coef: 1.0,
            clipped_value_loss: true,
            max_grad_norm: 1.0,
            learning_rate: 3e-4,
            schedule: LrSchedule::Adaptive {
                desired_kl: 0.01,
                min_lr: 1e-5,
                max_lr: 1e-2,
            },
            advantage_norm: AdvantageNorm::Batch,
            init_noise_std: 1.0,
            actor_hidden: vec![512, 256, 256],
            critic_hidden: vec![512, 256, 128],
            normalize_obs: true,
            norm_eps: 1e-2,
            norm_until: Some(100_000_000),
            actor_output_gain: 1.0,
            priv_encoder: None,
            ignore_steps_upto: Some(1),
        }
    }
}

impl PpoConfig {
    /// Checks ranges.
    ///
    /// # Errors
    /// [`LearnError::Config`] naming the field.
    pub fn validate(&self) -> Result<(), LearnError> {
        let bad =
            |f: &str, v: String| Err(LearnError::Config(format!("ppo.{f} = {v} is out of range")));
        if self.steps_per_env == 0 {
            return bad("steps_per_env", "0".into());
        }
        if self.num_mini_batches == 0 {
            return bad("num_mini_batches", "0".into());
        }
        if !(0.0..=1.0).contains(&self.gamma) {
            return bad("gamma", self.gamma.to_string());
        }
        if !(0.0..=1.0).contains(&self.lam) {
            return bad("lam", self.lam.to_string());
        }
        if self.clip.is_nan() || self.clip <= 0.0 {
            return bad("clip", self.clip.to_string());
        }
        if self.learning_rate.is_nan() || self.learning_rate <= 0.0 {
            return bad("learning_rate", self.learning_rate.to_string());
        }
        if self.init_noise_std.is_nan() || self.init_noise_std <= 0.0 {
            return bad("init_noise_std", self.init_noise_std.to_string());
        }
        if self.actor_hidden.contains(&0) || self.critic_hidden.contains(&0) {
            return bad("actor_hidden/critic_hidden", "a zero width".into());
        }
        if let Some(e) = &self.priv_encoder {
            if e.hidden.contains(&0) || e.latent == 0 {
                return bad("priv_encoder", format!("{e:?} (a zero width)"));
            }
        }
        Ok(())
    }
}

/// rsl_rl's adaptive-KL learning-rate rule for one mini-batch: returns the new lr.
/// `kl > 2·desired` ⇒ `max(min_lr, lr/1.5)`; `0 < kl < desired/2` ⇒ `min(max_lr, lr·1.5)`;
/// otherwise (and for [`LrSchedule::Fixed`] or a non-finite kl) `lr` unchanged.
pub fn adaptive_lr(lr: f32, kl: f32, schedule: &LrSchedule) -> f32 {
    match *schedule {
        LrSchedule::Fixed => lr,
        LrSchedule::Adaptive {
            desired_kl,
            min_lr,
            max_lr,
        } => {
            if !kl.is_finite() {
                lr
            } else if kl > 2.0 * desired_kl {
                (lr / 1.5).max(min_lr)
            } else if kl < desired_kl / 2.0 && kl > 0.0 {
                (lr * 1.5).min(max_lr)
            } else {
                lr
            }
        }
    }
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

/// Concatenates rows: `out[r] = a[r] ++ b[r]` for `a` `[rows, da]`, `b` `[rows, db]`,
/// `out` `[rows, da + db]`.
///
/// # Panics
/// On inconsistent lengths.
pub fn concat_rows(a: &[f32], da: usize, b: &[f32], db: usize, out: &mut [f32]) {
    let rows = a
        .len()
        .checked_div(da)
        .unwrap_or_else(|| b.len() / db.max(1));
    assert!(
        a.len() == rows * da && b.len() == rows * db && out.len() == rows * (da + db),
        "concat_rows: length mismatch"
    );
    for (r, o) in out.chunks_exact_mut(da + db).enumerate() {
        o[..da].copy_from_slice(&a[r * da..(r + 1) * da]);
        o[da..].copy_from_slice(&b[r * db..(r + 1) * db]);
    }
}

/// The policy (actor → Gaussian mean, learnable log σ), the value function and the two
/// observation normalizers.
#[derive(Clone, Debug, PartialEq)]
pub struct ActorCritic {
    /// `actor_in → hidden (ELU) → act_dim` (identity output): the action mean; optionally
    /// behind the privileged encoder ([`TeacherActor`]).
    pub actor: TeacherActor,
    /// `critic_in → hidden (ELU) → 1`: the value.
    pub critic: Mlp,
    /// Gaussian head: `log σ` `[act_dim]`.
    pub dist: Gaussian,
    /// Running normalizer of the actor input `[actor_in]`.
    pub actor_norm: RunningNorm,
    /// Running normalizer of the critic input `[critic_in]`.
    pub critic_norm: RunningNorm,
    /// Whether inputs are normalized (else the normalizers stay at identity).
    pub normalize: bool,
}

impl ActorCritic {
    /// Fresh networks (PyTorch-default init from `rng`: actor first, then critic) for an actor
    /// without a privileged encoder.
    ///
    /// # Errors
    /// Invalid sizes; `cfg.priv_encoder` set (use [`ActorCritic::new_split`]).
    pub fn new(
        cfg: &PpoConfig,
        actor_in: usize,
        critic_in: usize,
        act_dim: usize,
        rng: &mut Rng,
    ) -> Result<Self, LearnError> {
        Self::new_split(cfg, actor_in, actor_in, critic_in, act_dim, rng)
    }

    /// As [`ActorCritic::new`], for an actor input whose features from `priv_from` on are the
    /// `privileged` group (what the encoder of `cfg.priv_encoder` reads): the actor (encoder
    /// first, then its MLP, see [`TeacherActor::new`]), then the critic.
    ///
    /// # Errors
    /// Invalid sizes; an encoder with no privileged features (`priv_from >= actor_in`).
    pub fn new_split(
        cfg: &PpoConfig,
        actor_in: usize,
        priv_from: usize,
        critic_in: usize,
        act_dim: usize,
        rng: &mut Rng,
    ) -> Result<Self, LearnError> {
        let sizes = |i: usize, h: &[usize], o: usize| [&[i][..], h, &[o][..]].concat();
        let actor = TeacherActor::new(cfg, actor_in, priv_from, act_dim, rng)?;
        let critic = Mlp::new(
            &sizes(critic_in, &cfg.critic_hidden, 1),
            Activation::Elu,
            Activation::Identity,
            rng,
        )?;
        let norm = |d: usize| {
            RunningNorm::new(d)
                .with_eps(cfg.norm_eps)
                .with_until(cfg.norm_until)
        };
        Ok(ActorCritic {
            actor,
            critic,
            dist: Gaussian::new(act_dim, cfg.init_noise_std),
            actor_norm: norm(actor_in),
            critic_norm: norm(critic_in),
            normalize: cfg.normalize_obs,
        })
    }

    /// Actor input features.
    pub fn actor_in(&self) -> usize {
        self.actor.in_dim()
    }
    /// Critic input features.
    pub fn critic_in(&self) -> usize {
        self.critic.in_dim()
    }
    /// Action dimensions.
    pub fn act_dim(&self) -> usize {
        self.dist.act_dim()
    }

    /// The trainable groups in optimizer order: actor MLP, log σ, critic, then the privileged
    /// encoder when there is one (appended, so the first three keep the order of checkpoints
    /// written before encoders existed). Gradient clipping and Adam run over all of them.
    pub fn groups(&self) -> Vec<&Params> {
        let mut g = vec![&self.actor.mlp.params, &self.dist.log_std, &self.critic.params];
        if let Some(e) = &self.actor.encoder {
            g.push(&e.mlp.params);
        }
        g
    }

    /// Mutable [`ActorCritic::groups`].
    pub fn groups_mut(&mut self) -> Vec<&mut Params> {
        let mut g = vec![
            &mut self.actor.mlp.params,
            &mut self.dist.log_std,
            &mut self.critic.params,
        ];
        if let Some(e) = &mut self.actor.encoder {
            g.push(&mut e.mlp.params);
        }
        g
    }

    /// Zeroes all gradients.
    pub fn zero_grad(&mut self) {
        for g in self.groups_mut() {
            g.zero_grad();
        }
    }

    /// Every trainable value, actor ++ log σ ++ critic (++ encoder), for comparisons and checks.
    pub fn flat_params(&self) -> Vec<f32> {
        self.groups()
            .iter()
            .flat_map(|g| g.values.iter().copied())
            .collect()
    }

    /// Updates (if `update` and normalization is on) and applies the actor normalizer:
    /// `out` = normalized copy of `raw` `[rows, actor_in]`.
    pub fn normalize_actor(&mut self, raw: &[f32], update: bool, out: &mut [f32]) {
        out.copy_from_slice(raw);
        if self.normalize {
            if update {
                self.actor_norm.update(raw);
            }
            self.actor_norm.normalize(out);
        }
    }

    /// Updates the critic normalizer's statistics with `raw` `[rows, critic_in]` (if
    /// normalization is on) without producing the normalized copy.
    pub fn observe_critic(&mut self, raw: &[f32]) {
        if self.normalize {
            self.critic_norm.update(raw);
        }
    }

    /// As [`ActorCritic::normalize_actor`] for the critic input `[rows, critic_in]`.
    pub fn normalize_critic(&mut self, raw: &[f32], update: bool, out: &mut [f32]) {
        out.copy_from_slice(raw);
        if self.normalize {
            if update {
                self.critic_norm.update(raw);
            }
            self.critic_norm.normalize(out);
        }
    }

    /// Writes `{p}.actor` (and `{p}.priv_encoder`, see [`TeacherActor::save`]), `{p}.critic`,
    /// `{p}.dist`, `{p}.norm_actor`, `{p}.norm_critic`, `{p}.normalize` (u64 `[1]`).
    ///
    /// # Errors
    /// Duplicate tensor names.
    pub fn save(&self, ckpt: &mut Checkpoint, p: &str) -> Result<(), LearnError> {
        self.actor.save(ckpt, p)?;
        self.critic.save(ckpt, &format!("{p}.critic"))?;
        self.dist.save(ckpt, &format!("{p}.dist"))?;
        self.actor_norm.save(ckpt, &format!("{p}.norm_actor"))?;
        self.critic_norm.save(ckpt, &format!("{p}.norm_critic"))?;
        ckpt.put_u64(&format!("{p}.normalize"), &[1], &[self.normalize as u64])?;
        Ok(())
    }

    /// Rebuilds the networks and normalizers saved by [`ActorCritic::save`].
    ///
    /// # Errors
    /// Missing tensors or inconsistent shapes.
    pub fn from_checkpoint(ckpt: &Checkpoint, p: &str) -> Result<Self, LearnError> {
        let actor = TeacherActor::from_checkpoint(ckpt, p)?;
        let critic = Mlp::from_checkpoint(ckpt, &format!("{p}.critic"))?;
        let mut dist = Gaussian::new(actor.out_dim(), 1.0);
        dist.load(ckpt, &format!("{p}.dist"))?;
        let mut actor_norm = RunningNorm::new(actor.in_dim());
        actor_norm.load(ckpt, &format!("{p}.norm_actor"))?;
        let mut critic_norm = RunningNorm::new(critic.in_dim());
        critic_norm.load(ckpt, &format!("{p}.norm_critic"))?;
        let normalize = ckpt.get_u64(&format!("{p}.normalize"), &[1])?[0] != 0;
        Ok(ActorCritic {
            actor,
            critic,
            dist,
            actor_norm,
            critic_norm,
            normalize,
        })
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
            self.env_steps[i] = if done { 0 } else { self.env_steps[i].saturating_add(1) };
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
    /// Per-row loss weights `[B]` (0 or 1, [`PpoConfig::ignore_steps_upto`]); the losses are means
    /// over the weighted rows. `None` = every row weighs 1.
    pub weights: Option<&'a [f32]>,
}

/// Loss terms of one mini-batch.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LossParts {
    /// Clipped surrogate `L_surr`.
    pub surrogate: f64,
    /// (Clipped) value loss `L_V`.
    pub value: f64,
    /// Mean entropy `H` (nats).
    pub entropy: f64,
    /// `L_surr + c_V L_V − c_H H`.
    pub total: f64,
    /// KL(old‖new), batch mean (rsl_rl's formula).
    pub kl: f64,
    /// Fraction of samples whose ratio lies outside `[1−ε, 1+ε]`.
    pub clip_fraction: f64,
}

/// Means over all mini-batch steps of one update.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UpdateStats {
    /// Mean surrogate loss.
    pub surrogate: f64,
    /// Mean value loss.
    pub value: f64,
    /// Mean entropy.
    pub entropy: f64,
    /// Mean KL per mini-batch.
    pub kl: f64,
    /// Mean clip fraction.
    pub clip_fraction: f64,
    /// Mean gradient norm before clipping.
    pub grad_norm: f64,
    /// Learning rate after the update.
    pub lr: f32,
    /// Mini-batch steps taken.
    pub steps: usize,
}

/// Mini-batch gather buffers.
#[derive(Clone, Debug, Default)]
struct Gathered {
    actor_obs: Vec<f32>,
    critic_obs: Vec<f32>,
    actions: Vec<f32>,
    old_log_probs: Vec<f32>,
    old_mu: Vec<f32>,
    old_values: Vec<f32>,
    advantages: Vec<f32>,
    returns: Vec<f32>,
    weights: Vec<f32>,
    /// The whole rollout's loss weights `[T·N]`.
    all_weights: Vec<f32>,
}

fn gather(src: &[f32], width: usize, idx: &[usize], dst: &mut Vec<f32>) {
    dst.clear();
    dst.reserve(idx.len() * width);
    for &i in idx {
        dst.extend_from_slice(&src[i * width..(i + 1) * width]);
    }
}

/// `(actor(), critic())`: with `split`, the critic's part on a scoped thread while the actor's
/// runs on this one ([`Ppo::from_parts`]); otherwise one after the other, actor first.
fn side_by_side<A, C: Send>(split: bool, actor: impl FnOnce() -> A, critic: impl FnOnce() -> C + Send) -> (A, C) {
    if !split {
        let a = actor();
        return (a, critic());
    }
    std::thread::scope(|s| {
        let c = s.spawn(critic);
        let a = actor();
        (a, c.join().expect("critic thread panicked"))
    })
}

/// Row `i`'s loss weight (1 without [`MiniBatch::weights`]).
fn row_weight(mb: &MiniBatch<'_>, i: usize) -> f64 {
    mb.weights.map_or(1.0, |w| w[i] as f64)
}

/// The actor's share of a mini-batch loss: surrogate, KL, entropy, clip fraction
/// (`LossParts` with `value` and `total` unset).
struct ActorLoss {
    surrogate: f64,
    entropy: f64,
    kl: f64,
    clip_fraction: f64,
}

/// The actor's part of [`Ppo::minibatch_loss`]: forward, KL(old ‖ new), clipped surrogate and
/// entropy; with `backward`, the actor's (and log σ's, and the encoder's) gradients are zeroed
/// and filled. `inv_b` = 1 / Σ row weights (0 with none).
fn actor_loss(
    cfg: &PpoConfig,
    actor: &mut TeacherActor,
    dist: &mut Gaussian,
    tape: &mut ActorTape,
    mb: &MiniBatch<'_>,
    inv_b: f64,
    backward: bool,
) -> ActorLoss {
    let b = mb.batch;
    let act = dist.act_dim();
    let (eps, ce) = (cfg.clip, cfg.entropy_coef);
    let w = |i: usize| row_weight(mb, i);
    let mean = actor.forward(tape, mb.actor_obs, b).to_vec();
    // KL(old ‖ new), rsl_rl's formula, batch mean.
    let sigma = dist.std();
    let mut kl = 0f64;
    for r in 0..b {
        let row = r * act..(r + 1) * act;
        kl += w(r) * kl_diag_gaussian(&mb.old_mu[row.clone()], mb.old_sigma, &mean[row], &sigma) as f64;
    }
    kl *= inv_b;
    let mut logp = vec![0f32; b];
    dist.log_prob(&mean, mb.actions, &mut logp);
    let mut adv_buf;
    let adv: &[f32] = if cfg.advantage_norm == AdvantageNorm::MiniBatch {
        adv_buf = mb.advantages.to_vec();
        normalize_advantages(&mut adv_buf);
        &adv_buf
    } else {
        mb.advantages
    };
    // Surrogate.
    let mut dlogp = vec![0f32; b];
    let (mut surr, mut clipped) = (0f64, 0f64);
    for i in 0..b {
        let a = adv[i] as f64;
        let ratio = ((logp[i] - mb.old_log_probs[i]) as f64).exp();
        let (lo, hi) = (1.0 - eps as f64, 1.0 + eps as f64);
        let inside = (lo..=hi).contains(&ratio);
        clipped += w(i) * (!inside) as u8 as f64;
        let s1 = -a * ratio;
        let s2 = -a * ratio.clamp(lo, hi);
        let g1 = -a * ratio; // d s1 / d logp
        let g2 = if inside { -a * ratio } else { 0.0 };
        let g = if s1 > s2 {
            g1
        } else if s1 < s2 {
            g2
        } else {
            0.5 * (g1 + g2)
        };
        surr += w(i) * s1.max(s2);
        dlogp[i] = (w(i) * g * inv_b) as f32;
    }
    surr *= inv_b;
    let entropy = dist.entropy() as f64;
    if backward {
        actor.mlp.params.zero_grad();
        if let Some(e) = &mut actor.encoder {
            e.mlp.params.zero_grad();
        }
        dist.log_std.zero_grad();
        let mut dmean = vec![0f32; b * act];
        dist.log_prob_backward(&mean, mb.actions, &dlogp, &mut dmean);
        dist.entropy_backward(-ce);
        actor.backward(tape, &dmean);
    }
    ActorLoss { surrogate: surr, entropy, kl, clip_fraction: clipped * inv_b }
}

/// The critic's part of [`Ppo::minibatch_loss`]: forward and the (clipped) value loss; with
/// `backward`, the critic's gradients are zeroed and filled (scaled by `value_coef`).
fn critic_loss(
    cfg: &PpoConfig,
    critic: &mut Mlp,
    tape: &mut Tape,
    mb: &MiniBatch<'_>,
    inv_b: f64,
    backward: bool,
) -> f64 {
    let b = mb.batch;
    let (eps, cv) = (cfg.clip, cfg.value_coef);
    let w = |i: usize| row_weight(mb, i);
    let value = critic.forward(tape, mb.critic_obs, b).to_vec();
    let mut dv = vec![0f32; b];
    let mut vloss = 0f64;
    for i in 0..b {
        let (v, r, vo) = (value[i] as f64, mb.returns[i] as f64, mb.old_values[i] as f64);
        let l1 = (v - r) * (v - r);
        let g1 = 2.0 * (v - r);
        let (l, g) = if cfg.clipped_value_loss {
            let d = v - vo;
            let e = eps as f64;
            let vc = vo + d.clamp(-e, e);
            let l2 = (vc - r) * (vc - r);
            let g2 = if (-e..=e).contains(&d) { 2.0 * (vc - r) } else { 0.0 };
            if l1 > l2 {
                (l1, g1)
            } else if l1 < l2 {
                (l2, g2)
            } else {
                (l1, 0.5 * (g1 + g2))
            }
        } else {
            (l1, g1)
        };
        vloss += w(i) * l;
        dv[i] = (w(i) * cv as f64 * g * inv_b) as f32;
    }
    if backward {
        critic.params.zero_grad();
        critic.backward(tape, &dv, None);
    }
    vloss * inv_b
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

/// The learner: actor-critic, Adam over `[actor, log σ, critic]`, and reusable tapes.
#[derive(Clone, Debug)]
pub struct Ppo {
    /// Hyper-parameters.
    pub cfg: PpoConfig,
    /// Networks and normalizers.
    pub ac: ActorCritic,
    /// Optimizer (its `lr` is the current, possibly adapted, learning rate).
    pub adam: Adam,
    act_tape_a: ActorTape,
    act_tape_c: Tape,
    tape_a: ActorTape,
    tape_c: Tape,
    gathered: Gathered,
    /// Whether the actor and the critic run side by side on two threads (`threads` ≥ 2, see
    /// [`Ppo::from_parts`]).
    split_networks: bool,
}

impl Ppo {
    /// A learner for `actor_in`/`critic_in` input features and `act_dim` actions; networks
    /// initialized from `Rng::new(seed)`; `threads` for large-batch forward/backward. For an
    /// actor with a privileged encoder use [`Ppo::new_split`].
    ///
    /// # Errors
    /// Invalid configuration.
    pub fn new(
        cfg: PpoConfig,
        actor_in: usize,
        critic_in: usize,
        act_dim: usize,
        seed: u64,
        threads: usize,
    ) -> Result<Self, LearnError> {
        Self::new_split(cfg, actor_in, actor_in, critic_in, act_dim, seed, threads)
    }

    /// As [`Ppo::new`] for an actor input whose features from `priv_from` on are the
    /// `privileged` group, which the encoder of `cfg.priv_encoder` reads (the teacher:
    /// `priv_from` = the `policy` group's width).
    ///
    /// # Errors
    /// Invalid configuration.
    pub fn new_split(
        cfg: PpoConfig,
        actor_in: usize,
        priv_from: usize,
        critic_in: usize,
        act_dim: usize,
        seed: u64,
        threads: usize,
    ) -> Result<Self, LearnError> {
        cfg.validate()?;
        let mut rng = Rng::new(seed);
        let ac = ActorCritic::new_split(&cfg, actor_in, priv_from, critic_in, act_dim, &mut rng)?;
        Ok(Self::from_parts(cfg, ac, threads))
    }

    /// A learner around existing networks with a fresh Adam at `cfg.learning_rate`.
    pub fn from_parts(cfg: PpoConfig, ac: ActorCritic, threads: usize) -> Self {
        let adam = Adam::for_groups(&ac.groups(), cfg.learning_rate);
        // With two or more threads the actor and the critic (independent until the global
        // gradient clip) run side by side, each on its share of the threads, rather than each
        // network's rows being split over all of them in turn. Measured on the 2-core VM
        // (`haic bench train`, README "Throughput"): each network then runs its whole
        // mini-batch in one thread, with no gradient reduction between row chunks and no
        // idle core at batch-64 inference (which is below the row-split threshold). With one
        // thread per network the results are those of `threads = 1`, bit for bit.
        let split_networks = threads >= 2;
        let (ta, tc) = if split_networks { (threads.div_ceil(2), threads / 2) } else { (1, 1) };
        Ppo {
            cfg,
            ac,
            adam,
            act_tape_a: ActorTape::new(ta),
            act_tape_c: Tape::new(tc),
            tape_a: ActorTape::new(ta),
            tape_c: Tape::new(tc),
            gathered: Gathered::default(),
            split_networks,
        }
    }

    /// Acting on `n` normalized observations: `mu` `[n, act]` = μ(o), `actions` `[n, act]`
    /// sampled from `N(μ, σ²)` on `rng`, `log_probs` `[n]`, `values` `[n]` = V(o_c).
    #[allow(clippy::too_many_arguments)]
    pub fn act(
        &mut self,
        actor_obs: &[f32],
        critic_obs: &[f32],
        n: usize,
        rng: &mut Rng,
        actions: &mut [f32],
        mu: &mut [f32],
        log_probs: &mut [f32],
        values: &mut [f32],
    ) {
        let ActorCritic { actor, critic, dist, .. } = &self.ac;
        let (tape_a, tape_c) = (&mut self.act_tape_a, &mut self.act_tape_c);
        side_by_side(
            self.split_networks,
            || {
                mu.copy_from_slice(actor.forward(tape_a, actor_obs, n));
                dist.sample(mu, rng, actions);
                dist.log_prob(mu, actions, log_probs);
            },
            || values.copy_from_slice(critic.forward(tape_c, critic_obs, n)),
        );
    }

    /// Mean actions `[n, act]` for normalized actor inputs `[n, actor_in]` (deterministic policy).
    pub fn act_mean(&mut self, actor_obs: &[f32], n: usize, out: &mut [f32]) {
        out.copy_from_slice(self.ac.actor.forward(&mut self.act_tape_a, actor_obs, n));
    }

    /// `priv_feature` `[n, latent]` of normalized actor inputs `[n, actor_in]` (the privileged
    /// encoder's output, what the student's privilege adapter regresses); `None` without an
    /// encoder.
    pub fn priv_feature(&mut self, actor_obs: &[f32], n: usize) -> Option<&[f32]> {
        self.ac.actor.priv_feature(&mut self.act_tape_a, actor_obs, n)
    }

    /// `V` `[n]` of normalized critic inputs `[n, critic_in]`.
    pub fn values(&mut self, critic_obs: &[f32], n: usize, out: &mut [f32]) {
        out.copy_from_slice(self.ac.critic.forward(&mut self.act_tape_c, critic_obs, n));
    }

    /// Loss of one mini-batch; with `backward`, gradients are zeroed and then filled
    /// (see the module docs for the derivation). Uses the current σ and networks. The actor's
    /// part (surrogate, KL, entropy) and the critic's (value loss) share nothing but the row
    /// weights, so with `threads` ≥ 2 they run on two threads.
    pub fn minibatch_loss(&mut self, mb: &MiniBatch<'_>, backward: bool) -> LossParts {
        let b = mb.batch;
        // Row weights (0 = left out, `PpoConfig::ignore_steps_upto`); every mean below is over
        // the weighted rows. With no weighted row the loss is 0 and so are the gradients.
        let w_sum: f64 = (0..b).map(|i| row_weight(mb, i)).sum();
        let inv_b = if w_sum > 0.0 { 1.0 / w_sum } else { 0.0 };
        let cfg = &self.cfg;
        let ActorCritic { actor, critic, dist, .. } = &mut self.ac;
        let (tape_a, tape_c) = (&mut self.tape_a, &mut self.tape_c);
        let (a, vloss) = side_by_side(
            self.split_networks,
            || actor_loss(cfg, actor, dist, tape_a, mb, inv_b, backward),
            || critic_loss(cfg, critic, tape_c, mb, inv_b, backward),
        );
        let (cv, ce) = (self.cfg.value_coef, self.cfg.entropy_coef);
        LossParts {
            surrogate: a.surrogate,
            value: vloss,
            entropy: a.entropy,
            total: a.surrogate + cv as f64 * vloss - ce as f64 * a.entropy,
            kl: a.kl,
            clip_fraction: a.clip_fraction,
        }
    }

    /// One optimizer step from the gradients in the networks: adaptive lr from `kl`, global
    /// gradient clipping, Adam. Returns the gradient norm before clipping.
    pub fn step(&mut self, kl: f32) -> f32 {
        self.adam.lr = adaptive_lr(self.adam.lr, kl, &self.cfg.schedule);
        let norm = clip_grad_norm(&mut self.ac.groups_mut(), self.cfg.max_grad_norm);
        self.adam.step(&mut self.ac.groups_mut());
        norm
    }

    /// The PPO update on a rollout whose returns are computed ([`Rollout::compute_returns`]):
    /// `num_epochs` passes over the same random partition into `num_mini_batches`.
    ///
    /// # Errors
    /// [`LearnError::Diverged`] (iteration 0; the caller relabels) if a loss is non-finite.
    pub fn update(&mut self, rollout: &Rollout, rng: &mut Rng) -> Result<UpdateStats, LearnError> {
        let nmb = self.cfg.num_mini_batches;
        let mb_size = rollout.len() / nmb;
        if mb_size == 0 {
            return Err(LearnError::Config(format!(
                "rollout of {} samples cannot be split into {nmb} mini-batches",
                rollout.len()
            )));
        }
        let perm = randperm(nmb * mb_size, rng);
        let mut g = std::mem::take(&mut self.gathered);
        rollout.loss_weights(self.cfg.ignore_steps_upto, &mut g.all_weights);
        let weighted = self.cfg.ignore_steps_upto.is_some();
        let mut st = UpdateStats::default();
        let (ad, cd, act) = (rollout.actor_dim, rollout.critic_dim, rollout.act_dim);
        let mut result = Ok(());
        'outer: for _epoch in 0..self.cfg.num_epochs {
            for k in 0..nmb {
                let idx = &perm[k * mb_size..(k + 1) * mb_size];
                gather(&rollout.actor_obs, ad, idx, &mut g.actor_obs);
                if !rollout.shared_obs {
                    gather(&rollout.critic_obs, cd, idx, &mut g.critic_obs);
                }
                gather(&rollout.actions, act, idx, &mut g.actions);
                gather(&rollout.mu, act, idx, &mut g.old_mu);
                gather(&rollout.log_probs, 1, idx, &mut g.old_log_probs);
                gather(&rollout.values, 1, idx, &mut g.old_values);
                gather(&rollout.advantages, 1, idx, &mut g.advantages);
                gather(&rollout.returns, 1, idx, &mut g.returns);
                gather(&g.all_weights, 1, idx, &mut g.weights);
                let mb = MiniBatch {
                    batch: mb_size,
                    actor_obs: &g.actor_obs,
                    critic_obs: if rollout.shared_obs {
                        &g.actor_obs
                    } else {
                        &g.critic_obs
                    },
                    actions: &g.actions,
                    old_log_probs: &g.old_log_probs,
                    old_mu: &g.old_mu,
                    old_sigma: &rollout.sigma,
                    old_values: &g.old_values,
                    advantages: &g.advantages,
                    returns: &g.returns,
                    weights: weighted.then_some(&g.weights[..]),
                };
                let parts = self.minibatch_loss(&mb, true);
                if !parts.total.is_finite() {
                    result = Err(LearnError::Diverged {
                        iteration: 0,
                        message: format!("non-finite loss {parts:?}"),
                    });
                    break 'outer;
                }
                let norm = self.step(parts.kl as f32);
                st.surrogate += parts.surrogate;
                st.value += parts.value;
                st.entropy += parts.entropy;
                st.kl += parts.kl;
                st.clip_fraction += parts.clip_fraction;
                st.grad_norm += norm as f64;
                st.steps += 1;
            }
        }
        self.gathered = g;
        result?;
        let n = st.steps.max(1) as f64;
        st.surrogate /= n;
        st.value /= n;
        st.entropy /= n;
        st.kl /= n;
        st.clip_fraction /= n;
        st.grad_norm /= n;
        st.lr = self.adam.lr;
        Ok(st)
    }

    /// Writes the networks (`ac.*`) and the optimizer (`adam.*`).
    ///
    /// # Errors
    /// Duplicate names.
    pub fn save(&self, ckpt: &mut Checkpoint) -> Result<(), LearnError> {
        self.ac.save(ckpt, "ac")?;
        self.adam.save(ckpt, "adam")?;
        Ok(())
    }

    /// Restores a learner saved by [`Ppo::save`] (networks, normalizers, Adam state and lr).
    ///
    /// # Errors
    /// Missing tensors or shapes that differ from `cfg`'s hidden sizes or privileged encoder.
    pub fn load(cfg: PpoConfig, ckpt: &Checkpoint, threads: usize) -> Result<Self, LearnError> {
        let ac = ActorCritic::from_checkpoint(ckpt, "ac")?;
        let hidden = |m: &Mlp| m.sizes()[1..m.sizes().len() - 1].to_vec();
        if ac.actor.hidden() != cfg.actor_hidden || hidden(&ac.critic) != cfg.critic_hidden {
            return Err(LearnError::Config(format!(
                "checkpoint networks have hidden sizes actor {:?} / critic {:?}, config says {:?} / {:?}",
                ac.actor.hidden(),
                hidden(&ac.critic),
                cfg.actor_hidden,
                cfg.critic_hidden
            )));
        }
        if ac.actor.encoder_config() != cfg.priv_encoder {
            return Err(LearnError::Config(format!(
                "checkpoint actor has privileged encoder {:?}, config says {:?}",
                ac.actor.encoder_config(),
                cfg.priv_encoder
            )));
        }
        let mut ppo = Self::from_parts(cfg, ac, threads);
        ppo.adam.load(ckpt, "adam")?;
        Ok(ppo)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f32, b: f32, tol: f32) -> bool {
        (a - b).abs() <= tol
    }

    /// Two envs, four steps, γ = 0.9, λ = 0.5 (γλ = 0.45).
    ///
    /// Env 0: rewards 1, 2, 3, 4; values 0.5, 1.0, 1.5, 2.0; V(after the rollout) = 3.0;
    /// step 1 **terminates**, step 3 **times out**: `store_step` bootstraps
    /// r₃ = 4 + γ·V₃ = 4 + 0.9·2.0 = 5.8 and both set d = 1. Backwards:
    /// * t=3 (d=1): δ = 5.8 − 2.0 = 3.8, A = 3.8, R = 5.8 (last value 3.0 ignored: done)
    /// * t=2 (d=0): δ = 3 + 0.9·2.0 − 1.5 = 3.3, A = 3.3 + 0.45·3.8 = 5.01, R = 6.51
    /// * t=1 (d=1): δ = 2 − 1.0 = 1.0, A = 1.0 (nothing flows across the termination), R = 2.0
    /// * t=0 (d=0): δ = 1 + 0.9·1.0 − 0.5 = 1.4, A = 1.4 + 0.45·1.0 = 1.85, R = 2.35
    ///
    /// Env 1: zero rewards and values, no done, V(after) = 1.0:
    /// A₃ = 0.9·1.0 = 0.9, A₂ = 0.45·0.9 = 0.405, A₁ = 0.18225, A₀ = 0.0820125 (= R).
    #[test]
    #[allow(clippy::needless_range_loop)]
    fn gae_with_a_termination_and_a_time_out_matches_the_hand_computation() {
        let mut ro = Rollout::new(4, 2, 1, 1, 1);
        let v0 = [0.5f32, 1.0, 1.5, 2.0];
        for t in 0..4 {
            ro.values[t * 2] = v0[t];
            ro.values[t * 2 + 1] = 0.0;
        }
        let terms = [[0u8, 0], [1, 0], [0, 0], [0, 0]];
        let outs = [[0u8, 0], [0, 0], [0, 0], [1, 0]];
        for t in 0..4 {
            ro.store_step(t, &[(t + 1) as f32, 0.0], &terms[t], &outs[t], 0.9);
        }
        assert!(
            close(ro.rewards[6], 5.8, 1e-6),
            "bootstrapped reward {}",
            ro.rewards[6]
        );
        assert_eq!(ro.dones, vec![0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        ro.compute_returns(&[3.0, 1.0], 0.9, 0.5, AdvantageNorm::Off);
        let a0 = [1.85f32, 1.0, 5.01, 3.8];
        let r0 = [2.35f32, 2.0, 6.51, 5.8];
        let a1 = [0.0820125f32, 0.18225, 0.405, 0.9];
        for t in 0..4 {
            assert!(
                close(ro.advantages[t * 2], a0[t], 1e-5),
                "A0[{t}] = {}",
                ro.advantages[t * 2]
            );
            assert!(
                close(ro.returns[t * 2], r0[t], 1e-5),
                "R0[{t}] = {}",
                ro.returns[t * 2]
            );
            assert!(close(ro.advantages[t * 2 + 1], a1[t], 1e-6), "A1[{t}]");
            assert!(close(ro.returns[t * 2 + 1], a1[t], 1e-6), "R1[{t}]");
        }
        // Batch normalization: mean 0, unbiased std 1; returns keep the raw advantages.
        ro.compute_returns(&[3.0, 1.0], 0.9, 0.5, AdvantageNorm::Batch);
        let m: f32 = ro.advantages.iter().sum::<f32>() / 8.0;
        let var: f32 = ro.advantages.iter().map(|a| (a - m) * (a - m)).sum::<f32>() / 7.0;
        assert!(
            m.abs() < 1e-6 && close(var, 1.0, 1e-5),
            "mean {m} var {var}"
        );
        assert!(close(ro.returns[0], 2.35, 1e-5));
    }

    #[test]
    fn kl_and_the_adaptive_learning_rate_follow_rsl_rl() {
        // KL(N(0,1) ‖ N(1,2²)) = ln 2 + (1 + 1)/(2·4) − ½ = 0.443147; rsl_rl adds 1e-5 inside the log.
        let kl = kl_diag_gaussian(&[0.0], &[1.0], &[1.0], &[2.0]);
        let expect = (2.0f64 + 1e-5).ln() + 0.25 - 0.5;
        assert!((kl as f64 - expect).abs() < 1e-6, "{kl} vs {expect}");
        let s = PpoConfig::default().schedule;
        assert!(close(adaptive_lr(3e-4, 0.03, &s), 2e-4, 1e-10)); // > 2·0.01 → /1.5
        assert!(close(adaptive_lr(3e-4, 0.001, &s), 4.5e-4, 1e-10)); // < 0.005 → ×1.5
        assert_eq!(adaptive_lr(3e-4, 0.01, &s), 3e-4); // inside the band
        assert_eq!(adaptive_lr(3e-4, 0.02, &s), 3e-4); // exactly 2·desired: not above
        assert_eq!(adaptive_lr(3e-4, 0.0, &s), 3e-4); // kl = 0 is not "> 0"
        assert_eq!(adaptive_lr(1.2e-5, 1.0, &s), 1e-5); // floor
        assert_eq!(adaptive_lr(8e-3, 1e-4, &s), 1e-2); // ceiling
        assert_eq!(adaptive_lr(3e-4, f32::NAN, &s), 3e-4);
        assert_eq!(adaptive_lr(3e-4, 1.0, &LrSchedule::Fixed), 3e-4);
        // A sequence: three large KLs then small ones.
        let mut lr = 3e-4f32;
        for _ in 0..3 {
            lr = adaptive_lr(lr, 0.05, &s);
        }
        assert!(close(lr, 3e-4 / 3.375, 1e-9), "{lr}");
    }

    struct Batch {
        b: usize,
        ao: Vec<f32>,
        co: Vec<f32>,
        actions: Vec<f32>,
        old_logp: Vec<f32>,
        old_mu: Vec<f32>,
        old_sigma: Vec<f32>,
        old_v: Vec<f32>,
        adv: Vec<f32>,
        ret: Vec<f32>,
        weights: Option<Vec<f32>>,
    }

    impl Batch {
        fn mb(&self) -> MiniBatch<'_> {
            MiniBatch {
                batch: self.b,
                actor_obs: &self.ao,
                critic_obs: &self.co,
                actions: &self.actions,
                old_log_probs: &self.old_logp,
                old_mu: &self.old_mu,
                old_sigma: &self.old_sigma,
                old_values: &self.old_v,
                advantages: &self.adv,
                returns: &self.ret,
                weights: self.weights.as_deref(),
            }
        }

        /// The rows `keep` as a batch of their own (no weights).
        fn rows(&self, keep: &[usize], ai: usize, ci: usize, act: usize) -> Batch {
            let pick = |v: &[f32], w: usize| keep.iter().flat_map(|&r| v[r * w..(r + 1) * w].to_vec()).collect::<Vec<f32>>();
            Batch {
                b: keep.len(),
                ao: pick(&self.ao, ai),
                co: pick(&self.co, ci),
                actions: pick(&self.actions, act),
                old_logp: pick(&self.old_logp, 1),
                old_mu: pick(&self.old_mu, act),
                old_sigma: self.old_sigma.clone(),
                old_v: pick(&self.old_v, 1),
                adv: pick(&self.adv, 1),
                ret: pick(&self.ret, 1),
                weights: None,
            }
        }
    }

    /// A batch whose ratios are exp(∓0.1), exp(∓0.35) (inside / outside [0.8, 1.2]) and whose
    /// value deltas are ±0.1, ±0.4 (inside / outside ±0.2), all far from the kinks.
    fn synthetic(ppo: &mut Ppo, b: usize, seed: u64) -> Batch {
        let mut rng = Rng::new(seed);
        let (ai, ci, act) = (ppo.ac.actor_in(), ppo.ac.critic_in(), ppo.ac.act_dim());
        let mut ao = vec![0.0; b * ai];
        let mut co = vec![0.0; b * ci];
        rng.fill_normal(&mut ao);
        rng.fill_normal(&mut co);
        let (mut actions, mut mu, mut logp, mut v) = (
            vec![0.0; b * act],
            vec![0.0; b * act],
            vec![0.0; b],
            vec![0.0; b],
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
        let offs = [-0.35f32, -0.1, 0.1, 0.35];
        let voffs = [-0.4f32, -0.1, 0.1, 0.4];
        let old_logp = (0..b).map(|i| logp[i] + offs[i % 4]).collect();
        let old_v = (0..b).map(|i| v[i] - voffs[(i / 4 + i) % 4]).collect();
        let mut adv = vec![0.0; b];
        let mut ret = vec![0.0; b];
        rng.fill_normal(&mut adv);
        rng.fill_normal(&mut ret);
        // old μ: perturbed so the KL is non-zero.
        let old_mu = mu.iter().map(|m| m + 0.05).collect();
        Batch {
            b,
            ao,
            co,
            actions,
            old_logp,
            old_mu,
            old_sigma: vec![0.9; act],
            old_v,
            adv,
            ret,
            weights: None,
        }
    }

    fn tiny_cfg() -> PpoConfig {
        PpoConfig {
            actor_hidden: vec![5],
            critic_hidden: vec![6],
            init_noise_std: 0.7,
            entropy_coef: 0.01,
            value_coef: 0.5,
            advantage_norm: AdvantageNorm::MiniBatch,
            ..PpoConfig::default()
        }
    }

    /// The tiny learner with a privileged encoder: actor input 3 (policy) + 4 (privileged),
    /// encoder 4 → [4] → 3, actor MLP 6 → [5] → 2.
    fn tiny_encoded() -> Ppo {
        let cfg = PpoConfig {
            priv_encoder: Some(EncoderConfig {
                hidden: vec![4],
                latent: 3,
            }),
            ..tiny_cfg()
        };
        Ppo::new_split(cfg, 7, 3, 7, 2, 11, 1).unwrap()
    }

    /// Central differences of the total loss against the analytic gradient of every parameter
    /// of every group; returns the number of parameters checked.
    fn check_loss_gradient(ppo: &mut Ppo) -> usize {
        check_loss_gradient_with(ppo, None)
    }

    fn check_loss_gradient_with(ppo: &mut Ppo, weights: Option<Vec<f32>>) -> usize {
        let mut batch = synthetic(ppo, 16, 5);
        batch.weights = weights;
        let parts = ppo.minibatch_loss(&batch.mb(), true);
        assert!(
            parts.clip_fraction > 0.2 && parts.clip_fraction < 0.8,
            "{parts:?}"
        );
        assert!(parts.kl > 0.0);
        let analytic: Vec<f32> = ppo
            .ac
            .groups()
            .iter()
            .flat_map(|g| g.grads.clone())
            .collect();
        let h = 1e-3f32;
        let mut worst = 0f64;
        let mut flat = 0;
        for gi in 0..ppo.ac.groups().len() {
            let n = ppo.ac.groups()[gi].len();
            for k in 0..n {
                let orig = ppo.ac.groups()[gi].values[k];
                ppo.ac.groups_mut()[gi].values[k] = orig + h;
                let lp = ppo.minibatch_loss(&batch.mb(), false).total;
                ppo.ac.groups_mut()[gi].values[k] = orig - h;
                let lm = ppo.minibatch_loss(&batch.mb(), false).total;
                ppo.ac.groups_mut()[gi].values[k] = orig;
                let fd = (lp - lm) / (2.0 * h as f64);
                let an = analytic[flat] as f64;
                let err = (fd - an).abs();
                assert!(
                    err <= 2e-3 + 2e-2 * an.abs(),
                    "group {gi} param {k}: fd {fd} analytic {an}"
                );
                worst = worst.max(err);
                flat += 1;
            }
        }
        assert!(worst < 2e-3, "{flat} params, worst {worst}");
        flat
    }

    /// Rows with weight 0 (`ignore_steps_upto`) are out of every loss term: the weighted batch
    /// gives the losses and the gradients of the batch of its kept rows alone; its gradient
    /// agrees with central differences.
    #[test]
    fn rows_left_out_by_their_episode_step_are_out_of_every_loss_term() {
        let cfg = PpoConfig { advantage_norm: AdvantageNorm::Batch, ..tiny_cfg() };
        let mut ppo = Ppo::new(cfg, 3, 4, 2, 11, 1).unwrap();
        let (ai, ci, act) = (ppo.ac.actor_in(), ppo.ac.critic_in(), ppo.ac.act_dim());
        let mut full = synthetic(&mut ppo, 16, 5);
        let w: Vec<f32> = (0..16).map(|i| if i % 3 == 0 { 0.0 } else { 1.0 }).collect();
        let keep: Vec<usize> = (0..16).filter(|&i| w[i] == 1.0).collect();
        full.weights = Some(w.clone());
        let sub = full.rows(&keep, ai, ci, act);
        let a = ppo.minibatch_loss(&full.mb(), true);
        let ga: Vec<f32> = ppo.ac.groups().iter().flat_map(|g| g.grads.clone()).collect();
        let b = ppo.minibatch_loss(&sub.mb(), true);
        let gb: Vec<f32> = ppo.ac.groups().iter().flat_map(|g| g.grads.clone()).collect();
        for (x, y, what) in [(a.surrogate, b.surrogate, "surrogate"), (a.value, b.value, "value"), (a.kl, b.kl, "kl"), (a.clip_fraction, b.clip_fraction, "clip"), (a.total, b.total, "total")] {
            assert!((x - y).abs() <= 1e-9 * (1.0 + y.abs()), "{what}: weighted {x} vs kept rows {y}");
        }
        let unweighted = { full.weights = None; ppo.minibatch_loss(&full.mb(), false) };
        assert!((unweighted.total - a.total).abs() > 1e-4, "the left-out rows change the loss when counted");
        for (x, y) in ga.iter().zip(&gb) {
            assert!((x - y).abs() <= 1e-6 * (1.0 + y.abs()), "{x} vs {y}");
        }
        assert!(check_loss_gradient_with(&mut ppo, Some(w)) > 60);
        // Nothing weighted: only the (state-independent) entropy term is left.
        full.weights = Some(vec![0.0; 16]);
        let z = ppo.minibatch_loss(&full.mb(), true);
        assert_eq!((z.surrogate, z.value, z.kl, z.clip_fraction), (0.0, 0.0, 0.0, 0.0));
        assert!((z.total + ppo.cfg.entropy_coef as f64 * z.entropy).abs() < 1e-12, "{z:?}");
    }

    /// Each row's episode step count follows the done flags across rollouts, and the weights
    /// leave out rows at step ≤ k.
    #[test]
    fn episode_step_counts_follow_resets_across_rollouts() {
        let mut ro = Rollout::new(3, 2, 1, 1, 1);
        let r = [0.0f32; 2];
        // env 0 ends at t = 1; env 1 never.
        ro.store_step(0, &r, &[0, 0], &[0, 0], 0.99);
        ro.store_step(1, &r, &[1, 0], &[0, 0], 0.99);
        ro.store_step(2, &r, &[0, 0], &[0, 0], 0.99);
        assert_eq!(ro.episode_steps, vec![0, 0, 1, 1, 0, 2]);
        // The next rollout carries on; a time-out resets too.
        ro.store_step(0, &r, &[0, 0], &[0, 1], 0.99);
        ro.store_step(1, &r, &[0, 0], &[0, 0], 0.99);
        assert_eq!(&ro.episode_steps[..4], &[1, 3, 2, 0]);
        let mut w = Vec::new();
        ro.loss_weights(Some(1), &mut w);
        assert_eq!(w, vec![0.0, 1.0, 1.0, 0.0, 0.0, 1.0]);
        ro.loss_weights(None, &mut w);
        assert!(w.iter().all(|&x| x == 1.0));
        assert_eq!(PpoConfig::default().ignore_steps_upto, Some(1));
    }

    #[test]
    fn loss_gradient_matches_finite_differences_incl_clipping() {
        let mut ppo = Ppo::new(tiny_cfg(), 3, 4, 2, 11, 1).unwrap();
        assert!(check_loss_gradient(&mut ppo) > 60);
    }

    /// The same check with the privileged encoder: the surrogate's gradient reaches the encoder
    /// through the actor's input (group 3), and every encoder parameter agrees with central
    /// differences.
    #[test]
    fn loss_gradient_matches_finite_differences_through_the_privileged_encoder() {
        let mut ppo = tiny_encoded();
        let groups = ppo.ac.groups().len();
        assert_eq!(groups, 4);
        let enc_len = ppo.ac.groups()[3].len();
        assert_eq!(enc_len, 4 * 4 + 4 + 3 * 4 + 3);
        let checked = check_loss_gradient(&mut ppo);
        assert_eq!(checked, ppo.ac.flat_params().len());
        assert!(ppo.ac.groups()[3].grads.iter().filter(|&&g| g != 0.0).count() > enc_len / 2);
    }

    /// Global gradient-norm clipping measures and scales the encoder's gradients with the
    /// others, and Adam steps its parameters.
    #[test]
    fn clipping_and_adam_cover_the_privileged_encoder() {
        let mut ppo = tiny_encoded();
        let total: usize = ppo.ac.groups().iter().map(|g| g.len()).sum();
        assert_eq!(ppo.adam.num_params(), total);
        let batch = synthetic(&mut ppo, 16, 3);
        ppo.minibatch_loss(&batch.mb(), true);
        let all = haic_nn::grad_norm(&ppo.ac.groups());
        let without = haic_nn::grad_norm(&ppo.ac.groups()[..3]);
        let enc = haic_nn::grad_norm(&ppo.ac.groups()[3..]);
        assert!(enc > 1e-4 && all > without * (1.0 + 1e-6), "{all} {without} {enc}");
        let before = ppo.ac.groups()[3].values.clone();
        ppo.cfg.max_grad_norm = 0.01 * all;
        let reported = ppo.step(0.01);
        assert!((reported - all).abs() <= 1e-5 * all, "{reported} vs {all}");
        let after_all = haic_nn::grad_norm(&ppo.ac.groups());
        let after_enc = haic_nn::grad_norm(&ppo.ac.groups()[3..]);
        assert!((after_all - 0.01 * all).abs() <= 1e-3 * all, "{after_all}");
        assert!((after_enc / enc - 0.01).abs() < 1e-4, "{after_enc} / {enc}");
        assert_ne!(ppo.ac.groups()[3].values, before, "Adam moved the encoder");
    }

    /// The latent of a batch is the encoder's output on the batch's privileged slice; a plain
    /// actor has none.
    #[test]
    fn priv_feature_is_the_encoder_output_of_the_privileged_slice() {
        let mut ppo = tiny_encoded();
        let mut x = vec![0f32; 5 * 7];
        Rng::new(9).fill_normal(&mut x);
        let lat = ppo.priv_feature(&x, 5).unwrap().to_vec();
        assert_eq!(lat.len(), 5 * 3);
        let enc = ppo.ac.actor.encoder.clone().unwrap();
        let mut tape = Tape::new(1);
        let q: Vec<f32> = x.chunks(7).flat_map(|r| r[3..].to_vec()).collect();
        assert_eq!(enc.mlp.forward(&mut tape, &q, 5), &lat[..]);
        let mut plain = Ppo::new(tiny_cfg(), 7, 7, 2, 1, 1).unwrap();
        assert!(plain.priv_feature(&x, 5).is_none());
    }

    #[test]
    fn clipped_terms_have_zero_gradient() {
        // Every sample outside the clip with the clipped term active ⇒ no actor gradient.
        let mut ppo = Ppo::new(tiny_cfg(), 3, 4, 2, 3, 1).unwrap();
        let mut batch = synthetic(&mut ppo, 8, 9);
        for i in 0..8 {
            // ratio = e^0.35 > 1.2 with A > 0: max(−A r, −A·1.2) = −A·1.2 (clipped, flat).
            batch.old_logp[i] = batch.old_logp[i] - [-0.35f32, -0.1, 0.1, 0.35][i % 4] - 0.35;
            batch.adv[i] = 1.0 + i as f32 * 0.1;
        }
        ppo.cfg.advantage_norm = AdvantageNorm::Off;
        ppo.cfg.entropy_coef = 0.0;
        let parts = ppo.minibatch_loss(&batch.mb(), true);
        assert_eq!(parts.clip_fraction, 1.0);
        assert!(ppo.ac.actor.mlp.params.grads.iter().all(|&g| g == 0.0));
        assert!(ppo.ac.dist.log_std.grads.iter().all(|&g| g == 0.0));
        let want: f64 = batch.adv.iter().map(|&a| -(a as f64) * 1.2).sum::<f64>() / 8.0;
        assert!(
            (parts.surrogate - want).abs() < 1e-5,
            "{} vs {want}",
            parts.surrogate
        );
    }

    #[test]
    fn one_update_lowers_the_surrogate_on_a_fixed_batch() {
        let cfg = PpoConfig {
            actor_hidden: vec![32, 32],
            critic_hidden: vec![32, 32],
            // The rows are not stored by `store_step` (no episode step counts): keep them all.
            ignore_steps_upto: None,
            ..PpoConfig::default()
        };
        let mut ppo = Ppo::new(cfg, 6, 7, 3, 1, 1).unwrap();
        let (t, n) = (8, 32);
        let mut ro = Rollout::new(t, n, 6, 7, 3);
        let mut rng = Rng::new(2);
        rng.fill_normal(&mut ro.actor_obs);
        rng.fill_normal(&mut ro.critic_obs);
        ro.sigma = ppo.ac.dist.std();
        {
            let Rollout {
                actor_obs,
                critic_obs,
                actions,
                mu,
                log_probs,
                values,
                ..
            } = &mut ro;
            ppo.act(
                actor_obs,
                critic_obs,
                t * n,
                &mut rng,
                actions,
                mu,
                log_probs,
                values,
            );
        }
        rng.fill_normal(&mut ro.rewards);
        ro.compute_returns(&vec![0.0; n], 0.99, 0.95, AdvantageNorm::Batch);
        let before = ppo.minibatch_loss(&ro.as_minibatch(), false);
        assert!(
            before.surrogate.abs() < 1e-5 && before.kl.abs() < 1e-4,
            "{before:?}"
        );
        let st = ppo.update(&ro, &mut rng).unwrap();
        assert_eq!(st.steps, 24);
        let after = ppo.minibatch_loss(&ro.as_minibatch(), false);
        assert!(
            after.surrogate < before.surrogate - 0.01,
            "{before:?} → {after:?}"
        );
        assert!(after.value < before.value, "{before:?} → {after:?}");
        assert!(after.kl > 0.0 && st.lr > 0.0);
    }

    #[test]
    fn a_shared_critic_input_gives_the_same_update_bit_for_bit() {
        let cfg = PpoConfig {
            actor_hidden: vec![16],
            critic_hidden: vec![16],
            ..PpoConfig::default()
        };
        let mut a = Ppo::new(cfg, 5, 5, 2, 4, 1).unwrap();
        let (t, n) = (4, 16);
        let mut ro = Rollout::new(t, n, 5, 5, 2);
        let mut rng = Rng::new(8);
        rng.fill_normal(&mut ro.actor_obs);
        ro.critic_obs = ro.actor_obs.clone();
        {
            let Rollout {
                actor_obs,
                critic_obs,
                actions,
                mu,
                log_probs,
                values,
                ..
            } = &mut ro;
            a.act(
                actor_obs,
                critic_obs,
                t * n,
                &mut rng,
                actions,
                mu,
                log_probs,
                values,
            );
        }
        rng.fill_normal(&mut ro.rewards);
        ro.compute_returns(&vec![0.5; n], 0.99, 0.95, AdvantageNorm::Batch);
        let mut b = a.clone();
        let mut shared = ro.clone();
        shared.set_shared_obs(true);
        assert!(shared.critic_obs.is_empty() && shared.critic_obs() == &ro.actor_obs[..]);
        a.update(&ro, &mut Rng::new(1)).unwrap();
        b.update(&shared, &mut Rng::new(1)).unwrap();
        assert!(a
            .ac
            .flat_params()
            .iter()
            .zip(b.ac.flat_params())
            .all(|(x, y)| x.to_bits() == y.to_bits()));
    }

    /// One rollout and one update of a learner built with `threads`: its parameters afterwards
    /// and the rollout's sampled actions, log-probabilities and values, as bits.
    fn rollout_and_update_bits(encoder: bool, threads: usize) -> (Vec<u32>, Adam) {
        let cfg = PpoConfig {
            actor_hidden: vec![24, 16],
            critic_hidden: vec![20],
            num_mini_batches: 2,
            ignore_steps_upto: None,
            priv_encoder: encoder.then(|| EncoderConfig { hidden: vec![8], latent: 4 }),
            ..PpoConfig::default()
        };
        let (ai, ci, act) = (9, 11, 3);
        let mut ppo = Ppo::new_split(cfg, ai, 5, ci, act, 3, threads).unwrap();
        // 2 × 256 rows: enough for a row split over two threads in the old scheme.
        let (t, n) = (4, 128);
        let mut ro = Rollout::new(t, n, ai, ci, act);
        let mut rng = Rng::new(5);
        rng.fill_normal(&mut ro.actor_obs);
        rng.fill_normal(&mut ro.critic_obs);
        ro.sigma = ppo.ac.dist.std();
        {
            let Rollout { actor_obs, critic_obs, actions, mu, log_probs, values, .. } = &mut ro;
            ppo.act(actor_obs, critic_obs, t * n, &mut rng, actions, mu, log_probs, values);
        }
        rng.fill_normal(&mut ro.rewards);
        ro.compute_returns(&vec![0.1; n], 0.99, 0.95, AdvantageNorm::Batch);
        let st = ppo.update(&ro, &mut Rng::new(6)).unwrap();
        assert_eq!(st.steps, 6);
        let mut bits: Vec<u32> = ppo.ac.flat_params().iter().map(|x| x.to_bits()).collect();
        for v in [&ro.actions, &ro.log_probs, &ro.values] {
            bits.extend(v.iter().map(|x| x.to_bits()));
        }
        (bits, ppo.adam)
    }

    #[test]
    fn actor_and_critic_side_by_side_give_the_bits_of_one_thread() {
        for encoder in [false, true] {
            let (one, adam_one) = rollout_and_update_bits(encoder, 1);
            let (two, adam_two) = rollout_and_update_bits(encoder, 2);
            assert_eq!(adam_one, adam_two, "encoder {encoder}: Adam's moments");
            assert_eq!(one.len(), two.len());
            let differ = one.iter().zip(&two).filter(|(a, b)| a != b).count();
            assert_eq!(differ, 0, "encoder {encoder}: {differ} of {} values differ", one.len());
        }
    }

    fn round_trip(mut ppo: Ppo) {
        let cfg = ppo.cfg.clone();
        let b = synthetic(&mut ppo, 8, 1);
        ppo.ac.actor_norm.update(&b.ao);
        ppo.minibatch_loss(&b.mb(), true);
        ppo.step(0.5);
        ppo.ac.zero_grad();
        let mut ck = Checkpoint::new();
        ppo.save(&mut ck).unwrap();
        let ck = Checkpoint::from_bytes(&ck.to_bytes()).unwrap();
        let back = Ppo::load(cfg.clone(), &ck, 1).unwrap();
        assert_eq!(back.ac, ppo.ac);
        assert_eq!(back.adam, ppo.adam);
        assert!(back.adam.lr < 3e-4);
        // The restored learner acts identically, bit for bit.
        let ao = synthetic(&mut ppo, 8, 2).ao;
        let mut back = back;
        let (mut m1, mut m2) = (vec![0f32; 8 * 2], vec![0f32; 8 * 2]);
        ppo.act_mean(&ao, 8, &mut m1);
        back.act_mean(&ao, 8, &mut m2);
        assert!(m1.iter().zip(&m2).all(|(x, y)| x.to_bits() == y.to_bits()));
    }

    #[test]
    fn checkpoint_round_trip_is_bit_exact() {
        round_trip(Ppo::new(tiny_cfg(), 3, 4, 2, 5, 1).unwrap());
        round_trip(tiny_encoded());
    }

    /// A checkpoint with an encoder loads only under a config with the same encoder, and one
    /// without only under a config without; the message names both.
    #[test]
    fn loading_refuses_an_encoder_mismatch() {
        let enc = tiny_encoded();
        let mut ck = Checkpoint::new();
        enc.save(&mut ck).unwrap();
        let e = Ppo::load(tiny_cfg(), &ck, 1).unwrap_err().to_string();
        assert!(e.contains("privileged encoder") && e.contains("latent: 3") && e.contains("None"), "{e}");
        let other = PpoConfig {
            priv_encoder: Some(EncoderConfig {
                hidden: vec![4],
                latent: 5,
            }),
            ..tiny_cfg()
        };
        assert!(Ppo::load(other, &ck, 1).is_err());
        let plain = Ppo::new(tiny_cfg(), 7, 7, 2, 1, 1).unwrap();
        let mut ck = Checkpoint::new();
        plain.save(&mut ck).unwrap();
        assert!(Ppo::load(enc.cfg.clone(), &ck, 1).is_err());
        assert!(Ppo::load(tiny_cfg(), &ck, 1).is_ok());
        // An encoder needs privileged features.
        let e = Ppo::new(enc.cfg.clone(), 7, 7, 2, 1, 1).unwrap_err().to_string();
        assert!(e.contains("priv_encoder"), "{e}");
    }

    /// A config written before the encoder existed (no `priv_encoder` key) parses to none.
    #[test]
    fn an_old_config_has_no_encoder() {
        let mut v = serde_json::to_value(PpoConfig::default()).unwrap();
        v.as_object_mut().unwrap().remove("priv_encoder");
        let c: PpoConfig = serde_json::from_value(v).unwrap();
        assert_eq!(c.priv_encoder, None);
        let c = PpoConfig {
            priv_encoder: Some(EncoderConfig::default()),
            ..PpoConfig::default()
        };
        let back: PpoConfig = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
        assert_eq!(back.priv_encoder.unwrap(), EncoderConfig { hidden: vec![256], latent: 256 });
    }

    #[test]
    fn randperm_is_a_permutation_and_concat_rows_interleaves() {
        let mut rng = Rng::new(3);
        let mut p = randperm(100, &mut rng);
        assert_ne!(p, (0..100).collect::<Vec<_>>());
        p.sort();
        assert_eq!(p, (0..100).collect::<Vec<_>>());
        let mut out = vec![0.0; 10];
        concat_rows(
            &[1.0, 2.0, 3.0, 4.0],
            2,
            &[9.0, 9.5, 9.9, 8.0, 8.5, 8.9],
            3,
            &mut out,
        );
        assert_eq!(out, vec![1.0, 2.0, 9.0, 9.5, 9.9, 3.0, 4.0, 8.0, 8.5, 8.9]);
    }
}
