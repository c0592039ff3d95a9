//! `haic checkpoint …`: checkpoints as files, apart from training.

use anyhow::{Context, Result};
use clap::Subcommand;
use haic_learn::checkpoint::{compact_checkpoint, Compaction};
use haic_learn::LoadedCheckpoint;
use std::path::{Path, PathBuf};

#[derive(Subcommand)]
pub enum CheckpointWhat {
    /// Write a compact copy of a checkpoint into a new run folder: every network and normalizer,
    /// the counters, the learning rate and `meta.json`, without the Adam moments and the envs'
    /// saved state (about a third of the size). What a trained policy ships in (`models/<task>/`)
    /// and an unfinished run is committed as: `haic eval`, `render`, `export` and `train
    /// --teacher` read it as they read the original; `train --resume OUT --override
    /// env_state=fresh` continues it with fresh episodes and fresh Adam moments. The run's
    /// `config.toml` is copied beside it, and its `log.csv` up to the checkpoint's iteration
    /// with the `curves.png` of those rows (a `best/` checkpoint's budget is its own, not the
    /// run's), when the source has them.
    Compact {
        /// A run folder (its newest checkpoint), a checkpoints folder or a `.bin` checkpoint
        /// (`RUN/best/ckpt_*.bin` too).
        #[arg(long)]
        checkpoint: PathBuf,
        /// The run folder to write (`OUT/checkpoints/ckpt_<iter>.bin` + `.json`); it must not
        /// hold checkpoints yet.
        #[arg(long)]
        out: PathBuf,
        /// A stage-2 checkpoint's student only, to ship: its actor, `policy` normalizer and
        /// EMA world model, without the critic, the frozen stage-1 teacher and the online world
        /// model (the default student: 19.0 → 5.7 MB). `eval`, `render`, `export`, `sim2sim`
        /// and `report` read it; `--actor teacher` and `train --resume` refuse it.
        #[arg(long)]
        policy_only: bool,
    },
}

pub fn run(what: CheckpointWhat) -> Result<()> {
    match what {
        CheckpointWhat::Compact {
            checkpoint,
            out,
            policy_only,
        } => {
            let lc = LoadedCheckpoint::open(&checkpoint)
                .with_context(|| format!("reading {}", checkpoint.display()))?;
            for s in &lc.skipped {
                eprintln!("note: {s}");
            }
            let kind = if policy_only {
                Compaction::PolicyOnly
            } else {
                Compaction::Resumable
            };
            let c = compact_checkpoint(&lc, &out, kind)
                .with_context(|| format!("compacting {}", lc.path.display()))?;
            let mb = |b: u64| b as f64 / 1e6;
            println!(
                "compact checkpoint  {} (iteration {}, {:.1} MB; the source {:.1} MB)",
                c.path.display(),
                lc.meta.state.iteration,
                mb(c.bytes_after),
                mb(c.bytes_before)
            );
            for l in &c.left_out {
                println!("  left out  {l}");
            }
            match run_folder_of(&lc.path) {
                Some(run) => copy_run_files(&run, &out, lc.meta.state.iteration)?,
                None => eprintln!(
                    "note: {} is not in a run folder (RUN/checkpoints/ or RUN/best/): no \
                     config.toml, log.csv or curves.png copied",
                    lc.path.display()
                ),
            }
            Ok(())
        }
    }
}

/// The run folder a checkpoint file belongs to: the parent of its `checkpoints/` or `best/`.
fn run_folder_of(file: &Path) -> Option<PathBuf> {
    let dir = file.parent()?;
    let name = dir.file_name()?.to_str()?;
    matches!(name, "checkpoints" | "best").then(|| dir.parent().map(Path::to_path_buf))?
}

/// Copies `config.toml` from `run` into `out`, and `log.csv` cut at `iteration` (the rows of
/// later iterations left out) with its `curves.png` drawn again from the rows kept.
fn copy_run_files(run: &Path, out: &Path, iteration: u64) -> Result<()> {
    let write = |name: &str, bytes: &[u8]| -> Result<()> {
        let dst = out.join(name);
        haic_core::fs::write_atomic(&dst, bytes)
            .with_context(|| format!("writing {}", dst.display()))?;
        println!("  copied    {}", dst.display());
        Ok(())
    };
    let config = run.join("config.toml");
    if config.is_file() {
        write(
            "config.toml",
            &std::fs::read(&config).with_context(|| format!("reading {}", config.display()))?,
        )?;
    }
    let log = run.join("log.csv");
    if !log.is_file() {
        return Ok(());
    }
    let text =
        std::fs::read_to_string(&log).with_context(|| format!("reading {}", log.display()))?;
    let mut lines = text.lines();
    let Some(head) = lines.next() else {
        return Ok(());
    };
    if head.split(',').next() != Some("iteration") {
        anyhow::bail!(
            "{}: the first column is `{}`, expected `iteration`",
            log.display(),
            head.split(',').next().unwrap_or("")
        );
    }
    let mut hist = haic_learn::plot::History::new(head.split(',').map(str::to_string).collect());
    let mut kept = format!("{head}\n");
    for (i, line) in lines.enumerate() {
        let it: u64 = line
            .split(',')
            .next()
            .and_then(|f| f.parse().ok())
            .with_context(|| {
                format!(
                    "{} line {}: the iteration is not a number",
                    log.display(),
                    i + 2
                )
            })?;
        if it <= iteration {
            kept.push_str(line);
            kept.push('\n');
            hist.push_csv_row(line);
        }
    }
    write("log.csv", kept.as_bytes())?;
    let curves = out.join("curves.png");
    haic_learn::plot::write_curves(&curves, &hist)
        .with_context(|| format!("writing {}", curves.display()))?;
    println!("  drew      {} ({} rows)", curves.display(), hist.len());
    Ok(())
}
