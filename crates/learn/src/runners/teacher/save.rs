//! What a [`Trainer`] writes into its run folder besides `log.csv`: `config.toml` (the resolved
//! configuration) and the checkpoints (with their metadata and resume state).

use std::path::PathBuf;

use serde::Serialize;

use crate::algorithms::PpoConfig;
use crate::checkpoint::{
    put_bytes, save_checkpoint_with, to_toml_string, write_atomic, CheckpointMeta, PolicyContract,
};
use crate::resume_state::{ResumeState, RESUME_STATE_VERSION};
use crate::run_settings::RunSettings;
use crate::runners::config::TrainConfig;
use crate::runners::stage1::{Stage1, Stage1Config};
use crate::runners::stage2::{Stage2, Stage2Config};
use crate::threads::resolve_threads;
use crate::LearnError;

use super::Trainer;

impl Trainer {
    pub(super) fn write_config(&self, cfg: &TrainConfig) -> Result<(), LearnError> {
        #[derive(Serialize)]
        struct Resolved<'a> {
            task: &'a str,
            seed: u64,
            num_envs: usize,
            threads: usize,
            iterations: Option<u64>,
            minutes: Option<f64>,
            checkpoint_every: u64,
            data_root: String,
            resumed_at_iteration: Option<u64>,
            teacher: Option<String>,
            settings: &'a RunSettings,
            stage1: Option<&'a Stage1Config>,
            stage2: Option<&'a Stage2Config>,
            ppo: &'a PpoConfig,
            task_config: &'a haic_env::TaskConfig,
            contract: &'a PolicyContract,
        }
        let r = Resolved {
            task: &self.contract.task,
            seed: self.state.seed,
            num_envs: self.settings.num_envs,
            threads: resolve_threads(cfg.threads),
            iterations: cfg.iterations,
            minutes: cfg.minutes,
            checkpoint_every: self.settings.checkpoint_every,
            data_root: cfg.data_root.display().to_string(),
            resumed_at_iteration: cfg.resume.as_ref().map(|_| self.state.iteration),
            teacher: cfg.teacher.as_ref().map(|t| t.display().to_string()),
            settings: &self.settings,
            stage1: self.stage1.as_ref().map(|s| s.config()),
            stage2: self.stage2.as_ref().map(|s| s.config()),
            ppo: &self.ppo.cfg,
            task_config: &self.spec().cfg,
            contract: &self.contract,
        };
        let text = format!(
            "# Resolved configuration of this run (written by haic-learn).\n{}",
            to_toml_string(&r)?
        );
        write_atomic(&self.run_dir.join("config.toml"), text.as_bytes())
    }

    /// The checkpoint metadata for the current state.
    pub fn meta(&self) -> CheckpointMeta {
        CheckpointMeta {
            contract: self.contract.clone(),
            task_config: self.spec().cfg.clone(),
            ppo: self.ppo.cfg.clone(),
            state: self.state.clone(),
            writer: format!("haic-learn {}", env!("CARGO_PKG_VERSION")),
            stage1: self.stage1.as_ref().map(|s| s.config().clone()),
            stage2: self.stage2.as_ref().map(|s| s.config().clone()),
            run: Some(self.settings.clone()),
        }
    }

    /// Writes a checkpoint of the current state; returns its path. In stage 1 the world
    /// model's EMA copies first take the online adapters ([`Stage1::prepare_save`]).
    ///
    /// # Errors
    /// I/O.
    pub fn save(&mut self) -> Result<PathBuf, LearnError> {
        if let Some(s1) = self.stage1.as_mut() {
            s1.prepare_save()?;
        }
        let (s1, s2) = (self.stage1.as_ref(), self.stage2.as_ref());
        let resume = ResumeState {
            version: RESUME_STATE_VERSION,
            envs: self.venv.save_state(),
            rollout_env_steps: self.rollout.env_steps.clone(),
            stage: s1
                .map(Stage1::per_env_state)
                .or(s2.map(Stage2::per_env_state)),
        }
        .to_bytes()?;
        save_checkpoint_with(
            &self.run_dir.join("checkpoints"),
            &self.ppo,
            &self.meta(),
            &|ck| {
                if let Some(s) = s1 {
                    s.save(ck)?;
                }
                if let Some(s) = s2 {
                    s.save(ck)?;
                }
                put_bytes(ck, crate::resume_state::TENSOR, &resume)
            },
        )
    }
}
