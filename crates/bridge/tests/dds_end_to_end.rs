//! End to end over real DDS on loopback, in real time: the sim bridge (robot side, its own
//! thread) and haic-deploy's FSM controller (`run_deploy`, 100 Hz commands, policy at 50 Hz
//! returning the default pose) on one domain. The script presses MoveToDefault once states
//! arrive, RunPolicy 0.5 s into Hold, and stops 3 s into RunPolicy.
//!
//! Checks: the FSM walks ZeroTorque → MoveToDefault → Hold → RunPolicy (and damps on stop); the
//! hoisted robot ends at the default pose within [`common::tolerance_rad`] and at the same pose
//! as the lockstep run without DDS (within 0.03 rad); every command the bridge received had a
//! valid CRC, every state the controller received too; and commands arrived at the publish rate
//! (counted on the bridge side over the last 2 s, at least half of 100/s and not more than sent).
//!
//! Bounded: discovery on loopback takes ~1 s; the controller gives up after 15 s and the bridge
//! after 20 s of physics. Domain id `42 + pid % 100 + 3`.
#![allow(clippy::needless_range_loop)]

mod common;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use haic_bridge::{run_bridge_monitored, BridgeConfig, BridgeMonitor, SimConfig};
use haic_core::robot::{DEFAULT_JOINT_POS, JOINT_NAMES, NUM_JOINTS};
use haic_deploy::dds::{DdsConfig, DdsTransport};
use haic_deploy::{
    run_deploy, Controller, DampReason, Fsm, FsmConfig, Input, Mode, MonotonicClock, RunConfig,
};

#[test]
fn fsm_controller_drives_the_sim_bridge_over_dds() {
    let domain = 42 + (std::process::id() % 100) as u16 + 3;
    let dds = DdsConfig::loopback(domain);
    let bridge_cfg = BridgeConfig {
        sim: SimConfig::default(),
        dds: dds.clone(),
        realtime: true,
        max_steps: Some(10_000), // 20 s
        publish_every_steps: 1,
    };
    let bridge_stop = AtomicBool::new(false);
    let monitor = BridgeMonitor::default();
    let run_cfg = RunConfig {
        control_period: Duration::from_millis(10),
        policy_decimation: 2,
        max_ticks: Some(1500), // 15 s
        realtime: true,
        ..RunConfig::default()
    };
    let policy_out = DEFAULT_JOINT_POS.map(|v| v as f32);

    std::thread::scope(|s| {
        let bridge = s.spawn(|| run_bridge_monitored(bridge_cfg, &bridge_stop, &monitor));

        let transport = DdsTransport::controller(&dds).unwrap();
        let mut ctl = Controller::new(
            Fsm::new(FsmConfig::default()).unwrap(),
            transport,
            MonotonicClock::new(),
        );
        let stop = AtomicBool::new(false);
        let mut modes = vec![Mode::ZeroTorque];
        let (mut t_hold, mut t_run) = (None, None);
        let mut window: Option<(Duration, u64, u64)> = None; // (time, bridge cmds, ticks) at run + 1 s
        let mut rate = None; // (accepted/s, published/s)
        let mut final_q = [0f64; NUM_JOINTS];
        let stats = run_deploy(
            &mut ctl,
            &run_cfg,
            |_, out| {
                *out = policy_out;
                true
            },
            |info| {
                if *modes.last().unwrap() != info.mode {
                    modes.push(info.mode);
                }
                let now = info.now;
                match info.mode {
                    Mode::ZeroTorque if info.state.tick != 0 => return Some(Input::MoveToDefault),
                    Mode::Hold => {
                        let t = *t_hold.get_or_insert(now);
                        if now - t >= Duration::from_millis(500) {
                            return Some(Input::RunPolicy);
                        }
                    }
                    Mode::RunPolicy => {
                        let t = *t_run.get_or_insert(now);
                        let cmds = monitor.cmds_accepted.load(Ordering::Relaxed);
                        if window.is_none() && now - t >= Duration::from_secs(1) {
                            window = Some((now, cmds, info.tick));
                        }
                        if now - t >= Duration::from_secs(3) {
                            let (t1, c1, k1) = window.unwrap();
                            let dt = (now - t1).as_secs_f64();
                            rate = Some(((cmds - c1) as f64 / dt, (info.tick - k1) as f64 / dt));
                            for j in 0..NUM_JOINTS {
                                final_q[j] = info.state.motor_state[j].q as f64;
                            }
                            stop.store(true, Ordering::Relaxed);
                        }
                    }
                    _ => {}
                }
                None
            },
            &stop,
        )
        .unwrap();
        bridge_stop.store(true, Ordering::Relaxed);
        let bstats = bridge.join().unwrap().unwrap();

        eprintln!("modes {modes:?}\ndeploy {stats:?}\nbridge {bstats:?}\nrate (accepted/s, published/s) {rate:?}");
        assert_eq!(
            modes,
            [
                Mode::ZeroTorque,
                Mode::MoveToDefault,
                Mode::Hold,
                Mode::RunPolicy
            ],
            "FSM sequence"
        );
        assert_eq!(stats.final_mode, Some(Mode::Damping));
        assert_eq!(
            stats.damp_reason,
            Some(DampReason::Requested),
            "damped by the stop, not by a safety rule"
        );
        assert!(
            stats.policy_outputs >= 100,
            "policy ran at ~50 Hz for 3 s: {}",
            stats.policy_outputs
        );

        // Valid CRCs both ways.
        assert_eq!(
            bstats.cmds_bad_crc + bstats.cmds_bad_mode_pr,
            0,
            "every received LowCmd valid"
        );
        assert!(bstats.cmds_accepted > 300, "{}", bstats.cmds_accepted);
        let f = ctl.fsm.stats();
        assert_eq!(f.states_bad_crc, 0, "every received LowState valid");
        assert!(f.states_ok > 500, "{}", f.states_ok);
        assert_eq!(ctl.transport.decode_errors(), 0);

        // Commands arrive at the publish rate (100/s); the bridge polls at 500 Hz.
        let (accepted, published) = rate.expect("reached 3 s of RunPolicy");
        assert!(
            published > 50.0 && published <= 101.0,
            "controller published {published:.1}/s"
        );
        assert!(
            accepted >= 0.5 * published && accepted <= published * 1.05 + 2.0,
            "bridge got {accepted:.1}/s of {published:.1}/s"
        );

        // The pose: within tolerance of default, and where the lockstep run without DDS ends.
        let (q_ref, _) = common::lockstep_pose(3.0);
        let err = common::errors(&final_q);
        for j in 0..NUM_JOINTS {
            eprintln!(
                "{:>28} err {:.4}  vs lockstep {:+.4}",
                JOINT_NAMES[j],
                err[j],
                final_q[j] - q_ref[j]
            );
        }
        for j in 0..NUM_JOINTS {
            assert!(
                err[j] < common::tolerance_rad(j),
                "{}: {:.3} rad from default",
                JOINT_NAMES[j],
                err[j]
            );
            assert!(
                (final_q[j] - q_ref[j]).abs() < 0.03,
                "{}: {:.3} rad from the lockstep run",
                JOINT_NAMES[j],
                final_q[j] - q_ref[j]
            );
        }
        // Hoisted and level the whole time: the tip-over rule never fired (checked above), and
        // the last state's IMU is level.
        assert!(ctl.last_state().imu_state.quaternion[0] > 0.999);
    });
}
