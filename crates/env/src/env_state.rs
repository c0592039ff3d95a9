//! The state an environment carries from one control step to the next, saved and restored so
//! that a resumed training run continues every episode exactly where it was.
//!
//! What an [`EnvState`] holds, and why each piece is needed for the next step to come out bit for
//! bit as in a run that was never stopped:
//! * `physics`: MuJoCo's `mjSTATE_INTEGRATION` (time, `qpos`, `qvel`, actuator activations,
//!   the solver's warm start, `ctrl`, applied forces, mocap, equality flags, user and plugin
//!   state) — MuJoCo's own definition of everything `mj_step` reads;
//! * `rng`: the env's ChaCha12 stream (start frames, randomization, pushes, observation noise);
//! * `dr_rng`: the stream as it stood before the episode's domain randomization. The randomized
//!   model and [`crate::randomize::DynParams`] (masses, frictions, gains, delay, object scale) are
//!   not stored: the restore draws them again from this stream through the same function the reset
//!   used (`Env::randomize_episode`), which rebuilds the same model by construction;
//! * the episode's bookkeeping: clip frame, start frame, step, the action-delay command ring,
//!   the last applied targets, the last four actions, the proprioceptive rings, the last
//!   [`Snapshot`] (whose object velocities are the next step's finite-difference base), feet air
//!   time, the consecutive-failure counters of each termination rule, the push timer and force,
//!   the episode's reward sums and skateboard counters.
//!
//! A [`VecEnvState`] adds the observation buffers the policy reads next (they carry this step's
//! observation noise, which cannot be drawn again without moving the stream) and the reference
//! actions. Not saved: the task itself (the checkpoint's resolved task config rebuilds it), the
//! start-frame distribution (the trainer sets it from its sampler), recorders and timers.

use crate::env::{Env, CMD_RING};
use crate::snapshot::Snapshot;
use crate::terminations::Termination;
use crate::vec_env::VecEnv;
use crate::EnvError;
use haic_core::contract::HISTORY_RING;
use haic_core::math::Vec3;
use haic_core::robot::{NUM_ACTIONS, NUM_JOINTS};
use haic_sim::mujoco_rs::prelude::MjtState;
use rand_chacha::ChaCha12Rng;
use serde::{Deserialize, Serialize};

/// MuJoCo's state signature for a reproducible continuation.
const PHYSICS: u32 = MjtState::mjSTATE_INTEGRATION as u32;

/// One environment between two control steps (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnvState {
    /// `mj_getState(mjSTATE_INTEGRATION)` of the env's model.
    physics: Vec<f64>,
    rng: ChaCha12Rng,
    dr_rng: ChaCha12Rng,
    frame: usize,
    start_frame: usize,
    steps: usize,
    cmd: [[f64; NUM_JOINTS]; CMD_RING],
    applied: [f64; NUM_JOINTS],
    tau: [f64; NUM_JOINTS],
    actions: [[f64; NUM_ACTIONS]; 4],
    hist_q: [[f64; NUM_JOINTS]; HISTORY_RING],
    hist_w: [Vec3; HISTORY_RING],
    hist_g: [Vec3; HISTORY_RING],
    hist_head: usize,
    snap: Snapshot,
    prev_obj_lin: Vec<Vec3>,
    prev_obj_ang: Vec<Vec3>,
    air_time: [f64; 2],
    first_contact: [bool; 2],
    fail_steps: [usize; 6],
    next_push_step: usize,
    push_left: usize,
    push_force: Vec3,
    ep_terms: Vec<f64>,
    board_run: usize,
    board_best: usize,
    last_terms: Vec<f64>,
    last_termination: Option<Termination>,
}

impl Env {
    /// This env's state between two steps (see the module docs).
    pub fn save_state(&self) -> EnvState {
        EnvState {
            physics: self.data.state(PHYSICS).into_vec(),
            rng: self.rng.clone(),
            dr_rng: self.dr_rng.clone(),
            frame: self.frame,
            start_frame: self.start_frame,
            steps: self.steps,
            cmd: self.cmd,
            applied: self.applied,
            tau: self.tau,
            actions: self.actions,
            hist_q: self.hist_q,
            hist_w: self.hist_w,
            hist_g: self.hist_g,
            hist_head: self.hist_head,
            snap: self.snap.clone(),
            prev_obj_lin: self.prev_obj_lin.clone(),
            prev_obj_ang: self.prev_obj_ang.clone(),
            air_time: self.air_time,
            first_contact: self.first_contact,
            fail_steps: self.fail_steps,
            next_push_step: self.next_push_step,
            push_left: self.push_left,
            push_force: self.push_force,
            ep_terms: self.ep_terms.to_vec(),
            board_run: self.board_run,
            board_best: self.board_best,
            last_terms: self.last_terms.to_vec(),
            last_termination: self.last_termination,
        }
    }

