//! Clips from robot-only motions that other tools write (root pose + 29 joints per frame, e.g.
//! Unitree's LAFAN1 CSV, [`haic_core::lafan1_csv`]): the 28 tracked bodies' world poses by MuJoCo
//! forward kinematics of our G1 ([`Scene::g1_flat`], [`Sim::set_robot_pose`]), velocities by
//! finite differences, foot-contact labels by the paper's rule. The clip keeps the source's rate
//! (a task resamples it to 50 fps when it loads it, [`haic_core::resample`]).
//!
//! * `body_pos_w`, `body_quat_w` `[T, 28, ·]`: MuJoCo's `xpos` / `xquat` of the tracked bodies;
//! * `body_lin_vel_w`, `joint_vel`: central differences `(x[t+1] − x[t−1]) / 2dt`, one-sided at
//!   the ends (as the embedded default clip, [`crate::default_clip`]);
//! * `body_ang_vel_w`: world frame, `R(q[t−1]) · log(q[t−1]* q[t+1]) / 2dt` from the neighbouring
//!   quaternions (one-sided at the ends);
//! * `object_contact` `[T, 1]`: zeros (no objects); `body_contact` absent;
//! * `feet_contact` `[T, 2]`: the ankle-roll frame below [`CheckConfig::foot_height_m`] above the
//!   floor (z = 0) and slower than [`CheckConfig::foot_speed_m_s`], with its hysteresis (the rule
//!   `haic motion check` recomputes);
//! * floats stored as `<f4`, as the HAIC clips.

use crate::clip::CheckConfig;
use crate::{Scene, Sim, SimError};
use haic_core::lafan1_csv::RobotFrame;
use haic_core::math::norm;
use haic_core::motion::{FloatDtype, MotionClip, MotionParts};
use haic_core::robot::{JOINT_NAMES, NUM_JOINTS, NUM_TRACKED_BODIES, TRACKED_BODY_NAMES};

/// The clip of `frames` at `fps` (module doc). Fails for an fps that is not finite and > 0 or no
/// frames.
pub fn clip_from_robot_frames(frames: &[RobotFrame], fps: f64) -> Result<MotionClip, SimError> {
    let scene = Scene::g1_flat()?;
    let mut sim = Sim::new(&scene);
    let t_n = frames.len();
    let b_n = NUM_TRACKED_BODIES;
    let mut body_pos = Vec::with_capacity(t_n * b_n);
    let mut body_quat = Vec::with_capacity(t_n * b_n);
    let mut joint_pos = Vec::with_capacity(t_n * NUM_JOINTS);
    for f in frames {
        sim.set_robot_pose(f.root_pos, f.root_quat, &f.joints);
        for &b in &scene.robot.tracked_body {
            body_pos.push(sim.data.xpos()[b]);
            body_quat.push(sim.data.xquat()[b]);
        }
        joint_pos.extend_from_slice(&f.joints);
    }
    let (lin, ang, jvel) =
        crate::default_clip::central_differences(&body_pos, &body_quat, &joint_pos, b_n, 1.0 / fps);
    let feet = feet_labels(&body_pos, &lin, t_n, &CheckConfig::default());
    let parts = MotionParts {
        fps,
        body_names: TRACKED_BODY_NAMES.iter().map(|s| s.to_string()).collect(),
        joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
        num_frames: t_n,
        body_pos_w: body_pos,
        body_quat_w: body_quat,
        body_lin_vel_w: lin,
        body_ang_vel_w: ang,
        joint_pos,
        joint_vel: jvel,
        object_contact_cols: 1,
        object_contact: vec![0.0; t_n],
        body_contact: None,
        feet_contact: Some(feet),
        object_points: None,
        extra_meta: Default::default(),
        extra_arrays: Default::default(),
        dtype: FloatDtype::F32,
    };
    Ok(MotionClip::from_parts(parts)?)
}

/// `[T, 2]` foot contact (left, right ankle-roll links, tracked bodies 6 and 12) on a flat floor.
fn feet_labels(pos: &[[f64; 3]], vel: &[[f64; 3]], t_n: usize, cfg: &CheckConfig) -> Vec<f64> {
    let mut out = vec![0.0; t_n * 2];
    let mut state = [false; 2];
    for t in 0..t_n {
        for (k, b) in [6usize, 12].into_iter().enumerate() {
            let (height, speed) = (
                pos[t * NUM_TRACKED_BODIES + b][2],
                norm(vel[t * NUM_TRACKED_BODIES + b]),
            );
            let on = height < cfg.foot_height_m && speed < cfg.foot_speed_m_s;
            let off = height > cfg.foot_height_m * (1.0 + cfg.hysteresis)
                || speed > cfg.foot_speed_m_s * (1.0 + cfg.hysteresis);
            if on {
                state[k] = true;
            } else if off {
                state[k] = false;
            }
            out[t * 2 + k] = state[k] as u8 as f64;
        }
    }
    out
}
