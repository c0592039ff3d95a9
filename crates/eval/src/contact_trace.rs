//! A per-step trace of one evaluation episode for contact tasks (`haic eval --trace FILE.csv`):
//! where each end effector is in its object's frame next to where the clip puts it, the contact
//! force, the clip's contact label, and the pelvis and object heights against the reference —
//! the numbers behind "why did this episode end at frame 147".
//!
//! One row per control step of the first episode (the state the policy acts on), env 0 of a
//! one-env batch from frame 0. Columns, in this order (m, N; "local" = the object's own frame,
//! the clip's reference object for the `ref_` columns):
//!
//! `step, frame, pelvis_z_m, ref_pelvis_z_m`, then per dynamic object `k` (clip order) and end
//! effector `e` ∈ {`left`, `right`} (the object's two contact end effectors: wrist-yaw links, or
//! ankle-roll links for the skateboard): `obj{k}_pos_err_m, obj{k}_z_m, ref_obj{k}_z_m`,
//! `obj{k}_{e}_local_{x,y,z}_m, ref_obj{k}_{e}_local_{x,y,z}_m, obj{k}_{e}_force_n,
//! obj{k}_{e}_label` (1 where the clip labels that end effector in contact with the object).

use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;

use haic_core::math::{norm, quat_rotate_inv, sub, Quat, Vec3};
use haic_env::{run_episodes_with, BatchStep, TaskSpec, VecEnv};
use haic_learn::policy::EvalPolicy;

use crate::EvalError;

/// The end effectors' names in column order.
pub const SIDES: [&str; 2] = ["left", "right"];

/// One object's part of a [`TraceRow`].
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectTrace {
    /// Distance from the clip's object position, m.
    pub pos_err_m: f64,
    /// Object height (world z), m.
    pub z_m: f64,
    /// The clip's object height, m.
    pub ref_z_m: f64,
    /// Each end effector's position in the object's frame `[2][3]`, m.
    pub local_m: [Vec3; 2],
    /// The clip's end effectors in the clip object's frame `[2][3]`, m.
    pub ref_local_m: [Vec3; 2],
    /// Contact force magnitude on each end effector from this object, N.
    pub force_n: [f64; 2],
    /// The clip's contact label of each end effector (0 or 1).
    pub label: [u8; 2],
}

/// One control step.
#[derive(Clone, Debug, PartialEq)]
pub struct TraceRow {
    /// Control step of the episode (0 = its first observation).
    pub step: usize,
    /// Clip frame.
    pub frame: usize,
    /// Pelvis height (world z), m.
    pub pelvis_z_m: f64,
    /// The clip's pelvis height, m.
    pub ref_pelvis_z_m: f64,
    /// The dynamic objects in clip order.
    pub objects: Vec<ObjectTrace>,
}

fn local(p: Vec3, origin: Vec3, q: Quat) -> Vec3 {
    quat_rotate_inv(q, sub(p, origin))
}

/// The row of env 0 of `venv` as it stands (before its next action).
fn row(venv: &VecEnv, step: usize) -> TraceRow {
    let e = &venv.envs()[0];
    let spec = e.spec();
    let clip = &spec.clip;
    let t = e.frame();
    let d = e.mj_data();
    let (xpos, xquat) = (d.xpos(), d.xquat());
    let r = &spec.scene.scene.robot;
    let (rp, rq) = (clip.body_pos_w(t), clip.body_quat_w(t));
    let b = haic_core::robot::NUM_TRACKED_BODIES;
    let mut objects = Vec::new();
    for (i, ob) in spec.objects.iter().enumerate() {
        if !ob.asset.is_dynamic() {
            continue;
        }
        let body = spec.scene.objects[i].body;
        let (p, q) = (xpos[body], xquat[body]);
        let (p_ref, q_ref) = (rp[b + ob.index], rq[b + ob.index]);
        let mask = haic_core::contract::contact_mask(&spec.clip, &ob.reference(), t);
        let force = e.end_effector_forces()[i];
        objects.push(ObjectTrace {
            pos_err_m: norm(sub(p, p_ref)),
            z_m: p[2],
            ref_z_m: p_ref[2],
            local_m: [0, 1].map(|k| local(xpos[ob.eef_bodies[k]], p, q)),
            ref_local_m: [0, 1].map(|k| local(rp[ob.eef_tracked[k]], p_ref, q_ref)),
            force_n: force,
            label: mask.map(|m| (m > 0.5) as u8),
        });
    }
    TraceRow {
        step,
        frame: t,
        pelvis_z_m: xpos[r.tracked_body[0]][2],
        ref_pelvis_z_m: rp[0][2],
        objects,
    }
}

