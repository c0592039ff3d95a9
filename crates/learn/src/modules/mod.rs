//! Network modules built from `haic-nn` MLPs, one per file (as rsl_rl's `modules/`).
//!
//! * [`teacher_actor`] — the teacher's actor: the action MLP, optionally behind the authors'
//!   privileged encoder (`encoder_priv` → `priv_feature`).

pub mod teacher_actor;

pub use teacher_actor::{ActorTape, EncoderConfig, PrivEncoder, TeacherActor};