    /// Puts this env (of the same task) into state `s`: the episode's randomized model drawn again
    /// from the saved stream, then MuJoCo's state and the episode's bookkeeping.
    ///
    /// # Errors
    /// [`EnvError::Size`] when `s` belongs to a model of other sizes (another task or scene) or
    /// to another object count.
    pub fn restore_state(&mut self, s: &EnvState) -> Result<(), EnvError> {
        let n_obj = self.spec.objects.len();
        let need = self.data.model().state_size(PHYSICS);
        if s.physics.len() != need {
            return Err(EnvError::Size {
                what: "saved env state: MuJoCo integration state of this task's model",
                expected: need,
                found: s.physics.len(),
            });
        }
        for (what, v) in [
            (
                "saved env state: object velocities [objects, 3]",
                &s.prev_obj_lin,
            ),
            (
                "saved env state: object angular velocities [objects, 3]",
                &s.prev_obj_ang,
            ),
        ] {
            if v.len() != n_obj {
                return Err(EnvError::Size {
                    what,
                    expected: n_obj,
                    found: v.len(),
                });
            }
        }
        if s.snap.obj_pos.len() != n_obj {
            return Err(EnvError::Size {
                what: "saved env state: object positions [objects, 3]",
                expected: n_obj,
                found: s.snap.obj_pos.len(),
            });
        }
        for (what, v) in [
            ("saved env state: episode reward sums [terms]", &s.ep_terms),
            ("saved env state: last reward terms [terms]", &s.last_terms),
        ] {
            if v.len() != self.ep_terms.len() {
                return Err(EnvError::Size {
                    what,
                    expected: self.ep_terms.len(),
                    found: v.len(),
                });
            }
        }
        // The episode's model, gains and delay, from the stream the reset drew them from.
        self.rng = s.dr_rng.clone();
        self.randomize_episode(s.start_frame);
        self.dr_rng = s.dr_rng.clone();
        self.rng = s.rng.clone();
        self.data
            .set_state(&s.physics, PHYSICS)
            .map_err(|e| EnvError::Randomize(format!("restoring MuJoCo's state: {e}")))?;
        self.data.forward();
        self.frame = s.frame;
        self.start_frame = s.start_frame;
        self.steps = s.steps;
        self.cmd = s.cmd;
        self.applied = s.applied;
        self.tau = s.tau;
        self.actions = s.actions;
        self.hist_q = s.hist_q;
        self.hist_w = s.hist_w;
        self.hist_g = s.hist_g;
        self.hist_head = s.hist_head;
        self.snap = s.snap.clone();
        self.prev_obj_lin = s.prev_obj_lin.clone();
        self.prev_obj_ang = s.prev_obj_ang.clone();
        self.air_time = s.air_time;
        self.first_contact = s.first_contact;
        self.fail_steps = s.fail_steps;
        self.next_push_step = s.next_push_step;
        self.push_left = s.push_left;
        self.push_force = s.push_force;
        self.ep_terms.copy_from_slice(&s.ep_terms);
        self.board_run = s.board_run;
        self.board_best = s.board_best;
        self.last_terms.copy_from_slice(&s.last_terms);
        self.last_termination = s.last_termination;
        Ok(())
    }
}

/// Every env of a [`VecEnv`] and the buffers its next step starts from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VecEnvState {
    /// One per env, in env order.
    pub envs: Vec<EnvState>,
    /// `[num_envs, policy_dim]`, the observations the policy reads next.
    policy: Vec<f32>,
    /// `[num_envs, privileged_dim]`.
    privileged: Vec<f32>,
    /// `[num_envs, world_model_dim]`.
    world_model: Vec<f32>,
    /// `[num_envs, 23]`.
    ref_actions: Vec<f32>,
}

impl VecEnvState {
    /// Number of environments saved.
    pub fn num_envs(&self) -> usize {
        self.envs.len()
    }
}

impl VecEnv {
    /// The state of every env and the next step's buffers (call between two steps).
    pub fn save_state(&self) -> VecEnvState {
        VecEnvState {
            envs: self.envs().iter().map(Env::save_state).collect(),
            policy: self.policy.clone(),
            privileged: self.privileged.clone(),
            world_model: self.world_model.clone(),
            ref_actions: self.ref_actions.clone(),
        }
    }

