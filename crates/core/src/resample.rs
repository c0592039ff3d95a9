//! Resampling a clip to another frame rate: every clip is played at the control rate, 50 Hz
//! ([`CONTROL_FPS`]), so a clip at any other finite rate is resampled when a task loads it
//! ([`MotionClip::at_control_rate`]); a clip at 50 fps is returned untouched (bit-identical).
//!
//! **Times.** Source frame `i` is at `i / fps` s, output frame `k` at `k / to_fps` s, for
//! `k = 0 … ⌊(T − 1)·to_fps / fps⌋` (the output never runs past the source's last frame; a time
//! within 10⁻⁹ of a frame counts as on it). Output frame `k` reads source position
//! `s = k·fps / to_fps`, between frames `i = ⌊s⌋` and `i + 1` at fraction `a = s − i`.
//!
//! **Per array.**
//! * `body_pos_w`, `joint_pos`: linear, `x_i + a·(x_{i+1} − x_i)`;
//! * `body_quat_w`: slerp along the shortest arc ([`slerp`]);
//! * `body_lin_vel_w`, `body_ang_vel_w`, `joint_vel`: **interpolated** linearly, not recomputed:
//!   at a time that is a source frame they are the source's own numbers, and between frames they
//!   differ from the derivative of the interpolated positions by the same O(dt²) as the source's
//!   velocities do from its positions;
//! * `object_contact`, `body_contact`, `feet_contact` and arrays of unknown keys whose first
//!   dimension is T: the nearest source frame (`round(s)`, halves up);
//! * `object_points` and other arrays: unchanged.
//!
//! The result's `meta.json` keys gain `resampled_from: {"fps": …, "frames": …}`
//! ([`MotionClip::resampled_from`]), which `haic motion check` and a task's notes report.
//!
//! **Range.** The output must have 2 to [`MAX_RESAMPLED_FRAMES`] frames: for a clip of T frames
//! resampled to 50 fps that is `fps ∈ (50·(T − 1) / 10⁷, 50·(T − 1)]` ([`accepted_fps_range`]);
//! outside it the error names `meta.json`, the field `fps` and that range.

use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use crate::error::CoreError;
use crate::math::{quat_dot, quat_normalize, Quat};
use crate::motion::{MotionClip, MotionParts, BODY_CONTACT_COLS, FEET_CONTACT_COLS, META_JSON};
use crate::npy::{NpyArray, NpyData};

/// The control rate every task runs at, Hz; clips are resampled to it.
pub const CONTROL_FPS: f64 = 50.0;
/// Most frames a resampled clip may have (10⁷ frames = 55 h at 50 fps).
pub const MAX_RESAMPLED_FRAMES: usize = 10_000_000;
/// A clip whose fps is within this of the target is left as it is.
pub const SAME_RATE_TOLERANCE: f64 = 1e-9;
/// The `meta.json` key a resampled clip records its source rate and frame count under.
pub const RESAMPLED_FROM_KEY: &str = "resampled_from";
/// A time within this many source frames of a frame counts as on that frame.
const FRAME_EPS: f64 = 1e-9;

/// Frames of a clip of `frames` frames at `fps` resampled to `to_fps` (see the module doc), as a
/// float so that absurd rates do not overflow; NaN or infinite when a rate is not finite and > 0.
pub fn resampled_frame_count(frames: usize, fps: f64, to_fps: f64) -> f64 {
    if !(fps.is_finite() && fps > 0.0 && to_fps.is_finite() && to_fps > 0.0) || frames == 0 {
        return f64::NAN;
    }
    ((frames - 1) as f64 * to_fps / fps + FRAME_EPS).floor() + 1.0
}

/// The source rates `(lo, hi]` (fps) at which a clip of `frames` frames resamples to 2 …
/// [`MAX_RESAMPLED_FRAMES`] frames at `to_fps`. Empty (`hi = 0`) for a one-frame clip.
pub fn accepted_fps_range(frames: usize, to_fps: f64) -> (f64, f64) {
    let span = frames.saturating_sub(1) as f64 * to_fps;
    (span / MAX_RESAMPLED_FRAMES as f64, span)
}

