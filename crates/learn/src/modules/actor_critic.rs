//! The teacher's actor-critic: the actor ([`TeacherActor`], action mean), the learnable
//! state-independent `log σ` `[act_dim]`, the critic (value `[rows, 1]`) and the running
//! normalizers of both inputs (rsl_rl's `modules/actor_critic.py` with
//! `EmpiricalNormalization`).

use haic_nn::{Activation, Checkpoint, Gaussian, Mlp, Params, Rng, RunningNorm};

use super::teacher_actor::{TeacherActor, TeacherActorConfig};
use crate::LearnError;

/// What [`ActorCritic::new_split`] builds (the fields of `PpoConfig` of the same names,
/// `PpoConfig::actor_critic`).
#[derive(Clone, Debug, PartialEq)]
pub struct ActorCriticConfig {
    /// The actor's sizes.
    pub actor: TeacherActorConfig,
    /// Critic hidden widths (paper: [512, 256, 128]), ELU.
    pub critic_hidden: Vec<usize>,
    /// Initial action noise σ (paper: 1.0).
    pub init_noise_std: f32,
    /// Running-mean observation normalization of actor and critic inputs.
    pub normalize_obs: bool,
    /// eps added to the running std (rsl_rl: 1e-2).
    pub norm_eps: f64,
    /// Freeze the normalizers after this many samples; `None` = never.
    pub norm_until: Option<u64>,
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
    /// Invalid sizes; `cfg.actor.priv_encoder` set (use [`ActorCritic::new_split`]).
    pub fn new(
        cfg: &ActorCriticConfig,
        actor_in: usize,
        critic_in: usize,
        act_dim: usize,
        rng: &mut Rng,
    ) -> Result<Self, LearnError> {
        Self::new_split(cfg, actor_in, actor_in, critic_in, act_dim, rng)
    }

    /// As [`ActorCritic::new`], for an actor input whose features from `priv_from` on are the
    /// `privileged` group (what the encoder of `cfg.actor.priv_encoder` reads): the actor (encoder
    /// first, then its MLP, see [`TeacherActor::new`]), then the critic.
    ///
    /// # Errors
    /// Invalid sizes; an encoder with no privileged features (`priv_from >= actor_in`).
    pub fn new_split(
        cfg: &ActorCriticConfig,
        actor_in: usize,
        priv_from: usize,
        critic_in: usize,
        act_dim: usize,
        rng: &mut Rng,
    ) -> Result<Self, LearnError> {
        let sizes = |i: usize, h: &[usize], o: usize| [&[i][..], h, &[o][..]].concat();
        let actor = TeacherActor::new(&cfg.actor, actor_in, priv_from, act_dim, rng)?;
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
        let mut g = vec![
            &self.actor.mlp.params,
            &self.dist.log_std,
            &self.critic.params,
        ];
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
