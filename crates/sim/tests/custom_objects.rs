//! Objects a task brings: MJCF body trees attached under the clip's object name (a hinged door
//! whose file is in degrees, a wheeled chair with casters) and the convex hull of a clip's points.
//! The assets and clips are made here; nothing comes from outside.

use haic_core::motion::{MotionClip, ObjectPoints};
use haic_core::robot::{NUM_JOINTS, NUM_TRACKED_BODIES};
use haic_sim::clip::ClipScene;
use haic_sim::mujoco_rs::prelude::*;
use haic_sim::object_asset::ObjectSource;
use haic_sim::scene::Asset;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;

/// A door: a fixed frame post and a leaf on a vertical hinge. No `<compiler>`: MJCF's default
/// angle unit, degrees, so the 120° limit must come out as 2.094 rad.
const DOOR: &str = r#"<mujoco model="door">
  <worldbody>
    <body name="frame">
      <geom name="post" type="box" size="0.04 0.04 1.0" pos="0 0 1.0"/>
      <body name="leaf">
        <joint name="hinge" type="hinge" axis="0 0 1" range="0 120" damping="1"/>
        <geom name="panel" type="box" size="0.02 0.4 0.95" pos="0 0.45 1.0" mass="8"/>
        <geom name="knob" type="sphere" size="0.03" pos="-0.05 0.78 0.95" contype="0" conaffinity="0"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"#;

