//! `[sweep]`: the case space of a sweep, a grid of `[[sweep.axes]]` (row-major: the first axis
//! varies slowest, the last fastest; a case is named by its flat index) or a design of
//! experiments over `[[sweep.factors]]` (a case is a design point, in standard order).

use super::design::DesignKind;
use serde::{Deserialize, Serialize};

/// `[sweep]`: a grid's axes, or a design's kind, options and factors.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Axes; the first varies slowest (row-major order, the last axis fastest).
    #[serde(default)]
    pub axes: Vec<AxisSpec>,
    /// Refuse sweeps with more cases than this (default: the model's limit).
    pub max_cases: Option<u64>,
    /// `grid` (default), `full-factorial`, `box-behnken`, `central-composite`,
    /// `latin-hypercube` or `sobol` (Saltelli's sample).
    pub design: Option<DesignKind>,
    /// The design's factors.
    #[serde(default)]
    pub factors: Vec<FactorSpec>,
    /// Centre points of a Box-Behnken or central composite design (default 1; a
    /// deterministic model evaluates the centre once whatever this says).
    pub center_points: Option<u32>,
    /// Axial distance of a central composite design: "face", "rotatable", "spherical" or a
    /// number (default "face").
    pub alpha: Option<AlphaSpec>,
    /// Levels per factor of a full factorial (default 3; a factor's `levels` overrides).
    pub levels: Option<u32>,
    /// Points of a Latin hypercube (default 10 per factor); base size N of a Sobol design
    /// (default 64; rounded up to a power of two).
    pub samples: Option<u64>,
    /// Seed of a Latin hypercube or of the random run order (default 1).
    pub seed: Option<u64>,
    /// Latin hypercube criterion: "maximin" (best of 64 draws by the smallest distance) or
    /// "none" (default "maximin").
    pub criterion: Option<String>,
    /// Sobol design: also the BA_j rows for second-order indices (default false).
    pub second_order: Option<bool>,
    /// Run order column: "standard" (default) or "random" (a seeded permutation, `run_order`).
    pub order: Option<String>,
}

impl SweepSpec {
    /// The keys this section sweeps: its axes' or its design factors' (a model checks its
    /// scene against these, whatever the sweep's kind).
    pub fn swept_keys(&self) -> impl Iterator<Item = &str> {
        self.axes.iter().map(|a| a.key.as_str()).chain(self.factors.iter().map(|f| f.key.as_str()))
    }
}

/// A central composite design's axial distance.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(untagged)]
pub enum AlphaSpec {
    /// "face", "rotatable" or "spherical".
    Named(String),
    /// The distance in coded units.
    Value(f64),
}

/// One factor of a design.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FactorSpec {
    /// Dotted key of the scalar (as for axes).
    pub key: String,
    /// Value at coded -1.
    pub low: f64,
    /// Value at coded +1.
    pub high: f64,
    /// Code log(X) instead of X (low and high > 0).
    #[serde(default)]
    pub log: bool,
    /// Levels of this factor in a full factorial.
    pub levels: Option<u32>,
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

/// One factor of a design: its key, its range and its coding.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Factor<K> {
    /// The key as the user wrote it.
    pub name: String,
    /// Parsed key.
    #[serde(skip)]
    pub key: K,
    /// Value at coded -1.
    pub low: f64,
    /// Value at coded +1.
    pub high: f64,
    /// Coded in log(X).
    pub log: bool,
}

/// The actual value at coded `x` of a factor from `low` (x = -1) to `high` (x = +1), linear in
/// X or, with `log`, in ln X (the coding of designs and of response surfaces).
pub fn decode_coded(low: f64, high: f64, log: bool, x: f64) -> f64 {
    let t = (x + 1.0) / 2.0;
    if log {
        (low.ln() + t * (high.ln() - low.ln())).exp()
    } else {
        low + t * (high - low)
    }
}

/// The coded value of `v` (inverse of [`decode_coded`]).
pub fn encode_coded(low: f64, high: f64, log: bool, v: f64) -> f64 {
    if log {
        2.0 * (v.ln() - low.ln()) / (high.ln() - low.ln()) - 1.0
    } else {
        2.0 * (v - low) / (high - low) - 1.0
    }
}

