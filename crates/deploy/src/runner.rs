//! The deploy loop: [`run_deploy`] paces a [`Controller`] at the control rate, calls the policy at
//! the policy rate while the FSM is in RunPolicy, takes operator inputs from a callback, and stops
//! on a flag.
//!
//! Rates (note §3.5, §7.4): the deploys run the policy at 50 Hz and republish the latest command at
//! 500 Hz (cpp_g1) or 1 kHz (rl_lab); the defaults here are 500 Hz / every 10th tick = 50 Hz.
//!
//! **Stop.** On a stop request the FSM goes to Damping (kp = 0, kd = damping_kd, as
//! deploy_real.py's `create_damping_cmd`) and the loop keeps publishing that command at the control
//! rate, so that the last command the robot sees is Damping, not the last target with gains on:
//! for at least [`RunConfig::stop_damping_min`], then until the transport reports the commands
//! delivered ([`crate::transport::Delivery::confirmed`]: every matched reader acknowledged them),
//! and at most [`RunConfig::stop_damping_max`] in all. Where every reader acknowledges, the loop
//! pauses after each write past the minimum (one control period, doubling) so that an
//! acknowledgement can catch up with the newest write; against best-effort readers it does not
//! pause. A best-effort reader (what the Unitree SDKs
//! create) never acknowledges, so against one the loop runs the whole maximum: 500 ms = 250
//! Damping commands by default, any one of which leaves the robot damped. The counts are in
//! [`DeployStats::stop`]. One command and an exit ≈ 20 ms later reached a CycloneDDS subscriber in
//! 7 of 18 quits (issue 14), hence the repetition. A run that never published (no valid state
//! arrived) ends at once: there is nothing to override.
//!
//! The clock is injected through the controller; with `realtime = false` the loop does not sleep,
//! so a test can drive a [`crate::ManualClock`] from the input callback.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use haic_core::robot::NUM_JOINTS;

use crate::clock::{Clock, Pacer};
use crate::controller::Controller;
use crate::fsm::{DampReason, Input, Mode, Refusal};
use crate::hg::LowState;
use crate::transport::{Delivery, Transport};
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
    /// After a stop request, publish Damping for at least this long (default 100 ms), counted in
    /// control periods (so also without `realtime`).
    pub stop_damping_min: Duration,
    /// ... and at most this long while delivery is not confirmed (default 500 ms); ≥ the minimum.
    pub stop_damping_max: Duration,
}

impl Default for RunConfig {
    fn default() -> Self {
        Self {
            control_period: Duration::from_millis(2),
            policy_decimation: 10,
            max_ticks: None,
            realtime: true,
            stop_damping_min: Duration::from_millis(100),
            stop_damping_max: Duration::from_millis(500),
        }
    }
}

impl RunConfig {
    /// Checks ranges; the error names the field.
    pub fn validate(&self) -> Result<(), DeployError> {
        if self.control_period.is_zero() {
            return Err(DeployError::Config {
                field: "control_period",
                reason: "must be > 0".into(),
            });
        }
        if self.policy_decimation == 0 {
            return Err(DeployError::Config {
                field: "policy_decimation",
                reason: "must be ≥ 1".into(),
            });
        }
        if self.stop_damping_max < self.stop_damping_min {
            return Err(DeployError::Config {
                field: "stop_damping_max",
                reason: format!(
                    "{:?} is below stop_damping_min {:?}",
                    self.stop_damping_max, self.stop_damping_min
                ),
            });
        }
        Ok(())
    }

