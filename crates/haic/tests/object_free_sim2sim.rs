//! An object-free tracking task (a clip folder without objects, from `haic motion import`, made a
//! task by `haic task new --clip`) trains one iteration, exports, and runs in `haic sim2sim`
//! given as its task file: both rows finite, no object metrics, and the checkpoint's `haic eval`
//! row reproduced by the artifact in the training simulator; a task file of another name runs it
//! when it feeds the same observation, and is refused on another clip.

use haic_core::lafan1_csv::{format_row, RobotFrame};
use std::path::PathBuf;
use std::process::{Command, Output};

fn haic() -> Command {
    Command::new(env!("CARGO_BIN_EXE_haic"))
}

fn run_ok(cmd: &mut Command) -> Output {
    let out = cmd.output().expect("haic runs");
    assert!(
        out.status.success(),
        "{cmd:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

#[test]
fn an_object_free_task_trains_exports_and_runs_in_sim2sim() {
    let dir: PathBuf =
        std::env::temp_dir().join(format!("haic_object_free_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // The embedded default clip's robot as a LAFAN1 CSV at 50 fps: a clip without objects.
    let clip = haic_sim::default_clip::generate().unwrap();
    let mut text = String::new();
    for t in 0..clip.num_frames() {
        let f = RobotFrame {
            root_pos: clip.body_pos_w(t)[0],
            root_quat: clip.body_quat_w(t)[0],
            joints: std::array::from_fn(|j| clip.joint_pos(t)[j]),
        };
        text.push_str(&format_row(&f));
        text.push('\n');
    }
    let csv = dir.join("walk.csv");
    std::fs::write(&csv, text).unwrap();
    let clip_dir = dir.join("clip");
    run_ok(
        haic()
            .args(["motion", "import", "--from", "lafan1-csv"])
            .arg(&csv)
            .args(["--fps", "50", "--out"])
            .arg(&clip_dir),
    );
    let task = dir.join("walk.toml");
    let out = run_ok(
        haic()
            .args(["task", "new", "--clip"])
            .arg(&clip_dir)
            .arg("--out")
            .arg(&task),
    );
    let summary = String::from_utf8_lossy(&out.stdout);
    assert!(
        summary.contains("objects none") && summary.contains("its student is the policy itself"),
        "{summary}"
    );

    let run = dir.join("run");
    run_ok(
        haic()
            .args(["train", "--task"])
            .arg(&task)
            .args([
                "--envs",
                "2",
                "--threads",
                "1",
                "--iterations",
                "1",
                "--mini-batches",
                "1",
                "--eval-every",
                "0",
                "--actor-obs",
                "policy",
                "--residual",
                "off",
                "--seed",
                "3",
                "--out",
            ])
            .arg(&run),
    );
    // No world model for a task without objects: stage 1 says what to do instead.
    let refused = haic()
        .args(["train", "--task"])
        .arg(&task)
        .args(["--stage", "distill", "--teacher"])
        .arg(&run)
        .args([
            "--envs",
            "2",
            "--threads",
            "1",
            "--iterations",
            "1",
            "--out",
        ])
        .arg(dir.join("s1"))
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&refused.stderr);
    assert!(
        !refused.status.success()
            && e.contains("has no objects")
            && e.contains("student is the policy itself"),
        "{e}"
    );
    let onnx = dir.join("export/policy.onnx");
    run_ok(
        haic()
            .args(["export", "--checkpoint"])
            .arg(&run)
            .arg("--out")
            .arg(&onnx),
    );
    let out = run_ok(
        haic()
            .args(["sim2sim", "--policy"])
            .arg(dir.join("export/policy.haic"))
            .arg("--task")
            .arg(&task)
            .args([
                "--episodes",
                "1",
                "--max-steps",
                "50",
                "--json",
                "--checkpoint",
            ])
            .arg(&run),
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for row in ["sim2sim", "training_sim", "checkpoint_eval"] {
        let r = &j[row];
        assert_eq!(r["task"], "walk", "{row}");
        assert_eq!(r["episodes"], 1, "{row}");
        let len = r["mean_episode_length"].as_f64().unwrap();
        assert!((1.0..=50.0).contains(&len), "{row}: length {len}");
        for m in ["E_mpbpe", "E_mpjpe"] {
            let e = r["metrics"][m]["mean"].as_f64().expect("defined");
            assert!(e.is_finite() && e >= 0.0, "{row}: {m} {e}");
        }
        // No objects: no object metrics.
        assert_eq!(r["metrics"]["E_mpope"]["episodes"], 0, "{row}");
    }
    let (ck, tr) = (&j["checkpoint_eval"], &j["training_sim"]);
    assert_eq!(ck["mean_episode_length"], tr["mean_episode_length"]);
    let (x, y) = (
        ck["metrics"]["E_mpbpe"]["mean"].as_f64().unwrap(),
        tr["metrics"]["E_mpbpe"]["mean"].as_f64().unwrap(),
    );
    assert!((x - y).abs() <= 1e-4 * x.abs().max(1.0), "{x} vs {y}");
    assert!(j["physics_steps"].as_u64().unwrap() > 0);

    // A task file of another name that feeds the artifact the same observation (here a copy: a
    // probe that only changes the physics would do the same) runs it, and gives the same row.
    let copy = dir.join("walk_probe.toml");
    std::fs::copy(&task, &copy).unwrap();
    let out = run_ok(
        haic()
            .args(["sim2sim", "--policy"])
            .arg(dir.join("export/policy.haic"))
            .arg("--task")
            .arg(&copy)
            .args(["--episodes", "1", "--max-steps", "50", "--json"]),
    );
    let k: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for row in ["sim2sim", "training_sim"] {
        assert_eq!(
            k[row]["mean_episode_length"], j[row]["mean_episode_length"],
            "{row}"
        );
    }

    // A task file on another clip: refused, naming the clip.
    let other = dir.join("other.toml");
    std::fs::write(&other, "extends = \"default\"\n").unwrap();
    let out = haic()
        .args(["sim2sim", "--policy"])
        .arg(dir.join("export/policy.haic"))
        .arg("--task")
        .arg(&other)
        .args(["--episodes", "1"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success()
            && err.contains("exported for task `walk`")
            && err.contains("its clip is `embedded:default`"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
