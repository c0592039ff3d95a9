//! The teacher's actor: the action MLP, optionally behind the authors' privileged encoder.
//!
//! Without an encoder the actor is one MLP over its whole (normalized) input, `policy ++
//! privileged` for the teacher. With one (the authors' `encoder_priv`, `ppo_haic.py`):
//!
//! ```text
//! x [n, P + Q] (normalized policy ++ privileged)
//!   ├─ x[:, ..P] ────────────────────────────────────────────┐
//!   └─ x[:, P..] → encoder: Q → hidden (ELU) … → latent (linear) = priv_feature [n, L]
//!                                                             ↓
//!        actor MLP: (P + L) → [512, 256, 256] (ELU) → 23 (linear) = action mean [n, 23]
//! ```
//!
//! `P` is the split (the `policy` group's width), `Q` the `privileged` group's (which already
//! holds every object's state in the robot root frame), `L` the latent (authors: 256). PPO's
//! surrogate trains the encoder through the actor: the action MLP's input gradient on its
//! latent columns (`haic_nn::Mlp::backward_input_cols`) is the encoder's output gradient. The
//! student's privilege adapter (next issue) regresses `priv_feature`
//! ([`TeacherActor::priv_feature`]).
//!
//! Checkpoint tensors (prefix `p`, `ac` in a training checkpoint): `{p}.actor.*` the action
//! MLP, and with an encoder `{p}.priv_encoder.*` (its MLP) and `{p}.priv_encoder.split` (u64
//! `[1]`, `P`). A checkpoint without `{p}.priv_encoder.sizes` is a plain actor, so checkpoints
//! written before the encoder existed load unchanged.

use haic_nn::{Activation, Checkpoint, Mlp, NnError, Params, Rng, Tape};
use serde::{Deserialize, Serialize};

use crate::LearnError;

/// Sizes of the privileged encoder. [`Default`] = the authors' `encoder_priv`
/// (`ppo_haic.py`): one hidden layer of 256 (ELU) and a linear 256-wide `priv_feature`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EncoderConfig {
    /// Hidden widths, features, ELU (authors: [256]).
    pub hidden: Vec<usize>,
    /// Width of the linear output `priv_feature`, features (authors: 256).
    pub latent: usize,
}

/// The actor's sizes ([`TeacherActor::new`]; `PpoConfig::teacher_actor` gives them from
/// `actor_hidden`, `actor_output_gain` and `priv_encoder`).
#[derive(Clone, Debug, PartialEq)]
pub struct TeacherActorConfig {
    /// Action-MLP hidden widths (paper: [512, 256, 256]), ELU.
    pub hidden: Vec<usize>,
    /// Factor on the action MLP's output-layer weights and bias after init (1 = PyTorch's
    /// default; a residual teacher uses 0.01).
    pub output_gain: f32,
    /// The privileged encoder, if any.
    pub priv_encoder: Option<EncoderConfig>,
}

impl Default for EncoderConfig {
    fn default() -> Self {
        EncoderConfig {
            hidden: vec![256],
            latent: 256,
        }
    }
}

/// The encoder of the privileged slice `x[:, split..]` of the actor input.
#[derive(Clone, Debug, PartialEq)]
pub struct PrivEncoder {
    /// Input features that bypass the encoder (the `policy` group's width `P`).
    pub split: usize,
    /// `Q → hidden (ELU) → latent` (linear).
    pub mlp: Mlp,
}

/// The actor: action MLP with an optional [`PrivEncoder`] in front (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct TeacherActor {
    /// The action MLP: `in → actor_hidden (ELU) → act_dim` (linear), `in` = the actor input
    /// without an encoder, `split + latent` with one.
    pub mlp: Mlp,
    /// The privileged encoder, if configured.
    pub encoder: Option<PrivEncoder>,
}

/// Forward/backward workspace of a [`TeacherActor`]: the tapes of both MLPs and the
/// encoder's input, the action MLP's input and the latent's gradient (all `[batch, ·]`).
#[derive(Clone, Debug, Default)]
pub struct ActorTape {
    mlp: Tape,
    enc: Tape,
    enc_in: Vec<f32>,
    mlp_in: Vec<f32>,
    d_latent: Vec<f32>,
    encoded: bool,
}

