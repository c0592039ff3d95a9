//! World-model loss (paper Eq. 3): `L_WM = λ_obj·MSE(ŝ, s) + λ_priv·MSE(ẑ, z)`.
//!
//! Each MSE is the element mean over the whole batch and vector (`F.mse_loss` with its default
//! `reduction="mean"`, as the authors' code), so the object term weighs every one of the
//! `21·O` numbers alike — positions in m, velocities in m/s, accelerations in m/s² — with no
//! per-term weights or target normalization (the code has neither; the paper writes `‖ŝ − s‖²`).
//! The paper and the code both set λ_obj = λ_priv = 1 ([`super::WorldModelConfig`]).

use serde::Serialize;

/// The loss terms of one batch.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct WorldModelLoss {
    /// `MSE(ŝ, s)`, element mean (mixed units, see the module docs).
    pub object: f64,
    /// `MSE(ẑ, z)`, element mean.
    pub privilege: f64,
    /// `λ_obj·object + λ_priv·privilege`.
    pub total: f64,
}

/// Element-mean squared error of `pred` against `target` (same length), accumulated in f64;
/// 0 for empty slices.
///
/// # Panics
/// If the lengths differ.
pub fn mse(pred: &[f32], target: &[f32]) -> f64 {
    assert_eq!(
        pred.len(),
        target.len(),
        "mse: prediction and target differ in length"
    );
    if pred.is_empty() {
        return 0.0;
    }
    let s: f64 = pred
        .iter()
        .zip(target)
        .map(|(&p, &t)| (p as f64 - t as f64).powi(2))
        .sum();
    s / pred.len() as f64
}

/// Overwrites `grad` with `∂(weight·MSE(pred, target))/∂pred = weight·2(pred − target)/N`.
///
/// # Panics
/// If the lengths differ.
pub fn mse_backward(pred: &[f32], target: &[f32], weight: f32, grad: &mut [f32]) {
    assert!(
        pred.len() == target.len() && grad.len() == pred.len(),
        "mse_backward: prediction, target and gradient differ in length"
    );
    if pred.is_empty() {
        return;
    }
    let k = 2.0 * weight / pred.len() as f32;
    for ((g, &p), &t) in grad.iter_mut().zip(pred).zip(target) {
        *g = k * (p - t);
    }
}

/// The weighted sum of both terms.
pub fn world_model_loss(
    lambda_obj: f32,
    lambda_priv: f32,
    state_pred: &[f32],
    state_target: &[f32],
    latent_pred: &[f32],
    latent_target: &[f32],
) -> WorldModelLoss {
    let object = mse(state_pred, state_target);
    let privilege = mse(latent_pred, latent_target);
    WorldModelLoss {
        object,
        privilege,
        total: lambda_obj as f64 * object + lambda_priv as f64 * privilege,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mse_is_the_element_mean_and_lambdas_weight_the_terms() {
        // (1² + 2² + 0 + 3²)/4 = 3.5; latent (0.5²)/1.
        let l = world_model_loss(2.0, 0.5, &[1.0, 2.0, 0.0, 3.0], &[0.0; 4], &[1.5], &[1.0]);
        assert_eq!(l.object, 3.5);
        assert_eq!(l.privilege, 0.25);
        assert_eq!(l.total, 2.0 * 3.5 + 0.5 * 0.25);
        assert_eq!(mse(&[], &[]), 0.0);
    }

    #[test]
    fn mse_gradient_matches_finite_differences() {
        let pred = [0.3f32, -1.2, 2.5, 0.0, 0.7];
        let target = [0.1f32, 0.4, 2.0, -0.3, 0.7];
        let w = 1.7f32;
        let mut g = [0.0f32; 5];
        mse_backward(&pred, &target, w, &mut g);
        for k in 0..5 {
            let h = 1e-3f32;
            let (mut p, mut m) = (pred, pred);
            p[k] += h;
            m[k] -= h;
            let fd = w as f64 * (mse(&p, &target) - mse(&m, &target)) / (2.0 * h as f64);
            assert!(
                (fd - g[k] as f64).abs() < 1e-4,
                "entry {k}: fd {fd} vs {}",
                g[k]
            );
        }
        assert_eq!(g[4], 0.0, "no error, no gradient");
    }
}
