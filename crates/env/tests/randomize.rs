//! Domain randomization (`haic_env::randomize`) on the real scenes: determinism, ranges, the
//! identity configuration, non-compounding, scaled geometry, and physical effects.

use haic_core::robot::NUM_JOINTS;
use haic_env::randomize::{randomize, restitution_to_dampratio, DrConfig, DrTargets, DynParams};
use haic_sim::clip::ClipScene;
use haic_sim::mujoco_rs::prelude::*;
use haic_sim::scene::{task_scene_default, Asset, BOX_MASS_KG};
use haic_sim::Scene;
use rand::rngs::StdRng;
use rand::SeedableRng;

/// The model's binary image: equal images = bit-identical models.
fn mjb(model: &MjModel) -> Vec<u8> {
    let mut buf = vec![0u8; model.size()];
    model.save_to_buffer(&mut buf).expect("mjb");
    buf
}

fn body(model: &MjModel, name: &str) -> usize {
    model
        .name_to_id(MjtObjBase::mjOBJ_BODY, name)
        .unwrap_or_else(|| panic!("body {name}"))
}

/// A task's default scene and its targets (objects in the task registry's order).
fn task(name: &str) -> (Scene, DrTargets) {
    let scene = task_scene_default(name).expect("scene");
    let objs: Vec<(Asset, usize)> = haic_sim::scene::task_objects(name)
        .unwrap()
        .iter()
        .map(|o| (Asset::from_body_name(o).unwrap(), body(&scene.model, o)))
        .collect();
    let t = DrTargets::from_objects(&scene.model, &scene.robot, &objs).expect("targets");
    (scene, t)
}

fn default_clip_scene() -> (ClipScene, haic_core::motion::MotionClip, DrTargets) {
    let clip = haic_sim::default_clip::generate().expect("default clip");
    let cs = ClipScene::new("default", &clip).expect("clip scene");
    let t = DrTargets::new(&cs.scene.model, &cs).expect("targets");
    (cs, clip, t)
}

fn bits(p: &DynParams) -> Vec<u64> {
    let mut v: Vec<u64> = Vec::new();
    v.extend(p.kp_scale.iter().map(|x| x.to_bits()));
    v.extend(p.kd_scale.iter().map(|x| x.to_bits()));
    v.extend(p.joint_offset.iter().map(|x| x.to_bits()));
    v.push(p.action_delay_s.to_bits());
    v.push(p.robot_mass_kg.to_bits());
    v.extend(p.object_scale.iter().map(|x| x.to_bits()));
    v.extend(p.object_rest_lift_m.iter().map(|x| x.to_bits()));
    v.extend(p.privileged.iter().map(|x| x.to_bits() as u64));
    v.extend(p.privileged_raw.iter().map(|x| x.to_bits()));
    v
}

fn idx(t: &DrTargets, name: &str) -> usize {
    t.privileged_names()
        .iter()
        .position(|n| n == name)
        .unwrap_or_else(|| panic!("no privileged entry {name}: {:?}", t.privileged_names()))
}

#[test]
fn same_seed_gives_bit_identical_models_and_params() {
    for name in ["default", "push_cart", "board6", "box_stairslope"] {
        let (scene, t) = task(name);
        let base: &MjModel = &scene.model;
        let cfg = DrConfig::default();
        let (mut a, mut b) = (base.clone(), base.clone());
        let pa = randomize(&mut a, base, &t, &cfg, &mut StdRng::seed_from_u64(42));
        let pb = randomize(&mut b, base, &t, &cfg, &mut StdRng::seed_from_u64(42));
        assert_eq!(mjb(&a), mjb(&b), "{name}: models differ");
        assert_eq!(bits(&pa), bits(&pb), "{name}: params differ");
        // A different seed gives a different model.
        let pc = randomize(&mut b, base, &t, &cfg, &mut StdRng::seed_from_u64(43));
        assert_ne!(mjb(&a), mjb(&b), "{name}");
        assert_ne!(bits(&pa), bits(&pc), "{name}");
    }
}

