//! A task resolved against its clip and scene: everything the environments of one task share.

use crate::config::TaskConfig;
use crate::obs::ObsLayout;
use crate::randomize::DrTargets;
use crate::EnvError;
use haic_core::contract::{ActionMapping, ReferenceLayout, ReferenceObject, TaskDescription};
use haic_core::motion::MotionClip;
use haic_core::robot::model::HandShape;
use haic_core::robot::{tracked_body_index, NUM_ACTIONS, NUM_TRACKED_BODIES};
use haic_sim::clip::ClipScene;
use haic_sim::object_asset::{ObjectSource, HULL_DEFAULT_FRICTION, HULL_DEFAULT_MASS_KG};
use haic_sim::pd::ActionMap;
use haic_sim::scene::Asset;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Control rate of every task, Hz (the clips must be at this frame rate); defined once in
/// `haic_core::contract` (re-exported here for the crates that name it through haic-env).
use haic_core::contract::CONTROL_HZ;

/// One clip object as the task sees it.
#[derive(Debug, Clone)]
pub struct TaskObject {
    /// Index among the clip's object bodies (0 = first body after the robot's 28).
    pub index: usize,
    /// The asset.
    pub asset: Asset,
    /// Column of `object_contact` for a dynamic object (k-th dynamic object ↔ column k).
    pub contact_col: Option<usize>,
    /// Robot body ids of its two contact end effectors (wrist-yaw links, or ankle-roll links for
    /// the skateboard), and the matching `body_contact` columns.
    pub eef_bodies: [usize; 2],
    /// Tracked-body indices (clip order) of the end effectors.
    pub eef_tracked: [usize; 2],
    /// `body_contact` columns of the end effectors.
    pub eef_cols: [usize; 2],
    /// Robot geoms of the end effectors (hand capsules or foot boxes).
    pub eef_geoms: [usize; 2],
    /// Further robot geoms whose contact counts as the end effector's (the wrists for hands, with
    /// `[sim] wrist_contacts`).
    pub eef_extra_geoms: [Option<usize>; 2],
}

impl TaskObject {
    /// The object as the reference observation sees it (the contract's plain data).
    pub fn reference(&self) -> ReferenceObject {
        ReferenceObject {
            index: self.index,
            contact_col: self.contact_col,
            eef_tracked: self.eef_tracked,
            eef_cols: self.eef_cols,
        }
    }
}

/// Everything shared by the environments of one task.
pub struct TaskSpec {
    /// Task name.
    pub name: String,
    /// Resolved configuration.
    pub cfg: TaskConfig,
    /// The reference clip.
    pub clip: Arc<MotionClip>,
    /// The scene built for the clip (its model is the base every env copies).
    pub scene: ClipScene,
    /// Objects in clip order (dynamic and static).
    pub objects: Vec<TaskObject>,
    /// Tracked-body indices of the keypoints `[K]`.
    pub keypoints: Vec<usize>,
    /// Tracked-body indices of the upper body (torso, shoulders, elbows, wrists).
    pub upper: Vec<usize>,
    /// Tracked-body indices of the lower body (hips, knees, ankles).
    pub lower: Vec<usize>,
    /// Action → target rule.
    pub action_map: ActionMap,
    /// Observation layout of the three groups.
    pub layout: ObsLayout,
    /// What domain randomization touches.
    pub dr: DrTargets,
    /// Robot weight, N.
    pub robot_weight_n: f64,
    /// Whether the scene has terrain (then ground heights come from rays).
    pub has_terrain: bool,
    /// Geom ids of every dynamic object (box, cart, skateboard, suitcase, custom objects): a foot
    /// touching one of these is not grounded.
    pub dynamic_geoms: Vec<usize>,
    /// How objects without a shipped asset were made, and what of their MJCF files was dropped
    /// (one line each; printed when the task is built).
    pub notes: Vec<String>,
}

