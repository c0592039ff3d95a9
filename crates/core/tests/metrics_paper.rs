//! Each metric against a small example worked by hand: 3 frames, 2 bodies (root + one), 2 joints,
//! 1 object. Positions are in metres, so an error of 0.001 m reads as 1 mm.

use std::f64::consts::FRAC_PI_2;

use haic_core::math::{quat_from_axis_angle, Quat, Vec3, QUAT_IDENTITY};
use haic_core::metrics::*;

const EPS: f64 = 1e-9;

fn frame(
    bodies: [Vec3; 2],
    quats: [Quat; 2],
    joints: [f64; 2],
    obj: Vec3,
    obj_q: Quat,
) -> FrameState {
    FrameState {
        body_pos: bodies.to_vec(),
        body_quat: quats.to_vec(),
        body_lin_vel: vec![[0.0; 3]; 2],
        body_ang_vel: vec![[0.0; 3]; 2],
        joint_pos: joints.to_vec(),
        joint_vel: vec![0.0; 2],
        object_pos: vec![obj],
        object_quat: vec![obj_q],
        object_lin_vel: vec![[0.0; 3]],
        object_ang_vel: vec![[0.0; 3]],
    }
}

fn rx(angle: f64) -> Quat {
    quat_from_axis_angle([1.0, 0.0, 0.0], angle)
}

/// Reference: root at x = 0, 0.01, 0.03 (m); body 1 one metre above the root; joints 0; object at
/// y = 0, 0, 0.004; all orientations identity.
///
/// Actual:
/// * frame 0: root +0.003 in x, body 1 +0.004 in y (relative to the reference positions);
/// * frame 1: root and body 1 both shifted +0.002 in z (a pure root offset);
/// * frame 2: exact positions.
/// * body 1 orientation: 90° about x at frame 0, identity after; root always identity.
/// * joints: (0.01, −0.02), (0, 0), (0.03, 0).
/// * object: y = 0.003, 0, 0.004; orientation 90° about x at frame 2.
fn example() -> EpisodeRecord {
    let id = QUAT_IDENTITY;
    let reference = vec![
        frame(
            [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
            [id, id],
            [0.0, 0.0],
            [0.0; 3],
            id,
        ),
        frame(
            [[0.01, 0.0, 0.0], [0.01, 0.0, 1.0]],
            [id, id],
            [0.0, 0.0],
            [0.0; 3],
            id,
        ),
        frame(
            [[0.03, 0.0, 0.0], [0.03, 0.0, 1.0]],
            [id, id],
            [0.0, 0.0],
            [0.0, 0.004, 0.0],
            id,
        ),
    ];
    let actual = vec![
        frame(
            [[0.003, 0.0, 0.0], [0.0, 0.004, 1.0]],
            [id, rx(FRAC_PI_2)],
            [0.01, -0.02],
            [0.0, 0.003, 0.0],
            id,
        ),
        frame(
            [[0.01, 0.0, 0.002], [0.01, 0.0, 1.002]],
            [id, id],
            [0.0, 0.0],
            [0.0; 3],
            id,
        ),
        frame(
            [[0.03, 0.0, 0.0], [0.03, 0.0, 1.0]],
            [id, id],
            [0.03, 0.0],
            [0.0, 0.004, 0.0],
            rx(FRAC_PI_2),
        ),
    ];
    EpisodeRecord::from_frames(0.02, actual, reference).unwrap()
}

fn assert_close(got: Option<f64>, want: f64) {
    let got = got.expect("metric defined");
    assert!((got - want).abs() < EPS, "got {got}, want {want}");
}

#[test]
fn global_body_position_error() {
    // Per frame and body, ‖p − p̂‖ in mm: frame 0: 3, 4; frame 1: 2, 2; frame 2: 0, 0.
    // Mean = (3 + 4 + 2 + 2 + 0 + 0) / 6 = 11/6.
    assert_close(g_mpbpe(&example()), 11.0 / 6.0);
}

#[test]
fn root_relative_body_position_error() {
    // Root: always 0. Body 1 relative to the root, actual − reference:
    // frame 0: (0 − 0.003, 0.004, 1) − (0, 0, 1) = (−3, 4, 0) mm → 5 mm;
    // frame 1: (0, 0, 1) − (0, 0, 1) → 0 (the z offset is shared with the root);
    // frame 2: 0. Mean over 6 entries = 5/6.
    assert_close(mpbpe(&example()), 5.0 / 6.0);
}

#[test]
fn body_orientation_error() {
    // Only body 1 at frame 0 is off, by π/2 rad = 1570.796… × 10⁻³ rad; mean over 6 = π/2 · 1000 / 6.
    assert_close(mpboe(&example()), FRAC_PI_2 * 1000.0 / 6.0);
}

#[test]
fn joint_position_error() {
    // |θ − θ̂| in 10⁻³ rad: frame 0: 10, 20; frame 1: 0, 0; frame 2: 30, 0. Mean = 60/6 = 10.
    assert_close(mpjpe(&example()), 10.0);
}

#[test]
fn joint_velocity_error() {
    // Δθ (reference Δθ̂ = 0): frame 1: (0 − 0.01, 0 + 0.02) → 10, 20; frame 2: (0.03, 0) → 30, 0.
    // Mean over frames 1–2 and 2 joints = 60/4 = 15 (10⁻³ rad/frame).
    assert_close(mpjve(&example()), 15.0);
}

#[test]
fn body_velocity_error() {
    // Error e_t = p_t − p̂_t (mm), so Δp − Δp̂ = e_t − e_{t−1}.
    // e: root (3,0,0), (0,0,2), 0; body 1 (0,4,0), (0,0,2), 0.
    // Frame 1: root (−3,0,2) → √13; body 1 (0,−4,2) → √20. Frame 2: root (0,0,−2) → 2; body 1 → 2.
    // Mean = (√13 + √20 + 4) / 4.
    assert_close(mpbve(&example()), (13f64.sqrt() + 20f64.sqrt() + 4.0) / 4.0);
}

#[test]
fn body_acceleration_error() {
    // Δ²p − Δ²p̂ = e_2 − 2e_1 + e_0 at frame 2 only:
    // root 0 − (0,0,4) + (3,0,0) = (3,0,−4) → 5; body 1 (0,4,−4) → √32. Mean = (5 + √32) / 2.
    assert_close(mpbae(&example()), (5.0 + 32f64.sqrt()) / 2.0);
}

#[test]
fn object_position_error() {
    // Object error in y: 3, 0, 0 mm. Mean = 1.
    assert_close(mpope(&example()), 1.0);
}

#[test]
fn object_orientation_error() {
    // Off by π/2 at frame 2 only: mean = π/2 · 1000 / 3.
    assert_close(mpooe(&example()), FRAC_PI_2 * 1000.0 / 3.0);
}

#[test]
fn object_velocity_error() {
    // Object error e = 3, 0, 0 (mm, y). Frame 1: |0 − 3| = 3; frame 2: 0. Mean = 1.5.
    assert_close(mpove(&example()), 1.5);
}

#[test]
fn object_acceleration_error() {
    // Frame 2: e_2 − 2e_1 + e_0 = 0 − 0 + 3 = 3 mm/frame².
    assert_close(mpoae(&example()), 3.0);
}

#[test]
fn undefined_metrics_are_none() {
    let rec = example();
    let one = EpisodeRecord::from_frames(
        0.02,
        rec.actual()[..1].to_vec(),
        rec.reference()[..1].to_vec(),
    )
    .unwrap();
    assert!(g_mpbpe(&one).is_some());
    assert!(mpjve(&one).is_none() && mpbve(&one).is_none() && mpove(&one).is_none());
    let two = EpisodeRecord::from_frames(
        0.02,
        rec.actual()[..2].to_vec(),
        rec.reference()[..2].to_vec(),
    )
    .unwrap();
    assert!(mpbve(&two).is_some() && mpbae(&two).is_none() && mpoae(&two).is_none());
    assert!(mpbpe(&EpisodeRecord::new(0.02)).is_none());

    let strip = |mut f: FrameState| {
        f.object_pos.clear();
        f.object_quat.clear();
        f.object_lin_vel.clear();
        f.object_ang_vel.clear();
        f
    };
    let no_obj = EpisodeRecord::from_frames(
        0.02,
        rec.actual().iter().cloned().map(strip).collect(),
        rec.reference().iter().cloned().map(strip).collect(),
    )
    .unwrap();
    assert!(mpope(&no_obj).is_none() && mpooe(&no_obj).is_none());
    assert_close(mpjpe(&no_obj), 10.0);
}

#[test]
fn record_rejects_inconsistent_frames() {
    let rec = example();
    let mut r = EpisodeRecord::new(0.02);
    r.push(rec.actual()[0].clone(), rec.reference()[0].clone())
        .unwrap();
    let mut short = rec.actual()[1].clone();
    short.joint_pos.pop();
    short.joint_vel.pop();
    let msg = r
        .push(short, rec.reference()[1].clone())
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("frame 1: actual") && msg.contains("(2, 2, 1)") && msg.contains("(2, 1, 1)"),
        "{msg}"
    );
    let mut bad = rec.actual()[1].clone();
    bad.body_quat.pop();
    let msg = r
        .push(bad, rec.reference()[1].clone())
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("frame 1: actual.body_quat") && msg.contains("expected 2 entries"),
        "{msg}"
    );
    assert_eq!(r.num_frames(), 1);
}

