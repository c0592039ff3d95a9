//! Sim2sim: the exported runtime artifact run by the real deploy stack against the sim bridge's
//! physics, scored like `haic eval`, next to the same artifact in the training simulator.
//!
//! **What runs.** Per episode, in one process and lock-step (no DDS; DDS adds transport only):
//!
//! * the robot is [`haic_bridge::SimBridge`] on a copy of the episode's env model (the clip's
//!   scene with its objects and terrain, randomized when asked) at the bridge's own physics:
//!   0.25 ms steps, 8 per 2 ms bridge step, the Unitree motor law from the latest `LowCmd`
//!   before every physics step, no gantry;
//! * the controller is `haic deploy`'s: [`haic_deploy::run_deploy`] over a
//!   [`haic_deploy::Controller`] with the artifact's FSM configuration, on the CDR
//!   [`haic_deploy::loopback`] link and a [`haic_deploy::ManualClock`] advanced 2 ms per tick,
//!   the [`haic_deploy::PolicyRuntime`] called every 10th tick (50 Hz) from the newest state, as
//!   `haic deploy` calls it (so it reads the state of the previous 2 ms tick);
//! * the episode starts at clip frame 0 with robot and objects at the clip's state, written by
//!   the env's own reset. The FSM is walked ZeroTorque → MoveToDefault → Hold → RunPolicy while
//!   the physics is held at that state; the episode's clock starts on entering RunPolicy.
//! * every 20 ms of bridge physics the env judges the state reached ([`haic_env::Env::step_external`]):
//!   its clip clock, terminations (fall, tracking), success, reward and metric recording, the
//!   same code as `haic eval`. A Damping FSM (tip-over) keeps the physics running until the
//!   env's rules end the episode.
//!
//! **The comparison row** ("training sim") runs the same artifact through the same runtime in the
//! training env (5 ms physics, PD inside the env) with `haic_learn`'s episode runner, the env's
//! readings as the robot's; the two rows differ by the physics and the deploy stack only.
//! Randomized physics carries over to the bridge as the episode's randomized MuJoCo model (the
//! parameters the env writes into its model copy at reset, e.g. masses and friction); what the
//! env applies outside the model — PD gain scales (the bridge applies the command's gains),
//! encoder offsets, action delay, pushes — does not act on the bridge.

use std::cell::Cell;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use haic_bridge::{SimBridge, SimConfig, BRIDGE_PHYSICS_DT_S, BRIDGE_SUBSTEPS};
use haic_core::metrics::EpisodeRecord;
use haic_core::robot::NUM_ACTIONS;
use haic_deploy::{
    loopback, run_deploy, Controller, Fsm, Input, ManualClock, Mode, PolicyArtifact, PolicyRuntime,
    RobotState, RobotTransport, RunConfig,
};
use haic_env::run_episodes_with;
use haic_env::{Env, EpisodeInfo, TaskSpec};
use haic_learn::{EvalReport, Physics};

use crate::EvalError;

/// Sim2sim settings.
#[derive(Clone, Debug)]
pub struct Sim2SimOptions {
    /// The task, a shipped task's name or a task `.toml` file: the artifact's (a file's stem is
    /// its name), or a file that feeds the artifact the same observation (the same clip, history,
    /// action mapping and reference table: a probe that changes only the physics,
    /// randomization or rules); `None`: the artifact's, which must then be a shipped task.
    pub task: Option<String>,
    /// Clip data root.
    pub data_root: PathBuf,
    /// Episodes (each from frame 0).
    pub episodes: usize,
    /// Seed of the envs (randomized physics).
    pub seed: u64,
    /// Nominal or randomized physics.
    pub physics: Physics,
    /// Cap on control steps per episode (a time-out, as the task's `max_steps`); `None`: the task's.
    pub max_steps: Option<usize>,
    /// The checkpoint (file or run folder) the artifact was exported from: when set, its
    /// `haic eval` row ([`crate::evaluate::evaluate`], same task, episodes, seed and physics; the
    /// task's own episode length) is reported too.
    pub checkpoint: Option<PathBuf>,
    /// The bridge's physics step, s (default [`BRIDGE_PHYSICS_DT_S`], 0.25 ms): a probe of how
    /// much of a gap is the integration step's. It must divide the 2 ms bridge step
    /// ([`BRIDGE_PHYSICS_DT_S`] · [`BRIDGE_SUBSTEPS`]): 0.25, 0.5, 1 or 2 ms; or be the training
    /// env's 5 ms, run as one physics step per 5 ms bridge step (see `bridge_config`).
    pub bridge_physics_dt_s: f64,
}

