//! `haic task new --clip DIR --out T.toml`, then `task check`, `motion check`, `train` and `eval`
//! on the file: a clip that is not a shipped task becomes one.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn haic() -> Command {
    Command::new(env!("CARGO_BIN_EXE_haic"))
}

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("haic_task_new_{tag}_{}", std::process::id()));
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

#[test]
fn a_new_task_from_a_clip_folder_checks_trains_and_evaluates() {
    let dir = temp_dir("default");
    let clip = dir.join("clips/fk_box");
    run_ok(haic().args(["motion", "write-default"]).arg(&clip));
    std::fs::create_dir_all(dir.join("tasks")).unwrap();
    let task = dir.join("tasks/mine.toml");
    let out = run_ok(
        haic()
            .args(["task", "new", "--clip"])
            .arg(&clip)
            .arg("--out")
            .arg(&task),
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("mine.toml"));
    let text = std::fs::read_to_string(&task).unwrap();
    assert!(text.contains("extends = \"base\""), "{text}");
    assert!(text.contains("clip = \"../clips/fk_box\""), "{text}");
    assert!(text.contains("mybox → Box"), "{text}");
    // An existing file is kept unless --force.
    let again = haic()
        .args(["task", "new", "--clip"])
        .arg(&clip)
        .arg("--out")
        .arg(&task)
        .output()
        .unwrap();
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
    run_ok(
        haic()
            .args(["task", "new", "--force", "--clip"])
            .arg(&clip)
            .arg("--out")
            .arg(&task),
    );
    // The out file must be a .toml (that is how the other commands tell a file from a name).
    let bad = haic()
        .args(["task", "new", "--clip"])
        .arg(&clip)
        .arg("--out")
        .arg(dir.join("t.txt"))
        .output()
        .unwrap();
    assert!(!bad.status.success());

    // `task check` and `motion check` take the file; run from another folder, so the clip is
    // found through the file's own folder, not the working directory.
    let elsewhere = temp_dir("cwd");
    let check = json_of(&run_ok(
        haic()
            .current_dir(&elsewhere)
            .args(["task", "check"])
            .arg(&task)
            .args(["--steps", "10", "--envs", "2", "--json"]),
    ));
    assert_eq!(check["clip_frames"], 300, "{check}");
    let motion = haic()
        .current_dir(&elsewhere)
        .args(["motion", "check"])
        .arg(&task)
        .arg("--json")
        .output()
        .unwrap();
    let motion = json_of(&motion);
    assert_eq!(motion["frames"], 300, "{motion}");
    assert_eq!(motion["clip"], "mine");

    // Two training iterations on the file, then an evaluation of the run from yet another folder
    // (the checkpoint records the clip's absolute path).
    let run = dir.join("run");
    run_ok(
        haic()
            .current_dir(&elsewhere)
            .args(["train", "--task"])
            .arg(&task)
            .args([
                "--envs",
                "4",
                "--threads",
                "1",
                "--iterations",
                "2",
                "--mini-batches",
                "2",
                "--out",
            ])
            .arg(&run),
    );
    assert!(run.join("log.csv").exists());
    let cwd2 = temp_dir("cwd2");
    run_ok(
        haic()
            .current_dir(&cwd2)
            .args(["eval", "--checkpoint"])
            .arg(&run)
            .args(["--episodes", "1"]),
    );
    for d in [&dir, &elsewhere, &cwd2] {
        std::fs::remove_dir_all(d).ok();
    }
}

#[test]
fn an_object_without_an_asset_is_refused_naming_it() {
    // A clip object with no shipped asset, no --object file and no points to make a hull from
    // (tests/task_new_objects.rs has the objects that are built).
    let dir = temp_dir("unknown");
    let clip = dir.join("wheelchair_clip");
    let mut parts = haic_sim::default_clip::generate().unwrap().into_parts();
    parts.body_names[haic_core::robot::NUM_TRACKED_BODIES] = "wheelchair".into();
    parts.object_points = None;
    haic_core::MotionClip::from_parts(parts)
        .unwrap()
        .save(&clip)
        .unwrap();
    let task = dir.join("w.toml");
    let out = haic()
        .args(["task", "new", "--clip"])
        .arg(&clip)
        .arg("--out")
        .arg(&task)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("wheelchair") && err.contains("no shipped asset"),
        "{err}"
    );
    assert!(
        !task.exists(),
        "no file is written for a task that does not build"
    );
    std::fs::remove_dir_all(&dir).ok();
}

