//! Diagonal Gaussian policy head with a state-independent learnable log-std.

use crate::error::Result;
use crate::io::Checkpoint;
use crate::params::Params;
use crate::rng::Rng;

const HALF_LN_2PI: f32 = 0.918_938_5; // 0.5 * ln(2π)

/// Diagonal Gaussian action distribution `N(mean, diag(exp(log_std))²)`.
///
/// The mean comes from elsewhere (an [`crate::Mlp`]'s output, `[batch, act]` row-major);
/// this head owns only the learnable `log_std` `[act]` (as [`Params`], shared by all
/// samples). Log-probabilities and entropies are summed over action dimensions, as in
/// rsl_rl's `Normal(...).log_prob(a).sum(-1)` / `.entropy().sum(-1)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Gaussian {
    /// `log σ` per action dimension `[act]`, with its gradient.
    pub log_std: Params,
}

impl Gaussian {
    /// `act_dim` dimensions with `σ = init_std` (rsl_rl default 1.0).
    pub fn new(act_dim: usize, init_std: f32) -> Self {
        Gaussian {
            log_std: Params::from_values(vec![init_std.ln(); act_dim]),
        }
    }

    /// Number of action dimensions.
    pub fn act_dim(&self) -> usize {
        self.log_std.len()
    }

    /// `σ = exp(log_std)` `[act]`.
    pub fn std(&self) -> Vec<f32> {
        self.log_std.values.iter().map(|l| l.exp()).collect()
    }

    /// Samples `out = mean + σ ⊙ ε`, `ε ~ N(0, I)`; `mean`, `out` `[batch, act]`.
    ///
    /// # Panics
    /// If `mean.len() != out.len()` or not a multiple of `act_dim`.
    pub fn sample(&self, mean: &[f32], rng: &mut Rng, out: &mut [f32]) {
        let n = self.check_batch(mean);
        assert_eq!(
            out.len(),
            mean.len(),
            "Gaussian::sample: out must match mean"
        );
        let std = self.std();
        for (orow, mrow) in out.chunks_exact_mut(n).zip(mean.chunks_exact(n)) {
            for ((o, &m), &s) in orow.iter_mut().zip(mrow).zip(&std) {
                *o = m + s * rng.normal();
            }
        }
    }

    /// `out[b] = log p(actions[b] | mean[b])` summed over action dims; `mean`, `actions`
    /// `[batch, act]`, `out` `[batch]`:
    /// `Σ_j -(a_j-μ_j)²/(2σ_j²) - log σ_j - ½ log 2π`.
    ///
    /// # Panics
    /// On inconsistent lengths.
    pub fn log_prob(&self, mean: &[f32], actions: &[f32], out: &mut [f32]) {
        let n = self.check_batch(mean);
        assert_eq!(
            actions.len(),
            mean.len(),
            "Gaussian::log_prob: actions must match mean"
        );
        assert_eq!(
            out.len(),
            mean.len() / n,
            "Gaussian::log_prob: out must be [batch]"
        );
        let inv_var: Vec<f32> = self
            .log_std
            .values
            .iter()
            .map(|l| (-2.0 * l).exp())
            .collect();
        let norm: f32 = self.log_std.values.iter().map(|l| l + HALF_LN_2PI).sum();
        for ((o, mrow), arow) in out
            .iter_mut()
            .zip(mean.chunks_exact(n))
            .zip(actions.chunks_exact(n))
        {
            let mut q = 0.0;
            for ((&m, &a), &iv) in mrow.iter().zip(arow).zip(&inv_var) {
                let d = a - m;
                q += d * d * iv;
            }
            *o = -0.5 * q - norm;
        }
    }

    /// Backward of [`Gaussian::log_prob`] given `dlogp` `[batch]` = dL/d(log_prob):
    /// **overwrites** `dmean` `[batch, act]` with `dlogp_b (a-μ)/σ²` and **adds**
    /// `Σ_b dlogp_b ((a-μ)²/σ² - 1)` to `log_std.grads`.
    ///
    /// # Panics
    /// On inconsistent lengths.
    pub fn log_prob_backward(
        &mut self,
        mean: &[f32],
        actions: &[f32],
        dlogp: &[f32],
        dmean: &mut [f32],
    ) {
        let n = self.check_batch(mean);
        assert_eq!(
            actions.len(),
            mean.len(),
            "Gaussian::log_prob_backward: actions must match mean"
        );
        assert_eq!(
            dmean.len(),
            mean.len(),
            "Gaussian::log_prob_backward: dmean must match mean"
        );
        assert_eq!(
            dlogp.len(),
            mean.len() / n,
            "Gaussian::log_prob_backward: dlogp must be [batch]"
        );
        let inv_var: Vec<f32> = self
            .log_std
            .values
            .iter()
            .map(|l| (-2.0 * l).exp())
            .collect();
        let mut dls = vec![0f64; n];
        for (((&gl, mrow), arow), drow) in dlogp
            .iter()
            .zip(mean.chunks_exact(n))
            .zip(actions.chunks_exact(n))
            .zip(dmean.chunks_exact_mut(n))
        {
            for j in 0..n {
                let d = arow[j] - mrow[j];
                let z = d * inv_var[j];
                drow[j] = gl * z;
                dls[j] += (gl * (d * z - 1.0)) as f64;
            }
        }
        for (g, d) in self.log_std.grads.iter_mut().zip(dls) {
            *g += d as f32;
        }
    }

