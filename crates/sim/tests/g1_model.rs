//! Our G1 against the public reference model, and basic physical sanity.

use haic_core::robot::{JOINT_NAMES, NUM_JOINTS, TRACKED_BODY_NAMES};
use haic_sim::mujoco_rs::prelude::*;
use haic_sim::{Scene, Sim};
use std::path::PathBuf;

fn reference_xml() -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/assets/reference/g1-mjlab/g1.xml");
    if p.exists() {
        Some(p)
    } else {
        eprintln!(
            "SKIP: {} absent (../shared not beside the repository)",
            p.display()
        );
        None
    }
}

/// A small deterministic generator for test configurations (SplitMix64).
struct Rng(u64);
impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn set_pose<M: haic_sim::mujoco_rs::wrappers::mj_model::traits::ModelType>(
    model: &MjModel,
    data: &mut MjData<M>,
    root: [f64; 7],
    joints: &[f64; NUM_JOINTS],
) {
    let free = model
        .name_to_id(MjtObjBase::mjOBJ_JOINT, "floating_base_joint")
        .expect("free joint");
    let a = model.jnt_qposadr()[free] as usize;
    data.qpos_mut()[a..a + 7].copy_from_slice(&root);
    for (j, name) in JOINT_NAMES.iter().enumerate() {
        let jid = model
            .name_to_id(MjtObjBase::mjOBJ_JOINT, name)
            .unwrap_or_else(|| panic!("joint {name}"));
        let adr = model.jnt_qposadr()[jid] as usize;
        data.qpos_mut()[adr] = joints[j];
    }
    data.forward();
}

#[test]
fn ours_matches_the_reference_g1() {
    let Some(path) = reference_xml() else { return };
    let reference = MjModel::from_xml(&path).expect("reference model loads");
    let ours = Scene::g1_flat().expect("our scene compiles");
    let m = &*ours.model;

    // Total mass within 2 %.
    let (mr, mo) = (reference.totalmass(), m.totalmass());
    assert!(
        (mr - mo).abs() / mr < 0.02,
        "total mass: reference {mr} kg, ours {mo} kg"
    );

    // Every joint range equal.
    for name in JOINT_NAMES {
        let jr = reference.name_to_id(MjtObjBase::mjOBJ_JOINT, name).unwrap();
        let jo = m.name_to_id(MjtObjBase::mjOBJ_JOINT, name).unwrap();
        assert_eq!(
            reference.jnt_range()[jr],
            m.jnt_range()[jo],
            "range of {name}"
        );
        assert_eq!(reference.jnt_axis()[jr], m.jnt_axis()[jo], "axis of {name}");
    }

    let mut dr = reference.make_data();
    let mut d_o = m.make_data();
    let root = [0.3, -0.2, 0.793, 1.0, 0.0, 0.0, 0.0];
    // Zero pose: every body of the reference within 1 mm.
    set_pose(&reference, &mut dr, root, &[0.0; NUM_JOINTS]);
    set_pose(m, &mut d_o, root, &[0.0; NUM_JOINTS]);
    for b in 1..reference.ffi().nbody as usize {
        let name = reference.id_to_name(MjtObjBase::mjOBJ_BODY, b).unwrap();
        let bo = m
            .name_to_id(MjtObjBase::mjOBJ_BODY, name)
            .unwrap_or_else(|| panic!("our model lacks body {name}"));
        let (pr, po) = (dr.xpos()[b], d_o.xpos()[bo]);
        let err =
            ((pr[0] - po[0]).powi(2) + (pr[1] - po[1]).powi(2) + (pr[2] - po[2]).powi(2)).sqrt();
        assert!(err < 1e-3, "zero pose: body {name} differs by {err} m");
    }

    // 20 random configurations within the joint ranges and a random root: 28 tracked bodies within 1 cm.
    let mut rng = Rng(7);
    let ranges = haic_core::robot::model::joint_ranges_rad();
    let mut worst: f64 = 0.0;
    for _ in 0..20 {
        let mut q = [0.0; NUM_JOINTS];
        for j in 0..NUM_JOINTS {
            q[j] = ranges[j][0] + rng.next_f64() * (ranges[j][1] - ranges[j][0]);
        }
        let mut quat = [
            rng.next_f64() - 0.5,
            rng.next_f64() - 0.5,
            rng.next_f64() - 0.5,
            rng.next_f64() - 0.5,
        ];
        let n = quat.iter().map(|x| x * x).sum::<f64>().sqrt();
        quat.iter_mut().for_each(|x| *x /= n);
        let root = [
            rng.next_f64(),
            rng.next_f64(),
            0.5 + rng.next_f64(),
            quat[0],
            quat[1],
            quat[2],
            quat[3],
        ];
        set_pose(&reference, &mut dr, root, &q);
        set_pose(m, &mut d_o, root, &q);
        for name in TRACKED_BODY_NAMES {
            let br = reference.name_to_id(MjtObjBase::mjOBJ_BODY, name).unwrap();
            let bo = m.name_to_id(MjtObjBase::mjOBJ_BODY, name).unwrap();
            let (pr, po) = (dr.xpos()[br], d_o.xpos()[bo]);
            let err = ((pr[0] - po[0]).powi(2) + (pr[1] - po[1]).powi(2) + (pr[2] - po[2]).powi(2))
                .sqrt();
            worst = worst.max(err);
            assert!(err < 0.01, "random pose: body {name} differs by {err} m");
        }
    }
    eprintln!("worst tracked-body error over 20 random poses: {worst:.2e} m");
}

