//! `[episode] fit_arms` and `[sim] wrist_contacts` (configs/push_cart_fit_arms.toml): a push_cart
//! reference our G1 can reach.

use haic_env::spec::{default_data_root, load_clip};
use haic_env::{TaskSpec, VecEnv};
use std::sync::Arc;

fn push_cart(fit: bool, wrists: bool) -> Option<TaskSpec> {
    task("push_cart", fit, wrists)
}

fn task(name: &str, fit: bool, wrists: bool) -> Option<TaskSpec> {
    let root = default_data_root();
    if !root
        .join(format!("haic-motions/{name}/motion.npz"))
        .exists()
    {
        eprintln!("skipped: no ../shared/data");
        return None;
    }
    let mut cfg = haic_env::config::load_task(name).unwrap();
    cfg.episode.fit_arms = fit;
    cfg.sim.wrist_contacts = wrists;
    let clip = load_clip(name, &cfg.clip, &root).unwrap();
    let mut spec = TaskSpec::new(name, cfg, clip).unwrap();
    spec.cfg.make_nominal();
    Some(spec)
}

/// pull_cart's clip has frames where the fit started from the previous frame's offset does not
/// converge (it took the wrists from 44.5 mm mean / 82.8 max to 141.7 / 528.5 before the retry
/// and the guard): fitted again from the clip's joints where it does not converge, and never
/// farther than the clip's own joints put a wrist, its mean error falls below 2 mm and no frame
/// gets worse.
#[test]
fn the_fit_never_moves_a_wrist_away_from_the_clip() {
    let Some(spec) = task("pull_cart", false, false) else {
        return;
    };
    let (_, rep) = haic_sim::clip_fit::fit_arms(&spec.scene, &spec.clip).unwrap();
    assert!(rep.before_mean_m > 0.03, "{rep:?}");
    assert!(rep.after_mean_m < 2e-3, "{rep:?}");
    assert!(rep.after_max_m <= rep.before_max_m, "{rep:?}");
}

/// The fit moves only the eight commanded arm joints (and their velocities), and brings our
/// wrists from the measured 4–6 cm to under a millimetre of the clip's; body targets stay.
#[test]
fn fitted_arms_put_our_wrists_where_the_clip_stores_them() {
    let (Some(a), Some(b)) = (push_cart(false, false), push_cart(true, false)) else {
        return;
    };
    let (ca, cb) = (a.clip.parts(), b.clip.parts());
    assert_eq!(ca.body_pos_w, cb.body_pos_w);
    assert_eq!(ca.body_quat_w, cb.body_quat_w);
    let arm = [15, 16, 17, 18, 22, 23, 24, 25];
    let jn = a.clip.num_joints();
    let mut moved = 0.0f64;
    for t in 0..a.clip.num_frames() {
        for j in 0..jn {
            let (x, y) = (ca.joint_pos[t * jn + j], cb.joint_pos[t * jn + j]);
            if arm.contains(&j) {
                moved = moved.max((x - y).abs());
            } else {
                assert_eq!(x, y, "frame {t} joint {j} is not an arm joint");
                assert_eq!(ca.joint_vel[t * jn + j], cb.joint_vel[t * jn + j]);
            }
        }
    }
    assert!(moved > 0.05, "the arms moved: {moved} rad");
    let (_, rep) = haic_sim::clip_fit::fit_arms(&a.scene, &a.clip).unwrap();
    assert!(
        rep.before_mean_m > 0.03 && rep.before_max_m < 0.08,
        "{rep:?}"
    );
    assert!(rep.after_mean_m < 1e-3 && rep.after_max_m < 2e-3, "{rep:?}");
}

/// Reset into the pushing phase (frame 150) with the fitted reference and the reference as
/// action: with the wrists counted both hands press the cart from the first steps (the wrists
/// rest on the handle bar); without, the same episode measures no hand force at all.
#[test]
fn counted_wrists_press_the_handle_of_the_fitted_reference() {
    let forces = |wrists: bool| -> Vec<[f64; 2]> {
        let spec = Arc::new(push_cart(true, wrists).unwrap());
        let mut v = VecEnv::new(spec, 1, 7, 1).unwrap();
        v.reset_all(Some(150));
        (0..10)
            .map(|_| {
                let a = v.ref_actions.clone();
                v.step(&a).unwrap();
                v.envs()[0].end_effector_forces()[0]
            })
            .collect()
    };
    if push_cart(false, false).is_none() {
        return;
    }
    let on = forces(true);
    let off = forces(false);
    assert!(on.iter().all(|f| f[0] > 1.0 && f[1] > 1.0), "{on:?}");
    assert!(off.iter().all(|f| f[0] == 0.0 && f[1] == 0.0), "{off:?}");
}