impl ActorTape {
    /// Tapes that split large batches over `threads` threads (see `haic_nn::Tape::new`).
    pub fn new(threads: usize) -> Self {
        ActorTape {
            mlp: Tape::new(threads),
            enc: Tape::new(threads),
            ..Default::default()
        }
    }

    /// `priv_feature` `[batch, latent]` of the last [`TeacherActor::forward`] (empty without
    /// an encoder or before any forward).
    pub fn priv_feature(&self) -> &[f32] {
        if self.encoded {
            self.enc.output()
        } else {
            &[]
        }
    }
}

impl TeacherActor {
    /// A fresh actor for `actor_in` input features of which those from `split` on are the
    /// privileged group, and `act_dim` actions. The encoder (when `cfg.priv_encoder` is set)
    /// is drawn from `rng` first, then the action MLP (PyTorch-default init); the output
    /// layer's weights and bias are then scaled by `cfg.output_gain`. Without an encoder
    /// nothing else is drawn, so a plain actor has the same bits as before encoders existed.
    ///
    /// # Errors
    /// [`LearnError::Config`] if an encoder is configured but `split` leaves no privileged
    /// features; invalid sizes.
    pub fn new(
        cfg: &TeacherActorConfig,
        actor_in: usize,
        split: usize,
        act_dim: usize,
        rng: &mut Rng,
    ) -> Result<Self, LearnError> {
        let sizes = |i: usize, h: &[usize], o: usize| [&[i][..], h, &[o][..]].concat();
        let encoder = match &cfg.priv_encoder {
            None => None,
            Some(e) => {
                if split >= actor_in {
                    return Err(LearnError::Config(format!(
                        "ppo.priv_encoder needs privileged features in the actor input: it has {actor_in}, \
                         of which the first {split} bypass the encoder"
                    )));
                }
                let mlp = Mlp::new(
                    &sizes(actor_in - split, &e.hidden, e.latent),
                    Activation::Elu,
                    Activation::Identity,
                    rng,
                )?;
                Some(PrivEncoder { split, mlp })
            }
        };
        let mlp_in = encoder
            .as_ref()
            .map_or(actor_in, |e| e.split + e.mlp.out_dim());
        let mut mlp = Mlp::new(
            &sizes(mlp_in, &cfg.hidden, act_dim),
            Activation::Elu,
            Activation::Identity,
            rng,
        )?;
        if cfg.output_gain != 1.0 {
            let last = *mlp.layers().last().expect("an MLP has layers");
            for v in &mut mlp.params.values[last.offset..last.offset + last.num_params()] {
                *v *= cfg.output_gain;
            }
        }
        Ok(TeacherActor { mlp, encoder })
    }

    /// Input features (`split + Q` with an encoder).
    pub fn in_dim(&self) -> usize {
        self.encoder
            .as_ref()
            .map_or(self.mlp.in_dim(), |e| e.split + e.mlp.in_dim())
    }

    /// Output features (actions).
    pub fn out_dim(&self) -> usize {
        self.mlp.out_dim()
    }

    /// Width of `priv_feature`, `None` without an encoder.
    pub fn latent_dim(&self) -> Option<usize> {
        self.encoder.as_ref().map(|e| e.mlp.out_dim())
    }

    /// The encoder's sizes `[Q, hidden…, latent]`, `None` without one.
    pub fn encoder_sizes(&self) -> Option<Vec<usize>> {
        self.encoder.as_ref().map(|e| e.mlp.sizes())
    }

    /// Hidden widths of the action MLP.
    pub fn hidden(&self) -> Vec<usize> {
        let s = self.mlp.sizes();
        s[1..s.len() - 1].to_vec()
    }

    /// The encoder's settings, `None` without one.
    pub fn encoder_config(&self) -> Option<EncoderConfig> {
        self.encoder.as_ref().map(|e| {
            let s = e.mlp.sizes();
            EncoderConfig {
                hidden: s[1..s.len() - 1].to_vec(),
                latent: e.mlp.out_dim(),
            }
        })
    }

    /// The trainable groups: the action MLP, then the encoder if any.
    pub fn params(&self) -> Vec<&Params> {
        let mut v = vec![&self.mlp.params];
        if let Some(e) = &self.encoder {
            v.push(&e.mlp.params);
        }
        v
    }

