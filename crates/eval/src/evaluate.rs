//! Evaluation of a trained policy (a teacher, or the student of a stage-1/2 checkpoint) with the
//! paper's metrics ([`evaluate`], settings [`EvalOptions`]).
//!
//! Episodes start at clip frame 0 and run the deterministic policy (the Gaussian's mean) with
//! recording on until termination or time-out; each episode's record gives the metrics of
//! `haic_core::metrics` (mean ± population std over episodes). Success = reached the clip's end
//! without termination (skateboard: and "glide", a foot on the board for more than 1 s).
//!
//! Physics protocol ([`Physics`]): `nominal` (the default, the tables' protocol) turns off domain
//! randomization, pushes and observation noise, so every episode from frame 0 is the same
//! deterministic rollout; `randomized` keeps the task's training randomization (per-episode
//! seeds), the protocol of a robustness table. The report names the protocol.
//!
//! The report and its JSON are `haic_learn::eval_json` ([`EvalReport`], built by
//! [`crate::episode_report`]); the episodes run through the env's episode runner
//! ([`haic_env::run_episodes_with`]).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use haic_env::{is_skateboard, run_episodes_with, BatchStep, TaskSpec, VecEnv};
use haic_learn::checkpoint::{open_for_task, LoadedCheckpoint};
use haic_learn::eval_json::ClipEval;
use haic_learn::eval_json::{ObjectErrorsOf, ObjectTrajectory};
use haic_learn::threads::resolve_threads;
use haic_learn::world_model::object_errors;
use haic_learn::{EvalActor, EvalReport, LearnError, Physics, StudentPolicy};

use crate::episode_report::report;
use crate::EvalError;

/// Evaluation settings.
#[derive(Clone, Debug)]
pub struct EvalOptions {
    /// Task name or `.toml` path; `None` = the checkpoint's own resolved task config.
    pub task: Option<String>,
    /// Clip data root.
    pub data_root: PathBuf,
    /// Episodes to run.
    pub episodes: usize,
    /// Seed of the environments.
    pub seed: u64,
    /// Threads (0 = all cores).
    pub threads: usize,
    /// Episodes run side by side (environments per batch).
    pub parallel: usize,
    /// Nominal or randomized physics.
    pub physics: Physics,
    /// Which policy of the checkpoint acts.
    pub actor: EvalActor,
    /// Clip frame every episode starts at (0 = the clip's first); success is reaching the clip's
    /// end from there. A diagnostic of one phase (box_1's lift from frame 100); the tables use 0.
    pub start_frame: usize,
}

impl Default for EvalOptions {
    fn default() -> Self {
        EvalOptions {
            task: None,
            data_root: haic_env::spec::default_data_root(),
            episodes: 64,
            seed: 0,
            threads: 0,
            parallel: 16,
            physics: Physics::Randomized,
            actor: EvalActor::Auto,
            start_frame: 0,
        }
    }
}

/// Episodes' statistics and records, as the env's episode runner returns them.
type Episodes = (
    Vec<haic_env::EpisodeInfo>,
    Vec<haic_core::metrics::EpisodeRecord>,
);

/// Runs `opts.episodes` deterministic episodes from frame 0 with the policy of `checkpoint`
/// (a `.bin` file, a run folder or a checkpoints folder — then the latest checkpoint).
///
/// A multi-clip run (its task config lists `clips`, `haic train --clips`) runs `opts.episodes`
/// episodes on each clip (the same seeds, frame `opts.start_frame` of each): the report's
/// `clips` holds each clip's, and its own fields pool all of them (a student's world-model
/// errors stay per clip).
///
/// # Errors
/// Checkpoint or task problems; a checkpoint whose contract does not fit the task.
pub fn evaluate(checkpoint: &Path, opts: &EvalOptions) -> Result<EvalReport, EvalError> {
    evaluate_edited(checkpoint, opts, &|_| {})
}

