//! The paper's objects and terrains, and the scene builder that puts them beside the G1.
//!
//! Dimensions come from the paper's appendix ("Assets Description"); where the appendix and the
//! authors' clips disagree, the clips win, because their object poses must sit on the ground in
//! our scenes (each case is noted at the constant). Object frames are the clips' frames:
//!
//! | clip body    | object                | frame                                   |
//! |--------------|-----------------------|-----------------------------------------|
//! | `mybox`      | box 0.28 × 0.36 × 0.35 m, 1.3 kg | box centre                    |
//! | `cart`       | cart, 13 kg, 4 swivel casters    | deck centre, 0.16 m above ground |
//! | `skateboard` | skateboard, 3.269 kg, 4 wheels   | deck centre, 0.12 m above ground |
//! | `stairslope` | stair + platform + slope (static)| platform centre, 0.15 m up       |
//! | `platform`   | platform 0.80 × 0.80 × 0.30 m (static) | its centre, 0.15 m up      |
//! | `suitcase`   | HDMI's suitcase, approximated by a box (no published size) | clip frame |
//!
//! The reference scenes of the HAIC authors call the cart's and the skateboard's body
//! `board_deck` and the box `box`; [`REFERENCE_NAME_MAP`] is the one place that says so.

use crate::mjcf::{scene_xml, SceneExtras, WORLD_GEOM_ATTRS};
use crate::placement::Placement;
use crate::{Scene, SimError};
use haic_core::robot::geometry::RobotGeometry;
use std::fmt::Write;

/// Our body name → the body name in the HAIC authors' reference scenes.
pub const REFERENCE_NAME_MAP: [(&str, &str); 3] = [
    ("mybox", "box"),
    ("cart", "board_deck"),
    ("skateboard", "board_deck"),
];

/// Box: 0.36 m (length, along y) × 0.28 m (width, along x) × 0.35 m (height), paper appendix;
/// axes as in the clips' point clouds (x ±0.14, y ±0.18, z ±0.175). Half extents, m.
pub const BOX_HALF_M: [f64; 3] = [0.14, 0.18, 0.175];
/// Box mass, kg (paper appendix; the reference scenes use 1.0).
pub const BOX_MASS_KG: f64 = 1.3;

/// Cart deck plate: 0.90 m (length, x) × 0.60 m (width, y), 0.02 m thick. Half extents, m.
pub const CART_DECK_HALF_M: [f64; 3] = [0.45, 0.30, 0.01];
/// Height of the cart frame (deck centre) above ground with the wheels down, m (clips: 0.16).
/// The deck's underside is therefore 0.15 m up; the appendix quotes a 0.17 m clearance.
pub const CART_FRAME_HEIGHT_M: f64 = 0.16;
/// Top of the handle bar above ground, m (paper: 0.85).
pub const CART_HANDLE_HEIGHT_M: f64 = 0.85;
/// Where the cart's handle bar stands along the deck's long axis (x, cart frame), m: 0.40, as in
/// the clips' point cloud (the authors' scene: 0.45). [`AssetGeometry::cart_handle_x_m`] moves it.
pub const CART_HANDLE_X_M: f64 = 0.40;
/// Total cart mass, kg (paper: 13): deck 11 kg + 4 casters × (0.25 + 0.25) kg.
pub const CART_MASS_KG: f64 = 13.0;
/// Cart wheel radius, m; caster pivot 0.04 m below the deck frame, axle 0.07 m below the pivot,
/// so the wheel bottoms sit 0.16 m below the frame.
pub const CART_WHEEL_RADIUS_M: f64 = 0.05;

/// Skateboard deck: 0.80 m long, 0.24 m wide (paper), 0.02 m thick (clip point cloud). Half extents.
pub const BOARD_DECK_HALF_M: [f64; 3] = [0.40, 0.12, 0.01];
/// Height of the skateboard frame (deck centre) above ground, m (clips: 0.12; the appendix's
/// 0.12–0.14 m clearance is "under load" of the deck's upturned edges, which we do not model).
pub const BOARD_FRAME_HEIGHT_M: f64 = 0.12;
/// Skateboard wheel: diameter 6.85 cm, thickness 5 cm (paper).
pub const BOARD_WHEEL_RADIUS_M: f64 = 0.03425;
/// Skateboard wheel half thickness, m.
pub const BOARD_WHEEL_HALF_WIDTH_M: f64 = 0.025;
/// Skateboard total mass, kg (paper): deck and trucks 2.869 kg + 4 wheels × 0.1 kg.
pub const BOARD_MASS_KG: f64 = 3.269;

