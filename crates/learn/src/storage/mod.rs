//! Storage of what the learners collect (rsl_rl's `storage/`), one concept per file.
//!
//! * [`rollout`] — the PPO rollout buffer, GAE and the mini-batch view.

pub mod rollout;

pub use rollout::{compute_gae, normalize_advantages, randperm, AdvantageNorm, MiniBatch, Rollout};