/// Runs `policy` for one deterministic episode of `spec` from clip frame `start` (seed `seed`)
/// and returns its trace, one row per control step.
///
/// # Errors
/// Environment or policy failures.
pub fn trace_episode(
    policy: &mut dyn EvalPolicy,
    spec: &Arc<TaskSpec>,
    seed: u64,
    start: usize,
) -> Result<Vec<TraceRow>, EvalError> {
    let mut rows = Vec::new();
    let mut failure = None;
    let mut act = |v: &VecEnv, s: &BatchStep<'_>, out: &mut [f32]| {
        if !s.done[0] {
            rows.push(row(v, s.step));
        }
        if let Err(e) = policy.act_env(v, out) {
            failure.get_or_insert(e);
            out.fill(0.0);
        }
    };
    run_episodes_with(&mut act, spec, 1, 1, seed, 1, start)?;
    if let Some(e) = failure {
        return Err(e.into());
    }
    Ok(rows)
}

/// [`trace_episode`] of the policy that `haic eval` runs for `checkpoint` and `opts` (task,
/// physics, actor, seed, start frame; `opts.episodes` is ignored: one episode).
///
/// # Errors
/// Checkpoint, task or environment problems.
pub fn trace_checkpoint(
    checkpoint: &Path,
    opts: &crate::evaluate::EvalOptions,
) -> Result<Vec<TraceRow>, EvalError> {
    let (lc, mut spec) =
        haic_learn::checkpoint::open_for_task(checkpoint, opts.task.as_deref(), &opts.data_root)?;
    let mut policy = haic_learn::load_policy(&lc, opts.actor, 1)?;
    opts.physics.apply(&mut spec.cfg);
    trace_episode(
        policy.as_mut(),
        &Arc::new(spec),
        opts.seed,
        opts.start_frame,
    )
}

/// The CSV text of `rows` (header and column order in the module docs).
pub fn trace_csv(rows: &[TraceRow]) -> String {
    let mut s = String::from("step,frame,pelvis_z_m,ref_pelvis_z_m");
    let n_obj = rows.first().map_or(0, |r| r.objects.len());
    for k in 0..n_obj {
        write!(s, ",obj{k}_pos_err_m,obj{k}_z_m,ref_obj{k}_z_m").unwrap();
        for side in SIDES {
            for a in ["x", "y", "z"] {
                write!(s, ",obj{k}_{side}_local_{a}_m").unwrap();
            }
            for a in ["x", "y", "z"] {
                write!(s, ",ref_obj{k}_{side}_local_{a}_m").unwrap();
            }
            write!(s, ",obj{k}_{side}_force_n,obj{k}_{side}_label").unwrap();
        }
    }
    s.push('\n');
    for r in rows {
        write!(
            s,
            "{},{},{:.4},{:.4}",
            r.step, r.frame, r.pelvis_z_m, r.ref_pelvis_z_m
        )
        .unwrap();
        for o in &r.objects {
            write!(s, ",{:.4},{:.4},{:.4}", o.pos_err_m, o.z_m, o.ref_z_m).unwrap();
            for k in 0..2 {
                for v in o.local_m[k] {
                    write!(s, ",{v:.4}").unwrap();
                }
                for v in o.ref_local_m[k] {
                    write!(s, ",{v:.4}").unwrap();
                }
                write!(s, ",{:.2},{}", o.force_n[k], o.label[k]).unwrap();
            }
        }
        s.push('\n');
    }
    s
}

/// Writes [`trace_csv`] to `path` atomically.
///
/// # Errors
/// An empty trace; [`EvalError::Io`] when the file cannot be written.
pub fn write_trace_csv(path: &Path, rows: &[TraceRow]) -> Result<(), EvalError> {
    if rows.is_empty() {
        return Err(EvalError::invalid(
            path.display().to_string(),
            "the trace has no steps",
        ));
    }
    haic_learn::checkpoint::write_atomic(path, trace_csv(rows).as_bytes())?;
    Ok(())
}

/// One end effector's contacts over a trace, at a glance ([`contact_summary`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactSummary {
    /// Steps the clip labels it in contact.
    pub labelled: usize,
    /// Those of them with a contact force above 1 N.
    pub touching: usize,
    /// Mean distance between the end effector and its reference in the object's frame over the
    /// labelled steps, m (0 without any).
    pub miss_m: f64,
    /// Mean offset (end effector − reference) in the object's frame over the labelled steps, m
    /// `[x, y, z]`: which way it misses (a foot under a skateboard's deck reads as a negative z).
    pub offset_m: Vec3,
}

