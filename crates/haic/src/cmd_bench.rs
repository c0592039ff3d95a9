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
    /// PPO update throughput and batch-1 actor latency for the paper's network sizes.
    Learn(crate::cmd_train::BenchLearnArgs),
    /// Real training iterations: end-to-end env steps/s, the same envs' steps/s without learning,
    /// and where an iteration's time goes.
    Train {
        #[arg(long, default_value = "default")]
        task: String,
        #[arg(long, default_value_t = 64)]
        envs: usize,
        /// Timed iterations (after one warm-up).
        #[arg(long, default_value_t = 10)]
        iterations: u64,
        #[arg(long, default_value_t = 2)]
        mini_batches: usize,
        /// Threads, or a comma list (`1,2,4`) to measure the scaling against the first (0 = all
        /// cores).
        #[arg(long, default_value = "0")]
        threads: String,
        #[arg(long)]
        data: Option<std::path::PathBuf>,
        /// The teacher's actor with the privileged encoder (`on`) or without (`off`), as
        /// `haic train --priv-encoder`.
        #[arg(long, default_value = "off")]
        priv_encoder: String,
        /// Print JSON (`train_env_steps_per_s`, `sim_env_steps_per_s`, `ratio`, `sim_share`,
        /// `inference_share`, `update_share`, `threads`, …).
        #[arg(long)]
        json: bool,
    },
    /// Batch-1 latency of the policy runtime tick (observation assembly + network + targets).
    Deploy(crate::cmd_deploy::BenchDeployArgs),
    /// Environment steps per second with random actions, on all cores and on one.
    Env {
        #[arg(long, default_value = "push_cart")]
        task: String,
        #[arg(long, default_value_t = 64)]
        envs: usize,
        /// Seconds of measurement for each of the one-core and all-core runs.
        #[arg(long, default_value_t = 5.0)]
        seconds: f64,
        #[arg(long)]
        data: Option<std::path::PathBuf>,
        /// Print JSON (`env_steps_per_s_all_cores`, `env_steps_per_s_one_core`, `cost_ratio_vs_raw`, `threads`).
        #[arg(long)]
        json: bool,
    },
}

fn bench_env(
    task: &str,
    envs: usize,
    seconds: f64,
    data: Option<std::path::PathBuf>,
    json: bool,
) -> Result<()> {
    use haic_env::{TaskSpec, VecEnv};
    use std::time::Instant;
    let root = data.unwrap_or_else(haic_env::spec::default_data_root);
    let spec = std::sync::Arc::new(
        TaskSpec::builtin(task, &root).with_context(|| format!("task `{task}`"))?,
    );
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let measure = |threads: usize, timing: bool| -> Result<(f64, Option<(f64, f64)>)> {
        let mut v = VecEnv::new(spec.clone(), envs, 0, threads)?;
        let mut act = vec![0.0f32; envs * 23];
        // Warm-up, then measure.
        for s in 0..10 {
            haic_env::fingerprint::check_actions(&mut act, s, 1);
            v.step(&act)?;
        }
        v.set_timing(timing);
        let (start, mut steps, mut s) = (Instant::now(), 0usize, 10u64);
        while start.elapsed().as_secs_f64() < seconds {
            haic_env::fingerprint::check_actions(&mut act, s, 1);
            v.step(&act)?;
            steps += envs;
            s += 1;
        }
        let rate = steps as f64 / start.elapsed().as_secs_f64();
        Ok((
            rate,
            v.timing().map(|(p, t)| (p.as_secs_f64(), t.as_secs_f64())),
        ))
    };
    let (one, timing) = measure(1, true)?;
    let (all, _) = measure(threads, false)?;
    let (phys, total) = timing.expect("timing on");
    let v = serde_json::json!({
        "task": task, "envs": envs, "threads": threads,
        "env_steps_per_s_all_cores": all.round(),
        "env_steps_per_s_one_core": one.round(),
        "scaling": (all / one * 100.0).round() / 100.0,
        "cost_ratio_vs_raw": (total / phys * 1000.0).round() / 1000.0,
        "method": "one core: time of whole env steps / time inside their own mj_step calls (4 per step), random actions, same states",
    });
    if json {
        println!("{v}");
    } else {
        println!("task {task}, {envs} envs (random actions)");
        println!("one core            {one:.0} env steps/s");
        println!(
            "{threads} threads           {all:.0} env steps/s ({:.2}× one core)",
            all / one
        );
        println!(
            "cost ratio vs raw   {:.3} (env step time / its 4 mj_step calls)",
            total / phys
        );
    }
    Ok(())
}

