//! What a sweep folder records: `sweep.json` (the runs and the Slurm submissions) and one
//! `state/<run>.json` per run (written by the run's own `haic sweep exec`). Every file is written
//! to a temporary name and renamed, so a reader never sees half a file.

use super::plan::RunSpec;
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

pub const SCHEMA: &str = "haic.sweep/1";

/// `DIR/sweep.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SweepRecord {
    pub schema: String,
    /// The plan file the runs were expanded from (a copy lies in `DIR/plan.toml`).
    pub plan: PathBuf,
    /// The `haic` binary the jobs run.
    pub haic: PathBuf,
    pub runs: Vec<RunSpec>,
    /// Slurm submissions, oldest first.
    #[serde(default)]
    pub submissions: Vec<Submission>,
}

/// One `sbatch` call.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Submission {
    pub stage: String,
    /// The array's job id (`sbatch --parsable`).
    pub job_id: String,
    /// Array task ids = chain indices of the runs submitted.
    pub indices: Vec<usize>,
    /// `--dependency=` given, if any.
    pub dependency: Option<String>,
    pub script: PathBuf,
    pub submitted_unix: u64,
}

impl SweepRecord {
    pub fn run(&self, name: &str) -> Option<&RunSpec> {
        self.runs.iter().find(|r| r.name == name)
    }
}

/// What a run is doing, as its own supervisor last wrote it.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    Running,
    Done,
    Failed,
    /// Stopped by a signal after checkpointing (Slurm's warning signal: requeued).
    Preempted,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct RunState {
    pub phase: Option<Phase>,
    /// Why the last attempt failed.
    pub error: Option<String>,
    /// The `--iterations` total this run trains to (fixed at its first start).
    pub target_iterations: Option<u64>,
    pub attempts: Vec<Attempt>,
}

/// One start of a run.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Attempt {
    pub started_unix: u64,
    pub ended_unix: Option<u64>,
    pub host: String,
    /// The supervisor's process id.
    pub pid: u32,
    /// `$SLURM_JOB_ID` (the array task's own id) and `$SLURM_RESTART_COUNT`.
    pub slurm_job: Option<String>,
    pub restart_count: Option<u32>,
    /// The checkpoint iteration this attempt resumed from (`haic train --resume`), if any.
    pub resumed_from: Option<u64>,
    /// `done`, `failed`, `preempted`.
    pub outcome: Option<String>,
    /// The signal that stopped it (`USR1`, `TERM`, `INT`).
    pub signal: Option<String>,
    /// Whether `scontrol requeue` accepted the job.
    pub requeued: bool,
    /// The latest checkpoint's iteration when the attempt ended.
    pub iteration: Option<u64>,
}

pub fn now_unix() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0)
}

/// Writes `bytes` to `path` with [`haic_core::fs::write_atomic`] (temporary file, fsync, rename,
/// folder fsync), creating the folder first.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    haic_core::fs::write_atomic(path, bytes).with_context(|| format!("writing {}", path.display()))
}

pub fn sweep_json(dir: &Path) -> PathBuf {
    dir.join("sweep.json")
}
pub fn run_dir(dir: &Path, name: &str) -> PathBuf {
    dir.join("runs").join(name)
}
pub fn state_path(dir: &Path, name: &str) -> PathBuf {
    dir.join("state").join(format!("{name}.json"))
}
pub fn log_path(dir: &Path, name: &str) -> PathBuf {
    dir.join("logs").join(format!("{name}.log"))
}

pub fn load_record(dir: &Path) -> Result<SweepRecord> {
    let p = sweep_json(dir);
    let text = std::fs::read_to_string(&p).with_context(|| {
        format!(
            "reading {} (is {} a sweep folder?)",
            p.display(),
            dir.display()
        )
    })?;
    let r: SweepRecord = serde_json::from_str(&text)
        .with_context(|| format!("{}: not a sweep record", p.display()))?;
    if r.schema != SCHEMA {
        anyhow::bail!(
            "{}: schema {:?}: expected {SCHEMA:?}",
            p.display(),
            r.schema
        );
    }
    Ok(r)
}

pub fn save_record(dir: &Path, r: &SweepRecord) -> Result<()> {
    write_atomic(
        &sweep_json(dir),
        serde_json::to_string_pretty(r)?.as_bytes(),
    )
}

pub fn load_state(dir: &Path, name: &str) -> Result<RunState> {
    let p = state_path(dir, name);
    match std::fs::read_to_string(&p) {
        Ok(t) => {
            serde_json::from_str(&t).with_context(|| format!("{}: not a run state", p.display()))
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(RunState::default()),
        Err(e) => Err(e).with_context(|| format!("reading {}", p.display())),
    }
}

pub fn save_state(dir: &Path, name: &str, s: &RunState) -> Result<()> {
    write_atomic(
        &state_path(dir, name),
        serde_json::to_string_pretty(s)?.as_bytes(),
    )
}

/// The newest checkpoint iteration in a run folder.
pub fn latest_checkpoint(run: &Path) -> Option<u64> {
    std::fs::read_dir(run.join("checkpoints"))
        .ok()?
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            e.file_name()
                .to_string_lossy()
                .strip_prefix("ckpt_")?
                .strip_suffix(".bin")?
                .parse()
                .ok()
        })
        .max()
}

/// The last row of `run/log.csv`: (iteration, env steps).
pub fn log_progress(run: &Path) -> Option<(u64, u64)> {
    let text = std::fs::read_to_string(run.join("log.csv")).ok()?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next()?.split(',').collect();
    let it = header.iter().position(|c| *c == "iteration")?;
    let st = header.iter().position(|c| *c == "env_steps")?;
    let last = lines.rfind(|l| !l.trim().is_empty())?;
    let cols: Vec<&str> = last.split(',').collect();
    Some((cols.get(it)?.parse().ok()?, cols.get(st)?.parse().ok()?))
}
