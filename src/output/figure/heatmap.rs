//! The heatmap of a metric over two swept axes (seed 000 Fig. 10): one cell per case in viridis,
//! failed cases light grey hatched red and counted in the legend, the optimum ringed, design
//! points marked, a colour bar with its label. Cells are evenly sized; an axis whose values
//! are evenly spaced (or, for a log axis, evenly spaced in log10) gets ticks at round values
//! between the cells, any other axis a tick under each labelled cell.

use super::{colour, frame, square, put_text, put_text_up, text, with_note, DrawResult, Figure, HPos, TickedAxis, Ticks, VPos, BLACK, FAILED, FAILED_HATCH, LABEL_PX, TICK_PX, TITLE_PX, WHITE};
use plotters::coord::Shift;
use plotters::prelude::*;

/// A heatmap to draw.
pub struct Heatmap<'a> {
    /// Values, row-major: `values[r * xs.len() + c]`, rows are `ys`; NaN = failed.
    pub values: &'a [f64],
    /// Column axis values.
    pub xs: &'a [f64],
    /// Row axis values (drawn bottom to top).
    pub ys: &'a [f64],
    /// Whether the column axis is logarithmic.
    pub x_log: bool,
    /// Whether the row axis is logarithmic.
    pub y_log: bool,
    /// Column axis label (with unit; `^` powers are raised).
    pub x_label: String,
    /// Row axis label (with unit).
    pub y_label: String,
    /// Label of the colour bar (the metric, with unit).
    pub value_label: String,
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
#[derive(Debug, Clone, Copy, PartialEq)]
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

/// Image size of a heatmap.
pub const SIZE: (u32, u32) = (900, 700);
const LEFT: i64 = 130;
const TOP: i64 = 60;
const RIGHT: i64 = 190;
const BOTTOM: i64 = 110;
const EDGE: u32 = 30;

impl HeatLayout {
    /// The layout used for a W x H image.
    pub fn new(w: usize, h: usize) -> Self {
        HeatLayout { left: LEFT, top: TOP, pw: w as i64 - LEFT - RIGHT, ph: h as i64 - TOP - BOTTOM }
    }
    /// Pixel rectangle of cell (row, col) of a rows x cols grid: (x0, y0, x1, y1), to within
    /// a pixel of where it is drawn.
    pub fn cell(&self, row: usize, col: usize, rows: usize, cols: usize) -> (i64, i64, i64, i64) {
        let x0 = self.left + (col as i64 * self.pw) / cols as i64;
        let x1 = self.left + ((col as i64 + 1) * self.pw) / cols as i64;
        // row 0 at the bottom
        let y1 = self.top + self.ph - (row as i64 * self.ph) / rows as i64;
        let y0 = self.top + self.ph - ((row as i64 + 1) * self.ph) / rows as i64;
        (x0, y0, x1, y1)
    }
}

/// One axis of cells: where a value falls (fractional cell index) and where the ticks go.
struct CellAxis<'a> {
    values: &'a [f64],
    log: bool,
    /// (first, step) in the drawing variable (value or log10 value) when evenly spaced.
    even: Option<(f64, f64)>,
}

impl<'a> CellAxis<'a> {
    fn new(values: &'a [f64], log: bool) -> Self {
        let log = log && values.iter().all(|v| *v > 0.0);
        let t = |v: f64| if log { v.log10() } else { v };
        let n = values.len();
        let even = (n >= 2).then(|| (t(values[0]), (t(values[n - 1]) - t(values[0])) / (n - 1) as f64)).filter(|(t0, dt)| {
            *dt != 0.0 && dt.is_finite() && values.iter().enumerate().all(|(i, v)| (t(*v) - (t0 + i as f64 * dt)).abs() <= 1e-6 * dt.abs())
        });
        CellAxis { values, log, even }
    }

    /// Fractional cell index of a value (0 at the first cell's centre); piecewise linear
    /// between cell values on an uneven axis.
    fn pos(&self, v: f64) -> f64 {
        let t = |v: f64| if self.log { v.log10() } else { v };
        if let Some((t0, dt)) = self.even {
            return (t(v) - t0) / dt;
        }
        let a = self.values;
        let n = a.len();
        if n < 2 {
            return 0.0;
        }
        let up = a[n - 1] >= a[0];
        let before = |x: f64, y: f64| if up { x <= y } else { x >= y };
        if before(v, a[0]) {
            return 0.0;
        }
        for i in 0..n - 1 {
            if before(a[i], v) && before(v, a[i + 1]) {
                let span = t(a[i + 1]) - t(a[i]);
                return i as f64 + if span != 0.0 { (t(v) - t(a[i])) / span } else { 0.0 };
            }
        }
        (n - 1) as f64
    }

