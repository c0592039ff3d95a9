//! Clips in their task's scene: building the scene a clip needs, posing robot and objects at a
//! frame, and the kinematic check behind `haic motion check`.
//!
//! Posing is kinematic: the floating base takes the clip's pelvis pose, hinges take `joint_pos`,
//! each dynamic object's free joint takes the object's `body_pos_w`/`body_quat_w`, object joints
//! (wheels) take their `joint_pos` columns by name; static bodies (terrain) are placed once from
//! frame 0. Then `mj_forward` computes body frames and contacts.

use crate::object_asset::{match_joints, ObjectSource};
use crate::placement::Placement;
use crate::robot::body_subtree;
use crate::scene::{build_scene_from, Asset, AssetGeometry, ObjectBuild};
use crate::{Scene, SimError};
use haic_core::math::{distance, quat_rotate_inv, Vec3};
use haic_core::motion::MotionClip;
use haic_core::robot::model::HandShape;
use haic_core::robot::{NUM_JOINTS, NUM_TRACKED_BODIES};
use mujoco_rs::prelude::*;
use std::collections::BTreeMap;
use std::sync::Arc;

/// One clip object inside a compiled scene.
#[derive(Debug, Clone)]
pub struct SceneObject {
    /// Clip body name.
    pub name: String,
    /// The asset it is.
    pub asset: Asset,
    /// Index of the body in the clip's `body_names`.
    pub clip_body: usize,
    /// MuJoCo body id.
    pub body: usize,
    /// `qpos` address of its free joint (7 numbers); `None` for static terrain.
    pub free_qpos: Option<usize>,
    /// `qvel` address of its free joint (6 numbers); `None` for static terrain.
    pub free_qvel: Option<usize>,
    /// Its colliding geoms.
    pub geoms: Vec<usize>,
}

/// A scene made for a clip, with the maps from clip indices to model addresses.
#[derive(Clone)]
pub struct ClipScene {
    /// The compiled scene.
    pub scene: Scene,
    /// The clip's objects, in clip order.
    pub objects: Vec<SceneObject>,
    /// `qpos` address of each clip joint beyond the robot's 29 (clip order).
    pub extra_joint_qpos: Vec<usize>,
    /// `qvel` address of each clip joint beyond the robot's 29 (clip order).
    pub extra_joint_dof: Vec<usize>,
    /// One line per element of an MJCF object file dropped because it cannot apply in the scene
    /// ([`crate::object_file`]); whoever builds a task prints them.
    pub notes: Vec<String>,
}

impl ClipScene {
    /// Builds the scene for `clip`: the G1 plus one shipped asset per clip object body, placed at
    /// its frame-0 pose. Fails if an object or joint name of the clip has no counterpart.
    pub fn new(name: &str, clip: &MotionClip) -> Result<Self, SimError> {
        Self::with_objects(name, clip, &BTreeMap::new())
    }

    /// As [`ClipScene::new`], where the clip objects named in `custom` come from their source (an
    /// MJCF file or the convex hull of the clip's points, [`crate::object_asset`]) instead of a
    /// shipped asset. A name in `custom` that is not a clip object is an error, as is a hull
    /// object whose clip has no `object_points`. The clip's object joints that no shipped asset
    /// has are matched by name to the MJCF objects' joints ([`match_joints`]).
    pub fn with_objects(
        name: &str,
        clip: &MotionClip,
        custom: &BTreeMap<String, ObjectSource>,
    ) -> Result<Self, SimError> {
        Self::with_geometry(
            name,
            clip,
            custom,
            HandShape::Capsule,
            &AssetGeometry::default(),
        )
    }

