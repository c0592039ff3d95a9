//! MJCF object files written as people write them (an object library's style): sensors on their
//! own bodies and sites, `<default>` classes with `childclass`, materials and textures, OBJ and
//! STL meshes under `<compiler meshdir>`, `<include>`, tendons, equality constraints, contact
//! excludes, and the actuators, keyframes and options that cannot apply in our scene. Each is
//! attached beside the G1, compiled and stepped; the files are written here, in a folder that is
//! neither the working folder nor a task file's.

use haic_sim::mujoco_rs::prelude::*;
use haic_sim::placement::Placement;
use haic_sim::scene::{build_scene_from, ObjectBuild};
use haic_sim::Scene;
use std::path::{Path, PathBuf};
use std::sync::Arc;

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("haic_object_files_{tag}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(d.join("meshes")).unwrap();
    d
}

/// The 8 corners and 12 outward triangles of a cube of half side `h` centred at the origin.
fn cube(h: f32) -> (Vec<[f32; 3]>, Vec<[usize; 3]>) {
    let v = (0..8)
        .map(|i| {
            [
                if i & 1 == 0 { -h } else { h },
                if i & 2 == 0 { -h } else { h },
                if i & 4 == 0 { -h } else { h },
            ]
        })
        .collect();
    let f = vec![
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ];
    (v, f)
}

fn write_obj(path: &Path, h: f32) {
    let (v, f) = cube(h);
    let mut s = String::new();
    for p in v {
        s.push_str(&format!("v {} {} {}\n", p[0], p[1], p[2]));
    }
    for t in f {
        s.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
    }
    std::fs::write(path, s).unwrap();
}

/// Binary STL (the form MuJoCo reads): 80-byte header, triangle count, per triangle a normal,
/// three vertices and a 2-byte attribute.
fn write_stl(path: &Path, h: f32) {
    let (v, f) = cube(h);
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&(f.len() as u32).to_le_bytes());
    for t in f {
        for x in [0f32; 3] {
            b.extend_from_slice(&x.to_le_bytes());
        }
        for k in t {
            for x in v[k] {
                b.extend_from_slice(&x.to_le_bytes());
            }
        }
        b.extend_from_slice(&[0, 0]);
    }
    std::fs::write(path, b).unwrap();
}

/// A cart in an object library's style: sensors naming its own root body, a site and a joint,
/// a frame sensor relative to the root, a fixed and a spatial tendon, a joint equality and a
/// connect of a wheel to the root, a contact exclude and pair, default classes through `childclass`, a
/// material with a builtin texture, an OBJ and an STL mesh under `meshdir`, and assets from an
/// `<include>`d file.
const CART: &str = r#"<mujoco model="library_cart">
  <compiler angle="radian" meshdir="meshes"/>
  <include file="cart_assets.xml"/>
  <asset><mesh name="bin_stl" file="bin.stl"/></asset>
  <default>
    <default class="cart">
      <geom rgba="0.6 0.4 0.2 1" friction="0.9 0.005 0.0001"/>
      <default class="wheel">
        <geom type="sphere" size="0.05" rgba="0.1 0.1 0.1 1"/>
        <joint type="hinge" axis="0 1 0" damping="0.01"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="cart_body" pos="0 0 0.1" childclass="cart">
      <freejoint name="root"/>
      <geom name="deck" type="box" size="0.3 0.2 0.02" material="wood" mass="5"/>
      <geom name="crate" type="mesh" mesh="crate_obj" pos="0.1 0 0.12" mass="1"/>
      <geom name="bin" type="mesh" mesh="bin_stl" pos="-0.1 0 0.12" mass="1"/>
      <site name="top" pos="0 0 0.03" size="0.05"/>
      <body name="wheel_l" pos="0.2 0.15 -0.05" childclass="wheel">
        <joint name="axle_l"/>
        <geom name="tyre_l" mass="0.2"/>
        <site name="hub_l"/>
      </body>
      <body name="wheel_r" pos="-0.2 0.15 -0.05">
        <joint name="axle_r" class="wheel"/>
        <geom name="tyre_r" class="wheel" mass="0.2"/>
      </body>
    </body>
  </worldbody>
  <tendon>
    <fixed name="axles"><joint joint="axle_l" coef="1"/><joint joint="axle_r" coef="-1"/></fixed>
    <spatial name="strap"><site site="top"/><site site="hub_l"/></spatial>
  </tendon>
  <equality>
    <joint joint1="axle_l" joint2="axle_r"/>
    <connect body1="wheel_l" body2="cart_body" anchor="0 0 0"/>
  </equality>
  <contact>
    <exclude body1="cart_body" body2="wheel_l"/>
    <pair geom1="tyre_l" geom2="tyre_r"/>
  </contact>
  <sensor>
    <framepos name="root_pos" objtype="body" objname="cart_body"/>
    <framepos name="top_in_root" objtype="site" objname="top" reftype="xbody" refname="cart_body"/>
    <subtreecom name="com" body="cart_body"/>
    <touch name="load" site="top"/>
    <jointpos name="axle" joint="axle_l"/>
    <tendonpos name="strap_len" tendon="strap"/>
  </sensor>
