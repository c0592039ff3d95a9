//! Training curves as a PNG: line plots rasterized into an RGB [`Canvas`] `[h, w, 3]` (axes,
//! ticks, labels) and encoded by the `png` crate ([`encode_png`]).
//!
//! The labels are drawn in a built-in 5×7 bitmap font ([`Canvas::text`]) rather than by a
//! plotting crate: `plotters`' bitmap text needs a font file (its `ttf` backend reads system
//! fonts through font-kit), which a fresh machine or a container does not have, and no crate
//! in the workspace's lock carries a bitmap font.

use std::path::Path;

use crate::checkpoint::write_atomic;
use crate::LearnError;

/// Column-wise training history (the numeric columns of `log.csv`; NaN where empty).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct History {
    /// Column names.
    pub columns: Vec<String>,
    /// `values[c][row]`.
    pub values: Vec<Vec<f64>>,
}

impl History {
    /// Empty history with these columns.
    pub fn new(columns: Vec<String>) -> Self {
        let values = vec![Vec::new(); columns.len()];
        History { columns, values }
    }

    /// Appends one CSV row (fields in column order; unparsable or empty fields → NaN).
    pub fn push_csv_row(&mut self, line: &str) {
        let mut fields = line.split(',');
        for col in self.values.iter_mut() {
            col.push(
                fields
                    .next()
                    .and_then(|f| f.trim().parse::<f64>().ok())
                    .unwrap_or(f64::NAN),
            );
        }
    }

    /// A column by name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns
            .iter()
            .position(|c| c == name)
            .map(|i| &self.values[i][..])
    }

    /// Rows.
    pub fn len(&self) -> usize {
        self.values.first().map_or(0, |v| v.len())
    }

    /// True without rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The panels of `curves.png`: (column, title). `eval_*` columns are filled every K
/// iterations only; their panels join the iterations that have a value.
pub const PANELS: [(&str, &str); 12] = [
    ("mean_episode_length", "episode length (steps)"),
    ("mean_reward", "reward per step"),
    ("mean_episode_return", "episode return"),
    ("success_rate", "success rate (training)"),
    ("eval_success", "periodic eval success rate, frame 0"),
    ("eval_episode_length", "periodic eval mean length (steps)"),
    ("eval_mpbpe_mm", "periodic eval E_mpbpe (mm)"),
    ("start_entropy", "start sampling entropy"),
    ("value_loss", "value loss"),
    ("surrogate_loss", "surrogate loss"),
    ("action_std", "action std"),
    ("kl", "kl"),
];

/// The panels a stage-1/2 run adds (when `hist` has its columns): the world-model loss terms, its
/// position error, the distillation's action-mean error and the student's frame-0 evaluation.
pub const STAGE1_PANELS: [(&str, &str); 6] = [
    ("wm/object_loss", "world model: object MSE"),
    ("wm/privilege_loss", "world model: latent MSE"),
    ("wm/pos_m", "world model: position error (m)"),
    ("distill/action_mse", "distill: action-mean MSE"),
    ("eval_student/success", "student periodic eval success rate"),
    (
        "eval_student/episode_length",
        "student periodic eval length",
    ),
];

/// Renders [`PANELS`] (and [`STAGE1_PANELS`] for a stage-1 log) of `hist` against `iteration`
/// (4 columns) and writes a PNG atomically.
///
/// # Errors
/// I/O.
pub fn write_curves(path: &Path, hist: &History) -> Result<(), LearnError> {
    let (pw, ph, cols) = (300usize, 230usize, 4usize);
    let mut panels: Vec<(&str, &str)> = PANELS.to_vec();
    if hist.column(STAGE1_PANELS[0].0).is_some() {
        panels.extend(STAGE1_PANELS);
    }
    let rows = panels.len().div_ceil(cols);
    let mut c = Canvas::new(pw * cols, ph * rows, [255, 255, 255]);
    let x: Vec<f64> = match hist.column("iteration") {
        Some(x) => x.to_vec(),
        None => (1..=hist.len()).map(|i| i as f64).collect(),
    };
    for (k, (col, title)) in panels.iter().enumerate() {
        let y = hist.column(col).map(|v| v.to_vec()).unwrap_or_default();
        let (xs, ys): (Vec<f64>, Vec<f64>) = if col.starts_with("eval_") {
            x.iter()
                .zip(&y)
                .filter(|(_, v)| v.is_finite())
                .map(|(a, b)| (*a, *b))
                .unzip()
        } else {
            (x.clone(), y)
        };
        c.panel((k % cols) * pw, (k / cols) * ph, pw, ph, title, &xs, &ys);
    }
    write_atomic(path, &c.to_png())
}

