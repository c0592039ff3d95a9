//! `haic report`: tables and learning curves of training runs.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use haic_eval::report::{report, ReportOptions, Source};

#[derive(Args)]
pub struct ReportArgs {
    /// Training run folders (`config.toml`, `log.csv`, `checkpoints/`).
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// Output folder: `results.md/csv`, `ablation.md/csv` (runs of one task with different
    /// variants), `contact_thresholds.md/csv` (runs of one task and method with different
    /// contact-reward `tolerance` / `force_threshold`, the paper's threshold table),
    /// `curves_<column>.png`.
    #[arg(long)]
    pub out: PathBuf,
    /// Episodes per run, each with its own seed (each run's evaluation is cached in `RUN/eval/`).
    #[arg(long, default_value_t = 64)]
    pub episodes: usize,
    /// `randomized` (the table protocol: the training randomization, pushes and noise) or
    /// `nominal` (a diagnostic: every randomized parameter at the middle of its range).
    #[arg(long, default_value = "randomized")]
    pub physics: String,
    /// Evaluate every run on this task (default: each run's own).
    #[arg(long)]
    pub task: Option<String>,
    /// Seed of the evaluation environments (matters under randomized physics).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[arg(long)]
    pub data: Option<PathBuf>,
}

pub fn run_report(a: ReportArgs) -> Result<()> {
    let mut o = ReportOptions::new(a.runs, &a.out);
    o.episodes = a.episodes;
    o.physics = crate::cmd_eval::physics(&a.physics)?;
    o.task = a.task;
    o.seed = a.seed;
    if let Some(d) = a.data {
        o.data_root = d;
    }
    let r = report(&o).context("haic report")?;
    for x in &r.runs {
        let cache = x
            .cache
            .as_ref()
            .map_or(String::new(), |c| c.display().to_string());
        match &x.source {
            Source::Cached => println!("{}: cached {cache}", x.run.name),
            Source::Evaluated => println!("{}: evaluated, wrote {cache}", x.run.name),
            Source::Skipped(why) => println!("{}: not evaluated: {why}", x.run.name),
        }
        if let Some(n) = &x.note {
            println!("  {n}");
        }
    }
    let md = a.out.join("results.md");
    print!(
        "\n{}",
        std::fs::read_to_string(&md).with_context(|| format!("reading back {}", md.display()))?
    );
    println!();
    for n in &r.notes {
        println!("{n}");
    }
    for f in &r.files {
        println!("wrote {}", f.display());
    }
    Ok(())
}
