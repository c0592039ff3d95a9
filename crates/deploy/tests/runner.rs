//! `run_deploy` over the loopback with a manual clock (no sleeping): the scripted sequence walks
//! the FSM, the policy is called at the decimated rate only in RunPolicy, its targets reach the
//! published command, and a stop leaves the robot damped.

mod common;

use std::cell::Cell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use haic_core::robot::DEFAULT_JOINT_POS;
use haic_deploy::{loopback, run_deploy, Controller, Fsm, FsmConfig, Input, ManualClock, Mode, RunConfig};

#[test]
fn scripted_run_walks_the_fsm_and_calls_the_policy_at_its_rate() {
    let (transport, robot) = loopback();
    let clock = ManualClock::new();
    let fsm = Fsm::new(FsmConfig { move_duration: Duration::from_millis(200), ..Default::default() }).unwrap();
    let mut ctl = Controller::new(fsm, transport, clock.clone());
    let cfg = RunConfig { realtime: false, policy_decimation: 10, ..Default::default() };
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

    assert_eq!(modes, [Mode::ZeroTorque, Mode::MoveToDefault, Mode::Hold, Mode::RunPolicy]);
    // Ticks 201..=400 are in RunPolicy: 200 ticks, the policy on the first and every 10th.
    assert_eq!(run_policy_ticks, 200);
    assert_eq!(policy_calls.get(), 20);
    assert_eq!(stats.policy_outputs, 20);
    // 401 scripted ticks + the final damping tick.
    assert_eq!(stats.ticks, 402);
    assert_eq!(stats.final_mode, Some(Mode::Damping));
    let last = robot.last_cmd().unwrap();
    assert_eq!(robot.cmds_received(), 402);
    assert_eq!(last.crc, last.compute_crc());
    assert!(last.motor_cmd[..29].iter().all(|m| m.kp == 0.0 && m.kd == 8.0), "left damped");
    assert_eq!(stats.ticks_in_mode.iter().sum::<u64>(), 402);
}

#[test]
fn max_ticks_bounds_the_run_and_bad_config_is_refused() {
    let (transport, _robot) = loopback();
    let mut ctl = Controller::new(Fsm::new(FsmConfig::default()).unwrap(), transport, ManualClock::new());
    let stop = AtomicBool::new(false);
    let cfg = RunConfig { realtime: false, max_ticks: Some(7), ..Default::default() };
    let stats = run_deploy(&mut ctl, &cfg, |_, _| true, |_| None, &stop).unwrap();
    assert_eq!(stats.ticks, 7);
    assert_eq!(stats.final_mode, Some(Mode::ZeroTorque), "no stop request: not damped");
    assert_eq!(stats.policy_outputs, 0, "never in RunPolicy");
    let bad = RunConfig { policy_decimation: 0, ..cfg };
    assert!(run_deploy(&mut ctl, &bad, |_, _| true, |_| None, &stop).is_err());
}
