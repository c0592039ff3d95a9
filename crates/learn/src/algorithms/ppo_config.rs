//! PPO hyper-parameters ([`PpoConfig`], [`Default`] = the HAIC paper's table) and the
//! learning-rate schedule ([`LrSchedule`], rsl_rl's adaptive-KL rule [`adaptive_lr`]).

use serde::{Deserialize, Serialize};

use crate::modules::{ActorCriticConfig, EncoderConfig, TeacherActorConfig};
use crate::storage::AdvantageNorm;
use crate::LearnError;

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

    /// The actor's sizes ([`crate::modules::TeacherActor::new`]): `actor_hidden`,
    /// `actor_output_gain`, `priv_encoder`.
    pub fn teacher_actor(&self) -> TeacherActorConfig {
        TeacherActorConfig {
            hidden: self.actor_hidden.clone(),
            output_gain: self.actor_output_gain,
            priv_encoder: self.priv_encoder.clone(),
        }
    }

    /// What [`crate::modules::ActorCritic::new_split`] builds: the actor
    /// ([`PpoConfig::teacher_actor`]), `critic_hidden`, `init_noise_std` and the normalizers
    /// (`normalize_obs`, `norm_eps`, `norm_until`).
    pub fn actor_critic(&self) -> ActorCriticConfig {
        ActorCriticConfig {
            actor: self.teacher_actor(),
            critic_hidden: self.critic_hidden.clone(),
            init_noise_std: self.init_noise_std,
            normalize_obs: self.normalize_obs,
            norm_eps: self.norm_eps,
            norm_until: self.norm_until,
        }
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
