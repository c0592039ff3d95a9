//! A teacher's deterministic policy ([`TeacherPolicy`]): normalizer + actor (the Gaussian's
//! mean, through the privileged encoder when it has one), plus the reference action (and the
//! feedforward) for a residual teacher; actions `[n, 23]`.

use haic_env::VecEnv;
use haic_nn::RunningNorm;

use crate::checkpoint::LoadedCheckpoint;
use crate::modules::{ActorTape, TeacherActor};
use crate::rows::concat_rows;
use crate::LearnError;

/// A teacher's deterministic policy: normalizer + actor (mean action; with the privileged
/// encoder when it has one), plus the reference action for a residual teacher.
#[derive(Clone, Debug)]
pub struct TeacherPolicy {
    /// Actor `[policy + privileged] → 23` (or `[policy] → 23` for a deployable actor).
    pub actor: TeacherActor,
    /// Input normalizer.
    pub norm: RunningNorm,
    /// Whether inputs are normalized.
    pub normalize: bool,
    /// The action is `reference action + actor output` ([`PolicyContract::residual_actions`]).
    pub residual: bool,
    /// The feedforward terms the residual base also carries (gravity compensation, grip:
    /// [`PolicyContract::feedforward`], `haic_env::feedforward`).
    pub feedforward: haic_env::Feedforward,
    tape: ActorTape,
    buf: Vec<f32>,
}

impl TeacherPolicy {
    /// The policy of a checkpoint.
    ///
    /// # Errors
    /// Missing tensors; networks that differ from the sizes its contract records
    /// ([`LoadedCheckpoint::check_networks`]).
    pub fn from_checkpoint(lc: &LoadedCheckpoint, threads: usize) -> Result<Self, LearnError> {
        let ac = crate::modules::ActorCritic::from_checkpoint(&lc.ckpt, "ac")?;
        lc.check_networks(&ac)?;
        let mut p = Self::from_actor_critic(&ac, lc.meta.contract.residual_actions, threads);
        p.feedforward = lc.meta.contract.feedforward();
        Ok(p)
    }

    /// The deterministic policy of a live learner (a copy of its actor and normalizer).
    pub fn from_actor_critic(
        ac: &crate::modules::ActorCritic,
        residual: bool,
        threads: usize,
    ) -> Self {
        TeacherPolicy {
            actor: ac.actor.clone(),
            norm: ac.actor_norm.clone(),
            normalize: ac.normalize,
            residual,
            feedforward: haic_env::Feedforward::NONE,
            tape: ActorTape::new(threads),
            buf: Vec::new(),
        }
    }

    /// The actions `out` `[n, 23]` the envs of `venv` receive: the mean, plus each env's
    /// reference action when residual.
    pub fn act_env(&mut self, venv: &VecEnv, out: &mut [f32]) {
        let (p, q, _) = venv.dims();
        self.act(&venv.policy, p, &venv.privileged, q, out);
        if self.residual {
            for (o, r) in out.iter_mut().zip(&venv.ref_actions) {
                *o += r;
            }
            venv.add_feedforward(self.feedforward, out);
        }
    }

    /// The normalized actor input of `n` rows of `policy` `[n, P]` and `privileged` `[n, Q]`
    /// observations into `self.buf`.
    fn input(&mut self, policy: &[f32], p: usize, privileged: &[f32], q: usize, n: usize) {
        if self.actor.in_dim() == p {
            // A deployable actor reads the policy group alone.
            self.buf.clear();
            self.buf.extend_from_slice(&policy[..n * p]);
        } else {
            self.buf.resize(n * (p + q), 0.0);
            concat_rows(&policy[..n * p], p, &privileged[..n * q], q, &mut self.buf);
        }
        if self.normalize {
            self.norm.normalize(&mut self.buf);
        }
    }

    /// Mean actions `out` `[n, 23]` for `policy` `[n, P]` and `privileged` `[n, Q]` observations.
    pub fn act(&mut self, policy: &[f32], p: usize, privileged: &[f32], q: usize, out: &mut [f32]) {
        let n = out.len() / self.actor.out_dim();
        self.input(policy, p, privileged, q, n);
        out.copy_from_slice(self.actor.forward(&mut self.tape, &self.buf, n));
    }

    /// `priv_feature` `[n, latent]` (the privileged encoder's output on the normalized input,
    /// what the student's privilege adapter regresses) for `n` rows of `policy` `[n, P]` and
    /// `privileged` `[n, Q]` observations; `None` for an actor without an encoder.
    pub fn priv_feature(
        &mut self,
        policy: &[f32],
        p: usize,
        privileged: &[f32],
        q: usize,
        n: usize,
    ) -> Option<&[f32]> {
        self.actor.encoder.as_ref()?;
        self.input(policy, p, privileged, q, n);
        self.actor.priv_feature(&mut self.tape, &self.buf, n)
    }
}
