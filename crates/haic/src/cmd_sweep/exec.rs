//! `haic sweep exec`: one run of a sweep, started by a Slurm array task or by the local backend.
//!
//! It starts `haic train` as a child (fresh, or `--resume` when the run folder holds a
//! checkpoint), writes the run's state before and after, and on SIGUSR1 (Slurm's warning signal,
//! `--signal=B:USR1@…`), SIGTERM or SIGINT sends the training SIGUSR1, on which it checkpoints
//! and exits; after USR1 under Slurm it requeues its own job (`scontrol requeue`), and the next
//! start resumes from that checkpoint. A child keeps the supervisor out of training's failure
//! modes: whatever the training does (error, panic, abort), the state file says how it ended.

use super::plan::RunSpec;
use super::state::{self, Attempt, Phase, RunState};
use anyhow::{bail, Context, Result};
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// Signals a supervisor handles (and passes on to the training).
const SIGNALS: [(i32, &str); 3] = [
    (signal_hook::consts::SIGUSR1, "USR1"),
    (signal_hook::consts::SIGTERM, "TERM"),
    (signal_hook::consts::SIGINT, "INT"),
];

/// The `haic train` arguments of `run` for this start.
fn train_args(dir: &Path, run: &RunSpec, target: Option<u64>, resume: bool) -> Vec<String> {
    let out = state::run_dir(dir, &run.name).display().to_string();
    let mut a = vec!["train".to_string()];
    if resume {
        // A resume takes every setting from the run's checkpoint (`haic train --resume`): only
        // where the clips live on this machine, the budget and the threads go with it.
        a.extend(["--resume".into(), out]);
        if let Some(k) = run.flags.iter().position(|f| f == "--data") {
            a.extend(run.flags[k..(k + 2).min(run.flags.len())].iter().cloned());
        }
    } else {
        a.extend(run.fresh_flags.iter().cloned());
        a.extend(["--out".into(), out]);
        if let Some(prev) = &run.after {
            let flag = if run.stage == "finetune" {
                "--from"
            } else {
                "--teacher"
            };
            a.extend([flag.into(), state::run_dir(dir, prev).display().to_string()]);
        } else if let Some(t) = &run.teacher {
            a.extend(["--teacher".into(), t.clone()]);
        }
    }
    if !resume {
        a.extend(run.flags.iter().cloned());
    }
    match (target, run.minutes) {
        (Some(t), _) => a.extend(["--iterations".into(), t.to_string()]),
        (None, Some(m)) => a.extend(["--minutes".into(), m.to_string()]),
        (None, None) => {}
    }
    let threads = run.threads.or_else(|| {
        std::env::var("SLURM_CPUS_PER_TASK")
            .ok()
            .and_then(|s| s.parse().ok())
    });
    if let Some(t) = threads {
        a.extend(["--threads".into(), t.to_string()]);
    }
    a
}

/// The error a failed training printed: its `Error:` line and the causes below it.
pub fn error_tail(log: &Path) -> Option<String> {
    let all = std::fs::read_to_string(log).ok()?;
    // This attempt's part only (each starts with a `== ` line).
    let text = &all[all.rfind("\n== ").map(|i| i + 1).unwrap_or(0)..];
    let start = text
        .rfind("\nError: ")
        .map(|i| i + 1)
        .or_else(|| text.starts_with("Error: ").then_some(0));
    if let Some(i) = start {
        let lines: Vec<&str> = text[i..]
            .lines()
            .map(str::trim)
            .take_while(|l| !l.starts_with("Stack backtrace:") && !l.starts_with("== "))
            .filter(|l| !l.is_empty() && *l != "Caused by:")
            .map(|l| {
                l.trim_start_matches(|c: char| c.is_ascii_digit() || c == ':')
                    .trim()
            })
            .collect();
        // A cause that only repeats the end of the line before (an I/O error's source) goes.
        let mut kept: Vec<&str> = Vec::new();
        for l in lines {
            if !kept.last().is_some_and(|k| k.ends_with(l)) {
                kept.push(l);
            }
        }
        return Some(kept.join(" | "));
    }
    let p = text.rfind("panicked at")?;
    Some(text[p..].lines().take(2).collect::<Vec<_>>().join(" "))
}

fn host() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|_| "?".into())
}

