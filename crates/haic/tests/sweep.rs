//! `haic sweep`: plan checks, the Slurm scripts (dry run), the local backend with a failing run
//! and a re-run, and a real one-machine Slurm (scripts/setup-slurm.sh) with a preempted and
//! requeued run, a failed one and a re-run; `haic train` on SIGUSR1 and SIGTERM. Without a
//! running Slurm the Slurm test prints `skipped: <why>` and passes.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn haic() -> Command {
    Command::new(env!("CARGO_BIN_EXE_haic"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("haic_sweep_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// One-iteration runs of `default` with 4 envs: 2 seeds × (teacher, distill).
const GRID: &str = r#"
tasks = ["default"]
stages = ["teacher", "distill"]
seeds = [0, 1]

[train]
envs = 4
iterations = 1
mini_batches = 2
threads = 1
eval_every = 0
checkpoint_every = 1

[slurm]
cpus_per_task = 1
time_minutes = 10
signal_seconds = 60
"#;

fn write_plan(dir: &Path, body: &str) -> PathBuf {
    let p = dir.join("plan.toml");
    std::fs::write(&p, body).unwrap();
    p
}

/// `haic sweep status DIR --json`, by run name.
fn status(dir: &Path) -> std::collections::BTreeMap<String, Value> {
    let o = haic()
        .args(["sweep", "status"])
        .arg(dir)
        .arg("--json")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .map(|l| serde_json::from_str::<Value>(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .map(|v| (v["run"].as_str().unwrap().to_string(), v))
        .collect()
}

fn run_state(dir: &Path, name: &str) -> Value {
    serde_json::from_str(
        &std::fs::read_to_string(dir.join("state").join(format!("{name}.json"))).unwrap(),
    )
    .unwrap()
}

fn latest_checkpoint(run: &Path) -> Option<u64> {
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

fn log_iterations(run: &Path) -> Vec<u64> {
    let log = std::fs::read_to_string(run.join("log.csv"))
        .unwrap_or_else(|e| panic!("{}: {e}", run.display()));
    log.lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect()
}

const NAMES: [&str; 4] = [
    "default__teacher__haic__s0",
    "default__distill__haic__s0",
    "default__teacher__haic__s1",
    "default__distill__haic__s1",
];

/// `haic sweep PLAN --out OUT ARGS…`.
fn sweep(plan: &Path, out: &Path, args: &[&str]) -> Output {
    haic()
        .arg("sweep")
        .arg(plan)
        .arg("--out")
        .arg(out)
        .args(args)
        .output()
        .unwrap()
}

/// A sweep of [`GRID`] in a fresh folder whose seed-1 teacher cannot create its run folder (a
/// file is in the way): (folder, plan, sweep folder, the file).
fn grid_with_blocker(name: &str) -> (PathBuf, PathBuf, PathBuf, PathBuf) {
    let d = tmp(name);
    let plan = write_plan(&d, GRID);
    let out = d.join("sweep");
    std::fs::create_dir_all(out.join("runs")).unwrap();
    let blocker = out.join("runs").join(NAMES[2]);
    std::fs::write(&blocker, "not a folder").unwrap();
    (d, plan, out, blocker)
}

/// A sweep of the plan `body` (written in `d`) into `d/out` with `backend` fails naming the plan
/// file and every string of `want`, and creates no sweep folder.
fn assert_refused(d: &Path, out: &str, body: &str, backend: &str, want: &[&str]) {
    let plan = write_plan(d, body);
    let out = d.join(out);
    let o = sweep(&plan, &out, &["--backend", backend]);
    let t = text(&o);
    assert!(!o.status.success(), "{out:?} passed: {t}");
    assert!(
        t.contains(&plan.display().to_string()),
        "{out:?}: the file is not named: {t}"
    );
    for w in want {
        assert!(t.contains(w), "{out:?}: {w:?} missing from: {t}");
    }
    assert!(
        !out.exists(),
        "{out:?}: the sweep folder was created although the plan is wrong"
    );
}

#[test]
fn plan_errors_name_the_file_the_field_and_what_was_expected() {
    let d = tmp("plan_errors");
    let cases: [(&str, &[&str]); 8] = [
        (
            "tasks = [\"default\"]\nstages = [\"teacher\"]\nseed = [1]\n[train]\niterations = 1\n",
            &["unknown field `seed`", "seeds"],
        ),
        (
            "tasks = [\"default\"]\nstages = [\"teacher\", \"distil\"]\n[train]\niterations = 1\n",
            &["stages[1]", "\"distil\"", "teacher, distill, finetune"],
        ),
        (
            "tasks = [\"default\"]\nstages = [\"finetune\"]\n[train]\niterations = 1\n",
            &["stages", "finetune starts from a distill run"],
        ),
        (
            "tasks = [\"default\", \"no_such_task\"]\n[train]\niterations = 1\n",
            &["tasks[1]", "no_such_task", "box_1"],
        ),
        (
            "tasks = [\"default\"]\nvariants = [\"geo_pose\"]\n[train]\niterations = 1\n",
            &["variants[0]", "distill stage"],
        ),
        (
            "tasks = [\"default\"]\n[train]\niterations = 1\n[train.extra]\n",
            &["unknown field `extra`"],
        ),
        (
            "tasks = [\"default\"]\n[train]\niterations = 1\ngrip_ff = -2.0\n",
            &["train.grip_ff", "-2", "a force in N"],
        ),
        (
            "tasks = [\"default\"]\n[train]\niterations = 1\nstep_mask = \"often\"\n",
            &["train.step_mask", "often", "\"off\" or a step count"],
        ),
    ];
    for (i, (body, want)) in cases.iter().enumerate() {
        assert_refused(&d, &format!("out{i}"), body, "slurm", want);
    }
    // No iterations or minutes for a stage.
    let plan = write_plan(&d, "tasks = [\"default\"]\nstages = [\"teacher\", \"distill\"]\n[stage.teacher]\niterations = 1\n");
    let o = sweep(&plan, &d.join("x"), &["--dry-run"]);
    assert!(
        !o.status.success() && text(&o).contains("distill stage"),
        "{}",
        text(&o)
    );
    std::fs::remove_dir_all(&d).ok();
}

/// A one-iteration teacher of `default` (4 envs) into `out`, with or without the encoder.
fn train_teacher(out: &Path, encoder: &str) {
    let o = haic()
        .args([
            "train",
            "--task",
            "default",
            "--envs",
            "4",
            "--iterations",
            "1",
            "--mini-batches",
            "2",
            "--threads",
            "1",
        ])
        .args(["--eval-every", "0", "--priv-encoder", encoder, "--out"])
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
}

#[test]
fn a_plan_with_a_shared_teacher_starts_every_chain_from_it_and_refuses_a_teacher_it_cannot_use() {
    let d = tmp("shared_teacher");
    train_teacher(&d.join("teacher"), "on");
    train_teacher(&d.join("plain"), "off");
    let body = |teacher: &str, stages: &str| {
        format!(
            "tasks = [\"default\"]\nstages = {stages}\nvariants = [\"haic\", \"proprio\"]\nteacher = \"{teacher}\"\n\
             [train]\nenvs = 4\niterations = 1\nmini_batches = 2\nthreads = 1\neval_every = 0\ncheckpoint_every = 1\n"
        )
    };
    // Refused before anything is written: a teacher without the encoder, a chain that trains
    // its own teacher, a path that holds no checkpoint.
    let refused: [(String, &[&str]); 3] = [
        (
            body("plain", "[\"distill\"]"),
            &[
                "teacher = \"plain\"",
                "privileged encoder",
                "--priv-encoder on",
            ],
        ),
        (
            body("teacher", "[\"teacher\", \"distill\"]"),
            &["teacher = \"teacher\"", "must start with \"distill\""],
        ),
        (
            body("nowhere", "[\"distill\"]"),
            &["teacher = \"nowhere\"", "a teacher run folder"],
        ),
    ];
    for (i, (b, want)) in refused.iter().enumerate() {
        assert_refused(&d, &format!("refused{i}"), b, "local", want);
    }

    let plan = write_plan(&d, &body("teacher", "[\"distill\", \"finetune\"]"));
    let out = d.join("sweep");
    let o = sweep(&plan, &out, &["--backend", "local", "--parallel", "2"]);
    assert!(o.status.success(), "{}", text(&o));
    let s = status(&out);
    let teacher = std::fs::canonicalize(d.join("teacher")).unwrap();
    for v in ["haic", "proprio"] {
        let distill = format!("default__distill__{v}__s0");
        let finetune = format!("default__finetune__{v}__s0");
        assert_eq!(s[&distill]["state"], "done", "{s:?}");
        assert_eq!(s[&finetune]["state"], "done", "{s:?}");
        // Stage 1 continues the teacher's counter (1), stage 2 stage 1's.
        assert_eq!(
            latest_checkpoint(&out.join("runs").join(&distill)),
            Some(2),
            "{distill}"
        );
        assert_eq!(
            latest_checkpoint(&out.join("runs").join(&finetune)),
            Some(3),
            "{finetune}"
        );
        let cfg =
            std::fs::read_to_string(out.join("runs").join(&distill).join("config.toml")).unwrap();
        assert!(
            cfg.contains(&format!("teacher = {:?}", teacher.display().to_string())),
            "{distill} does not name the shared teacher:\n{cfg}"
        );
        let cfg =
            std::fs::read_to_string(out.join("runs").join(&finetune).join("config.toml")).unwrap();
        assert!(
            !cfg.contains("\nteacher = "),
            "{finetune} starts from its stage 1, not the teacher:\n{cfg}"
        );
    }
    // The teacher itself is only read.
    assert_eq!(latest_checkpoint(&d.join("teacher")), Some(1));
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_slurm_dry_run_prints_one_array_script_per_stage_and_the_dependency() {
    let d = tmp("dry_run");
    let plan = write_plan(&d, GRID);
    let out = d.join("sweep");
    let o = sweep(&plan, &out, &["--backend", "slurm", "--dry-run"]);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    for n in NAMES {
        assert!(t.contains(n), "{n} missing: {t}");
    }
    for want in [
        "#SBATCH --signal=B:USR1@60",
        "#SBATCH --requeue",
        "#SBATCH --cpus-per-task=1",
        "#SBATCH --time=10",
        "sweep exec",
        "--stage teacher --index \"$SLURM_ARRAY_TASK_ID\"",
        "--stage distill --index \"$SLURM_ARRAY_TASK_ID\"",
        "--dependency=aftercorr:<job 1>",
        "dry run: nothing written or submitted",
    ] {
        assert!(t.contains(want), "{want:?} missing: {t}");
    }
    let sb: Vec<&str> = t.lines().filter(|l| l.starts_with("sbatch ")).collect();
    assert_eq!(sb.len(), 2, "{t}");
    assert!(
        sb[0].contains("--array=0,1")
            && sb[0].ends_with("teacher.sbatch")
            && !sb[0].contains("dependency"),
        "{}",
        sb[0]
    );
    assert!(
        sb[1].contains("--array=0,1") && sb[1].ends_with("distill.sbatch"),
        "{}",
        sb[1]
    );
    assert!(
        !out.join("sweep.json").exists() && !out.join("slurm").exists(),
        "a dry run wrote into the sweep folder"
    );
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn the_local_backend_survives_a_failed_run_and_a_rerun_starts_only_what_is_missing() {
    let (d, plan, out, blocker) = grid_with_blocker("local");
    let t0 = Instant::now();
    let o = sweep(&plan, &out, &["--backend", "local", "--parallel", "2"]);
    eprintln!("first local sweep: {:.1} s", t0.elapsed().as_secs_f64());
    assert!(
        !o.status.success(),
        "a failed run must make the sweep's exit status non-zero: {}",
        text(&o)
    );
    let s = status(&out);
    assert_eq!(s[NAMES[0]]["state"], "done", "{s:?}");
    assert_eq!(s[NAMES[1]]["state"], "done", "{s:?}");
    assert_eq!(s[NAMES[2]]["state"], "failed", "{s:?}");
    assert!(
        s[NAMES[2]]["detail"].as_str().unwrap().contains(NAMES[2]),
        "the error names the path: {s:?}"
    );
    assert_eq!(s[NAMES[3]]["state"], "pending", "{s:?}");
    assert_eq!(s[NAMES[0]]["iteration"], 1, "{s:?}");
    assert_eq!(
        s[NAMES[1]]["iteration"], 2,
        "distill continues the teacher's counter: {s:?}"
    );
    assert_eq!(s[NAMES[1]]["env_steps"], 2 * 4 * 32, "{s:?}");
    let human = haic().args(["sweep", "status"]).arg(&out).output().unwrap();
    assert!(
        text(&human).contains("4 runs: 2 done, 0 running, 1 pending, 1 failed"),
        "{}",
        text(&human)
    );

    // Clear the way and run the same sweep again: only seed 1 trains.
    std::fs::remove_file(&blocker).unwrap();
    let o = sweep(&plan, &out, &["--backend", "local", "--parallel", "2"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("2 of 4 runs to do"), "{}", text(&o));
    let s = status(&out);
    for n in NAMES {
        assert_eq!(s[n]["state"], "done", "{n}: {s:?}");
        let run = out.join("runs").join(n);
        let want = if n.contains("distill") { 2 } else { 1 };
        assert_eq!(latest_checkpoint(&run), Some(want), "{n}");
        assert_eq!(
            log_iterations(&run),
            if want == 2 { vec![2] } else { vec![1] },
            "{n}: log.csv"
        );
    }
    assert_eq!(
        run_state(&out, NAMES[0])["attempts"]
            .as_array()
            .unwrap()
            .len(),
        1,
        "a done run ran again"
    );
    assert_eq!(
        run_state(&out, NAMES[2])["attempts"]
            .as_array()
            .unwrap()
            .len(),
        2
    );
    // A third time there is nothing to do.
    let o = sweep(&plan, &out, &["--backend", "local"]);
    assert!(
        o.status.success() && text(&o).contains("0 of 4 runs to do"),
        "{}",
        text(&o)
    );
    // A changed plan for the same runs is refused.
    let changed = write_plan(&d, &GRID.replace("envs = 4", "envs = 8"));
    let o = sweep(&changed, &out, &[]);
    assert!(
        !o.status.success() && text(&o).contains("other settings"),
        "{}",
        text(&o)
    );
    std::fs::remove_dir_all(&d).ok();
}

/// Why the Slurm test cannot run here, if it cannot.
fn slurm_missing() -> Option<String> {
    for tool in ["sbatch", "squeue", "scontrol", "scancel", "sinfo"] {
        let found = std::env::var_os("PATH")
            .is_some_and(|p| std::env::split_paths(&p).any(|d| d.join(tool).is_file()));
        if !found {
            return Some(format!("`{tool}` is not installed (bash scripts/setup-slurm.sh installs and starts a one-machine Slurm)"));
        }
    }
    match Command::new("timeout")
        .args(["10", "sinfo", "-h", "-o", "%t"])
        .output()
    {
        Ok(o) if o.status.success() => {
            let s = String::from_utf8_lossy(&o.stdout);
            if s.lines()
                .any(|l| l.starts_with("idle") || l.starts_with("mix") || l.starts_with("alloc"))
            {
                None
            } else {
                Some(format!(
                    "no Slurm node is up (sinfo: {:?}; bash scripts/setup-slurm.sh starts one)",
                    s.trim()
                ))
            }
        }
        Ok(o) => Some(format!(
            "slurmctld does not answer (sinfo: {}; bash scripts/setup-slurm.sh starts it)",
            String::from_utf8_lossy(&o.stderr).trim()
        )),
        Err(e) => Some(format!("sinfo: {e}")),
    }
}

fn wait_for<T>(what: &str, limit: Duration, mut f: impl FnMut() -> Option<T>) -> T {
    let t0 = Instant::now();
    loop {
        if let Some(v) = f() {
            return v;
        }
        assert!(
            t0.elapsed() < limit,
            "timed out after {} s waiting for {what}",
            limit.as_secs()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn a_slurm_sweep_survives_a_failed_run_requeues_a_preempted_one_and_a_rerun_submits_only_the_rest()
{
    if let Some(why) = slurm_missing() {
        println!("skipped: {why}");
        return;
    }
    // Seed 1's teacher fails, and Slurm cancels the distill task after it (its dependency can
    // never be met).
    let (d, plan, out, blocker) = grid_with_blocker("slurm");
    let t0 = Instant::now();
    let o = sweep(&plan, &out, &["--backend", "slurm"]);
    assert!(o.status.success(), "{}", text(&o));
    let rec: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    let subs = rec["submissions"].as_array().unwrap().clone();
    assert_eq!(subs.len(), 2, "{rec}");
    let jobs: Vec<String> = subs
        .iter()
        .map(|s| s["job_id"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(
        subs[1]["dependency"],
        format!("aftercorr:{}", jobs[0]),
        "{rec}"
    );
    let cleanup = |jobs: &[String]| {
        let _ = Command::new("scancel").args(jobs).status();
    };

    // Preempt seed 0's teacher while it trains: Slurm's warning signal to the batch script.
    let victim = NAMES[0];
    let job = wait_for("the teacher run to start", Duration::from_secs(120), || {
        let p = out.join("state").join(format!("{victim}.json"));
        let v: Value = serde_json::from_str(&std::fs::read_to_string(p).ok()?).ok()?;
        (v["phase"] == "running")
            .then(|| v["attempts"][0]["slurm_job"].as_str().map(str::to_string))
            .flatten()
    });
    let st = Command::new("scancel")
        .args(["--signal=USR1", "--batch", &job])
        .status()
        .unwrap();
    assert!(st.success(), "scancel --signal=USR1 --batch {job}");

    // Seed 0's chain finishes, the requeued run included; seed 1's teacher fails.
    let until = |want: &dyn Fn(&std::collections::BTreeMap<String, Value>) -> bool,
                 jobs: &[String]| {
        let t1 = Instant::now();
        loop {
            let s = status(&out);
            if want(&s) {
                return s;
            }
            if let Some((n, v)) = s
                .iter()
                .find(|(n, v)| v["state"] == "failed" && n.as_str() != NAMES[2])
            {
                cleanup(jobs);
                panic!("{n} failed: {v}");
            }
            if t1.elapsed() > Duration::from_secs(300) {
                cleanup(jobs);
                panic!("not there after 300 s: {s:?}");
            }
            std::thread::sleep(Duration::from_millis(500));
        }
    };
    let s = until(
        &|s| {
            s[NAMES[0]]["state"] == "done"
                && s[NAMES[1]]["state"] == "done"
                && s[NAMES[2]]["state"] == "failed"
                && s[NAMES[3]]["detail"]
                    .as_str()
                    .unwrap_or("")
                    .contains("no longer queued")
        },
        &jobs,
    );
    eprintln!(
        "slurm sweep with one requeue and one failure: {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    assert!(
        s[NAMES[2]]["detail"].as_str().unwrap().contains(NAMES[2]),
        "the error names the path: {s:?}"
    );
    assert_eq!(s[NAMES[3]]["state"], "pending", "{s:?}");

    // Clear the way; the same sweep again submits seed 1's two runs only, the second after the first.
    std::fs::remove_file(&blocker).unwrap();
    let o = sweep(&plan, &out, &["--backend", "slurm"]);
    assert!(o.status.success(), "{}", text(&o));
    let rec: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    let subs = rec["submissions"].as_array().unwrap().clone();
    assert_eq!(subs.len(), 4, "{rec}");
    assert_eq!(subs[2]["indices"], serde_json::json!([1]), "{rec}");
    assert_eq!(subs[3]["indices"], serde_json::json!([1]), "{rec}");
    assert_eq!(
        subs[3]["dependency"],
        format!("aftercorr:{}", subs[2]["job_id"].as_str().unwrap()),
        "{rec}"
    );
    let jobs: Vec<String> = subs
        .iter()
        .map(|s| s["job_id"].as_str().unwrap().to_string())
        .collect();
    until(&|s| NAMES.iter().all(|n| s[*n]["state"] == "done"), &jobs);
    eprintln!(
        "slurm sweep, re-run included: {:.1} s",
        t0.elapsed().as_secs_f64()
    );

    let v = run_state(&out, victim);
    let a = v["attempts"].as_array().unwrap();
    assert_eq!(a.len(), 2, "{v}");
    assert_eq!(a[0]["outcome"], "preempted", "{v}");
    assert_eq!(a[0]["signal"], "USR1", "{v}");
    assert_eq!(a[0]["requeued"], true, "{v}");
    assert_eq!(
        a[0]["slurm_job"], a[1]["slurm_job"],
        "the same job, requeued: {v}"
    );
    assert_eq!(a[1]["restart_count"], 1, "{v}");
    let saved = a[0]["iteration"]
        .as_u64()
        .expect("the preempted attempt left a checkpoint");
    assert_eq!(
        a[1]["resumed_from"], saved,
        "the requeued run resumed from the preempted one's checkpoint: {v}"
    );
    assert_eq!(a[1]["outcome"], "done", "{v}");
    let log = std::fs::read_to_string(out.join("logs").join(format!("{victim}.log"))).unwrap();
    assert!(
        log.contains("--resume"),
        "the second attempt resumed: {log}"
    );

    for n in NAMES {
        let run = out.join("runs").join(n);
        let want = if n.contains("distill") { 2 } else { 1 };
        assert_eq!(latest_checkpoint(&run), Some(want), "{n}");
        assert_eq!(
            log_iterations(&run),
            if want == 2 { vec![2] } else { vec![1] },
            "{n}: log.csv"
        );
        if n != victim {
            let want = if n == NAMES[2] { 2 } else { 1 };
            assert_eq!(
                run_state(&out, n)["attempts"].as_array().unwrap().len(),
                want,
                "{n}"
            );
        }
    }
    // The same sweep again submits nothing.
    let o = sweep(&plan, &out, &["--backend", "slurm"]);
    assert!(o.status.success(), "{}", text(&o));
    let rec: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(
        rec["submissions"].as_array().unwrap().len(),
        4,
        "a finished sweep submitted again: {}",
        text(&o)
    );
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn haic_train_checkpoints_and_exits_cleanly_on_sigusr1_and_sigterm() {
    for sig in ["USR1", "TERM"] {
        let out = tmp(&format!("signal_{sig}"));
        let mut child = haic()
            .args([
                "train",
                "--task",
                "default",
                "--envs",
                "4",
                "--threads",
                "1",
                "--mini-batches",
                "2",
                "--eval-every",
                "0",
                "--checkpoint-every",
                "1000",
                "--iterations",
                "100000",
                "--out",
            ])
            .arg(&out)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        // Wait for two logged iterations (no checkpoint yet: every 1000), then the signal.
        wait_for(
            "two iterations in log.csv",
            Duration::from_secs(120),
            || {
                assert!(
                    child.try_wait().unwrap().is_none(),
                    "training ended before the signal"
                );
                (std::fs::read_to_string(out.join("log.csv"))
                    .ok()?
                    .lines()
                    .count()
                    > 2)
                .then_some(())
            },
        );
        assert!(Command::new("kill")
            .arg(format!("-{sig}"))
            .arg(child.id().to_string())
            .status()
            .unwrap()
            .success());
        let st = child.wait().unwrap();
        assert!(st.success(), "SIG{sig}: haic train ended with {st}");
        let its = log_iterations(&out);
        assert!(its.len() >= 2, "{its:?}");
        assert_eq!(
            latest_checkpoint(&out),
            its.last().copied(),
            "SIG{sig}: a checkpoint of the last iteration"
        );
        std::fs::remove_dir_all(&out).ok();
    }
}