/// An RGB raster.
#[derive(Clone, Debug, PartialEq)]
pub struct Canvas {
    /// Width, px.
    pub w: usize,
    /// Height, px.
    pub h: usize,
    /// `[h, w, 3]` row-major.
    pub rgb: Vec<u8>,
}

const AXIS: [u8; 3] = [40, 40, 40];
const GRID: [u8; 3] = [225, 225, 225];
const LINE: [u8; 3] = [31, 119, 180];
const TEXT: [u8; 3] = [20, 20, 20];

impl Canvas {
    /// A canvas filled with `bg`.
    pub fn new(w: usize, h: usize, bg: [u8; 3]) -> Self {
        let mut rgb = Vec::with_capacity(w * h * 3);
        for _ in 0..w * h {
            rgb.extend_from_slice(&bg);
        }
        Canvas { w, h, rgb }
    }

    /// Sets one pixel (ignored outside).
    pub fn put(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h {
            let i = (y as usize * self.w + x as usize) * 3;
            self.rgb[i..i + 3].copy_from_slice(&c);
        }
    }

    /// Pixel at (x, y).
    pub fn get(&self, x: usize, y: usize) -> [u8; 3] {
        let i = (y * self.w + x) * 3;
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// A 1-px line (Bresenham).
    pub fn line(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: [u8; 3]) {
        let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
        let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
        let (mut x, mut y, mut err) = (x0, y0, dx + dy);
        loop {
            self.put(x, y, c);
            if x == x1 && y == y1 {
                break;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
            }
        }
    }

    /// Text in the 5×7 font (6 px advance), top-left at (x, y); lowercase prints as uppercase,
    /// unknown characters as blanks.
    pub fn text(&mut self, x: i64, y: i64, s: &str, c: [u8; 3]) {
        for (k, ch) in s.chars().enumerate() {
            let g = glyph(ch);
            for (r, bits) in g.iter().enumerate() {
                for b in 0..5 {
                    if bits & (0x10 >> b) != 0 {
                        self.put(x + 6 * k as i64 + b, y + r as i64, c);
                    }
                }
            }
        }
    }

    /// One line-plot panel in the rectangle (x0, y0, w, h): title, box, 5 ticks per axis with
    /// labels, light grid, and the finite points of `(x, y)` joined (gaps at NaN).
    #[allow(clippy::too_many_arguments)]
    pub fn panel(
        &mut self,
        x0: usize,
        y0: usize,
        w: usize,
        h: usize,
        title: &str,
        x: &[f64],
        y: &[f64],
    ) {
        let (l, r, t, b) = (
            x0 as i64 + 58,
            (x0 + w) as i64 - 12,
            y0 as i64 + 18,
            (y0 + h) as i64 - 22,
        );
        self.text(
            x0 as i64 + (w as i64 - 6 * title.len() as i64) / 2,
            y0 as i64 + 5,
            title,
            TEXT,
        );
        let pts: Vec<(f64, f64)> = x.iter().zip(y).map(|(&a, &b)| (a, b)).collect();
        let fin = |v: &(f64, f64)| v.0.is_finite() && v.1.is_finite();
        let (mut xmin, mut xmax, mut ymin, mut ymax) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for p in pts.iter().filter(|p| fin(p)) {
            xmin = xmin.min(p.0);
            xmax = xmax.max(p.0);
            ymin = ymin.min(p.1);
            ymax = ymax.max(p.1);
        }
        if !xmin.is_finite() {
            (xmin, xmax, ymin, ymax) = (0.0, 1.0, 0.0, 1.0);
        }
        if xmax - xmin < 1e-12 {
            xmax = xmin + 1.0;
        }
        if ymax - ymin < 1e-12 * (1.0 + ymax.abs()) {
            let d = 0.5 * ymax.abs().max(1e-3);
            ymin -= d;
            ymax += d;
        } else {
            let pad = 0.05 * (ymax - ymin);
            ymin -= pad;
            ymax += pad;
        }
        let px = |v: f64| l + ((v - xmin) / (xmax - xmin) * (r - l) as f64).round() as i64;
        let py = |v: f64| b - ((v - ymin) / (ymax - ymin) * (b - t) as f64).round() as i64;
        let integral_x = pts.iter().filter(|p| fin(p)).all(|p| p.0.fract() == 0.0);
        self.axes((l, r, t, b), (xmin, xmax, ymin, ymax), integral_x);
        let mut prev: Option<(i64, i64)> = None;
        for p in &pts {
            if !fin(p) {
                prev = None;
                continue;
            }
            let q = (px(p.0), py(p.1));
            match prev {
                Some(a) => self.line(a.0, a.1, q.0, q.1, LINE),
                None => {
                    for (dx, dy) in [(0, 0), (1, 0), (0, 1), (-1, 0), (0, -1)] {
                        self.put(q.0 + dx, q.1 + dy, LINE);
                    }
                }
            }
            prev = Some(q);
        }
    }

    /// The frame of a plot in the pixel box `(l, r, t, b)` for the data ranges
    /// `(xmin, xmax, ymin, ymax)`: a light grid and 5 labelled ticks per axis, then the box.
    /// `integral_x`: every x is an integer, so x ticks are printed as integers when the range
    /// spans at least 4.
    pub fn axes(
        &mut self,
        (l, r, t, b): (i64, i64, i64, i64),
        (xmin, xmax, ymin, ymax): (f64, f64, f64, f64),
        integral_x: bool,
    ) {
        let px = |v: f64| l + ((v - xmin) / (xmax - xmin) * (r - l) as f64).round() as i64;
        let py = |v: f64| b - ((v - ymin) / (ymax - ymin) * (b - t) as f64).round() as i64;
        for k in 0..5 {
            let f = k as f64 / 4.0;
            let (xv, yv) = (xmin + f * (xmax - xmin), ymin + f * (ymax - ymin));
            let (gx, gy) = (px(xv), py(yv));
            self.line(gx, t, gx, b, GRID);
            self.line(l, gy, r, gy, GRID);
            self.line(gx, b, gx, b + 4, AXIS);
            self.line(l - 4, gy, l, gy, AXIS);
            let xs = if integral_x && xmax - xmin >= 4.0 {
                format!("{}", xv.round() as i64)
            } else {
                tick_label(xv, xmax - xmin)
            };
            self.text(gx - 3 * xs.len() as i64, b + 7, &xs, TEXT);
            let ys = tick_label(yv, ymax - ymin);
            self.text(l - 6 - 6 * ys.len() as i64, gy - 3, &ys, TEXT);
        }
        self.line(l, t, r, t, AXIS);
        self.line(l, b, r, b, AXIS);
        self.line(l, t, l, b, AXIS);
        self.line(r, t, r, b, AXIS);
    }

    /// PNG bytes (8-bit RGB, [`encode_png`]).
    pub fn to_png(&self) -> Vec<u8> {
        encode_png(self.w, self.h, &self.rgb)
    }
}

/// A short tick label for `v` on an axis spanning `span`.
pub fn tick_label(v: f64, span: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        let s = format!("{v:.1e}");
        return s.replace("e-", "E-").replace('e', "E");
    }
    let decimals = if span >= 50.0 {
        0
    } else if span >= 5.0 {
        1
    } else if span >= 0.5 {
        2
    } else if span >= 0.05 {
        3
    } else {
        4
    };
    let s = format!("{v:.decimals$}");
    if s == "-0" || s.chars().all(|c| c == '-' || c == '0' || c == '.') {
        "0".into()
    } else {
        s
    }
}