</mujoco>
"#;

/// The `<include>`d assets of [`CART`] (a mesh file under the main file's `meshdir`).
const CART_ASSETS: &str = r#"<mujoco>
  <asset>
    <texture name="grain" type="2d" builtin="checker" width="32" height="32" rgb1="0.7 0.5 0.3" rgb2="0.5 0.3 0.1"/>
    <material name="wood" texture="grain" texrepeat="2 2"/>
    <mesh name="crate_obj" file="crate.obj"/>
  </asset>
</mujoco>
"#;

/// Writes [`CART`] (with `edit` applied) and its include and meshes into `dir`; returns its path.
fn write_cart(dir: &Path, edit: impl Fn(&str) -> String) -> PathBuf {
    write_obj(&dir.join("meshes/crate.obj"), 0.08);
    write_stl(&dir.join("meshes/bin.stl"), 0.06);
    std::fs::write(dir.join("cart_assets.xml"), CART_ASSETS).unwrap();
    let f = dir.join("cart.xml");
    std::fs::write(&f, edit(CART)).unwrap();
    f
}

fn at() -> Placement {
    Placement {
        pos_m: [3.0, 0.0, 0.0],
        quat: [1.0, 0.0, 0.0, 0.0],
    }
}

fn scene_with(name: &str, file: &Path) -> Result<(Scene, Vec<String>), haic_sim::SimError> {
    build_scene_from(
        "objects",
        &[(name, ObjectBuild::Mjcf(file), at())],
        haic_core::robot::model::HandShape::Capsule,
        &haic_sim::scene::AssetGeometry::default(),
    )
}

fn id(m: &MjModel, kind: MjtObjBase, name: &str) -> usize {
    m.name_to_id(kind, name)
        .unwrap_or_else(|| panic!("{kind:?} `{name}` not in the scene"))
}

/// `dim` values of sensor `name`.
fn sensor<'a>(m: &MjModel, d: &'a MjData<Arc<MjModel>>, name: &str, dim: usize) -> &'a [f64] {
    let s = id(m, MjtObjBase::mjOBJ_SENSOR, name);
    let a = m.sensor_adr()[s] as usize;
    &d.sensordata()[a..a + dim]
}

/// Steps `n` physics steps and checks that the state stays finite.
fn step_finite(d: &mut MjData<Arc<MjModel>>, n: usize) {
    for k in 0..n {
        d.step();
        assert!(
            d.qpos().iter().chain(d.qvel()).all(|x| x.is_finite()),
            "non-finite state after {k} steps"
        );
    }
    d.forward();
}

