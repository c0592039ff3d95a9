//! Unitree's LAFAN1-retargeting CSV for the G1 (the dataset README of
//! unitreerobotics/LAFAN1_Retargeting_Dataset): no header, one row per frame, 36 comma-separated
//! numbers —
//!
//! | columns | content |
//! |---|---|
//! | 0–2 | root (pelvis) position x, y, z, world, m |
//! | 3–6 | root orientation as a quaternion in **`x, y, z, w`** order, world |
//! | 7–35 | the 29 joint angles, rad, in [`LAFAN1_CSV_JOINTS`] order (the Unitree SDK order) |
//!
//! The rate is not in the file (30 fps for LAFAN1). [`parse`] returns [`RobotFrame`]s with the
//! quaternion as `[w, x, y, z]` (normalized) and the joints in our canonical order, mapped by name
//! (the SDK order is ours, [`crate::robot::JOINT_NAMES`], so the map is the identity; it is built
//! by name all the same). Every error names the file, the line (1-based) and the column's field.

use std::path::Path;

use crate::error::CoreError;
use crate::math::{quat_norm, Quat, Vec3};
use crate::motion::QUAT_NORM_TOLERANCE;
use crate::robot::{joint_index, NUM_JOINTS};

/// Columns of a G1 row.
pub const LAFAN1_CSV_COLUMNS: usize = 7 + NUM_JOINTS;

/// The joint order of the CSV's columns 7–35: Unitree's SDK motor order (left leg hip pitch, roll,
/// yaw, knee, ankle pitch, roll; right leg; waist yaw, roll, pitch; left arm shoulder pitch, roll,
/// yaw, elbow, wrist roll, pitch, yaw; right arm), which is our canonical order
/// ([`crate::robot::JOINT_NAMES`]); the columns are still mapped by name.
pub const LAFAN1_CSV_JOINTS: [&str; NUM_JOINTS] = crate::robot::JOINT_NAMES;

/// Default frame rate of LAFAN1 retargeted CSVs, fps.
pub const LAFAN1_DEFAULT_FPS: f64 = 30.0;

/// One frame of a robot-only motion: root pose and joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotFrame {
    /// Pelvis position, world, m.
    pub root_pos: Vec3,
    /// Pelvis orientation `[w, x, y, z]`, world, unit.
    pub root_quat: Quat,
    /// `[29]` joint angles in [`crate::robot::JOINT_NAMES`] order, rad.
    pub joints: [f64; NUM_JOINTS],
}

/// The name of column `c` (for errors).
pub fn column_name(c: usize) -> String {
    match c {
        0..3 => format!("root_{}", ["x", "y", "z"][c]),
        3..7 => format!("root_q{}", ["x", "y", "z", "w"][c - 3]),
        _ => LAFAN1_CSV_JOINTS[c - 7].to_string(),
    }
}

/// Canonical index of each CSV joint column, by name.
fn joint_map(path: &Path) -> Result<[usize; NUM_JOINTS], CoreError> {
    let mut map = [0; NUM_JOINTS];
    for (c, name) in LAFAN1_CSV_JOINTS.iter().enumerate() {
        map[c] = joint_index(name).ok_or_else(|| CoreError::Invalid {
            path: path.to_path_buf(),
            field: format!("column {}", c + 7),
            expected: "a G1 joint name".into(),
            found: name.to_string(),
        })?;
    }
    Ok(map)
}