impl Default for Sim2SimOptions {
    fn default() -> Self {
        Self {
            task: None,
            data_root: haic_env::spec::default_data_root(),
            episodes: 1,
            seed: 0,
            physics: Physics::Nominal,
            max_steps: None,
            checkpoint: None,
            bridge_physics_dt_s: BRIDGE_PHYSICS_DT_S,
        }
    }
}

/// The bridge configuration of an episode: no gantry, and `physics_dt_s` with as many substeps
/// as fill the 2 ms bridge step; or the training env's own step
/// ([`haic_sim::mjcf::PHYSICS_DT_S`], 5 ms) as one substep of a 5 ms bridge step (200 Hz
/// states, the deploy clock's 50 Hz policy every 4 ticks): the deploy stack against the training
/// simulator's integration, motor law for motor law, to tell the integration step's share of a
/// gap from the deploy pipeline's.
///
/// # Errors
/// A step that is not positive, or neither divides 2 ms into whole substeps nor is 5 ms.
fn bridge_config(physics_dt_s: f64) -> Result<SimConfig, EvalError> {
    let period_s = BRIDGE_PHYSICS_DT_S * f64::from(BRIDGE_SUBSTEPS);
    let n = (period_s / physics_dt_s).round();
    let substeps = if physics_dt_s == haic_sim::mjcf::PHYSICS_DT_S {
        1
    } else if physics_dt_s > 0.0 && n >= 1.0 && (n * physics_dt_s - period_s).abs() < 1e-12 {
        n as u32
    } else {
        return Err(EvalError::invalid(
            "--bridge-dt-ms",
            format!(
                "{} ms: expected a physics step that divides the {} ms bridge step (0.25, 0.5, 1 or 2), or {} (the training env's, as a {} ms bridge step)",
                physics_dt_s * 1e3,
                period_s * 1e3,
                haic_sim::mjcf::PHYSICS_DT_S * 1e3,
                haic_sim::mjcf::PHYSICS_DT_S * 1e3,
            ),
        ));
    };
    Ok(SimConfig {
        gantry: None,
        physics_dt_s,
        substeps,
        ..SimConfig::default()
    })
}

/// Both rows and the deploy side's counters.
#[derive(Clone, Debug)]
pub struct Sim2SimReport {
    /// The artifact against the bridge's physics through the deploy stack.
    pub sim2sim: EvalReport,
    /// The artifact in the training simulator.
    pub training_sim: EvalReport,
    /// `haic eval` of [`Sim2SimOptions::checkpoint`], if given.
    pub checkpoint_eval: Option<EvalReport>,
    /// Episodes in which the deploy FSM left RunPolicy (it damped) before the episode ended.
    pub fsm_damped: usize,
    /// Bridge physics steps over all episodes.
    pub physics_steps: u64,
    /// The bridge's physics step these episodes ran at, s ([`Sim2SimOptions::bridge_physics_dt_s`]).
    pub bridge_physics_dt_s: f64,
}

impl Sim2SimReport {
    /// `{sim2sim: <eval JSON>, training_sim: <eval JSON>, gap: {success_rate, E_…: sim2sim − training}, fsm_damped, physics_steps, bridge_physics_dt_s}`.
    pub fn to_json(&self) -> serde_json::Value {
        let mut gap = serde_json::Map::new();
        gap.insert(
            "success_rate".into(),
            serde_json::json!(self.sim2sim.success_rate - self.training_sim.success_rate),
        );
        for s in &self.sim2sim.metrics.stats {
            if let Some(t) = self.training_sim.metrics.get(s.name) {
                let d = s.mean - t.mean;
                gap.insert(
                    s.name.replace('-', "_"),
                    if d.is_finite() {
                        serde_json::json!(d)
                    } else {
                        serde_json::Value::Null
                    },
                );
            }
        }
        serde_json::json!({
            "sim2sim": self.sim2sim.to_json(),
            "training_sim": self.training_sim.to_json(),
            "checkpoint_eval": self.checkpoint_eval.as_ref().map(|r| r.to_json()),
            "gap": gap,
            "fsm_damped": self.fsm_damped,
            "physics_steps": self.physics_steps,
            "bridge_physics_dt_s": self.bridge_physics_dt_s,
        })
    }
}

