//! Hostile values and a property shared by the continuum models' tests: any of them in any
//! numeric field of a shipped scene gives a parse error or a scene whose cases end with a
//! status, with finite values wherever the status carries values.

use softsweep::model::{CaseOutcome, Model, Precision};
use softsweep::sweep::Sweep;

/// Values that have broken parsers and solvers elsewhere.
pub const HOSTILE: &[&str] = &["nan", "inf", "-inf", "1e308", "-1e308", "0", "-0.0", "-1", "1e-320", "\"x\"", "[1, 2]", "true", "1e9", "1e-9"];

/// Put `v` in place of the value of `field` (`key = value`) in `text`, parse it as a scene of
/// `M`, and evaluate its first and last case: Err(message) only for a property violation.
pub fn check_field<M: Model>(text: &str, field: &str, v: &str, metric: &str) -> Result<(), String> {
    let (k, _) = field.split_once(" = ").expect("key = value");
    let text = text.replacen(field, &format!("{k} = {v}"), 1);
    let Ok(mut sw) = Sweep::<M>::parse(&text, "fz.toml", "fz") else { return Ok(()) };
    if sw.prepare(&Default::default(), &[]).is_err() {
        return Ok(());
    }
    let n = sw.space.count();
    for idx in [0, n.saturating_sub(1)] {
        let o = sw.model.eval_at(&sw.space, idx, Precision::F64);
        let st = o.status();
        if st >= M::STATUSES.len() {
            return Err(format!("{field} -> {v}: status index {st}"));
        }
        let x = sw.model.metric(&o, metric);
        if sw.model.status_has_values(st) && !x.is_finite() {
            return Err(format!("{field} -> {v}: case {idx} is {} with {metric} = {x}", M::STATUSES[st]));
        }
    }
    Ok(())
}
