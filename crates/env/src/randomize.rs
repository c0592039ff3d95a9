//! Domain randomization of a per-environment MuJoCo model copy (the paper's Table
//! "Domain Randomization Parameters for Robot and Objects").
//!
//! Each environment owns a clone of its scene's compiled model. At every episode reset
//! [`randomize`] rewrites that clone **from the base model's values** (it never compounds across
//! episodes), samples the parameters of the table, writes the model-side ones into the model,
//! re-derives MuJoCo's constant fields with `mj_setConst`, and returns the rest — the ones the
//! environment applies itself — in [`DynParams`].
//!
//! # What goes where
//!
//! | table row                         | applied by | how |
//! |-----------------------------------|------------|-----|
//! | link mass scale U(0.9, 1.1)       | model | every robot body with mass (pelvis subtree), independently; `body_mass` and `body_inertia` × scale |
//! | CoM offset U(−0.02, 0.02) m       | model | per axis, on `pelvis` and `torso_link` (as HDMI); added to `body_ipos` |
//! | static / dynamic friction         | model | robot foot soles (`left/right_foot_collision`), per foot; see *Friction* |
//! | joint position offset U(±0.01) rad| env   | [`DynParams::joint_offset`]: encoder offset, added to measured joint positions |
//! | motor stiffness / damping scale   | env   | [`DynParams::kp_scale`], [`DynParams::kd_scale`], per joint `[29]` |
//! | action delay U[40, 120] ms        | env   | [`DynParams::action_delay_s`], continuous; see [`DynParams::action_delay_steps`] |
//! | object surface friction, ratio    | model | all colliding geoms of each dynamic object, one value per object; see *Friction* |
//! | object restitution U(0, 0.2)      | model | `geom_solref` damping ratio; see *Restitution* |
//! | box mass / scale                  | model | see *Scale* |
//! | cart body / wheel mass, wheel joint friction / damping, scale | model | deck body, each `*_wheel` body, every caster hinge (swivel `_0` and axle `_1`) |
//! | skateboard body / wheel mass, wheel armature / damping, scale | model | deck body, each `*_wheel` body and `*_wheel_joint` |
//! | slope / stair scale U(0.98, 1.02) | model | `stairslope` and `platform` terrain bodies |
//! | (ours) custom object mass scale U(0.9, 1.1) | model | every body with mass of an object from an MJCF file or a hull, one factor per object; its surface as any dynamic object's; never scaled in size |
//! | push                              | env   | [`sample_push`] |
//!
//! Per-wheel and per-joint quantities are sampled independently for each wheel / joint (as
//! IsaacLab's per-body and per-joint randomization events do); object surface parameters are one
//! sample per object.
//!
//! # Friction
//!
//! MuJoCo has one sliding coefficient per geom (`geom_friction[0]`; spin and roll are kept), and
//! no stiction/slip distinction. The robot feet sample a static `s ~ U(0.3, 1.6)` and a dynamic
//! `d ~ U(0.3, 1.2)` and use **μ = min(s, d)** — the dynamic coefficient made consistent
//! (dynamic ≤ static, IsaacLab's `make_consistent`). Objects sample the dynamic `d ~ U(0.3, 0.8)`
//! and the static-to-dynamic ratio `r ~ U(1, 2)`, and use **μ = d**: the static value `d·r`
//! (≥ d by construction) is not representable in MuJoCo and is drawn only to keep the random
//! stream stable. Both choices make the simulated surface no grippier than the sampled sliding
//! coefficient.
//!
//! MuJoCo combines two geoms' frictions by taking the **maximum** (for equal priority). The floor,
//! terrain and robot geoms have μ = 1.0, so without more a foot or object coefficient below 1.0
//! would never take effect. When a surface randomization is on, [`randomize`] therefore raises
//! `geom_priority`: object geoms get `P + 1`, foot soles `P + 2` (`P` = the highest priority in
//! the base model, 0 in our scenes). MuJoCo then takes friction, `solref`, `solimp` and `condim`
//! of a contact from its higher-priority geom: foot contacts (with floor, terrain or an object)
//! use the sampled foot μ; object contacts with the floor, terrain or the robot's other links use
//! the object's μ and restitution. With the switches off the priorities stay as compiled and
//! MuJoCo's max-combination applies.
//!
//! # Restitution
//!
//! A MuJoCo contact behaves as a spring–damper of time constant `solref[0]` and damping ratio
//! `solref[1]` (`b = 2/(d_max τ)`, `k = d/(d_max² τ² ζ²)`, so the effective ratio is `ζ/√d`).
//! An underdamped linear spring–damper rebounds with the coefficient of restitution
//! `e = exp(−πζ'/√(1−ζ'²))`; inverting, the sampled `e` is mapped to
//! `ζ' = −ln e / √(π² + ln² e)` and written as `solref[1] = ζ'·√(solimp[1])` (`solimp[1]` =
//! `d_max`, 0.95 by default), keeping the base time constant. `e = 0` keeps the base damping
//! ratio (1, critical damping: no rebound). The mapping is approximate (the impedance blends the
//! reference dynamics with the unconstrained acceleration, and `d` varies with penetration) but
//! monotone: e = 0.2 gives ζ ≈ 0.44. Geoms whose base `solref` uses MuJoCo's direct
//! (negative-valued) form are left alone.
//!
//! # Scale
//!
//! An object's scale `s` is isotropic and applies to its whole body subtree: geom sizes, geom and
//! site positions, child-body positions, joint anchors and CoM positions scale by `s`; MuJoCo's
//! derived geometric fields are kept consistent by hand (`geom_rbound` × s, `geom_aabb` × s, the
//! body bounding-volume hierarchy `bvh_aabb`, which midphase collision uses); inertia scales as
//! `I₀ · (m/m₀) · s²`. Masses of the table are absolute (kg) and independent of the scale.
//! The scale is taken about a **pivot** in the object's root frame:
//!
//! * cart, skateboard, stair/slope and platform: the ground point below their frame
//!   (`(0, 0, −h)`, h = 0.16, 0.12, 0.15, 0.15 m), so wheels and terrain bases stay exactly on
//!   the ground when the env resets the object from the clip pose. The clip's object frame then
//!   sits `(s − 1)·h` from the scaled deck / platform centre (≤ 1.6 cm cart, 1.2 cm skateboard,
//!   3 mm terrain) — a frame-convention offset, not a penetration;
//! * box (and any body MuJoCo compiled as "simple", whose CoM must stay at its frame origin —
//!   `mj_setConst` aborts otherwise): its frame, the box centre. A box resting on a support at
//!   reset then starts `(s − 1)·0.175 m` into it (≤ 1.75 cm at s = 1.1) or above it (s < 1);
//!   [`DynParams::object_rest_lift_m`] gives that amount so the env can lift a resting box at
//!   reset. A box held between the hands stays centred between them.
//!
//! Static terrain has no dynamics: its mass, CoM and inertia are left as compiled.
//!
//! Mesh, height-field and SDF geoms cannot be scaled through `geom_size`; [`DrTargets::new`]
//! refuses scenes whose scaled objects have them (ours have none).
//!
//! # Derived quantities
//!
//! After the edits [`randomize`] runs `mj_setConst` (through a scratch `MjData` of the model),
//! which recomputes `body_subtreemass`, `body_invweight0`, `dof_invweight0`, `dof_M0`,
//! `dof_length`, the `*_sameframe` flags and the model statistics (`stat`, restored from the base
//! first). With [`DrConfig::none`] the model stays bit-identical to the base (tested on the
//! model's binary image).
//!
//! # Privileged parameters
//!
//! [`DynParams::privileged`] ("Dynamics Randomization Parameters, implicitly observed by the
//! critic": body/object mass, friction, restitution, object scale, joint armature/damping) has the
//! fixed length [`DrTargets::num_privileged`] and the order of [`DrTargets::privileged_names`]:
//!
//! 1. robot: the mass scale of every robot body with mass (body-id order, `robot/<body>/mass_scale`);
//!    the CoM offsets of pelvis and torso (`x, y, z`, m — an addition to the paper's list: it is
//!    part of the mass distribution); the applied foot μ (left, right);
//! 2. per clip object, in clip order:
//!    * box (`mybox`): μ, restitution, mass (kg), scale — 4;
//!    * cart: μ, restitution, deck mass, 4 wheel masses, 8 hinge frictionlosses (N·m),
//!      8 hinge dampings (N·m·s/rad; swivel `_0` and axle `_1` of each caster, model order), scale — 24;
//!    * skateboard: μ, restitution, deck mass, 4 wheel masses, 4 wheel armatures (kg·m²),
//!      4 wheel dampings, scale — 16;
//!    * suitcase: μ, restitution — 2;
//!    * stair/slope, platform: scale — 1;
//!    * a custom object (MJCF file or hull): μ, restitution, mass scale — 3.
//!
//! Each entry is the applied value normalized over its configured range,
//! `2 (v − lo)/(hi − lo) − 1` ∈ [−1, 1], and 0 where the quantity is not randomized (switch off or
//! empty range). [`DynParams::privileged_raw`] has the applied values in SI units, same order.
//! Not included: kp/kd scales, joint offsets and delay (actuation, seen by the critic through the
//! "applied torques" term).

