//! `haic motion import --from lafan1-csv`: CSVs made here from the embedded default clip (its
//! pelvis pose as x y z w, its joints in the CSV's order) at 30 and 120 fps become clip folders,
//! pass `haic motion check` (which reports the resample to 50 fps), become tasks with
//! `haic task new`, train one iteration and evaluate; bad CSVs are refused naming file, line and
//! field.

use haic_core::lafan1_csv::{format_row, RobotFrame};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn haic() -> Command {
    Command::new(env!("CARGO_BIN_EXE_haic"))
}

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "haic_motion_import_cli_{tag}_{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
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

fn json_of(out: &Output) -> serde_json::Value {
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .rev()
        .find(|l| l.starts_with('{'))
        .expect("a JSON line");
    serde_json::from_str(line).unwrap()
}

/// The default clip sampled at `fps`, as a LAFAN1 CSV.
fn write_csv(path: &Path, fps: f64) {
    let clip = haic_sim::default_clip::generate()
        .unwrap()
        .resample(fps)
        .unwrap();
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
    std::fs::write(path, text).unwrap();
}

#[test]
fn csvs_at_30_and_120_fps_become_tasks_that_train_and_evaluate() {
    let dir = temp_dir("tasks");
    for (fps, source_frames) in [(30u32, 180u64), (120, 718)] {
        let csv = dir.join(format!("walk_{fps}.csv"));
        write_csv(&csv, fps as f64);
        let clip = dir.join(format!("clip_{fps}"));
        let out = run_ok(
            haic()
                .args(["motion", "import", "--from", "lafan1-csv"])
                .arg(&csv)
                .arg("--out")
                .arg(&clip)
                .args(["--fps", &fps.to_string()]),
        );
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            text.contains(&format!("{source_frames} frames at {fps} fps"))
                && text.contains("299 frames"),
            "{text}"
        );
        let meta: serde_json::Value =
            serde_json::from_slice(&std::fs::read(clip.join("meta.json")).unwrap()).unwrap();
        assert_eq!(meta["fps"], fps as f64);
        assert_eq!(meta["imported_from"]["format"], "lafan1-csv");
        // An existing clip is kept unless --force.
        let again = haic()
            .args(["motion", "import", "--from", "lafan1-csv"])
            .arg(&csv)
            .arg("--out")
            .arg(&clip)
            .output()
            .unwrap();
        assert!(
            !again.status.success() && String::from_utf8_lossy(&again.stderr).contains("--force")
        );

        let check = json_of(&run_ok(
            haic().args(["motion", "check"]).arg(&clip).arg("--json"),
        ));
        assert_eq!(check["fps"], 50.0, "{check}");
        assert_eq!(check["source_fps"], fps as f64, "{check}");
        assert_eq!(check["source_frames"], source_frames, "{check}");
        assert_eq!(check["frames"], 299, "{check}");
        assert_eq!(check["resampled"], true, "{check}");
        assert_eq!(check["passed"], true, "{check}");

        let task = dir.join(format!("walk_{fps}.toml"));
        let out = run_ok(
            haic()
                .args(["task", "new", "--clip"])
                .arg(&clip)
                .arg("--out")
                .arg(&task),
        );
        let summary = String::from_utf8_lossy(&out.stdout);
        assert!(
            summary.contains("resampled to 50 fps") && summary.contains("objects none"),
            "{summary}"
        );
        let run = dir.join(format!("run_{fps}"));
        let out = run_ok(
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
                    "--out",
                ])
                .arg(&run),
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(&format!(
                "clip resampled from {fps} fps ({source_frames} frames) to 50 fps (299 frames)"
            )),
            "{err}"
        );
        run_ok(
            haic()
                .args(["eval", "--checkpoint"])
                .arg(&run)
                .args(["--episodes", "1"]),
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_csvs_and_rates_are_refused_naming_file_line_and_field() {
    let dir = temp_dir("bad");
    let csv = dir.join("walk.csv");
    write_csv(&csv, 30.0);
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<String> = text.lines().map(str::to_string).collect();
    let with_cell = |row: usize, col: usize, value: &str| {
        let mut l = lines.clone();
        let mut cells: Vec<String> = l[row].split(',').map(str::to_string).collect();
        cells[col] = value.into();
        l[row] = cells.join(",");
        l.join("\n")
    };
    let import = |name: &str, body: &str, extra: &[&str]| {
        let f = dir.join(name);
        std::fs::write(&f, body).unwrap();
        let out = haic()
            .args(["motion", "import", "--from", "lafan1-csv"])
            .arg(&f)
            .arg("--out")
            .arg(dir.join("out"))
            .args(extra)
            .output()
            .unwrap();
        assert!(!out.status.success(), "{name} was accepted");
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let mut cols = lines.clone();
    cols[4].push_str(",0.5");
    let e = import("cols.csv", &cols.join("\n"), &[]);
    assert!(
        e.contains("cols.csv") && e.contains("line 5, columns") && e.contains("37 columns"),
        "{e}"
    );
    let e = import("num.csv", &with_cell(6, 10, "1.2.3"), &[]);
    assert!(
        e.contains("num.csv")
            && e.contains("line 7, column 11 (left_knee_joint)")
            && e.contains("`1.2.3`"),
        "{e}"
    );
    let e = import("quat.csv", &with_cell(6, 6, "2.0"), &[]);
    assert!(
        e.contains("quat.csv")
            && e.contains("line 7, columns 4-7")
            && e.contains("unit quaternion"),
        "{e}"
    );
    // A rate at which 180 frames last less than one control step.
    let e = import("fast.csv", &text, &["--fps", "1e6"]);
    assert!(
        e.contains("field `fps`") && e.contains("(0.000895, 8950]"),
        "{e}"
    );
    // `motion check` refuses such a clip folder the same way.
    let clip = dir.join("clip");
    run_ok(
        haic()
            .args(["motion", "import", "--from", "lafan1-csv"])
            .arg(&csv)
            .arg("--out")
            .arg(&clip),
    );
    let meta = clip.join("meta.json");
    let mut m: serde_json::Value = serde_json::from_slice(&std::fs::read(&meta).unwrap()).unwrap();
    m["fps"] = serde_json::json!(1e5);
    std::fs::write(&meta, m.to_string()).unwrap();
    let out = haic()
        .args(["motion", "check"])
        .arg(&clip)
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success()
            && e.contains("meta.json")
            && e.contains("field `fps`")
            && e.contains("(0.000895, 8950]"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
