//! `haic render`, `haic robustness` and the video part of `haic eval`.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;

use haic_eval::render::{render_rollout, CameraMode, RenderRequest, RenderSettings};
use haic_eval::table_format::{markdown_header, markdown_row};

#[derive(Args)]
pub struct RenderArgs {
    /// A run folder (its latest checkpoint) or a checkpoint file.
    #[arg(long)]
    pub checkpoint: PathBuf,
    /// Task (default: the checkpoint's own).
    #[arg(long)]
    pub task: Option<String>,
    /// `nominal` or `randomized`.
    #[arg(long, default_value = "nominal")]
    pub physics: String,
    /// Seconds of motion at most (the episode may end earlier).
    #[arg(long, default_value_t = 10.0)]
    pub seconds: f64,
    /// `track` (looks at the pelvis) or `fixed` (at the pelvis's first position).
    #[arg(long, default_value = "track")]
    pub camera: String,
    /// The video: `.mp4` / `.webm` (ffmpeg; a `.gif` next to it when ffmpeg is missing) or `.gif`.
    #[arg(long)]
    pub out: PathBuf,
    /// Image width, px (even).
    #[arg(long, default_value_t = 640)]
    pub width: usize,
    /// Image height, px (even).
    #[arg(long, default_value_t = 480)]
    pub height: usize,
    /// Frames per second (a divisor of 50).
    #[arg(long, default_value_t = 25.0)]
    pub fps: f64,
    /// No reference ghost.
    #[arg(long)]
    pub no_ghost: bool,
    /// Watch a robustness perturbation (an axis of `haic robustness`): nominal physics except
    /// this axis at `--value`.
    #[arg(long, requires = "value")]
    pub axis: Option<String>,
    /// The value of `--axis`.
    #[arg(long, requires = "axis")]
    pub value: Option<f64>,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[arg(long)]
    pub data: Option<PathBuf>,
}

pub fn physics(s: &str) -> Result<haic_learn::Physics> {
    haic_learn::Physics::parse(s)
        .with_context(|| format!("--physics {s}: expected `nominal` or `randomized`"))
}

pub fn settings(width: usize, height: usize, camera: &str, ghost: bool) -> Result<RenderSettings> {
    let camera = CameraMode::parse(camera)
        .with_context(|| format!("--camera {camera}: expected `track` or `fixed`"))?;
    Ok(RenderSettings {
        width,
        height,
        camera,
        ghost,
        ..Default::default()
    })
}

pub fn run_render(a: RenderArgs) -> Result<()> {
    let req = RenderRequest {
        checkpoint: a.checkpoint.clone(),
        task: a.task,
        data_root: a.data.unwrap_or_else(haic_env::spec::default_data_root),
        physics: physics(&a.physics)?,
        perturbation: match (&a.axis, a.value) {
            (Some(ax), Some(v)) => Some((haic_eval::robustness::Axis::parse(ax)?, v)),
            _ => None,
        },
        seconds: a.seconds,
        fps: a.fps,
        out: a.out,
        seed: a.seed,
        settings: settings(a.width, a.height, &a.camera, !a.no_ghost)?,
    };
    let s =
        render_rollout(&req).with_context(|| format!("rendering {}", a.checkpoint.display()))?;
    let v = &s.video;
    println!(
        "{}: {} frames {}×{} at {} fps ({} control steps), encoder {}, {:.1} ms per rendered frame{}",
        v.path.display(),
        v.frames,
        v.width,
        v.height,
        v.fps,
        s.steps,
        v.encoder.as_str(),
        s.render_ms_per_frame,
        s.ended.map(|e| format!(", episode ended: {e}")).unwrap_or_default()
    );
    if v.path != req.out {
        println!(
            "(no ffmpeg on PATH: wrote a GIF instead of {}; install ffmpeg for MP4)",
            req.out.display()
        );
    }
    Ok(())
}

