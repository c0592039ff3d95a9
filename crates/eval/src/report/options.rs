//! The settings of a report ([`ReportOptions`]): runs, output folder, the evaluation protocol.

use std::path::PathBuf;

use haic_learn::Physics;

/// Settings of [`report()`](crate::report::report).
#[derive(Clone, Debug)]
pub struct ReportOptions {
    /// Run folders (`config.toml`, `log.csv`, `checkpoints/`).
    pub runs: Vec<PathBuf>,
    /// Output folder (created).
    pub out: PathBuf,
    /// Episodes per run.
    pub episodes: usize,
    /// Nominal or randomized physics.
    pub physics: Physics,
    /// Task to evaluate every run on (name or `.toml`); `None` = each run's own.
    pub task: Option<String>,
    /// Clip data root.
    pub data_root: PathBuf,
    /// Seed of the evaluation environments (matters under randomized physics only).
    pub seed: u64,
    /// Threads (0 = all cores).
    pub threads: usize,
    /// Episodes run side by side.
    pub parallel: usize,
}

impl ReportOptions {
    /// Defaults: 64 episodes, randomized physics (the table protocol), each run's task, seed 0, all cores, 16 side by side.
    pub fn new(runs: Vec<PathBuf>, out: impl Into<PathBuf>) -> Self {
        ReportOptions {
            runs,
            out: out.into(),
            episodes: 64,
            physics: Physics::Randomized,
            task: None,
            data_root: haic_env::spec::default_data_root(),
            seed: 0,
            threads: 0,
            parallel: 16,
        }
    }
}
