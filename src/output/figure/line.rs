//! Line plots: series over one variable with reference lines, event markers and data points
//! (the volumes of one case over its steady cycle, seed 000 Fig. 12; a fitted curve with its
//! design runs), and log-log plots of point series (the bench's work-precision diagram).

use super::{colour, frame, square, put_text, text, with_note, DrawResult, Figure, HPos, TickedAxis, Ticks, VPos, BLACK, GREY, GRID, LABEL_PX, PALETTE, TICK_PX, TITLE_PX, WHITE};
use plotters::coord::Shift;
use plotters::prelude::*;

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
    /// x label (with unit; `^` powers are raised).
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

/// Pixel box of the plot area: left, top, width, height.
struct Frame {
    left: i32,
    top: i32,
    pw: i32,
    ph: i32,
}

/// Axes, grid, title and labels common to both plots; returns the chart to draw data on.
#[allow(clippy::too_many_arguments)]
fn axes<'a, DB: DrawingBackend>(
    root: &'a DrawingArea<DB, Shift>,
    f: &Frame,
    (w, h): (u32, u32),
    (x0, x1, xt): (f64, f64, &Ticks),
    (y0, y1, yt): (f64, f64, &Ticks),
    x_label: &str,
    y_label: &str,
    title: &str,
) -> Result<super::Chart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    let (xr, yr) = (TickedAxis::new(x0, x1, xt), TickedAxis::new(y0, y1, yt));
    let mut chart = super::chart_in(root, (f.left as u32, f.top as u32, w - (f.left + f.pw) as u32, h - (f.top + f.ph) as u32), 20, xr, yr)?;
    let xf = |x: &f64| xt.label(*x);
    let yf = |y: &f64| yt.label(*y);
    chart
        .configure_mesh()
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .bold_line_style(colour(GRID))
        .light_line_style(colour([242, 242, 242]))
        .label_style((super::FONT, TICK_PX))
        .axis_desc_style((super::FONT, LABEL_PX))
        .x_desc(with_note(x_label, xt.note.as_deref()))
        .y_desc(with_note(y_label, yt.note.as_deref()))
        .set_all_tick_mark_size(5)
        .draw()?;
    frame(root, (f.left, f.top, f.left + f.pw, f.top + f.ph), BLACK)?;
    put_text(root, &text::units(title), (f.left, 22), TITLE_PX, BLACK, (HPos::Left, VPos::Center))?;
    Ok(chart)
}

/// A legend entry: a line swatch (or a square when `square`) in `c` and its label.
fn entry<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, at: (i32, i32), c: [u8; 3], label: &str, kind: u8) -> DrawResult<DB> {
    let (x, y) = at;
    match kind {
        0 => root.draw(&Rectangle::new([(x, y - 1), (x + 22, y + 2)], colour(c).filled()))?,
        1 => square(root, (x + 11, y), 5, c)?,
        _ => square(root, (x + 11, y), 4, WHITE)?,
    }
    put_text(root, &text::units(label), (x + 28, y), TICK_PX, BLACK, (HPos::Left, VPos::Center))
}

impl LinePlot<'_> {
    fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let marked = || self.marks.iter().flat_map(|m| m.points.iter().copied());
        let fin = |v: &f64| v.is_finite();
        let xs = self.series.iter().flat_map(|s| s.x.iter().copied()).chain(self.points.iter().map(|p| p.0)).chain(marked().map(|p| p.0));
        let (xmin, xmax) = xs.filter(fin).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        let ys = self.series.iter().flat_map(|s| s.y.iter().copied()).chain(self.hlines.iter().map(|h| h.0)).chain(self.points.iter().map(|p| p.1)).chain(marked().map(|p| p.1));
        let (mut ymin, mut ymax) = ys.filter(fin).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        if !ymin.is_finite() {
            (ymin, ymax) = (0.0, 1.0);
        }
        if ymax <= ymin {
            ymin -= 0.5;
            ymax += 0.5;
        }
        let pad = 0.05 * (ymax - ymin);
        let (xmin, xmax) = if xmin.is_finite() { (xmin, if xmax > xmin { xmax } else { xmin + 1.0 }) } else { (0.0, 1.0) };
        ((xmin, xmax), (ymin - pad, ymax + pad))
    }
}

