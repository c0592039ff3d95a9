//! `haic train`, `haic eval`, `haic bench learn`.

use anyhow::{bail, Context, Result};
use clap::Args;
use haic_env::feedforward::{GRIP_EXPECTED, PREGRASP_EXPECTED};
use haic_learn::IterLog;
use haic_learn::{train, TrainConfig};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

#[derive(Args)]
pub struct TrainArgs {
    /// Task name (`default`, `push_cart`, …) or a task TOML file.
    #[arg(long, default_value = "default")]
    pub task: String,
    /// Training stage: `teacher` (PPO on the privileged teacher) or `distill` (stage 1, paper
    /// Eq. 4: the teacher keeps training under PPO while the world model learns with teacher
    /// forcing and the student is distilled from it; needs the privileged encoder, on by
    /// default for this stage), or `finetune` (stage 2, Eq. 5, `--from RUN`: the student acts
    /// through the EMA world model and learns by PPO with the privileged critic; the world model
    /// keeps learning on its own predictions).
    #[arg(long, default_value = "teacher")]
    pub stage: String,
    /// Stage 1 from this teacher run (its latest checkpoint: weights, normalizers, Adam,
    /// counters, task); the world model and the student start fresh in `--out`.
    #[arg(long)]
    pub teacher: Option<PathBuf>,
    /// Stage 2 from this stage-1 run (`--stage finetune`): its latest checkpoint's student,
    /// world model, critic, normalizers and counters.
    #[arg(long)]
    pub from: Option<PathBuf>,
    /// Stage-1 distillation loss: `mse` (the authors' code: MSE between the action means) or
    /// `kl` (the paper: KL(student ‖ teacher), σ learned too).
    #[arg(long, default_value = "mse")]
    pub distill_loss: String,
    /// The student's world-model variant (the paper's ablation; `--stage distill`, carried on
    /// into stage 2): `proprio`, `vec_pose`, `vec_dyn`, `geo_pose` or `haic` (default), or the
    /// baseline `rma` (the privilege adapter reads the last 25 steps of proprioception instead
    /// of an object estimate). The baseline `hdmi_star` (HDMI*: a deployable actor trained by
    /// PPO from scratch, no object estimate) is `--stage teacher` with the actor on the
    /// `policy` group.
    #[arg(long)]
    pub variant: Option<String>,
    /// Scales of the world model's six object-target blocks (`--stage distill`, carried into
    /// stage 2), comma-separated: position m, 6D rotation, linear velocity m/s, angular velocity
    /// rad/s, linear acceleration m/s², angular acceleration rad/s². Each block's squared error is
    /// divided by its scale squared. Default: none, every number weighed alike (the paper's MSE
    /// and the authors' code), which lets the accelerations dominate the object loss.
    #[arg(long, value_delimiter = ',')]
    pub wm_target_scale: Option<Vec<f64>>,
    /// Parallel environments.
    #[arg(long, default_value_t = 64)]
    pub envs: usize,
    /// Stop after this many iterations (in total, counting resumed ones).
    #[arg(long)]
    pub iterations: Option<u64>,
    /// Stop after this many minutes.
    #[arg(long)]
    pub minutes: Option<f64>,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Run folder (default: runs/<task>_teacher_s<seed>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Continue the run in this folder from its newest checkpoint that reads back whole, with
    /// every setting of the run (envs, seeds, cadences, PPO, task, stages, feature flags) and
    /// every env where it was: the log of a run that was never stopped. Only `--iterations`,
    /// `--minutes`, `--threads` and `--data` may be given besides; any other flag must repeat
    /// the run's value (a different one is refused, naming the run's), unless `--override`
    /// changes it.
    #[arg(long)]
    pub resume: Option<PathBuf>,
    /// With `--resume`: change one of the run's settings from the resumed iteration on,
    /// `KEY=VALUE` (repeatable). Keys: `envs` (starts fresh episodes), `mini_batches`,
    /// `checkpoint_every`, `keep_checkpoints`, `eval_every`, `eval_episodes`, `env_state=fresh` (fresh
    /// episodes; what a checkpoint written before env states were saved needs), `hand_shape`
    /// (`capsule` or `box`: the task's hand colliders, with fresh episodes), `grip_ff` (a
    /// residual teacher's `--grip-ff`, N or `off`; the episodes continue) and
    /// `board_support_contacts` (`true` or `false`: the task's `[sim]` rule for a foot on the
    /// skateboard, with fresh episodes). Recorded with its
    /// iteration in every later checkpoint and in `config.toml`.
    #[arg(long = "override", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Checkpoint every this many iterations (and at the end).
    #[arg(long, default_value_t = 25)]
    pub checkpoint_every: u64,
    /// Threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Clip data root (default: $HAIC_DATA or ../shared/data).
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// PPO mini-batches per epoch (paper: 8, with 4096 envs = 16384 samples each). With few
    /// envs, fewer and larger mini-batches keep Adam's steps from moving the policy too far per
    /// sample seen (see README, "Learning runs").
    #[arg(long, default_value_t = 8)]
    pub mini_batches: usize,
    /// Keep only the newest this many checkpoints (each holds weights + Adam state).
    #[arg(long, default_value_t = 5)]
    pub keep_checkpoints: usize,
    /// What the actor reads: `privileged` (the paper's teacher: policy ++ privileged) or
    /// `policy` (asymmetric actor-critic, critic still privileged: a policy `haic export` can
    /// turn into a runtime artifact for `haic deploy`).
    #[arg(long, default_value = "privileged")]
    pub actor_obs: String,
    /// Residual actions around the reference (`on`: the env receives the clip's next joint
    /// positions in action units plus the policy's output, whose last layer starts near zero —
    /// the authors' stage-1 teacher and HDMI); `auto` = on for the privileged teacher, off for
    /// `--actor-obs policy` (whose exported artifact runs without the reference offset).
    #[arg(long, default_value = "auto")]
    pub residual: String,
    /// `on`: the residual teacher's reference action also carries the upper body's gravity
    /// compensation (waist and arm targets offset by MuJoCo's bias force over kp), so the
    /// untrained teacher is PD with gravity compensation. Not in the paper or the authors' code;
    /// default `off`.
    #[arg(long, default_value = "off")]
    pub gravity_ff: String,
    /// Grip feedforward, N per hand (`off` = 0): while the clip labels a hand as in contact with
    /// an object, the residual teacher's reference action also offsets that arm's targets so the
    /// blocked hand presses toward the object's centre with this force (Jacobian-transpose
    /// torque over kp, `haic_env::Env::grip_action`). Not in the paper or the authors' code;
    /// default `off`.
    #[arg(long, default_value = "off")]
    pub grip_ff: String,
    /// Pre-grasp opening window, s (`off` = 0): with `--grip-ff N`, in the S seconds before the
    /// clip labels a hand in contact, the reference action pushes that hand with N newtons
    /// horizontally away from the object's centre (`haic_env::Env::pregrasp_action`), so it
    /// arrives beside the box instead of on its top. Ours; default `off`.
    #[arg(long, default_value = "off")]
    pub pregrasp: String,
    /// Train one policy over several clips of one kind (all without objects, or all with the
    /// same objects and point counts, so every clip gives the task's observation and action
    /// sizes): a folder of clip folders (each with motion.npz and meta.json, taken in name order,
    /// as `haic motion import` writes them) or a list file (one clip a line or comma-separated,
    /// `#` comments; each written as a task's `clip`, `./…` relative to the file). The task's
    /// settings apply to every clip; its own clip is replaced by the list (index 0 = the first).
    /// A reset draws its clip by the clip's recent failure rate, then its start frame from that
    /// clip's own start sampler (`--start-sampling`); `RUN/clips.csv` logs each clip per
    /// iteration, the periodic evaluation pools every clip, `haic eval` of the run reports each
    /// clip. A clip of another kind is refused,
    /// naming it and the field that differs.
    #[arg(long)]
    pub clips: Option<PathBuf>,
    /// Start frames of random resets: `adaptive` (1 s bins weighted by where episodes fail,
    /// BeyondMimic) or `uniform`.
    #[arg(long, default_value = "adaptive")]
    pub start_sampling: String,
    /// Every this many iterations, `--eval-episodes` deterministic episodes from frame 0 under
    /// the table protocol (the training randomization, pushes and noise, a seed each) go into
    /// log.csv (`eval_success` as a rate, `eval_episode_length`, `eval_mpbpe_mm` as means) and
    /// decide `RUN/best/`; 0 = never.
    #[arg(long, default_value_t = 10)]
    pub eval_every: u64,
    /// Episodes of each periodic evaluation (default 4: about a tenth of training's env steps at
    /// 64 envs and `--eval-every 10`).
    #[arg(long, default_value_t = 4)]
    pub eval_episodes: usize,
    /// Initial action noise σ, action units (paper: 1.0). Default 0.5, the σ the authors' code
    /// resets a loaded policy to: measured on `default` (64 envs, seed 0), a residual teacher at
    /// σ 1.0 fell at step 60–78 of its deterministic frame-0 episode after 15–145 iterations,
    /// while at σ 0.5 it kept the untrained reference tracker's 239 steps.
    #[arg(long, default_value_t = 0.5)]
    pub init_std: f32,
    /// PPO leaves out rows observed at episode step ≤ K (the authors' code: 1 for the teacher
    /// and stage 1; stage 2 always uses 5); `off` counts every row (rsl_rl, and every run trained
    /// before this flag existed).
    #[arg(long, default_value = "1")]
    pub step_mask: String,
    /// The authors' privileged encoder in front of the teacher's actor: `on` runs the
    /// `privileged` group through an MLP [256] (ELU) → 256-wide `priv_feature`, and the actor MLP
    /// reads `policy ++ priv_feature`; `off` (the default of a fresh run) feeds `policy ++
    /// privileged` to the actor directly. With `--resume`, the checkpoint's actor is kept and a
    /// flag that disagrees with it is refused; absent = the checkpoint's.
    #[arg(long)]
    pub priv_encoder: Option<String>,
}

/// `on` → true, `off` → false, else an error naming `flag`.
pub fn on_off(flag: &str, v: &str) -> Result<bool> {
    match v {
        "on" => Ok(true),
        "off" => Ok(false),
        other => bail!("{flag} {other}: expected `on` or `off`"),
    }
}

/// A one-line progress bar with rate and ETA (redrawn in place on a terminal, a line every 10
/// iterations otherwise).
struct Bar {
    start: Instant,
    first_it: Option<u64>,
    target_it: Option<u64>,
    minutes: Option<f64>,
    tty: bool,
    /// The latest frame-0 evaluations: the acting policy's and (stage 1) the student's
    /// `[success, length]`.
    eval: Option<[f64; 2]>,
    student_eval: Option<[f64; 2]>,
    /// Stage 1: the bar shows the teacher's and the student's frame-0 episodes.
    distill: bool,
}

impl Bar {
    fn draw(&mut self, l: &IterLog) {
        let first = *self.first_it.get_or_insert(l.iteration.saturating_sub(1));
        let el = self.start.elapsed().as_secs_f64();
        let done = (l.iteration - first) as f64;
        let frac = match (self.target_it, self.minutes) {
            (Some(n), _) if n > first => done / (n - first) as f64,
            (_, Some(m)) => el / (m * 60.0),
            _ => 0.0,
        }
        .clamp(0.0, 1.0);
        let eta = if frac > 0.0 { el / frac - el } else { f64::NAN };
        let width = 24;
        let fill = (frac * width as f64).round() as usize;
        let s1 = l.stage1.map_or(String::new(), |s| {
            let d = if s.distill_action_mse.is_finite() {
                format!(" | distill {:.4}", s.distill_action_mse)
            } else {
                String::new()
            };
            format!(" | wm {:.3}{d}", s.wm_total_loss)
        });
        if l.eval_episode_length.is_finite() {
            self.eval = Some([l.eval_success, l.eval_episode_length]);
        }
        if l.eval_student[1].is_finite() && self.distill {
            self.student_eval = Some([l.eval_student[0], l.eval_student[1]]);
        }
        // The frame-0 episode's length, `*` when it reached the clip's end.
        // The periodic evaluation's mean length, and its success rate when any episode succeeded.
        let mark = |e: [f64; 2]| {
            format!(
                "{:.0}{}",
                e[1],
                if e[0] > 0.0 {
                    format!(" ({:.0} % succeed)", 100.0 * e[0])
                } else {
                    String::new()
                }
            )
        };
        let ev = match (self.eval, self.student_eval) {
            (Some(t), Some(st)) => format!(" | frame 0: teacher {} student {}", mark(t), mark(st)),
            (Some(t), None) => format!(" | frame 0: {}", mark(t)),
            _ => String::new(),
        };
        let line = format!(
            "[{}{}] it {:>5} | {:>6.0} steps/s | rew/step {:>7.3} | ep len {:>6.1} | succ {:>4.2}{s1}{ev} | ETA {}",
            "#".repeat(fill),
            "-".repeat(width - fill),
            l.iteration,
            l.steps_per_s,
            l.mean_reward,
            l.mean_episode_length,
            l.success_rate,
            fmt_s(eta)
        );
        let mut err = std::io::stderr();
        if self.tty {
            let _ = write!(err, "\r{line}");
            let _ = err.flush();
        } else if l.iteration.is_multiple_of(10) || frac >= 1.0 {
            let _ = writeln!(err, "{line}");
        }
    }
}

fn fmt_s(s: f64) -> String {
    if !s.is_finite() {
        return "--".into();
    }
    let s = s.round() as u64;
    format!("{}m{:02}s", s / 60, s % 60)
}

/// A flag's value: `off` (0) or a finite number ≥ 0; otherwise an error naming the flag, the
/// value and `expected`.
fn off_or_non_negative(flag: &str, value: &str, expected: &str) -> Result<f64> {
    match haic_env::feedforward::off_or_non_negative(value) {
        Some(x) => Ok(x),
        None => bail!("{flag} {value}: expected {expected}"),
    }
}

/// The `haic train` arguments given on the command line (not defaults), by id.
pub fn given_flags(m: &clap::ArgMatches) -> Vec<String> {
    m.ids()
        .filter(|id| m.value_source(id.as_str()) == Some(clap::parser::ValueSource::CommandLine))
        .map(|id| id.as_str().to_string())
        .collect()
}

/// Flags a resume accepts whatever the run says.
const RESUME_FREE: [&str; 6] = [
    "resume",
    "iterations",
    "minutes",
    "threads",
    "data",
    "overrides",
];

/// `--resume`: every flag given besides [`RESUME_FREE`] must agree with the run; the first that
/// does not is refused, naming the run's value and the way to change it.
fn check_resume_flags(
    dir: &std::path::Path,
    given: &[String],
    cfg: &TrainConfig,
    stage: &str,
) -> Result<()> {
    let asked: Vec<&String> = given
        .iter()
        .filter(|g| !RESUME_FREE.contains(&g.as_str()))
        .collect();
    if asked.is_empty() {
        return Ok(());
    }
    let lc = haic_learn::LoadedCheckpoint::open(dir)
        .with_context(|| format!("reading the run to resume, {}", dir.display()))?;
    let run = haic_learn::run_values::RunValues::of_run(&lc.meta);
    let line = haic_learn::run_values::RunValues::of_config(cfg, stage);
    for id in asked {
        let flag = format!("--{}", id.replace('_', "-"));
        let key = if id == "variant" && cfg.actor_policy_only && stage == "teacher" {
            "actor_obs"
        } else {
            id.as_str()
        };
        if matches!(key, "out" | "teacher" | "from") {
            bail!("{flag} with --resume: a resume continues the run in {} (its folder and its start are the run's)", dir.display());
        }
        let Some(want) = line.get(key) else { continue };
        match run.get(key) {
            // A checkpoint written before the run's settings were saved: the flag's value is
            // used (with --override env_state=fresh, which such a checkpoint needs).
            None if lc.meta.run.is_none() => {}
            None => bail!(
                "{flag} {want}: the run in {} has no such setting (a {} run)",
                dir.display(),
                run.get("stage").unwrap_or("teacher")
            ),
            Some(have) => {
                let same = have == want
                    || (key == "task"
                        && std::path::Path::new(want)
                            .file_stem()
                            .is_some_and(|s| s == have));
                if !same {
                    let hint = if haic_learn::run_settings::OVERRIDABLE.contains(&key) {
                        format!(
                            "to change it from the next iteration on, give --override {key}={want}"
                        )
                    } else {
                        "it is fixed for the run's life: start a new run to change it".to_string()
                    };
                    let what = if key == "priv_encoder" {
                        " (the privileged encoder of the run's actor)"
                    } else {
                        ""
                    };
                    bail!("{flag} {want}: the run in {} has {key} = {have}{what}; a resume takes every setting from its run ({hint})", dir.display());
                }
            }
        }
    }
    Ok(())
}

pub fn run_train(a: TrainArgs, given: &[String]) -> Result<()> {
    let (distill, finetune) = match a.stage.as_str() {
        "teacher" => (false, false),
        "distill" => (true, false),
        "finetune" => (false, true),
        other => bail!("--stage {other}: expected `teacher`, `distill` or `finetune`"),
    };
    if finetune && a.from.is_none() && a.resume.is_none() {
        bail!("--stage finetune starts from a stage-1 run: give --from RUN (or --resume a stage-2 run)");
    }
    if a.from.is_some() && !finetune {
        bail!("--from belongs to --stage finetune");
    }
    if a.teacher.is_some() && !distill {
        bail!("--teacher belongs to --stage distill");
    }
    if a.iterations.is_none() && a.minutes.is_none() && a.resume.is_none() {
        bail!("give --iterations K or --minutes M");
    }
    let out = a.out.clone().unwrap_or_else(|| {
        PathBuf::from(format!(
            "runs/{}_{}_s{}",
            a.task.trim_end_matches(".toml"),
            a.stage,
            a.seed
        ))
    });
    let mut cfg = TrainConfig::new(a.task.clone(), out);
    if let Some(d) = a.data {
        cfg.data_root = d;
    }
    if let Some(list) = &a.clips {
        if distill || finetune {
            bail!("--clips starts a teacher run over several clips; stage 1 and stage 2 train on the clips of the run they start from");
        }
        cfg.clips = haic_env::clip_set::read_clip_list(list)?;
    }
    cfg.num_envs = a.envs;
    cfg.iterations = a.iterations;
    cfg.minutes = a.minutes;
    cfg.seed = a.seed;
    cfg.checkpoint_every = a.checkpoint_every;
    cfg.resume = a.resume;
    cfg.threads = a.threads;
    cfg.ppo.num_mini_batches = a.mini_batches;
    cfg.actor_policy_only = match a.actor_obs.as_str() {
        "privileged" => false,
        "policy" => true,
        other => bail!("--actor-obs {other}: expected `privileged` or `policy`"),
    };
    match a.variant.as_deref() {
        Some("hdmi_star") if !distill && !finetune => cfg.actor_policy_only = true,
        Some("hdmi_star") => bail!("--variant hdmi_star is trained from scratch by PPO: use it with --stage teacher"),
        Some(v) if !distill => bail!("--variant {v} is a world-model variant of the student: it goes with --stage distill (stage 2 keeps stage 1's)"),
        _ => {}
    }
    if a.wm_target_scale.is_some() && !distill {
        bail!("--wm-target-scale sets the student's world-model loss: it goes with --stage distill (stage 2 keeps stage 1's)");
    }
    cfg.residual_actions = match a.residual.as_str() {
        "auto" => !cfg.actor_policy_only,
        "on" => true,
        "off" => false,
        other => bail!("--residual {other}: expected `auto`, `on` or `off`"),
    };
    cfg.gravity_ff = match a.gravity_ff.as_str() {
        "on" => true,
        "off" => false,
        other => bail!("--gravity-ff {other}: expected `on` or `off`"),
    };
    cfg.grip_ff_n = off_or_non_negative("--grip-ff", &a.grip_ff, GRIP_EXPECTED)?;
    cfg.pregrasp_s = off_or_non_negative("--pregrasp", &a.pregrasp, PREGRASP_EXPECTED)?;
    let ff = haic_env::Feedforward {
        gravity: cfg.gravity_ff,
        grip_n: cfg.grip_ff_n,
        pregrasp_s: cfg.pregrasp_s,
    };
    if let Err(e) = ff.check(cfg.residual_actions, &haic_env::FeedforwardNames::CLI) {
        bail!("{e}");
    }
    cfg.start_sampling = match a.start_sampling.as_str() {
        "adaptive" => Some(haic_env::StartSamplingConfig::default()),
        "uniform" => None,
        other => bail!("--start-sampling {other}: expected `adaptive` or `uniform`"),
    };
    cfg.eval_every = a.eval_every;
    if a.eval_episodes == 0 {
        bail!("--eval-episodes 0: expected at least 1 (switch the evaluation off with --eval-every 0)");
    }
    cfg.eval_episodes = a.eval_episodes;
    cfg.ppo.init_noise_std = a.init_std;
    cfg.ppo.ignore_steps_upto = match a.step_mask.as_str() {
        "off" => None,
        k => Some(k.parse().map_err(|_| {
            anyhow::anyhow!("--step-mask {k}: expected a step count (0, 1, 2, …) or `off`")
        })?),
    };
    let enc = a
        .priv_encoder
        .as_deref()
        .map(|v| on_off("--priv-encoder", v))
        .transpose()?;
    if enc == Some(true) && cfg.actor_policy_only {
        bail!("--priv-encoder on needs the privileged group in the actor input; it does not go with --actor-obs policy");
    }
    if distill && enc == Some(false) {
        bail!("--stage distill regresses the teacher's priv_feature: it needs --priv-encoder on");
    }
    cfg.ppo.priv_encoder = enc
        .unwrap_or(distill)
        .then(haic_learn::EncoderConfig::default);
    if distill {
        let loss = match a.distill_loss.as_str() {
            "mse" => haic_learn::DistillLoss::Mse,
            "kl" => haic_learn::DistillLoss::Kl,
            other => bail!("--distill-loss {other}: expected `mse` or `kl`"),
        };
        let mut s1 = haic_learn::Stage1Config::default();
        s1.distill.loss = loss;
        if let Some(v) = &a.variant {
            s1.world_model.variant = haic_learn::world_model::Variant::parse(v).with_context(|| {
                format!("--variant {v}: expected proprio, vec_pose, vec_dyn, geo_pose, haic or rma for --stage distill (hdmi_star goes with --stage teacher)")
            })?;
        }
        if let Some(sc) = &a.wm_target_scale {
            s1.world_model.object_target_scale = sc.clone();
            s1.world_model
                .validate()
                .with_context(|| format!("--wm-target-scale {sc:?}"))?;
        }
        cfg.stage1 = Some(s1);
        cfg.teacher = a.teacher.clone();
    }
    if finetune {
        cfg.finetune_from = a.from.clone();
    }
    cfg.resume_priv_encoder = if cfg.resume.is_some() { enc } else { None };
    cfg.overrides = a
        .overrides
        .iter()
        .map(|o| haic_learn::run_settings::parse_override(o))
        .collect::<Result<_, _>>()?;
    cfg.keep_checkpoints = Some(a.keep_checkpoints.max(1));
    if let Some(dir) = &cfg.resume {
        check_resume_flags(dir, given, &cfg, &a.stage)?;
    }
    // SIGINT (Ctrl-C), SIGTERM (kill, scancel) and SIGUSR1 (Slurm's warning signal, passed on by
    // `haic sweep exec`) end the run after the current iteration, with a checkpoint, exit 0. A
    // second SIGINT or SIGTERM ends the process at once (130 / 143).
    let cancel = Arc::new(AtomicBool::new(false));
    for (sig, code) in [
        (signal_hook::consts::SIGINT, 130),
        (signal_hook::consts::SIGTERM, 143),
    ] {
        signal_hook::flag::register_conditional_shutdown(sig, code, cancel.clone())
            .context("installing the signal handlers")?;
    }
    for sig in [
        signal_hook::consts::SIGINT,
        signal_hook::consts::SIGTERM,
        signal_hook::consts::SIGUSR1,
    ] {
        signal_hook::flag::register(sig, cancel.clone())
            .context("installing the signal handlers")?;
    }
    cfg.cancel = Some(cancel);
    let mut bar = Bar {
        start: Instant::now(),
        first_it: None,
        target_it: a.iterations,
        minutes: a.minutes,
        tty: std::io::stderr().is_terminal(),
        eval: None,
        student_eval: None,
        distill,
    };
    let s = train(cfg, &mut |l| bar.draw(l)).context("training")?;
    if bar.tty {
        eprintln!();
    }
    println!("run folder      {}", s.run_dir.display());
    println!(
        "iterations      {} ({} this run), {} env steps",
        s.iterations, s.iterations_this_run, s.env_steps
    );
    println!(
        "wall            {:.1} s: {:.0} env steps/s; simulation {:.1} s, inference {:.1} s, learning {:.1} s",
        s.wall_s, s.steps_per_s, s.sim_s, s.infer_s, s.learn_s
    );
    if let Some(l) = &s.last {
        println!(
            "last iteration  reward/step {:.3}, episode length {:.1}, success {:.2}",
            l.mean_reward, l.mean_episode_length, l.success_rate
        );
    }
    if let Some(s1) = s.last.as_ref().and_then(|l| l.stage1) {
        let dist = if s1.distill_action_mse.is_finite() {
            format!(
                "; distillation: action-mean MSE {:.4}",
                s1.distill_action_mse
            )
        } else {
            String::new()
        };
        println!(
            "world model     object MSE {:.4}, latent MSE {:.4}, position error {:.3} m{dist}",
            s1.wm_object_loss, s1.wm_privilege_loss, s1.wm_pos_m
        );
    }
    println!("checkpoint      {}", s.checkpoint.display());
    let best = s.run_dir.join("best");
    if let Some(b) = haic_learn::BestEval::load(&best)? {
        let episodes = match b.episodes {
            0 => "periodic".to_string(),
            n => format!("{n}"),
        };
        println!(
            "best            {} (iteration {}; {episodes} frame-0 episodes: success {:.2}, length {:.1})",
            best.display(),
            b.iteration,
            b.eval_success,
            b.eval_episode_length
        );
    }
    if s.confirmations > 0 {
        println!(
            "confirmations   {} candidates for best/ rerun on more episodes: {:.1} s, {:.1} % of the wall time",
            s.confirmations,
            s.confirm_s,
            100.0 * s.confirm_s / s.wall_s.max(1e-9)
        );
    }
    println!("log             {}", s.run_dir.join("log.csv").display());
    println!("curves          {}", s.run_dir.join("curves.png").display());
    Ok(())
}

#[derive(Args)]
pub struct EvalArgs {
    /// A run folder (its latest checkpoint) or a checkpoint file.
    #[arg(long, required_unless_present = "baseline")]
    pub checkpoint: Option<PathBuf>,
    /// Evaluate a trivial policy instead of a checkpoint: `zero` (standing still: the default
    /// pose as target), `reference` (the clip's joints as targets: an untrained residual
    /// teacher), `reference_gravity` (those plus the upper body's gravity compensation: an
    /// untrained `--gravity-ff on` teacher) or `reference_grip` (the clip's joints plus a 10 N
    /// grip: an untrained `--grip-ff 10` teacher). Needs `--task`.
    #[arg(long, requires = "task")]
    pub baseline: Option<String>,
    /// Task (default: the checkpoint's own).
    #[arg(long)]
    pub task: Option<String>,
    /// Episodes, each with its own seed (the table protocol: at least 64).
    #[arg(long, default_value_t = 64)]
    pub episodes: usize,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Print JSON (`success_rate`, `metrics` {name: {mean, std}}).
    #[arg(long)]
    pub json: bool,
    /// `randomized` (the table protocol, the authors': the task's training randomization —
    /// delay, gains, masses, friction, object properties — pushes and observation noise) or
    /// `nominal` (a diagnostic: every randomized parameter at the middle of its training range,
    /// the action delay included, no pushes, no noise).
    #[arg(long, default_value = "randomized")]
    pub physics: String,
    /// Also write the first `--video-episodes` episodes as videos into this folder
    /// (`episode_<i>.mp4`, with the reference ghost).
    #[arg(long)]
    pub video: Option<PathBuf>,
    /// Episodes to film with `--video`.
    #[arg(long, default_value_t = 4)]
    pub video_episodes: usize,
    /// Which policy of the checkpoint acts: `auto` (the student of a stage-1/2 checkpoint, else
    /// the teacher), `teacher` or `student`.
    #[arg(long, default_value = "auto")]
    pub actor: String,
    /// A student only: write the first episode's object trajectory (reference, simulated,
    /// predicted; the paper's analysis figure) to this PNG.
    #[arg(long)]
    pub trajectory: Option<PathBuf>,
    /// `mp4`, `webm` or `gif` (MP4 / WebM need ffmpeg; without it GIFs are written).
    #[arg(long, default_value = "mp4")]
    pub video_format: String,
    /// Also write a per-step CSV of the first episode for contact tasks: each end effector in
    /// its object's frame next to the clip's, contact forces, the clip's contact labels, pelvis
    /// and object heights against the reference (`haic_eval::contact_trace`); prints how many
    /// labelled steps each end effector touched and its mean offset from the clip's (object frame).
    #[arg(long)]
    pub trace: Option<PathBuf>,
    /// Start every episode (and the trace and videos) at this clip frame instead of 0: success
    /// is then reaching the clip's end from there. A diagnostic of one phase (e.g. box_1's lift
    /// from frame 100); the tables' protocol is 0.
    #[arg(long, default_value_t = 0)]
    pub start_frame: usize,
}

pub fn run_eval(a: EvalArgs) -> Result<()> {
    let physics = haic_learn::Physics::parse(&a.physics).with_context(|| {
        format!(
            "--physics {}: expected `nominal` or `randomized`",
            a.physics
        )
    })?;
    let actor = haic_learn::EvalActor::parse(&a.actor).with_context(|| {
        format!(
            "--actor {}: expected `auto`, `teacher` or `student`",
            a.actor
        )
    })?;
    let mut o = haic_eval::evaluate::EvalOptions {
        task: a.task,
        episodes: a.episodes,
        seed: a.seed,
        physics,
        actor,
        start_frame: a.start_frame,
        ..Default::default()
    };
    if let Some(d) = a.data {
        o.data_root = d;
    }
    let r = match (&a.baseline, &a.checkpoint) {
        (Some(b), _) => {
            let base = haic_eval::baselines::Baseline::parse(b).with_context(|| format!("--baseline {b}: expected `zero`, `reference`, `reference_gravity` or `reference_grip`"))?;
            let task = o.task.clone().unwrap_or_default();
            haic_eval::baselines::evaluate_baseline(&task, base, &o)
                .with_context(|| format!("evaluating baseline {b} on {task}"))?
        }
        (None, Some(c)) => haic_eval::evaluate::evaluate(c, &o)
            .with_context(|| format!("evaluating {}", c.display()))?,
        (None, None) => bail!("give --checkpoint or --baseline"),
    };
    if a.json {
        println!("{}", r.to_json());
    } else {
        println!(
            "{} episodes of `{}` from frame {}, mean actions, {} physics, checkpoint {} (iteration {})",
            r.episodes,
            r.task,
            r.start_frame,
            r.physics.as_str(),
            r.checkpoint.display(),
            r.iteration
        );
        println!("{}", haic_eval::table_format::markdown_header(&r));
        let method = if a.baseline.is_some() {
            r.checkpoint.display().to_string()
        } else {
            r.actor.clone()
        };
        println!(
            "{}",
            haic_eval::table_format::markdown_row(
                &r,
                &format!("{method} ({})", r.physics.as_str())
            )
        );
        // A multi-clip run: each clip's row below the pooled one.
        for c in &r.clips {
            println!(
                "{}",
                haic_eval::table_format::markdown_row(
                    &c.report,
                    &format!(
                        "clip {} {} ({})",
                        c.index,
                        haic_env::clip_set::short_name(&c.clip),
                        r.physics.as_str()
                    )
                )
            );
        }
        println!(
            "mean episode length {:.1} steps, mean return {:.2}",
            r.mean_episode_length, r.mean_return
        );
        let endings: Vec<String> = r.endings.iter().map(|(k, v)| format!("{k} {v}")).collect();
        println!("endings: {}", endings.join(", "));
        if let Some(e) = &r.world_model {
            println!(
                "world model (object adapter vs simulator, dynamic objects pooled, {} samples): position {:.4} ± {:.4} m, rotation {:.4} ± {:.4} rad, velocity {:.3} ± {:.3} m/s, angular velocity {:.3} ± {:.3} rad/s, acceleration {:.2} ± {:.2} m/s², angular acceleration {:.2} ± {:.2} rad/s²",
                e.samples, e.pos_m.mean, e.pos_m.std, e.rot_rad.mean, e.rot_rad.std, e.lin_vel_mps.mean, e.lin_vel_mps.std,
                e.ang_vel_radps.mean, e.ang_vel_radps.std, e.lin_acc_mps2.mean, e.lin_acc_mps2.std, e.ang_acc_radps2.mean, e.ang_acc_radps2.std
            );
        }
        for o in &r.world_model_objects {
            let e = &o.errors;
            println!(
                "  {} ({}): position {:.4} ± {:.4} m, rotation {:.4} ± {:.4} rad, velocity {:.3} ± {:.3} m/s, acceleration {:.2} ± {:.2} m/s²",
                o.object,
                if o.dynamic { "dynamic" } else { "static" },
                e.pos_m.mean, e.pos_m.std, e.rot_rad.mean, e.rot_rad.std, e.lin_vel_mps.mean, e.lin_vel_mps.std, e.lin_acc_mps2.mean, e.lin_acc_mps2.std
            );
        }
    }
    if let Some(png) = &a.trajectory {
        let Some(t) = &r.trajectory else {
            bail!("--trajectory: only a student's evaluation has an object estimate (this one ran the {})", r.actor)
        };
        haic_eval::trajectory::write_trajectory_png(png, t)?;
        if !a.json {
            println!("trajectory      {}", png.display());
        }
    }
    if let Some(csv) = &a.trace {
        let Some(c) = &a.checkpoint else {
            bail!("--trace follows a checkpoint's episode; it does not take --baseline")
        };
        let rows = haic_eval::contact_trace::trace_checkpoint(c, &o)
            .context("tracing the first episode")?;
        haic_eval::contact_trace::write_trace_csv(csv, &rows)?;
        let mut lines = vec![format!(
            "trace           {} ({} steps)",
            csv.display(),
            rows.len()
        )];
        for (k, sides) in haic_eval::contact_trace::contact_summary(&rows)
            .iter()
            .enumerate()
        {
            for (side, c) in haic_eval::contact_trace::SIDES.iter().zip(sides) {
                let [x, y, z] = c.offset_m.map(|v| v * 1000.0);
                lines.push(format!("  object {k} {side}: labelled in contact {} steps, touching (> 1 N) {} of them, {:.0} mm from the clip's contact position (object frame; mean offset x {x:+.0}, y {y:+.0}, z {z:+.0} mm)", c.labelled, c.touching, c.miss_m * 1000.0));
            }
        }
        for l in lines {
            if a.json {
                eprintln!("{l}");
            } else {
                println!("{l}");
            }
        }
    }
    if let Some(dir) = &a.video {
        let Some(c) = &a.checkpoint else {
            bail!("--video films a checkpoint's episodes; it does not take --baseline")
        };
        crate::cmd_eval::film(c, &o, dir, a.video_episodes, &a.video_format, a.json)?;
    }
    Ok(())
}

#[derive(Args)]
pub struct BenchLearnArgs {
    /// Actor input size (default: the paper-sized 400).
    #[arg(long, default_value_t = 400)]
    pub actor_in: usize,
    /// Critic input size (default 600).
    #[arg(long, default_value_t = 600)]
    pub critic_in: usize,
    /// Use the real input sizes of this task's teacher (policy ++ privileged) instead.
    #[arg(long)]
    pub task: Option<String>,
    #[arg(long, default_value_t = 16384)]
    pub batch: usize,
    #[arg(long, default_value_t = 5)]
    pub iters: usize,
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Print JSON (`update_samples_per_s`, `actor_latency_p50_us`, `actor_latency_p99_us`).
    #[arg(long)]
    pub json: bool,
}

pub fn run_bench_learn(a: BenchLearnArgs) -> Result<()> {
    let mut c = haic_learn::bench::LearnBenchConfig {
        actor_in: a.actor_in,
        critic_in: a.critic_in,
        batch: a.batch,
        iters: a.iters,
        threads: a.threads,
        ..Default::default()
    };
    if let Some(t) = &a.task {
        let spec = haic_env::TaskSpec::builtin(t, &haic_env::spec::default_data_root())?;
        let d = spec.layout.policy.dim() + spec.layout.privileged.dim();
        c.actor_in = d;
        c.critic_in = d + spec.layout.dynamics.dim();
    }
    let b = haic_learn::bench::bench_learn(&c);
    if a.json {
        let v = serde_json::json!({
            "actor_in": c.actor_in, "critic_in": c.critic_in, "batch": c.batch, "threads": b.ppo.threads,
            "update_samples_per_s": b.ppo.samples_per_sec.round(),
            "nn_update_samples_per_s": b.nn_update.samples_per_sec.round(),
            "actor_latency_p50_us": (b.latency.p50_us * 10.0).round() / 10.0,
            "actor_latency_p99_us": (b.latency.p99_us * 10.0).round() / 10.0,
        });
        println!("{v}");
    } else {
        println!("{b}");
    }
    Ok(())
}
