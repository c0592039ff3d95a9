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
//!
//! # Files
//!
//! `config.rs` the ranges and switches ([`DrConfig`]), `targets.rs` the ids a scene's model
//! resolves them to ([`DrTargets`]), `params.rs` what one draw sampled ([`DynParams`]),
//! `model.rs` the writers that edit the model copy, `draw.rs` the per-episode draw
//! ([`randomize`], [`randomize_held`], [`sample_push`]) in its fixed random-stream order.

mod config;
mod draw;
mod model;
mod params;
mod targets;
#[cfg(test)]
mod tests;

pub use config::DrConfig;
pub use draw::{randomize, randomize_held, sample_push};
pub use model::restitution_to_dampratio;
pub use params::DynParams;
pub use targets::{DrTargets, ObjectTarget};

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
