//! `haic train` killed with SIGKILL and resumed: it continues exactly, as the run never killed.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

fn haic() -> Command {
    Command::new(env!("CARGO_BIN_EXE_haic"))
}

fn latest_checkpoint(dir: &Path) -> Option<u64> {
    std::fs::read_dir(dir.join("checkpoints"))
        .ok()?
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let n = e.file_name().to_string_lossy().to_string();
            n.strip_prefix("ckpt_")?.strip_suffix(".bin")?.parse().ok()
        })
        .max()
}

/// `log.csv` without its timing columns, one `Vec` of fields per row.
fn untimed_rows(dir: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines
        .map(|l| {
            l.split(',')
                .zip(&head)
                .filter(|(_, h)| !haic_learn::runners::TIMING_COLUMNS.contains(h))
                .map(|(f, _)| f.to_string())
                .collect()
        })
        .collect()
}

/// Killed with SIGKILL and resumed with nothing but `--resume` and the budget, a run gives the
/// log of the same run never killed, every non-timing column of every row (its 8 envs, its
/// checkpoint and evaluation cadences kept, on the machine's threads where it trained on one);
/// a flag that disagrees with the run is refused naming the run's value and writes nothing; an
/// explicit `--override` is taken and recorded with its iteration.
#[test]
fn a_killed_run_resumes_to_the_log_of_the_run_never_killed() {
    let tmp =
        |n: &str| std::env::temp_dir().join(format!("haic_kill_resume_{n}_{}", std::process::id()));
    let (out, whole) = (tmp("cut"), tmp("whole"));
    for d in [&out, &whole] {
        let _ = std::fs::remove_dir_all(d);
    }
    let n = 40;
    let args = [
        "train",
        "--task",
        "default",
        "--envs",
        "8",
        "--threads",
        "1",
        "--checkpoint-every",
        "4",
        "--eval-every",
        "3",
        "--mini-batches",
        "2",
        "--seed",
        "3",
        "--iterations",
    ];
    let mut child = haic()
        .args(args)
        .arg(n.to_string())
        .arg("--out")
        .arg(&out)
        .spawn()
        .expect("haic runs");
    // Wait for the second checkpoint, then kill without warning.
    let t0 = Instant::now();
    while latest_checkpoint(&out).unwrap_or(0) < 8 {
        assert!(
            t0.elapsed() < Duration::from_secs(300),
            "no checkpoint after 300 s"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "training ended before it was killed"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    let k = latest_checkpoint(&out).unwrap();
    assert!((8..n).contains(&k), "killed at checkpoint {k}");
    let st = haic()
        .args(args)
        .arg(n.to_string())
        .arg("--out")
        .arg(&whole)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    // The summary names `best/` with its confirmed figures (4 periodic + 12 episodes).
    let said = String::from_utf8_lossy(&st.stdout);
    let best = said
        .lines()
        .find(|l| l.starts_with("best "))
        .unwrap_or_else(|| panic!("no best line in {said}"));
    assert!(
        best.contains(&whole.join("best").display().to_string())
            && best.contains("16 frame-0 episodes"),
        "{best}"
    );
    // and what its confirmations cost: a fresh run confirms at least its first periodic result.
    let confirm = said
        .lines()
        .find(|l| l.starts_with("confirmations "))
        .unwrap_or_else(|| panic!("no confirmations line in {said}"));
    assert!(
        confirm.contains("candidates for best/") && confirm.contains("% of the wall time"),
        "{confirm}"
    );

    // A flag that disagrees is refused, naming the run's value; nothing is written.
    let log_before = std::fs::read_to_string(out.join("log.csv")).unwrap();
    let bad = haic()
        .args(["train", "--resume"])
        .arg(&out)
        .args(["--iterations", "44", "--envs", "64"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        !bad.status.success()
            && err.contains("--envs 64")
            && err.contains("envs = 8")
            && err.contains("--override envs=64"),
        "{err}"
    );
    let bad = haic()
        .args(["train", "--resume"])
        .arg(&out)
        .args(["--iterations", "44", "--seed", "4"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        !bad.status.success()
            && err.contains("seed = 3")
            && err.contains("fixed for the run's life"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("log.csv")).unwrap(),
        log_before
    );
    assert_eq!(latest_checkpoint(&out), Some(k));

    // Only the budget (the threads left at the machine's): the log of the run never killed.
    let st = haic()
        .args(["train", "--resume"])
        .arg(&out)
        .args(["--iterations", &n.to_string()])
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let (a, b) = (untimed_rows(&whole), untimed_rows(&out));
    assert_eq!(a.len(), n as usize);
    assert_eq!(
        b.len(),
        n as usize,
        "one row per iteration, no gaps or repeats"
    );
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        assert_eq!(
            x,
            y,
            "row {} differs from the run never killed (resumed at {k})",
            i + 1
        );
    }
    assert_eq!(latest_checkpoint(&out), Some(n));
    assert!(out.join("curves.png").exists());
    // A flag that repeats the run's value is fine.
    let st = haic()
        .args(["train", "--resume"])
        .arg(&out)
        .args(["--iterations", "41", "--envs", "8", "--seed", "3"])
        .status()
        .unwrap();
    assert!(st.success());

    // An explicit override: taken from the next iteration, recorded in config.toml.
    let st = haic()
        .args(["train", "--resume"])
        .arg(&out)
        .args(["--iterations", "42", "--override", "envs=16"])
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    assert!(String::from_utf8_lossy(&st.stderr).contains("override envs 8 -> 16 from iteration 42"));
    let rows = untimed_rows(&out);
    let steps: Vec<u64> = rows[40..].iter().map(|r| r[1].parse().unwrap()).collect();
    assert_eq!(
        steps[1] - steps[0],
        16 * 32,
        "iteration 42 ran 16 envs × 32 steps"
    );
    let conf: toml::Table = std::fs::read_to_string(out.join("config.toml"))
        .unwrap()
        .parse()
        .unwrap();
    let resumes = conf["settings"]["resumes"].as_array().unwrap();
    let last = resumes.last().unwrap();
    assert_eq!(last["at_iteration"].as_integer(), Some(41));
    assert_eq!(
        last["exact"].as_bool(),
        Some(false),
        "a new env count starts fresh episodes"
    );
    let o = &last["overrides"].as_array().unwrap()[0];
    assert_eq!(
        (o["key"].as_str(), o["from"].as_str(), o["to"].as_str()),
        (Some("envs"), Some("8"), Some("16"))
    );
    assert_eq!(conf["settings"]["num_envs"].as_integer(), Some(16));
    for d in [out, whole] {
        std::fs::remove_dir_all(d).ok();
    }
}

#[test]
fn a_policy_only_actor_trains_evaluates_and_exports_a_runtime_artifact() {
    let out = std::env::temp_dir().join(format!("haic_deployable_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let st = haic()
        .args([
            "train",
            "--task",
            "default",
            "--envs",
            "4",
            "--threads",
            "1",
            "--iterations",
            "2",
            "--mini-batches",
            "2",
            "--actor-obs",
            "policy",
            "--out",
        ])
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success());
    let ev = haic()
        .args(["eval", "--episodes", "1", "--json", "--checkpoint"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        ev.status.success(),
        "{}",
        String::from_utf8_lossy(&ev.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&ev.stdout).unwrap();
    assert!(v["metrics"]["E_g_mpbpe"]["mean"].is_number(), "{v}");
    // The table protocol by default; `nominal` is the mid-range diagnostic, named as such.
    assert_eq!(v["physics"], "randomized", "{v}");
    assert!(v["endings"].is_object(), "{v}");
    let ev = haic()
        .args([
            "eval",
            "--episodes",
            "1",
            "--json",
            "--physics",
            "nominal",
            "--checkpoint",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&ev.stdout).unwrap();
    assert_eq!(v["physics"], "nominal", "{v}");
    assert!(
        v["physics_detail"]
            .as_str()
            .unwrap()
            .contains("middle of its training range"),
        "{v}"
    );
    let bad = haic()
        .args([
            "eval",
            "--episodes",
            "1",
            "--physics",
            "noisy",
            "--checkpoint",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!bad.status.success() && String::from_utf8_lossy(&bad.stderr).contains("nominal"));
    let onnx = out.join("export/policy.onnx");
    let st = haic()
        .args(["export", "--checkpoint"])
        .arg(&out)
        .arg("--out")
        .arg(&onnx)
        .status()
        .unwrap();
    assert!(st.success());
    let a = haic_deploy::PolicyArtifact::load(out.join("export/policy.haic")).unwrap();
    assert_eq!(
        a.policy_dim(),
        haic_env::TaskSpec::builtin("default", &haic_env::spec::default_data_root())
            .unwrap()
            .layout
            .policy
            .dim()
    );
    assert!(onnx.is_file());
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn trivial_baselines_evaluate_like_a_checkpoint() {
    // Under the nominal diagnostic (mid-range parameters, 80 ms of delay) the reference-target
    // policy tracks the clip until it lifts the box, which it does not hold: the object-position
    // rule ends it `min_steps` (25) steps later, 249 steps (the default task has no contact-lost
    // rule, default.toml). Standing still drifts off the reference sooner (measured: 136 steps,
    // a body-position ending).
    let run = |b: &str| -> serde_json::Value {
        let o = haic()
            .args([
                "eval",
                "--baseline",
                b,
                "--task",
                "default",
                "--episodes",
                "1",
                "--json",
                "--physics",
                "nominal",
            ])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let (zero, reference) = (run("zero"), run("reference"));
    assert_eq!(zero["checkpoint"], "baseline:zero");
    assert!(
        reference["mean_episode_length"].as_f64().unwrap() > 200.0,
        "{reference}"
    );
    assert_eq!(reference["endings"]["object_pos"], 1, "{reference}");
    assert!(
        zero["mean_episode_length"].as_f64().unwrap()
            < reference["mean_episode_length"].as_f64().unwrap(),
        "{zero}"
    );
    // It follows the clip's joints (measured E_mpjpe 63 against standing still's 132 × 1e-3 rad).
    assert!(
        reference["metrics"]["E_mpjpe"]["mean"].as_f64().unwrap()
            < zero["metrics"]["E_mpjpe"]["mean"].as_f64().unwrap(),
        "{reference} vs {zero}"
    );
    let bad = haic()
        .args(["eval", "--baseline", "random", "--task", "default"])
        .output()
        .unwrap();
    assert!(!bad.status.success() && String::from_utf8_lossy(&bad.stderr).contains("zero"));
}

/// `haic eval --start-frame F`: every episode starts at clip frame F (the JSON says so, and on
/// the 300-frame default clip an episode from frame 260 lasts at most the 39 steps to its last
/// frame, where standing still from frame 0 lasts > 150); a frame without two frames after it
/// is refused with the value and the range.
#[test]
fn eval_starts_at_a_chosen_frame() {
    let o = haic()
        .args([
            "eval",
            "--baseline",
            "zero",
            "--task",
            "default",
            "--episodes",
            "1",
            "--json",
            "--start-frame",
            "260",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["start_frame"], 260);
    let len = j["per_episode"][0]["length"].as_u64().unwrap();
    assert!((1..=39).contains(&len), "{j}");
    let bad = haic()
        .args([
            "eval",
            "--baseline",
            "zero",
            "--task",
            "default",
            "--episodes",
            "1",
            "--start-frame",
            "299",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        !bad.status.success() && err.contains("start frame 299") && err.contains("0..=298"),
        "{err}"
    );
}

#[test]
fn a_residual_deployable_policy_is_not_exported_without_its_reference_offset() {
    let out = std::env::temp_dir().join(format!("haic_residual_dep_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let st = haic()
        .args([
            "train",
            "--task",
            "default",
            "--envs",
            "2",
            "--threads",
            "1",
            "--iterations",
            "1",
            "--mini-batches",
            "1",
            "--actor-obs",
            "policy",
            "--residual",
            "on",
            "--eval-every",
            "0",
            "--out",
        ])
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success());
    let o = haic()
        .args(["export", "--checkpoint"])
        .arg(&out)
        .arg("--out")
        .arg(out.join("p.onnx"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("--residual off"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(!out.join("p.haic").exists(), "nothing written");
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn a_teacher_with_the_privileged_encoder_trains_evaluates_exports_and_keeps_its_actor_on_resume() {
    let out = std::env::temp_dir().join(format!("haic_priv_encoder_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let base = [
        "train",
        "--task",
        "default",
        "--envs",
        "4",
        "--threads",
        "1",
        "--mini-batches",
        "2",
    ];
    let st = haic()
        .args(base)
        .args(["--iterations", "1", "--priv-encoder", "on", "--out"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success());
    let conf = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(
        conf.contains("[ppo.priv_encoder]") && conf.contains("latent = 256"),
        "{conf}"
    );
    let ev = haic()
        .args(["eval", "--episodes", "1", "--json", "--checkpoint"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        ev.status.success(),
        "{}",
        String::from_utf8_lossy(&ev.stderr)
    );
    let onnx = out.join("export/teacher.onnx");
    let ex = haic()
        .args(["export", "--checkpoint"])
        .arg(&out)
        .arg("--out")
        .arg(&onnx)
        .output()
        .unwrap();
    assert!(
        ex.status.success(),
        "{}",
        String::from_utf8_lossy(&ex.stderr)
    );
    let side: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(onnx.with_extension("json")).unwrap())
            .unwrap();
    assert_eq!(side["priv_encoder"]["sizes"][2], 256);
    // Resuming with the other actor is refused with the contract's message; without the flag
    // (or with `on`) the run continues.
    let bad = haic()
        .args(["train", "--resume"])
        .arg(&out)
        .args([
            "--iterations",
            "2",
            "--threads",
            "1",
            "--priv-encoder",
            "off",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        !bad.status.success() && err.contains("privileged encoder"),
        "{err}"
    );
    let st = haic()
        .args(["train", "--resume"])
        .arg(&out)
        .args([
            "--iterations",
            "2",
            "--threads",
            "1",
            "--priv-encoder",
            "on",
        ])
        .status()
        .unwrap();
    assert!(st.success());
    let typo = haic()
        .args(base)
        .args(["--iterations", "1", "--priv-encoder", "yes", "--out"])
        .arg(out.join("x"))
        .output()
        .unwrap();
    assert!(
        !typo.status.success() && String::from_utf8_lossy(&typo.stderr).contains("`on` or `off`")
    );
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn the_pregrasp_window_needs_the_grip_and_a_number_and_writes_nothing_when_refused() {
    let out = std::env::temp_dir().join(format!("haic_pregrasp_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let base = [
        "train",
        "--task",
        "default",
        "--envs",
        "2",
        "--threads",
        "1",
        "--iterations",
        "1",
    ];
    let no_grip = haic()
        .args(base)
        .args(["--pregrasp", "0.3", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&no_grip.stderr);
    assert!(
        !no_grip.status.success() && err.contains("--grip-ff"),
        "{err}"
    );
    let typo = haic()
        .args(base)
        .args(["--grip-ff", "10", "--pregrasp", "soon", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&typo.stderr);
    assert!(
        !typo.status.success() && err.contains("window in s"),
        "{err}"
    );
    assert!(!out.exists(), "nothing written");
}