    /// As [`ClipScene::with_objects`], with the robot's colliders `robot` (a task's `[sim]
    /// hand_shape` and `ankle_colliders`; a [`HandShape`] alone has no ankle colliders) and the
    /// shipped assets shaped by `geometry` (`[sim] cart_handle_x_m`).
    pub fn with_geometry(
        name: &str,
        clip: &MotionClip,
        custom: &BTreeMap<String, ObjectSource>,
        robot: impl Into<haic_core::robot::geometry::RobotGeometry>,
        geometry: &AssetGeometry,
    ) -> Result<Self, SimError> {
        let names = clip.object_body_names();
        let missing = |kind: &'static str, n: &str| SimError::MissingName {
            model: name.to_string(),
            kind,
            name: n.to_string(),
        };
        if let Some(extra) = custom.keys().find(|k| !names.contains(k)) {
            return Err(SimError::ObjectAsset {
                object: extra.clone(),
                file: "the task's [objects] table".into(),
                message: format!(
                    "not an object of the clip (its objects: {})",
                    if names.is_empty() {
                        "none".into()
                    } else {
                        names.join(", ")
                    }
                ),
            });
        }
        let mut builds = Vec::new();
        for (k, n) in names.iter().enumerate() {
            let b = NUM_TRACKED_BODIES + k;
            let at = Placement {
                pos_m: clip.body_pos_w(0)[b],
                quat: clip.body_quat_w(0)[b],
            };
            let how = match custom.get(n) {
                Some(ObjectSource::Mjcf(file)) => ObjectBuild::Mjcf(file.as_path()),
                Some(ObjectSource::Hull { mass_kg, friction }) => {
                    let pts = clip.object_points().filter(|p| p.num_objects == names.len()).ok_or_else(|| SimError::ObjectAsset {
                        object: n.clone(),
                        file: "the clip".into(),
                        message: format!("a convex-hull object needs the clip's object_points for each of its {} objects", names.len()),
                    })?;
                    ObjectBuild::Hull { points: pts.object(k), mass_kg: *mass_kg, friction: *friction }
                }
                None => ObjectBuild::Shipped(Asset::from_body_name(n).ok_or_else(|| SimError::MissingName {
                    model: name.to_string(),
                    kind: "object asset (known: mybox, cart, skateboard, stairslope, platform, suitcase; other objects need an MJCF file or the clip's points)",
                    name: n.to_string(),
                })?),
            };
            builds.push((n.as_str(), how, at));
        }
        let (scene, notes) = build_scene_from(name, &builds, robot, geometry)?;
        let model = &scene.model;
        let mut objects = Vec::new();
        let mut mjcf_joints: Vec<(String, Vec<String>)> = Vec::new();
        for (k, (n, how, _)) in builds.iter().enumerate() {
            let asset = match how {
                ObjectBuild::Shipped(a) => *a,
                _ => Asset::Custom,
            };
            let body = model
                .name_to_id(MjtObjBase::mjOBJ_BODY, n)
                .ok_or_else(|| missing("body", n))?;
            // A free object has a free joint as its root's first joint; terrain and fixed custom
            // roots (a door frame) have none.
            let j = model.body_jntadr()[body];
            let free = asset.is_dynamic()
                && j >= 0
                && model.jnt_type()[j as usize] == MjtJoint::mjJNT_FREE;
            let (free_qpos, free_qvel) = if free {
                (
                    Some(model.jnt_qposadr()[j as usize] as usize),
                    Some(model.jnt_dofadr()[j as usize] as usize),
                )
            } else {
                (None, None)
            };
            let sub = body_subtree(model, body);
            let geoms = (0..model.ffi().ngeom as usize)
                .filter(|&g| {
                    sub.contains(&(model.geom_bodyid()[g] as usize)) && model.geom_contype()[g] != 0
                })
                .collect();
            if matches!(how, ObjectBuild::Mjcf(_)) {
                let prefix = format!("{n}/");
                let mut joints = Vec::new();
                for jj in 0..model.ffi().njnt as usize {
                    if sub.contains(&(model.jnt_bodyid()[jj] as usize))
                        && model.jnt_type()[jj] != MjtJoint::mjJNT_FREE
                    {
                        let full = model.id_to_name(MjtObjBase::mjOBJ_JOINT, jj).unwrap_or("");
                        // A clip carries one number per object joint: hinges and slides only.
                        if !matches!(
                            model.jnt_type()[jj],
                            MjtJoint::mjJNT_HINGE | MjtJoint::mjJNT_SLIDE
                        ) {
                            return Err(SimError::ObjectAsset {
                                object: n.to_string(),
                                file: match how {
                                    ObjectBuild::Mjcf(f) => f.display().to_string(),
                                    _ => String::new(),
                                },
                                message: format!("joint `{full}` is a ball joint: a clip gives one value per object joint, so only hinge and slide joints (and a free joint on the root) are supported"),
                            });
                        }
                        joints.push(
                            full.strip_prefix(&prefix)
                                .map(str::to_string)
                                .unwrap_or_else(|| format!("(unnamed joint {jj})")),
                        );
                    }
                }
                mjcf_joints.push((n.to_string(), joints));
            }
            objects.push(SceneObject {
                name: n.to_string(),
                asset,
                clip_body: NUM_TRACKED_BODIES + k,
                body,
                free_qpos,
                free_qvel,
                geoms,
            });
        }
        // Clip joints: a shipped asset's by its exact name, the rest matched to the MJCF objects.
        let shipped_joint = |n: &str| {
            model.name_to_id(MjtObjBase::mjOBJ_JOINT, n).filter(|&j| {
                objects.iter().any(|o| {
                    o.asset != Asset::Custom
                        && body_subtree(model, o.body).contains(&(model.jnt_bodyid()[j] as usize))
                })
            })
        };
        let mut scene_joint: Vec<Option<String>> = clip
            .object_joint_names()
            .iter()
            .map(|n| shipped_joint(n).map(|_| n.clone()))
            .collect();
        let rest: Vec<String> = clip
            .object_joint_names()
            .iter()
            .zip(&scene_joint)
            .filter(|(_, s)| s.is_none())
            .map(|(n, _)| n.clone())
            .collect();
        if !mjcf_joints.is_empty() {
            let mut matched = match_joints(&rest, &mjcf_joints)?.into_iter();
            for s in scene_joint.iter_mut().filter(|s| s.is_none()) {
                *s = matched.next();
            }
        }
        let (mut extra_joint_qpos, mut extra_joint_dof) = (Vec::new(), Vec::new());
        for (n, s) in clip.object_joint_names().iter().zip(&scene_joint) {
            let full = s.as_deref().ok_or_else(|| missing("joint", n))?;
            let j = model
                .name_to_id(MjtObjBase::mjOBJ_JOINT, full)
                .ok_or_else(|| missing("joint", full))?;
            extra_joint_qpos.push(model.jnt_qposadr()[j] as usize);
            extra_joint_dof.push(model.jnt_dofadr()[j] as usize);
        }
        Ok(Self {
            scene,
            objects,
            extra_joint_qpos,
            extra_joint_dof,
            notes,
        })
    }

    /// The free joints clip frames drive: `(qpos address, qvel address, clip body)` of the robot's
    /// floating base and of each dynamic object.
    fn free_joints(&self) -> impl Iterator<Item = (usize, usize, usize)> + '_ {
        let r = &self.scene.robot;
        std::iter::once((r.root_qpos, r.root_qvel, 0)).chain(
            self.objects
                .iter()
                .filter_map(|o| Some((o.free_qpos?, o.free_qvel?, o.clip_body))),
        )
    }

    /// Writes clip frame `t`'s positions into `qpos`: robot root and joints, each dynamic
    /// object's free joint, object joints.
    pub fn write_qpos(&self, qpos: &mut [f64], clip: &MotionClip, t: usize) {
        let r = &self.scene.robot;
        let (pos, quat, jp) = (clip.body_pos_w(t), clip.body_quat_w(t), clip.joint_pos(t));
        for (a, _, b) in self.free_joints() {
            qpos[a..a + 3].copy_from_slice(&pos[b]);
            qpos[a + 3..a + 7].copy_from_slice(&quat[b]);
        }
        for j in 0..NUM_JOINTS {
            qpos[r.joint_qpos[j]] = jp[j];
        }
        for (k, &a) in self.extra_joint_qpos.iter().enumerate() {
            qpos[a] = jp[NUM_JOINTS + k];
        }
    }

    /// Writes clip frame `t`'s velocities into `qvel` (zero elsewhere); free-joint angular
    /// velocities go from the clip's world frame to MuJoCo's body frame.
    pub fn write_qvel(&self, qvel: &mut [f64], clip: &MotionClip, t: usize) {
        let r = &self.scene.robot;
        let (quat, lin, ang, jv) = (
            clip.body_quat_w(t),
            clip.body_lin_vel_w(t),
            clip.body_ang_vel_w(t),
            clip.joint_vel(t),
        );
        qvel.fill(0.0);
        for (_, v, b) in self.free_joints() {
            qvel[v..v + 3].copy_from_slice(&lin[b]);
            qvel[v + 3..v + 6].copy_from_slice(&quat_rotate_inv(quat[b], ang[b]));
        }
        for j in 0..NUM_JOINTS {
            qvel[r.joint_qvel[j]] = jv[j];
        }
        for (k, &a) in self.extra_joint_dof.iter().enumerate() {
            qvel[a] = jv[NUM_JOINTS + k];
        }
    }

    /// Sets robot, objects and object joints to clip frame `t` (zero velocities) and runs
    /// `mj_forward`.
    pub fn pose<M: mujoco_rs::wrappers::mj_model::traits::ModelType>(
        &self,
        data: &mut MjData<M>,
        clip: &MotionClip,
        t: usize,
    ) {
        self.write_qpos(data.qpos_mut(), clip, t);
        data.qvel_mut().fill(0.0);
        data.forward();
    }
}

