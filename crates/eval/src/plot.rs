//! Line panels with several series (one colour each, markers at every point, a legend) on
//! `haic_learn::plot::Canvas`, for sweeps that compare checkpoints.

use haic_learn::plot::Canvas;

const TEXT: [u8; 3] = [20, 20, 20];

/// Series colours, in order (matplotlib's first six).
pub const COLOURS: [[u8; 3]; 6] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
];

/// One series: a name and its points (NaN values are gaps).
pub struct Series<'a> {
    /// Legend text.
    pub name: &'a str,
    /// Points `(x, y)`.
    pub points: Vec<(f64, f64)>,
}

/// Draws `series` in the rectangle `(x0, y0, w, h)` with a title, 5 ticks per axis and a legend;
/// series `k` in `COLOURS[k % 6]`; `y_range` fixes the y axis (e.g. `(0, 1)` for a rate), else it
/// spans the data. Returns the pixel of each finite point, per series (tests).
pub fn panel(
    c: &mut Canvas,
    (x0, y0, w, h): (usize, usize, usize, usize),
    title: &str,
    series: &[Series],
    y_range: Option<(f64, f64)>,
) -> Vec<Vec<(i64, i64)>> {
    let (l, r, t, b) = (
        x0 as i64 + 58,
        (x0 + w) as i64 - 12,
        y0 as i64 + 18,
        (y0 + h) as i64 - 22,
    );
    c.text(
        x0 as i64 + (w as i64 - 6 * title.len() as i64) / 2,
        y0 as i64 + 5,
        title,
        TEXT,
    );
    let fin = |p: &&(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let all: Vec<(f64, f64)> = series
        .iter()
        .flat_map(|s| s.points.iter().filter(fin).copied())
        .collect();
    let (mut xmin, mut xmax, mut ymin, mut ymax) = all.iter().fold(
        (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ),
        |(a, b, c, d), p| (a.min(p.0), b.max(p.0), c.min(p.1), d.max(p.1)),
    );
    if all.is_empty() {
        (xmin, xmax, ymin, ymax) = (0.0, 1.0, 0.0, 1.0);
    }
    if xmax - xmin < 1e-12 {
        xmin -= 0.5;
        xmax += 0.5;
    }
    if let Some((lo, hi)) = y_range {
        (ymin, ymax) = (lo.min(ymin), hi.max(ymax));
        let pad = 0.03 * (ymax - ymin);
        (ymin, ymax) = (ymin - pad, ymax + pad);
    } else if ymax - ymin < 1e-12 * (1.0 + ymax.abs()) {
        let d = 0.5 * ymax.abs().max(1e-3);
        (ymin, ymax) = (ymin - d, ymax + d);
    } else {
        let pad = 0.05 * (ymax - ymin);
        (ymin, ymax) = (ymin - pad, ymax + pad);
    }
    let px = |v: f64| l + ((v - xmin) / (xmax - xmin) * (r - l) as f64).round() as i64;
    let py = |v: f64| b - ((v - ymin) / (ymax - ymin) * (b - t) as f64).round() as i64;
    c.axes((l, r, t, b), (xmin, xmax, ymin, ymax), false);
    let mut out = Vec::new();
    for (k, s) in series.iter().enumerate() {
        let col = COLOURS[k % COLOURS.len()];
        let mut prev: Option<(i64, i64)> = None;
        let mut pix = Vec::new();
        for p in &s.points {
            if !(p.0.is_finite() && p.1.is_finite()) {
                prev = None;
                continue;
            }
            let q = (px(p.0), py(p.1));
            if let Some(a) = prev {
                c.line(a.0, a.1, q.0, q.1, col);
            }
            for dx in -2..=2 {
                for dy in -2..=2 {
                    c.put(q.0 + dx, q.1 + dy, col);
                }
            }
            pix.push(q);
            prev = Some(q);
        }
        out.push(pix);
        // Legend, top left inside the box.
        let (lx, ly) = (l + 6, t + 6 + 10 * k as i64);
        for dx in 0..10 {
            for dy in 0..2 {
                c.put(lx + dx, ly + 3 + dy, col);
            }
        }
        c.text(lx + 14, ly, s.name, col);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_series_is_drawn_in_its_colour_at_its_points() {
        let mut c = Canvas::new(320, 240, [255, 255, 255]);
        let s = [
            Series {
                name: "a",
                points: vec![(1.0, 0.0), (2.0, 1.0), (3.0, f64::NAN)],
            },
            Series {
                name: "b",
                points: vec![(1.0, 1.0), (3.0, 0.5)],
            },
        ];
        let pix = panel(&mut c, (0, 0, 320, 240), "t", &s, None);
        assert_eq!(pix[0].len(), 2);
        assert_eq!(pix[1].len(), 2);
        for (k, ps) in pix.iter().enumerate() {
            for &(x, y) in ps {
                assert_eq!(
                    c.get(x as usize, y as usize),
                    COLOURS[k],
                    "series {k} at {x},{y}"
                );
            }
        }
        // Shared axes: b's first point (y = 1) sits level with a's second (y = 1), at a's x = 1.
        assert_eq!(pix[1][0].1, pix[0][1].1);
        assert_eq!(pix[1][0].0, pix[0][0].0);
    }
}