use haic_core::robot::NUM_JOINTS;
use haic_sim::clip::ClipScene;
use haic_sim::mujoco_rs::prelude::*;
use haic_sim::robot::RobotIndex;
use haic_sim::scene::{Asset, BOARD_FRAME_HEIGHT_M, BOX_HALF_M, CART_FRAME_HEIGHT_M, STEP_HEIGHT_M};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// Failures setting up domain randomization (folded into `EnvError::Randomize` by the env).
#[derive(Debug, thiserror::Error)]
pub enum RandomizeError {
    /// A body, geom or joint the randomization needs is absent.
    #[error("model has no {kind} `{name}`")]
    Missing { kind: &'static str, name: String },
    /// The scene has something the randomization cannot handle.
    #[error("{0}")]
    Unsupported(String),
    /// A configured range is invalid.
    #[error("randomization.{field}: {reason}")]
    Config { field: &'static str, reason: String },
}

// ------------------------------------------------------------------------------------------------
// Configuration
// ------------------------------------------------------------------------------------------------

/// Ranges of the paper's domain-randomization table. Every range is `[lo, hi]`, sampled
/// uniformly; `lo == hi` fixes the value. Unknown fields are rejected; absent ones take the
/// paper's value ([`Default`]).
///
/// Quantities that are absolute (frictions, masses in kg, joint parameters) have a switch: off,
/// the model keeps its compiled values. [`DrConfig::none`] turns everything off.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DrConfig {
    /// Master switch. `false` behaves as [`DrConfig::none`]: the model is restored to the base and
    /// nominal parameters are returned. Default `true`.
    pub enabled: bool,

    // ----- robot dynamics (paper: "Robot Dynamics / Properties")
    /// Link mass scale, × the compiled mass (and inertia) of every robot body, each body
    /// independently. Dimensionless. Default `[0.9, 1.1]` (paper).
    pub robot_mass_scale: [f64; 2],
    /// Centre-of-mass offset of `pelvis` and `torso_link`, per axis, added to the compiled CoM
    /// (body frame), m. Default `[-0.02, 0.02]` (paper; bodies as HDMI).
    pub robot_com_offset_m: [f64; 2],
    /// Randomize the foot soles' friction (else they keep the compiled μ = 1.0). Default `true`.
    pub foot_friction_enabled: bool,
    /// Static friction coefficient of each foot. Default `[0.3, 1.6]` (paper). MuJoCo uses
    /// min(static, dynamic), see the module docs.
    pub foot_static_friction: [f64; 2],
    /// Dynamic friction coefficient of each foot. Default `[0.3, 1.2]` (paper).
    pub foot_dynamic_friction: [f64; 2],

    // ----- robot actuation (paper: "Robot Dynamics / Actuation"; applied by the env)
    /// Joint position (encoder) offset per joint, rad, returned in [`DynParams::joint_offset`].
    /// Default `[-0.01, 0.01]` (paper).
    pub joint_pos_offset_rad: [f64; 2],
    /// Motor stiffness (kp) scale per joint, returned in [`DynParams::kp_scale`]. Default
    /// `[0.9, 1.1]` (paper).
    pub kp_scale: [f64; 2],
    /// Motor damping (kd) scale per joint, returned in [`DynParams::kd_scale`]. Default
    /// `[0.9, 1.1]` (paper).
    pub kd_scale: [f64; 2],
    /// Action delay, ms, returned in [`DynParams::action_delay_s`] (s). Default `[40, 120]`
    /// (paper).
    pub action_delay_ms: [f64; 2],

    // ----- object surface (paper: "Object Interaction / Surface")
    /// Randomize the objects' surface friction (else they keep their compiled μ). Default `true`.
    pub object_friction_enabled: bool,
    /// Dynamic friction coefficient of each dynamic object's geoms (one sample per object); used
    /// as MuJoCo's sliding friction. Default `[0.3, 0.8]` (paper).
    pub object_dynamic_friction: [f64; 2],
    /// Static-to-dynamic friction ratio. Sampled but not representable in MuJoCo (module docs).
    /// Default `[1.0, 2.0]` (paper).
    pub object_static_ratio: [f64; 2],
    /// Randomize the objects' restitution (else `solref` stays as compiled). Default `true`.
    pub object_restitution_enabled: bool,
    /// Coefficient of restitution of each dynamic object, mapped to `solref[1]` (module docs).
    /// Must lie in `[0, 1)`. Default `[0.0, 0.2]` (paper).
    pub object_restitution: [f64; 2],

    // ----- object masses (paper: "Box", "Cart", "Skateboard" rows; absolute)
    /// Randomize object masses (else they keep the compiled masses). Default `true`.
    pub object_mass_enabled: bool,
    /// Box (`mybox`) mass, kg. Default `[1.0, 2.0]` (paper; compiled 1.3).
    pub box_mass_kg: [f64; 2],
    /// Cart deck body mass (the free body, without casters and wheels), kg. Default
    /// `[11.0, 13.0]` (paper; compiled 11).
    pub cart_body_mass_kg: [f64; 2],
    /// Mass of each cart wheel body (`*_wheel`; the caster forks keep 0.25 kg), kg. Default
    /// `[0.2, 0.4]` (paper; compiled 0.25).
    pub cart_wheel_mass_kg: [f64; 2],
    /// Mass scale of each custom object (an MJCF file or a convex hull of the clip's points): one
    /// factor per object on every body of it with mass (and its inertia). Dimensionless. Default
    /// `[0.9, 1.1]` (ours: the paper randomizes only its own objects; the robot links' range).
    pub custom_object_mass_scale: [f64; 2],
    /// Skateboard deck body mass (without wheels), kg. Default `[2.0, 5.0]` (paper; compiled 2.869).
    pub skateboard_body_mass_kg: [f64; 2],
    /// Mass of each skateboard wheel body, kg. Default `[0.1, 0.2]` (paper; compiled 0.1).
    pub skateboard_wheel_mass_kg: [f64; 2],

    // ----- wheel joints (paper: "Cart", "Skateboard" rows; absolute)
    /// Randomize wheel joint parameters (else they keep the compiled values). Default `true`.
    pub wheel_joints_enabled: bool,
    /// Friction loss of each cart caster hinge (swivel and axle), N·m. Default `[0.01, 0.1]`
    /// (paper; compiled 0.001).
    pub cart_wheel_frictionloss_nm: [f64; 2],
    /// Damping of each cart caster hinge (swivel and axle), N·m·s/rad. Default `[0.01, 0.1]`
    /// (paper; compiled 0.001).
    pub cart_wheel_damping_nms: [f64; 2],
    /// Armature of each skateboard wheel joint, kg·m². Default `[0.0, 1e-4]` (paper; compiled 0).
    pub skateboard_wheel_armature_kgm2: [f64; 2],
    /// Damping of each skateboard wheel joint, N·m·s/rad. Default `[0.0, 1e-3]` (paper; compiled
    /// 5e-4).
    pub skateboard_wheel_damping_nms: [f64; 2],

    // ----- scales (paper: "Scale" rows; relative)
    /// Box scale, isotropic, about the box centre. Default `[0.9, 1.1]` (paper).
    pub box_scale: [f64; 2],
    /// Cart scale, isotropic, about the ground point below the deck centre. Default `[0.9, 1.1]`
    /// (paper).
    pub cart_scale: [f64; 2],
    /// Skateboard scale, isotropic, about the ground point below the deck centre. Default
    /// `[0.9, 1.1]` (paper).
    pub skateboard_scale: [f64; 2],
    /// Slope / stair / platform scale, isotropic, about the ground point below the frame.
    /// Default `[0.98, 1.02]` (paper).
    pub terrain_scale: [f64; 2],
}

impl Default for DrConfig {
    /// The paper's table.
    fn default() -> Self {
        Self {
            enabled: true,
            robot_mass_scale: [0.9, 1.1],
            robot_com_offset_m: [-0.02, 0.02],
            foot_friction_enabled: true,
            foot_static_friction: [0.3, 1.6],
            foot_dynamic_friction: [0.3, 1.2],
            joint_pos_offset_rad: [-0.01, 0.01],
            kp_scale: [0.9, 1.1],
            kd_scale: [0.9, 1.1],
            action_delay_ms: [40.0, 120.0],
            object_friction_enabled: true,
            object_dynamic_friction: [0.3, 0.8],
            object_static_ratio: [1.0, 2.0],
            object_restitution_enabled: true,
            object_restitution: [0.0, 0.2],
            object_mass_enabled: true,
            box_mass_kg: [1.0, 2.0],
            cart_body_mass_kg: [11.0, 13.0],
            cart_wheel_mass_kg: [0.2, 0.4],
            custom_object_mass_scale: [0.9, 1.1],
            skateboard_body_mass_kg: [2.0, 5.0],
            skateboard_wheel_mass_kg: [0.1, 0.2],
            wheel_joints_enabled: true,
            cart_wheel_frictionloss_nm: [0.01, 0.1],
            cart_wheel_damping_nms: [0.01, 0.1],
            skateboard_wheel_armature_kgm2: [0.0, 1e-4],
            skateboard_wheel_damping_nms: [0.0, 1e-3],
            box_scale: [0.9, 1.1],
            cart_scale: [0.9, 1.1],
            skateboard_scale: [0.9, 1.1],
            terrain_scale: [0.98, 1.02],
        }
    }
}

impl DrConfig {
    /// Every range `[lo, hi]` collapsed to `[m, m]`, `m = (lo + hi) / 2`, switches kept: a draw
    /// then gives each parameter the middle of its training range (the evaluation's nominal
    /// diagnostic, [`crate::TaskConfig::make_mid_range`]). Walks the serialized config, so a
    /// range added later is collapsed too.
    pub fn middle(&self) -> Self {
        fn walk(v: &mut serde_json::Value) {
            match v {
                serde_json::Value::Array(a) if a.len() == 2 && a.iter().all(|x| x.is_f64() || x.is_i64() || x.is_u64()) => {
                    let (lo, hi) = (a[0].as_f64().unwrap_or(0.0), a[1].as_f64().unwrap_or(0.0));
                    let m = serde_json::json!(0.5 * (lo + hi));
                    *a = vec![m.clone(), m];
                }
                serde_json::Value::Object(o) => o.values_mut().for_each(walk),
                _ => {}
            }
        }
        let mut v = serde_json::to_value(self).expect("a DrConfig serializes");
        walk(&mut v);
        serde_json::from_value(v).expect("the same fields, ranges collapsed")
    }