#[test]
fn none_leaves_the_model_bit_identical_and_params_nominal() {
    for name in ["default", "push_cart_box", "board6", "box_stairslope"] {
        let (scene, t) = task(name);
        let base: &MjModel = &scene.model;
        let base_img = mjb(base);
        let mut m = base.clone();
        // Straight from a clone, and after a full randomization (restoration).
        for pre in [false, true] {
            if pre {
                randomize(
                    &mut m,
                    base,
                    &t,
                    &DrConfig::default(),
                    &mut StdRng::seed_from_u64(7),
                );
                assert_ne!(
                    mjb(&m),
                    base_img,
                    "{name}: the default config changed nothing"
                );
            }
            let p = randomize(
                &mut m,
                base,
                &t,
                &DrConfig::none(),
                &mut StdRng::seed_from_u64(1),
            );
            assert!(
                mjb(&m) == base_img,
                "{name} (pre-randomized: {pre}): model differs from base"
            );
            let nominal = DynParams::nominal(&t);
            assert_eq!(bits(&p), bits(&nominal), "{name}: {p:?}\nvs\n{nominal:?}");
        }
        // The master switch off behaves as none().
        randomize(
            &mut m,
            base,
            &t,
            &DrConfig::default(),
            &mut StdRng::seed_from_u64(8),
        );
        let off = DrConfig {
            enabled: false,
            ..DrConfig::default()
        };
        randomize(&mut m, base, &t, &off, &mut StdRng::seed_from_u64(8));
        assert!(mjb(&m) == base_img, "{name}: enabled = false left changes");
    }
}

#[test]
fn randomizing_again_derives_from_the_base_not_the_last_sample() {
    for name in ["default", "push_cart", "board6"] {
        let (scene, t) = task(name);
        let base: &MjModel = &scene.model;
        let cfg = DrConfig::default();
        let mut m = base.clone();
        for k in 0..5 {
            randomize(&mut m, base, &t, &cfg, &mut StdRng::seed_from_u64(100 + k));
        }
        let p_again = randomize(&mut m, base, &t, &cfg, &mut StdRng::seed_from_u64(9));
        let mut fresh = base.clone();
        let p_fresh = randomize(&mut fresh, base, &t, &cfg, &mut StdRng::seed_from_u64(9));
        assert!(
            mjb(&m) == mjb(&fresh),
            "{name}: compounding across episodes"
        );
        assert_eq!(bits(&p_again), bits(&p_fresh));
    }
}

