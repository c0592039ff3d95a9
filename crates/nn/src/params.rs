//! Flat parameter storage shared by every trainable component.

/// A flat vector of trainable values and the matching gradient accumulator.
///
/// Every component keeps *all* its parameters in one contiguous `values` slice (and the
/// gradients in `grads`, same length and layout), so optimizers, clipping and
/// serialization work on plain slices. Backward passes **add** into `grads`; call
/// [`Params::zero_grad`] before each new accumulation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Params {
    /// Parameter values.
    pub values: Vec<f32>,
    /// Gradient of the loss w.r.t. `values` (same layout).
    pub grads: Vec<f32>,
}

impl Params {
    /// `n` parameters, all zero, with zero gradients.
    pub fn zeros(n: usize) -> Self {
        Params {
            values: vec![0.0; n],
            grads: vec![0.0; n],
        }
    }

    /// Parameters with the given values and zero gradients.
    pub fn from_values(values: Vec<f32>) -> Self {
        let grads = vec![0.0; values.len()];
        Params { values, grads }
    }

    /// Number of scalar parameters.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// True when there are no parameters.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Sets all gradients to zero.
    pub fn zero_grad(&mut self) {
        self.grads.fill(0.0);
    }
}
