//! `haic sweep`: a grid of training runs (tasks × stages × variants × seeds) from a plan file, on
//! Slurm (array jobs, preemption-safe) or on this machine, N at a time.
//!
//! A sweep folder `DIR` holds:
//! ```text
//! DIR/plan.toml               the plan, as submitted
//! DIR/sweep.json              the expanded runs and the Slurm submissions (job ids)
//! DIR/runs/<run>/             each run's `haic train` folder (checkpoints/, log.csv, …)
//! DIR/state/<run>.json        each run's state and attempts, written by its `haic sweep exec`
//! DIR/logs/<run>.log          each run's `haic train` output, all attempts
//! DIR/slurm/<stage>.sbatch    the array script of a stage; <stage>_<job>_<task>.out its output
//! ```

mod exec;
mod plan;
mod slurm;
mod state;

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use state::{Phase, SweepRecord};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

#[derive(Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    what: Option<SweepWhat>,
    #[command(flatten)]
    submit: SubmitArgs,
}

#[derive(Args)]
pub struct SubmitArgs {
    /// The plan (TOML): tasks, stages, variants, seeds, `[train]` / `[stage.<s>]` overrides,
    /// `[slurm]`.
    #[arg(required = true)]
    plan: Option<PathBuf>,
    /// Sweep folder (created). Running the same plan on it again starts only what is missing or
    /// failed.
    #[arg(long, required = true)]
    out: Option<PathBuf>,
    /// `slurm` (array jobs through sbatch) or `local` (child processes on this machine).
    #[arg(long, default_value = "local")]
    backend: String,
    /// Check the plan and print what would run (Slurm: the scripts and sbatch lines); write and
    /// submit nothing.
    #[arg(long)]
    dry_run: bool,
    /// `local`: runs at a time.
    #[arg(long, default_value_t = 1)]
    parallel: usize,
}

#[derive(Subcommand)]
enum SweepWhat {
    /// Each run's state (pending, running, done, failed with its error, preempted) and progress.
    Status {
        dir: PathBuf,
        /// One JSON object per run, one per line.
        #[arg(long)]
        json: bool,
    },
    /// One run of a sweep (what each Slurm array task and each local child runs).
    #[command(hide = true)]
    Exec {
        dir: PathBuf,
        #[arg(long)]
        run: Option<String>,
        #[arg(long)]
        stage: Option<String>,
        #[arg(long)]
        index: Option<usize>,
    },
}

pub fn run(a: SweepArgs) -> Result<()> {
    match a.what {
        Some(SweepWhat::Status { dir, json }) => status(&dir, json),
        Some(SweepWhat::Exec {
            dir,
            run,
            stage,
            index,
        }) => {
            let dir = std::fs::canonicalize(&dir)
                .with_context(|| format!("sweep folder {}", dir.display()))?;
            let code = exec::exec(&dir, run.as_deref(), stage.as_deref(), index)?;
            if code != 0 {
                std::process::exit(code);
            }
            Ok(())
        }
        None => {
            let s = a.submit;
            submit(
                &s.plan.expect("required"),
                &s.out.expect("required"),
                &s.backend,
                s.dry_run,
                s.parallel,
            )
        }
    }
}

fn submit(
    plan_path: &Path,
    out: &Path,
    backend: &str,
    dry_run: bool,
    parallel: usize,
) -> Result<()> {
    if backend != "slurm" && backend != "local" {
        bail!("--backend {backend}: expected `slurm` or `local`");
    }
    if parallel == 0 {
        bail!("--parallel 0: expected at least 1");
    }
    let lp = plan::load(plan_path)?;
    println!(
        "plan {}: {} runs ({} per stage)",
        plan_path.display(),
        lp.runs.len(),
        lp.runs.len() / lp.plan.stages.len()
    );
    if backend == "slurm" && !dry_run {
        for tool in ["sbatch", "squeue", "scontrol"] {
            if which(tool).is_none() {
                bail!("--backend slurm: `{tool}` is not on PATH (install Slurm's client tools, or try scripts/setup-slurm.sh for a one-machine Slurm)");
            }
        }
    }
    if !dry_run {
        std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    }
    let dir = if out.exists() {
        std::fs::canonicalize(out)
    } else {
        std::path::absolute(out)
    }
    .with_context(|| format!("sweep folder {}", out.display()))?;
    let haic = std::env::current_exe().context("locating the haic binary")?;
    let mut rec = match state::load_record(&dir) {
        Ok(old) => merge(old, &lp, &haic)?,
        Err(_) if !state::sweep_json(&dir).exists() => SweepRecord {
            schema: state::SCHEMA.into(),
            plan: std::fs::canonicalize(plan_path).unwrap_or_else(|_| plan_path.to_path_buf()),
            haic: haic.clone(),
            runs: lp.runs.clone(),
            submissions: Vec::new(),
        },
        Err(e) => return Err(e),
    };
    if dry_run {
        for r in &rec.runs {
            let st = state::load_state(&dir, &r.name)?;
            println!(
                "{:<48} {:<10} after {}",
                r.name,
                st.phase
                    .map(|p| format!("{p:?}").to_lowercase())
                    .unwrap_or_else(|| "new".into()),
                r.after.as_deref().or(r.teacher.as_deref()).unwrap_or("-")
            );
        }
        if backend == "slurm" {
            slurm::submit(&dir, &mut rec, &lp.plan.stages, &lp.plan.slurm, true)?;
        }
        println!("dry run: nothing written or submitted");
        return Ok(());
    }
    state::write_atomic(
        &dir.join("plan.toml"),
        &std::fs::read(plan_path).with_context(|| format!("reading {}", plan_path.display()))?,
    )?;
    state::save_record(&dir, &rec)?;
    if backend == "slurm" {
        slurm::submit(&dir, &mut rec, &lp.plan.stages, &lp.plan.slurm, false)?;
        println!(
            "sweep folder {}; `haic sweep status {}` shows progress",
            dir.display(),
            dir.display()
        );
        Ok(())
    } else {
        local(&dir, &rec, parallel)
    }
}

