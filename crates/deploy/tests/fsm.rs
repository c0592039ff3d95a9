//! Behaviour of the deploy FSM, driven with an explicit clock.
#![allow(clippy::needless_range_loop)]

mod common;

use std::time::Duration;

use common::{state, upright};
use haic_core::robot::{DEFAULT_JOINT_POS, JOINT_MOTORS, PD_GAINS};
use haic_deploy::fsm::projected_gravity;
use haic_deploy::limits::joint_limits_rad;
use haic_deploy::{
    loopback, Buttons, Controller, DampReason, DeployError, Fsm, FsmConfig, Input, Interpolation,
    LowCmd, ManualClock, Mode, Refusal,
};

const MS: Duration = Duration::from_millis(1);
const Q0: [f32; 29] = [0.0; 29];

fn fsm() -> Fsm {
    Fsm::new(FsmConfig::default()).unwrap()
}

fn default_pos() -> [f32; 29] {
    DEFAULT_JOINT_POS.map(|v| v as f32)
}

/// Ticks `fsm` with a fresh upright state at `q`, once.
fn tick_at(f: &mut Fsm, t: Duration, q: &[f32; 29]) -> LowCmd {
    *f.tick(t, Some(&upright(q)), None)
}

/// ZeroTorque → (Start) → MoveToDefault → 2 s → Hold, with the state at `q`. Returns the time reached.
fn to_hold(f: &mut Fsm, q: &[f32; 29]) -> Duration {
    f.tick(Duration::ZERO, Some(&state(q, 0.0, Buttons::START)), None);
    assert_eq!(f.mode(), Mode::MoveToDefault);
    let mut t = Duration::ZERO;
    while f.mode() == Mode::MoveToDefault {
        t += 10 * MS;
        tick_at(f, t, q);
    }
    assert_eq!(f.mode(), Mode::Hold);
    t
}

fn assert_common(c: &LowCmd) {
    assert!(c.crc == c.compute_crc(), "CRC set");
    assert_eq!(c.mode_pr, 0);
    for (i, m) in c.motor_cmd.iter().enumerate() {
        assert_eq!(m.mode, 1, "slot {i} enabled");
        assert_eq!((m.dq, m.tau), (0.0, 0.0), "slot {i}");
        if i >= 29 {
            assert_eq!((m.q, m.kp, m.kd), (0.0, 0.0, 0.0), "unused slot {i}");
        }
    }
}

