//! `haic render`, `haic eval --video` and `haic robustness` as a user runs them, on a checkpoint
//! trained for one iteration by `haic train`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn haic(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_haic"));
    c.args(args).env("RUST_BACKTRACE", "0");
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("haic runs")
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn run_dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("haic_render_cli_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn train(d: &Path) -> String {
    let run = d.join("run");
    let r = run.to_str().unwrap();
    let o = haic(
        &[
            "train",
            "--task",
            "default",
            "--stage",
            "teacher",
            "--envs",
            "2",
            "--iterations",
            "1",
            "--out",
            r,
        ],
        &[],
    );
    assert!(o.status.success(), "{}", text(&o));
    r.to_string()
}

#[test]
fn render_without_a_gl_stack_names_the_packages_and_the_commands_write_their_files() {
    let d = run_dir();
    let run = train(&d);
    let out = d.join("r.gif");
    let out = out.to_str().unwrap();
    // EGL with no vendor and no drivers stands for a machine without Mesa's EGL stack.
    let o = haic(
        &[
            "render",
            "--checkpoint",
            &run,
            "--seconds",
            "0.1",
            "--width",
            "64",
            "--height",
            "48",
            "--out",
            out,
        ],
        &[
            ("__EGL_VENDOR_LIBRARY_DIRS", "/nonexistent"),
            ("LIBGL_DRIVERS_PATH", "/nonexistent"),
        ],
    );
    assert!(!o.status.success());
    let t = text(&o);
    assert!(
        t.contains("libegl1 libegl-mesa0 libgl1-mesa-dri") && t.contains("EGL"),
        "{t}"
    );
    assert!(!t.contains("MuJoCo Error"), "{t}");

    let o = haic(
        &[
            "render",
            "--checkpoint",
            &run,
            "--seconds",
            "0.1",
            "--width",
            "64",
            "--height",
            "48",
            "--out",
            out,
        ],
        &[],
    );
    let t = text(&o);
    if t.contains("cannot open an offscreen OpenGL context") {
        eprintln!("render part skipped: {t}");
    } else {
        assert!(o.status.success(), "{t}");
        assert!(t.contains("encoder gif") && Path::new(out).is_file(), "{t}");
        let vids = d.join("videos");
        let o = haic(
            &[
                "eval",
                "--checkpoint",
                &run,
                "--episodes",
                "1",
                "--video",
                vids.to_str().unwrap(),
                "--video-episodes",
                "1",
                "--video-format",
                "gif",
            ],
            &[],
        );
        assert!(o.status.success(), "{}", text(&o));
        assert!(vids.join("episode_0.gif").is_file(), "{}", text(&o));
    }

    let rob = d.join("rob");
    let o = haic(
        &[
            "robustness",
            "--checkpoint",
            &run,
            "--axis",
            "push_force",
            "--values",
            "0,0.5",
            "--episodes",
            "1",
            "--out",
            rob.to_str().unwrap(),
        ],
        &[],
    );
    assert!(o.status.success(), "{}", text(&o));
    let csv = std::fs::read_to_string(rob.join("robustness.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    assert!(rob.join("robustness.png").is_file());
    let o = haic(
        &[
            "robustness",
            "--checkpoint",
            &run,
            "--axis",
            "gravity",
            "--values",
            "1",
            "--out",
            rob.to_str().unwrap(),
        ],
        &[],
    );
    assert!(
        !o.status.success() && text(&o).contains("object_scale"),
        "{}",
        text(&o)
    );
    // `--leave-one-out` needs no axis: the protocol, each group held, everything held.
    let loo = d.join("loo");
    let o = haic(
        &[
            "robustness",
            "--leave-one-out",
            "--checkpoint",
            &run,
            "--episodes",
            "1",
            "--out",
            loo.to_str().unwrap(),
        ],
        &[],
    );
    assert!(o.status.success(), "{}", text(&o));
    let csv = std::fs::read_to_string(loo.join("leave_one_out.csv")).unwrap();
    assert_eq!(csv.lines().count(), 10, "{csv}");
    assert!(text(&o).contains("| `action_delay` |"), "{}", text(&o));
    // Neither an axis nor `--leave-one-out`: refused naming the missing flag; both: refused.
    let o = haic(
        &[
            "robustness",
            "--checkpoint",
            &run,
            "--out",
            loo.to_str().unwrap(),
        ],
        &[],
    );
    assert!(
        !o.status.success() && text(&o).contains("--axis"),
        "{}",
        text(&o)
    );
    let o = haic(
        &[
            "robustness",
            "--leave-one-out",
            "--axis",
            "push_force",
            "--checkpoint",
            &run,
            "--out",
            loo.to_str().unwrap(),
        ],
        &[],
    );
    assert!(
        !o.status.success() && text(&o).contains("cannot be used with"),
        "{}",
        text(&o)
    );
    std::fs::remove_dir_all(d).ok();
}