/// Parses the text of a LAFAN1 CSV (`path` names the file in errors). Blank lines (e.g. a final
/// newline) are skipped; every other line must hold 36 finite numbers with a unit quaternion
/// (`|‖q‖ − 1| <` [`QUAT_NORM_TOLERANCE`], then normalized). At least one row.
pub fn parse(path: &Path, text: &str) -> Result<Vec<RobotFrame>, CoreError> {
    let map = joint_map(path)?;
    let bad = |line: usize, field: String, expected: &str, found: String| CoreError::Invalid {
        path: path.to_path_buf(),
        field: format!("line {line}, {field}"),
        expected: expected.into(),
        found,
    };
    let mut frames = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let raw = raw.trim();
        if raw.is_empty() {
            continue;
        }
        let cells: Vec<&str> = raw.split(',').map(str::trim).collect();
        if cells.len() != LAFAN1_CSV_COLUMNS {
            return Err(bad(
                line,
                "columns".into(),
                "36 comma-separated numbers (root x y z, root quaternion x y z w, 29 joint angles; no header)",
                format!("{} columns", cells.len()),
            ));
        }
        let mut v = [0.0; LAFAN1_CSV_COLUMNS];
        for (c, cell) in cells.iter().enumerate() {
            let x: f64 = cell.parse().map_err(|_| {
                bad(
                    line,
                    format!("column {} ({})", c + 1, column_name(c)),
                    "a number",
                    format!("`{cell}`"),
                )
            })?;
            if !x.is_finite() {
                return Err(bad(
                    line,
                    format!("column {} ({})", c + 1, column_name(c)),
                    "a finite number",
                    format!("`{cell}`"),
                ));
            }
            v[c] = x;
        }
        let q = [v[6], v[3], v[4], v[5]];
        let n = quat_norm(q);
        if (n - 1.0).abs() >= QUAT_NORM_TOLERANCE {
            return Err(bad(
                line,
                "columns 4-7 (root_qx, root_qy, root_qz, root_qw)".into(),
                &format!("a unit quaternion (|‖q‖ − 1| < {QUAT_NORM_TOLERANCE})"),
                format!("‖q‖ = {n}"),
            ));
        }
        let mut joints = [0.0; NUM_JOINTS];
        for (c, &j) in map.iter().enumerate() {
            joints[j] = v[7 + c];
        }
        frames.push(RobotFrame {
            root_pos: [v[0], v[1], v[2]],
            root_quat: q.map(|x| x / n),
            joints,
        });
    }
    if frames.is_empty() {
        return Err(bad(
            0,
            "rows".into(),
            "at least one row",
            "an empty file".into(),
        ));
    }
    Ok(frames)
}

/// One CSV row for `f` (the inverse of [`parse`]; numbers in Rust's shortest round-trip form).
pub fn format_row(f: &RobotFrame) -> String {
    let map = joint_map(Path::new("")).unwrap_or([0; NUM_JOINTS]);
    let q = f.root_quat;
    let mut cells: Vec<f64> = vec![
        f.root_pos[0],
        f.root_pos[1],
        f.root_pos[2],
        q[1],
        q[2],
        q[3],
        q[0],
    ];
    cells.extend(map.iter().map(|&j| f.joints[j]));
    cells
        .iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(",")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::JOINT_NAMES;

    fn row(q: [f64; 4]) -> String {
        let mut cells = vec!["0.1".to_string(), "-0.2".into(), "0.79".into()];
        cells.extend(q.iter().map(|x| x.to_string()));
        cells.extend((0..NUM_JOINTS).map(|j| (0.01 * j as f64).to_string()));
        cells.join(",")
    }

    #[test]
    fn the_csv_joint_order_is_ours_by_name() {
        assert_eq!(LAFAN1_CSV_JOINTS, JOINT_NAMES);
        assert_eq!(
            joint_map(Path::new("x")).unwrap(),
            std::array::from_fn(|j| j)
        );
    }

    #[test]
    fn a_row_parses_with_the_quaternion_reordered_to_wxyz() {
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let text = format!(
            "{}\n{}\n\n",
            row([0.0, 0.0, s, s]),
            row([0.0, 0.0, 0.0, 1.0])
        );
        let f = parse(Path::new("a.csv"), &text).unwrap();
        assert_eq!(f.len(), 2);
        assert_eq!(f[0].root_pos, [0.1, -0.2, 0.79]);
        assert!((f[0].root_quat[0] - s).abs() < 1e-15 && (f[0].root_quat[3] - s).abs() < 1e-15);
        assert_eq!(f[1].root_quat, [1.0, 0.0, 0.0, 0.0]);
        assert_eq!(f[0].joints[28], 0.28);
        let back = parse(Path::new("b.csv"), &format_row(&f[0])).unwrap();
        assert_eq!(back[0], f[0]);
    }

    #[test]
    fn bad_rows_name_the_file_line_and_field() {
        let ok = row([0.0, 0.0, 0.0, 1.0]);
        let e = parse(Path::new("m.csv"), &format!("{ok}\n{ok},1\n"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("m.csv") && e.contains("line 2, columns") && e.contains("37 columns"),
            "{e}"
        );
        let bad = ok.replacen("0.79", "abc", 1);
        let e = parse(Path::new("m.csv"), &format!("{ok}\n{ok}\n{bad}\n"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 3, column 3 (root_z)") && e.contains("`abc`"),
            "{e}"
        );
        let e = parse(Path::new("m.csv"), &row([0.0, 0.0, 0.0, 1.1]))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 1, columns 4-7") && e.contains("unit quaternion"),
            "{e}"
        );
        let nan = ok.replacen("-0.2", "NaN", 1);
        let e = parse(Path::new("m.csv"), &nan).unwrap_err().to_string();
        assert!(
            e.contains("column 2 (root_y)") && e.contains("finite"),
            "{e}"
        );
        assert!(parse(Path::new("m.csv"), "\n").is_err());
    }
}
