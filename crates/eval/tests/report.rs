//! `haic report` end to end on a 1-iteration run of the `default` task: tables, cache, curves,
//! skipped runs, bad folders, the eval JSON's schema.

mod common;
use std::path::{Path, PathBuf};

use haic_eval::report::{report, ReportOptions, Source};
use haic_eval::EvalError;
use haic_learn::{EvalReport, EVAL_SCHEMA};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("haic_report_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn tiny_run(dir: &Path) {
    common::tiny_run("default", dir, 3);
}

/// A copy of run `src` (config, log, checkpoints) whose config gets `top` among its top-level
/// keys and `tail` appended.
fn copy_run(src: &Path, dst: &Path, top: &str, tail: &str) {
    std::fs::create_dir_all(dst.join("checkpoints")).unwrap();
    let cfg = std::fs::read_to_string(src.join("config.toml")).unwrap();
    let (first, rest) = cfg.split_once('\n').unwrap();
    std::fs::write(
        dst.join("config.toml"),
        format!("{first}\n{top}{rest}{tail}"),
    )
    .unwrap();
    std::fs::copy(src.join("log.csv"), dst.join("log.csv")).unwrap();
    for e in std::fs::read_dir(src.join("checkpoints")).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), dst.join("checkpoints").join(e.file_name())).unwrap();
    }
}

fn options(runs: Vec<PathBuf>, out: &Path) -> ReportOptions {
    ReportOptions {
        episodes: 2,
        threads: 1,
        parallel: 2,
        ..ReportOptions::new(runs, out)
    }
}

