//! `haic robustness --leave-one-out` (`haic_eval::leave_one_out`): the groups cover the whole
//! randomization, and each row is the evaluation it names.

mod common;
use std::path::PathBuf;

use haic_env::{builtin_task, TaskConfig};
use haic_eval::evaluate::{evaluate, evaluate_edited, EvalOptions};
use haic_eval::leave_one_out::{run, Group, Held, Options, GROUPS};
use haic_learn::Physics;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("haic_loo_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Holding every group is exactly the nominal diagnostic on every shipped task, so no part of
/// the randomization (a range added later included) escapes the study; each group alone changes
/// the task it is held on.
#[test]
fn holding_every_group_is_the_nominal_diagnostic() {
    for name in haic_env::config::task_names() {
        let base = builtin_task(name).unwrap();
        let mut all = base.clone();
        for (_, g) in GROUPS {
            g.hold(&mut all);
        }
        let mut mid = base.clone();
        mid.make_mid_range();
        assert_eq!(all, mid, "{name}");
        for (g_name, g) in GROUPS {
            let mut one: TaskConfig = base.clone();
            g.hold(&mut one);
            assert_ne!(one, base, "{name}: `{g_name}` holds nothing");
        }
    }
    let d = builtin_task("default").unwrap();
    let mut delay = d.clone();
    Group::ActionDelay.hold(&mut delay);
    assert_eq!(delay.randomization.action_delay_ms, [80.0, 80.0]);
    assert_eq!(delay.randomization.kp_scale, d.randomization.kp_scale);
    assert!(delay.events.push);
    let mut push = d.clone();
    Group::Pushes.hold(&mut push);
    assert!(!push.events.push);
    assert_eq!(push.randomization, d.randomization);
    assert_eq!(
        Group::parse("pushes").unwrap().as_str(),
        "pushes",
        "names round-trip"
    );
    let e = Group::parse("delay").unwrap_err().to_string();
    assert!(e.contains("action_delay") && e.contains("`delay`"), "{e}");
}

/// Every row is the evaluation it names, episode for episode: nothing held is `haic eval` (the
/// table protocol), a group held is that evaluation with the group held, everything held is
/// `haic eval --physics nominal`; the CSV and the Markdown hold one line per row.
#[test]
fn each_row_is_the_evaluation_it_names() {
    let d = tmp("rows");
    let ck = common::tiny_run("default", &d.join("run"), 5);
    let o = Options {
        checkpoints: vec![ck.clone()],
        task: None,
        data_root: haic_env::spec::default_data_root(),
        episodes: 3,
        parallel: 2,
        seed: 4,
        threads: 1,
        out: d.join("out"),
    };
    let rows = run(&o).unwrap();
    assert_eq!(rows.len(), GROUPS.len() + 2);
    assert_eq!(rows[0].held, Held::Nothing);
    assert_eq!(rows[1].held, Held::One(Group::ActionDelay));
    assert_eq!(rows[GROUPS.len() + 1].held, Held::Everything);
    let eo = |physics| EvalOptions {
        episodes: 3,
        parallel: 2,
        seed: 4,
        threads: 1,
        physics,
        ..Default::default()
    };
    let table = evaluate(&ck, &eo(Physics::Randomized)).unwrap();
    assert_eq!(rows[0].report.per_episode, table.per_episode);
    assert_eq!(rows[0].report.physics, Physics::Randomized);
    let nominal = evaluate(&ck, &eo(Physics::Nominal)).unwrap();
    let last = &rows[GROUPS.len() + 1].report;
    assert_eq!(last.per_episode, nominal.per_episode);
    assert_eq!(last.physics, Physics::Nominal);
    for (k, (_, g)) in GROUPS.iter().enumerate() {
        let held = evaluate_edited(&ck, &eo(Physics::Randomized), &|c: &mut TaskConfig| {
            g.hold(c)
        })
        .unwrap();
        assert_eq!(
            rows[k + 1].report.per_episode,
            held.per_episode,
            "{}",
            g.as_str()
        );
    }
    let csv = std::fs::read_to_string(d.join("out/leave_one_out.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), rows.len() + 1, "{csv}");
    assert!(lines[0].starts_with("checkpoint,held,physics,episodes,success_rate"));
    assert!(lines[1].contains(",none,randomized,3,"), "{}", lines[1]);
    assert!(
        lines[2].contains(",action_delay,randomized,3,"),
        "{}",
        lines[2]
    );
    assert!(
        lines[rows.len()].contains(",all,nominal,3,"),
        "{}",
        lines[rows.len()]
    );
    let md = std::fs::read_to_string(d.join("out/leave_one_out.md")).unwrap();
    assert_eq!(md.lines().count(), rows.len() + 2, "{md}");
    assert!(md.contains("nothing (the table protocol)"), "{md}");
    assert!(md.contains("| `observation_noise` |"), "{md}");
    assert!(
        matches!(run(&Options { episodes: 0, ..o }), Err(e) if e.to_string().contains("episode"))
    );
}