impl<K> Factor<K> {
    /// The value at coded `x` (x = -1 at low, +1 at high; geometric with `log`), exact at the
    /// ends and rounded to 12 significant digits between, as grid values are: the centre of a
    /// log-coded factor from 2e-8 to 8e-8 reads 4e-8, not 4.000000000000008e-8.
    pub fn decode(&self, x: f64) -> f64 {
        if x == -1.0 {
            return self.low;
        }
        if x == 1.0 {
            return self.high;
        }
        snap(decode_coded(self.low, self.high, self.log, x))
    }
    /// The coded value of `v`.
    pub fn encode(&self, v: f64) -> f64 {
        encode_coded(self.low, self.high, self.log, v)
    }
}

/// The points of a design of experiments.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Design<K> {
    /// Kind.
    pub kind: DesignKind,
    /// Factors.
    pub factors: Vec<Factor<K>>,
    /// Distinct points in standard order, coded.
    pub points: Vec<Vec<f64>>,
    /// Design rows each point stands for (centre replicates of a deterministic model are one
    /// evaluation).
    pub replicates: Vec<u32>,
    /// Design rows (the design as a table would list them, replicates included).
    pub rows: usize,
    /// With `order = "random"`: each point's run number (1-based) in a seeded random order.
    pub run_order: Option<Vec<usize>>,
    /// The design's parameters as summary.json reports them.
    pub info: serde_json::Value,
}

/// The cases of a sweep: the grid spanned by its axes (one case without axes), or the points
/// of a design.
#[derive(Debug, Clone, PartialEq)]
pub struct Space<K> {
    /// Axes; the first varies slowest (empty for a design).
    pub axes: Vec<Axis<K>>,
    /// The design, when the sweep is one.
    pub design: Option<Design<K>>,
}

impl<K: Copy> Space<K> {
    /// A grid.
    pub fn grid(axes: Vec<Axis<K>>) -> Space<K> {
        Space { axes, design: None }
    }

    /// Number of cases (1 without axes).
    pub fn count(&self) -> usize {
        match &self.design {
            Some(d) => d.points.len(),
            None => self.axes.iter().map(|a| a.values.len()).product(),
        }
    }

    /// The swept keys: the axes' or the factors' (name, key).
    pub fn swept(&self) -> Vec<(&str, K)> {
        match &self.design {
            Some(d) => d.factors.iter().map(|f| (f.name.as_str(), f.key)).collect(),
            None => self.axes.iter().map(|a| (a.name.as_str(), a.key)).collect(),
        }
    }

    /// The swept values of case `idx`: the axes' values or the factors' decoded values.
    pub fn swept_values(&self, idx: usize) -> Vec<f64> {
        match &self.design {
            Some(d) => d.factors.iter().zip(&d.points[idx]).map(|(f, &x)| f.decode(x)).collect(),
            None => self.values(idx),
        }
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

    /// (key, value) of every swept key at case `idx`.
    pub fn assignments(&self, idx: usize) -> Vec<(K, f64)> {
        if self.design.is_some() {
            return self.swept().into_iter().map(|(_, k)| k).zip(self.swept_values(idx)).collect();
        }
        self.indices(idx).iter().zip(&self.axes).map(|(&i, a)| (a.key, a.values[i])).collect()
    }

    /// Stride of axis `k` in flat indices (product of the lengths of the later axes).
    pub fn stride(&self, k: usize) -> usize {
        self.axes[k + 1..].iter().map(|a| a.values.len()).product()
    }

    /// Names of the grid axes, in order.
    pub fn names(&self) -> Vec<&str> {
        self.axes.iter().map(|a| a.name.as_str()).collect()
    }

    /// Drop every axis or factor whose key `pins` pins (an override of a swept quantity).
    pub fn pin(&mut self, pins: &dyn Fn(&K) -> bool) -> Result<(), String> {
        self.axes.retain(|a| !pins(&a.key));
        if let Some(d) = &self.design {
            if let Some(f) = d.factors.iter().find(|f| pins(&f.key)) {
                return Err(format!("`{}` is a factor of the {} design; a design's factors cannot be pinned (remove the factor from the scene)", f.name, d.kind.as_str()));
            }
        }
        Ok(())
    }
}

/// Largest axis an `start`/`stop` range may expand to.
const MAX_AXIS: u64 = 100_000_000;

/// Expand the axes of `spec` over a model's keys: `parse_key` turns a dotted name into a key,
/// `overlaps` says whether two keys set the same quantity. At most `limit` cases (or
/// `spec.max_cases` when lower); on failure (key path, message). The values are checked
/// against the model by [`check_grid`].
pub fn expand<K: Copy>(
    spec: Option<&SweepSpec>,
    limit: u64,
    parse_key: &dyn Fn(&str) -> Result<K, String>,
    overlaps: &dyn Fn(&K, &K) -> bool,
) -> Result<Space<K>, (String, String)> {
    let mut axes: Vec<Axis<K>> = vec![];
    let Some(sw) = spec else { return Ok(Space::grid(axes)) };
    if sw.design.is_some_and(|d| d != DesignKind::Grid) || !sw.factors.is_empty() {
        return super::design::expand_design(sw, limit, parse_key, overlaps);
    }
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
        axes.push(Axis { name: a.key.clone(), key, values, log: a.log });
    }
    Ok(Space::grid(axes))
}

