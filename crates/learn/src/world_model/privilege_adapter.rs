//! Privilege adapter: an MLP that estimates the teacher's privileged latent `z` (the output of
//! its privileged encoder, 256-d) from what the student can have.
//!
//! * Input `[rows, policy_dim + 21·O + 384·O]` = `policy ++ object state ++ projected points`
//!   ([`PrivilegeAdapter::assemble_input`]), the authors' `adapt_module` input. Which object state
//!   goes in is the stage's choice ([`super::PrivilegeInput`]): the true state and the projection
//!   of the true pose in stage 1 (teacher forcing), the object adapter's `ŝ` and the projection
//!   of `ŝ`'s pose in stage 2.
//! * Network: `in → 256 → 256 → 256`, ELU hidden, identity output (the code's MLP [256, 256]
//!   then `Linear(256)`; ELU as the paper).
//! * Output `ẑ` `[rows, 256]`, regressed onto the (detached) teacher latent by MSE.
//!
//! [`PrivilegeAdapter::backward`] returns the gradient with respect to its whole input so that,
//! in stage 2, the privilege loss reaches the object adapter through the `ŝ` columns and through
//! the projection ([`PrivilegeAdapter::split_input_grad`] separates the two), as in the
//! authors' code.

use haic_env::obs::OBJECT_STATE_DIM;
use haic_nn::{Activation, Mlp, Rng, Tape};

use super::projection::PROJECTED_DIM;
use crate::LearnError;

/// The privilege adapter: [`Mlp`] `policy ++ state ++ points → hidden… → latent`.
#[derive(Clone, Debug, PartialEq)]
pub struct PrivilegeAdapter {
    /// The network (ELU hidden layers, identity output).
    pub mlp: Mlp,
    policy_dim: usize,
    num_objects: usize,
}

impl PrivilegeAdapter {
    /// Input width for a policy group of `policy_dim` and `num_objects` objects.
    pub fn input_dim(policy_dim: usize, num_objects: usize) -> usize {
        policy_dim + (OBJECT_STATE_DIM + PROJECTED_DIM) * num_objects
    }

    /// A fresh adapter, weights drawn from `rng`.
    ///
    /// # Errors
    /// [`LearnError::Config`] for zero objects; network construction errors (zero widths).
    pub fn new(
        policy_dim: usize,
        num_objects: usize,
        hidden: &[usize],
        latent_dim: usize,
        rng: &mut Rng,
    ) -> Result<Self, LearnError> {
        if num_objects == 0 {
            return Err(LearnError::Config(
                "the privilege adapter needs at least one object".into(),
            ));
        }
        let sizes = [
            &[Self::input_dim(policy_dim, num_objects)][..],
            hidden,
            &[latent_dim][..],
        ]
        .concat();
        let mlp = Mlp::new(&sizes, Activation::Elu, Activation::Identity, rng)?;
        Ok(PrivilegeAdapter {
            mlp,
            policy_dim,
            num_objects,
        })
    }

    /// Wraps a loaded network, checking its input width.
    ///
    /// # Errors
    /// [`LearnError::Config`] if the input is not `policy_dim + 405·num_objects` wide.
    pub fn from_mlp(mlp: Mlp, policy_dim: usize, num_objects: usize) -> Result<Self, LearnError> {
        let want = Self::input_dim(policy_dim, num_objects);
        if num_objects == 0 || mlp.in_dim() != want {
            return Err(LearnError::Config(format!(
                "privilege adapter reads {} numbers, policy {policy_dim} + {num_objects} objects need {want}",
                mlp.in_dim()
            )));
        }
        Ok(PrivilegeAdapter {
            mlp,
            policy_dim,
            num_objects,
        })
    }

    /// Input features.
    pub fn in_dim(&self) -> usize {
        self.mlp.in_dim()
    }

    /// Latent features (256 by default).
    pub fn latent_dim(&self) -> usize {
        self.mlp.out_dim()
    }

    /// Policy features at the front of the input.
    pub fn policy_dim(&self) -> usize {
        self.policy_dim
    }

    /// Objects `O`.
    pub fn num_objects(&self) -> usize {
        self.num_objects
    }

    /// Hidden widths.
    pub fn hidden(&self) -> Vec<usize> {
        let s = self.mlp.sizes();
        s[1..s.len() - 1].to_vec()
    }

