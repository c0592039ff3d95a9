//! A run's settings under the `haic train` flag names ([`RunValues`]), from a checkpoint and
//! from a command line in the same canonical form, so the CLI can refuse a flag on a resume
//! that disagrees with the run and name the run's value.

use crate::checkpoint::CheckpointMeta;

/// A run's settings under the `haic train` flag names, as canonical text (`on`/`off`, numbers
/// as Rust prints them): the same form from a checkpoint ([`RunValues::of_run`]) and from a
/// command line's configuration ([`RunValues::of_config`]), so a flag is compared by meaning.
#[derive(Clone, Debug, PartialEq)]
pub struct RunValues(pub Vec<(&'static str, String)>);

fn on_off(b: bool) -> String {
    if b { "on" } else { "off" }.to_string()
}

/// `off` for 0, else the number as `haic train` prints it (`--grip-ff 10`).
pub(crate) fn off_or(x: f64) -> String {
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
        let wm = meta
            .stage2
            .as_ref()
            .map(|s| &s.world_model)
            .or(meta.stage1.as_ref().map(|s| &s.world_model));
        if let Some(wm) = wm {
            v.push(("wm_target_scale", target_scale(&wm.object_target_scale)));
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
            v.push((
                "wm_target_scale",
                target_scale(&s1.world_model.object_target_scale),
            ));
        }
        RunValues(v)
    }
}

/// `--wm-target-scale`'s value as the CLI takes it (`none` when unset).
fn target_scale(s: &[f64]) -> String {
    if s.is_empty() {
        "none".into()
    } else {
        s.iter().map(f64::to_string).collect::<Vec<_>>().join(",")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run_settings::RunSettings;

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
                clip_failures: Vec::new(),
                env_clips: Vec::new(),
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
