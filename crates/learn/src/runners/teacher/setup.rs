//! Setting up a [`Trainer`]: a fresh run, a resume (the run's own settings, `--override`, the
//! saved env and rollout state), a stage-1 run from a teacher, a stage-2 run from stage 1.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use haic_core::robot::NUM_ACTIONS;
use haic_env::{is_skateboard, ClipSet, TaskSpec, VecEnv};

use crate::algorithms::Ppo;
use crate::checkpoint::{
    get_bytes, list_checkpoints, LoadedCheckpoint, PolicyContract, TrainState,
};
use crate::resume_state::ResumeState;
use crate::run_settings::{Override, ResumeRecord, RunSettings};
use crate::run_values::off_or;
use crate::runners::config::TrainConfig;
use crate::runners::stage1::Stage1;
use crate::runners::stage2::Stage2;
use crate::storage::Rollout;
use crate::teacher_rows::TeacherRows;
use crate::threads::resolve_threads;
use crate::LearnError;

use super::{env_seed, Trainer};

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
        if !cfg.clips.is_empty()
            && (cfg.resume.is_some() || cfg.teacher.is_some() || cfg.finetune_from.is_some())
        {
            return Err(LearnError::Config(
                "--clips starts a teacher run over several clips; a resume, stage 1 (--teacher) and stage 2 (--from) train on the clips their run recorded".into(),
            ));
        }
        if cfg.resume.is_none() && !cfg.overrides.is_empty() {
            return Err(LearnError::Config(
                "--override changes a setting of a resumed run: it goes with --resume".into(),
            ));
        }
        // A resume: the newest checkpoint that reads back whole, and the run's own settings.
        let mut resumed = match &cfg.resume {
            Some(dir) => {
                let lc = LoadedCheckpoint::open(dir)?;
                for s in &lc.skipped {
                    eprintln!("resume: {s}");
                }
                Some(lc)
            }
            None => None,
        };
        let (settings, exact, mini_batches, grip_n) = match &mut resumed {
            Some(lc) => {
                let r = resume_settings(lc, cfg, threads)?;
                if let Some(sim) = r.sim {
                    // The run continues on the task with this `[sim]` table; its later
                    // checkpoints record the changed configuration.
                    lc.meta.task_config.sim = sim;
                }
                (r.settings, r.exact, r.mini_batches, r.grip_n)
            }
            None => (RunSettings::of(cfg), false, None, None),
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
                let spec = ClipSet::build(&task, &meta.task_config, &cfg.data_root)?;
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
                let spec = ClipSet::build(&task, &meta.task_config, &cfg.data_root)?;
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
                let mut contract = PolicyContract::like(&meta.contract, &spec.specs[0], &wanted);
                lc.check(&contract)?;
                if let Some(g) = grip_n {
                    // `--override grip_ff`: the reference action's squeeze from now on.
                    let mut ff = contract.feedforward();
                    ff.grip_n = g;
                    contract.set_feedforward(ff);
                }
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
                let set = task_clips(cfg)?;
                let spec = &set.specs[0];
                let (p, q) = (spec.layout.policy.dim(), spec.layout.privileged.dim());
                // The critic-only dynamics group (`dynamics_to_actor = false`; 0 by default).
                let k = spec.layout.dynamics.dim();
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
                // The critic's is `policy ++ privileged ++ dynamics`.
                let ppo = Ppo::new_split(
                    ppo_cfg,
                    if cfg.actor_policy_only { p } else { p + q },
                    p,
                    p + q + k,
                    NUM_ACTIONS,
                    cfg.seed,
                    threads,
                )?;
                let mut contract = if cfg.actor_policy_only {
                    PolicyContract::deployable(spec, &cfg.ppo)
                } else {
                    PolicyContract::teacher(spec, &cfg.ppo)
                };
                contract.residual_actions = cfg.residual_actions;
                let ff = haic_env::Feedforward {
                    gravity: cfg.gravity_ff,
                    grip_n: cfg.grip_ff_n,
                    pregrasp_s: cfg.pregrasp_s,
                };
                ff.check(cfg.residual_actions, &haic_env::FeedforwardNames::CONFIG)
                    .map_err(LearnError::Config)?;
                contract.set_feedforward(ff);
                let state = TrainState {
                    iteration: 0,
                    env_steps: 0,
                    seed: cfg.seed,
                    num_envs: settings.num_envs,
                    wall_s: 0.0,
                    start_failures: Vec::new(),
                    clip_failures: Vec::new(),
                    env_clips: Vec::new(),
                };
                (set, ppo, state, cfg.out_dir.clone(), contract)
            }
        };
        let fine = stage2.is_some();
        std::fs::create_dir_all(run_dir.join("checkpoints")).map_err(LearnError::io(&run_dir))?;
        let set = Arc::new(spec);
        let spec = set.specs[0].clone();
        let skateboard = is_skateboard(&spec);
        let mut ppo = ppo;
        if let Some(mb) = mini_batches {
            ppo.cfg.num_mini_batches = mb;
        }
        let n_envs = settings.num_envs;
        let venv = VecEnv::with_clips(
            set.clone(),
            n_envs,
            env_seed(state.seed, state.iteration),
            threads,
        )?;
        let (p, q, _) = venv.dims();
        let k = spec.layout.dynamics.dim();
        let mut rollout = Rollout::new(
            ppo.cfg.steps_per_env,
            n_envs,
            ppo.ac.actor_in(),
            p + q + k,
            NUM_ACTIONS,
        );
        rollout.set_shared_obs(ppo.ac.actor_norm == ppo.ac.critic_norm);
        let mut venv = venv;
        let multi = set.len() > 1;
        let sampler = settings.start_sampling.filter(|_| !multi).map(|sc| {
            let mut s = haic_env::StartSampler::new(sc, venv.start_frames());
            s.set_state(&state.start_failures);
            venv.set_start_distribution(Some(s.distribution()));
            s
        });
        let eval_of = |spec: &TaskSpec| -> Result<Arc<TaskSpec>, LearnError> {
            let mut eval_cfg = spec.cfg.clone();
            settings.eval_physics.apply(&mut eval_cfg);
            // The clip is already cut to the task's segment.
            eval_cfg.episode.clip_frames = None;
            Ok(Arc::new(TaskSpec::new(
                &spec.name,
                eval_cfg,
                (*spec.clip).clone(),
            )?))
        };
        let eval_spec = eval_of(&spec)?;
        let eval_more = set.specs[1..]
            .iter()
            .map(|s| eval_of(s))
            .collect::<Result<Vec<_>, _>>()?;
        let stage1 = match (
            loaded_stage1,
            cfg.stage1
                .as_ref()
                .filter(|_| cfg.resume.is_none() && !fine),
        ) {
            (Some(s1), _) => Some(s1),
            (None, Some(s1cfg)) => {
                if spec.objects.is_empty() {
                    return Err(LearnError::Config(format!(
                        "task `{}` has no objects: a motion-tracking task has no object state for a world model to estimate, so it has no stage 1 or 2; its student is the policy itself. Train that with --actor-obs policy (the observations a robot has) and deploy it with haic export",
                        spec.name
                    )));
                }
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
            if multi {
                // Each saved episode is on its clip: the env takes that clip's task first.
                venv.set_clip_indices(&state.env_clips)?;
            }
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
            let compact = resumed.as_ref().is_some_and(crate::checkpoint::is_compact);
            let what = if r.exact {
                "every env, rollout counter and stage history as saved"
            } else if compact {
                "fresh episodes and fresh Adam moments (a compact checkpoint), the saved learning rate"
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
        let clip_run = if multi {
            Some(crate::runners::clips::ClipRun::new(
                &set,
                settings.start_sampling,
                &state.clip_failures,
                &run_dir,
                cfg.resume.as_ref().map(|_| state.iteration),
                &mut venv,
            )?)
        } else {
            None
        };
        let t = Trainer {
            ppo,
            venv,
            state,
            run_dir,
            contract,
            rollout,
            rows: TeacherRows::default(),
            env_actions: vec![0.0; n_envs * NUM_ACTIONS],
            skateboard,
            sampler,
            clip_run,
            eval_spec,
            eval_more,
            settings,
            stage1,
            stage2,
        };
        t.write_config(cfg)?;
        Ok(t)
    }
}

/// What a resume continues with ([`resume_settings`]).
struct Resumed {
    /// The run's settings with this resume recorded.
    settings: RunSettings,
    /// The saved episodes continue (no override asked for fresh ones).
    exact: bool,
    /// `--override mini_batches`, where it changes the run's.
    mini_batches: Option<usize>,
    /// The task's `[sim]` table as `--override hand_shape` and `board_support_contacts` change
    /// it; `None` when neither is given.
    sim: Option<haic_env::config::SimConfig>,
    /// `--override grip_ff`: the residual teacher's new grip feedforward, N per hand.
    grip_n: Option<f64>,
}

/// `--override grip_ff=VALUE`'s force: `off` or `0` → 0 N, else a finite force ≥ 0.
fn grip_value(v: &str) -> Result<f64, LearnError> {
    haic_env::feedforward::off_or_non_negative(v).ok_or_else(|| {
        LearnError::Config(format!(
            "--override grip_ff={v}: expected {}",
            haic_env::feedforward::GRIP_EXPECTED
        ))
    })
}

/// How `--override grip_ff` names the settings it checks ([`haic_env::Feedforward::check`]).
const OVERRIDE_NAMES: haic_env::FeedforwardNames = haic_env::FeedforwardNames {
    gravity: "the run's gravity feedforward",
    grip: "grip_ff",
    pregrasp: "the run's pre-grasp window",
    sep: " ",
    residual: "a residual teacher's run",
};

/// An override of one field of the task's `[sim]` table on resume: applies `edit` to the run's copy
/// of the checkpoint's `[sim]` table (made on the first such override) and returns the change as
/// recorded in the run's resume history.
fn sim_override(
    lc: &LoadedCheckpoint,
    sim: &mut Option<haic_env::config::SimConfig>,
    key: &str,
    from: String,
    to: String,
    edit: impl FnOnce(&mut haic_env::config::SimConfig),
) -> Override {
    edit(sim.get_or_insert_with(|| lc.meta.task_config.sim.clone()));
    Override {
        key: key.into(),
        from,
        to,
    }
}

/// A resumed run's settings: the checkpoint's own ([`RunSettings`]; for a checkpoint written
/// before them, `cfg`'s), `cfg.overrides` applied and this resume recorded. Returns them with
/// whether the envs continue from their saved state and each override that changes more than the
/// settings (mini-batches, the task's `[sim]` table, grip force): a [`Resumed`].
///
/// # Errors
/// A bad override; a checkpoint that lacks what an exact continuation needs, naming each missing
/// piece, unless `env_state=fresh` asks for fresh episodes.
fn resume_settings(
    lc: &LoadedCheckpoint,
    cfg: &TrainConfig,
    threads: usize,
) -> Result<Resumed, LearnError> {
    let mut s = lc.meta.run.clone().unwrap_or_else(|| RunSettings::of(cfg));
    let has_state = lc.ckpt.get(crate::resume_state::TENSOR).is_some();
    let (mut fresh, mut overrides) = (false, Vec::new());
    let (mut sim, mut grip_n) = (None::<haic_env::config::SimConfig>, None);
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
        // A field of the task's `[sim]` table: the saved episodes ran in the other model or under
        // the other contact rule, so the envs start fresh ones.
        if k == "hand_shape" {
            use haic_core::robot::model::HandShape;
            if HandShape::parse(v).is_none() {
                return Err(LearnError::Config(format!(
                    "--override hand_shape={v}: expected {}",
                    HandShape::CHOICES
                )));
            }
            let from = lc.meta.task_config.sim.hand_shape.clone();
            overrides.push(sim_override(lc, &mut sim, k, from, v.clone(), |c| {
                c.hand_shape = v.clone()
            }));
            fresh = true;
            continue;
        }
        if k == "board_support_contacts" {
            let b = match v.as_str() {
                "true" | "on" => true,
                "false" | "off" => false,
                _ => {
                    return Err(LearnError::Config(format!(
                        "--override board_support_contacts={v}: expected true or false"
                    )))
                }
            };
            let from = lc.meta.task_config.sim.board_support_contacts.to_string();
            overrides.push(sim_override(lc, &mut sim, k, from, b.to_string(), |c| {
                c.board_support_contacts = b
            }));
            fresh = true;
            continue;
        }
        if k == "grip_ff" {
            let g = grip_value(v)?;
            let c = &lc.meta.contract;
            if lc.meta.stage1.is_some() || lc.meta.stage2.is_some() {
                return Err(LearnError::Config(format!(
                    "--override grip_ff={v}: {} is a stage-1 or stage-2 run; the grip feedforward belongs to a residual teacher's run",
                    lc.path.display()
                )));
            }
            let ff = haic_env::Feedforward {
                grip_n: g,
                ..c.feedforward()
            };
            ff.check(c.residual_actions, &OVERRIDE_NAMES).map_err(|e| {
                LearnError::Config(format!(
                    "--override grip_ff={v} on {}: {e}",
                    lc.path.display()
                ))
            })?;
            // The policy's input is unchanged: the episodes continue.
            overrides.push(Override {
                key: k.clone(),
                from: off_or(c.reference_grip_n),
                to: off_or(g),
            });
            grip_n = Some(g);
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
    crate::checkpoint::refuse_policy_only(lc, "a resume")?;
    if crate::checkpoint::is_compact(lc) && !fresh {
        return Err(LearnError::Config(format!(
            "{} is a compact checkpoint (`haic checkpoint compact`): it holds the networks, normalizers, counters and learning rate, but neither the environments' state nor the Adam moments. Continue it with fresh episodes and a fresh optimizer at its learning rate with --override env_state=fresh",
            lc.path.display()
        )));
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
    Ok(Resumed {
        settings: s,
        exact: !fresh,
        mini_batches: (mb != lc.meta.ppo.num_mini_batches).then_some(mb),
        sim,
        grip_n,
    })
}

/// The clips of a fresh run: the task's own, or `cfg.clips` (recorded as the task config's
/// `clips`, `clip` becoming the first); the same task as `TaskSpec::builtin` for one clip.
fn task_clips(cfg: &TrainConfig) -> Result<ClipSet, LearnError> {
    let mut tc = haic_env::load_task(&cfg.task)?;
    let task = Path::new(&cfg.task)
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| cfg.task.clone());
    if let Some(first) = cfg.clips.first() {
        tc.clip = first.clone();
        tc.clips = cfg.clips.clone();
    }
    Ok(ClipSet::build(&task, &tc, &cfg.data_root)?)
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
