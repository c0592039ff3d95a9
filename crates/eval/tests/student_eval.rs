//! `haic eval` of a student: a stage-1 and a stage-2 checkpoint evaluate their student through
//! the EMA world model (the paper's row, the object adapter's errors, the first episode's object
//! trajectory); `EvalActor::Teacher` picks the teacher of either stage; a teacher checkpoint has
//! no student.

use std::path::{Path, PathBuf};

use haic_eval::evaluate::{evaluate, EvalOptions};
use haic_learn::{train, TrainConfig};
use haic_learn::{EvalActor, LoadedCheckpoint, Stage1Config, Stage2Config, StudentPolicy};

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
        // The grip rides on the residual base: stage 2's frozen teacher must keep it.
        grip_ff_n: 10.0,
        ..TrainConfig::new("default", out)
    };
    c.ppo.priv_encoder = Some(haic_learn::EncoderConfig::default());
    c
}

fn opts(actor: EvalActor) -> EvalOptions {
    EvalOptions {
        episodes: 2,
        parallel: 2,
        threads: 1,
        actor,
        ..Default::default()
    }
}

#[test]
fn students_of_both_stages_evaluate_through_the_world_model() {
    let (t, s1, s2) = (tmp("t"), tmp("s1"), tmp("s2"));
    train(teacher(&t, 1), &mut |_| {}).unwrap();
    let e = evaluate(&t, &opts(EvalActor::Student))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("teacher checkpoint") && e.contains("no student"),
        "{e}"
    );
    let auto = evaluate(&t, &opts(EvalActor::Auto)).unwrap();
    assert_eq!(auto.actor, "teacher");
    assert!(auto.world_model.is_none() && auto.trajectory.is_none());

    train(
        TrainConfig {
            stage1: Some(Stage1Config::default()),
            ..teacher(&s1, 1)
        },
        &mut |_| {},
    )
    .unwrap();
    let st = evaluate(&s1, &opts(EvalActor::Auto)).unwrap();
    assert_eq!((st.actor.as_str(), st.episodes), ("student", 2));
    let wm = st.world_model.expect("object adapter errors");
    // Every step of both episodes but their first, for the default task's one dynamic object
    // (the box): the static platform is reported on its own, never pooled with it.
    let steps: usize = st.per_episode.iter().map(|e| e.0).sum();
    assert_eq!(wm.samples, steps - 2, "{wm:?} over {steps} steps");
    let objs = &st.world_model_objects;
    assert_eq!(
        objs.iter()
            .map(|o| (o.object.as_str(), o.dynamic))
            .collect::<Vec<_>>(),
        vec![("mybox", true), ("platform", false)],
        "{objs:?}"
    );
    assert_eq!(objs[0].errors, wm, "the pooled errors are the box's");
    assert_eq!(objs[1].errors.samples, steps - 2);
    assert_ne!(objs[1].errors.pos_m.mean.to_bits(), wm.pos_m.mean.to_bits());
    assert!(wm.pos_m.mean > 0.0 && wm.pos_m.mean.is_finite() && wm.rot_rad.mean.is_finite());
    let tr = st.trajectory.as_ref().expect("a trajectory");
    let n = st.per_episode[0].0;
    assert_eq!(
        (
            tr.t_s.len(),
            tr.reference.len(),
            tr.simulated.len(),
            tr.predicted.len()
        ),
        (n, n, n, n)
    );
    assert_eq!(tr.object, "mybox");
    // At the first step the box rests where the clip has it (nominal physics, frame 0).
    for k in 0..3 {
        assert!(
            (tr.simulated[0][k] - tr.reference[0][k]).abs() < 0.02,
            "{:?} vs {:?}",
            tr.simulated[0],
            tr.reference[0]
        );
    }
    assert!(tr.t_s[1] > tr.t_s[0]);
    // Deterministic: the same evaluation twice is the same to the bit.
    let again = evaluate(&s1, &opts(EvalActor::Auto)).unwrap();
    assert_eq!(
        again.world_model.unwrap().pos_m.mean.to_bits(),
        wm.pos_m.mean.to_bits()
    );
    assert_eq!(again.mean_return.to_bits(), st.mean_return.to_bits());
    // The teacher of the same checkpoint is another policy (a residual one, far from the
    // untrained student).
    let te = evaluate(&s1, &opts(EvalActor::Teacher)).unwrap();
    assert_eq!(te.actor, "teacher");
    assert_ne!(te.mean_return.to_bits(), st.mean_return.to_bits());
    let j = st.to_json();
    assert_eq!(j["actor"], "student");
    assert!(j["world_model"]["pos_m"]["mean"].as_f64().is_some(), "{j}");
    assert_eq!(j["world_model_objects"][1]["object"], "platform", "{j}");
    let back: haic_learn::EvalReport = serde_json::from_value(j.clone()).unwrap();
    assert_eq!(back.world_model_objects, st.world_model_objects);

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
    // Stage 2's teacher is the frozen stage-1 one: the same row as the stage-1 checkpoint's,
    // its grip included; the student's contract carries no feedforward.
    let te2 = evaluate(&s2, &opts(EvalActor::Teacher)).unwrap();
    assert_eq!(te2.mean_return.to_bits(), te.mean_return.to_bits());
    assert_eq!(
        lc.meta.stage2.as_ref().unwrap().teacher_feedforward.grip_n,
        10.0
    );
    let frozen = haic_learn::policy::teacher_of(&lc, 1).unwrap();
    assert_eq!(
        frozen.feedforward,
        haic_env::Feedforward {
            grip_n: 10.0,
            ..haic_env::Feedforward::NONE
        }
    );
    assert_eq!(
        (
            lc.meta.contract.reference_grip_n,
            lc.meta.contract.reference_gravity,
            lc.meta.contract.residual_actions
        ),
        (0.0, false, false)
    );
    for d in [t, s1, s2] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// `log.csv` of `run` as (header, rows of fields).
