//! The sim↔robot contract: what the training env (haic-env) and the robot-side runtime
//! (haic-deploy) must agree on, defined once here so that the deploy runtime cannot drift from the
//! env.
//!
//! * the rates and dimensions below ([`CONTROL_HZ`], [`HISTORY_RING`], [`POINTS_PER_OBJECT`],
//!   [`OBJECT_STATE_DIM`], [`PROJECTED_DIM`]);
//! * [`action`] — how a 23-D action becomes 29 joint targets ([`ActionMapping`]);
//! * [`terms`] — the names and sizes of the `policy` observation's terms, in order;
//! * [`reference`] — the clip objects as the reference observation sees them, the contact mask
//!   and the one writer of the reference terms of a frame (the env's `write_obs` and the
//!   artifact's reference table both call it);
//! * [`task`] — what an artifact is built from besides the clip and the networks
//!   ([`TaskDescription`]).

pub mod action;
pub mod reference;
pub mod task;
pub mod terms;

pub use action::ActionMapping;
pub use reference::{
    contact_mask, write_reference_frame, ReferenceLayout, ReferenceObject, ReferenceSink,
};
pub use task::TaskDescription;
pub use terms::{proprio_terms, reference_terms, ObsTerm, PROPRIO_TERMS};

/// Control (policy) rate of every task, Hz: the clips must be at this frame rate, and every
/// artifact states it.
pub const CONTROL_HZ: f64 = 50.0;
/// Length of the proprioceptive history rings (env and runtime): a history step `h` reads
/// `min(h, HISTORY_RING − 1)` steps back.
pub const HISTORY_RING: usize = 16;
/// Points per canonical point cloud.
pub const POINTS_PER_OBJECT: usize = 128;
/// Numbers per object state (the world-model target): pos 3, rot 6, lin vel 3, ang vel 3, lin acc
/// 3, ang acc 3, in the robot root frame.
pub const OBJECT_STATE_DIM: usize = 21;
/// Floats per projected object cloud: [`POINTS_PER_OBJECT`] points × xyz.
pub const PROJECTED_DIM: usize = 3 * POINTS_PER_OBJECT;
