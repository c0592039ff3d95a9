//! The student's actor (the authors' `actor_adapt`, `ppo_haic.py`).
//!
//! ```text
//! x [n, P + L] = normalized policy [n, P] ++ latent [n, L]
//!        actor MLP: (P + L) → hidden (ELU) → 23 (linear) = action mean [n, 23]
//! ```
//!
//! The same sizes as the teacher's action MLP (authors: [512, 256, 256]) and **no residual**:
//! the mean is the whole action (the teacher's is reference + network). The latent is the
//! teacher's `priv_feature` while distilling in stage 1 (`distill_with_priv_pred=False` in the
//! authors' code) and the world model's `ẑ` (EMA privilege adapter) when the student acts.
//! Its state-independent `log σ` `[23]` is a separate [`Gaussian`]: copied from the teacher
//! under the MSE distillation (as the authors do at save), trained under the KL option.
//!
//! Checkpoint tensors (prefix `p`, `student` in a training checkpoint): `{p}.actor.*` (the
//! MLP), `{p}.log_std` (f32 `[23]`) and `{p}.dims` (u64 `[2]`: `P`, `L`).

use haic_nn::{Activation, Checkpoint, Gaussian, Mlp, Rng, Tape};

use crate::LearnError;

/// The student's actor: an MLP over `policy ++ latent` and a Gaussian head.
#[derive(Clone, Debug, PartialEq)]
pub struct StudentActor {
    /// `(P + L) → hidden (ELU) → act` (linear).
    pub mlp: Mlp,
    /// `log σ` `[act]`.
    pub dist: Gaussian,
    policy_dim: usize,
    latent_dim: usize,
}

impl StudentActor {
    /// A fresh actor for `policy_dim` policy features, a `latent_dim`-wide latent, `hidden`
    /// widths and `act_dim` actions, PyTorch-default init drawn from `rng`, `σ = init_std`.
    ///
    /// # Errors
    /// [`LearnError::Config`] on zero widths.
    pub fn new(
        policy_dim: usize,
        latent_dim: usize,
        hidden: &[usize],
        act_dim: usize,
        init_std: f32,
        rng: &mut Rng,
    ) -> Result<Self, LearnError> {
        if policy_dim == 0
            || latent_dim == 0
            || act_dim == 0
            || hidden.is_empty()
            || hidden.contains(&0)
        {
            return Err(LearnError::Config(format!(
                "student actor: policy {policy_dim}, latent {latent_dim}, hidden {hidden:?}, actions {act_dim} must be positive"
            )));
        }
        if !(init_std.is_finite() && init_std > 0.0) {
            return Err(LearnError::Config(format!(
                "student actor: σ {init_std} must be > 0"
            )));
        }
        let sizes = [&[policy_dim + latent_dim][..], hidden, &[act_dim][..]].concat();
        let mlp = Mlp::new(&sizes, Activation::Elu, Activation::Identity, rng)?;
        Ok(StudentActor {
            mlp,
            dist: Gaussian::new(act_dim, init_std),
            policy_dim,
            latent_dim,
        })
    }

    /// Policy features `P`.
    pub fn policy_dim(&self) -> usize {
        self.policy_dim
    }

    /// Latent width `L`.
    pub fn latent_dim(&self) -> usize {
        self.latent_dim
    }

    /// Input width `P + L`.
    pub fn in_dim(&self) -> usize {
        self.policy_dim + self.latent_dim
    }

    /// Actions.
    pub fn act_dim(&self) -> usize {
        self.mlp.out_dim()
    }

    /// Hidden widths.
    pub fn hidden(&self) -> Vec<usize> {
        let s = self.mlp.sizes();
        s[1..s.len() - 1].to_vec()
    }

    /// Writes `out` `[rows, P + L]` = `policy` `[rows, P]` ++ `latent` `[rows, L]` per row.
    ///
    /// # Panics
    /// On lengths that are not `rows` rows of these widths.
    pub fn assemble_input(&self, policy: &[f32], latent: &[f32], rows: usize, out: &mut [f32]) {
        let (p, l) = (self.policy_dim, self.latent_dim);
        assert!(
            policy.len() == rows * p && latent.len() == rows * l && out.len() == rows * (p + l),
            "StudentActor::assemble_input: lengths {} / {} / {} for {rows} rows of {p} + {l}",
            policy.len(),
            latent.len(),
            out.len()
        );
        crate::rows::concat_rows(policy, p, latent, l, out);
    }

