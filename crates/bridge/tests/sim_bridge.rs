//! The sim bridge without DDS: the motor law, the LowState it reports, the gantry, and the whole
//! deploy stack (FSM controller ↔ loopback ↔ bridge) stepped in lockstep on simulated time.
#![allow(clippy::needless_range_loop)]

mod common;

use std::sync::atomic::AtomicBool;

use haic_bridge::{run_bridge_on, BridgeConfig, BridgeMonitor, SimBridge, SimConfig};
use haic_core::robot::{JOINT_MOTORS, JOINT_NAMES, NUM_JOINTS};
use haic_deploy::{loopback, LowCmd, ManualClock, Mode, MotorCmd};

fn bridge() -> SimBridge {
    SimBridge::new(&SimConfig::default()).unwrap()
}

/// A CRC-valid command: every joint enabled with `f(j)`.
fn cmd(f: impl Fn(usize) -> MotorCmd) -> LowCmd {
    let mut c = LowCmd::default();
    for j in 0..NUM_JOINTS {
        c.motor_cmd[j] = f(j);
    }
    c.set_crc();
    c
}

fn pelvis_pos(b: &SimBridge) -> [f64; 3] {
    b.sim.data.xpos()[b.sim.scene.robot.pelvis]
}

#[test]
fn motor_law_is_applied_per_joint_and_clamped() {
    // One physics step per bridge step, so the torques read are those of the state at rest.
    let mut b = SimBridge::new(&SimConfig {
        substeps: 1,
        ..SimConfig::default()
    })
    .unwrap();
    let mut q = [0.0; NUM_JOINTS];
    b.sim.joint_pos(&mut q);
    // Joint 3 (knee): kp 10 toward q+0.1 → 1 N·m, plus 0.5 feed-forward; joint 0: kd only, with
    // dq̂ = 2 at rest → 2·kd; joint 4 (ankle, 50 N·m limit): a huge kp clamps; joint 7 disabled.
    let c = cmd(|j| match j {
        3 => MotorCmd {
            mode: 1,
            q: (q[3] + 0.1) as f32,
            kp: 10.0,
            tau: 0.5,
            ..MotorCmd::ZERO
        },
        0 => MotorCmd {
            mode: 1,
            dq: 2.0,
            kd: 1.5,
            ..MotorCmd::ZERO
        },
        4 => MotorCmd {
            mode: 1,
            q: (q[4] + 1.0) as f32,
            kp: 1e4,
            ..MotorCmd::ZERO
        },
        7 => MotorCmd {
            mode: 0,
            q: 1.0,
            kp: 100.0,
            ..MotorCmd::ZERO
        },
        _ => MotorCmd {
            mode: 1,
            ..MotorCmd::ZERO
        },
    });
    assert!(b.accept_cmd(&c));
    b.step().unwrap();
    let t = b.torques();
    assert!((t[3] - 1.5).abs() < 1e-5, "{}", t[3]); // q̂ is f32: 1e-5 slack
    assert!((t[0] - 3.0).abs() < 1e-9, "{}", t[0]);
    assert_eq!(t[4], JOINT_MOTORS[4].effort_limit_nm());
    assert_eq!(t[7], 0.0, "mode 0 = disabled");
    // What went into MuJoCo's ctrl is what the state reports as tau_est.
    let act = b.sim.scene.robot.actuator;
    for j in 0..NUM_JOINTS {
        assert_eq!(b.sim.data.ctrl()[act[j]], t[j]);
        assert_eq!(b.state().motor_state[j].tau_est, t[j] as f32);
    }
}

#[test]
fn bad_crc_and_ab_mode_commands_are_dropped() {
    let mut b = bridge();
    let mut c = cmd(|_| MotorCmd {
        mode: 1,
        kp: 50.0,
        q: 0.3,
        ..MotorCmd::ZERO
    });
    c.crc ^= 1;
    assert!(!b.accept_cmd(&c));
    let mut ab = c;
    ab.mode_pr = 1;
    ab.set_crc();
    assert!(!b.accept_cmd(&ab));
    b.step().unwrap();
    assert!(b.torques().iter().all(|&t| t == 0.0), "nothing applied");
    let s = b.stats();
    assert_eq!(
        (s.cmds_bad_crc, s.cmds_bad_mode_pr, s.cmds_accepted),
        (1, 1, 0)
    );
    assert!(b.current_cmd().is_none());
}

