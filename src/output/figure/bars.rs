//! Grouped bar charts with intervals (Sobol indices S1 and ST per factor).

use super::{colour, frame, put_text, text, with_note, DrawResult, Figure, HPos, TickedAxis, Ticks, VPos, BLACK, GRID, LABEL_PX, TICK_PX, TITLE_PX};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Bars of several measures per group, each with an optional interval (value ± half-width).
pub struct Bars {
    /// Group names (the factors), along the x axis.
    pub groups: Vec<String>,
    /// The measures (legend label, colour) drawn side by side in each group.
    pub measures: Vec<(String, [u8; 3])>,
    /// `values[g][m]`: (value, half-width; NaN for none).
    pub values: Vec<Vec<(f64, f64)>>,
    /// y label.
    pub y_label: String,
    /// Title.
    pub title: String,
}

impl Figure for Bars {
    fn size(&self) -> (u32, u32) {
        (900, 560)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, _vector: bool) -> DrawResult<DB> {
        let (w, h) = self.size();
        let (left, top, right, bottom) = (90i32, 60i32, 180i32, 110i32);
        let hw = |c: f64| if c.is_finite() { c.max(0.0) } else { 0.0 };
        let all = || self.values.iter().flatten();
        let hi = all().map(|(v, c)| v + hw(*c)).filter(|v| v.is_finite()).fold(1.0f64, f64::max);
        let lo = all().map(|(v, c)| v - hw(*c)).filter(|v| v.is_finite()).fold(0.0f64, f64::min);
        let yt = Ticks::linear(lo, hi);
        let g = self.groups.len().max(1) as f64;
        let xr = TickedAxis::new(0.0, g, &Ticks { at: (0..self.groups.len()).map(|k| k as f64 + 0.5).collect(), ..Ticks::default() });
        let mut chart = super::chart_in(root, (left as u32, top as u32, right as u32, bottom as u32), 10, xr, TickedAxis::new(lo, hi, &yt))?;
        let xf = |x: &f64| self.groups.get(x.floor().max(0.0) as usize).map(|s| text::units(s)).unwrap_or_default();
        let yf = |y: &f64| yt.label(*y);
        chart
            .configure_mesh()
            .disable_x_mesh()
            .bold_line_style(colour(GRID))
            .x_label_formatter(&xf)
            .y_label_formatter(&yf)
            .label_style((super::FONT, TICK_PX))
            .axis_desc_style((super::FONT, LABEL_PX))
            .y_desc(with_note(&self.y_label, yt.note.as_deref()))
            .draw()?;
        let m = self.measures.len().max(1) as f64;
        let slot = 0.7 / m;
        for (gi, row) in self.values.iter().enumerate() {
            for (mi, (v, c)) in row.iter().enumerate() {
                if !v.is_finite() {
                    continue;
                }
                let x0 = gi as f64 + 0.15 + mi as f64 * slot;
                let col = colour(self.measures.get(mi).map(|m| m.1).unwrap_or(BLACK));
                let base = 0.0f64.clamp(lo, hi);
                chart.draw_series(std::iter::once(Rectangle::new([(x0 + 0.01, base), (x0 + slot - 0.01, v.clamp(lo, hi))], col.filled())))?;
                if c.is_finite() {
                    let xm = x0 + slot / 2.0;
                    let (a, b) = ((v - c).clamp(lo, hi), (v + c).clamp(lo, hi));
                    chart.draw_series(std::iter::once(PathElement::new(vec![(xm, a), (xm, b)], colour(BLACK))))?;
                    for y in [a, b] {
                        let p = chart.backend_coord(&(xm, y));
                        root.draw(&PathElement::new(vec![(p.0 - 5, p.1), (p.0 + 5, p.1)], colour(BLACK)))?;
                    }
                }
            }
        }
        let (x1, y1) = (w as i32 - right, h as i32 - bottom);
        let zero = chart.backend_coord(&(0.0, 0.0f64.clamp(lo, hi))).1;
        root.draw(&PathElement::new(vec![(left, zero), (x1, zero)], colour(BLACK)))?;
        frame(root, (left, top, x1, y1), BLACK)?;
        for (k, (label, c)) in self.measures.iter().enumerate() {
            let ly = top + 14 + k as i32 * 22;
            root.draw(&Rectangle::new([(x1 + 14, ly - 7), (x1 + 30, ly + 7)], colour(*c).filled()))?;
            put_text(root, &text::units(label), (x1 + 38, ly), TICK_PX, BLACK, (HPos::Left, VPos::Center))?;
        }
        put_text(root, &text::units(&self.title), (left, 22), TITLE_PX, BLACK, (HPos::Left, VPos::Center))
    }
}
