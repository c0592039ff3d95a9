//! The teacher training loop: rollouts on a [`VecEnv`], PPO updates, logging, checkpoints.
//!
//! Run folder layout:
//! ```text
//! <out>/config.toml                     resolved configuration (task config included)
//! <out>/log.csv                         one row per iteration, flushed each row
//! <out>/curves.png                      training curves, rewritten with each checkpoint
//! <out>/checkpoints/ckpt_000050.bin     weights, Adam, normalizers, counters, metadata
//! <out>/checkpoints/ckpt_000050.json    the metadata (contract, task config, PPO config, counters)
//! ```
//! The teacher's actor and critic both read `policy ++ privileged` (concatenated per row); with
//! `ppo.priv_encoder` the actor runs its `privileged` slice through the privileged encoder
//! first ([`crate::modules::TeacherActor`]).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use haic_core::robot::NUM_ACTIONS;
use haic_env::reward::NUM_TERMS;
use haic_env::spec::load_clip;
use haic_env::{EpisodeInfo, TaskSpec, VecEnv};
use haic_nn::{splitmix64, Rng};
use serde::Serialize;

use crate::algorithms::{Ppo, PpoConfig, UpdateStats};
use crate::checkpoint::{
    get_bytes, list_checkpoints, put_bytes, save_checkpoint_with, to_toml_string, write_atomic,
    CheckpointMeta, LoadedCheckpoint, PolicyContract, TrainState,
};
use crate::plot;
use crate::resume_state::{ResumeState, RESUME_STATE_VERSION};
use crate::rows::concat_rows;
use crate::run_settings::{Override, ResumeRecord, RunSettings};
use crate::runners::best::keep_best;
use crate::runners::csv_log::CsvLog;
use crate::runners::{csv_header, csv_header_stage1, BestEval, IterLog};
use crate::stage1::{Stage1, Stage1Config, Stage1Log};
use crate::stage2::{Stage2, Stage2Config};
use crate::storage::Rollout;
use crate::student_policy::StudentPolicy;
use crate::task_rules::{episode_success, is_skateboard};
use crate::threads::resolve_threads;
use crate::LearnError;

/// What to train and how long.
#[derive(Clone, Debug)]
pub struct TrainConfig {
    /// A shipped task name (`default`, `push_cart`, …) or a path to a task `.toml`.
    /// Ignored when resuming (the checkpoint's resolved task config is used).
    pub task: String,
    /// Where clip folders are looked up (`haic_env::spec::default_data_root()`).
    pub data_root: PathBuf,
    /// Parallel environments `N` (paper: 4096).
    pub num_envs: usize,
    /// Stop once this many iterations are done in total (counting resumed ones).
    pub iterations: Option<u64>,
    /// Stop starting new iterations after this many minutes of this invocation.
    pub minutes: Option<f64>,
    /// Seed of the networks, the learner's random streams and the environments.
    pub seed: u64,
    /// Run folder (created). When resuming, the resumed folder is used instead.
    pub out_dir: PathBuf,
    /// Checkpoint every this many iterations (and always at the end); 0 = only at the end.
    pub checkpoint_every: u64,
    /// Keep only the newest this many checkpoints (`None` = keep all, like rsl_rl).
    pub keep_checkpoints: Option<usize>,
    /// Continue from the latest checkpoint of this run folder, appending to its `log.csv`.
    pub resume: Option<PathBuf>,
    /// Threads for stepping and for large network batches (0 = all cores).
    pub threads: usize,
    /// PPO hyper-parameters (ignored when resuming: the checkpoint's are used).
    pub ppo: PpoConfig,
    /// Set to request a clean stop after the current iteration (e.g. from a Ctrl-C handler).
    pub cancel: Option<Arc<AtomicBool>>,
    /// The actor reads the `policy` group alone (asymmetric actor-critic: a policy `haic export`
    /// can deploy), instead of the teacher's `policy ++ privileged`. Ignored when resuming.
    pub actor_policy_only: bool,
    /// Residual actions around the reference: the env receives the reference action
    /// ([`haic_env::Env::reference_action`]) plus the policy's sample, and the actor's output
    /// layer starts near zero (gain `ppo.actor_output_gain`), so the untrained teacher already
    /// PD-tracks the clip (the authors' stage-1 teacher and HDMI). Ignored when resuming.
    pub residual_actions: bool,
    /// With [`TrainConfig::residual_actions`]: the reference action also carries the upper
    /// body's gravity compensation ([`haic_env::Env::gravity_action`]), so the untrained teacher
    /// is PD plus gravity compensation around the clip. Not in the paper or the authors' code
    /// (an opt-in lever, `haic train --gravity-ff on`); recorded in the contract
    /// (`reference_gravity`). Ignored when resuming.
    pub gravity_ff: bool,
    /// Grip feedforward, N per hand in labelled contact: the residual teacher's reference action
    /// also carries [`haic_env::Env::grip_action`] of this force, so the untrained teacher
    /// squeezes a held object. 0 = off. Not in the paper or the authors' code (an opt-in lever,
    /// `haic train --grip-ff N`); recorded in the contract (`reference_grip_n`). Ignored when
    /// resuming.
    pub grip_ff_n: f64,
    /// With [`TrainConfig::grip_ff_n`]: the reference action also opens each hand with that
    /// force in the this many seconds before its labelled contact
    /// ([`haic_env::Env::pregrasp_action`]); 0 = off. Ours (`haic train --pregrasp S`); recorded in
    /// the contract (`reference_pregrasp_s`). Ignored when resuming.
    pub pregrasp_s: f64,
    /// Adaptive start-frame sampling over 1 s bins (`None` = uniform random starts).
    pub start_sampling: Option<haic_env::StartSamplingConfig>,
    /// Every this many iterations, [`TrainConfig::eval_episodes`] deterministic episodes from
    /// frame 0 under [`TrainConfig::eval_physics`] go into `log.csv` (`eval_*` columns: success
    /// rate, mean length, mean E_mpbpe) and decide `RUN/best/`; 0 = never.
    pub eval_every: u64,
    /// Episodes of each periodic evaluation, each with its own seed (the same seeds every time,
    /// so evaluations compare policies on the same draws). Default 4: at 64 envs and the default
    /// cadence about a tenth of the training's env steps.
    pub eval_episodes: usize,
    /// Physics of the periodic evaluation: [`crate::Physics::Randomized`] (the table protocol,
    /// default) or [`crate::Physics::Nominal`] (the mid-range diagnostic).
    pub eval_physics: crate::Physics,
    /// When resuming: `Some(on)` requires the checkpoint's actor to have (`true`) or lack
    /// (`false`) the privileged encoder and refuses it otherwise, naming both; `None` takes the
    /// checkpoint's. (`haic train --resume … --priv-encoder on|off` sets it; a fresh run takes
    /// `ppo.priv_encoder`.)
    pub resume_priv_encoder: Option<bool>,
    /// Stage 1 (paper Eq. 4, `haic train --stage distill`): the world model and the student
    /// learn next to the teacher ([`crate::stage1`]); needs a teacher with the privileged
    /// encoder. `None` = teacher only. Ignored when resuming (the checkpoint's is used; a
    /// teacher checkpoint resumed with it set is refused, see [`TrainConfig::teacher`]).
    pub stage1: Option<Stage1Config>,
    /// Stage 1 from a trained teacher: this run folder's (or file's) latest checkpoint gives
    /// the teacher (networks, normalizers, Adam, counters, task), which keeps training under
    /// PPO; the world model and the student start fresh in [`TrainConfig::out_dir`]. The
    /// iteration and env-step counters continue from the teacher's.
    pub teacher: Option<PathBuf>,
    /// Stage 2 (paper Eq. 5, `haic train --stage finetune --from RUN`) from this stage-1 run
    /// folder (or checkpoint file): the student acts through the EMA world model and learns by
    /// PPO ([`crate::stage2`]); counters and normalizers carry over. The run goes to
    /// [`TrainConfig::out_dir`].
    pub finetune_from: Option<PathBuf>,
    /// Stage-2 hyper-parameters for a handover (`None` = defaults with stage 1's world-model
    /// config). Ignored when resuming.
    pub stage2: Option<Stage2Config>,
    /// Resume only: settings changed explicitly from the resumed iteration on, `(key, value)`
    /// as [`crate::run_settings::parse_override`] gives them (`haic train --override`). A resume
    /// takes every other setting from its run (`num_envs`, `checkpoint_every`,
    /// `keep_checkpoints`, `eval_every`, `start_sampling`, PPO, task, stages), whatever this
    /// config says.
    pub overrides: Vec<(String, String)>,
}

