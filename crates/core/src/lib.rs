//! `haic-core`: what every other crate agrees on.
//!
//! * [`robot`] — the Unitree G1 29-DoF description: the one canonical joint order, body names,
//!   kinematic tree, inertias, limits, actuator groups and the paper's PD gains.
//! * [`error`] — the crate's one error type.
//!
//! Nothing here links MuJoCo or a neural-network library.

pub mod error;
pub mod robot;

pub use error::CoreError;