/// A chair on four casters (swivel + wheel each), free root at the floor, frame at the ground.
fn chair() -> String {
    let mut casters = String::new();
    for (c, x, y) in [
        ("fl", 0.2, 0.2),
        ("fr", 0.2, -0.2),
        ("rl", -0.2, 0.2),
        ("rr", -0.2, -0.2),
    ] {
        casters.push_str(&format!(
            r#"      <body name="caster_{c}" pos="{x} {y} 0.07">
        <joint name="swivel_{c}" type="hinge" axis="0 0 1"/>
        <geom type="capsule" size="0.01" fromto="0 0 0 0 0 0.04" contype="0" conaffinity="0" mass="0.1"/>
        <body name="wheel_{c}" pos="-0.02 0 -0.04">
          <joint name="wheel_{c}" type="hinge" axis="0 1 0"/>
          <geom name="tyre_{c}" type="cylinder" size="0.03 0.012" quat="0.7071068 0.7071068 0 0" mass="0.1"/>
        </body>
      </body>
"#
        ));
    }
    format!(
        r#"<mujoco model="chair">
  <compiler angle="radian"/>
  <default><joint damping="0.01"/></default>
  <worldbody>
    <body name="base">
      <freejoint/>
      <geom name="seat" type="box" size="0.22 0.22 0.03" pos="0 0 0.45" mass="6"/>
      <geom name="back" type="box" size="0.03 0.22 0.25" pos="-0.22 0 0.73" mass="2"/>
      <geom name="column" type="cylinder" size="0.025 0.17" pos="0 0 0.25" mass="1"/>
{casters}    </body>
  </worldbody>
</mujoco>
"#
    )
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("haic_custom_obj_{tag}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

type Pose = fn(f64) -> ([f64; 3], [f64; 4]);
type Angle = fn(f64) -> f64;

/// The default clip's robot (forward kinematics of our G1) with `objects` (name, pose at time s)
/// in place of its box and platform, object joints (name, angle at time s), velocities by
/// central differences, no contact labels on the objects.
fn clip_with(
    objects: &[(&str, Pose)],
    joints: &[(&str, Angle)],
    points: Option<ObjectPoints>,
) -> MotionClip {
    let p = haic_sim::default_clip::generate().unwrap().into_parts();
    let (t_n, b_old, fps) = (p.num_frames, p.body_names.len(), p.fps);
    let j_n = NUM_JOINTS + joints.len();
    let s = |t: usize| t as f64 / fps;
    let (mut pos, mut quat, mut lin, mut ang) = (vec![], vec![], vec![], vec![]);
    let (mut jp, mut jv) = (vec![], vec![]);
    for t in 0..t_n {
        let (a, b) = (t.saturating_sub(1), (t + 1).min(t_n - 1));
        let h = (b - a) as f64 / fps;
        for k in 0..NUM_TRACKED_BODIES {
            pos.push(p.body_pos_w[t * b_old + k]);
            quat.push(p.body_quat_w[t * b_old + k]);
            lin.push(p.body_lin_vel_w[t * b_old + k]);
            ang.push(p.body_ang_vel_w[t * b_old + k]);
        }
        for (_, f) in objects {
            let (x, q) = f(s(t));
            let (xa, xb) = (f(s(a)).0, f(s(b)).0);
            pos.push(x);
            quat.push(q);
            lin.push([0, 1, 2].map(|i| (xb[i] - xa[i]) / h));
            ang.push([0.0; 3]); // the test objects keep their orientation
        }
        jp.extend_from_slice(&p.joint_pos[t * NUM_JOINTS..(t + 1) * NUM_JOINTS]);
        jv.extend_from_slice(&p.joint_vel[t * NUM_JOINTS..(t + 1) * NUM_JOINTS]);
        for (_, f) in joints {
            jp.push(f(s(t)));
            jv.push((f(s(b)) - f(s(a))) / h);
        }
    }
    let mut names: Vec<String> = p.body_names[..NUM_TRACKED_BODIES].to_vec();
    names.extend(objects.iter().map(|o| o.0.to_string()));
    let mut jnames = p.joint_names.clone();
    jnames.extend(joints.iter().map(|j| j.0.to_string()));
    let parts = haic_core::motion::MotionParts {
        body_names: names,
        joint_names: jnames,
        body_pos_w: pos,
        body_quat_w: quat,
        body_lin_vel_w: lin,
        body_ang_vel_w: ang,
        joint_pos: jp,
        joint_vel: jv,
        object_contact_cols: objects.len(),
        object_contact: vec![0.0; t_n * objects.len()],
        body_contact: Some(vec![0.0; t_n * 8]),
        object_points: points,
        ..p
    };
    assert_eq!(j_n, parts.joint_names.len());
    MotionClip::from_parts(parts).unwrap()
}

fn door_clip_hinge() -> MotionClip {
    clip_with(&[("door", door_pose)], &[("hinge", door_angle)], None)
}
fn door_pose(_: f64) -> ([f64; 3], [f64; 4]) {
    ([1.2, -0.45, 0.0], [1.0, 0.0, 0.0, 0.0])
}
fn door_angle(s: f64) -> f64 {
    0.6 * (s / 6.0).clamp(0.0, 1.0)
}
fn chair_pose(s: f64) -> ([f64; 3], [f64; 4]) {
    ([1.3 + 0.05 * s, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0])
}
fn wheel_angle(s: f64) -> f64 {
    0.05 * s / 0.03
}
fn zero(_: f64) -> f64 {
    0.0
}

fn mjcf_sources(dir: &std::path::Path, items: &[(&str, &str)]) -> BTreeMap<String, ObjectSource> {
    items
        .iter()
        .map(|(name, xml)| {
            let f = dir.join(format!("{name}.xml"));
            std::fs::write(&f, xml).unwrap();
            (name.to_string(), ObjectSource::Mjcf(f))
        })
        .collect()
}

#[test]
fn a_door_from_mjcf_is_attached_under_the_clip_name_with_its_hinge_and_object_contact_bits() {
    let dir = temp_dir("door");
    let clip = clip_with(&[("door", door_pose)], &[("hinge", door_angle)], None);
    let cs = ClipScene::with_objects("door_scene", &clip, &mjcf_sources(&dir, &[("door", DOOR)]))
        .unwrap();
    let m = &cs.scene.model;
    let o = &cs.objects[0];
    assert_eq!((o.name.as_str(), o.asset), ("door", Asset::Custom));
    assert_eq!(m.id_to_name(MjtObjBase::mjOBJ_BODY, o.body), Some("door"));
    assert!(
        o.free_qpos.is_none(),
        "a door frame without a free joint stays where the clip puts it"
    );
    let hinge = m
        .name_to_id(MjtObjBase::mjOBJ_JOINT, "door/hinge")
        .expect("prefixed hinge");
    let range = m.jnt_range()[hinge];
    assert!(
        range[0].abs() < 1e-9 && (range[1] - 120f64.to_radians()).abs() < 1e-9,
        "the file's degrees: {range:?}"
    );
    assert_eq!(cs.extra_joint_qpos, vec![m.jnt_qposadr()[hinge] as usize]);
    // Colliding geoms: dynamic-object bits; the visual knob stays visual; all in group 2.
    for (g, collides) in [
        ("door/post", true),
        ("door/panel", true),
        ("door/knob", false),
    ] {
        let id = m
            .name_to_id(MjtObjBase::mjOBJ_GEOM, g)
            .unwrap_or_else(|| panic!("{g}"));
        assert_eq!(m.geom_group()[id], 2, "{g}");
        let bits = (m.geom_contype()[id], m.geom_conaffinity()[id]);
        assert_eq!(bits, if collides { (1, 3) } else { (0, 0) }, "{g}");
        assert_eq!(o.geoms.contains(&id), collides, "{g}");
    }
    // Posing the last frame opens the leaf by the clip's angle.
    let mut data = MjData::new(Arc::clone(m));
    let t = clip.num_frames() - 1;
    cs.pose(&mut data, &clip, t);
    let leaf = m.name_to_id(MjtObjBase::mjOBJ_BODY, "door/leaf").unwrap();
    let q = data.xquat()[leaf];
    let yaw = 2.0 * q[3].atan2(q[0]);
    assert!(
        (yaw - door_angle(t as f64 / 50.0)).abs() < 1e-6,
        "leaf yaw {yaw}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_wheeled_chair_follows_its_clip_joints_and_rolls_on_the_floor() {
    let dir = temp_dir("chair");
    let joints: Vec<(String, Angle)> = ["fl", "fr", "rl", "rr"]
        .iter()
        .flat_map(|c| {
            [
                (format!("swivel_{c}"), zero as Angle),
                (format!("wheel_{c}"), wheel_angle as Angle),
            ]
        })
        .collect();
    let jrefs: Vec<(&str, Angle)> = joints.iter().map(|(n, f)| (n.as_str(), *f)).collect();
    let clip = clip_with(&[("chair", chair_pose)], &jrefs, None);
    let cs = ClipScene::with_objects(
        "chair_scene",
        &clip,
        &mjcf_sources(&dir, &[("chair", &chair())]),
    )
    .unwrap();
    let m = &cs.scene.model;
    let o = &cs.objects[0];
    let free = o.free_qpos.expect("the chair's root has a free joint");
    assert_eq!(cs.extra_joint_qpos.len(), 8);
    let mut data = MjData::new(Arc::clone(m));
    cs.pose(&mut data, &clip, 100);
    let wheel = m
        .name_to_id(MjtObjBase::mjOBJ_JOINT, "chair/wheel_rr")
        .unwrap();
    assert!((data.qpos()[m.jnt_qposadr()[wheel] as usize] - wheel_angle(2.0)).abs() < 1e-9);
    // At rest on its wheels: starting at frame 0 with zero velocity, half a second of physics
    // keeps the chair on the floor (tyres collide with it) and upright.
    cs.pose(&mut data, &clip, 0);
    let z0 = data.qpos()[free + 2];
    for _ in 0..100 {
        data.step();
    }
    let z = data.qpos()[free + 2];
    assert!((z - z0).abs() < 0.01, "chair root z {z0} → {z}");
    let q = &data.qpos()[free + 3..free + 7];
    assert!(q[0].abs() > 0.99, "upright: {q:?}");
    // Pushed along +x it rolls: the root moves and the wheels turn with it.
    let x0 = data.qpos()[free];
    let w0 = data.qpos()[m.jnt_qposadr()[wheel] as usize];
    for _ in 0..200 {
        data.xfrc_applied_mut()[o.body][0] = 15.0;
        data.step();
    }
    let dx = data.qpos()[free] - x0;
    let dw = (data.qpos()[m.jnt_qposadr()[wheel] as usize] - w0).abs();
    assert!(dx > 0.05, "the chair moved {dx} m");
    assert!(dw > 0.5 * dx / 0.03, "wheel turned {dw} rad for {dx} m");
    assert!(
        (data.qpos()[free + 2] - z0).abs() < 0.01,
        "still on the floor"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn object_joints_that_differ_from_the_files_are_refused_listing_both_sides() {
    let dir = temp_dir("mismatch");
    let clip = clip_with(&[("door", door_pose)], &[("door_hinge", door_angle)], None);
    let err = ClipScene::with_objects("m", &clip, &mjcf_sources(&dir, &[("door", DOOR)]))
        .err()
        .expect("refused")
        .to_string();
    assert!(
        err.contains("door_hinge") && err.contains("door: hinge"),
        "{err}"
    );
    // A file with two top-level bodies, or a missing file, is refused naming it.
    let two = DOOR.replace("</worldbody>", "<body name=\"extra\"/></worldbody>");
    let err = ClipScene::with_objects("m", &clip, &mjcf_sources(&dir, &[("door", &two)]))
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("door.xml") && err.contains("exactly one top-level"),
        "{err}"
    );
    // A ball joint cannot follow a clip's one value per joint.
    let ball = DOOR.replace(
        r#"type="hinge" axis="0 0 1" range="0 120""#,
        r#"type="ball""#,
    );
    let err = ClipScene::with_objects(
        "m",
        &door_clip_hinge(),
        &mjcf_sources(&dir, &[("door", &ball)]),
    )
    .err()
    .unwrap()
    .to_string();
    assert!(
        err.contains("ball joint") && err.contains("door/hinge"),
        "{err}"
    );
    let gone: BTreeMap<String, ObjectSource> =
        [("door".to_string(), ObjectSource::Mjcf(dir.join("nope.xml")))].into();
    let err = ClipScene::with_objects("m", &clip, &gone)
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("nope.xml") && err.contains("does not exist"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_object_given_as_points_becomes_their_convex_hull() {
    // The default clip's box points under an unknown name, the platform kept.
    let mut parts = haic_sim::default_clip::generate().unwrap().into_parts();
    parts.body_names[NUM_TRACKED_BODIES] = "breadbox".into();
    let clip = MotionClip::from_parts(parts).unwrap();
    assert!(
        ClipScene::new("strict", &clip).is_err(),
        "no fallback without a source"
    );
    let src: BTreeMap<String, ObjectSource> = [(
        "breadbox".to_string(),
        ObjectSource::Hull {
            mass_kg: 1.7,
            friction: 0.6,
        },
    )]
    .into();
    let cs = ClipScene::with_objects("hull", &clip, &src).unwrap();
    let m = &cs.scene.model;
    let o = &cs.objects[0];
    assert_eq!(o.asset, Asset::Custom);
    assert!(o.free_qpos.is_some());
    assert!(
        (m.body_mass()[o.body] - 1.7).abs() < 1e-9,
        "{}",
        m.body_mass()[o.body]
    );
    let g = o.geoms[0];
    assert!(matches!(m.geom_type()[g], MjtGeomBase::mjGEOM_MESH));
    assert_eq!(
        (
            m.geom_group()[g],
            m.geom_contype()[g],
            m.geom_conaffinity()[g]
        ),
        (2, 1, 3)
    );
    assert_eq!(m.geom_friction()[g][0], 0.6);
    // The hull spans the points: its bounding half-extents are the box's (0.14, 0.18, 0.175).
    let aabb = m.geom_aabb()[g];
    for (k, h) in haic_sim::scene::BOX_HALF_M.iter().enumerate() {
        assert!(
            (aabb[3 + k] - h).abs() < 0.01,
            "half extent {k}: {} vs {h}",
            aabb[3 + k]
        );
    }
    // Flat points make no solid: the compile error names the hull objects.
    let mut flat = clip.parts().clone();
    let pts = flat.object_points.as_mut().unwrap();
    for p in pts.points.iter_mut().take(128) {
        p[2] = 0.0;
    }
    let flat = MotionClip::from_parts(flat).unwrap();
    let err = ClipScene::with_objects("flat", &flat, &src)
        .err()
        .expect("refused")
        .to_string();
    assert!(
        err.contains("convex-hull objects") && err.contains("breadbox"),
        "{err}"
    );
    // A hull needs the clip's points.
    let mut parts = clip.into_parts();
    parts.object_points = None;
    let bare = MotionClip::from_parts(parts).unwrap();
    let err = ClipScene::with_objects("hull", &bare, &src)
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("breadbox") && err.contains("object_points"),
        "{err}"
    );
}
