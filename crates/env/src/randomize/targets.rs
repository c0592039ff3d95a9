//! Index resolution: the ids of everything the randomization touches in one scene's model
//! ([`DrTargets`], per object [`ObjectTarget`]) and the privileged layout.

use haic_sim::clip::ClipScene;
use haic_sim::mujoco_rs::prelude::*;
use haic_sim::robot::RobotIndex;
use haic_sim::scene::{
    Asset, BOARD_FRAME_HEIGHT_M, BOX_HALF_M, CART_FRAME_HEIGHT_M, STEP_HEIGHT_M,
};

use super::RandomizeError;

/// One clip object as the randomization sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectTarget {
    /// Clip body name.
    pub name: String,
    /// The asset it is.
    pub asset: Asset,
    /// Root body id (the free body, or the static terrain body).
    pub root: usize,
    /// Body ids of its subtree, root first, in body-id order.
    pub bodies: Vec<usize>,
    /// Every geom of the subtree (scaled), visual ones included.
    pub geoms: Vec<usize>,
    /// Its colliding geoms (friction, restitution).
    pub contact_geoms: Vec<usize>,
    /// Sites of the subtree.
    pub sites: Vec<usize>,
    /// Wheel bodies (`*_wheel`), body-id order: 4 for cart and skateboard, else empty.
    pub wheel_bodies: Vec<usize>,
    /// Dof ids of the randomized hinges: cart 8 (swivel and axle per caster), skateboard 4.
    pub wheel_dofs: Vec<usize>,
    /// Scale pivot in the root frame, m.
    pub pivot_m: [f64; 3],
    /// Height of the object's base below the pivot, m (box: half height; 0 for ground pivots).
    pub rest_depth_m: f64,
}

/// Ids of everything [`randomize`] touches in one scene's model, and the privileged layout.
#[derive(Debug, Clone, PartialEq)]
pub struct DrTargets {
    pub(super) nbody: usize,
    pub(super) ngeom: usize,
    pub(super) nv: usize,
    /// Robot bodies with mass (pelvis subtree), body-id order.
    pub robot_bodies: Vec<usize>,
    /// Bodies that get the CoM offset: pelvis, torso_link.
    pub com_bodies: [usize; 2],
    /// Foot sole geoms, left and right.
    pub foot_geoms: [usize; 2],
    /// Highest `geom_priority` of the base model.
    pub base_max_priority: i32,
    /// The clip's objects, clip order.
    pub objects: Vec<ObjectTarget>,
    /// Sum of the base robot body masses, kg.
    pub robot_base_mass_kg: f64,
    names: Vec<String>,
    pub(super) nominal_raw: Vec<f64>,
}

fn body_name(model: &MjModel, b: usize) -> String {
    model
        .id_to_name(MjtObjBase::mjOBJ_BODY, b)
        .unwrap_or("?")
        .to_string()
}

fn joint_name(model: &MjModel, j: usize) -> String {
    model
        .id_to_name(MjtObjBase::mjOBJ_JOINT, j)
        .unwrap_or("?")
        .to_string()
}

impl DrTargets {
    /// Finds the targets of `scene` in `model` (the scene's compiled base model, or a clone).
    pub fn new(model: &MjModel, scene: &ClipScene) -> Result<Self, RandomizeError> {
        let objects: Vec<(Asset, usize)> =
            scene.objects.iter().map(|o| (o.asset, o.body)).collect();
        Self::from_objects(model, &scene.scene.robot, &objects)
    }

