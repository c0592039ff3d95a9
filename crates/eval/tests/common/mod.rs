//! Set-ups shared by the eval crate's integration tests.

use std::path::{Path, PathBuf};

/// One PPO iteration of `task` on 2 envs with `seed`, checkpointed every iteration: a real run
/// folder at `dir`; returns its checkpoint.
pub fn tiny_run(task: &str, dir: &Path, seed: u64) -> PathBuf {
    let cfg = haic_learn::TrainConfig {
        num_envs: 2,
        iterations: Some(1),
        seed,
        checkpoint_every: 1,
        threads: 1,
        ..haic_learn::TrainConfig::new(task, dir)
    };
    haic_learn::train(cfg, &mut |_| {}).unwrap().checkpoint
}
