//! `haic motion import`: clip folders (motion.npz + meta.json) from motion files other tools
//! write. `--from lafan1-csv`: Unitree's LAFAN1-retargeting CSV ([`haic_core::lafan1_csv`]),
//! posed by forward kinematics of our G1 ([`haic_sim::motion_import`]), kept at its own rate
//! (`--fps`, 30 by default; a task resamples it to 50 fps when it loads it).

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use haic_core::resample::{resampled_frame_count, CONTROL_FPS};
use serde_json::json;
use std::path::PathBuf;

/// The formats `haic motion import` reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ImportFormat {
    /// Unitree's LAFAN1-retargeting CSV: no header, per row root x y z, root quaternion x y z w,
    /// 29 joint angles in the Unitree SDK order.
    Lafan1Csv,
}

#[derive(Args)]
pub struct ImportArgs {
    /// Format of the input file.
    #[arg(long = "from", value_enum)]
    pub from: ImportFormat,
    /// The input file.
    pub input: PathBuf,
    /// Output clip folder (created; its motion.npz and meta.json are each written atomically).
    #[arg(long)]
    pub out: PathBuf,
    /// Frame rate of the input, fps (the file does not say; LAFAN1 is 30).
    #[arg(long, default_value_t = haic_core::lafan1_csv::LAFAN1_DEFAULT_FPS)]
    pub fps: f64,
    /// Replace the clip in `--out` if there is one.
    #[arg(long)]
    pub force: bool,
}

pub fn run(a: ImportArgs) -> Result<()> {
    if !(a.fps.is_finite() && a.fps > 0.0) {
        anyhow::bail!("--fps {}: expected a finite frame rate > 0", a.fps);
    }
    if a.out.join(haic_core::motion::MOTION_NPZ).exists() && !a.force {
        anyhow::bail!(
            "--out {} holds a clip already (pass --force to replace it)",
            a.out.display()
        );
    }
    let name = a
        .input
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let clip = match a.from {
        ImportFormat::Lafan1Csv => {
            let text = std::fs::read_to_string(&a.input)
                .with_context(|| format!("reading {}", a.input.display()))?;
            let frames = haic_core::lafan1_csv::parse(&a.input, &text)?;
            haic_sim::motion_import::clip_from_robot_frames(&frames, a.fps)?
        }
    };
    let mut parts = clip.into_parts();
    parts.extra_meta.insert("imported_from".into(), json!({"format": a.from.to_possible_value().map(|v| v.get_name().to_string()), "file": name}));
    let clip = haic_core::MotionClip::from_parts(parts)?;
    // The rate must resample to 2 … 10⁷ frames at 50 fps: refuse now rather than at the task.
    clip.clone()
        .at_control_rate()
        .with_context(|| format!("{}: --fps {}", a.input.display(), a.fps))?;
    clip.save(&a.out)
        .with_context(|| format!("writing {}", a.out.display()))?;
    let rate = if (a.fps - CONTROL_FPS).abs() > haic_core::resample::SAME_RATE_TOLERANCE {
        format!(
            "; a task resamples it to 50 fps: {} frames",
            resampled_frame_count(clip.num_frames(), a.fps, CONTROL_FPS)
        )
    } else {
        String::new()
    };
    println!(
        "wrote {} ({} frames at {} fps, {} bodies, {} joints, from {}){rate}",
        a.out.display(),
        clip.num_frames(),
        clip.fps(),
        clip.num_bodies(),
        clip.num_joints(),
        a.input.display()
    );
    Ok(())
}
