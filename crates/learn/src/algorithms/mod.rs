//! Learning algorithms (rsl_rl's `algorithms/`), one concept per file.
//!
//! * [`ppo_config`] — PPO's hyper-parameters and learning-rate schedule ([`PpoConfig`]).
//! * [`ppo`] — the PPO learner: losses, hand-derived gradients, the update ([`Ppo`]).

pub mod ppo;
pub mod ppo_config;

pub use ppo::{LossParts, Ppo, UpdateStats};
pub use ppo_config::{adaptive_lr, LrSchedule, PpoConfig};