/// The cart attached under `name`: every element compiles with the root's references renamed,
/// the sensors read the renamed bodies, and 400 steps stay finite.
fn check_cart(name: &str) {
    let dir = temp_dir(name);
    let file = write_cart(&dir, str::to_string);
    let (scene, notes) = scene_with(name, &file).unwrap();
    assert!(notes.is_empty(), "{notes:?}");
    let m = &*scene.model;
    let body = id(m, MjtObjBase::mjOBJ_BODY, name);
    assert_eq!(m.ffi().nu, 29, "the robot's motors only");
    // Default classes: the childclass gives the left tyre the wheel's sphere, the class
    // attribute the right one; the deck inherits the cart class's friction.
    for t in ["tyre_l", "tyre_r"] {
        let g = id(m, MjtObjBase::mjOBJ_GEOM, &format!("{name}/{t}"));
        assert!(
            matches!(m.geom_type()[g], MjtGeomBase::mjGEOM_SPHERE),
            "{t}"
        );
        assert!((m.geom_size()[g][0] - 0.05).abs() < 1e-12, "{t}");
    }
    let axle = id(m, MjtObjBase::mjOBJ_JOINT, &format!("{name}/axle_r"));
    assert!((m.dof_damping()[m.jnt_dofadr()[axle] as usize] - 0.01).abs() < 1e-12);
    let deck = id(m, MjtObjBase::mjOBJ_GEOM, &format!("{name}/deck"));
    assert!((m.geom_friction()[deck][0] - 0.9).abs() < 1e-6);
    // Material and texture, renamed with the object.
    let wood = id(m, MjtObjBase::mjOBJ_MATERIAL, &format!("{name}/wood"));
    assert_eq!(m.geom_matid()[deck], wood as i32);
    id(m, MjtObjBase::mjOBJ_TEXTURE, &format!("{name}/grain"));
    // The OBJ and the STL mesh, found under the file's meshdir: cubes of 0.16 and 0.12 m.
    for (g, mesh, h) in [("crate", "crate_obj", 0.08), ("bin", "bin_stl", 0.06)] {
        let g = id(m, MjtObjBase::mjOBJ_GEOM, &format!("{name}/{g}"));
        let mesh = id(m, MjtObjBase::mjOBJ_MESH, &format!("{name}/{mesh}"));
        assert_eq!(m.geom_dataid()[g], mesh as i32);
        assert_eq!(m.mesh_vertnum()[mesh], 8);
        let half = &m.geom_aabb()[g][3..];
        assert!(half.iter().all(|x| (x - h).abs() < 1e-6), "{half:?}");
    }
    // Tendons, equalities and the exclude are the object's, on its renamed elements.
    assert_eq!((m.ffi().ntendon, m.ffi().neq, m.ffi().nexclude), (2, 2, 1));
    let (tl, tr) = (
        id(m, MjtObjBase::mjOBJ_GEOM, &format!("{name}/tyre_l")),
        id(m, MjtObjBase::mjOBJ_GEOM, &format!("{name}/tyre_r")),
    );
    assert_eq!(m.ffi().npair, 1);
    assert_eq!(
        (m.pair_geom1()[0], m.pair_geom2()[0]),
        (tl as i32, tr as i32)
    );
    let connect = (0..m.ffi().neq as usize)
        .find(|&e| matches!(m.eq_type()[e], MjtEq::mjEQ_CONNECT))
        .unwrap();
    let wheel = id(m, MjtObjBase::mjOBJ_BODY, &format!("{name}/wheel_l"));
    assert_eq!(
        (m.eq_obj1id()[connect], m.eq_obj2id()[connect]),
        (wheel as i32, body as i32)
    );
    // 400 steps (2 s) on the floor beside the falling robot: finite, and the sensors read the
    // renamed bodies.
    let mut d = MjData::new(Arc::clone(&scene.model));
    step_finite(&mut d, 400);
    // `objtype="body"` is the body's inertial frame (`xipos`), `"xbody"` its own frame.
    let (xpos, xipos) = (d.xpos()[body], d.xipos()[body]);
    let pos = sensor(m, &d, &format!("{name}/root_pos"), 3);
    assert!(
        (0..3).all(|k| (pos[k] - xipos[k]).abs() < 1e-9),
        "{pos:?} vs {xipos:?}"
    );
    assert!(
        (xpos[0] - 3.0).abs() < 0.05 && xpos[1].abs() < 0.05,
        "in place: {xpos:?}"
    );
    assert!(xpos[2] > 0.0 && xpos[2] < 0.12, "on the floor: {xpos:?}");
    let rel = sensor(m, &d, &format!("{name}/top_in_root"), 3);
    assert!(
        (rel[2] - 0.03).abs() < 1e-9 && rel[0].abs() < 1e-9,
        "{rel:?}"
    );
    let com = sensor(m, &d, &format!("{name}/com"), 3);
    assert!((com[0] - xpos[0]).abs() < 0.1, "{com:?}");
    let j = sensor(m, &d, &format!("{name}/axle"), 1)[0];
    assert_eq!(
        j,
        d.qpos()
            [m.jnt_qposadr()[id(m, MjtObjBase::mjOBJ_JOINT, &format!("{name}/axle_l"))] as usize]
    );
    let strap = sensor(m, &d, &format!("{name}/strap_len"), 1)[0];
    assert!(strap > 0.1 && strap.is_finite(), "{strap}");
    assert!(sensor(m, &d, &format!("{name}/load"), 1)[0] >= 0.0);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_library_cart_with_sensors_tendons_equalities_classes_and_meshes_attaches_and_steps() {
    check_cart("trolley");
}

#[test]
fn an_object_named_as_its_files_root_body_keeps_its_sensors() {
    // The issue's case: the task calls the object what the file calls its root.
    check_cart("cart_body");
}

#[test]
fn actuators_keyframes_actuator_sensors_and_options_are_dropped_with_a_note() {
    let dir = temp_dir("dropped");
    let file = write_cart(&dir, |x| {
        x.replace(
            "<include",
            r#"<option timestep="0.01" gravity="0 0 -1"/>
  <include"#,
        )
        .replace(
            "</sensor>",
            r#"  <actuatorfrc name="drive_force" actuator="drive"/>
  </sensor>
  <actuator>
    <velocity name="drive" joint="axle_l" kv="5"/>
    <position joint="axle_r" kp="10"/>
  </actuator>
  <keyframe><key name="rest" qpos="0 0 0.1 1 0 0 0 0 0"/></keyframe>"#,
        )
    });
    let (scene, notes) = scene_with("trolley", &file).unwrap();
    let m = &*scene.model;
    assert_eq!((m.ffi().nu, m.ffi().nkey), (29, 0));
    assert!(m
        .name_to_id(MjtObjBase::mjOBJ_SENSOR, "trolley/drive_force")
        .is_none());
    assert_eq!(m.opt().timestep, haic_sim::mjcf::PHYSICS_DT_S);
    let text = notes.join("\n");
    assert_eq!(notes.len(), 5, "{text}");
    for want in [
        "<sensor> `drive_force`",
        "<actuator> `drive` (on `axle_l`)",
        "<actuator> unnamed (on `axle_r`)",
        "<keyframe> key `rest`",
        "<option> (timestep 0.01, gravity",
    ] {
        assert!(text.contains(want), "{want}: {text}");
    }
    assert!(
        notes
            .iter()
            .all(|n| n.contains("object `trolley`") && n.contains("cart.xml")),
        "{text}"
    );
    let mut d = MjData::new(Arc::clone(&scene.model));
    step_finite(&mut d, 300);
    std::fs::remove_dir_all(&dir).ok();
}

/// An edit of [`CART`]'s text.
type Edit = Box<dyn Fn(&str) -> String>;

#[test]
fn a_missing_mesh_an_undefined_class_or_a_dangling_sensor_is_refused_naming_file_and_element() {
    let dir = temp_dir("bad");
    let cases: [(&str, Edit, &[&str]); 4] = [
        (
            "missing mesh",
            Box::new(|x: &str| x.to_string()),
            &[
                "<mesh> `bin_stl`",
                "file=\"bin.stl\"",
                "meshes/bin.stl",
                "meshdir=\"meshes\"",
            ],
        ),
        (
            "undefined class",
            Box::new(|x: &str| x.replace(r#"class="wheel" mass"#, r#"class="whee" mass"#)),
            &["unknown default class name 'whee'", "Element 'geom'"],
        ),
        (
            "dangling sensor",
            Box::new(|x: &str| x.replace(r#"body="cart_body"/>"#, r#"body="cart_bod"/>"#)),
            &["could not compile the file on its own", "cart_bod"],
        ),
        (
            "two roots",
            Box::new(|x: &str| x.replace("</worldbody>", "<body name=\"extra\"/></worldbody>")),
            &["exactly one top-level"],
        ),
    ];
    for (what, edit, wants) in cases {
        let file = write_cart(&dir, edit);
        if what == "missing mesh" {
            std::fs::remove_file(dir.join("meshes/bin.stl")).unwrap();
        }
        let err = scene_with("trolley", &file).err().expect(what).to_string();
        assert!(
            err.contains("trolley") && err.contains("cart.xml"),
            "{what}: {err}"
        );
        for w in wants {
            assert!(err.contains(w), "{what}: `{w}` not in: {err}");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}
