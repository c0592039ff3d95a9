//! The paper's tracking metrics (appendix "Evaluation Metrics", `app:metric`), as pure functions of
//! one recorded episode, and their mean ± std across episodes.
//!
//! An [`EpisodeRecord`] holds, per control step t = 0…T−1 (50 Hz, `dt` = 0.02 s), the simulated
//! (or real) state and the reference state of the same step. Every metric is an expectation over
//! the frames of the episode and the bodies / joints / objects of a frame, pooled:
//!
//! | metric | definition (per frame t, body/joint/object i) | unit | frames |
//! |---|---|---|---|
//! | [`E_g_mpbpe`] | ‖p − p̂‖₂ | mm | 0…T−1 |
//! | [`E_mpbpe`] | ‖(p − p_root) − (p̂ − p̂_root)‖₂ | mm | 0…T−1 |
//! | [`E_mpboe`] | 2·acos(\|⟨q, q̂⟩\|) | 10⁻³ rad | 0…T−1 |
//! | [`E_mpjpe`] | \|θ − θ̂\| | 10⁻³ rad | 0…T−1 |
//! | [`E_mpjve`] | \|Δθ − Δθ̂\| | 10⁻³ rad/frame | 1…T−1 |
//! | [`E_mpbve`] | ‖Δp − Δp̂‖₂ | mm/frame | 1…T−1 |
//! | [`E_mpbae`] | ‖Δ²p − Δ²p̂‖₂ | mm/frame² | 2…T−1 |
//! | [`E_mpope`] | ‖p_obj − p̂_obj‖₂ | mm | 0…T−1 |
//! | [`E_mpooe`] | 2·acos(\|⟨q_obj, q̂_obj⟩\|) | 10⁻³ rad | 0…T−1 |
//! | [`E_mpove`] | ‖Δp_obj − Δp̂_obj‖₂ | mm/frame | 1…T−1 |
//! | [`E_mpoae`] | ‖Δ²p_obj − Δ²p̂_obj‖₂ | mm/frame² | 2…T−1 |
//!
//! (hat = reference). Velocities and accelerations are the paper's **backward finite differences
//! per control step**, not the recorded velocities and not per second: Δx_t = x_t − x_{t−1} and
//! Δ²x_t = Δx_t − Δx_{t−1} = x_t − 2x_{t−1} + x_{t−2}. To express them per second divide by `dt`
//! (velocity) or `dt²` (acceleration). The recorded `*_vel` fields are kept for other uses and are
//! not read by these metrics.
//!
//! Reading of the definitions:
//! * Positions are world positions (m, reported in mm); the root is body 0 (the pelvis), which is
//!   included in the root-relative mean with error 0.
//! * `E_mpjpe` / `E_mpjve` are per joint: the paper writes ‖·‖₁ inside the expectation; we take the
//!   expectation over joints as well (the L1 norm divided by J), which is what "mean per joint" and
//!   the reported magnitudes (≈ 120–190 × 10⁻³ rad) indicate.
//! * `E_mpboe` compares world orientations, as the appendix formula does (not root-relative).
//! * A metric is `None` when the episode has no frame it is defined on (T < 1, 2, 3 for
//!   position, velocity, acceleration terms) or no element (no objects).

use std::fmt;
use std::path::PathBuf;

use crate::error::CoreError;
use crate::math::{distance, quat_angle_distance, sub, Quat, Vec3};

/// Root-relative mean per body position error, mm.
#[allow(non_upper_case_globals)]
pub const E_mpbpe: &str = "E_mpbpe";
/// Global mean per body position error, mm.
#[allow(non_upper_case_globals)]
pub const E_g_mpbpe: &str = "E_g-mpbpe";
/// Mean per body orientation error, 10⁻³ rad.
#[allow(non_upper_case_globals)]
pub const E_mpboe: &str = "E_mpboe";
/// Mean per joint position error, 10⁻³ rad.
#[allow(non_upper_case_globals)]
pub const E_mpjpe: &str = "E_mpjpe";
/// Mean per joint velocity error, 10⁻³ rad/frame.
#[allow(non_upper_case_globals)]
pub const E_mpjve: &str = "E_mpjve";
/// Mean per body velocity error, mm/frame.
#[allow(non_upper_case_globals)]
pub const E_mpbve: &str = "E_mpbve";
/// Mean per body acceleration error, mm/frame².
#[allow(non_upper_case_globals)]
pub const E_mpbae: &str = "E_mpbae";
/// Mean per object position error, mm.
#[allow(non_upper_case_globals)]
pub const E_mpope: &str = "E_mpope";
/// Mean per object orientation error, 10⁻³ rad.
#[allow(non_upper_case_globals)]
pub const E_mpooe: &str = "E_mpooe";
/// Mean per object velocity error, mm/frame.
#[allow(non_upper_case_globals)]
pub const E_mpove: &str = "E_mpove";
/// Mean per object acceleration error, mm/frame².
#[allow(non_upper_case_globals)]
pub const E_mpoae: &str = "E_mpoae";