fn resolve(artifact: &PolicyArtifact, opts: &Sim2SimOptions) -> Result<Arc<TaskSpec>, EvalError> {
    let own = &artifact.contract.task;
    // A shipped task by name, or a task file (its name is the file's stem, as in training). A file
    // named otherwise must feed the artifact the same observation (`contract_mismatch`): a probe
    // that extends the artifact's task and changes only its physics, randomization or rules.
    let (source, renamed) = match &opts.task {
        Some(t) => {
            let file = haic_env::config::is_task_file(t);
            let name = if file {
                Path::new(t)
                    .file_stem()
                    .map_or_else(|| t.clone(), |s| s.to_string_lossy().into_owned())
            } else {
                t.clone()
            };
            if &name != own && !file {
                return Err(EvalError::invalid(
                    "--task",
                    format!("the artifact was exported for task `{own}`, not `{t}`: its reference table and observation belong to `{own}`"),
                ));
            }
            (t.clone(), &name != own)
        }
        None => (own.clone(), false),
    };
    if opts.episodes == 0 {
        return Err(EvalError::invalid("--episodes", "must be ≥ 1"));
    }
    let mut spec = TaskSpec::builtin(&source, &opts.data_root)?;
    if renamed {
        if let Some(why) = contract_mismatch(&spec, artifact) {
            return Err(EvalError::invalid(
                "--task",
                format!("{source}: the artifact was exported for task `{own}`, and this task file does not feed it `{own}`'s observation: {why}"),
            ));
        }
    }
    if spec.frames() != artifact.contract.reference.frames {
        return Err(EvalError::invalid(
            "policy",
            format!(
                "the artifact's reference has {} frames, task `{own}`'s clip {}",
                artifact.contract.reference.frames,
                spec.frames()
            ),
        ));
    }
    // The same physics as `haic eval` under that name (its `checkpoint_eval` row runs it).
    opts.physics.apply(&mut spec.cfg);
    if let Some(m) = opts.max_steps {
        spec.cfg.episode.max_steps = m.max(1);
    }
    Ok(Arc::new(spec))
}

/// Why `spec` (a task file named otherwise than the artifact's task) cannot run `artifact`, or
/// `None` when it feeds it the same observation: the same clip, proprioceptive history and action
/// mapping, and the same reference table (every frame's row and the point clouds, bit for bit).
fn contract_mismatch(spec: &TaskSpec, artifact: &PolicyArtifact) -> Option<String> {
    let (c, d) = (&artifact.contract, spec.task_description());
    if d.clip != c.reference.clip {
        return Some(format!(
            "its clip is `{}`, expected `{}`",
            d.clip, c.reference.clip
        ));
    }
    if d.joint_pos_history != c.history.joint_pos_history
        || d.prev_actions != c.history.prev_actions
    {
        return Some(format!(
            "its proprioceptive history is joint positions {:?} and {} previous actions, expected {:?} and {}",
            d.joint_pos_history, d.prev_actions, c.history.joint_pos_history, c.history.prev_actions
        ));
    }
    if d.action_mapping != c.action_mapping || d.action_scale[..] != c.action_scale[..] {
        return Some("its action mapping or action scale differs from the artifact's".into());
    }
    match haic_deploy::artifact::build_reference_table(
        &spec.clip,
        &d.reference,
        &d.default_joint_pos,
    ) {
        Ok(table) if table == artifact.reference => None,
        Ok(_) => Some(
            "its reference table (future steps, keypoints, objects or point clouds) differs from the artifact's".into(),
        ),
        Err(e) => Some(format!("its reference table cannot be built: {e}")),
    }
}

/// The row of `artifact`'s episodes, naming the policy that acted (an exported student carries
/// its world model).
fn report(
    artifact: &PolicyArtifact,
    spec: &TaskSpec,
    path: &Path,
    physics: Physics,
    infos: &[EpisodeInfo],
    records: &[EpisodeRecord],
) -> EvalReport {
    let mut r =
        crate::episode_report::episode_report(spec, path.to_path_buf(), 0, physics, infos, records);
    if artifact.contract.student.is_some() {
        r.actor = "student".into();
    }
    r
}