/// The sources of the clip objects that no shipped asset describes, from the task's `[objects]`
/// table and the clip (`haic_sim::object_asset`), with a note per object built as a hull.
///
/// An `[objects.<name>]` entry with `mjcf` is that file; one without is a hull of the clip's
/// points (`mass_kg`, `friction`, defaults 2.0 kg and 0.8). A clip object with neither a shipped
/// asset nor an entry becomes a hull with the defaults when the clip has `object_points`, and is
/// an error naming it when it does not.
pub fn object_sources(
    task: &str,
    cfg: &TaskConfig,
    clip: &MotionClip,
) -> Result<(BTreeMap<String, ObjectSource>, Vec<String>), EnvError> {
    let invalid = |field: String, expected: &str, found: String| EnvError::Invalid {
        task: task.into(),
        field,
        expected: expected.into(),
        found,
    };
    let has_points = clip
        .object_points()
        .is_some_and(|p| p.num_objects == clip.object_body_names().len());
    let mut out = BTreeMap::new();
    let mut notes = Vec::new();
    for (name, o) in &cfg.objects {
        if let Some(file) = &o.mjcf {
            for (field, v) in [("mass_kg", o.mass_kg), ("friction", o.friction)] {
                if v.is_some() {
                    return Err(invalid(
                        format!("objects.{name}.{field}"),
                        "absent for an MJCF object (the file sets its masses and frictions; mass_kg and friction are for hull objects)",
                        format!("{v:?}"),
                    ));
                }
            }
            out.insert(name.clone(), ObjectSource::Mjcf(PathBuf::from(file)));
        } else {
            let (mass_kg, friction) = (
                o.mass_kg.unwrap_or(HULL_DEFAULT_MASS_KG),
                o.friction.unwrap_or(HULL_DEFAULT_FRICTION),
            );
            if !(mass_kg.is_finite() && mass_kg > 0.0) {
                return Err(invalid(
                    format!("objects.{name}.mass_kg"),
                    "a mass in kg > 0",
                    mass_kg.to_string(),
                ));
            }
            if !(friction.is_finite() && friction >= 0.0) {
                return Err(invalid(
                    format!("objects.{name}.friction"),
                    "a sliding friction coefficient ≥ 0",
                    friction.to_string(),
                ));
            }
            out.insert(name.clone(), ObjectSource::Hull { mass_kg, friction });
        }
    }
    for name in clip.object_body_names() {
        if out.contains_key(name) || Asset::from_body_name(name).is_some() {
            continue;
        }
        if !has_points {
            return Err(invalid(
                format!("objects.{name}"),
                "an `mjcf = \"FILE.xml\"` entry: the clip object has no shipped asset (mybox, cart, skateboard, stairslope, platform, suitcase) and the clip has no object_points to build a hull from",
                "no entry".into(),
            ));
        }
        out.insert(
            name.clone(),
            ObjectSource::Hull {
                mass_kg: HULL_DEFAULT_MASS_KG,
                friction: HULL_DEFAULT_FRICTION,
            },
        );
    }
    for (name, src) in &out {
        if let ObjectSource::Hull { mass_kg, friction } = src {
            let n = clip.object_points().map_or(0, |p| p.points_per_object);
            notes.push(format!(
                "object `{name}`: no asset file, built as the convex hull of the clip's {n} object points ({mass_kg} kg, friction {friction}; set [objects.{name}] mass_kg / friction or mjcf in the task file)"
            ));
        }
    }
    Ok((out, notes))
}

