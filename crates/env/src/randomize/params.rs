//! What one draw sampled ([`DynParams`]): the parameters the env applies itself and the
//! privileged ones.

use haic_core::robot::NUM_JOINTS;

use super::DrTargets;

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
