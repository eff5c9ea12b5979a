//! Raster plots for people: heatmaps of a 2-D sweep (seed 000 Fig. 10) and the volumes of one
//! case over a cycle (Fig. 12). RGB canvas, PNG via the `png` crate, viridis from `colorous`,
//! text from the public-domain 8x8 bitmap font of `font8x8` (no system font needed).

use font8x8::UnicodeFonts;

/// An RGB image.
#[derive(Debug, Clone)]
pub struct Canvas {
    /// Width in pixels.
    pub w: usize,
    /// Height in pixels.
    pub h: usize,
    px: Vec<[u8; 3]>,
}

/// Colours used.
pub const WHITE: [u8; 3] = [255, 255, 255];
/// Black.
pub const BLACK: [u8; 3] = [0, 0, 0];
/// Grey of axes and grid.
pub const GREY: [u8; 3] = [120, 120, 120];
/// Colour of failed cells (outside viridis: a light grey hatched with red).
pub const FAILED: [u8; 3] = [215, 215, 215];
/// Hatch colour of failed cells.
pub const FAILED_HATCH: [u8; 3] = [200, 40, 40];
/// Categorical palette (Tableau 10) for line plots.
pub const PALETTE: [[u8; 3]; 6] = [[31, 119, 180], [255, 127, 14], [44, 160, 44], [214, 39, 40], [148, 103, 189], [140, 86, 75]];

impl Canvas {
    /// A white canvas.
    pub fn new(w: usize, h: usize) -> Self {
        Canvas { w, h, px: vec![WHITE; w * h] }
    }
    /// Pixel at (x, y) (None outside).
    pub fn get(&self, x: usize, y: usize) -> Option<[u8; 3]> {
        (x < self.w && y < self.h).then(|| self.px[y * self.w + x])
    }
    /// Set a pixel (ignored outside).
    pub fn set(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h {
            self.px[y as usize * self.w + x as usize] = c;
        }
    }
    /// Fill the rectangle [x0, x1) x [y0, y1).
    pub fn rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: [u8; 3]) {
        for y in y0..y1 {
            for x in x0..x1 {
                self.set(x, y, c);
            }
        }
    }
    /// A line (Bresenham), `dash` > 0 draws dashes of that many pixels.
    pub fn line(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: [u8; 3], width: i64, dash: i64) {
        let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
        let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
        let (mut x, mut y, mut err, mut n) = (x0, y0, dx + dy, 0i64);
        loop {
            if dash == 0 || (n / dash) % 2 == 0 {
                for oy in 0..width {
                    for ox in 0..width {
                        self.set(x + ox - width / 2, y + oy - width / 2, c);
                    }
                }
            }
            n += 1;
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
    /// Text at (x, y) (top-left), glyphs scaled by `scale` (8 * scale pixels high).
    pub fn text(&mut self, x: i64, y: i64, s: &str, scale: i64, c: [u8; 3]) {
        for (k, ch) in s.chars().enumerate() {
            let g = font8x8::BASIC_FONTS.get(ch).or_else(|| font8x8::BASIC_FONTS.get('?')).unwrap_or([0; 8]);
            for (row, bits) in g.iter().enumerate() {
                for col in 0..8 {
                    if bits & (1 << col) != 0 {
                        let (px, py) = (x + (k as i64 * 8 + col) * scale, y + row as i64 * scale);
                        self.rect(px, py, px + scale, py + scale, c);
                    }
                }
            }
        }
    }
    /// Text rotated 90 degrees counter-clockwise, reading bottom to top, starting at (x, y)
    /// bottom-left.
    pub fn text_up(&mut self, x: i64, y: i64, s: &str, scale: i64, c: [u8; 3]) {
        for (k, ch) in s.chars().enumerate() {
            let g = font8x8::BASIC_FONTS.get(ch).unwrap_or([0; 8]);
            for (row, bits) in g.iter().enumerate() {
                for col in 0..8 {
                    if bits & (1 << col) != 0 {
                        let px = x + row as i64 * scale;
                        let py = y - (k as i64 * 8 + col) * scale;
                        self.rect(px, py - scale, px + scale, py, c);
                    }
                }
            }
        }
    }
    /// Width in pixels of a text.
    pub fn text_width(s: &str, scale: i64) -> i64 {
        s.chars().count() as i64 * 8 * scale
    }
    /// Encode as PNG.
    pub fn write_png(&self, w: &mut dyn std::io::Write) -> std::io::Result<()> {
        let mut enc = png::Encoder::new(w, self.w as u32, self.h as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut wr = enc.write_header().map_err(std::io::Error::other)?;
        let data: Vec<u8> = self.px.iter().flat_map(|p| p.iter().copied()).collect();
        wr.write_image_data(&data).map_err(std::io::Error::other)?;
        wr.finish().map_err(std::io::Error::other)
    }
}

/// Compact number for tick labels.
pub fn tick_label(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-2..1e4).contains(&a) {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        let s = format!("{v:.2e}");
        // 1.50e-5 -> 1.5e-5
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = if m.contains('.') { m.trim_end_matches('0').trim_end_matches('.') } else { m };
        format!("{m}e{e}")
    }
}

/// About five tick values at multiples of 1, 2 or 5 x 10^k inside [lo, hi].
pub fn nice_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = hi - lo;
    if !(span > 0.0) || !span.is_finite() {
        return vec![lo];
    }
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw).unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).map(|v| if v.abs() < 1e-12 * step { 0.0 } else { v }).collect()
}

