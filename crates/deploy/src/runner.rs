//! The deploy loop: [`run_deploy`] paces a [`Controller`] at the control rate, calls the policy at
//! the policy rate while the FSM is in RunPolicy, takes operator inputs from a callback, and stops
//! on a flag.
//!
//! Rates (note §3.5, §7.4): the deploys run the policy at 50 Hz and republish the latest command at
//! 500 Hz (cpp_g1) or 1 kHz (rl_lab); the defaults here are 500 Hz / every 10th tick = 50 Hz.
//! On a stop request the loop publishes one more tick in Damping (kp = 0, kd = damping_kd, as
//! deploy_real.py's `create_damping_cmd`) so the robot is left damped, not holding the last target.
//!
//! The clock is injected through the controller; with `realtime = false` the loop does not sleep,
//! so a test can drive a [`crate::ManualClock`] from the input callback.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use haic_core::robot::NUM_JOINTS;

use crate::clock::{Clock, Pacer};
use crate::controller::Controller;
use crate::fsm::{DampReason, Input, Mode};
use crate::hg::LowState;
use crate::transport::Transport;
use crate::DeployError;

/// Loop settings.
#[derive(Debug, Clone, PartialEq)]
pub struct RunConfig {
    /// Control (publish) period (default 2 ms = 500 Hz).
    pub control_period: Duration,
    /// The policy is called every this many control ticks in RunPolicy (default 10 → 50 Hz); ≥ 1.
    pub policy_decimation: u32,
    /// Stop after this many ticks (default `None`: run until the stop flag).
    pub max_ticks: Option<u64>,
    /// Sleep to keep the control period on the clock (default true). False: run ticks back to back.
    pub realtime: bool,
}

impl Default for RunConfig {
    fn default() -> Self {
        Self { control_period: Duration::from_millis(2), policy_decimation: 10, max_ticks: None, realtime: true }
    }
}

impl RunConfig {
    /// Checks ranges; the error names the field.
    pub fn validate(&self) -> Result<(), DeployError> {
        if self.control_period.is_zero() {
            return Err(DeployError::Config { field: "control_period", reason: "must be > 0".into() });
        }
        if self.policy_decimation == 0 {
            return Err(DeployError::Config { field: "policy_decimation", reason: "must be ≥ 1".into() });
        }
        Ok(())
    }
}

/// What the input callback sees before each tick.
#[derive(Debug, Clone, Copy)]
pub struct TickInfo<'a> {
    /// Ticks run so far.
    pub tick: u64,
    /// Clock time now.
    pub now: Duration,
    /// FSM mode after the previous tick.
    pub mode: Mode,
    /// The newest state received (all zero before the first).
    pub state: &'a LowState,
}

/// Counters returned by [`run_deploy`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DeployStats {
    /// Control ticks run (commands published), the final damping tick included.
    pub ticks: u64,
    /// Policy calls that returned new targets.
    pub policy_outputs: u64,
    /// Times the pacer restarted its schedule after falling behind.
    pub overruns: u64,
    /// Polls that failed (see [`Controller::poll_errors`]).
    pub poll_errors: u64,
    /// Ticks spent in each mode, indexed by `Mode as usize`
    /// (ZeroTorque, MoveToDefault, Hold, RunPolicy, Damping).
    pub ticks_in_mode: [u64; 5],
    /// The mode at the end.
    pub final_mode: Option<Mode>,
    /// Why the FSM was damping at the end, if it was.
    pub damp_reason: Option<DampReason>,
}

/// Runs `ctl` until `stop` is set or `cfg.max_ticks` ticks have run.
///
/// * `policy(state, targets)`: called every `policy_decimation` ticks while the FSM is in
///   RunPolicy (and on the first tick after it enters RunPolicy) with the newest state; writes
///   joint targets, rad, `[29]` canonical order, and returns `true` when they are new. A `false`
///   keeps the previous targets.
/// * `input(info)`: called before every tick; an operator input (keyboard, script) or `None`.
///   Remote-controller buttons arrive inside the state and need no callback.
///
/// On stop the FSM is put into Damping and one last command is published. The per-tick path
/// allocates nothing beyond what the transport does.
pub fn run_deploy<T, C, P, I>(
    ctl: &mut Controller<T, C>,
    cfg: &RunConfig,
    mut policy: P,
    mut input: I,
    stop: &AtomicBool,
) -> Result<DeployStats, DeployError>
where
    T: Transport,
    C: Clock,
    P: FnMut(&LowState, &mut [f32; NUM_JOINTS]) -> bool,
    I: FnMut(&TickInfo<'_>) -> Option<Input>,
{
    cfg.validate()?;
    let mut pacer = Pacer::new(cfg.control_period);
    let mut stats = DeployStats::default();
    let mut targets = [0f32; NUM_JOINTS];
    let mut since_policy = 0u32;
    let mut prev_mode = ctl.fsm.mode();
    while !stop.load(Ordering::Relaxed) && cfg.max_ticks.is_none_or(|m| stats.ticks < m) {
        if cfg.realtime {
            pacer.wait(&ctl.clock);
        }
        let mode = ctl.fsm.mode();
        let info = TickInfo {
            tick: stats.ticks,
            now: ctl.clock.now(),
            mode,
            state: ctl.last_state(),
        };
        let inp = input(&info);
        if mode == Mode::RunPolicy && prev_mode != Mode::RunPolicy {
            since_policy = cfg.policy_decimation; // call at once on entry
        }
        let mut fresh_policy = false;
        if mode == Mode::RunPolicy {
            if since_policy >= cfg.policy_decimation {
                since_policy = 0;
                fresh_policy = policy(ctl.last_state(), &mut targets);
                stats.policy_outputs += fresh_policy as u64;
            }
            since_policy += 1;
        }
        prev_mode = mode;
        let m = ctl.step(inp, fresh_policy.then_some(&targets[..]))?;
        stats.ticks += 1;
        stats.ticks_in_mode[m as usize] += 1;
    }
    if stop.load(Ordering::Relaxed) {
        ctl.fsm.damp(DampReason::Requested);
        let m = ctl.step(None, None)?;
        stats.ticks += 1;
        stats.ticks_in_mode[m as usize] += 1;
    }
    stats.overruns = pacer.overruns();
    stats.poll_errors = ctl.poll_errors();
    stats.final_mode = Some(ctl.fsm.mode());
    stats.damp_reason = ctl.fsm.damp_reason();
    Ok(stats)
}

/// [`run_deploy`] over DDS on the wall clock: joins `dds`'s domain as the controller
/// (`rt/lowcmd` writer, `rt/lowstate` reader), builds the FSM from `fsm`, and runs until `stop`.
/// Returns the counters; the link is closed on return.
#[cfg(feature = "dds")]
pub fn run_deploy_dds<P, I>(
    dds: &crate::dds::DdsConfig,
    fsm: crate::fsm::FsmConfig,
    cfg: &RunConfig,
    policy: P,
    input: I,
    stop: &AtomicBool,
) -> Result<DeployStats, DeployError>
where
    P: FnMut(&LowState, &mut [f32; NUM_JOINTS]) -> bool,
    I: FnMut(&TickInfo<'_>) -> Option<Input>,
{
    let transport = crate::dds::DdsTransport::controller(dds)?;
    let mut ctl = Controller::new(crate::fsm::Fsm::new(fsm)?, transport, crate::clock::MonotonicClock::new());
    run_deploy(&mut ctl, cfg, policy, input, stop)
}
