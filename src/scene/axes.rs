//! `[[sweep.axes]]`: grid axes of a sweep and the case space they span (row-major: the first
//! axis varies slowest, the last fastest; a case is named by its flat index).

use serde::{Deserialize, Serialize};

/// `[sweep]`: axes of a grid sweep.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Axes; the first varies slowest (row-major order, the last axis fastest).
    #[serde(default)]
    pub axes: Vec<AxisSpec>,
    /// Refuse sweeps with more cases than this (default: the model's limit).
    pub max_cases: Option<u64>,
}

/// One axis: `values`, or `start`/`stop` with `step` or `count` (and `log` for a log range).
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AxisSpec {
    /// Dotted key of the swept scalar (e.g. `valves.area2`).
    pub key: String,
    /// Explicit values.
    pub values: Option<Vec<f64>>,
    /// First value.
    pub start: Option<f64>,
    /// Last value (inclusive when on the grid).
    pub stop: Option<f64>,
    /// Step of a linear range.
    pub step: Option<f64>,
    /// Number of values of a linear or log range.
    pub count: Option<u64>,
    /// Logarithmic spacing (with count).
    #[serde(default)]
    pub log: bool,
}

/// One expanded axis over a model's key type `K`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Axis<K> {
    /// The key as the user wrote it (the results.csv column name).
    pub name: String,
    /// Parsed key.
    #[serde(skip)]
    pub key: K,
    /// Values, in order.
    pub values: Vec<f64>,
    /// Whether the axis is logarithmic.
    pub log: bool,
}

/// The cases of a sweep: the grid spanned by its axes (one case without axes).
#[derive(Debug, Clone, PartialEq)]
pub struct Space<K> {
    /// Axes; the first varies slowest.
    pub axes: Vec<Axis<K>>,
}

impl<K: Copy> Space<K> {
    /// Number of cases (1 without axes).
    pub fn count(&self) -> usize {
        self.axes.iter().map(|a| a.values.len()).product()
    }

    /// Axis indices of flat case `idx` (row-major: the last axis varies fastest).
    pub fn indices(&self, idx: usize) -> Vec<usize> {
        let mut rem = idx;
        let mut out = vec![0; self.axes.len()];
        for (k, a) in self.axes.iter().enumerate().rev() {
            let len = a.values.len();
            out[k] = rem % len;
            rem /= len;
        }
        out
    }

    /// Flat case of axis indices `ix`.
    pub fn flat(&self, ix: &[usize]) -> usize {
        ix.iter().zip(&self.axes).fold(0, |acc, (i, a)| acc * a.values.len() + i)
    }

    /// Swept values of flat case `idx`, one per axis.
    pub fn values(&self, idx: usize) -> Vec<f64> {
        self.indices(idx).iter().zip(&self.axes).map(|(&i, a)| a.values[i]).collect()
    }

    /// (key, value) of every axis at flat case `idx`.
    pub fn assignments(&self, idx: usize) -> Vec<(K, f64)> {
        self.indices(idx).iter().zip(&self.axes).map(|(&i, a)| (a.key, a.values[i])).collect()
    }

    /// Stride of axis `k` in flat indices (product of the lengths of the later axes).
    pub fn stride(&self, k: usize) -> usize {
        self.axes[k + 1..].iter().map(|a| a.values.len()).product()
    }

    /// Names of the axes, in order.
    pub fn names(&self) -> Vec<&str> {
        self.axes.iter().map(|a| a.name.as_str()).collect()
    }
}

/// Largest axis an `start`/`stop` range may expand to.
const MAX_AXIS: u64 = 100_000_000;

/// Expand the axes of `spec` over a model's keys: `parse_key` turns a dotted name into a key,
/// `overlaps` says whether two keys set the same quantity, and `check(key, value)` validates
/// one value (None: fine; Some((subkey, message)): refused). At most `limit` cases (or
/// `spec.max_cases` when lower); on failure (key path, message).
pub fn expand<K: Copy>(
    spec: Option<&SweepSpec>,
    limit: u64,
    parse_key: &dyn Fn(&str) -> Result<K, String>,
    overlaps: &dyn Fn(&K, &K) -> bool,
    check: &dyn Fn(K, f64) -> Result<(), (Option<String>, String)>,
) -> Result<Space<K>, (String, String)> {
    let mut axes: Vec<Axis<K>> = vec![];
    let Some(sw) = spec else { return Ok(Space { axes }) };
    // Size first (without expanding any axis), so that a huge sweep is refused at once.
    let mut cases: u64 = 1;
    for (ai, a) in sw.axes.iter().enumerate() {
        let p = format!("sweep.axes[{}]", ai + 1);
        let len = axis_len(a).map_err(|(k, m)| (format!("{p}.{k}"), m))?;
        cases = cases.checked_mul(len).ok_or_else(|| ("sweep.axes".to_string(), "the number of cases overflows 64 bits".to_string()))?;
    }
    let cap = sw.max_cases.unwrap_or(limit).min(limit);
    if cases > cap {
        return Err((
            "sweep.axes".into(),
            format!(
                "the sweep has {cases} cases, more than the {cap} {}; use fewer values or split it",
                if sw.max_cases.is_some_and(|m| m < limit) { "allowed by sweep.max_cases" } else { "a sweep may index" }
            ),
        ));
    }
    for (ai, a) in sw.axes.iter().enumerate() {
        let p = format!("sweep.axes[{}]", ai + 1);
        let key = parse_key(&a.key).map_err(|m| (format!("{p}.key"), m))?;
        if let Some(x) = axes.iter().find(|x| overlaps(&x.key, &key)) {
            return Err((format!("{p}.key"), format!("`{}` sets the same quantity as the axis `{}`", a.key, x.name)));
        }
        let values = axis_values(a).map_err(|(k, m)| (format!("{p}.{k}"), m))?;
        for (vi, v) in values.iter().enumerate() {
            check(key, *v).map_err(|(sub, m)| {
                let at = format!("{p} value {} ({v})", vi + 1);
                (match sub {
                    Some(k) => format!("{at} -> {k}"),
                    None => at,
                }, m)
            })?;
        }
        axes.push(Axis { name: a.key.clone(), key, values, log: a.log });
    }
    Ok(Space { axes })
}

