//! Typed task configuration, loaded from TOML.
//!
//! A task file names a base (`extends = "base"`, a shipped task such as `extends = "default"`, or
//! another task file such as `extends = "./box_1_segment.toml"`, whose own base is followed in
//! turn) and overrides only what differs: the TOML documents are
//! merged table by table, inline tables included (the task's values win), and the result is deserialized into
//! [`TaskConfig`]; unknown fields anywhere are rejected with the file and field named. The shipped
//! files live in `crates/env/tasks/` and are embedded in the binary ([`builtin_task`]).
//! Every field's unit, default and source is documented in `tasks/base.toml`.

use crate::randomize::DrConfig;
use crate::EnvError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

mod sim;
pub use sim::SimConfig;

/// The shipped task files: (name, TOML text). Task names are the clip folder names.
pub const BUILTIN_TASKS: [(&str, &str); 12] = [
    ("base", include_str!("../tasks/base.toml")),
    ("default", include_str!("../tasks/default.toml")),
    ("board6", include_str!("../tasks/board6.toml")),
    ("box_1", include_str!("../tasks/box_1.toml")),
    ("box_slope", include_str!("../tasks/box_slope.toml")),
    (
        "box_slopestair",
        include_str!("../tasks/box_slopestair.toml"),
    ),
    ("box_stair", include_str!("../tasks/box_stair.toml")),
    (
        "box_stairslope",
        include_str!("../tasks/box_stairslope.toml"),
    ),
    ("pull_cart", include_str!("../tasks/pull_cart.toml")),
    ("push_cart", include_str!("../tasks/push_cart.toml")),
    ("pull_cart_box", include_str!("../tasks/pull_cart_box.toml")),
    ("push_cart_box", include_str!("../tasks/push_cart_box.toml")),
];

/// Names of the runnable tasks (every shipped file but `base`).
pub fn task_names() -> impl Iterator<Item = &'static str> {
    BUILTIN_TASKS
        .iter()
        .map(|(n, _)| *n)
        .filter(|n| *n != "base")
}

/// A whole task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskConfig {
    /// Name of the base this file extends (resolved before deserializing; kept for the record).
    #[serde(default)]
    pub extends: Option<String>,
    /// The reference clip: `embedded:default`; a folder relative to the data root
    /// (`../shared/data` unless `--data` says otherwise), e.g. `haic-motions/push_cart`; an absolute
    /// folder; or, in a task file on disk, a folder relative to that file when it starts with `./` or
    /// `../` ([`load_task`] turns it into an absolute path, so checkpoints record where it is).
    pub clip: String,
    /// The clips of a multi-clip task, in order (clip index 0 first, and `clip` is that one);
    /// absent or empty = the one `clip`. Each entry is written like `clip`. Every clip must give
    /// the task's observation and action sizes (the same objects with the same point counts, or
    /// none: `crate::clip_set`). `haic train --clips` sets it; training draws each episode's
    /// clip by its failure rate (`crate::clip_sampling`), evaluation reports each clip.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub clips: Vec<String>,
    /// One line saying what the task is.
    #[serde(default)]
    pub description: String,
    pub sim: SimConfig,
    pub episode: EpisodeConfig,
    pub observation: ObservationConfig,
    pub rewards: RewardConfig,
    pub terminations: TerminationConfig,
    pub events: EventConfig,
    /// Domain randomization ranges (the paper's table); absent = the table's values.
    #[serde(default)]
    pub randomization: DrConfig,
    /// Objects of the clip that no shipped asset describes, keyed by the clip's object body name
    /// (`[objects.door]`, `[objects.breadbox]`, …); absent = none. A clip object with neither a
    /// shipped asset nor an entry here becomes a convex hull of the clip's `object_points` when
    /// the clip has them ([`ObjectConfig`]).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub objects: BTreeMap<String, ObjectConfig>,
}