/// Metres → millimetres, radians → 10⁻³ rad.
const MILLI: f64 = 1000.0;

/// State of one control step: the robot's tracked bodies, its joints and the objects.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FrameState {
    /// `[B]` body positions, world, m. Body 0 is the root (pelvis).
    pub body_pos: Vec<Vec3>,
    /// `[B]` body orientations `[w, x, y, z]`, world.
    pub body_quat: Vec<Quat>,
    /// `[B]` body linear velocities, world, m/s (not used by the metrics).
    pub body_lin_vel: Vec<Vec3>,
    /// `[B]` body angular velocities, world, rad/s (not used by the metrics).
    pub body_ang_vel: Vec<Vec3>,
    /// `[J]` joint positions, rad (the robot's 29 joints in the canonical order).
    pub joint_pos: Vec<f64>,
    /// `[J]` joint velocities, rad/s (not used by the metrics).
    pub joint_vel: Vec<f64>,
    /// `[O]` object positions, world, m (movable objects only; leave terrain out).
    pub object_pos: Vec<Vec3>,
    /// `[O]` object orientations `[w, x, y, z]`, world.
    pub object_quat: Vec<Quat>,
    /// `[O]` object linear velocities, world, m/s (not used by the metrics).
    pub object_lin_vel: Vec<Vec3>,
    /// `[O]` object angular velocities, world, rad/s (not used by the metrics).
    pub object_ang_vel: Vec<Vec3>,
}

impl FrameState {
    /// Sizes `(B, J, O)`, or the name of the first field whose length disagrees.
    fn sizes(&self) -> Result<(usize, usize, usize), (&'static str, usize, usize)> {
        let (b, j, o) = (
            self.body_pos.len(),
            self.joint_pos.len(),
            self.object_pos.len(),
        );
        let checks = [
            ("body_quat", self.body_quat.len(), b),
            ("body_lin_vel", self.body_lin_vel.len(), b),
            ("body_ang_vel", self.body_ang_vel.len(), b),
            ("joint_vel", self.joint_vel.len(), j),
            ("object_quat", self.object_quat.len(), o),
            ("object_lin_vel", self.object_lin_vel.len(), o),
            ("object_ang_vel", self.object_ang_vel.len(), o),
        ];
        match checks.into_iter().find(|(_, n, want)| n != want) {
            Some(bad) => Err(bad),
            None => Ok((b, j, o)),
        }
    }
}

/// One episode: the actual and the reference state at every control step, all frames with the
/// same sizes `(B, J, O)`. Built with [`EpisodeRecord::new`] + [`EpisodeRecord::push`] or
/// [`EpisodeRecord::from_frames`], which check the sizes.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeRecord {
    dt: f64,
    actual: Vec<FrameState>,
    reference: Vec<FrameState>,
}

fn record_err(field: String, expected: String, found: String) -> CoreError {
    CoreError::Invalid {
        path: PathBuf::from("<episode record>"),
        field,
        expected,
        found,
    }
}

impl EpisodeRecord {
    /// An empty record for control period `dt` (s).
    pub fn new(dt: f64) -> Self {
        EpisodeRecord {
            dt,
            actual: Vec::new(),
            reference: Vec::new(),
        }
    }