/// Stair: three 0.10 m steps with 0.30 m treads over a 0.90 m run; platform 0.80 × 0.80 m at
/// 0.30 m; slope rising 0.30 m over 1.10 m (≈ 15°). All from the appendix.
pub const STEP_HEIGHT_M: f64 = 0.10;
/// Tread depth of each step, m.
pub const STEP_TREAD_M: f64 = 0.30;
/// Side of the square platform, m.
pub const PLATFORM_SIDE_M: f64 = 0.80;
/// Slope length along its surface, m, and its rise, m.
pub const SLOPE_LENGTH_M: f64 = 1.10;
/// Rise of the slope, m.
pub const SLOPE_RISE_M: f64 = 0.30;

/// An object or terrain a scene can hold, keyed by its clip body name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Asset {
    Box,
    Cart,
    Skateboard,
    StairSlope,
    Platform,
    Suitcase,
    /// An object the task brings: a body tree from an MJCF file or the convex hull of the clip's
    /// points ([`crate::object_asset`]). Dynamic; its body carries the clip's name, and
    /// [`asset_body`] has no text for it (the scene builder makes it from its source).
    Custom,
}

impl Asset {
    /// The asset for a clip body name.
    pub fn from_body_name(name: &str) -> Option<Self> {
        match name {
            "mybox" => Some(Self::Box),
            "cart" => Some(Self::Cart),
            "skateboard" => Some(Self::Skateboard),
            "stairslope" => Some(Self::StairSlope),
            "platform" => Some(Self::Platform),
            "suitcase" => Some(Self::Suitcase),
            _ => None,
        }
    }
    /// The body name it has in our scenes (= in the clips).
    pub fn body_name(self) -> &'static str {
        match self {
            Self::Box => "mybox",
            Self::Cart => "cart",
            Self::Skateboard => "skateboard",
            Self::StairSlope => "stairslope",
            Self::Platform => "platform",
            Self::Suitcase => "suitcase",
            // A placeholder: each custom object's body has its own clip name.
            Self::Custom => "custom",
        }
    }
    /// Whether it moves (has a free joint). Terrain is static.
    pub fn is_dynamic(self) -> bool {
        !matches!(self, Self::StairSlope | Self::Platform)
    }
    /// Names of its extra joints in MJCF order.
    pub fn joint_names(self) -> Vec<String> {
        match self {
            Self::Cart => CORNERS
                .iter()
                .flat_map(|c| [format!("{c}_wheel_joint_0"), format!("{c}_wheel_joint_1")])
                .collect(),
            Self::Skateboard => CORNERS.iter().map(|c| format!("{c}_wheel_joint")).collect(),
            _ => Vec::new(),
        }
    }
}

const CORNERS: [&str; 4] = ["front_left", "front_right", "rear_left", "rear_right"];
const CORNER_SIGNS: [[f64; 2]; 4] = [[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]];

fn box_inertia(mass: f64, half: [f64; 3]) -> [f64; 3] {
    let (x, y, z) = (
        (2.0 * half[0]).powi(2),
        (2.0 * half[1]).powi(2),
        (2.0 * half[2]).powi(2),
    );
    [
        mass * (y + z) / 12.0,
        mass * (x + z) / 12.0,
        mass * (x + y) / 12.0,
    ]
}

fn f3(v: [f64; 3]) -> String {
    format!("{} {} {}", v[0], v[1], v[2])
}

/// Shape settings of the shipped assets that a task may change (`[sim] cart_handle_x_m`); the
/// default is the shipped shapes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AssetGeometry {
    /// The cart's handle bar (both posts and the bar) at this x of the cart frame, m. Default
    /// [`CART_HANDLE_X_M`].
    pub cart_handle_x_m: f64,
}

impl Default for AssetGeometry {
    fn default() -> Self {
        Self {
            cart_handle_x_m: CART_HANDLE_X_M,
        }
    }
}

/// The MJCF `<body>` of one asset at `at`, in the shipped shapes.
pub fn asset_body(asset: Asset, at: Placement) -> String {
    asset_body_with(asset, at, &AssetGeometry::default())
}