/// What a trace says at a glance, for the printed summary: per object and end effector (left,
/// right), a [`ContactSummary`].
pub fn contact_summary(rows: &[TraceRow]) -> Vec<[ContactSummary; 2]> {
    let n_obj = rows.first().map_or(0, |r| r.objects.len());
    (0..n_obj)
        .map(|k| {
            [0, 1].map(|e| {
                let labelled: Vec<&ObjectTrace> = rows
                    .iter()
                    .map(|r| &r.objects[k])
                    .filter(|o| o.label[e] == 1)
                    .collect();
                let touching = labelled.iter().filter(|o| o.force_n[e] > 1.0).count();
                // Without labelled steps the figures are 0 (an empty f64 sum is −0).
                let n = labelled.len().max(1) as f64;
                let mean = |x: f64| if labelled.is_empty() { 0.0 } else { x / n };
                let d: Vec<Vec3> = labelled
                    .iter()
                    .map(|o| sub(o.local_m[e], o.ref_local_m[e]))
                    .collect();
                ContactSummary {
                    labelled: labelled.len(),
                    touching,
                    miss_m: mean(d.iter().map(|v| norm(*v)).sum()),
                    offset_m: [0, 1, 2].map(|a| mean(d.iter().map(|v| v[a]).sum())),
                }
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_csv_has_one_header_field_per_value_and_an_empty_trace_is_refused() {
        let o = ObjectTrace {
            pos_err_m: 0.1,
            z_m: 0.2,
            ref_z_m: 0.3,
            local_m: [[0.0, 0.2, 0.0], [0.0, -0.2, 0.0]],
            ref_local_m: [[0.0, 0.15, 0.0], [0.0, -0.15, 0.0]],
            force_n: [12.0, 0.5],
            label: [1, 1],
        };
        let rows = vec![TraceRow {
            step: 0,
            frame: 5,
            pelvis_z_m: 0.7,
            ref_pelvis_z_m: 0.75,
            objects: vec![o],
        }];
        let csv = trace_csv(&rows);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 2);
        let (h, v) = (lines[0].split(',').count(), lines[1].split(',').count());
        assert_eq!((h, v), (4 + 3 + 2 * 8, 4 + 3 + 2 * 8));
        assert!(
            lines[0].contains("obj0_right_force_n")
                && lines[1].starts_with("0,5,0.7000,0.7500,0.1000")
        );
        // Labelled on both sides, touching on the left only; the miss is 5 cm on both.
        let s = contact_summary(&rows);
        assert_eq!(
            (s[0][0].labelled, s[0][0].touching, s[0][1].touching),
            (1, 1, 0)
        );
        assert!((s[0][0].miss_m - 0.05).abs() < 1e-12 && (s[0][1].miss_m - 0.05).abs() < 1e-12);
        // The left misses outward (+y), the right outward too (−y).
        assert!(
            (s[0][0].offset_m[1] - 0.05).abs() < 1e-12
                && (s[0][1].offset_m[1] + 0.05).abs() < 1e-12
        );
        // A second labelled step 4 cm below its reference: the mean offset is (0, 0.025, −0.02)
        // and the miss the mean of 5 and 4 cm.
        let mut below = rows[0].clone();
        below.objects[0].local_m[0] = [0.0, 0.15, -0.04];
        let two = [rows[0].clone(), below];
        let s = contact_summary(&two);
        assert_eq!(s[0][0].labelled, 2);
        let o = s[0][0].offset_m;
        assert!(
            o[0].abs() < 1e-12 && (o[1] - 0.025).abs() < 1e-12 && (o[2] + 0.02).abs() < 1e-12,
            "{o:?}"
        );
        assert!((s[0][0].miss_m - 0.045).abs() < 1e-12);
        // Never labelled: zeros, printed as 0 rather than −0.
        let mut never = two.clone();
        never.iter_mut().for_each(|r| r.objects[0].label = [0, 0]);
        let s = contact_summary(&never);
        assert_eq!(format!("{:.0}", s[0][0].miss_m * 1000.0), "0");
        assert_eq!(format!("{:.0}", s[0][0].offset_m[2] * 1000.0), "0");
        let p = std::env::temp_dir().join(format!("haic_trace_empty_{}.csv", std::process::id()));
        assert!(write_trace_csv(&p, &[]).is_err() && !p.exists());
    }
}
