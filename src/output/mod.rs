//! Writers that see columns, not models: typed table cells and their CSV and JSON forms
//! ([`table`]), heatmap matrices ([`heatmap`]), figures as PNG and SVG ([`figure`]), results.parquet ([`parquet`]), report.html ([`report`]), and atomic publication
//! ([`atomic`]): every file is written to a temporary name in its folder, flushed, fsynced and
//! renamed, so it appears complete or not at all.

pub mod atomic;
pub mod figure;
pub mod heatmap;
pub mod parquet;
pub mod report;
pub mod table;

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

/// A name as a safe part of a file name: ASCII letters, digits, `_` and `-` kept, anything
/// else (`.` of dotted keys, `/`, spaces) as `_`.
pub fn file_safe(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' || c == '-' { c } else { '_' }).collect()
}

/// An optional number: empty when absent.
pub fn fmt_opt(v: Option<f64>) -> String {
    v.map(fmt_f64).unwrap_or_default()
}

/// A number as JSON: null when not finite (JSON has no NaN or infinity).
pub fn json_num(v: f64) -> serde_json::Value {
    if v.is_finite() {
        serde_json::json!(v)
    } else {
        serde_json::Value::Null
    }
}
