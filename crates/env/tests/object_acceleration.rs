//! The world-model target's object accelerations are finite differences of the object's
//! world-frame velocity over one control step, `(v_t − v_{t−1}) / 0.02 s`, rotated into the
//! current root frame (not MuJoCo's `cacc`). Checked against the same difference taken here,
//! independently, from the recorded episode (velocities and root orientation of every frame),
//! with our own rotation code.
//!
//! The episode starts while the robot carries the box and runs with zero actions (default pose:
//! the arms open), so the box is dropped and hits the ground: large, changing accelerations.

use std::sync::Arc;

use haic_core::contract::CONTROL_HZ;
use haic_env::spec::default_data_root;
use haic_env::{Env, TaskSpec};

/// `Rᵀ(q) v` for a unit quaternion `[w, x, y, z]`, written out from the rotation matrix.
fn rotate_into(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let [w, x, y, z] = q;
    let r = [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ];
    [0, 1, 2].map(|j| r[0][j] * v[0] + r[1][j] * v[1] + r[2][j] * v[2])
}

#[test]
fn object_accelerations_are_the_control_step_difference_of_the_recorded_velocities() {
    let spec = Arc::new(TaskSpec::builtin("default", &default_data_root()).unwrap());
    let clip = &spec.clip;
    let grasp = (0..clip.num_frames())
        .find(|&t| clip.object_contact(t)[0] > 0.5)
        .expect("the default clip grasps the box");
    let start = grasp + 40;
    assert!(start + 50 < clip.num_frames());
    let boxi = spec
        .objects
        .iter()
        .position(|o| o.asset.is_dynamic())
        .expect("a dynamic object");
    let stat = spec
        .objects
        .iter()
        .position(|o| !o.asset.is_dynamic())
        .expect("the platform");
    let n_obj = spec.objects.len();

    let l = &spec.layout;
    let (mut p, mut q, mut w) = (
        vec![0f32; l.policy.dim()],
        vec![0f32; l.privileged.dim()],
        vec![0f32; l.world_model.dim()],
    );
    assert_eq!(w.len(), 21 * n_obj);
    let mut env = Env::new(spec.clone(), 3);
    env.set_recording(true);
    env.reset(Some(start), &mut p, &mut q, &mut w);
    // World-model rows of the episode, frame 0 (reset) first; the final step's row belongs to
    // the next episode (auto-reset) and is not kept.
    let mut rows = vec![w.clone()];
    let zeros = [0f32; 23];
    for _ in 0..250 {
        let (_, _, _, info) = env.step(&zeros, &mut p, &mut q, &mut w);
        if info.is_some() {
            break;
        }
        rows.push(w.clone());
    }
    let rec = env
        .take_record()
        .expect("the episode ended within 250 steps");
    assert!((rec.dt() - 1.0 / CONTROL_HZ).abs() < 1e-12 && (rec.dt() - 0.02).abs() < 1e-12);
    let frames = rec.actual();
    assert_eq!(
        frames.len(),
        rows.len() + 1,
        "one record frame per row, plus the final step"
    );
    assert!(rows.len() >= 20, "episode of {} steps", rows.len());

    let entry = |row: &[f32], obj: usize, at: usize| -> [f64; 3] {
        [0, 1, 2].map(|k| row[21 * obj + at + k] as f64)
    };
    let close = |got: [f64; 3], want: [f64; 3], what: &str, t: usize| {
        for k in 0..3 {
            let tol = 1e-5 * (1.0 + want[k].abs());
            assert!(
                (got[k] - want[k]).abs() <= tol,
                "step {t} {what}[{k}]: target {} vs finite difference {}",
                got[k],
                want[k]
            );
        }
    };
    // Reset: no previous velocity, both accelerations are zero.
    assert_eq!(entry(&rows[0], boxi, 15), [0.0; 3]);
    assert_eq!(entry(&rows[0], boxi, 18), [0.0; 3]);
    let mut max_lin = 0.0f64;
    let mut max_ang = 0.0f64;
    for t in 1..rows.len() {
        let (now, before) = (&frames[t], &frames[t - 1]);
        let root = now.body_quat[0];
        // The record's velocity at this frame is the one in the target (same snapshot).
        close(
            entry(&rows[t], boxi, 9),
            rotate_into(root, now.object_lin_vel[0]),
            "lin vel",
            t,
        );
        close(
            entry(&rows[t], boxi, 12),
            rotate_into(root, now.object_ang_vel[0]),
            "ang vel",
            t,
        );
        let fd = |a: [f64; 3], b: [f64; 3]| [0, 1, 2].map(|k| (a[k] - b[k]) / rec.dt());
        let lin = rotate_into(root, fd(now.object_lin_vel[0], before.object_lin_vel[0]));
        let ang = rotate_into(root, fd(now.object_ang_vel[0], before.object_ang_vel[0]));
        close(entry(&rows[t], boxi, 15), lin, "lin acc", t);
        close(entry(&rows[t], boxi, 18), ang, "ang acc", t);
        max_lin = max_lin.max(lin.iter().map(|x| x.abs()).fold(0.0, f64::max));
        max_ang = max_ang.max(ang.iter().map(|x| x.abs()).fold(0.0, f64::max));
        // The static platform never accelerates.
        for at in [15, 18] {
            assert!(
                entry(&rows[t], stat, at).iter().all(|x| x.abs() < 1e-6),
                "platform acc at step {t}"
            );
        }
    }
    assert!(
        max_lin > 2.0 && max_ang > 1.0,
        "the dropped box accelerates (max {max_lin} m/s², {max_ang} rad/s²)"
    );
}
