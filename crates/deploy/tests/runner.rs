//! `run_deploy` over the loopback with a manual clock (no sleeping): the scripted sequence walks
//! the FSM, the policy is called at the decimated rate only in RunPolicy, its targets reach the
//! published command, and a stop leaves the robot damped.

mod common;

use std::cell::Cell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use haic_core::robot::DEFAULT_JOINT_POS;
use haic_deploy::{
    loopback, run_deploy, Controller, Delivery, DeployError, Fsm, FsmConfig, Input, LowCmd,
    LowState, ManualClock, Mode, Refusal, RunConfig, Transport,
};

#[test]
fn scripted_run_walks_the_fsm_and_calls_the_policy_at_its_rate() {
    let (transport, robot) = loopback();
    let clock = ManualClock::new();
    let fsm = Fsm::new(FsmConfig {
        move_duration: Duration::from_millis(200),
        ..Default::default()
    })
    .unwrap();
    let mut ctl = Controller::new(fsm, transport, clock.clone());
    let cfg = RunConfig {
        realtime: false,
        policy_decimation: 10,
        ..Default::default()
    };
    let stop = AtomicBool::new(false);
    let q = [0.0f32; 29];
    let state = common::upright(&q);
    let policy_calls = Cell::new(0u32);
    let mut targets = DEFAULT_JOINT_POS.map(|v| v as f32);
    targets[18] += 0.1; // left elbow: visible in the command
    let mut modes = Vec::new();
    let mut run_policy_ticks = 0u32;

    let stats = run_deploy(
        &mut ctl,
        &cfg,
        |s, out| {
            assert!(s.crc_valid(), "the policy sees the received state");
            policy_calls.set(policy_calls.get() + 1);
            *out = targets;
            true
        },
        |info| {
            if modes.last() != Some(&info.mode) {
                modes.push(info.mode);
            }
            if info.mode == Mode::RunPolicy {
                run_policy_ticks += 1;
            }
            clock.advance(Duration::from_millis(2));
            robot.send_state(&state);
            match info.tick {
                5 => Some(Input::MoveToDefault),
                200 => Some(Input::RunPolicy),
                400 => {
                    stop.store(true, Ordering::Relaxed);
                    None
                }
                _ => None,
            }
        },
        &stop,
    )
    .unwrap();

    assert_eq!(
        modes,
        [
            Mode::ZeroTorque,
            Mode::MoveToDefault,
            Mode::Hold,
            Mode::RunPolicy
        ]
    );
    // Ticks 201..=400 are in RunPolicy: 200 ticks, the policy on the first and every 10th.
    assert_eq!(run_policy_ticks, 200);
    assert_eq!(policy_calls.get(), 20);
    assert_eq!(stats.policy_outputs, 20);
    // 401 scripted ticks + the stop sequence: the loopback confirms delivery at once, so it runs
    // its minimum, 100 ms = 50 ticks of 2 ms, all Damping.
    let stop_report = stats.stop.expect("stopped by the flag");
    assert_eq!((stop_report.ticks, stop_report.damping_cmds), (50, 50));
    assert!(stop_report.confirmed);
    assert_eq!(stats.ticks, 451);
    assert_eq!(stats.ticks_in_mode[Mode::Damping as usize], 50);
    assert_eq!(stats.final_mode, Some(Mode::Damping));
    let last = robot.last_cmd().unwrap();
    assert_eq!(robot.cmds_received(), 451);
    assert_eq!((stats.published, stats.withheld), (451, 0));
    assert_eq!(last.crc, last.compute_crc());
    assert!(
        last.motor_cmd[..29]
            .iter()
            .all(|m| m.kp == 0.0 && m.kd == 8.0),
        "left damped"
    );
    assert_eq!(stats.ticks_in_mode.iter().sum::<u64>(), 451);
}

/// A loopback whose reader never acknowledges (like a DDS best-effort reader), to see the stop
/// sequence run to its maximum; and it counts what it published.
struct Unacked(haic_deploy::LoopbackTransport);

impl Transport for Unacked {
    fn publish(&mut self, cmd: &LowCmd) -> Result<(), DeployError> {
        self.0.publish(cmd)
    }
    fn poll_state(&mut self, out: &mut LowState) -> Result<bool, DeployError> {
        self.0.poll_state(out)
    }
    fn other_publishers(&self) -> usize {
        0
    }
    fn delivery(&mut self, _max_wait: std::time::Duration) -> Delivery {
        Delivery {
            readers: 1,
            reliable: 0,
            acknowledged: true,
        }
    }
}

