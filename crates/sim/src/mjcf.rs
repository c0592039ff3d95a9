//! MJCF text for the G1 and for whole scenes, generated from [`haic_core::robot::model`].
//!
//! Conventions of the generated robot:
//! * one `<motor>` actuator per hinge, in the canonical joint order, `ctrlrange` = ± the motor's
//!   effort limit; torques come from our PD loop ([`crate::pd`]), computed every physics substep;
//! * joint `armature` = the motor's reflected inertia, `actuatorfrcrange` = ± effort limit;
//! * robot collision geoms have `contype=2 conaffinity=1`, world and object geoms
//!   `contype=1 conaffinity=3`: the robot collides with the ground, terrain and objects, but not
//!   with itself (as in HDMI's G1 configuration — self-collision is off there too);
//! * physics at 200 Hz (`timestep` 0.005 s) with MuJoCo's Newton solver, 10 iterations.

use haic_core::robot::geometry::{robot_colliders, RobotGeometry};
use haic_core::robot::model::{BodySpec, Collider, Shape, BODIES};
use haic_core::robot::{JOINT_MOTORS, JOINT_NAMES};
use std::fmt::Write;

/// Physics time step, s (200 Hz, the paper's simulation rate).
pub const PHYSICS_DT_S: f64 = 0.005;

fn v3(v: [f64; 3]) -> String {
    format!("{} {} {}", v[0], v[1], v[2])
}
fn v4(v: [f64; 4]) -> String {
    format!("{} {} {} {}", v[0], v[1], v[2], v[3])
}

/// The `<geom>` element of one collider, with the given contact bits.
pub fn collider_geom(c: &Collider, attrs: &str) -> String {
    match c.shape {
        Shape::Sphere { center_m, radius_m } => format!(
            r#"<geom name="{}" type="sphere" size="{}" pos="{}" {attrs}/>"#,
            c.name,
            radius_m,
            v3(center_m)
        ),
        Shape::Capsule {
            from_m,
            to_m,
            radius_m,
        } => format!(
            r#"<geom name="{}" type="capsule" size="{}" fromto="{} {}" {attrs}/>"#,
            c.name,
            radius_m,
            v3(from_m),
            v3(to_m)
        ),
        Shape::Box { center_m, half_m } => format!(
            r#"<geom name="{}" type="box" size="{}" pos="{}" {attrs}/>"#,
            c.name,
            v3(half_m),
            v3(center_m)
        ),
    }
}

/// Contact bits and material of robot collision geoms (geom group 1: rays that look for the ground skip it).
pub const ROBOT_GEOM_ATTRS: &str = r#"group="1" contype="2" conaffinity="1" condim="3" friction="1.0 0.005 0.0001" rgba="0.55 0.6 0.65 1""#;
/// Contact bits of world, terrain and object geoms.
pub const WORLD_GEOM_ATTRS: &str = r#"contype="1" conaffinity="3" condim="3""#;

