//! `haic-deploy`: the real-time runtime between a policy and a Unitree G1 (29 DoF), pure Rust,
//! without MuJoCo. The DDS link (`dds`, on the pure-Rust `rustdds`) is behind the cargo feature
//! `dds`, on by default; `--no-default-features` builds without it.
//!
//! Facts come from the project note `shared/notes/unitree-g1-lowlevel.md` (unitree_sdk2,
//! unitree_sdk2_python, unitree_rl_gym, unitree_rl_lab, unitree_mujoco); each module names its
//! sections.
//!
//! * [`hg`] — `unitree_hg::msg::dds_::LowCmd_` / `LowState_` / `MotorCmd_` / `MotorState_` /
//!   `IMUState_` with CDR (XCDR1 LE) encoding and the SDK CRC32 ([`cdr`], [`crc`]).
//! * [`remote`] — the 40-byte `wireless_remote`: buttons, sticks, edge detection.
//! * [`fsm`] — ZeroTorque → MoveToDefault → Hold → RunPolicy → Damping, with the safety rules.
//! * [`limits`] — G1 joint position limits.
//! * [`transport`] — the [`Transport`] (controller side) and [`RobotTransport`] (robot side)
//!   traits over `rt/lowcmd` / `rt/lowstate`, and an in-memory loopback pair.
//! * `dds` (feature `dds`) — both transports over real DDS (rustdds), wire-compatible with
//!   unitree_sdk2's CycloneDDS.
//! * [`runner`] — [`run_deploy`]: the paced control loop with a policy callback and a stop flag.
//! * [`clock`], [`controller`] — the injected clock and the loop that ties it all together.
//! * [`artifact`] — the deployable policy file (`policy.haic`): actor, normalizer, observation
//!   contract, per-frame reference table.
//! * [`policy_contract`] — the artifact's contract ([`PolicyContract`]: observation, history,
//!   joints, actions, network, normalizer, reference), also written as `policy.json`.
//! * [`runtime`] — [`PolicyRuntime`]: raw robot state → `policy` observation → actor → joint
//!   targets, allocation-free per tick.
//! * [`student`] — a student's world model on the robot (object adapter → projection → privilege
//!   adapter → the latent its actor reads).
//! * [`onnx`] — the same policy as a standard ONNX model plus `policy.json`;
//!   [`onnx_metadata`] — its contract as the model's `metadata_props` (mjlab-style flat keys).
//!
//! Motor slots `0..29` of every message are the joints in the canonical order
//! [`haic_core::robot::JOINT_NAMES`]. The tick path ([`Fsm::tick`], [`Controller::step`] over the
//! loopback) allocates nothing.

pub mod artifact;
pub mod cdr;
pub mod clock;
pub mod controller;
pub mod crc;
#[cfg(feature = "dds")]
pub mod dds;
pub mod error;
pub mod fsm;
pub mod hg;
pub mod limits;
pub mod onnx;
pub mod onnx_metadata;
pub mod policy_contract;
pub mod remote;
pub mod runner;
pub mod runtime;
pub mod student;
pub mod transport;

pub use artifact::{ArtifactError, PolicyArtifact};
pub use clock::{Clock, ManualClock, MonotonicClock, Pacer};
pub use controller::Controller;
pub use error::DeployError;
pub use fsm::{DampReason, Fsm, FsmConfig, Input, Interpolation, Mode, Refusal};
pub use hg::{ImuState, LowCmd, LowState, MotorCmd, MotorState, NUM_MOTORS};
pub use policy_contract::PolicyContract;
pub use remote::{ButtonEdges, Buttons, EdgeDetector, RemoteState};
#[cfg(feature = "dds")]
pub use runner::run_deploy_dds;
pub use runner::{run_deploy, DeployStats, RunConfig, StopReport, TickInfo};
pub use runtime::{PolicyRuntime, RobotState};
pub use transport::{
    loopback, Delivery, LoopbackRobot, LoopbackTransport, RobotTransport, Transport,
};

#[cfg(feature = "dds")]
pub use dds::{DdsConfig, DdsEndpoint, DdsTransport, NetworkSelect, RobotSideTransport};
