//! `haic checkpoint compact`: the form a trained policy ships in. Evaluated, it gives the
//! original's results bit for bit; resumed, it continues only when asked for fresh episodes and
//! a fresh optimizer; it never writes over checkpoints.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn haic() -> Command {
    Command::new(env!("CARGO_BIN_EXE_haic"))
}

fn run_ok(c: &mut Command) -> Output {
    let out = c.output().expect("haic runs");
    assert!(
        out.status.success(),
        "{:?} failed:\n{}\n{}",
        c,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("haic_compact_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Every field of an evaluation JSON but the checkpoint's path.
fn eval_json(ckpt: &Path) -> serde_json::Value {
    let out =
        run_ok(
            haic()
                .args(["eval", "--checkpoint"])
                .arg(ckpt)
                .args(["--episodes", "2", "--json"]),
        );
    let mut v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    v.as_object_mut().unwrap().remove("checkpoint");
    v
}

#[test]
fn a_compact_checkpoint_evaluates_as_the_original_and_resumes_only_when_asked() {
    let dir = temp_dir("run");
    let run = dir.join("teacher");
    train_tiny(&["--task", "default", "--iterations", "2"], &run);
    let shipped = dir.join("shipped");
    let out = run_ok(
        haic()
            .args(["checkpoint", "compact", "--checkpoint"])
            .arg(&run)
            .arg("--out")
            .arg(&shipped),
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("adam.m, adam.v, adam.step (Adam moments)")
            && text.contains("resume.state")
            && text.contains("log.csv")
            && text.contains("config.toml"),
        "{text}"
    );
    let bin = shipped.join("checkpoints/ckpt_000002.bin");
    let (before, after) = (
        std::fs::metadata(run.join("checkpoints/ckpt_000002.bin"))
            .unwrap()
            .len(),
        std::fs::metadata(&bin).unwrap().len(),
    );
    // The moments are two f32 per parameter against the networks' one (and the critic).
    assert!(
        (after as f64) < 0.45 * before as f64,
        "{after} of {before} bytes"
    );
    assert!(shipped.join("checkpoints/ckpt_000002.json").is_file());
    assert!(shipped.join("log.csv").is_file() && shipped.join("config.toml").is_file());

    // The same evaluation, bit for bit (every metric, every episode).
    assert_eq!(eval_json(&shipped), eval_json(&run));

    // Never over checkpoints.
    let again = haic()
        .args(["checkpoint", "compact", "--checkpoint"])
        .arg(&run)
        .arg("--out")
        .arg(&shipped)
        .output()
        .unwrap();
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("already holds checkpoints"));
    assert_eq!(std::fs::metadata(&bin).unwrap().len(), after);

    // A resume must ask for fresh episodes and a fresh optimizer by name.
    let refused = haic()
        .args(["train", "--resume"])
        .arg(&shipped)
        .args(["--iterations", "3"])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&refused.stderr);
    assert!(
        !refused.status.success()
            && e.contains("compact checkpoint")
            && e.contains("--override env_state=fresh"),
        "{e}"
    );
    let resumed = run_ok(haic().args(["train", "--resume"]).arg(&shipped).args([
        "--iterations",
        "3",
        "--override",
        "env_state=fresh",
    ]));
    let e = String::from_utf8_lossy(&resumed.stderr);
    assert!(e.contains("fresh Adam moments"), "{e}");
    assert!(shipped.join("checkpoints/ckpt_000003.bin").is_file());

    // An earlier checkpoint takes the log up to its own iteration, and curves drawn from it.
    let early = dir.join("early");
    run_ok(
        haic()
            .args(["checkpoint", "compact", "--checkpoint"])
            .arg(run.join("checkpoints/ckpt_000001.bin"))
            .arg("--out")
            .arg(&early),
    );
    let log = std::fs::read_to_string(early.join("log.csv")).unwrap();
    let whole = std::fs::read_to_string(run.join("log.csv")).unwrap();
    assert_eq!(log.lines().count(), 2, "{log}");
    assert_eq!(log.lines().nth(1), whole.lines().nth(1));
    assert!(early.join("curves.png").is_file());

    // A checkpoint file outside a run folder compacts with a note that the run's files are
    // missing, and the ship script refuses it before evaluating, naming what it expects.
    let loose = dir.join("loose");
    std::fs::create_dir_all(&loose).unwrap();
    for ext in ["bin", "json"] {
        std::fs::copy(
            run.join(format!("checkpoints/ckpt_000001.{ext}")),
            loose.join(format!("ckpt_000001.{ext}")),
        )
        .unwrap();
    }
    let out = run_ok(
        haic()
            .args(["checkpoint", "compact", "--checkpoint"])
            .arg(loose.join("ckpt_000001.bin"))
            .arg("--out")
            .arg(dir.join("loose_compact")),
    );
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("is not in a run folder") && e.contains("config.toml"),
        "{e}"
    );
    assert!(!dir.join("loose_compact/config.toml").exists());
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let ship = Command::new("bash")
        .arg(root.join("scripts/ship-model.sh"))
        .args(["teacher", "default"])
        .arg(loose.join("ckpt_000001.bin"))
        .env("HAIC", env!("CARGO_BIN_EXE_haic"))
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&ship.stderr);
    assert_eq!(ship.status.code(), Some(2), "{e}");
    assert!(
        e.contains("expected a run folder") && e.contains("RUN/config.toml"),
        "{e}"
    );
    assert!(
        ship.stdout.is_empty(),
        "refused before evaluating: {}",
        String::from_utf8_lossy(&ship.stdout)
    );

    // `haic export` into an existing folder writes the default names inside it.
    let exported = dir.join("export");
    std::fs::create_dir_all(&exported).unwrap();
    run_ok(
        haic()
            .args(["export", "--checkpoint"])
            .arg(&bin)
            .arg("--out")
            .arg(&exported),
    );
    assert!(exported.join("policy.onnx").is_file() && exported.join("policy.json").is_file());
    std::fs::remove_dir_all(&dir).ok();
}

