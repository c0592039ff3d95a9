//! 6D rotations (Zhou et al. 2019: the first two columns of a rotation matrix) turned back into
//! a 3×3 matrix, and a point cloud moved by such a pose — the forward half of the world model's
//! geometric projection (paper Eq. 2), shared by training (`haic_learn::world_model::projection`,
//! which adds the backward) and the robot-side runtime (`haic_deploy`), so both compute the same
//! numbers.
//!
//! A 6D rotation is `[a₁, a₂]`: two stacked 3-vectors, the first two columns of `R`,
//! column-major (`[R00, R10, R20, R01, R11, R21]`).

use serde::{Deserialize, Serialize};

/// A 3-vector.
pub type Vec3 = [f64; 3];

/// Guard on the norms divided by in Gram–Schmidt (a degenerate prediction gives a finite, if
/// arbitrary, rotation instead of NaN).
pub const NORM_EPS: f64 = 1e-8;

/// How the rotation matrix is built from the 6 numbers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RotationForm {
    /// Zhou et al.'s Gram–Schmidt map: always a rotation (our default).
    #[default]
    GramSchmidt,
    /// The two columns as given and their cross product, never orthonormalized (the
    /// authors' raw-matrix use).
    Raw,
}

impl RotationForm {
    /// `gram_schmidt` / `raw` (the serde names).
    pub fn as_str(self) -> &'static str {
        match self {
            RotationForm::GramSchmidt => "gram_schmidt",
            RotationForm::Raw => "raw",
        }
    }
}

/// `a · b`.
pub fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `a × b`.
pub fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `y += s·x`.
pub fn axpy(y: &mut Vec3, s: f64, x: Vec3) {
    for k in 0..3 {
        y[k] += s * x[k];
    }
}

/// The columns `[b₁, b₂, b₃]` of `R̂` from the 6D rotation `a = [a₁, a₂]`.
pub fn rotation_columns(a: &[f64; 6], form: RotationForm) -> [Vec3; 3] {
    let a1 = [a[0], a[1], a[2]];
    let a2 = [a[3], a[4], a[5]];
    match form {
        RotationForm::Raw => [a1, a2, cross(a1, a2)],
        RotationForm::GramSchmidt => {
            let g = gram_schmidt(a1, a2);
            [g.b1, g.b2, cross(g.b1, g.b2)]
        }
    }
}

/// Gram–Schmidt of two columns, with the intermediate values a backward pass needs.
pub struct GramSchmidt {
    /// `a₁/‖a₁‖`.
    pub b1: Vec3,
    /// `u₂/‖u₂‖`, `u₂ = a₂ − (b₁·a₂) b₁`.
    pub b2: Vec3,
    /// `max(‖a₁‖, NORM_EPS)`.
    pub n1: f64,
    /// `max(‖u₂‖, NORM_EPS)`.
    pub n2: f64,
    /// `b₁·a₂`.
    pub c: f64,
}

/// [`GramSchmidt`] of `a₁`, `a₂`.
pub fn gram_schmidt(a1: Vec3, a2: Vec3) -> GramSchmidt {
    let n1 = dot(a1, a1).sqrt().max(NORM_EPS);
    let b1 = a1.map(|x| x / n1);
    let c = dot(b1, a2);
    let u2 = [a2[0] - c * b1[0], a2[1] - c * b1[1], a2[2] - c * b1[2]];
    let n2 = dot(u2, u2).sqrt().max(NORM_EPS);
    GramSchmidt {
        b1,
        b2: u2.map(|x| x / n2),
        n1,
        n2,
        c,
    }
}

/// Moves one object's cloud: `out[3k + j] = (R̂ P_k + p)_j` for `pose` = `[p (3), rot6 (6)]`
/// (the first 9 entries of an object state), `points` `[128·3]` (or any `[K·3]`) in the
/// object's frame and `out` of the same length.
///
/// # Panics
/// If `pose` has fewer than 9 entries or `out` is not as long as `points`.
pub fn project_object(pose: &[f32], points: &[f32], form: RotationForm, out: &mut [f32]) {
    assert!(
        pose.len() >= 9 && out.len() == points.len(),
        "project_object: pose [9+], out like points"
    );
    let p = [0, 1, 2].map(|k| pose[k] as f64);
    let a: [f64; 6] = std::array::from_fn(|k| pose[3 + k] as f64);
    let [b1, b2, b3] = rotation_columns(&a, form);
    for (q, d) in points.chunks_exact(3).zip(out.chunks_exact_mut(3)) {
        let (x, y, z) = (q[0] as f64, q[1] as f64, q[2] as f64);
        for j in 0..3 {
            d[j] = (p[j] + x * b1[j] + y * b2[j] + z * b3[j]) as f32;
        }
    }
}
