//! The reference part of the `policy` observation: the clip objects as it sees them, their
//! contact mask, and [`write_reference_frame`], the one writer of a frame's reference values that
//! haic-env's `Env::write_obs` (live, with observation noise) and haic-deploy's reference table
//! (precomputed, noise off) both call, so both compute every value with the same float
//! operations in the same order.

use super::terms::{reference_terms, ObsTerm};
use crate::math::{quat_rotate_inv, quat_yaw_only, sub};
use crate::motion::MotionClip;
use crate::robot::{ACTION_JOINTS, NUM_JOINTS};
use serde::{Deserialize, Serialize};

/// One clip object as the reference observation sees it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ReferenceObject {
    /// Index among the clip's object bodies (0 = first body after the robot's 28).
    pub index: usize,
    /// `object_contact` column (dynamic objects), or `None` (mask 0).
    pub contact_col: Option<usize>,
    /// Tracked-body indices (clip order) of the two end effectors.
    pub eef_tracked: [usize; 2],
    /// `body_contact` columns of the two end effectors.
    pub eef_cols: [usize; 2],
}

/// What the reference part of the observation is made of.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ReferenceLayout {
    /// Future clip frames.
    pub future_steps: Vec<usize>,
    /// Tracked-body indices of the keypoints.
    pub keypoints: Vec<usize>,
    /// The clip's objects, in clip order.
    pub objects: Vec<ReferenceObject>,
    /// Whether the canonical point clouds are in the row.
    pub point_cloud: bool,
}

impl ReferenceLayout {
    /// The reference terms of the `policy` group for this layout, in order.
    pub fn terms(&self) -> Vec<ObsTerm> {
        reference_terms(
            self.future_steps.len(),
            self.keypoints.len(),
            self.objects.len(),
            self.point_cloud,
        )
    }
}

/// Contact mask `[2]` (0/1) of object `ob`'s end effectors at clip frame `t`: 1 where the clip
/// labels the object in contact (`object_contact`) and that end effector too (`body_contact`; the
/// object's label alone when the clip has none). The mask of the contact reward (Eq. 6–8), of the
/// grip feedforward, of `haic eval --trace` and of the reference observation.
pub fn contact_mask(clip: &MotionClip, ob: &ReferenceObject, t: usize) -> [f64; 2] {
    let Some(col) = ob.contact_col else {
        return [0.0; 2];
    };
    let on = clip.object_contact(t)[col] > 0.5;
    match clip.body_contact(t) {
        Some(b) => [
            (on && b[ob.eef_cols[0]] > 0.5) as u8 as f64,
            (on && b[ob.eef_cols[1]] > 0.5) as u8 as f64,
        ],
        None => [on as u8 as f64; 2],
    }
}

/// Where [`write_reference_frame`] puts its values, in order.
pub trait ReferenceSink {
    /// One value.
    fn push(&mut self, x: f64);
    /// One coordinate of a reference contact position: where the env adds its observation noise
    /// (`noise_contact_pos`, one draw per coordinate in the order written).
    fn push_contact_pos(&mut self, x: f64) {
        self.push(x);
    }
}

/// A reference table row: each value as `f32`, contact positions without noise.
impl ReferenceSink for Vec<f32> {
    fn push(&mut self, x: f64) {
        Vec::push(self, x as f32);
    }
}

/// Writes the frame-dependent reference values of clip frame `t` (the terms `ref_phase`,
/// `ref_joint_pos_future`, `ref_body_pos_future_local` and per object `ref_contact_pos_{i}`):
/// phase `t/(T−1)`, future reference joint positions of the action joints minus
/// `default_joint_pos` (rad), future keypoint positions in the reference frame (origin under the
/// reference root at `t` with z = 0, axes by the reference root's heading; m), per object the two
/// end-effector reference positions in that frame and the two contact masks ([`contact_mask`]).
///
/// The caller checks that the clip has every body, joint and column named.
pub fn write_reference_frame(
    clip: &MotionClip,
    future_steps: &[usize],
    keypoints: &[usize],
    objects: impl IntoIterator<Item = ReferenceObject>,
    default_joint_pos: &[f64; NUM_JOINTS],
    t: usize,
    out: &mut impl ReferenceSink,
) {
    let t_n = clip.num_frames();
    out.push(t as f64 / (t_n - 1).max(1) as f64);
    for &f in future_steps {
        let jp = clip.joint_pos((t + f).min(t_n - 1));
        for &j in &ACTION_JOINTS {
            out.push(jp[j] - default_joint_pos[j]);
        }
    }
    let (rp, rq) = (clip.body_pos_w(t), clip.body_quat_w(t));
    let ref_origin = [rp[0][0], rp[0][1], 0.0];
    let ref_yaw = quat_yaw_only(rq[0]);
    for &f in future_steps {
        let bp = clip.body_pos_w((t + f).min(t_n - 1));
        for &k in keypoints {
            let l = quat_rotate_inv(ref_yaw, sub(bp[k], ref_origin));
            out.push(l[0]);
            out.push(l[1]);
            out.push(l[2]);
        }
    }
    for ob in objects {
        let mask = contact_mask(clip, &ob, t);
        for e in 0..2 {
            // The reference contact position: the end effector where the reference puts it.
            let l = quat_rotate_inv(ref_yaw, sub(rp[ob.eef_tracked[e]], ref_origin));
            for x in l {
                out.push_contact_pos(x);
            }
        }
        out.push(mask[0]);
        out.push(mask[1]);
    }
}