    /// No randomization: scales 1, offsets 0, no delay, every switch off (the absolute ranges keep
    /// the paper's values but are unused). [`randomize`] with it leaves the model bit-identical to
    /// the base and returns [`DynParams::nominal`]-equivalent parameters.
    pub fn none() -> Self {
        Self {
            enabled: true,
            robot_mass_scale: [1.0, 1.0],
            robot_com_offset_m: [0.0, 0.0],
            foot_friction_enabled: false,
            joint_pos_offset_rad: [0.0, 0.0],
            kp_scale: [1.0, 1.0],
            kd_scale: [1.0, 1.0],
            action_delay_ms: [0.0, 0.0],
            object_friction_enabled: false,
            object_restitution_enabled: false,
            object_mass_enabled: false,
            wheel_joints_enabled: false,
            box_scale: [1.0, 1.0],
            cart_scale: [1.0, 1.0],
            skateboard_scale: [1.0, 1.0],
            terrain_scale: [1.0, 1.0],
            ..Self::default()
        }
    }

    /// Every range with its field name.
    fn ranges(&self) -> [(&'static str, [f64; 2]); 25] {
        [
            ("robot_mass_scale", self.robot_mass_scale),
            ("robot_com_offset_m", self.robot_com_offset_m),
            ("foot_static_friction", self.foot_static_friction),
            ("foot_dynamic_friction", self.foot_dynamic_friction),
            ("joint_pos_offset_rad", self.joint_pos_offset_rad),
            ("kp_scale", self.kp_scale),
            ("kd_scale", self.kd_scale),
            ("action_delay_ms", self.action_delay_ms),
            ("object_dynamic_friction", self.object_dynamic_friction),
            ("object_static_ratio", self.object_static_ratio),
            ("object_restitution", self.object_restitution),
            ("box_mass_kg", self.box_mass_kg),
            ("cart_body_mass_kg", self.cart_body_mass_kg),
            ("cart_wheel_mass_kg", self.cart_wheel_mass_kg),
            ("custom_object_mass_scale", self.custom_object_mass_scale),
            ("skateboard_body_mass_kg", self.skateboard_body_mass_kg),
            ("skateboard_wheel_mass_kg", self.skateboard_wheel_mass_kg),
            ("cart_wheel_frictionloss_nm", self.cart_wheel_frictionloss_nm),
            ("cart_wheel_damping_nms", self.cart_wheel_damping_nms),
            ("skateboard_wheel_armature_kgm2", self.skateboard_wheel_armature_kgm2),
            ("skateboard_wheel_damping_nms", self.skateboard_wheel_damping_nms),
            ("box_scale", self.box_scale),
            ("cart_scale", self.cart_scale),
            ("skateboard_scale", self.skateboard_scale),
            ("terrain_scale", self.terrain_scale),
        ]
    }

    /// Checks every range: finite, `lo ≤ hi`; scales, masses and the static-to-dynamic ratio
    /// positive; frictions, delay and joint parameters non-negative; restitution in `[0, 1)`.
    pub fn validate(&self) -> Result<(), RandomizeError> {
        for (field, [lo, hi]) in self.ranges() {
            if !(lo.is_finite() && hi.is_finite()) {
                return Err(RandomizeError::Config { field, reason: format!("[{lo}, {hi}] is not finite") });
            }
            if lo > hi {
                return Err(RandomizeError::Config { field, reason: format!("[{lo}, {hi}]: lower bound above upper") });
            }
            let positive = field.ends_with("scale") || field.ends_with("mass_kg") || field == "object_static_ratio";
            let signed = matches!(field, "robot_com_offset_m" | "joint_pos_offset_rad");
            if positive && lo <= 0.0 {
                return Err(RandomizeError::Config { field, reason: format!("[{lo}, {hi}] must be > 0") });
            }
            if !signed && lo < 0.0 {
                return Err(RandomizeError::Config { field, reason: format!("[{lo}, {hi}] must be >= 0") });
            }
            if field == "object_restitution" && hi >= 1.0 {
                return Err(RandomizeError::Config { field, reason: format!("[{lo}, {hi}] must lie in [0, 1)") });
            }
        }
        Ok(())
    }
}

/// A push force, N, world frame (paper: "External Perturbation / Push"): horizontal, direction
/// uniform on the circle, magnitude `U(fraction) × robot_weight_n`. The env holds it on the
/// pelvis through `xfrc_applied` for `events.push_duration_s`, at least
/// `events.push_min_interval_s` apart (`tasks/base.toml`).
pub fn sample_push(rng: &mut impl Rng, fraction: [f64; 2], robot_weight_n: f64) -> [f64; 3] {
    let frac = uniform(rng, fraction);
    let angle = rng.gen::<f64>() * std::f64::consts::TAU;
    let f = frac * robot_weight_n;
    [f * angle.cos(), f * angle.sin(), 0.0]
}

// ------------------------------------------------------------------------------------------------
// Targets
// ------------------------------------------------------------------------------------------------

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
    nbody: usize,
    ngeom: usize,
    nv: usize,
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
    nominal_raw: Vec<f64>,
}

fn body_name(model: &MjModel, b: usize) -> String {
    model.id_to_name(MjtObjBase::mjOBJ_BODY, b).unwrap_or("?").to_string()
}

fn joint_name(model: &MjModel, j: usize) -> String {
    model.id_to_name(MjtObjBase::mjOBJ_JOINT, j).unwrap_or("?").to_string()
}

impl DrTargets {
    /// Finds the targets of `scene` in `model` (the scene's compiled base model, or a clone).
    pub fn new(model: &MjModel, scene: &ClipScene) -> Result<Self, RandomizeError> {
        let objects: Vec<(Asset, usize)> = scene.objects.iter().map(|o| (o.asset, o.body)).collect();
        Self::from_objects(model, &scene.scene.robot, &objects)
    }