#[test]
fn every_parameter_stays_in_its_range_over_200_samples() {
    let cfg = DrConfig::default();
    for name in ["default", "push_cart_box", "board6"] {
        let (scene, t) = task(name);
        let base: &MjModel = &scene.model;
        let mut m = base.clone();
        let mut rng = StdRng::seed_from_u64(2024);
        let n = t.num_privileged();
        let (mut lo, mut hi) = (vec![f64::INFINITY; n], vec![f64::NEG_INFINITY; n]);
        let init = [f64::INFINITY, f64::NEG_INFINITY];
        let (mut kp, mut kd, mut off, mut delay) = (init, init, init, init);
        fn upd(r: &mut [f64; 2], v: f64) {
            r[0] = r[0].min(v);
            r[1] = r[1].max(v);
        }
        for _ in 0..200 {
            let p = randomize(&mut m, base, &t, &cfg, &mut rng);
            assert_eq!(p.privileged.len(), n, "{name}: privileged length changes");
            assert_eq!(p.privileged_raw.len(), n);
            for (k, &v) in p.privileged_raw.iter().enumerate() {
                lo[k] = lo[k].min(v);
                hi[k] = hi[k].max(v);
                assert!(v.is_finite());
            }
            for &x in &p.privileged {
                assert!((-1.0..=1.0).contains(&x), "{name}: normalized {x}");
            }
            for j in 0..NUM_JOINTS {
                upd(&mut kp, p.kp_scale[j]);
                upd(&mut kd, p.kd_scale[j]);
                upd(&mut off, p.joint_offset[j]);
            }
            upd(&mut delay, p.action_delay_s);
            // The model agrees with the reported values.
            for (k, &b) in t.robot_bodies.iter().enumerate() {
                let r = m.body_mass()[b] / base.body_mass()[b];
                assert!((r - p.privileged_raw[k]).abs() < 1e-12);
                let ri = m.body_inertia()[b][0] / base.body_inertia()[b][0];
                assert!((ri - r).abs() < 1e-9, "inertia scales with mass");
            }
            let total: f64 = t.robot_bodies.iter().map(|&b| m.body_mass()[b]).sum();
            assert!((total - p.robot_mass_kg).abs() < 1e-9);
            for (k, &g) in t.foot_geoms.iter().enumerate() {
                let mu = m.geom_friction()[g][0];
                assert_eq!(
                    mu,
                    p.privileged_raw[idx(
                        &t,
                        if k == 0 {
                            "robot/left_foot/friction"
                        } else {
                            "robot/right_foot/friction"
                        }
                    )]
                );
            }
            for (k, o) in t.objects.iter().enumerate() {
                if !o.asset.is_dynamic() {
                    continue;
                }
                let e = p.privileged_raw[idx(&t, &format!("{}/restitution", o.name))];
                let g = o.contact_geoms[0];
                let z = m.geom_solref()[g][1];
                let want = restitution_to_dampratio(e).map_or(base.geom_solref()[g][1], |z| {
                    z * m.geom_solimp()[g][1].sqrt()
                });
                assert!((z - want).abs() < 1e-12, "{}: solref {z} vs {want}", o.name);
                assert!((0.4..=1.0).contains(&z), "{}: damping ratio {z}", o.name);
                assert_eq!(
                    p.object_scale[k],
                    p.privileged_raw[idx(&t, &format!("{}/scale", o.name))]
                );
            }
        }
        let within = |r: [f64; 2], seen: [f64; 2], what: &str| {
            let w = r[1] - r[0];
            assert!(
                seen[0] >= r[0] && seen[1] <= r[1],
                "{name} {what}: seen {seen:?} outside {r:?}"
            );
            assert!(
                seen[0] < r[0] + 0.1 * w && seen[1] > r[1] - 0.1 * w,
                "{name} {what}: seen {seen:?} does not span {r:?}"
            );
        };
        within(cfg.kp_scale, kp, "kp");
        within(cfg.kd_scale, kd, "kd");
        within(cfg.joint_pos_offset_rad, off, "joint offset");
        within(
            [cfg.action_delay_ms[0] * 1e-3, cfg.action_delay_ms[1] * 1e-3],
            delay,
            "delay",
        );
        for (k, nm) in t.privileged_names().iter().enumerate() {
            let r = if nm.ends_with("/mass_scale") {
                cfg.robot_mass_scale
            } else if nm.contains("/com_offset_") {
                cfg.robot_com_offset_m
            } else if nm.starts_with("robot/") && nm.ends_with("/friction") {
                [0.3, 1.2]
            } else if nm.ends_with("/friction") {
                cfg.object_dynamic_friction
            } else if nm.ends_with("/restitution") {
                cfg.object_restitution
            } else if nm == "mybox/mass_kg" {
                cfg.box_mass_kg
            } else if nm == "mybox/scale" {
                cfg.box_scale
            } else if nm == "cart/body_mass_kg" {
                cfg.cart_body_mass_kg
            } else if nm.starts_with("cart/") && nm.ends_with("_wheel/mass_kg") {
                cfg.cart_wheel_mass_kg
            } else if nm.starts_with("cart/") && nm.ends_with("/frictionloss_nm") {
                cfg.cart_wheel_frictionloss_nm
            } else if nm.starts_with("cart/") && nm.ends_with("/damping_nms") {
                cfg.cart_wheel_damping_nms
            } else if nm == "cart/scale" {
                cfg.cart_scale
            } else if nm == "skateboard/body_mass_kg" {
                cfg.skateboard_body_mass_kg
            } else if nm.starts_with("skateboard/") && nm.ends_with("_wheel/mass_kg") {
                cfg.skateboard_wheel_mass_kg
            } else if nm.starts_with("skateboard/") && nm.ends_with("/armature_kgm2") {
                cfg.skateboard_wheel_armature_kgm2
            } else if nm.starts_with("skateboard/") && nm.ends_with("/damping_nms") {
                cfg.skateboard_wheel_damping_nms
            } else if nm == "skateboard/scale" {
                cfg.skateboard_scale
            } else if nm.ends_with("/scale") {
                cfg.terrain_scale
            } else {
                panic!("{name}: unexpected privileged entry {nm}");
            };
            within(r, [lo[k], hi[k]], nm);
        }
    }
}