/// [`evaluate`] with `edit` applied to the task's config (each clip's, for a multi-clip run)
/// before `opts.physics` is: `haic robustness --leave-one-out` holds one group of the training
/// randomization this way ([`crate::leave_one_out`]). The report names the task as `evaluate`'s
/// does.
///
/// # Errors
/// As [`evaluate`].
pub fn evaluate_edited(
    checkpoint: &Path,
    opts: &EvalOptions,
    edit: &dyn Fn(&mut haic_env::TaskConfig),
) -> Result<EvalReport, EvalError> {
    if opts.episodes == 0 {
        return Err(LearnError::Config("episodes must be ≥ 1".into()).into());
    }
    let (lc, mut spec) = open_for_task(checkpoint, opts.task.as_deref(), &opts.data_root)?;
    edit(&mut spec.cfg);
    let threads = resolve_threads(opts.threads);
    if spec.cfg.clips.len() <= 1 {
        return Ok(evaluate_spec(&lc, spec, opts, threads)?.0);
    }
    let set = haic_env::ClipSet::build(&spec.name, &spec.cfg, &opts.data_root)?;
    let names = set.clips.clone();
    let (mut infos, mut records, mut rows) = (Vec::new(), Vec::new(), Vec::new());
    for (k, s) in set.specs.into_iter().enumerate() {
        let mut s = Arc::try_unwrap(s).map_err(|_| {
            LearnError::Config("a clip's task is shared while it is evaluated".into())
        })?;
        edit(&mut s.cfg);
        haic_learn::checkpoint::check_task_fit(&lc, &s)?;
        let (r, (i, rec)) = evaluate_spec(&lc, s, opts, threads)?;
        infos.extend(i);
        records.extend(rec);
        rows.push(ClipEval {
            index: k,
            clip: names[k].clone(),
            report: r,
        });
    }
    let mut pooled = report(
        &spec,
        lc.path.clone(),
        lc.meta.state.iteration,
        opts.physics,
        &infos,
        &records,
        is_skateboard(&spec),
    );
    pooled.actor = rows[0].report.actor.clone();
    pooled.clips = rows;
    Ok(pooled)
}

/// [`evaluate`] on one task: the report and its episodes.
fn evaluate_spec(
    lc: &LoadedCheckpoint,
    spec: TaskSpec,
    opts: &EvalOptions,
    threads: usize,
) -> Result<(EvalReport, Episodes), EvalError> {
    if haic_learn::policy::picks_student(lc, opts.actor) {
        return evaluate_student(lc, spec, opts, threads);
    }
    // Stage 2's `ac` is the student; its frozen teacher is kept under `teacher`.
    let mut policy = haic_learn::policy::teacher_of(lc, threads)?;
    let mut spec = spec;
    opts.physics.apply(&mut spec.cfg);
    let spec = Arc::new(spec);
    let skate = is_skateboard(&spec);
    let mut act = |v: &VecEnv, _: &BatchStep<'_>, out: &mut [f32]| policy.act_env(v, out);
    let (infos, records) = run_episodes_with(
        &mut act,
        &spec,
        opts.episodes,
        opts.parallel,
        opts.seed,
        threads,
        opts.start_frame,
    )?;
    let r = report(
        &spec,
        lc.path.clone(),
        lc.meta.state.iteration,
        opts.physics,
        &infos,
        &records,
        skate,
    );
    Ok((r, (infos, records)))
}

