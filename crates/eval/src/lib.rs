//! `haic-eval`: everything that runs a finished policy and reports on it, above `haic-learn`
//! (the episode runner is `haic_env::run_episodes_with`; the policies and the report's JSON are
//! `haic-learn`'s).
//!
//! * [`evaluate`](mod@evaluate) — a checkpoint's deterministic episodes with the paper's metrics
//!   ([`EvalOptions`](evaluate::EvalOptions), nominal or randomized physics; a student's row adds
//!   its object adapter's errors and the first episode's object trajectory);
//! * [`baselines`] — trivial policies (zero, reference action, with gravity or grip feedforward)
//!   evaluated as a checkpoint;
//! * [`episode_report`](mod@episode_report) — the `EvalReport` of finished episodes;
//! * [`table_format`] — significant digits and an evaluation as a LaTeX or Markdown table row;
//! * [`render`] — offscreen MuJoCo rendering of a rollout with the reference ghost;
//! * [`video`] — MP4 / WebM through `ffmpeg`, GIF through the `gif` crate;
//! * [`eval_video`] — an evaluation whose first episodes are also written as videos;
//! * [`robustness`] — one perturbation at a time, everything else nominal: CSV and PNG;
//! * [`leave_one_out`] — the table protocol with one group of its randomization held at a time
//!   (the delay, the pushes, the noise, …): which part costs a policy its success; CSV and Markdown;
//! * [`sim2sim`] — the exported artifact through the deploy stack against the bridge's physics, next
//!   to the same artifact in the training simulator;
//! * [`trajectory`] — the paper's analysis figure: reference, simulated and predicted object
//!   trajectory of a student's episode;
//! * [`report`] — `haic report`: the paper's simulation table, an ablation table and learning
//!   curves of a set of training runs, each run's evaluation cached in its `eval/` folder;
//! * [`plot`] — line panels with one curve per checkpoint.

pub mod baselines;
pub mod contact_trace;
pub mod episode_report;
pub mod error;
pub mod eval_video;
pub mod evaluate;
pub mod leave_one_out;
mod names;
pub mod plot;
pub mod render;
pub mod report;
pub mod robustness;
pub mod sim2sim;
pub mod table_format;
pub mod trajectory;
pub mod video;

pub use error::{EvalError, GL_PACKAGES};
