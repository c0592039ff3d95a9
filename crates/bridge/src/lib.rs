//! `haic-bridge`: the sim bridge — our MuJoCo G1 scene run in real time behind the same DDS
//! topics as a real Unitree G1 (`rt/lowcmd` in, `rt/lowstate` out; note
//! `shared/notes/unitree-g1-lowlevel.md` §1, §2, §3.4), so that `haic-deploy`'s controller can be
//! tested end to end against a simulated robot before it meets the real one. It plays the role of
//! unitree_mujoco's `G1Bridge`.
//!
//! * [`sim_bridge`] — [`SimBridge`]: the scene (`haic_sim`) at its own 4 kHz physics, the Unitree
//!   motor law per physics step (and the kd it is stable for, [`kd_bound`]), MuJoCo's instability
//!   warnings as an error, the LowState with the pelvis IMU, the virtual gantry.
//! * [`run`] — [`run_bridge`]: the wall-clock-paced loop over DDS (or any
//!   [`haic_deploy::RobotTransport`] via [`run_bridge_on`]), with a stop flag and a step bound.
//!
//! ```no_run
//! use std::sync::atomic::AtomicBool;
//! use haic_bridge::{run_bridge, BridgeConfig, SimConfig};
//! let stop = AtomicBool::new(false); // set from a Ctrl-C handler
//! let cfg = BridgeConfig { sim: SimConfig { task: Some("box_1".into()), ..Default::default() }, ..Default::default() };
//! let stats = run_bridge(cfg, &stop).unwrap();
//! println!("{} steps, {} commands", stats.steps, stats.cmds_accepted);
//! ```

pub mod error;
pub mod run;
pub mod sim_bridge;

pub use error::BridgeError;
pub use run::{run_bridge, run_bridge_monitored, run_bridge_on, BridgeConfig, BridgeMonitor};
pub use sim_bridge::{
    kd_bound, BridgeStats, GantryConfig, SimBridge, SimConfig, BRIDGE_PHYSICS_DT_S,
    BRIDGE_SUBSTEPS, MODE_MACHINE_G1_29DOF,
};
