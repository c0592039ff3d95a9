//! Proximal Policy Optimization as rsl_rl implements it (`algorithms/ppo.py`,
//! `storage/rollout_storage.py`, v2.3–v5), with the HAIC paper's hyper-parameters
//! (Table "Hyperparameters related to PPO and Network Architecture").
//!
//! Everything here is independent of the environment: a [`Rollout`] is filled by the caller
//! (see [`crate::runners::teacher`]) with *normalized* observations, actions, log-probabilities, values,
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
//! * **GAE** ([`crate::storage::compute_gae`]): `δ_t = r_t + (1−d_t) γ V_{t+1} − V_t`,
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

use haic_nn::{clip_grad_norm, kl_diag_gaussian, Adam, Checkpoint, Gaussian, Mlp, Rng, Tape};

use super::ppo_config::{adaptive_lr, PpoConfig};
use crate::modules::{ActorCritic, ActorTape, TeacherActor};
use crate::storage::{normalize_advantages, randperm, AdvantageNorm, MiniBatch, Rollout};
use crate::LearnError;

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
fn side_by_side<A, C: Send>(
    split: bool,
    actor: impl FnOnce() -> A,
    critic: impl FnOnce() -> C + Send,
) -> (A, C) {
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
        kl += w(r)
            * kl_diag_gaussian(&mb.old_mu[row.clone()], mb.old_sigma, &mean[row], &sigma) as f64;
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
    ActorLoss {
        surrogate: surr,
        entropy,
        kl,
        clip_fraction: clipped * inv_b,
    }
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
        let (v, r, vo) = (
            value[i] as f64,
            mb.returns[i] as f64,
            mb.old_values[i] as f64,
        );
        let l1 = (v - r) * (v - r);
        let g1 = 2.0 * (v - r);
        let (l, g) = if cfg.clipped_value_loss {
            let d = v - vo;
            let e = eps as f64;
            let vc = vo + d.clamp(-e, e);
            let l2 = (vc - r) * (vc - r);
            let g2 = if (-e..=e).contains(&d) {
                2.0 * (vc - r)
            } else {
                0.0
            };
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
        let ac = ActorCritic::new_split(
            &cfg.actor_critic(),
            actor_in,
            priv_from,
            critic_in,
            act_dim,
            &mut rng,
        )?;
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
        let (ta, tc) = if split_networks {
            (threads.div_ceil(2), threads / 2)
        } else {
            (1, 1)
        };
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
        let ActorCritic {
            actor,
            critic,
            dist,
            ..
        } = &self.ac;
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
        self.ac
            .actor
            .priv_feature(&mut self.act_tape_a, actor_obs, n)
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
        let ActorCritic {
            actor,
            critic,
            dist,
            ..
        } = &mut self.ac;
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
mod tests;