/// Thresholds of the kinematic check. Defaults are documented in the README.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CheckConfig {
    /// Foot contact turns on below this height of the ankle-roll frame above the ground or terrain
    /// under it, m (paper: 0.14).
    pub foot_height_m: f64,
    /// … and below this foot speed, m/s (paper: 1.0).
    pub foot_speed_m_s: f64,
    /// Hysteresis: contact turns off only above `(1 + h)·threshold` of either quantity.
    pub hysteresis: f64,
    /// Body–object contact when their geoms are closer than this, m.
    pub proximity_m: f64,
    /// Check fails above this robot–ground/terrain penetration, m. Gross errors (a robot below
    /// the floor, terrain in the wrong place) show as decimetres; retargeted mocap shows edge
    /// overlaps of a few centimetres (box_stair: a stance toe 7 cm into the first riser).
    pub max_ground_penetration_m: f64,
    /// Check fails below this foot-contact agreement (0–1).
    pub min_foot_contact_agreement: f64,
    /// Check fails above this mean end-effector–object distance while contact is labelled, m.
    pub max_contact_distance_m: f64,
    /// The wrists' object contacts count as the hands' (a task's `[sim] wrist_contacts`): a hand's
    /// distance to an object is then the nearer of its hand and wrist colliders'. Default false.
    pub wrist_contacts: bool,
}