/// Where clips are looked up: `$HAIC_DATA`, else `../shared/data` beside the repository.
pub fn default_data_root() -> PathBuf {
    if let Ok(p) = std::env::var("HAIC_DATA") {
        return PathBuf::from(p);
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data")
}

/// Resolves a task's clip: the embedded default, or a folder under `data_root`.
pub fn load_clip(task: &str, clip: &str, data_root: &Path) -> Result<MotionClip, EnvError> {
    let err = |m: String| EnvError::Clip {
        task: task.into(),
        clip: clip.into(),
        message: m,
    };
    if clip == "embedded:default" {
        return haic_sim::default_clip::generate().map_err(|e| err(e.to_string()));
    }
    let dir = data_root.join(clip);
    if !dir.exists() {
        return Err(err(format!(
            "folder {} does not exist (set --data or HAIC_DATA)",
            dir.display()
        )));
    }
    // A clip at another frame rate is resampled to the control rate (50 fps clips untouched).
    MotionClip::load(&dir)
        .and_then(MotionClip::at_control_rate)
        .map_err(|e| err(e.to_string()))
}

impl TaskSpec {
    /// Builds a task from its config and clip.
    pub fn new(name: &str, cfg: TaskConfig, clip: MotionClip) -> Result<Self, EnvError> {
        let invalid = |field: &str, expected: &str, found: String| EnvError::Invalid {
            task: name.into(),
            field: field.into(),
            expected: expected.into(),
            found,
        };
        let clip = clip.at_control_rate().map_err(|e| EnvError::Clip {
            task: name.into(),
            clip: cfg.clip.clone(),
            message: e.to_string(),
        })?;
        let clip = match cfg.episode.clip_frames {
            Some([a, b]) if a + 2 <= b && b <= clip.num_frames() => {
                clip.slice(a..b).map_err(|e| EnvError::Clip {
                    task: name.into(),
                    clip: cfg.clip.clone(),
                    message: e.to_string(),
                })?
            }
            Some([a, b]) => {
                return Err(invalid(
                    "episode.clip_frames",
                    &format!("[start, end) with start + 2 ≤ end ≤ {}", clip.num_frames()),
                    format!("[{a}, {b}]"),
                ))
            }
            None => clip,
        };
        let (sources, mut notes) = object_sources(name, &cfg, &clip)?;
        if let Some((fps, frames)) = clip.resampled_from() {
            notes.insert(0, format!("clip resampled from {fps} fps ({frames} frames) to {CONTROL_HZ} fps ({} frames)", clip.num_frames()));
        }
        for n in &notes {
            eprintln!("note: task `{name}`: {n}");
        }
        let hands = HandShape::parse(&cfg.sim.hand_shape).ok_or_else(|| {
            invalid(
                "sim.hand_shape",
                HandShape::CHOICES,
                cfg.sim.hand_shape.clone(),
            )
        })?;
        let robot = haic_core::robot::geometry::RobotGeometry {
            hands,
            ankle_colliders: cfg.sim.ankle_colliders,
        };
        let mut geometry = haic_sim::scene::AssetGeometry::default();
        if let Some(x) = cfg.sim.cart_handle_x_m {
            if !(0.20..=0.45).contains(&x) {
                return Err(invalid(
                    "sim.cart_handle_x_m",
                    "a distance in m within 0.20–0.45 (on the deck's +x half)",
                    format!("{x}"),
                ));
            }
            geometry.cart_handle_x_m = x;
        }
        let scene =
            ClipScene::with_geometry(&format!("haic_{name}"), &clip, &sources, robot, &geometry)
                .map_err(|e| EnvError::Clip {
                    task: name.into(),
                    clip: cfg.clip.clone(),
                    message: e.to_string(),
                })?;
        for n in &scene.notes {
            eprintln!("note: task `{name}`: {n}");
        }
        notes.extend(scene.notes.iter().cloned());
        let clip = if cfg.episode.fit_arms {
            let (fitted, rep) =
                haic_sim::clip_fit::fit_arms(&scene, &clip).map_err(|e| EnvError::Clip {
                    task: name.into(),
                    clip: cfg.clip.clone(),
                    message: e.to_string(),
                })?;
            eprintln!(
                "note: task `{name}`: arms fitted to the clip's wrists: error {:.1} mm mean / {:.1} max → {:.1} / {:.1}, joints moved ≤ {:.3} rad",
                rep.before_mean_m * 1e3, rep.before_max_m * 1e3, rep.after_mean_m * 1e3, rep.after_max_m * 1e3, rep.max_change_rad
            );
            fitted
        } else {
            clip
        };
        let r = &scene.scene.robot;
        let mut keypoints = Vec::new();
        for k in &cfg.observation.keypoints {
            keypoints.push(tracked_body_index(k).ok_or_else(|| {
                invalid("observation.keypoints", "tracked G1 body names", k.clone())
            })?);
        }
        let upper: Vec<usize> = (13..NUM_TRACKED_BODIES).collect();
        let lower: Vec<usize> = (1..13).collect();
        let mut objects = Vec::new();
        let mut dyn_k = 0;
        for (i, o) in scene.objects.iter().enumerate() {
            let board = o.asset == Asset::Skateboard;
            let eef_tracked = if board { [6, 12] } else { [20, 27] };
            let contact_col = if o.asset.is_dynamic() {
                dyn_k += 1;
                Some(dyn_k - 1).filter(|&c| c < clip.object_contact_cols())
            } else {
                None
            };
            objects.push(TaskObject {
                index: i,
                asset: o.asset,
                contact_col,
                eef_bodies: eef_tracked.map(|t| r.tracked_body[t]),
                eef_tracked,
                eef_cols: if board { [0, 1] } else { [4, 7] },
                eef_geoms: if board { r.foot_geoms } else { r.hand_geoms },
                eef_extra_geoms: if board || !cfg.sim.wrist_contacts {
                    [None; 2]
                } else {
                    r.wrist_geoms.map(Some)
                },
            });
        }
        let mapping = ActionMapping::parse(&cfg.sim.action_mapping).ok_or_else(|| {
            invalid(
                "sim.action_mapping",
                "`default_offset` or `residual`",
                cfg.sim.action_mapping.clone(),
            )
        })?;
        let mut action_map = ActionMap {
            mapping,
            ..ActionMap::default()
        };
        match &cfg.sim.action_scale {
            toml::Value::String(s) if s == "beyondmimic" => {}
            toml::Value::Float(x) => action_map.scale = [*x; NUM_ACTIONS],
            toml::Value::Integer(x) => action_map.scale = [*x as f64; NUM_ACTIONS],
            other => {
                return Err(invalid(
                    "sim.action_scale",
                    "`beyondmimic` or a number",
                    format!("{other:?}"),
                ))
            }
        }
        let dr = DrTargets::new(&scene.scene.model, &scene)
            .map_err(|e| EnvError::Randomize(e.to_string()))?;
        let has_terrain = objects.iter().any(|o| !o.asset.is_dynamic());
        let dynamic_geoms: Vec<usize> = scene
            .objects
            .iter()
            .filter(|o| o.asset.is_dynamic())
            .flat_map(|o| o.geoms.iter().copied())
            .collect();

        let layout = ObsLayout::new(&cfg, objects.len(), keypoints.len(), dr.num_privileged());
        let robot_weight_n = {
            let m = &scene.scene.model;
            let pelvis = r.pelvis;
            (0..m.ffi().nbody as usize)
                .filter(|&b| m.body_rootid()[b] as usize == pelvis)
                .map(|b| m.body_mass()[b])
                .sum::<f64>()
                * 9.81
        };
        Ok(Self {
            name: name.into(),
            cfg,
            clip: Arc::new(clip),
            scene,
            objects,
            keypoints,
            upper,
            lower,
            action_map,
            layout,
            dr,
            robot_weight_n,
            has_terrain,
            dynamic_geoms,
            notes,
        })
    }

    /// A shipped task by name, its clip looked up under `data_root`.
    pub fn builtin(name: &str, data_root: &Path) -> Result<Self, EnvError> {
        let cfg = crate::config::load_task(name)?;
        let task = Path::new(name)
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| name.into());
        let clip = load_clip(&task, &cfg.clip, data_root)?;
        Self::new(&task, cfg, clip)
    }

    /// Number of clip frames.
    pub fn frames(&self) -> usize {
        self.clip.num_frames()
    }

    /// Frames a random reset may start at: `[0, T − min_remaining_frames)` (at least 1).
    pub fn start_frames(&self) -> usize {
        self.frames()
            .saturating_sub(self.cfg.episode.min_remaining_frames)
            .max(1)
    }

    /// What the reference part of the `policy` observation is made of (the contract's plain data).
    pub fn reference_layout(&self) -> ReferenceLayout {
        let o = &self.cfg.observation;
        ReferenceLayout {
            future_steps: o.future_steps.clone(),
            keypoints: self.keypoints.clone(),
            objects: self.objects.iter().map(TaskObject::reference).collect(),
            point_cloud: o.point_cloud,
        }
    }

    /// What a policy artifact needs from the task: its observation configuration, keypoints,
    /// objects and action mapping, as plain data (`haic export` and the sim-to-real contract test
    /// both build their artifacts from this).
    pub fn task_description(&self) -> TaskDescription {
        let o = &self.cfg.observation;
        let mut d = TaskDescription::with_robot_defaults(
            &self.name,
            &self.cfg.clip,
            o.joint_pos_history.clone(),
            o.prev_actions,
            self.reference_layout(),
        );
        d.action_mapping = self.action_map.mapping;
        d.action_scale = self.action_map.scale;
        d
    }
}