    /// A record of the given frames (`actual[t]` and `reference[t]` are the same step).
    pub fn from_frames(
        dt: f64,
        actual: Vec<FrameState>,
        reference: Vec<FrameState>,
    ) -> Result<Self, CoreError> {
        if actual.len() != reference.len() {
            return Err(record_err(
                "reference".into(),
                format!("{} frames (as actual)", actual.len()),
                reference.len().to_string(),
            ));
        }
        let mut rec = EpisodeRecord::new(dt);
        for (a, r) in actual.into_iter().zip(reference) {
            rec.push(a, r)?;
        }
        Ok(rec)
    }

    /// Appends one control step. Fails when a size differs from the first frame's, between
    /// `actual` and `reference`, or between fields of one frame.
    pub fn push(&mut self, actual: FrameState, reference: FrameState) -> Result<(), CoreError> {
        let t = self.actual.len();
        let size = |which: &str, f: &FrameState| {
            f.sizes().map_err(|(field, n, want)| {
                record_err(
                    format!("frame {t}: {which}.{field}"),
                    format!("{want} entries (as its positions)"),
                    n.to_string(),
                )
            })
        };
        let sa = size("actual", &actual)?;
        let sr = size("reference", &reference)?;
        let want = self
            .actual
            .first()
            .map(|f| f.sizes().unwrap())
            .unwrap_or(sa);
        for (which, s) in [("actual", sa), ("reference", sr)] {
            if s != want {
                return Err(record_err(
                    format!("frame {t}: {which}"),
                    format!("(bodies, joints, objects) = {want:?} as in frame 0 / actual"),
                    format!("{s:?}"),
                ));
            }
        }
        self.actual.push(actual);
        self.reference.push(reference);
        Ok(())
    }

    /// Control period, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Number of frames T.
    pub fn num_frames(&self) -> usize {
        self.actual.len()
    }

    /// `[T]` actual states.
    pub fn actual(&self) -> &[FrameState] {
        &self.actual
    }

    /// `[T]` reference states.
    pub fn reference(&self) -> &[FrameState] {
        &self.reference
    }
}

// ---------------------------------------------------------------------------------------------
// Building blocks.

/// Mean of the values, `None` when there are none.
fn mean(values: impl Iterator<Item = f64>) -> Option<f64> {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    (n > 0).then(|| sum / n as f64)
}

/// Backward difference of `order` 0, 1 or 2 of element `i` at frame `t` (needs `t ≥ order`).
fn diff<X: Copy>(
    frames: &[FrameState],
    get: fn(&FrameState) -> &[X],
    t: usize,
    i: usize,
    order: usize,
    minus: fn(X, X) -> X,
) -> X {
    let at = |k: usize| get(&frames[k])[i];
    match order {
        0 => at(t),
        1 => minus(at(t), at(t - 1)),
        _ => minus(minus(at(t), at(t - 1)), minus(at(t - 1), at(t - 2))),
    }
}

/// E over frames `order..T` and elements of ‖Δᵒʳᵈᵉʳx − Δᵒʳᵈᵉʳx̂‖₂, ×1000.
fn vec_error(rec: &EpisodeRecord, get: fn(&FrameState) -> &[Vec3], order: usize) -> Option<f64> {
    let n = rec.actual.first().map_or(0, |f| get(f).len());
    let errors = (order..rec.num_frames()).flat_map(|t| {
        (0..n).map(move |i| {
            let a = diff(&rec.actual, get, t, i, order, sub);
            let r = diff(&rec.reference, get, t, i, order, sub);
            distance(a, r)
        })
    });
    mean(errors).map(|m| m * MILLI)
}

/// E over frames `order..T` and elements of |Δᵒʳᵈᵉʳx − Δᵒʳᵈᵉʳx̂|, ×1000.
fn scalar_error(rec: &EpisodeRecord, get: fn(&FrameState) -> &[f64], order: usize) -> Option<f64> {
    let n = rec.actual.first().map_or(0, |f| get(f).len());
    let errors = (order..rec.num_frames()).flat_map(|t| {
        (0..n).map(move |i| {
            let a = diff(&rec.actual, get, t, i, order, |x, y| x - y);
            let r = diff(&rec.reference, get, t, i, order, |x, y| x - y);
            (a - r).abs()
        })
    });
    mean(errors).map(|m| m * MILLI)
}