impl TrainConfig {
    /// Defaults: 4096 envs, seed 0, checkpoint every 50, all threads, the paper's PPO.
    pub fn new(task: impl Into<String>, out_dir: impl Into<PathBuf>) -> Self {
        TrainConfig {
            task: task.into(),
            data_root: haic_env::spec::default_data_root(),
            num_envs: 4096,
            iterations: None,
            minutes: None,
            seed: 0,
            out_dir: out_dir.into(),
            checkpoint_every: 50,
            keep_checkpoints: None,
            resume: None,
            threads: 0,
            ppo: PpoConfig::default(),
            cancel: None,
            actor_policy_only: false,
            residual_actions: false,
            gravity_ff: false,
            grip_ff_n: 0.0,
            pregrasp_s: 0.0,
            start_sampling: None,
            eval_every: 0,
            eval_episodes: 4,
            eval_physics: crate::Physics::Randomized,
            resume_priv_encoder: None,
            stage1: None,
            teacher: None,
            finetune_from: None,
            stage2: None,
            overrides: Vec::new(),
        }
    }
}

/// Why training stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The iteration target was reached.
    Iterations,
    /// The time budget ran out.
    TimeBudget,
    /// [`TrainConfig::cancel`] was set.
    Cancelled,
}

/// The outcome of [`train`].
#[derive(Clone, Debug, Serialize)]
pub struct TrainSummary {
    /// The run folder.
    pub run_dir: PathBuf,
    /// Iterations completed in total.
    pub iterations: u64,
    /// Iterations run by this call.
    pub iterations_this_run: u64,
    /// Environment steps in total.
    pub env_steps: u64,
    /// The last checkpoint written.
    pub checkpoint: PathBuf,
    /// The last iteration's log.
    pub last: Option<IterLog>,
    /// Wall seconds of this call.
    pub wall_s: f64,
    /// Mean env steps per second over this call's iterations.
    pub steps_per_s: f64,
    /// Total seconds in simulation / inference / learning in this call.
    pub sim_s: f64,
    /// See [`TrainSummary::sim_s`].
    pub infer_s: f64,
    /// See [`TrainSummary::sim_s`].
    pub learn_s: f64,
    /// Why it stopped.
    pub stopped: StopReason,
}

/// The learner's random stream of iteration `it` (action noise, mini-batch permutation).
pub fn iteration_rng(seed: u64, it: u64) -> Rng {
    let mut s = seed ^ it.wrapping_mul(0xD1B5_4A32_D192_ED03);
    Rng::new(splitmix64(&mut s))
}

/// Seed of the environments of a run (re)started after `iteration` completed iterations.
pub fn env_seed(seed: u64, iteration: u64) -> u64 {
    let mut s =
        seed.wrapping_add(0x5EED_0000_E17E_u64) ^ iteration.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    splitmix64(&mut s)
}

/// A teacher training run set up (fresh or resumed) and steppable iteration by iteration.
pub struct Trainer {
    /// The learner.
    pub ppo: Ppo,
    /// The environments.
    pub venv: VecEnv,
    /// Counters.
    pub state: TrainState,
    /// The run folder.
    pub run_dir: PathBuf,
    /// The task's contract.
    pub contract: PolicyContract,
    rollout: Rollout,
    raw: Vec<f32>,
    /// Actions sent to the envs `[num_envs, 23]` (the sample, plus the reference if residual).
    env_actions: Vec<f32>,
    skateboard: bool,
    sampler: Option<haic_env::StartSampler>,
    /// The task under nominal physics, for the periodic evaluation.
    eval_spec: Arc<TaskSpec>,
    /// The run's settings (a resumed run's own, with its overrides and resume records).
    pub settings: RunSettings,
    /// Stage 1's learners (world model, student) when distilling.
    pub stage1: Option<Stage1>,
    /// Stage 2's state (world model, frozen teacher, policy normalizer) when fine-tuning; the
    /// student is then [`Trainer::ppo`]'s actor.
    pub stage2: Option<Stage2>,
}

