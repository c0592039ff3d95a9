//! `haic task …`: the shipped tasks, and new task files made from a clip.

use anyhow::{Context, Result};
use clap::Subcommand;
use haic_env::reward::TERMS;
use haic_env::spec::default_data_root;
use haic_env::{TaskSpec, VecEnv};
use serde_json::json;
use std::path::{Component, Path, PathBuf};
use std::sync::Arc;

#[derive(Subcommand)]
pub enum TaskWhat {
    /// Every shipped task with its clip and whether the clip is present.
    List {
        /// Clip data root (default: $HAIC_DATA or ../shared/data).
        #[arg(long)]
        data: Option<PathBuf>,
        #[arg(long)]
        json: bool,
    },
    /// Build a task, step it with random actions, report observation sizes, reward term means
    /// and termination counts.
    Check {
        /// Task name (or a task TOML file).
        task: String,
        #[arg(long, default_value_t = 200)]
        steps: usize,
        #[arg(long, default_value_t = 8)]
        envs: usize,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        #[arg(long)]
        data: Option<PathBuf>,
        /// `random` (a seeded hash per step and action, `haic_env::fingerprint::check_actions`) or `zero`.
        #[arg(long, default_value = "random")]
        actions: String,
        /// Stepping threads (0 = all cores; the results do not depend on it).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        #[arg(long)]
        json: bool,
    },
    /// Write a task file for a clip folder: `extends = "base"`, the clip (relative to the file when
    /// it can be, else absolute), an `[objects.NAME]` table per object that no shipped asset
    /// describes (`mjcf` from `--object`, or a convex hull of the clip's points) and a comment
    /// naming the clip's objects and where each comes from. The task is built (clip loaded, scene
    /// made) before the file is written, so it passes `haic task check`.
    New {
        /// Clip folder (motion.npz + meta.json).
        #[arg(long)]
        clip: PathBuf,
        /// The task file to write (`.toml`).
        #[arg(long)]
        out: PathBuf,
        /// The task's one-line description (default: names the clip).
        #[arg(long)]
        description: Option<String>,
        /// Replace `--out` if it exists.
        #[arg(long)]
        force: bool,
        /// `NAME=FILE.xml`: clip object NAME is the one top-level body of that MJCF file (written
        /// relative to the task file). Repeat for several objects.
        #[arg(long = "object", value_name = "NAME=FILE.xml")]
        objects: Vec<String>,
    },
}

/// `to` relative to the folder `from` (both absolute), as `./…` or `../…`; `None` when they share
/// nothing but the root.
fn relative_to(to: &Path, from: &Path) -> Option<String> {
    let a: Vec<Component> = to.components().collect();
    let b: Vec<Component> = from.components().collect();
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    if common <= 1 {
        return None;
    }
    let mut parts: Vec<String> = vec![".".into()];
    parts.extend(std::iter::repeat_n("..".to_string(), b.len() - common));
    parts.extend(
        a[common..]
            .iter()
            .map(|c| c.as_os_str().to_string_lossy().into_owned()),
    );
    if parts.len() > 1 && parts[1] == ".." {
        parts.remove(0);
    }
    Some(parts.join("/"))
}

