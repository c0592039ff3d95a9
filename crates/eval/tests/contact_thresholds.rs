//! `haic report`'s contact-threshold table (the paper's Table "Ablation study on contact reward
//! thresholds") over real 1-iteration runs of `configs/default_contact_*.toml` and `default`.

mod common;
use std::path::{Path, PathBuf};

use haic_eval::report::{report, ReportOptions, THRESHOLD_METRICS};
use haic_eval::EvalError;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("haic_contact_thr_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn config(file: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../configs")
        .join(file)
        .display()
        .to_string()
}

fn tiny_run(task: &str, dir: &Path) {
    common::tiny_run(task, dir, 5);
}

/// A copy of run `src` (config, log, checkpoints, eval cache) with `edit` applied to its config.
fn copy_run(src: &Path, dst: &Path, edit: impl Fn(String) -> String) {
    for sub in ["checkpoints", "eval"] {
        std::fs::create_dir_all(dst.join(sub)).unwrap();
        for e in std::fs::read_dir(src.join(sub)).unwrap() {
            let e = e.unwrap();
            std::fs::copy(e.path(), dst.join(sub).join(e.file_name())).unwrap();
        }
    }
    std::fs::copy(src.join("log.csv"), dst.join("log.csv")).unwrap();
    let cfg = std::fs::read_to_string(src.join("config.toml")).unwrap();
    let edited = edit(cfg.clone());
    assert_ne!(edited, cfg, "the edit changed nothing");
    std::fs::write(dst.join("config.toml"), edited).unwrap();
}

fn options(runs: Vec<PathBuf>, out: &Path) -> ReportOptions {
    ReportOptions {
        episodes: 1,
        threads: 1,
        parallel: 1,
        ..ReportOptions::new(runs, out)
    }
}

/// The `[task_config.rewards.contact]` table's line `key = …` replaced by `key = value`.
fn set_contact(cfg: &str, key: &str, value: &str) -> String {
    let start = cfg
        .find("[task_config.rewards.contact]")
        .expect("config.toml has the contact table");
    let (head, tail) = cfg.split_at(start);
    let mut done = false;
    let tail: Vec<String> = tail
        .lines()
        .map(|l| {
            if !done && l.split('=').next().is_some_and(|k| k.trim() == key) {
                done = true;
                format!("{key} = {value}")
            } else {
                l.to_string()
            }
        })
        .collect();
    assert!(done, "no `{key}` in the contact table");
    format!("{head}{}\n", tail.join("\n"))
}