impl Trainer {
    /// Builds the task, the learner and the environments (fresh or from `cfg.resume`), writes
    /// `config.toml`. Returns the trainer and, when resuming, the checkpoint's iteration.
    ///
    /// # Errors
    /// Task or checkpoint problems; a fresh run into a folder that already holds checkpoints.
    pub fn new(cfg: &TrainConfig) -> Result<Self, LearnError> {
        if cfg.num_envs == 0 {
            return Err(LearnError::Config("num_envs must be ≥ 1".into()));
        }
        let threads = resolve_threads(cfg.threads);
        if cfg.teacher.is_some() && cfg.resume.is_some() {
            return Err(LearnError::Config(
                "--teacher starts a stage-1 run; --resume continues one: give one of them".into(),
            ));
        }
        if cfg.teacher.is_some() && cfg.stage1.is_none() {
            return Err(LearnError::Config(
                "a teacher to start from (--teacher) is only used by stage 1 (--stage distill)"
                    .into(),
            ));
        }
        if cfg.resume.is_none() && !cfg.overrides.is_empty() {
            return Err(LearnError::Config(
                "--override changes a setting of a resumed run: it goes with --resume".into(),
            ));
        }
        // A resume: the newest checkpoint that reads back whole, and the run's own settings.
        let resumed = match &cfg.resume {
            Some(dir) => {
                let lc = LoadedCheckpoint::open(dir)?;
                for s in &lc.skipped {
                    eprintln!("resume: {s}");
                }
                Some(lc)
            }
            None => None,
        };
        let (settings, exact, mini_batches) = match &resumed {
            Some(lc) => resume_settings(lc, cfg, threads)?,
            None => (RunSettings::of(cfg), false, None),
        };
        let mut loaded_stage1: Option<Stage1> = None;
        let mut stage2: Option<Stage2> = None;
        let from = cfg.resume.as_ref().or(cfg.teacher.as_ref());
        let finetune = match (&cfg.finetune_from, &resumed) {
            (Some(_), Some(_)) => {
                return Err(LearnError::Config(
                    "--from starts a stage-2 run; --resume continues one: give one of them".into(),
                ))
            }
            (Some(dir), None) => Some((LoadedCheckpoint::open(dir)?, true)),
            (None, Some(lc)) => lc.meta.stage2.is_some().then(|| (lc.clone(), false)),
            (None, None) => None,
        };
        let (spec, ppo, state, run_dir, contract) = match (finetune, from) {
            (Some((lc, handover)), _) => {
                let meta = &lc.meta;
                let task = meta.contract.task.clone();
                let clip = load_clip(&task, &meta.task_config.clip, &cfg.data_root)?;
                let spec = TaskSpec::new(&task, meta.task_config.clone(), clip)?;
                let mut state = meta.state.clone();
                state.num_envs = settings.num_envs;
                let (ppo, s2, run_dir) = if handover {
                    let Some(s1cfg) = meta.stage1.clone() else {
                        return Err(LearnError::Config(format!(
                            "{}: stage 2 starts from a stage-1 run (--stage distill), this checkpoint has no world model or student",
                            lc.path.display()
                        )));
                    };
                    ensure_no_checkpoints(&cfg.out_dir)?;
                    let teacher = lc.learner(threads)?;
                    let s1 = Stage1::load(s1cfg.clone(), &lc.ckpt, threads)?;
                    let mut s2cfg = cfg.stage2.clone().unwrap_or_default();
                    // The world model continues stage 1's (its variant, sizes and history): its
                    // config is recorded as it is, whatever a given Stage2Config said.
                    s2cfg.world_model = s1cfg.world_model.clone();
                    s2cfg.teacher_residual_actions = meta.contract.residual_actions;
                    s2cfg.teacher_feedforward = meta.contract.feedforward();
                    let (ppo, s2) = Stage2::handover(s2cfg, teacher, s1, threads)?;
                    (ppo, s2, cfg.out_dir.clone())
                } else {
                    let s2cfg = meta.stage2.clone().expect("checked: a stage-2 checkpoint");
                    let ppo = Ppo::load(meta.ppo.clone(), &lc.ckpt, threads)?;
                    let s2 = Stage2::load(s2cfg, &lc.ckpt, threads)?;
                    let dir = cfg.resume.clone().expect("resuming");
                    let run_dir = if dir.join("checkpoints").is_dir() {
                        dir
                    } else {
                        run_dir_of(&lc.path)
                    };
                    (ppo, s2, run_dir)
                };
                let mut contract = meta.contract.clone();
                contract.actor_input = vec!["policy".into(), "world_model_latent".into()];
                contract.actor_sizes = ppo.ac.actor.mlp.sizes();
                contract.priv_encoder_sizes = None;
                contract.residual_actions = false;
                // The student acts without the teacher's feedforward (recorded in stage 2's
                // config for the frozen teacher).
                contract.set_feedforward(haic_env::Feedforward::NONE);
                stage2 = Some(s2);
                (spec, ppo, state, run_dir, contract)
            }
            (None, Some(dir)) => {
                let lc = match &resumed {
                    Some(r) => r.clone(),
                    None => LoadedCheckpoint::open(dir)?,
                };
                if cfg.teacher.is_none() {
                    match (&lc.meta.stage1, &cfg.stage1) {
                        (Some(s1), _) => loaded_stage1 = Some(Stage1::load(s1.clone(), &lc.ckpt, threads)?),
                        (None, Some(_)) => {
                            return Err(LearnError::Config(format!(
                                "{} is a teacher run; start stage 1 from it with --teacher {} (and a new --out)",
                                dir.display(),
                                dir.display()
                            )))
                        }
                        (None, None) => {}
                    }
                } else if lc.meta.stage1.is_some() {
                    return Err(LearnError::Config(format!(
                        "{} is already a stage-1 run; continue it with --resume",
                        dir.display()
                    )));
                }
                let meta = &lc.meta;
                let task = meta.contract.task.clone();
                let clip = load_clip(&task, &meta.task_config.clip, &cfg.data_root)?;
                let spec = TaskSpec::new(&task, meta.task_config.clone(), clip)?;
                // The run's wish for the encoder (if stated) against the checkpoint's.
                let mut wanted = meta.ppo.clone();
                match cfg.resume_priv_encoder {
                    Some(false) => wanted.priv_encoder = None,
                    Some(true) if wanted.priv_encoder.is_none() => {
                        wanted.priv_encoder = cfg
                            .ppo
                            .priv_encoder
                            .clone()
                            .or_else(|| Some(Default::default()))
                    }
                    _ => {}
                }
                let contract = PolicyContract::like(&meta.contract, &spec, &wanted);
                lc.check(&contract)?;
                let ppo = lc.learner(threads)?;
                let mut state = meta.state.clone();
                state.num_envs = settings.num_envs;
                let run_dir = if cfg.teacher.is_some() {
                    ensure_no_checkpoints(&cfg.out_dir)?;
                    cfg.out_dir.clone()
                } else if dir.join("checkpoints").is_dir() {
                    dir.clone()
                } else {
                    run_dir_of(&lc.path)
                };
                (spec, ppo, state, run_dir, contract)
            }
            (None, None) => {
                ensure_no_checkpoints(&cfg.out_dir)?;
                let spec = TaskSpec::builtin(&cfg.task, &cfg.data_root)?;
                let (p, q) = (spec.layout.policy.dim(), spec.layout.privileged.dim());
                let mut ppo_cfg = cfg.ppo.clone();
                if cfg.residual_actions && ppo_cfg.actor_output_gain == 1.0 {
                    ppo_cfg.actor_output_gain = 0.01;
                }
                if cfg.actor_policy_only && ppo_cfg.priv_encoder.is_some() {
                    return Err(LearnError::Config(
                        "the privileged encoder reads the `privileged` group, which a policy-only actor does not see"
                            .into(),
                    ));
                }
                // The actor input is `policy ++ privileged`: the encoder reads it from `p` on.
                let ppo = Ppo::new_split(
                    ppo_cfg,
                    if cfg.actor_policy_only { p } else { p + q },
                    p,
                    p + q,
                    NUM_ACTIONS,
                    cfg.seed,
                    threads,
                )?;
                let mut contract = if cfg.actor_policy_only {
                    PolicyContract::deployable(&spec, &cfg.ppo)
                } else {
                    PolicyContract::teacher(&spec, &cfg.ppo)
                };
                contract.residual_actions = cfg.residual_actions;
                if cfg.gravity_ff && !cfg.residual_actions {
                    return Err(LearnError::Config("gravity_ff adds to the residual teacher's reference action: it needs residual_actions".into()));
                }
                if cfg.grip_ff_n != 0.0 && !cfg.residual_actions {
                    return Err(LearnError::Config("grip_ff_n adds to the residual teacher's reference action: it needs residual_actions".into()));
                }
                if !(cfg.grip_ff_n >= 0.0 && cfg.grip_ff_n.is_finite()) {
                    return Err(LearnError::Config(format!(
                        "grip_ff_n = {}: expected a force in N ≥ 0",
                        cfg.grip_ff_n
                    )));
                }
                if !(cfg.pregrasp_s >= 0.0 && cfg.pregrasp_s.is_finite()) {
                    return Err(LearnError::Config(format!(
                        "pregrasp_s = {}: expected a window in s ≥ 0",
                        cfg.pregrasp_s
                    )));
                }
                if cfg.pregrasp_s > 0.0 && cfg.grip_ff_n == 0.0 {
                    return Err(LearnError::Config(
                        "pregrasp_s opens the hands with the grip's force: it needs grip_ff_n > 0"
                            .into(),
                    ));
                }
                contract.set_feedforward(haic_env::Feedforward {
                    gravity: cfg.gravity_ff,
                    grip_n: cfg.grip_ff_n,
                    pregrasp_s: cfg.pregrasp_s,
                });
                let state = TrainState {
                    iteration: 0,
                    env_steps: 0,
                    seed: cfg.seed,
                    num_envs: settings.num_envs,
                    wall_s: 0.0,
                    start_failures: Vec::new(),
                };
                (spec, ppo, state, cfg.out_dir.clone(), contract)
            }
        };
        let fine = stage2.is_some();
        std::fs::create_dir_all(run_dir.join("checkpoints")).map_err(LearnError::io(&run_dir))?;
        let spec = Arc::new(spec);
        let skateboard = is_skateboard(&spec);
        let mut ppo = ppo;
        if let Some(mb) = mini_batches {
            ppo.cfg.num_mini_batches = mb;
        }
        let n_envs = settings.num_envs;
        let venv = VecEnv::new(
            spec.clone(),
            n_envs,
            env_seed(state.seed, state.iteration),
            threads,
        )?;
        let (p, q, _) = venv.dims();
        let mut rollout = Rollout::new(
            ppo.cfg.steps_per_env,
            n_envs,
            ppo.ac.actor_in(),
            p + q,
            NUM_ACTIONS,
        );
        rollout.set_shared_obs(ppo.ac.actor_norm == ppo.ac.critic_norm);
        let mut venv = venv;
        let sampler = settings.start_sampling.map(|sc| {
            let mut s = haic_env::StartSampler::new(sc, venv.start_frames());
            s.set_state(&state.start_failures);
            venv.set_start_distribution(Some(s.distribution()));
            s
        });
        let mut eval_cfg = spec.cfg.clone();
        settings.eval_physics.apply(&mut eval_cfg);
        // The clip is already cut to the task's segment.
        eval_cfg.episode.clip_frames = None;
        let eval_spec = Arc::new(TaskSpec::new(&spec.name, eval_cfg, (*spec.clip).clone())?);
        let stage1 = match (
            loaded_stage1,
            cfg.stage1
                .as_ref()
                .filter(|_| cfg.resume.is_none() && !fine),
        ) {
            (Some(s1), _) => Some(s1),
            (None, Some(s1cfg)) => {
                let Some(latent) = ppo.ac.actor.latent_dim() else {
                    return Err(LearnError::Config(
                        "stage 1 regresses the teacher's priv_feature: the teacher needs the privileged encoder (--priv-encoder on)"
                            .into(),
                    ));
                };
                let points = crate::world_model::canonical_points(&spec)?;
                let history = if s1cfg.world_model.variant.history() {
                    Some(crate::world_model::HistorySpec::from_layout(
                        &spec.layout.policy,
                        s1cfg.world_model.history_steps,
                    )?)
                } else {
                    None
                };
                Some(Stage1::new(
                    s1cfg.clone(),
                    p,
                    spec.objects.len(),
                    points,
                    history,
                    latent,
                    &ppo.ac.actor.hidden(),
                    &ppo.ac.dist.log_std.values,
                    state.seed,
                    threads,
                )?)
            }
            (None, None) => None,
        };
        let mut stage1 = stage1;
        if exact {
            // Every env, the rollout's step counters and the stage's per-env state as they were.
            let lc = resumed
                .as_ref()
                .expect("an exact resume has its checkpoint");
            let rs = read_resume_state(lc)?;
            venv.restore_state(&rs.envs)?;
            if rs.rollout_env_steps.len() != n_envs {
                return Err(LearnError::Format {
                    what: format!("{}: resume state", lc.path.display()),
                    message: format!(
                        "rollout step counters for {} envs, the run has {n_envs}",
                        rs.rollout_env_steps.len()
                    ),
                });
            }
            rollout.env_steps = rs.rollout_env_steps;
            match (stage1.as_mut(), stage2.as_mut(), rs.stage) {
                (Some(s1), None, Some(st)) => s1.set_per_env_state(st),
                (None, Some(s2), Some(st)) => s2.set_per_env_state(st),
                (None, None, None) => {}
                (_, _, st) => {
                    return Err(LearnError::Format {
                        what: format!("{}: resume state", lc.path.display()),
                        message: format!(
                            "per-env stage state {}, the run is {}",
                            if st.is_some() { "present" } else { "absent" },
                            if fine {
                                "stage 2"
                            } else if stage1.is_some() {
                                "stage 1"
                            } else {
                                "a teacher run"
                            }
                        ),
                    })
                }
            }
        }
        if let Some(r) = settings.resumes.last().filter(|_| resumed.is_some()) {
            let what = if r.exact {
                "every env, rollout counter and stage history as saved"
            } else {
                "fresh episodes"
            };
            eprintln!(
                "resume: {} at iteration {} with {what}",
                run_dir.display(),
                r.at_iteration
            );
            for o in &r.overrides {
                eprintln!(
                    "resume: override {} {} -> {} from iteration {}",
                    o.key,
                    o.from,
                    o.to,
                    r.at_iteration + 1
                );
            }
        }
        let t = Trainer {
            ppo,
            venv,
            state,
            run_dir,
            contract,
            rollout,
            raw: vec![0.0; n_envs * (p + q)],
            env_actions: vec![0.0; n_envs * NUM_ACTIONS],
            skateboard,
            sampler,
            eval_spec,
            settings,
            stage1,
            stage2,
        };
        t.write_config(cfg)?;
        Ok(t)
    }