/// Where one clip object comes from when no shipped asset describes it.
///
/// * `mjcf = "door.xml"`: the one top-level `<body>` of that MJCF file (relative to the task
///   file, or absolute), with its own joints (hinges, casters, wheels), placed at the clip's
///   object pose and named after the clip object (`haic_sim::object_asset`); the clip's object
///   joints must be the file's joints, by name. Masses and frictions are the file's.
/// * no `mjcf`: the convex hull of the clip's `object_points` for this object, a free rigid body
///   of `mass_kg` (default 2.0 kg) and sliding friction `friction` (default 0.8).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ObjectConfig {
    /// MJCF file of the object (made absolute on load, like `clip`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mjcf: Option<String>,
    /// Mass of a hull object, kg (> 0). Default 2.0 (`haic_sim::object_asset::HULL_DEFAULT_MASS_KG`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_kg: Option<f64>,
    /// Sliding friction of a hull object's surface (≥ 0). Default 0.8
    /// (`haic_sim::object_asset::HULL_DEFAULT_FRICTION`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<f64>,
}

fn is_false(b: &bool) -> bool {
    !*b
}

/// Episode bounds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpisodeConfig {
    /// Longest episode, control steps.
    pub max_steps: usize,
    /// Resets start at a uniform frame in `[0, T − min_remaining_frames)`.
    pub min_remaining_frames: usize,
    /// Use only clip frames `[start, end)` (a short segment of a long clip); absent = all.
    #[serde(default)]
    pub clip_frames: Option<[usize; 2]>,
    /// Move the arms out of any dynamic object they overlap in the reset state
    /// ([`crate::depenetrate`]); ours. Default false (older configs); true in base.toml.
    #[serde(default)]
    pub reset_depenetration: bool,
    /// Fit each arm's commanded joints so that our forward kinematics puts the wrists where the
    /// clip stores them (`haic_sim::clip_fit`); absent = false (ours; see that module).
    #[serde(default, skip_serializing_if = "is_false")]
    pub fit_arms: bool,
}

/// Observation groups.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObservationConfig {
    /// History steps of joint positions in the actor group, 0 = now.
    pub joint_pos_history: Vec<usize>,
    /// Number of previous actions in the actor group.
    pub prev_actions: usize,
    /// Future reference frames (clip frames ahead) for reference joints, bodies and root.
    pub future_steps: Vec<usize>,
    /// Tracked keypoint body names.
    pub keypoints: Vec<String>,
    /// Clean history length of the privileged group.
    pub privileged_history: usize,
    /// Noise σ: base angular velocity, rad/s.
    pub noise_ang_vel: f64,
    /// Noise σ: projected gravity (unit vector).
    pub noise_gravity: f64,
    /// Noise σ: joint positions, rad.
    pub noise_joint_pos: f64,
    /// Noise σ: joint velocities, rad/s.
    pub noise_joint_vel: f64,
    /// Noise σ: reference contact positions, m.
    pub noise_contact_pos: f64,
    /// Noise σ: object state in the privileged group.
    pub noise_object_state: f64,
    /// Whether the actor group includes the objects' canonical point clouds.
    pub point_cloud: bool,
    /// Whether the privileged group includes each object's points posed by its true pose in the
    /// robot root frame (`object_points_i`, 128 × 3, `R·P + p` of the clip's object points): the
    /// shape the authors' privileged encoder (`encoder_priv`) reads besides the object state,
    /// so the latent the privilege adapter learns to predict carries the geometry. On for the
    /// paper's tasks (their TOML files); absent = off (`default`, and every run trained before).
    #[serde(default)]
    pub privileged_object_points: bool,
    /// Whether the episode's randomized dynamics parameters (`dynamics_params`, n_dyn values
    /// normalized to [−1, 1], unit-less) sit at the end of the `privileged` group, which the
    /// teacher's actor (and its privileged encoder) reads besides the critic: `true` (ours, every
    /// run trained before; absent = true). `false` = the paper's ("Dynamics Randomization
    /// Parameters, implicitly observed by the critic") and the authors' (their privileged group
    /// has none): `privileged` has no `dynamics_params`, a critic-only group `dynamics` holds
    /// them and the critic reads `policy ++ privileged ++ dynamics`.
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub dynamics_to_actor: bool,
}

fn yes() -> bool {
    true
}

fn is_true(b: &bool) -> bool {
    *b
}

/// An exp-kernel or penalty term: weight and its parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Term {
    /// Weight w_i in R = Σ w_i r_i.
    pub weight: f64,
    /// Kernel width σ, in the unit of the term's (unsquared) error: m, rad, m/s or rad/s.
    #[serde(default = "one")]
    pub sigma: f64,
    /// A term-specific threshold (documented per term in base.toml).
    #[serde(default)]
    pub threshold: f64,
}

