//! `[sim] hand_shape`: the hands' colliders as capsules (default) or as boxes around the
//! rubber-hand mesh (`haic_core::robot::model::HAND_BOXES`).

use haic_core::robot::model::{Shape, HAND_BOXES, HAND_COLLIDERS};
use haic_env::spec::TaskSpec;
use haic_sim::mujoco_rs::prelude::*;

fn hand_geoms(spec: &TaskSpec) -> Vec<(MjtGeomBase, [f64; 3])> {
    let m = &spec.scene.scene.model;
    spec.scene
        .scene
        .robot
        .hand_geoms
        .iter()
        .map(|&g| (m.geom_type()[g], m.geom_size()[g]))
        .collect()
}

#[test]
fn box_hands_compile_as_the_rubber_hand_boxes_and_capsules_stay_the_default() {
    let cfg = haic_env::builtin_task("default").unwrap();
    assert_eq!(cfg.sim.hand_shape, "capsule");
    let clip = haic_sim::default_clip::generate().unwrap();
    let capsules = TaskSpec::new("default", cfg.clone(), clip.clone()).unwrap();
    for (t, _) in hand_geoms(&capsules) {
        assert!(matches!(t, MjtGeomBase::mjGEOM_CAPSULE), "{t:?}");
    }
    let mut boxed = cfg.clone();
    boxed.sim.hand_shape = "box".into();
    let spec = TaskSpec::new("default", boxed.clone(), clip).unwrap();
    let m = &spec.scene.scene.model;
    for (k, (t, size)) in hand_geoms(&spec).into_iter().enumerate() {
        assert!(
            matches!(t, MjtGeomBase::mjGEOM_BOX),
            "{}: {t:?}",
            HAND_COLLIDERS[k]
        );
        let Shape::Box { center_m, half_m } = HAND_BOXES[k].shape else {
            panic!("a box")
        };
        assert_eq!(size, half_m);
        let g = spec.scene.scene.robot.hand_geoms[k];
        let pos = m.geom_pos()[g];
        for i in 0..3 {
            assert!((pos[i] - center_m[i]).abs() < 1e-12, "{pos:?} {center_m:?}");
        }
    }
    // The same number of geoms: only the two hands changed shape.
    assert_eq!(m.ffi().ngeom, capsules.scene.scene.model.ffi().ngeom);
    // The default is not written out (resolved configurations of capsule runs are unchanged);
    // `box` is, and reads back.
    let text = toml::to_string(&cfg).unwrap();
    assert!(!text.contains("hand_shape"), "{text}");
    let text = toml::to_string(&boxed).unwrap();
    let back: haic_env::config::TaskConfig = toml::from_str(&text).unwrap();
    assert_eq!(back.sim.hand_shape, "box");
}

#[test]
fn an_unknown_hand_shape_is_refused_naming_the_field_and_the_choices() {
    let mut cfg = haic_env::builtin_task("default").unwrap();
    cfg.sim.hand_shape = "sphere".into();
    let clip = haic_sim::default_clip::generate().unwrap();
    let err = TaskSpec::new("default", cfg, clip)
        .err()
        .expect("refused")
        .to_string();
    assert!(
        err.contains("sim.hand_shape")
            && err.contains("`capsule` or `box`")
            && err.contains("sphere"),
        "{err}"
    );
}
