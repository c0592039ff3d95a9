//! `--backend slurm`: one sbatch array script per stage, submitted with `sbatch --parsable`; a
//! stage's array task i depends on task i of the stage before (`--dependency=aftercorr:<id>`).

use super::plan::{RunSpec, SlurmOptions};
use super::state::{self, Phase, Submission, SweepRecord};
use anyhow::{bail, Context, Result};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// `'…'` for the shell.
pub fn sh_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

pub fn script_path(dir: &Path, stage: &str) -> PathBuf {
    dir.join("slurm").join(format!("{stage}.sbatch"))
}

/// The array script of one stage. The array (`--array`) and the dependency are given on the
/// `sbatch` command line, because a re-run submits only some of the indices.
pub fn script(dir: &Path, haic: &Path, stage: &str, runs: &[&RunSpec], o: &SlurmOptions) -> String {
    let sweep = dir
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "sweep".into());
    let mut s = String::from("#!/bin/bash\n");
    let mut opt = |l: String| {
        s.push_str("#SBATCH ");
        s.push_str(&l);
        s.push('\n');
    };
    opt(format!("--job-name=haic-{sweep}-{stage}"));
    opt(format!(
        "--output={}",
        dir.join("slurm")
            .join(format!("{stage}_%A_%a.out"))
            .display()
    ));
    opt("--open-mode=append".into());
    opt(format!("--time={}", o.time_minutes));
    opt(format!("--cpus-per-task={}", o.cpus_per_task));
    opt("--ntasks=1".into());
    // The warning signal goes to this script's process (B:), which `exec` makes `haic sweep exec`.
    opt(format!("--signal=B:USR1@{}", o.signal_seconds));
    opt("--requeue".into());
    if let Some(p) = &o.partition {
        opt(format!("--partition={p}"));
    }
    if let Some(a) = &o.account {
        opt(format!("--account={a}"));
    }
    if let Some(q) = &o.qos {
        opt(format!("--qos={q}"));
    }
    if let Some(m) = o.mem_mb {
        opt(format!("--mem={m}M"));
    }
    for e in &o.extra {
        opt(e.clone());
    }
    s.push_str(&format!(
        "# Written by `haic sweep`: the {stage} stage of {}; array task id = run index:\n",
        dir.display()
    ));
    for r in runs {
        s.push_str(&format!("#   {} {}\n", r.index, r.name));
    }
    s.push_str("set -eu\n");
    s.push_str(&format!(
        "exec {} sweep exec {} --stage {stage} --index \"$SLURM_ARRAY_TASK_ID\"\n",
        sh_quote(&haic.display().to_string()),
        sh_quote(&dir.display().to_string())
    ));
    s
}

/// `1,3,4` (Slurm's array list), with `%N` for a limit.
fn array_spec(idx: &[usize], max_running: Option<u32>) -> String {
    let l = idx
        .iter()
        .map(|i| i.to_string())
        .collect::<Vec<_>>()
        .join(",");
    match max_running {
        Some(n) => format!("{l}%{n}"),
        None => l,
    }
}

/// One queued or running array task.
#[derive(Debug, Clone)]
pub struct Queued {
    pub state: String,
    pub reason: String,
}

/// The queue's array tasks by (array job id, task id), from `squeue` (all of the user's jobs, so
/// that ids Slurm has forgotten are no error).
pub fn queue() -> Result<BTreeMap<(String, usize), Queued>> {
    let user = std::env::var("USER")
        .ok()
        .filter(|u| !u.is_empty())
        .unwrap_or_else(|| {
            Command::new("id")
                .arg("-un")
                .output()
                .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
                .unwrap_or_else(|_| "root".into())
        });
    let o = Command::new("squeue")
        .args(["-h", "-r", "-u", &user, "-o", "%F|%K|%T|%r"])
        .output()
        .context("running squeue (is Slurm installed and on PATH?)")?;
    if !o.status.success() {
        bail!("squeue: {}", String::from_utf8_lossy(&o.stderr).trim());
    }
    let mut m = BTreeMap::new();
    for l in String::from_utf8_lossy(&o.stdout).lines() {
        let f: Vec<&str> = l.trim().split('|').collect();
        if f.len() == 4 {
            if let Ok(k) = f[1].parse::<usize>() {
                m.insert(
                    (f[0].to_string(), k),
                    Queued {
                        state: f[2].to_string(),
                        reason: f[3].to_string(),
                    },
                );
            }
        }
    }
    Ok(m)
}

/// The newest submission of `run` (its stage and index), if any.
pub fn last_submission<'a>(rec: &'a SweepRecord, run: &RunSpec) -> Option<&'a Submission> {
    rec.submissions
        .iter()
        .rev()
        .find(|s| s.stage == run.stage && s.indices.contains(&run.index))
}