/// `haic task new`: the text of the task file and a summary line; fails if the task does not build.
fn new_task(
    clip_dir: &Path,
    out: &Path,
    description: Option<String>,
    object_args: &[String],
) -> Result<(String, String)> {
    let clip_abs = std::fs::canonicalize(clip_dir)
        .with_context(|| format!("clip folder {}", clip_dir.display()))?;
    let clip = haic_core::MotionClip::load(&clip_abs)?;
    let out_dir = match out.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let out_dir = std::fs::canonicalize(&out_dir)
        .with_context(|| format!("folder of --out {}", out.display()))?;
    let clip_field =
        relative_to(&clip_abs, &out_dir).unwrap_or_else(|| clip_abs.display().to_string());
    let clip_name = clip_abs
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "clip".into());
    let description = description.unwrap_or_else(|| format!("{clip_name} (made by haic task new)"));
    let clip_objects = clip.object_body_names();
    let mut mjcf: Vec<(String, String)> = Vec::new();
    for arg in object_args {
        let (name, file) = arg
            .split_once('=')
            .filter(|(n, f)| !n.is_empty() && !f.is_empty())
            .with_context(|| format!("--object {arg}: expected NAME=FILE.xml"))?;
        if !clip_objects.iter().any(|o| o == name) {
            anyhow::bail!(
                "--object {arg}: `{name}` is not an object of the clip (its objects: {})",
                if clip_objects.is_empty() {
                    "none".to_string()
                } else {
                    clip_objects.join(", ")
                }
            );
        }
        if mjcf.iter().any(|(n, _)| n == name) {
            anyhow::bail!("--object {arg}: `{name}` is given twice");
        }
        let abs = std::fs::canonicalize(file)
            .with_context(|| format!("--object {arg}: MJCF file {file}"))?;
        mjcf.push((
            name.to_string(),
            relative_to(&abs, &out_dir).unwrap_or_else(|| abs.display().to_string()),
        ));
    }
    let has_points = clip
        .object_points()
        .is_some_and(|p| p.num_objects == clip_objects.len());
    let mut objects = Vec::new();
    let mut tables = String::new();
    for name in clip_objects {
        if let Some((_, file)) = mjcf.iter().find(|(n, _)| n == name) {
            objects.push(format!("{name} → MJCF {file}"));
            tables.push_str(&format!("\n# `{name}`: the one top-level body of this MJCF file (path relative to this file).\n"));
            tables.push_str(&format!(
                "[objects.{name}]\nmjcf = {}\n",
                serde_json::to_string(file)?
            ));
        } else if let Some(asset) = haic_sim::scene::Asset::from_body_name(name) {
            objects.push(format!("{name} → {asset:?}"));
        } else if has_points {
            let n = clip.object_points().map_or(0, |p| p.points_per_object);
            objects.push(format!("{name} → convex hull of its {n} clip points"));
            tables.push_str(&format!(
                "\n# `{name}` has no shipped asset and no --object file: it is built as the convex hull of the\n# clip's {n} object points, a free rigid body with this mass (kg) and sliding friction.\n# Give it an MJCF file instead with `mjcf = \"FILE.xml\"` (and no mass_kg / friction).\n"
            ));
            tables.push_str(&format!(
                "[objects.{name}]\nmass_kg = {:?}\nfriction = {:?}\n",
                haic_sim::object_asset::HULL_DEFAULT_MASS_KG,
                haic_sim::object_asset::HULL_DEFAULT_FRICTION
            ));
        } else {
            anyhow::bail!(
                "clip object `{name}` has no shipped asset (known object bodies: mybox, cart, skateboard, stairslope, platform, suitcase) and the clip has no object_points to build a convex hull from: pass --object {name}=FILE.xml with an MJCF file of it"
            );
        }
    }
    let joints = clip.object_joint_names();
    // A clip at another rate is resampled to the control rate when the task loads it.
    let resampled = ((clip.fps() - haic_core::resample::CONTROL_FPS).abs()
        > haic_core::resample::SAME_RATE_TOLERANCE)
        .then(|| {
            let n = haic_core::resample::resampled_frame_count(
                clip.num_frames(),
                clip.fps(),
                haic_core::resample::CONTROL_FPS,
            );
            format!(", resampled to 50 fps at load: {n} frames")
        });
    let mut text = String::new();
    text.push_str(&format!(
        "# Made by `haic task new --clip {}`.
",
        clip_dir.display()
    ));
    text.push_str(&format!(
        "# Clip {}: {} frames at {} fps{} ({:.2} s), {} bodies, {} joints.
",
        clip_abs.display(),
        clip.num_frames(),
        clip.fps(),
        resampled.as_deref().unwrap_or(""),
        clip.duration_s(),
        clip.num_bodies(),
        clip.num_joints()
    ));
    text.push_str(&format!(
        "# Objects (clip body → shipped asset matched by name, MJCF file or hull): {}; object joints: {}.
",
        if objects.is_empty() { OBJECT_FREE.to_string() } else { objects.join(", ") },
        if joints.is_empty() { "none".to_string() } else { joints.join(", ") }
    ));
    text.push_str("# Everything else is `base` (crates/env/tasks/base.toml); override a field by naming it here.
");
    text.push_str("extends = \"base\"\n");
    // A JSON string is a valid TOML basic string (same escapes).
    text.push_str(&format!("clip = {}\n", serde_json::to_string(&clip_field)?));
    text.push_str(&format!(
        "description = {}\n",
        serde_json::to_string(&description)?
    ));
    text.push_str(&tables);
    // Build the task exactly as `haic task check` will: parse, resolve the paths, make the scene.
    let origin = out.display().to_string();
    let cfg = haic_env::config::from_toml_in(&origin, &text, Some(out_dir.as_path()))?;
    let task = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "task".into());
    let loaded = haic_env::spec::load_clip(&task, &cfg.clip, &default_data_root())?;
    TaskSpec::new(&task, cfg, loaded)
        .with_context(|| format!("building task `{task}` from {}", clip_abs.display()))?;
    let rate = match &resampled {
        Some(note) => format!("{} frames at {} fps{note}", clip.num_frames(), clip.fps()),
        None => format!("{} frames", clip.num_frames()),
    };
    let summary = format!(
        "wrote {}: clip {clip_field} ({rate}), objects {}",
        out.display(),
        if objects.is_empty() {
            OBJECT_FREE.to_string()
        } else {
            objects.join(", ")
        }
    );
    Ok((text, summary))
}