/// E over frames and elements of 2·acos(|⟨q, q̂⟩|), ×1000.
fn orientation_error(rec: &EpisodeRecord, get: fn(&FrameState) -> &[Quat]) -> Option<f64> {
    let errors = rec.actual.iter().zip(&rec.reference).flat_map(|(a, r)| {
        get(a)
            .iter()
            .zip(get(r))
            .map(|(&qa, &qr)| quat_angle_distance(qa, qr))
    });
    mean(errors).map(|m| m * MILLI)
}

fn body_pos(f: &FrameState) -> &[Vec3] {
    &f.body_pos
}
fn body_quat(f: &FrameState) -> &[Quat] {
    &f.body_quat
}
fn joint_pos(f: &FrameState) -> &[f64] {
    &f.joint_pos
}
fn object_pos(f: &FrameState) -> &[Vec3] {
    &f.object_pos
}
fn object_quat(f: &FrameState) -> &[Quat] {
    &f.object_quat
}

// ---------------------------------------------------------------------------------------------
// The metrics.

/// [`E_g_mpbpe`], mm: E‖p_t − p̂_t‖₂ over frames and bodies (world positions).
pub fn g_mpbpe(rec: &EpisodeRecord) -> Option<f64> {
    vec_error(rec, body_pos, 0)
}

/// [`E_mpbpe`], mm: E‖(p_t − p_root,t) − (p̂_t − p̂_root,t)‖₂ over frames and bodies; root = body 0.
pub fn mpbpe(rec: &EpisodeRecord) -> Option<f64> {
    if rec.actual.first().is_none_or(|f| f.body_pos.is_empty()) {
        return None;
    }
    let errors = rec.actual.iter().zip(&rec.reference).flat_map(|(a, r)| {
        let (ra, rr) = (a.body_pos[0], r.body_pos[0]);
        a.body_pos
            .iter()
            .zip(&r.body_pos)
            .map(move |(&pa, &pr)| distance(sub(pa, ra), sub(pr, rr)))
    });
    mean(errors).map(|m| m * MILLI)
}

/// [`E_mpboe`], 10⁻³ rad: E[2·acos(|⟨q_t, q̂_t⟩|)] over frames and bodies (world orientations).
pub fn mpboe(rec: &EpisodeRecord) -> Option<f64> {
    orientation_error(rec, body_quat)
}

/// [`E_mpjpe`], 10⁻³ rad: E|θ_t − θ̂_t| over frames and joints.
pub fn mpjpe(rec: &EpisodeRecord) -> Option<f64> {
    scalar_error(rec, joint_pos, 0)
}

/// [`E_mpjve`], 10⁻³ rad/frame: E|Δθ_t − Δθ̂_t| over frames 1…T−1 and joints, Δθ_t = θ_t − θ_{t−1}.
pub fn mpjve(rec: &EpisodeRecord) -> Option<f64> {
    scalar_error(rec, joint_pos, 1)
}

/// [`E_mpbve`], mm/frame: E‖Δp_t − Δp̂_t‖₂ over frames 1…T−1 and bodies, Δp_t = p_t − p_{t−1}.
pub fn mpbve(rec: &EpisodeRecord) -> Option<f64> {
    vec_error(rec, body_pos, 1)
}

/// [`E_mpbae`], mm/frame²: E‖Δ²p_t − Δ²p̂_t‖₂ over frames 2…T−1 and bodies, Δ²p_t = Δp_t − Δp_{t−1}.
pub fn mpbae(rec: &EpisodeRecord) -> Option<f64> {
    vec_error(rec, body_pos, 2)
}

/// [`E_mpope`], mm: E‖p_obj,t − p̂_obj,t‖₂ over frames and objects (world positions).
pub fn mpope(rec: &EpisodeRecord) -> Option<f64> {
    vec_error(rec, object_pos, 0)
}

/// [`E_mpooe`], 10⁻³ rad: E[2·acos(|⟨q_obj,t, q̂_obj,t⟩|)] over frames and objects.
pub fn mpooe(rec: &EpisodeRecord) -> Option<f64> {
    orientation_error(rec, object_quat)
}

/// [`E_mpove`], mm/frame: E‖Δp_obj,t − Δp̂_obj,t‖₂ over frames 1…T−1 and objects.
pub fn mpove(rec: &EpisodeRecord) -> Option<f64> {
    vec_error(rec, object_pos, 1)
}

