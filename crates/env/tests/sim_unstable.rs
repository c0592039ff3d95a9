//! An unstable substep ends the episode as a termination (`EpisodeInfo::sim_unstable`) instead of
//! entering the rollout as a transition: MuJoCo resets its data after one, teleporting the robot.
//! Provoked with an absurd push (1e11 × body weight on the pelvis: MuJoCo's QACC warning).

use std::sync::Arc;

use haic_env::spec::default_data_root;
use haic_env::{TaskSpec, VecEnv};

fn spec_with_push(fraction: f64) -> Arc<TaskSpec> {
    let base = TaskSpec::builtin("default", &default_data_root()).unwrap();
    let mut cfg = base.cfg.clone();
    cfg.events.push = true;
    cfg.events.push_force_fraction = [fraction, fraction];
    cfg.events.push_min_interval_s = 0.1;
    cfg.events.push_max_interval_s = 0.1;
    Arc::new(TaskSpec::new("default", cfg, (*base.clip).clone()).unwrap())
}

fn episodes(spec: Arc<TaskSpec>, steps: usize) -> Vec<haic_env::EpisodeInfo> {
    let mut v = VecEnv::new(spec, 2, 3, 1).unwrap();
    let zeros = vec![0f32; 2 * 23];
    let mut out = Vec::new();
    for _ in 0..steps {
        v.step(&zeros).unwrap();
        out.extend(v.drain_episodes());
    }
    out
}

#[test]
fn an_unstable_substep_terminates_the_episode_and_is_flagged() {
    let eps = episodes(spec_with_push(1e11), 30);
    assert!(
        !eps.is_empty(),
        "the first push (after 0.1 s) ends an episode in each env"
    );
    for e in &eps {
        assert!(e.sim_unstable && e.terminated && !e.success, "{e:?}");
        assert_eq!(e.termination, Some(haic_env::Termination::SimUnstable));
        assert!(e.length <= 8, "ended at the push, step {}", e.length);
    }
}

#[test]
fn ordinary_pushes_are_not_flagged() {
    let eps = episodes(spec_with_push(0.5), 150);
    assert!(eps.iter().all(|e| !e.sim_unstable), "{eps:?}");
}