    /// Ticks in cell-index coordinates.
    fn ticks(&self) -> Ticks {
        let n = self.values.len();
        if let Some((t0, dt)) = self.even {
            let (a, b) = (t0 - 0.5 * dt, t0 + (n as f64 - 0.5) * dt);
            let mut tk = if self.log { Ticks::log(10f64.powf(a), 10f64.powf(b)) } else { Ticks::linear(a.min(b), a.max(b)) };
            let idx = |x: f64| (x - t0) / dt;
            tk.at = tk.at.iter().map(|x| idx(*x)).collect();
            tk.minor = tk.minor.iter().map(|x| idx(*x)).collect();
            if tk.at.len() >= 2 {
                return tk;
            }
        }
        let keep: Vec<usize> = if n <= 7 { (0..n).collect() } else { (0..n).step_by(n.div_ceil(6)).collect() };
        Ticks { at: keep.iter().map(|k| *k as f64).collect(), labels: keep.iter().map(|k| text::sci(self.values[*k])).collect(), minor: vec![], note: None }
    }
}

/// The range of the finite values (a unit wide around a constant; [0, 1] with none).
fn value_range(values: &[f64]) -> (f64, f64) {
    let lo = values.iter().copied().filter(|v| v.is_finite()).fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().filter(|v| v.is_finite()).fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() {
        (0.0, 1.0)
    } else if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, lo + 0.5)
    }
}

/// Red diagonals every 6 pixels across a failed cell (at least one, so tiny cells show).
fn hatch<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, (x0, y0, x1, y1): (i32, i32, i32, i32)) -> DrawResult<DB> {
    let mid = (x0 + y0 + x1 + y1) / 2;
    let c = colour(FAILED_HATCH);
    let mut s = mid - ((mid - (x0 + y0)) / 6) * 6;
    while s < x1 + y1 {
        // The line x + y = s inside [x0, x1 - 1] x [y0, y1 - 1].
        let xa = x0.max(s - (y1 - 1));
        let xb = (x1 - 1).min(s - y0);
        if xa <= xb {
            root.draw(&PathElement::new(vec![(xa, s - xa), (xb, s - xb)], c))?;
        }
        s += 6;
    }
    Ok(())
}

fn ring<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, at: (i32, i32), r: i32) -> DrawResult<DB> {
    root.draw(&Circle::new(at, r, colour(BLACK).stroke_width(2)))?;
    root.draw(&Circle::new(at, r - 2, colour(WHITE).stroke_width(2)))?;
    root.draw(&Circle::new(at, r - 4, colour(BLACK).stroke_width(2)))
}

