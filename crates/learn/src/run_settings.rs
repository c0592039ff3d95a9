//! A run's settings, kept by every resume: what `haic train --resume` continues with, what it
//! lets a user change (explicitly, `--override key=value`), and the record of each resume.
//!
//! Most of a run's settings already travel in its checkpoint's metadata (task config, PPO
//! hyper-parameters, the policy contract with its residual and feedforward terms, stage 1's and
//! stage 2's configs, the seed). [`RunSettings`] holds the rest: the number of envs, the
//! checkpoint, pruning and evaluation cadences, the start-frame sampling, and the history of
//! resumes. [`RunValues`] puts all of them side by side under the `haic train` flag names, so the
//! command line can refuse a flag that disagrees with the run and name the run's value.
//!
//! Overridable on resume ([`OVERRIDABLE`]): `envs` (a new number of envs starts fresh episodes:
//! the saved ones cannot be split or extended), `mini_batches`, `checkpoint_every`,
//! `keep_checkpoints`, `eval_every`, and `env_state=fresh` (continue a checkpoint that holds no
//! env state, or drop the one it holds, with fresh episodes). Each override is recorded with the
//! iteration it took effect ([`ResumeRecord`]), in every later checkpoint and in `config.toml`.

use serde::{Deserialize, Serialize};

use crate::checkpoint::CheckpointMeta;
use crate::LearnError;

/// The settings of a run that its other configs do not hold (module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSettings {
    /// Parallel environments `N`.
    pub num_envs: usize,
    /// Checkpoint every this many iterations (0 = only at the end).
    pub checkpoint_every: u64,
    /// Keep only the newest this many checkpoints (`None` = all).
    pub keep_checkpoints: Option<usize>,
    /// Periodic frame-0 evaluation every this many iterations (0 = never).
    pub eval_every: u64,
    /// Episodes of each periodic evaluation (absent in settings saved before it: 1).
    #[serde(default = "one")]
    pub eval_episodes: usize,
    /// Their physics (absent: `nominal`, the earlier single-episode protocol).
    #[serde(default = "nominal")]
    pub eval_physics: crate::Physics,
    /// Adaptive start-frame sampling (`None` = uniform random starts).
    pub start_sampling: Option<haic_env::StartSamplingConfig>,
    /// Every resume of this run, oldest first.
    #[serde(default)]
    pub resumes: Vec<ResumeRecord>,
}

/// One resume.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResumeRecord {
    /// The checkpoint's iteration: the first resumed iteration is this + 1.
    pub at_iteration: u64,
    /// Threads of the resumed invocation (results do not depend on them).
    pub threads: usize,
    /// Whether the envs continued from their saved state (false: fresh episodes).
    pub exact: bool,
    /// Settings changed from that iteration on.
    #[serde(default)]
    pub overrides: Vec<Override>,
}

/// One setting changed on a resume.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Override {
    /// The `haic train` flag's name without dashes, underscores for hyphens (`envs`).
    pub key: String,
    /// The run's value before.
    pub from: String,
    /// The value from this resume on.
    pub to: String,
}

/// Keys `--override` accepts.
pub const OVERRIDABLE: [&str; 7] = [
    "envs",
    "mini_batches",
    "checkpoint_every",
    "keep_checkpoints",
    "eval_every",
    "eval_episodes",
    "env_state",
];

/// Splits `key=value` (hyphens in the key read as underscores) and checks the key.
///
/// # Errors
/// [`LearnError::Config`] naming the text and the keys accepted.
pub fn parse_override(text: &str) -> Result<(String, String), LearnError> {
    let Some((k, v)) = text.split_once('=') else {
        return Err(LearnError::Config(format!(
            "--override {text}: expected KEY=VALUE with KEY one of {}",
            OVERRIDABLE.join(", ")
        )));
    };
    let k = k.trim().replace('-', "_");
    if !OVERRIDABLE.contains(&k.as_str()) {
        return Err(LearnError::Config(format!(
            "--override {text}: `{k}` cannot be changed on a resume (it is fixed for the run's life); keys that can: {}",
            OVERRIDABLE.join(", ")
        )));
    }
    Ok((k, v.trim().to_string()))
}

