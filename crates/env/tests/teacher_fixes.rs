//! The reward, termination, reset and evaluation fixes that let a teacher succeed (each test
//! fails on the code before the fix).

use haic_core::math::Quat;
use haic_core::robot::{ACTION_JOINTS, DEFAULT_JOINT_POS, NUM_ACTIONS};
use haic_env::config::builtin_task;
use haic_env::reward::{contact_reward, exp_kernel, mean_abs};
use haic_env::spec::default_data_root;
use haic_env::terminations::fell;
use haic_env::{TaskSpec, VecEnv};
use std::sync::Arc;

fn default_spec() -> Arc<TaskSpec> {
    Arc::new(TaskSpec::builtin("default", &default_data_root()).unwrap())
}

#[test]
fn tracking_kernels_are_steep_at_the_errors_the_paper_reports() {
    let c = builtin_task("default").unwrap().rewards;
    // A 6 cm error on every lower-body body: HDMI's kernel exp(−mean‖e‖/σ), σ 0.3 → 0.82.
    let body = exp_kernel(mean_abs([0.06f64; 12].into_iter()), c.lower_body_pos.sigma);
    assert!((body - (-0.2f64).exp()).abs() < 1e-12, "{body}");
    assert!(
        body < 0.85,
        "a 6 cm body error must not be nearly fully paid: {body}"
    );
    // The old form exp(−mean(e²)/0.5) paid 0.993 for it.
    assert!(exp_kernel(0.06 * 0.06, 0.5) > 0.99);
    // 0.1 rad on every commanded joint: exp(−0.1/0.25) = 0.67.
    let joint = exp_kernel(mean_abs([0.1f64; 23].into_iter()), c.joint_pos.sigma);
    assert!((joint - 0.6703).abs() < 1e-4, "{joint}");
    // Orientation σ 0.4 rad: 0.2 rad earns e^−0.5.
    assert!((exp_kernel(0.2, c.upper_body_ori.sigma) - (-0.5f64).exp()).abs() < 1e-12);
    assert!(c.scale_by_dt, "rewards are scaled by dt by default");
    // The force factor of Eq. 8 is no longer nearly inert: no force earns ≤ 0.15.
    let k = c.contact;
    let no_force = haic_env::reward::contact_pair(
        0.0,
        0.0,
        k.tolerance,
        k.sigma,
        k.force_threshold,
        k.force_sigma,
    );
    assert!(no_force < 0.15, "{no_force}");
}

#[test]
fn the_contact_reward_averages_over_active_objects_only() {
    // Object 1 fully in contact (1, 1); object 2 not active at this frame: Eq. 6 gives 1, not 0.5.
    assert_eq!(
        contact_reward(&[[(1.0, 1.0), (1.0, 1.0)], [(0.0, 0.3), (0.0, 0.9)]]),
        1.0
    );
    // One hand active on one object: (0.8 + 0)/2.
    assert!((contact_reward(&[[(0.0, 1.0), (1.0, 0.8)]]) - 0.4).abs() < 1e-12);
    assert_eq!(contact_reward(&[[(0.0, 1.0), (0.0, 1.0)]]), 0.0);
}

#[test]
fn a_step_reward_is_scaled_by_dt() {
    let spec = default_spec();
    let mut v = VecEnv::new(spec, 1, 3, 1).unwrap();
    let a = v.ref_actions.clone();
    v.step(&a).unwrap();
    // survival has weight 1: dt · 1 · 1 = 0.02.
    let survival = v.last_terms(0)[haic_env::reward::TERMS
        .iter()
        .position(|t| *t == "survival")
        .unwrap()];
    assert!((survival - 0.02).abs() < 1e-12, "{survival}");
    assert!(
        v.rewards[0] < 1.0,
        "a dt-scaled step reward is O(0.1): {}",
        v.rewards[0]
    );
}