#[test]
fn privileged_layout_is_fixed_named_and_as_documented() {
    let (_, t) = task("default");
    let nrb = t.robot_bodies.len();
    assert_eq!(nrb, 30, "G1: pelvis + 29 links");
    assert_eq!(t.num_privileged(), nrb + 6 + 2 + 4 + 1);
    let (_, t) = task("push_cart_box");
    assert_eq!(t.num_privileged(), nrb + 8 + 4 + 24);
    let (_, t) = task("board6");
    assert_eq!(t.num_privileged(), nrb + 8 + 16);
    let names = t.privileged_names();
    let mut u = names.to_vec();
    u.sort();
    u.dedup();
    assert_eq!(u.len(), names.len(), "names are unique");
    assert_eq!(names[0], "robot/pelvis/mass_scale");
    assert_eq!(DynParams::nominal(&t).privileged.len(), t.num_privileged());
}

#[test]
fn a_scaled_box_has_scaled_geometry_and_a_mass_in_range() {
    let (scene, t) = task("box_1");
    let base: &MjModel = &scene.model;
    let b = body(base, "mybox");
    let g = base
        .name_to_id(MjtObjBase::mjOBJ_GEOM, "mybox_geom")
        .unwrap();
    let mut m = base.clone();
    let mut rng = StdRng::seed_from_u64(5);
    for _ in 0..50 {
        let p = randomize(&mut m, base, &t, &DrConfig::default(), &mut rng);
        let s = p.object_scale[0];
        assert!((0.9..=1.1).contains(&s));
        for k in 0..3 {
            assert!((m.geom_size()[g][k] - base.geom_size()[g][k] * s).abs() < 1e-12);
        }
        assert!((m.geom_rbound()[g] - base.geom_rbound()[g] * s).abs() < 1e-12);
        for k in 0..6 {
            assert!((m.geom_aabb()[g][k] - base.geom_aabb()[g][k] * s).abs() < 1e-12);
        }
        // Scaled about its centre: position and CoM stay at the frame.
        assert_eq!(m.geom_pos()[g], [0.0; 3]);
        assert_eq!(m.body_ipos()[b], [0.0; 3]);
        let mass = m.body_mass()[b];
        assert!((1.0..=2.0).contains(&mass), "{mass}");
        for k in 0..3 {
            let want = base.body_inertia()[b][k] * mass / BOX_MASS_KG * s * s;
            assert!((m.body_inertia()[b][k] - want).abs() < 1e-12);
        }
        assert!((p.object_rest_lift_m[0] - (s - 1.0) * 0.175).abs() < 1e-12);
        // Derived fields follow (mj_setConst).
        let sub = m.body_subtreemass()[b];
        assert!((sub - mass).abs() < 1e-12);
    }
}

