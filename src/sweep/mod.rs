//! The sweep engine, generic over a [`Model`]: a scene's cases ([`Sweep`]: the model, its
//! envelope and the case space), evaluated in chunks that are published atomically
//! ([`engine`]: resume, shards, failure policy), sinks fed from each chunk's outcomes
//! ([`sink`]: status counts, model totals, the best cases, heatmap views), and the outputs of
//! a finished run or of the merge of a sharded one ([`finalize`]).

pub mod chunk;
pub mod engine;
pub mod finalize;
pub mod progress;
pub mod shard;
pub mod sink;

pub use engine::{merge, run, run_path, Job, RunOptions, RunReport};

use crate::error::{Error, SceneError};
use crate::model::{Model, ModelOptions, Precision};
use crate::output::table::{row_json, Cell, Column, Kind};
use crate::scene::{check_grid, check_slices, expand, Envelope, FailurePolicy, Space};
use std::path::{Path, PathBuf};

/// A scene of model `M`: the model (its base values and options), the envelope and the
/// expanded case space, with the command line's changes recorded.
#[derive(Debug, Clone)]
pub struct Sweep<M: Model> {
    /// The model.
    pub model: M,
    /// The envelope.
    pub env: Envelope,
    /// The cases.
    pub space: Space<M::Key>,
    /// The model options applied (`--accuracy`, `--method`, `--error-estimate`).
    pub options: ModelOptions,
    /// The `--set` overrides applied.
    pub sets: Vec<String>,
    /// The scene's stem (default name), for rebuilding it from a part.
    pub stem: String,
}

impl<M: Model> Sweep<M> {
    /// Parse and validate scene text of model `M`.
    pub fn parse(text: &str, file: &str, stem: &str) -> Result<Sweep<M>, SceneError> {
        let (model, env) = M::parse(text, file, stem)?;
        let inv = |key: String, message: String| SceneError::Invalid { file: file.into(), key, message };
        let space = expand(
            env.sweep.as_ref(),
            M::MAX_CASES,
            &|name| {
                let k = model.parse_key(name)?;
                model.sweepable(k)?;
                Ok(k)
            },
            &M::overlaps,
        )
        .map_err(|(k, m)| inv(k, m))?;
        check_grid(&space, &|k, v| model.check_axis_values(k, v), &|a| model.check_case(a)).map_err(|(k, m)| inv(k, m))?;
        for (k, m) in env.output.heatmaps.iter().enumerate() {
            model.check_metric(m).map_err(|e| inv(format!("output.heatmaps[{}]", k + 1), e))?;
        }
        check_slices(&env.output.slices, &space.names()).map_err(|(k, m)| inv(k, m))?;
        // A design's runs are few and are what `rsm` and `sobol` read: always written.
        let mut env = env;
        if space.design.is_some() {
            env.output.results = true;
        }
        Ok(Sweep { model, env, space, options: ModelOptions::default(), sets: vec![], stem: stem.to_string() })
    }

    /// Read a scene of model `M` (None: the embedded default scene); a scene of another
    /// model is refused with a clear error naming `what` needs this model.
    pub fn load(path: Option<&Path>, what: &str) -> Result<Sweep<M>, Error> {
        let (text, file, stem) = crate::models::scene_text(path)?;
        let name = crate::scene::model_name(&text);
        if name != M::NAME {
            return Err(Error::Unsupported(format!("{file}: a {name} scene (model = \"{name}\"); {what} needs a {} scene", M::NAME)));
        }
        Ok(Sweep::parse(&text, &file, &stem)?)
    }

    /// Apply the command line, in order: the model options (`--accuracy`, `--method`,
    /// `--error-estimate`), then the `--set` overrides.
    pub fn prepare(&mut self, options: &ModelOptions, sets: &[String]) -> Result<(), Error> {
        self.model.apply_options(options)?;
        self.apply_overrides(sets)?;
        self.options = options.clone();
        self.sets = sets.to_vec();
        Ok(())
    }

    /// Apply `key=value` overrides to the base values (`--set`); an override of a swept
    /// quantity pins it (its axis is dropped). The base is validated after all of them.
    pub fn apply_overrides(&mut self, sets: &[String]) -> Result<(), Error> {
        for s in sets {
            let err = |m: String| Error::Override { arg: format!("--set {s}"), message: m };
            let (k, v) = s.split_once('=').ok_or_else(|| err("expected key=value".into()))?;
            let key = self.model.parse_key(k.trim()).map_err(err)?;
            let given = v.trim();
            let v: f64 = given.parse().map_err(|_| err(format!("expected a number after `=`, got `{given}`")))?;
            if !v.is_finite() {
                return Err(err(format!("expected a finite number after `=`, got `{given}`")));
            }
            self.model.check_set_value(key, v).map_err(err)?;
            let mut b = self.model.base().clone();
            self.model.set(&mut b, key, v);
            *self.model.base_mut() = b;
            self.space.pin(&|k| M::overlaps(k, &key)).map_err(err)?;
        }
        self.model.validate_base().map_err(|e| Error::Override {
            arg: sets.iter().map(|s| format!("--set {s}")).collect::<Vec<_>>().join(" "),
            message: e.to_string(),
        })
    }

