//! The sim-to-real contract: on the real `default` task (observation noise and randomization
//! off), the runtime fed the raw robot state assembles the env's `policy` row element for element
//! and produces the training-side policy's targets.
//!
//! The raw state (encoder q and dq, pelvis IMU orientation and body-frame angular velocity) is
//! read from the simulator through `Env::raw_robot_state`, as a real G1 reports it. Checked:
//! gravity projection, the history ring, the previous actions, the reference table (phase,
//! future joints and keypoints in the reference frame, contact positions and masks, point
//! clouds), normalization, network and action mapping, and the episode resets.

use std::sync::Arc;

use haic_core::robot::{NUM_ACTIONS, NUM_JOINTS};
use haic_deploy::{PolicyArtifact, PolicyRuntime, RobotState};
use haic_env::{TaskSpec, VecEnv};
use haic_nn::{Activation, Mlp, Rng, RunningNorm, Tape};

const NOISE_OFF: &str = r#"
extends = "base"
clip = "embedded:default"
[observation]
noise_ang_vel = 0.0
noise_gravity = 0.0
noise_joint_pos = 0.0
noise_joint_vel = 0.0
noise_contact_pos = 0.0
noise_object_state = 0.0
[events]
randomize = false
push = false
"#;

#[test]
fn runtime_reproduces_the_env_observation_and_the_training_targets() {
    let cfg = haic_env::config::from_toml("contract_test.toml", NOISE_OFF).unwrap();
    assert_eq!(cfg.observation.noise_joint_pos, 0.0);
    assert!(!cfg.events.randomize && !cfg.events.push);
    let clip =
        haic_env::spec::load_clip("default", &cfg.clip, &haic_env::spec::default_data_root())
            .unwrap();
    let spec = Arc::new(TaskSpec::new("default", cfg, clip.clone()).unwrap());
    // What the artifact needs from the task: the adapter `haic export` uses.
    let desc = spec.task_description();
    // The contract's layout is the env's.
    assert_eq!(desc.policy_terms(), spec.layout.policy.terms);
    let dim = spec.layout.policy.dim();

    // A random actor and a normalizer with nonzero statistics.
    let mut rng = Rng::new(42);
    let actor = Mlp::new(
        &[dim, 512, 256, 256, NUM_ACTIONS],
        Activation::Elu,
        Activation::Identity,
        &mut rng,
    )
    .unwrap();
    let mut normz = RunningNorm::new(dim).with_eps(1e-2).with_clip(Some(5.0));
    let mut v = VecEnv::new(spec.clone(), 1, 3, 1).unwrap();
    v.reset_all(Some(0));
    {
        // Statistics from a few observations of the real task (plus spread so no std is 0).
        let mut batch = v.policy.clone();
        for k in 0..dim {
            batch.push(v.policy[k] + 0.1 + 0.001 * k as f32);
        }
        normz.update(&batch);
    }
    let artifact = PolicyArtifact::build(&desc, &clip, &actor, Some(&normz)).unwrap();
    // Through the file format, as on the robot.
    let artifact =
        PolicyArtifact::from_checkpoint(&artifact.to_checkpoint().unwrap(), "contract.haic")
            .unwrap();
    let mut rt = PolicyRuntime::new(&artifact).unwrap();
    rt.reset(0);

    let mut tape = Tape::new(1);
    let (mut worst_obs, mut worst_tgt) = (0f64, 0f64);
    let mut resets = 0;
    // The default clip has 300 frames: 320 steps include the time-out at its end and the reset.
    let steps = 320;
    for step in 0..steps {
        let frame = v.envs_mut()[0].frame();
        let row = v.policy[..dim].to_vec();
        let (q, dq, imu_quat, gyro) = v.envs_mut()[0].raw_robot_state();
        let st = RobotState {
            q,
            dq,
            imu_quat,
            gyro,
        };
        assert_eq!(rt.frame(), frame, "runtime frame counter at step {step}");
        let targets = *rt.tick_next(&st);
        // The assembled observation is the env's row.
        for (i, (a, b)) in rt.observation().iter().zip(&row).enumerate() {
            let d = (*a as f64 - *b as f64).abs();
            let term = {
                let mut off = 0;
                spec.layout.policy.terms.iter().find(|t| {
                    off += t.size;
                    i < off
                })
            };
            assert!(
                d <= 1e-5,
                "step {step} (frame {frame}) element {i} ({}): runtime {a} vs env {b}",
                term.unwrap().name
            );
            worst_obs = worst_obs.max(d);
        }
        // The training side: normalize the env row, forward the same Mlp, map with ActionMap.
        let mut x = row.clone();
        normz.normalize(&mut x);
        let y = actor.forward(&mut tape, &x, 1).to_vec();
        let mut want = [0.0; NUM_JOINTS];
        spec.action_map.targets(&y, &st.q, &mut want);
        for j in 0..NUM_JOINTS {
            let d = (targets[j] - want[j]).abs();
            assert!(
                d <= 1e-5,
                "step {step} joint {j}: runtime {} vs training {}",
                targets[j],
                want[j]
            );
            worst_tgt = worst_tgt.max(d);
        }
        let action: Vec<f32> = rt.action().to_vec();
        v.step(&action).unwrap();
        if v.terminated[0] != 0 || v.time_outs[0] != 0 {
            resets += 1;
            rt.reset(v.envs_mut()[0].frame());
        }
    }
    eprintln!("{steps} steps, {resets} episode resets: worst |obs − env| = {worst_obs:e}, worst |targets − training| = {worst_tgt:e}");
    assert!(resets >= 1, "the run should cross an episode reset");
}
