//! Running observation normalizer (rsl_rl's `EmpiricalNormalization`).

use crate::error::{NnError, Result};
use crate::io::Checkpoint;
use crate::kernels;

/// Per-feature running mean and (population) variance of observations, in f64, merged
/// batch by batch with Chan et al.'s parallel update; normalizes `x ← (x - mean)/(std + eps)`,
/// optionally clamped to `±clip`.
///
/// Like rsl_rl's `EmpiricalNormalization`: starts at mean 0 / var 1 (replaced entirely by
/// the first batch), `until` optionally freezes the statistics once `count >= until`.
/// Normalization uses f32 copies of `mean` and `1/(std + eps)` refreshed after each update.
#[derive(Clone, Debug, PartialEq)]
pub struct RunningNorm {
    mean: Vec<f64>,
    var: Vec<f64>,
    count: u64,
    eps: f64,
    clip: Option<f32>,
    until: Option<u64>,
    mean32: Vec<f32>,
    inv_std32: Vec<f32>,
}

impl RunningNorm {
    /// A normalizer for `dim` features; eps 1e-8, no clip, no `until`.
    pub fn new(dim: usize) -> Self {
        let mut n = RunningNorm {
            mean: vec![0.0; dim],
            var: vec![1.0; dim],
            count: 0,
            eps: 1e-8,
            clip: None,
            until: None,
            mean32: Vec::new(),
            inv_std32: Vec::new(),
        };
        n.refresh();
        n
    }

    /// The ε added to the standard deviation when normalizing.
    pub fn eps(&self) -> f64 {
        self.eps
    }

    /// Sets eps added to the std (rsl_rl's default is 1e-2; ours 1e-8).
    pub fn with_eps(mut self, eps: f64) -> Self {
        self.eps = eps;
        self.refresh();
        self
    }

    /// The bound normalized values are clamped to (`None` = no clamp).
    pub fn clip(&self) -> Option<f32> {
        self.clip
    }

    /// Clamps normalized values to `±clip`.
    pub fn with_clip(mut self, clip: Option<f32>) -> Self {
        self.clip = clip;
        self
    }

    /// Stops updating once `count >= until` samples were seen.
    pub fn with_until(mut self, until: Option<u64>) -> Self {
        self.until = until;
        self
    }

    /// Feature count.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Samples seen.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// Running mean `[dim]`.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// Running population variance `[dim]`.
    pub fn var(&self) -> &[f64] {
        &self.var
    }

    /// `sqrt(var)` `[dim]`.
    pub fn std(&self) -> Vec<f64> {
        self.var.iter().map(|v| v.sqrt()).collect()
    }

    /// Adds a batch `x` `[batch, dim]` row-major to the statistics (no-op if frozen by `until`).
    ///
    /// # Panics
    /// If `x.len()` is not a multiple of `dim`.
    pub fn update(&mut self, x: &[f32]) {
        let d = self.dim();
        assert!(
            d > 0 && x.len().is_multiple_of(d),
            "RunningNorm::update: x is not [batch, dim={d}]"
        );
        let n = x.len() / d;
        if n == 0 || self.until.is_some_and(|u| self.count >= u) {
            return;
        }
        let mut mean = vec![0f64; d];
        for row in x.chunks_exact(d) {
            for (m, &v) in mean.iter_mut().zip(row) {
                *m += v as f64;
            }
        }
        mean.iter_mut().for_each(|m| *m /= n as f64);
        let mut var = vec![0f64; d];
        for row in x.chunks_exact(d) {
            for ((s, &v), &m) in var.iter_mut().zip(row).zip(&mean) {
                let e = v as f64 - m;
                *s += e * e;
            }
        }
        var.iter_mut().for_each(|s| *s /= n as f64);
        self.merge_stats(n as u64, &mean, &var);
    }

