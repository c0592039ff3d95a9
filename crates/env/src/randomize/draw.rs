//! The per-episode draw: [`randomize`] / [`randomize_held`] sample the table's parameters in a
//! fixed order of the random stream and write them into the model copy; [`sample_push`] draws a
//! push.

use haic_core::robot::NUM_JOINTS;
use haic_sim::mujoco_rs::prelude::*;
use haic_sim::scene::Asset;
use rand::Rng;

use super::model::{restore, scale_object, set_const, set_mass, set_surface};
use super::{DrConfig, DrTargets, DynParams, ObjectTarget};

/// A push force, N, world frame (paper: "External Perturbation / Push"): horizontal, direction
/// uniform on the circle, magnitude `U(fraction) × robot_weight_n`. The env holds it on the
/// pelvis through `xfrc_applied` for `events.push_duration_s`, at least
/// `events.push_min_interval_s` apart (`tasks/base.toml`).
pub fn sample_push(rng: &mut impl Rng, fraction: [f64; 2], robot_weight_n: f64) -> [f64; 3] {
    let frac = uniform(rng, fraction);
    let angle = rng.gen::<f64>() * std::f64::consts::TAU;
    let f = frac * robot_weight_n;
    [f * angle.cos(), f * angle.sin(), 0.0]
}

/// `U(lo, hi)`; exactly `lo` when `lo == hi`. Always draws one number.
pub(super) fn uniform(rng: &mut impl Rng, r: [f64; 2]) -> f64 {
    let u: f64 = rng.gen();
    if r[1] == r[0] {
        r[0]
    } else {
        r[0] + (r[1] - r[0]) * u
    }
}

/// Normalizes `v` over `r` to [−1, 1]; 0 when not randomized or the range is empty.
pub(super) fn norm(v: f64, r: [f64; 2], on: bool) -> f32 {
    if !on || r[1] <= r[0] {
        0.0
    } else {
        (2.0 * (v - r[0]) / (r[1] - r[0]) - 1.0) as f32
    }
}

/// Randomizes `model` (a clone of `base`, same layout) in place from `base`'s values and returns
/// what was sampled. Draws the same number of random values in the same order for any `cfg`, so
/// a given seed gives the same stream whatever the switches. See the module docs for the
/// mapping of every parameter.
///
/// # Panics
/// If `model`, `base` and `t` do not have the same numbers of bodies, geoms and dofs.
pub fn randomize(
    model: &mut MjModel,
    base: &MjModel,
    t: &DrTargets,
    cfg: &DrConfig,
    rng: &mut impl Rng,
) -> DynParams {
    randomize_held(model, base, t, cfg, rng, &[])
}

/// [`randomize`], where object `i` with `held[i]` set (in the hands at the start frame) keeps
/// its nominal scale and rest height; its scale is still drawn, so the random stream is the same.
pub fn randomize_held(
    model: &mut MjModel,
    base: &MjModel,
    t: &DrTargets,
    cfg: &DrConfig,
    rng: &mut impl Rng,
    held: &[bool],
) -> DynParams {
    for (what, a, b, c) in [
        ("nbody", model.ffi().nbody, base.ffi().nbody, t.nbody),
        ("ngeom", model.ffi().ngeom, base.ffi().ngeom, t.ngeom),
        ("nv", model.ffi().nv, base.ffi().nv, t.nv),
    ] {
        assert!(
            a as usize == c && b as usize == c,
            "randomize: {what} of model {a}, base {b}, targets {c} differ"
        );
    }
    let none;
    let cfg = if cfg.enabled {
        cfg
    } else {
        none = DrConfig::none();
        &none
    };
    restore(model, base);

    let mut raw = Vec::with_capacity(t.num_privileged());
    let mut pv = Vec::with_capacity(t.num_privileged());
    let robot_mass_kg = draw_robot_body(model, base, t, cfg, rng, &mut raw, &mut pv);
    let (joint_offset, kp_scale, kd_scale, action_delay_s) = draw_actuation(cfg, rng);

    // ----- objects
    let mut object_scale = Vec::with_capacity(t.objects.len());
    let mut object_rest_lift_m = Vec::with_capacity(t.objects.len());
    for (oi, o) in t.objects.iter().enumerate() {
        let is_held = held.get(oi).copied().unwrap_or(false);
        let scale = draw_object(model, base, t, o, cfg, rng, is_held, &mut raw, &mut pv);
        if scale != 1.0 {
            scale_object(model, o, scale);
        }
        object_scale.push(scale);
        object_rest_lift_m.push((scale - 1.0) * o.rest_depth_m);
    }
    debug_assert_eq!(raw.len(), t.num_privileged());

    set_const(model);

    DynParams {
        kp_scale,
        kd_scale,
        joint_offset,
        action_delay_s,
        robot_mass_kg,
        object_scale,
        object_rest_lift_m,
        privileged: pv,
        privileged_raw: raw,
    }
}