impl Default for CheckConfig {
    fn default() -> Self {
        Self {
            foot_height_m: 0.14,
            foot_speed_m_s: 1.0,
            hysteresis: 0.1,
            proximity_m: 0.03,
            max_ground_penetration_m: 0.08,
            min_foot_contact_agreement: 0.75,
            max_contact_distance_m: 0.10,
            wrist_contacts: false,
        }
    }
}

/// Statistics of a per-frame quantity.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stat {
    pub max: f64,
    pub mean: f64,
}

impl Stat {
    fn of(v: &[f64]) -> Self {
        if v.is_empty() {
            return Self::default();
        }
        Self {
            max: v.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
            mean: v.iter().sum::<f64>() / v.len() as f64,
        }
    }
}

/// What `haic motion check` reports.
#[derive(Debug, Clone, PartialEq)]
pub struct ClipCheck {
    /// Frames checked.
    pub frames: usize,
    /// Deepest robot penetration into ground, terrain or objects per frame: max and mean over frames, m.
    pub penetration: Stat,
    /// Robot into ground/terrain only, m.
    pub ground_penetration: Stat,
    /// Robot into objects only, m.
    pub object_penetration: Stat,
    /// Objects into ground/terrain, m.
    pub object_ground_penetration: Stat,
    /// Ankle-roll frame height above the ground/terrain below it, per foot `[left, right]`: minimum over frames, m.
    pub foot_height_min_m: [f64; 2],
    /// … mean over frames where the clip labels the foot in contact, m (NaN if never).
    pub foot_height_in_contact_mean_m: [f64; 2],
    /// Fraction of (frame, foot) where our recomputed foot contact equals the clip's `feet_contact`.
    pub foot_contact_agreement: Option<f64>,
    /// Fraction of (frame, body) where proximity contact equals the clip's `body_contact`.
    pub body_contact_agreement: Option<f64>,
    /// Fraction of (frame, object) where end-effector proximity equals the clip's `object_contact`.
    pub object_contact_agreement: Option<f64>,
    /// Mean distance of the contact end effectors (hands; feet for the skateboard) to the object
    /// while `object_contact` is set, m (0 when touching or penetrating; None if never set).
    pub object_contact_hand_distance_m: Option<f64>,
    /// Distance between the clip's `body_pos_w` and our forward kinematics, over 28 bodies, m.
    pub fk_position_error: Stat,
    /// Where the deepest robot–ground/terrain penetration happens: (frame, robot geom, other geom).
    pub worst_ground_contact: Option<(usize, String, String)>,
    /// Largest movement of a static body (terrain) in the clip relative to frame 0, m.
    pub static_body_drift_m: f64,
    /// Reasons the check failed; empty when it passed.
    pub failures: Vec<String>,
}

