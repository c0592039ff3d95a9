//! `curves_<column>.png`: [`CURVE_COLUMNS`] of every run's `log.csv` against env steps, one
//! curve per run.

use haic_learn::plot::Canvas;

use super::cache::RunResult;
use crate::plot::{panel, Series};

/// The `log.csv` columns drawn as `curves_<column>.png`, with their titles.
pub const CURVE_COLUMNS: [(&str, &str); 5] = [
    ("mean_reward", "mean reward per step (dt-scaled)"),
    (
        "mean_episode_length",
        "mean training episode length (steps)",
    ),
    (
        "eval_episode_length",
        "periodic frame-0 evaluation: mean episode length (steps)",
    ),
    (
        "eval_mpbpe_mm",
        "periodic frame-0 evaluation: mean E_mpbpe (mm)",
    ),
    ("success_rate", "training success rate"),
];

/// One panel: `column` of every run's log against env steps (rows without a value left out, so
/// the every-K-iterations `eval_*` columns join up); `None` when no run has a value.
pub(super) fn curves(results: &[RunResult], column: &str, title: &str) -> Option<Vec<u8>> {
    let series: Vec<Series> = results
        .iter()
        .filter_map(|r| {
            let (x, y) = (r.run.log.column("env_steps")?, r.run.log.column(column)?);
            let points: Vec<(f64, f64)> = x
                .iter()
                .zip(y)
                .map(|(&a, &b)| (a, b))
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect();
            (!points.is_empty()).then_some(Series {
                name: &r.run.name,
                points,
            })
        })
        .collect();
    if series.is_empty() {
        return None;
    }
    let (w, h) = (720usize, 420usize);
    let mut c = Canvas::new(w, h, [255, 255, 255]);
    let range = (column == "success_rate").then_some((0.0, 1.0));
    panel(
        &mut c,
        (0, 0, w, h),
        &format!("{title} vs env steps"),
        &series,
        range,
    );
    Some(c.to_png())
}