fn write_body(out: &mut String, b: &BodySpec, depth: usize, robot: RobotGeometry) {
    let pad = "  ".repeat(depth + 2);
    let quat = if b.quat == [1.0, 0.0, 0.0, 0.0] {
        String::new()
    } else {
        format!(r#" quat="{}""#, v4(b.quat))
    };
    let pos = if b.parent.is_none() {
        "0 0 0.8".to_string()
    } else {
        v3(b.pos_m)
    };
    let _ = writeln!(out, r#"{pad}<body name="{}" pos="{pos}"{quat}>"#, b.name);
    let _ = writeln!(
        out,
        r#"{pad}  <inertial pos="{}" quat="{}" mass="{}" diaginertia="{}"/>"#,
        v3(b.com_m),
        v4(b.inertia_quat),
        b.mass_kg,
        v3(b.diag_inertia_kg_m2)
    );
    match b.joint {
        None => {
            let _ = writeln!(out, r#"{pad}  <freejoint name="floating_base_joint"/>"#);
            let _ = writeln!(
                out,
                r#"{pad}  <site name="imu_in_pelvis" pos="0.04525 0 -0.08339" size="0.01"/>"#
            );
        }
        Some(h) => {
            let j = JOINT_NAMES
                .iter()
                .position(|n| *n == h.name)
                .expect("canonical joint");
            let m = JOINT_MOTORS[j];
            let _ = writeln!(
                out,
                r#"{pad}  <joint name="{}" axis="{}" range="{} {}" armature="{}" actuatorfrcrange="{} {}"/>"#,
                h.name,
                v3(h.axis),
                h.range_rad[0],
                h.range_rad[1],
                m.armature(),
                -m.effort_limit_nm(),
                m.effort_limit_nm()
            );
        }
    }
    for c in robot_colliders(robot).iter().filter(|c| c.body == b.name) {
        let _ = writeln!(out, "{pad}  {}", collider_geom(c, ROBOT_GEOM_ATTRS));
    }
    if b.name == "left_wrist_yaw_link" || b.name == "right_wrist_yaw_link" {
        let side = if b.name.starts_with("left") {
            "left"
        } else {
            "right"
        };
        let _ = writeln!(
            out,
            r#"{pad}  <site name="{side}_palm" pos="0.08 0 0" size="0.01"/>"#
        );
    }
    if b.name == "torso_link" {
        let _ = writeln!(
            out,
            r#"{pad}  <site name="imu_in_torso" pos="-0.03959 -0.00224 0.14792" size="0.01"/>"#
        );
    }
    for child in BODIES.iter().filter(|c| c.parent == Some(b.name)) {
        write_body(out, child, depth + 1, robot);
    }
    let _ = writeln!(out, "{pad}</body>");
}

/// The robot's `<body>` tree (pelvis and below) with the colliders of `robot` (hand shape,
/// ankles), indented for a `<worldbody>`.
pub fn robot_bodies(robot: RobotGeometry) -> String {
    let mut out = String::new();
    let root = BODIES
        .iter()
        .find(|b| b.parent.is_none())
        .expect("a root body");
    write_body(&mut out, root, 0, robot);
    out
}

/// The robot's `<actuator>` children: one torque motor per hinge, canonical order.
pub fn robot_actuators() -> String {
    let mut out = String::new();
    for (j, name) in JOINT_NAMES.iter().enumerate() {
        let e = JOINT_MOTORS[j].effort_limit_nm();
        let _ = writeln!(
            out,
            r#"    <motor name="{name}" joint="{name}" ctrlrange="{} {e}"/>"#,
            -e
        );
    }
    out
}

/// Pieces a scene adds around the robot.
#[derive(Debug, Clone, Default)]
pub struct SceneExtras {
    /// Elements for `<asset>` (meshes, hfields, materials).
    pub assets: String,
    /// Bodies and geoms for `<worldbody>` besides the robot and the floor.
    pub worldbody: String,
    /// Elements for `<contact>` (excludes, pairs).
    pub contact: String,
    /// The robot's colliders (default: capsule hands, no ankle colliders).
    pub robot: RobotGeometry,
}

/// A complete MJCF model: the G1 on a flat floor plus `extras`.
pub fn scene_xml(model_name: &str, extras: &SceneExtras) -> String {
    format!(
        r#"<mujoco model="{model_name}">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{PHYSICS_DT_S}" iterations="10" ls_iterations="20" integrator="Euler" cone="pyramidal"/>
  <size memory="8M"/>
  <visual><global offwidth="1280" offheight="720"/></visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3" width="256" height="256"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true"/>
{assets}  </asset>
  <worldbody>
    <light name="sun" pos="0 0 4" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="grid" {WORLD_GEOM_ATTRS} friction="1.0 0.005 0.0001"/>
{robot}{world}  </worldbody>
  <contact>
{contact}  </contact>
  <actuator>
{act}  </actuator>
</mujoco>
"#,
        assets = extras.assets,
        robot = robot_bodies(extras.robot),
        world = extras.worldbody,
        contact = extras.contact,
        act = robot_actuators(),
    )
}

/// The plain G1 scene: robot on a flat floor.
pub fn g1_scene_xml() -> String {
    scene_xml("haic_g1_flat", &SceneExtras::default())
}