/// Runs `opts.episodes` sim2sim episodes of the artifact at `path` and the same number in the
/// training simulator (see the module doc).
///
/// # Errors
/// A task other than the artifact's, an artifact that does not load or fit, env or bridge
/// failures (a MuJoCo instability in the bridge among them).
pub fn sim2sim(path: &Path, opts: &Sim2SimOptions) -> Result<Sim2SimReport, EvalError> {
    let artifact =
        PolicyArtifact::load(path).map_err(|e| EvalError::invalid("policy", e.to_string()))?;
    let spec = resolve(&artifact, opts)?;
    let cfg = bridge_config(opts.bridge_physics_dt_s)?;
    let mut rt =
        PolicyRuntime::new(&artifact).map_err(|e| EvalError::invalid("policy", e.to_string()))?;

    let (mut infos, mut records) = (Vec::new(), Vec::new());
    let (mut fsm_damped, mut physics_steps) = (0, 0);
    for ep in 0..opts.episodes {
        let (info, rec, damped, steps) = episode(
            &spec,
            &mut rt,
            &artifact,
            &cfg,
            opts.seed.wrapping_add(ep as u64),
        )?;
        infos.push(info);
        records.push(rec);
        fsm_damped += damped as usize;
        physics_steps += steps;
    }
    let sim2sim = report(&artifact, &spec, path, opts.physics, &infos, &records);

    // The same artifact, the same runtime, in the training env.
    let mut runtimes = [rt];
    let mut act = |v: &haic_env::VecEnv, at: &haic_env::BatchStep<'_>, out: &mut [f32]| {
        for (i, env) in v.envs().iter().enumerate() {
            let r = &mut runtimes[i];
            if at.step == 0 {
                r.reset(0);
            }
            let (q, dq, imu_quat, gyro) = env.raw_robot_state();
            r.tick(
                &RobotState {
                    q,
                    dq,
                    imu_quat,
                    gyro,
                },
                env.frame(),
            );
            out[i * NUM_ACTIONS..(i + 1) * NUM_ACTIONS].copy_from_slice(r.action());
        }
    };
    let (ti, tr) = run_episodes_with(&mut act, &spec, opts.episodes, 1, opts.seed, 1, 0)?;
    let training_sim = report(&artifact, &spec, path, opts.physics, &ti, &tr);
    let checkpoint_eval = match &opts.checkpoint {
        None => None,
        Some(c) => {
            let eo = crate::evaluate::EvalOptions {
                // The task as given (a task file's path, which its name alone does not find).
                task: opts.task.clone().or_else(|| Some(spec.name.clone())),
                data_root: opts.data_root.clone(),
                episodes: opts.episodes,
                seed: opts.seed,
                threads: 1,
                parallel: 1,
                physics: opts.physics,
                actor: haic_learn::EvalActor::Auto,
                start_frame: 0,
            };
            Some(crate::evaluate::evaluate(c, &eo)?)
        }
    };
    Ok(Sim2SimReport {
        sim2sim,
        training_sim,
        checkpoint_eval,
        fsm_damped,
        physics_steps,
        bridge_physics_dt_s: cfg.physics_dt_s,
    })
}