/// `haic bench train --threads 1,2,…`: one [`haic_learn::bench::bench_train`] per thread count,
/// each part's scaling against the first.
fn bench_train_scaling(
    c: &haic_learn::bench::TrainBenchConfig,
    list: &[usize],
    json: bool,
) -> Result<()> {
    let mut runs = Vec::new();
    for &t in list {
        let r = haic_learn::bench::bench_train(&haic_learn::bench::TrainBenchConfig {
            threads: t,
            ..c.clone()
        })
        .with_context(|| format!("bench train, {t} threads"))?;
        if !json {
            eprintln!(
                "{} threads: {:.0} env steps/s training, {:.0} envs alone",
                r.threads, r.train_env_steps_per_s, r.sim_env_steps_per_s
            );
        }
        runs.push(r);
    }
    let scaling: Vec<_> = runs
        .iter()
        .map(|r| haic_learn::bench::train_scaling(&runs[0], r))
        .collect();
    if json {
        println!(
            "{}",
            serde_json::json!({ "runs": runs, "scaling": scaling, "baseline_threads": runs[0].threads, "machine_threads": std::thread::available_parallelism().map_or(1, |n| n.get()) })
        );
    } else {
        println!(
            "task {} · {} envs · {} iterations · scaling against {} thread(s)",
            runs[0].task, c.num_envs, runs[0].iterations, runs[0].threads
        );
        println!("| threads | train env steps/s | train × | sim × | inference × | update × | envs alone × |");
        println!("|---|---|---|---|---|---|---|");
        for (r, s) in runs.iter().zip(&scaling) {
            println!(
                "| {} | {:.0} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |",
                r.threads,
                r.train_env_steps_per_s,
                s.train,
                s.sim,
                s.inference,
                s.update,
                s.sim_only
            );
        }
    }
    Ok(())
}

pub fn run(what: BenchWhat) -> Result<()> {
    match what {
        BenchWhat::Env {
            task,
            envs,
            seconds,
            data,
            json,
        } => bench_env(&task, envs, seconds, data, json),
        BenchWhat::Deploy(a) => crate::cmd_deploy::run_bench_deploy(a),
        BenchWhat::Learn(a) => crate::cmd_train::run_bench_learn(a),
        BenchWhat::Train {
            task,
            envs,
            iterations,
            mini_batches,
            threads,
            data,
            priv_encoder,
            json,
        } => {
            let list: Vec<usize> = threads
                .split(',')
                .map(|t| t.trim().parse::<usize>().with_context(|| format!("--threads {threads}: expected a thread count or a comma list such as 1,2,4")))
                .collect::<Result<_>>()?;
            let c = haic_learn::bench::TrainBenchConfig {
                priv_encoder: crate::cmd_train::on_off("--priv-encoder", &priv_encoder)?,
                task,
                num_envs: envs,
                iterations,
                mini_batches,
                threads: list[0],
                data_root: data.unwrap_or_else(haic_env::spec::default_data_root),
            };
            if list.len() > 1 {
                return bench_train_scaling(&c, &list, json);
            }
            let r = haic_learn::bench::bench_train(&c).context("bench train")?;
            if json {
                println!("{}", serde_json::to_string(&r)?);
            } else {
                println!("task {} · {} envs · {} iterations · {} threads · actor input {} · privileged encoder {}", r.task, r.num_envs, r.iterations, r.threads, r.actor_in, if r.priv_encoder { "on" } else { "off" });
                println!(
                    "training        {:>8.0} env steps/s",
                    r.train_env_steps_per_s
                );
                println!(
                    "envs alone      {:>8.0} env steps/s   (ratio {:.2})",
                    r.sim_env_steps_per_s, r.ratio
                );
                println!(
                    "iteration time  sim {:.0} %, inference {:.0} %, update {:.0} %",
                    100.0 * r.sim_share,
                    100.0 * r.inference_share,
                    100.0 * r.update_share
                );
                println!(
                    "learner         inference {:.1} GFLOP at {:.0} GFLOP/s, update {:.1} GFLOP at {:.0} GFLOP/s per iteration; gemm peak {:.0} GFLOP/s",
                    r.inference_gflop_per_iteration, r.inference_gflop_per_s, r.update_gflop_per_iteration, r.update_gflop_per_s, r.gemm_peak_gflop_per_s
                );
                println!("ratio bound     {:.2}   (the ratio with inference and update at the gemm peak)", r.ratio_bound);
            }
            Ok(())
        }
        BenchWhat::Sim {
            task,
            seconds,
            json,
        } => {
            let scene = match task.as_deref() {
                None | Some("g1") => Scene::g1_flat()?,
                Some(t) => haic_sim::scene::task_scene_default(t).with_context(|| {
                    let known: Vec<&str> = haic_sim::scene::TASK_OBJECTS
                        .iter()
                        .map(|(t, _)| *t)
                        .collect();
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
                println!(
                    "control steps/s      {:.0}  (4 substeps + PD each)",
                    b.control_steps_per_s
                );
                println!(
                    "cost ratio           {:.3}  (control step / 4 raw steps)",
                    b.cost_ratio
                );
                println!("mean contacts        {:.1}", b.mean_contacts);
            }
            Ok(())
        }
    }
}