#[test]
fn cart_and_skateboard_wheels_joints_and_masses_are_in_range() {
    let cfg = DrConfig::default();
    for name in ["push_cart", "board6"] {
        let (scene, t) = task(name);
        let base: &MjModel = &scene.model;
        let o = &t.objects[0];
        let cart = o.asset == Asset::Cart;
        assert_eq!(o.wheel_bodies.len(), 4);
        assert_eq!(o.wheel_dofs.len(), if cart { 8 } else { 4 });
        let mut m = base.clone();
        let mut rng = StdRng::seed_from_u64(11);
        for _ in 0..200 {
            randomize(&mut m, base, &t, &cfg, &mut rng);
            let (body_r, wheel_r) = if cart {
                (cfg.cart_body_mass_kg, cfg.cart_wheel_mass_kg)
            } else {
                (cfg.skateboard_body_mass_kg, cfg.skateboard_wheel_mass_kg)
            };
            let mb = m.body_mass()[o.root];
            assert!(mb >= body_r[0] && mb <= body_r[1], "{name}: body {mb}");
            for &b in &o.wheel_bodies {
                let mw = m.body_mass()[b];
                assert!(mw >= wheel_r[0] && mw <= wheel_r[1], "{name}: wheel {mw}");
            }
            for &d in &o.wheel_dofs {
                if cart {
                    let (f, dm) = (m.dof_frictionloss()[d], m.dof_damping()[d]);
                    assert!(
                        (0.01..=0.1).contains(&f) && (0.01..=0.1).contains(&dm),
                        "{f} {dm}"
                    );
                } else {
                    let (a, dm) = (m.dof_armature()[d], m.dof_damping()[d]);
                    assert!(
                        (0.0..=1e-4).contains(&a) && (0.0..=1e-3).contains(&dm),
                        "{a} {dm}"
                    );
                    assert_eq!(
                        m.dof_frictionloss()[d],
                        base.dof_frictionloss()[d],
                        "skateboard frictionloss is not randomized"
                    );
                }
            }
            // Subtree mass is re-derived.
            let sub: f64 = o.bodies.iter().map(|&b| m.body_mass()[b]).sum();
            assert!((m.body_subtreemass()[o.root] - sub).abs() < 1e-9);
        }
    }
}

/// Settled height of an object's frame when dropped from its default placement, m.
fn settle_z(model: &MjModel, root: usize, steps: usize) -> f64 {
    let mut d = MjData::new(model);
    d.forward();
    for _ in 0..steps {
        d.step();
    }
    d.xpos()[root][2]
}

#[test]
fn scaled_wheeled_objects_still_stand_on_their_wheels() {
    // Ground pivot: a scaled cart / skateboard at the clip height neither sinks nor floats.
    for name in ["push_cart", "board6"] {
        let (scene, t) = task(name);
        let base: &MjModel = &scene.model;
        let o = t.objects[0].clone();
        let z0 = settle_z(base, o.root, 100);
        let mut m = base.clone();
        let mut rng = StdRng::seed_from_u64(3);
        for _ in 0..4 {
            let p = randomize(&mut m, base, &t, &DrConfig::default(), &mut rng);
            let s = p.object_scale[0];
            let z = settle_z(&m, o.root, 100);
            eprintln!("{name}: scale {s:.3}: settled frame z {z:.4} m (base {z0:.4})");
            assert!(
                (z - z0).abs() < 0.004,
                "{name}: scale {s}: frame z {z} vs base {z0}"
            );
        }
    }
}

#[test]
fn default_clip_scene_steps_100_steps_without_nan_after_randomization() {
    let (cs, clip, t) = default_clip_scene();
    let base: &MjModel = &cs.scene.model;
    assert_eq!(t.objects.len(), 2);
    let mut m = base.clone();
    let mut rng = StdRng::seed_from_u64(77);
    for k in 0..5 {
        randomize(&mut m, base, &t, &DrConfig::default(), &mut rng);
        let mut d = MjData::new(&m);
        cs.pose(&mut d, &clip, 0);
        for _ in 0..100 {
            d.step();
        }
        assert!(
            d.qpos().iter().all(|x| x.is_finite()),
            "sample {k}: NaN in qpos"
        );
        assert!(
            d.qvel().iter().all(|x| x.is_finite()),
            "sample {k}: NaN in qvel"
        );
    }
}