/// Round a grid value to 12 significant digits, so that 5e-7 * 60 reads 3e-5 rather than
/// 2.9999999999999997e-5 (the grid is meant in decimal; 12 digits keep every step distinct).
fn snap(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    format!("{v:.11e}").parse().unwrap_or(v)
}

/// Number of values of an axis, without expanding it; on failure (field, message).
pub fn axis_len(a: &AxisSpec) -> Result<u64, (String, String)> {
    if let Some(v) = &a.values {
        if v.is_empty() {
            return Err(("values".into(), "the axis is empty; expected at least one value".into()));
        }
        return Ok(v.len() as u64);
    }
    match (a.start, a.stop, a.step, a.count) {
        (Some(s), Some(e), Some(step), None) if step > 0.0 && step.is_finite() && e >= s && s.is_finite() && e.is_finite() => {
            let n = ((e - s) / step * (1.0 + 1e-12) + 1e-9).floor();
            if n >= 1e15 {
                return Err(("step".into(), format!("the axis would have about {n:e} values")));
            }
            Ok(n as u64 + 1)
        }
        (_, _, None, Some(c)) if c >= 1 => Ok(c),
        // Anything else is reported with its precise message by axis_values.
        _ => axis_values(a).map(|v| v.len() as u64),
    }
}

/// Expand an axis into its values; on failure (field, message).
///
/// ```
/// use softsweep::scene::{axis_values, AxisSpec};
/// let a = AxisSpec { key: "valves.area2".into(), values: None, start: Some(5e-7), stop: Some(5.9e-5),
///                    step: Some(5e-7), count: None, log: false };
/// let v = axis_values(&a).unwrap();
/// assert_eq!(v.len(), 118);           // the paper's grid
/// assert_eq!(v[59], 3e-5);            // decimal grid values, not 2.9999999999999997e-5
/// ```
pub fn axis_values(a: &AxisSpec) -> Result<Vec<f64>, (String, String)> {
    let err = |k: &str, m: String| Err((k.to_string(), m));
    if let Some(v) = &a.values {
        if a.start.is_some() || a.stop.is_some() || a.step.is_some() || a.count.is_some() {
            return err("values", "give either `values` or `start`/`stop` with `step` or `count`".into());
        }
        if v.is_empty() {
            return err("values", "the axis is empty; expected at least one value".into());
        }
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return err("values", format!("expected finite numbers, got {x}"));
        }
        return Ok(v.clone());
    }
    let (start, stop) = match (a.start, a.stop) {
        (Some(s), Some(e)) => (s, e),
        _ => return err("start", "expected `values`, or `start` and `stop` with `step` or `count`".into()),
    };
    if !start.is_finite() || !stop.is_finite() {
        return err("start", "expected finite `start` and `stop`".into());
    }
    if stop < start {
        return err("stop", format!("expected stop ({stop}) >= start ({start})"));
    }
    match (a.step, a.count) {
        (Some(_), Some(_)) => err("step", "give either `step` or `count`, not both".into()),
        (None, None) => err("step", "expected `step` or `count`".into()),
        (Some(step), None) => {
            if a.log {
                return err("log", "a log range takes `count`, not `step`".into());
            }
            if !(step > 0.0 && step.is_finite()) {
                return err("step", format!("expected a positive step, got {step}"));
            }
            let n = ((stop - start) / step * (1.0 + 1e-12) + 1e-9).floor() as u64 + 1;
            if n > MAX_AXIS {
                return err("step", format!("the axis would have {n} values (more than {MAX_AXIS})"));
            }
            Ok((0..n).map(|i| snap(start + i as f64 * step)).collect())
        }
        (None, Some(count)) => {
            if count == 0 {
                return err("count", "the axis is empty; expected count >= 1".into());
            }
            if count > MAX_AXIS {
                return err("count", format!("expected at most {MAX_AXIS} values, got {count}"));
            }
            if count == 1 {
                if start != stop {
                    return err("count", "count = 1 needs start == stop".into());
                }
                return Ok(vec![start]);
            }
            let m = (count - 1) as f64;
            if a.log {
                if !(start > 0.0) {
                    return err("start", format!("a log range needs start > 0, got {start}"));
                }
                let (l0, l1) = (start.ln(), stop.ln());
                Ok((0..count).map(|i| if i == count - 1 { stop } else { (l0 + (l1 - l0) * i as f64 / m).exp() }).collect())
            } else {
                Ok((0..count).map(|i| if i == count - 1 { stop } else { snap(start + (stop - start) * i as f64 / m) }).collect())
            }
        }
    }
}