    /// Control ticks of the stop sequence: (minimum, maximum), each at least 1.
    pub fn stop_ticks(&self) -> (u64, u64) {
        let ticks =
            |d: Duration| (d.as_nanos().div_ceil(self.control_period.as_nanos()) as u64).max(1);
        let min = ticks(self.stop_damping_min);
        (min, ticks(self.stop_damping_max).max(min))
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
    /// An input the FSM refused on the previous tick, with the reason (for telling the operator).
    pub refused: Option<(Input, Refusal)>,
    /// Whether a valid state has arrived (before it, nothing is published).
    pub have_state: bool,
}

/// How a stop ended ([`DeployStats::stop`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StopReport {
    /// Damping commands published after the stop request.
    pub damping_cmds: u64,
    /// Control ticks the stop sequence ran.
    pub ticks: u64,
    /// Clock time from the stop request to the last Damping command.
    pub elapsed: Duration,
    /// The delivery state when the sequence ended.
    pub delivery: Delivery,
    /// Ended because delivery was confirmed (`false`: it ran to `stop_damping_max`, or nothing
    /// had ever been published).
    pub confirmed: bool,
}

/// Counters returned by [`run_deploy`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DeployStats {
    /// Control ticks run, the stop sequence's included.
    pub ticks: u64,
    /// Commands published (ticks after the first valid state).
    pub published: u64,
    /// Ticks that published nothing because no valid state had arrived yet.
    pub withheld: u64,
    /// Inputs the FSM refused.
    pub refusals: u64,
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
    /// The stop sequence, if the run was stopped by the flag (not by `max_ticks`).
    pub stop: Option<StopReport>,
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
/// On stop the FSM is put into Damping and the Damping command is published for the stop
/// sequence (see the module doc). A run that ends by `max_ticks` is not damped. The per-tick path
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
    let mut refused = None;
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
            refused: refused.take(),
            have_state: ctl.fsm.has_valid_state(),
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
        refused = ctl.fsm.take_refusal();
        stats.ticks += 1;
        stats.ticks_in_mode[m as usize] += 1;
    }
    if stop.load(Ordering::Relaxed) {
        ctl.fsm.damp(DampReason::Requested);
        let (min_ticks, max_ticks) = cfg.stop_ticks();
        let t0 = ctl.clock.now();
        let published_before = ctl.published();
        let mut report = StopReport::default();
        if published_before == 0 {
            // Never heard from the robot, never commanded it: nothing to override.
            report.delivery = ctl.transport.delivery(Duration::ZERO);
        }
        // After the minimum, a write every 2 ms would always be newer than the last
        // acknowledgement (an ACKNACK round trip on a loaded 2-core host exceeds a tick), so where
        // every reader acknowledges, the loop pauses after each write to let the acknowledgement
        // of everything written come back: one control period, doubling each time, within the
        // maximum. The reliable writer repairs lost samples itself during the pause.
        let mut ack_wait = cfg.control_period;
        while published_before > 0 && report.ticks < max_ticks {
            if cfg.realtime {
                pacer.wait(&ctl.clock);
            }
            let m = ctl.step(None, None)?;
            report.ticks += 1;
            stats.ticks += 1;
            stats.ticks_in_mode[m as usize] += 1;
            if report.ticks < min_ticks {
                continue;
            }
            report.delivery = ctl.transport.delivery(Duration::ZERO);
            let all_acknowledge =
                report.delivery.readers > 0 && report.delivery.reliable == report.delivery.readers;
            if cfg.realtime && all_acknowledge && !report.delivery.acknowledged {
                // Pausing stretches the sequence in time, so it is bounded in time here too.
                let left = cfg
                    .stop_damping_max
                    .saturating_sub(ctl.clock.now().saturating_sub(t0));
                if left.is_zero() {
                    break;
                }
                report.delivery = ctl.transport.delivery(ack_wait.min(left));
                ack_wait = (ack_wait * 2).min(cfg.stop_damping_max);
                pacer.restart();
            }
            if report.delivery.confirmed() {
                report.confirmed = true;
                break;
            }
        }
        report.damping_cmds = ctl.published() - published_before;
        report.elapsed = ctl.clock.now().saturating_sub(t0);
        stats.stop = Some(report);
    }
    stats.published = ctl.published();
    stats.withheld = ctl.withheld();
    stats.refusals = ctl.fsm.stats().refusals;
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
    let mut ctl = Controller::new(
        crate::fsm::Fsm::new(fsm)?,
        transport,
        crate::clock::MonotonicClock::new(),
    );
    run_deploy(&mut ctl, cfg, policy, input, stop)
}
