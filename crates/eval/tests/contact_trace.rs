//! `haic_eval::contact_trace` against the real default task: standing still (zero actions), the
//! trace starts on the reference, advances one frame per step, carries the clip's contact labels
//! from the grasp frame, and has one row per step of the episode.

use std::sync::Arc;

use haic_env::VecEnv;
use haic_learn::policy::EvalPolicy;

/// Standing still: zero actions (the `zero` baseline as a policy).
struct Zero;

impl EvalPolicy for Zero {
    fn act_env(&mut self, _: &VecEnv, out: &mut [f32]) -> Result<(), haic_learn::LearnError> {
        out.fill(0.0);
        Ok(())
    }
    fn kind(&self) -> &'static str {
        "zero"
    }
}

#[test]
fn a_trace_starts_on_the_reference_and_follows_the_clips_labels() {
    let mut spec =
        haic_env::TaskSpec::builtin("default", &haic_env::spec::default_data_root()).unwrap();
    spec.cfg.make_nominal();
    let spec = Arc::new(spec);
    let rows = haic_eval::contact_trace::trace_episode(&mut Zero, &spec, 0, 0).unwrap();
    let (infos, _) = haic_env::run_episodes_with(
        &mut |_: &VecEnv, _: &haic_env::BatchStep<'_>, out: &mut [f32]| out.fill(0.0),
        &spec,
        1,
        1,
        0,
        1,
        0,
    )
    .unwrap();
    assert_eq!(rows.len(), infos[0].length, "one row per step");
    assert!(
        rows.iter()
            .enumerate()
            .all(|(k, r)| r.step == k && r.frame == k),
        "frames advance by one"
    );
    let first = &rows[0].objects[0];
    for e in 0..2 {
        for a in 0..3 {
            assert!(
                (first.local_m[e][a] - first.ref_local_m[e][a]).abs() < 0.02,
                "reset on the reference: {first:?}"
            );
        }
    }
    assert!((rows[0].pelvis_z_m - rows[0].ref_pelvis_z_m).abs() < 0.02);
    let grasp = haic_sim::default_clip::GRASP_FRAME;
    assert!(
        rows.len() > grasp + 5,
        "zero actions stand past the grasp ({} steps)",
        rows.len()
    );
    assert!(rows[..grasp].iter().all(|r| r.objects[0].label == [0, 0]));
    assert!(rows[grasp..].iter().all(|r| r.objects[0].label == [1, 1]));
    // Standing still, the hands never reach the box on its platform: labelled, never touching.
    let s = haic_eval::contact_trace::contact_summary(&rows);
    assert_eq!(s[0][0].labelled, rows.len() - grasp);
    assert!(
        s[0][0].miss_m > 0.05 && s[0][1].miss_m > 0.05,
        "far from the clip's grasp: {s:?}"
    );
    // The offset is the mean of the per-step differences, whose norms average to the miss.
    for e in 0..2 {
        let o = s[0][e].offset_m;
        let n = (o[0] * o[0] + o[1] * o[1] + o[2] * o[2]).sqrt();
        assert!(n <= s[0][e].miss_m + 1e-12, "{s:?}");
    }
}