    /// Entropy per sample, summed over dims: `Σ_j ½ + ½ log 2π + log σ_j` (state-independent,
    /// so it is also the batch mean).
    pub fn entropy(&self) -> f32 {
        self.log_std
            .values
            .iter()
            .map(|l| 0.5 + HALF_LN_2PI + l)
            .sum()
    }

    /// Backward of [`Gaussian::entropy`]: adds `dentropy · 1` to every `log_std` gradient
    /// (dH/dlog σ_j = 1; dH/dμ = 0).
    pub fn entropy_backward(&mut self, dentropy: f32) {
        for g in &mut self.log_std.grads {
            *g += dentropy;
        }
    }

    /// Writes `{prefix}.log_std` `[act]`.
    ///
    /// # Errors
    /// [`crate::NnError::DuplicateTensor`].
    pub fn save(&self, ckpt: &mut Checkpoint, prefix: &str) -> Result<()> {
        ckpt.put_f32(
            &format!("{prefix}.log_std"),
            &[self.act_dim()],
            &self.log_std.values,
        )
    }

    /// Loads `{prefix}.log_std`, checking its shape; zeroes the gradient.
    ///
    /// # Errors
    /// Missing tensor, dtype or shape mismatch.
    pub fn load(&mut self, ckpt: &Checkpoint, prefix: &str) -> Result<()> {
        let v = ckpt.get_f32(&format!("{prefix}.log_std"), &[self.act_dim()])?;
        self.log_std = Params::from_values(v.to_vec());
        Ok(())
    }

    fn check_batch(&self, mean: &[f32]) -> usize {
        let n = self.act_dim();
        assert!(
            n > 0 && mean.len().is_multiple_of(n),
            "Gaussian: mean length {} is not [batch, act={n}]",
            mean.len()
        );
        n
    }
}

/// rsl_rl's KL divergence `KL(old ‖ new)` of one pair of diagonal Gaussians (slices `[act]`):
/// `Σ_j log(σ_new/σ_old + 1e-5) + (σ_old² + (μ_old - μ_new)²) / (2 σ_new²) - ½`
/// (the 1e-5 is rsl_rl's guard; it makes the value differ from the exact KL by ~1e-5·act).
///
/// # Panics
/// If the four slices differ in length.
pub fn kl_diag_gaussian(
    mu_old: &[f32],
    sigma_old: &[f32],
    mu_new: &[f32],
    sigma_new: &[f32],
) -> f32 {
    let n = mu_old.len();
    assert!(
        sigma_old.len() == n && mu_new.len() == n && sigma_new.len() == n,
        "kl_diag_gaussian: length mismatch"
    );
    let mut kl = 0f64;
    for j in 0..n {
        let (so, sn) = (sigma_old[j] as f64, sigma_new[j] as f64);
        let dm = mu_old[j] as f64 - mu_new[j] as f64;
        kl += (sn / so + 1e-5).ln() + (so * so + dm * dm) / (2.0 * sn * sn) - 0.5;
    }
    kl as f32
}

/// Batch mean of [`kl_diag_gaussian`]; all four arguments `[batch, act]` row-major
/// (pass per-sample σ, e.g. stored rollout σ and the current σ repeated).
///
/// # Panics
/// On inconsistent lengths or `act == 0`.
pub fn kl_diag_gaussian_mean(
    mu_old: &[f32],
    sigma_old: &[f32],
    mu_new: &[f32],
    sigma_new: &[f32],
    act: usize,
) -> f32 {
    assert!(
        act > 0 && mu_old.len().is_multiple_of(act),
        "kl_diag_gaussian_mean: not [batch, act={act}]"
    );
    let batch = mu_old.len() / act;
    if batch == 0 {
        return 0.0;
    }
    let n = batch * act;
    assert!(
        sigma_old.len() == n && mu_new.len() == n && sigma_new.len() == n,
        "kl_diag_gaussian_mean: length mismatch"
    );
    let sum: f64 = (0..batch)
        .map(|i| {
            let r = i * act..(i + 1) * act;
            kl_diag_gaussian(
                &mu_old[r.clone()],
                &sigma_old[r.clone()],
                &mu_new[r.clone()],
                &sigma_new[r],
            ) as f64
        })
        .sum();
    (sum / batch as f64) as f32
}