fn glyph(c: char) -> [u8; 7] {
    match c.to_ascii_uppercase() {
        '0' => [0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E],
        '1' => [0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E],
        '2' => [0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F],
        '3' => [0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E],
        '4' => [0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02],
        '5' => [0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E],
        '6' => [0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E],
        '7' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
        '8' => [0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E],
        '9' => [0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C],
        'A' => [0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'B' => [0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E],
        'C' => [0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E],
        'D' => [0x1C, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1C],
        'E' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F],
        'F' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10],
        'G' => [0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F],
        'H' => [0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'I' => [0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E],
        'J' => [0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C],
        'K' => [0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11],
        'L' => [0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F],
        'M' => [0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11],
        'N' => [0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11],
        'O' => [0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'P' => [0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10],
        'Q' => [0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D],
        'R' => [0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11],
        'S' => [0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E],
        'T' => [0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04],
        'U' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'V' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04],
        'W' => [0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A],
        'X' => [0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11],
        'Y' => [0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04],
        'Z' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F],
        '.' => [0, 0, 0, 0, 0, 0x0C, 0x0C],
        '-' => [0, 0, 0, 0x1F, 0, 0, 0],
        '+' => [0, 0x04, 0x04, 0x1F, 0x04, 0x04, 0],
        '/' => [0, 0x01, 0x02, 0x04, 0x08, 0x10, 0],
        ':' => [0, 0x0C, 0x0C, 0, 0x0C, 0x0C, 0],
        '_' => [0, 0, 0, 0, 0, 0, 0x1F],
        '(' => [0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02],
        ')' => [0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08],
        '%' => [0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03],
        _ => [0; 7],
    }
}