fn one() -> f64 {
    1.0
}

/// The paper's contact reward (Eq. 6–8).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactTerm {
    pub weight: f64,
    /// σ_p, m.
    pub sigma: f64,
    /// ε_tol, m.
    pub tolerance: f64,
    /// F_thr, N.
    pub force_threshold: f64,
    /// σ_f, N.
    pub force_sigma: f64,
}

/// Every reward term of the paper's table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RewardConfig {
    /// Multiply each step's reward by the control period dt = 0.02 s (the authors' code and
    /// HDMI; keeps returns O(10) so PPO's absolute value clip of 0.2 is not a brake). Absent in a
    /// file = false (the behaviour of checkpoints written before the field existed).
    #[serde(default)]
    pub scale_by_dt: bool,
    /// The joint-limit penalty's soft range widens to contain the clip's own joint position at
    /// the frame (`reward::soft_limit_excess_around`): tracking the reference is never penalized.
    /// Ours: the authors' squats reach 0.91 of the hip-pitch half-range (box_1 frames 80–100)
    /// and several clips pass the hard waist-pitch limit, so HDMI's 0.9 soft limit fights the
    /// reference itself. Absent in a file = false (HDMI's rule, and that of checkpoints written
    /// before the field existed).
    #[serde(default)]
    pub joint_limits_around_reference: bool,
    pub joint_pos: Term,
    pub joint_vel: Term,
    pub upper_body_pos: Term,
    pub upper_body_ori: Term,
    pub lower_body_pos: Term,
    pub lower_body_ori: Term,
    pub root_pos: Term,
    pub root_ori: Term,
    pub body_lin_vel: Term,
    pub body_ang_vel: Term,
    pub object_pos: Term,
    pub object_ori: Term,
    pub contact: ContactTerm,
    pub feet_air_time: Term,
    pub feet_slip: Term,
    pub feet_contact_match: Term,
    pub feet_air_lift: Term,
    pub impact_force: Term,
    pub action_rate: Term,
    pub joint_vel_l2: Term,
    pub joint_limits: Term,
    pub torque_limits: Term,
    pub survival: Term,
}

/// Terminations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerminationConfig {
    /// Fall: pelvis height above the ground below it, m — an absolute floor, below every
    /// reference pose of the shipped clips (lowest: 0.27 m at the box grasps).
    pub min_pelvis_height: f64,
    /// Fall: the pelvis is more than this far *below the reference's* pelvis height (both above
    /// the ground below them), m (BeyondMimic's anchor-height rule, 0.25 m). Absent = off.
    #[serde(default)]
    pub pelvis_height_drop: Option<f64>,
    /// Fall: angle between the pelvis z axis and world up, rad; with `tilt_relative`, the angle
    /// between the robot's and the reference's pelvis up axes.
    pub max_tilt: f64,
    /// Measure the tilt against the reference pelvis (BeyondMimic's projected-gravity rule)
    /// instead of world up. Absent = false.
    #[serde(default)]
    pub tilt_relative: bool,
    /// Consecutive steps over a tracking threshold before the episode ends.
    pub min_steps: usize,
    /// Torso world-position error, m.
    pub torso_pos: f64,
    /// Torso world-orientation error, rad.
    pub torso_ori: f64,
    /// Any keypoint's root-relative position error, m.
    pub body_pos_local: f64,
    /// Any dynamic object's position error, m. 0 = off (the authors' cart and skateboard
    /// tasks: an underactuated object may roll or swing away from the clip's path and the robot
    /// recover it; notes/haic-world-model-from-code.md §A8, the authors' `hdmi-base.yaml`).
    pub object_pos: f64,
    /// Any dynamic object's orientation error, rad. 0 = off (as `object_pos`).
    pub object_ori: f64,
    /// Contact lost (the authors' code, HDMI's `cum_lost_contact_steps`): an end effector the
    /// clip labels in contact is farther than this from its contact target (the reference's
    /// end-effector position carried by the object, as in the contact reward, Eq. 7), m, or
    /// presses it with less than `contact_lost_force_n`, for `min_steps` consecutive steps.
    /// 0 = off; absent = 0 (older configs). The authors': 0.2 m.
    #[serde(default)]
    pub contact_lost_distance: f64,
    /// Contact lost: least contact force of a labelled end effector, N (the authors': 1).
    /// Absent = 1.
    #[serde(default = "one_newton")]
    pub contact_lost_force_n: f64,
}

