//! Privilege adapter: an MLP that estimates the teacher's privileged latent `z` (the output of
//! its privileged encoder, 256-d) from what the student can have.
//!
//! * Input `[rows, policy_dim + 21·O + 384·O]` = `policy ++ object state ++ projected points`
//!   ([`PrivilegeAdapter::assemble_input`]), the authors' `adapt_module` input; the `rma`
//!   variant reads `policy ++ history` (`[rows, H·87]`, [`super::history`]) and no object state. Which object state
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

use haic_core::contract::{OBJECT_STATE_DIM, PROJECTED_DIM};
use haic_nn::{Activation, Mlp, Rng, Tape};

use super::variant::Variant;
use crate::LearnError;

/// The privilege adapter: [`Mlp`] `policy ++ state ++ points → hidden… → latent`.
#[derive(Clone, Debug, PartialEq)]
pub struct PrivilegeAdapter {
    /// The network (ELU hidden layers, identity output).
    pub mlp: Mlp,
    policy_dim: usize,
    history_dim: usize,
    num_objects: usize,
    variant: Variant,
}

impl PrivilegeAdapter {
    /// Input width for a policy group of `policy_dim`, a history of `history_dim` numbers (0
    /// unless the variant reads one), `num_objects` objects and `variant` (which state entries
    /// and whether the points go in).
    pub fn input_dim(
        policy_dim: usize,
        num_objects: usize,
        variant: Variant,
        history_dim: usize,
    ) -> usize {
        policy_dim
            + history_dim
            + (variant.state_entries() + if variant.points() { PROJECTED_DIM } else { 0 })
                * num_objects
    }

    fn check_history(variant: Variant, history_dim: usize) -> Result<(), LearnError> {
        if variant.history() != (history_dim > 0) {
            return Err(LearnError::Config(format!(
                "privilege adapter of variant `{}` with a history of {history_dim} numbers: only `rma` reads one, and it needs one",
                variant.as_str()
            )));
        }
        Ok(())
    }