#[test]
fn summary_mean_and_population_std() {
    // Two episodes: the example (E_mpjpe = 10) and a perfect one (E_mpjpe = 0):
    // mean 5, population std 5. The perfect one has every error 0.
    let rec = example();
    let perfect =
        EpisodeRecord::from_frames(0.02, rec.reference().to_vec(), rec.reference().to_vec())
            .unwrap();
    let s = MetricSummary::from_episodes(&[rec, perfect]);
    assert_eq!(s.stats.len(), 11);
    let j = s.get(E_mpjpe).unwrap();
    assert!(
        (j.mean - 5.0).abs() < EPS && (j.std - 5.0).abs() < EPS && j.episodes == 2,
        "{j:?}"
    );
    let o = s.get(E_mpoae).unwrap();
    assert!((o.mean - 1.5).abs() < EPS && (o.std - 1.5).abs() < EPS);
    assert_eq!(s.get(E_g_mpbpe).unwrap().unit, "mm");
    let text = s.to_string();
    assert!(
        text.contains("E_mpjpe") && text.contains("5.000 ± 5.000"),
        "{text}"
    );
    let names: Vec<&str> = METRICS.iter().map(|m| m.name).collect();
    for n in [
        E_mpbpe, E_g_mpbpe, E_mpboe, E_mpjpe, E_mpjve, E_mpbve, E_mpbae, E_mpope, E_mpooe, E_mpove,
        E_mpoae,
    ] {
        assert!(names.contains(&n) && metric_def(n).is_some(), "{n}");
    }
    let empty = MetricSummary::from_episodes(&[]);
    assert!(empty.get(E_mpbpe).unwrap().mean.is_nan());
    let (m, sd) = mean_std(&[1.0, 2.0, 3.0, 4.0]);
    assert!((m - 2.5).abs() < EPS && (sd - 1.25f64.sqrt()).abs() < EPS);
}
