//! `Env::step_external` (sim2sim's judge): given the state another simulator reached, it ends the
//! control step as `Env::step` does — the same observation from the same state and action, and
//! the env's fall rule on a fallen state.

use std::sync::Arc;

use haic_env::spec::default_data_root;
use haic_env::{Env, TaskSpec, Termination};

fn spec() -> Arc<TaskSpec> {
    let mut s = TaskSpec::builtin("default", &default_data_root()).unwrap();
    s.cfg.make_nominal();
    Arc::new(s)
}

fn bufs(s: &TaskSpec) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
    (
        vec![0.0; s.layout.policy.dim()],
        vec![0.0; s.layout.privileged.dim()],
        vec![0.0; s.layout.world_model.dim()],
    )
}

#[test]
fn an_external_state_gives_the_observation_env_step_gives() {
    let s = spec();
    let (mut p, mut q, mut w) = bufs(&s);
    let (mut p2, mut q2, mut w2) = bufs(&s);
    let mut a = Env::new(s.clone(), 1);
    let mut b = Env::new(s.clone(), 1);
    a.reset(Some(0), &mut p, &mut q, &mut w);
    b.reset(Some(0), &mut p2, &mut q2, &mut w2);
    let action: Vec<f32> = (0..23).map(|i| 0.05 * (i as f32 - 11.0) / 11.0).collect();
    for step in 0..3 {
        let (_, ta, oa, ea) = a.step(&action, &mut p, &mut q, &mut w);
        let d = a.mj_data();
        let (qpos, qvel) = (d.qpos().to_vec(), d.qvel().to_vec());
        let (_, tb, ob, eb) = b.step_external(&action, &qpos, &qvel, &mut p2, &mut q2, &mut w2);
        assert_eq!(
            (ta, oa, ea.is_some()),
            (tb, ob, eb.is_some()),
            "step {step}"
        );
        assert_eq!(a.frame(), b.frame());
        assert_eq!(p, p2, "policy observation at step {step}");
        assert_eq!(a.raw_robot_state(), b.raw_robot_state());
    }
}

#[test]
fn a_fallen_external_state_ends_the_episode_as_a_fall() {
    let s = spec();
    let (mut p, mut q, mut w) = bufs(&s);
    let mut e = Env::new(s.clone(), 1);
    e.reset(Some(0), &mut p, &mut q, &mut w);
    let mut qpos = e.mj_data().qpos().to_vec();
    let qvel = e.mj_data().qvel().to_vec();
    let root = s.scene.scene.robot.root_qpos;
    qpos[root + 2] = 0.1; // pelvis 10 cm above the floor
    let (_, terminated, _, info) =
        e.step_external(&[0.0; 23], &qpos, &qvel, &mut p, &mut q, &mut w);
    assert!(terminated);
    let info = info.expect("the episode ended");
    assert_eq!(info.termination, Some(Termination::Fall));
    assert_eq!(info.length, 1);
    assert!(!info.success);
}
