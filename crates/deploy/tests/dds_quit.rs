//! The stop sequence over real DDS on loopback: after a quit from Hold, the last command the robot
//! receives is Damping, every time, and it arrives as a stream (the stop republishes it), not as
//! one sample just before the participant goes away. Also: nothing reaches the robot before its
//! first state (every command carries its `mode_machine`).
//!
//! A "robot" participant (a thread: rt/lowstate at 500 Hz, rt/lowcmd recorded) stays up while a
//! fresh controller participant runs `run_deploy` (defaults: 500 Hz, stop sequence 100–500 ms)
//! through ZeroTorque → MoveToDefault (50 ms) → Hold, quits 100 ms into Hold, and is dropped.
//! 20 quits against a BEST_EFFORT reader (what the robot's SDK creates: no acknowledgements, the
//! whole 500 ms of Damping), 3 against a RELIABLE reader (the stop ends when acknowledged).
//!
//! Domain ids `42 + pid % 100 + 5` and `+ 6`; each quit gives up after 10 s.
#![cfg(feature = "dds")]

mod common;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use haic_deploy::dds::{DdsConfig, DdsTransport, RobotSideTransport};
use haic_deploy::{
    run_deploy, Controller, Fsm, FsmConfig, Input, LowCmd, Mode, MonotonicClock, RobotTransport,
    RunConfig, StopReport,
};

/// What the robot saw since the last `take`.
#[derive(Default, Clone, Copy)]
struct Seen {
    cmds: u64,
    /// Commands with position gains on (Hold).
    hold: u64,
    /// Damping commands (kp 0, kd 8 on every joint).
    damping: u64,
    /// Commands that did not echo the robot's mode_machine (5) or had a bad CRC.
    bad: u64,
    last: Option<LowCmd>,
}

fn is_damping(c: &LowCmd) -> bool {
    c.motor_cmd[..29]
        .iter()
        .all(|m| m.mode == 1 && m.kp == 0.0 && m.kd == 8.0)
}

/// Runs the robot side until `done`: publishes an upright state every 2 ms, records commands.
fn robot(cfg: DdsConfig, seen: Arc<Mutex<Seen>>, done: Arc<AtomicBool>) {
    let mut link = RobotSideTransport::robot(&cfg).unwrap();
    let state = common::upright(&[0.0; 29]);
    let mut cmd = LowCmd::default();
    while !done.load(Ordering::Relaxed) {
        link.publish_state(&state).unwrap();
        while link.poll_cmd(&mut cmd).unwrap() {
            let mut s = seen.lock().unwrap();
            s.cmds += 1;
            if cmd.crc != cmd.compute_crc() || cmd.mode_machine != 5 {
                s.bad += 1;
            }
            if is_damping(&cmd) {
                s.damping += 1;
            } else if cmd.motor_cmd[..29].iter().all(|m| m.kp > 0.0) {
                s.hold += 1;
            }
            s.last = Some(cmd);
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// One controller life: up, to Hold, quit 100 ms into Hold, down. Returns its stop report.
fn one_quit(cfg: &DdsConfig) -> StopReport {
    let transport = DdsTransport::controller(cfg).unwrap();
    let fsm = Fsm::new(FsmConfig {
        move_duration: Duration::from_millis(50),
        ..FsmConfig::default()
    })
    .unwrap();
    let mut ctl = Controller::new(fsm, transport, MonotonicClock::new());
    let run = RunConfig {
        max_ticks: Some(5000),
        ..RunConfig::default()
    };
    let stop = AtomicBool::new(false);
    let mut t_hold = None;
    let stats = run_deploy(
        &mut ctl,
        &run,
        |_, _| false,
        |info| match info.mode {
            Mode::ZeroTorque if info.have_state => Some(Input::MoveToDefault),
            Mode::Hold => {
                if info.now - *t_hold.get_or_insert(info.now) >= Duration::from_millis(100) {
                    stop.store(true, Ordering::Relaxed);
                }
                None
            }
            _ => None,
        },
        &stop,
    )
    .unwrap();
    assert!(t_hold.is_some(), "reached Hold within 10 s: {stats:?}");
    let report = stats.stop.expect("stopped by the flag");
    assert_eq!(
        report.damping_cmds, report.ticks,
        "every stop tick published Damping"
    );
    report
    // The controller (its participant) is dropped here.
}

fn quits(offset: u16, reliable: bool, n: usize) -> Vec<(StopReport, Seen)> {
    let domain = 42 + (std::process::id() % 100) as u16 + offset;
    let cfg = DdsConfig::loopback(domain);
    let seen = Arc::new(Mutex::new(Seen::default()));
    let done = Arc::new(AtomicBool::new(false));
    let robot_cfg = DdsConfig {
        reliable_reader: reliable,
        ..cfg.clone()
    };
    let r = {
        let (seen, done) = (seen.clone(), done.clone());
        std::thread::spawn(move || robot(robot_cfg, seen, done))
    };
    let mut out = Vec::new();
    for _ in 0..n {
        *seen.lock().unwrap() = Seen::default();
        let report = one_quit(&cfg);
        // Whatever was still in flight lands (or is lost) now.
        std::thread::sleep(Duration::from_millis(150));
        out.push((report, *seen.lock().unwrap()));
    }
    done.store(true, Ordering::Relaxed);
    r.join().unwrap();
    out
}

#[test]
fn damping_is_the_last_command_after_every_quit_against_a_best_effort_reader() {
    let runs = quits(5, false, 20);
    for (k, (report, seen)) in runs.iter().enumerate() {
        eprintln!(
            "quit {k:2}: {} Damping sent in {:.0} ms ({}); robot got {} commands: {} hold, {} damping",
            report.damping_cmds,
            report.elapsed.as_secs_f64() * 1e3,
            report.delivery,
            seen.cmds,
            seen.hold,
            seen.damping
        );
        assert!(
            seen.hold > 0,
            "quit {k}: the robot was holding with gains on before the quit"
        );
        let last = seen.last.expect("commands arrived");
        assert!(
            is_damping(&last) && last.crc == last.compute_crc(),
            "quit {k}: the last command is not Damping: {:?}",
            last.motor_cmd[0]
        );
        assert_eq!(
            seen.bad, 0,
            "quit {k}: every command CRC-valid with mode_machine 5 (none sent before the state)"
        );
        // Best effort: no acknowledgement, so Damping went out for the whole 500 ms (250 ticks).
        assert!(
            !report.confirmed && report.delivery.readers == 1 && report.delivery.reliable == 0,
            "quit {k}: {report:?}"
        );
        assert_eq!(report.ticks, 250, "quit {k}");
        assert!(
            seen.damping >= 20,
            "quit {k}: the robot saw a stream of Damping, got {}",
            seen.damping
        );
    }
}

#[test]
fn the_stop_ends_on_acknowledgement_against_a_reliable_reader() {
    for (k, (report, seen)) in quits(6, true, 3).iter().enumerate() {
        eprintln!(
            "quit {k}: {} Damping in {:?}, {}; robot got {} damping",
            report.damping_cmds, report.elapsed, report.delivery, seen.damping
        );
        assert!(
            report.confirmed && report.delivery.reliable == 1,
            "quit {k}: {report:?}"
        );
        assert!(
            report.ticks >= 50 && report.ticks < 250,
            "at least the 100 ms minimum, less than the maximum: {}",
            report.ticks
        );
        let last = seen.last.expect("commands arrived");
        assert!(is_damping(&last), "quit {k}: last command not Damping");
        assert_eq!(seen.bad, 0);
    }
}
