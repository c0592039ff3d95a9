//! Unit tests of [`super`]: GAE, the losses and their gradients, the update, checkpoints.

use super::*;
use crate::modules::EncoderConfig;
use crate::LrSchedule;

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
        let pick = |v: &[f32], w: usize| {
            keep.iter()
                .flat_map(|&r| v[r * w..(r + 1) * w].to_vec())
                .collect::<Vec<f32>>()
        };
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
    let cfg = PpoConfig {
        advantage_norm: AdvantageNorm::Batch,
        ..tiny_cfg()
    };
    let mut ppo = Ppo::new(cfg, 3, 4, 2, 11, 1).unwrap();
    let (ai, ci, act) = (ppo.ac.actor_in(), ppo.ac.critic_in(), ppo.ac.act_dim());
    let mut full = synthetic(&mut ppo, 16, 5);
    let w: Vec<f32> = (0..16)
        .map(|i| if i % 3 == 0 { 0.0 } else { 1.0 })
        .collect();
    let keep: Vec<usize> = (0..16).filter(|&i| w[i] == 1.0).collect();
    full.weights = Some(w.clone());
    let sub = full.rows(&keep, ai, ci, act);
    let a = ppo.minibatch_loss(&full.mb(), true);
    let ga: Vec<f32> = ppo
        .ac
        .groups()
        .iter()
        .flat_map(|g| g.grads.clone())
        .collect();
    let b = ppo.minibatch_loss(&sub.mb(), true);
    let gb: Vec<f32> = ppo
        .ac
        .groups()
        .iter()
        .flat_map(|g| g.grads.clone())
        .collect();
    for (x, y, what) in [
        (a.surrogate, b.surrogate, "surrogate"),
        (a.value, b.value, "value"),
        (a.kl, b.kl, "kl"),
        (a.clip_fraction, b.clip_fraction, "clip"),
        (a.total, b.total, "total"),
    ] {
        assert!(
            (x - y).abs() <= 1e-9 * (1.0 + y.abs()),
            "{what}: weighted {x} vs kept rows {y}"
        );
    }
    let unweighted = {
        full.weights = None;
        ppo.minibatch_loss(&full.mb(), false)
    };
    assert!(
        (unweighted.total - a.total).abs() > 1e-4,
        "the left-out rows change the loss when counted"
    );
    for (x, y) in ga.iter().zip(&gb) {
        assert!((x - y).abs() <= 1e-6 * (1.0 + y.abs()), "{x} vs {y}");
    }
    assert!(check_loss_gradient_with(&mut ppo, Some(w)) > 60);
    // Nothing weighted: only the (state-independent) entropy term is left.
    full.weights = Some(vec![0.0; 16]);
    let z = ppo.minibatch_loss(&full.mb(), true);
    assert_eq!(
        (z.surrogate, z.value, z.kl, z.clip_fraction),
        (0.0, 0.0, 0.0, 0.0)
    );
    assert!(
        (z.total + ppo.cfg.entropy_coef as f64 * z.entropy).abs() < 1e-12,
        "{z:?}"
    );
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
    assert!(
        ppo.ac.groups()[3]
            .grads
            .iter()
            .filter(|&&g| g != 0.0)
            .count()
            > enc_len / 2
    );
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
    assert!(
        enc > 1e-4 && all > without * (1.0 + 1e-6),
        "{all} {without} {enc}"
    );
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
        priv_encoder: encoder.then(|| EncoderConfig {
            hidden: vec![8],
            latent: 4,
        }),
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
        assert_eq!(
            differ,
            0,
            "encoder {encoder}: {differ} of {} values differ",
            one.len()
        );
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
    assert!(
        e.contains("privileged encoder") && e.contains("latent: 3") && e.contains("None"),
        "{e}"
    );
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
    let e = Ppo::new(enc.cfg.clone(), 7, 7, 2, 1, 1)
        .unwrap_err()
        .to_string();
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
    assert_eq!(
        back.priv_encoder.unwrap(),
        EncoderConfig {
            hidden: vec![256],
            latent: 256
        }
    );
}

#[test]
fn randperm_is_a_permutation() {
    let mut rng = Rng::new(3);
    let mut p = randperm(100, &mut rng);
    assert_ne!(p, (0..100).collect::<Vec<_>>());
    p.sort();
    assert_eq!(p, (0..100).collect::<Vec<_>>());
}