fn one() -> usize {
    1
}

fn nominal() -> crate::Physics {
    crate::Physics::Nominal
}

fn positive(key: &str, v: &str, allow_zero: bool) -> Result<u64, LearnError> {
    match v.parse::<u64>() {
        Ok(x) if x > 0 || allow_zero => Ok(x),
        _ => Err(LearnError::Config(format!(
            "--override {key}={v}: expected a whole number {}",
            if allow_zero { "≥ 0" } else { "≥ 1" }
        ))),
    }
}

impl RunSettings {
    /// A fresh run's settings, from its configuration.
    pub fn of(cfg: &crate::runners::config::TrainConfig) -> Self {
        RunSettings {
            num_envs: cfg.num_envs,
            checkpoint_every: cfg.checkpoint_every,
            keep_checkpoints: cfg.keep_checkpoints,
            eval_every: cfg.eval_every,
            eval_episodes: cfg.eval_episodes,
            eval_physics: cfg.eval_physics,
            start_sampling: cfg.start_sampling,
            resumes: Vec::new(),
        }
    }

    /// Applies `key = value` ([`parse_override`]) to these settings and to the run's
    /// `mini_batches`; returns the record (`from` → `to`). `env_state` is handled by the trainer.
    ///
    /// # Errors
    /// [`LearnError::Config`] on a value out of its domain or an unknown key.
    pub fn apply(
        &mut self,
        mini_batches: &mut usize,
        key: &str,
        value: &str,
    ) -> Result<Override, LearnError> {
        let rec = |from: String| Override {
            key: key.to_string(),
            from,
            to: value.to_string(),
        };
        Ok(match key {
            "envs" => {
                let from = self.num_envs.to_string();
                self.num_envs = positive(key, value, false)? as usize;
                rec(from)
            }
            "mini_batches" => {
                let from = mini_batches.to_string();
                *mini_batches = positive(key, value, false)? as usize;
                rec(from)
            }
            "checkpoint_every" => {
                let from = self.checkpoint_every.to_string();
                self.checkpoint_every = positive(key, value, true)?;
                rec(from)
            }
            "keep_checkpoints" => {
                let from = self
                    .keep_checkpoints
                    .map_or("all".into(), |k| k.to_string());
                self.keep_checkpoints = Some(positive(key, value, false)? as usize);
                rec(from)
            }
            "eval_every" => {
                let from = self.eval_every.to_string();
                self.eval_every = positive(key, value, true)?;
                rec(from)
            }
            "eval_episodes" => {
                let from = self.eval_episodes.to_string();
                self.eval_episodes = positive(key, value, false)? as usize;
                rec(from)
            }
            other => {
                return Err(LearnError::Config(format!(
                    "--override {other}: not a setting of the run ({})",
                    OVERRIDABLE.join(", ")
                )))
            }
        })
    }
}

