//! Fitting a clip's arm joints to its stored wrist positions (`[clip] fit_arms`): ours, not in
//! the paper or the authors' code.
//!
//! Why: the authors' clips store body positions of an upper body that our G1 model (the same as
//! their MJCF) does not reproduce from the stored joints: posed at the clip's root and joints,
//! our torso and arm bodies sit ≈ 4 cm lower and 1.5 cm back of the stored ones (push_cart frames
//! 150–400; ../shared/notes/haic-clips-measured.md: box_1 the same). The objects were recorded
//! with the stored bodies, so the clip's joints hold our hands 4 cm under the cart's handle bar.
//!
//! What: per frame, the four commanded joints of each arm (shoulder pitch, roll, yaw, elbow) are
//! moved by damped least squares until our forward kinematics puts the wrist-yaw link where the
//! clip stores it (world frame), starting from the previous frame's solution's offset (again from
//! the clip's joints where that does not converge, and the clip's joints kept where no fit is
//! closer than they are, so the fit never moves a wrist away from the clip's); the joint
//! velocities of those joints are then central differences of the fitted positions (one-sided at
//! the ends). Everything else of the clip — body positions, orientations, objects, labels — stays.

use std::sync::Arc;

use haic_core::math::{cross, norm, solve4, sub, Vec3};
use haic_core::motion::MotionClip;
use mujoco_rs::prelude::*;

use crate::clip::ClipScene;
use crate::error::SimError;

/// Commanded arm joints (canonical order) of the left and right arm.
const ARM: [[usize; 4]; 2] = [[15, 16, 17, 18], [22, 23, 24, 25]];
/// Tracked-body indices of the wrist-yaw links.
const WRIST: [usize; 2] = [20, 27];
/// Residual at which a frame's fit stops, m.
const TOL_M: f64 = 5e-4;
const MAX_ITERS: usize = 40;
const DAMPING: f64 = 1e-4;
const MAX_STEP_RAD: f64 = 0.1;
/// A frame whose fit from the previous frame's offset ends farther than this is fitted again from
/// the clip's joints, m.
const RETRY_M: f64 = 1e-3;

/// What a fit did: the wrist error before and after, m (mean and max over frames and sides), and
/// the largest joint change, rad.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitReport {
    pub before_mean_m: f64,
    pub before_max_m: f64,
    pub after_mean_m: f64,
    pub after_max_m: f64,
    pub max_change_rad: f64,
}

/// The clip with its arm joints fitted to its wrist positions in `cs` (see the module docs).
pub fn fit_arms(cs: &ClipScene, clip: &MotionClip) -> Result<(MotionClip, FitReport), SimError> {
    let model = cs.scene.model.clone();
    let mut data = MjData::new(Arc::clone(&model));
    let r = &cs.scene.robot;
    let (t_n, jn) = (clip.num_frames(), clip.num_joints());
    let mut parts = clip.parts().clone();
    let joints: [ArmJoints; 2] = {
        let (range, dof_jnt) = (model.jnt_range(), model.dof_jntid());
        ARM.map(|arm| {
            arm.map(|j| {
                let jid = dof_jnt[r.joint_qvel[j]] as usize;
                (r.joint_qpos[j], jid, range[jid][0], range[jid][1])
            })
        })
    };
    let mut offset = [[0.0f64; 4]; 2];
    let (mut before, mut after, mut bmax, mut amax, mut dmax) = (0.0, 0.0, 0.0f64, 0.0f64, 0.0f64);
    for t in 0..t_n {
        cs.pose(&mut data, clip, t);
        let target = clip.body_pos_w(t);
        let jp = clip.joint_pos(t);
        for side in 0..2 {
            let body = r.tracked_body[WRIST[side]];
            let goal = target[WRIST[side]];
            let e0 = norm(sub(goal, data.xpos()[body]));
            before += e0;
            bmax = bmax.max(e0);
            // The clip's own joints, the fit's last resort.
            let clip_q = joints[side].map(|(adr, ..)| data.qpos()[adr]);
            let warm = std::array::from_fn(|k| clip_q[k] + offset[side][k]);
            let mut e = solve_side(&mut data, &joints[side], body, goal, warm);
            if e > RETRY_M {
                // Not converged from the previous frame's offset (a jump in the clip, a joint
                // limit): again from the clip's joints, keeping the better of the two.
                let warm_q = joints[side].map(|(adr, ..)| data.qpos()[adr]);
                let cold = solve_side(&mut data, &joints[side], body, goal, clip_q);
                if cold < e {
                    e = cold;
                } else {
                    set_arm(&mut data, &joints[side], warm_q);
                }
            }
            if e > e0 {
                // Never worse than the clip: keep its joints (unclamped, as stored) where no fit
                // beats them.
                for (&(adr, ..), q) in joints[side].iter().zip(clip_q) {
                    data.qpos_mut()[adr] = q;
                }
                data.forward();
                e = e0;
            }
            after += e;
            amax = amax.max(e);
            for (k, &(adr, _, _, _)) in joints[side].iter().enumerate() {
                let j = ARM[side][k];
                let q = data.qpos()[adr];
                offset[side][k] = q - jp[j];
                dmax = dmax.max(offset[side][k].abs());
                parts.joint_pos[t * jn + j] = q;
            }
        }
    }
    let jvel = crate::default_clip::joint_velocities(&parts.joint_pos, jn, 1.0 / parts.fps);
    for t in 0..t_n {
        for j in ARM.into_iter().flatten() {
            parts.joint_vel[t * jn + j] = jvel[t * jn + j];
        }
    }
    let n = (2 * t_n) as f64;
    let report = FitReport {
        before_mean_m: before / n,
        before_max_m: bmax,
        after_mean_m: after / n,
        after_max_m: amax,
        max_change_rad: dmax,
    };
    let fitted = MotionClip::from_parts(parts)?;
    Ok((fitted, report))
}