    /// The task.
    pub fn spec(&self) -> &Arc<TaskSpec> {
        self.venv.spec()
    }

    fn write_config(&self, cfg: &TrainConfig) -> Result<(), LearnError> {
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

    /// The `log.csv` columns of this run.
    pub fn csv_header(&self) -> Vec<String> {
        if self.stage1.is_some() || self.stage2.is_some() {
            csv_header_stage1()
        } else {
            csv_header()
        }
    }

    /// One iteration: rollout of `steps_per_env × N` steps, GAE, PPO update. Returns its log
    /// (`wall_s` is filled by the caller).
    ///
    /// # Errors
    /// Environment failures, divergence.
    pub fn iteration(&mut self) -> Result<IterLog, LearnError> {
        if self.stage2.is_some() {
            return self.iteration_finetune();
        }
        let t_start = Instant::now();
        let it = self.state.iteration + 1;
        let mut rng = iteration_rng(self.state.seed, it);
        let n = self.venv.num_envs();
        let (p, q, _) = self.venv.dims();
        let d = p + q;
        // The actor reads `policy ++ privileged` (teacher) or `policy` alone (deployable).
        let da = self.ppo.ac.actor_in();
        let steps = self.ppo.cfg.steps_per_env;
        let gamma = self.ppo.cfg.gamma;
        let (mut sim_s, mut infer_s) = (0f64, 0f64);
        let mut reward_sum = 0f64;
        let mut episodes: Vec<EpisodeInfo> = Vec::new();
        self.rollout.sigma = self.ppo.ac.dist.std();
        let shared = self.ppo.ac.actor_norm == self.ppo.ac.critic_norm;
        if shared != self.rollout.shared_obs {
            self.rollout.set_shared_obs(shared);
        }
        let ro = &mut self.rollout;
        for t in 0..steps {
            let t0 = Instant::now();
            concat_rows(
                &self.venv.policy,
                p,
                &self.venv.privileged,
                q,
                &mut self.raw,
            );
            let (ro_a, ro_c) = (t * n * da..(t + 1) * n * da, t * n * d..(t + 1) * n * d);
            let (r1, ra) = (
                t * n..(t + 1) * n,
                t * n * NUM_ACTIONS..(t + 1) * n * NUM_ACTIONS,
            );
            let actor_raw: &[f32] = if da == p {
                &self.venv.policy
            } else {
                &self.raw
            };
            self.ppo
                .ac
                .normalize_actor(actor_raw, true, &mut ro.actor_obs[ro_a.clone()]);
            if shared {
                // Same features and normalizer state: the critic's view is the actor's.
                self.ppo.ac.observe_critic(&self.raw);
            } else {
                self.ppo
                    .ac
                    .normalize_critic(&self.raw, true, &mut ro.critic_obs[ro_c.clone()]);
            }
            let critic_obs = if shared {
                &ro.actor_obs[ro_c]
            } else {
                &ro.critic_obs[ro_c]
            };
            self.ppo.act(
                &ro.actor_obs[ro_a],
                critic_obs,
                n,
                &mut rng,
                &mut ro.actions[ra.clone()],
                &mut ro.mu[ra.clone()],
                &mut ro.log_probs[r1.clone()],
                &mut ro.values[r1],
            );
            let sample = &ro.actions[ra];
            let env_act: &[f32] = if self.contract.residual_actions {
                for ((o, a), r) in self
                    .env_actions
                    .iter_mut()
                    .zip(sample)
                    .zip(&self.venv.ref_actions)
                {
                    *o = a + r;
                }
                self.venv
                    .add_feedforward(self.contract.feedforward(), &mut self.env_actions);
                &self.env_actions
            } else {
                sample
            };
            if let Some(s1) = self.stage1.as_mut() {
                s1.record(
                    t,
                    steps,
                    &self.venv,
                    self.contract.feedforward(),
                    &ro.actor_obs[t * n * da..(t + 1) * n * da],
                    da,
                );
            }
            let t1 = Instant::now();
            self.venv.step(env_act)?;
            if let Some(s1) = self.stage1.as_mut() {
                s1.after_step(&self.venv);
            }
            sim_s += t1.elapsed().as_secs_f64();
            infer_s += (t1 - t0).as_secs_f64();
            reward_sum += self.venv.rewards.iter().map(|&r| r as f64).sum::<f64>();
            ro.store_step(
                t,
                &self.venv.rewards,
                &self.venv.terminated,
                &self.venv.time_outs,
                gamma,
            );
            episodes.extend(self.venv.drain_episodes());
        }
        let t0 = Instant::now();
        concat_rows(
            &self.venv.policy,
            p,
            &self.venv.privileged,
            q,
            &mut self.raw,
        );
        let mut last_c = vec![0f32; n * d];
        self.ppo.ac.normalize_critic(&self.raw, false, &mut last_c);
        let mut last_v = vec![0f32; n];
        self.ppo.values(&last_c, n, &mut last_v);
        infer_s += t0.elapsed().as_secs_f64();
        let t_learn = Instant::now();
        let cfg = &self.ppo.cfg;
        ro.compute_returns(&last_v, cfg.gamma, cfg.lam, cfg.advantage_norm);
        let st: UpdateStats = self
            .ppo
            .update(&self.rollout, &mut rng)
            .map_err(|e| match e {
                LearnError::Diverged { message, .. } => LearnError::Diverged {
                    iteration: it,
                    message,
                },
                e => e,
            })?;
        if self.ppo.ac.flat_params().iter().any(|x| !x.is_finite()) {
            return Err(LearnError::Diverged {
                iteration: it,
                message: "non-finite parameters after the update".into(),
            });
        }
        let stage1 = match self.stage1.as_mut() {
            Some(s1) => {
                let mut r = iteration_rng(self.state.seed ^ 0x5747_0001_D157_11ED, it);
                Some(s1.update(
                    &mut self.ppo,
                    &self.rollout,
                    self.contract.residual_actions,
                    &mut r,
                )?)
            }
            None => None,
        };
        let learn_s = t_learn.elapsed().as_secs_f64();
        let times = (sim_s, infer_s, learn_s);
        self.finish(it, t_start, episodes, reward_sum, times, st, stage1)
    }

    /// The periodic evaluation of `pol`: [`RunSettings::eval_episodes`] deterministic episodes
    /// from frame 0 of the eval task under [`RunSettings::eval_physics`], side by side, seeded by
    /// the run's seed: `[success rate, mean length in control steps, mean E_mpbpe in mm]`.
    fn eval_frame0(&self, pol: &mut dyn crate::policy::EvalPolicy) -> Result<[f64; 3], LearnError> {
        let n = self.settings.eval_episodes.max(1);
        let (infos, records) =
            crate::eval::run_episodes(pol, &self.eval_spec, n, n, self.state.seed, 1)?;
        let (mut succ, mut len) = (f64::NAN, f64::NAN);
        if !infos.is_empty() {
            let k = infos.len() as f64;
            succ = infos
                .iter()
                .filter(|i| episode_success(i, self.skateboard))
                .count() as f64
                / k;
            len = infos.iter().map(|i| i.length as f64).sum::<f64>() / k;
        }
        let m = haic_core::metrics::MetricSummary::from_episodes(&records);
        let mpbpe = m
            .stats
            .iter()
            .find(|s| s.name == "E_mpbpe")
            .map_or(f64::NAN, |s| s.mean);
        Ok([succ, len, mpbpe])
    }

    /// The student as it stands, for the periodic evaluation (`None` in a teacher run): the
    /// same policy `haic eval` builds from a checkpoint written now (stage 1: the distilled
    /// actor on the teacher's `policy` normalizer, with the EMA adapters a checkpoint would
    /// hard-copy from the online ones, here in a copy; stage 2: the PPO-trained actor, the
    /// frozen normalizer and the EMA adapters).
    fn student_policy(&self) -> Result<Option<StudentPolicy>, LearnError> {
        let ac = &self.ppo.ac;
        if let Some(s2) = &self.stage2 {
            let pol = StudentPolicy::from_parts(
                ac.actor.mlp.clone(),
                s2.policy_norm.clone(),
                ac.normalize,
                s2.world_model.clone(),
                2,
                1,
            )?;
            return Ok(Some(pol));
        }
        let Some(s1) = &self.stage1 else {
            return Ok(None);
        };
        let mut wm = s1.world_model.clone();
        wm.hard_copy_ema()?;
        let norm = crate::stage2::slice_norm(&ac.actor_norm, wm.policy_dim());
        let pol = StudentPolicy::from_parts(
            s1.distiller.student.mlp.clone(),
            norm,
            ac.normalize,
            wm,
            1,
            1,
        )?;
        Ok(Some(pol))
    }

    /// Stage 2's iteration: the student's rollout through the EMA world model, PPO on the
    /// student and the privileged critic, the world model's pass ([`Stage2::update`]).
    fn iteration_finetune(&mut self) -> Result<IterLog, LearnError> {
        let t_start = Instant::now();
        let it = self.state.iteration + 1;
        let mut rng = iteration_rng(self.state.seed, it);
        let n = self.venv.num_envs();
        let (p, q, _) = self.venv.dims();
        let s2 = self.stage2.as_mut().expect("called in stage 2");
        let rs = s2.rollout(&mut self.ppo, &mut self.venv, &mut self.rollout, &mut rng)?;
        let t0 = Instant::now();
        let mut last_c = vec![0f32; n * (p + q)];
        s2.critic_input(&mut self.ppo, &self.venv, &mut last_c);
        let mut last_v = vec![0f32; n];
        self.ppo.values(&last_c, n, &mut last_v);
        let infer_s = rs.infer_s + t0.elapsed().as_secs_f64();
        let t_learn = Instant::now();
        let cfg = &self.ppo.cfg;
        self.rollout
            .compute_returns(&last_v, cfg.gamma, cfg.lam, cfg.advantage_norm);
        let st = self
            .ppo
            .update(&self.rollout, &mut rng)
            .map_err(|e| match e {
                LearnError::Diverged { message, .. } => LearnError::Diverged {
                    iteration: it,
                    message,
                },
                e => e,
            })?;
        if self.ppo.ac.flat_params().iter().any(|x| !x.is_finite()) {
            return Err(LearnError::Diverged {
                iteration: it,
                message: "non-finite parameters after the update".into(),
            });
        }
        let mut r2 = iteration_rng(self.state.seed ^ 0x5747_0002_F1E7_0E5E, it);
        let wm = s2.update(&mut r2)?;
        let times = (rs.sim_s, infer_s, t_learn.elapsed().as_secs_f64());
        self.finish(it, t_start, rs.episodes, rs.reward_sum, times, st, Some(wm))
    }

    /// Counters, start sampling, the periodic evaluation (teacher runs only) and the log row.
    #[allow(clippy::too_many_arguments)]
    fn finish(
        &mut self,
        it: u64,
        t_start: Instant,
        episodes: Vec<EpisodeInfo>,
        reward_sum: f64,
        (sim_s, infer_s, learn_s): (f64, f64, f64),
        st: UpdateStats,
        stage1: Option<Stage1Log>,
    ) -> Result<IterLog, LearnError> {
        let n = self.venv.num_envs();
        let steps = self.ppo.cfg.steps_per_env;
        self.state.iteration = it;
        self.state.env_steps += (steps * n) as u64;
        let ne = episodes.len();
        let mean = |f: &dyn Fn(&EpisodeInfo) -> f64| {
            if ne == 0 {
                f64::NAN
            } else {
                episodes.iter().map(f).sum::<f64>() / ne as f64
            }
        };
        let mut terms = [f64::NAN; NUM_TERMS];
        for (k, term) in terms.iter_mut().enumerate() {
            *term = mean(&|e| e.terms[k]);
        }
        // Start-frame statistics, then the next iteration's distribution.
        let (mut s_ent, mut s_bin, mut s_p) = (f64::NAN, f64::NAN, f64::NAN);
        if let Some(smp) = self.sampler.as_mut() {
            for e in &episodes {
                smp.record(e.start_frame, e.length, e.terminated);
            }
            smp.update();
            self.venv.set_start_distribution(Some(smp.distribution()));
            self.state.start_failures = smp.state();
            s_ent = smp.normalized_entropy();
            let (b, p) = smp.top1();
            (s_bin, s_p) = (b as f64, p);
        }
        let (mut e_succ, mut e_len, mut e_mpbpe) = (f64::NAN, f64::NAN, f64::NAN);
        let mut e_student = [f64::NAN; 3];
        if self.settings.eval_every > 0 && it.is_multiple_of(self.settings.eval_every) {
            if let Some(mut pol) = self.student_policy()? {
                e_student = self.eval_frame0(&mut pol)?;
            }
            if self.stage2.is_none() {
                let mut pol = crate::teacher_policy::TeacherPolicy::from_actor_critic(
                    &self.ppo.ac,
                    self.contract.residual_actions,
                    1,
                );
                pol.feedforward = self.contract.feedforward();
                [e_succ, e_len, e_mpbpe] = self.eval_frame0(&mut pol)?;
            } else {
                // Stage 2's acting policy is the student.
                [e_succ, e_len, e_mpbpe] = e_student;
            }
        }
        let sb = self.skateboard;
        let std = self.ppo.ac.dist.std();
        let wall = t_start.elapsed().as_secs_f64();
        Ok(IterLog {
            iteration: it,
            env_steps: self.state.env_steps,
            steps_per_s: (steps * n) as f64 / wall,
            sim_s,
            infer_s,
            learn_s,
            wall_s: 0.0,
            mean_reward: reward_sum / (steps * n) as f64,
            mean_episode_length: mean(&|e| e.length as f64),
            mean_episode_return: mean(&|e| e.ret),
            episodes: ne,
            success_rate: mean(&|e| episode_success(e, sb) as u8 as f64),
            value_loss: st.value,
            surrogate_loss: st.surrogate,
            entropy: st.entropy,
            kl: st.kl,
            lr: st.lr as f64,
            action_std: std.iter().map(|&s| s as f64).sum::<f64>() / std.len() as f64,
            clip_fraction: st.clip_fraction,
            grad_norm: st.grad_norm,
            eval_success: e_succ,
            eval_episode_length: e_len,
            eval_mpbpe_mm: e_mpbpe,
            eval_student: e_student,
            start_entropy: s_ent,
            start_top1_bin: s_bin,
            start_top1_p: s_p,
            terminations: std::array::from_fn(|k| {
                mean(&|e| (e.termination == Some(haic_env::Termination::ALL[k])) as u8 as f64)
            }),
            terms,
            stage1,
        })
    }
}

/// A resumed run's settings: the checkpoint's own ([`RunSettings`]; for a checkpoint written
/// before them, `cfg`'s), `cfg.overrides` applied and this resume recorded. Returns them, whether
/// the envs continue from their saved state, and the mini-batch count when overridden.
///
/// # Errors
/// A bad override; a checkpoint that lacks what an exact continuation needs, naming each missing
/// piece, unless `env_state=fresh` asks for fresh episodes.
fn resume_settings(
    lc: &LoadedCheckpoint,
    cfg: &TrainConfig,
    threads: usize,
) -> Result<(RunSettings, bool, Option<usize>), LearnError> {
    let mut s = lc.meta.run.clone().unwrap_or_else(|| RunSettings::of(cfg));
    let has_state = lc.ckpt.get(crate::resume_state::TENSOR).is_some();
    let (mut fresh, mut overrides) = (false, Vec::new());
    let mut mb = lc.meta.ppo.num_mini_batches;
    for (k, v) in &cfg.overrides {
        if k == "env_state" {
            if v != "fresh" {
                return Err(LearnError::Config(format!("--override env_state={v}: expected env_state=fresh (the envs start fresh episodes)")));
            }
            fresh = true;
            overrides.push(Override {
                key: k.clone(),
                from: if has_state { "saved" } else { "not saved" }.into(),
                to: "fresh".into(),
            });
            continue;
        }
        let o = s.apply(&mut mb, k, v)?;
        if k == "envs" && o.from != o.to {
            // The saved episodes cannot be split among or extended to another number of envs.
            fresh = true;
        }
        overrides.push(o);
    }
    let mut missing = Vec::new();
    if lc.meta.run.is_none() {
        missing.push("the run's settings (envs, checkpoint_every, keep_checkpoints, eval_every, start sampling)");
    }
    if !has_state {
        missing.push("the environments' state (MuJoCo, random streams, episode bookkeeping), the rollout's step counters and the stage's per-env state");
    }
    if !missing.is_empty() && !fresh {
        return Err(LearnError::Config(format!(
            "{} was written before checkpoints held what an exact resume needs; it lacks {}. Continue it with fresh episodes (and the flags given now, or their defaults, for the settings it lacks) with --override env_state=fresh",
            lc.path.display(),
            missing.join(", and ")
        )));
    }
    s.resumes.push(ResumeRecord {
        at_iteration: lc.meta.state.iteration,
        threads,
        exact: !fresh,
        overrides,
    });
    Ok((
        s,
        !fresh,
        (mb != lc.meta.ppo.num_mini_batches).then_some(mb),
    ))
}

/// The resume state a checkpoint holds.
///
/// # Errors
/// [`LearnError::Format`] when it is missing or malformed.
fn read_resume_state(lc: &LoadedCheckpoint) -> Result<ResumeState, LearnError> {
    ResumeState::from_bytes(
        &get_bytes(&lc.ckpt, crate::resume_state::TENSOR)?,
        &lc.path.display().to_string(),
    )
}

/// A fresh run (or a new stage) must not write into a folder that already holds checkpoints.
fn ensure_no_checkpoints(out_dir: &Path) -> Result<(), LearnError> {
    let ck = out_dir.join("checkpoints");
    if !list_checkpoints(&ck)?.is_empty() {
        return Err(LearnError::Config(format!(
            "{} already holds checkpoints; resume it (--resume {}) or choose another output folder",
            ck.display(),
            out_dir.display()
        )));
    }
    Ok(())
}

/// `<run>` for `<run>/checkpoints/ckpt_x.bin` (or the file's folder).
fn run_dir_of(ckpt: &Path) -> PathBuf {
    let dir = ckpt.parent().unwrap_or(Path::new("."));
    if dir.file_name().is_some_and(|n| n == "checkpoints") {
        dir.parent().unwrap_or(Path::new(".")).to_path_buf()
    } else {
        dir.to_path_buf()
    }
}

fn prune(ckpt_dir: &Path, keep: Option<usize>) -> Result<(), LearnError> {
    if let Some(k) = keep {
        let all = list_checkpoints(ckpt_dir)?;
        if all.len() > k.max(1) {
            for (_, p) in &all[..all.len() - k.max(1)] {
                let _ = std::fs::remove_file(p);
                let _ = std::fs::remove_file(p.with_extension("json"));
            }
        }
    }
    Ok(())
}

/// Trains a teacher: per iteration a rollout of 32 steps × `num_envs`, the PPO update, one
/// `log.csv` row and a call of `progress`; a checkpoint (and `curves.png`) every
/// `checkpoint_every` iterations and at the end. Resumes from `cfg.resume` if set.
///
/// # Errors
/// Task, I/O, checkpoint-contract and divergence errors; neither `iterations` nor `minutes`
/// given.
pub fn train(
    cfg: TrainConfig,
    progress: &mut dyn FnMut(&IterLog),
) -> Result<TrainSummary, LearnError> {
    if cfg.iterations.is_none() && cfg.minutes.is_none() {
        return Err(LearnError::Config(
            "give an iteration target or a time budget in minutes".into(),
        ));
    }
    let t_run = Instant::now();
    let mut tr = Trainer::new(&cfg)?;
    let ckpt_dir = tr.run_dir.join("checkpoints");
    let (mut log, mut hist) = CsvLog::open(
        &tr.run_dir.join("log.csv"),
        tr.csv_header(),
        cfg.resume.as_ref().map(|_| tr.state.iteration),
    )?;
    let wall0 = tr.state.wall_s;
    let start_it = tr.state.iteration;
    let mut last: Option<IterLog> = None;
    let mut last_ckpt: Option<(u64, PathBuf)> = None;
    let (mut sim, mut inf, mut learn) = (0f64, 0f64, 0f64);
    // A teacher run keeps its best periodic evaluation in `RUN/best/`, and so does stage 2 (the
    // student's); stage 1 does not: its save also hard-copies the EMA adapters, which an extra
    // save would change.
    let best_dir = tr.run_dir.join("best");
    let keeps_best = tr.stage1.is_none();
    let mut best = if keeps_best {
        BestEval::load(&best_dir)?
    } else {
        None
    };
    let stopped = loop {
        if cfg.iterations.is_some_and(|n| tr.state.iteration >= n) {
            break StopReason::Iterations;
        }
        if cfg
            .minutes
            .is_some_and(|m| t_run.elapsed().as_secs_f64() >= m * 60.0)
        {
            break StopReason::TimeBudget;
        }
        if cfg
            .cancel
            .as_ref()
            .is_some_and(|c| c.load(Ordering::Relaxed))
        {
            break StopReason::Cancelled;
        }
        let mut row = tr.iteration()?;
        tr.state.wall_s = wall0 + t_run.elapsed().as_secs_f64();
        row.wall_s = tr.state.wall_s;
        sim += row.sim_s;
        inf += row.infer_s;
        learn += row.learn_s;
        let line = row.csv_row();
        log.push(&line)?;
        hist.push_csv_row(&line);
        progress(&row);
        if keeps_best && row.eval_episode_length.is_finite() {
            let rec = BestEval {
                iteration: row.iteration,
                env_steps: tr.state.env_steps,
                eval_success: row.eval_success,
                eval_episode_length: row.eval_episode_length,
                eval_mpbpe_mm: row.eval_mpbpe_mm,
            };
            if best.as_ref().is_none_or(|b| rec.beats(b)) {
                let p = tr.save()?;
                keep_best(&p, &best_dir, &rec)?;
                best = Some(rec);
                last_ckpt = Some((row.iteration, p));
                prune(&ckpt_dir, tr.settings.keep_checkpoints)?;
            }
        }
        let every = tr.settings.checkpoint_every;
        if every > 0 && row.iteration.is_multiple_of(every) {
            last_ckpt = Some((row.iteration, tr.save()?));
            plot::write_curves(&tr.run_dir.join("curves.png"), &hist)?;
            prune(&ckpt_dir, tr.settings.keep_checkpoints)?;
        }
        last = Some(row);
    };
    let checkpoint = match last_ckpt {
        Some((i, p)) if i == tr.state.iteration => p,
        _ => {
            let p = tr.save()?;
            plot::write_curves(&tr.run_dir.join("curves.png"), &hist)?;
            prune(&ckpt_dir, tr.settings.keep_checkpoints)?;
            p
        }
    };
    let n_run = tr.state.iteration - start_it;
    let busy = sim + inf + learn;
    Ok(TrainSummary {
        run_dir: tr.run_dir.clone(),
        iterations: tr.state.iteration,
        iterations_this_run: n_run,
        env_steps: tr.state.env_steps,
        checkpoint,
        last,
        wall_s: t_run.elapsed().as_secs_f64(),
        steps_per_s: if busy > 0.0 {
            (n_run as usize * tr.ppo.cfg.steps_per_env * tr.venv.num_envs()) as f64 / busy
        } else {
            0.0
        },
        sim_s: sim,
        infer_s: inf,
        learn_s: learn,
        stopped,
    })
}

#[cfg(test)]
mod tests;
