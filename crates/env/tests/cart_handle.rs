//! `[sim] cart_handle_x_m`: the cart's handle bar moved along the deck in a task's scene, and a
//! value off the deck refused naming the field (needs ../shared/data for pull_cart's clip).

use haic_env::spec::{default_data_root, load_clip};
use haic_env::TaskSpec;
use haic_sim::mujoco_rs::prelude::*;

fn pull_cart(x: Option<f64>) -> Option<Result<TaskSpec, haic_env::EnvError>> {
    let root = default_data_root();
    if !root.join("haic-motions/pull_cart/motion.npz").exists() {
        eprintln!("skipped: no ../shared/data");
        return None;
    }
    let mut cfg = haic_env::config::load_task("pull_cart").unwrap();
    cfg.sim.cart_handle_x_m = x;
    let clip = load_clip("pull_cart", &cfg.clip, &root).unwrap();
    Some(TaskSpec::new("pull_cart", cfg, clip))
}

fn handle_x(spec: &TaskSpec) -> f64 {
    let m = &spec.scene.scene.model;
    let g = m.name_to_id(MjtObjBase::mjOBJ_GEOM, "cart_handle").unwrap();
    m.geom_pos()[g][0]
}

#[test]
fn the_task_moves_the_cart_handle_and_refuses_one_off_the_deck() {
    let Some(shipped) = pull_cart(None) else {
        return;
    };
    assert!((handle_x(&shipped.unwrap()) - 0.40).abs() < 1e-9);
    let moved = pull_cart(Some(0.31)).unwrap().unwrap();
    assert!((handle_x(&moved) - 0.31).abs() < 1e-9);
    // The resolved config says so (what config.toml and checkpoints record).
    let text = toml::to_string(&moved.cfg).unwrap();
    assert!(text.contains("cart_handle_x_m = 0.31"), "{text}");
    let e = pull_cart(Some(0.6)).unwrap().err().unwrap().to_string();
    assert!(
        e.contains("sim.cart_handle_x_m") && e.contains("0.20–0.45") && e.contains("0.6"),
        "{e}"
    );
}
