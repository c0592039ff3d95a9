//! `haic motion check TASK_FILE` checks the clip as the task's episodes play it: with `[episode]
//! fit_arms` the fitted arms, with `[sim] wrist_contacts` the wrists counted as the hands
//! (configs/push_cart_fit_arms.toml against the plain push_cart task; skipped without ../shared).

use std::path::PathBuf;
use std::process::Command;

fn check(task: &str) -> (serde_json::Value, String) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = Command::new(env!("CARGO_BIN_EXE_haic"))
        .current_dir(&root)
        .args([
            "motion",
            "check",
            task,
            "--json",
            "--data",
            "../shared/data",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "motion check {task}: {err}");
    (serde_json::from_slice(&out.stdout).unwrap(), err)
}

#[test]
fn a_task_file_is_checked_with_its_fitted_arms_and_wrist_contacts() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    if !root.join("../shared/data/haic-motions/push_cart").exists() {
        eprintln!("SKIP: ../shared/data/haic-motions/push_cart absent");
        return;
    }
    let (plain, plain_err) = check("push_cart");
    let (fitted, fitted_err) = check("configs/push_cart_fit_arms.toml");
    assert!(
        !plain_err.contains("checked with its arms fitted"),
        "{plain_err}"
    );
    assert!(
        fitted_err.contains("checked with its arms fitted"),
        "{fitted_err}"
    );
    let d = |v: &serde_json::Value| v["object_contact_hand_distance_m"].as_f64().unwrap();
    // Measured: 32.9 mm for the clip as stored, 2.8 mm fitted with the wrists counted.
    assert!(
        d(&fitted) < 0.01 && d(&plain) > 0.02,
        "labelled hand distance: plain {} m, fitted {} m",
        d(&plain),
        d(&fitted)
    );
}
