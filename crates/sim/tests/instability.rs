//! MuJoCo's silent reset: when a step produces NaN, ±∞ or huge values MuJoCo warns and resets its
//! data, so the robot is back at its initial pose and a finite-state check never fires. These
//! tests provoke each warning `take_instability` reads and check that it is reported once, with
//! the reset visible in the data, and that `Sim::control_step` turns it into an error.

use haic_sim::{take_instability, Scene, Sim, SimError};

fn standing() -> (Scene, Sim) {
    let scene = Scene::g1_flat().unwrap();
    let mut sim = Sim::new(&scene);
    sim.reset_default_standing([0.0, 0.0]);
    (scene, sim)
}

#[test]
fn stable_steps_raise_nothing() {
    let (_scene, mut sim) = standing();
    for _ in 0..50 {
        sim.control_step().unwrap();
    }
    assert_eq!(take_instability(&mut sim.data), None);
}

#[test]
fn a_huge_force_makes_mujoco_reset_and_it_is_reported_once() {
    let (scene, mut sim) = standing();
    for _ in 0..20 {
        sim.control_step().unwrap();
    }
    let t_before = sim.data.time();
    assert!(t_before > 0.3);
    // 1e13 N on the pelvis: qacc far beyond MuJoCo's 1e10 limit.
    let pelvis = scene.robot.pelvis;
    sim.data.xfrc_applied_mut()[pelvis][0] = 1e13;
    sim.apply_pd();
    sim.data.step();
    let w = take_instability(&mut sim.data).expect("MuJoCo's QACC warning is seen");
    assert!(w.bad_qacc >= 1 && w.reset(), "{w:?}");
    assert!(
        w.to_string().contains("QACC") && w.to_string().contains("reset"),
        "{w}"
    );
    // The reset itself: time restarted (one step after the reset), pose back at qpos0.
    assert!(
        sim.data.time() < 0.01,
        "time after the reset {}",
        sim.data.time()
    );
    let qpos0 = scene.model.qpos0();
    let r = &scene.robot;
    assert!(
        (sim.data.qpos()[r.root_qpos + 2] - qpos0[r.root_qpos + 2]).abs() < 0.01,
        "root back at its initial height"
    );
    // Read once: the counters were cleared.
    assert_eq!(take_instability(&mut sim.data), None);
}

#[test]
fn nan_velocity_resets_and_nan_ctrl_is_zeroed_without_reset() {
    let (scene, mut sim) = standing();
    let r = scene.robot.clone();
    sim.data.qvel_mut()[r.joint_qvel[3]] = f64::NAN;
    sim.data.step();
    let w = take_instability(&mut sim.data).expect("bad qvel is seen");
    assert!(w.bad_qvel >= 1 && w.reset(), "{w:?}");
    assert!(
        sim.data.qvel().iter().all(|v| v.is_finite()),
        "MuJoCo reset the NaN away: a finite check sees nothing"
    );

    sim.reset_default_standing([0.0, 0.0]);
    for _ in 0..5 {
        sim.control_step().unwrap();
    }
    let t = sim.data.time();
    sim.data.ctrl_mut()[r.actuator[0]] = f64::NAN;
    sim.data.step();
    let w = take_instability(&mut sim.data).expect("bad ctrl is seen");
    assert!(w.bad_ctrl >= 1 && !w.reset(), "{w:?}");
    assert!(
        (sim.data.time() - t - scene.model.opt().timestep).abs() < 1e-12,
        "no reset: time went on"
    );
}

#[test]
fn control_step_fails_instead_of_carrying_on_from_the_reset_state() {
    // A NaN target (a corrupt policy output) gives a NaN torque: MuJoCo zeroes the controls.
    let (scene, mut sim) = standing();
    sim.control_step().unwrap();
    sim.target[0] = f64::NAN;
    match sim.control_step() {
        Err(SimError::Unstable { warning, .. }) => {
            assert!(warning.bad_ctrl >= 1 && !warning.reset(), "{warning:?}")
        }
        other => panic!("expected SimError::Unstable, got {other:?}"),
    }
    // A blow-up: MuJoCo resets; the error names the time the step started at.
    sim.reset_default_standing([0.0, 0.0]);
    for _ in 0..10 {
        sim.control_step().unwrap();
    }
    let t = sim.data.time();
    sim.data.xfrc_applied_mut()[scene.robot.pelvis][2] = -1e13;
    match sim.control_step() {
        Err(SimError::Unstable { warning, time_s }) => {
            assert!(warning.reset(), "{warning:?}");
            assert!(
                (time_s - t).abs() < 1e-9,
                "step started at {t}, error says {time_s}"
            );
        }
        other => panic!("expected SimError::Unstable, got {other:?}"),
    }
}
