//! `haic eval` of a student: a stage-1 and a stage-2 checkpoint evaluate their student through
//! the EMA world model (the paper's row, the object adapter's errors, the first episode's object
//! trajectory); `EvalActor::Teacher` picks the teacher of either stage; a teacher checkpoint has
//! no student.

use std::path::{Path, PathBuf};

use haic_learn::train::{train, TrainConfig};
use haic_learn::{evaluate, EvalActor, EvalOptions, LoadedCheckpoint, Stage1Config, Stage2Config, StudentPolicy};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("haic_student_eval_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn teacher(out: &Path, iterations: u64) -> TrainConfig {
    let mut c = TrainConfig {
        num_envs: 4,
        iterations: Some(iterations),
        seed: 7,
        checkpoint_every: 1,
        threads: 1,
        residual_actions: true,
        ..TrainConfig::new("default", out)
    };
    c.ppo.priv_encoder = Some(haic_learn::EncoderConfig::default());
    c
}

fn opts(actor: EvalActor) -> EvalOptions {
    EvalOptions { episodes: 2, parallel: 2, threads: 1, actor, ..Default::default() }
}

#[test]
fn students_of_both_stages_evaluate_through_the_world_model() {
    let (t, s1, s2) = (tmp("t"), tmp("s1"), tmp("s2"));
    train(teacher(&t, 1), &mut |_| {}).unwrap();
    let e = evaluate(&t, &opts(EvalActor::Student)).unwrap_err().to_string();
    assert!(e.contains("teacher checkpoint") && e.contains("no student"), "{e}");
    let auto = evaluate(&t, &opts(EvalActor::Auto)).unwrap();
    assert_eq!(auto.actor, "teacher");
    assert!(auto.world_model.is_none() && auto.trajectory.is_none());

    train(TrainConfig { stage1: Some(Stage1Config::default()), ..teacher(&s1, 1) }, &mut |_| {}).unwrap();
    let st = evaluate(&s1, &opts(EvalActor::Auto)).unwrap();
    assert_eq!((st.actor.as_str(), st.episodes), ("student", 2));
    let wm = st.world_model.expect("object adapter errors");
    // Every step of both episodes but their first, for each of the default task's two objects
    // (box and platform).
    let steps: usize = st.per_episode.iter().map(|e| e.0).sum();
    assert_eq!(wm.samples, 2 * (steps - 2), "{wm:?} over {steps} steps");
    assert!(wm.pos_m.mean > 0.0 && wm.pos_m.mean.is_finite() && wm.rot_rad.mean.is_finite());
    let tr = st.trajectory.as_ref().expect("a trajectory");
    let n = st.per_episode[0].0;
    assert_eq!((tr.t_s.len(), tr.reference.len(), tr.simulated.len(), tr.predicted.len()), (n, n, n, n));
    assert_eq!(tr.object, "mybox");
    // At the first step the box rests where the clip has it (nominal physics, frame 0).
    for k in 0..3 {
        assert!((tr.simulated[0][k] - tr.reference[0][k]).abs() < 0.02, "{:?} vs {:?}", tr.simulated[0], tr.reference[0]);
    }
    assert!(tr.t_s[1] > tr.t_s[0]);
    // Deterministic: the same evaluation twice is the same to the bit.
    let again = evaluate(&s1, &opts(EvalActor::Auto)).unwrap();
    assert_eq!(again.world_model.unwrap().pos_m.mean.to_bits(), wm.pos_m.mean.to_bits());
    assert_eq!(again.mean_return.to_bits(), st.mean_return.to_bits());
    // The teacher of the same checkpoint is another policy (a residual one, far from the
    // untrained student).
    let te = evaluate(&s1, &opts(EvalActor::Teacher)).unwrap();
    assert_eq!(te.actor, "teacher");
    assert_ne!(te.mean_return.to_bits(), st.mean_return.to_bits());
    let j = st.to_json();
    assert_eq!(j["actor"], "student");
    assert!(j["world_model"]["pos_m"]["mean"].as_f64().is_some(), "{j}");

    let fin = TrainConfig {
        finetune_from: Some(s1.clone()),
        stage2: Some(Stage2Config::default()),
        ..teacher(&s2, 2)
    };
    train(fin, &mut |_| {}).unwrap();
    let lc = LoadedCheckpoint::open(&s2).unwrap();
    let sp = StudentPolicy::from_checkpoint(&lc, 1).unwrap();
    assert_eq!(sp.stage, 2);
    let st2 = evaluate(&s2, &opts(EvalActor::Auto)).unwrap();
    assert_eq!(st2.actor, "student");
    assert!(st2.world_model.unwrap().samples > 0);
    // Stage 2's teacher is the frozen stage-1 one: the same row as the stage-1 checkpoint's.
    let te2 = evaluate(&s2, &opts(EvalActor::Teacher)).unwrap();
    assert_eq!(te2.mean_return.to_bits(), te.mean_return.to_bits());
    for d in [t, s1, s2] {
        let _ = std::fs::remove_dir_all(d);
    }
}