#[test]
fn remote_sequence_start_a_select_and_commands_per_mode() {
    let mut f = fsm();
    let c = tick_at(&mut f, Duration::ZERO, &Q0);
    assert_eq!(f.mode(), Mode::ZeroTorque);
    assert_common(&c);
    assert_eq!(c.mode_machine, 5, "mode_machine echoed from the state");
    assert!(c
        .motor_cmd
        .iter()
        .all(|m| m.kp == 0.0 && m.kd == 0.0 && m.tau == 0.0));

    // Start: interpolate from the measured pose to default over 2 s, linearly.
    let q: [f32; 29] = std::array::from_fn(|j| if j == 3 { 1.0 } else { 0.0 });
    f.tick(Duration::ZERO, Some(&state(&q, 0.0, Buttons::START)), None);
    assert_eq!(f.mode(), Mode::MoveToDefault);
    let c = tick_at(&mut f, 1000 * MS, &q);
    assert_common(&c);
    let d = default_pos();
    for j in 0..29 {
        let want = q[j] + 0.5 * (d[j] - q[j]);
        assert!(
            (c.motor_cmd[j].q - want).abs() < 1e-6,
            "joint {j}: {} vs {want}",
            c.motor_cmd[j].q
        );
        assert_eq!(c.motor_cmd[j].kp, PD_GAINS[j].kp as f32);
        assert_eq!(c.motor_cmd[j].kd, PD_GAINS[j].kd as f32);
    }
    // Holding Start does not restart the move.
    f.tick(1500 * MS, Some(&state(&q, 0.0, Buttons::START)), None);
    let c = tick_at(&mut f, 2000 * MS, &q);
    assert_eq!(f.mode(), Mode::Hold);
    assert!(c.motor_cmd[..29].iter().zip(&d).all(|(m, &dq)| m.q == dq));

    // Hold ignores policy output; A starts the policy.
    let targets: [f32; 29] = std::array::from_fn(|j| d[j] + 0.01);
    let c = *f.tick(2010 * MS, Some(&upright(&q)), Some(&targets));
    assert_eq!(c.motor_cmd[0].q, d[0]);
    let c = *f.tick(2020 * MS, Some(&state(&q, 0.0, Buttons::A)), None);
    assert_eq!(f.mode(), Mode::RunPolicy);
    assert_eq!(
        c.motor_cmd[0].q, d[0],
        "no policy output yet: hold the default pose"
    );
    let c = *f.tick(2030 * MS, Some(&upright(&q)), Some(&targets));
    assert_common(&c);
    for j in 0..29 {
        assert_eq!(c.motor_cmd[j].q, targets[j]);
        assert_eq!(c.motor_cmd[j].kp, PD_GAINS[j].kp as f32);
    }
    let c = tick_at(&mut f, 2040 * MS, &q);
    assert_eq!(
        c.motor_cmd[5].q, targets[5],
        "None keeps the previous targets"
    );

    // Select damps: kp 0, kd 8, q = measured.
    let c = *f.tick(2050 * MS, Some(&state(&q, 0.0, Buttons::SELECT)), None);
    assert_eq!(
        (f.mode(), f.damp_reason()),
        (Mode::Damping, Some(DampReason::Requested))
    );
    assert_common(&c);
    for j in 0..29 {
        assert_eq!(
            (c.motor_cmd[j].q, c.motor_cmd[j].kp, c.motor_cmd[j].kd),
            (q[j], 0.0, 8.0)
        );
    }
    // Terminal: Start and A do nothing.
    f.tick(2060 * MS, Some(&upright(&q)), None);
    f.tick(2070 * MS, Some(&state(&q, 0.0, Buttons::START)), None);
    f.tick(2080 * MS, Some(&state(&q, 0.0, Buttons::A)), None);
    assert_eq!(f.mode(), Mode::Damping);
    assert!(matches!(
        f.last_refusal(),
        Some(Refusal::NotInMode {
            input: Input::RunPolicy,
            mode: Mode::Damping
        })
    ));
    // Select+Start resets to ZeroTorque (pressed together, or Start while Select is held).
    f.tick(
        2100 * MS,
        Some(&state(&q, 0.0, Buttons::SELECT | Buttons::START)),
        None,
    );
    assert_eq!((f.mode(), f.damp_reason()), (Mode::ZeroTorque, None));
    f.tick(2110 * MS, Some(&upright(&q)), None); // release
    let t = to_hold(&mut f, &q);
    f.tick(t + MS, Some(&upright(&q)), None);
    f.tick(
        t + 2 * MS,
        Some(&state(&q, 0.0, Buttons::SELECT | Buttons::START)),
        None,
    );
    assert_eq!(
        f.mode(),
        Mode::Damping,
        "the same chord damps when not damping"
    );
    f.tick(t + 3 * MS, Some(&state(&q, 0.0, Buttons::SELECT)), None);
    f.tick(
        t + 4 * MS,
        Some(&state(&q, 0.0, Buttons::SELECT | Buttons::START)),
        None,
    );
    assert_eq!(f.mode(), Mode::ZeroTorque);
}