/// [`E_mpoae`], mm/frame²: E‖Δ²p_obj,t − Δ²p̂_obj,t‖₂ over frames 2…T−1 and objects.
pub fn mpoae(rec: &EpisodeRecord) -> Option<f64> {
    vec_error(rec, object_pos, 2)
}

/// A metric: its name, unit and per-episode function.
#[derive(Debug, Clone, Copy)]
pub struct MetricDef {
    pub name: &'static str,
    pub unit: &'static str,
    pub compute: fn(&EpisodeRecord) -> Option<f64>,
}

/// All metrics, in the column order of the paper's simulation tables.
pub const METRICS: [MetricDef; 11] = [
    MetricDef {
        name: E_mpbpe,
        unit: "mm",
        compute: mpbpe,
    },
    MetricDef {
        name: E_g_mpbpe,
        unit: "mm",
        compute: g_mpbpe,
    },
    MetricDef {
        name: E_mpboe,
        unit: "1e-3 rad",
        compute: mpboe,
    },
    MetricDef {
        name: E_mpjpe,
        unit: "1e-3 rad",
        compute: mpjpe,
    },
    MetricDef {
        name: E_mpbve,
        unit: "mm/frame",
        compute: mpbve,
    },
    MetricDef {
        name: E_mpbae,
        unit: "mm/frame^2",
        compute: mpbae,
    },
    MetricDef {
        name: E_mpjve,
        unit: "1e-3 rad/frame",
        compute: mpjve,
    },
    MetricDef {
        name: E_mpope,
        unit: "mm",
        compute: mpope,
    },
    MetricDef {
        name: E_mpooe,
        unit: "1e-3 rad",
        compute: mpooe,
    },
    MetricDef {
        name: E_mpove,
        unit: "mm/frame",
        compute: mpove,
    },
    MetricDef {
        name: E_mpoae,
        unit: "mm/frame^2",
        compute: mpoae,
    },
];

/// The definition of a metric by name.
pub fn metric_def(name: &str) -> Option<&'static MetricDef> {
    METRICS.iter().find(|m| m.name == name)
}

/// Every metric of one episode, in [`METRICS`] order.
pub fn episode_metrics(rec: &EpisodeRecord) -> Vec<(&'static str, Option<f64>)> {
    METRICS.iter().map(|m| (m.name, (m.compute)(rec))).collect()
}

/// Mean and standard deviation of one metric across episodes.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricStat {
    pub name: &'static str,
    pub unit: &'static str,
    /// Mean of the per-episode values; NaN when `episodes == 0`.
    pub mean: f64,
    /// Population standard deviation (divide by N, as `numpy.std`); NaN when `episodes == 0`.
    pub std: f64,
    /// Episodes on which the metric was defined (e.g. those with objects).
    pub episodes: usize,
}

/// Mean ± std of every metric across episodes, in [`METRICS`] order.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricSummary {
    pub stats: Vec<MetricStat>,
}

impl MetricSummary {
    /// Summarises the given episodes; an episode on which a metric is undefined is left out of that
    /// metric only.
    pub fn from_episodes(episodes: &[EpisodeRecord]) -> MetricSummary {
        let stats = METRICS
            .iter()
            .map(|m| {
                let values: Vec<f64> = episodes.iter().filter_map(|e| (m.compute)(e)).collect();
                let (mean, std) = mean_std(&values);
                MetricStat {
                    name: m.name,
                    unit: m.unit,
                    mean,
                    std,
                    episodes: values.len(),
                }
            })
            .collect();
        MetricSummary { stats }
    }

    /// The statistics of a metric by name.
    pub fn get(&self, name: &str) -> Option<&MetricStat> {
        self.stats.iter().find(|s| s.name == name)
    }
}

impl fmt::Display for MetricSummary {
    /// One line per metric: `E_mpbpe  57.80 ± 2.80 mm  (n = 10)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for s in &self.stats {
            writeln!(
                f,
                "{:<10} {:>10.3} ± {:<8.3} {:<15} (n = {})",
                s.name, s.mean, s.std, s.unit, s.episodes
            )?;
        }
        Ok(())
    }
}

/// Mean and population standard deviation; NaN for no values.
pub fn mean_std(values: &[f64]) -> (f64, f64) {
    if values.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let n = values.len() as f64;
    let m = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / n;
    (m, var.sqrt())
}
