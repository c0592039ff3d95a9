//! What a training run carries from one iteration to the next besides its networks: saved in
//! every checkpoint so that a resumed run continues exactly (`haic train --resume`).
//!
//! A checkpoint's networks, normalizers, Adam moments and adapted learning rate, its counters,
//! the adaptive start sampler's EMAs (`TrainState::start_failures`, JSON with exact float
//! round-trips) and the best evaluation (`RUN/best/record.json`) were saved before. The learner's
//! random streams are re-seeded every iteration from `(seed, iteration)`, so they need nothing.
//! What this adds, as one `postcard` blob (`resume.state` and `resume.state_len`, bytes packed
//! as `meta.json`'s, `checkpoint::put_bytes`):
//! * every env between two steps ([`haic_env::VecEnvState`]: MuJoCo's integration state, the
//!   env's random stream, the episode's bookkeeping, the next observations);
//! * the rollout's per-env episode step counters ([`crate::storage::Rollout::env_steps`], which the
//!   step mask reads);
//! * stage 1's or stage 2's per-env state ([`PerEnvState`]).
//!
//! A checkpoint without it (written before this format) cannot continue exactly: the trainer
//! refuses it naming what is missing unless the user asks for fresh episodes
//! (`--override env_state=fresh`, [`crate::run_settings`]).

use haic_env::VecEnvState;
use serde::{Deserialize, Serialize};

use crate::world_model::ProprioHistory;
use crate::LearnError;

/// Version of [`ResumeState`]'s layout; a checkpoint with another version is refused by name.
pub const RESUME_STATE_VERSION: u32 = 1;

/// Tensor name in the checkpoint (its byte count under `<name>_len`).
pub const TENSOR: &str = "resume.state";

/// Per-env state of stage 1 or stage 2.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PerEnvState {
    /// 1 where the env's current observation is its episode's first `[N]`.
    pub env_first: Vec<u8>,
    /// The `rma` variant's history rings (absent for the other variants).
    pub history: Option<ProprioHistory>,
}

/// Everything a run carries across iterations that its networks do not hold (module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ResumeState {
    /// [`RESUME_STATE_VERSION`].
    pub version: u32,
    /// The environments.
    pub envs: VecEnvState,
    /// [`crate::storage::Rollout::env_steps`] `[N]`.
    pub rollout_env_steps: Vec<u32>,
    /// Stage 1's or stage 2's per-env state.
    pub stage: Option<PerEnvState>,
}

impl ResumeState {
    /// The blob's bytes.
    ///
    /// # Errors
    /// [`LearnError::Format`] if serialization fails.
    pub fn to_bytes(&self) -> Result<Vec<u8>, LearnError> {
        postcard::to_stdvec(self).map_err(|e| LearnError::Format {
            what: "resume state".into(),
            message: e.to_string(),
        })
    }

    /// Parses [`ResumeState::to_bytes`]; `what` names the checkpoint in errors.
    ///
    /// # Errors
    /// [`LearnError::Format`] on malformed bytes or another layout version.
    pub fn from_bytes(bytes: &[u8], what: &str) -> Result<Self, LearnError> {
        let s: ResumeState = postcard::from_bytes(bytes).map_err(|e| LearnError::Format {
            what: format!("{what}: resume state"),
            message: e.to_string(),
        })?;
        if s.version != RESUME_STATE_VERSION {
            return Err(LearnError::Format {
                what: format!("{what}: resume state"),
                message: format!(
                    "layout version {}, this build reads {RESUME_STATE_VERSION}",
                    s.version
                ),
            });
        }
        Ok(s)
    }
}
