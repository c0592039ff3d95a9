//! A run's settings, kept by every resume: what `haic train --resume` continues with, what it
//! lets a user change (explicitly, `--override key=value`), and the record of each resume.
//!
//! Most of a run's settings already travel in its checkpoint's metadata (task config, PPO
//! hyper-parameters, the policy contract with its residual and feedforward terms, stage 1's and
//! stage 2's configs, the seed). [`RunSettings`] holds the rest: the number of envs, the
//! checkpoint, pruning and evaluation cadences, the start-frame sampling, and the history of
//! resumes. [`crate::run_values::RunValues`] puts all of them side by side under the `haic train`
//! flag names, so the command line can refuse a flag that disagrees with the run and name the
//! run's value.
//!
//! Overridable on resume ([`OVERRIDABLE`]): `envs` (a new number of envs starts fresh episodes:
//! the saved ones cannot be split or extended), `mini_batches`, `checkpoint_every`,
//! `keep_checkpoints`, `eval_every`, `env_state=fresh` (continue a checkpoint that holds no
//! env state, or drop the one it holds, with fresh episodes), and `hand_shape` (the task's
//! `[sim] hand_shape`, `capsule` or `box`: continue a teacher with the other hand colliders, with
//! fresh episodes; every later checkpoint carries the changed task configuration), and `grip_ff`
//! (a residual teacher's grip feedforward, N per hand or `off`: the episodes continue, every later
//! checkpoint and its exported policy carry the new force), and `board_support_contacts` (the
//! task's `[sim] board_support_contacts`, `true` or `false`, with fresh episodes). Each override is recorded with the
//! iteration it took effect ([`ResumeRecord`]), in every later checkpoint and in `config.toml`.

use serde::{Deserialize, Serialize};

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
pub const OVERRIDABLE: [&str; 10] = [
    "envs",
    "mini_batches",
    "checkpoint_every",
    "keep_checkpoints",
    "eval_every",
    "eval_episodes",
    "env_state",
    "hand_shape",
    "grip_ff",
    "board_support_contacts",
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
    /// `mini_batches`; returns the record (`from` → `to`). `env_state` and `hand_shape` are
    /// handled by the trainer.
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
        assert_eq!(
            parse_override("hand-shape=box").unwrap(),
            ("hand_shape".into(), "box".into())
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
}