#[test]
fn rl_lab_combos_and_keyboard_map_to_the_same_inputs() {
    let mut f = fsm();
    f.tick(Duration::ZERO, Some(&state(&Q0, 0.0, Buttons::L2)), None);
    f.tick(MS, Some(&state(&Q0, 0.0, Buttons::L2 | Buttons::UP)), None);
    assert_eq!(f.mode(), Mode::MoveToDefault);
    tick_at(&mut f, 3000 * MS, &Q0);
    assert_eq!(f.mode(), Mode::Hold);
    f.tick(3001 * MS, Some(&state(&Q0, 0.0, Buttons::R1)), None);
    f.tick(
        3002 * MS,
        Some(&state(&Q0, 0.0, Buttons::R1 | Buttons::X)),
        None,
    );
    assert_eq!(f.mode(), Mode::RunPolicy);
    f.tick(3003 * MS, Some(&state(&Q0, 0.0, Buttons::L2)), None);
    f.tick(
        3004 * MS,
        Some(&state(&Q0, 0.0, Buttons::L2 | Buttons::B)),
        None,
    );
    assert_eq!(f.mode(), Mode::Damping);

    assert_eq!(Input::from_key('s'), Some(Input::MoveToDefault));
    assert_eq!(Input::from_key('P'), Some(Input::RunPolicy));
    assert_eq!(Input::from_key(' '), Some(Input::Damp));
    assert_eq!(Input::from_key('r'), Some(Input::Reset));
    assert_eq!(Input::from_key('x'), None);
    let mut f = fsm();
    f.input(Input::MoveToDefault);
    tick_at(&mut f, Duration::ZERO, &Q0);
    assert_eq!(f.mode(), Mode::MoveToDefault);
    tick_at(&mut f, 2000 * MS, &Q0);
    f.input(Input::RunPolicy);
    tick_at(&mut f, 2001 * MS, &Q0);
    assert_eq!(f.mode(), Mode::RunPolicy);
    // Damp outranks anything queued in the same tick.
    f.input(Input::Damp);
    f.input(Input::MoveToDefault);
    tick_at(&mut f, 2002 * MS, &Q0);
    assert_eq!(f.mode(), Mode::Damping);
    f.input(Input::Reset);
    tick_at(&mut f, 2003 * MS, &Q0);
    assert_eq!(f.mode(), Mode::ZeroTorque);
}

#[test]
fn cosine_interpolation() {
    let cfg = FsmConfig {
        interpolation: Interpolation::Cosine,
        move_duration: 4000 * MS,
        ..Default::default()
    };
    let mut f = Fsm::new(cfg).unwrap();
    f.tick(Duration::ZERO, Some(&state(&Q0, 0.0, Buttons::START)), None);
    let d = default_pos();
    for (t, s) in [
        (1000, 0.5 * (1.0 - (std::f32::consts::PI / 4.0).cos())),
        (2000, 0.5),
        (3000, 0.853_553_4),
    ] {
        let c = tick_at(&mut f, t * MS, &Q0);
        assert!(
            (c.motor_cmd[3].q - s * d[3]).abs() < 1e-5,
            "t={t}: {} vs {}",
            c.motor_cmd[3].q,
            s * d[3]
        );
    }
    assert_eq!(f.mode(), Mode::MoveToDefault);
    tick_at(&mut f, 4000 * MS, &Q0);
    assert_eq!(f.mode(), Mode::Hold);
}

#[test]
fn stale_state_damps() {
    let mut f = fsm();
    let t = to_hold(&mut f, &Q0);
    // Within the 100 ms timeout nothing happens.
    f.tick(t + 100 * MS, None, None);
    assert_eq!(f.mode(), Mode::Hold);
    f.tick(t + 101 * MS, None, None);
    assert_eq!(
        (f.mode(), f.damp_reason()),
        (Mode::Damping, Some(DampReason::StaleState))
    );
    // Stays damping even when states come back.
    tick_at(&mut f, t + 200 * MS, &Q0);
    assert_eq!(f.mode(), Mode::Damping);
    // ZeroTorque does not damp on a stale link, but refuses to start.
    let mut f = fsm();
    f.tick(Duration::ZERO, None, None);
    f.input(Input::MoveToDefault);
    f.tick(Duration::from_secs(5), None, None);
    assert_eq!(
        (f.mode(), f.last_refusal()),
        (Mode::ZeroTorque, Some(Refusal::NoFreshState))
    );
}