/// Why a value or a combination is refused: the subkey (when the model names one) and what was
/// expected.
pub type Refusal = (Option<String>, String);
/// Checks an axis's values one at a time: the index and refusal of each value refused.
pub type ValueCheck<'a, K> = &'a dyn Fn(K, &[f64]) -> Vec<(usize, Option<String>, String)>;
/// Checks one combination of swept values.
pub type CaseCheck<'a, K> = &'a dyn Fn(&[(K, f64)]) -> Result<(), Refusal>;

/// Validations spent in all looking for valid combinations of a sweep's values.
const WITNESS_BUDGET: usize = 1 << 20;
/// Combinations tried for one value (and for a valid case of the whole sweep).
const WITNESS_PER_VALUE: usize = 1 << 16;

/// Check a grid's values against the model, combinations as a whole: `values(key, values)`
/// checks an axis's values one at a time against the base scene (the indices refused, with
/// subkey and message) and `case(assignments)` checks one combination. A value refused
/// against the base is accepted when some combination of the other axes' values makes a valid
/// case with it (the combinations that are invalid together get the `invalid` status when
/// evaluated); a value that no combination makes valid is refused, and so is a sweep in which
/// no case is valid. The search is bounded ([`WITNESS_PER_VALUE`] combinations a value,
/// [`WITNESS_BUDGET`] in all): past it a value is accepted and its cases speak for
/// themselves. On failure (key path, message).
pub fn check_grid<K: Copy>(
    space: &Space<K>,
    values: ValueCheck<K>,
    case: CaseCheck<K>,
) -> Result<(), (String, String)> {
    if space.design.is_some() {
        return Ok(());
    }
    let mut budget = WITNESS_BUDGET;
    for (ai, a) in space.axes.iter().enumerate() {
        for (vi, sub, m) in values(a.key, &a.values) {
            if let Witness::None((sub2, m2)) = witness(space, ai, vi, case, &mut budget) {
                let at = format!("sweep.axes[{}] value {} ({})", ai + 1, vi + 1, a.values[vi]);
                // The value's own message, unless the other axes' values change why it fails.
                let (sub, m) = if space.axes.len() > 1 && m2 != m { (sub2, format!("{m2} (and so with every combination of the other axes' values)")) } else { (sub, m) };
                return Err((sub.map(|k| format!("{at} -> {k}")).unwrap_or(at), m));
            }
        }
    }
    let n = space.count();
    let tries = n.min(WITNESS_PER_VALUE);
    let mut first = None;
    for i in 0..tries {
        match case(&space.assignments(i)) {
            Ok(()) => return Ok(()),
            Err(e) if first.is_none() => first = Some(e),
            Err(_) => {}
        }
    }
    match first {
        Some((sub, m)) if tries == n => {
            let at: Vec<String> = space.axes.iter().map(|a| format!("{} = {}", a.name, a.values[0])).collect();
            Err((
                sub.unwrap_or_else(|| "sweep.axes".into()),
                format!("no case of the sweep is valid; the first ({}): {m}", at.join(", ")),
            ))
        }
        _ => Ok(()),
    }
}

