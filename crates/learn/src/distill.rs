//! Distillation of the student's actor from the teacher's (the `λ_distill` term of paper Eq. 4).
//!
//! Two losses over a batch of `rows` samples and `A` = 23 actions, teacher quantities constant:
//!
//! * [`DistillLoss::Mse`] (default, the authors' code): `L = 1/(rows·A) Σ (μ_S − μ_T)²`,
//!   element mean over the action means; `∂L/∂μ_S = 2(μ_S − μ_T)/(rows·A)`. The student's σ is
//!   not trained; [`Distiller::follow_teacher_std`] copies the teacher's (the authors copy it at
//!   save).
//! * [`DistillLoss::Kl`] (the paper's text): `L = 1/rows Σ_rows KL(π_S ‖ π_T)` with diagonal
//!   Gaussians, `KL = Σ_j log(σ_T,j/σ_S,j) + (σ_S,j² + (μ_S,j − μ_T,j)²)/(2σ_T,j²) − ½`;
//!   `∂L/∂μ_S = (μ_S − μ_T)/(rows·σ_T²)`, `∂L/∂log σ_S,j = σ_S,j²/σ_T,j² − 1` (σ state-independent).
//!   Both the mean and `log σ_S` are trained.
//!
//! The student reads `policy ++ latent`; in stage 1 the latent is the teacher's own
//! `priv_feature` (the authors' `distill_with_priv_pred=False`). Its own Adam (lr 3e-4), no
//! gradient clipping (the authors'). Units: actions in action units (the env's `[23]` action
//! vector), σ likewise.

use haic_nn::{Adam, Checkpoint, Params, Rng, Tape};
use serde::{Deserialize, Serialize};

use crate::modules::StudentActor;
use crate::LearnError;

/// Which divergence the student minimizes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DistillLoss {
    /// Element-mean squared error between the action means (the authors' code).
    Mse,
    /// `KL(π_S ‖ π_T)` of the diagonal Gaussians, batch mean (the paper's Eq. 4).
    Kl,
}

/// Distillation hyper-parameters; missing fields take the default, unknown ones are refused.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DistillConfig {
    /// The loss. Default `mse` (code); `kl` is the paper's form.
    pub loss: DistillLoss,
    /// Adam learning rate of the student, per step. Default 3e-4 (code: separate Adam at 3e-4).
    pub learning_rate: f32,
    /// λ_distill, the loss weight, dimensionless. Default 1.0 (paper: all λ = 1).
    pub lambda: f32,
}

impl Default for DistillConfig {
    fn default() -> Self {
        DistillConfig {
            loss: DistillLoss::Mse,
            learning_rate: 3e-4,
            lambda: 1.0,
        }
    }
}

impl DistillConfig {
    /// Checks every value's domain.
    ///
    /// # Errors
    /// [`LearnError::Config`] naming the field.
    pub fn validate(&self) -> Result<(), LearnError> {
        if !(self.learning_rate.is_finite() && self.learning_rate > 0.0) {
            return Err(LearnError::Config(format!(
                "distill: `learning_rate` must be > 0, got {}",
                self.learning_rate
            )));
        }
        if !(self.lambda.is_finite() && self.lambda >= 0.0) {
            return Err(LearnError::Config(format!(
                "distill: `lambda` must be finite and >= 0, got {}",
                self.lambda
            )));
        }
        Ok(())
    }
}

/// What one distillation step measured (before its optimizer step).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct DistillStats {
    /// The configured loss (without λ).
    pub loss: f64,
    /// Element-mean squared error of the action means (the MSE loss, reported under both).
    pub action_mse: f64,
}

/// The student's actor with its optimizer and the distillation loss.
#[derive(Clone, Debug)]
pub struct Distiller {
    cfg: DistillConfig,
    /// The student being distilled.
    pub student: StudentActor,
    adam: Adam,
    tape: Tape,
    dmean: Vec<f32>,
    updates: u64,
}

impl Distiller {
    /// Wraps `student` with a fresh Adam over its MLP (and, under KL, its `log σ`).
    ///
    /// # Errors
    /// [`LearnError::Config`] on an invalid config.
    pub fn new(
        cfg: DistillConfig,
        student: StudentActor,
        threads: usize,
    ) -> Result<Self, LearnError> {
        cfg.validate()?;
        let adam = Adam::for_groups(&Self::groups_of(&cfg, &student), cfg.learning_rate);
        Ok(Distiller {
            cfg,
            student,
            adam,
            tape: Tape::new(threads),
            dmean: Vec::new(),
            updates: 0,
        })
    }