#[test]
fn crc_invalid_states_count_as_missing() {
    let mut f = fsm();
    let t = to_hold(&mut f, &Q0);
    let mut bad = upright(&Q0);
    bad.crc ^= 1;
    for k in 1..=20 {
        f.tick(t + k * 10 * MS, Some(&bad), None);
    }
    assert_eq!(
        (f.mode(), f.damp_reason()),
        (Mode::Damping, Some(DampReason::StaleState))
    );
    assert_eq!(f.stats().states_bad_crc, 20);
    // Buttons inside a bad-CRC state are ignored.
    let mut f = fsm();
    let mut s = state(&Q0, 0.0, Buttons::START);
    s.crc = 0;
    f.tick(Duration::ZERO, Some(&s), None);
    assert_eq!(f.mode(), Mode::ZeroTorque);
    // …unless the CRC check is switched off (Python unitree_mujoco sends no CRC).
    let mut f = Fsm::new(FsmConfig {
        require_crc: false,
        ..Default::default()
    })
    .unwrap();
    f.tick(Duration::ZERO, Some(&s), None);
    assert_eq!(f.mode(), Mode::MoveToDefault);
}

#[test]
fn tip_over_damps() {
    let mut f = fsm();
    let t = to_hold(&mut f, &Q0);
    f.tick(
        t + MS,
        Some(&state(&Q0, 55f32.to_radians(), Buttons::NONE)),
        None,
    );
    assert_eq!(f.mode(), Mode::Hold, "55° is inside the 60° limit");
    f.tick(
        t + 2 * MS,
        Some(&state(&Q0, 65f32.to_radians(), Buttons::NONE)),
        None,
    );
    assert_eq!(
        (f.mode(), f.damp_reason()),
        (Mode::Damping, Some(DampReason::TipOver))
    );
    // A configurable limit; a garbage quaternion counts as tipped.
    let mut f = Fsm::new(FsmConfig {
        tilt_limit_rad: 30f32.to_radians(),
        ..Default::default()
    })
    .unwrap();
    let t = to_hold(&mut f, &Q0);
    f.tick(
        t + MS,
        Some(&state(&Q0, 35f32.to_radians(), Buttons::NONE)),
        None,
    );
    assert_eq!(f.damp_reason(), Some(DampReason::TipOver));
    let mut f = fsm();
    let t = to_hold(&mut f, &Q0);
    let mut s = upright(&Q0);
    s.imu_state.quaternion = [f32::NAN, 0.0, 0.0, 0.0];
    s.set_crc();
    f.tick(t + MS, Some(&s), None);
    assert_eq!(f.damp_reason(), Some(DampReason::TipOver));
    // Lying down in ZeroTorque: Start is refused instead.
    let mut f = fsm();
    f.tick(Duration::ZERO, Some(&state(&Q0, 1.5, Buttons::START)), None);
    assert_eq!(
        (f.mode(), f.last_refusal()),
        (Mode::ZeroTorque, Some(Refusal::TippedOver))
    );
}

#[test]
fn projected_gravity_of_known_rotations() {
    let g = projected_gravity([1.0, 0.0, 0.0, 0.0]).unwrap();
    assert_eq!(g, [0.0, 0.0, -1.0]);
    // Pitched +90° about y: body x points to world −z, so gravity is along body +x.
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let g = projected_gravity([h, 0.0, h, 0.0]).unwrap();
    assert!(
        (g[0] - 1.0).abs() < 1e-6 && g[1].abs() < 1e-6 && g[2].abs() < 1e-6,
        "{g:?}"
    );
    // Rolled +90° about x: body y points up, so gravity is along body −y.
    let g = projected_gravity([h, h, 0.0, 0.0]).unwrap();
    assert!((g[1] + 1.0).abs() < 1e-6, "{g:?}");
    // Yaw does not change it; non-unit quaternions are normalised.
    let g = projected_gravity([0.0, 0.0, 0.0, 2.0]).unwrap();
    assert!((g[2] + 1.0).abs() < 1e-6, "{g:?}");
    assert!(projected_gravity([0.0; 4]).is_none());
}