/// Runs the kinematic check of `clip` in `cs`.
pub fn check_clip(cs: &ClipScene, clip: &MotionClip, cfg: &CheckConfig) -> ClipCheck {
    let model = cs.scene.model.clone();
    let mut data = MjData::new(Arc::clone(&model));
    let r = &cs.scene.robot;
    let robot_geoms = &r.robot_geoms;
    let object_geom = |g: usize| {
        cs.objects
            .iter()
            .position(|o| o.asset.is_dynamic() && o.geoms.contains(&g))
    };
    let t_n = clip.num_frames();
    let feet_labels = (0..t_n).all(|t| clip.feet_contact(t).is_some());
    let body_labels = (0..t_n).all(|t| clip.body_contact(t).is_some());
    let dynamic: Vec<&SceneObject> = cs.objects.iter().filter(|o| o.asset.is_dynamic()).collect();
    // Column k of object_contact ↔ the k-th dynamic object (terrain has no contact column).
    let n_cols = clip.object_contact_cols().min(dynamic.len());

    // Geoms of the body_contact columns: ankle-roll L/R, wrist roll/pitch/yaw L/R (subtrees).
    let col_bodies = [6usize, 12, 18, 19, 20, 25, 26, 27].map(|b| r.tracked_body[b]);
    let col_geoms: Vec<Vec<usize>> = col_bodies
        .iter()
        .map(|&b| {
            robot_geoms
                .iter()
                .cloned()
                .filter(|&g| model.geom_bodyid()[g] as usize == b)
                .collect()
        })
        .collect();

    let (mut pen, mut gpen, mut open, mut ogpen, mut fk) = (vec![], vec![], vec![], vec![], vec![]);
    let mut foot_min = [f64::INFINITY; 2];
    let (mut foot_in_sum, mut foot_in_n) = ([0.0; 2], [0usize; 2]);
    let mut foot_state = [false; 2];
    let (mut foot_agree, mut foot_total) = (0usize, 0usize);
    let (mut body_agree, mut body_total) = (0usize, 0usize);
    let (mut obj_agree, mut obj_total) = (0usize, 0usize);
    let (mut dist_sum, mut dist_n) = (0.0, 0usize);
    let mut drift: f64 = 0.0;
    let mut worst: Option<(f64, usize, usize, usize)> = None;
    // Rays see ground and terrain (group 0) only: not the robot (1), not objects (2).
    let ground_only: [u8; 6] = [1, 0, 0, 1, 1, 1];

    for t in 0..t_n {
        cs.pose(&mut data, clip, t);
        // Penetrations from MuJoCo's contacts (dist < 0 means overlap).
        let (mut p_all, mut p_g, mut p_o, mut p_og) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for c in data.contact().iter() {
            let (g1, g2) = (c.geom[0] as usize, c.geom[1] as usize);
            let depth = (-c.dist).max(0.0);
            let (r1, r2) = (robot_geoms.contains(&g1), robot_geoms.contains(&g2));
            let (o1, o2) = (object_geom(g1).is_some(), object_geom(g2).is_some());
            if r1 || r2 {
                p_all = p_all.max(depth);
                if o1 || o2 {
                    p_o = p_o.max(depth);
                } else {
                    p_g = p_g.max(depth);
                    if depth > 0.0 && worst.is_none_or(|w| depth > w.0) {
                        let (rg, og) = if r1 { (g1, g2) } else { (g2, g1) };
                        worst = Some((depth, t, rg, og));
                    }
                }
            } else if o1 != o2 {
                p_og = p_og.max(depth);
            }
        }
        pen.push(p_all);
        gpen.push(p_g);
        open.push(p_o);
        ogpen.push(p_og);

        // Forward kinematics against the clip's stored body positions.
        let bp = clip.body_pos_w(t);
        let mut e_sum = 0.0;
        for b in 0..NUM_TRACKED_BODIES {
            e_sum += distance(data.xpos()[r.tracked_body[b]], bp[b]);
        }
        fk.push(e_sum / NUM_TRACKED_BODIES as f64);

        // Static bodies stay where frame 0 put them.
        for o in cs.objects.iter().filter(|o| !o.asset.is_dynamic()) {
            drift = drift.max(distance(bp[o.clip_body], clip.body_pos_w(0)[o.clip_body]));
        }

        // Feet: ankle-roll frame height above the ground/terrain below it (a downward ray that sees
        // group 0 only), speed from the clip.
        let vel = clip.body_lin_vel_w(t);
        for k in 0..2 {
            let a = data.xpos()[r.foot_bodies[k]];
            let from: Vec3 = [a[0], a[1], a[2] + 0.5];
            let (hit, d) = data.ray(
                &from,
                &[0.0, 0.0, -1.0],
                Some(&ground_only),
                true,
                None,
                None,
            );
            let ground = if hit.is_some() && d >= 0.0 {
                from[2] - d
            } else {
                0.0
            };
            let height = a[2] - ground;
            foot_min[k] = foot_min[k].min(height);
            let speed = haic_core::math::norm(vel[if k == 0 { 6 } else { 12 }]);
            let on = height < cfg.foot_height_m && speed < cfg.foot_speed_m_s;
            let off = height > cfg.foot_height_m * (1.0 + cfg.hysteresis)
                || speed > cfg.foot_speed_m_s * (1.0 + cfg.hysteresis);
            if on {
                foot_state[k] = true;
            } else if off {
                foot_state[k] = false;
            }
            if let Some(lab) = clip.feet_contact(t) {
                let l = lab[k] > 0.5;
                foot_total += 1;
                foot_agree += (l == foot_state[k]) as usize;
                if l {
                    foot_in_sum[k] += height;
                    foot_in_n[k] += 1;
                }
            }
        }

        // Body–object proximity for the body_contact columns.
        let near = |geoms: &[usize], obj: &SceneObject, data: &mut MjData<Arc<MjModel>>| -> f64 {
            let mut best = f64::INFINITY;
            for &g in geoms {
                for &og in &obj.geoms {
                    best = best.min(data.geom_distance(g, og, 1.0, None));
                }
            }
            best
        };
        if let Some(lab) = clip.body_contact(t) {
            for (col, geoms) in col_geoms.iter().enumerate() {
                let d = dynamic
                    .iter()
                    .map(|o| near(geoms, o, &mut data))
                    .fold(f64::INFINITY, f64::min);
                body_total += 1;
                body_agree += ((d < cfg.proximity_m) == (lab[col] > 0.5)) as usize;
            }
        }
        // End effectors against each labelled object: "touching" if either is within the proximity;
        // the distance while labelled is averaged over the end effectors the clip marks in
        // `body_contact` (columns 0/1 ankles, 4/7 wrist yaw), else the nearer one.
        let labels = clip.object_contact(t).to_vec();
        let bc = clip.body_contact(t).map(|b| b.to_vec());
        for (k, o) in dynamic.iter().take(n_cols).enumerate() {
            let (eefs, cols) = if o.asset == Asset::Skateboard {
                (r.foot_geoms.map(|g| vec![g]), [0usize, 1])
            } else if cfg.wrist_contacts {
                (
                    [0, 1].map(|k| vec![r.hand_geoms[k], r.wrist_geoms[k]]),
                    [4usize, 7],
                )
            } else {
                (r.hand_geoms.map(|g| vec![g]), [4usize, 7])
            };
            let d: Vec<f64> = eefs
                .iter()
                .map(|g| near(g, o, &mut data).max(0.0))
                .collect();
            let touching = d.iter().any(|&x| x < cfg.proximity_m);
            let lab = labels[k] > 0.5;
            obj_total += 1;
            obj_agree += (touching == lab) as usize;
            if lab {
                let marked: Vec<f64> = match &bc {
                    Some(b) => (0..2).filter(|&i| b[cols[i]] > 0.5).map(|i| d[i]).collect(),
                    None => Vec::new(),
                };
                dist_sum += if marked.is_empty() {
                    d[0].min(d[1])
                } else {
                    marked.iter().sum::<f64>() / marked.len() as f64
                };
                dist_n += 1;
            }
        }
    }

    let frac = |a: usize, n: usize| {
        if n == 0 {
            None
        } else {
            Some(a as f64 / n as f64)
        }
    };
    let mut out = ClipCheck {
        frames: t_n,
        penetration: Stat::of(&pen),
        ground_penetration: Stat::of(&gpen),
        object_penetration: Stat::of(&open),
        object_ground_penetration: Stat::of(&ogpen),
        foot_height_min_m: foot_min,
        foot_height_in_contact_mean_m: [0, 1].map(|k| {
            if foot_in_n[k] > 0 {
                foot_in_sum[k] / foot_in_n[k] as f64
            } else {
                f64::NAN
            }
        }),
        foot_contact_agreement: if feet_labels {
            frac(foot_agree, foot_total)
        } else {
            None
        },
        body_contact_agreement: if body_labels {
            frac(body_agree, body_total)
        } else {
            None
        },
        object_contact_agreement: frac(obj_agree, obj_total),
        object_contact_hand_distance_m: if dist_n > 0 {
            Some(dist_sum / dist_n as f64)
        } else {
            None
        },
        fk_position_error: Stat::of(&fk),
        worst_ground_contact: worst.map(|(_, t, a, b)| {
            let name = |g: usize| {
                model
                    .id_to_name(MjtObjBase::mjOBJ_GEOM, g)
                    .unwrap_or("?")
                    .to_string()
            };
            (t, name(a), name(b))
        }),
        static_body_drift_m: drift,
        failures: Vec::new(),
    };
    if out.ground_penetration.max > cfg.max_ground_penetration_m {
        out.failures.push(format!(
            "robot–ground penetration {:.3} m > {:.3} m",
            out.ground_penetration.max, cfg.max_ground_penetration_m
        ));
    }
    if let Some(a) = out.foot_contact_agreement {
        if a < cfg.min_foot_contact_agreement {
            out.failures.push(format!(
                "foot-contact agreement {a:.3} < {:.3}",
                cfg.min_foot_contact_agreement
            ));
        }
    }
    if let Some(d) = out.object_contact_hand_distance_m {
        if d > cfg.max_contact_distance_m {
            out.failures.push(format!(
                "end effectors {d:.3} m from the object while contact is labelled (> {:.3} m)",
                cfg.max_contact_distance_m
            ));
        }
    }
    if out.static_body_drift_m > 1e-3 {
        out.failures.push(format!(
            "static body moves {:.3} m in the clip",
            out.static_body_drift_m
        ));
    }
    out
}