/// The robot's body parameters (mass scales, CoM offsets, foot friction), written into `model`;
/// their raw and normalized privileged values appended to `raw` and `pv`. Returns the robot's
/// mass, kg.
fn draw_robot_body(
    model: &mut MjModel,
    base: &MjModel,
    t: &DrTargets,
    cfg: &DrConfig,
    rng: &mut impl Rng,
    raw: &mut Vec<f64>,
    pv: &mut Vec<f32>,
) -> f64 {
    // ----- robot: mass scales
    let mut robot_mass_kg = 0.0;
    for &b in &t.robot_bodies {
        let k = uniform(rng, cfg.robot_mass_scale);
        let m0 = base.body_mass()[b];
        set_mass(model, b, m0 * k);
        robot_mass_kg += model.body_mass()[b];
        raw.push(k);
        pv.push(norm(k, cfg.robot_mass_scale, true));
    }
    // ----- robot: CoM offsets
    for &b in &t.com_bodies {
        for ax in 0..3 {
            let o = uniform(rng, cfg.robot_com_offset_m);
            if o != 0.0 {
                model.body_ipos_mut()[b][ax] += o;
            }
            raw.push(o);
            pv.push(norm(o, cfg.robot_com_offset_m, true));
        }
    }
    // ----- robot: foot friction
    let foot_range = [
        cfg.foot_static_friction[0].min(cfg.foot_dynamic_friction[0]),
        cfg.foot_static_friction[1].min(cfg.foot_dynamic_friction[1]),
    ];
    for &g in &t.foot_geoms {
        let s = uniform(rng, cfg.foot_static_friction);
        let d = uniform(rng, cfg.foot_dynamic_friction);
        let on = cfg.foot_friction_enabled;
        if on {
            set_surface(
                model,
                &[g],
                Some(s.min(d)),
                None,
                Some(t.base_max_priority + 2),
            );
        }
        let mu = model.geom_friction()[g][0];
        raw.push(mu);
        pv.push(norm(mu, foot_range, on));
    }
    robot_mass_kg
}

/// The env-side actuation parameters: joint offsets, kp and kd scales `[29]`, action delay, s.
fn draw_actuation(
    cfg: &DrConfig,
    rng: &mut impl Rng,
) -> ([f64; NUM_JOINTS], [f64; NUM_JOINTS], [f64; NUM_JOINTS], f64) {
    let mut joint_offset = [0.0; NUM_JOINTS];
    let mut kp_scale = [1.0; NUM_JOINTS];
    let mut kd_scale = [1.0; NUM_JOINTS];
    for x in joint_offset.iter_mut() {
        *x = uniform(rng, cfg.joint_pos_offset_rad);
    }
    for x in kp_scale.iter_mut() {
        *x = uniform(rng, cfg.kp_scale);
    }
    for x in kd_scale.iter_mut() {
        *x = uniform(rng, cfg.kd_scale);
    }
    let action_delay_s = uniform(rng, cfg.action_delay_ms) * 1e-3;
    (joint_offset, kp_scale, kd_scale, action_delay_s)
}

