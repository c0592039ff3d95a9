//! Unit tests of [`super`]'s overrides that change the task or the action base on a resume:
//! `--override hand_shape` (the other hand colliders), `--override grip_ff` (another squeeze) and
//! `--override board_support_contacts` (the skateboard's support rule).

use super::tests::{cfg, tmp};
use super::*;
use crate::checkpoint::LoadedCheckpoint;
use std::path::Path;

/// A resume of the run in `d` to `iterations` with the one override `key=value` (its own output
/// folder, named by `tag`, stays unused: a resume writes into `d`).
fn resume_with(d: &Path, tag: &str, iterations: u64, key: &str, value: &str) -> TrainConfig {
    let mut again = cfg(&tmp(tag), iterations);
    again.resume = Some(d.to_path_buf());
    again.overrides = vec![(key.into(), value.into())];
    again
}

/// The run in `d`'s resume history as `(resumes, first resume's iteration, exact)` and the first
/// resume's first override as `(key, from, to)`.
fn first_override(d: &Path) -> ((usize, u64, bool), (String, String, String)) {
    let r = LoadedCheckpoint::open(d).unwrap().meta.run.unwrap().resumes;
    let o = &r[0].overrides[0];
    (
        (r.len(), r[0].at_iteration, r[0].exact),
        (o.key.clone(), o.from.clone(), o.to.clone()),
    )
}

/// `(key, from, to)` as owned strings, to compare with [`first_override`].
fn change(key: &str, from: &str, to: &str) -> (String, String, String) {
    (key.into(), from.into(), to.into())
}

/// `--override hand_shape=box`: fresh episodes, recorded with the value it replaced, carried by
/// later checkpoints (a plain resume keeps the boxes); an unknown shape is refused.
#[test]
fn a_resume_can_switch_the_hands_to_boxes_and_records_it() {
    let d = tmp("hands");
    train(cfg(&d, 2), &mut |_| {}).unwrap();
    let mut again = resume_with(&d, "unused_hands", 3, "hand_shape", "sphere");
    let e = Trainer::new(&again).err().unwrap().to_string();
    assert!(
        e.contains("hand_shape=sphere") && e.contains("`box`"),
        "{e}"
    );
    again.overrides = vec![("hand_shape".into(), "box".into())];
    let t = Trainer::new(&again).unwrap();
    assert_eq!(t.spec().cfg.sim.hand_shape, "box");
    drop(t);
    train(again.clone(), &mut |_| {}).unwrap();
    let meta = LoadedCheckpoint::open(&d).unwrap().meta;
    assert_eq!(
        (
            meta.state.iteration,
            meta.task_config.sim.hand_shape.as_str()
        ),
        (3, "box")
    );
    assert_eq!(
        first_override(&d),
        ((1, 2, false), change("hand_shape", "capsule", "box"))
    );
    (again.overrides, again.iterations) = (Vec::new(), Some(4));
    assert_eq!(
        Trainer::new(&again).unwrap().spec().cfg.sim.hand_shape,
        "box"
    );
    std::fs::remove_dir_all(d).ok();
}

/// `--override grip_ff=30` on a residual teacher with a 10 N grip: the saved episodes continue
/// (exact), the change is recorded as `10 → 30`, and the later checkpoints' contract (which the
/// exported policy and every evaluation read) carries 30 N; a bad force and a non-residual run are
/// refused.
#[test]
fn a_resume_can_change_the_grip_force_and_records_it() {
    let d = tmp("grip_override");
    let mut first = cfg(&d, 2);
    (first.residual_actions, first.grip_ff_n) = (true, 10.0);
    train(first, &mut |_| {}).unwrap();
    let mut again = resume_with(&d, "unused_grip", 3, "grip_ff", "-3");
    let e = Trainer::new(&again).err().unwrap().to_string();
    assert!(e.contains("grip_ff=-3") && e.contains("N ≥ 0"), "{e}");
    again.overrides = vec![("grip_ff".into(), "30".into())];
    train(again.clone(), &mut |_| {}).unwrap();
    let meta = LoadedCheckpoint::open(&d).unwrap().meta;
    assert_eq!(
        (meta.state.iteration, meta.contract.reference_grip_n),
        (3, 30.0)
    );
    assert_eq!(
        first_override(&d),
        ((1, 2, true), change("grip_ff", "10", "30"))
    );
    // A plain resume keeps the new force.
    (again.overrides, again.iterations) = (Vec::new(), Some(4));
    train(again, &mut |_| {}).unwrap();
    let meta = LoadedCheckpoint::open(&d).unwrap().meta;
    assert_eq!(
        (meta.state.iteration, meta.contract.reference_grip_n),
        (4, 30.0)
    );
    std::fs::remove_dir_all(d).ok();
    // A teacher whose actions are not residual has no reference action to squeeze with.
    let plain = tmp("grip_plain");
    train(cfg(&plain, 1), &mut |_| {}).unwrap();
    let again = resume_with(&plain, "unused_grip_plain", 2, "grip_ff", "30");
    let e = Trainer::new(&again).err().unwrap().to_string();
    assert!(e.contains("it needs a residual teacher's run"), "{e}");
    std::fs::remove_dir_all(plain).ok();
}

/// `--override board_support_contacts=true`: fresh episodes, recorded as `false → true`, carried
/// by later checkpoints; a value that is not a boolean is refused.
#[test]
fn a_resume_can_switch_on_the_board_support_rule_and_records_it() {
    let d = tmp("board_support");
    train(cfg(&d, 2), &mut |_| {}).unwrap();
    let mut again = resume_with(
        &d,
        "unused_board_support",
        3,
        "board_support_contacts",
        "yes",
    );
    let e = Trainer::new(&again).err().unwrap().to_string();
    assert!(
        e.contains("board_support_contacts=yes") && e.contains("true or false"),
        "{e}"
    );
    again.overrides = vec![("board_support_contacts".into(), "true".into())];
    train(again, &mut |_| {}).unwrap();
    let meta = LoadedCheckpoint::open(&d).unwrap().meta;
    assert!(meta.task_config.sim.board_support_contacts);
    assert_eq!(
        first_override(&d),
        (
            (1, 2, false),
            change("board_support_contacts", "false", "true")
        )
    );
    std::fs::remove_dir_all(d).ok();
}