impl Figure for LinePlot<'_> {
    fn size(&self) -> (u32, u32) {
        (900, 560)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, _vector: bool) -> DrawResult<DB> {
        let (w, h) = self.size();
        let f = Frame { left: 100, top: 60, pw: w as i32 - 100 - 190, ph: h as i32 - 60 - 80 };
        let ((x0, x1), (y0, y1)) = self.ranges();
        let (xt, yt) = (Ticks::linear(x0, x1), Ticks::linear(y0, y1));
        let mut chart = axes(root, &f, (w, h), (x0, x1, &xt), (y0, y1, &yt), &self.x_label, &self.y_label, &self.title)?;
        let dash = |a: (f64, f64), b: (f64, f64)| DashedLineSeries::new(vec![a, b], 6, 4, colour(GREY).stroke_width(1));
        for (v, label) in &self.hlines {
            chart.draw_series(dash((x0, *v), (x1, *v)))?;
            let p = chart.backend_coord(&(x1, *v));
            put_text(root, &text::units(label), (p.0 + 6, p.1), TICK_PX, GREY, (HPos::Left, VPos::Center))?;
        }
        for (v, label) in &self.vlines {
            chart.draw_series(dash((*v, y0), (*v, y1)))?;
            let p = chart.backend_coord(&(*v, y1));
            put_text(root, &text::units(label), (p.0, p.1 - 8), TICK_PX, BLACK, (HPos::Center, VPos::Bottom))?;
        }
        for (k, s) in self.series.iter().enumerate() {
            let c = colour(PALETTE[k % PALETTE.len()]);
            // A break at every non-finite value.
            let pts: Vec<(f64, f64)> = s.x.iter().zip(s.y.iter()).map(|(a, b)| (*a, *b)).collect();
            for run in pts.split(|p| !(p.0.is_finite() && p.1.is_finite())) {
                if run.len() >= 2 {
                    chart.draw_series(LineSeries::new(run.iter().copied(), c.stroke_width(2)))?;
                }
            }
        }
        for &(x, y) in &self.points {
            if x.is_finite() && y.is_finite() {
                square(root, chart.backend_coord(&(x, y)), 4, WHITE)?;
            }
        }
        for m in &self.marks {
            for &(x, y) in &m.points {
                if x.is_finite() && y.is_finite() {
                    square(root, chart.backend_coord(&(x, y)), 5, PALETTE[m.series % PALETTE.len()])?;
                }
            }
        }
        let lx = f.left + f.pw + 14;
        let mut ly = f.top + 14;
        for (k, s) in self.series.iter().enumerate() {
            entry(root, (lx, ly), PALETTE[k % PALETTE.len()], &s.label, 0)?;
            ly += 20;
        }
        for m in &self.marks {
            entry(root, (lx, ly), PALETTE[m.series % PALETTE.len()], &m.label, 1)?;
            ly += 20;
        }
        if !self.points.is_empty() {
            entry(root, (lx, ly), WHITE, &self.points_label, 2)?;
        }
        Ok(())
    }
}

/// A log-log plot of series of points joined by lines, a marker on every point (the
/// work-precision diagram of `softsweep bench`). Non-positive or non-finite points are left
/// out; series past the palette's ten colours are dashed.
pub struct LogLogPlot<'a> {
    /// Series.
    pub series: Vec<Series<'a>>,
    /// x label.
    pub x_label: String,
    /// y label.
    pub y_label: String,
    /// Title.
    pub title: String,
}

impl Figure for LogLogPlot<'_> {
    fn size(&self) -> (u32, u32) {
        (960, 600)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, _vector: bool) -> DrawResult<DB> {
        let (w, h) = self.size();
        let f = Frame { left: 100, top: 60, pw: w as i32 - 100 - 250, ph: h as i32 - 60 - 80 };
        let ok = |v: f64| v.is_finite() && v > 0.0;
        let pts = || self.series.iter().flat_map(|s| s.x.iter().zip(s.y.iter())).filter(|(x, y)| ok(**x) && ok(**y));
        let (mut a, mut b, mut c, mut d) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for (x, y) in pts() {
            (a, b, c, d) = (a.min(x.log10()), b.max(x.log10()), c.min(y.log10()), d.max(y.log10()));
        }
        if !a.is_finite() {
            (a, b, c, d) = (0.0, 1.0, 0.0, 1.0);
        }
        let (x0, x1) = (a.floor(), b.ceil().max(a.floor() + 1.0));
        let (y0, y1) = (c.floor(), d.ceil().max(c.floor() + 1.0));
        let (xt, yt) = (Ticks::log(10f64.powf(x0), 10f64.powf(x1)), Ticks::log(10f64.powf(y0), 10f64.powf(y1)));
        let mut chart = axes(root, &f, (w, h), (x0, x1, &xt), (y0, y1, &yt), &self.x_label, &self.y_label, &self.title)?;
        let n = PALETTE.len();
        for (k, s) in self.series.iter().enumerate() {
            let c = colour(PALETTE[k % n]);
            let p: Vec<(f64, f64)> = s.x.iter().zip(s.y.iter()).filter(|(x, y)| ok(**x) && ok(**y)).map(|(x, y)| (x.log10(), y.log10())).collect();
            if k >= n {
                chart.draw_series(DashedLineSeries::new(p.clone(), 7, 5, c.stroke_width(2)))?;
            } else {
                chart.draw_series(LineSeries::new(p.clone(), c.stroke_width(2)))?;
            }
            for q in &p {
                let (x, y) = chart.backend_coord(q);
                root.draw(&Rectangle::new([(x - 3, y - 3), (x + 4, y + 4)], c.filled()))?;
            }
            let ly = f.top + 12 + k as i32 * 18;
            entry(root, (f.left + f.pw + 14, ly), PALETTE[k % n], &s.label, 0)?;
        }
        Ok(())
    }
}
