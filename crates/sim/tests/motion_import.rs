//! LAFAN1-style CSVs made from the embedded default clip (its pelvis pose as x y z w, its joints
//! in the CSV's order) and imported by forward kinematics: at the clip's own 50 fps the import
//! reproduces it; at 30 and 120 fps, resampled back to 50, it stays within the interpolation
//! error asserted below.

use haic_core::lafan1_csv::{format_row, parse, RobotFrame};
use haic_core::math::{distance, quat_angle_distance};
use haic_core::motion::MotionClip;
use haic_core::robot::{NUM_JOINTS, NUM_TRACKED_BODIES};
use haic_sim::motion_import::clip_from_robot_frames;
use std::path::Path;

/// The CSV text of `clip`'s robot: one row per frame.
fn csv_of(clip: &MotionClip) -> String {
    let mut text = String::new();
    for t in 0..clip.num_frames() {
        let f = RobotFrame {
            root_pos: clip.body_pos_w(t)[0],
            root_quat: clip.body_quat_w(t)[0],
            joints: std::array::from_fn(|j| clip.joint_pos(t)[j]),
        };
        text.push_str(&format_row(&f));
        text.push('\n');
    }
    text
}

/// Largest body-position (m), body-orientation (rad) and joint (rad) error of `b` against `a`
/// over `b`'s frames and the 28 robot bodies.
fn max_errors(a: &MotionClip, b: &MotionClip) -> (f64, f64, f64) {
    let (mut p, mut q, mut j) = (0.0f64, 0.0f64, 0.0f64);
    for t in 0..b.num_frames() {
        for k in 0..NUM_TRACKED_BODIES {
            p = p.max(distance(a.body_pos_w(t)[k], b.body_pos_w(t)[k]));
            q = q.max(quat_angle_distance(
                a.body_quat_w(t)[k],
                b.body_quat_w(t)[k],
            ));
        }
        for i in 0..NUM_JOINTS {
            j = j.max((a.joint_pos(t)[i] - b.joint_pos(t)[i]).abs());
        }
    }
    (p, q, j)
}

/// Imports `text` at `fps` through a clip folder on disk (as `haic motion import` does: `<f4`),
/// loaded back and brought to 50 fps.
fn import(text: &str, fps: f64, tag: &str) -> MotionClip {
    let frames = parse(Path::new("test.csv"), text).unwrap();
    let clip = clip_from_robot_frames(&frames, fps).unwrap();
    assert_eq!(clip.num_bodies(), NUM_TRACKED_BODIES);
    let dir = std::env::temp_dir().join(format!("haic_motion_import_{tag}_{}", std::process::id()));
    clip.save(&dir).unwrap();
    let back = MotionClip::load(&dir).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(back.fps(), fps);
    back.at_control_rate().unwrap()
}

#[test]
fn a_csv_of_the_default_clip_at_50_fps_round_trips() {
    let clip = haic_sim::default_clip::generate().unwrap();
    let back = import(&csv_of(&clip), 50.0, "50");
    assert_eq!(back.num_frames(), clip.num_frames());
    assert_eq!(back.resampled_from(), None);
    let (p, q, j) = max_errors(&clip, &back);
    assert!(
        p < 1e-3 && q < 1e-3 && j < 1e-3,
        "position {p} m, orientation {q} rad, joints {j} rad"
    );
    // f4 storage: far below the bounds.
    assert!(p < 1e-5 && j < 1e-5, "position {p} m, joints {j} rad");
    // Velocities: both are central differences of the same positions.
    let mut v = 0.0f64;
    for t in 0..clip.num_frames() {
        for k in 0..NUM_TRACKED_BODIES {
            v = v.max(distance(
                clip.body_lin_vel_w(t)[k],
                back.body_lin_vel_w(t)[k],
            ));
            v = v.max(distance(
                clip.body_ang_vel_w(t)[k],
                back.body_ang_vel_w(t)[k],
            ));
        }
    }
    assert!(v < 1e-3, "velocity {v}");
    // Both feet stay planted in the default clip: labelled in contact throughout.
    assert!((0..back.num_frames()).all(|t| back.feet_contact(t) == Some(&[1.0, 1.0][..])));
}

/// Largest interpolation error allowed after 50 → `fps` → 50 fps (two linear interpolations, of
/// the default clip's smoothstep blends; lerp's error is h²/8·|x''|): body position, body
/// orientation and joint angle. Measured: 30 fps 0.14 mm, 0.40 mrad, 0.58 mrad; 120 fps
/// 0.036 mm, 0.10 mrad, 0.15 mrad.
const INTERP_POS_M: f64 = 4e-4;
const INTERP_ANGLE_RAD: f64 = 1.5e-3;

#[test]
fn csvs_at_30_and_120_fps_resample_to_the_clip_within_the_interpolation_error() {
    let clip = haic_sim::default_clip::generate().unwrap();
    for (fps, frames) in [(30.0, 299), (120.0, 299)] {
        // The default clip sampled at `fps` (every 50/fps frames), as a CSV at that rate.
        let sampled = clip.resample(fps).unwrap();
        let back = import(&csv_of(&sampled), fps, &format!("{fps}"));
        assert_eq!(back.fps(), 50.0);
        assert_eq!(back.num_frames(), frames, "{fps} fps");
        assert_eq!(back.resampled_from(), Some((fps, sampled.num_frames())));
        let (p, q, j) = max_errors(&clip, &back);
        eprintln!("{fps} fps: position {p} m, orientation {q} rad, joints {j} rad");
        assert!(
            p < INTERP_POS_M && q < INTERP_ANGLE_RAD && j < INTERP_ANGLE_RAD,
            "{fps} fps: position {p} m, orientation {q} rad, joints {j} rad"
        );
    }
}