#[test]
fn bad_policy_output_damps() {
    let d = default_pos();
    for (bad, reason) in [
        (
            {
                let mut a = d;
                a[7] = f32::NAN;
                a.to_vec()
            },
            DampReason::NonFiniteAction,
        ),
        (
            {
                let mut a = d;
                a[0] = f32::INFINITY;
                a.to_vec()
            },
            DampReason::NonFiniteAction,
        ),
        (d[..23].to_vec(), DampReason::ActionLength { got: 23 }),
    ] {
        let mut f = fsm();
        let t = to_hold(&mut f, &Q0);
        f.tick(t + MS, Some(&state(&Q0, 0.0, Buttons::A)), None);
        assert_eq!(f.mode(), Mode::RunPolicy);
        let c = *f.tick(t + 2 * MS, Some(&upright(&Q0)), Some(&bad));
        assert_eq!((f.mode(), f.damp_reason()), (Mode::Damping, Some(reason)));
        assert!(
            c.motor_cmd.iter().all(|m| m.q.is_finite() && m.kp == 0.0),
            "the NaN never reaches the command"
        );
    }
}

#[test]
fn targets_are_clamped_to_joint_limits() {
    let mut f = fsm();
    let t = to_hold(&mut f, &Q0);
    f.tick(t + MS, Some(&state(&Q0, 0.0, Buttons::A)), None);
    // RunPolicy: a wild output is clamped to the joint limits widened by 2·effort/kp (the range
    // whose clamp leaves training's PD torque unchanged); a target just past a joint limit, as a
    // gripping policy sets, passes.
    let wild: [f32; 29] = std::array::from_fn(|j| if j % 2 == 0 { 100.0 } else { -100.0 });
    let c = *f.tick(t + 2 * MS, Some(&upright(&Q0)), Some(&wild));
    let (lim, kp) = (joint_limits_rad(), PD_GAINS.map(|g| g.kp));
    for j in 0..29 {
        let (lo, hi) = lim[j];
        let m = 2.0 * JOINT_MOTORS[j].effort_limit_nm() / kp[j];
        let want = if j % 2 == 0 {
            (hi + m) as f32
        } else {
            (lo - m) as f32
        };
        assert_eq!(c.motor_cmd[j].q, want, "joint {j}");
        assert!(m > 0.1, "joint {j}: margin {m} rad");
    }
    let past: [f32; 29] = std::array::from_fn(|j| (lim[j].1 + 0.05) as f32);
    let c = *f.tick(t + 3 * MS, Some(&upright(&Q0)), Some(&past));
    for j in 0..29 {
        assert_eq!(c.motor_cmd[j].q, past[j], "joint {j}");
    }
    // MoveToDefault from a measured pose outside the range starts at the limit.
    let mut f = fsm();
    let mut q = Q0;
    q[5] = 0.5; // left ankle roll limit is ±0.2618
    f.tick(Duration::ZERO, Some(&state(&q, 0.0, Buttons::START)), None);
    let c = tick_at(&mut f, MS, &q);
    assert_eq!(c.motor_cmd[5].q, joint_limits_rad()[5].1 as f32);
}

#[test]
fn other_publisher_on_lowcmd_blocks_start() {
    let mut f = fsm();
    f.set_other_publishers(1);
    f.tick(Duration::ZERO, Some(&state(&Q0, 0.0, Buttons::START)), None);
    assert_eq!(
        (f.mode(), f.last_refusal()),
        (Mode::ZeroTorque, Some(Refusal::OtherPublishers(1)))
    );
    let c = tick_at(&mut f, MS, &Q0);
    assert!(c.motor_cmd.iter().all(|m| m.kp == 0.0 && m.kd == 0.0));
    f.set_other_publishers(0);
    f.tick(2 * MS, Some(&state(&Q0, 0.0, Buttons::START)), None);
    assert_eq!((f.mode(), f.last_refusal()), (Mode::MoveToDefault, None));
}