    /// Encodes the privileged slice of `x` `[batch, in]` into `tape`; returns nothing (the
    /// latent is `tape.enc.output()`).
    fn encode(e: &PrivEncoder, tape: &mut ActorTape, x: &[f32], batch: usize) {
        let (d, q) = (e.split + e.mlp.in_dim(), e.mlp.in_dim());
        tape.enc_in.clear();
        tape.enc_in.reserve(batch * q);
        for row in x.chunks_exact(d) {
            tape.enc_in.extend_from_slice(&row[e.split..]);
        }
        e.mlp.forward(&mut tape.enc, &tape.enc_in, batch);
    }

    /// The action mean `[batch, out]` of normalized inputs `x` `[batch, in]`; keeps what
    /// [`TeacherActor::backward`] needs in `tape` (and `priv_feature` in
    /// [`ActorTape::priv_feature`]).
    ///
    /// # Panics
    /// If `x.len() != batch * in`.
    pub fn forward<'t>(&self, tape: &'t mut ActorTape, x: &[f32], batch: usize) -> &'t [f32] {
        assert_eq!(
            x.len(),
            batch * self.in_dim(),
            "TeacherActor::forward: x must be [batch={batch}, in={}]",
            self.in_dim()
        );
        tape.encoded = self.encoder.is_some();
        let Some(e) = &self.encoder else {
            return self.mlp.forward(&mut tape.mlp, x, batch);
        };
        Self::encode(e, tape, x, batch);
        let (p, l, d) = (e.split, e.mlp.out_dim(), self.in_dim());
        tape.mlp_in.resize(batch * (p + l), 0.0);
        let latent = tape.enc.output();
        for (r, row) in tape.mlp_in.chunks_exact_mut(p + l).enumerate() {
            row[..p].copy_from_slice(&x[r * d..r * d + p]);
            row[p..].copy_from_slice(&latent[r * l..(r + 1) * l]);
        }
        self.mlp.forward(&mut tape.mlp, &tape.mlp_in, batch)
    }

    /// `priv_feature` `[batch, latent]` of normalized inputs `x` `[batch, in]` (the encoder
    /// alone); `None` without an encoder.
    ///
    /// # Panics
    /// If `x.len() != batch * in`.
    pub fn priv_feature<'t>(
        &self,
        tape: &'t mut ActorTape,
        x: &[f32],
        batch: usize,
    ) -> Option<&'t [f32]> {
        assert_eq!(
            x.len(),
            batch * self.in_dim(),
            "TeacherActor::priv_feature: x must be [batch={batch}, in={}]",
            self.in_dim()
        );
        let e = self.encoder.as_ref()?;
        Self::encode(e, tape, x, batch);
        tape.encoded = false; // the action MLP has not seen this batch
        Some(tape.enc.output())
    }

    /// Back-propagates `dmean` `[batch, out]` = dL/d(action mean) of the batch last run through
    /// `tape` by [`TeacherActor::forward`]: parameter gradients are **added** to the action MLP
    /// and, through the latent columns of its input gradient, to the encoder.
    ///
    /// # Panics
    /// If `tape` holds no forward pass of this actor.
    pub fn backward(&mut self, tape: &mut ActorTape, dmean: &[f32]) {
        let Some(e) = &mut self.encoder else {
            self.mlp.backward(&mut tape.mlp, dmean, None);
            return;
        };
        assert!(
            tape.encoded,
            "TeacherActor::backward: the tape holds no forward pass of the encoded actor"
        );
        let (p, l) = (e.split, e.mlp.out_dim());
        let batch = tape.mlp.batch();
        tape.d_latent.resize(batch * l, 0.0);
        self.mlp
            .backward_input_cols(&mut tape.mlp, dmean, p..p + l, &mut tape.d_latent);
        e.mlp.backward(&mut tape.enc, &tape.d_latent, None);
    }

    /// Writes `{p}.actor.*` and, with an encoder, `{p}.priv_encoder.*` and
    /// `{p}.priv_encoder.split` (u64 `[1]`).
    ///
    /// # Errors
    /// Duplicate tensor names.
    pub fn save(&self, ckpt: &mut Checkpoint, p: &str) -> Result<(), LearnError> {
        self.mlp.save(ckpt, &format!("{p}.actor"))?;
        if let Some(e) = &self.encoder {
            e.mlp.save(ckpt, &format!("{p}.priv_encoder"))?;
            ckpt.put_u64(&format!("{p}.priv_encoder.split"), &[1], &[e.split as u64])?;
        }
        Ok(())
    }

    /// Rebuilds an actor saved by [`TeacherActor::save`]; a checkpoint without
    /// `{p}.priv_encoder.sizes` gives a plain actor.
    ///
    /// # Errors
    /// Missing tensors; an encoder whose split and latent do not add up to the action MLP's
    /// input.
    pub fn from_checkpoint(ckpt: &Checkpoint, p: &str) -> Result<Self, LearnError> {
        let mlp = Mlp::from_checkpoint(ckpt, &format!("{p}.actor"))?;
        let ep = format!("{p}.priv_encoder");
        if ckpt.get(&format!("{ep}.sizes")).is_none() {
            return Ok(TeacherActor { mlp, encoder: None });
        }
        let enc = Mlp::from_checkpoint(ckpt, &ep)?;
        let split = ckpt.get_u64(&format!("{ep}.split"), &[1])?[0] as usize;
        if split + enc.out_dim() != mlp.in_dim() {
            return Err(NnError::Malformed(format!(
                "`{ep}`: {split} bypassing features + a {}-wide latent do not make the {} inputs of `{p}.actor`",
                enc.out_dim(),
                mlp.in_dim()
            ))
            .into());
        }
        Ok(TeacherActor {
            mlp,
            encoder: Some(PrivEncoder { split, mlp: enc }),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> TeacherActorConfig {
        TeacherActorConfig {
            hidden: vec![6, 5],
            output_gain: 1.0,
            priv_encoder: Some(EncoderConfig {
                hidden: vec![4],
                latent: 3,
            }),
        }
    }

    /// `PpoConfig::default()`'s actor: [512, 256, 256], no encoder.
    fn plain_cfg() -> TeacherActorConfig {
        TeacherActorConfig {
            hidden: vec![512, 256, 256],
            output_gain: 1.0,
            priv_encoder: None,
        }
    }

    /// The encoded actor's mean is the action MLP of `policy ++ encoder(privileged)`, computed
    /// here by hand from the two MLPs; the latent is the encoder's output.
    #[test]
    fn forward_is_the_mlp_of_policy_and_the_encoded_privileged_slice() {
        let (p, q, n) = (3, 5, 4);
        let a = TeacherActor::new(&cfg(), p + q, p, 2, &mut Rng::new(1)).unwrap();
        assert_eq!((a.in_dim(), a.out_dim(), a.latent_dim()), (8, 2, Some(3)));
        assert_eq!(a.mlp.sizes(), [6, 6, 5, 2]);
        assert_eq!(a.encoder_sizes(), Some(vec![5, 4, 3]));
        let mut x = vec![0f32; n * (p + q)];
        Rng::new(2).fill_normal(&mut x);
        let mut tape = ActorTape::new(1);
        let mean = a.forward(&mut tape, &x, n).to_vec();
        let lat_after_forward = tape.priv_feature().to_vec();
        let e = a.encoder.as_ref().unwrap();
        let mut t = Tape::new(1);
        for r in 0..n {
            let row = &x[r * 8..(r + 1) * 8];
            let lat = e.mlp.forward(&mut t, &row[3..], 1).to_vec();
            let head: Vec<f32> = row[..3].iter().chain(&lat).copied().collect();
            let want = a.mlp.forward(&mut t, &head, 1).to_vec();
            for k in 0..2 {
                assert!((mean[r * 2 + k] - want[k]).abs() < 1e-6);
            }
            for k in 0..3 {
                assert!((lat_after_forward[r * 3 + k] - lat[k]).abs() < 1e-6);
            }
        }
        let lat = a.priv_feature(&mut tape, &x, n).unwrap().to_vec();
        assert_eq!(lat, lat_after_forward);
        // A plain actor has no latent.
        let plain = TeacherActor::new(&plain_cfg(), 8, 3, 2, &mut Rng::new(1)).unwrap();
        assert!(plain.priv_feature(&mut tape, &x, n).is_none() && plain.encoder.is_none());
        assert!(TeacherActor::new(&cfg(), 8, 8, 2, &mut Rng::new(1))
            .unwrap_err()
            .to_string()
            .contains("priv_encoder"));
    }

    /// L = Σ c ⊙ mean: the analytic gradients of both MLPs against central differences.
    #[test]
    fn backward_matches_finite_differences_through_the_encoder() {
        let (p, q, n) = (3, 5, 6);
        let mut a = TeacherActor::new(&cfg(), p + q, p, 2, &mut Rng::new(3)).unwrap();
        let mut rng = Rng::new(4);
        let mut x = vec![0f32; n * (p + q)];
        rng.fill_uniform(&mut x, -2.0, 2.0);
        let mut c = vec![0f32; n * 2];
        rng.fill_uniform(&mut c, -1.0, 1.0);
        let mut tape = ActorTape::new(1);
        let loss = |a: &TeacherActor, tape: &mut ActorTape| -> f64 {
            a.forward(tape, &x, n)
                .iter()
                .zip(&c)
                .map(|(&m, &c)| m as f64 * c as f64)
                .sum()
        };
        loss(&a, &mut tape);
        a.backward(&mut tape, &c);
        let g_mlp = a.mlp.params.grads.clone();
        let g_enc = a.encoder.as_ref().unwrap().mlp.params.grads.clone();
        assert!(
            g_enc.iter().any(|&g| g != 0.0),
            "the encoder receives a gradient"
        );
        fn param(a: &mut TeacherActor, which: usize, k: usize) -> &mut f32 {
            if which == 0 {
                &mut a.mlp.params.values[k]
            } else {
                &mut a.encoder.as_mut().unwrap().mlp.params.values[k]
            }
        }
        let h = 1e-3f32;
        let mut checked = 0;
        for (which, an_all) in [&g_mlp, &g_enc].into_iter().enumerate() {
            for (k, &an) in an_all.iter().enumerate() {
                let orig = *param(&mut a, which, k);
                *param(&mut a, which, k) = orig + h;
                let lp = loss(&a, &mut tape);
                *param(&mut a, which, k) = orig - h;
                let lm = loss(&a, &mut tape);
                *param(&mut a, which, k) = orig;
                let (fd, an) = ((lp - lm) / (2.0 * h as f64), an as f64);
                assert!(
                    (fd - an).abs() <= 1e-3 + 1e-2 * an.abs(),
                    "{} param {k}: fd {fd} analytic {an}",
                    ["actor", "encoder"][which]
                );
                checked += 1;
            }
        }
        assert_eq!(checked, g_mlp.len() + g_enc.len());
    }

    #[test]
    fn checkpoint_round_trip_and_old_checkpoints() {
        let a = TeacherActor::new(&cfg(), 8, 3, 2, &mut Rng::new(5)).unwrap();
        let mut ck = Checkpoint::new();
        a.save(&mut ck, "ac").unwrap();
        let ck = Checkpoint::from_bytes(&ck.to_bytes()).unwrap();
        assert_eq!(TeacherActor::from_checkpoint(&ck, "ac").unwrap(), a);
        // A checkpoint of the action MLP alone (as written before encoders existed) is plain.
        let mut old = Checkpoint::new();
        a.mlp.save(&mut old, "ac.actor").unwrap();
        let back = TeacherActor::from_checkpoint(&old, "ac").unwrap();
        assert!(back.encoder.is_none() && back.mlp == a.mlp);
        // A split that does not fit the action MLP is refused.
        let mut bad = Checkpoint::new();
        a.mlp.save(&mut bad, "ac.actor").unwrap();
        a.encoder
            .as_ref()
            .unwrap()
            .mlp
            .save(&mut bad, "ac.priv_encoder")
            .unwrap();
        bad.put_u64("ac.priv_encoder.split", &[1], &[4]).unwrap();
        let e = TeacherActor::from_checkpoint(&bad, "ac")
            .unwrap_err()
            .to_string();
        assert!(e.contains("priv_encoder") && e.contains("latent"), "{e}");
    }
}
