//! The bridge's motor law at its own physics rate: a kd sweep on every joint stays calm (no joint
//! at its torque limit, no step-to-step torque sign flips), where the same law once per 5 ms step
//! flails; and a MuJoCo instability stops the bridge's loop with an error and a count.
#![allow(clippy::needless_range_loop)]

use std::sync::atomic::{AtomicBool, Ordering};

use haic_bridge::{
    kd_bound, run_bridge_on, BridgeConfig, BridgeError, BridgeMonitor, SimBridge, SimConfig,
    BRIDGE_PHYSICS_DT_S,
};
use haic_core::robot::{DEFAULT_JOINT_POS, JOINT_MOTORS, JOINT_NAMES, NUM_JOINTS};
use haic_deploy::{loopback, LowCmd, ManualClock, MotorCmd};
use haic_sim::SimError;

/// What one damping run showed, per joint.
struct Run {
    /// Largest |τ| / effort limit over the run.
    peak: [f64; NUM_JOINTS],
    /// Physics steps at the torque limit.
    saturated: [u32; NUM_JOINTS],
    /// Consecutive physics steps whose torques had opposite signs, both above 1 % of the limit.
    flips: [u32; NUM_JOINTS],
}

/// The hoisted robot released at rest from the default pose (bent knees and elbows: gravity
/// moves every limb), kp = 0 and kd = `kd[j]` on every joint, for `seconds`; one bridge step =
/// one physics step of `dt_s`, so every applied torque is seen.
fn damping_run(dt_s: f64, kd: [f64; NUM_JOINTS], seconds: f64) -> Run {
    let cfg = SimConfig {
        physics_dt_s: dt_s,
        substeps: 1,
        initial_joint_pos: DEFAULT_JOINT_POS,
        ..SimConfig::default()
    };
    let mut b = SimBridge::new(&cfg).unwrap();
    let mut c = LowCmd::default();
    for j in 0..NUM_JOINTS {
        c.motor_cmd[j] = MotorCmd {
            mode: 1,
            kd: kd[j] as f32,
            ..MotorCmd::ZERO
        };
    }
    c.set_crc();
    assert!(b.accept_cmd(&c));
    let limit = JOINT_MOTORS.map(|m| m.effort_limit_nm());
    let mut r = Run {
        peak: [0.0; NUM_JOINTS],
        saturated: [0; NUM_JOINTS],
        flips: [0; NUM_JOINTS],
    };
    let mut prev = [0.0; NUM_JOINTS];
    for _ in 0..(seconds / dt_s).round() as usize {
        b.step().unwrap();
        let t = *b.torques();
        for j in 0..NUM_JOINTS {
            let x = t[j] / limit[j];
            r.peak[j] = r.peak[j].max(x.abs());
            if x.abs() >= 0.999 {
                r.saturated[j] += 1;
            }
            if t[j] * prev[j] < 0.0 && x.abs() > 0.01 && (prev[j] / limit[j]).abs() > 0.01 {
                r.flips[j] += 1;
            }
        }
        prev = t;
    }
    r
}

#[test]
fn damping_sweep_is_calm_on_every_joint() {
    let dt = BRIDGE_PHYSICS_DT_S;
    let bound = kd_bound(dt);
    let cases: [(&str, [f64; NUM_JOINTS]); 4] = [
        ("kd 1", [1.0; NUM_JOINTS]),
        ("kd 3", [3.0; NUM_JOINTS]),
        ("kd 8", [8.0; NUM_JOINTS]),
        ("kd = a_j/dt (the bound)", bound),
    ];
    for (name, kd) in cases {
        let r = damping_run(dt, kd, 1.0);
        let worst = (0..NUM_JOINTS)
            .max_by(|&a, &b| r.peak[a].total_cmp(&r.peak[b]))
            .unwrap();
        eprintln!(
            "{name} at {:.2} ms: peak |τ|/limit {:.3} ({}), saturated steps {}, sign flips {}",
            dt * 1e3,
            r.peak[worst],
            JOINT_NAMES[worst],
            r.saturated.iter().sum::<u32>(),
            r.flips.iter().sum::<u32>()
        );
        for j in 0..NUM_JOINTS {
            assert_eq!(
                r.saturated[j], 0,
                "{name}: {} at its torque limit for {} steps",
                JOINT_NAMES[j], r.saturated[j]
            );
            // A physical swing may reverse a few times in a second; the numerical instability
            // reverses every step.
            assert!(
                r.flips[j] <= 4,
                "{name}: {} torque changed sign {} times in 1 s",
                JOINT_NAMES[j],
                r.flips[j]
            );
        }
    }
}