#[test]
fn state_reports_joints_in_canonical_order_and_the_pelvis_imu() {
    let mut b = bridge();
    // A distinct pose and velocities, pelvis yawed 90° and spinning about body z.
    let pose: [f64; NUM_JOINTS] = std::array::from_fn(|j| 0.01 * j as f64);
    let h = std::f64::consts::FRAC_1_SQRT_2;
    b.sim
        .set_robot_pose([0.0, 0.0, 1.2], [h, 0.0, 0.0, h], &pose);
    let r = b.sim.scene.robot.clone();
    for j in 0..NUM_JOINTS {
        b.sim.data.qvel_mut()[r.joint_qvel[j]] = -0.1 * j as f64;
    }
    b.sim.data.qvel_mut()[r.root_qvel + 5] = 0.7;
    b.release_gantry(); // the weld would pull the pelvis back
    b.step().unwrap();
    let s = *b.state();
    assert!(s.crc_valid());
    assert_eq!(s.mode_machine, 5);
    assert_eq!(s.tick, 2, "one 2 ms bridge step = tick 2");
    let (qpos, qvel) = (b.sim.data.qpos(), b.sim.data.qvel());
    for j in 0..NUM_JOINTS {
        assert_eq!(
            s.motor_state[j].q, qpos[r.joint_qpos[j]] as f32,
            "{}",
            JOINT_NAMES[j]
        );
        assert_eq!(
            s.motor_state[j].dq, qvel[r.joint_qvel[j]] as f32,
            "{}",
            JOINT_NAMES[j]
        );
    }
    // Still about the set pose after one step (joint j at 0.01·j, moving at −0.1·j rad/s).
    assert!((s.motor_state[28].q - 0.28).abs() < 0.05);
    let imu = s.imu_state;
    for k in 0..4 {
        assert_eq!(imu.quaternion[k], qpos[r.root_qpos + 3 + k] as f32);
    }
    assert!(
        (imu.quaternion[0] - h as f32).abs() < 0.05 && (imu.quaternion[3] - h as f32).abs() < 0.05
    );
    assert_eq!(imu.gyroscope[2], qvel[r.root_qvel + 5] as f32);
    assert!(
        (imu.gyroscope[2] - 0.7).abs() < 0.1,
        "body-frame yaw rate {}",
        imu.gyroscope[2]
    );
    assert!(
        (imu.rpy[2] - std::f32::consts::FRAC_PI_2).abs() < 0.05,
        "yaw {}",
        imu.rpy[2]
    );
    // Free fall: the accelerometer reads ~0 (specific force), not g.
    let a = imu.accelerometer;
    assert!(a.iter().all(|v| v.abs() < 1.0), "free fall {a:?}");
}

#[test]
fn gantry_holds_the_limp_robot_level_and_off_the_floor_and_without_it_the_robot_falls() {
    let mut b = bridge();
    let p0 = pelvis_pos(&b);
    assert!(b.sim.lowest_sole_z() > 0.09, "starts 0.10 m up");
    for _ in 0..1000 {
        b.step().unwrap(); // 2 s, no command: zero torque
    }
    let p = pelvis_pos(&b);
    let q = b.state().imu_state.quaternion;
    assert!(
        (0..3).all(|k| (p[k] - p0[k]).abs() < 0.01),
        "held at {p0:?}, now {p:?}"
    );
    assert!(q[0] > 0.999, "level: {q:?}");
    assert!(
        b.sim.foot_contact_forces().iter().all(|&f| f == 0.0),
        "feet off the floor"
    );
    // Hanging still: the accelerometer reads +g up.
    let a = b.state().imu_state.accelerometer;
    assert!(
        (a[2] - 9.81).abs() < 0.3 && a[0].abs() < 0.3 && a[1].abs() < 0.3,
        "{a:?}"
    );

    b.release_gantry();
    assert!(!b.on_gantry());
    for _ in 0..1000 {
        b.step().unwrap();
    }
    assert!(
        pelvis_pos(&b)[2] < p0[2] - 0.3,
        "limp robot collapses: {}",
        pelvis_pos(&b)[2]
    );
}

#[test]
fn task_scene_and_config_checks() {
    let b = SimBridge::new(&SimConfig {
        task: Some("box_1".into()),
        ..Default::default()
    })
    .unwrap();
    assert!(b.sim.scene.name.contains("box_1"));
    assert!(SimBridge::new(&SimConfig {
        task: Some("no_such_task".into()),
        ..Default::default()
    })
    .is_err());
    let mut bad = SimConfig::default();
    bad.initial_joint_pos[3] = -1.0; // knee below its range
    assert!(SimBridge::new(&bad).is_err());
    assert!(SimBridge::new(&SimConfig {
        hoist_clearance_m: -0.1,
        ..Default::default()
    })
    .is_err());
}

#[test]
fn fsm_over_loopback_brings_the_hoisted_robot_to_the_default_pose() {
    let (q, modes) = common::lockstep_pose(3.0);
    let err = common::errors(&q);
    assert_eq!(
        modes,
        [
            Mode::ZeroTorque,
            Mode::MoveToDefault,
            Mode::Hold,
            Mode::RunPolicy
        ]
    );
    for j in 0..NUM_JOINTS {
        eprintln!("{:>28} {:.4}", JOINT_NAMES[j], err[j]);
    }
    for j in 0..NUM_JOINTS {
        assert!(
            err[j] < common::tolerance_rad(j),
            "{}: {:.3} rad from default",
            JOINT_NAMES[j],
            err[j]
        );
    }
}

#[test]
fn run_loop_over_loopback_bounded_by_steps() {
    let mut b = bridge();
    let (_transport, mut robot) = loopback();
    let cfg = BridgeConfig {
        realtime: false,
        max_steps: Some(50),
        publish_every_steps: 10,
        ..Default::default()
    };
    let monitor = BridgeMonitor::default();
    let stats = run_bridge_on(
        &mut b,
        &mut robot,
        &ManualClock::new(),
        &cfg,
        &AtomicBool::new(false),
        &monitor,
    )
    .unwrap();
    assert_eq!(stats.steps, 50);
    assert_eq!(
        stats.states_published,
        1 + 5,
        "one before the first step, then every 10th"
    );
    assert_eq!(
        monitor
            .sim_time_us
            .load(std::sync::atomic::Ordering::Relaxed),
        100_000,
        "50 steps of 2 ms"
    );
    let bad = BridgeConfig {
        publish_every_steps: 0,
        ..cfg
    };
    assert!(run_bridge_on(
        &mut b,
        &mut robot,
        &ManualClock::new(),
        &bad,
        &AtomicBool::new(false),
        &monitor
    )
    .is_err());
}