/// PNG of an 8-bit RGB image `rgb` `[h, w, 3]`, encoded by the `png` crate (its default
/// compression: adaptive filters, fdeflate).
///
/// # Panics
/// If `rgb` is not `[h, w, 3]` or a side is 0 or beyond `u32` (the canvases are sized by code).
pub fn encode_png(w: usize, h: usize, rgb: &[u8]) -> Vec<u8> {
    assert_eq!(rgb.len(), w * h * 3, "encode_png: rgb must be [h, w, 3]");
    let side = |v: usize| u32::try_from(v).expect("encode_png: side beyond u32");
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, side(w), side(h));
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    // Writing into a Vec fails only on an invalid header (a zero side) or a wrong data length,
    // both excluded above.
    let mut writer = enc.write_header().expect("encode_png: PNG header");
    writer
        .write_image_data(rgb)
        .expect("encode_png: PNG image data");
    writer.finish().expect("encode_png: PNG end");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 8-bit RGB image of a PNG.
    fn decode(png: &[u8]) -> Canvas {
        let mut reader = png::Decoder::new(std::io::Cursor::new(png))
            .read_info()
            .unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(
            (info.color_type, info.bit_depth),
            (png::ColorType::Rgb, png::BitDepth::Eight)
        );
        let (w, h) = (info.width as usize, info.height as usize);
        buf.truncate(w * h * 3);
        Canvas { w, h, rgb: buf }
    }

    /// A PNG decodes to its canvas, pixel for pixel.
    #[test]
    fn png_round_trips_the_canvas() {
        let mut c = Canvas::new(37, 11, [255, 255, 255]);
        c.line(0, 0, 36, 10, LINE);
        c.text(2, 2, "1.2E-4", TEXT);
        c.put(36, 0, [1, 2, 3]);
        assert_eq!(decode(&c.to_png()), c);
    }

    #[test]
    fn png_decodes_to_the_canvas_and_curves_render() {
        let mut hist = History::new(crate::runners::csv_header());
        for i in 1..=20 {
            let mut row: Vec<String> = vec![String::new(); hist.columns.len()];
            row[0] = i.to_string();
            row[8] = if i % 7 == 0 {
                String::new()
            } else {
                format!("{}", 10.0 + (i as f64).sqrt() * 5.0)
            };
            row[7] = format!("{}", 0.01 * i as f64);
            row[12] = format!("{}", 1.0 / i as f64);
            hist.push_csv_row(&row.join(","));
        }
        assert_eq!(hist.len(), 20);
        assert!(hist.column("mean_episode_length").unwrap()[6].is_nan());
        let dir = std::env::temp_dir().join(format!("haic_learn_png_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("curves.png");
        write_curves(&path, &hist).unwrap();
        let png = std::fs::read(&path).unwrap();
        let c = decode(&png);
        let (w, h) = (c.w, c.h);
        assert_eq!((w, h), (1200, 690), "4 × 3 panels of 300 × 230");
        let blue = (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .filter(|&(x, y)| c.get(x, y) == LINE)
            .count();
        assert!(blue > 200, "{blue} curve pixels");
        assert!(
            png.len() < w * h * 3 / 10,
            "compressed to {} bytes",
            png.len()
        );
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick_label(0.0, 1.0), "0");
        assert_eq!(tick_label(12.345, 10.0), "12.3");
        assert_eq!(tick_label(250.0, 100.0), "250");
        assert_eq!(tick_label(0.00012, 0.0001), "1.2E-4");
    }
}
