//! The `policy` observation's terms (name, size), in order: the five proprioceptive terms the
//! robot measures, then the reference terms that depend only on the clip. haic-env's
//! `ObsLayout` and the artifact's contract both list them from here.

use super::POINTS_PER_OBJECT;
use crate::robot::{NUM_ACTIONS, NUM_JOINTS};
use serde::{Deserialize, Serialize};

/// One named term of an observation group.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ObsTerm {
    pub name: String,
    pub size: usize,
}

impl ObsTerm {
    pub fn new(name: impl Into<String>, size: usize) -> Self {
        Self {
            name: name.into(),
            size,
        }
    }
}

/// The names of the robot-side (proprioceptive) terms, in order; the rest of the row is reference.
pub const PROPRIO_TERMS: [&str; 5] = [
    "base_ang_vel",
    "projected_gravity",
    "joint_pos_history",
    "joint_vel",
    "prev_actions",
];

/// The proprioceptive terms of the `policy` group with `joint_pos_history` history steps and
/// `prev_actions` previous actions.
pub fn proprio_terms(joint_pos_history: usize, prev_actions: usize) -> Vec<ObsTerm> {
    vec![
        ObsTerm::new(PROPRIO_TERMS[0], 3),
        ObsTerm::new(PROPRIO_TERMS[1], 3),
        ObsTerm::new(PROPRIO_TERMS[2], NUM_JOINTS * joint_pos_history),
        ObsTerm::new(PROPRIO_TERMS[3], NUM_JOINTS),
        ObsTerm::new(PROPRIO_TERMS[4], NUM_ACTIONS * prev_actions),
    ]
}

/// The reference terms of the `policy` group for `future_steps` future frames, `keypoints`
/// keypoints and `objects` clip objects, with or without the canonical point clouds, in order
/// (what [`super::write_reference_frame`] writes, then the clouds).
pub fn reference_terms(
    future_steps: usize,
    keypoints: usize,
    objects: usize,
    point_cloud: bool,
) -> Vec<ObsTerm> {
    let f = future_steps;
    let mut v = vec![
        ObsTerm::new("ref_phase", 1),
        ObsTerm::new("ref_joint_pos_future", NUM_ACTIONS * f),
        ObsTerm::new("ref_body_pos_future_local", 3 * keypoints * f),
    ];
    for i in 0..objects {
        v.push(ObsTerm::new(format!("ref_contact_pos_{i}"), 8));
    }
    if point_cloud {
        for i in 0..objects {
            v.push(ObsTerm::new(
                format!("point_cloud_{i}"),
                3 * POINTS_PER_OBJECT,
            ));
        }
    }
    v
}