#[derive(Args)]
pub struct RobustnessArgs {
    /// Checkpoints (files or run folders); repeat for several curves (e.g. HAIC vs Proprio).
    #[arg(long, required = true)]
    pub checkpoint: Vec<PathBuf>,
    /// Task (default: each checkpoint's own).
    #[arg(long)]
    pub task: Option<String>,
    /// `object_scale`, `object_mass` (kg), `action_delay_ms`, `push_force` (× body weight),
    /// `friction` (foot μ), `terrain_yaw` (degrees).
    #[arg(
        long,
        required_unless_present = "leave_one_out",
        conflicts_with = "leave_one_out"
    )]
    pub axis: Option<String>,
    /// Comma-separated values, e.g. `1,2,3`.
    #[arg(
        long,
        value_delimiter = ',',
        required_unless_present = "leave_one_out",
        conflicts_with = "leave_one_out"
    )]
    pub values: Vec<f64>,
    /// Instead of an axis: the table protocol (the training randomization, pushes, noise) with
    /// one group of it held at a time — `action_delay`, `pushes`, `observation_noise`,
    /// `robot_body`, `actuation`, `object_properties`, `terrain` (ranges at their middle, pushes
    /// off, noise zero) — then everything held (the nominal diagnostic): which part costs the
    /// policy its success. Writes `leave_one_out.csv` and `leave_one_out.md`
    #[arg(long)]
    pub leave_one_out: bool,
    /// Episodes per value (default 10), or per row of `--leave-one-out` (default 64, the table
    /// protocol's).
    #[arg(long)]
    pub episodes: Option<usize>,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Output folder (`robustness.csv`, `robustness.png`; with `--leave-one-out`
    /// `leave_one_out.csv`, `leave_one_out.md`).
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run_robustness(a: RobustnessArgs) -> Result<()> {
    if a.leave_one_out {
        return run_leave_one_out(a);
    }
    let axis = haic_eval::robustness::Axis::parse(a.axis.as_deref().unwrap_or_default())?;
    let o = haic_eval::robustness::SweepOptions {
        checkpoints: a.checkpoint,
        task: a.task,
        data_root: a.data.unwrap_or_else(haic_env::spec::default_data_root),
        axis,
        values: a.values,
        episodes: a.episodes.unwrap_or(10),
        parallel: 16,
        seed: a.seed,
        threads: 0,
        out: a.out.clone(),
    };
    let rows = haic_eval::robustness::sweep(&o).context("robustness sweep")?;
    println!("| checkpoint | {} ({}) | SR | E_mpbpe (mm) | E_mpope (mm) | length |\n|---|---|---|---|---|---|", axis.as_str(), axis.unit());
    for r in &rows {
        println!(
            "| {} | {} | {:.0}% | {:.1} ± {:.1} | {:.1} ± {:.1} | {:.0} |",
            r.checkpoint,
            r.value,
            100.0 * r.success_rate,
            r.mpbpe_mm.0,
            r.mpbpe_mm.1,
            r.mpope_mm.0,
            r.mpope_mm.1,
            r.mean_length
        );
    }
    println!(
        "wrote {} and {}",
        a.out.join("robustness.csv").display(),
        a.out.join("robustness.png").display()
    );
    Ok(())
}

/// `haic robustness --leave-one-out`: the table protocol with one group held at a time.
fn run_leave_one_out(a: RobustnessArgs) -> Result<()> {
    let o = haic_eval::leave_one_out::Options {
        checkpoints: a.checkpoint,
        task: a.task,
        data_root: a.data.unwrap_or_else(haic_env::spec::default_data_root),
        episodes: a.episodes.unwrap_or(64),
        parallel: 16,
        seed: a.seed,
        threads: 0,
        out: a.out.clone(),
    };
    let rows = haic_eval::leave_one_out::run(&o).context("leave-one-out study")?;
    print!("{}", haic_eval::leave_one_out::to_markdown(&rows));
    println!(
        "wrote {} and {}",
        a.out.join("leave_one_out.csv").display(),
        a.out.join("leave_one_out.md").display()
    );
    Ok(())
}

/// `haic eval --video DIR`: films the first episodes of the evaluation just reported.
/// With `json` the lines go to stderr (stdout holds the JSON).
pub fn film(
    checkpoint: &std::path::Path,
    o: &haic_eval::evaluate::EvalOptions,
    dir: &std::path::Path,
    episodes: usize,
    format: &str,
    json: bool,
) -> Result<()> {
    if !["mp4", "webm", "gif"].contains(&format) {
        bail!("--video-format {format}: expected mp4, webm or gif");
    }
    let v = haic_eval::eval_video::VideoOptions {
        episodes,
        format: format.into(),
        ..haic_eval::eval_video::VideoOptions::new(dir)
    };
    let films = haic_eval::eval_video::film_episodes(checkpoint, o, &v)
        .context("filming the evaluation")?;
    for f in &films {
        let line = format!(
            "episode {}: {} ({} frames, {} steps, encoder {})",
            f.episode,
            f.video.path.display(),
            f.video.frames,
            f.length,
            f.video.encoder.as_str()
        );
        if json {
            eprintln!("{line}");
        } else {
            println!("{line}");
        }
    }
    Ok(())
}

#[derive(Args, Debug)]
pub struct Sim2SimArgs {
    /// The runtime artifact written by `haic export` (`policy.haic`).
    #[arg(long)]
    pub policy: PathBuf,
    /// The task (a shipped task's name or a task `.toml` file, whose stem is its name): the one the
    /// artifact was exported for, or a task file that feeds it the same observation (same clip,
    /// history, action mapping and reference table), e.g. one that only pins the randomization.
    #[arg(long)]
    pub task: String,
    #[arg(long, default_value_t = 10)]
    pub episodes: usize,
    /// `nominal` or `randomized`.
    #[arg(long, default_value = "nominal")]
    pub physics: String,
    /// Cap on control steps (50 Hz) per episode; default: the task's.
    #[arg(long)]
    pub max_steps: Option<usize>,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// The checkpoint (or run folder) the artifact came from: adds its `haic eval` row.
    #[arg(long)]
    pub checkpoint: Option<PathBuf>,
    /// The bridge's physics step, ms: 0.25 (the bridge's own), 0.5, 1 or 2 (it must divide the
    /// 2 ms bridge step the deploy clock runs on), or 5: the training env's step, run as one
    /// physics step per 5 ms bridge step (200 Hz states), so the deploy stack drives the training
    /// simulator's integration. A probe of how much of a gap is the integration step's.
    #[arg(long, default_value_t = 0.25)]
    pub bridge_dt_ms: f64,
    /// Print JSON (both rows and their gap) instead of the table.
    #[arg(long)]
    pub json: bool,
}

pub fn run_sim2sim(a: Sim2SimArgs) -> Result<()> {
    let o = haic_eval::sim2sim::Sim2SimOptions {
        task: Some(a.task),
        data_root: a.data.unwrap_or_else(haic_env::spec::default_data_root),
        episodes: a.episodes,
        seed: a.seed,
        physics: physics(&a.physics)?,
        max_steps: a.max_steps,
        checkpoint: a.checkpoint,
        bridge_physics_dt_s: a.bridge_dt_ms * 1e-3,
    };
    let r = haic_eval::sim2sim::sim2sim(&a.policy, &o).context("haic sim2sim")?;
    if a.json {
        println!("{}", r.to_json());
        return Ok(());
    }
    println!("{}", markdown_header(&r.sim2sim));
    if let Some(c) = &r.checkpoint_eval {
        println!("{}", markdown_row(c, "haic eval (checkpoint)"));
    }
    println!(
        "{}",
        markdown_row(&r.training_sim, "training sim (5 ms, env PD)")
    );
    println!(
        "{}",
        markdown_row(&r.sim2sim, "sim2sim (bridge 0.25 ms, deploy stack)")
    );
    println!(
        "success {:.0}% vs {:.0}%, mean length {:.1} vs {:.1} steps (sim2sim vs training sim); FSM damped in {} of {} episodes; {} bridge physics steps",
        100.0 * r.sim2sim.success_rate,
        100.0 * r.training_sim.success_rate,
        r.sim2sim.mean_episode_length,
        r.training_sim.mean_episode_length,
        r.fsm_damped,
        r.sim2sim.episodes,
        r.physics_steps
    );
    Ok(())
}