#[test]
fn the_fall_rule_follows_the_reference_crouch() {
    let tc = builtin_task("default").unwrap().terminations;
    let up: Quat = [1.0, 0.0, 0.0, 0.0];
    // The reference crouches to 0.27 m and the robot is 5 cm lower: the old absolute 0.25 m rule
    // ended the episode at once; now it is inside the 0.25 m band below the reference.
    assert!(!fell(&tc, 0.22, 0.27, up, up));
    // Standing reference at 0.75 m, robot at 0.45 m: 0.30 m below → fallen.
    assert!(fell(&tc, 0.45, 0.75, up, up));
    // Under the absolute floor whatever the reference.
    assert!(fell(&tc, 0.10, 0.12, up, up));
    // Tilt relative to the reference pelvis: both pitched 0.8 rad forward → upright enough.
    let pitch = |a: f64| -> Quat { [(a / 2.0).cos(), 0.0, (a / 2.0).sin(), 0.0] };
    assert!(!fell(&tc, 0.6, 0.6, pitch(0.8), pitch(0.8)));
    // 0.8 rad one way against the reference's 0.4 rad the other: 1.2 rad apart → fallen.
    assert!(fell(&tc, 0.6, 0.6, pitch(0.8), pitch(-0.4)));
}

#[test]
fn the_reference_action_puts_the_targets_on_the_clip() {
    let spec = default_spec();
    let v = VecEnv::new(spec.clone(), 1, 1, 1).unwrap();
    let mut v = v;
    v.reset_all(Some(0));
    let scale = spec.action_map.scale;
    let next = spec.clip.joint_pos(1);
    for (a, &j) in ACTION_JOINTS.iter().enumerate() {
        let want = (next[j] - DEFAULT_JOINT_POS[j]) / scale[a];
        assert!(
            (v.ref_actions[a] as f64 - want).abs() < 1e-5,
            "action {a}: {} vs {want}",
            v.ref_actions[a]
        );
    }
    assert_eq!(v.ref_actions.len(), NUM_ACTIONS);
}

#[test]
fn reference_targets_track_the_clip_better_than_standing_still() {
    // The point of residual actions: zero network output (the reference as PD target) starts
    // closer to the clip than zero actions (the default pose as target). Nominal physics, the
    // joint-position reward summed over the first 140 steps from frame 0 (in the reach, before
    // the clip's grasp).
    let mut cfg = builtin_task("default").unwrap();
    cfg.make_nominal();
    let clip = haic_env::spec::load_clip("default", &cfg.clip, &default_data_root()).unwrap();
    let spec = Arc::new(TaskSpec::new("default", cfg, clip).unwrap());
    let k = haic_env::reward::TERMS
        .iter()
        .position(|t| *t == "joint_pos")
        .unwrap();
    let run = |residual: bool| {
        let mut v = VecEnv::new(spec.clone(), 1, 5, 1).unwrap();
        v.reset_all(Some(0));
        let zero = vec![0.0f32; NUM_ACTIONS];
        let mut sum = 0.0;
        for _ in 0..140 {
            let a = if residual {
                v.ref_actions.clone()
            } else {
                zero.clone()
            };
            v.step(&a).unwrap();
            sum += v.last_terms(0)[k];
            assert!(
                v.drain_episodes().is_empty(),
                "no episode ends in the first 140 steps"
            );
        }
        sum
    };
    let (zero, reference) = (run(false), run(true));
    assert!(
        reference > 1.05 * zero,
        "joint reward: reference targets {reference}, zero actions {zero}"
    );
}