impl Figure for Heatmap<'_> {
    fn size(&self) -> (u32, u32) {
        SIZE
    }

    fn raster_layer(&self) -> Option<super::Layer> {
        let (rows, cols) = (self.ys.len(), self.xs.len());
        if rows * cols <= RASTER_CELLS {
            return None;
        }
        let (vmin, vmax) = value_range(self.values);
        let mut px = Vec::with_capacity(rows * cols * 3);
        // Image rows top to bottom: the last row of values first.
        for r in (0..rows).rev() {
            for c in 0..cols {
                px.extend(self.cell_colour(self.values[r * cols + c], vmin, vmax));
            }
        }
        let png = super::encode_png(&px, (cols as u32, rows as u32)).ok()?;
        let l = HeatLayout::new(SIZE.0 as usize, SIZE.1 as usize);
        Some(super::Layer { rect: (l.left as i32, l.top as i32, l.pw as u32, l.ph as u32), png })
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, vector: bool) -> DrawResult<DB> {
        let (w, h) = SIZE;
        let l = HeatLayout::new(w as usize, h as usize);
        let (rows, cols) = (self.ys.len(), self.xs.len());
        let (xa, ya) = (CellAxis::new(self.xs, self.x_log), CellAxis::new(self.ys, self.y_log));
        let (xt, yt) = (xa.ticks(), ya.ticks());
        let xr = TickedAxis::new(-0.5, cols as f64 - 0.5, &xt);
        let yr = TickedAxis::new(-0.5, rows as f64 - 0.5, &yt);
        let mut chart = super::chart_in(root, (LEFT as u32, TOP as u32, RIGHT as u32, BOTTOM as u32), EDGE, xr, yr)?;
        let (vmin, vmax) = value_range(self.values);
        let mut n_failed = 0;
        let mut failed = vec![];
        let rasterized = self.raster_layer().is_some();
        for r in 0..rows {
            for c in 0..cols {
                let v = self.values[r * cols + c];
                let (a, b) = ((c as f64 - 0.5, r as f64 + 0.5), (c as f64 + 0.5, r as f64 - 0.5));
                if !v.is_finite() {
                    n_failed += 1;
                    let (p, q) = (chart.backend_coord(&a), chart.backend_coord(&b));
                    failed.push((p.0, p.1, q.0, q.1));
                }
                if !(vector && rasterized) {
                    chart.draw_series(std::iter::once(Rectangle::new([a, b], colour(self.cell_colour(v, vmin, vmax)).filled())))?;
                }
            }
        }
        for f in failed {
            hatch(root, f)?;
        }
        let xf = |x: &f64| xt.label(*x);
        let yf = |y: &f64| yt.label(*y);
        chart
            .configure_mesh()
            .disable_mesh()
            .x_label_formatter(&xf)
            .y_label_formatter(&yf)
            .label_style((super::FONT, TICK_PX))
            .axis_desc_style((super::FONT, LABEL_PX))
            .x_desc(with_note(&self.x_label, xt.note.as_deref()))
            .y_desc(with_note(&self.y_label, yt.note.as_deref()))
            .set_all_tick_mark_size(6)
            .draw()?;
        let (px0, py0, px1, py1) = (l.left as i32, l.top as i32, (l.left + l.pw) as i32, (l.top + l.ph) as i32);
        frame(root, (px0, py0, px1, py1), BLACK)?;
        put_text(root, &text::units(&self.title), (px0, 22), TITLE_PX, BLACK, (HPos::Left, VPos::Center))?;
        if rows > 0 && cols > 0 {
            for &(x, y) in &self.marks {
                let p = chart.backend_coord(&(xa.pos(x), ya.pos(y)));
                square(root, p, 4, WHITE)?;
            }
            if let Some((r, c)) = self.optimum {
                ring(root, chart.backend_coord(&(c as f64, r as f64)), 9)?;
            }
        }
        // Colour bar with round ticks and the metric's label.
        let (bx, bw) = (px1 + 30, 24);
        let steps = (py1 - py0).max(1);
        for k in 0..steps {
            let t = 1.0 - (k as f64 + 0.5) / steps as f64;
            root.draw(&Rectangle::new([(bx, py0 + k), (bx + bw, py0 + k + 1)], viridis_rgb(t).filled()))?;
        }
        frame(root, (bx, py0, bx + bw, py1), BLACK)?;
        let bt = Ticks::linear(vmin, vmax);
        for (v, s) in bt.at.iter().zip(&bt.labels) {
            let y = py1 - ((v - vmin) / (vmax - vmin) * (py1 - py0) as f64).round() as i32;
            root.draw(&PathElement::new(vec![(bx + bw, y), (bx + bw + 5, y)], colour(BLACK)))?;
            put_text(root, s, (bx + bw + 8, y), TICK_PX, BLACK, (HPos::Left, VPos::Center))?;
        }
        let widest = bt.labels.iter().map(|s| s.chars().count()).max().unwrap_or(1) as i32;
        put_text_up(root, &with_note(&self.value_label, bt.note.as_deref()), ((bx + bw + 22 + widest * 9).min(w as i32 - 14), (py0 + py1) / 2), LABEL_PX, BLACK)?;
        // Legend under the colour bar.
        let (lx, mut ly) = (px1 + 10, py1 + 34);
        if self.optimum.is_some() {
            ring(root, (lx + 9, ly), 7)?;
            put_text(root, &self.optimum_label, (lx + 24, ly), TICK_PX, BLACK, (HPos::Left, VPos::Center))?;
            ly += 22;
        }
        root.draw(&Rectangle::new([(lx + 2, ly - 7), (lx + 17, ly + 8)], colour(FAILED).filled()))?;
        hatch(root, (lx + 2, ly - 7, lx + 17, ly + 8))?;
        put_text(root, &format!("failed ({n_failed})"), (lx + 24, ly), TICK_PX, BLACK, (HPos::Left, VPos::Center))?;
        if !self.marks.is_empty() {
            ly += 22;
            square(root, (lx + 9, ly), 4, WHITE)?;
            put_text(root, &self.marks_label, (lx + 24, ly), TICK_PX, BLACK, (HPos::Left, VPos::Center))?;
        }
        Ok(())
    }
}

impl Heatmap<'_> {
    fn cell_colour(&self, v: f64, vmin: f64, vmax: f64) -> [u8; 3] {
        if v.is_finite() {
            super::viridis((v - vmin) / (vmax - vmin))
        } else {
            FAILED
        }
    }
}