// ---------------------------------------------------------------------------------------------
// A shared clip re-saved Fortran-order and big-endian (written here, not committed) becomes a task.

fn shared_clip(rel: &str) -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data")
        .join(rel);
    if dir.join("motion.npz").is_file() {
        Some(dir)
    } else {
        println!("SKIP: {} absent", dir.display());
        None
    }
}

/// A `.npy` entry of `a` (float, little-endian C-order source) in Fortran order and big-endian.
fn fortran_big_endian(a: &haic_core::NpyArray) -> Vec<u8> {
    let bytes = haic_core::npy::encode_npy(a);
    let hl = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let payload = &bytes[10 + hl..];
    let esize = a.dtype().size();
    let shape = &a.shape;
    let count: usize = shape.iter().product();
    let mut out = vec![0u8; payload.len()];
    for c in 0..count {
        let (mut rest, mut f, mut w) = (c, 0, 1);
        let weights: Vec<usize> = shape
            .iter()
            .map(|&d| {
                let x = w;
                w *= d;
                x
            })
            .collect();
        for k in (0..shape.len()).rev() {
            f += (rest % shape[k]) * weights[k];
            rest /= shape[k];
        }
        let mut e = payload[c * esize..(c + 1) * esize].to_vec();
        e.reverse();
        out[f * esize..(f + 1) * esize].copy_from_slice(&e);
    }
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let shape_text = if dims.len() == 1 {
        format!("({},)", dims[0])
    } else {
        format!("({})", dims.join(", "))
    };
    let descr = a.dtype().descr().replace('<', ">");
    let header =
        format!("{{'descr': '{descr}', 'fortran_order': True, 'shape': {shape_text}, }}\n");
    let mut file = b"\x93NUMPY\x01\x00".to_vec();
    file.extend_from_slice(&(header.len() as u16).to_le_bytes());
    file.extend_from_slice(header.as_bytes());
    file.extend_from_slice(&out);
    file
}

#[test]
fn a_fortran_big_endian_resave_of_a_shared_clip_becomes_a_task_that_trains() {
    let Some(src) = shared_clip("haic-motions/box_1") else {
        return;
    };
    let dir = temp_dir("fortran");
    let clip = dir.join("box_1_fortran_be");
    std::fs::create_dir_all(&clip).unwrap();
    std::fs::copy(src.join("meta.json"), clip.join("meta.json")).unwrap();
    let arrays = haic_core::npy::read_npz(&src.join("motion.npz")).unwrap();
    let mut w = zip::ZipWriter::new(std::fs::File::create(clip.join("motion.npz")).unwrap());
    for (k, a) in &arrays {
        w.start_file(format!("{k}.npy"), zip::write::SimpleFileOptions::default())
            .unwrap();
        w.write_all(&fortran_big_endian(a)).unwrap();
    }
    w.finish().unwrap();
    assert_eq!(
        haic_core::MotionClip::load(&clip).unwrap(),
        haic_core::MotionClip::load(&src).unwrap()
    );
    let task = dir.join("box_1_fortran.toml");
    run_ok(
        haic()
            .args(["task", "new", "--clip"])
            .arg(&clip)
            .arg("--out")
            .arg(&task),
    );
    let text = std::fs::read_to_string(&task).unwrap();
    assert!(text.contains("clip = \"./box_1_fortran_be\""), "{text}");
    run_ok(
        haic()
            .args(["task", "check"])
            .arg(&task)
            .args(["--steps", "5", "--envs", "2"]),
    );
    let run = dir.join("run");
    run_ok(
        haic()
            .args(["train", "--task"])
            .arg(&task)
            .args([
                "--envs",
                "4",
                "--threads",
                "1",
                "--iterations",
                "1",
                "--mini-batches",
                "2",
                "--out",
            ])
            .arg(&run),
    );
    assert!(run.join("log.csv").exists());
    std::fs::remove_dir_all(&dir).ok();
}