fn log_rows(run: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(run.join("log.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    (
        head,
        lines
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect(),
    )
}

fn field(head: &[String], row: &[String], name: &str) -> f64 {
    let k = head
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {head:?}"));
    row[k]
        .parse()
        .unwrap_or_else(|_| panic!("{name} = {:?}", row[k]))
}

#[test]
fn the_periodic_evaluation_of_both_stages_is_the_student_haic_eval_sees_and_stage_2_keeps_its_best()
{
    let (t, s1, s2) = (tmp("pt"), tmp("ps1"), tmp("ps2"));
    train(teacher(&t, 1), &mut |_| {}).unwrap();
    let s1cfg = TrainConfig {
        stage1: Some(Stage1Config::default()),
        teacher: Some(t.clone()),
        eval_every: 1,
        ..teacher(&s1, 3)
    };
    train(s1cfg, &mut |_| {}).unwrap();
    let (head, rows) = log_rows(&s1);
    assert_eq!(rows.len(), 2, "stage 1 ran iterations 2 and 3");
    // The last row's student evaluation is the one `haic eval` runs on the checkpoint written at
    // that iteration: 4 episodes side by side under the table protocol, the run's seed.
    let one = EvalOptions {
        episodes: 4,
        parallel: 4,
        threads: 1,
        seed: 7,
        actor: EvalActor::Student,
        ..Default::default()
    };
    let ev = evaluate(&s1, &one).unwrap();
    let last = rows.last().unwrap();
    assert_eq!(
        field(&head, last, "eval_student/episode_length"),
        ev.mean_episode_length
    );
    assert_eq!(field(&head, last, "eval_student/success"), ev.success_rate);
    let mpbpe = ev
        .metrics
        .stats
        .iter()
        .find(|s| s.name == "E_mpbpe")
        .unwrap()
        .mean;
    assert!(
        (field(&head, last, "eval_student/mpbpe_mm") - mpbpe).abs() < 1e-9,
        "{mpbpe}"
    );
    // The teacher's columns evaluate the teacher, another policy.
    let te = evaluate(
        &s1,
        &EvalOptions {
            actor: EvalActor::Teacher,
            ..one.clone()
        },
    )
    .unwrap();
    assert_eq!(
        field(&head, last, "eval_episode_length"),
        te.mean_episode_length
    );
    assert!(
        !s1.join("best").exists(),
        "stage 1 keeps no best/ (a save would hard-copy its EMA adapters)"
    );

    let s2cfg = TrainConfig {
        finetune_from: Some(s1.clone()),
        stage2: Some(Stage2Config::default()),
        eval_every: 1,
        ..teacher(&s2, 5)
    };
    train(s2cfg, &mut |_| {}).unwrap();
    let (head, rows) = log_rows(&s2);
    assert_eq!(rows.len(), 2, "stage 2 ran iterations 4 and 5");
    for r in &rows {
        // Stage 2's acting policy is the student: both column groups agree.
        for (a, b) in [
            ("eval_success", "eval_student/success"),
            ("eval_episode_length", "eval_student/episode_length"),
        ] {
            assert_eq!(field(&head, r, a), field(&head, r, b), "{a} vs {b}");
        }
    }
    let ev2 = evaluate(&s2, &one).unwrap();
    assert_eq!(
        field(&head, rows.last().unwrap(), "eval_student/episode_length"),
        ev2.mean_episode_length
    );
    // best/ holds the student's best periodic evaluation, as a loadable stage-2 checkpoint.
    let rec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(s2.join("best/record.json")).unwrap())
            .unwrap();
    let it = rec["iteration"].as_u64().unwrap();
    assert!(it == 4 || it == 5, "{rec}");
    let k = rows
        .iter()
        .position(|r| field(&head, r, "iteration") == it as f64)
        .unwrap();
    // Its record pools that iteration's 4 periodic episodes with their confirmation: 12 more
    // episodes of the same checkpoint, which `haic eval --seed <run seed + offset>` reproduces.
    let confirmation = evaluate(
        &s2.join("best"),
        &EvalOptions {
            episodes: 12,
            parallel: 12,
            seed: 7 + haic_learn::BestEval::CONFIRM_SEED_OFFSET,
            ..one.clone()
        },
    )
    .unwrap();
    let pooled = (4.0 * field(&head, &rows[k], "eval_episode_length")
        + 12.0 * confirmation.mean_episode_length)
        / 16.0;
    let got = rec["eval_episode_length"].as_f64().unwrap();
    assert!((got - pooled).abs() < 1e-9, "{got} against {pooled}");
    assert_eq!(rec["episodes"].as_u64(), Some(16));
    let lc = LoadedCheckpoint::open(&s2.join("best")).unwrap();
    assert_eq!(
        (
            lc.meta.state.iteration,
            StudentPolicy::from_checkpoint(&lc, 1).unwrap().stage
        ),
        (it, 2)
    );
    for d in [t, s1, s2] {
        let _ = std::fs::remove_dir_all(d);
    }
}