/// Moves `name`'s free joint to `pos` with velocity `vel` (world), runs `steps` and returns the
/// trajectory of its frame height and x.
fn run_free(
    model: &MjModel,
    name: &str,
    pos: [f64; 3],
    vel: [f64; 3],
    steps: usize,
) -> Vec<[f64; 3]> {
    let b = body(model, name);
    let j = model.body_jntadr()[b] as usize;
    let (qa, va) = (
        model.jnt_qposadr()[j] as usize,
        model.jnt_dofadr()[j] as usize,
    );
    let mut d = MjData::new(model);
    d.qpos_mut()[qa..qa + 3].copy_from_slice(&pos);
    d.qpos_mut()[qa + 3..qa + 7].copy_from_slice(&[1.0, 0.0, 0.0, 0.0]);
    d.qvel_mut()[va..va + 3].copy_from_slice(&vel);
    d.forward();
    let mut out = Vec::new();
    for _ in 0..steps {
        d.step();
        out.push(d.xpos()[b]);
    }
    out
}

#[test]
fn object_friction_takes_effect_below_the_floors_coefficient() {
    // Without the priority bump MuJoCo would use max(μ_box, μ_floor = 1) and both runs would slide
    // the same distance.
    let (scene, t) = task("box_1");
    let base: &MjModel = &scene.model;
    let slide = |mu: f64| {
        let cfg = DrConfig {
            object_dynamic_friction: [mu, mu],
            ..DrConfig::none()
        };
        let cfg = DrConfig {
            object_friction_enabled: true,
            ..cfg
        };
        let mut m = base.clone();
        randomize(&mut m, base, &t, &cfg, &mut StdRng::seed_from_u64(0));
        let tr = run_free(&m, "mybox", [5.0, 5.0, 0.175], [1.0, 0.0, 0.0], 300);
        tr.last().unwrap()[0] - 5.0
    };
    let (lo, hi) = (slide(0.3), slide(0.8));
    let ideal = |mu: f64| 1.0 / (2.0 * mu * 9.81);
    eprintln!(
        "box slide from 1 m/s: μ 0.3: {lo:.3} m (ideal {:.3}); μ 0.8: {hi:.3} m (ideal {:.3})",
        ideal(0.3),
        ideal(0.8)
    );
    assert!((lo - ideal(0.3)).abs() < 0.25 * ideal(0.3), "{lo}");
    assert!((hi - ideal(0.8)).abs() < 0.25 * ideal(0.8), "{hi}");
}

#[test]
fn restitution_makes_a_dropped_box_rebound() {
    let (scene, t) = task("box_1");
    let base: &MjModel = &scene.model;
    let rebound = |e: f64| {
        let cfg = DrConfig {
            object_restitution_enabled: true,
            object_restitution: [e, e],
            ..DrConfig::none()
        };
        let mut m = base.clone();
        randomize(&mut m, base, &t, &cfg, &mut StdRng::seed_from_u64(0));
        let h0 = 0.3;
        let tr = run_free(&m, "mybox", [5.0, 5.0, 0.175 + h0], [0.0; 3], 300);
        // Highest point after the first impact (first time the height stops falling).
        let first_min = (1..tr.len())
            .find(|&k| tr[k][2] > tr[k - 1][2])
            .unwrap_or(tr.len() - 1);
        let peak = tr[first_min..]
            .iter()
            .map(|p| p[2])
            .fold(f64::NEG_INFINITY, f64::max);
        let rest = tr.last().unwrap()[2];
        (peak - rest) / h0
    };
    let (r0, r2) = (rebound(0.0), rebound(0.2));
    eprintln!("box drop from 0.3 m: rebound height / drop height: e = 0: {r0:.4}, e = 0.2: {r2:.4} (ideal e² = 0.04)");
    assert!(r0 < 0.01, "{r0}");
    assert!(r2 > 0.01 && r2 > 3.0 * r0, "{r2} vs {r0}");
}