#[test]
fn config_is_validated() {
    let cases: [(FsmConfig, &str); 4] = [
        (
            FsmConfig {
                move_duration: Duration::ZERO,
                ..Default::default()
            },
            "move_duration",
        ),
        (
            FsmConfig {
                tilt_limit_rad: 0.0,
                ..Default::default()
            },
            "tilt_limit_rad",
        ),
        (
            FsmConfig {
                damping_kd: f32::NAN,
                ..Default::default()
            },
            "damping_kd",
        ),
        (
            {
                let mut c = FsmConfig::default();
                c.default_pos[5] = 1.0;
                c
            },
            "default_pos",
        ),
    ];
    for (cfg, field) in cases {
        match Fsm::new(cfg) {
            Err(e @ DeployError::Config { .. }) => assert!(e.to_string().contains(field), "{e}"),
            Err(e) => panic!("{e}"),
            Ok(_) => panic!("{field} accepted"),
        }
    }
}

#[test]
fn controller_over_loopback_with_manual_clock() {
    let (transport, robot) = loopback();
    let clock = ManualClock::new();
    let mut ctl = Controller::new(fsm(), transport, clock.clone());
    assert_eq!(ctl.step(None, None).unwrap(), Mode::ZeroTorque);
    assert_eq!(
        robot.cmds_received(),
        0,
        "nothing is sent before the first valid state"
    );
    assert_eq!((ctl.published(), ctl.withheld()), (0, 1));

    robot.set_other_publishers(2);
    robot.send_state(&state(&Q0, 0.0, Buttons::START));
    assert_eq!(
        ctl.step(None, None).unwrap(),
        Mode::ZeroTorque,
        "someone else is on rt/lowcmd"
    );
    robot.set_other_publishers(0);
    robot.send_state(&upright(&Q0));
    ctl.step(None, None).unwrap();
    robot.send_state(&state(&Q0, 0.0, Buttons::START));
    assert_eq!(ctl.step(None, None).unwrap(), Mode::MoveToDefault);
    for _ in 0..1000 {
        clock.advance(2 * MS);
        robot.send_state(&upright(&Q0));
        ctl.step(None, None).unwrap();
    }
    assert_eq!(ctl.fsm.mode(), Mode::Hold);
    let cmd = robot.last_cmd().unwrap();
    assert_eq!(
        cmd.crc,
        cmd.compute_crc(),
        "the robot receives a valid CRC over CDR"
    );
    assert_eq!(cmd.mode_machine, 5);
    assert_eq!(cmd.motor_cmd[3].q, default_pos()[3]);
    // The link goes quiet: the clock alone drives the stale-state rule.
    clock.advance(50 * MS);
    assert_eq!(ctl.step(None, None).unwrap(), Mode::Hold);
    clock.advance(60 * MS);
    assert_eq!(
        ctl.step(Some(Input::RunPolicy), None).unwrap(),
        Mode::Damping
    );
    assert_eq!(robot.last_cmd().unwrap().motor_cmd[0].kd, 8.0);
}

#[test]
fn nothing_is_sent_before_a_valid_state_and_the_first_command_echoes_its_mode_machine() {
    let (transport, robot) = loopback();
    let clock = ManualClock::new();
    let mut ctl = Controller::new(fsm(), transport, clock.clone());
    // No state at all, then a state with a wrong CRC: nothing goes out.
    for _ in 0..3 {
        clock.advance(2 * MS);
        ctl.step(None, None).unwrap();
    }
    let mut bad = upright(&Q0);
    bad.crc ^= 1;
    robot.send_state(&bad);
    ctl.step(Some(Input::Damp), None).unwrap();
    assert_eq!(
        robot.cmds_received(),
        0,
        "no command before a valid state, whatever the mode"
    );
    assert!(!ctl.fsm.has_valid_state());
    assert_eq!((ctl.published(), ctl.withheld()), (0, 4));
    // The first valid state: from this tick on every command goes out, with mode_machine 5.
    robot.send_state(&upright(&Q0));
    ctl.step(None, None).unwrap();
    assert!(ctl.fsm.has_valid_state());
    assert_eq!(ctl.fsm.mode_machine(), 5);
    assert_eq!(robot.cmds_received(), 1);
    assert_eq!(robot.last_cmd().unwrap().mode_machine, 5);
    // A later silence does not stop publishing (the FSM damps on a stale state instead).
    clock.advance(500 * MS);
    ctl.step(None, None).unwrap();
    assert_eq!((robot.cmds_received(), ctl.published()), (2, 2));
}