fn one_newton() -> f64 {
    1.0
}

/// Events besides resets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EventConfig {
    pub push: bool,
    /// Push force as a fraction of body weight, `[lo, hi]`.
    pub push_force_fraction: [f64; 2],
    /// Least time between pushes, s (paper: 2).
    pub push_min_interval_s: f64,
    /// Most time between pushes, s.
    pub push_max_interval_s: f64,
    /// Duration of a push, s.
    pub push_duration_s: f64,
    /// Domain randomization at every reset.
    pub randomize: bool,
}

impl ObservationConfig {
    /// Every observation noise σ (`noise_*`) at zero: what [`TaskConfig::make_nominal`] and
    /// `haic robustness --leave-one-out`'s `observation_noise` group hold.
    pub fn zero_noise(&mut self) {
        self.noise_ang_vel = 0.0;
        self.noise_gravity = 0.0;
        self.noise_joint_pos = 0.0;
        self.noise_joint_vel = 0.0;
        self.noise_contact_pos = 0.0;
        self.noise_object_state = 0.0;
    }
}

impl TaskConfig {
    /// Unperturbed physics: no domain randomization (the model's compiled masses, friction and
    /// gains, no joint offsets, no action delay), no pushes, no observation noise. Everything else
    /// (clip, rewards, terminations) is unchanged. What sim2sim, rendering tests and the
    /// simulator's own checks compare against; the evaluation's `nominal` diagnostic is
    /// [`TaskConfig::make_mid_range`].
    pub fn make_nominal(&mut self) {
        self.events.randomize = false;
        self.events.push = false;
        self.observation.zero_noise();
    }

    /// The evaluation's `nominal` diagnostic (`haic eval --physics nominal`): no pushes and no
    /// observation noise, and every randomized parameter at the middle of its training range
    /// instead of drawn from it — the action delay included (80 ms for the paper's 40–120 ms),
    /// so the diagnostic stays inside what training saw ([`DrConfig::middle`]). The tables'
    /// protocol is the training randomization itself.
    pub fn make_mid_range(&mut self) {
        self.make_nominal();
        self.events.randomize = true;
        self.randomization = self.randomization.middle();
    }
}

