//! # haic-learn — PPO and the teacher trainer of HAIC
//!
//! * [`modules`] — network modules, one per file: the teacher's actor with the optional
//!   privileged encoder ([`TeacherActor`]), the actor-critic ([`ActorCritic`]), the student's
//!   actor ([`StudentActor`]).
//! * [`algorithms`] — PPO exactly as rsl_rl with the paper's hyper-parameters (32 steps × N
//!   envs, 8 mini-batches × 3 epochs, γ 0.99, λ 0.95, clip 0.2, entropy 0.001, value
//!   coefficient 1 with clipped value loss, global grad-norm 1.0, Adam 3e-4 with the
//!   adaptive-KL schedule); hand-derived gradients back-propagated through `haic-nn` MLPs.
//! * [`storage`] — the rollout buffer, GAE and the mini-batch view.
//! * [`rows`] — row-major `[rows, features]` helpers ([`rows::concat_rows`]).
//! * [`runners`] — the runners and their run folder: the teacher training loop over a
//!   `haic_env::VecEnv` ([`train()`], [`runners::teacher`]): rollouts, updates, `log.csv`
//!   ([`runners::csv_log`]), checkpoints, `curves.png`, resume, the best evaluation
//!   ([`runners::best`]); stage 1 (Eq. 4, [`runners::stage1`]: world model and student trained
//!   next to the teacher) and stage 2 (Eq. 5, [`runners::stage2`]: the student under PPO through
//!   the EMA world model).
//! * [`threads`] — thread sizing ([`threads::resolve_threads`]).
//! * [`checkpoint`] — checkpoint files and the versioned [`PolicyContract`].
//! * [`resume_state`] — what a run carries across iterations besides its networks (envs,
//!   rollout counters, stage histories), saved for an exact resume.
//! * [`run_settings`] — a run's settings that a resume keeps, `--override`, resume records.
//! * [`run_values`] — a run's settings under the CLI's flag names, from a checkpoint or a command
//!   line ([`run_values::RunValues`]).
//! * [`plot`] — a dependency-free PNG line plotter.
//! * [`teacher_policy`] — a teacher's deterministic policy ([`TeacherPolicy`]).
//! * [`teacher_rows`] — the teacher's and the critic's raw input rows of a `VecEnv`
//!   ([`teacher_rows::TeacherRows`]).
//! * [`eval_json`] — an evaluation's result ([`EvalReport`], [`Physics`]; the evaluation itself is
//!   `haic-eval`'s) and its versioned JSON
//!   ([`EVAL_SCHEMA`], [`read_eval_json`]).
//! * [`mod@bench`] — PPO update throughput and actor latency ([`bench_learn`]).
//! * [`distill`] — the student's distillation from the teacher (MSE on action means, or KL).
//! * [`world_model`] — the dynamics-aware world model (Eq. 1–3): object adapter, geometric
//!   projection, privilege adapter, loss, EMA copies ([`WorldModel`]).
//!
//! The teacher's actor and critic read `policy ++ privileged` (per row). Shapes are given as
//! `[rows, features]` row-major `f32`.

#![warn(missing_docs)]

pub mod algorithms;
pub mod bench;
pub mod checkpoint;
pub mod distill;
mod error;
pub mod eval_json;
pub mod modules;
pub mod plot;
pub mod policy;
pub mod resume_state;
pub mod rows;
pub mod run_settings;
pub mod run_values;
pub mod runners;
pub mod storage;
pub mod student_policy;
pub mod teacher_policy;
pub mod teacher_rows;
pub mod threads;
pub mod world_model;

pub use algorithms::{LrSchedule, Ppo, PpoConfig, UpdateStats};
pub use bench::{bench_learn, LearnBench, LearnBenchConfig};
pub use checkpoint::{CheckpointMeta, LoadedCheckpoint, PolicyContract, CONTRACT_VERSION};
pub use distill::{DistillConfig, DistillLoss, Distiller};
pub use error::LearnError;
pub use eval_json::{read_eval_json, ClipEval, EvalReport, ObjectTrajectory, Physics, EVAL_SCHEMA};
pub use modules::{ActorCritic, EncoderConfig, StudentActor, TeacherActor};
pub use policy::{load_policy, run_episodes, EvalActor, EvalPolicy};
pub use runners::config::TrainConfig;
pub use runners::stage1::{Stage1, Stage1Config, Stage1Log};
pub use runners::stage2::{Stage2, Stage2Config};
pub use runners::teacher::{train, StopReason, TrainSummary, Trainer};
pub use runners::{BestEval, IterLog};
pub use storage::{AdvantageNorm, Rollout};
pub use student_policy::StudentPolicy;
pub use teacher_policy::TeacherPolicy;
pub use world_model::{
    canonical_points, PrivilegeInput, Weights, WorldModel, WorldModelBatch, WorldModelConfig,
    WorldModelStats,
};