/// [`evaluate`] for the student of a stage-1/2 checkpoint: the same episodes, plus the object
/// adapter's errors and the first episode's object trajectory.
fn evaluate_student(
    lc: &LoadedCheckpoint,
    mut spec: TaskSpec,
    opts: &EvalOptions,
    threads: usize,
) -> Result<(EvalReport, Episodes), EvalError> {
    let mut policy = StudentPolicy::from_checkpoint(lc, threads)?;
    if spec.layout.policy.dim() != policy.policy_dim() {
        return Err(LearnError::Config(format!(
            "{}: the student reads a `policy` group of {} numbers, task `{}` has {}",
            lc.path.display(),
            policy.policy_dim(),
            spec.name,
            spec.layout.policy.dim()
        ))
        .into());
    }
    opts.physics.apply(&mut spec.cfg);
    let spec = Arc::new(spec);
    let skate = is_skateboard(&spec);
    let n_obj = policy.world_model.num_objects();
    let w = haic_core::contract::OBJECT_STATE_DIM * n_obj;
    // The object the trajectory follows: the first dynamic one (else the first).
    let traj_obj = spec
        .objects
        .iter()
        .position(|o| o.asset.is_dynamic())
        .unwrap_or(0);
    let ob = &spec.objects[traj_obj];
    let obj_body = spec.scene.objects[ob.index].body;
    let clip_body = spec.scene.objects[ob.index].clip_body;
    let pelvis = spec.scene.scene.robot.tracked_body[0];
    let mut traj = ObjectTrajectory {
        object: spec.scene.objects[ob.index].name.clone(),
        ..Default::default()
    };
    let (mut pred, mut target) = (Vec::new(), Vec::new());
    let mut failure: Option<LearnError> = None;
    let mut act = |v: &VecEnv, at: &BatchStep<'_>, out: &mut [f32]| {
        if let Err(e) = policy.act_env(v, out) {
            failure.get_or_insert(e);
            out.fill(0.0);
            return;
        }
        let s_hat = policy.state_estimate();
        for i in (0..v.num_envs()).filter(|&i| !at.done[i]) {
            // The first observation of an episode has no acceleration yet: no valid target.
            if at.step > 0 {
                pred.extend_from_slice(&s_hat[i * w..(i + 1) * w]);
                target.extend_from_slice(&v.world_model[i * w..(i + 1) * w]);
            }
            if at.first_episode == 0 && i == 0 {
                let e = &v.envs()[0];
                let d = e.mj_data();
                let (rp, rq) = (d.xpos()[pelvis], d.xquat()[pelvis]);
                let p = &s_hat[haic_core::contract::OBJECT_STATE_DIM * traj_obj..][..3];
                let local = [p[0] as f64, p[1] as f64, p[2] as f64];
                traj.t_s
                    .push(at.step as f64 / haic_core::contract::CONTROL_HZ);
                traj.predicted
                    .push(haic_core::math::frame_to_world(rp, rq, local));
                traj.simulated.push(d.xpos()[obj_body]);
                traj.reference
                    .push(spec.clip.body_pos_w(e.frame().min(spec.frames() - 1))[clip_body]);
            }
        }
    };
    let (infos, records) = run_episodes_with(
        &mut act,
        &spec,
        opts.episodes,
        opts.parallel,
        opts.seed,
        threads,
        opts.start_frame,
    )?;
    if let Some(e) = failure {
        return Err(e.into());
    }
    let rows = pred.len() / w.max(1);
    let mut r = report(
        &spec,
        lc.path.clone(),
        lc.meta.state.iteration,
        opts.physics,
        &infos,
        &records,
        skate,
    );
    r.actor = "student".into();
    // Each object's columns on their own, and the dynamic objects' pooled.
    let d = haic_core::contract::OBJECT_STATE_DIM;
    let gather = |which: &[usize], v: &[f32]| -> Vec<f32> {
        v.chunks_exact(w)
            .flat_map(|row| {
                which
                    .iter()
                    .flat_map(move |&k| row[k * d..(k + 1) * d].iter().copied())
            })
            .collect()
    };
    for (k, o) in spec.objects.iter().enumerate().take(n_obj) {
        let e = object_errors(&gather(&[k], &pred), &gather(&[k], &target), rows, 1)?;
        r.world_model_objects.push(ObjectErrorsOf {
            object: spec.scene.objects[o.index].name.clone(),
            dynamic: o.asset.is_dynamic(),
            errors: e,
        });
    }
    let dynamic: Vec<usize> = r
        .world_model_objects
        .iter()
        .enumerate()
        .filter(|(_, o)| o.dynamic)
        .map(|(k, _)| k)
        .collect();
    let pooled = if dynamic.is_empty() {
        (0..n_obj).collect()
    } else {
        dynamic
    };
    r.world_model = Some(object_errors(
        &gather(&pooled, &pred),
        &gather(&pooled, &target),
        rows,
        pooled.len(),
    )?);
    r.trajectory = Some(traj);
    Ok((r, (infos, records)))
}