/// Viridis colour of t in [0, 1].
pub fn viridis(t: f64) -> [u8; 3] {
    let c = colorous::VIRIDIS.eval_continuous(t);
    [c.r, c.g, c.b]
}

/// A heatmap to draw.
pub struct Heatmap<'a> {
    /// Values, row-major: `values[r * xs.len() + c]`, rows are `ys`; NaN = failed.
    pub values: &'a [f64],
    /// Column axis values.
    pub xs: &'a [f64],
    /// Row axis values (drawn bottom to top).
    pub ys: &'a [f64],
    /// Column axis label (with unit).
    pub x_label: String,
    /// Row axis label (with unit).
    pub y_label: String,
    /// Title.
    pub title: String,
    /// Cell to mark as the optimum (row, col).
    pub optimum: Option<(usize, usize)>,
    /// Label of the optimum in the legend.
    pub optimum_label: String,
    /// Points to mark (x, y in axis values; design runs on a response surface), drawn as
    /// small squares.
    pub marks: Vec<(f64, f64)>,
    /// Label of the marks in the legend.
    pub marks_label: String,
}

/// Layout of a heatmap image (shared with tests that look at pixels).
pub struct HeatLayout {
    /// Plot area left edge.
    pub left: i64,
    /// Plot area top edge.
    pub top: i64,
    /// Plot area width.
    pub pw: i64,
    /// Plot area height.
    pub ph: i64,
}

impl HeatLayout {
    /// The layout used for a W x H image.
    pub fn new(w: usize, h: usize) -> Self {
        HeatLayout { left: 130, top: 60, pw: w as i64 - 130 - 190, ph: h as i64 - 60 - 110 }
    }
    /// Pixel rectangle of cell (row, col) of a rows x cols grid: (x0, y0, x1, y1).
    pub fn cell(&self, row: usize, col: usize, rows: usize, cols: usize) -> (i64, i64, i64, i64) {
        let x0 = self.left + (col as i64 * self.pw) / cols as i64;
        let x1 = self.left + ((col as i64 + 1) * self.pw) / cols as i64;
        // row 0 at the bottom
        let y1 = self.top + self.ph - (row as i64 * self.ph) / rows as i64;
        let y0 = self.top + self.ph - ((row as i64 + 1) * self.ph) / rows as i64;
        (x0, y0, x1, y1)
    }
}

