//! Hand-worked resampling cases.

use super::*;
use crate::motion::{FloatDtype, MotionParts};
use crate::robot::{JOINT_NAMES, NUM_JOINTS, NUM_TRACKED_BODIES, TRACKED_BODY_NAMES};

const B: usize = NUM_TRACKED_BODIES;
const J: usize = NUM_JOINTS;

/// A robot-only clip whose frame `t` has every body at x = 10·t, joints at 0.1·t, linear
/// velocity x = t, joint velocity −t, body quaternions `quats[t]` and `object_contact` `t % 2`.
fn clip(fps: f64, quats: &[Quat]) -> MotionClip {
    let t_n = quats.len();
    let f = |t: usize| t as f64;
    let parts = MotionParts {
        fps,
        body_names: TRACKED_BODY_NAMES.iter().map(|s| s.to_string()).collect(),
        joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
        num_frames: t_n,
        body_pos_w: (0..t_n * B).map(|i| [10.0 * f(i / B), 0.0, 1.0]).collect(),
        body_quat_w: (0..t_n * B).map(|i| quats[i / B]).collect(),
        body_lin_vel_w: (0..t_n * B).map(|i| [f(i / B), 0.0, 0.0]).collect(),
        body_ang_vel_w: vec![[0.0; 3]; t_n * B],
        joint_pos: (0..t_n * J).map(|i| 0.1 * f(i / J)).collect(),
        joint_vel: (0..t_n * J).map(|i| -f(i / J)).collect(),
        object_contact_cols: 1,
        object_contact: (0..t_n).map(|t| (t % 2) as f64).collect(),
        body_contact: None,
        feet_contact: Some((0..t_n * 2).map(|i| ((i / 2) % 2) as f64).collect()),
        object_points: None,
        extra_meta: Default::default(),
        extra_arrays: Default::default(),
        dtype: FloatDtype::F32,
    };
    MotionClip::from_parts(parts).unwrap()
}

const ID: Quat = [1.0, 0.0, 0.0, 0.0];

fn rot_z(angle: f64) -> Quat {
    [(angle / 2.0).cos(), 0.0, 0.0, (angle / 2.0).sin()]
}

fn close(a: &[f64], b: &[f64]) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() < 1e-12, "{a:?} vs {b:?}");
    }
}

#[test]
fn slerp_of_known_quaternions() {
    let h = std::f64::consts::FRAC_PI_2;
    // Identity to 90° about z: halfway is 45° about z, a quarter is 22.5°.
    close(&slerp(ID, rot_z(h), 0.5), &rot_z(h / 2.0));
    close(&slerp(ID, rot_z(h), 0.25), &rot_z(h / 4.0));
    close(&slerp(ID, rot_z(h), 0.0), &ID);
    close(&slerp(ID, rot_z(h), 1.0), &rot_z(h));
    // The shortest arc: −q is the same rotation, so the path is the same 45°.
    let neg = rot_z(h).map(|x| -x);
    close(&slerp(ID, neg, 0.5), &rot_z(h / 2.0));
    // 180° about x from the identity: halfway is 90° about x.
    let s = std::f64::consts::FRAC_1_SQRT_2;
    close(&slerp(ID, [0.0, 1.0, 0.0, 0.0], 0.5), &[s, s, 0.0, 0.0]);
    // Equal quaternions stay put.
    close(&slerp(rot_z(0.3), rot_z(0.3), 0.7), &rot_z(0.3));
}