#[test]
fn the_stop_sequence_runs_to_its_maximum_without_acknowledgement_and_refusals_reach_the_caller() {
    let (transport, robot) = loopback();
    let clock = ManualClock::new();
    let mut ctl = Controller::new(
        Fsm::new(FsmConfig::default()).unwrap(),
        Unacked(transport),
        clock.clone(),
    );
    let cfg = RunConfig {
        realtime: false,
        ..Default::default()
    };
    let stop = AtomicBool::new(false);
    let state = common::upright(&[0.0; 29]);
    let mut refused = Vec::new();
    let mut have_state_at = None;
    let stats = run_deploy(
        &mut ctl,
        &cfg,
        |_, _| false,
        |info| {
            clock.advance(Duration::from_millis(2));
            if let Some(r) = info.refused {
                refused.push((info.tick, r));
            }
            if info.have_state && have_state_at.is_none() {
                have_state_at = Some(info.tick);
            }
            if info.tick >= 3 {
                robot.send_state(&state);
            }
            match info.tick {
                10 => Some(Input::RunPolicy), // not from ZeroTorque
                20 => {
                    stop.store(true, Ordering::Relaxed);
                    None
                }
                _ => None,
            }
        },
        &stop,
    )
    .unwrap();
    assert_eq!(
        have_state_at,
        Some(4),
        "the state sent before tick 3 is seen from tick 4 on"
    );
    assert_eq!(
        refused,
        [(
            11,
            (
                Input::RunPolicy,
                Refusal::NotInMode {
                    input: Input::RunPolicy,
                    mode: Mode::ZeroTorque
                }
            )
        )]
    );
    assert_eq!(stats.refusals, 1);
    assert_eq!(stats.withheld, 3, "ticks 0–2: no state yet");
    let r = stats.stop.unwrap();
    assert!(!r.confirmed);
    assert_eq!((r.ticks, r.damping_cmds), (250, 250), "500 ms at 2 ms");
    assert_eq!(robot.cmds_received(), stats.published);
    assert_eq!(stats.published, 21 - 3 + 250);
    assert!(robot.last_cmd().unwrap().motor_cmd[..29]
        .iter()
        .all(|m| m.kp == 0.0 && m.kd == 8.0));

    // A run that never heard from the robot sends nothing on stop either.
    let (transport, robot) = loopback();
    let mut ctl = Controller::new(
        Fsm::new(FsmConfig::default()).unwrap(),
        transport,
        ManualClock::new(),
    );
    let stop = AtomicBool::new(false);
    let stats = run_deploy(
        &mut ctl,
        &cfg,
        |_, _| false,
        |i| {
            if i.tick == 5 {
                stop.store(true, Ordering::Relaxed);
            }
            None
        },
        &stop,
    )
    .unwrap();
    assert_eq!(
        (
            stats.published,
            stats.stop.unwrap().damping_cmds,
            robot.cmds_received()
        ),
        (0, 0, 0)
    );
    assert_eq!(stats.final_mode, Some(Mode::Damping));
    // The stop window's bounds are checked.
    let bad = RunConfig {
        stop_damping_min: Duration::from_millis(600),
        ..cfg
    };
    assert!(bad.validate().is_err());
}

#[test]
fn max_ticks_bounds_the_run_and_bad_config_is_refused() {
    let (transport, _robot) = loopback();
    let mut ctl = Controller::new(
        Fsm::new(FsmConfig::default()).unwrap(),
        transport,
        ManualClock::new(),
    );
    let stop = AtomicBool::new(false);
    let cfg = RunConfig {
        realtime: false,
        max_ticks: Some(7),
        ..Default::default()
    };
    let stats = run_deploy(&mut ctl, &cfg, |_, _| true, |_| None, &stop).unwrap();
    assert_eq!(stats.ticks, 7);
    assert_eq!(
        stats.final_mode,
        Some(Mode::ZeroTorque),
        "no stop request: not damped"
    );
    assert_eq!(stats.policy_outputs, 0, "never in RunPolicy");
    let bad = RunConfig {
        policy_decimation: 0,
        ..cfg
    };
    assert!(run_deploy(&mut ctl, &bad, |_, _| true, |_| None, &stop).is_err());
}
