//! Content validation of a clip's parts: names, lengths, finite values, unit quaternions and
//! object points; every error names the file, the key and what was expected.

use std::path::Path;

use crate::error::CoreError;
use crate::math::quat_norm;
use crate::robot::{JOINT_NAMES, NUM_TRACKED_BODIES, TRACKED_BODY_NAMES};

use super::parts::*;

pub(super) fn check_names(
    meta: &Path,
    field: &str,
    names: &[String],
    canonical: &[&str],
    what: &str,
) -> Result<(), CoreError> {
    if names.len() < canonical.len() {
        return Err(field_err(
            meta,
            field,
            format!("at least {} names ({what} first)", canonical.len()),
            format!("{} names", names.len()),
        ));
    }
    for (i, (got, want)) in names.iter().zip(canonical).enumerate() {
        if got != want {
            return Err(field_err(
                meta,
                &format!("{field}[{i}]"),
                format!("`{want}` ({what}, canonical G1 order)"),
                format!("`{got}`"),
            ));
        }
    }
    for (i, name) in names.iter().enumerate() {
        if let Some(k) = names[..i].iter().position(|n| n == name) {
            return Err(field_err(
                meta,
                &format!("{field}[{i}]"),
                "unique names",
                format!("`{name}` again (first at index {k})"),
            ));
        }
    }
    Ok(())
}

pub(super) fn check_len(
    npz: &Path,
    key: &str,
    len: usize,
    rows: usize,
    cols: usize,
    dims: &str,
) -> Result<(), CoreError> {
    if len == rows * cols {
        Ok(())
    } else {
        Err(key_err(
            npz,
            key,
            format!("{} = {rows} × {cols} entries ({dims})", rows * cols),
            format!("{len}"),
        ))
    }
}

/// Index `[a, b, c]` of flat element `i` of an array with trailing dims `inner`.
pub(super) fn unravel(mut i: usize, inner: &[usize]) -> Vec<usize> {
    let mut idx = vec![0; inner.len() + 1];
    for (k, &n) in inner.iter().enumerate().rev() {
        idx[k + 1] = i % n;
        i /= n;
    }
    idx[0] = i;
    idx
}

pub(super) fn check_finite(
    npz: &Path,
    key: &str,
    values: &[f64],
    inner: &[usize],
) -> Result<(), CoreError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(key_err(
            npz,
            key,
            "finite values",
            format!("{} at index {:?}", values[i], unravel(i, inner)),
        )),
    }
}

pub(super) fn validate(p: &MotionParts, meta: &Path, npz: &Path) -> Result<(), CoreError> {
    if !(p.fps.is_finite() && p.fps > 0.0) {
        return Err(field_err(
            meta,
            "fps",
            "a finite number > 0",
            p.fps.to_string(),
        ));
    }
    check_names(
        meta,
        "body_names",
        &p.body_names,
        &TRACKED_BODY_NAMES,
        "the 28 tracked robot bodies",
    )?;
    check_names(
        meta,
        "joint_names",
        &p.joint_names,
        &JOINT_NAMES,
        "the 29 robot joints",
    )?;
    let (t, b, j) = (p.num_frames, p.body_names.len(), p.joint_names.len());
    if t == 0 {
        return Err(key_err(npz, "body_pos_w", "at least 1 frame", "T = 0"));
    }
    let tb = format!("T = {t}, B = {b}");
    let tj = format!("T = {t}, J = {j}");
    check_len(npz, "body_pos_w", p.body_pos_w.len(), t, b, &tb)?;
    check_len(npz, "body_quat_w", p.body_quat_w.len(), t, b, &tb)?;
    check_len(npz, "body_lin_vel_w", p.body_lin_vel_w.len(), t, b, &tb)?;
    check_len(npz, "body_ang_vel_w", p.body_ang_vel_w.len(), t, b, &tb)?;
    check_len(npz, "joint_pos", p.joint_pos.len(), t, j, &tj)?;
    check_len(npz, "joint_vel", p.joint_vel.len(), t, j, &tj)?;
    if p.object_contact_cols == 0 {
        return Err(key_err(npz, "object_contact", "at least 1 column", "0"));
    }
    check_len(
        npz,
        "object_contact",
        p.object_contact.len(),
        t,
        p.object_contact_cols,
        "T, C",
    )?;
    if let Some(c) = &p.body_contact {
        check_len(npz, "body_contact", c.len(), t, BODY_CONTACT_COLS, "T, 8")?;
    }
    if let Some(c) = &p.feet_contact {
        check_len(npz, "feet_contact", c.len(), t, FEET_CONTACT_COLS, "T, 2")?;
    }
    check_finite(npz, "body_pos_w", &flatten(&p.body_pos_w), &[b, 3])?;
    check_finite(npz, "body_quat_w", &flatten(&p.body_quat_w), &[b, 4])?;
    check_finite(npz, "body_lin_vel_w", &flatten(&p.body_lin_vel_w), &[b, 3])?;
    check_finite(npz, "body_ang_vel_w", &flatten(&p.body_ang_vel_w), &[b, 3])?;
    check_finite(npz, "joint_pos", &p.joint_pos, &[j])?;
    check_finite(npz, "joint_vel", &p.joint_vel, &[j])?;
    check_finite(
        npz,
        "object_contact",
        &p.object_contact,
        &[p.object_contact_cols],
    )?;
    if let Some(c) = &p.body_contact {
        check_finite(npz, "body_contact", c, &[BODY_CONTACT_COLS])?;
    }
    if let Some(c) = &p.feet_contact {
        check_finite(npz, "feet_contact", c, &[FEET_CONTACT_COLS])?;
    }
    check_unit_quats(npz, p)?;
    if let Some(op) = &p.object_points {
        check_object_points(npz, op, b - NUM_TRACKED_BODIES)?;
    }
    Ok(())
}

pub(super) fn check_unit_quats(npz: &Path, p: &MotionParts) -> Result<(), CoreError> {
    let b = p.body_names.len();
    for (i, q) in p.body_quat_w.iter().enumerate() {
        let n = quat_norm(*q);
        if (n - 1.0).abs() >= QUAT_NORM_TOLERANCE {
            let (t, body) = (i / b, i % b);
            return Err(key_err(
                npz,
                "body_quat_w",
                format!("unit quaternions (|‖q‖ − 1| < {QUAT_NORM_TOLERANCE})"),
                format!(
                    "‖q‖ = {n} at frame {t}, body {body} (`{}`)",
                    p.body_names[body]
                ),
            ));
        }
    }
    Ok(())
}

pub(super) fn check_object_points(
    npz: &Path,
    op: &ObjectPoints,
    n_obj: usize,
) -> Result<(), CoreError> {
    if op.num_objects != n_obj || op.points_per_object == 0 {
        return Err(key_err(
            npz,
            "object_points",
            format!("shape [{n_obj}, P, 3] ({n_obj} = number of object bodies, P ≥ 1)"),
            format!("[{}, {}, 3]", op.num_objects, op.points_per_object),
        ));
    }
    check_len(
        npz,
        "object_points",
        op.points.len(),
        op.num_objects,
        op.points_per_object,
        "N_obj, P",
    )?;
    check_finite(
        npz,
        "object_points",
        &flatten(&op.points),
        &[op.points_per_object, 3],
    )
}