    fn groups_of<'a>(cfg: &DistillConfig, s: &'a StudentActor) -> Vec<&'a Params> {
        match cfg.loss {
            DistillLoss::Mse => vec![&s.mlp.params],
            DistillLoss::Kl => vec![&s.mlp.params, &s.dist.log_std],
        }
    }

    /// The hyper-parameters.
    pub fn config(&self) -> &DistillConfig {
        &self.cfg
    }

    /// Optimizer steps taken.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// Under [`DistillLoss::Mse`], sets the student's `log σ` to the teacher's `[act]` (no-op
    /// under KL, where σ is learned).
    pub fn follow_teacher_std(&mut self, teacher_log_std: &[f32]) {
        if self.cfg.loss == DistillLoss::Mse {
            self.student
                .dist
                .log_std
                .values
                .copy_from_slice(teacher_log_std);
        }
    }

    fn check(
        &self,
        x: &[f32],
        mu_t: &[f32],
        sigma_t: &[f32],
        rows: usize,
    ) -> Result<(), LearnError> {
        let (d, a) = (self.student.in_dim(), self.student.act_dim());
        if rows == 0 || x.len() != rows * d || mu_t.len() != rows * a || sigma_t.len() != a {
            return Err(LearnError::Config(format!(
                "distill batch: input {}, teacher mean {}, teacher σ {} numbers for {rows} rows of {d} / {a} / [{a}]",
                x.len(),
                mu_t.len(),
                sigma_t.len()
            )));
        }
        if sigma_t.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
            return Err(LearnError::Config(
                "distill: teacher σ must be positive".into(),
            ));
        }
        Ok(())
    }

    /// The loss of a batch and, with `grads`, the student's gradients (zeroed first, λ
    /// applied). `x` `[rows, P + L]`, `mu_t` `[rows, A]`, `sigma_t` `[A]`.
    fn run(
        &mut self,
        x: &[f32],
        mu_t: &[f32],
        sigma_t: &[f32],
        rows: usize,
        grads: bool,
    ) -> DistillStats {
        let a = self.student.act_dim();
        let mu_s = self.student.forward(&mut self.tape, x, rows);
        let n = (rows * a) as f64;
        let sse: f64 = mu_s
            .iter()
            .zip(mu_t)
            .map(|(&s, &t)| ((s - t) as f64).powi(2))
            .sum();
        let action_mse = sse / n;
        let sigma_s = self.student.dist.std();
        let loss = match self.cfg.loss {
            DistillLoss::Mse => action_mse,
            DistillLoss::Kl => {
                let mut per_row = 0f64;
                for j in 0..a {
                    let (ss, st) = (sigma_s[j] as f64, sigma_t[j] as f64);
                    per_row += (st / ss).ln() + ss * ss / (2.0 * st * st) - 0.5;
                }
                let quad: f64 = mu_s
                    .chunks_exact(a)
                    .zip(mu_t.chunks_exact(a))
                    .map(|(s, t)| {
                        (0..a)
                            .map(|j| {
                                ((s[j] - t[j]) as f64).powi(2) / (2.0 * (sigma_t[j] as f64).powi(2))
                            })
                            .sum::<f64>()
                    })
                    .sum();
                per_row + quad / rows as f64
            }
        };
        if grads {
            let lam = self.cfg.lambda;
            self.dmean.resize(rows * a, 0.0);
            for (k, (g, (&s, &t))) in self.dmean.iter_mut().zip(mu_s.iter().zip(mu_t)).enumerate() {
                *g = match self.cfg.loss {
                    DistillLoss::Mse => lam * 2.0 * (s - t) / (rows * a) as f32,
                    DistillLoss::Kl => {
                        lam * (s - t) / (rows as f32 * sigma_t[k % a] * sigma_t[k % a])
                    }
                };
            }
            self.student.mlp.params.zero_grad();
            self.student.dist.log_std.zero_grad();
            self.student.backward(&mut self.tape, &self.dmean);
            if self.cfg.loss == DistillLoss::Kl {
                for (j, g) in self.student.dist.log_std.grads.iter_mut().enumerate() {
                    *g = lam * ((sigma_s[j] / sigma_t[j]).powi(2) - 1.0);
                }
            }
        }
        DistillStats { loss, action_mse }
    }

    /// The loss of a batch without touching gradients or weights (see [`Distiller::step`]).
    ///
    /// # Errors
    /// [`LearnError::Config`] on wrong lengths or a non-positive teacher σ.
    pub fn evaluate(
        &mut self,
        x: &[f32],
        mu_t: &[f32],
        sigma_t: &[f32],
        rows: usize,
    ) -> Result<DistillStats, LearnError> {
        self.check(x, mu_t, sigma_t, rows)?;
        Ok(self.run(x, mu_t, sigma_t, rows, false))
    }

    /// Fills the student's gradients for the batch (no step); used by the finite-difference test.
    ///
    /// # Errors
    /// As [`Distiller::evaluate`].
    pub fn compute_gradients(
        &mut self,
        x: &[f32],
        mu_t: &[f32],
        sigma_t: &[f32],
        rows: usize,
    ) -> Result<DistillStats, LearnError> {
        self.check(x, mu_t, sigma_t, rows)?;
        Ok(self.run(x, mu_t, sigma_t, rows, true))
    }

    /// One Adam step of the student toward the teacher on a batch: `x` `[rows, P + L]` the
    /// student's input (normalized policy ++ latent), `mu_t` `[rows, A]` the teacher's action
    /// means (the full action: reference included for a residual teacher), `sigma_t` `[A]` its σ.
    ///
    /// # Errors
    /// As [`Distiller::evaluate`]; [`LearnError::Diverged`] on a non-finite loss or weight.
    pub fn step(
        &mut self,
        x: &[f32],
        mu_t: &[f32],
        sigma_t: &[f32],
        rows: usize,
    ) -> Result<DistillStats, LearnError> {
        let st = self.compute_gradients(x, mu_t, sigma_t, rows)?;
        if !st.loss.is_finite() {
            return Err(LearnError::Diverged {
                iteration: self.updates,
                message: format!("distillation loss {}", st.loss),
            });
        }
        let cfg = self.cfg.clone();
        let s = &mut self.student;
        match cfg.loss {
            DistillLoss::Mse => self.adam.step(&mut [&mut s.mlp.params]),
            DistillLoss::Kl => self
                .adam
                .step(&mut [&mut s.mlp.params, &mut s.dist.log_std]),
        }
        self.updates += 1;
        if s.mlp
            .params
            .values
            .iter()
            .chain(&s.dist.log_std.values)
            .any(|v| !v.is_finite())
        {
            return Err(LearnError::Diverged {
                iteration: self.updates,
                message: "non-finite student weight".into(),
            });
        }
        Ok(st)
    }

    /// Writes the student (`{p}.*`, see [`StudentActor::save`]), `{p}.adam` and `{p}.updates`.
    ///
    /// # Errors
    /// Duplicate tensor names.
    pub fn save(&self, ckpt: &mut Checkpoint, p: &str) -> Result<(), LearnError> {
        self.student.save(ckpt, p)?;
        self.adam.save(ckpt, &format!("{p}.adam"))?;
        ckpt.put_u64(&format!("{p}.updates"), &[1], &[self.updates])?;
        Ok(())
    }

    /// Restores a distiller written by [`Distiller::save`] under `cfg`.
    ///
    /// # Errors
    /// Missing or mis-shaped tensors (an Adam state of the other loss's parameter count).
    pub fn load(
        cfg: DistillConfig,
        ckpt: &Checkpoint,
        p: &str,
        threads: usize,
    ) -> Result<Self, LearnError> {
        let student = StudentActor::from_checkpoint(ckpt, p)?;
        let mut d = Self::new(cfg, student, threads)?;
        d.adam.load(ckpt, &format!("{p}.adam"))?;
        d.updates = ckpt.get_u64(&format!("{p}.updates"), &[1])?[0];
        Ok(d)
    }
}