    /// A fresh adapter, weights drawn from `rng`.
    ///
    /// # Errors
    /// [`LearnError::Config`] for zero objects; network construction errors (zero widths).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        policy_dim: usize,
        num_objects: usize,
        variant: Variant,
        history_dim: usize,
        hidden: &[usize],
        latent_dim: usize,
        rng: &mut Rng,
    ) -> Result<Self, LearnError> {
        if num_objects == 0 {
            return Err(LearnError::Config(
                "the privilege adapter needs at least one object".into(),
            ));
        }
        Self::check_history(variant, history_dim)?;
        let sizes = [
            &[Self::input_dim(
                policy_dim,
                num_objects,
                variant,
                history_dim,
            )][..],
            hidden,
            &[latent_dim][..],
        ]
        .concat();
        let mlp = Mlp::new(&sizes, Activation::Elu, Activation::Identity, rng)?;
        Ok(PrivilegeAdapter {
            mlp,
            policy_dim,
            history_dim,
            num_objects,
            variant,
        })
    }

    /// Wraps a loaded network, checking its input width.
    ///
    /// # Errors
    /// [`LearnError::Config`] if the input is not [`PrivilegeAdapter::input_dim`] wide.
    pub fn from_mlp(
        mlp: Mlp,
        policy_dim: usize,
        num_objects: usize,
        variant: Variant,
        history_dim: usize,
    ) -> Result<Self, LearnError> {
        Self::check_history(variant, history_dim)?;
        let want = Self::input_dim(policy_dim, num_objects, variant, history_dim);
        if num_objects == 0 || mlp.in_dim() != want {
            return Err(LearnError::Config(format!(
                "privilege adapter reads {} numbers, policy {policy_dim} + {num_objects} objects of variant `{}` need {want}",
                mlp.in_dim(),
                variant.as_str()
            )));
        }
        Ok(PrivilegeAdapter {
            mlp,
            policy_dim,
            history_dim,
            num_objects,
            variant,
        })
    }

    /// History features it reads after `policy` (0 unless `rma`).
    pub fn history_dim(&self) -> usize {
        self.history_dim
    }

    /// The variant (which inputs it reads).
    pub fn variant(&self) -> Variant {
        self.variant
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

    /// Writes each row `policy ++ history ++ state ++ projected` into `out` `[rows, in_dim]`,
    /// from `policy` `[rows, policy_dim]`, `history` `[rows, history_dim]` (empty unless `rma`),
    /// `state` `[rows, 21·O]` and `projected` `[rows, 384·O]`: of each object's state only the
    /// variant's leading entries, the points only if the variant reads them (the `haic`
    /// variant: all of both).
    ///
    /// # Panics
    /// On a wrong length.
    #[allow(clippy::too_many_arguments)]
    pub fn assemble_input(
        &self,
        policy: &[f32],
        history: &[f32],
        state: &[f32],
        projected: &[f32],
        rows: usize,
        out: &mut [f32],
    ) {
        let (dp, ds, dq) = self.full_widths();
        let (k, w, q) = (
            self.variant.state_entries(),
            self.in_dim(),
            self.points_width(),
        );
        let dh = self.history_dim;
        assert_eq!(
            policy.len(),
            rows * dp,
            "assemble_input: policy must be [rows, {dp}]"
        );
        assert_eq!(
            history.len(),
            rows * dh,
            "assemble_input: history must be [rows, {dh}]"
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
            rows * w,
            "assemble_input: out must be [rows, in_dim]"
        );
        let front = dp + dh;
        for (r, o) in out.chunks_exact_mut(w).enumerate() {
            o[..dp].copy_from_slice(&policy[r * dp..(r + 1) * dp]);
            o[dp..front].copy_from_slice(&history[r * dh..(r + 1) * dh]);
            let st = &state[r * ds..(r + 1) * ds];
            for (j, obj) in st.chunks_exact(OBJECT_STATE_DIM).enumerate() {
                o[front + j * k..front + (j + 1) * k].copy_from_slice(&obj[..k]);
            }
            o[w - q..].copy_from_slice(&projected[r * dq..r * dq + q]);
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

    /// From an input gradient `dinput` `[rows, in_dim]`: **adds** its state columns into the
    /// entries of `dstate` `[rows, 21·O]` the variant reads and **overwrites** `dprojected`
    /// `[rows, 384·O]` with its point columns (zeros when the variant reads no points; the
    /// policy and history columns are dropped: observations are not learned).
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
        let (dp, ds, dq) = self.full_widths();
        let (k, w, q) = (
            self.variant.state_entries(),
            self.in_dim(),
            self.points_width(),
        );
        assert_eq!(
            dinput.len(),
            rows * w,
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
        if q == 0 {
            dprojected.fill(0.0);
        }
        let front = dp + self.history_dim;
        for (r, g) in dinput.chunks_exact(w).enumerate() {
            for (j, obj) in dstate[r * ds..(r + 1) * ds]
                .chunks_exact_mut(OBJECT_STATE_DIM)
                .enumerate()
            {
                for (d, x) in obj[..k]
                    .iter_mut()
                    .zip(&g[front + j * k..front + (j + 1) * k])
                {
                    *d += x;
                }
            }
            dprojected[r * dq..r * dq + q].copy_from_slice(&g[w - q..]);
        }
    }

    /// (policy, state, projected) widths of the full inputs it is given.
    fn full_widths(&self) -> (usize, usize, usize) {
        (
            self.policy_dim,
            OBJECT_STATE_DIM * self.num_objects,
            PROJECTED_DIM * self.num_objects,
        )
    }

    /// Point columns it reads: `384·O` or 0.
    fn points_width(&self) -> usize {
        if self.variant.points() {
            PROJECTED_DIM * self.num_objects
        } else {
            0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn input_is_policy_then_state_then_points_and_the_gradient_splits_back() {
        let mut rng = Rng::new(2);
        let a = PrivilegeAdapter::new(2, 1, Variant::Haic, 0, &[4], 3, &mut rng).unwrap();
        assert_eq!(a.in_dim(), 2 + 21 + 384);
        let rows = 2;
        let policy: Vec<f32> = (0..rows * 2).map(|i| i as f32).collect();
        let state: Vec<f32> = (0..rows * 21).map(|i| 100.0 + i as f32).collect();
        let proj: Vec<f32> = (0..rows * 384).map(|i| 1000.0 + i as f32).collect();
        let mut input = vec![0.0; rows * a.in_dim()];
        a.assemble_input(&policy, &[], &state, &proj, rows, &mut input);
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
        assert!(PrivilegeAdapter::from_mlp(a.mlp.clone(), 3, 1, Variant::Haic, 0).is_err());
        assert!(PrivilegeAdapter::from_mlp(a.mlp.clone(), 2, 1, Variant::Haic, 0).is_ok());
        assert!(PrivilegeAdapter::from_mlp(a.mlp.clone(), 2, 1, Variant::GeoPose, 0).is_err());
    }

    #[test]
    fn variants_read_their_columns_only_and_the_gradient_goes_back_to_them() {
        let mut rng = Rng::new(4);
        let rows = 2;
        let policy: Vec<f32> = (0..rows * 2).map(|i| i as f32).collect();
        // Two objects: state entries 100 + index, points 1000 + index.
        let state: Vec<f32> = (0..rows * 42).map(|i| 100.0 + i as f32).collect();
        let proj: Vec<f32> = (0..rows * 768).map(|i| 1000.0 + i as f32).collect();
        for (v, width) in [
            (Variant::Proprio, 2),
            (Variant::VecPose, 2 + 18),
            (Variant::VecDyn, 2 + 42),
            (Variant::GeoPose, 2 + 18 + 768),
        ] {
            let a = PrivilegeAdapter::new(2, 2, v, 0, &[4], 3, &mut rng).unwrap();
            assert_eq!(a.in_dim(), width, "{v:?}");
            let mut input = vec![0.0; rows * width];
            a.assemble_input(&policy, &[], &state, &proj, rows, &mut input);
            let row1 = &input[width..];
            assert_eq!(&row1[..2], &policy[2..4]);
            let k = v.state_entries();
            if k > 0 {
                // Row 1, object 1, entry 0 is state[42 + 21]; its first k entries follow object 0's.
                assert_eq!(row1[2], state[42], "{v:?}");
                assert_eq!(row1[2 + k], state[42 + 21], "{v:?}");
                assert_eq!(row1[2 + 2 * k - 1], state[42 + 21 + k - 1], "{v:?}");
            }
            if v.points() {
                assert_eq!(row1[2 + 2 * k], proj[768]);
            }
            // The gradient of the assembled vector lands on exactly the columns read.
            let mut ds = vec![0.0; rows * 42];
            let mut dq = vec![7.0; rows * 768];
            a.split_input_grad(&input, rows, &mut ds, &mut dq);
            for r in 0..rows {
                for o in 0..2 {
                    for e in 0..21 {
                        let i = r * 42 + o * 21 + e;
                        assert_eq!(
                            ds[i],
                            if e < k { state[i] } else { 0.0 },
                            "{v:?} {r} {o} {e}"
                        );
                    }
                }
            }
            assert_eq!(
                dq,
                if v.points() {
                    proj.clone()
                } else {
                    vec![0.0; rows * 768]
                },
                "{v:?}"
            );
        }
    }

    #[test]
    fn rma_reads_policy_then_history_and_no_object_column() {
        let mut rng = Rng::new(6);
        let rows = 2;
        let a = PrivilegeAdapter::new(2, 2, Variant::Rma, 5, &[4], 3, &mut rng).unwrap();
        assert_eq!((a.in_dim(), a.history_dim()), (2 + 5, 5));
        let policy: Vec<f32> = (0..rows * 2).map(|i| i as f32).collect();
        let hist: Vec<f32> = (0..rows * 5).map(|i| 50.0 + i as f32).collect();
        let state: Vec<f32> = (0..rows * 42).map(|i| 100.0 + i as f32).collect();
        let proj: Vec<f32> = (0..rows * 768).map(|i| 1000.0 + i as f32).collect();
        let mut input = vec![0.0; rows * 7];
        a.assemble_input(&policy, &hist, &state, &proj, rows, &mut input);
        assert_eq!(&input[7..], &[2.0, 3.0, 55.0, 56.0, 57.0, 58.0, 59.0]);
        let (mut ds, mut dq) = (vec![0.0; rows * 42], vec![7.0; rows * 768]);
        a.split_input_grad(&input, rows, &mut ds, &mut dq);
        assert!(
            ds.iter().chain(&dq).all(|&x| x == 0.0),
            "no gradient reaches an object estimate"
        );
        // A history is rma's alone, and rma needs one.
        assert!(PrivilegeAdapter::new(2, 2, Variant::Rma, 0, &[4], 3, &mut rng).is_err());
        assert!(PrivilegeAdapter::new(2, 2, Variant::Proprio, 5, &[4], 3, &mut rng).is_err());
        assert!(PrivilegeAdapter::from_mlp(a.mlp.clone(), 2, 2, Variant::Rma, 4).is_err());
        assert!(PrivilegeAdapter::from_mlp(a.mlp.clone(), 2, 2, Variant::Rma, 5).is_ok());
    }
}
