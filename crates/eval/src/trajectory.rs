//! The paper's analysis figure: one episode's object trajectory — the clip's reference, the
//! simulated object and the student's estimate — per world axis against time, as a PNG.

use std::path::Path;

use haic_learn::plot::Canvas;
use haic_learn::ObjectTrajectory;

use crate::plot::{panel, Series};
use crate::EvalError;

/// Figure size, px: three panels side by side.
const W: usize = 1200;
const H: usize = 320;

/// Draws `traj` (x, y, z of the object in the world, m, against time, s; series `reference`,
/// `simulated`, `predicted` in the first three of [`crate::plot::COLOURS`]) and returns the PNG
/// bytes.
pub fn trajectory_png(traj: &ObjectTrajectory) -> Vec<u8> {
    let mut c = Canvas::new(W, H, [255, 255, 255]);
    for (axis, name) in ["x", "y", "z"].iter().enumerate() {
        let pts = |v: &[[f64; 3]]| {
            traj.t_s
                .iter()
                .zip(v)
                .map(|(&t, p)| (t, p[axis]))
                .collect::<Vec<_>>()
        };
        let series = [
            Series {
                name: "reference",
                points: pts(&traj.reference),
            },
            Series {
                name: "simulated",
                points: pts(&traj.simulated),
            },
            Series {
                name: "predicted",
                points: pts(&traj.predicted),
            },
        ];
        let title = format!("{} {name} (m, world) vs time (s)", traj.object);
        panel(&mut c, (axis * W / 3, 0, W / 3, H), &title, &series, None);
    }
    c.to_png()
}

/// Writes [`trajectory_png`] to `path` atomically.
///
/// # Errors
/// An empty trajectory; [`EvalError::Io`] when the file cannot be written.
pub fn write_trajectory_png(path: &Path, traj: &ObjectTrajectory) -> Result<(), EvalError> {
    if traj.t_s.is_empty() {
        return Err(EvalError::invalid(
            path.display().to_string(),
            "the trajectory has no steps",
        ));
    }
    haic_learn::checkpoint::write_atomic(path, &trajectory_png(traj))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_panels_are_drawn_and_an_empty_trajectory_is_refused() {
        let t: Vec<f64> = (0..50).map(|k| k as f64 * 0.02).collect();
        let traj = ObjectTrajectory {
            object: "box".into(),
            reference: t.iter().map(|&s| [0.4, 0.0, 0.5 + s]).collect(),
            simulated: t.iter().map(|&s| [0.41, 0.01, 0.5 + 0.8 * s]).collect(),
            predicted: t.iter().map(|&s| [0.39, -0.01, 0.5 + 0.7 * s]).collect(),
            t_s: t,
        };
        let png = trajectory_png(&traj);
        assert_eq!(&png[1..4], b"PNG");
        let dir = std::env::temp_dir().join(format!("haic_traj_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("t.png");
        write_trajectory_png(&f, &traj).unwrap();
        assert_eq!(std::fs::read(&f).unwrap(), png);
        let e = write_trajectory_png(&dir.join("e.png"), &ObjectTrajectory::default()).unwrap_err();
        assert!(e.to_string().contains("no steps"), "{e}");
        assert!(!dir.join("e.png").exists());
    }
}