/// The old record with the plan's runs added; a run whose settings changed is refused.
fn merge(mut old: SweepRecord, lp: &plan::LoadedPlan, haic: &Path) -> Result<SweepRecord> {
    for r in &lp.runs {
        match old.runs.iter().find(|o| o.name == r.name) {
            Some(o) if o != r => bail!(
                "{}: run {} is already in this sweep folder with other settings ({} vs {}); give a new --out",
                lp.path.display(),
                r.name,
                o.flags.join(" "),
                r.flags.join(" ")
            ),
            Some(_) => {}
            None => old.runs.push(r.clone()),
        }
    }
    old.haic = haic.to_path_buf();
    Ok(old)
}

fn which(tool: &str) -> Option<PathBuf> {
    std::env::var_os("PATH").and_then(|p| {
        std::env::split_paths(&p)
            .map(|d| d.join(tool))
            .find(|f| f.is_file())
    })
}

/// The local backend: every run not done yet, `parallel` at a time, each after the run it starts
/// from. A failed run stops only the runs that start from it.
fn local(dir: &Path, rec: &SweepRecord, parallel: usize) -> Result<()> {
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, stop.clone()).context("installing the signal handlers")?;
    }
    let exe = std::env::current_exe().context("locating the haic binary")?;
    let phase = |name: &str| state::load_state(dir, name).map(|s| s.phase);
    let mut todo: Vec<&plan::RunSpec> = Vec::new();
    for r in &rec.runs {
        if phase(&r.name)? != Some(Phase::Done) {
            todo.push(r);
        }
    }
    println!(
        "local: {} of {} runs to do, {parallel} at a time",
        todo.len(),
        rec.runs.len()
    );
    let mut running: BTreeMap<String, Child> = BTreeMap::new();
    let mut finished: BTreeMap<String, bool> = BTreeMap::new();
    let mut stopped_sent = false;
    loop {
        // Reap.
        let names: Vec<String> = running.keys().cloned().collect();
        for n in names {
            if let Some(s) = running.get_mut(&n).expect("listed").try_wait()? {
                running.remove(&n);
                finished.insert(n.clone(), s.success() && phase(&n)? == Some(Phase::Done));
            }
        }
        if stop.load(Ordering::SeqCst) {
            if !stopped_sent {
                for c in running.values() {
                    let _ = nix::sys::signal::kill(
                        nix::unistd::Pid::from_raw(c.id() as i32),
                        nix::sys::signal::Signal::SIGTERM,
                    );
                }
                stopped_sent = true;
            }
            if running.is_empty() {
                bail!("stopped by a signal; running the same command again continues");
            }
        } else {
            // Start what is ready.
            let mut i = 0;
            while i < todo.len() && running.len() < parallel {
                let r = todo[i];
                let ready = match &r.after {
                    None => true,
                    Some(p) => phase(p)? == Some(Phase::Done),
                };
                let blocked = r
                    .after
                    .as_ref()
                    .is_some_and(|p| finished.get(p) == Some(&false));
                if blocked {
                    println!(
                        "{}: not started: {} did not finish",
                        r.name,
                        r.after.as_deref().unwrap_or("")
                    );
                    finished.insert(r.name.clone(), false);
                    todo.remove(i);
                } else if ready {
                    let c = Command::new(&exe)
                        .arg("sweep")
                        .arg("exec")
                        .arg(dir)
                        .arg("--run")
                        .arg(&r.name)
                        .spawn()
                        .with_context(|| format!("starting {}", exe.display()))?;
                    println!("{}: started", r.name);
                    running.insert(r.name.clone(), c);
                    todo.remove(i);
                } else {
                    i += 1;
                }
            }
            if running.is_empty() && todo.is_empty() {
                break;
            }
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    let failed: Vec<&String> = finished
        .iter()
        .filter(|(_, ok)| !**ok)
        .map(|(n, _)| n)
        .collect();
    if failed.is_empty() {
        println!("local: every run is done");
        Ok(())
    } else {
        bail!("{} of {} runs did not finish: {} (see `haic sweep status {}`; running the sweep again starts them again)", failed.len(), rec.runs.len(), failed.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", "), dir.display())
    }
}