#[test]
fn nominal_physics_makes_every_episode_from_frame_0_the_same() {
    let mut cfg = builtin_task("default").unwrap();
    cfg.make_nominal();
    assert!(!cfg.events.randomize && !cfg.events.push && cfg.observation.noise_joint_pos == 0.0);
    let clip = haic_env::spec::load_clip("default", &cfg.clip, &default_data_root()).unwrap();
    let spec = Arc::new(TaskSpec::new("default", cfg, clip).unwrap());
    let mut v = VecEnv::new(spec, 2, 11, 1).unwrap();
    v.reset_all(Some(0));
    let (p, _, _) = v.dims();
    for _ in 0..30 {
        let a: Vec<f32> = v.ref_actions.clone();
        v.step(&a).unwrap();
        assert_eq!(
            v.policy[..p],
            v.policy[p..],
            "two envs with other seeds see the same observation"
        );
        assert_eq!(v.rewards[0].to_bits(), v.rewards[1].to_bits());
    }
}

#[test]
fn evaluation_records_the_commanded_joints_only() {
    let spec = default_spec();
    let mut v = VecEnv::new(spec, 1, 2, 1).unwrap();
    v.envs_mut()[0].set_recording(true);
    v.reset_all(Some(0));
    // Fall quickly: large actions.
    let a = vec![3.0f32; NUM_ACTIONS];
    let mut rec = None;
    for _ in 0..400 {
        v.step(&a).unwrap();
        if !v.drain_episodes().is_empty() {
            rec = v.envs_mut()[0].take_record();
            break;
        }
    }
    let rec = rec.expect("an episode ended");
    let s = haic_core::metrics::MetricSummary::from_episodes(std::slice::from_ref(&rec));
    assert!(s
        .stats
        .iter()
        .any(|m| m.name == "E_mpjpe" && m.mean.is_finite()));
    assert_eq!(
        rec.actual()[0].joint_pos.len(),
        23,
        "wrists are not tracked"
    );
    assert_eq!(rec.reference()[0].joint_pos.len(), 23);
}

#[test]
fn riding_the_skateboard_is_not_penalized_as_ground_contact() {
    let root = default_data_root();
    if !root.join("haic-motions/board6").is_dir() {
        eprintln!("skipped: board6 clip not found under {}", root.display());
        return;
    }
    let mut cfg = builtin_task("board6").unwrap();
    cfg.make_nominal();
    let clip = haic_env::spec::load_clip("board6", &cfg.clip, &root).unwrap();
    let spec = Arc::new(TaskSpec::new("board6", cfg, clip).unwrap());
    let term = |n: &str| {
        haic_env::reward::TERMS
            .iter()
            .position(|t| *t == n)
            .unwrap()
    };
    // Frames where the clip rides with both feet on the board (feet_contact labels 0, 0).
    let mut pressed = 0;
    for f in [300, 400, 480] {
        assert_eq!(
            spec.clip.feet_contact(f + 1),
            Some(&[0.0, 0.0][..]),
            "frame {f}"
        );
        let mut v = VecEnv::new(spec.clone(), 1, 5, 1).unwrap();
        v.reset_all(Some(f));
        let a = v.ref_actions.clone();
        v.step(&a).unwrap();
        let t = v.last_terms(0);
        // Feet on the board are not grounded: the contact labels match (full 0.5 · dt) and no slip
        // is charged for gliding at the board's speed.
        assert!(
            (t[term("feet_contact_match")] - 0.5 * 0.02).abs() < 1e-9,
            "frame {f}: {}",
            t[term("feet_contact_match")]
        );
        assert_eq!(t[term("feet_slip")], 0.0, "frame {f}");
        // The feet press on the board (the board's end effectors are the feet).
        let board = spec
            .objects
            .iter()
            .position(|o| o.asset == haic_sim::scene::Asset::Skateboard)
            .unwrap();
        let on_board: f64 = v.envs_mut()[0].end_effector_forces()[board].iter().sum();
        eprintln!("frame {f}: {on_board:.1} N on the board");
        pressed += (on_board > 10.0) as usize;
    }
    // The clip's feet hover a little above the deck at some frames; most frames press on it.
    assert!(
        pressed >= 2,
        "feet pressed on the board at {pressed} of 3 frames"
    );
}
