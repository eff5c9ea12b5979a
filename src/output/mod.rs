//! Outputs: results.csv (one row per case), summary.json (the sidecar) and trajectory.csv.
//! Every file is written to a temporary name in its folder, flushed, fsynced and renamed, so
//! it appears complete or not at all.

pub mod atomic;
pub mod bench;
pub mod free;
pub mod heatmap;
pub mod plot;
pub mod results;
pub mod summary;

/// Format a number for CSV: shortest round-trip text, exponent form for very small or large
/// magnitudes; NaN as `NaN`.
pub fn fmt_f64(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else if v == 0.0 {
        "0".into()
    } else if v.abs() < 1e-3 || v.abs() >= 1e7 || !v.is_finite() {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// An optional number: empty when absent.
pub fn fmt_opt(v: Option<f64>) -> String {
    v.map(fmt_f64).unwrap_or_default()
}