/// One arm's joints `(qpos address, joint id, lower, upper limit)`, canonical arm order.
type ArmJoints = [(usize, usize, f64, f64); 4];

/// Writes an arm's four joint positions (clamped to their limits, where the joint has them) and
/// runs the forward kinematics.
fn set_arm(data: &mut MjData<Arc<MjModel>>, joints: &ArmJoints, q: [f64; 4]) {
    for (k, &(adr, _, lo, hi)) in joints.iter().enumerate() {
        data.qpos_mut()[adr] = if lo < hi { q[k].clamp(lo, hi) } else { q[k] };
    }
    data.forward();
}

/// Damped least squares from `start`: moves the arm's four joints until the wrist body `body`
/// is within [`TOL_M`] of `goal` (world frame, m) or [`MAX_ITERS`] steps have run, each step at
/// most [`MAX_STEP_RAD`] per joint and clamped to the joint limits. Leaves the solution in `data`
/// (forward kinematics current) and returns the remaining wrist error, m. The two arms are
/// independent chains below the torso, so each is solved alone.
fn solve_side(
    data: &mut MjData<Arc<MjModel>>,
    joints: &ArmJoints,
    body: usize,
    goal: Vec3,
    start: [f64; 4],
) -> f64 {
    set_arm(data, joints, start);
    for _ in 0..MAX_ITERS {
        let p: Vec3 = data.xpos()[body];
        let e = sub(goal, p);
        if norm(e) < TOL_M {
            break;
        }
        let mut jac = [[0.0f64; 3]; 4];
        for (k, &(_, jid, _, _)) in joints.iter().enumerate() {
            jac[k] = cross(data.xaxis()[jid], sub(p, data.xanchor()[jid]));
        }
        let mut a = [[0.0f64; 4]; 4];
        let mut b = [0.0f64; 4];
        for k in 0..4 {
            b[k] = jac[k][0] * e[0] + jac[k][1] * e[1] + jac[k][2] * e[2];
            for l in 0..4 {
                a[k][l] = jac[k][0] * jac[l][0] + jac[k][1] * jac[l][1] + jac[k][2] * jac[l][2];
            }
            a[k][k] += DAMPING;
        }
        let dq = solve4(a, b);
        let q = std::array::from_fn(|k| {
            data.qpos()[joints[k].0] + dq[k].clamp(-MAX_STEP_RAD, MAX_STEP_RAD)
        });
        set_arm(data, joints, q);
    }
    norm(sub(goal, data.xpos()[body]))
}
