//! Dense layers and activations.

use crate::kernels;
use crate::rng::Rng;

/// Elementwise activation applied after a dense layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Activation {
    /// ELU with alpha = 1: `x` for `x > 0`, `exp(x) - 1` otherwise.
    Elu,
    /// No activation.
    Identity,
}

impl Activation {
    /// Applies the activation to one value.
    pub fn apply(self, x: f32) -> f32 {
        match self {
            Activation::Elu => kernels::elu(x),
            Activation::Identity => x,
        }
    }

    /// Derivative `d act(x)/dx` expressed through the activation's output `y = act(x)`.
    pub fn grad_from_output(self, y: f32) -> f32 {
        match self {
            Activation::Elu => kernels::elu_grad_from_output(y),
            Activation::Identity => 1.0,
        }
    }

    pub(crate) fn code(self) -> u64 {
        match self {
            Activation::Identity => 0,
            Activation::Elu => 1,
        }
    }

    pub(crate) fn from_code(c: u64) -> Option<Self> {
        match c {
            0 => Some(Activation::Identity),
            1 => Some(Activation::Elu),
            _ => None,
        }
    }
}

/// One dense layer `y = act(x Wᵀ + b)` whose parameters live in a flat buffer owned
/// elsewhere (normally an [`crate::Mlp`]'s [`crate::Params`]).
///
/// Layout inside the flat buffer, starting at `offset`: the weight `W` as `[out, in]`
/// row-major (PyTorch's `nn.Linear.weight` layout), immediately followed by the bias
/// `b` as `[out]`. Activations are `[rows, features]` row-major.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Linear {
    /// Input features.
    pub in_dim: usize,
    /// Output features.
    pub out_dim: usize,
    /// Activation applied to the affine output.
    pub activation: Activation,
    /// Offset of `W[0, 0]` in the flat parameter buffer.
    pub offset: usize,
}

impl Linear {
    /// `out*in + out`.
    pub fn num_params(&self) -> usize {
        self.out_dim * self.in_dim + self.out_dim
    }

    /// The weight `[out, in]` inside `flat`.
    pub fn weight<'a>(&self, flat: &'a [f32]) -> &'a [f32] {
        &flat[self.offset..self.offset + self.out_dim * self.in_dim]
    }

    /// The bias `[out]` inside `flat`.
    pub fn bias<'a>(&self, flat: &'a [f32]) -> &'a [f32] {
        let s = self.offset + self.out_dim * self.in_dim;
        &flat[s..s + self.out_dim]
    }

    /// Mutable weight `[out, in]` and bias `[out]` inside `flat` (values or grads).
    pub fn weight_bias_mut<'a>(&self, flat: &'a mut [f32]) -> (&'a mut [f32], &'a mut [f32]) {
        let wb = &mut flat[self.offset..self.offset + self.num_params()];
        wb.split_at_mut(self.out_dim * self.in_dim)
    }

    /// PyTorch's default `nn.Linear` initialisation (Kaiming-uniform with a = √5), i.e.
    /// weights and biases i.i.d. `U(-1/√in, 1/√in)`; weights drawn first, row by row.
    pub fn init_kaiming_uniform(&self, flat: &mut [f32], rng: &mut Rng) {
        let bound = 1.0 / (self.in_dim.max(1) as f32).sqrt();
        let (w, b) = self.weight_bias_mut(flat);
        rng.fill_uniform(w, -bound, bound);
        rng.fill_uniform(b, -bound, bound);
    }

    /// Forward for `rows` samples: `y[rows, out] = act(x[rows, in] · Wᵀ + b)`; the product by
    /// `kernels::mm_xwt_small` up to `kernels::SMALL_BATCH_ROWS` rows, else by `gemm`.
    ///
    /// # Panics
    /// If `x` is shorter than `rows*in`, `y` than `rows*out`, or `params` lacks the layer.
    pub fn forward(&self, params: &[f32], x: &[f32], y: &mut [f32], rows: usize) {
        let (n_in, n_out) = (self.in_dim, self.out_dim);
        let (w, b) = (self.weight(params), self.bias(params));
        let (x, y) = (&x[..rows * n_in], &mut y[..rows * n_out]);
        if rows <= kernels::SMALL_BATCH_ROWS {
            kernels::mm_xwt_small(y, x, w, rows, n_in, n_out);
        } else {
            kernels::mm_xwt(y, x, w, rows, n_in, n_out);
        }
        match self.activation {
            Activation::Elu => kernels::bias_elu(y, b),
            Activation::Identity => kernels::bias_add(y, b),
        }
    }

    /// Backward for `rows` samples.
    ///
    /// * `x` `[rows, in]`: the forward input; `y` `[rows, out]`: the forward output.
    /// * `g` `[rows, out]`: on entry dL/dy; on exit dL/dz (pre-activation gradient).
    /// * `grads`: flat gradient buffer (same layout as `params`); dL/dW `[out, in]` and
    ///   dL/db `[out]` are **added** to it.
    /// * `dx` `[rows, in]`: if given, **overwritten** with dL/dx.
    ///
    /// # Panics
    /// On slices shorter than the stated shapes.
    #[allow(clippy::too_many_arguments)]
    pub fn backward(
        &self,
        params: &[f32],
        grads: &mut [f32],
        x: &[f32],
        y: &[f32],
        g: &mut [f32],
        dx: Option<&mut [f32]>,
        rows: usize,
    ) {
        let (n_in, n_out) = (self.in_dim, self.out_dim);
        let g = &mut g[..rows * n_out];
        let (dw, db) = self.weight_bias_mut(grads);
        match self.activation {
            Activation::Elu => kernels::elu_backward(g, &y[..rows * n_out], db),
            Activation::Identity => kernels::col_sum_add(g, db),
        }
        kernels::mm_acc_gtx(dw, g, x, rows, n_in, n_out);
        if let Some(dx) = dx {
            kernels::mm_gw(dx, g, self.weight(params), rows, n_in, n_out);
        }
    }
}
