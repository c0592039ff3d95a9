//! Contacts: the contact forces of a step's snapshot, from MuJoCo's contact list
//! ([`contact_forces`]), and the end effectors the clip labels in contact with their distance to
//! the contact target and their force ([`labelled_contacts`], [`contact_lost`]): what the contact
//! reward (Eq. 6–8) and the contact-lost termination read.

use crate::snapshot::Snapshot;
use crate::spec::TaskSpec;
use haic_core::contract::contact_mask;
use haic_core::math::{add, norm, quat_rotate, quat_rotate_inv, sub};
use haic_core::robot::NUM_TRACKED_BODIES;
use haic_sim::mujoco_rs::prelude::*;

/// Per end effector of dynamic object `o` at clip frame `t` in state `s`: where the clip labels it
/// in contact ([`contact_mask`]), its distance to its contact target (Eq. 7: the reference end
/// effector's position on the object, carried by the object's simulated pose), m, and its contact
/// force on the object, N; `None` where it is not labelled. What the contact reward (Eq. 6–8) and
/// the contact-lost termination read.
pub(crate) fn labelled_contacts(
    spec: &TaskSpec,
    s: &Snapshot,
    o: &crate::spec::TaskObject,
    t: usize,
) -> [Option<(f64, f64)>; 2] {
    let mask = contact_mask(&spec.clip, &o.reference(), t);
    let (rp, rq) = (spec.clip.body_pos_w(t), spec.clip.body_quat_w(t));
    let cb = NUM_TRACKED_BODIES + o.index;
    [0, 1].map(|e| {
        (mask[e] != 0.0).then(|| {
            let eef = o.eef_tracked[e];
            let on_obj = quat_rotate_inv(rq[cb], sub(rp[eef], rp[cb]));
            let target = add(quat_rotate(s.obj_quat[o.index], on_obj), s.obj_pos[o.index]);
            (norm(sub(s.body_pos[eef], target)), s.eef_force[o.index][e])
        })
    })
}

/// Whether an end effector that the clip labels in contact at clip frame `t` in state `s` is farther
/// than `max_dist_m` from its contact target (the reference end effector's position on the
/// object, carried by the object's current pose: the contact reward's target, Eq. 7) or
/// presses its object with less than `min_force_n` newtons.
pub(crate) fn contact_lost(
    spec: &TaskSpec,
    s: &Snapshot,
    t: usize,
    max_dist_m: f64,
    min_force_n: f64,
) -> bool {
    spec.objects
        .iter()
        .filter(|o| o.asset.is_dynamic())
        .flat_map(|o| labelled_contacts(spec, s, o, t))
        .flatten()
        .any(|(d, f)| d > max_dist_m || f < min_force_n)
}

/// Fills the contact forces of `s` from `data`'s contacts (the last substep's): per foot from
/// anything and from the ground and terrain only, per object end effector, whether a foot is on
/// the skateboard, and which feet are grounded.
pub(crate) fn contact_forces(data: &MjData<Box<MjModel>>, spec: &TaskSpec, s: &mut Snapshot) {
    let r = &spec.scene.scene.robot;
    s.foot_force = [0.0; 2];
    s.foot_ground_force = [0.0; 2];
    s.on_board = false;
    for f in s.eef_force.iter_mut() {
        *f = [0.0; 2];
    }
    let support_only = spec.cfg.sim.board_support_contacts;
    let ncon = data.ffi().ncon as usize;
    for c in 0..ncon {
        let con = &data.contact()[c];
        let (g1, g2) = (con.geom[0] as usize, con.geom[1] as usize);
        let fv = data.contact_force(c);
        let f = norm([fv[0], fv[1], fv[2]]);
        let normal = [con.frame[0], con.frame[1], con.frame[2]];
        for k in 0..2 {
            let fg = r.foot_geoms[k];
            if g1 == fg || g2 == fg {
                s.foot_force[k] += f;
                let other = if g1 == fg { g2 } else { g1 };
                if !spec.dynamic_geoms.contains(&other) {
                    s.foot_ground_force[k] += f;
                }
            }
        }
        for (i, o) in spec.objects.iter().enumerate() {
            let og = &spec.scene.objects[i].geoms;
            for e in 0..2 {
                let eg = o.eef_geoms[e];
                let ex = o.eef_extra_geoms[e];
                let is_eef = |g: usize| g == eg || ex == Some(g);
                if (is_eef(g1) && og.contains(&g2)) || (is_eef(g2) && og.contains(&g1)) {
                    let board = o.asset == haic_sim::scene::Asset::Skateboard;
                    if board && support_only && !board_supports(normal, is_eef(g1)) {
                        continue;
                    }
                    s.eef_force[i][e] += f;
                    s.on_board |= board;
                }
            }
        }
    }
    // "Grounded": ground or terrain contact only (not a foot on the skateboard or a box).
    s.foot_contact = [s.foot_ground_force[0] > 1.0, s.foot_ground_force[1] > 1.0];
}

/// Whether a contact between a foot and the skateboard holds the foot up: the direction from
/// board to foot within 60° of world up (`[sim] board_support_contacts`). `normal` is the
/// contact frame's first row, which MuJoCo points from the contact's first geom to its second;
/// `foot_first` says whether the foot is that first geom.
pub(crate) fn board_supports(normal: [f64; 3], foot_first: bool) -> bool {
    let up = if foot_first { -normal[2] } else { normal[2] };
    up > 0.5
}

#[cfg(test)]
mod tests {
    use super::board_supports;

    #[test]
    fn a_board_below_the_foot_supports_it_and_one_above_or_beside_does_not() {
        // Foot first: the normal points from the foot to the board, down when the board is below.
        assert!(board_supports([0.0, 0.0, -1.0], true));
        assert!(!board_supports([0.0, 0.0, 1.0], true));
        // Board first: the normal points from the board to the foot.
        assert!(board_supports([0.0, 0.0, 1.0], false));
        assert!(!board_supports([0.0, 0.0, -1.0], false));
        // 45° from vertical (cos 0.707) is support; 70° (cos 0.342) and the deck's edge are not.
        let s = std::f64::consts::FRAC_1_SQRT_2;
        assert!(board_supports([s, 0.0, s], false));
        let a = 70f64.to_radians();
        assert!(!board_supports([a.sin(), 0.0, a.cos()], false));
        assert!(!board_supports([0.0, 1.0, 0.0], false));
    }
}
