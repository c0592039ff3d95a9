//! board6's foot under the deck (needs ../shared/data for board6's clip):
//! `[sim] board_support_contacts` — a foot that stands on the deck still counts as in contact
//! under the support rule, which is off unless a task sets it (the rule's geometry is tested by
//! hand values in `contacts.rs`) — and `[sim] ankle_colliders`, built only when asked.

use haic_env::spec::{default_data_root, load_clip};
use haic_env::{TaskSpec, VecEnv};
use std::sync::Arc;

fn board6(support: bool) -> Option<Arc<TaskSpec>> {
    let root = default_data_root();
    if !root.join("haic-motions/board6/motion.npz").exists() {
        eprintln!("skipped: no ../shared/data");
        return None;
    }
    let mut cfg = haic_env::config::load_task("board6").unwrap();
    cfg.make_mid_range();
    cfg.sim.board_support_contacts = support;
    let clip = load_clip("board6", &cfg.clip, &root).unwrap();
    Some(Arc::new(TaskSpec::new("board6", cfg, clip).unwrap()))
}

#[test]
fn a_foot_on_the_deck_counts_under_the_support_rule_which_is_off_by_default() {
    let shipped = haic_env::config::load_task("board6").unwrap();
    assert!(!shipped.sim.board_support_contacts);
    let text = toml::to_string(&shipped).unwrap();
    assert!(!text.contains("board_support_contacts"), "{text}");
    let Some(plain) = board6(false) else {
        return;
    };
    let with_rule = board6(true).unwrap();
    assert!(toml::to_string(&with_rule.cfg)
        .unwrap()
        .contains("board_support_contacts = true"));
    // Frame 200: the clip's right foot rides the deck (labelled from about frame 130). From the
    // clip's state, on the reference's actions, the foot presses the deck from above, and the
    // rule counts that force as before: the two runs are the same physics.
    let mut forces = Vec::new();
    for spec in [plain, with_rule] {
        let mut v = VecEnv::new(spec, 1, 3, 1).unwrap();
        v.reset_all(Some(200));
        let mut f = Vec::new();
        for _ in 0..10 {
            let a = v.ref_actions.clone();
            v.step(&a).unwrap();
            f.push(v.envs()[0].end_effector_forces()[0][1]);
        }
        forces.push(f);
    }
    let touching = forces[1].iter().filter(|&&f| f > 1.0).count();
    assert!(touching >= 8, "{:?}", forces[1]);
    assert_eq!(forces[0], forces[1]);
}

/// `[sim] ankle_colliders`: the compiled model gets a 3 cm sphere at each ankle-pitch joint, and
/// only when the task asks (the shipped tasks' models and resolved configurations are unchanged).
#[test]
fn ankle_colliders_are_built_only_when_the_task_asks() {
    use haic_sim::mujoco_rs::prelude::*;
    let root = default_data_root();
    if !root.join("haic-motions/board6/motion.npz").exists() {
        eprintln!("skipped: no ../shared/data");
        return;
    }
    for on in [false, true] {
        let mut cfg = haic_env::config::load_task("board6").unwrap();
        cfg.sim.ankle_colliders = on;
        let text = toml::to_string(&cfg).unwrap();
        assert_eq!(text.contains("ankle_colliders = true"), on, "{text}");
        let clip = load_clip("board6", &cfg.clip, &root).unwrap();
        let spec = TaskSpec::new("board6", cfg, clip).unwrap();
        let m = &spec.scene.scene.model;
        for side in ["left", "right"] {
            let g = m.name_to_id(MjtObjBase::mjOBJ_GEOM, &format!("{side}_ankle_collision"));
            match g {
                None => assert!(!on, "{side}: no ankle collider"),
                Some(g) => {
                    assert!(on, "{side}: an ankle collider the task did not ask for");
                    let body =
                        m.name_to_id(MjtObjBase::mjOBJ_BODY, &format!("{side}_ankle_pitch_link"));
                    assert_eq!(Some(m.geom_bodyid()[g] as usize), body);
                    assert!((m.geom_size()[g][0] - 0.03).abs() < 1e-12);
                }
            }
        }
    }
}