/// A run's settings under the `haic train` flag names, as canonical text (`on`/`off`, numbers
/// as Rust prints them): the same form from a checkpoint ([`RunValues::of_run`]) and from a
/// command line's configuration ([`RunValues::of_config`]), so a flag is compared by meaning.
#[derive(Clone, Debug, PartialEq)]
pub struct RunValues(pub Vec<(&'static str, String)>);

fn on_off(b: bool) -> String {
    if b { "on" } else { "off" }.to_string()
}

fn off_or(x: f64) -> String {
    if x == 0.0 {
        "off".into()
    } else {
        format!("{x}")
    }
}

impl RunValues {
    /// The value of `key`, if the run has one.
    pub fn get(&self, key: &str) -> Option<&str> {
        self.0
            .iter()
            .find(|(k, _)| *k == key)
            .map(|(_, v)| v.as_str())
    }

    /// A checkpoint's values (`settings`: its [`RunSettings`], absent in checkpoints written
    /// before them, whose cadences then have no value).
    pub fn of_run(meta: &CheckpointMeta) -> Self {
        let c = &meta.contract;
        let stage = if meta.stage2.is_some() {
            "finetune"
        } else if meta.stage1.is_some() {
            "distill"
        } else {
            "teacher"
        };
        let variant = meta
            .stage2
            .as_ref()
            .map(|s| s.world_model.variant)
            .or(meta.stage1.as_ref().map(|s| s.world_model.variant));
        let mut v = vec![
            ("task", c.task.clone()),
            ("stage", stage.to_string()),
            ("seed", meta.state.seed.to_string()),
            ("mini_batches", meta.ppo.num_mini_batches.to_string()),
            (
                "actor_obs",
                if c.actor_input == ["policy"] {
                    "policy"
                } else {
                    "privileged"
                }
                .to_string(),
            ),
            ("residual", on_off(c.residual_actions)),
            ("gravity_ff", on_off(c.reference_gravity)),
            ("grip_ff", off_or(c.reference_grip_n)),
            ("pregrasp", off_or(c.reference_pregrasp_s)),
            ("init_std", format!("{}", meta.ppo.init_noise_std)),
            (
                "step_mask",
                meta.ppo
                    .ignore_steps_upto
                    .map_or("off".into(), |k| k.to_string()),
            ),
            ("priv_encoder", on_off(meta.ppo.priv_encoder.is_some())),
        ];
        if let Some(s1) = &meta.stage1 {
            v.push((
                "distill_loss",
                format!("{:?}", s1.distill.loss).to_lowercase(),
            ));
        }
        if let Some(w) = variant {
            v.push(("variant", w.as_str().to_string()));
        }
        if let Some(r) = &meta.run {
            v.extend([
                ("envs", r.num_envs.to_string()),
                ("checkpoint_every", r.checkpoint_every.to_string()),
                (
                    "keep_checkpoints",
                    r.keep_checkpoints.map_or("all".into(), |k| k.to_string()),
                ),
                ("eval_every", r.eval_every.to_string()),
                ("eval_episodes", r.eval_episodes.to_string()),
                (
                    "start_sampling",
                    if r.start_sampling.is_some() {
                        "adaptive"
                    } else {
                        "uniform"
                    }
                    .to_string(),
                ),
            ]);
        }
        RunValues(v)
    }

    /// The values a command line asks for (`stage` as given to `haic train --stage`).
    pub fn of_config(cfg: &crate::runners::config::TrainConfig, stage: &str) -> Self {
        let mut v = vec![
            ("task", cfg.task.clone()),
            ("stage", stage.to_string()),
            ("seed", cfg.seed.to_string()),
            ("mini_batches", cfg.ppo.num_mini_batches.to_string()),
            (
                "actor_obs",
                if cfg.actor_policy_only {
                    "policy"
                } else {
                    "privileged"
                }
                .to_string(),
            ),
            ("residual", on_off(cfg.residual_actions)),
            ("gravity_ff", on_off(cfg.gravity_ff)),
            ("grip_ff", off_or(cfg.grip_ff_n)),
            ("pregrasp", off_or(cfg.pregrasp_s)),
            ("init_std", format!("{}", cfg.ppo.init_noise_std)),
            (
                "step_mask",
                cfg.ppo
                    .ignore_steps_upto
                    .map_or("off".into(), |k| k.to_string()),
            ),
            ("priv_encoder", on_off(cfg.ppo.priv_encoder.is_some())),
            ("envs", cfg.num_envs.to_string()),
            ("checkpoint_every", cfg.checkpoint_every.to_string()),
            (
                "keep_checkpoints",
                cfg.keep_checkpoints.map_or("all".into(), |k| k.to_string()),
            ),
            ("eval_every", cfg.eval_every.to_string()),
            ("eval_episodes", cfg.eval_episodes.to_string()),
            (
                "start_sampling",
                if cfg.start_sampling.is_some() {
                    "adaptive"
                } else {
                    "uniform"
                }
                .to_string(),
            ),
        ];
        if let Some(s1) = &cfg.stage1 {
            v.push((
                "distill_loss",
                format!("{:?}", s1.distill.loss).to_lowercase(),
            ));
            v.push(("variant", s1.world_model.variant.as_str().to_string()));
        }
        RunValues(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> RunSettings {
        RunSettings {
            num_envs: 8,
            checkpoint_every: 5,
            keep_checkpoints: Some(3),
            eval_every: 10,
            eval_episodes: 4,
            eval_physics: crate::Physics::Randomized,
            start_sampling: None,
            resumes: Vec::new(),
        }
    }

    #[test]
    fn overrides_parse_apply_and_refuse_what_a_resume_cannot_change() {
        assert_eq!(
            parse_override("envs=128").unwrap(),
            ("envs".into(), "128".into())
        );
        assert_eq!(
            parse_override("checkpoint-every = 50").unwrap(),
            ("checkpoint_every".into(), "50".into())
        );
        let e = parse_override("seed=4").unwrap_err().to_string();
        assert!(
            e.contains("seed") && e.contains("cannot be changed") && e.contains("envs"),
            "{e}"
        );
        assert!(parse_override("envs")
            .unwrap_err()
            .to_string()
            .contains("KEY=VALUE"));
        let (mut s, mut mb) = (settings(), 2usize);
        let o = s.apply(&mut mb, "envs", "128").unwrap();
        assert_eq!(
            (o.from.as_str(), o.to.as_str(), s.num_envs),
            ("8", "128", 128)
        );
        let o = s.apply(&mut mb, "mini_batches", "4").unwrap();
        assert_eq!((o.from.as_str(), mb), ("2", 4));
        assert_eq!(s.apply(&mut mb, "keep_checkpoints", "2").unwrap().from, "3");
        s.apply(&mut mb, "eval_every", "0").unwrap();
        assert_eq!(s.eval_every, 0);
        let e = s.apply(&mut mb, "envs", "0").unwrap_err().to_string();
        assert!(e.contains("envs=0") && e.contains("≥ 1"), "{e}");
        assert!(s.apply(&mut mb, "checkpoint_every", "-1").is_err());
    }

    #[test]
    fn a_run_and_a_command_line_agree_on_the_form_of_their_values() {
        let spec =
            haic_env::TaskSpec::builtin("default", &haic_env::spec::default_data_root()).unwrap();
        let mut cfg = crate::runners::config::TrainConfig::new("default", "/tmp/x");
        cfg.num_envs = 8;
        cfg.grip_ff_n = 10.0;
        cfg.residual_actions = true;
        cfg.checkpoint_every = 5;
        cfg.keep_checkpoints = Some(3);
        let mut contract = crate::checkpoint::PolicyContract::teacher(&spec, &cfg.ppo);
        contract.residual_actions = true;
        contract.reference_grip_n = 10.0;
        let meta = CheckpointMeta {
            contract,
            task_config: spec.cfg.clone(),
            ppo: cfg.ppo.clone(),
            state: crate::checkpoint::TrainState {
                iteration: 3,
                env_steps: 0,
                seed: 0,
                num_envs: 8,
                wall_s: 0.0,
                start_failures: Vec::new(),
            },
            writer: String::new(),
            stage1: None,
            stage2: None,
            run: Some(RunSettings {
                num_envs: 8,
                checkpoint_every: 5,
                keep_checkpoints: Some(3),
                eval_every: 0,
                eval_episodes: 4,
                eval_physics: crate::Physics::Randomized,
                start_sampling: None,
                resumes: Vec::new(),
            }),
        };
        let (run, line) = (
            RunValues::of_run(&meta),
            RunValues::of_config(&cfg, "teacher"),
        );
        assert_eq!(run, line, "the same settings read the same from both sides");
        assert_eq!(run.get("grip_ff"), Some("10"));
        assert_eq!(run.get("envs"), Some("8"));
        cfg.num_envs = 16;
        assert_eq!(
            RunValues::of_config(&cfg, "teacher").get("envs"),
            Some("16")
        );
    }
}