#[test]
fn feet_outrank_objects_and_objects_outrank_the_rest_in_priority() {
    let (scene, t) = task("box_1");
    let base: &MjModel = &scene.model;
    let mut m = base.clone();
    randomize(
        &mut m,
        base,
        &t,
        &DrConfig::default(),
        &mut StdRng::seed_from_u64(0),
    );
    let floor = m.name_to_id(MjtObjBase::mjOBJ_GEOM, "floor").unwrap();
    let bx = t.objects[0].contact_geoms[0];
    let pf = m.geom_priority()[t.foot_geoms[0]];
    assert!(pf > m.geom_priority()[bx] && m.geom_priority()[bx] > m.geom_priority()[floor]);
    let hand = scene.robot.hand_geoms[0];
    assert_eq!(m.geom_priority()[hand], base.geom_priority()[hand]);
}

#[test]
fn config_reads_from_toml_with_defaults_and_rejects_unknown_fields() {
    let c: DrConfig =
        toml::from_str("box_mass_kg = [1.5, 1.5]\nfoot_friction_enabled = false").unwrap();
    assert_eq!(c.box_mass_kg, [1.5, 1.5]);
    assert!(!c.foot_friction_enabled);
    assert_eq!(c.cart_scale, DrConfig::default().cart_scale);
    assert!(toml::from_str::<DrConfig>("box_mass = [1, 2]").is_err());
}

#[test]
fn delay_quantizes_to_substeps_and_control_steps() {
    let (scene, t) = task("default");
    let base: &MjModel = &scene.model;
    let mut m = base.clone();
    let cfg = DrConfig {
        action_delay_ms: [40.0, 40.0],
        ..DrConfig::none()
    };
    let p = randomize(&mut m, base, &t, &cfg, &mut StdRng::seed_from_u64(0));
    assert_eq!(p.action_delay_steps(0.005), 8);
    assert_eq!(p.action_delay_steps(0.02), 2);
    let cfg = DrConfig {
        action_delay_ms: [120.0, 120.0],
        ..DrConfig::none()
    };
    let p = randomize(&mut m, base, &t, &cfg, &mut StdRng::seed_from_u64(0));
    assert_eq!(p.action_delay_steps(0.005), 24);
}

#[test]
fn randomize_cost_is_small() {
    let (scene, t) = task("push_cart_box");
    let base: &MjModel = &scene.model;
    let mut m = base.clone();
    let mut rng = StdRng::seed_from_u64(0);
    let n = 50;
    let t0 = std::time::Instant::now();
    for _ in 0..n {
        randomize(&mut m, base, &t, &DrConfig::default(), &mut rng);
    }
    let per = t0.elapsed().as_secs_f64() / n as f64;
    eprintln!("randomize (push_cart_box): {:.3} ms per call", per * 1e3);
    assert!(per < 0.05, "{per} s per call");
}