/// Spherical linear interpolation from `a` (s = 0) to `b` (s = 1) along the shortest arc (`b`
/// negated when `a·b < 0`); unit result. Nearly equal quaternions (`|a·b| > 1 − 10⁻¹²`) are
/// interpolated linearly and normalized.
pub fn slerp(a: Quat, b: Quat, s: f64) -> Quat {
    let mut d = quat_dot(a, b);
    let b = if d < 0.0 {
        d = -d;
        [-b[0], -b[1], -b[2], -b[3]]
    } else {
        b
    };
    let (wa, wb) = if d > 1.0 - 1e-12 {
        (1.0 - s, s)
    } else {
        let theta = d.min(1.0).acos();
        let sin = theta.sin();
        (((1.0 - s) * theta).sin() / sin, (s * theta).sin() / sin)
    };
    quat_normalize([
        wa * a[0] + wb * b[0],
        wa * a[1] + wb * b[1],
        wa * a[2] + wb * b[2],
        wa * a[3] + wb * b[3],
    ])
}

/// Where output frame `k` reads the source: `(i, i + 1, a, nearest)`.
#[derive(Clone, Copy)]
struct Tap {
    i0: usize,
    i1: usize,
    a: f64,
    nearest: usize,
}

fn taps(frames: usize, fps: f64, to_fps: f64, n_out: usize) -> Vec<Tap> {
    let last = frames - 1;
    (0..n_out)
        .map(|k| {
            let s = k as f64 * fps / to_fps;
            let mut i0 = (s + FRAME_EPS).floor() as usize;
            let mut a = s - i0 as f64;
            if i0 >= last {
                i0 = last;
                a = 0.0;
            }
            if a < 0.0 {
                a = 0.0;
            }
            let nearest = ((s + 0.5).floor() as usize).min(last);
            Tap {
                i0,
                i1: (i0 + 1).min(last),
                a,
                nearest,
            }
        })
        .collect()
}

fn lerp_rows(v: &[f64], width: usize, taps: &[Tap]) -> Vec<f64> {
    let mut out = Vec::with_capacity(taps.len() * width);
    for t in taps {
        for c in 0..width {
            let (x0, x1) = (v[t.i0 * width + c], v[t.i1 * width + c]);
            out.push(x0 + t.a * (x1 - x0));
        }
    }
    out
}

fn lerp_vec3(v: &[[f64; 3]], width: usize, taps: &[Tap]) -> Vec<[f64; 3]> {
    let mut out = Vec::with_capacity(taps.len() * width);
    for t in taps {
        for c in 0..width {
            let (x0, x1) = (v[t.i0 * width + c], v[t.i1 * width + c]);
            out.push([0, 1, 2].map(|d| x0[d] + t.a * (x1[d] - x0[d])));
        }
    }
    out
}

fn slerp_rows(v: &[Quat], width: usize, taps: &[Tap]) -> Vec<Quat> {
    let mut out = Vec::with_capacity(taps.len() * width);
    for t in taps {
        for c in 0..width {
            out.push(slerp(v[t.i0 * width + c], v[t.i1 * width + c], t.a));
        }
    }
    out
}

fn nearest_rows<X: Clone>(v: &[X], width: usize, taps: &[Tap]) -> Vec<X> {
    let mut out = Vec::with_capacity(taps.len() * width);
    for t in taps {
        out.extend_from_slice(&v[t.nearest * width..(t.nearest + 1) * width]);
    }
    out
}

/// The nearest-frame rows of an array of unknown key whose first dimension is the clip's T;
/// other arrays unchanged.
fn nearest_extra(a: &NpyArray, frames: usize, taps: &[Tap]) -> NpyArray {
    if a.shape.first() != Some(&frames) {
        return a.clone();
    }
    let width: usize = a.shape[1..].iter().product();
    let data = match &a.data {
        NpyData::F32(v) => NpyData::F32(nearest_rows(v, width, taps)),
        NpyData::F64(v) => NpyData::F64(nearest_rows(v, width, taps)),
        NpyData::I8(v) => NpyData::I8(nearest_rows(v, width, taps)),
        NpyData::I16(v) => NpyData::I16(nearest_rows(v, width, taps)),
        NpyData::I32(v) => NpyData::I32(nearest_rows(v, width, taps)),
        NpyData::I64(v) => NpyData::I64(nearest_rows(v, width, taps)),
        NpyData::U8(v) => NpyData::U8(nearest_rows(v, width, taps)),
        NpyData::U16(v) => NpyData::U16(nearest_rows(v, width, taps)),
        NpyData::U32(v) => NpyData::U32(nearest_rows(v, width, taps)),
        NpyData::U64(v) => NpyData::U64(nearest_rows(v, width, taps)),
        NpyData::Bool(v) => NpyData::Bool(nearest_rows(v, width, taps)),
    };
    let mut shape = a.shape.clone();
    shape[0] = taps.len();
    NpyArray { shape, data }
}