/// Draw a heatmap (900 x 700 pixels).
pub fn heatmap(hm: &Heatmap) -> Canvas {
    let (w, h) = (900usize, 700usize);
    let mut cv = Canvas::new(w, h);
    let l = HeatLayout::new(w, h);
    let (rows, cols) = (hm.ys.len(), hm.xs.len());
    let finite: Vec<f64> = hm.values.iter().copied().filter(|v| v.is_finite()).collect();
    let (vmin, vmax) = if finite.is_empty() {
        (0.0, 1.0)
    } else {
        let lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if hi > lo {
            (lo, hi)
        } else {
            (lo - 0.5, lo + 0.5)
        }
    };
    let mut n_failed = 0;
    for r in 0..rows {
        for c in 0..cols {
            let v = hm.values[r * cols + c];
            let (x0, y0, x1, y1) = l.cell(r, c, rows, cols);
            if v.is_finite() {
                cv.rect(x0, y0, x1, y1, viridis((v - vmin) / (vmax - vmin)));
            } else {
                n_failed += 1;
                cv.rect(x0, y0, x1, y1, FAILED);
                // one red diagonal per cell marks it as failed even when cells are tiny
                for k in 0..(x1 - x0).min(y1 - y0) {
                    cv.set(x0 + k, y1 - 1 - k, FAILED_HATCH);
                }
            }
        }
    }
    // Frame.
    cv.line(l.left, l.top, l.left + l.pw, l.top, BLACK, 1, 0);
    cv.line(l.left, l.top + l.ph, l.left + l.pw, l.top + l.ph, BLACK, 1, 0);
    cv.line(l.left, l.top, l.left, l.top + l.ph, BLACK, 1, 0);
    cv.line(l.left + l.pw, l.top, l.left + l.pw, l.top + l.ph, BLACK, 1, 0);
    // Ticks: about 6 per axis, at cell centres.
    let ticks = |n: usize| -> Vec<usize> {
        if n <= 7 {
            (0..n).collect()
        } else {
            let k = n.div_ceil(6);
            (0..n).step_by(k).collect()
        }
    };
    for c in ticks(cols) {
        let (x0, _, x1, _) = l.cell(0, c, rows, cols);
        let xm = (x0 + x1) / 2;
        cv.line(xm, l.top + l.ph, xm, l.top + l.ph + 6, BLACK, 1, 0);
        let s = tick_label(hm.xs[c]);
        cv.text(xm - Canvas::text_width(&s, 1) / 2, l.top + l.ph + 10, &s, 1, BLACK);
    }
    for r in ticks(rows) {
        let (_, y0, _, y1) = l.cell(r, 0, rows, cols);
        let ym = (y0 + y1) / 2;
        cv.line(l.left - 6, ym, l.left, ym, BLACK, 1, 0);
        let s = tick_label(hm.ys[r]);
        cv.text(l.left - 10 - Canvas::text_width(&s, 1), ym - 4, &s, 1, BLACK);
    }
    // Axis labels and title.
    let xl = &hm.x_label;
    cv.text(l.left + l.pw / 2 - Canvas::text_width(xl, 2) / 2, l.top + l.ph + 32, xl, 2, BLACK);
    cv.text_up(20, l.top + l.ph / 2 + Canvas::text_width(&hm.y_label, 2) / 2, &hm.y_label, 2, BLACK);
    cv.text(l.left, 20, &hm.title, 2, BLACK);
    // Marks, placed linearly between the centres of the first and last cells.
    let place = |v: f64, axis: &[f64], first: i64, last: i64| -> i64 {
        // Fractional index of v along the axis (piecewise linear, so a log-spaced axis works).
        let n = axis.len();
        let mut f = 0.0;
        if n > 1 {
            let up = axis[n - 1] >= axis[0];
            let before = |a: f64, b: f64| if up { a <= b } else { a >= b };
            if before(v, axis[0]) {
                f = 0.0;
            } else if before(axis[n - 1], v) {
                f = (n - 1) as f64;
            } else {
                for i in 0..n - 1 {
                    if before(axis[i], v) && before(v, axis[i + 1]) {
                        let span = axis[i + 1] - axis[i];
                        f = i as f64 + if span != 0.0 { (v - axis[i]) / span } else { 0.0 };
                        break;
                    }
                }
            }
        }
        let t = if n > 1 { f / (n - 1) as f64 } else { 0.5 };
        first + (t * (last - first) as f64).round() as i64
    };
    if rows > 0 && cols > 0 {
        let (cx0, _, cx1, _) = l.cell(0, 0, rows, cols);
        let (lx0, _, lx1, _) = l.cell(0, cols - 1, rows, cols);
        let (_, ry0, _, ry1) = l.cell(0, 0, rows, cols);
        let (_, ty0, _, ty1) = l.cell(rows - 1, 0, rows, cols);
        for &(x, y) in &hm.marks {
            let px = place(x, hm.xs, (cx0 + cx1) / 2, (lx0 + lx1) / 2);
            let py = place(y, hm.ys, (ry0 + ry1) / 2, (ty0 + ty1) / 2);
            cv.rect(px - 4, py - 4, px + 5, py + 5, BLACK);
            cv.rect(px - 2, py - 2, px + 3, py + 3, WHITE);
        }
    }
    // Optimum.
    if let Some((r, c)) = hm.optimum {
        let (x0, y0, x1, y1) = l.cell(r, c, rows, cols);
        let (xm, ym) = ((x0 + x1) / 2, (y0 + y1) / 2);
        ring(&mut cv, xm, ym, 9, BLACK);
        ring(&mut cv, xm, ym, 7, WHITE);
        ring(&mut cv, xm, ym, 6, WHITE);
        ring(&mut cv, xm, ym, 4, BLACK);
    }
    // Colour bar.
    let (bx, by, bw, bh) = (l.left + l.pw + 30, l.top, 24, l.ph);
    for y in 0..bh {
        let t = 1.0 - y as f64 / (bh - 1) as f64;
        cv.rect(bx, by + y, bx + bw, by + y + 1, viridis(t));
    }
    cv.line(bx, by, bx + bw, by, BLACK, 1, 0);
    cv.line(bx, by + bh, bx + bw, by + bh, BLACK, 1, 0);
    cv.line(bx, by, bx, by + bh, BLACK, 1, 0);
    cv.line(bx + bw, by, bx + bw, by + bh, BLACK, 1, 0);
    for k in 0..=4 {
        let t = k as f64 / 4.0;
        let y = by + bh - (t * bh as f64) as i64;
        cv.line(bx + bw, y, bx + bw + 5, y, BLACK, 1, 0);
        cv.text(bx + bw + 8, y - 4, &tick_label(vmin + t * (vmax - vmin)), 1, BLACK);
    }
    // Legend under the colour bar.
    let ly = l.top + l.ph + 30;
    let lx = l.left + l.pw + 10;
    if hm.optimum.is_some() {
        ring(&mut cv, lx + 8, ly + 4, 7, BLACK);
        ring(&mut cv, lx + 8, ly + 4, 5, WHITE);
        ring(&mut cv, lx + 8, ly + 4, 3, BLACK);
        cv.text(lx + 22, ly, &hm.optimum_label, 1, BLACK);
    }
    cv.rect(lx + 2, ly + 20, lx + 16, ly + 34, FAILED);
    for k in 0..14 {
        cv.set(lx + 2 + k, ly + 33 - k, FAILED_HATCH);
    }
    cv.text(lx + 22, ly + 23, &format!("failed ({n_failed})"), 1, BLACK);
    if !hm.marks.is_empty() {
        cv.rect(lx + 4, ly + 42, lx + 13, ly + 51, BLACK);
        cv.rect(lx + 6, ly + 44, lx + 11, ly + 49, WHITE);
        cv.text(lx + 22, ly + 43, &hm.marks_label, 1, BLACK);
    }
    cv
}