/// Runs one run to its end (or to a signal). Returns the process exit code: 0 when done or when
/// the job was requeued, 1 when the run failed, 2 when a signal stopped it without a requeue.
pub fn exec(
    dir: &Path,
    run_name: Option<&str>,
    stage: Option<&str>,
    index: Option<usize>,
) -> Result<i32> {
    let rec = state::load_record(dir)?;
    let run = match (run_name, stage, index) {
        (Some(n), _, _) => rec
            .run(n)
            .with_context(|| format!("{}: no run named {n}", state::sweep_json(dir).display()))?
            .clone(),
        (None, Some(s), Some(i)) => rec
            .runs
            .iter()
            .find(|r| r.stage == s && r.index == i)
            .with_context(|| {
                format!(
                    "{}: no {s} run with array index {i}",
                    state::sweep_json(dir).display()
                )
            })?
            .clone(),
        _ => bail!("give --run NAME, or --stage S and --index I"),
    };
    // Signals first: from here on a warning signal is never lost.
    let caught: Vec<Arc<AtomicBool>> = SIGNALS
        .iter()
        .map(|_| Arc::new(AtomicBool::new(false)))
        .collect();
    for ((sig, _), flag) in SIGNALS.iter().zip(&caught) {
        signal_hook::flag::register(*sig, flag.clone())
            .context("installing the signal handlers")?;
    }
    let first_caught = || caught.iter().position(|f| f.load(Ordering::SeqCst));

    let mut st = state::load_state(dir, &run.name)?;
    if st.phase == Some(Phase::Done) {
        println!("{}: done already", run.name);
        return Ok(0);
    }
    let run_dir = state::run_dir(dir, &run.name);
    let mut attempt = Attempt {
        started_unix: state::now_unix(),
        host: host(),
        pid: std::process::id(),
        slurm_job: std::env::var("SLURM_JOB_ID").ok(),
        restart_count: std::env::var("SLURM_RESTART_COUNT")
            .ok()
            .and_then(|s| s.parse().ok()),
        ..Default::default()
    };
    // The run before must be done (Slurm's aftercorr and the local scheduler see to that).
    if let Some(prev) = &run.after {
        let ps = state::load_state(dir, prev)?;
        if ps.phase != Some(Phase::Done) {
            let msg = format!(
                "the run it starts from, {prev}, is not done (its state: {:?})",
                ps.phase
            );
            return finish_failed(dir, &run.name, st, attempt, msg);
        }
    }
    if st.target_iterations.is_none() {
        if let Some(k) = run.iterations {
            let base = match &run.after {
                Some(p) => state::latest_checkpoint(&state::run_dir(dir, p)),
                None => run.teacher_iteration,
            }
            .unwrap_or(0);
            st.target_iterations = Some(base + k);
        }
    }
    let resumed = state::latest_checkpoint(&run_dir);
    attempt.resumed_from = resumed;
    let args = train_args(dir, &run, st.target_iterations, resumed.is_some());
    st.phase = Some(Phase::Running);
    st.error = None;
    st.attempts.push(attempt.clone());
    state::save_state(dir, &run.name, &st)?;

    let log = state::log_path(dir, &run.name);
    std::fs::create_dir_all(log.parent().expect("logs/"))
        .with_context(|| format!("creating {}", dir.join("logs").display()))?;
    let open = || {
        std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&log)
            .with_context(|| format!("opening {}", log.display()))
    };
    {
        use std::io::Write;
        let mut f = open()?;
        let _ = writeln!(
            f,
            "== {} attempt {} on {} (job {}): haic {}",
            run.name,
            st.attempts.len(),
            attempt.host,
            attempt.slurm_job.as_deref().unwrap_or("-"),
            args.join(" ")
        );
    }
    let exe = std::env::current_exe().context("locating the haic binary")?;
    let mut child = match Command::new(&exe)
        .args(&args)
        .stdin(Stdio::null())
        .stdout(open()?)
        .stderr(open()?)
        .spawn()
    {
        Ok(c) => c,
        Err(e) => {
            return finish_failed(
                dir,
                &run.name,
                st,
                attempt,
                format!("starting {}: {e}", exe.display()),
            )
        }
    };
    let pid = nix::unistd::Pid::from_raw(child.id() as i32);
    let mut forwarded = false;
    let status = loop {
        if let Some(s) = child.try_wait().context("waiting for haic train")? {
            break s;
        }
        if first_caught().is_some() && !forwarded {
            // Always USR1: `haic train` checkpoints and exits on it, and unlike a second SIGINT
            // or SIGTERM it never ends the training at once (a Ctrl-C in a terminal or a
            // `scancel` may already have sent the child the same signal directly).
            let _ = nix::sys::signal::kill(pid, nix::sys::signal::Signal::SIGUSR1);
            forwarded = true;
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    attempt.ended_unix = Some(state::now_unix());
    attempt.iteration = state::latest_checkpoint(&run_dir);
    if let Some(k) = first_caught() {
        let name = SIGNALS[k].1;
        attempt.signal = Some(name.into());
        attempt.outcome = Some("preempted".into());
        if name == "USR1" && attempt.slurm_job.is_some() {
            let job = attempt.slurm_job.clone().unwrap();
            match Command::new("scontrol").args(["requeue", &job]).output() {
                Ok(o) if o.status.success() => attempt.requeued = true,
                Ok(o) => {
                    st.error = Some(format!(
                        "scontrol requeue {job}: {}",
                        String::from_utf8_lossy(&o.stderr).trim()
                    ))
                }
                Err(e) => st.error = Some(format!("scontrol requeue {job}: {e}")),
            }
        }
        st.phase = Some(Phase::Preempted);
        let requeued = attempt.requeued;
        *st.attempts.last_mut().expect("pushed") = attempt;
        state::save_state(dir, &run.name, &st)?;
        println!(
            "{}: stopped by SIG{name} at checkpoint {:?}{}",
            run.name,
            state::latest_checkpoint(&run_dir),
            if requeued { ", requeued" } else { "" }
        );
        return Ok(if requeued { 0 } else { 2 });
    }
    if status.success() {
        attempt.outcome = Some("done".into());
        st.phase = Some(Phase::Done);
        *st.attempts.last_mut().expect("pushed") = attempt;
        state::save_state(dir, &run.name, &st)?;
        println!("{}: done", run.name);
        return Ok(0);
    }
    let why = error_tail(&log)
        .unwrap_or_else(|| format!("haic train ended with {status}; see {}", log.display()));
    finish_failed(dir, &run.name, st, attempt, why)
}

fn finish_failed(
    dir: &Path,
    name: &str,
    mut st: RunState,
    mut attempt: Attempt,
    why: String,
) -> Result<i32> {
    attempt.ended_unix = Some(state::now_unix());
    attempt.outcome = Some("failed".into());
    st.phase = Some(Phase::Failed);
    st.error = Some(why.clone());
    if st
        .attempts
        .last()
        .is_some_and(|a| a.started_unix == attempt.started_unix && a.pid == attempt.pid)
    {
        *st.attempts.last_mut().expect("checked") = attempt;
    } else {
        st.attempts.push(attempt);
    }
    state::save_state(dir, name, &st)?;
    eprintln!("{name}: failed: {why}");
    Ok(1)
}
