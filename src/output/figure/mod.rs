//! Figures for people and papers: heatmaps of a 2-D sweep (seed 000 Fig. 10), line plots of
//! one case over time (Fig. 12), the bench's work-precision diagram and bar charts, drawn with
//! `plotters` into a bitmap (PNG, through the `png` crate) and into SVG (real text, editable in
//! Inkscape or Illustrator) from one drawing function, so both say the same.
//!
//! Text is set in DejaVu Sans, embedded in the binary by the `dejavu` crate (the fonts' free
//! licence ships with that crate; nothing is read from the system or fetched at run time),
//! antialiased and proportional; numbers carry raised exponents and units raised powers
//! ([`text`]). Axes are linear or logarithmic as the swept axis is; ticks sit at 1, 2, 5 × 10ᵏ
//! (decades on log axes), with one shared power of ten moved into the axis label (`×10⁻⁵ m²`)
//! as journals print it.

pub mod bars;
pub mod heatmap;
pub mod line;
pub mod text;

use crate::error::Error;
use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::prelude::*;
use std::path::Path;

pub use plotters::style::text_anchor::{HPos, VPos};

pub use bars::Bars;
pub use heatmap::{HeatLayout, Heatmap};
pub use line::{LinePlot, LogLogPlot, Marks, Series};

/// A figure file format (`[output] figures`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FigureFormat {
    /// PNG bitmap (antialiased).
    Png,
    /// SVG vector graphics with text as text.
    Svg,
}

impl FigureFormat {
    /// Every format: the default of `[output] figures`.
    pub const ALL: [FigureFormat; 2] = [FigureFormat::Png, FigureFormat::Svg];
    /// The file extension.
    pub fn ext(&self) -> &'static str {
        match self {
            FigureFormat::Png => "png",
            FigureFormat::Svg => "svg",
        }
    }
}

/// What drawing a figure returns.
pub type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// A figure: a size in pixels and one drawing function for every backend.
pub trait Figure {
    /// Width and height in pixels (SVG user units).
    fn size(&self) -> (u32, u32);
    /// Draw on a white area of [`Figure::size`]; `vector` is true for SVG, where what
    /// [`Figure::raster_layer`] returns is left out (it goes in as one image).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, vector: bool) -> DrawResult<DB>;
    /// A layer the SVG carries as one embedded PNG instead of as many shapes (the cells of a
    /// big heatmap: 10⁴ cells would be 10⁴ rectangles, a megabyte of SVG); axes, text and
    /// marks stay vector.
    fn raster_layer(&self) -> Option<Layer> {
        None
    }
}

/// An image placed in an SVG: its box in user units and the PNG, one pixel per cell, drawn
/// without smoothing.
#[derive(Debug, Clone)]
pub struct Layer {
    /// Left, top, width, height.
    pub rect: (i32, i32, u32, u32),
    /// PNG bytes.
    pub png: Vec<u8>,
}

/// PNG bytes of RGB pixels.
pub fn encode_png(px: &[u8], (w, h): (u32, u32)) -> Result<Vec<u8>, String> {
    let mut out = vec![];
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        // fdeflate's fast mode: the default sweep's three heatmaps took 35 ms of the run's tail
        // on one thread at the default level and take 4 ms, for files 1.5x larger (30 -> 47 KB).
        enc.set_compression(png::Compression::Fast);
        let mut wr = enc.write_header().map_err(|e| e.to_string())?;
        wr.write_image_data(px).map_err(|e| e.to_string())?;
        wr.finish().map_err(|e| e.to_string())?;
    }
    Ok(out)
}

/// Black.
pub const BLACK: [u8; 3] = [0, 0, 0];
/// White.
pub const WHITE: [u8; 3] = [255, 255, 255];
/// Grey of reference lines.
pub const GREY: [u8; 3] = [120, 120, 120];
/// Grey of grid lines.
pub const GRID: [u8; 3] = [225, 225, 225];
/// Colour of failed cells (outside viridis: a light grey hatched with red).
pub const FAILED: [u8; 3] = [215, 215, 215];
/// Hatch colour of failed cells.
pub const FAILED_HATCH: [u8; 3] = [200, 40, 40];
/// Categorical palette (Tableau 10) for line plots.
pub const PALETTE: [[u8; 3]; 10] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
    [188, 189, 34],
    [23, 190, 207],
];

