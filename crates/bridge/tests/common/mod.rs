//! Shared by the bridge tests: the lockstep reference run and the pose tolerance.
#![allow(dead_code, clippy::needless_range_loop)]

use std::time::Duration;

use haic_bridge::{SimBridge, SimConfig};
use haic_core::robot::{DEFAULT_JOINT_POS, JOINT_NAMES, NUM_JOINTS};
use haic_deploy::{
    loopback, Controller, Fsm, FsmConfig, Input, LowCmd, ManualClock, Mode, RobotTransport,
};

/// The hoisted robot driven by the real FSM through the loopback, in lockstep: one controller
/// tick per bridge step (2 ms, 500 Hz), ZeroTorque → MoveToDefault (2 s) → Hold → RunPolicy with the
/// default pose as the policy output. Returns the joint positions (rad, canonical order) after
/// `settle_s` in RunPolicy, and the modes passed through. The steady state is gravity against the paper's soft gains.
pub fn lockstep_pose(settle_s: f64) -> ([f64; NUM_JOINTS], Vec<Mode>) {
    let mut b = SimBridge::new(&SimConfig::default()).unwrap();
    let (transport, mut robot) = loopback();
    let clock = ManualClock::new();
    let mut ctl = Controller::new(
        Fsm::new(FsmConfig::default()).unwrap(),
        transport,
        clock.clone(),
    );
    let policy = DEFAULT_JOINT_POS.map(|v| v as f32);
    let mut modes = vec![Mode::ZeroTorque];
    let mut cmd = LowCmd::default();
    let mut t_run = None;
    let dt = Duration::from_secs_f64(b.period_s());
    for k in 0..4000u32 {
        robot.publish_state(b.state()).unwrap();
        let input = match (k, ctl.fsm.mode()) {
            (10, _) => Some(Input::MoveToDefault),
            (_, Mode::Hold) if t_run.is_none() => Some(Input::RunPolicy),
            _ => None,
        };
        let m = ctl.step(input, Some(&policy)).unwrap();
        if *modes.last().unwrap() != m {
            modes.push(m);
        }
        if m == Mode::RunPolicy && t_run.is_none() {
            t_run = Some(b.time_s());
        }
        if robot.poll_cmd(&mut cmd).unwrap() {
            assert!(b.accept_cmd(&cmd));
        }
        b.step().unwrap();
        clock.advance(dt);
        if t_run.is_some_and(|t| b.time_s() - t >= settle_s) {
            break;
        }
    }
    let mut q = [0.0; NUM_JOINTS];
    b.sim.joint_pos(&mut q);
    (q, modes)
}

/// Largest steady-state error allowed per joint, rad: 0.1, except waist pitch, 0.3.
///
/// Measured (lockstep, hoisted at the pelvis, 3 s in RunPolicy, the paper's PD gains): waist pitch
/// 0.247 rad — the torso and arms (~15 kg) lean forward against kp 28.5 N·m/rad, ≈ 7 N·m of
/// gravity torque; hip pitch 0.074 (the hanging bent legs against kp 40.18); shoulder pitch/roll
/// and elbows 0.05–0.07 (kp 14.25); everything else < 0.02.
pub fn tolerance_rad(j: usize) -> f64 {
    if JOINT_NAMES[j] == "waist_pitch_joint" {
        0.3
    } else {
        0.1
    }
}

/// |q − default| per joint, rad.
pub fn errors(q: &[f64; NUM_JOINTS]) -> [f64; NUM_JOINTS] {
    std::array::from_fn(|j| (q[j] - DEFAULT_JOINT_POS[j]).abs())
}
