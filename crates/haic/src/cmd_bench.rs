//! `haic bench …`: throughput figures, printed as a table or JSON.

use anyhow::{Context, Result};
use clap::Subcommand;
use haic_sim::bench::bench_sim;
use haic_sim::Scene;

#[derive(Subcommand)]
pub enum BenchWhat {
    /// Raw `mj_step` and PD-controlled control steps per second on one core.
    Sim {
        /// Task scene to measure (default: the G1 alone on flat ground).
        #[arg(long)]
        task: Option<String>,
        /// Seconds of measurement for each of the raw and controlled loops.
        #[arg(long, default_value_t = 3.0)]
        seconds: f64,
        /// Print JSON (`raw_steps_per_s`, `control_steps_per_s`, `cost_ratio`, …).
        #[arg(long)]
        json: bool,
    },
}

pub fn run(what: BenchWhat) -> Result<()> {
    match what {
        BenchWhat::Sim { task, seconds, json } => {
            let scene = match task.as_deref() {
                None | Some("g1") => Scene::g1_flat()?,
                Some(t) => haic_sim::scene::task_scene_default(t).with_context(|| {
                    let known: Vec<&str> = haic_sim::scene::TASK_OBJECTS.iter().map(|(t, _)| *t).collect();
                    format!("scene for task `{t}` (known: g1, {})", known.join(", "))
                })?,
            };
            // 1 s episodes: the robot is still on its feet (it tips over at ≈ 1.4 s under the paper's gains).
            let b = bench_sim(&scene, 50, seconds);
            let v = serde_json::json!({
                "scene": scene.name,
                "raw_steps_per_s": b.raw_steps_per_s.round(),
                "control_steps_per_s": b.control_steps_per_s.round(),
                "cost_ratio": (b.cost_ratio * 1000.0).round() / 1000.0,
                "mean_contacts": (b.mean_contacts * 10.0).round() / 10.0,
                "control_steps": b.control_steps,
                "threads": 1,
                "physics_dt_s": haic_sim::mjcf::PHYSICS_DT_S,
                "decimation": haic_sim::DECIMATION,
            });
            if json {
                println!("{}", serde_json::to_string(&v).context("json")?);
            } else {
                println!("scene                {}", scene.name);
                println!("raw mj_step/s        {:.0}", b.raw_steps_per_s);
                println!("control steps/s      {:.0}  (4 substeps + PD each)", b.control_steps_per_s);
                println!("cost ratio           {:.3}  (control step / 4 raw steps)", b.cost_ratio);
                println!("mean contacts        {:.1}", b.mean_contacts);
            }
            Ok(())
        }
    }
}
