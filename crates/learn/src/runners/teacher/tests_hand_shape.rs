//! Unit test of [`super`]'s `--override hand_shape`: a resume onto the other hand colliders.

use super::tests::{cfg, tmp};
use super::*;
use crate::checkpoint::LoadedCheckpoint;

/// `--override hand_shape=box`: fresh episodes, recorded with the value it replaced, carried by
/// later checkpoints (a plain resume keeps the boxes); an unknown shape is refused.
#[test]
fn a_resume_can_switch_the_hands_to_boxes_and_records_it() {
    let d = tmp("hands");
    train(cfg(&d, 2), &mut |_| {}).unwrap();
    let mut again = cfg(&tmp("unused_hands"), 3);
    again.resume = Some(d.clone());
    again.overrides = vec![("hand_shape".into(), "sphere".into())];
    let e = Trainer::new(&again).err().unwrap().to_string();
    assert!(
        e.contains("hand_shape=sphere") && e.contains("`box`"),
        "{e}"
    );
    again.overrides = vec![("hand_shape".into(), "box".into())];
    train(again.clone(), &mut |_| {}).unwrap();
    let meta = LoadedCheckpoint::open(&d).unwrap().meta;
    assert_eq!(
        (
            meta.state.iteration,
            meta.task_config.sim.hand_shape.as_str()
        ),
        (3, "box")
    );
    let r = meta.run.unwrap().resumes;
    assert_eq!((r.len(), r[0].at_iteration, r[0].exact), (1, 2, false));
    let o = &r[0].overrides[0];
    let o = (o.key.as_str(), o.from.as_str(), o.to.as_str());
    assert_eq!(o, ("hand_shape", "capsule", "box"));
    (again.overrides, again.iterations) = (Vec::new(), Some(4));
    assert_eq!(
        Trainer::new(&again).unwrap().spec().cfg.sim.hand_shape,
        "box"
    );
    std::fs::remove_dir_all(d).ok();
}