/// A plotters colour.
pub fn colour(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// Viridis colour of t in [0, 1].
pub fn viridis(t: f64) -> [u8; 3] {
    let c = colorous::VIRIDIS.eval_continuous(t.clamp(0.0, 1.0));
    [c.r, c.g, c.b]
}

/// Font family under which DejaVu Sans is registered (plotters' default family, so every
/// default text style finds it).
pub const FONT: &str = "sans-serif";
/// Size of tick labels (px).
pub const TICK_PX: f64 = 17.0;
/// Size of axis labels (px).
pub const LABEL_PX: f64 = 20.0;
/// Size of titles (px).
pub const TITLE_PX: f64 = 23.0;

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // DejaVu Sans is a valid TrueType font; a failure here would leave text undrawn, which
        // drawing then reports as an error (no panic).
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
    });
}

/// A text style of `px` pixels in `c`, anchored at `pos`.
pub fn text_style(px: f64, c: [u8; 3], pos: (HPos, VPos)) -> TextStyle<'static> {
    TextStyle { font: (FONT, px).into_font(), color: colour(c).to_backend_color(), pos: plotters::style::text_anchor::Pos::new(pos.0, pos.1) }
}

/// The figure as RGB pixels, row-major, 3 bytes a pixel.
pub fn render_rgb<F: Figure>(fig: &F) -> Result<Vec<u8>, String> {
    register_font();
    let (w, h) = fig.size();
    let mut buf = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&colour(WHITE)).map_err(|e| e.to_string())?;
        fig.draw(&root, false).map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(buf)
}

/// The figure as PNG bytes.
pub fn render_png<F: Figure>(fig: &F) -> Result<Vec<u8>, String> {
    encode_png(&render_rgb(fig)?, fig.size())
}

/// The figure as an SVG document.
pub fn render_svg<F: Figure>(fig: &F) -> Result<String, String> {
    register_font();
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, fig.size()).into_drawing_area();
        root.fill(&colour(WHITE)).map_err(|e| e.to_string())?;
        fig.draw(&root, true).map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    if let Some(l) = fig.raster_layer() {
        use base64::Engine as _;
        let (x, y, w, h) = l.rect;
        let image = format!(
            "<image x=\"{x}\" y=\"{y}\" width=\"{w}\" height=\"{h}\" preserveAspectRatio=\"none\" style=\"image-rendering:pixelated\" href=\"data:image/png;base64,{}\"/>\n",
            base64::engine::general_purpose::STANDARD.encode(&l.png)
        );
        // Right after the white background, the first element, so that everything else is
        // drawn over it.
        let at = s.find("<rect").and_then(|k| s[k..].find("/>").map(|e| k + e + 2)).ok_or("the SVG has no background")?;
        let at = if s[at..].starts_with('\n') { at + 1 } else { at };
        s.insert_str(at, &image);
    }
    Ok(s)
}

/// Write `dir/<stem>.png` and/or `dir/<stem>.svg` (each atomically); returns the file names.
pub fn save<F: Figure>(fig: &F, dir: &Path, stem: &str, formats: &[FigureFormat]) -> Result<Vec<String>, Error> {
    let mut names = vec![];
    for f in formats {
        let name = format!("{stem}.{}", f.ext());
        let path = dir.join(&name);
        let bytes = match f {
            FigureFormat::Png => render_png(fig),
            FigureFormat::Svg => render_svg(fig).map(String::into_bytes),
        }
        .map_err(|m| Error::Output { path: path.clone(), source: std::io::Error::other(format!("drawing the figure failed: {m}")) })?;
        crate::output::atomic::write_atomic(&path, |w| w.write_all(&bytes))?;
        names.push(name);
    }
    Ok(names)
}

/// Tick positions and their labels along one axis, in the axis's drawing coordinate.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Ticks {
    /// Where the labelled ticks are.
    pub at: Vec<f64>,
    /// Their labels.
    pub labels: Vec<String>,
    /// Unlabelled minor positions (2..9 × 10ᵏ on a log axis).
    pub minor: Vec<f64>,
    /// A power of ten shared by every label (`×10⁻⁵`), to be shown with the axis label.
    pub note: Option<String>,
}

impl Ticks {
    /// The label of the tick nearest to `x` (plotters asks for labels at the positions given).
    pub fn label(&self, x: f64) -> String {
        let k = self.at.iter().enumerate().min_by(|a, b| (a.1 - x).abs().total_cmp(&(b.1 - x).abs())).map(|(k, _)| k);
        k.map(|k| self.labels[k].clone()).unwrap_or_default()
    }