#[test]
fn default_pose_stands_on_its_soles_and_a_fall_lands_on_the_floor() {
    let scene = Scene::g1_flat().unwrap();
    let mut sim = Sim::new(&scene);
    let z = sim.reset_default_standing([0.0, 0.0]);
    assert!(
        (0.70..0.82).contains(&z),
        "pelvis height in the default pose {z}"
    );
    assert!(sim.lowest_sole_z().abs() < 1e-9);
    // The soles carry the weight at the start of PD control.
    for _ in 0..5 {
        sim.control_step().unwrap();
    }
    let f = sim.foot_contact_forces();
    let weight = scene.model.totalmass() * 9.81;
    assert!(
        f[0] + f[1] > 0.5 * weight,
        "foot forces {f:?} vs weight {weight}"
    );

    // With zero gains the robot collapses; its colliders keep it above the floor.
    sim.reset_default_standing([0.0, 0.0]);
    sim.pd.kp = [0.0; NUM_JOINTS];
    sim.pd.kd = [0.0; NUM_JOINTS];
    for _ in 0..150 {
        sim.control_step().unwrap();
    }
    let h = sim.pelvis_height();
    assert!(h > 0.04 && h < 0.5, "pelvis after a 3 s collapse at {h} m");
    let mut lowest = f64::INFINITY;
    for &g in &scene.robot.robot_geoms {
        lowest = lowest.min(sim.data.geom_xpos()[g][2]);
    }
    assert!(lowest > -0.02, "a robot geom centre sank to {lowest} m");
}

/// World-frame axis ends of capsule geom `name`, m.
fn capsule_ends<M: haic_sim::mujoco_rs::wrappers::mj_model::traits::ModelType>(
    model: &MjModel,
    data: &MjData<M>,
    name: &str,
) -> [[f64; 3]; 2] {
    let g = model
        .name_to_id(MjtObjBase::mjOBJ_GEOM, name)
        .unwrap_or_else(|| panic!("geom {name}"));
    let (c, r, h) = (
        data.geom_xpos()[g],
        data.geom_xmat()[g],
        model.geom_size()[g][1],
    );
    [-1.0, 1.0].map(|s| {
        [
            c[0] + s * r[2] * h,
            c[1] + s * r[5] * h,
            c[2] + s * r[8] * h,
        ]
    })
}

#[test]
fn the_hand_colliders_bend_toward_the_palm_as_the_reference_hands_do() {
    let Some(path) = reference_xml() else { return };
    let reference = MjModel::from_xml(&path).expect("reference model loads");
    let ours = Scene::g1_flat().expect("our scene compiles");
    let mut dr = MjData::new(Box::new(reference.clone()));
    let mut d = MjData::new(Box::new((*ours.model).clone()));
    let joints = haic_core::robot::DEFAULT_JOINT_POS;
    let root = [0.0, 0.0, 0.8, 1.0, 0.0, 0.0, 0.0];
    set_pose(&reference, &mut dr, root, &joints);
    set_pose(&ours.model, &mut d, root, &joints);
    for name in haic_core::robot::model::HAND_COLLIDERS {
        let (a, b) = (
            capsule_ends(&ours.model, &d, name),
            capsule_ends(&reference, &dr, name),
        );
        // Each of our axis ends within 1.5 cm of one of the reference's (the tip bent the other
        // way, toward the back of the hand, was 3.5 cm off).
        for e in a {
            let dist = b
                .iter()
                .map(|f| {
                    ((e[0] - f[0]).powi(2) + (e[1] - f[1]).powi(2) + (e[2] - f[2]).powi(2)).sqrt()
                })
                .fold(f64::INFINITY, f64::min);
            assert!(
                dist < 0.015,
                "{name}: axis end {e:?} is {dist} m from the reference's {b:?}"
            );
        }
    }
}