#[test]
fn two_frames_at_25_fps_give_their_midpoint_at_50() {
    let h = std::f64::consts::FRAC_PI_2;
    let c = clip(25.0, &[ID, rot_z(h)]).resample(CONTROL_FPS).unwrap();
    assert_eq!(c.num_frames(), 3);
    assert_eq!(c.fps(), 50.0);
    assert_eq!(c.resampled_from(), Some((25.0, 2)));
    // Frame 1 is at 0.02 s, halfway between the source's frames (0 and 0.04 s).
    close(&c.body_pos_w(1)[5], &[5.0, 0.0, 1.0]);
    close(&c.body_quat_w(1)[5], &rot_z(h / 2.0));
    close(&c.body_lin_vel_w(1)[0], &[0.5, 0.0, 0.0]);
    close(&c.joint_pos(1)[..3], &[0.05; 3]);
    close(&c.joint_vel(1)[..1], &[-0.5]);
    // Contacts by nearest frame (a half rounds up): 0, 1, 1.
    assert_eq!([0, 1, 2].map(|t| c.object_contact(t)[0]), [0.0, 1.0, 1.0]);
    assert_eq!(c.feet_contact(1), Some(&[1.0, 1.0][..]));
    // The ends are the source's frames.
    close(&c.body_pos_w(2)[0], &[10.0, 0.0, 1.0]);
    close(&c.body_quat_w(2)[0], &rot_z(h));
    close(&c.body_quat_w(0)[0], &ID);
}

#[test]
fn thirty_fps_to_fifty_reads_at_three_fifths_of_a_frame() {
    // 4 frames at 30 fps span 0.1 s: 6 frames at 50 fps, reading source positions 0, 0.6, 1.2, …, 3.
    let c = clip(30.0, &[ID; 4]).resample(CONTROL_FPS).unwrap();
    assert_eq!(c.num_frames(), 6);
    let x: Vec<f64> = (0..6).map(|t| c.body_pos_w(t)[0][0]).collect();
    close(&x, &[0.0, 6.0, 12.0, 18.0, 24.0, 30.0]);
    // Nearest: 0, 1 (0.6), 1 (1.2), 2 (1.8), 2 (2.4), 3.
    let oc: Vec<f64> = (0..6).map(|t| c.object_contact(t)[0]).collect();
    assert_eq!(oc, [0.0, 1.0, 1.0, 0.0, 0.0, 1.0]);
    // 120 fps → 50: 13 frames (0.1 s) → 6 frames, every 2.4 source frames.
    let c = clip(120.0, &[ID; 13]).resample(CONTROL_FPS).unwrap();
    assert_eq!(c.num_frames(), 6);
    close(
        &[c.body_pos_w(1)[0][0], c.body_pos_w(5)[0][0]],
        &[24.0, 120.0],
    );
}

#[test]
fn fifty_fps_is_untouched() {
    let a = clip(50.0, &[ID, rot_z(0.2), rot_z(0.4)]);
    let b = a.clone().at_control_rate().unwrap();
    assert_eq!(a, b);
    assert_eq!(b.resampled_from(), None);
}

#[test]
fn rates_outside_the_range_are_refused_naming_fps_and_the_range() {
    // 10 frames at 1000 fps last 9 ms: one frame at 50 fps.
    let e = clip(1000.0, &[ID; 10])
        .resample(CONTROL_FPS)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("field `fps`") && e.contains("(0.000045, 450]") && e.contains("1000"),
        "{e}"
    );
    // 10 frames at 10⁻⁶ fps: 4.5·10⁸ frames at 50.
    let e = clip(1e-6, &[ID; 10])
        .resample(CONTROL_FPS)
        .unwrap_err()
        .to_string();
    assert!(e.contains("field `fps`") && e.contains("10000000"), "{e}");
    // One frame cannot be resampled.
    let e = clip(30.0, &[ID])
        .resample(CONTROL_FPS)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("field `fps`") && e.contains("at least 2 frames"),
        "{e}"
    );
    // The edge: 450 fps gives exactly 2 frames.
    assert_eq!(
        clip(450.0, &[ID; 10])
            .resample(CONTROL_FPS)
            .unwrap()
            .num_frames(),
        2
    );
    assert_eq!(accepted_fps_range(10, 50.0), (0.000045, 450.0));
}

#[test]
fn a_resampled_clip_saves_and_loads_with_its_source_rate() {
    let dir = std::env::temp_dir().join(format!("haic_resample_{}", std::process::id()));
    let c = clip(25.0, &[ID, rot_z(1.0)]).resample(CONTROL_FPS).unwrap();
    c.save(&dir).unwrap();
    let back = MotionClip::load(&dir).unwrap();
    assert_eq!(back.resampled_from(), Some((25.0, 2)));
    assert_eq!(back.num_frames(), 3);
    let _ = std::fs::remove_dir_all(&dir);
}
