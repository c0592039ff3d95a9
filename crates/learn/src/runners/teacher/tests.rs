//! Unit tests of [`super`]: resumes bit for bit, refusals, determinism, the residual and
//! gravity-compensated teachers, the encoded teacher, the best evaluation's copy.

use super::*;
use crate::algorithms::PpoConfig;
use crate::checkpoint::list_checkpoints;
use crate::checkpoint::{latest_checkpoint, LoadedCheckpoint};
use crate::runners::stage1::Stage1Config;
use crate::runners::TIMING_COLUMNS;
use std::path::Path;

pub(super) fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("haic_learn_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

pub(super) fn cfg(out: &Path, iterations: u64) -> TrainConfig {
    TrainConfig {
        num_envs: 4,
        iterations: Some(iterations),
        seed: 7,
        checkpoint_every: 1,
        threads: 1,
        ..TrainConfig::new("default", out)
    }
}

fn params_of(path: &Path) -> Vec<f32> {
    LoadedCheckpoint::open(path)
        .unwrap()
        .learner(1)
        .unwrap()
        .ac
        .flat_params()
}

/// `log.csv` without its timing columns: one `Vec` of fields per row.
fn untimed_rows(dir: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines
        .map(|l| {
            l.split(',')
                .zip(&head)
                .filter(|(_, h)| !TIMING_COLUMNS.contains(h))
                .map(|(f, _)| f.to_string())
                .collect()
        })
        .collect()
}

/// Runs `make(dir, n)` uninterrupted, and again stopped after `cut + 1` iterations with its
/// checkpoint `cut + 1` removed (a kill between checkpoints), then resumed to `n` with
/// `resume_threads` and nothing else of the config: the two logs agree in every column but
/// the timings, row by row.
fn assert_resume_is_exact(
    name: &str,
    make: &dyn Fn(&Path, u64) -> TrainConfig,
    start: u64,
    cut: u64,
    n: u64,
    resume_threads: usize,
) {
    let (a, b) = (tmp(&format!("{name}_whole")), tmp(&format!("{name}_cut")));
    train(
        TrainConfig {
            checkpoint_every: cut,
            ..make(&a, n)
        },
        &mut |_| {},
    )
    .unwrap();
    train(
        TrainConfig {
            checkpoint_every: cut,
            ..make(&b, cut + 1)
        },
        &mut |_| {},
    )
    .unwrap();
    std::fs::remove_file(b.join(format!("checkpoints/ckpt_{:06}.bin", cut + 1))).unwrap();
    // Only the budget and the threads: every other field is a default the run must ignore.
    let mut again = TrainConfig::new("default", tmp("unused_out"));
    again.resume = Some(b.clone());
    again.iterations = Some(n);
    again.threads = resume_threads;
    let s = train(again, &mut |_| {}).unwrap();
    assert_eq!((s.iterations, s.iterations_this_run), (n, n - cut));
    let (ra, rb) = (untimed_rows(&a), untimed_rows(&b));
    assert_eq!(ra.len() as u64, n - start);
    for (k, (x, y)) in ra.iter().zip(&rb).enumerate() {
        assert_eq!(
            x,
            y,
            "{name}: row {} differs after a resume at {cut}",
            k + 1
        );
    }
    assert_eq!(ra.len(), rb.len());
    let lc = LoadedCheckpoint::open(&b).unwrap();
    let r = lc
        .meta
        .run
        .as_ref()
        .unwrap()
        .resumes
        .last()
        .unwrap()
        .clone();
    assert_eq!(
        (r.at_iteration, r.exact, r.threads),
        (cut, true, resume_threads)
    );
    for d in [a, b] {
        std::fs::remove_dir_all(d).ok();
    }
}

/// Teacher runs resumed on one and on two threads give the log of the run never stopped (the
/// periodic evaluation, the adaptive start sampler, randomization, pushes and resets all
/// crossing the resume).
#[test]
fn a_resumed_teacher_gives_the_log_of_the_run_never_stopped() {
    let make = |d: &Path, n: u64| TrainConfig {
        eval_every: 2,
        residual_actions: true,
        start_sampling: Some(haic_env::StartSamplingConfig::default()),
        ..cfg(d, n)
    };
    assert_resume_is_exact("exact_teacher_1", &make, 0, 3, 6, 1);
    assert_resume_is_exact("exact_teacher_2", &make, 0, 2, 5, 2);
}

/// Stage 1 (the `haic` variant and the `rma` one, whose history rings cross the resume) and
/// stage 2 resume exactly too.
#[test]
fn resumed_stage_1_and_stage_2_runs_give_the_logs_of_the_runs_never_stopped() {
    let s1 = |variant: crate::world_model::Variant| {
        move |d: &Path, n: u64| {
            let mut c = TrainConfig {
                residual_actions: true,
                eval_every: 2,
                ..cfg(d, n)
            };
            c.ppo.priv_encoder = Some(crate::modules::EncoderConfig::default());
            let mut st = Stage1Config::default();
            st.world_model.variant = variant;
            c.stage1 = Some(st);
            c
        }
    };
    assert_resume_is_exact(
        "exact_s1",
        &s1(crate::world_model::Variant::Haic),
        0,
        2,
        4,
        2,
    );
    assert_resume_is_exact(
        "exact_s1_rma",
        &s1(crate::world_model::Variant::Rma),
        0,
        2,
        4,
        1,
    );
    let from = tmp("exact_s2_from");
    train(s1(crate::world_model::Variant::Haic)(&from, 1), &mut |_| {}).unwrap();
    let s2 = |d: &Path, n: u64| TrainConfig {
        finetune_from: Some(from.clone()),
        ..TrainConfig {
            residual_actions: true,
            eval_every: 2,
            ..cfg(d, n)
        }
    };
    assert_resume_is_exact("exact_s2", &s2, 1, 3, 5, 2);
    std::fs::remove_dir_all(from).ok();
}

/// A checkpoint written before resumes were exact (no run settings, no resume state) is
/// refused naming both missing pieces; `env_state=fresh` continues it with fresh episodes,
/// recorded as such. A bad override is refused naming the key.
#[test]
fn an_older_checkpoint_is_refused_naming_what_it_lacks_or_continued_fresh_on_request() {
    let d = tmp("legacy");
    train(cfg(&d, 2), &mut |_| {}).unwrap();
    let lc = LoadedCheckpoint::open(&d).unwrap();
    let mut old = haic_nn::Checkpoint::new();
    for t in lc.ckpt.tensors() {
        if !t.name.starts_with("resume.") && !t.name.starts_with("meta.json") {
            old.put(&t.name, &t.shape, t.data.clone()).unwrap();
        }
    }
    let mut meta = lc.meta.clone();
    meta.run = None;
    let json = serde_json::to_string(&meta).unwrap();
    crate::checkpoint::put_bytes(&mut old, "meta.json", json.as_bytes()).unwrap();
    old.save_file(&lc.path).unwrap();
    let mut again = cfg(&tmp("unused_legacy"), 3);
    again.resume = Some(d.clone());
    let e = Trainer::new(&again).err().unwrap().to_string();
    assert!(
        e.contains("run's settings")
            && e.contains("environments' state")
            && e.contains("--override env_state=fresh"),
        "{e}"
    );
    again.overrides = vec![("env_state".into(), "fresh".into())];
    let s = train(again.clone(), &mut |_| {}).unwrap();
    assert_eq!(s.iterations, 3);
    let r = LoadedCheckpoint::open(&d)
        .unwrap()
        .meta
        .run
        .unwrap()
        .resumes;
    assert_eq!((r.len(), r[0].at_iteration, r[0].exact), (1, 2, false));
    assert_eq!(
        (
            r[0].overrides[0].key.as_str(),
            r[0].overrides[0].to.as_str()
        ),
        ("env_state", "fresh")
    );
    again.overrides = vec![("envs".into(), "none".into())];
    again.iterations = Some(4);
    let e = Trainer::new(&again).err().unwrap().to_string();
    assert!(e.contains("envs=none") && e.contains("whole number"), "{e}");
    let mut fresh = cfg(&tmp("unused_fresh"), 1);
    fresh.overrides = vec![("envs".into(), "8".into())];
    assert!(Trainer::new(&fresh)
        .err()
        .unwrap()
        .to_string()
        .contains("goes with --resume"));
    std::fs::remove_dir_all(d).ok();
}

/// Resume reads the newest checkpoint that reads back whole: a truncated newest file is
/// skipped, named in `skipped`; the writes are atomic (no `.tmp` left beside them).
#[test]
fn a_truncated_newest_checkpoint_is_skipped_with_its_name() {
    let d = tmp("truncated");
    train(
        TrainConfig {
            checkpoint_every: 1,
            ..cfg(&d, 3)
        },
        &mut |_| {},
    )
    .unwrap();
    let newest = d.join("checkpoints/ckpt_000003.bin");
    let bytes = std::fs::read(&newest).unwrap();
    std::fs::write(&newest, &bytes[..bytes.len() / 2]).unwrap();
    let lc = LoadedCheckpoint::open(&d).unwrap();
    assert_eq!(lc.meta.state.iteration, 2);
    assert!(
        lc.skipped.len() == 1 && lc.skipped[0].contains("ckpt_000003.bin"),
        "{:?}",
        lc.skipped
    );
    let mut again = TrainConfig::new("default", tmp("unused_trunc"));
    again.resume = Some(d.clone());
    again.iterations = Some(4);
    assert_eq!(train(again, &mut |_| {}).unwrap().iterations, 4);
    let left: Vec<_> = std::fs::read_dir(d.join("checkpoints"))
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(left.is_empty());
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn same_seed_gives_bit_identical_parameters_after_two_iterations() {
    let (a, b, c) = (tmp("det_a"), tmp("det_b"), tmp("det_c"));
    let mut rows = Vec::new();
    let sa = train(cfg(&a, 2), &mut |r| rows.push(r.clone())).unwrap();
    let sb = train(cfg(&b, 2), &mut |_| {}).unwrap();
    let sc = train(
        TrainConfig {
            seed: 8,
            ..cfg(&c, 2)
        },
        &mut |_| {},
    )
    .unwrap();
    assert_eq!(
        (sa.iterations, sa.env_steps, sa.stopped),
        (2, 2 * 32 * 4, StopReason::Iterations)
    );
    let (pa, pb, pc) = (
        params_of(&sa.checkpoint),
        params_of(&sb.checkpoint),
        params_of(&sc.checkpoint),
    );
    assert!(
        pa.iter().zip(&pb).all(|(x, y)| x.to_bits() == y.to_bits()),
        "same seed must give the same bits"
    );
    assert_ne!(pa, pc, "another seed gives other parameters");
    // The update moved the parameters away from the initialization.
    let init = Ppo::new(
        PpoConfig::default(),
        sa_dims(&sa.checkpoint),
        sa_dims(&sa.checkpoint),
        23,
        7,
        1,
    )
    .unwrap()
    .ac
    .flat_params();
    assert_ne!(pa, init);
    // Logs: one row per iteration, finite losses; config.toml parses.
    assert_eq!(rows.len(), 2);
    assert!(rows
        .iter()
        .all(|r| r.value_loss.is_finite() && r.kl.is_finite() && r.steps_per_s > 0.0));
    let log = std::fs::read_to_string(a.join("log.csv")).unwrap();
    assert_eq!(log.lines().count(), 3);
    assert!(log.lines().next().unwrap().contains("rew/contact"));
    let conf: toml::Table = std::fs::read_to_string(a.join("config.toml"))
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(conf["task"].as_str(), Some("default"));
    assert!(a.join("curves.png").is_file());
    assert!(a.join("checkpoints/ckpt_000002.json").is_file());
    for d in [a, b, c] {
        std::fs::remove_dir_all(d).ok();
    }
}

/// `gravity_ff`: the contract records it, the checkpoint's policy adds the envs' gravity
/// compensation to the reference, and it is refused without residual actions.
#[test]
fn a_gravity_compensated_teacher_adds_the_bias_offsets_to_its_reference() {
    let d = tmp("gravity");
    let c = TrainConfig {
        residual_actions: true,
        gravity_ff: true,
        ..cfg(&d, 1)
    };
    let tr = Trainer::new(&c).unwrap();
    assert!(tr.contract.reference_gravity);
    let mut pol = crate::teacher_policy::TeacherPolicy::from_actor_critic(&tr.ppo.ac, true, 1);
    let mut plain = vec![0f32; 4 * NUM_ACTIONS];
    pol.act_env(&tr.venv, &mut plain);
    pol.feedforward.gravity = true;
    let mut with = vec![0f32; 4 * NUM_ACTIONS];
    pol.act_env(&tr.venv, &mut with);
    let mut g = vec![0f32; 4 * NUM_ACTIONS];
    tr.venv.gravity_actions(&mut g);
    for ((w, p), g) in with.iter().zip(&plain).zip(&g) {
        assert!((w - p - g).abs() < 1e-6, "{w} = {p} + {g}?");
    }
    // The legs get none, the arms some.
    assert!(g
        .chunks(NUM_ACTIONS)
        .all(|e| e[..12].iter().all(|&x| x == 0.0)));
    assert!(g.iter().any(|&x| x.abs() > 0.05), "{g:?}");
    drop(tr);
    let s = train(c, &mut |_| {}).unwrap();
    let lc = LoadedCheckpoint::open(&s.checkpoint).unwrap();
    assert!(lc.meta.contract.reference_gravity);
    assert!(
        crate::teacher_policy::TeacherPolicy::from_checkpoint(&lc, 1)
            .unwrap()
            .feedforward
            .gravity
    );
    std::fs::remove_dir_all(&d).ok();
    let e = TrainConfig {
        residual_actions: false,
        gravity_ff: true,
        ..cfg(&tmp("gravity_no_res"), 1)
    };
    assert!(Trainer::new(&e)
        .err()
        .unwrap()
        .to_string()
        .contains("residual"));
}

/// `grip_ff_n` and `pregrasp_s`: recorded in the contract and read back with the checkpoint's
/// policy (old contracts without them read as 0); refused without residual actions, below 0,
/// or (the pre-grasp window) without a grip force.
#[test]
fn a_grip_teacher_records_its_force_in_the_contract() {
    let d = tmp("grip");
    let c = TrainConfig {
        residual_actions: true,
        grip_ff_n: 10.0,
        pregrasp_s: 0.3,
        ..cfg(&d, 1)
    };
    let s = train(c, &mut |_| {}).unwrap();
    let lc = LoadedCheckpoint::open(&s.checkpoint).unwrap();
    assert_eq!(
        (
            lc.meta.contract.reference_grip_n,
            lc.meta.contract.reference_pregrasp_s
        ),
        (10.0, 0.3)
    );
    let pol = crate::teacher_policy::TeacherPolicy::from_checkpoint(&lc, 1).unwrap();
    assert_eq!(
        pol.feedforward,
        haic_env::Feedforward {
            grip_n: 10.0,
            pregrasp_s: 0.3,
            ..haic_env::Feedforward::NONE
        }
    );
    let mut json: serde_json::Value = serde_json::to_value(&lc.meta.contract).unwrap();
    json.as_object_mut().unwrap().remove("reference_grip_n");
    json.as_object_mut().unwrap().remove("reference_pregrasp_s");
    let old: PolicyContract = serde_json::from_value(json).unwrap();
    assert_eq!((old.reference_grip_n, old.reference_pregrasp_s), (0.0, 0.0));
    std::fs::remove_dir_all(&d).ok();
    let e = TrainConfig {
        residual_actions: false,
        grip_ff_n: 10.0,
        ..cfg(&tmp("grip_no_res"), 1)
    };
    assert!(Trainer::new(&e)
        .err()
        .unwrap()
        .to_string()
        .contains("residual"));
    let n = TrainConfig {
        residual_actions: true,
        grip_ff_n: -1.0,
        ..cfg(&tmp("grip_neg"), 1)
    };
    assert!(Trainer::new(&n)
        .err()
        .unwrap()
        .to_string()
        .contains("grip_ff_n"));
    let p = TrainConfig {
        residual_actions: true,
        pregrasp_s: 0.3,
        ..cfg(&tmp("pregrasp_no_grip"), 1)
    };
    assert!(Trainer::new(&p)
        .err()
        .unwrap()
        .to_string()
        .contains("needs grip_ff_n"));
}

#[test]
fn a_residual_teacher_starts_on_the_reference_and_logs_its_nominal_evaluation() {
    let d = tmp("residual");
    let c = TrainConfig {
        residual_actions: true,
        start_sampling: Some(haic_env::StartSamplingConfig::default()),
        eval_every: 1,
        ..cfg(&d, 1)
    };
    let tr = Trainer::new(&c).unwrap();
    assert!(tr.contract.residual_actions);
    assert!((tr.ppo.cfg.actor_output_gain - 0.01).abs() < 1e-9);
    // The periodic evaluation runs the table protocol (the training randomization, pushes,
    // noise), 4 episodes; asked for, the nominal diagnostic at the middle of every range.
    assert_eq!(
        (tr.settings.eval_episodes, tr.settings.eval_physics),
        (4, crate::Physics::Randomized)
    );
    assert_eq!(tr.eval_spec.cfg.events, tr.spec().cfg.events);
    assert_eq!(tr.eval_spec.cfg.randomization, tr.spec().cfg.randomization);
    let nominal = Trainer::new(&TrainConfig {
        eval_physics: crate::Physics::Nominal,
        ..cfg(&tmp("residual_nominal"), 1)
    })
    .unwrap();
    assert!(
        !nominal.eval_spec.cfg.events.push
            && nominal.eval_spec.cfg.randomization.action_delay_ms == [80.0, 80.0]
    );
    drop(nominal);
    // Untrained: the deterministic action is the reference action within a few hundredths.
    let mut pol = crate::teacher_policy::TeacherPolicy::from_actor_critic(&tr.ppo.ac, true, 1);
    let mut a = vec![0f32; 4 * NUM_ACTIONS];
    pol.act_env(&tr.venv, &mut a);
    let worst = a
        .iter()
        .zip(&tr.venv.ref_actions)
        .map(|(x, r)| (x - r).abs())
        .fold(0f32, f32::max);
    assert!(worst < 0.1, "{worst}");
    assert!(
        tr.venv.ref_actions.iter().any(|r| r.abs() > 0.1),
        "the reference is not the default pose"
    );
    let eval_spec = tr.eval_spec.clone();
    drop(tr);
    let mut rows = Vec::new();
    let s = train(c, &mut |r| rows.push(r.clone())).unwrap();
    let r = &rows[0];
    assert!(
        (0.0..=1.0).contains(&r.eval_success),
        "a success rate: {}",
        r.eval_success
    );
    assert!(
        r.eval_episode_length >= 1.0 && r.eval_mpbpe_mm.is_finite(),
        "{r:?}"
    );
    assert!(r.start_entropy > 0.0 && r.start_entropy <= 1.0 + 1e-9);
    let log = std::fs::read_to_string(d.join("log.csv")).unwrap();
    let head: Vec<&str> = log.lines().next().unwrap().split(',').collect();
    let row: Vec<&str> = log.lines().nth(1).unwrap().split(',').collect();
    let k = head
        .iter()
        .position(|h| *h == "eval_episode_length")
        .unwrap();
    assert!(!row[k].is_empty());
    assert!(head.contains(&"term/fall") && head.contains(&"term/object_pos"));
    // The best periodic evaluation is kept in `best/`, with its record: the periodic episodes
    // (4) pooled with their confirmation, 12 more episodes of the same checkpoint seeded by the
    // run's seed plus the offset.
    let best = BestEval::load(&d.join("best"))
        .unwrap()
        .expect("a best record");
    let kept = list_checkpoints(&d.join("best")).unwrap();
    assert_eq!(kept.len(), 1);
    let lc = LoadedCheckpoint::open(&kept[0].1).unwrap();
    let mut pol = crate::teacher_policy::TeacherPolicy::from_checkpoint(&lc, 1).unwrap();
    let seed = 7 + BestEval::CONFIRM_SEED_OFFSET;
    let (more, _) = crate::policy::run_episodes(&mut pol, &eval_spec, 12, 12, seed, 1).unwrap();
    let more_len = more.iter().map(|i| i.length as f64).sum::<f64>() / 12.0;
    let pooled = (4.0 * r.eval_episode_length + 12.0 * more_len) / 16.0;
    assert_eq!((best.iteration, best.episodes), (1, 16));
    // A fresh run's first periodic result is always confirmed; the summary counts it.
    assert!(
        (1..=rows.len() as u64).contains(&s.confirmations) && s.confirm_s > 0.0,
        "{} confirmations, {} s",
        s.confirmations,
        s.confirm_s
    );
    assert!(s.confirm_s < s.wall_s, "{} of {} s", s.confirm_s, s.wall_s);
    assert!(
        (best.eval_episode_length - pooled).abs() < 1e-9,
        "{} against {pooled} (periodic {}, confirmation {more_len})",
        best.eval_episode_length,
        r.eval_episode_length
    );
    // The checkpoint records the residual contract; evaluation adds the reference back.
    let lc = LoadedCheckpoint::open(&s.checkpoint).unwrap();
    assert!(lc.meta.contract.residual_actions);
    assert!(!lc.meta.state.start_failures.is_empty());
    std::fs::remove_dir_all(d).ok();
}

fn sa_dims(ckpt: &Path) -> usize {
    LoadedCheckpoint::open(ckpt)
        .unwrap()
        .meta
        .contract
        .actor_dim()
}

#[test]
fn an_interrupted_run_resumes_from_its_checkpoint_and_reaches_the_target() {
    let d = tmp("resume");
    // 3 iterations, checkpoints every 2: the last checkpoint (2) is behind the log (3), as
    // after a kill between checkpoints; a half-written row is appended as a kill would.
    let s1 = train(
        TrainConfig {
            checkpoint_every: 2,
            ..cfg(&d, 3)
        },
        &mut |_| {},
    )
    .unwrap();
    assert_eq!(s1.iterations, 3);
    std::fs::remove_file(d.join("checkpoints/ckpt_000003.bin")).unwrap();
    std::fs::remove_file(d.join("checkpoints/ckpt_000003.json")).unwrap();
    {
        use std::io::Write;
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(d.join("log.csv"))
            .unwrap();
        write!(f, "4,512,12.5,0.1").unwrap();
    }
    let (it, ck2) = latest_checkpoint(&d.join("checkpoints")).unwrap().unwrap();
    assert_eq!(it, 2);
    let saved = LoadedCheckpoint::open(&ck2).unwrap();
    let saved_ppo = saved.learner(1).unwrap();
    // The resumed learner equals the checkpoint bit for bit (weights, log σ, normalizers, Adam).
    let resumed = Trainer::new(&TrainConfig {
        resume: Some(d.clone()),
        ..cfg(&tmp("unused"), 4)
    })
    .unwrap();
    assert_eq!(resumed.state.iteration, 2);
    assert_eq!(resumed.state.env_steps, 2 * 32 * 4);
    assert_eq!(resumed.run_dir, d);
    assert!(resumed
        .ppo
        .ac
        .flat_params()
        .iter()
        .zip(saved_ppo.ac.flat_params())
        .all(|(a, b)| a.to_bits() == b.to_bits()));
    assert_eq!(resumed.ppo.ac, saved_ppo.ac);
    assert_eq!(resumed.ppo.adam, saved_ppo.adam);
    drop(resumed);
    let s2 = train(
        TrainConfig {
            resume: Some(d.clone()),
            ..cfg(&tmp("unused"), 4)
        },
        &mut |_| {},
    )
    .unwrap();
    assert_eq!(
        (s2.iterations, s2.iterations_this_run, s2.env_steps),
        (4, 2, 4 * 32 * 4)
    );
    let log = std::fs::read_to_string(d.join("log.csv")).unwrap();
    let its: Vec<u64> = log
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(its, vec![1, 2, 3, 4], "{log}");
    let ck: Vec<u64> = crate::checkpoint::list_checkpoints(&d.join("checkpoints"))
        .unwrap()
        .iter()
        .map(|c| c.0)
        .collect();
    // The run's own cadence (every 2), not the resuming config's (every 1): checkpoint 3 was
    // removed above and is not written again.
    assert_eq!(ck, vec![2, 4]);
    let conf: toml::Table = std::fs::read_to_string(d.join("config.toml"))
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(conf["resumed_at_iteration"].as_integer(), Some(2));
    // A fresh run into a folder with checkpoints is refused.
    let err = train(cfg(&d, 5), &mut |_| {}).unwrap_err().to_string();
    assert!(err.contains("resume"), "{err}");
    std::fs::remove_dir_all(d).ok();
}

/// The privileged encoder end to end: same seed ⇒ same bits, the contract records the
/// encoder, resume restores it bit for bit, a run asking for the other actor is refused, and
/// evaluation runs it (and refuses tensors that disagree with the contract).
#[test]
fn an_encoded_teacher_is_deterministic_resumes_bit_exactly_and_refuses_a_mismatch() {
    let (a, b) = (tmp("enc_a"), tmp("enc_b"));
    let enc = |out: &Path, it: u64| {
        let mut c = cfg(out, it);
        c.ppo.priv_encoder = Some(crate::modules::EncoderConfig::default());
        c
    };
    let sa = train(enc(&a, 2), &mut |_| {}).unwrap();
    let sb = train(enc(&b, 2), &mut |_| {}).unwrap();
    let (pa, pb) = (params_of(&sa.checkpoint), params_of(&sb.checkpoint));
    assert!(pa.len() == pb.len() && pa.iter().zip(&pb).all(|(x, y)| x.to_bits() == y.to_bits()));
    let lc = LoadedCheckpoint::open(&sa.checkpoint).unwrap();
    let spec = TaskSpec::builtin("default", &haic_env::spec::default_data_root()).unwrap();
    let (p, q) = (spec.layout.policy.dim(), spec.layout.privileged.dim());
    let k = &lc.meta.contract;
    assert_eq!(k.priv_encoder_sizes, Some(vec![q, 256, 256]));
    assert_eq!(k.actor_sizes, vec![p + 256, 512, 256, 256, 23]);
    assert_eq!(k.critic_sizes[0], p + q);
    // The update trained the encoder: its parameters left their initialization.
    let learner = lc.learner(1).unwrap();
    let init = Ppo::new_split(lc.meta.ppo.clone(), p + q, p, p + q, 23, 7, 1).unwrap();
    assert_eq!(learner.ac.groups().len(), 4);
    assert_ne!(learner.ac.groups()[3].values, init.ac.groups()[3].values);
    assert_eq!(learner.ac.groups()[3].len(), init.ac.groups()[3].len());
    // Resume: the learner equals the checkpoint bit for bit and continues.
    let resumed = Trainer::new(&TrainConfig {
        resume: Some(a.clone()),
        ..cfg(&tmp("unused"), 3)
    })
    .unwrap();
    assert_eq!(resumed.ppo.ac, learner.ac);
    assert_eq!(resumed.ppo.adam, learner.adam);
    drop(resumed);
    let s3 = train(
        TrainConfig {
            resume: Some(a.clone()),
            ..cfg(&tmp("unused"), 3)
        },
        &mut |_| {},
    )
    .unwrap();
    assert_eq!(s3.iterations, 3);
    // Asking for a plain actor on an encoded checkpoint is refused, and vice versa.
    let no = TrainConfig {
        resume: Some(a.clone()),
        resume_priv_encoder: Some(false),
        ..cfg(&tmp("unused"), 4)
    };
    let e = Trainer::new(&no).err().unwrap().to_string();
    assert!(
        e.contains("privileged encoder") && e.contains("asks for none"),
        "{e}"
    );
    let plain = tmp("enc_plain");
    train(cfg(&plain, 1), &mut |_| {}).unwrap();
    let yes = TrainConfig {
        resume: Some(plain.clone()),
        resume_priv_encoder: Some(true),
        ..cfg(&tmp("unused"), 2)
    };
    let e = Trainer::new(&yes).err().unwrap().to_string();
    assert!(
        e.contains("privileged encoder") && e.contains("has none"),
        "{e}"
    );
    assert!(Trainer::new(&TrainConfig {
        resume_priv_encoder: Some(false),
        ..yes
    })
    .is_ok());
    // A policy-only actor cannot have the encoder.
    let mut po = enc(&tmp("enc_po"), 1);
    po.actor_policy_only = true;
    assert!(Trainer::new(&po)
        .err()
        .unwrap()
        .to_string()
        .contains("privileged"));
    // The encoded actor runs episodes (`haic_eval::evaluate` runs it so); its latent is [n, 256].
    let (lc, spec) =
        crate::checkpoint::open_for_task(&a, None, &haic_env::spec::default_data_root()).unwrap();
    assert_eq!(lc.meta.state.iteration, 3);
    let mut pol = crate::teacher_policy::TeacherPolicy::from_checkpoint(&lc, 1).unwrap();
    let (infos, _) = crate::policy::run_episodes(&mut pol, &Arc::new(spec), 1, 1, 0, 1).unwrap();
    assert_eq!(infos.len(), 1);
    let (po_, pr) = (vec![0.1f32; 2 * p], vec![-0.2f32; 2 * q]);
    let lat = pol.priv_feature(&po_, p, &pr, q, 2).unwrap().to_vec();
    assert!(lat.len() == 2 * 256 && lat.iter().all(|v| v.is_finite()) && lat[..256] == lat[256..]);
    // Tensors that disagree with the recorded contract are refused.
    let mut bad = lc.clone();
    bad.meta.contract.priv_encoder_sizes = None;
    let e = crate::teacher_policy::TeacherPolicy::from_checkpoint(&bad, 1)
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("privileged encoder") && e.contains("contract records none"),
        "{e}"
    );
    let mut bad = lc.clone();
    bad.meta.contract.actor_sizes[1] = 64;
    let e = crate::teacher_policy::TeacherPolicy::from_checkpoint(&bad, 1)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("actor MLP"), "{e}");
    for d in [a, b, plain, tmp("unused")] {
        std::fs::remove_dir_all(d).ok();
    }
}