fn ring(cv: &mut Canvas, xc: i64, yc: i64, r: i64, c: [u8; 3]) {
    let n = (8 * r).max(16);
    for k in 0..n {
        let a = k as f64 / n as f64 * std::f64::consts::TAU;
        cv.set(xc + (r as f64 * a.cos()).round() as i64, yc + (r as f64 * a.sin()).round() as i64, c);
    }
}

/// One series of a line plot.
pub struct Series<'a> {
    /// Legend label.
    pub label: String,
    /// x values.
    pub x: &'a [f64],
    /// y values.
    pub y: &'a [f64],
}

/// A line plot with optional horizontal reference lines and vertical event markers.
pub struct LinePlot<'a> {
    /// Series.
    pub series: Vec<Series<'a>>,
    /// Horizontal lines (value, label).
    pub hlines: Vec<(f64, String)>,
    /// Vertical markers (x, label).
    pub vlines: Vec<(f64, String)>,
    /// x label.
    pub x_label: String,
    /// y label.
    pub y_label: String,
    /// Title.
    pub title: String,
    /// Points drawn as squares (data behind a fitted curve), with their legend label.
    pub points: Vec<(f64, f64)>,
    /// Legend label of the points.
    pub points_label: String,
    /// Data points drawn as filled squares in a series' colour (measurements beside a
    /// model's curves), each set with its legend label.
    pub marks: Vec<Marks>,
}

