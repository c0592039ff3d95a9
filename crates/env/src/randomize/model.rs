//! The model writers: restoring a model copy from its base, scaling an object's subtree,
//! masses, surfaces (friction, restitution, priority) and `mj_setConst`.

use haic_sim::mujoco_rs::prelude::*;

use super::ObjectTarget;

/// MuJoCo damping ratio for a coefficient of restitution `e` (module docs), before the
/// `√d_max` correction. `e ≤ 0` → `None` (keep the base ratio).
pub fn restitution_to_dampratio(e: f64) -> Option<f64> {
    if e <= 0.0 {
        return None;
    }
    let l = e.min(1.0 - 1e-9).ln();
    Some(-l / (std::f64::consts::PI.powi(2) + l * l).sqrt())
}

/// Copies every field [`randomize`] may write from `base`.
pub(super) fn restore(model: &mut MjModel, base: &MjModel) {
    model.body_mass_mut().copy_from_slice(base.body_mass());
    model
        .body_inertia_mut()
        .copy_from_slice(base.body_inertia());
    model.body_ipos_mut().copy_from_slice(base.body_ipos());
    model.body_pos_mut().copy_from_slice(base.body_pos());
    model.geom_size_mut().copy_from_slice(base.geom_size());
    model.geom_pos_mut().copy_from_slice(base.geom_pos());
    model.geom_rbound_mut().copy_from_slice(base.geom_rbound());
    model.geom_aabb_mut().copy_from_slice(base.geom_aabb());
    model
        .geom_friction_mut()
        .copy_from_slice(base.geom_friction());
    model.geom_solref_mut().copy_from_slice(base.geom_solref());
    model
        .geom_priority_mut()
        .copy_from_slice(base.geom_priority());
    model.site_pos_mut().copy_from_slice(base.site_pos());
    model.site_size_mut().copy_from_slice(base.site_size());
    model.jnt_pos_mut().copy_from_slice(base.jnt_pos());
    model.dof_damping_mut().copy_from_slice(base.dof_damping());
    model
        .dof_frictionloss_mut()
        .copy_from_slice(base.dof_frictionloss());
    model
        .dof_armature_mut()
        .copy_from_slice(base.dof_armature());
    model.bvh_aabb_mut().copy_from_slice(base.bvh_aabb());
    *model.stat_mut() = base.stat().clone();
}

/// Scales object `o`'s subtree geometry by `s` about its pivot (module docs, *Scale*); inertia
/// gets `s²` (the mass factor is applied by the caller).
pub(super) fn scale_object(model: &mut MjModel, o: &ObjectTarget, s: f64) {
    let p = o.pivot_m;
    let root = o.root;
    // Maps a point of body b's frame.
    let tf = |b: usize, x: [f64; 3]| -> [f64; 3] {
        if b == root {
            [
                p[0] + s * (x[0] - p[0]),
                p[1] + s * (x[1] - p[1]),
                p[2] + s * (x[2] - p[2]),
            ]
        } else {
            [s * x[0], s * x[1], s * x[2]]
        }
    };
    let parents: Vec<usize> = o
        .bodies
        .iter()
        .map(|&b| model.body_parentid()[b] as usize)
        .collect();
    for (k, &b) in o.bodies.iter().enumerate() {
        if b != root {
            let bp = model.body_pos()[b];
            model.body_pos_mut()[b] = tf(parents[k], bp);
        }
        if o.asset.is_dynamic() {
            let ip = model.body_ipos()[b];
            model.body_ipos_mut()[b] = tf(b, ip);
            for v in model.body_inertia_mut()[b].iter_mut() {
                *v *= s * s;
            }
        }
        let adr = model.body_bvhadr()[b];
        let num = model.body_bvhnum()[b];
        let nstatic = model.ffi().nbvhstatic as usize;
        if adr >= 0 {
            for n in adr as usize..(adr + num) as usize {
                if n < nstatic {
                    let a = model.bvh_aabb()[n];
                    let c = tf(b, [a[0], a[1], a[2]]);
                    model.bvh_aabb_mut()[n] = [c[0], c[1], c[2], s * a[3], s * a[4], s * a[5]];
                }
            }
        }
    }
    for &g in &o.geoms {
        let b = model.geom_bodyid()[g] as usize;
        let gp = model.geom_pos()[g];
        model.geom_pos_mut()[g] = tf(b, gp);
        for v in model.geom_size_mut()[g].iter_mut() {
            *v *= s;
        }
        model.geom_rbound_mut()[g] *= s;
        for v in model.geom_aabb_mut()[g].iter_mut() {
            *v *= s;
        }
    }
    for &st in &o.sites {
        let b = model.site_bodyid()[st] as usize;
        let sp = model.site_pos()[st];
        model.site_pos_mut()[st] = tf(b, sp);
        for v in model.site_size_mut()[st].iter_mut() {
            *v *= s;
        }
    }
    for j in 0..model.ffi().njnt as usize {
        let b = model.jnt_bodyid()[j] as usize;
        if o.bodies.contains(&b) && model.jnt_type()[j] != MjtJoint::mjJNT_FREE {
            let jp = model.jnt_pos()[j];
            model.jnt_pos_mut()[j] = tf(b, jp);
        }
    }
}

/// Sets body `b`'s mass to `m`, scaling its inertia by the same factor.
pub(super) fn set_mass(model: &mut MjModel, b: usize, m: f64) {
    let m0 = model.body_mass()[b];
    if m == m0 {
        return;
    }
    let k = if m0 > 0.0 { m / m0 } else { 1.0 };
    model.body_mass_mut()[b] = m;
    for v in model.body_inertia_mut()[b].iter_mut() {
        *v *= k;
    }
}

/// Sets the sliding friction and, for `e > 0`, the restitution of geoms.
pub(super) fn set_surface(
    model: &mut MjModel,
    geoms: &[usize],
    mu: Option<f64>,
    e: Option<f64>,
    priority: Option<i32>,
) {
    for &g in geoms {
        if let Some(mu) = mu {
            model.geom_friction_mut()[g][0] = mu;
        }
        if let Some(zeta) = e.and_then(restitution_to_dampratio) {
            let sr = model.geom_solref()[g];
            if sr[0] > 0.0 && sr[1] > 0.0 {
                let dmax = model.geom_solimp()[g][1].clamp(1e-4, 1.0);
                model.geom_solref_mut()[g][1] = zeta * dmax.sqrt();
            }
        }
        if let Some(p) = priority {
            model.geom_priority_mut()[g] = p;
        }
    }
}

/// Runs `mj_setConst` on `model` through a scratch `MjData`.
pub(super) fn set_const(model: &mut MjModel) {
    let mut data = MjData::new(model);
    data.set_const();
}
