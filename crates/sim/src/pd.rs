//! The paper's low-level control: joint PD on the targets the policy sets.
//!
//! τ = k_p (q_target − q) − k_d q̇, clamped to ± the motor's effort limit, evaluated at every
//! physics substep (200 Hz) while the target is held for the whole control step (50 Hz,
//! decimation 4). Gains default to the paper's table ([`haic_core::robot::PD_GAINS`]).

use haic_core::contract::ActionMapping;
use haic_core::robot::{
    ACTION_JOINTS, DEFAULT_JOINT_POS, JOINT_MOTORS, NUM_ACTIONS, NUM_JOINTS, PD_GAINS,
};

/// Per-joint PD parameters of one robot (randomizable per environment).
#[derive(Debug, Clone, PartialEq)]
pub struct PdController {
    /// Stiffness, N·m/rad, canonical order `[29]`.
    pub kp: [f64; NUM_JOINTS],
    /// Damping, N·m·s/rad, canonical order `[29]`.
    pub kd: [f64; NUM_JOINTS],
    /// Torque limit, N·m, canonical order `[29]`.
    pub effort_nm: [f64; NUM_JOINTS],
}

impl Default for PdController {
    fn default() -> Self {
        Self {
            kp: PD_GAINS.map(|g| g.kp),
            kd: PD_GAINS.map(|g| g.kd),
            effort_nm: JOINT_MOTORS.map(|m| m.effort_limit_nm()),
        }
    }
}

impl PdController {
    /// Torques for measured `q` [29] rad and `qd` [29] rad/s toward `target` [29] rad, written into
    /// `tau` [29] N·m.
    #[inline]
    pub fn torques(&self, target: &[f64; NUM_JOINTS], q: &[f64], qd: &[f64], tau: &mut [f64]) {
        for j in 0..NUM_JOINTS {
            let t = self.kp[j] * (target[j] - q[j]) - self.kd[j] * qd[j];
            tau[j] = t.clamp(-self.effort_nm[j], self.effort_nm[j]);
        }
    }
}

/// Maps actions to joint targets.
#[derive(Debug, Clone, PartialEq)]
pub struct ActionMap {
    /// The mapping rule.
    pub mapping: ActionMapping,
    /// rad per unit action, action order `[23]`.
    pub scale: [f64; NUM_ACTIONS],
}

impl Default for ActionMap {
    /// `DefaultOffset` with BeyondMimic's scale 0.25·effort/kp.
    fn default() -> Self {
        Self {
            mapping: ActionMapping::DefaultOffset,
            scale: haic_core::robot::beyondmimic_action_scale(),
        }
    }
}

impl ActionMap {
    /// Joint targets `[29]` for `action` `[23]` given measured joint positions `q` `[29]`.
    pub fn targets(&self, action: &[f32], q: &[f64], out: &mut [f64; NUM_JOINTS]) {
        *out = DEFAULT_JOINT_POS;
        for (a, &j) in ACTION_JOINTS.iter().enumerate() {
            let base = match self.mapping {
                ActionMapping::DefaultOffset => DEFAULT_JOINT_POS[j],
                ActionMapping::Residual => q[j],
            };
            out[j] = base + self.scale[a] * action[a] as f64;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn torque_is_pd_and_clamped() {
        let pd = PdController::default();
        let mut target = [0.0; NUM_JOINTS];
        let q = [0.0; NUM_JOINTS];
        let mut qd = [0.0; NUM_JOINTS];
        target[3] = 0.1; // knee: kp 99.10 → 9.91 N·m
        qd[0] = 2.0; // hip pitch: −kd·2 = −5.116 N·m
        target[4] = 10.0; // ankle pitch: 285 N·m clamps to 50
        let mut tau = [0.0; NUM_JOINTS];
        pd.torques(&target, &q, &qd, &mut tau);
        assert!((tau[3] - 9.91).abs() < 1e-12);
        assert!((tau[0] + 5.116).abs() < 1e-12);
        assert_eq!(tau[4], 50.0);
    }

    #[test]
    fn both_mappings() {
        let mut m = ActionMap::default();
        let mut a = [0.0f32; NUM_ACTIONS];
        a[19] = 1.0; // action 19 = joint 22, right shoulder pitch
        let mut q = [0.0; NUM_JOINTS];
        q[22] = 0.5;
        q[20] = 0.7; // a wrist: never moves its target
        let mut t = [0.0; NUM_JOINTS];
        m.targets(&a, &q, &mut t);
        assert!((t[22] - (DEFAULT_JOINT_POS[22] + m.scale[19])).abs() < 1e-12);
        assert_eq!(t[20], DEFAULT_JOINT_POS[20]);
        m.mapping = ActionMapping::Residual;
        m.targets(&a, &q, &mut t);
        assert!((t[22] - (0.5 + m.scale[19])).abs() < 1e-12);
        assert_eq!(t[0], 0.0); // residual on a zero action holds the measured position
        assert_eq!(t[20], DEFAULT_JOINT_POS[20]);
        assert_eq!(
            ActionMapping::parse("residual"),
            Some(ActionMapping::Residual)
        );
        assert_eq!(ActionMapping::parse(m.mapping.as_str()), Some(m.mapping));
    }
}