    /// Merges the statistics of `n` further samples with mean `mean` and population
    /// variance `var` (e.g. from another worker's normalizer).
    ///
    /// # Panics
    /// If `mean`/`var` are not `[dim]`.
    pub fn merge_stats(&mut self, n: u64, mean: &[f64], var: &[f64]) {
        assert!(
            mean.len() == self.dim() && var.len() == self.dim(),
            "RunningNorm::merge_stats: not [dim]"
        );
        if n == 0 {
            return;
        }
        let (na, nb) = (self.count as f64, n as f64);
        let tot = na + nb;
        for j in 0..self.dim() {
            let delta = mean[j] - self.mean[j];
            let m2 = self.var[j] * na + var[j] * nb + delta * delta * na * nb / tot;
            self.mean[j] += delta * nb / tot;
            self.var[j] = m2 / tot;
        }
        self.count += n;
        self.refresh();
    }

    /// Merges another normalizer's statistics into this one.
    ///
    /// # Panics
    /// If dimensions differ.
    pub fn merge(&mut self, other: &RunningNorm) {
        self.merge_stats(other.count, &other.mean, &other.var);
    }

    /// In place `x ← clamp((x - mean)/(std + eps), ±clip)` for `x` `[batch, dim]`.
    ///
    /// # Panics
    /// If `x.len()` is not a multiple of `dim`.
    pub fn normalize(&self, x: &mut [f32]) {
        let d = self.dim();
        assert!(
            d > 0 && x.len().is_multiple_of(d),
            "RunningNorm::normalize: x is not [batch, dim={d}]"
        );
        kernels::normalize_rows(
            x,
            &self.mean32,
            &self.inv_std32,
            self.clip.unwrap_or(f32::INFINITY),
        );
    }

    fn refresh(&mut self) {
        self.mean32 = self.mean.iter().map(|&m| m as f32).collect();
        self.inv_std32 = self
            .var
            .iter()
            .map(|&v| (1.0 / (v.sqrt() + self.eps)) as f32)
            .collect();
    }

    /// Writes `{prefix}.mean`, `{prefix}.var` (f64 `[dim]`), `{prefix}.count` (u64 `[1]`),
    /// `{prefix}.config` (f64 `[3]`: eps, clip, until; NaN = none).
    ///
    /// # Errors
    /// [`NnError::DuplicateTensor`].
    pub fn save(&self, ckpt: &mut Checkpoint, prefix: &str) -> Result<()> {
        let d = self.dim();
        ckpt.put_f64(&format!("{prefix}.mean"), &[d], &self.mean)?;
        ckpt.put_f64(&format!("{prefix}.var"), &[d], &self.var)?;
        ckpt.put_u64(&format!("{prefix}.count"), &[1], &[self.count])?;
        let cfg = [
            self.eps,
            self.clip.map_or(f64::NAN, |c| c as f64),
            self.until.map_or(f64::NAN, |u| u as f64),
        ];
        ckpt.put_f64(&format!("{prefix}.config"), &[3], &cfg)
    }

    /// Restores statistics and configuration saved by [`RunningNorm::save`]; `dim` must match.
    ///
    /// # Errors
    /// Missing tensors, dtype or shape mismatches.
    pub fn load(&mut self, ckpt: &Checkpoint, prefix: &str) -> Result<()> {
        let d = self.dim();
        let mean = ckpt.get_f64(&format!("{prefix}.mean"), &[d])?.to_vec();
        let var = ckpt.get_f64(&format!("{prefix}.var"), &[d])?.to_vec();
        let count = ckpt.get_u64(&format!("{prefix}.count"), &[1])?[0];
        let cfg = ckpt.get_f64(&format!("{prefix}.config"), &[3])?;
        if cfg[0].is_nan() || cfg[0] < 0.0 {
            return Err(NnError::Malformed(format!(
                "`{prefix}.config`: eps {} is not >= 0",
                cfg[0]
            )));
        }
        self.mean = mean;
        self.var = var;
        self.count = count;
        self.eps = cfg[0];
        self.clip = (!cfg[1].is_nan()).then_some(cfg[1] as f32);
        self.until = (!cfg[2].is_nan()).then_some(cfg[2] as u64);
        self.refresh();
        Ok(())
    }
}