#[test]
fn each_refusal_is_reported_once_with_its_reason() {
    let mut f = fsm();
    // RunPolicy in ZeroTorque: wrong mode.
    f.input(Input::RunPolicy);
    tick_at(&mut f, MS, &Q0);
    let (input, why) = f.take_refusal().expect("refused");
    assert_eq!(input, Input::RunPolicy);
    assert_eq!(
        why,
        Refusal::NotInMode {
            input: Input::RunPolicy,
            mode: Mode::ZeroTorque
        }
    );
    assert!(
        why.to_string().contains("does not apply in ZeroTorque")
            && why.to_string().contains("Hold"),
        "{why}"
    );
    assert_eq!(f.take_refusal(), None, "reported once");
    tick_at(&mut f, 2 * MS, &Q0);
    assert_eq!(f.take_refusal(), None, "no new refusal on a quiet tick");
    // Another writer on rt/lowcmd.
    f.set_other_publishers(1);
    f.input(Input::MoveToDefault);
    tick_at(&mut f, 3 * MS, &Q0);
    let (input, why) = f.take_refusal().unwrap();
    assert_eq!(
        (input, why),
        (Input::MoveToDefault, Refusal::OtherPublishers(1))
    );
    assert!(
        why.to_string().contains("other writer(s) on rt/lowcmd"),
        "{why}"
    );
    f.set_other_publishers(0);
    // No fresh state: the last one is 200 ms old.
    f.input(Input::MoveToDefault);
    f.tick(203 * MS, None, None);
    let (_, why) = f.take_refusal().unwrap();
    assert_eq!(why, Refusal::NoFreshState);
    assert!(why.to_string().contains("no valid rt/lowstate"), "{why}");
    // Tipped over.
    f.input(Input::MoveToDefault);
    f.tick(204 * MS, Some(&state(&Q0, 1.2, Buttons::NONE)), None);
    assert_eq!(f.take_refusal().map(|r| r.1), Some(Refusal::TippedOver));
    assert_eq!(f.stats().refusals, 4);
    // An accepted input is not a refusal.
    f.input(Input::MoveToDefault);
    tick_at(&mut f, 205 * MS, &Q0);
    assert_eq!((f.mode(), f.take_refusal()), (Mode::MoveToDefault, None));
}

/// `FsmConfig::with_pose_and_gains` derives RunPolicy's clamp from the gains it commands: the
/// defaults from the robot's, and twice the stiffness halves the widening (`2·effort/kp`), by
/// hand value on joint 0.
#[test]
fn the_policy_target_clamp_follows_the_gains_the_fsm_commands() {
    let kp = PD_GAINS.map(|g| g.kp);
    let kd = PD_GAINS.map(|g| g.kd);
    assert_eq!(
        FsmConfig::with_pose_and_gains(&DEFAULT_JOINT_POS, &kp, &kd),
        FsmConfig::default()
    );
    let stiff = FsmConfig::with_pose_and_gains(&DEFAULT_JOINT_POS, &kp.map(|k| 2.0 * k), &kd);
    stiff.validate().unwrap();
    assert_eq!(stiff.kp[0], (2.0 * kp[0]) as f32);
    let (lo, hi) = joint_limits_rad()[0];
    let m = 2.0 * JOINT_MOTORS[0].effort_limit_nm() / (2.0 * kp[0]);
    assert_eq!(
        stiff.policy_target_limits[0],
        ((lo - m) as f32, (hi + m) as f32)
    );
    let (dlo, dhi) = FsmConfig::default().policy_target_limits[0];
    assert!(stiff.policy_target_limits[0].0 > dlo && stiff.policy_target_limits[0].1 < dhi);
}