    /// Number of cases.
    pub fn count(&self) -> usize {
        self.space.count()
    }

    /// The values of case `idx`.
    pub fn params(&self, idx: usize) -> M::Params {
        self.model.params_at(&self.space, idx)
    }

    /// Evaluate the listed cases in `precision` on the CPU or on `gpu`.
    pub fn evaluate_with(&self, idx: &[usize], precision: Precision, gpu: Option<&crate::gpu::GpuContext>) -> Result<Vec<M::Outcome>, Error> {
        self.model.evaluate(&self.space, crate::model::Cases::List(idx), &crate::model::Eval { precision, gpu, progress: &|_| {} })
    }

    /// Evaluate the listed cases on `backend` (a case whose values fail validation gets its
    /// invalid status).
    pub fn evaluate(&self, idx: &[usize], backend: &crate::backend::Backend) -> Result<Vec<M::Outcome>, Error> {
        self.model.evaluate(&self.space, crate::model::Cases::List(idx), &backend.eval(&|_| {}))
    }

    /// The results header: `case`, then `i_<axis>` per axis of a grid, or for a design
    /// `x_<factor>` (coded), `replicates` and with a random order `run_order`; then the
    /// model's columns.
    pub fn header(&self) -> Vec<Column> {
        let mut h = vec![Column::new("case", Kind::Int, true)];
        match &self.space.design {
            None => h.extend(self.space.axes.iter().map(|a| Column::new(format!("i_{}", a.name), Kind::Int, false))),
            Some(d) => {
                h.extend(d.factors.iter().map(|f| Column::new(format!("x_{}", f.name), Kind::Float, true)));
                h.push(Column::new("replicates", Kind::Int, false));
                if d.run_order.is_some() {
                    h.push(Column::new("run_order", Kind::Int, false));
                }
            }
        }
        h.extend(self.model.columns(&self.space));
        h
    }

    /// The results row of case `idx`.
    pub fn row(&self, idx: usize, o: &M::Outcome) -> Vec<Cell> {
        let mut r = vec![Cell::Int(idx as i64)];
        match &self.space.design {
            None => r.extend(self.space.indices(idx).into_iter().map(|i| Cell::Int(i as i64))),
            Some(d) => {
                r.extend(d.points[idx].iter().map(|x| Cell::Float(*x)));
                r.push(Cell::Int(d.replicates[idx] as i64));
                if let Some(ro) = &d.run_order {
                    r.push(Cell::Int(ro[idx] as i64));
                }
            }
        }
        self.model.row(&self.space, idx, o, &mut r);
        r
    }

    /// A row's summary fields as JSON (summary.json `best`).
    pub fn row_json(&self, row: &[Cell]) -> serde_json::Value {
        row_json(&self.header(), row)
    }

    /// The run identity: SHA-256 over what determines the results (version, model, its values
    /// and options, the axes, precision, backend, chunk size and failure policy).
    pub fn identity(&self, precision: Precision, backend: &str, chunk: usize, policy: FailurePolicy) -> String {
        let axes: Vec<serde_json::Value> = self.space.axes.iter().map(|a| serde_json::json!({ "name": a.name, "canonical": self.model.canonical(a.key), "values": a.values, "log": a.log })).collect();
        let design = self.space.design.as_ref().map(|d| serde_json::json!({ "kind": d.kind.as_str(), "factors": d.factors, "points": d.points, "replicates": d.replicates, "run_order": d.run_order }));
        let v = serde_json::json!({
            "version": env!("CARGO_PKG_VERSION"),
            "model": M::NAME,
            "scene": self.model.identity(),
            "output": self.env.output,
            "axes": axes,
            "design": design,
            "precision": precision.as_str(),
            "backend": backend,
            "chunk": chunk,
            "cases": self.count(),
            "on_failure": policy.as_str(),
        });
        crate::scene::sha256_hex(&v.to_string())
    }

    /// The output folder: `out`, else the scene's `output.dir`, else `out/<name>/`.
    pub fn out_dir(&self, out: Option<&Path>) -> PathBuf {
        out.map(Path::to_path_buf).or_else(|| self.env.output.dir.as_ref().map(PathBuf::from)).unwrap_or_else(|| PathBuf::from("out").join(&self.env.name))
    }

    /// The flat case of every cell of a 2-D slice (rows axis `r`, columns axis `c`), other
    /// axes at `fixed` (axis indices) or nearest to `at`; and a note naming them.
    pub fn slice_cells(&self, r: usize, c: usize, fixed: Vec<usize>, at: &std::collections::BTreeMap<String, f64>) -> (Vec<usize>, String) {
        let axes: Vec<(&str, &[f64])> = self.space.axes.iter().map(|a| (a.name.as_str(), a.values.as_slice())).collect();
        crate::output::heatmap::slice_cells(&axes, r, c, fixed, at)
    }
}