/// What `task new` says of a clip without objects.
const OBJECT_FREE: &str = "none (a motion-tracking task, BeyondMimic's setting: no object observations, object terms or object terminations; with no object state to estimate there is no world model and no stage 1 or 2, so its student is the policy itself: train it with --actor-obs policy and deploy it with haic export)";

/// Uniform actions in [−1, 1] from a counter-based generator (SplitMix64).
pub fn run(what: TaskWhat) -> Result<()> {
    match what {
        TaskWhat::New {
            clip,
            out,
            description,
            force,
            objects,
        } => {
            if !haic_env::config::is_task_file(&out.to_string_lossy()) {
                anyhow::bail!("--out {}: expected a file name ending in .toml (train, eval, render and motion check take such a path in place of a task name)", out.display());
            }
            if out.exists() && !force {
                anyhow::bail!(
                    "--out {} exists (pass --force to replace it)",
                    out.display()
                );
            }
            let (text, summary) = new_task(&clip, &out, description, &objects)?;
            haic_core::fs::write_atomic(&out, text.as_bytes())?;
            println!("{summary}");
            Ok(())
        }
        TaskWhat::List { data, json } => {
            let root = data.unwrap_or_else(default_data_root);
            let mut rows = Vec::new();
            for name in haic_env::config::task_names() {
                let cfg = haic_env::builtin_task(name)?;
                let present = cfg.clip == "embedded:default"
                    || root.join(&cfg.clip).join("motion.npz").exists();
                rows.push(json!({"task": name, "clip": cfg.clip, "clip_present": present, "description": cfg.description}));
            }
            if json {
                println!("{}", serde_json::to_string(&rows)?);
            } else {
                println!("{:<16} {:<30} {:<8} description", "task", "clip", "present");
                for r in rows {
                    println!(
                        "{:<16} {:<30} {:<8} {}",
                        r["task"].as_str().unwrap(),
                        r["clip"].as_str().unwrap(),
                        if r["clip_present"].as_bool() == Some(true) {
                            "yes"
                        } else {
                            "no"
                        },
                        r["description"].as_str().unwrap()
                    );
                }
            }
            Ok(())
        }
        TaskWhat::Check {
            task,
            steps,
            envs,
            seed,
            data,
            actions,
            threads,
            json,
        } => {
            let root = data.unwrap_or_else(default_data_root);
            let spec = Arc::new(
                TaskSpec::builtin(&task, &root)
                    .with_context(|| format!("building task `{task}`"))?,
            );
            let random = match actions.as_str() {
                "random" => true,
                "zero" => false,
                other => anyhow::bail!("--actions {other}: expected `random` or `zero`"),
            };
            let mut v = VecEnv::new(spec.clone(), envs, seed, threads)?;
            // Every step's observations (policy, privileged, world_model), bit for bit: the
            // Python binding's test compares this fingerprint.
            let mut fp = haic_core::fnv::Fnv1a::new();
            let mut act = vec![0.0f32; envs * 23];
            let mut term_sums = vec![0.0f64; TERMS.len()];
            let (mut terminated, mut timeouts, mut episodes) = (0usize, 0usize, 0usize);
            let mut lens = Vec::new();
            for s in 0..steps {
                if random {
                    haic_env::fingerprint::check_actions(&mut act, s as u64, seed);
                }
                v.step(&act)?;
                fp.f32s(&v.policy);
                fp.f32s(&v.privileged);
                fp.f32s(&v.world_model);
                // The critic-only group of `dynamics_to_actor = false` (empty by default).
                fp.f32s(&v.dynamics);
                for i in 0..envs {
                    for (k, x) in v.last_terms(i).iter().enumerate() {
                        term_sums[k] += x;
                    }
                }
                terminated += v.terminated.iter().map(|&x| x as usize).sum::<usize>();
                timeouts += v.time_outs.iter().map(|&x| x as usize).sum::<usize>();
                for e in v.drain_episodes() {
                    episodes += 1;
                    lens.push(e.length);
                }
            }
            let n = (steps * envs) as f64;
            let shown = spec.layout.groups();
            let groups: Vec<_> = shown
                .iter()
                .map(|g| json!({"group": g.name, "dim": g.dim(), "terms": g.terms.iter().map(|t| json!({"name": t.name, "size": t.size})).collect::<Vec<_>>()}))
                .collect();
            let terms: serde_json::Map<String, serde_json::Value> = TERMS
                .iter()
                .zip(&term_sums)
                .map(|(t, s)| (t.to_string(), json!(s / n)))
                .collect();
            let mean_len = if lens.is_empty() {
                f64::NAN
            } else {
                lens.iter().sum::<usize>() as f64 / lens.len() as f64
            };
            let v = json!({
                "task": task, "clip_frames": spec.frames(), "envs": envs, "steps": steps,
                "observation_groups": groups, "reward_term_means": terms,
                "terminations": terminated, "time_outs": timeouts, "episodes": episodes,
                "mean_episode_length": if mean_len.is_finite() { json!(mean_len) } else { serde_json::Value::Null },
                "actions": actions, "seed": seed, "obs_fnv1a": format!("{:016x}", fp.finish()),
            });
            if json {
                println!("{v}");
            } else {
                println!("task {task}: clip {} frames, {envs} envs × {steps} {actions}-action steps (seed {seed}; observations FNV-1a {:016x})", spec.frames(), fp.finish());
                for g in &shown {
                    println!(
                        "  {:<12} {:>5}  {}",
                        g.name,
                        g.dim(),
                        g.terms
                            .iter()
                            .map(|t| format!("{}:{}", t.name, t.size))
                            .collect::<Vec<_>>()
                            .join(" ")
                    );
                }
                println!("  reward term means (weighted, per step):");
                for (t, s) in TERMS.iter().zip(&term_sums) {
                    println!("    {t:<20} {:>10.4}", s / n);
                }
                println!("  terminations {terminated}, time-outs {timeouts}, episodes {episodes}, mean length {mean_len:.1}");
            }
            Ok(())
        }
    }
}
