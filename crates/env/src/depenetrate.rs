//! Arm de-penetration at reset (`[episode] reset_depenetration`): ours, not in the paper or the
//! authors' code.
//!
//! Why: the authors' clips squeeze a box by interpenetration. At box_1's held frames the
//! reference hands sit 0.5–2.5 cm inside the box's side faces at the wrist origin, so our hand
//! capsules (radius 3.6 cm) start 5–8 cm inside the box, and the wrist capsules 3–5 cm inside
//! its near face. Started there, MuJoCo's contacts resolve the overlap in a few substeps with
//! forces of hundreds of newtons: the box leaves the first control step falling at 0.5 m/s and
//! slides out of the hands (measured, reference actions plus a 20 N grip, reset at frame 115).
//! PhysX, which the authors train with, caps the de-penetration velocity instead.
//!
//! What: after the reset state is written, each arm whose geoms overlap a dynamic object is
//! moved out of it by damped least squares over that arm's four commanded joints (shoulder
//! pitch, roll, yaw, elbow): every overlapping contact asks its robot-side point to move by its
//! depth sideways, away from the other hand (along the contact normal if the hands are
//! together). The object, the other joints and all velocities keep the clip's values; the PD
//! targets (the reference) stay inside the box, so the squeeze builds from the PD error from
//! zero instead of from an overlap.

use crate::env::Env;
use crate::feedforward::ARM_JOINTS;
use haic_core::math::{cross, solve4, sub, Vec3};

/// Overlap left after de-penetration that counts as touching, m (MuJoCo contacts start at 0).
pub const DEPENETRATION_TOLERANCE_M: f64 = 0.002;
/// Most Gauss-Newton iterations per reset.
pub const DEPENETRATION_MAX_ITERS: usize = 30;
/// Damping of the least-squares step, m² (regularizes a near-singular arm).
const DAMPING: f64 = 1e-3;
/// Largest joint change per iteration, rad.
const MAX_STEP_RAD: f64 = 0.05;

impl Env {
    /// The deepest overlap of each arm (0 left, 1 right) with any dynamic object at the current
    /// state, m ≥ 0, from the contacts of the last `mj_forward`.
    pub fn arm_object_penetration(&self) -> [f64; 2] {
        let mut out = [0.0f64; 2];
        for c in self.arm_object_contacts() {
            out[c.side] = out[c.side].max(-c.dist);
        }
        out
    }

    /// Moves each arm out of the dynamic objects it overlaps (see the module docs); leaves the
    /// state forwarded. A no-op, bit for bit, where nothing overlaps by more than
    /// [`DEPENETRATION_TOLERANCE_M`].
    pub fn depenetrate_arms(&mut self) {
        let r = self.spec.scene.scene.robot.clone();
        // Per arm joint: qpos address, joint id, range (lo ≥ hi = unlimited).
        let joints: [[(usize, usize, f64, f64); 4]; 2] = {
            let m = self.data.model();
            let (range, dof_jnt) = (m.jnt_range(), m.dof_jntid());
            [0, 1].map(|s| {
                ARM_JOINTS[s].map(|j| {
                    let jid = dof_jnt[r.joint_qvel[j]] as usize;
                    (r.joint_qpos[j], jid, range[jid][0], range[jid][1])
                })
            })
        };
        for _ in 0..DEPENETRATION_MAX_ITERS {
            let contacts = self.arm_object_contacts();
            if contacts
                .iter()
                .all(|c| -c.dist <= DEPENETRATION_TOLERANCE_M)
            {
                break;
            }
            for side in 0..2 {
                // Normal equations (JᵀJ + λI) Δq = Jᵀe over this arm's four joints.
                let mut a = [[0.0f64; 4]; 4];
                let mut b = [0.0f64; 4];
                let mut any = false;
                let apart = self.hands_apart(side);
                for c in contacts
                    .iter()
                    .filter(|c| c.side == side && -c.dist > DEPENETRATION_TOLERANCE_M)
                {
                    any = true;
                    let dir = apart.unwrap_or(c.away);
                    let e: Vec3 = [dir[0] * -c.dist, dir[1] * -c.dist, dir[2] * -c.dist];
                    let mut jac = [[0.0f64; 3]; 4];
                    for (k, &(_, jid, _, _)) in joints[side].iter().enumerate() {
                        if self.body_below_joint(c.body, jid) {
                            jac[k] =
                                cross(self.data.xaxis()[jid], sub(c.pos, self.data.xanchor()[jid]));
                        }
                    }
                    for k in 0..4 {
                        b[k] += jac[k][0] * e[0] + jac[k][1] * e[1] + jac[k][2] * e[2];
                        for l in 0..4 {
                            a[k][l] += jac[k][0] * jac[l][0]
                                + jac[k][1] * jac[l][1]
                                + jac[k][2] * jac[l][2];
                        }
                    }
                }
                if !any {
                    continue;
                }
                for k in 0..4 {
                    a[k][k] += DAMPING;
                }
                let dq = solve4(a, b);
                for (k, &(adr, _, lo, hi)) in joints[side].iter().enumerate() {
                    let q = self.data.qpos()[adr] + dq[k].clamp(-MAX_STEP_RAD, MAX_STEP_RAD);
                    self.data.qpos_mut()[adr] = if lo < hi { q.clamp(lo, hi) } else { q };
                }
            }
            self.data.forward();
        }
    }