    /// As [`DrTargets::new`], from the robot index and `(asset, root body id)` per object (clip
    /// order) — for scenes built without a clip.
    pub fn from_objects(
        model: &MjModel,
        robot: &RobotIndex,
        objects: &[(Asset, usize)],
    ) -> Result<Self, RandomizeError> {
        let nbody = model.ffi().nbody as usize;
        let ngeom = model.ffi().ngeom as usize;
        let nv = model.ffi().nv as usize;
        let pelvis = robot.pelvis;
        let rootid = model.body_rootid();
        let robot_bodies: Vec<usize> = (1..nbody)
            .filter(|&b| rootid[b] as usize == pelvis && model.body_mass()[b] > 0.0)
            .collect();
        let robot_base_mass_kg = robot_bodies.iter().map(|&b| model.body_mass()[b]).sum();
        let torso = model
            .name_to_id(MjtObjBase::mjOBJ_BODY, "torso_link")
            .ok_or_else(|| RandomizeError::Missing {
                kind: "body",
                name: "torso_link".into(),
            })?;
        let com_bodies = [pelvis, torso];
        for &b in &com_bodies {
            if model.body_simple()[b] != 0 {
                return Err(RandomizeError::Unsupported(format!(
                    "body `{}` is compiled as simple: its CoM cannot be offset",
                    body_name(model, b)
                )));
            }
        }
        let base_max_priority = model.geom_priority().iter().copied().max().unwrap_or(0);

        let mut objs = Vec::new();
        for &(asset, root) in objects {
            let bodies = haic_sim::robot::body_subtree(model, root);
            let in_sub = |b: i32| bodies.contains(&(b as usize));
            let geoms: Vec<usize> = (0..ngeom)
                .filter(|&g| in_sub(model.geom_bodyid()[g]))
                .collect();
            let contact_geoms: Vec<usize> = geoms
                .iter()
                .copied()
                .filter(|&g| model.geom_contype()[g] != 0 || model.geom_conaffinity()[g] != 0)
                .collect();
            let sites: Vec<usize> = (0..model.ffi().nsite as usize)
                .filter(|&s| in_sub(model.site_bodyid()[s]))
                .collect();
            let name = body_name(model, root);
            let mut wheel_bodies = Vec::new();
            let mut wheel_dofs = Vec::new();
            if matches!(asset, Asset::Cart | Asset::Skateboard) {
                wheel_bodies = bodies
                    .iter()
                    .copied()
                    .filter(|&b| body_name(model, b).ends_with("_wheel"))
                    .collect();
                for j in 0..model.ffi().njnt as usize {
                    if in_sub(model.jnt_bodyid()[j]) && model.jnt_type()[j] == MjtJoint::mjJNT_HINGE
                    {
                        wheel_dofs.push(model.jnt_dofadr()[j] as usize);
                    }
                }
                let want = if asset == Asset::Cart { 8 } else { 4 };
                if wheel_bodies.len() != 4 || wheel_dofs.len() != want {
                    return Err(RandomizeError::Unsupported(format!(
                        "`{name}`: expected 4 wheel bodies and {want} hinges, found {} and {}",
                        wheel_bodies.len(),
                        wheel_dofs.len()
                    )));
                }
            }
            let scaled = !matches!(asset, Asset::Suitcase | Asset::Custom);
            if scaled {
                for &g in &geoms {
                    let t = model.geom_type()[g];
                    if matches!(
                        t,
                        MjtGeomBase::mjGEOM_MESH
                            | MjtGeomBase::mjGEOM_HFIELD
                            | MjtGeomBase::mjGEOM_SDF
                    ) {
                        return Err(RandomizeError::Unsupported(format!(
                            "`{name}`: geom {g} is a mesh/hfield/sdf and cannot be scaled"
                        )));
                    }
                }
            }
            // Pivot: ground point below the frame for wheeled objects and terrain; the frame
            // itself for the box (and any simple body, whose CoM must stay at its origin).
            let ground = match asset {
                Asset::Cart => CART_FRAME_HEIGHT_M,
                Asset::Skateboard => BOARD_FRAME_HEIGHT_M,
                Asset::StairSlope | Asset::Platform => 1.5 * STEP_HEIGHT_M,
                Asset::Box => 0.0,
                Asset::Suitcase | Asset::Custom => 0.0,
            };
            // (Static terrain keeps its CoM, which has no dynamics, so a simple terrain body
            // still scales about the ground.)
            let (pivot_m, rest_depth_m) =
                if ground > 0.0 && (!asset.is_dynamic() || model.body_simple()[root] == 0) {
                    ([0.0, 0.0, -ground], 0.0)
                } else {
                    (
                        [0.0; 3],
                        if asset == Asset::Box {
                            BOX_HALF_M[2]
                        } else {
                            ground
                        },
                    )
                };
            objs.push(ObjectTarget {
                name,
                asset,
                root,
                bodies,
                geoms,
                contact_geoms,
                sites,
                wheel_bodies,
                wheel_dofs,
                pivot_m,
                rest_depth_m,
            });
        }

        let mut t = Self {
            nbody,
            ngeom,
            nv,
            robot_bodies,
            com_bodies,
            foot_geoms: robot.foot_geoms,
            base_max_priority,
            objects: objs,
            robot_base_mass_kg,
            names: Vec::new(),
            nominal_raw: Vec::new(),
        };
        t.names = t.layout_names(model);
        t.nominal_raw = t.nominal_values(model);
        debug_assert_eq!(t.names.len(), t.nominal_raw.len());
        Ok(t)
    }