fn merge(base: &mut toml::Value, over: toml::Value) {
    match (base, over) {
        (toml::Value::Table(b), toml::Value::Table(o)) => {
            for (k, v) in o {
                match b.get_mut(&k) {
                    Some(bv) if bv.is_table() && v.is_table() => merge(bv, v),
                    _ => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (b, o) => *b = o,
    }
}

fn parse(origin: &str, text: &str) -> Result<toml::Value, EnvError> {
    text.parse::<toml::Table>()
        .map(toml::Value::Table)
        .map_err(|e| EnvError::Config {
            file: origin.to_string(),
            message: e.to_string(),
        })
}

/// Resolves `extends` chains and deserializes. `extends` names `base` or any shipped task
/// (`extends = "default"`: the default task with a few values changed); a shipped task's own
/// `extends` is followed in turn. Tables are merged key by key at every depth, inline tables
/// included: `[rewards] contact = { tolerance = 0.1 }` changes that one field and keeps the
/// base's others. A text with no file behind it can only extend shipped tasks; see
/// [`from_toml_in`] for `extends = "./other.toml"`.
pub fn from_toml(origin: &str, text: &str) -> Result<TaskConfig, EnvError> {
    from_toml_in(origin, text, None)
}

/// [`from_toml`] for a task file in folder `dir`: its `extends` may also name another task file
/// (ends in `.toml`, relative to `dir` or absolute), whose own `extends` is followed in turn, so
/// a variant is a few lines over the file it varies (`configs/box_1_segment_contact5.toml`).
/// Each file's `./`/`../` clip and relative object MJCFs are made absolute against *its own*
/// folder before the merge ([`absolutize_paths`]), so they point where its author meant and a
/// checkpoint records where they are.
pub fn from_toml_in(origin: &str, text: &str, dir: Option<&Path>) -> Result<TaskConfig, EnvError> {
    let over = parse(origin, text)?;
    let merged = resolve_extends(origin, dir, over, &mut Vec::new())?;
    TaskConfig::deserialize(merged).map_err(|e| EnvError::Config {
        file: origin.to_string(),
        message: e.to_string(),
    })
}

/// `over` (from `origin`, a file in `dir` when given, whose relative paths are made absolute
/// against `dir` here) merged onto its `extends` chain; `seen` guards against cycles (shipped
/// names and canonical file paths).
fn resolve_extends(
    origin: &str,
    dir: Option<&Path>,
    mut over: toml::Value,
    seen: &mut Vec<String>,
) -> Result<toml::Value, EnvError> {
    if let Some(d) = dir {
        absolutize_paths(&mut over, d);
    }
    let err = |message: String| EnvError::Config {
        file: origin.to_string(),
        message,
    };
    let base = match over.get("extends") {
        None => return Ok(over),
        Some(toml::Value::String(b)) => b.clone(),
        Some(v) => {
            return Err(err(format!(
                "field `extends`: expected a string naming `base`, a shipped task or a .toml file, found a {}",
                v.type_str()
            )))
        }
    };
    let (key, base_origin, base_text, base_dir) = if is_task_file(&base) {
        let Some(dir) = dir else {
            return Err(err(format!(
                "field `extends`: `{base}` is a file, which only a task file on disk can extend"
            )));
        };
        let path = dir.join(&base);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            err(format!(
                "field `extends`: expected a readable task file at {}: {e}",
                path.display()
            ))
        })?;
        let canon = std::fs::canonicalize(&path).unwrap_or(path.clone());
        let parent = canon.parent().map(Path::to_path_buf).unwrap_or_default();
        (
            canon.display().to_string(),
            canon.display().to_string(),
            text,
            Some(parent),
        )
    } else {
        let known = || {
            BUILTIN_TASKS
                .iter()
                .map(|(n, _)| *n)
                .collect::<Vec<_>>()
                .join(", ")
        };
        let (name, text) = BUILTIN_TASKS.iter().find(|(n, _)| *n == base).ok_or_else(|| {
            err(format!("field `extends`: expected `base`, a shipped task ({}) or a .toml file, found `{base}`", known()))
        })?;
        (
            name.to_string(),
            format!("tasks/{name}.toml"),
            text.to_string(),
            None,
        )
    };
    if seen.contains(&key) {
        return Err(err(format!(
            "field `extends`: a cycle through `{key}` ({} → {key})",
            seen.join(" → ")
        )));
    }
    seen.push(key);
    let mut merged = resolve_extends(
        &base_origin,
        base_dir.as_deref(),
        parse(&base_origin, &base_text)?,
        seen,
    )?;
    merge(&mut merged, over);
    Ok(merged)
}

/// In a parsed task file from folder `dir`: `clip` as [`resolve_clip`] makes it, and every
/// relative `objects.<name>.mjcf` joined to `dir`.
fn absolutize_paths(v: &mut toml::Value, dir: &Path) {
    if let Some(toml::Value::String(c)) = v.get_mut("clip") {
        *c = resolve_clip(c, dir);
    }
    if let Some(toml::Value::Array(cs)) = v.get_mut("clips") {
        for c in cs.iter_mut() {
            if let toml::Value::String(c) = c {
                *c = resolve_clip(c, dir);
            }
        }
    }
    if let Some(toml::Value::Table(objs)) = v.get_mut("objects") {
        for (_, o) in objs.iter_mut() {
            if let Some(toml::Value::String(m)) = o.get_mut("mjcf") {
                if Path::new(m.as_str()).is_relative() {
                    *m = absolute_in(dir, m.as_str());
                }
            }
        }
    }
}

/// `rel` joined to `dir`, canonical when it exists.
fn absolute_in(dir: &Path, rel: &str) -> String {
    let joined = dir.join(rel);
    let abs = std::fs::canonicalize(&joined)
        .unwrap_or_else(|_| std::path::absolute(&joined).unwrap_or(joined));
    abs.display().to_string()
}

/// A shipped task by name.
pub fn builtin_task(name: &str) -> Result<TaskConfig, EnvError> {
    let (_, text) = BUILTIN_TASKS
        .iter()
        .find(|(n, _)| *n == name && *n != "base")
        .ok_or_else(|| EnvError::UnknownTask {
            name: name.to_string(),
            known: task_names().collect::<Vec<_>>().join(", "),
        })?;
    from_toml(&format!("tasks/{name}.toml"), text)
}

/// Whether `name_or_path` names a task file (ends in `.toml`) rather than a shipped task.
pub fn is_task_file(name_or_path: &str) -> bool {
    Path::new(name_or_path)
        .extension()
        .is_some_and(|e| e == "toml")
}

/// A task from a TOML file on disk, or a shipped task when `name_or_path` is a task name. A file's
/// `clip` starting with `./` or `../` is resolved against the file's folder (see
/// [`TaskConfig::clip`]).
pub fn load_task(name_or_path: &str) -> Result<TaskConfig, EnvError> {
    let p = Path::new(name_or_path);
    if is_task_file(name_or_path) {
        let text = std::fs::read_to_string(p).map_err(|e| EnvError::Config {
            file: p.display().to_string(),
            message: e.to_string(),
        })?;
        from_toml_in(
            &p.display().to_string(),
            &text,
            Some(p.parent().unwrap_or(Path::new(""))),
        )
    } else {
        builtin_task(name_or_path)
    }
}

/// A task file's `clip` with `./…` and `../…` made absolute against `toml_dir` (the folder of the
/// file); every other value unchanged. Symlinks are resolved when the folder exists.
pub fn resolve_clip(clip: &str, toml_dir: &Path) -> String {
    if !(clip.starts_with("./") || clip.starts_with("../")) {
        return clip.to_string();
    }
    absolute_in(toml_dir, clip)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_task_files_dot_relative_clip_is_resolved_against_the_file() {
        let dir = std::env::temp_dir().join(format!("haic_cfg_rel_{}", std::process::id()));
        std::fs::create_dir_all(dir.join("clips/mine")).unwrap();
        std::fs::create_dir_all(dir.join("tasks")).unwrap();
        let file = dir.join("tasks/t.toml");
        std::fs::write(
            &file,
            "extends = \"base\"\nclip = \"../clips/mine\"\nclips = [\"../clips/mine\", \"embedded:default\"]\n",
        )
        .unwrap();
        let cfg = load_task(file.to_str().unwrap()).unwrap();
        let mine = std::fs::canonicalize(dir.join("clips/mine")).unwrap();
        assert_eq!(Path::new(&cfg.clip), mine);
        // A multi-clip task's list resolves the same way.
        assert_eq!(Path::new(&cfg.clips[0]), mine);
        assert_eq!(cfg.clips[1], "embedded:default");
        // Data-root-relative, absolute and embedded clips stay as written.
        assert_eq!(
            resolve_clip("haic-motions/box_1", &dir),
            "haic-motions/box_1"
        );
        assert_eq!(resolve_clip("/abs/clip", &dir), "/abs/clip");
        assert_eq!(resolve_clip("embedded:default", &dir), "embedded:default");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_task_file_extends_another_file_whose_paths_stay_its_own() {
        let dir = std::env::temp_dir().join(format!("haic_cfg_ext_{}", std::process::id()));
        std::fs::create_dir_all(dir.join("a/clips/mine")).unwrap();
        std::fs::create_dir_all(dir.join("b")).unwrap();
        std::fs::write(
            dir.join("a/seg.toml"),
            "extends = \"base\"\nclip = \"./clips/mine\"\n[episode]\nclip_frames = [0, 200]\n[objects.door]\nmjcf = \"door.xml\"\n",
        )
        .unwrap();
        let variant = dir.join("b/v.toml");
        std::fs::write(
            &variant,
            "extends = \"../a/seg.toml\"\n[rewards.contact]\nweight = 5.0\n",
        )
        .unwrap();
        let cfg = load_task(variant.to_str().unwrap()).unwrap();
        // The variant's one override, the base file's values, and base.toml's under both.
        assert_eq!(cfg.rewards.contact.weight, 5.0);
        assert_eq!(cfg.rewards.contact.sigma, 0.3);
        assert_eq!(cfg.episode.clip_frames, Some([0, 200]));
        assert_eq!(cfg.rewards.joint_pos.weight, 0.5);
        // The base file's relative paths resolve against its own folder, not the variant's.
        let a = std::fs::canonicalize(dir.join("a")).unwrap();
        assert_eq!(Path::new(&cfg.clip), a.join("clips/mine"));
        assert_eq!(
            Path::new(cfg.objects["door"].mjcf.as_deref().unwrap()),
            a.join("door.xml")
        );
        // A cycle, a missing file and a file base without a folder are refused, naming the field.
        std::fs::write(dir.join("b/c1.toml"), "extends = \"c2.toml\"\n").unwrap();
        std::fs::write(dir.join("b/c2.toml"), "extends = \"c1.toml\"\n").unwrap();
        let e = load_task(dir.join("b/c1.toml").to_str().unwrap())
            .unwrap_err()
            .to_string();
        assert!(e.contains("cycle") && e.contains("extends"), "{e}");
        std::fs::write(dir.join("b/m.toml"), "extends = \"nope.toml\"\n").unwrap();
        let e = load_task(dir.join("b/m.toml").to_str().unwrap())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("m.toml") && e.contains("extends") && e.contains("nope.toml"),
            "{e}"
        );
        let e = from_toml("inline", "extends = \"x.toml\"\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("inline") && e.contains("only a task file on disk"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn every_shipped_task_loads_and_overrides_only_what_it_names() {
        for name in task_names() {
            let t = builtin_task(name).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(t.extends.as_deref(), Some("base"));
            assert_eq!(t.rewards.joint_pos.weight, 0.5);
        }
        // The authors switch the object terminations off for the cart and skateboard tasks and
        // keep them (0.5 m, 0.8 rad) for the box tasks.
        for name in [
            "push_cart",
            "pull_cart",
            "push_cart_box",
            "pull_cart_box",
            "board6",
        ] {
            let t = builtin_task(name).unwrap().terminations;
            assert_eq!((t.object_pos, t.object_ori), (0.0, 0.0), "{name}");
        }
        for name in [
            "box_1",
            "box_stair",
            "box_slope",
            "box_slopestair",
            "box_stairslope",
            "default",
        ] {
            let t = builtin_task(name).unwrap().terminations;
            assert_eq!((t.object_pos, t.object_ori), (0.5, 0.8), "{name}");
        }
        // The paper's tasks give the privileged encoder the objects' posed points; ours does not.
        for name in task_names().filter(|n| *n != "default") {
            assert!(
                builtin_task(name)
                    .unwrap()
                    .observation
                    .privileged_object_points,
                "{name}"
            );
        }
        assert!(
            !builtin_task("default")
                .unwrap()
                .observation
                .privileged_object_points
        );
        assert_eq!(builtin_task("default").unwrap().clip, "embedded:default");
    }

    #[test]
    fn unknown_fields_are_rejected_with_file_and_field() {
        let text = "extends = \"base\"\nclip = \"embedded:default\"\n[rewards]\njoint_poz = { weight = 1.0 }\n";
        let err = from_toml("my_task.toml", text).unwrap_err().to_string();
        assert!(
            err.contains("my_task.toml") && err.contains("joint_poz"),
            "{err}"
        );
        let text =
            "extends = \"base\"\nclip = \"x\"\n[rewards.joint_pos]\nweight = 1.0\nsigmaa = 2.0\n";
        let err = from_toml("t.toml", text).unwrap_err().to_string();
        assert!(err.contains("sigmaa"), "{err}");
        let err = builtin_task("nope").unwrap_err().to_string();
        assert!(err.contains("nope") && err.contains("push_cart"), "{err}");
    }

    #[test]
    fn object_tables_parse_resolve_against_the_file_and_reject_unknown_fields() {
        let dir = std::env::temp_dir().join(format!("haic_cfg_obj_{}", std::process::id()));
        std::fs::create_dir_all(dir.join("assets")).unwrap();
        let file = dir.join("t.toml");
        let text = "extends = \"base\"\nclip = \"./c\"\n[objects.door]\nmjcf = \"assets/door.xml\"\n[objects.bag]\nmass_kg = 3.5\n";
        std::fs::write(&file, text).unwrap();
        let cfg = load_task(file.to_str().unwrap()).unwrap();
        let door = cfg.objects["door"].mjcf.as_deref().unwrap();
        assert_eq!(
            Path::new(door),
            std::fs::canonicalize(dir.join("assets"))
                .unwrap()
                .join("door.xml")
        );
        assert_eq!(
            cfg.objects["bag"],
            ObjectConfig {
                mjcf: None,
                mass_kg: Some(3.5),
                friction: None
            }
        );
        let err = from_toml(
            "o.toml",
            "extends = \"base\"\nclip = \"x\"\n[objects.door]\nmjfc = \"d.xml\"\n",
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("o.toml") && err.contains("mjfc"), "{err}");
        // Serialized without the table when there are no objects (checkpoints stay as they were).
        let plain = serde_json::to_value(builtin_task("box_1").unwrap()).unwrap();
        assert!(plain.get("objects").is_none(), "{plain}");
        assert!(serde_json::to_value(&cfg).unwrap()["objects"]["bag"]
            .get("mjcf")
            .is_none());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn an_override_changes_one_value_and_keeps_the_rest() {
        let text =
            "extends = \"base\"\nclip = \"embedded:default\"\n[rewards.joint_pos]\nsigma = 0.1\n";
        let t = from_toml("o.toml", text).unwrap();
        assert_eq!(t.rewards.joint_pos.sigma, 0.1);
        assert_eq!(t.rewards.joint_pos.weight, 0.5);
        assert_eq!(t.observation.future_steps, vec![1, 2, 8, 16, 32]);
    }

    #[test]
    fn the_contact_lost_rule_is_off_on_default_and_its_a_b_arm_only_switches_it_on() {
        // default.toml switches base.toml's contact-lost rule off (README "Learning runs");
        // configs/default_contact_lost.toml, the A/B's other arm, switches it back on and changes
        // nothing else.
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
        let default = builtin_task("default").unwrap();
        let box_1 = builtin_task("box_1").unwrap();
        assert_eq!(default.terminations.contact_lost_distance, 0.0);
        assert_eq!(
            box_1.terminations.contact_lost_distance, 0.2,
            "the paper's tasks keep the authors' rule"
        );
        let t = load_task(root.join("default_contact_lost.toml").to_str().unwrap()).unwrap();
        assert_eq!(
            t.terminations.contact_lost_distance,
            box_1.terminations.contact_lost_distance
        );
        let mut same = t.clone();
        same.terminations.contact_lost_distance = 0.0;
        same.extends = default.extends.clone();
        same.description = default.description.clone();
        assert_eq!(same, default, "only the contact-lost distance differs");
    }

    #[test]
    fn a_task_can_extend_a_shipped_task_and_inline_tables_merge_key_by_key() {
        // The paper's three contact-threshold rows (configs/default_contact_*.toml): the default
        // task with ε_tol and F_thr changed, every other value (the contact term's other three
        // fields included) the default task's.
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
        let default = builtin_task("default").unwrap();
        for (file, tol, f_thr) in [
            ("default_contact_tol0.1_f0.toml", 0.1, 0.0),
            ("default_contact_tol0.05_f5.toml", 0.05, 5.0),
            ("default_contact_tol0_f10.toml", 0.0, 10.0),
        ] {
            let t = load_task(root.join(file).to_str().unwrap())
                .unwrap_or_else(|e| panic!("{file}: {e}"));
            assert_eq!(
                (
                    t.rewards.contact.tolerance,
                    t.rewards.contact.force_threshold
                ),
                (tol, f_thr),
                "{file}"
            );
            assert_eq!(t.extends.as_deref(), Some("default"));
            let mut same = t.clone();
            same.rewards.contact.tolerance = default.rewards.contact.tolerance;
            same.rewards.contact.force_threshold = default.rewards.contact.force_threshold;
            same.extends = default.extends.clone();
            same.description = default.description.clone();
            assert_eq!(same, default, "{file} changes only the two thresholds");
        }
        // An inline table in the overriding file merges too (it does not replace the base's).
        let t = from_toml(
            "i.toml",
            "extends = \"default\"\n[rewards]\ncontact = { tolerance = 0.2 }\n",
        )
        .unwrap();
        assert_eq!(t.rewards.contact.tolerance, 0.2);
        assert_eq!(
            (t.rewards.contact.weight, t.rewards.contact.force_sigma),
            (
                default.rewards.contact.weight,
                default.rewards.contact.force_sigma
            )
        );
        assert_eq!(t.clip, "embedded:default");
        // Unknown bases and non-string values are refused naming the file and the field.
        let err = from_toml("e.toml", "extends = \"defualt\"\n")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("e.toml")
                && err.contains("`extends`")
                && err.contains("defualt")
                && err.contains("default"),
            "{err}"
        );
        let err = from_toml("e.toml", "extends = 3\n")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("e.toml")
                && err.contains("`extends`")
                && err.contains("expected a string"),
            "{err}"
        );
    }
}