/// What the search for a valid combination found.
enum Witness {
    /// A valid case.
    Found,
    /// No combination is valid; the first one's error.
    None(Refusal),
    /// The search was cut short.
    Unknown,
}

/// Whether value `vi` of axis `ai` makes a valid case with some values of the other axes.
fn witness<K: Copy>(space: &Space<K>, ai: usize, vi: usize, case: CaseCheck<K>, budget: &mut usize) -> Witness {
    let lens: Vec<usize> = space.axes.iter().map(|a| a.values.len()).collect();
    let mut ix = vec![0usize; lens.len()];
    ix[ai] = vi;
    let mut tried = 0usize;
    let mut first = None;
    loop {
        if tried >= WITNESS_PER_VALUE || *budget == 0 {
            return Witness::Unknown;
        }
        tried += 1;
        *budget -= 1;
        let asg: Vec<(K, f64)> = space.axes.iter().zip(&ix).map(|(a, &i)| (a.key, a.values[i])).collect();
        match case(&asg) {
            Ok(()) => return Witness::Found,
            Err(e) => {
                if first.is_none() {
                    first = Some(e);
                }
            }
        }
        // The next combination of the other axes (the last varies fastest).
        let mut k = lens.len();
        loop {
            if k == 0 {
                return Witness::None(first.unwrap_or_default());
            }
            k -= 1;
            if k == ai {
                continue;
            }
            ix[k] += 1;
            if ix[k] < lens[k] {
                break;
            }
            ix[k] = 0;
        }
    }
}

/// Round a grid value to 12 significant digits, so that 5e-7 * 60 reads 3e-5 rather than
/// 2.9999999999999997e-5 (the grid is meant in decimal; 12 digits keep every step distinct).
fn snap(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    format!("{v:.11e}").parse().unwrap_or(v)
}

/// The values of a range, refused (naming `field`) when two of them are equal: a step below
/// the resolution of the values (12 significant digits) would give cases that differ only in
/// their index.
fn distinct(v: Vec<f64>, field: &str) -> Result<Vec<f64>, (String, String)> {
    match v.windows(2).position(|w| !(w[1] > w[0])) {
        None => Ok(v),
        Some(i) => {
            let res = v[i].abs().max(v[v.len() - 1].abs()) * 1e-11;
            Err((
                field.to_string(),
                format!(
                    "values {} and {} of the range are both {}: the values keep 12 significant digits, so steps below about {res:.1e} at this magnitude collapse; use a larger step or fewer values",
                    i + 1,
                    i + 2,
                    v[i]
                ),
            ))
        }
    }
}

/// `f(0..n)` in order, on every core for long axes.
fn par_map(n: u64, f: &(dyn Fn(u64) -> f64 + Sync)) -> Vec<f64> {
    use rayon::prelude::*;
    if n < 1 << 16 {
        return (0..n).map(f).collect();
    }
    (0..n).into_par_iter().map(f).collect()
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
            return err("values", format!("expected finite numbers, got {x:?}"));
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
                return err("step", format!("expected a positive step, got {step:?}"));
            }
            let n = ((stop - start) / step * (1.0 + 1e-12) + 1e-9).floor() as u64 + 1;
            if n > MAX_AXIS {
                return err("step", format!("the axis would have {n} values (more than {MAX_AXIS})"));
            }
            distinct(par_map(n, &|i| snap(start + i as f64 * step)), "step")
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
                    return err("start", format!("a log range needs start > 0, got {start:?}"));
                }
                let (l0, l1) = (start.ln(), stop.ln());
                distinct((0..count).map(|i| if i == count - 1 { stop } else { (l0 + (l1 - l0) * i as f64 / m).exp() }).collect(), "count")
            } else {
                distinct(par_map(count, &|i| if i == count - 1 { stop } else { snap(start + (stop - start) * i as f64 / m) }), "count")
            }
        }
    }
}
