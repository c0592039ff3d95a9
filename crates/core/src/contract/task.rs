//! [`TaskDescription`]: what a policy artifact is built from besides the clip and the networks —
//! a task's observation and action configuration as plain data (haic-env's
//! `TaskSpec::task_description` makes it; haic-deploy's `PolicyArtifact::build` reads it).

use super::action::ActionMapping;
use super::reference::ReferenceLayout;
use super::terms::{proprio_terms, ObsTerm};
use crate::robot::{
    beyondmimic_action_scale, DEFAULT_JOINT_POS, NUM_ACTIONS, NUM_JOINTS, PD_GAINS,
};

/// A task's observation and action configuration, as plain data.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskDescription {
    pub task: String,
    pub clip: String,
    pub joint_pos_history: Vec<usize>,
    pub prev_actions: usize,
    pub reference: ReferenceLayout,
    pub action_mapping: ActionMapping,
    /// rad per unit action, action order `[23]`.
    pub action_scale: [f64; NUM_ACTIONS],
    /// Default pose, rad `[29]`.
    pub default_joint_pos: [f64; NUM_JOINTS],
    /// PD stiffness, N·m/rad `[29]`.
    pub kp: [f64; NUM_JOINTS],
    /// PD damping, N·m·s/rad `[29]`.
    pub kd: [f64; NUM_JOINTS],
}

impl TaskDescription {
    /// A task with the G1 defaults of `crate::robot`: default-offset mapping, BeyondMimic
    /// scale, [`DEFAULT_JOINT_POS`], [`PD_GAINS`].
    pub fn with_robot_defaults(
        task: &str,
        clip: &str,
        joint_pos_history: Vec<usize>,
        prev_actions: usize,
        reference: ReferenceLayout,
    ) -> Self {
        Self {
            task: task.into(),
            clip: clip.into(),
            joint_pos_history,
            prev_actions,
            reference,
            action_mapping: ActionMapping::DefaultOffset,
            action_scale: beyondmimic_action_scale(),
            default_joint_pos: DEFAULT_JOINT_POS,
            kp: PD_GAINS.map(|g| g.kp),
            kd: PD_GAINS.map(|g| g.kd),
        }
    }

    /// The `policy` group's terms, in order (haic-env's `ObsLayout` lists the same).
    pub fn policy_terms(&self) -> Vec<ObsTerm> {
        let mut v = proprio_terms(self.joint_pos_history.len(), self.prev_actions);
        v.extend(self.reference.terms());
        v
    }
}