/// Above this many cells the SVG carries the cells as one embedded image.
pub const RASTER_CELLS: usize = 2500;

fn viridis_rgb(t: f64) -> RGBColor {
    colour(super::viridis(t))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn even_axes_put_values_on_cells_and_log_axes_in_decades() {
        let v = [1e-8, 1e-7, 1e-6, 1e-5];
        let a = CellAxis::new(&v, true);
        assert!((a.pos(1e-7) - 1.0).abs() < 1e-12 && (a.pos(10f64.powf(-6.5)) - 1.5).abs() < 1e-9);
        let t = a.ticks();
        assert_eq!(t.labels, ["10⁻⁸", "10⁻⁷", "10⁻⁶", "10⁻⁵"]);
        assert!(t.at.iter().zip([0.0, 1.0, 2.0, 3.0]).all(|(x, y)| (x - y).abs() < 1e-9));
        let lin = [5e-7, 1e-6, 1.5e-6, 2e-6];
        let t = CellAxis::new(&lin, false).ticks();
        assert_eq!(t.note.as_deref(), Some("×10⁻⁶"));
        // Uneven values: a tick under each cell with its value.
        let t = CellAxis::new(&[1.0, 2.0, 10.0], false).ticks();
        assert_eq!(t.labels, ["1", "2", "10"]);
    }

    fn map<'a>(values: &'a [f64], xs: &'a [f64], ys: &'a [f64]) -> Heatmap<'a> {
        Heatmap {
            values,
            xs,
            ys,
            x_log: false,
            y_log: false,
            x_label: "x (m^2)".into(),
            y_label: "y".into(),
            value_label: "v".into(),
            title: "t".into(),
            optimum: None,
            optimum_label: String::new(),
            marks: vec![],
            marks_label: String::new(),
        }
    }

    #[test]
    fn cells_are_drawn_where_the_layout_says() {
        let (xs, ys) = ([1.0, 2.0, 3.0], [10.0, 20.0]);
        let values = [0.0, 1.0, 2.0, 3.0, f64::NAN, 5.0];
        let px = crate::output::figure::render_rgb(&map(&values, &xs, &ys)).unwrap();
        let l = HeatLayout::new(SIZE.0 as usize, SIZE.1 as usize);
        let at = |x: i64, y: i64| {
            let k = (y as usize * SIZE.0 as usize + x as usize) * 3;
            [px[k], px[k + 1], px[k + 2]]
        };
        for r in 0..2 {
            for c in 0..3 {
                let (x0, y0, x1, y1) = l.cell(r, c, 2, 3);
                // Two pixels in from the cell's top-left corner: clear of its neighbours and
                // of the hatch (whose lines run through the cell's centre).
                let p = at(x0 + 2, y0 + 2);
                let v = values[r * 3 + c];
                if v.is_finite() {
                    assert_eq!(p, crate::output::figure::viridis(v / 5.0), "cell ({r},{c})");
                } else {
                    assert_eq!(p, FAILED, "failed cell ({r},{c})");
                    let (xm, ym) = ((x0 + x1) / 2, (y0 + y1) / 2);
                    let red = (-1..=1).any(|d: i64| (-1..=1).any(|e: i64| at(xm + d, ym + e) == FAILED_HATCH));
                    assert!(red, "the hatch crosses the failed cell's centre");
                }
            }
        }
        // The frame on the layout's edges.
        assert_eq!(at(l.left, l.top + l.ph / 2), BLACK);
        assert_eq!(at(l.left + l.pw, l.top + l.ph / 2), BLACK);
    }

    #[test]
    fn big_grids_go_into_the_svg_as_one_image() {
        let n = 60;
        let axis: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let values: Vec<f64> = (0..n * n).map(|k| (k % 7) as f64).collect();
        let hm = map(&values, &axis, &axis);
        let svg = crate::output::figure::render_svg(&hm).unwrap();
        assert_eq!(svg.matches("<image").count(), 1);
        assert!(svg.matches("<rect").count() < 1000, "cells are not shapes");
        assert!(svg.contains("x (m²)"), "text stays text");
        let l = hm.raster_layer().unwrap();
        let dec = png::Decoder::new(std::io::Cursor::new(l.png));
        let rd = dec.read_info().unwrap();
        assert_eq!((rd.info().width, rd.info().height), (n as u32, n as u32), "one pixel per cell");
        let small = crate::output::figure::render_svg(&map(&[1.0, 2.0], &[1.0, 2.0], &[1.0])).unwrap();
        assert!(!small.contains("<image"));
    }
}
