//! The `[sim]` table of a task file: actuation and the contact and object-geometry options of
//! the scene ([`SimConfig`]).

use super::is_false;
use serde::{Deserialize, Serialize};

/// Actuation, and what the scene's contacts and objects are made of.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimConfig {
    /// `default_offset` or `residual` (see `haic_core::contract::ActionMapping`).
    pub action_mapping: String,
    /// `beyondmimic` (0.25·effort/kp per joint) or a number (rad per unit action, all joints).
    pub action_scale: toml::Value,
    /// Count each wrist collider's object contacts as its hand's (the contact force the contact
    /// reward, the contact-lost rule and the grip read): the authors' contact sensor is on the
    /// wrist-yaw link, whose wrist mesh collides too; ours has the hand capsule alone by default.
    /// Absent = false (ours; `configs/push_cart_fit_arms.toml`).
    #[serde(default, skip_serializing_if = "is_false")]
    pub wrist_contacts: bool,
    /// The hands' collision shape: `capsule` (ours, the default) or `box` (the bounding box of
    /// Unitree's rubber-hand mesh, `haic_core::robot::model::HAND_BOXES`; the authors train with
    /// box end effectors, `…-eef_box-…`). Absent = `capsule`.
    #[serde(default = "capsule", skip_serializing_if = "is_capsule")]
    pub hand_shape: String,
    /// The cart's handle bar at this x of its frame, m (0.20–0.45; absent 0.40): docs/tasks.md.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cart_handle_x_m: Option<f64>,
    /// Count a foot's skateboard contact (the contact reward's force, the contact-lost rule, the
    /// glide) only where the board holds the foot up: the contact normal, from board to foot,
    /// within 60° of upward (`crate::contacts::board_supports`). Without it a foot pushing the
    /// deck from below counts too, and the board6 teacher rides that way (docs/tasks.md "The
    /// board's support"). Ours, against the authors' sensor (the force's magnitude alone).
    /// Absent = false.
    #[serde(default, skip_serializing_if = "is_false")]
    pub board_support_contacts: bool,
    /// Give each ankle a collider (`haic_core::robot::geometry::ANKLE_COLLIDERS`, a 3 cm sphere at
    /// the ankle-pitch joint), closing the 3.8 cm gap between our shin capsule and foot box that a
    /// skateboard's deck fits into (docs/tasks.md "The board's support"). Ours. Absent = false.
    #[serde(default, skip_serializing_if = "is_false")]
    pub ankle_colliders: bool,
}

fn capsule() -> String {
    haic_core::robot::model::HandShape::default().name().into()
}

fn is_capsule(s: &String) -> bool {
    s == haic_core::robot::model::HandShape::default().name()
}