/// `haic train` with the tiny settings every run of this file uses, no periodic evaluation.
fn train_tiny(args: &[&str], out: &Path) {
    train_tiny_eval(args, "0", out);
}

/// [`train_tiny`] with a periodic evaluation every `eval_every` iterations (`0`: none).
fn train_tiny_eval(args: &[&str], eval_every: &str, out: &Path) {
    run_ok(
        haic()
            .arg("train")
            .args(args)
            .args(["--envs", "4", "--threads", "1", "--mini-batches", "1"])
            .args(["--eval-every", eval_every, "--checkpoint-every", "1"])
            .args(["--seed", "5", "--out"])
            .arg(out),
    );
}

#[test]
fn a_policy_only_student_evaluates_and_exports_as_the_original_and_refuses_training() {
    let dir = temp_dir("policy_only");
    let (teacher, s1, s2) = (dir.join("teacher"), dir.join("s1"), dir.join("s2"));
    train_tiny(
        &[
            "--task",
            "default",
            "--priv-encoder",
            "on",
            "--iterations",
            "1",
        ],
        &teacher,
    );
    let t = teacher.to_str().unwrap().to_string();
    train_tiny(
        &[
            "--task",
            "default",
            "--stage",
            "distill",
            "--teacher",
            &t,
            "--iterations",
            "2",
        ],
        &s1,
    );
    let from = s1.to_str().unwrap().to_string();
    train_tiny(
        &["--stage", "finetune", "--from", &from, "--iterations", "3"],
        &s2,
    );

    // Only a stage-2 checkpoint has a policy-only form.
    let refused = haic()
        .args(["checkpoint", "compact", "--policy-only", "--checkpoint"])
        .arg(&teacher)
        .arg("--out")
        .arg(dir.join("no"))
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&refused.stderr);
    assert!(
        !refused.status.success() && e.contains("stage-2") && e.contains("teacher checkpoint"),
        "{e}"
    );

    let (resumable, shipped) = (dir.join("resumable"), dir.join("shipped"));
    run_ok(
        haic()
            .args(["checkpoint", "compact", "--checkpoint"])
            .arg(&s2)
            .arg("--out")
            .arg(&resumable),
    );
    let out = run_ok(
        haic()
            .args(["checkpoint", "compact", "--policy-only", "--checkpoint"])
            .arg(&s2)
            .arg("--out")
            .arg(&shipped),
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("teacher.*") && text.contains("ac.critic.*") && text.contains("wm.object.*"),
        "{text}"
    );
    let size = |run: &Path| {
        std::fs::metadata(run.join("checkpoints/ckpt_000003.bin"))
            .unwrap()
            .len() as f64
    };
    // The teacher, the critic and the online world model are more than half of the compact form.
    assert!(
        size(&shipped) < 0.5 * size(&resumable),
        "{} of {} bytes",
        size(&shipped),
        size(&resumable)
    );

    // The student acts as it did: the same evaluation, and the same exported files, byte for byte.
    assert_eq!(eval_json(&shipped), eval_json(&s2));
    for (run, name) in [(&s2, "a"), (&shipped, "b")] {
        std::fs::create_dir_all(dir.join(name)).unwrap();
        run_ok(
            haic()
                .args(["export", "--checkpoint"])
                .arg(run)
                .arg("--out")
                .arg(dir.join(name)),
        );
    }
    for ext in ["onnx", "haic", "json"] {
        let read =
            |name: &str| std::fs::read(dir.join(name).join(format!("policy.{ext}"))).unwrap();
        assert!(read("a") == read("b"), "the exported .{ext} differs");
    }

    // What it left out is asked for by name, not met with a missing tensor.
    let teacher_eval = haic()
        .args([
            "eval",
            "--actor",
            "teacher",
            "--episodes",
            "1",
            "--checkpoint",
        ])
        .arg(&shipped)
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&teacher_eval.stderr);
    assert!(
        !teacher_eval.status.success() && e.contains("policy-only"),
        "{e}"
    );
    let resume = haic()
        .args(["train", "--resume"])
        .arg(&shipped)
        .args(["--iterations", "4", "--override", "env_state=fresh"])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&resume.stderr);
    assert!(
        !resume.status.success() && e.contains("policy-only") && e.contains("a resume"),
        "{e}"
    );
    assert!(!shipped.join("checkpoints/ckpt_000004.bin").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_saved_resume_point_keeps_the_best_and_continues_in_another_folder() {
    let dir = temp_dir("resume_point");
    let run = dir.join("teacher");
    train_tiny_eval(
        &[
            "--task",
            "default",
            "--iterations",
            "2",
            "--eval-episodes",
            "1",
        ],
        "1",
        &run,
    );
    assert!(run.join("best/record.json").is_file());
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let save = |args: &[&Path]| {
        Command::new("bash")
            .arg(root.join("scripts/save-resume.sh"))
            .args(args)
            .env("HAIC", env!("CARGO_BIN_EXE_haic"))
            .env("RESUME_ROOT", dir.join("resume"))
            .output()
            .unwrap()
    };
    let out = save(&[&run]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && text.contains("continue: cp -r"),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let saved = dir.join("resume/teacher");
    assert!(saved.join("checkpoints/ckpt_000002.bin").is_file());
    assert!(saved.join("config.toml").is_file() && saved.join("log.csv").is_file());
    let best: Vec<_> = std::fs::read_dir(saved.join("best"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert!(best.iter().any(|f| f == "record.json"), "{best:?}");
    assert!(best.iter().any(|f| f.ends_with(".bin")), "{best:?}");
    // Compact: smaller than the run's newest checkpoint (no Adam moments).
    let len = |p: PathBuf| std::fs::metadata(p).unwrap().len();
    assert!(
        len(saved.join("checkpoints/ckpt_000002.bin"))
            < len(run.join("checkpoints/ckpt_000002.bin"))
    );

    // Continued in a copy, with fresh episodes and moments, it keeps the saved best record.
    let copy = dir.join("continued");
    let cp = Command::new("cp")
        .arg("-r")
        .arg(&saved)
        .arg(&copy)
        .status()
        .unwrap();
    assert!(cp.success());
    let record = std::fs::read_to_string(copy.join("best/record.json")).unwrap();
    run_ok(haic().args(["train", "--resume"]).arg(&copy).args([
        "--iterations",
        "3",
        "--override",
        "env_state=fresh",
    ]));
    assert!(copy.join("checkpoints/ckpt_000003.bin").is_file());
    let log = std::fs::read_to_string(copy.join("log.csv")).unwrap();
    assert_eq!(log.lines().count(), 4, "{log}");
    let iteration = |text: &str| {
        let v: serde_json::Value = serde_json::from_str(text).unwrap();
        v["iteration"].as_u64().unwrap()
    };
    let after = std::fs::read_to_string(copy.join("best/record.json")).unwrap();
    let (was, now) = (iteration(&record), iteration(&after));
    assert!(now == was || now == 3, "best was {was}, now {now}: {after}");
    assert!(copy.join(format!("best/ckpt_{now:06}.bin")).is_file());

    // Not a run folder: refused, naming what it expects, and nothing written.
    let out = save(&[&dir.join("resume")]);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.code() == Some(2) && e.contains("expected a run folder"),
        "{e}"
    );
    assert!(!dir.join("resume/resume").exists());
    std::fs::remove_dir_all(&dir).ok();
}