fn episode(
    spec: &Arc<TaskSpec>,
    rt: &mut PolicyRuntime,
    artifact: &PolicyArtifact,
    cfg: &SimConfig,
    seed: u64,
) -> Result<(EpisodeInfo, EpisodeRecord, bool, u64), EvalError> {
    let lay = &spec.layout;
    let (mut pol, mut prv, mut wm) = (
        vec![0f32; lay.policy.dim()],
        vec![0f32; lay.privileged.dim()],
        vec![0f32; lay.world_model.dim()],
    );
    let mut env = Env::new(spec.clone(), seed);
    env.set_recording(true);
    env.reset(Some(0), &mut pol, &mut prv, &mut wm);
    let mut bridge = SimBridge::on_model(
        &spec.name,
        env.mj_data().model(),
        &spec.scene.scene.robot,
        cfg,
    )
    .map_err(|e| EvalError::invalid("sim bridge", e.to_string()))?;
    bridge.set_state(env.mj_data().qpos(), env.mj_data().qvel());

    let (link, mut robot) = loopback();
    let clock = ManualClock::new();
    let period = Duration::from_secs_f64(bridge.period_s());
    let mut fsm_cfg = rt.fsm_config();
    fsm_cfg.move_duration = period; // the physics is held during the walk to RunPolicy
    let fsm = Fsm::new(fsm_cfg).map_err(|e| EvalError::invalid("deploy FSM", e.to_string()))?;
    let mut ctl = Controller::new(fsm, link, clock.clone());
    let control_hz = 1.0 / period.as_secs_f64();
    let decimation = (control_hz / artifact.contract.control_hz).round().max(1.0) as u32;
    let run = RunConfig {
        control_period: period,
        policy_decimation: decimation,
        max_ticks: Some(8 + (spec.cfg.episode.max_steps as u64 + 2) * decimation as u64),
        realtime: false,
        ..RunConfig::default()
    };
    robot
        .publish_state(bridge.state())
        .map_err(|e| EvalError::invalid("loopback", e.to_string()))?;

    rt.reset(0);
    let action = Cell::new([0f32; NUM_ACTIONS]);
    let stop = AtomicBool::new(false);
    let mut started = false;
    let mut damped = false;
    let mut ticks = 0u32;
    let mut ended: Option<(EpisodeInfo, EpisodeRecord)> = None;
    let mut failure: Option<EvalError> = None;
    let mut cmd = haic_deploy::LowCmd::default();
    let stats = run_deploy(
        &mut ctl,
        &run,
        |state, targets| {
            rt.tick_low_state(state, targets);
            action.set(*rt.action());
            true
        },
        |info| {
            clock.advance(period);
            if robot.poll_cmd(&mut cmd).unwrap_or(false) {
                bridge.accept_cmd(&cmd);
            }
            let input = match info.mode {
                Mode::ZeroTorque if !started => Some(Input::MoveToDefault),
                Mode::Hold if !started => Some(Input::RunPolicy),
                _ => None,
            };
            if info.mode == Mode::RunPolicy && !started {
                started = true; // the policy runs on this tick from the clip's state
            } else if started {
                damped |= info.mode != Mode::RunPolicy;
                if let Err(e) = bridge.step() {
                    failure = Some(EvalError::invalid("sim bridge", e.to_string()));
                    stop.store(true, Ordering::Relaxed);
                    return None;
                }
                ticks += 1;
                if ticks.is_multiple_of(decimation) {
                    let d = &bridge.sim.data;
                    let (_, _, _, done) = env.step_external(
                        &action.get(),
                        d.qpos(),
                        d.qvel(),
                        &mut pol,
                        &mut prv,
                        &mut wm,
                    );
                    if let Some(i) = done {
                        let rec = env.take_record().unwrap_or_else(|| {
                            EpisodeRecord::new(1.0 / haic_core::contract::CONTROL_HZ)
                        });
                        ended = Some((i, rec));
                        stop.store(true, Ordering::Relaxed);
                    }
                }
            }
            let _ = robot.publish_state(bridge.state());
            input
        },
        &stop,
    )
    .map_err(|e| EvalError::invalid("deploy loop", e.to_string()))?;
    if let Some(e) = failure {
        return Err(e);
    }
    let (info, rec) = ended.ok_or_else(|| {
        EvalError::invalid(
            "sim2sim",
            format!(
                "the episode did not end within {} deploy ticks (final mode {:?})",
                stats.ticks, stats.final_mode
            ),
        )
    })?;
    Ok((info, rec, damped, bridge.stats().physics_steps))
}

#[cfg(test)]
mod bridge_step_tests {
    use super::bridge_config;

    #[test]
    fn the_bridge_step_fills_two_milliseconds_with_whole_substeps() {
        for (dt, n) in [(0.000_25, 8), (0.000_5, 4), (0.001, 2), (0.002, 1)] {
            let c = bridge_config(dt).unwrap();
            assert_eq!((c.physics_dt_s, c.substeps), (dt, n));
            assert!(c.gantry.is_none());
            assert!((c.period_s() - 0.002).abs() < 1e-15);
        }
        // The training env's 5 ms: one substep, a 5 ms bridge step.
        let c = bridge_config(0.005).unwrap();
        assert_eq!((c.physics_dt_s, c.substeps), (0.005, 1));
        assert!((c.period_s() - 0.005).abs() < 1e-15);
        for bad in [0.003, 0.004, 0.000_3, 0.0, -0.001, f64::NAN] {
            let e = bridge_config(bad).unwrap_err().to_string();
            assert!(
                e.contains("--bridge-dt-ms") && e.contains("divides"),
                "{bad}: {e}"
            );
        }
    }
}
