//! `haic-env`: the paper's task environments over MuJoCo.
//!
//! * [`config`] — typed task configs (TOML, `extends = "base"` or a shipped task, unknown fields rejected);
//! * [`spec`] — a task resolved against its clip and scene (indices, layouts), shared by envs;
//! * [`clip_set`] — the clips of a multi-clip task, one spec each, checked to be of one kind;
//! * [`clip_sampling`] — which clip an episode of a multi-clip task plays (by failure rate);
//! * [`depenetrate`] — arms moved out of a held object at reset (the clips squeeze by overlap);
//! * [`env`] — one environment: its state snapshot, reset at a random clip phase, PD stepping
//!   with action delay and pushes, episode statistics; its observation groups are written in
//!   `observations.rs`, its contact forces and labelled contacts computed in `contacts.rs`;
//! * [`episode_runner`] — episodes of a task from one clip frame for any action source, each
//!   episode's statistics and record ([`run_episodes_with`], [`BatchStep`]);
//! * [`episode_success`] — what counts as a successful episode (and the skateboard rule), for
//!   training and evaluation;
//! * `snapshot` — an env's state snapshot of one step, what reward, terminations, contacts and
//!   observations read;
//! * [`terminations`] — why an episode ends early, as functions of the snapshot and the task;
//! * [`env_state`] — an env's state between two steps, saved and restored for an exact resume;
//! * [`obs`] — the observation layout (names and sizes of every term of every group);
//! * [`reward`] — the reward terms of the paper's table, including the contact reward (Eq. 6–8);
//! * [`randomize`] — domain randomization of a per-env model copy (the paper's table);
//! * [`start_sampling`] — adaptive start-frame sampling over 1 s bins of the clip (BeyondMimic);
//! * [`vec_env`] — `N` environments stepped in parallel over flat `f32` buffers.

// Loops index several `[29]` arrays in the canonical joint order in lockstep; that reads
// clearer than zipped iterators.
#![allow(clippy::needless_range_loop)]

pub mod clip_sampling;
pub mod clip_set;
pub mod config;
mod contacts;
pub mod depenetrate;
pub mod env;
pub mod env_state;
pub mod episode_runner;
pub mod episode_success;
pub mod error;
pub mod failure_hazard;
pub mod feedforward;
pub mod fingerprint;
pub mod obs;
mod observations;
pub mod randomize;
pub mod reward;
mod snapshot;
pub mod spec;
pub mod start_sampling;
pub mod terminations;
pub mod vec_env;

pub use clip_sampling::{ClipDistribution, ClipSampler};
pub use clip_set::ClipSet;
pub use config::{builtin_task, load_task, TaskConfig};
pub use env::{ClipMix, Env, EpisodeInfo};
pub use env_state::{EnvState, VecEnvState};
pub use episode_runner::{run_episodes_with, BatchStep};
pub use episode_success::{episode_success, is_skateboard};
pub use error::EnvError;
pub use feedforward::{Feedforward, FeedforwardNames};
pub use spec::TaskSpec;
pub use start_sampling::{StartSampler, StartSamplingConfig};
pub use terminations::Termination;
pub use vec_env::VecEnv;