    /// The action mean `[rows, act]` of inputs `x` `[rows, P + L]`, kept in `tape` for
    /// [`StudentActor::backward`].
    ///
    /// # Panics
    /// If `x.len() != rows · (P + L)`.
    pub fn forward<'t>(&self, tape: &'t mut Tape, x: &[f32], rows: usize) -> &'t [f32] {
        self.mlp.forward(tape, x, rows)
    }

    /// Adds the MLP's parameter gradients for `dmean` `[rows, act]` = dL/d(mean) of the batch
    /// last run through `tape`.
    ///
    /// # Panics
    /// If `tape` holds no forward pass of this actor.
    pub fn backward(&mut self, tape: &mut Tape, dmean: &[f32]) {
        self.mlp.backward(tape, dmean, None);
    }

    /// Writes `{p}.actor.*`, `{p}.log_std` and `{p}.dims`.
    ///
    /// # Errors
    /// Duplicate tensor names.
    pub fn save(&self, ckpt: &mut Checkpoint, p: &str) -> Result<(), LearnError> {
        self.mlp.save(ckpt, &format!("{p}.actor"))?;
        self.dist.save(ckpt, p)?;
        ckpt.put_u64(
            &format!("{p}.dims"),
            &[2],
            &[self.policy_dim as u64, self.latent_dim as u64],
        )?;
        Ok(())
    }

    /// Restores an actor written by [`StudentActor::save`].
    ///
    /// # Errors
    /// Missing tensors; dims that do not add up to the MLP's input; activations other than
    /// ELU hidden and identity output.
    pub fn from_checkpoint(ckpt: &Checkpoint, p: &str) -> Result<Self, LearnError> {
        let mlp = Mlp::from_checkpoint(ckpt, &format!("{p}.actor"))?;
        let d = ckpt.get_u64(&format!("{p}.dims"), &[2])?;
        let (policy_dim, latent_dim) = (d[0] as usize, d[1] as usize);
        if policy_dim + latent_dim != mlp.in_dim() {
            return Err(LearnError::Config(format!(
                "`{p}`: policy {policy_dim} + latent {latent_dim} != the actor's {} inputs",
                mlp.in_dim()
            )));
        }
        let acts: Vec<Activation> = mlp.layers().iter().map(|l| l.activation).collect();
        let (last, hidden) = acts.split_last().expect("an MLP has layers");
        if *last != Activation::Identity || hidden.iter().any(|&a| a != Activation::Elu) {
            return Err(LearnError::Config(format!(
                "`{p}.actor`: activations {acts:?}, expected ELU hidden, identity output"
            )));
        }
        let mut dist = Gaussian::new(mlp.out_dim(), 1.0);
        dist.load(ckpt, p)?;
        Ok(StudentActor {
            mlp,
            dist,
            policy_dim,
            latent_dim,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn input_layout_shapes_and_checkpoint_round_trip() {
        let mut rng = Rng::new(3);
        let s = StudentActor::new(5, 4, &[16, 8], 23, 0.5, &mut rng).unwrap();
        assert_eq!((s.in_dim(), s.act_dim(), s.hidden()), (9, 23, vec![16, 8]));
        let (pol, lat) = (
            [1f32, 2., 3., 4., 5., 6., 7., 8., 9., 10.],
            [-1f32, -2., -3., -4., -5., -6., -7., -8.],
        );
        let mut x = vec![0f32; 18];
        s.assemble_input(&pol, &lat, 2, &mut x);
        assert_eq!(&x[..9], &[1., 2., 3., 4., 5., -1., -2., -3., -4.]);
        assert_eq!(&x[9..], &[6., 7., 8., 9., 10., -5., -6., -7., -8.]);
        let mut ck = Checkpoint::new();
        s.save(&mut ck, "student").unwrap();
        let back = StudentActor::from_checkpoint(&ck, "student").unwrap();
        assert_eq!(back, s);
        assert!((back.dist.std()[0] - 0.5).abs() < 1e-6);
        assert!(StudentActor::new(5, 0, &[16], 23, 0.5, &mut rng).is_err());
    }
}