#[test]
fn a_checkpoint_for_another_observation_layout_is_refused_naming_the_term() {
    let d = tmp("contract");
    let s = train(cfg(&d, 1), &mut |_| {}).unwrap();
    let task = d.join("more_actions.toml");
    std::fs::write(
        &task,
        "extends = \"base\"\nclip = \"embedded:default\"\n[observation]\nprev_actions = 2\n",
    )
    .unwrap();
    let base = haic_env::builtin_task("default").unwrap();
    assert_ne!(
        base.observation.prev_actions, 2,
        "the test needs a different layout"
    );
    let root = haic_env::spec::default_data_root();
    let err =
        crate::checkpoint::open_for_task(&s.checkpoint, Some(&task.display().to_string()), &root)
            .err()
            .unwrap()
            .to_string();
    assert!(
        err.contains("prev_actions") && err.contains("policy"),
        "{err}"
    );
    // Its own task fits (the evaluation with the paper's metrics: `haic-eval`'s tests).
    let (lc, _) = crate::checkpoint::open_for_task(&d, None, &root).unwrap();
    assert_eq!(lc.meta.state.iteration, 1);
    std::fs::remove_dir_all(d).ok();
}

/// `[observation] dynamics_to_actor = false` (the paper's: dynamics parameters for the critic
/// only): an encoded residual teacher's critic reads `policy ++ privileged ++ dynamics` (its
/// width the actor input's + n_dyn, recorded in the contract), the run resumes bit for bit,
/// stage 1 from it and stage 2 from that run, and the default task refuses its checkpoint,
/// naming the switch.
#[test]
fn a_teacher_whose_dynamics_reach_only_the_critic_trains_resumes_and_hands_over() {
    let dir = tmp("dyn_critic_task");
    std::fs::create_dir_all(&dir).unwrap();
    let task = dir.join("dyn_critic.toml");
    std::fs::write(
        &task,
        "extends = \"default\"\n[observation]\ndynamics_to_actor = false\n",
    )
    .unwrap();
    let task = task.display().to_string();
    let make = |d: &Path, n: u64| {
        let mut c = TrainConfig {
            residual_actions: true,
            eval_every: 2,
            task: task.clone(),
            ..cfg(d, n)
        };
        c.ppo.priv_encoder = Some(crate::modules::EncoderConfig::default());
        c
    };
    let a = tmp("dyn_critic_teacher");
    let s = train(make(&a, 2), &mut |_| {}).unwrap();
    let root = haic_env::spec::default_data_root();
    let spec = TaskSpec::builtin("default", &root).unwrap();
    let (p, q, n_dyn) = (
        spec.layout.policy.dim(),
        spec.layout.privileged.dim(),
        spec.dr.num_privileged(),
    );
    let lc = LoadedCheckpoint::open(&s.checkpoint).unwrap();
    let k = &lc.meta.contract;
    assert_eq!(k.actor_input, ["policy", "privileged"]);
    assert_eq!(k.critic_input, ["policy", "privileged", "dynamics"]);
    assert_eq!(k.group("dynamics").unwrap().dim(), n_dyn);
    assert_eq!(k.group("privileged").unwrap().dim(), q - n_dyn);
    assert_eq!(k.priv_encoder_sizes, Some(vec![q - n_dyn, 256, 256]));
    assert_eq!(k.critic_sizes[0], p + q);
    let learner = lc.learner(1).unwrap();
    assert_eq!(learner.ac.actor_in(), p + q - n_dyn);
    assert_eq!(learner.ac.critic_in(), learner.ac.actor_in() + n_dyn);
    assert!(!lc.meta.task_config.observation.dynamics_to_actor);
    // The default task's layout is another one: refused, naming the groups and the switch.
    let e = crate::checkpoint::open_for_task(&s.checkpoint, Some("default"), &root)
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("dynamics") && e.contains("dynamics_to_actor"),
        "{e}"
    );
    assert_resume_is_exact("dyn_critic", &make, 0, 1, 3, 1);
    // Stage 1 from the teacher (one iteration), stage 2 from that (one iteration): the critic
    // carries over with its dynamics columns.
    let s1 = tmp("dyn_critic_s1");
    let r1 = train(
        TrainConfig {
            teacher: Some(a.clone()),
            stage1: Some(Stage1Config::default()),
            ..make(&s1, 3)
        },
        &mut |_| {},
    )
    .unwrap();
    assert_eq!((r1.iterations, r1.iterations_this_run), (3, 1));
    let s2 = tmp("dyn_critic_s2");
    let r2 = train(
        TrainConfig {
            finetune_from: Some(s1.clone()),
            ..make(&s2, 4)
        },
        &mut |_| {},
    )
    .unwrap();
    assert_eq!((r2.iterations, r2.iterations_this_run), (4, 1));
    let lc2 = LoadedCheckpoint::open(&r2.checkpoint).unwrap();
    assert_eq!(
        lc2.meta.contract.critic_input,
        ["policy", "privileged", "dynamics"]
    );
    assert_eq!(lc2.learner(1).unwrap().ac.critic_in(), p + q);
    for d in [dir, a, s1, s2, tmp("unused_out")] {
        std::fs::remove_dir_all(d).ok();
    }
}