fn meta_path(clip: &MotionClip) -> PathBuf {
    clip.source()
        .map(|d| d.join(META_JSON))
        .unwrap_or_else(|| Path::new("<in-memory clip>").to_path_buf())
}

impl MotionClip {
    /// The clip at `to_fps` (module doc: lerp, slerp, interpolated velocities, nearest-frame
    /// contacts). Fails, naming `meta.json` and the field `fps` with the accepted range, when the
    /// result would have fewer than 2 or more than [`MAX_RESAMPLED_FRAMES`] frames.
    pub fn resample(&self, to_fps: f64) -> Result<MotionClip, CoreError> {
        let p = self.parts();
        let (t, fps) = (p.num_frames, p.fps);
        let n = resampled_frame_count(t, fps, to_fps);
        if !(n.is_finite() && n >= 2.0 && n <= MAX_RESAMPLED_FRAMES as f64) {
            let (lo, hi) = accepted_fps_range(t, to_fps);
            let expected = if t < 2 {
                format!("{to_fps} (a clip of {t} frame cannot be resampled: resampling needs at least 2 frames)")
            } else {
                format!(
                    "a frame rate in ({lo}, {hi}] fps, so that its {t} frames resample to 2 … {MAX_RESAMPLED_FRAMES} frames at {to_fps} fps"
                )
            };
            let found = if n.is_finite() {
                format!("{fps} ({n} frames at {to_fps} fps)")
            } else {
                fps.to_string()
            };
            return Err(CoreError::Invalid {
                path: meta_path(self),
                field: "fps".into(),
                expected,
                found,
            });
        }
        let taps = taps(t, fps, to_fps, n as usize);
        let (b, j) = (p.body_names.len(), p.joint_names.len());
        let mut extra_meta = p.extra_meta.clone();
        extra_meta.insert(RESAMPLED_FROM_KEY.into(), json!({"fps": fps, "frames": t}));
        let parts = MotionParts {
            fps: to_fps,
            body_names: p.body_names.clone(),
            joint_names: p.joint_names.clone(),
            num_frames: taps.len(),
            body_pos_w: lerp_vec3(&p.body_pos_w, b, &taps),
            body_quat_w: slerp_rows(&p.body_quat_w, b, &taps),
            body_lin_vel_w: lerp_vec3(&p.body_lin_vel_w, b, &taps),
            body_ang_vel_w: lerp_vec3(&p.body_ang_vel_w, b, &taps),
            joint_pos: lerp_rows(&p.joint_pos, j, &taps),
            joint_vel: lerp_rows(&p.joint_vel, j, &taps),
            object_contact_cols: p.object_contact_cols,
            object_contact: nearest_rows(&p.object_contact, p.object_contact_cols, &taps),
            body_contact: p
                .body_contact
                .as_ref()
                .map(|c| nearest_rows(c, BODY_CONTACT_COLS, &taps)),
            feet_contact: p
                .feet_contact
                .as_ref()
                .map(|c| nearest_rows(c, FEET_CONTACT_COLS, &taps)),
            object_points: p.object_points.clone(),
            extra_meta,
            extra_arrays: p
                .extra_arrays
                .iter()
                .map(|(k, a)| (k.clone(), nearest_extra(a, t, &taps)))
                .collect(),
            dtype: p.dtype,
        };
        let source = self.source().map(Path::to_path_buf);
        MotionClip::from_parts(parts).map(|c| c.with_source(source))
    }

    /// The clip at the control rate, [`CONTROL_FPS`]: itself, untouched, when its fps is within
    /// [`SAME_RATE_TOLERANCE`] of 50, else [`MotionClip::resample`]`(50)`.
    pub fn at_control_rate(self) -> Result<MotionClip, CoreError> {
        if (self.fps() - CONTROL_FPS).abs() <= SAME_RATE_TOLERANCE {
            return Ok(self);
        }
        self.resample(CONTROL_FPS)
    }

    /// `(fps, frames)` of the clip this one was resampled from (its `meta.json` key
    /// `resampled_from`), if it was.
    pub fn resampled_from(&self) -> Option<(f64, usize)> {
        let v: &Value = self.parts().extra_meta.get(RESAMPLED_FROM_KEY)?;
        Some((v.get("fps")?.as_f64()?, v.get("frames")?.as_u64()? as usize))
    }
}

#[cfg(test)]
mod tests;