    /// Writes each row `policy ++ state ++ projected` into `out` `[rows, in_dim]`, from
    /// `policy` `[rows, policy_dim]`, `state` `[rows, 21·O]` and `projected` `[rows, 384·O]`.
    ///
    /// # Panics
    /// On a wrong length.
    pub fn assemble_input(
        &self,
        policy: &[f32],
        state: &[f32],
        projected: &[f32],
        rows: usize,
        out: &mut [f32],
    ) {
        let (dp, ds, dq) = self.widths();
        assert_eq!(
            policy.len(),
            rows * dp,
            "assemble_input: policy must be [rows, {dp}]"
        );
        assert_eq!(
            state.len(),
            rows * ds,
            "assemble_input: state must be [rows, {ds}]"
        );
        assert_eq!(
            projected.len(),
            rows * dq,
            "assemble_input: projected must be [rows, {dq}]"
        );
        assert_eq!(
            out.len(),
            rows * (dp + ds + dq),
            "assemble_input: out must be [rows, in_dim]"
        );
        for (r, o) in out.chunks_exact_mut(dp + ds + dq).enumerate() {
            o[..dp].copy_from_slice(&policy[r * dp..(r + 1) * dp]);
            o[dp..dp + ds].copy_from_slice(&state[r * ds..(r + 1) * ds]);
            o[dp + ds..].copy_from_slice(&projected[r * dq..(r + 1) * dq]);
        }
    }

    /// `ẑ` `[rows, latent]` for an assembled `input` `[rows, in_dim]` (a view into `tape`).
    ///
    /// # Panics
    /// On a wrong input length.
    pub fn forward<'t>(&self, tape: &'t mut Tape, input: &[f32], rows: usize) -> &'t [f32] {
        self.mlp.forward(tape, input, rows)
    }

    /// Adds the parameter gradients for `dlatent` `[rows, latent]` = `∂L/∂ẑ` of the batch last
    /// run through `tape`; if `dinput` `[rows, in_dim]` is given it is overwritten with `∂L/∂input`.
    ///
    /// # Panics
    /// If `tape` holds no forward pass of this adapter, or on a wrong length.
    pub fn backward(&mut self, tape: &mut Tape, dlatent: &[f32], dinput: Option<&mut [f32]>) {
        self.mlp.backward(tape, dlatent, dinput);
    }

    /// From an input gradient `dinput` `[rows, in_dim]`: **adds** its state columns into
    /// `dstate` `[rows, 21·O]` and **overwrites** `dprojected` `[rows, 384·O]` with its point
    /// columns (the policy columns are dropped: observations are not learned).
    ///
    /// # Panics
    /// On a wrong length.
    pub fn split_input_grad(
        &self,
        dinput: &[f32],
        rows: usize,
        dstate: &mut [f32],
        dprojected: &mut [f32],
    ) {
        let (dp, ds, dq) = self.widths();
        assert_eq!(
            dinput.len(),
            rows * (dp + ds + dq),
            "split_input_grad: dinput must be [rows, in_dim]"
        );
        assert_eq!(
            dstate.len(),
            rows * ds,
            "split_input_grad: dstate must be [rows, {ds}]"
        );
        assert_eq!(
            dprojected.len(),
            rows * dq,
            "split_input_grad: dprojected must be [rows, {dq}]"
        );
        for (r, g) in dinput.chunks_exact(dp + ds + dq).enumerate() {
            for (d, x) in dstate[r * ds..(r + 1) * ds].iter_mut().zip(&g[dp..dp + ds]) {
                *d += x;
            }
            dprojected[r * dq..(r + 1) * dq].copy_from_slice(&g[dp + ds..]);
        }
    }

    /// (policy, state, projected) widths of the input.
    fn widths(&self) -> (usize, usize, usize) {
        (
            self.policy_dim,
            OBJECT_STATE_DIM * self.num_objects,
            PROJECTED_DIM * self.num_objects,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn input_is_policy_then_state_then_points_and_the_gradient_splits_back() {
        let mut rng = Rng::new(2);
        let a = PrivilegeAdapter::new(2, 1, &[4], 3, &mut rng).unwrap();
        assert_eq!(a.in_dim(), 2 + 21 + 384);
        let rows = 2;
        let policy: Vec<f32> = (0..rows * 2).map(|i| i as f32).collect();
        let state: Vec<f32> = (0..rows * 21).map(|i| 100.0 + i as f32).collect();
        let proj: Vec<f32> = (0..rows * 384).map(|i| 1000.0 + i as f32).collect();
        let mut input = vec![0.0; rows * a.in_dim()];
        a.assemble_input(&policy, &state, &proj, rows, &mut input);
        let w = a.in_dim();
        assert_eq!(
            &input[w..w + 2],
            &policy[2..4],
            "row 1 starts with its policy"
        );
        assert_eq!(input[w + 2], state[21], "then its state");
        assert_eq!(input[w + 23], proj[384], "then its points");
        // Splitting the assembled vector as a gradient returns the pieces (state added to 1.0).
        let mut ds = vec![1.0; rows * 21];
        let mut dq = vec![0.0; rows * 384];
        a.split_input_grad(&input, rows, &mut ds, &mut dq);
        assert_eq!(dq, proj);
        assert!(ds.iter().zip(&state).all(|(d, s)| *d == s + 1.0));
        assert!(PrivilegeAdapter::from_mlp(a.mlp.clone(), 3, 1).is_err());
        assert!(PrivilegeAdapter::from_mlp(a.mlp.clone(), 2, 1).is_ok());
    }
}