#[test]
fn scaled_terrain_keeps_its_base_on_the_ground() {
    for (name, geoms) in [
        ("default", &["platform_top"][..]),
        (
            "box_stairslope",
            &["platform", "step1", "step2", "step3", "slope_plane"][..],
        ),
    ] {
        let (scene, t) = task(name);
        let base: &MjModel = &scene.model;
        let k = t
            .objects
            .iter()
            .position(|o| !o.asset.is_dynamic())
            .unwrap();
        let lowest_top = |m: &MjModel, g: usize| {
            let mut d = MjData::new(m);
            d.forward();
            let (c, r, h) = (d.geom_xpos()[g], d.geom_xmat()[g], m.geom_size()[g]);
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for sx in [-1.0, 1.0] {
                for sy in [-1.0, 1.0] {
                    for sz in [-1.0, 1.0] {
                        let z = c[2] + r[6] * sx * h[0] + r[7] * sy * h[1] + r[8] * sz * h[2];
                        lo = lo.min(z);
                        hi = hi.max(z);
                    }
                }
            }
            (lo, hi)
        };
        let mut m = base.clone();
        let mut rng = StdRng::seed_from_u64(4);
        for _ in 0..5 {
            let p = randomize(&mut m, base, &t, &DrConfig::default(), &mut rng);
            let s = p.object_scale[k];
            assert!((0.98..=1.02).contains(&s) && s != 1.0);
            for gn in geoms {
                let g = m.name_to_id(MjtObjBase::mjOBJ_GEOM, gn).unwrap();
                let (lo0, hi0) = lowest_top(base, g);
                let (lo, hi) = lowest_top(&m, g);
                // Geoms that reach the ground keep reaching it; heights scale by s.
                assert!(
                    (lo - (lo0 * s)).abs() < 1e-9 && (hi - hi0 * s).abs() < 1e-9,
                    "{name}/{gn}: s {s}: [{lo}, {hi}] vs base [{lo0}, {hi0}]"
                );
                if lo0.abs() < 1e-9 {
                    assert!(lo.abs() < 1e-9, "{name}/{gn}: base lifted to {lo}");
                }
            }
        }
    }
}

#[test]
fn a_custom_objects_mass_scale_and_surface_are_randomized_and_reported() {
    // The default clip's box as an unknown object: the convex hull of its points, 2 kg.
    let mut parts = haic_sim::default_clip::generate().unwrap().into_parts();
    parts.body_names[haic_core::robot::NUM_TRACKED_BODIES] = "breadbox".into();
    let clip = haic_core::motion::MotionClip::from_parts(parts).unwrap();
    let src = [(
        "breadbox".to_string(),
        haic_sim::object_asset::ObjectSource::Hull {
            mass_kg: 2.0,
            friction: 0.8,
        },
    )]
    .into();
    let cs = ClipScene::with_objects("hull", &clip, &src).unwrap();
    let t = DrTargets::new(&cs.scene.model, &cs).unwrap();
    let base = &cs.scene.model;
    let (fr, re, ms) = (
        idx(&t, "breadbox/friction"),
        idx(&t, "breadbox/restitution"),
        idx(&t, "breadbox/mass_scale"),
    );
    assert_eq!((re, ms), (fr + 1, fr + 2), "{:?}", t.privileged_names());
    let b = cs.objects[0].body;
    let g = cs.objects[0].geoms[0];
    let cfg = DrConfig::default();
    let mut model = base.as_ref().clone();
    let mut masses = Vec::new();
    for seed in 0..40 {
        let p = randomize(&mut model, base, &t, &cfg, &mut StdRng::seed_from_u64(seed));
        let k = p.privileged_raw[ms];
        assert!((0.9..=1.1).contains(&k), "{k}");
        assert!(
            (model.body_mass()[b] - 2.0 * k).abs() < 1e-9,
            "mass {} for scale {k}",
            model.body_mass()[b]
        );
        let mu = model.geom_friction()[g][0];
        assert!(
            (0.3..=0.8).contains(&mu) && p.privileged_raw[fr] == mu,
            "{mu}"
        );
        assert_eq!(p.object_scale[0], 1.0, "custom objects keep their size");
        masses.push(model.body_mass()[b]);
    }
    assert!(
        masses.iter().cloned().fold(0.0, f64::max) - masses.iter().cloned().fold(9.0, f64::min)
            > 0.1,
        "{masses:?}"
    );
    // Off: the compiled values and the nominal privileged entries.
    let p = randomize(
        &mut model,
        base,
        &t,
        &DrConfig::none(),
        &mut StdRng::seed_from_u64(1),
    );
    assert_eq!(model.body_mass()[b], 2.0);
    assert_eq!((p.privileged_raw[fr], p.privileged_raw[ms]), (0.8, 1.0));
}