    /// Length of [`DynParams::privileged`]: depends on the robot and the task's objects only.
    pub fn num_privileged(&self) -> usize {
        self.names.len()
    }

    /// Name of every privileged entry, in order (`robot/pelvis/mass_scale`, `cart/friction`, …).
    pub fn privileged_names(&self) -> &[String] {
        &self.names
    }

    fn layout_names(&self, model: &MjModel) -> Vec<String> {
        let mut n = Vec::new();
        for &b in &self.robot_bodies {
            n.push(format!("robot/{}/mass_scale", body_name(model, b)));
        }
        for &b in &self.com_bodies {
            for ax in ["x", "y", "z"] {
                n.push(format!("robot/{}/com_offset_{ax}_m", body_name(model, b)));
            }
        }
        n.push("robot/left_foot/friction".into());
        n.push("robot/right_foot/friction".into());
        for o in &self.objects {
            let on = &o.name;
            let dofj = |d: usize| joint_name(model, model.dof_jntid()[d] as usize);
            match o.asset {
                Asset::Box => {
                    n.extend([
                        format!("{on}/friction"),
                        format!("{on}/restitution"),
                        format!("{on}/mass_kg"),
                        format!("{on}/scale"),
                    ]);
                }
                Asset::Suitcase => {
                    n.extend([format!("{on}/friction"), format!("{on}/restitution")])
                }
                Asset::Custom => n.extend([
                    format!("{on}/friction"),
                    format!("{on}/restitution"),
                    format!("{on}/mass_scale"),
                ]),
                Asset::Cart | Asset::Skateboard => {
                    n.extend([
                        format!("{on}/friction"),
                        format!("{on}/restitution"),
                        format!("{on}/body_mass_kg"),
                    ]);
                    for &b in &o.wheel_bodies {
                        n.push(format!("{on}/{}/mass_kg", body_name(model, b)));
                    }
                    let (p1, p2) = if o.asset == Asset::Cart {
                        ("frictionloss_nm", "damping_nms")
                    } else {
                        ("armature_kgm2", "damping_nms")
                    };
                    for p in [p1, p2] {
                        for &d in &o.wheel_dofs {
                            n.push(format!("{on}/{}/{p}", dofj(d)));
                        }
                    }
                    n.push(format!("{on}/scale"));
                }
                Asset::StairSlope | Asset::Platform => n.push(format!("{on}/scale")),
            }
        }
        n
    }

    /// The privileged values (raw, SI) of an unrandomized model.
    fn nominal_values(&self, model: &MjModel) -> Vec<f64> {
        let mut v = Vec::new();
        v.extend(self.robot_bodies.iter().map(|_| 1.0));
        v.extend([0.0; 6]);
        v.extend(self.foot_geoms.map(|g| model.geom_friction()[g][0]));
        for o in &self.objects {
            let mu = o
                .contact_geoms
                .first()
                .map_or(0.0, |&g| model.geom_friction()[g][0]);
            match o.asset {
                Asset::Box => v.extend([mu, 0.0, model.body_mass()[o.root], 1.0]),
                Asset::Suitcase => v.extend([mu, 0.0]),
                Asset::Custom => v.extend([mu, 0.0, 1.0]),
                Asset::Cart | Asset::Skateboard => {
                    v.extend([mu, 0.0, model.body_mass()[o.root]]);
                    v.extend(o.wheel_bodies.iter().map(|&b| model.body_mass()[b]));
                    if o.asset == Asset::Cart {
                        v.extend(o.wheel_dofs.iter().map(|&d| model.dof_frictionloss()[d]));
                    } else {
                        v.extend(o.wheel_dofs.iter().map(|&d| model.dof_armature()[d]));
                    }
                    v.extend(o.wheel_dofs.iter().map(|&d| model.dof_damping()[d]));
                    v.push(1.0);
                }
                Asset::StairSlope | Asset::Platform => v.push(1.0),
            }
        }
        v
    }
}