/// A random batch for tests and benchmarks: `x` `[rows, d]` and `mu_t` `[rows, a]` in ±1.
pub fn random_batch(rows: usize, d: usize, a: usize, rng: &mut Rng) -> (Vec<f32>, Vec<f32>) {
    let mut x = vec![0f32; rows * d];
    let mut mu = vec![0f32; rows * a];
    rng.fill_uniform(&mut x, -1.0, 1.0);
    rng.fill_uniform(&mut mu, -1.0, 1.0);
    (x, mu)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn distiller(loss: DistillLoss, seed: u64) -> Distiller {
        let mut rng = Rng::new(seed);
        let s = StudentActor::new(6, 4, &[16, 12], 5, 0.7, &mut rng).unwrap();
        Distiller::new(
            DistillConfig {
                loss,
                ..Default::default()
            },
            s,
            1,
        )
        .unwrap()
    }

    #[test]
    fn gradients_match_finite_differences_for_both_losses() {
        for loss in [DistillLoss::Mse, DistillLoss::Kl] {
            let mut d = distiller(loss, 11);
            let mut rng = Rng::new(5);
            let rows = 7;
            let (x, mu) = random_batch(rows, 10, 5, &mut rng);
            let sig = [0.3f32, 0.5, 0.9, 1.2, 0.6];
            d.compute_gradients(&x, &mu, &sig, rows).unwrap();
            let g_mlp = d.student.mlp.params.grads.clone();
            let g_std = d.student.dist.log_std.grads.clone();
            let h = 1e-3f32;
            // f32 forward passes: differences below 1 % of the largest gradient are noise.
            let scale = g_mlp.iter().chain(&g_std).fold(0f32, |m, g| m.max(g.abs())) as f64;
            let mut worst = 0f64;
            let n = g_mlp.len();
            // Every 7th MLP parameter and every log σ (the latter only under KL).
            let idx: Vec<usize> = (0..n).step_by(7).chain((0..5).map(|j| n + j)).collect();
            for &i in &idx {
                let set = |d: &mut Distiller, v: f32| {
                    if i < n {
                        d.student.mlp.params.values[i] = v
                    } else {
                        d.student.dist.log_std.values[i - n] = v
                    }
                };
                let v0 = if i < n {
                    d.student.mlp.params.values[i]
                } else {
                    d.student.dist.log_std.values[i - n]
                };
                set(&mut d, v0 + h);
                let lp = d.evaluate(&x, &mu, &sig, rows).unwrap().loss;
                set(&mut d, v0 - h);
                let lm = d.evaluate(&x, &mu, &sig, rows).unwrap().loss;
                set(&mut d, v0);
                let fd = (lp - lm) / (2.0 * h as f64);
                let an = if i < n {
                    g_mlp[i] as f64
                } else if loss == DistillLoss::Kl {
                    g_std[i - n] as f64
                } else {
                    0.0
                };
                let err = (fd - an).abs() / (1e-2 * scale + fd.abs().max(an.abs()));
                worst = worst.max(err);
            }
            assert!(worst < 2e-2, "{loss:?}: worst relative FD error {worst}");
        }
    }

    #[test]
    fn mse_distillation_lowers_the_action_mean_error_on_a_fixed_batch() {
        let mut d = distiller(DistillLoss::Mse, 2);
        let mut rng = Rng::new(9);
        let (x, mu) = random_batch(32, 10, 5, &mut rng);
        let sig = [0.5f32; 5];
        let before = d.evaluate(&x, &mu, &sig, 32).unwrap().action_mse;
        for _ in 0..800 {
            d.step(&x, &mu, &sig, 32).unwrap();
        }
        let after = d.evaluate(&x, &mu, &sig, 32).unwrap().action_mse;
        assert!(after < 0.5 * before, "action-mean MSE {before} → {after}");
        assert_eq!(d.updates(), 800);
        // σ is not learned under MSE; it follows the teacher.
        assert_eq!(d.student.dist.log_std.values, vec![0.7f32.ln(); 5]);
        d.follow_teacher_std(&[0.1; 5]);
        assert_eq!(d.student.dist.log_std.values, vec![0.1; 5]);
        // Checkpoint round trip keeps weights, Adam and the step count.
        let mut ck = Checkpoint::new();
        d.save(&mut ck, "student").unwrap();
        let mut back = Distiller::load(DistillConfig::default(), &ck, "student", 1).unwrap();
        assert_eq!(back.student.mlp.params.values, d.student.mlp.params.values);
        assert_eq!(back.updates(), 800);
        let (a, b) = (
            back.step(&x, &mu, &sig, 32).unwrap(),
            d.step(&x, &mu, &sig, 32).unwrap(),
        );
        assert_eq!(a, b);
        assert_eq!(
            back.student.mlp.params.values, d.student.mlp.params.values,
            "a restored distiller steps bit for bit as the original"
        );
    }

    #[test]
    fn kl_distillation_moves_sigma_toward_the_teacher_and_config_is_typed() {
        let mut d = distiller(DistillLoss::Kl, 4);
        let mut rng = Rng::new(1);
        let (x, mu) = random_batch(16, 10, 5, &mut rng);
        let sig = [0.3f32; 5];
        let before = d.evaluate(&x, &mu, &sig, 16).unwrap().loss;
        for _ in 0..100 {
            d.step(&x, &mu, &sig, 16).unwrap();
        }
        let after = d.evaluate(&x, &mu, &sig, 16).unwrap().loss;
        assert!(after < before, "KL {before} → {after}");
        assert!(
            d.student.dist.std().iter().all(|&s| s < 0.7),
            "{:?}",
            d.student.dist.std()
        );
        let c: DistillConfig = toml::from_str("loss = \"kl\"").unwrap();
        assert_eq!(
            (c.loss, c.learning_rate, c.lambda),
            (DistillLoss::Kl, 3e-4, 1.0)
        );
        assert!(toml::from_str::<DistillConfig>("lr = 1.0")
            .unwrap_err()
            .to_string()
            .contains("lr"));
        let e = d.evaluate(&x, &mu, &[0.0; 5], 16).unwrap_err().to_string();
        assert!(e.contains("σ"), "{e}");
    }
}