    /// Ticks of a linear axis over [lo, hi] at 1, 2 or 5 × 10ᵏ; when every tick is below 0.01
    /// or from 10⁴ on, the labels are divided by a shared power of ten given in `note`.
    pub fn linear(lo: f64, hi: f64) -> Ticks {
        let at = nice_ticks(lo, hi);
        let big = at.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if big > 0.0 && !(1e-2..1e4).contains(&big) {
            let e = big.log10().floor() as i32;
            let s = 10f64.powi(e);
            let labels = at.iter().map(|v| plain(v / s)).collect();
            Ticks { at, labels, minor: vec![], note: Some(format!("×10{}", text::superscript(&e.to_string()))) }
        } else {
            let labels = at.iter().map(|v| plain(*v)).collect();
            Ticks { at, labels, minor: vec![], note: None }
        }
    }

    /// Ticks of a log axis over values [lo, hi] (both > 0), placed at log10 of the value:
    /// decades when at least two fall inside (thinned to at most eight, the rest minor), else
    /// 1, 2 and 5 × 10ᵏ, else linear ticks of the narrow range.
    pub fn log(lo: f64, hi: f64) -> Ticks {
        let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        if lo.is_nan() || lo <= 0.0 || !hi.is_finite() {
            return Ticks::default();
        }
        let (a, b) = (lo.log10(), hi.log10());
        let eps = 1e-9;
        let d0 = (a - eps).ceil() as i32;
        let d1 = (b + eps).floor() as i32;
        let inside = |t: f64| t >= a - eps && t <= b + eps;
        if d1 - d0 + 1 >= 2 {
            let step = ((d1 - d0 + 1) as usize).div_ceil(8).max(1);
            let mut t = Ticks::default();
            for d in d0..=d1 {
                if ((d - d0) as usize).is_multiple_of(step) {
                    t.at.push(d as f64);
                    t.labels.push(format!("10{}", text::superscript(&d.to_string())));
                } else {
                    t.minor.push(d as f64);
                }
            }
            for d in (d0 - 1)..=d1 {
                for m in 2..=9 {
                    let v = (m as f64).log10() + d as f64;
                    if inside(v) {
                        t.minor.push(v);
                    }
                }
            }
            return t;
        }
        let mut t = Ticks::default();
        for d in (d0 - 1)..=d1 {
            for m in [1.0, 2.0, 5.0] {
                let v: f64 = m * 10f64.powi(d);
                if inside(v.log10()) {
                    t.at.push(v.log10());
                    t.labels.push(text::sci(v));
                }
            }
        }
        if t.at.len() >= 2 {
            return t;
        }
        let lin = Ticks::linear(lo, hi);
        Ticks { at: lin.at.iter().map(|v| v.log10()).collect(), labels: lin.labels, minor: vec![], note: lin.note }
    }
}

/// A linear axis over [lo, hi] whose ticks (and light grid lines) are the given ones, so
/// every figure chooses its ticks itself: round values, decades on log axes (drawn in log10 of
/// the value), cell centres.
#[derive(Debug, Clone)]
pub struct TickedAxis {
    lo: f64,
    hi: f64,
    major: Vec<f64>,
    minor: Vec<f64>,
}

impl TickedAxis {
    /// The axis over [lo, hi] with the ticks of `t`.
    pub fn new(lo: f64, hi: f64, t: &Ticks) -> Self {
        TickedAxis { lo, hi, major: t.at.clone(), minor: t.minor.clone() }
    }
}

impl Ranged for TickedAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let span = limit.1 - limit.0;
        if self.hi == self.lo || span == 0 {
            return limit.0 + span / 2;
        }
        let f = (v - self.lo) / (self.hi - self.lo);
        // As plotters' own f64 axis rounds, so cells meet without gaps.
        if span > 0 {
            limit.0 + (span as f64 * f + 1e-3).floor() as i32
        } else {
            limit.0 + (span as f64 * f - 1e-3).ceil() as i32
        }
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.major.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// A chart on two ticked axes.
pub type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<TickedAxis, TickedAxis>>;

/// A chart whose plotting area is the pixel box `left, top, right, bottom` in from the edges
/// of `root`, tick and axis labels in the left and bottom margins (less `edge` pixels kept
/// free at the outer edges).
pub fn chart_in<'a, DB: DrawingBackend>(root: &'a DrawingArea<DB, Shift>, (left, top, right, bottom): (u32, u32, u32, u32), edge: u32, x: TickedAxis, y: TickedAxis) -> Result<Chart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    ChartBuilder::on(root)
        .margin_left(edge)
        .margin_top(top)
        .margin_right(right)
        .margin_bottom(edge)
        .y_label_area_size(left - edge)
        .x_label_area_size(bottom - edge)
        .build_cartesian_2d(x, y)
}