#[test]
fn the_same_law_once_per_5_ms_step_flails_at_deploy_damping() {
    // The bridge as it was (one motor-law evaluation per 200 Hz physics step): kd = 8 is far
    // above a_j/dt = 0.72 on the arms. Checks that the sweep's criteria do catch the instability.
    let r = damping_run(0.005, [8.0; NUM_JOINTS], 1.0);
    let bad = (0..NUM_JOINTS)
        .filter(|&j| r.saturated[j] > 0 && r.flips[j] > 20)
        .count();
    eprintln!(
        "kd 8 at 5 ms: {bad} joints saturate and flip sign; flips {:?}",
        r.flips
    );
    assert!(
        bad >= 10,
        "expected most arm and wrist joints to flail, {bad} did"
    );
    assert!(kd_bound(0.005).iter().any(|&k| k < 1.0));
}

#[test]
fn kd_bound_follows_the_armature() {
    let b = kd_bound(0.000_25);
    for j in 0..NUM_JOINTS {
        assert!((b[j] - JOINT_MOTORS[j].armature() / 0.000_25).abs() < 1e-9);
    }
    let min = b.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(
        (min - 14.44).abs() < 0.01 && min > 10.0,
        "lightest armature (5020): {min}"
    );
}

#[test]
fn an_instability_stops_the_bridge_loop_with_an_error_and_a_count() {
    let mut b = SimBridge::new(&SimConfig::default()).unwrap();
    let (_transport, mut robot) = loopback();
    let cfg = BridgeConfig {
        realtime: false,
        max_steps: Some(20),
        ..Default::default()
    };
    let monitor = BridgeMonitor::default();
    let stop = AtomicBool::new(false);
    run_bridge_on(
        &mut b,
        &mut robot,
        &ManualClock::new(),
        &cfg,
        &stop,
        &monitor,
    )
    .unwrap();
    let t = b.time_s();
    // 1e13 N on the pelvis: MuJoCo's QACC warning and its reset in the next physics step.
    let pelvis = b.sim.scene.robot.pelvis;
    b.sim.data.xfrc_applied_mut()[pelvis][0] = 1e13;
    let e = run_bridge_on(
        &mut b,
        &mut robot,
        &ManualClock::new(),
        &cfg,
        &stop,
        &monitor,
    )
    .unwrap_err();
    let msg = e.to_string();
    eprintln!("{msg}");
    match &e {
        BridgeError::Sim(SimError::Unstable { warning, time_s }) => {
            assert!(warning.reset() && warning.bad_qacc >= 1, "{warning:?}");
            assert!(
                (time_s - t).abs() < 1e-9,
                "in the first physics step after t = {t}: {time_s}"
            );
        }
        other => panic!("expected an instability, got {other:?}"),
    }
    assert!(msg.contains("unstable") && msg.contains("QACC"), "{msg}");
    assert_eq!(b.stats().sim_unstable, 1);
    assert_eq!(
        monitor.sim_unstable.load(Ordering::Relaxed),
        1,
        "counted for the summary"
    );
    assert_eq!(
        b.stats().steps,
        20,
        "the failed step is not counted as taken"
    );
}
