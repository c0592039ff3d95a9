//! The bridge's loop: each bridge step (2 ms by default: 8 physics steps of 0.25 ms, see
//! [`crate::sim_bridge`]) take the newest `rt/lowcmd`, step, publish `rt/lowstate`; paced to the
//! wall clock (or free-running), bounded by a stop flag and an optional step count.
//!
//! The state is published after every bridge step (500 Hz by default, as the real G1 with its
//! 1 ms tick; `publish_every_steps` thins it). unitree_mujoco's bridge publishes at up to 1 kHz
//! (note §3.4); the deploy FSM's stale-state limit (100 ms) is far above 2 ms.
//!
//! A MuJoCo instability ends the loop with [`haic_sim::SimError::Unstable`]; the monitor's
//! counters (`sim_unstable` among them) are updated before the error is returned, so a caller
//! can still print the summary.
//!
//! Defaults keep a simulator off the real robot: DDS domain 1 (unitree_mujoco's default) on the
//! loopback interface only (unitree_mujoco's `interface: "lo"`, note §1.2).

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

use haic_deploy::dds::{DdsConfig, RobotSideTransport};
use haic_deploy::{Clock, LowCmd, MonotonicClock, Pacer, RobotTransport};

use crate::sim_bridge::{BridgeStats, SimBridge, SimConfig};
use crate::BridgeError;

/// Everything [`run_bridge`] needs.
#[derive(Debug, Clone, PartialEq)]
pub struct BridgeConfig {
    /// The simulated robot and scene.
    pub sim: SimConfig,
    /// DDS participant (default: domain 1, loopback only).
    pub dds: DdsConfig,
    /// Pace physics to the wall clock (default true); false runs steps back to back.
    pub realtime: bool,
    /// Stop after this many bridge steps (default `None`: run until the stop flag).
    pub max_steps: Option<u64>,
    /// Publish the state every this many bridge steps (default 1 = 500 Hz); ≥ 1.
    pub publish_every_steps: u32,
}

impl Default for BridgeConfig {
    fn default() -> Self {
        Self {
            sim: SimConfig::default(),
            dds: DdsConfig::loopback(1),
            realtime: true,
            max_steps: None,
            publish_every_steps: 1,
        }
    }
}

/// Live counters of a running bridge, readable from another thread.
#[derive(Debug, Default)]
pub struct BridgeMonitor {
    /// Bridge steps taken.
    pub steps: AtomicU64,
    /// MuJoCo instabilities (the bridge stops at the first).
    pub sim_unstable: AtomicU64,
    /// Commands accepted.
    pub cmds_accepted: AtomicU64,
    /// Commands dropped (bad CRC or unsupported `mode_pr`).
    pub cmds_rejected: AtomicU64,
    /// States published.
    pub states_published: AtomicU64,
    /// Simulated time, µs.
    pub sim_time_us: AtomicU64,
}

impl BridgeMonitor {
    fn update(&self, s: &BridgeStats, time_s: f64) {
        self.steps.store(s.steps, Ordering::Relaxed);
        self.sim_unstable.store(s.sim_unstable, Ordering::Relaxed);
        self.cmds_accepted.store(s.cmds_accepted, Ordering::Relaxed);
        self.cmds_rejected
            .store(s.cmds_bad_crc + s.cmds_bad_mode_pr, Ordering::Relaxed);
        self.states_published
            .store(s.states_published, Ordering::Relaxed);
        self.sim_time_us
            .store((time_s * 1e6) as u64, Ordering::Relaxed);
    }
}

/// Runs the bridge over DDS ([`RobotSideTransport`]) on the wall clock until `stop` is set (or
/// `cfg.max_steps`). Returns the final counters.
pub fn run_bridge(cfg: BridgeConfig, stop: &AtomicBool) -> Result<BridgeStats, BridgeError> {
    run_bridge_monitored(cfg, stop, &BridgeMonitor::default())
}

/// [`run_bridge`] with live counters in `monitor`.
pub fn run_bridge_monitored(
    cfg: BridgeConfig,
    stop: &AtomicBool,
    monitor: &BridgeMonitor,
) -> Result<BridgeStats, BridgeError> {
    let mut bridge = SimBridge::new(&cfg.sim)?;
    let mut link = RobotSideTransport::robot(&cfg.dds)?;
    run_bridge_on(
        &mut bridge,
        &mut link,
        &MonotonicClock::new(),
        &cfg,
        stop,
        monitor,
    )
}

/// The loop itself, on any robot-side link and clock (tests: the loopback and a manual clock
/// with `realtime = false`). Uses `cfg`'s pacing, step bound and publish thinning; `cfg.sim` and
/// `cfg.dds` are not read (the bridge and the link are already built).
pub fn run_bridge_on<L: RobotTransport, C: Clock>(
    bridge: &mut SimBridge,
    link: &mut L,
    clock: &C,
    cfg: &BridgeConfig,
    stop: &AtomicBool,
    monitor: &BridgeMonitor,
) -> Result<BridgeStats, BridgeError> {
    if cfg.publish_every_steps == 0 {
        return Err(BridgeError::Config {
            field: "publish_every_steps",
            reason: "must be ≥ 1".into(),
        });
    }
    let mut pacer = Pacer::new(Duration::from_secs_f64(bridge.period_s()));
    let mut cmd = LowCmd::default();
    // The robot announces itself before the first step.
    link.publish_state(bridge.state())?;
    bridge.stats_mut().states_published += 1;
    let mut n: u64 = 0;
    while !stop.load(Ordering::Relaxed) && cfg.max_steps.is_none_or(|m| n < m) {
        if cfg.realtime {
            pacer.wait(clock);
        }
        if link.poll_cmd(&mut cmd)? {
            bridge.accept_cmd(&cmd);
        }
        if let Err(e) = bridge.step() {
            monitor.update(&bridge.stats(), bridge.time_s());
            return Err(e);
        }
        n += 1;
        if n.is_multiple_of(cfg.publish_every_steps as u64) {
            link.publish_state(bridge.state())?;
            bridge.stats_mut().states_published += 1;
        }
        bridge.stats_mut().overruns = pacer.overruns();
        monitor.update(&bridge.stats(), bridge.time_s());
    }
    Ok(bridge.stats())
}