#[test]
fn runs_that_differ_in_contact_thresholds_get_the_papers_table_in_its_order() {
    let d = tmp("main");
    // The paper's rows (0.1, 0), (0.05, 5), (0, 10): two override files and the default task.
    let (a, b, def) = (d.join("tol0.1_f0"), d.join("tol0.05_f5"), d.join("default"));
    tiny_run(&config("default_contact_tol0.1_f0.toml"), &a);
    tiny_run(&config("default_contact_tol0.05_f5.toml"), &b);
    tiny_run("default", &def);

    // Given out of order: the table is ordered like the paper's.
    let out = d.join("report");
    let r = report(&options(vec![def.clone(), b.clone(), a.clone()], &out)).unwrap();
    assert!(r.notes.is_empty(), "{:?}", r.notes);
    assert!(
        r.files.contains(&out.join("contact_thresholds.md"))
            && r.files.contains(&out.join("contact_thresholds.csv"))
    );
    let evals: Vec<_> = r.runs.iter().map(|x| x.eval.clone().unwrap()).collect();
    assert_eq!(r.runs[2].run.task, "default_contact_tol0.1_f0");

    let md = std::fs::read_to_string(out.join("contact_thresholds.md")).unwrap();
    assert!(
        md.contains("randomized physics (the table protocol") && md.contains("1 episode per run"),
        "{md}"
    );
    assert!(
        md.contains(
            "| ε_tol (m) | F_thr (N) | SR | E_mpbpe (mm) | E_g-mpbpe (mm) | E_mpboe (1e-3 rad) |"
        ),
        "{md}"
    );
    let rows: Vec<Vec<&str>> = md
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| ε_tol"))
        .map(|l| l.trim_matches('|').split(" | ").map(str::trim).collect())
        .collect();
    let firsts: Vec<(&str, &str, &str)> = rows.iter().map(|c| (c[0], c[1], c[10])).collect();
    assert_eq!(
        firsts,
        [
            ("0.1", "0", "tol0.1_f0"),
            ("0.05", "5", "tol0.05_f5"),
            ("0", "10", "default")
        ],
        "{md}"
    );
    assert_eq!(
        md.matches("\n## ").count(),
        1,
        "one task, one method: one table\n{md}"
    );
    assert!(md.contains("## 1. `default_contact_tol0.1_f0`, `default_contact_tol0.05_f5`, `default`, method `teacher`"), "{md}");

    let csv = std::fs::read_to_string(out.join("contact_thresholds.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| {
        header
            .iter()
            .position(|h| *h == n)
            .unwrap_or_else(|| panic!("{n} in {header:?}"))
    };
    let body: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(body.len(), 3);
    let thr: Vec<(f64, f64)> = body
        .iter()
        .map(|f| {
            (
                f[col("tolerance_m")].parse().unwrap(),
                f[col("force_threshold_n")].parse().unwrap(),
            )
        })
        .collect();
    assert_eq!(thr, [(0.1, 0.0), (0.05, 5.0), (0.0, 10.0)]);
    // Each row is its run's evaluation (runs given as def, b, a).
    for (f, e) in body.iter().zip([&evals[2], &evals[1], &evals[0]]) {
        assert_eq!(f.len(), header.len());
        assert_eq!(
            f[col("success_rate")].parse::<f64>().unwrap(),
            e.success_rate
        );
        for m in THRESHOLD_METRICS {
            let prefix = format!("{}_", m.replace('-', "_"));
            let i = header
                .iter()
                .position(|h| h.starts_with(&prefix) && !h.contains("_std_"))
                .unwrap_or_else(|| panic!("{m} in {header:?}"));
            assert_eq!(
                f[i].parse::<f64>().unwrap(),
                e.metrics.get(m).unwrap().mean,
                "{m}"
            );
        }
    }
    assert_eq!(body[0][col("task")], "default_contact_tol0.1_f0");
    assert_eq!(body[2][col("task")], "default");

    // Runs that do not differ in the thresholds: no such file, an earlier one removed, a note.
    let same = d.join("tol0.1_f0_again");
    copy_run(&a, &same, |c| c.replacen("\nseed = 5\n", "\nseed = 6\n", 1));
    let r = report(&options(vec![a.clone(), same.clone()], &out)).unwrap();
    assert!(
        !out.join("contact_thresholds.md").exists() && !out.join("contact_thresholds.csv").exists()
    );
    assert!(
        !r.files
            .iter()
            .any(|f| f.to_string_lossy().contains("contact_thresholds")),
        "{:?}",
        r.files
    );
    assert_eq!(r.notes.len(), 1, "{:?}", r.notes);
    let note = &r.notes[0];
    assert!(note.starts_with("contact_thresholds.md not written: no two evaluated runs of one task and method differ"), "{note}");
    assert!(note.contains("removed") && !note.contains('\n'), "{note}");
    assert!(out.join("results.md").is_file());

    // Different thresholds but another method, or another task (any other task_config value):
    // not one comparison.
    let other_method = d.join("tol0.1_f0_variant");
    copy_run(&a, &other_method, |c| {
        c.replacen("\nseed = 5\n", "\nvariant = \"other\"\nseed = 5\n", 1)
    });
    let other_task = d.join("tol0.1_f0_sigma");
    copy_run(&a, &other_task, |c| {
        let i = c.find("[task_config.rewards.joint_pos]").unwrap();
        let j = i + c[i..].find("sigma = 0.25").unwrap();
        format!("{}sigma = 0.3{}", &c[..j], &c[j + "sigma = 0.25".len()..])
    });
    for (x, what) in [(&other_method, "variant"), (&other_task, "joint_pos sigma")] {
        let r = report(&options(vec![x.clone(), def.clone()], &out)).unwrap();
        assert!(!out.join("contact_thresholds.md").exists(), "{what}");
        assert_eq!(r.notes.len(), 1, "{what}: {:?}", r.notes);
        assert!(!r.notes[0].contains("removed"), "{}", r.notes[0]);
    }
    // ... and the same copy with the default's thresholds edited in is one again.
    let edited = d.join("tol0.05_f5_as_default");
    copy_run(&b, &edited, |c| {
        set_contact(
            &set_contact(&c, "tolerance", "0.0"),
            "force_threshold",
            "10.0",
        )
    });
    let r = report(&options(vec![edited.clone(), a.clone()], &out)).unwrap();
    assert!(r.notes.is_empty(), "{:?}", r.notes);
    let md = std::fs::read_to_string(out.join("contact_thresholds.md")).unwrap();
    assert!(
        md.contains("\n| 0.1 | 0 |") && md.contains("\n| 0 | 10 |"),
        "{md}"
    );
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn malformed_thresholds_are_refused_naming_file_field_and_expected_value() {
    let d = tmp("bad");
    let run = d.join("run");
    std::fs::create_dir_all(&run).unwrap();
    std::fs::write(
        run.join("log.csv"),
        "iteration,env_steps,wall_s\n1,64,0.5\n",
    )
    .unwrap();
    let cases = [
        (
            "tolerance = \"0.1\"\nforce_threshold = 0.0\n",
            "task_config.rewards.contact.tolerance",
            "the string",
        ),
        (
            "tolerance = 0.1\nforce_threshold = -5.0\n",
            "task_config.rewards.contact.force_threshold",
            "found -5",
        ),
        (
            "tolerance = 0.1\n",
            "task_config.rewards.contact.force_threshold",
            "missing",
        ),
    ];
    for (contact, field, found) in cases {
        let cfg = format!("task = \"default\"\n[task_config]\nclip = \"embedded:default\"\n[task_config.rewards.contact]\nweight = 1.0\n{contact}");
        std::fs::write(run.join("config.toml"), cfg).unwrap();
        let e = report(&options(vec![run.clone()], &d.join("out"))).unwrap_err();
        assert!(matches!(e, EvalError::Run { .. }), "{e}");
        let msg = e.to_string();
        assert!(
            msg.contains("config.toml")
                && msg.contains(&format!("`{field}`"))
                && msg.contains("expected a finite number ≥ 0")
                && msg.contains(found),
            "{msg}"
        );
    }
    let cfg = "task = \"default\"\ntask_config = 3\n";
    std::fs::write(run.join("config.toml"), cfg).unwrap();
    let msg = report(&options(vec![run.clone()], &d.join("out")))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("config.toml")
            && msg.contains("`task_config`")
            && msg.contains("expected a table"),
        "{msg}"
    );
    assert!(!d.join("out").exists());
    std::fs::remove_dir_all(d).ok();
}