    /// As [`DrTargets::new`], from the robot index and `(asset, root body id)` per object (clip
    /// order) — for scenes built without a clip.
    pub fn from_objects(model: &MjModel, robot: &RobotIndex, objects: &[(Asset, usize)]) -> Result<Self, RandomizeError> {
        let nbody = model.ffi().nbody as usize;
        let ngeom = model.ffi().ngeom as usize;
        let nv = model.ffi().nv as usize;
        let pelvis = robot.pelvis;
        let rootid = model.body_rootid();
        let robot_bodies: Vec<usize> = (1..nbody).filter(|&b| rootid[b] as usize == pelvis && model.body_mass()[b] > 0.0).collect();
        let robot_base_mass_kg = robot_bodies.iter().map(|&b| model.body_mass()[b]).sum();
        let torso = model
            .name_to_id(MjtObjBase::mjOBJ_BODY, "torso_link")
            .ok_or_else(|| RandomizeError::Missing { kind: "body", name: "torso_link".into() })?;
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
            let geoms: Vec<usize> = (0..ngeom).filter(|&g| in_sub(model.geom_bodyid()[g])).collect();
            let contact_geoms: Vec<usize> = geoms
                .iter()
                .copied()
                .filter(|&g| model.geom_contype()[g] != 0 || model.geom_conaffinity()[g] != 0)
                .collect();
            let sites: Vec<usize> = (0..model.ffi().nsite as usize).filter(|&s| in_sub(model.site_bodyid()[s])).collect();
            let name = body_name(model, root);
            let mut wheel_bodies = Vec::new();
            let mut wheel_dofs = Vec::new();
            if matches!(asset, Asset::Cart | Asset::Skateboard) {
                wheel_bodies = bodies.iter().copied().filter(|&b| body_name(model, b).ends_with("_wheel")).collect();
                for j in 0..model.ffi().njnt as usize {
                    if in_sub(model.jnt_bodyid()[j]) && model.jnt_type()[j] == MjtJoint::mjJNT_HINGE {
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
                    if matches!(t, MjtGeomBase::mjGEOM_MESH | MjtGeomBase::mjGEOM_HFIELD | MjtGeomBase::mjGEOM_SDF) {
                        return Err(RandomizeError::Unsupported(format!("`{name}`: geom {g} is a mesh/hfield/sdf and cannot be scaled")));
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
            let (pivot_m, rest_depth_m) = if ground > 0.0 && (!asset.is_dynamic() || model.body_simple()[root] == 0) {
                ([0.0, 0.0, -ground], 0.0)
            } else {
                ([0.0; 3], if asset == Asset::Box { BOX_HALF_M[2] } else { ground })
            };
            objs.push(ObjectTarget { name, asset, root, bodies, geoms, contact_geoms, sites, wheel_bodies, wheel_dofs, pivot_m, rest_depth_m });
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
                    n.extend([format!("{on}/friction"), format!("{on}/restitution"), format!("{on}/mass_kg"), format!("{on}/scale")]);
                }
                Asset::Suitcase => n.extend([format!("{on}/friction"), format!("{on}/restitution")]),
                Asset::Custom => n.extend([format!("{on}/friction"), format!("{on}/restitution"), format!("{on}/mass_scale")]),
                Asset::Cart | Asset::Skateboard => {
                    n.extend([format!("{on}/friction"), format!("{on}/restitution"), format!("{on}/body_mass_kg")]);
                    for &b in &o.wheel_bodies {
                        n.push(format!("{on}/{}/mass_kg", body_name(model, b)));
                    }
                    let (p1, p2) = if o.asset == Asset::Cart { ("frictionloss_nm", "damping_nms") } else { ("armature_kgm2", "damping_nms") };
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
            let mu = o.contact_geoms.first().map_or(0.0, |&g| model.geom_friction()[g][0]);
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

// ------------------------------------------------------------------------------------------------
// Sampled parameters
// ------------------------------------------------------------------------------------------------

/// What one [`randomize`] call sampled.
#[derive(Debug, Clone, PartialEq)]
pub struct DynParams {
    /// Motor stiffness scale per joint, canonical order `[29]`: the env multiplies its kp by it.
    pub kp_scale: [f64; NUM_JOINTS],
    /// Motor damping scale per joint `[29]`: the env multiplies its kd by it.
    pub kd_scale: [f64; NUM_JOINTS],
    /// Joint position (encoder calibration) offset per joint, rad `[29]`: the env adds it to the
    /// measured joint positions (observations and the PD error); the model is not changed.
    pub joint_offset: [f64; NUM_JOINTS],
    /// Action delay, s (continuous). The env delays targets by
    /// [`DynParams::action_delay_steps`] of its physics (5 ms) or control (20 ms) step.
    pub action_delay_s: f64,
    /// Total robot mass after randomization, kg (robot weight for pushes = this × g).
    pub robot_mass_kg: f64,
    /// Scale of each clip object (clip order; 1 for unscaled ones).
    pub object_scale: Vec<f64>,
    /// For each clip object, how far to raise its reset position so that its base stays where the
    /// base model has it when it rests on a support, m: `(s − 1) × half height` for the box
    /// (scaled about its centre), 0 for objects scaled about their ground point.
    pub object_rest_lift_m: Vec<f64>,
    /// The privileged dynamics parameters, normalized to [−1, 1] over their configured ranges
    /// (0 = not randomized); order of [`DrTargets::privileged_names`].
    pub privileged: Vec<f32>,
    /// The same parameters in SI units, as applied.
    pub privileged_raw: Vec<f64>,
}

impl DynParams {
    /// The parameters of an unrandomized model: scales 1, offsets 0, no delay, privileged 0.
    pub fn nominal(t: &DrTargets) -> Self {
        Self {
            kp_scale: [1.0; NUM_JOINTS],
            kd_scale: [1.0; NUM_JOINTS],
            joint_offset: [0.0; NUM_JOINTS],
            action_delay_s: 0.0,
            robot_mass_kg: t.robot_base_mass_kg,
            object_scale: vec![1.0; t.objects.len()],
            object_rest_lift_m: vec![0.0; t.objects.len()],
            privileged: vec![0.0; t.num_privileged()],
            privileged_raw: t.nominal_raw.clone(),
        }
    }

    /// The action delay in whole steps of `dt_s` (rounded to nearest): 8–24 physics substeps of
    /// 5 ms, or 2–6 control steps of 20 ms, for the paper's 40–120 ms.
    pub fn action_delay_steps(&self, dt_s: f64) -> usize {
        (self.action_delay_s / dt_s).round().max(0.0) as usize
    }
}

// ------------------------------------------------------------------------------------------------
// Sampling and application
// ------------------------------------------------------------------------------------------------

/// `U(lo, hi)`; exactly `lo` when `lo == hi`. Always draws one number.
fn uniform(rng: &mut impl Rng, r: [f64; 2]) -> f64 {
    let u: f64 = rng.gen();
    if r[1] == r[0] {
        r[0]
    } else {
        r[0] + (r[1] - r[0]) * u
    }
}

/// Normalizes `v` over `r` to [−1, 1]; 0 when not randomized or the range is empty.
fn norm(v: f64, r: [f64; 2], on: bool) -> f32 {
    if !on || r[1] <= r[0] {
        0.0
    } else {
        (2.0 * (v - r[0]) / (r[1] - r[0]) - 1.0) as f32
    }
}

/// MuJoCo damping ratio for a coefficient of restitution `e` (module docs), before the
/// `√d_max` correction. `e ≤ 0` → `None` (keep the base ratio).
pub fn restitution_to_dampratio(e: f64) -> Option<f64> {
    if e <= 0.0 {
        return None;
    }
    let l = e.min(1.0 - 1e-9).ln();
    Some(-l / (std::f64::consts::PI.powi(2) + l * l).sqrt())
}

/// Copies every field [`randomize`] may write from `base`.
fn restore(model: &mut MjModel, base: &MjModel) {
    model.body_mass_mut().copy_from_slice(base.body_mass());
    model.body_inertia_mut().copy_from_slice(base.body_inertia());
    model.body_ipos_mut().copy_from_slice(base.body_ipos());
    model.body_pos_mut().copy_from_slice(base.body_pos());
    model.geom_size_mut().copy_from_slice(base.geom_size());
    model.geom_pos_mut().copy_from_slice(base.geom_pos());
    model.geom_rbound_mut().copy_from_slice(base.geom_rbound());
    model.geom_aabb_mut().copy_from_slice(base.geom_aabb());
    model.geom_friction_mut().copy_from_slice(base.geom_friction());
    model.geom_solref_mut().copy_from_slice(base.geom_solref());
    model.geom_priority_mut().copy_from_slice(base.geom_priority());
    model.site_pos_mut().copy_from_slice(base.site_pos());
    model.site_size_mut().copy_from_slice(base.site_size());
    model.jnt_pos_mut().copy_from_slice(base.jnt_pos());
    model.dof_damping_mut().copy_from_slice(base.dof_damping());
    model.dof_frictionloss_mut().copy_from_slice(base.dof_frictionloss());
    model.dof_armature_mut().copy_from_slice(base.dof_armature());
    model.bvh_aabb_mut().copy_from_slice(base.bvh_aabb());
    *model.stat_mut() = base.stat().clone();
}

/// Scales object `o`'s subtree geometry by `s` about its pivot (module docs, *Scale*); inertia
/// gets `s²` (the mass factor is applied by the caller).
fn scale_object(model: &mut MjModel, o: &ObjectTarget, s: f64) {
    let p = o.pivot_m;
    let root = o.root;
    // Maps a point of body b's frame.
    let tf = |b: usize, x: [f64; 3]| -> [f64; 3] {
        if b == root {
            [p[0] + s * (x[0] - p[0]), p[1] + s * (x[1] - p[1]), p[2] + s * (x[2] - p[2])]
        } else {
            [s * x[0], s * x[1], s * x[2]]
        }
    };
    let parents: Vec<usize> = o.bodies.iter().map(|&b| model.body_parentid()[b] as usize).collect();
    for (k, &b) in o.bodies.iter().enumerate() {
        if b != root {
            let bp = model.body_pos()[b];
            model.body_pos_mut()[b] = tf(parents[k], bp);
        }
        if o.asset.is_dynamic() {
            let ip = model.body_ipos()[b];
            model.body_ipos_mut()[b] = tf(b, ip);
            for v in model.body_inertia_mut()[b].iter_mut() {
                *v *= s * s;
            }
        }
        let adr = model.body_bvhadr()[b];
        let num = model.body_bvhnum()[b];
        let nstatic = model.ffi().nbvhstatic as usize;
        if adr >= 0 {
            for n in adr as usize..(adr + num) as usize {
                if n < nstatic {
                    let a = model.bvh_aabb()[n];
                    let c = tf(b, [a[0], a[1], a[2]]);
                    model.bvh_aabb_mut()[n] = [c[0], c[1], c[2], s * a[3], s * a[4], s * a[5]];
                }
            }
        }
    }
    for &g in &o.geoms {
        let b = model.geom_bodyid()[g] as usize;
        let gp = model.geom_pos()[g];
        model.geom_pos_mut()[g] = tf(b, gp);
        for v in model.geom_size_mut()[g].iter_mut() {
            *v *= s;
        }
        model.geom_rbound_mut()[g] *= s;
        for v in model.geom_aabb_mut()[g].iter_mut() {
            *v *= s;
        }
    }
    for &st in &o.sites {
        let b = model.site_bodyid()[st] as usize;
        let sp = model.site_pos()[st];
        model.site_pos_mut()[st] = tf(b, sp);
        for v in model.site_size_mut()[st].iter_mut() {
            *v *= s;
        }
    }
    for j in 0..model.ffi().njnt as usize {
        let b = model.jnt_bodyid()[j] as usize;
        if o.bodies.contains(&b) && model.jnt_type()[j] != MjtJoint::mjJNT_FREE {
            let jp = model.jnt_pos()[j];
            model.jnt_pos_mut()[j] = tf(b, jp);
        }
    }
}

/// Sets body `b`'s mass to `m`, scaling its inertia by the same factor.
fn set_mass(model: &mut MjModel, b: usize, m: f64) {
    let m0 = model.body_mass()[b];
    if m == m0 {
        return;
    }
    let k = if m0 > 0.0 { m / m0 } else { 1.0 };
    model.body_mass_mut()[b] = m;
    for v in model.body_inertia_mut()[b].iter_mut() {
        *v *= k;
    }
}

/// Sets the sliding friction and, for `e > 0`, the restitution of geoms.
fn set_surface(model: &mut MjModel, geoms: &[usize], mu: Option<f64>, e: Option<f64>, priority: Option<i32>) {
    for &g in geoms {
        if let Some(mu) = mu {
            model.geom_friction_mut()[g][0] = mu;
        }
        if let Some(zeta) = e.and_then(restitution_to_dampratio) {
            let sr = model.geom_solref()[g];
            if sr[0] > 0.0 && sr[1] > 0.0 {
                let dmax = model.geom_solimp()[g][1].clamp(1e-4, 1.0);
                model.geom_solref_mut()[g][1] = zeta * dmax.sqrt();
            }
        }
        if let Some(p) = priority {
            model.geom_priority_mut()[g] = p;
        }
    }
}

/// Runs `mj_setConst` on `model` through a scratch `MjData`.
fn set_const(model: &mut MjModel) {
    let mut data = MjData::new(model);
    data.set_const();
}

/// Randomizes `model` (a clone of `base`, same layout) in place from `base`'s values and returns
/// what was sampled. Draws the same number of random values in the same order for any `cfg`, so
/// a given seed gives the same stream whatever the switches. See the module docs for the
/// mapping of every parameter.
///
/// # Panics
/// If `model`, `base` and `t` do not have the same numbers of bodies, geoms and dofs.
pub fn randomize(model: &mut MjModel, base: &MjModel, t: &DrTargets, cfg: &DrConfig, rng: &mut impl Rng) -> DynParams {
    randomize_held(model, base, t, cfg, rng, &[])
}

/// [`randomize`], where object `i` with `held[i]` set (in the hands at the start frame) keeps
/// its nominal scale and rest height; its scale is still drawn, so the random stream is the same.
pub fn randomize_held(model: &mut MjModel, base: &MjModel, t: &DrTargets, cfg: &DrConfig, rng: &mut impl Rng, held: &[bool]) -> DynParams {
    for (what, a, b, c) in [
        ("nbody", model.ffi().nbody, base.ffi().nbody, t.nbody),
        ("ngeom", model.ffi().ngeom, base.ffi().ngeom, t.ngeom),
        ("nv", model.ffi().nv, base.ffi().nv, t.nv),
    ] {
        assert!(a as usize == c && b as usize == c, "randomize: {what} of model {a}, base {b}, targets {c} differ");
    }
    let none;
    let cfg = if cfg.enabled {
        cfg
    } else {
        none = DrConfig::none();
        &none
    };
    restore(model, base);

    let mut raw = Vec::with_capacity(t.num_privileged());
    let mut pv = Vec::with_capacity(t.num_privileged());

    // ----- robot: mass scales
    let mut robot_mass_kg = 0.0;
    for &b in &t.robot_bodies {
        let k = uniform(rng, cfg.robot_mass_scale);
        let m0 = base.body_mass()[b];
        set_mass(model, b, m0 * k);
        robot_mass_kg += model.body_mass()[b];
        raw.push(k);
        pv.push(norm(k, cfg.robot_mass_scale, true));
    }
    // ----- robot: CoM offsets
    for &b in &t.com_bodies {
        for ax in 0..3 {
            let o = uniform(rng, cfg.robot_com_offset_m);
            if o != 0.0 {
                model.body_ipos_mut()[b][ax] += o;
            }
            raw.push(o);
            pv.push(norm(o, cfg.robot_com_offset_m, true));
        }
    }
    // ----- robot: foot friction
    let foot_range = [
        cfg.foot_static_friction[0].min(cfg.foot_dynamic_friction[0]),
        cfg.foot_static_friction[1].min(cfg.foot_dynamic_friction[1]),
    ];
    for &g in &t.foot_geoms {
        let s = uniform(rng, cfg.foot_static_friction);
        let d = uniform(rng, cfg.foot_dynamic_friction);
        let on = cfg.foot_friction_enabled;
        if on {
            set_surface(model, &[g], Some(s.min(d)), None, Some(t.base_max_priority + 2));
        }
        let mu = model.geom_friction()[g][0];
        raw.push(mu);
        pv.push(norm(mu, foot_range, on));
    }
    // ----- robot: actuation (env-side)
    let mut joint_offset = [0.0; NUM_JOINTS];
    let mut kp_scale = [1.0; NUM_JOINTS];
    let mut kd_scale = [1.0; NUM_JOINTS];
    for x in joint_offset.iter_mut() {
        *x = uniform(rng, cfg.joint_pos_offset_rad);
    }
    for x in kp_scale.iter_mut() {
        *x = uniform(rng, cfg.kp_scale);
    }
    for x in kd_scale.iter_mut() {
        *x = uniform(rng, cfg.kd_scale);
    }
    let action_delay_s = uniform(rng, cfg.action_delay_ms) * 1e-3;

    // ----- objects
    let mut object_scale = Vec::with_capacity(t.objects.len());
    let mut object_rest_lift_m = Vec::with_capacity(t.objects.len());
    for (oi, o) in t.objects.iter().enumerate() {
        let is_held = held.get(oi).copied().unwrap_or(false);
        // Surface (drawn for every object, applied to dynamic ones).
        let d = uniform(rng, cfg.object_dynamic_friction);
        let _ratio = uniform(rng, cfg.object_static_ratio); // static = d·ratio: not representable
        let e = uniform(rng, cfg.object_restitution);
        let dynamic = o.asset.is_dynamic();
        let fr_on = cfg.object_friction_enabled && dynamic;
        let re_on = cfg.object_restitution_enabled && dynamic;
        if fr_on || re_on {
            set_surface(
                model,
                &o.contact_geoms,
                fr_on.then_some(d),
                re_on.then_some(e),
                Some(t.base_max_priority + 1),
            );
        }
        let mu = o.contact_geoms.first().map_or(0.0, |&g| model.geom_friction()[g][0]);
        let e_applied = if re_on { e } else { 0.0 };
        let surface = |raw: &mut Vec<f64>, pv: &mut Vec<f32>| {
            raw.extend([mu, e_applied]);
            pv.extend([norm(mu, cfg.object_dynamic_friction, fr_on), norm(e_applied, cfg.object_restitution, re_on)]);
        };
        let mass_on = cfg.object_mass_enabled;
        let joints_on = cfg.wheel_joints_enabled;
        let mut scale = 1.0;
        match o.asset {
            Asset::Box => {
                surface(&mut raw, &mut pv);
                let m = uniform(rng, cfg.box_mass_kg);
                if mass_on {
                    set_mass(model, o.root, m);
                }
                scale = uniform(rng, cfg.box_scale);
                if is_held {
                    scale = 1.0;
                }
                let ma = model.body_mass()[o.root];
                raw.extend([ma, scale]);
                pv.extend([norm(ma, cfg.box_mass_kg, mass_on), norm(scale, cfg.box_scale, true)]);
            }
            Asset::Suitcase => surface(&mut raw, &mut pv),
            Asset::Custom => {
                surface(&mut raw, &mut pv);
                let k = uniform(rng, cfg.custom_object_mass_scale);
                if mass_on {
                    for &b in &o.bodies {
                        let m0 = base.body_mass()[b];
                        if m0 > 0.0 {
                            set_mass(model, b, m0 * k);
                        }
                    }
                }
                raw.push(if mass_on { k } else { 1.0 });
                pv.push(norm(k, cfg.custom_object_mass_scale, mass_on));
            }
            Asset::Cart | Asset::Skateboard => {
                surface(&mut raw, &mut pv);
                let cart = o.asset == Asset::Cart;
                let (body_r, wheel_r, j1_r, j2_r, scale_r) = if cart {
                    (cfg.cart_body_mass_kg, cfg.cart_wheel_mass_kg, cfg.cart_wheel_frictionloss_nm, cfg.cart_wheel_damping_nms, cfg.cart_scale)
                } else {
                    (
                        cfg.skateboard_body_mass_kg,
                        cfg.skateboard_wheel_mass_kg,
                        cfg.skateboard_wheel_armature_kgm2,
                        cfg.skateboard_wheel_damping_nms,
                        cfg.skateboard_scale,
                    )
                };
                let m = uniform(rng, body_r);
                if mass_on {
                    set_mass(model, o.root, m);
                }
                let ma = model.body_mass()[o.root];
                raw.push(ma);
                pv.push(norm(ma, body_r, mass_on));
                for &b in &o.wheel_bodies {
                    let m = uniform(rng, wheel_r);
                    if mass_on {
                        set_mass(model, b, m);
                    }
                    let ma = model.body_mass()[b];
                    raw.push(ma);
                    pv.push(norm(ma, wheel_r, mass_on));
                }
                // First joint parameter: cart frictionloss, skateboard armature.
                for &dof in &o.wheel_dofs {
                    let v = uniform(rng, j1_r);
                    if joints_on {
                        if cart {
                            model.dof_frictionloss_mut()[dof] = v;
                        } else {
                            model.dof_armature_mut()[dof] = v;
                        }
                    }
                    let va = if cart { model.dof_frictionloss()[dof] } else { model.dof_armature()[dof] };
                    raw.push(va);
                    pv.push(norm(va, j1_r, joints_on));
                }
                for &dof in &o.wheel_dofs {
                    let v = uniform(rng, j2_r);
                    if joints_on {
                        model.dof_damping_mut()[dof] = v;
                    }
                    let va = model.dof_damping()[dof];
                    raw.push(va);
                    pv.push(norm(va, j2_r, joints_on));
                }
                scale = uniform(rng, scale_r);
                if is_held {
                    scale = 1.0;
                }
                raw.push(scale);
                pv.push(norm(scale, scale_r, true));
            }
            Asset::StairSlope | Asset::Platform => {
                scale = uniform(rng, cfg.terrain_scale);
                raw.push(scale);
                pv.push(norm(scale, cfg.terrain_scale, true));
            }
        }
        if scale != 1.0 {
            scale_object(model, o, scale);
        }
        object_scale.push(scale);
        object_rest_lift_m.push((scale - 1.0) * o.rest_depth_m);
    }
    debug_assert_eq!(raw.len(), t.num_privileged());

    set_const(model);

    DynParams { kp_scale, kd_scale, joint_offset, action_delay_s, robot_mass_kg, object_scale, object_rest_lift_m, privileged: pv, privileged_raw: raw }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::StdRng;
    use rand::SeedableRng;

    /// `middle` puts every range at its midpoint (the paper's delay 40–120 ms at 80 ms), keeps
    /// the switches, and a draw from it gives exactly those values.
    #[test]
    fn the_middle_of_every_range_is_what_a_draw_from_it_gives() {
        let d = DrConfig::default();
        let m = d.middle();
        assert_eq!(m.action_delay_ms, [80.0, 80.0]);
        assert_eq!(m.kp_scale, [0.5 * (d.kp_scale[0] + d.kp_scale[1]); 2]);
        assert_eq!(m.box_mass_kg, [0.5 * (d.box_mass_kg[0] + d.box_mass_kg[1]); 2]);
        assert_eq!((m.enabled, m.object_mass_enabled, m.foot_friction_enabled), (d.enabled, d.object_mass_enabled, d.foot_friction_enabled));
        let v = serde_json::to_value(&m).unwrap();
        for (k, x) in v.as_object().unwrap() {
            if let Some(a) = x.as_array() {
                assert_eq!(a[0], a[1], "{k} is not collapsed");
            }
        }
        let mut rng = StdRng::seed_from_u64(3);
        assert_eq!(uniform(&mut rng, m.action_delay_ms), 80.0);
    }

    #[test]
    fn restitution_mapping_is_monotone_and_inverts() {
        assert_eq!(restitution_to_dampratio(0.0), None);
        let mut last = 1.0;
        for k in 1..=20 {
            let e = k as f64 * 0.01;
            let z = restitution_to_dampratio(e).unwrap();
            assert!(z < last && z > 0.0, "e {e}: ζ {z}");
            // Back: e = exp(−πζ/√(1−ζ²)).
            let back = (-std::f64::consts::PI * z / (1.0 - z * z).sqrt()).exp();
            assert!((back - e).abs() < 1e-12, "{back} vs {e}");
            last = z;
        }
        let z02 = restitution_to_dampratio(0.2).unwrap();
        assert!((z02 - 0.456).abs() < 1e-3, "{z02}");
    }

    #[test]
    fn config_defaults_validate_and_bad_ranges_fail() {
        DrConfig::default().validate().unwrap();
        DrConfig::none().validate().unwrap();
        let bad = DrConfig { box_mass_kg: [2.0, 1.0], ..DrConfig::default() };
        assert!(bad.validate().unwrap_err().to_string().contains("box_mass_kg"));
        let bad = DrConfig { object_restitution: [0.0, 1.0], ..DrConfig::default() };
        assert!(bad.validate().is_err());
        let bad = DrConfig { cart_scale: [0.0, 1.0], ..DrConfig::default() };
        assert!(bad.validate().is_err());
        let bad = DrConfig { cart_wheel_damping_nms: [-0.1, 1.0], ..DrConfig::default() };
        assert!(bad.validate().is_err());
        let ok = DrConfig { robot_com_offset_m: [-0.05, 0.0], ..DrConfig::default() };
        ok.validate().unwrap();
    }

    #[test]
    fn push_is_horizontal_with_the_sampled_magnitude() {
        let mut rng = StdRng::seed_from_u64(3);
        let w = 350.0;
        let mut quadrants = [0usize; 4];
        for _ in 0..400 {
            let f = sample_push(&mut rng, [0.2, 0.5], w);
            assert_eq!(f[2], 0.0);
            let m = (f[0] * f[0] + f[1] * f[1]).sqrt();
            assert!((0.2 * w..=0.5 * w).contains(&m), "{m}");
            quadrants[(f[0] >= 0.0) as usize * 2 + (f[1] >= 0.0) as usize] += 1;
        }
        assert!(quadrants.iter().all(|&q| q > 60), "{quadrants:?}");
    }

    #[test]
    fn uniform_with_empty_range_is_exact() {
        let mut rng = StdRng::seed_from_u64(1);
        for _ in 0..10 {
            assert_eq!(uniform(&mut rng, [1.0, 1.0]).to_bits(), 1.0f64.to_bits());
            let x = uniform(&mut rng, [0.3, 0.8]);
            assert!((0.3..0.8).contains(&x));
        }
    }
}