/// Points drawn in the colour of series `series`.
pub struct Marks {
    /// Index of the series whose colour they take.
    pub series: usize,
    /// Legend label.
    pub label: String,
    /// (x, y).
    pub points: Vec<(f64, f64)>,
}

/// Draw a line plot (900 x 560 pixels).
pub fn line_plot(lp: &LinePlot) -> Canvas {
    let (w, h) = (900usize, 560usize);
    let mut cv = Canvas::new(w, h);
    let (left, top, pw, ph) = (100i64, 60i64, w as i64 - 100 - 170, h as i64 - 60 - 80);
    let marked = || lp.marks.iter().flat_map(|m| m.points.iter().copied());
    let xs = lp.series.iter().flat_map(|s| s.x.iter().copied()).chain(lp.points.iter().map(|p| p.0)).chain(marked().map(|p| p.0));
    let (xmin, xmax) = xs.clone().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    let ys = lp.series.iter().flat_map(|s| s.y.iter().copied()).chain(lp.hlines.iter().map(|h| h.0)).chain(lp.points.iter().map(|p| p.1)).chain(marked().map(|p| p.1));
    let (mut ymin, mut ymax) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !(ymax > ymin) {
        ymin -= 0.5;
        ymax += 0.5;
    }
    let pad = 0.05 * (ymax - ymin);
    let (ymin, ymax) = (ymin - pad, ymax + pad);
    let xmax = if xmax > xmin { xmax } else { xmin + 1.0 };
    let px = |x: f64| left + ((x - xmin) / (xmax - xmin) * pw as f64).round() as i64;
    let py = |y: f64| top + ph - ((y - ymin) / (ymax - ymin) * ph as f64).round() as i64;
    // Grid and ticks at nice values (1, 2, 5 x 10^k).
    for x in nice_ticks(xmin, xmax) {
        cv.line(px(x), top, px(x), top + ph, [230, 230, 230], 1, 0);
        let s = tick_label(x);
        cv.text(px(x) - Canvas::text_width(&s, 1) / 2, top + ph + 8, &s, 1, BLACK);
    }
    for y in nice_ticks(ymin, ymax) {
        cv.line(left, py(y), left + pw, py(y), [230, 230, 230], 1, 0);
        let s = tick_label(y);
        cv.text(left - 8 - Canvas::text_width(&s, 1), py(y) - 4, &s, 1, BLACK);
    }
    for (v, label) in &lp.hlines {
        cv.line(left, py(*v), left + pw, py(*v), GREY, 1, 6);
        cv.text(left + pw + 6, py(*v) - 4, label, 1, GREY);
    }
    for (v, label) in &lp.vlines {
        cv.line(px(*v), top, px(*v), top + ph, GREY, 1, 4);
        cv.text(px(*v) - Canvas::text_width(label, 1) / 2, top - 12, label, 1, BLACK);
    }
    for (k, s) in lp.series.iter().enumerate() {
        let c = PALETTE[k % PALETTE.len()];
        for i in 1..s.x.len().min(s.y.len()) {
            if s.y[i - 1].is_finite() && s.y[i].is_finite() {
                cv.line(px(s.x[i - 1]), py(s.y[i - 1]), px(s.x[i]), py(s.y[i]), c, 2, 0);
            }
        }
        let ly = top + 20 + k as i64 * 18;
        cv.line(left + pw + 12, ly + 4, left + pw + 32, ly + 4, c, 3, 0);
        cv.text(left + pw + 38, ly, &s.label, 1, BLACK);
    }
    for &(x, y) in &lp.points {
        if x.is_finite() && y.is_finite() {
            cv.rect(px(x) - 4, py(y) - 4, px(x) + 5, py(y) + 5, BLACK);
            cv.rect(px(x) - 2, py(y) - 2, px(x) + 3, py(y) + 3, WHITE);
        }
    }
    for (k, m) in lp.marks.iter().enumerate() {
        let c = PALETTE[m.series % PALETTE.len()];
        for &(x, y) in &m.points {
            if x.is_finite() && y.is_finite() {
                cv.rect(px(x) - 5, py(y) - 5, px(x) + 6, py(y) + 6, BLACK);
                cv.rect(px(x) - 3, py(y) - 3, px(x) + 4, py(y) + 4, c);
            }
        }
        let ly = top + 20 + (lp.series.len() + k) as i64 * 18;
        cv.rect(left + pw + 17, ly - 1, left + pw + 28, ly + 10, BLACK);
        cv.rect(left + pw + 19, ly + 1, left + pw + 26, ly + 8, c);
        cv.text(left + pw + 38, ly, &m.label, 1, BLACK);
    }
    if !lp.points.is_empty() {
        let ly = top + 20 + (lp.series.len() + lp.marks.len()) as i64 * 18;
        cv.rect(left + pw + 18, ly, left + pw + 27, ly + 9, BLACK);
        cv.rect(left + pw + 20, ly + 2, left + pw + 25, ly + 7, WHITE);
        cv.text(left + pw + 38, ly, &lp.points_label, 1, BLACK);
    }
    cv.line(left, top + ph, left + pw, top + ph, BLACK, 1, 0);
    cv.line(left, top, left, top + ph, BLACK, 1, 0);
    cv.text(left + pw / 2 - Canvas::text_width(&lp.x_label, 2) / 2, top + ph + 30, &lp.x_label, 2, BLACK);
    cv.text_up(16, top + ph / 2 + Canvas::text_width(&lp.y_label, 2) / 2, &lp.y_label, 2, BLACK);
    cv.text(left, 16, &lp.title, 2, BLACK);
    cv
}

