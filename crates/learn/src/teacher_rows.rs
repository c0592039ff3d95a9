//! The raw (unnormalized) input rows that a teacher's actor and the critic read from a
//! [`VecEnv`], assembled in one place for the teacher runner, stage 1 and stage 2.
//!
//! * the teacher's actor: `policy ++ privileged` `[num_envs, P + Q]`;
//! * the critic: `policy ++ privileged ++ dynamics` `[num_envs, P + Q + K]`, where `dynamics` is
//!   the critic-only group of `[observation] dynamics_to_actor = false` (K = 0 by default, and the
//!   critic then reads the teacher's rows; `crates/env/src/obs.rs`).
//!
//! The buffers are owned here and reused, so a rollout step allocates nothing.

use haic_env::VecEnv;

use crate::rows::concat_rows;

/// Reused buffers of the teacher's and the critic's raw rows of one [`VecEnv`].
#[derive(Debug, Clone, Default)]
pub struct TeacherRows {
    /// `policy ++ privileged` `[num_envs, P + Q]`.
    teacher: Vec<f32>,
    /// `policy ++ privileged ++ dynamics` `[num_envs, P + Q + K]` when K > 0; empty otherwise.
    critic: Vec<f32>,
}

impl TeacherRows {
    /// Fills both from the envs' current observations (resizing on the first call or a change of
    /// the number of envs).
    pub fn fill(&mut self, venv: &VecEnv) {
        let (p, q, _) = venv.dims();
        let k = venv.spec().layout.dynamics.dim();
        let n = venv.num_envs();
        self.teacher.resize(n * (p + q), 0.0);
        concat_rows(&venv.policy, p, &venv.privileged, q, &mut self.teacher);
        if k > 0 {
            self.critic.resize(n * (p + q + k), 0.0);
            concat_rows(&self.teacher, p + q, &venv.dynamics, k, &mut self.critic);
        } else {
            self.critic.clear();
        }
    }

    /// The teacher actor's rows `[num_envs, P + Q]` of the last [`TeacherRows::fill`].
    pub fn teacher(&self) -> &[f32] {
        &self.teacher
    }

    /// The critic's rows `[num_envs, P + Q + K]` of the last [`TeacherRows::fill`] (the teacher's
    /// rows when K = 0).
    pub fn critic(&self) -> &[f32] {
        if self.critic.is_empty() {
            &self.teacher
        } else {
            &self.critic
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use haic_env::TaskSpec;
    use std::sync::Arc;

    /// With the dynamics in `privileged` (the default) the critic reads the teacher's rows; with
    /// the critic-only group, the teacher's rows lose the dynamics and the critic's rows are, bit
    /// for bit, the default layout's (the group is the default `privileged` group's tail).
    #[test]
    fn the_critic_rows_append_the_dynamics_group_and_match_the_default_layout() {
        let root = haic_env::spec::default_data_root();
        let on = Arc::new(TaskSpec::builtin("default", &root).unwrap());
        let mut cfg = on.cfg.clone();
        cfg.observation.dynamics_to_actor = false;
        let off = Arc::new(TaskSpec::new(&on.name, cfg, (*on.clip).clone()).unwrap());
        let n = 3;
        let (a, b) = (
            VecEnv::new(on.clone(), n, 5, 1).unwrap(),
            VecEnv::new(off.clone(), n, 5, 1).unwrap(),
        );
        let (p, q, _) = a.dims();
        let (ra, rb) = {
            let (mut ra, mut rb) = (TeacherRows::default(), TeacherRows::default());
            ra.fill(&a);
            rb.fill(&b);
            (ra, rb)
        };
        // Default layout: one set of rows, policy ++ privileged per env.
        assert_eq!(ra.teacher().len(), n * (p + q));
        assert_eq!(ra.critic(), ra.teacher());
        for i in 0..n {
            let row = &ra.teacher()[i * (p + q)..(i + 1) * (p + q)];
            assert_eq!(&row[..p], &a.policy[i * p..(i + 1) * p]);
            assert_eq!(&row[p..], &a.privileged[i * q..(i + 1) * q]);
        }
        // Critic-only dynamics: the teacher's rows are K narrower, the critic's the default's.
        let k = off.layout.dynamics.dim();
        assert!(k > 0);
        assert_eq!(rb.teacher().len(), n * (p + q - k));
        assert_eq!(rb.critic(), ra.teacher());
        // Refilling after a step reuses the buffers and follows the envs.
        let mut b = b;
        b.step(&vec![0.1; n * haic_core::robot::NUM_ACTIONS])
            .unwrap();
        let mut rb = rb;
        rb.fill(&b);
        assert_eq!(&rb.critic()[..p], &b.policy[..p]);
        assert_eq!(&rb.critic()[p + q - k..p + q], &b.dynamics[..k]);
    }
}