/// One run's line of `haic sweep status`.
struct Row {
    name: String,
    state: String,
    iteration: Option<u64>,
    env_steps: Option<u64>,
    attempts: usize,
    detail: String,
}

fn pid_alive(pid: u32) -> bool {
    Path::new(&format!("/proc/{pid}")).exists()
}

fn status(dir: &Path, json: bool) -> Result<()> {
    let rec = state::load_record(dir)?;
    let uses_slurm = !rec.submissions.is_empty();
    let q = if uses_slurm {
        slurm::queue().ok()
    } else {
        None
    };
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .unwrap_or_default();
    let mut rows = Vec::new();
    for r in &rec.runs {
        let st = state::load_state(dir, &r.name)?;
        let queued = q.as_ref().and_then(|q| slurm::queued(&rec, q, r));
        let last = st.attempts.last();
        let (state, detail) = match (st.phase, &queued) {
            (Some(Phase::Done), _) => ("done".to_string(), String::new()),
            (_, Some((job, e))) if e.state == "RUNNING" => ("running".into(), format!("job {job}_{} on Slurm", r.index)),
            (Some(Phase::Preempted), Some((job, e))) => ("pending".into(), format!("preempted and requeued: job {job}_{} {} ({})", r.index, e.state.to_lowercase(), e.reason)),
            (_, Some((job, e))) => ("pending".into(), format!("job {job}_{} {} ({})", r.index, e.state.to_lowercase(), e.reason)),
            (Some(Phase::Failed), None) => ("failed".into(), st.error.clone().unwrap_or_default()),
            (Some(Phase::Preempted), None) => (
                "preempted".into(),
                format!("stopped by SIG{} at checkpoint {:?}; run the sweep again to continue", last.and_then(|a| a.signal.clone()).unwrap_or_default(), last.and_then(|a| a.iteration)),
            ),
            (Some(Phase::Running), None) => match last {
                Some(a) if a.slurm_job.is_none() && a.host == host && pid_alive(a.pid) => ("running".into(), format!("pid {}", a.pid)),
                Some(a) if a.slurm_job.is_some() && q.is_none() => ("running".into(), format!("job {} (queue not readable)", a.slurm_job.clone().unwrap_or_default())),
                _ => ("failed".into(), "its process ended without writing a result (killed, out of memory, time limit or node failure?)".into()),
            },
            (None, None) => {
                let waiting = r.after.as_ref().map(|p| format!("waits for {p}")).unwrap_or_else(|| "not started".into());
                ("pending".into(), if uses_slurm && slurm::last_submission(&rec, r).is_some() { format!("{waiting}; its job is no longer queued") } else { waiting })
            }
        };
        let prog = state::log_progress(&state::run_dir(dir, &r.name));
        rows.push(Row {
            name: r.name.clone(),
            state,
            iteration: prog.map(|p| p.0),
            env_steps: prog.map(|p| p.1),
            attempts: st.attempts.len(),
            detail,
        });
    }
    if json {
        for r in &rows {
            println!(
                "{}",
                serde_json::json!({"run": r.name, "state": r.state, "iteration": r.iteration, "env_steps": r.env_steps, "attempts": r.attempts, "detail": r.detail})
            );
        }
        return Ok(());
    }
    let w = rows.iter().map(|r| r.name.len()).max().unwrap_or(3).max(3);
    println!(
        "{:<w$}  {:<9}  {:>9}  {:>10}  {:>8}  detail",
        "run", "state", "iteration", "env steps", "attempts"
    );
    for r in &rows {
        let f = |v: Option<u64>| v.map(|x| x.to_string()).unwrap_or_else(|| "-".into());
        println!(
            "{:<w$}  {:<9}  {:>9}  {:>10}  {:>8}  {}",
            r.name,
            r.state,
            f(r.iteration),
            f(r.env_steps),
            r.attempts,
            r.detail
        );
    }
    let count = |s: &str| rows.iter().filter(|r| r.state == s).count();
    println!(
        "{} runs: {} done, {} running, {} pending, {} failed, {} preempted",
        rows.len(),
        count("done"),
        count("running"),
        count("pending"),
        count("failed"),
        count("preempted")
    );
    Ok(())
}