/// A log-log plot of series of points joined by lines, with a marker on every point (the
/// work-precision diagram of `softsweep bench`). Non-positive or non-finite points are left out.
pub fn log_log_plot(series: &[Series], x_label: &str, y_label: &str, title: &str) -> Canvas {
    let (w, h) = (960usize, 600usize);
    let mut cv = Canvas::new(w, h);
    let (left, top, pw, ph) = (100i64, 60i64, w as i64 - 100 - 250, h as i64 - 60 - 80);
    let ok = |v: f64| v.is_finite() && v > 0.0;
    let pts = series.iter().flat_map(|s| s.x.iter().zip(s.y.iter())).filter(|(x, y)| ok(**x) && ok(**y));
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for (x, y) in pts {
        x0 = x0.min(x.log10());
        x1 = x1.max(x.log10());
        y0 = y0.min(y.log10());
        y1 = y1.max(y.log10());
    }
    if !x0.is_finite() {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    let (x0, x1) = (x0.floor(), x1.ceil().max(x0.floor() + 1.0));
    let (y0, y1) = (y0.floor(), y1.ceil().max(y0.floor() + 1.0));
    let px = |x: f64| left + ((x.log10() - x0) / (x1 - x0) * pw as f64).round() as i64;
    let py = |y: f64| top + ph - ((y.log10() - y0) / (y1 - y0) * ph as f64).round() as i64;
    for d in (x0 as i64)..=(x1 as i64) {
        let x = 10f64.powi(d as i32);
        cv.line(px(x), top, px(x), top + ph, [230, 230, 230], 1, 0);
        let s = format!("1e{d}");
        cv.text(px(x) - Canvas::text_width(&s, 1) / 2, top + ph + 8, &s, 1, BLACK);
    }
    for d in (y0 as i64)..=(y1 as i64) {
        let y = 10f64.powi(d as i32);
        cv.line(left, py(y), left + pw, py(y), [230, 230, 230], 1, 0);
        let s = format!("1e{d}");
        cv.text(left - 8 - Canvas::text_width(&s, 1), py(y) - 4, &s, 1, BLACK);
    }
    let palette: Vec<[u8; 3]> = PALETTE.iter().copied().chain([[227, 119, 194], [127, 127, 127], [188, 189, 34], [23, 190, 207]]).collect();
    for (k, s) in series.iter().enumerate() {
        let c = palette[k % palette.len()];
        let p: Vec<(f64, f64)> = s.x.iter().zip(s.y.iter()).map(|(a, b)| (*a, *b)).filter(|(a, b)| ok(*a) && ok(*b)).collect();
        for w in p.windows(2) {
            cv.line(px(w[0].0), py(w[0].1), px(w[1].0), py(w[1].1), c, 2, if k >= palette.len() { 5 } else { 0 });
        }
        for (a, b) in &p {
            cv.rect(px(*a) - 3, py(*b) - 3, px(*a) + 3, py(*b) + 3, c);
        }
        let ly = top + 10 + k as i64 * 16;
        cv.line(left + pw + 12, ly + 4, left + pw + 32, ly + 4, c, 3, 0);
        cv.text(left + pw + 38, ly, &s.label, 1, BLACK);
    }
    cv.line(left, top + ph, left + pw, top + ph, BLACK, 1, 0);
    cv.line(left, top, left, top + ph, BLACK, 1, 0);
    cv.text(left + pw / 2 - Canvas::text_width(x_label, 2) / 2, top + ph + 30, x_label, 2, BLACK);
    cv.text_up(16, top + ph / 2 + Canvas::text_width(y_label, 2) / 2, y_label, 2, BLACK);
    cv.text(left, 16, title, 2, BLACK);
    cv
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_are_compact() {
        assert_eq!(tick_label(3e-5), "3e-5");
        assert_eq!(tick_label(1.5e-5), "1.5e-5");
        assert_eq!(tick_label(0.25), "0.25");
        assert_eq!(tick_label(2.0), "2");
        assert_eq!(tick_label(0.0), "0");
    }

    #[test]
    fn nice_ticks_are_round() {
        assert_eq!(nice_ticks(0.0, 2.0), vec![0.0, 0.5, 1.0, 1.5, 2.0]);
        let t = nice_ticks(0.9792, 1.4377);
        assert_eq!(t.len(), 5);
        assert!((t[0] - 1.0).abs() < 1e-12 && (t[4] - 1.4).abs() < 1e-12);
    }

    #[test]
    fn text_draws_pixels() {
        let mut c = Canvas::new(40, 20);
        c.text(0, 0, "A1", 1, BLACK);
        assert!(c.px.iter().any(|p| *p == BLACK));
    }
}