/// The run's queue entry, if its newest submission is still queued or running.
pub fn queued<'a>(
    rec: &SweepRecord,
    q: &'a BTreeMap<(String, usize), Queued>,
    run: &RunSpec,
) -> Option<(String, &'a Queued)> {
    let s = last_submission(rec, run)?;
    q.get(&(s.job_id.clone(), run.index))
        .map(|e| (s.job_id.clone(), e))
}

/// Submits what is missing or failed, stage by stage; writes `sweep.json` after each `sbatch`.
/// With `dry_run`, prints the scripts and the `sbatch` lines and changes nothing.
pub fn submit(
    dir: &Path,
    rec: &mut SweepRecord,
    stages: &[String],
    o: &SlurmOptions,
    dry_run: bool,
) -> Result<()> {
    let q = if dry_run {
        queue().unwrap_or_default()
    } else {
        queue()?
    };
    // The job each run's dependents wait on: its array job when it is queued or submitted now.
    let mut active: BTreeMap<String, String> = BTreeMap::new();
    let mut fake = 0u64;
    for stage in stages {
        let runs: Vec<RunSpec> = rec
            .runs
            .iter()
            .filter(|r| &r.stage == stage)
            .cloned()
            .collect();
        let mut groups: BTreeMap<Option<String>, Vec<usize>> = BTreeMap::new();
        for r in &runs {
            let st = state::load_state(dir, &r.name)?;
            if st.phase == Some(Phase::Done) {
                continue;
            }
            if let Some((job, e)) = queued(rec, &q, r) {
                if e.reason.contains("DependencyNeverSatisfied") {
                    // Its stage-1 run failed: cancel the stuck task, it is submitted again below.
                    let id = format!("{job}_{}", r.index);
                    if !dry_run {
                        let _ = Command::new("scancel").arg(&id).status();
                    }
                    println!(
                        "{}: job {id} waited on a failed run; cancelled, submitting again",
                        r.name
                    );
                } else {
                    println!(
                        "{}: {} as job {job}_{}, left as it is",
                        r.name,
                        e.state.to_lowercase(),
                        r.index
                    );
                    active.insert(r.name.clone(), job);
                    continue;
                }
            }
            let dep = match &r.after {
                None => None,
                Some(prev) => match active.get(prev) {
                    Some(job) => Some(format!("aftercorr:{job}")),
                    None if state::load_state(dir, prev)?.phase == Some(Phase::Done) => None,
                    None => bail!(
                        "{}: the run it starts from, {prev}, is neither done nor queued",
                        r.name
                    ),
                },
            };
            groups.entry(dep).or_default().push(r.index);
        }
        if groups.is_empty() {
            continue;
        }
        let path = script_path(dir, stage);
        let refs: Vec<&RunSpec> = runs.iter().collect();
        let text = script(dir, &rec.haic, stage, &refs, o);
        if dry_run {
            println!("--- {} ---\n{text}", path.display());
        } else {
            state::write_atomic(&path, text.as_bytes())?;
        }
        for (dep, idx) in groups {
            let mut args = vec![
                "--parsable".to_string(),
                format!("--array={}", array_spec(&idx, o.max_running)),
            ];
            if let Some(d) = &dep {
                args.push(format!("--dependency={d}"));
            }
            args.push(path.display().to_string());
            let job = if dry_run {
                fake += 1;
                println!("sbatch {}", args.join(" "));
                format!("<job {fake}>")
            } else {
                let out = Command::new("sbatch")
                    .args(&args)
                    .output()
                    .context("running sbatch (is Slurm installed and on PATH?)")?;
                if !out.status.success() {
                    bail!(
                        "sbatch {}: {}",
                        args.join(" "),
                        String::from_utf8_lossy(&out.stderr).trim()
                    );
                }
                let id = String::from_utf8_lossy(&out.stdout)
                    .trim()
                    .split(';')
                    .next()
                    .unwrap_or("")
                    .to_string();
                if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
                    bail!(
                        "sbatch {}: expected a job id on stdout, got {:?}",
                        args.join(" "),
                        String::from_utf8_lossy(&out.stdout)
                    );
                }
                rec.submissions.push(Submission {
                    stage: stage.clone(),
                    job_id: id.clone(),
                    indices: idx.clone(),
                    dependency: dep.clone(),
                    script: path.clone(),
                    submitted_unix: state::now_unix(),
                });
                state::save_record(dir, rec)?;
                println!(
                    "{stage}: submitted array job {id} (tasks {}){}",
                    array_spec(&idx, None),
                    dep.as_ref()
                        .map(|d| format!(", after {d}"))
                        .unwrap_or_default()
                );
                id
            };
            for r in runs.iter().filter(|r| idx.contains(&r.index)) {
                active.insert(r.name.clone(), job.clone());
            }
        }
    }
    Ok(())
}
