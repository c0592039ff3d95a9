//! `haic sim2sim`: an artifact exported from a 1-iteration policy-only run goes through the deploy
//! stack against the bridge's physics; results are finite, repeatable under nominal physics, and
//! an artifact is refused for a task it was not exported for and for a task file whose reference
//! differs.

use std::path::{Path, PathBuf};
use std::process::Command;

fn haic() -> Command {
    Command::new(env!("CARGO_BIN_EXE_haic"))
}

fn export_artifact(dir: &Path) -> PathBuf {
    let run = dir.join("run");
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
            "1",
            "--mini-batches",
            "2",
        ])
        .args([
            "--actor-obs",
            "policy",
            "--residual",
            "off",
            "--seed",
            "5",
            "--out",
        ])
        .arg(&run)
        .status()
        .unwrap();
    assert!(st.success(), "train");
    let onnx = dir.join("export/policy.onnx");
    let st = haic()
        .args(["export", "--checkpoint"])
        .arg(&run)
        .arg("--out")
        .arg(&onnx)
        .status()
        .unwrap();
    assert!(st.success(), "export");
    dir.join("export/policy.haic")
}

fn sim2sim_json(policy: &Path) -> serde_json::Value {
    let out = haic()
        .args(["sim2sim", "--policy"])
        .arg(policy)
        .args([
            "--task",
            "default",
            "--episodes",
            "1",
            "--max-steps",
            "100",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "sim2sim: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn sim2sim_runs_an_exported_artifact_repeatably_and_refuses_another_task() {
    let dir = std::env::temp_dir().join(format!("haic_sim2sim_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let policy = export_artifact(&dir);

    let a = sim2sim_json(&policy);
    for row in ["sim2sim", "training_sim"] {
        let r = &a[row];
        assert_eq!(r["episodes"], 1, "{row}");
        let len = r["mean_episode_length"].as_f64().unwrap();
        assert!((1.0..=100.0).contains(&len), "{row}: length {len}");
        assert!(r["mean_return"].as_f64().unwrap().is_finite(), "{row}");
        let e = r["metrics"]["E_mpbpe"]["mean"]
            .as_f64()
            .expect("E_mpbpe defined");
        assert!(e.is_finite() && e >= 0.0, "{row}: E_mpbpe {e}");
        assert!(
            r["metrics"]["E_mpjpe"]["mean"]
                .as_f64()
                .unwrap()
                .is_finite(),
            "{row}"
        );
    }
    assert!(a["gap"]["E_mpbpe"].as_f64().unwrap().is_finite());
    // 8 physics steps per 2 ms, 10 bridge steps per control step.
    let len = a["sim2sim"]["mean_episode_length"].as_f64().unwrap() as u64;
    assert_eq!(a["physics_steps"].as_u64().unwrap(), len * 80);

    // Nominal physics, no noise: bit-identical twice.
    let b = sim2sim_json(&policy);
    assert_eq!(a.to_string(), b.to_string());

    // With the checkpoint it came from: its `haic eval` row, which the artifact's row in the
    // training sim reproduces (the export carries the same actor and normalizer).
    let out = haic()
        .args(["sim2sim", "--policy"])
        .arg(&policy)
        .args([
            "--task",
            "default",
            "--episodes",
            "1",
            "--json",
            "--checkpoint",
        ])
        .arg(dir.join("run"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "sim2sim --checkpoint: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let c: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let (ck, tr) = (&c["checkpoint_eval"], &c["training_sim"]);
    assert_eq!(ck["mean_episode_length"], tr["mean_episode_length"]);
    for m in ["E_mpbpe", "E_mpjpe", "E_mpope"] {
        let (x, y) = (
            ck["metrics"][m]["mean"].as_f64().unwrap(),
            tr["metrics"][m]["mean"].as_f64().unwrap(),
        );
        assert!(
            (x - y).abs() <= 1e-4 * x.abs().max(1.0),
            "{m}: checkpoint {x} vs artifact {y}"
        );
    }

    // Another task: refused, naming both.
    let out = haic()
        .args(["sim2sim", "--policy"])
        .arg(&policy)
        .args(["--task", "box_1", "--episodes", "1"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("exported for task `default`, not `box_1`"),
        "{err}"
    );

    // A task file of another name on the same clip whose reference differs (other future
    // steps): refused, naming the reference table.
    let probe = dir.join("default_probe.toml");
    std::fs::write(
        &probe,
        "extends = \"default\"\n[observation]\nfuture_steps = [1, 2, 4, 8, 16]\n",
    )
    .unwrap();
    let out = haic()
        .args(["sim2sim", "--policy"])
        .arg(&policy)
        .arg("--task")
        .arg(&probe)
        .args(["--episodes", "1"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("exported for task `default`") && err.contains("its reference table"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
