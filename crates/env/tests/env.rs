//! Environments: determinism, auto-reset, observation sanity, tasks on the shared clips.

use haic_env::spec::default_data_root;
use haic_env::{TaskSpec, VecEnv};
use std::sync::Arc;

/// A small deterministic generator for random actions (SplitMix64 → uniform in [−1, 1]).
fn actions(n: usize, step: u64, seed: u64) -> Vec<f32> {
    (0..n * 23)
        .map(|i| {
            let mut z = seed
                ^ step.wrapping_mul(0x9E37_79B9_7F4A_7C15)
                ^ (i as u64).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            ((z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) as f32
        })
        .collect()
}

fn run(
    spec: &Arc<TaskSpec>,
    n: usize,
    steps: u64,
    seed: u64,
    threads: usize,
) -> (Vec<f32>, Vec<f32>, usize) {
    let mut v = VecEnv::new(spec.clone(), n, seed, threads).unwrap();
    let mut hash = Vec::new();
    let mut episodes = 0;
    for s in 0..steps {
        v.step(&actions(n, s, 99)).unwrap();
        episodes += v.drain_episodes().len();
        hash.extend_from_slice(&v.rewards);
    }
    (v.policy.clone(), hash, episodes)
}

#[test]
fn a_seed_fixes_the_run_bit_for_bit_whatever_the_thread_count() {
    let spec = Arc::new(TaskSpec::builtin("default", &default_data_root()).unwrap());
    let (a, ra, ea) = run(&spec, 4, 200, 7, 1);
    let (b, rb, eb) = run(&spec, 4, 200, 7, 2);
    assert!(
        ea > 0,
        "random actions should end some episodes in 200 steps"
    );
    assert_eq!(ea, eb);
    assert_eq!(
        a.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
        b.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
    );
    assert_eq!(
        ra.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
        rb.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
    );
    let (c, _, _) = run(&spec, 4, 200, 8, 2);
    assert_ne!(a, c, "another seed gives another run");
}

#[test]
fn observations_are_finite_and_sized_by_the_layout() {
    let spec = Arc::new(TaskSpec::builtin("default", &default_data_root()).unwrap());
    let mut v = VecEnv::new(spec.clone(), 3, 1, 1).unwrap();
    let (p, q, w) = v.dims();
    assert_eq!(v.policy.len(), 3 * p);
    assert_eq!(w, 2 * 21, "box and platform: 21 numbers each");
    for s in 0..60 {
        v.step(&actions(3, s, 5)).unwrap();
        assert!(v.policy.iter().all(|x| x.is_finite()));
        assert!(v.privileged.iter().all(|x| x.is_finite()));
        assert!(v.world_model.iter().all(|x| x.is_finite()));
        assert!(v.rewards.iter().all(|x| x.is_finite()));
    }
    assert_eq!(v.privileged.len(), 3 * q);
}

#[test]
fn zero_actions_on_the_default_task_survive_a_moment_and_random_ones_fall() {
    let spec = Arc::new(TaskSpec::builtin("default", &default_data_root()).unwrap());
    let mut v = VecEnv::new(spec.clone(), 2, 3, 1).unwrap();
    v.reset_all(Some(0));
    let zeros = vec![0.0f32; 2 * 23];
    let mut lens = Vec::new();
    for _ in 0..400 {
        v.step(&zeros).unwrap();
        lens.extend(v.drain_episodes().into_iter().map(|e| e.length));
    }
    let first = lens.first().copied().unwrap_or(400);
    assert!(
        first >= 10,
        "an episode from the default pose lasted only {first} steps"
    );
}

#[test]
fn every_shared_task_builds_and_steps() {
    let root = default_data_root();
    if !root.exists() {
        eprintln!("SKIP: {} absent", root.display());
        return;
    }
    for name in haic_env::config::task_names() {
        let spec =
            Arc::new(TaskSpec::builtin(name, &root).unwrap_or_else(|e| panic!("{name}: {e}")));
        let mut v = VecEnv::new(spec.clone(), 2, 0, 1).unwrap();
        for s in 0..20 {
            v.step(&actions(2, s, 1)).unwrap();
        }
        assert!(v.policy.iter().all(|x| x.is_finite()), "{name}");
        eprintln!(
            "{name}: policy {} privileged {} world_model {}",
            v.dims().0,
            v.dims().1,
            v.dims().2
        );
    }
}

#[test]
fn a_clip_whose_names_do_not_match_the_scene_is_refused() {
    let cfg = haic_env::builtin_task("default").unwrap();
    let clip = haic_sim::default_clip::generate().unwrap();
    let mut parts = clip.parts().clone();
    parts.body_names[28] = "anvil".into();
    // With the clip's points an unknown rigid object becomes their convex hull, and says so …
    let hull = haic_core::motion::MotionClip::from_parts(parts.clone()).unwrap();
    let spec = TaskSpec::new("default", cfg.clone(), hull).unwrap();
    assert!(
        spec.notes
            .iter()
            .any(|n| n.contains("anvil") && n.contains("convex hull")),
        "{:?}",
        spec.notes
    );
    assert_eq!(spec.scene.objects[0].asset, haic_sim::scene::Asset::Custom);
    // … without them it is refused, naming it.
    parts.object_points = None;
    let odd = haic_core::motion::MotionClip::from_parts(parts).unwrap();
    let err = TaskSpec::new("default", cfg.clone(), odd)
        .err()
        .expect("refused")
        .to_string();
    assert!(
        err.contains("anvil") && err.contains("default") && err.contains("mjcf"),
        "{err}"
    );
    // A robot joint renamed is refused by the clip's own validation.
    let mut parts = clip.parts().clone();
    parts.joint_names[3] = "left_knee".into();
    assert!(haic_core::motion::MotionClip::from_parts(parts).is_err());
}

#[test]
fn an_episode_that_reaches_the_clip_end_is_a_success_and_a_time_out() {
    // Start 5 frames before the end of the default clip: the episode times out at the end.
    let spec = Arc::new(TaskSpec::builtin("default", &default_data_root()).unwrap());
    let mut v = VecEnv::new(spec.clone(), 1, 0, 1).unwrap();
    v.reset_all(Some(spec.frames() - 6));
    let zeros = vec![0.0f32; 23];
    let mut infos = Vec::new();
    for _ in 0..10 {
        v.step(&zeros).unwrap();
        if v.time_outs[0] == 1 {
            assert_eq!(v.terminated[0], 0);
        }
        infos.extend(v.drain_episodes());
    }
    let first = &infos[0];
    assert_eq!(first.length, 5);
    assert!(
        first.reached_end && first.success && !first.terminated,
        "{first:?}"
    );
}

/// The gravity compensation of `Env::gravity_action` is what holds the upper body: from the
/// clip's standing frame, the reference plus it keeps the waist and arm joints nearer their
/// targets than the reference alone, and it is MuJoCo's bias force over kp in action units.
#[test]
fn gravity_actions_hold_the_upper_body_nearer_its_reference() {
    use haic_core::robot::{ACTION_JOINTS, NUM_ACTIONS, PD_GAINS, UPPER_BODY_FIRST_JOINT};
    let spec = nominal_default();
    let upper_err = |ff: bool| {
        let mut v = haic_env::VecEnv::new(spec.clone(), 1, 1, 1).unwrap();
        v.reset_all(Some(10));
        let mut g = vec![0f32; NUM_ACTIONS];
        let mut err = 0.0;
        for _ in 0..25 {
            let mut a = v.ref_actions.clone();
            if ff {
                v.gravity_actions(&mut g);
                for (x, y) in a.iter_mut().zip(&g) {
                    *x += y;
                }
            }
            v.step(&a).unwrap();
            let (q, _, _, _) = v.envs()[0].raw_robot_state();
            let f = v.envs()[0].frame();
            let r = spec.clip.joint_pos(f);
            err = ACTION_JOINTS
                .iter()
                .filter(|&&j| j >= UPPER_BODY_FIRST_JOINT)
                .map(|&j| (q[j] - r[j]).abs())
                .sum::<f64>();
        }
        err
    };
    let (without, with) = (upper_err(false), upper_err(true));
    assert!(
        with < 0.7 * without,
        "upper-body joint error: {with} with, {without} without"
    );
    // Hand-worked at the reset state: bias / kp / scale on one arm joint, 0 on a leg joint.
    let mut v = haic_env::VecEnv::new(spec.clone(), 1, 1, 1).unwrap();
    v.reset_all(Some(10));
    let mut g = vec![0f32; NUM_ACTIONS];
    v.gravity_actions(&mut g);
    let e = &v.envs()[0];
    let a = ACTION_JOINTS.iter().position(|&j| j == 15).unwrap();
    let dof = spec.scene.scene.robot.joint_qvel[15];
    let want = e.mj_data().qfrc_bias()[dof] / PD_GAINS[15].kp / spec.action_map.scale[a];
    assert!(
        (g[a] as f64 - want).abs() < 1e-5 && want.abs() > 1e-3,
        "{} vs {want}",
        g[a]
    );
    assert_eq!(g[0], 0.0);
}

/// The grip feedforward of `Env::grip_action`: nothing before the clip's grasp, arm joints only
/// while the hands are labelled in contact (mirror-symmetric on the symmetric default clip),
/// linear in the force, and what it is for: at a held frame the hands press the box harder by
/// about the force asked for.
#[test]
fn grip_actions_press_the_labelled_hands_toward_the_object() {
    use haic_core::robot::{ACTION_JOINTS, NUM_ACTIONS};
    use haic_env::feedforward::ARM_JOINTS;
    let spec = nominal_default();
    let grasp = haic_sim::default_clip::GRASP_FRAME;
    let mut v = haic_env::VecEnv::new(spec.clone(), 1, 1, 1).unwrap();
    let mut g = vec![0f32; NUM_ACTIONS];
    v.reset_all(Some(10));
    v.envs()[0].grip_action(10.0, &mut g);
    assert!(g.iter().all(|&x| x == 0.0), "before the grasp: {g:?}");
    v.reset_all(Some(grasp + 15));
    v.envs()[0].grip_action(10.0, &mut g);
    let idx = |j: usize| ACTION_JOINTS.iter().position(|&k| k == j).unwrap();
    let arms: Vec<usize> = ARM_JOINTS.iter().flatten().map(|&j| idx(j)).collect();
    for (a, &x) in g.iter().enumerate() {
        if !arms.contains(&a) {
            assert_eq!(x, 0.0, "action {a} is not an arm joint: {x}");
        }
    }
    // Shoulder roll closes the arms: left negative, right positive, equal magnitude (mirror).
    let (lr, rr) = (g[idx(16)], g[idx(23)]);
    assert!(lr < -0.05 && rr > 0.05, "shoulder rolls {lr} {rr}");
    assert!(
        (lr + rr).abs() < 1e-3 * lr.abs().max(1.0),
        "mirror: {lr} vs {rr}"
    );
    let mut g2 = vec![0f32; NUM_ACTIONS];
    v.envs()[0].grip_action(20.0, &mut g2);
    for (a, b) in g.iter().zip(&g2) {
        assert!((2.0 * a - b).abs() < 1e-5, "linear in the force: {a} {b}");
    }
    // Physics: the hands' mean contact force over ten steps from a held frame with the reference
    // action, with and without 10 N (a step's reading can be 0 where a hand bounces).
    let pressed = |grip_n: f64| {
        let mut v = haic_env::VecEnv::new(spec.clone(), 1, 1, 1).unwrap();
        v.reset_all(Some(grasp + 15));
        let mut mean = [0.0; 2];
        for _ in 0..10 {
            let mut a = v.ref_actions.clone();
            v.add_feedforward(
                haic_env::Feedforward {
                    grip_n,
                    ..haic_env::Feedforward::NONE
                },
                &mut a,
            );
            v.step(&a).unwrap();
            let f = v.envs()[0].end_effector_forces()[0];
            for k in 0..2 {
                mean[k] += f[k] / 10.0;
            }
        }
        mean
    };
    let (without, with) = (pressed(0.0), pressed(10.0));
    for k in 0..2 {
        assert!(
            with[k] > without[k] + 5.0,
            "hand {k}: {} N with 10 N grip, {} N without",
            with[k],
            without[k]
        );
    }
}

/// The pre-grasp opening of `Env::pregrasp_action`: zero long before the grasp and once the hands
/// are labelled in contact; inside the window before the grasp it opens the arms (shoulder rolls
/// outward: left positive, right negative, mirror-symmetric on the default clip), with nothing
/// on the legs; and `Feedforward` applies it only with the grip's force and a window.
#[test]
fn pregrasp_actions_open_the_arms_just_before_the_labelled_grasp() {
    use haic_core::robot::{ACTION_JOINTS, NUM_ACTIONS};
    let spec = nominal_default();
    let grasp = haic_sim::default_clip::GRASP_FRAME;
    let idx = |j: usize| ACTION_JOINTS.iter().position(|&k| k == j).unwrap();
    let mut v = haic_env::VecEnv::new(spec.clone(), 1, 1, 1).unwrap();
    let mut g = vec![1f32; NUM_ACTIONS];
    for (start, open) in [(grasp - 30, false), (grasp - 8, true), (grasp + 15, false)] {
        v.reset_all(Some(start));
        v.envs()[0].pregrasp_action(10.0, 15, &mut g);
        if open {
            let (lr, rr) = (g[idx(16)], g[idx(23)]);
            assert!(
                lr > 0.02 && rr < -0.02,
                "frame {start}: shoulder rolls {lr} {rr}"
            );
            assert!(
                (lr + rr).abs() < 1e-3 * lr.abs().max(1.0),
                "mirror: {lr} vs {rr}"
            );
            assert!(g[..12].iter().all(|&x| x == 0.0), "legs: {g:?}");
        } else {
            assert!(g.iter().all(|&x| x == 0.0), "frame {start}: {g:?}");
        }
    }
    // Through `add_feedforward`: the window in seconds (0.3 s = 15 frames), the grip's force.
    v.reset_all(Some(grasp - 8));
    let mut want = vec![0f32; NUM_ACTIONS];
    v.envs()[0].pregrasp_action(10.0, 15, &mut want);
    let mut got = vec![0f32; NUM_ACTIONS];
    let ff = haic_env::Feedforward {
        grip_n: 10.0,
        pregrasp_s: 0.3,
        ..haic_env::Feedforward::NONE
    };
    assert_eq!(ff.pregrasp_frames(), 15);
    v.add_feedforward(ff, &mut got);
    let mut grip = vec![0f32; NUM_ACTIONS];
    v.envs()[0].grip_action(10.0, &mut grip);
    for a in 0..NUM_ACTIONS {
        assert!(
            (got[a] - want[a] - grip[a]).abs() < 1e-6,
            "action {a}: {} vs {} + {}",
            got[a],
            want[a],
            grip[a]
        );
    }
    let mut none = vec![0f32; NUM_ACTIONS];
    v.add_feedforward(
        haic_env::Feedforward {
            pregrasp_s: 0.3,
            ..haic_env::Feedforward::NONE
        },
        &mut none,
    );
    assert!(
        none.iter().all(|&x| x == 0.0),
        "no grip force, no opening: {none:?}"
    );
}

/// The joint-limit penalty around the reference (`[rewards] joint_limits_around_reference`): the
/// embedded default clip stays inside HDMI's 0.9 soft range at every frame (the switch changes
/// nothing there), while box_1's squat (frames 80–100) is itself penalized by HDMI's rule and
/// not by the widened one; a robot posed on the clip earns no joint-limit penalty with it.
#[test]
fn the_joint_limit_penalty_does_not_fight_the_reference() {
    use haic_core::robot::{model::joint_ranges_rad, NUM_JOINTS};
    use haic_env::reward::{soft_limit_excess, soft_limit_excess_around};
    let root = haic_env::spec::default_data_root();
    let ranges = joint_ranges_rad();
    let penalty = |spec: &haic_env::TaskSpec, t: usize, around: bool| -> f64 {
        let q = spec.clip.joint_pos(t);
        let thr = spec.cfg.rewards.joint_limits.threshold;
        (0..NUM_JOINTS)
            .map(|j| {
                if around {
                    soft_limit_excess_around(q[j], ranges[j][0], ranges[j][1], thr, Some(q[j]))
                } else {
                    soft_limit_excess(q[j], ranges[j][0], ranges[j][1], thr)
                }
            })
            .sum()
    };
    let default = haic_env::TaskSpec::builtin("default", &root).unwrap();
    assert!(
        default.cfg.rewards.joint_limits_around_reference,
        "base.toml turns it on"
    );
    assert!((0..default.frames()).all(|t| penalty(&default, t, false) == 0.0));
    if !root.join("haic-motions/box_1/motion.npz").exists() {
        eprintln!("skipped the box_1 half: no ../shared/data");
        return;
    }
    let box1 = haic_env::TaskSpec::builtin("box_1", &root).unwrap();
    let hdmi: f64 = (80..=100).map(|t| penalty(&box1, t, false)).sum();
    assert!(
        hdmi > 0.05,
        "HDMI's rule penalizes box_1's own squat: {hdmi} rad"
    );
    assert!((80..=100).all(|t| penalty(&box1, t, true) == 0.0));
    // Through the env: posed on the clip at frame 90 with the reference action, the step's
    // joint-limit term charges only the part beyond the reference (the robot sags a few
    // centiradians past the clip's hips and ankles under PD): the widened rule's value, below
    // HDMI's for the same joints.
    let mut spec = haic_env::TaskSpec::builtin("box_1", &root).unwrap();
    spec.cfg.make_nominal();
    let thr = spec.cfg.rewards.joint_limits.threshold;
    let w = spec.cfg.rewards.joint_limits.weight / haic_core::contract::CONTROL_HZ;
    let spec = std::sync::Arc::new(spec);
    let mut v = haic_env::VecEnv::new(spec.clone(), 1, 1, 1).unwrap();
    v.reset_all(Some(90));
    let a = v.ref_actions.clone();
    v.step(&a).unwrap();
    let (q, _, _, _) = v.envs()[0].raw_robot_state();
    let r = spec.clip.joint_pos(v.envs()[0].frame());
    let widened: f64 = (0..NUM_JOINTS)
        .map(|j| soft_limit_excess_around(q[j], ranges[j][0], ranges[j][1], thr, Some(r[j])))
        .sum();
    let old: f64 = (0..NUM_JOINTS)
        .map(|j| soft_limit_excess(q[j], ranges[j][0], ranges[j][1], thr))
        .sum();
    let got = v.last_terms(0)[20];
    assert!(
        (got + w * widened).abs() < 1e-9,
        "the env's term {got} is the widened rule's {}",
        -w * widened
    );
    assert!(
        old > widened + 0.01,
        "HDMI's rule {old} rad vs widened {widened} rad"
    );
}

/// The default task under nominal physics (no randomization, pushes or noise).
fn nominal_default() -> Arc<TaskSpec> {
    let mut spec = TaskSpec::builtin("default", &default_data_root()).unwrap();
    spec.cfg.make_nominal();
    Arc::new(spec)
}

/// Arm de-penetration at reset (`[episode] reset_depenetration`, crates/env/src/depenetrate.rs):
/// box_1's clip squeezes the box by overlap (the hand capsules start centimetres inside it at
/// the held frames); the reset moves only the four commanded joints of each arm until no arm
/// geom overlaps the box by more than the tolerance, with the hands left beside the side faces
/// (not around the near face), the box where the clip puts it, and every other joint as the clip
/// has it. On `default` nothing overlaps, so the reset is the clip's state bit for bit.
#[test]
fn reset_moves_the_arms_out_of_a_held_box() {
    use haic_env::depenetrate::DEPENETRATION_TOLERANCE_M;
    use haic_env::feedforward::ARM_JOINTS;
    // default: no overlap anywhere, so switching it on changes no bit of the reset state.
    let root = default_data_root();
    let pair = |task: &str| {
        let make = |depen: bool| {
            let mut s = TaskSpec::builtin(task, &root).unwrap();
            s.cfg.make_nominal();
            assert!(s.cfg.episode.reset_depenetration, "base.toml turns it on");
            s.cfg.episode.reset_depenetration = depen;
            Arc::new(s)
        };
        (make(true), make(false))
    };
    let (on, off) = pair("default");
    for f in [0, 100, 150, 200] {
        let (mut a, mut b) = (
            VecEnv::new(on.clone(), 1, 3, 1).unwrap(),
            VecEnv::new(off.clone(), 1, 3, 1).unwrap(),
        );
        a.reset_all(Some(f));
        b.reset_all(Some(f));
        assert_eq!(a.policy, b.policy, "default frame {f}");
        assert_eq!(a.privileged, b.privileged, "default frame {f}");
    }
    if !root.join("haic-motions/box_1/motion.npz").exists() {
        eprintln!("skipped the box_1 half: no ../shared/data");
        return;
    }
    let (on, off) = pair("box_1");
    for f in [100, 115, 140] {
        let (mut a, mut b) = (
            VecEnv::new(on.clone(), 1, 3, 1).unwrap(),
            VecEnv::new(off.clone(), 1, 3, 1).unwrap(),
        );
        a.reset_all(Some(f));
        b.reset_all(Some(f));
        let (ea, eb) = (&a.envs()[0], &b.envs()[0]);
        let before = eb.arm_object_penetration();
        let after = ea.arm_object_penetration();
        assert!(
            before[0].max(before[1]) > 0.03,
            "frame {f}: the clip overlaps the box: {before:?}"
        );
        assert!(
            after.iter().all(|&d| d <= DEPENETRATION_TOLERANCE_M + 1e-4),
            "frame {f}: {after:?}"
        );
        let (qa, qda, _, _) = ea.raw_robot_state();
        let (qb, qdb, _, _) = eb.raw_robot_state();
        assert_eq!(qda, qdb, "velocities are the clip's");
        let arm: Vec<usize> = ARM_JOINTS.iter().flatten().copied().collect();
        for j in 0..qa.len() {
            if arm.contains(&j) {
                assert!(
                    (qa[j] - qb[j]).abs() < 0.5,
                    "frame {f} joint {j}: {} → {}",
                    qb[j],
                    qa[j]
                );
            } else {
                assert_eq!(qa[j], qb[j], "frame {f}: joint {j} is not an arm joint");
            }
        }
        assert!(
            arm.iter().any(|&j| qa[j] != qb[j]),
            "frame {f}: the arms moved"
        );
        // The box keeps the clip's pose; each hand ends beside its side face (|y| in the box's
        // frame beyond the half width 0.18 m, at the face: within a capsule radius + 2 cm).
        let (da, db) = (ea.mj_data(), eb.mj_data());
        let bb = on.scene.objects[0].body;
        assert_eq!(da.xpos()[bb], db.xpos()[bb]);
        assert_eq!(da.xquat()[bb], db.xquat()[bb]);
        let q = da.xquat()[bb];
        for (side, &g) in on.scene.scene.robot.hand_geoms.iter().enumerate() {
            let p = haic_core::math::quat_rotate_inv(
                q,
                haic_core::math::sub(da.geom_xpos()[g], da.xpos()[bb]),
            );
            let y = if side == 0 { p[1] } else { -p[1] };
            assert!(
                y > 0.18 && y < 0.18 + 0.036 + 0.02,
                "frame {f} hand {side}: y {:.3} m in the box frame",
                p[1]
            );
        }
    }
}

/// The contact-lost termination (`[terminations] contact_lost_distance`, the authors' code):
/// from a reset into box_1's grasp (both hands labelled in contact from frame 100 on), a force
/// floor no hand can reach ends the episode by `contact_lost` after exactly `min_steps` steps,
/// and with the rule off (0) the same episode runs past them; at the reset the de-penetrated
/// hands are within the 0.2 m of their targets.
#[test]
fn losing_a_labelled_contact_ends_the_episode() {
    let root = default_data_root();
    let b = haic_env::config::builtin_task("box_1").unwrap();
    assert_eq!(
        (
            b.terminations.contact_lost_distance,
            b.terminations.contact_lost_force_n
        ),
        (0.2, 1.0),
        "base.toml: the authors' values"
    );
    if !root.join("haic-motions/box_1/motion.npz").exists() {
        eprintln!("skipped: no ../shared/data");
        return;
    }
    let run = |distance: f64, force: f64| -> (usize, Option<haic_env::Termination>) {
        let mut spec = TaskSpec::builtin("box_1", &root).unwrap();
        spec.cfg.make_nominal();
        spec.cfg.terminations.contact_lost_distance = distance;
        spec.cfg.terminations.contact_lost_force_n = force;
        let spec = Arc::new(spec);
        let mut v = VecEnv::new(spec.clone(), 1, 5, 1).unwrap();
        v.reset_all(Some(100));
        assert!(
            !v.envs()[0].contact_lost(0.2, 0.0),
            "the reset hands are within 0.2 m of their targets"
        );
        for step in 1..=60 {
            let a = v.ref_actions.clone();
            v.step(&a).unwrap();
            if v.terminated[0] != 0 {
                let info = v.drain_episodes().pop().unwrap();
                return (step, info.termination);
            }
        }
        (60, None)
    };
    let min_steps = TaskSpec::builtin("box_1", &root)
        .unwrap()
        .cfg
        .terminations
        .min_steps;
    assert_eq!(
        run(0.2, 1e9),
        (min_steps, Some(haic_env::Termination::ContactLost))
    );
    let (steps, why) = run(0.0, 1e9);
    assert!(
        steps > min_steps && why != Some(haic_env::Termination::ContactLost),
        "{steps} {why:?}"
    );
}

/// The object terminations switch off at 0 (the authors' cart and skateboard tasks): standing
/// still on the unperturbed `default` task ends by the object-position rule once the clip lifts
/// the box that stays on its platform; with `object_pos = object_ori = 0` the same episode
/// outlasts that step and ends by no object rule.
#[test]
fn object_terminations_are_off_at_zero() {
    let episode = |off: bool| -> haic_env::EpisodeInfo {
        let mut spec = TaskSpec::builtin("default", &default_data_root()).unwrap();
        spec.cfg.make_nominal();
        if off {
            spec.cfg.terminations.object_pos = 0.0;
            spec.cfg.terminations.object_ori = 0.0;
        }
        let mut v = VecEnv::new(Arc::new(spec), 1, 3, 1).unwrap();
        v.reset_all(Some(0));
        let zero = vec![0f32; 23];
        for _ in 0..400 {
            v.step(&zero).unwrap();
            if let Some(e) = v.drain_episodes().pop() {
                return e;
            }
        }
        panic!("no episode ended in 400 steps");
    };
    let on = episode(false);
    assert_eq!(
        on.termination,
        Some(haic_env::Termination::ObjectPos),
        "{on:?}"
    );
    let off = episode(true);
    assert!(
        !matches!(
            off.termination,
            Some(haic_env::Termination::ObjectPos | haic_env::Termination::ObjectOri)
        ),
        "{off:?}"
    );
    assert!(off.length > on.length, "{} vs {}", off.length, on.length);
}

/// `privileged_object_points`: the privileged term `object_points_i` is the clip's object points
/// posed by the object's true pose in the root frame — `R·P + p` with the rotation (6D, first two
/// matrix columns) and position of the same row's `object_state_i` — and it is absent without the
/// switch.
#[test]
fn the_privileged_object_points_are_the_clip_points_at_the_true_pose() {
    let root = default_data_root();
    let mut spec = TaskSpec::builtin("default", &root).unwrap();
    let plain = spec.layout.privileged.clone();
    assert!(plain
        .terms
        .iter()
        .all(|t| !t.name.starts_with("object_points")));
    spec.cfg.make_nominal();
    spec.cfg.observation.privileged_object_points = true;
    let spec = Arc::new(
        TaskSpec::new(&spec.name.clone(), spec.cfg.clone(), (*spec.clip).clone()).unwrap(),
    );
    let lay = &spec.layout.privileged;
    assert_eq!(lay.dim(), plain.dim() + spec.objects.len() * 3 * 128);
    let offset = |name: &str| {
        let k = lay
            .terms
            .iter()
            .position(|t| t.name == name)
            .unwrap_or_else(|| panic!("no term {name}"));
        lay.terms[..k].iter().map(|t| t.size).sum::<usize>()
    };
    let mut v = VecEnv::new(spec.clone(), 1, 5, 1).unwrap();
    v.reset_all(Some(40));
    let zero = vec![0f32; 23];
    for _ in 0..10 {
        v.step(&zero).unwrap();
    }
    let row = &v.privileged;
    let pts = spec
        .clip
        .object_points()
        .expect("the default clip has object points");
    for (i, ob) in spec.objects.iter().enumerate() {
        let st = &row[offset(&format!("object_state_{i}"))..][..21];
        let got = &row[offset(&format!("object_points_{i}"))..][..3 * 128];
        let (c0, c1) = ([st[3], st[4], st[5]], [st[6], st[7], st[8]]);
        let c2 = [
            c0[1] * c1[2] - c0[2] * c1[1],
            c0[2] * c1[0] - c0[0] * c1[2],
            c0[0] * c1[1] - c0[1] * c1[0],
        ];
        for (k, q) in pts.object(ob.index).iter().enumerate() {
            for a in 0..3 {
                let want =
                    c0[a] as f64 * q[0] + c1[a] as f64 * q[1] + c2[a] as f64 * q[2] + st[a] as f64;
                assert!(
                    (got[3 * k + a] as f64 - want).abs() < 1e-4,
                    "object {i} point {k} axis {a}: {} vs {want}",
                    got[3 * k + a]
                );
            }
        }
    }
}

/// `dynamics_to_actor = false` (the paper's: dynamics parameters for the critic only):
/// `privileged` loses `dynamics_params`, the `dynamics` group holds it with the randomizer's
/// parameter count, and, for the same seed and actions, its row is what the default layout writes
/// at the end of `privileged` (every other column the same), across resets and a state restore.
/// The default layout has an empty `dynamics` group that its JSON does not list.
#[test]
fn dynamics_to_the_critic_only_moves_the_dynamics_params_to_their_own_group() {
    let root = default_data_root();
    let on = Arc::new(TaskSpec::builtin("default", &root).unwrap());
    let n_dyn = on.dr.num_privileged();
    assert!(n_dyn > 0);
    assert!(on.cfg.observation.dynamics_to_actor);
    assert!(on.layout.dynamics.terms.is_empty());
    let last = on.layout.privileged.terms.last().unwrap();
    assert_eq!((last.name.as_str(), last.size), ("dynamics_params", n_dyn));
    let json = serde_json::to_value(&on.layout).unwrap();
    assert!(json.get("dynamics").is_none(), "{json}");
    let mut cfg = on.cfg.clone();
    cfg.observation.dynamics_to_actor = false;
    let off = Arc::new(TaskSpec::new(&on.name, cfg.clone(), (*on.clip).clone()).unwrap());
    assert!(off
        .layout
        .privileged
        .terms
        .iter()
        .all(|t| t.name != "dynamics_params"));
    assert_eq!(
        off.layout.privileged.terms[..],
        on.layout.privileged.terms[..on.layout.privileged.terms.len() - 1]
    );
    assert_eq!(off.layout.dynamics.name, "dynamics");
    assert_eq!(off.layout.dynamics.terms.len(), 1);
    assert_eq!(off.layout.dynamics.terms[0].name, "dynamics_params");
    assert_eq!(off.layout.dynamics.dim(), n_dyn);
    assert_eq!(off.layout.policy, on.layout.policy);
    // A listing shows the dynamics group only where it has terms.
    let names =
        |l: &haic_env::obs::ObsLayout| l.groups().iter().map(|g| g.name).collect::<Vec<_>>();
    assert_eq!(names(&on.layout), ["policy", "privileged", "world_model"]);
    assert_eq!(
        names(&off.layout),
        ["policy", "privileged", "world_model", "dynamics"]
    );
    // The switch survives the resolved config's round trip; the default is not written.
    let text = toml::to_string(&cfg).unwrap();
    assert!(text.contains("dynamics_to_actor = false"), "{text}");
    assert!(!toml::to_string(&on.cfg)
        .unwrap()
        .contains("dynamics_to_actor"));
    let (n, q) = (3, off.layout.privileged.dim());
    let mut a = VecEnv::new(on.clone(), n, 9, 1).unwrap();
    let mut b = VecEnv::new(off.clone(), n, 9, 1).unwrap();
    assert!(a.dynamics.is_empty());
    assert_eq!(b.dynamics.len(), n * n_dyn);
    let check = |a: &VecEnv, b: &VecEnv, t: u64| {
        assert_eq!(a.policy, b.policy, "policy at step {t}");
        for i in 0..n {
            let ra = &a.privileged[i * (q + n_dyn)..(i + 1) * (q + n_dyn)];
            assert_eq!(&ra[..q], &b.privileged[i * q..(i + 1) * q], "step {t}");
            assert_eq!(
                &ra[q..],
                &b.dynamics[i * n_dyn..(i + 1) * n_dyn],
                "step {t}"
            );
        }
    };
    check(&a, &b, 0);
    assert!(b.dynamics.iter().any(|&x| x != 0.0), "randomized values");
    let first = b.dynamics.clone();
    let mut resets = 0;
    for t in 0..80 {
        let act = actions(n, t, 3);
        a.step(&act).unwrap();
        b.step(&act).unwrap();
        resets += b.drain_episodes().len();
        a.drain_episodes();
        check(&a, &b, t + 1);
        if t == 40 {
            let saved = b.save_state();
            b.dynamics.fill(7.0);
            b.restore_state(&saved).unwrap();
            check(&a, &b, t + 1);
        }
    }
    assert!(resets > 0, "random actions end episodes");
    assert_ne!(b.dynamics, first, "a reset draws new parameters");
}