#[test]
fn a_report_evaluates_once_then_reads_its_cache() {
    let d = tmp("main");
    let a = d.join("tiny_a");
    tiny_run(&a);
    // The same run as a named variant, a stage-1 run (skipped), a run without checkpoints.
    let b = d.join("tiny_b");
    copy_run(&a, &b, "variant = \"copy\"\n", "");
    let s1 = d.join("tiny_distill");
    copy_run(&a, &s1, "", "\n[stage1]\ndistill_loss = \"mse\"\n");
    let empty = d.join("tiny_empty");
    copy_run(&a, &empty, "", "");
    std::fs::remove_dir_all(empty.join("checkpoints")).unwrap();

    let out = d.join("report");
    let o = options(vec![a.clone(), b.clone(), s1.clone(), empty.clone()], &out);
    let r = report(&o).unwrap();
    assert_eq!(r.runs.len(), 4);
    assert_eq!(r.runs[0].source, Source::Evaluated);
    assert_eq!(r.runs[1].source, Source::Evaluated);
    assert!(
        matches!(&r.runs[2].source, Source::Skipped(w) if w.contains("distill") && w.contains("student")),
        "{:?}",
        r.runs[2].source
    );
    assert!(
        matches!(&r.runs[3].source, Source::Skipped(w) if w.contains("no checkpoint")),
        "{:?}",
        r.runs[3].source
    );
    let e = r.runs[0].eval.clone().unwrap();
    assert_eq!(
        (e.episodes, e.iteration, e.schema.as_str()),
        (2, 1, EVAL_SCHEMA)
    );
    assert_eq!(r.runs[1].run.method(), "copy");
    assert_eq!(r.runs[0].run.method(), "teacher");

    // The cache file is where it is documented, and it is the report's evaluation.
    let cache = a.join("eval").join("ckpt_000001_randomized_2.json");
    assert_eq!(r.runs[0].cache.as_deref(), Some(cache.as_path()));
    let cached = haic_learn::read_eval_json(&cache).unwrap();
    assert_eq!(cached.to_json(), e.to_json());

    // Tables: the run's row with its success rate; the skipped runs with their reasons.
    let md = std::fs::read_to_string(out.join("results.md")).unwrap();
    assert!(
        md.contains("randomized physics (the table protocol") && md.contains("2 episodes per run"),
        "{md}"
    );
    let row = md
        .lines()
        .find(|l| l.starts_with("| default | teacher | tiny_a |"))
        .unwrap_or_else(|| panic!("{md}"));
    assert!(
        row.contains(&format!("| {:.0}% |", 100.0 * e.success_rate)),
        "{row}"
    );
    let mpbpe = e.metrics.get("E_mpbpe").unwrap();
    assert!(mpbpe.mean.is_finite() && mpbpe.mean > 0.0);
    assert!(
        md.contains("| tiny_distill |") && md.contains("| tiny_empty |"),
        "{md}"
    );
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |n: &str| {
        header
            .iter()
            .position(|h| *h == n)
            .unwrap_or_else(|| panic!("{n} in {header:?}"))
    };
    let line = csv
        .lines()
        .find(|l| l.starts_with("default,teacher,tiny_a,"))
        .unwrap();
    let fields: Vec<&str> = line.split(',').collect();
    assert_eq!(fields.len(), header.len());
    assert_eq!(
        fields[col("success_rate")].parse::<f64>().unwrap(),
        e.success_rate
    );
    assert_eq!(
        fields[col("E_mpbpe_mm")].parse::<f64>().unwrap(),
        mpbpe.mean
    );
    assert_eq!(fields[col("iteration")], "1");
    assert!(header.contains(&"E_mpoae_std_mm_per_frame2"), "{header:?}");
    assert!(
        csv.lines()
            .any(|l| l.contains("tiny_distill") && l.contains(",skipped,")),
        "{csv}"
    );
    // Two variants of one task: the ablation table.
    let ab = std::fs::read_to_string(out.join("ablation.md")).unwrap();
    assert!(
        ab.contains("| tiny_a | tiny_a |") && ab.contains("| copy | tiny_b |"),
        "{ab}"
    );
    assert!(
        ab.contains("| ŝ pos (m) |") && ab.contains("| ŝ ang acc (rad/s²) |"),
        "{ab}"
    );
    let abc = std::fs::read_to_string(out.join("ablation.csv")).unwrap();
    let head: Vec<&str> = abc.lines().next().unwrap().split(',').collect();
    assert_eq!(
        &head[head.len() - 2..],
        ["wm_ang_acc_radps2", "wm_ang_acc_radps2_std"],
        "{head:?}"
    );
    // Teachers have no object estimate: empty world-model cells, as many as the header.
    let row: Vec<&str> = abc
        .lines()
        .find(|l| l.contains(",tiny_a,"))
        .unwrap()
        .split(',')
        .collect();
    assert_eq!(row.len(), head.len());
    assert!(
        row[row.len() - 12..].iter().all(|c| c.is_empty()),
        "{row:?}"
    );
    // Learning curves of the columns that have values (one iteration: no finished episode yet).
    let png = std::fs::read(out.join("curves_mean_reward.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    assert!(r.files.contains(&out.join("curves_mean_reward.png")));

    // Second report: every evaluation from the cache, the cache untouched.
    let mtime = || std::fs::metadata(&cache).unwrap().modified().unwrap();
    let before = mtime();
    let r2 = report(&o).unwrap();
    assert_eq!(r2.runs[0].source, Source::Cached);
    assert_eq!(r2.runs[1].source, Source::Cached);
    assert_eq!(mtime(), before);
    assert_eq!(r2.runs[0].eval.as_ref().unwrap().to_json(), e.to_json());

    // A cache of another schema: refused by the reader (file and field named), replaced by the report.
    let mut j = e.to_json();
    j["schema"] = "haic.eval/0".into();
    std::fs::write(&cache, j.to_string()).unwrap();
    let err = haic_learn::read_eval_json(&cache).unwrap_err().to_string();
    assert!(
        err.contains("ckpt_000001_randomized_2.json")
            && err.contains("`schema`")
            && err.contains(EVAL_SCHEMA),
        "{err}"
    );
    let r3 = report(&options(vec![a.clone()], &out)).unwrap();
    assert_eq!(r3.runs[0].source, Source::Evaluated);
    assert!(
        r3.runs[0]
            .note
            .as_deref()
            .is_some_and(|n| n.contains("haic.eval/0")),
        "{:?}",
        r3.runs[0].note
    );
    assert_eq!(
        haic_learn::read_eval_json(&cache).unwrap().schema,
        EVAL_SCHEMA
    );
    // A different episode count is another cache file.
    let r4 = report(&ReportOptions {
        episodes: 1,
        parallel: 1,
        ..options(vec![a.clone()], &out)
    })
    .unwrap();
    assert_eq!(r4.runs[0].source, Source::Evaluated);
    assert!(a
        .join("eval")
        .join("ckpt_000001_randomized_1.json")
        .is_file());

    // Round trip of the evaluated report through its JSON text.
    let text = serde_json::to_string(&e.to_json()).unwrap();
    let back: EvalReport = serde_json::from_str(&text).unwrap();
    assert_eq!(back.to_json(), e.to_json());
    assert_eq!(back.per_episode, e.per_episode);
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn folders_that_are_not_runs_are_refused_naming_the_file() {
    let d = tmp("bad");
    let not_run = d.join("not_a_run");
    std::fs::create_dir_all(&not_run).unwrap();
    let e = report(&options(vec![not_run.clone()], &d.join("out"))).unwrap_err();
    assert!(matches!(e, EvalError::Run { .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("config.toml") && msg.contains("training run"),
        "{msg}"
    );

    std::fs::write(
        not_run.join("config.toml"),
        "task = \"default\"\nseed = 1\n",
    )
    .unwrap();
    let msg = report(&options(vec![not_run.clone()], &d.join("out")))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("log.csv") && msg.contains("missing"), "{msg}");

    std::fs::write(not_run.join("log.csv"), "hello,world\n1,2\n").unwrap();
    let msg = report(&options(vec![not_run.clone()], &d.join("out")))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("log.csv") && msg.contains("env_steps"),
        "{msg}"
    );

    std::fs::write(
        not_run.join("log.csv"),
        "iteration,env_steps,wall_s\n1,64,0.5\n2,x,1.0\n",
    )
    .unwrap();
    let msg = report(&options(vec![not_run.clone()], &d.join("out")))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("log.csv") && msg.contains("line 3") && msg.contains("env_steps"),
        "{msg}"
    );

    std::fs::write(not_run.join("config.toml"), "seed = [\n").unwrap();
    let msg = report(&options(vec![not_run.clone()], &d.join("out")))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("config.toml") && msg.contains("TOML"), "{msg}");
    assert!(
        !d.join("out").exists(),
        "nothing is written before every run is read"
    );
    std::fs::remove_dir_all(d).ok();
}
