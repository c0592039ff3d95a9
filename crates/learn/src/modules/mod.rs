//! Network modules built from `haic-nn` MLPs, one per file (as rsl_rl's `modules/`).
//!
//! * [`actor_critic`] — the teacher's actor-critic: actor, `log σ`, critic, normalizers.
//! * [`teacher_actor`] — the teacher's actor: the action MLP, optionally behind the authors'
//!   privileged encoder (`encoder_priv` → `priv_feature`).
//! * [`student_actor`] — the student's actor (`actor_adapt`): `policy ++ latent` → action mean,
//!   no residual, with its own Gaussian head.

pub mod actor_critic;
pub mod student_actor;
pub mod teacher_actor;

pub use actor_critic::{ActorCritic, ActorCriticConfig};
pub use student_actor::StudentActor;
pub use teacher_actor::{ActorTape, EncoderConfig, PrivEncoder, TeacherActor, TeacherActorConfig};