    /// Puts every env into its saved state.
    ///
    /// # Errors
    /// [`EnvError::Size`] when `s` has another number of envs or buffers of other sizes (another
    /// task), or an env's state does not fit ([`Env::restore_state`]).
    pub fn restore_state(&mut self, s: &VecEnvState) -> Result<(), EnvError> {
        let n = self.num_envs();
        if s.envs.len() != n {
            return Err(EnvError::Size {
                what: "saved env state: environments",
                expected: n,
                found: s.envs.len(),
            });
        }
        for (what, have, saved) in [
            (
                "saved env state: policy observations [num_envs, policy_dim]",
                self.policy.len(),
                s.policy.len(),
            ),
            (
                "saved env state: privileged observations [num_envs, privileged_dim]",
                self.privileged.len(),
                s.privileged.len(),
            ),
            (
                "saved env state: world-model targets [num_envs, world_model_dim]",
                self.world_model.len(),
                s.world_model.len(),
            ),
            (
                "saved env state: reference actions [num_envs, 23]",
                self.ref_actions.len(),
                s.ref_actions.len(),
            ),
        ] {
            if have != saved {
                return Err(EnvError::Size {
                    what,
                    expected: have,
                    found: saved,
                });
            }
        }
        for (e, st) in self.envs_mut().iter_mut().zip(&s.envs) {
            e.restore_state(st)?;
        }
        self.policy.copy_from_slice(&s.policy);
        self.privileged.copy_from_slice(&s.privileged);
        self.world_model.copy_from_slice(&s.world_model);
        self.ref_actions.copy_from_slice(&s.ref_actions);
        // Not saved: the episodes' dynamics parameters come back with their models.
        self.refresh_dynamics();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TaskSpec;
    use std::sync::Arc;

    /// Deterministic, varied actions `[n, 23]` for step `t` (large enough to make robots fall,
    /// so episodes end and reset within the test).
    fn actions(t: usize, n: usize) -> Vec<f32> {
        (0..n * NUM_ACTIONS)
            .map(|k| ((k * 7 + t * 13) % 17) as f32 / 8.0 - 1.0)
            .collect()
    }

    fn bits(v: &[f32]) -> Vec<u32> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    /// A vec env stepped 40 steps, saved, and restored into envs built with another seed steps on
    /// exactly like the original: the same observations, rewards, ends and episodes, bit for bit,
    /// over 120 steps that include resets (new randomized models, pushes, observation noise).
    #[test]
    fn a_restored_vec_env_steps_on_bit_for_bit() {
        let spec =
            Arc::new(TaskSpec::builtin("default", &crate::spec::default_data_root()).unwrap());
        assert!(
            spec.cfg.events.randomize && spec.cfg.events.push,
            "the test needs randomization and pushes on"
        );
        let n = 3;
        let mut a = VecEnv::new(spec.clone(), n, 11, 1).unwrap();
        for t in 0..40 {
            a.step(&actions(t, n)).unwrap();
        }
        a.drain_episodes();
        let saved = a.save_state();
        let mut b = VecEnv::new(spec.clone(), n, 999, 2).unwrap();
        assert_ne!(
            bits(&a.policy),
            bits(&b.policy),
            "another seed starts elsewhere"
        );
        b.restore_state(&saved).unwrap();
        assert_eq!(
            b.save_state(),
            saved,
            "restoring then saving gives the saved state back"
        );
        let mut ends = 0;
        for t in 40..160 {
            let act = actions(t, n);
            a.step(&act).unwrap();
            b.step(&act).unwrap();
            assert_eq!(
                bits(&a.policy),
                bits(&b.policy),
                "policy observations at step {t}"
            );
            assert_eq!(
                bits(&a.privileged),
                bits(&b.privileged),
                "privileged observations at step {t}"
            );
            assert_eq!(
                bits(&a.world_model),
                bits(&b.world_model),
                "world-model targets at step {t}"
            );
            assert_eq!(bits(&a.rewards), bits(&b.rewards), "rewards at step {t}");
            assert_eq!(
                (&a.terminated, &a.time_outs),
                (&b.terminated, &b.time_outs),
                "ends at step {t}"
            );
            let (ea, eb) = (a.drain_episodes(), b.drain_episodes());
            ends += ea.len();
            assert_eq!(format!("{ea:?}"), format!("{eb:?}"), "episodes at step {t}");
        }
        assert!(
            ends >= 3,
            "the test should cross resets: {ends} episodes ended"
        );
        // A state of another size is refused, naming what does not fit.
        let mut c = VecEnv::new(spec, n + 1, 1, 1).unwrap();
        let e = c.restore_state(&saved).unwrap_err().to_string();
        assert!(
            e.contains("environments") && e.contains('4') && e.contains('3'),
            "{e}"
        );
    }
}