/// The MJCF `<body>` of one asset at `at`, shaped by `geometry`.
pub fn asset_body_with(asset: Asset, at: Placement, geometry: &AssetGeometry) -> String {
    let p = f3(at.pos_m);
    let q = format!(
        "{} {} {} {}",
        at.quat[0], at.quat[1], at.quat[2], at.quat[3]
    );
    let mut s = String::new();
    // Dynamic objects' geoms go in group 2, terrain stays in group 0 (rays for foot heights skip 1 and 2).
    let obj_attrs = format!(r#"group="2" {WORLD_GEOM_ATTRS}"#);
    let a: &str = if asset.is_dynamic() {
        &obj_attrs
    } else {
        WORLD_GEOM_ATTRS
    };
    match asset {
        Asset::Box => {
            let _ = write!(
                s,
                r#"    <body name="mybox" pos="{p}" quat="{q}">
      <freejoint name="mybox_joint"/>
      <inertial pos="0 0 0" mass="{BOX_MASS_KG}" diaginertia="{}"/>
      <geom name="mybox_geom" type="box" size="{}" {a} friction="0.8 0.005 0.0001" rgba="0.85 0.65 0.4 1"/>
    </body>
"#,
                f3(box_inertia(BOX_MASS_KG, BOX_HALF_M)),
                f3(BOX_HALF_M)
            );
        }
        Asset::Suitcase => {
            // HDMI publishes no suitcase size. A 0.24 × 0.26 × 0.60 m, 3 kg box placed in the clip's
            // object frame where the clip's hands hold it (wrist frames at x −0.23…−0.11 m,
            // y ±0.12…0.24 m, z 0.18…0.50 m of that frame): approximate, for checks only.
            let _ = write!(
                s,
                r#"    <body name="suitcase" pos="{p}" quat="{q}">
      <freejoint name="suitcase_joint"/>
      <inertial pos="-0.17 0 0.3" mass="3" diaginertia="0.107 0.104 0.031"/>
      <geom name="suitcase_geom" type="box" size="0.12 0.13 0.3" pos="-0.17 0 0.3" {a} rgba="0.3 0.3 0.5 1"/>
    </body>
"#
            );
        }
        Asset::Cart => {
            let deck_mass = CART_MASS_KG - 8.0 * 0.25;
            let _ = writeln!(s, r#"    <body name="cart" pos="{p}" quat="{q}">"#);
            let _ = writeln!(s, r#"      <freejoint name="cart_joint"/>"#);
            let _ = writeln!(
                s,
                r#"      <inertial pos="0 0 0.1" mass="{deck_mass}" diaginertia="{}"/>"#,
                f3(box_inertia(deck_mass, [0.45, 0.3, 0.2]))
            );
            let _ = writeln!(
                s,
                r#"      <geom name="cart_deck" type="box" size="{}" {a} rgba="0.7 0.45 0.45 1"/>"#,
                f3(CART_DECK_HALF_M)
            );
            // Handle at the +x end (x = CART_HANDLE_X_M unless the geometry moves it): two posts
            // rising to a bar whose top is CART_HANDLE_HEIGHT_M above ground.
            let bar_z = CART_HANDLE_HEIGHT_M - CART_FRAME_HEIGHT_M - 0.02;
            let hx = geometry.cart_handle_x_m;
            for (side, y) in [("left", 0.25), ("right", -0.25)] {
                let _ = writeln!(
                    s,
                    r#"      <geom name="cart_post_{side}" type="capsule" size="0.018" fromto="{hx} {y} 0.01 {hx} {y} {bar_z}" {a} rgba="0.8 0.4 0.4 1"/>"#
                );
            }
            let _ = writeln!(
                s,
                r#"      <geom name="cart_handle" type="capsule" size="0.02" fromto="{hx} 0.27 {bar_z} {hx} -0.27 {bar_z}" {a} rgba="0.8 0.4 0.4 1"/>"#
            );
            for (c, sg) in CORNERS.iter().zip(CORNER_SIGNS) {
                let _ = write!(
                    s,
                    r#"      <body name="{c}_caster" pos="{} {} -0.04">
        <joint name="{c}_wheel_joint_0" type="hinge" axis="0 0 1" damping="0.001" frictionloss="0.001"/>
        <inertial pos="0 0 0" mass="0.25" diaginertia="0.0004 0.0004 0.0004"/>
        <geom name="{c}_caster_geom" type="cylinder" size="0.02 0.01" contype="0" conaffinity="0" rgba="0.3 0.3 0.3 1"/>
        <body name="{c}_wheel" pos="-0.02 0 -0.07">
          <joint name="{c}_wheel_joint_1" type="hinge" axis="0 1 0" damping="0.001" frictionloss="0.001"/>
          <inertial pos="0 0 0" mass="0.25" diaginertia="0.0002 0.0003 0.0002"/>
          <geom name="{c}_wheel_geom" type="cylinder" size="{CART_WHEEL_RADIUS_M} 0.02" quat="0.7071068 0.7071068 0 0" {a} rgba="0.2 0.2 0.2 1"/>
        </body>
      </body>
"#,
                    0.35 * sg[0],
                    0.25 * sg[1]
                );
            }
            let _ = writeln!(s, "    </body>");
        }
        Asset::Skateboard => {
            let deck_mass = BOARD_MASS_KG - 4.0 * 0.1;
            let axle_below = BOARD_FRAME_HEIGHT_M - BOARD_WHEEL_RADIUS_M;
            let _ = writeln!(s, r#"    <body name="skateboard" pos="{p}" quat="{q}">"#);
            let _ = writeln!(s, r#"      <freejoint name="skateboard_joint"/>"#);
            let _ = writeln!(
                s,
                r#"      <inertial pos="0 0 -0.02" mass="{deck_mass}" diaginertia="{}"/>"#,
                f3(box_inertia(deck_mass, [0.4, 0.12, 0.03]))
            );
            let _ = writeln!(
                s,
                r#"      <geom name="skateboard_deck" type="box" size="{}" {a} friction="1.2 0.005 0.0001" rgba="0.55 0.75 0.45 1"/>"#,
                f3(BOARD_DECK_HALF_M)
            );
            for (c, sg) in CORNERS.iter().zip(CORNER_SIGNS) {
                let _ = write!(
                    s,
                    r#"      <body name="{c}_wheel" pos="{} {} {}">
        <joint name="{c}_wheel_joint" type="hinge" axis="0 1 0" damping="0.0005" frictionloss="0.005"/>
        <inertial pos="0 0 0" mass="0.1" diaginertia="0.00004 0.00006 0.00004"/>
        <geom name="{c}_wheel_geom" type="cylinder" size="{BOARD_WHEEL_RADIUS_M} {BOARD_WHEEL_HALF_WIDTH_M}" quat="0.7071068 0.7071068 0 0" {a} rgba="0.9 0.5 0.1 1"/>
      </body>
"#,
                    0.25 * sg[0],
                    0.095 * sg[1],
                    -axle_below
                );
            }
            let _ = writeln!(s, "    </body>");
        }
        Asset::Platform => {
            let half = PLATFORM_SIDE_M / 2.0;
            let fz = 1.5 * STEP_HEIGHT_M;
            let _ = writeln!(s, r#"    <body name="platform" pos="{p}" quat="{q}">"#);
            let _ = writeln!(
                s,
                r#"      <geom name="platform_top" type="box" size="{half} {half} {fz}" {a} rgba="0.8 0.55 0.35 1"/>"#
            );
            let _ = writeln!(s, "    </body>");
        }
        // Built from its source by `build_scene_from` (MJCF attach or hull mesh), not from text here.
        Asset::Custom => {}
        Asset::StairSlope => {
            // Frame: platform centre (its top is 0.15 m above the frame). Stair on −x, slope on +x.
            let top = 3.0 * STEP_HEIGHT_M;
            let half = PLATFORM_SIDE_M / 2.0;
            let fz = top / 2.0; // frame height above ground
            let _ = writeln!(s, r#"    <body name="stairslope" pos="{p}" quat="{q}">"#);
            let _ = writeln!(
                s,
                r#"      <geom name="platform" type="box" size="{half} {half} {fz}" {a} rgba="0.8 0.55 0.35 1"/>"#
            );
            for k in 0..3 {
                // Step k (0 = lowest) spans from the platform edge back by (3 − k) treads.
                let run = (3 - k) as f64 * STEP_TREAD_M;
                let cx = -half - run / 2.0;
                let cz = (k as f64 + 0.5) * STEP_HEIGHT_M - fz;
                let _ = writeln!(
                    s,
                    r#"      <geom name="step{}" type="box" size="{} {half} {}" pos="{cx} 0 {cz}" {a} rgba="0.7 0.9 0.5 1"/>"#,
                    k + 1,
                    run / 2.0,
                    STEP_HEIGHT_M / 2.0
                );
            }
            let angle = (SLOPE_RISE_M / SLOPE_LENGTH_M).asin();
            let (c, sn) = ((angle / 2.0).cos(), (angle / 2.0).sin());
            let t = 0.01;
            // Plate whose top surface runs from the platform's top edge down to the ground.
            let cx = half + SLOPE_LENGTH_M / 2.0 * angle.cos() - t / 2.0 * angle.sin();
            let cz = top - SLOPE_LENGTH_M / 2.0 * angle.sin() - t / 2.0 * angle.cos() - fz;
            let _ = writeln!(
                s,
                r#"      <geom name="slope_plane" type="box" size="{} {half} {}" pos="{cx} 0 {cz}" quat="{c} 0 {sn} 0" {a} rgba="0.8 0.55 0.35 1"/>"#,
                SLOPE_LENGTH_M / 2.0,
                t / 2.0
            );
            let _ = writeln!(s, "    </body>");
        }
    }
    s
}

/// Builds the scene for a set of clip object bodies with their placements.
///
/// `objects` are `(clip body name, placement)`; an unknown name is an error naming it.
pub fn build_scene(name: &str, objects: &[(&str, Placement)]) -> Result<Scene, SimError> {
    let mut extras = SceneExtras::default();
    for (body, at) in objects {
        let asset = Asset::from_body_name(body).ok_or_else(|| SimError::MissingName {
            model: name.to_string(),
            kind: "object asset (known: mybox, cart, skateboard, stairslope, platform, suitcase)",
            name: body.to_string(),
        })?;
        extras.worldbody.push_str(&asset_body(asset, *at));
    }
    Scene::from_xml(name, &scene_xml(name, &extras))
}

/// How [`build_scene_from`] makes one clip object.
#[derive(Debug, Clone, Copy)]
pub enum ObjectBuild<'a> {
    /// A shipped asset ([`asset_body`]).
    Shipped(Asset),
    /// The convex hull of `points` (object frame, m), with its mass (kg) and sliding friction.
    Hull {
        points: &'a [haic_core::math::Vec3],
        mass_kg: f64,
        friction: f64,
    },
    /// The one top-level body of an MJCF file, attached through mjSpec.
    Mjcf(&'a std::path::Path),
}

/// Builds a scene whose objects may be shipped assets, hulls or MJCF files:
/// `(clip body name, how, placement)` per object, with the robot's colliders `robot` (a
/// `HandShape` alone: no ankle colliders) and the
/// shipped assets shaped by `geometry`. With shipped assets only it compiles the same
/// text as [`build_scene`]; MJCF objects go through mjSpec ([`crate::object_asset`] says why).
/// Also returns one note per element of an MJCF file dropped because it cannot apply in the
/// scene ([`crate::object_file`]).
pub fn build_scene_from(
    name: &str,
    objects: &[(&str, ObjectBuild, Placement)],
    robot: impl Into<RobotGeometry>,
    geometry: &AssetGeometry,
) -> Result<(Scene, Vec<String>), SimError> {
    let mut extras = SceneExtras {
        robot: robot.into(),
        ..SceneExtras::default()
    };
    let mut mjcf = Vec::new();
    for (body, how, at) in objects {
        match how {
            ObjectBuild::Shipped(asset) => extras
                .worldbody
                .push_str(&asset_body_with(*asset, *at, geometry)),
            ObjectBuild::Hull {
                points,
                mass_kg,
                friction,
            } => {
                let (a, b) = crate::object_asset::hull_xml(body, points, *mass_kg, *friction, *at)?;
                extras.assets.push_str(&a);
                extras.worldbody.push_str(&b);
            }
            ObjectBuild::Mjcf(file) => mjcf.push((*body, *file, *at)),
        }
    }
    let xml = scene_xml(name, &extras);
    if mjcf.is_empty() {
        return Scene::from_xml(name, &xml)
            .map(|s| (s, Vec::new()))
            .map_err(|e| hull_error(e, objects));
    }
    let load = |m: String| SimError::Load {
        model: name.to_string(),
        message: m,
    };
    let mut spec =
        mujoco_rs::prelude::MjSpec::from_xml_string(&xml).map_err(|e| load(format!("{e:?}")))?;
    let mut notes = Vec::new();
    for (body, file, at) in mjcf {
        notes.extend(crate::object_asset::attach_mjcf(&mut spec, body, file, at)?);
    }
    let model = spec.compile().map_err(|e| load(format!("{e:?}")))?;
    Scene::from_model(name, model)
        .map(|s| (s, notes))
        .map_err(|e| hull_error(e, objects))
}

/// A compile error of a scene with hull objects names them: a flat or degenerate point set is
/// the usual cause.
fn hull_error(e: SimError, objects: &[(&str, ObjectBuild, Placement)]) -> SimError {
    let hulls: Vec<&str> = objects
        .iter()
        .filter(|o| matches!(o.1, ObjectBuild::Hull { .. }))
        .map(|o| o.0)
        .collect();
    match e {
        SimError::Load { model, message } if !hulls.is_empty() => SimError::Load {
            model,
            message: format!("{message} (the scene has convex-hull objects built from the clip's points: {}; a flat or degenerate point set cannot make a hull)", hulls.join(", ")),
        },
        e => e,
    }
}

/// Default placement of an asset in front of the robot (used where no clip says otherwise).
pub fn default_placement(asset: Asset) -> Placement {
    let id = [1.0, 0.0, 0.0, 0.0];
    let yaw180 = [0.0, 0.0, 0.0, 1.0];
    match asset {
        Asset::Box => Placement {
            pos_m: [0.5, 0.0, BOX_HALF_M[2]],
            quat: id,
        },
        Asset::Cart => Placement {
            pos_m: [0.7, 0.0, CART_FRAME_HEIGHT_M],
            quat: yaw180,
        },
        Asset::Skateboard => Placement {
            pos_m: [0.1, -0.3, BOARD_FRAME_HEIGHT_M],
            quat: id,
        },
        Asset::StairSlope => Placement {
            pos_m: [2.0, 0.0, 1.5 * STEP_HEIGHT_M],
            quat: id,
        },
        Asset::Platform => Placement {
            pos_m: [0.65, 0.0, 1.5 * STEP_HEIGHT_M],
            quat: id,
        },
        Asset::Suitcase => Placement {
            pos_m: [0.5, 0.0, 0.275],
            quat: id,
        },
        Asset::Custom => Placement {
            pos_m: [0.5, 0.0, 0.3],
            quat: id,
        },
    }
}

/// The clip object bodies of each of the paper's tasks (task name = clip folder name), in clip
/// order, and of the embedded `default` task.
pub const TASK_OBJECTS: [(&str, &[&str]); 11] = [
    ("default", &["mybox", "platform"]),
    ("board6", &["skateboard"]),
    ("box_1", &["mybox"]),
    ("box_slope", &["mybox", "stairslope"]),
    ("box_slopestair", &["mybox", "stairslope"]),
    ("box_stair", &["mybox", "stairslope"]),
    ("box_stairslope", &["mybox", "stairslope"]),
    ("pull_cart", &["cart"]),
    ("push_cart", &["cart"]),
    ("pull_cart_box", &["mybox", "cart"]),
    ("push_cart_box", &["mybox", "cart"]),
];

/// The object bodies of a task, or `None` for an unknown task.
pub fn task_objects(task: &str) -> Option<&'static [&'static str]> {
    TASK_OBJECTS
        .iter()
        .find(|(t, _)| *t == task)
        .map(|(_, o)| *o)
}

/// A task's scene with every object at its [`default_placement`].
pub fn task_scene_default(task: &str) -> Result<Scene, SimError> {
    let objs = task_objects(task).ok_or_else(|| SimError::MissingName {
        model: "task registry".into(),
        kind: "task",
        name: task.to_string(),
    })?;
    let placed: Vec<(&str, Placement)> = objs
        .iter()
        .map(|o| {
            (
                *o,
                default_placement(Asset::from_body_name(o).expect("registry names known assets")),
            )
        })
        .collect();
    build_scene(&format!("haic_{task}"), &placed)
}
