//! The policy artifact (round trip, validation errors) and the runtime's observation assembly,
//! normalization, network and target mapping on a synthetic task.

#![allow(clippy::needless_range_loop)] // lockstep indexing of [29] arrays

mod fixture;

use haic_core::contract::HISTORY_RING;
use haic_core::robot::{ACTION_JOINTS, DEFAULT_JOINT_POS, NUM_ACTIONS, NUM_JOINTS};
use haic_deploy::artifact::{build_reference_table, ArtifactError, PolicyArtifact};
use haic_deploy::{PolicyRuntime, RobotState};
use haic_nn::Tape;

fn state(k: usize) -> RobotState {
    let mut s = RobotState::default();
    for j in 0..NUM_JOINTS {
        s.q[j] = DEFAULT_JOINT_POS[j] + 0.01 * (k as f64 + j as f64 * 0.3).sin();
        s.dq[j] = 0.1 * (k as f64 * 0.7 + j as f64).cos();
    }
    s.gyro = [0.1, -0.2, 0.05 * k as f64];
    let a: f64 = 0.05;
    s.imu_quat = [(a / 2.0).cos(), (a / 2.0).sin(), 0.0, 0.0]; // 0.05 rad roll
    s
}

#[test]
fn artifact_round_trips_through_a_file() {
    let a = fixture::artifact(&[32, 16]);
    let dir = std::env::temp_dir().join(format!("haic_deploy_rt_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("policy.haic");
    a.save(&p).unwrap();
    let b = PolicyArtifact::load(&p).unwrap();
    assert_eq!(a, b);
    assert_eq!(b.contract.reference.frames, fixture::FRAMES);
    assert_eq!(b.contract.reference.static_dim, 384);
    assert_eq!(
        b.policy_dim(),
        b.contract
            .observation
            .terms
            .iter()
            .map(|t| t.size)
            .sum::<usize>()
    );
    // A flipped byte is caught by the checksum, and the error names the file.
    let mut bytes = std::fs::read(&p).unwrap();
    let n = bytes.len();
    bytes[n / 2] ^= 0x40;
    std::fs::write(&p, &bytes).unwrap();
    let e = PolicyArtifact::load(&p).unwrap_err().to_string();
    assert!(e.contains("policy.haic"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

fn reload_err(a: &PolicyArtifact) -> String {
    let c = a.to_checkpoint().unwrap();
    match PolicyArtifact::from_checkpoint(&c, "bad.haic") {
        Err(e @ ArtifactError::Contract { .. }) => e.to_string(),
        Err(e) => panic!("expected a contract error, got {e}"),
        Ok(_) => panic!("accepted"),
    }
}

#[test]
fn loading_refuses_contracts_this_build_cannot_run() {
    let good = fixture::artifact(&[8]);
    let mut a = good.clone();
    a.contract.joint_names.swap(0, 1);
    let e = reload_err(&a);
    assert!(
        e.contains("bad.haic") && e.contains("joint_names") && e.contains("left_hip_pitch_joint"),
        "{e}"
    );

    let mut a = good.clone();
    a.contract.format_version = 99;
    let e = reload_err(&a);
    assert!(
        e.contains("format_version") && e.contains("expected 1") && e.contains("99"),
        "{e}"
    );

    let mut a = good.clone();
    a.contract.control_hz = 100.0;
    assert!(reload_err(&a).contains("control_hz"));

    let mut a = good.clone();
    a.contract.action_joints[0] = 19;
    assert!(reload_err(&a).contains("action_joints"));

    let mut a = good.clone();
    a.contract.kp.pop();
    let e = reload_err(&a);
    assert!(e.contains("`kp`") && e.contains("29 values"), "{e}");

    let mut a = good.clone();
    a.contract.observation.terms[2].size += 1;
    let e = reload_err(&a);
    assert!(
        e.contains("observation.terms[2]") && e.contains("joint_pos_history"),
        "{e}"
    );

    let mut a = good.clone();
    a.contract.observation.terms[5].name = "phase".into();
    let e = reload_err(&a);
    assert!(
        e.contains("observation.terms[5]") && e.contains("ref_phase"),
        "{e}"
    );

    let mut a = good.clone();
    a.contract.history.history_ring = 8;
    assert!(reload_err(&a).contains("history.history_ring"));

    let mut a = good.clone();
    a.contract.network.hidden_activation = "tanh".into();
    assert!(reload_err(&a).contains("activation"));

    let mut a = good.clone();
    a.contract.normalizer.as_mut().unwrap().eps = 0.5;
    assert!(reload_err(&a).contains("normalizer"));

    let mut a = good.clone();
    a.contract.format = "onnx".into();
    assert!(reload_err(&a).contains("`format`"));
}

#[test]
fn runtime_assembles_the_observation_and_maps_the_actions() {
    let a = fixture::artifact(&[32, 16]);
    let mut rt = PolicyRuntime::new(&a).unwrap();
    let off = a.contract.observation.reference_offset;
    let table = build_reference_table(
        &fixture::clip(),
        &fixture::task().reference,
        &DEFAULT_JOINT_POS,
    )
    .unwrap();
    assert_eq!(table, a.reference);
    let mut tape = Tape::new(1);
    let mut states = Vec::new();
    let mut actions: Vec<[f32; NUM_ACTIONS]> = Vec::new();
    rt.reset(3);
    for k in 0..12 {
        let s = state(k);
        states.push(s);
        let targets = *rt.tick_next(&s);
        let obs = rt.observation().to_vec();
        assert_eq!(obs.len(), a.policy_dim());
        // Proprioception.
        assert_eq!(&obs[..3], &s.gyro.map(|v| v as f32));
        let g = [0.0, -(0.05f64).sin(), -(0.05f64).cos()];
        for i in 0..3 {
            assert!(
                (obs[3 + i] as f64 - g[i]).abs() < 1e-6,
                "gravity {i}: {} vs {}",
                obs[3 + i],
                g[i]
            );
        }
        for (n, &h) in [0usize, 1, 2, 3, 4, 8].iter().enumerate() {
            let back = states[k.saturating_sub(h.min(HISTORY_RING - 1))];
            for j in 0..NUM_JOINTS {
                assert_eq!(
                    obs[6 + n * 29 + j],
                    (back.q[j] - DEFAULT_JOINT_POS[j]) as f32,
                    "history {h} joint {j} at tick {k}"
                );
            }
        }
        let jv = 6 + 6 * 29;
        assert_eq!(&obs[jv..jv + 29], &s.dq.map(|v| v as f32)[..]);
        for p in 0..3 {
            let want = if k > p {
                actions[k - 1 - p]
            } else {
                [0.0; NUM_ACTIONS]
            };
            assert_eq!(
                &obs[jv + 29 + p * 23..jv + 29 + (p + 1) * 23],
                &want[..],
                "prev action {p} at tick {k}"
            );
        }
        // Reference row of frame 3 + k, then the point cloud.
        assert_eq!(&obs[off..off + a.reference.dim], a.reference.row(3 + k));
        assert_eq!(&obs[off + a.reference.dim..], &a.reference.static_part[..]);
        // Network on the normalized observation, then the default-offset mapping.
        let mut x = obs.clone();
        a.norm.as_ref().unwrap().normalize(&mut x);
        assert_eq!(rt.normalized_observation(), &x[..]);
        let y = a.actor.forward(&mut tape, &x, 1).to_vec();
        for i in 0..NUM_ACTIONS {
            assert!(
                (y[i] - rt.action()[i]).abs() < 1e-5,
                "action {i}: {} vs {}",
                y[i],
                rt.action()[i]
            );
        }
        let scale = &a.contract.action_scale;
        for (i, &j) in ACTION_JOINTS.iter().enumerate() {
            assert!(
                (targets[j] - (DEFAULT_JOINT_POS[j] + scale[i] * rt.action()[i] as f64)).abs()
                    < 1e-12
            );
        }
        for j in [19, 20, 21, 26, 27, 28] {
            assert_eq!(
                targets[j], DEFAULT_JOINT_POS[j],
                "wrist {j} stays at default"
            );
        }
        actions.push(*rt.action());
    }
    assert_eq!(rt.frame(), 15);
    // The frame is held at the clip's last frame.
    rt.reset(fixture::FRAMES + 5);
    assert_eq!(rt.frame(), fixture::FRAMES - 1);
    rt.tick_next(&state(0));
    assert_eq!(rt.frame(), fixture::FRAMES - 1);
    // After a reset the history is refilled and previous actions are zero.
    rt.reset(0);
    rt.tick(&state(5), 0);
    let obs = rt.observation();
    assert!(obs[6 + 6 * 29 + 29..6 + 6 * 29 + 29 + 69]
        .iter()
        .all(|&v| v == 0.0));
    for n in 1..6 {
        assert_eq!(&obs[6..6 + 29], &obs[6 + n * 29..6 + (n + 1) * 29]);
    }
}

#[test]
fn a_non_finite_action_gives_nan_targets_and_a_zero_previous_action() {
    let a = fixture::artifact(&[8]);
    let mut rt = PolicyRuntime::new(&a).unwrap();
    let mut s = state(0);
    s.dq[3] = f64::NAN;
    let t = *rt.tick(&s, 0);
    assert!(ACTION_JOINTS.iter().all(|&j| t[j].is_nan()), "{t:?}");
    assert!(rt.action().iter().any(|v| !v.is_finite()));
    rt.tick(&state(1), 1);
    let jv = 6 + 6 * 29;
    assert!(rt.observation()[jv + 29..jv + 29 + 23]
        .iter()
        .all(|&v| v == 0.0));
    assert!(rt.targets().iter().all(|v| v.is_finite()));
}

#[test]
fn residual_mapping_adds_to_the_measured_position() {
    let mut t = fixture::task();
    t.action_mapping = haic_core::contract::ActionMapping::Residual;
    let dim: usize = t.policy_terms().iter().map(|x| x.size).sum();
    let (actor, norm) = fixture::nets(dim, &[8], 3);
    let a = PolicyArtifact::build(&t, &fixture::clip(), &actor, Some(&norm)).unwrap();
    let mut rt = PolicyRuntime::new(&a).unwrap();
    let s = state(2);
    let targets = *rt.tick(&s, 0);
    for (i, &j) in ACTION_JOINTS.iter().enumerate() {
        assert!(
            (targets[j] - (s.q[j] + a.contract.action_scale[i] * rt.action()[i] as f64)).abs()
                < 1e-12
        );
    }
    let cfg = rt.fsm_config();
    assert_eq!(cfg.default_pos, DEFAULT_JOINT_POS.map(|v| v as f32));
    cfg.validate().unwrap();
}

#[test]
fn low_state_ticks_use_the_motor_slots_and_the_imu() {
    let a = fixture::artifact(&[8]);
    let mut rt = PolicyRuntime::new(&a).unwrap();
    let mut ls = haic_deploy::LowState::default();
    for j in 0..NUM_JOINTS {
        ls.motor_state[j].q = DEFAULT_JOINT_POS[j] as f32 + 0.1;
        ls.motor_state[j].dq = j as f32;
    }
    ls.motor_state[30].q = 9.0; // beyond the 29 joints: ignored
    ls.imu_state.quaternion = [1.0, 0.0, 0.0, 0.0];
    ls.imu_state.gyroscope = [0.5, 0.25, -0.125];
    let mut out = [0f32; NUM_JOINTS];
    rt.tick_low_state(&ls, &mut out);
    let obs = rt.observation();
    assert_eq!(&obs[..6], &[0.5, 0.25, -0.125, 0.0, 0.0, -1.0]);
    assert!((obs[6] - 0.1).abs() < 1e-6);
    assert_eq!(obs[6 + 6 * 29 + 28], 28.0);
    assert_eq!(rt.frame(), 1);
    for j in 0..NUM_JOINTS {
        assert_eq!(out[j], rt.targets()[j] as f32);
    }
}

/// A student artifact survives its file format bit for bit, its runtime acts through the world
/// model (the state estimate changes with the observation), and a spec that disagrees with its
/// networks is refused naming the field.
#[test]
fn a_student_artifact_round_trips_and_its_world_model_acts() {
    let a = fixture::student_artifact(&[32]);
    let back =
        PolicyArtifact::from_checkpoint(&a.to_checkpoint().unwrap(), "student.haic").unwrap();
    assert_eq!(back, a);
    let mut rt = PolicyRuntime::new(&back).unwrap();
    let mut s = RobotState {
        q: haic_core::robot::DEFAULT_JOINT_POS,
        ..Default::default()
    };
    rt.tick(&s, 0);
    let s0 = rt.state_estimate().unwrap().to_vec();
    assert_eq!(s0.len(), 42);
    s.q[3] += 0.3;
    s.gyro = [0.5, -0.2, 0.1];
    rt.tick(&s, 1);
    assert_ne!(rt.state_estimate().unwrap(), &s0[..]);
    assert!(rt.action().iter().all(|x| x.is_finite()));
    let mut bad = a.clone();
    bad.contract.student.as_mut().unwrap().latent_dim = 31;
    let e = bad.validate("s.haic").unwrap_err().to_string();
    assert!(e.contains("s.haic") && e.contains("student"), "{e}");
    let mut bad = a.clone();
    bad.student = None;
    let e = bad.validate("s.haic").unwrap_err().to_string();
    assert!(e.contains("student.* tensors"), "{e}");
}