/// Object `o`'s parameters (surface, masses, wheel joints, scale — its scale drawn but kept at 1
/// when `is_held`), written into `model` except the scale; their privileged values appended to
/// `raw` and `pv`. Returns the scale to apply.
#[allow(clippy::too_many_arguments)]
fn draw_object(
    model: &mut MjModel,
    base: &MjModel,
    t: &DrTargets,
    o: &ObjectTarget,
    cfg: &DrConfig,
    rng: &mut impl Rng,
    is_held: bool,
    raw: &mut Vec<f64>,
    pv: &mut Vec<f32>,
) -> f64 {
    // Surface (drawn for every object, applied to dynamic ones).
    let d = uniform(rng, cfg.object_dynamic_friction);
    let _ratio = uniform(rng, cfg.object_static_ratio); // static = d·ratio: not representable
    let e = uniform(rng, cfg.object_restitution);
    let dynamic = o.asset.is_dynamic();
    let fr_on = cfg.object_friction_enabled && dynamic;
    let re_on = cfg.object_restitution_enabled && dynamic;
    if fr_on || re_on {
        set_surface(
            model,
            &o.contact_geoms,
            fr_on.then_some(d),
            re_on.then_some(e),
            Some(t.base_max_priority + 1),
        );
    }
    let mu = o
        .contact_geoms
        .first()
        .map_or(0.0, |&g| model.geom_friction()[g][0]);
    let e_applied = if re_on { e } else { 0.0 };
    let surface = |raw: &mut Vec<f64>, pv: &mut Vec<f32>| {
        raw.extend([mu, e_applied]);
        pv.extend([
            norm(mu, cfg.object_dynamic_friction, fr_on),
            norm(e_applied, cfg.object_restitution, re_on),
        ]);
    };
    let mass_on = cfg.object_mass_enabled;
    let joints_on = cfg.wheel_joints_enabled;
    let mut scale = 1.0;
    match o.asset {
        Asset::Box => {
            surface(raw, pv);
            let m = uniform(rng, cfg.box_mass_kg);
            if mass_on {
                set_mass(model, o.root, m);
            }
            scale = uniform(rng, cfg.box_scale);
            if is_held {
                scale = 1.0;
            }
            let ma = model.body_mass()[o.root];
            raw.extend([ma, scale]);
            pv.extend([
                norm(ma, cfg.box_mass_kg, mass_on),
                norm(scale, cfg.box_scale, true),
            ]);
        }
        Asset::Suitcase => surface(raw, pv),
        Asset::Custom => {
            surface(raw, pv);
            let k = uniform(rng, cfg.custom_object_mass_scale);
            if mass_on {
                for &b in &o.bodies {
                    let m0 = base.body_mass()[b];
                    if m0 > 0.0 {
                        set_mass(model, b, m0 * k);
                    }
                }
            }
            raw.push(if mass_on { k } else { 1.0 });
            pv.push(norm(k, cfg.custom_object_mass_scale, mass_on));
        }
        Asset::Cart | Asset::Skateboard => {
            surface(raw, pv);
            let cart = o.asset == Asset::Cart;
            let (body_r, wheel_r, j1_r, j2_r, scale_r) = if cart {
                (
                    cfg.cart_body_mass_kg,
                    cfg.cart_wheel_mass_kg,
                    cfg.cart_wheel_frictionloss_nm,
                    cfg.cart_wheel_damping_nms,
                    cfg.cart_scale,
                )
            } else {
                (
                    cfg.skateboard_body_mass_kg,
                    cfg.skateboard_wheel_mass_kg,
                    cfg.skateboard_wheel_armature_kgm2,
                    cfg.skateboard_wheel_damping_nms,
                    cfg.skateboard_scale,
                )
            };
            let m = uniform(rng, body_r);
            if mass_on {
                set_mass(model, o.root, m);
            }
            let ma = model.body_mass()[o.root];
            raw.push(ma);
            pv.push(norm(ma, body_r, mass_on));
            for &b in &o.wheel_bodies {
                let m = uniform(rng, wheel_r);
                if mass_on {
                    set_mass(model, b, m);
                }
                let ma = model.body_mass()[b];
                raw.push(ma);
                pv.push(norm(ma, wheel_r, mass_on));
            }
            // First joint parameter: cart frictionloss, skateboard armature.
            for &dof in &o.wheel_dofs {
                let v = uniform(rng, j1_r);
                if joints_on {
                    if cart {
                        model.dof_frictionloss_mut()[dof] = v;
                    } else {
                        model.dof_armature_mut()[dof] = v;
                    }
                }
                let va = if cart {
                    model.dof_frictionloss()[dof]
                } else {
                    model.dof_armature()[dof]
                };
                raw.push(va);
                pv.push(norm(va, j1_r, joints_on));
            }
            for &dof in &o.wheel_dofs {
                let v = uniform(rng, j2_r);
                if joints_on {
                    model.dof_damping_mut()[dof] = v;
                }
                let va = model.dof_damping()[dof];
                raw.push(va);
                pv.push(norm(va, j2_r, joints_on));
            }
            scale = uniform(rng, scale_r);
            if is_held {
                scale = 1.0;
            }
            raw.push(scale);
            pv.push(norm(scale, scale_r, true));
        }
        Asset::StairSlope | Asset::Platform => {
            scale = uniform(rng, cfg.terrain_scale);
            raw.push(scale);
            pv.push(norm(scale, cfg.terrain_scale, true));
        }
    }
    scale
}