/// A label with a shared power of ten: `area (m^2)` with `×10⁻⁵` reads `area (×10⁻⁵ m²)`;
/// without a unit in parentheses the note is appended in them.
pub fn with_note(label: &str, note: Option<&str>) -> String {
    let l = text::units(label);
    match note {
        None => l,
        Some(n) => match (l.rfind('('), l.ends_with(')')) {
            (Some(k), true) => format!("{}({n} {}", &l[..k], &l[k + 1..]),
            _ => format!("{l} ({n})"),
        },
    }
}

/// A decimal without rounding noise (at most 6 decimals, trailing zeros dropped).
fn plain(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// Four to ten tick values inside [lo, hi]: multiples of the largest step of 1, 2 or 5 × 10ᵏ
/// that gives at least four.
pub fn nice_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = hi - lo;
    if span.is_nan() || span <= 0.0 || !span.is_finite() {
        return vec![lo];
    }
    let at = |step: f64| {
        let first = (lo / step - 1e-9).ceil() as i64;
        let last = (hi / step + 1e-9).floor() as i64;
        (first..=last).map(|k| k as f64 * step).map(|v| if v.abs() < 1e-12 * step { 0.0 } else { v }).collect::<Vec<f64>>()
    };
    let top = 10f64.powf(span.log10().floor());
    for mag in [top, top / 10.0, top / 100.0] {
        for m in [5.0, 2.0, 1.0] {
            let t = at(m * mag);
            if t.len() >= 4 {
                return t;
            }
        }
    }
    at(top / 1000.0)
}

/// Draw text in pixel coordinates of `root`.
pub fn put_text<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, s: &str, at: (i32, i32), px: f64, c: [u8; 3], pos: (HPos, VPos)) -> DrawResult<DB> {
    root.draw_text(s, &text_style(px, c, pos), at)
}

/// Draw text turned a quarter anticlockwise (reading bottom to top), centred on `at`.
pub fn put_text_up<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, s: &str, at: (i32, i32), px: f64, c: [u8; 3]) -> DrawResult<DB> {
    let style = TextStyle { font: (FONT, px).into_font().transform(FontTransform::Rotate270), ..text_style(px, c, (HPos::Center, VPos::Center)) };
    root.draw_text(s, &style, at)
}

/// A marker: a square of half-width `r` pixels around `at`, black-rimmed, filled with `fill`.
pub fn square<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, (x, y): (i32, i32), r: i32, fill: [u8; 3]) -> DrawResult<DB> {
    root.draw(&Rectangle::new([(x - r, y - r), (x + r + 1, y + r + 1)], colour(BLACK).filled()))?;
    root.draw(&Rectangle::new([(x - r + 2, y - r + 2), (x + r - 1, y + r - 1)], colour(fill).filled()))
}

/// A rectangle's outline in pixel coordinates.
pub fn frame<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, (x0, y0, x1, y1): (i32, i32, i32, i32), c: [u8; 3]) -> DrawResult<DB> {
    root.draw(&PathElement::new(vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)], colour(c)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_ticks_share_their_power_of_ten() {
        let t = Ticks::linear(5e-7, 5.9e-5);
        assert_eq!(t.labels, ["1", "2", "3", "4", "5"]);
        assert_eq!(t.note.as_deref(), Some("×10⁻⁵"));
        let t = Ticks::linear(0.9792, 1.4377);
        assert_eq!(t.labels, ["1", "1.1", "1.2", "1.3", "1.4"]);
        assert_eq!(t.note, None);
        assert_eq!(nice_ticks(0.0, 2.0), vec![0.0, 0.5, 1.0, 1.5, 2.0]);
    }

    #[test]
    fn log_ticks_are_decades_or_one_two_five() {
        let t = Ticks::log(1e-9, 1e-3);
        assert_eq!(t.labels.first().map(String::as_str), Some("10⁻⁹"));
        assert_eq!(t.at.len(), 7);
        assert!(t.minor.contains(&(2f64.log10() - 9.0)));
        let t = Ticks::log(2e-8, 8e-8);
        assert_eq!(t.labels, ["2×10⁻⁸", "5×10⁻⁸"]);
        let t = Ticks::log(3e-8, 4e-8);
        assert!(t.at.len() >= 2, "{t:?}");
    }

    #[test]
    fn notes_go_inside_the_unit() {
        assert_eq!(with_note("valves.area2 (m^2)", Some("×10⁻⁵")), "valves.area2 (×10⁻⁵ m²)");
        assert_eq!(with_note("J_vol", Some("×10⁻³")), "J_vol (×10⁻³)");
        assert_eq!(with_note("t (s)", None), "t (s)");
    }
}
