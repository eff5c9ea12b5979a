//! A design without a model (`softsweep design`): the runs of a `[sweep]` design section over
//! any named factors, written as a CSV for experiments or simulations run elsewhere (an FEM
//! per run, as seeds 001 and 002 do). Their results, added as columns, go to `softsweep rsm
//! FILE.csv --factors ...`.

use crate::error::{Error, SceneError};
use crate::output::atomic::{write_atomic, write_json_atomic};
use crate::output::fmt_f64;
use crate::scene::{expand, Design, SweepSpec};
use crate::studies::rsm::data::SIDECAR_FORMAT;
use std::path::{Path, PathBuf};

/// A design file, or a whole scene (with `model`) whose other sections are the model's.
#[derive(serde::Deserialize)]
struct PlanFile {
    #[allow(dead_code)]
    name: Option<String>,
    #[allow(dead_code)]
    description: Option<String>,
    model: Option<String>,
    sweep: SweepSpec,
    #[serde(flatten)]
    rest: toml::Table,
}

/// The design of a file holding a `[sweep]` section with a design and its factors (any keys).
pub fn load(path: &Path) -> Result<Design<usize>, Error> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io { file: file.clone(), source })?;
    let pf: PlanFile = crate::scene::parse_toml(&text, &file)?;
    let inv = |key: String, message: String| Error::Scene(SceneError::Invalid { file: file.clone(), key, message });
    if pf.model.is_none() {
        if let Some(k) = pf.rest.keys().next() {
            return Err(inv(k.clone(), "unknown field in a design file: expected `name`, `description` and `[sweep]` (or a whole scene with `model`)".into()));
        }
    }
    if pf.sweep.factors.is_empty() {
        return Err(inv("sweep.factors".into(), "a design file needs [sweep] design = \"...\" and [[sweep.factors]] (key, low, high)".into()));
    }
    let names: Vec<String> = pf.sweep.factors.iter().map(|f| f.key.clone()).collect();
    let space = expand(
        Some(&pf.sweep),
        1 << 24,
        &|k| names.iter().position(|n| n == k).ok_or_else(|| format!("unknown factor `{k}`")),
        &|a, b| a == b,
    )
    .map_err(|(k, m)| inv(k, m))?;
    space.design.ok_or_else(|| inv("sweep.design".into(), "expected a design (full-factorial, box-behnken, central-composite, latin-hypercube or sobol)".into()))
}

/// The sidecar of a design CSV: `<stem>.json` beside it (`design.json` for `design.csv`).
pub fn sidecar_path(csv: &Path) -> PathBuf {
    let p = csv.with_extension("json");
    if p == csv {
        csv.with_extension("design.json")
    } else {
        p
    }
}

/// Write the design: `case` (standard order), `run_order` (with `order = "random"`),
/// `replicates`, the coded `x_<factor>` and the actual `<factor>` columns (quoted by the CSV
/// writer where a key needs it); and beside it the sidecar [`sidecar_path`] (format
/// `softsweep-design`: the kind and each factor's low, high and coding), from which
/// `softsweep rsm FILE.csv` takes the coding (a log-coded factor stays coded in ln X).
/// Returns the sidecar's path.
pub fn write(path: &Path, d: &Design<usize>) -> Result<PathBuf, Error> {
    write_atomic(path, |w| {
        let mut cw = csv::WriterBuilder::new().from_writer(w);
        let mut h = vec!["case".to_string()];
        if d.run_order.is_some() {
            h.push("run_order".into());
        }
        h.push("replicates".into());
        h.extend(d.factors.iter().map(|f| format!("x_{}", f.name)));
        h.extend(d.factors.iter().map(|f| f.name.clone()));
        cw.write_record(&h)?;
        for (i, p) in d.points.iter().enumerate() {
            let mut r = vec![i.to_string()];
            if let Some(o) = &d.run_order {
                r.push(o[i].to_string());
            }
            r.push(d.replicates[i].to_string());
            r.extend(p.iter().map(|&x| fmt_f64(x)));
            r.extend(d.factors.iter().zip(p).map(|(f, &x)| fmt_f64(f.decode(x))));
            cw.write_record(&r)?;
        }
        cw.flush()
    })?;
    let side = sidecar_path(path);
    let factors: Vec<serde_json::Value> = d.factors.iter().map(|f| serde_json::json!({ "key": f.name, "low": f.low, "high": f.high, "log": f.log, "coded_column": format!("x_{}", f.name) })).collect();
    let mut design = d.info.clone();
    design["factors"] = serde_json::json!(factors);
    let v = serde_json::json!({
        "format": SIDECAR_FORMAT,
        "csv": path.file_name().map(|n| n.to_string_lossy().into_owned()),
        "note": "written by `softsweep design`: the coding of each factor (x = -1 at low, +1 at high, in ln X where log is true), which `softsweep rsm` reads for a CSV in this folder",
        "design": design,
    });
    write_json_atomic(&side, &v)?;
    Ok(side)
}
