//! `haic task …`: the shipped tasks.

use anyhow::{Context, Result};
use clap::Subcommand;
use haic_env::reward::TERMS;
use haic_env::spec::default_data_root;
use haic_env::{TaskSpec, VecEnv};
use serde_json::json;
use std::path::PathBuf;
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
        #[arg(long)]
        json: bool,
    },
}

/// Uniform actions in [−1, 1] from a counter-based generator (SplitMix64).
pub fn random_actions(out: &mut [f32], step: u64, seed: u64) {
    for (i, a) in out.iter_mut().enumerate() {
        let mut z = seed ^ step.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (i as u64).wrapping_mul(0xD1B5_4A32_D192_ED03);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        *a = ((z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) as f32;
    }
}

pub fn run(what: TaskWhat) -> Result<()> {
    match what {
        TaskWhat::List { data, json } => {
            let root = data.unwrap_or_else(default_data_root);
            let mut rows = Vec::new();
            for name in haic_env::config::task_names() {
                let cfg = haic_env::builtin_task(name)?;
                let present = cfg.clip == "embedded:default" || root.join(&cfg.clip).join("motion.npz").exists();
                rows.push(json!({"task": name, "clip": cfg.clip, "clip_present": present, "description": cfg.description}));
            }
            if json {
                println!("{}", serde_json::to_string(&rows)?);
            } else {
                println!("{:<16} {:<30} {:<8} description", "task", "clip", "present");
                for r in rows {
                    println!("{:<16} {:<30} {:<8} {}", r["task"].as_str().unwrap(), r["clip"].as_str().unwrap(), if r["clip_present"].as_bool() == Some(true) { "yes" } else { "no" }, r["description"].as_str().unwrap());
                }
            }
            Ok(())
        }
        TaskWhat::Check { task, steps, envs, seed, data, json } => {
            let root = data.unwrap_or_else(default_data_root);
            let spec = Arc::new(TaskSpec::builtin(&task, &root).with_context(|| format!("building task `{task}`"))?);
            let mut v = VecEnv::new(spec.clone(), envs, seed, 0)?;
            let mut act = vec![0.0f32; envs * 23];
            let mut term_sums = vec![0.0f64; TERMS.len()];
            let (mut terminated, mut timeouts, mut episodes) = (0usize, 0usize, 0usize);
            let mut lens = Vec::new();
            for s in 0..steps {
                random_actions(&mut act, s as u64, seed);
                v.step(&act)?;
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
            let layout = &spec.layout;
            let groups: Vec<_> = [&layout.policy, &layout.privileged, &layout.world_model]
                .iter()
                .map(|g| json!({"group": g.name, "dim": g.dim(), "terms": g.terms.iter().map(|t| json!({"name": t.name, "size": t.size})).collect::<Vec<_>>()}))
                .collect();
            let terms: serde_json::Map<String, serde_json::Value> = TERMS.iter().zip(&term_sums).map(|(t, s)| (t.to_string(), json!(s / n))).collect();
            let mean_len = if lens.is_empty() { f64::NAN } else { lens.iter().sum::<usize>() as f64 / lens.len() as f64 };
            let v = json!({
                "task": task, "clip_frames": spec.frames(), "envs": envs, "steps": steps,
                "observation_groups": groups, "reward_term_means": terms,
                "terminations": terminated, "time_outs": timeouts, "episodes": episodes,
                "mean_episode_length": if mean_len.is_finite() { json!(mean_len) } else { serde_json::Value::Null },
            });
            if json {
                println!("{v}");
            } else {
                println!("task {task}: clip {} frames, {envs} envs × {steps} random-action steps", spec.frames());
                for g in [&layout.policy, &layout.privileged, &layout.world_model] {
                    println!("  {:<12} {:>5}  {}", g.name, g.dim(), g.terms.iter().map(|t| format!("{}:{}", t.name, t.size)).collect::<Vec<_>>().join(" "));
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
