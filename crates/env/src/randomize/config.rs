//! The domain-randomization ranges and switches of a task (`[randomization]`, the paper's
//! table): [`DrConfig`].

use serde::{Deserialize, Serialize};

use super::RandomizeError;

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
                serde_json::Value::Array(a)
                    if a.len() == 2 && a.iter().all(serde_json::Value::is_number) =>
                {
                    collapse_to_middle(a)
                }
                serde_json::Value::Object(o) => o.values_mut().for_each(walk),
                _ => {}
            }
        }
        let mut v = serde_json::to_value(self).expect("a DrConfig serializes");
        walk(&mut v);
        serde_json::from_value(v).expect("the same fields, ranges collapsed")
    }

    /// [`DrConfig::middle`] for the named ranges only (field names of this struct): each of them
    /// collapsed to the middle of its range, every other field kept. What `haic robustness
    /// --leave-one-out` holds of one group of the training randomization
    /// (`haic_eval::leave_one_out`).
    ///
    /// # Errors
    /// A name that is not one of this struct's `[lo, hi]` ranges.
    pub fn middle_of(&self, fields: &[&str]) -> Result<Self, RandomizeError> {
        let mut v = serde_json::to_value(self).expect("a DrConfig serializes");
        for &f in fields {
            let r = v
                .get_mut(f)
                .and_then(|x| x.as_array_mut())
                .filter(|a| a.len() == 2 && a.iter().all(serde_json::Value::is_number))
                .ok_or_else(|| RandomizeError::Config {
                    field: "middle_of",
                    reason: format!("expected the name of a `[lo, hi]` range, found `{f}`"),
                })?;
            collapse_to_middle(r);
        }
        Ok(serde_json::from_value(v).expect("the same fields, ranges collapsed"))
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
    pub(crate) fn ranges(&self) -> [(&'static str, [f64; 2]); 25] {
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
            (
                "cart_wheel_frictionloss_nm",
                self.cart_wheel_frictionloss_nm,
            ),
            ("cart_wheel_damping_nms", self.cart_wheel_damping_nms),
            (
                "skateboard_wheel_armature_kgm2",
                self.skateboard_wheel_armature_kgm2,
            ),
            (
                "skateboard_wheel_damping_nms",
                self.skateboard_wheel_damping_nms,
            ),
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
                return Err(RandomizeError::Config {
                    field,
                    reason: format!("[{lo}, {hi}] is not finite"),
                });
            }
            if lo > hi {
                return Err(RandomizeError::Config {
                    field,
                    reason: format!("[{lo}, {hi}]: lower bound above upper"),
                });
            }
            let positive = field.ends_with("scale")
                || field.ends_with("mass_kg")
                || field == "object_static_ratio";
            let signed = matches!(field, "robot_com_offset_m" | "joint_pos_offset_rad");
            if positive && lo <= 0.0 {
                return Err(RandomizeError::Config {
                    field,
                    reason: format!("[{lo}, {hi}] must be > 0"),
                });
            }
            if !signed && lo < 0.0 {
                return Err(RandomizeError::Config {
                    field,
                    reason: format!("[{lo}, {hi}] must be >= 0"),
                });
            }
            if field == "object_restitution" && hi >= 1.0 {
                return Err(RandomizeError::Config {
                    field,
                    reason: format!("[{lo}, {hi}] must lie in [0, 1)"),
                });
            }
        }
        Ok(())
    }
}

/// A serialized range `[lo, hi]` (two numbers) made `[m, m]`, `m = (lo + hi) / 2`: the one
/// collapse [`DrConfig::middle`] and [`DrConfig::middle_of`] apply.
fn collapse_to_middle(a: &mut Vec<serde_json::Value>) {
    let (lo, hi) = (a[0].as_f64().unwrap_or(0.0), a[1].as_f64().unwrap_or(0.0));
    let m = serde_json::json!(0.5 * (lo + hi));
    *a = vec![m.clone(), m];
}
