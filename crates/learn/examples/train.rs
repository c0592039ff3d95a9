//! `cargo run -p haic-learn --release --example train -- [task] [envs] [iterations] [out] [threads]`:
//! a short teacher run that prints each iteration and the time split.

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let task = a.get(1).cloned().unwrap_or_else(|| "default".into());
    let envs: usize = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(64);
    let its: u64 = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(3);
    let out = a.get(4).cloned().unwrap_or_else(|| {
        std::env::temp_dir()
            .join("haic_learn_example")
            .display()
            .to_string()
    });
    let threads: usize = a.get(5).and_then(|s| s.parse().ok()).unwrap_or(0);
    let _ = std::fs::remove_dir_all(&out);
    let cfg = haic_learn::TrainConfig {
        num_envs: envs,
        iterations: Some(its),
        threads,
        checkpoint_every: 0,
        ..haic_learn::TrainConfig::new(task, &out)
    };
    let s = haic_learn::train(cfg, &mut |r| println!("{}", r.summary_line())).expect("training");
    println!(
        "{} iterations, {} env steps in {:.1} s: {:.0} env steps/s; sim {:.2} s, inference {:.2} s, learning {:.2} s; checkpoint {}",
        s.iterations, s.env_steps, s.wall_s, s.steps_per_s, s.sim_s, s.infer_s, s.learn_s, s.checkpoint.display()
    );
}