    /// The horizontal unit direction from the other hand's collider to arm `side`'s (0 left,
    /// 1 right), if the hands are more than 5 cm apart: the way out of an object squeezed between
    /// them. A deep overlap's contact normal can point out of the nearest face instead (box_1's
    /// frame 100: the right hand 9.5 cm inside would leave through the near face, not the side).
    fn hands_apart(&self, side: usize) -> Option<Vec3> {
        let h = self.spec.scene.scene.robot.hand_geoms;
        let (p, q) = (
            self.data.geom_xpos()[h[side]],
            self.data.geom_xpos()[h[1 - side]],
        );
        let d = [p[0] - q[0], p[1] - q[1], 0.0];
        let n = (d[0] * d[0] + d[1] * d[1]).sqrt();
        (n > 0.05).then(|| [d[0] / n, d[1] / n, 0.0])
    }

    /// Whether body `body` moves with joint `jid` (the joint's body is `body` or an ancestor).
    fn body_below_joint(&self, body: usize, jid: usize) -> bool {
        let m = self.data.model();
        haic_sim::robot::in_subtree(m, body, m.jnt_bodyid()[jid] as usize)
    }

    /// The current contacts between an arm's geoms (bodies below a shoulder-pitch joint) and a
    /// dynamic object's geoms.
    fn arm_object_contacts(&self) -> Vec<ArmContact> {
        let spec = &self.spec;
        let r = &spec.scene.scene.robot;
        let m = self.data.model();
        let (geom_body, dof_jnt) = (m.geom_bodyid(), m.dof_jntid());
        let shoulders = [0, 1].map(|s| dof_jnt[r.joint_qvel[ARM_JOINTS[s][0]]] as usize);
        let mut out = Vec::new();
        let ncon = self.data.ffi().ncon as usize;
        for c in 0..ncon {
            let con = &self.data.contact()[c];
            let (g1, g2) = (con.geom[0] as usize, con.geom[1] as usize);
            let is_obj = |g: usize| spec.dynamic_geoms.contains(&g);
            // The normal points from geom 1 to geom 2; the robot side moves away from the object.
            let (rg, sign) = if is_obj(g2) && !is_obj(g1) {
                (g1, -1.0)
            } else if is_obj(g1) && !is_obj(g2) {
                (g2, 1.0)
            } else {
                continue;
            };
            let body = geom_body[rg] as usize;
            let Some(side) = (0..2).find(|&s| self.body_below_joint(body, shoulders[s])) else {
                continue;
            };
            let n = [con.frame[0], con.frame[1], con.frame[2]];
            out.push(ArmContact {
                side,
                body,
                dist: con.dist,
                pos: con.pos,
                away: [sign * n[0], sign * n[1], sign * n[2]],
            });
        }
        out
    }
}

/// One arm–object contact: the arm, the robot body, the signed distance (m, < 0 = overlap), the
/// contact point (world) and the unit direction that takes the robot side out of the object.
struct ArmContact {
    side: usize,
    body: usize,
    dist: f64,
    pos: Vec3,
    away: Vec3,
}
