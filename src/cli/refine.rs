//! `softsweep refine`.

use super::{model_options, with_scene, EngineArgs, SceneVisit};
use crate::backend::Backend;
use crate::error::Error;
use crate::model::Model;
use crate::studies::refine::{refine, write, RefineOptions};
use crate::sweep::Sweep;
use std::path::PathBuf;

#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// Scene file (default: the embedded sweeps/paper-valves.toml).
    scene: Option<PathBuf>,
    /// About this many points per axis on the coarse grid.
    #[arg(long, default_value_t = 9, value_parser = super::args::count)]
    coarse: usize,
    /// Cases refined around at each level.
    #[arg(long, default_value_t = 4, value_parser = super::args::count)]
    keep: usize,
    /// Metric optimised (default: the model's objective: j_vol for the robot, cost for FREE).
    #[arg(long)]
    metric: Option<String>,
    /// Minimise the metric (default: the objective's direction, else maximise).
    #[arg(long)]
    minimize: bool,
    /// Override a scalar: key=value (repeatable; pins a swept key).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    #[command(flatten)]
    engine: EngineArgs,
    /// Output folder (default: out/<scene name>/refine/).
    #[arg(long)]
    out: Option<PathBuf>,
}

impl SceneVisit for Args {
    type Out = ();
    fn visit<M: Model>(self, mut sw: Sweep<M>) -> Result<(), Error> {
        sw.prepare(&model_options(self.engine.accuracy, None, false), &self.sets)?;
        let backend = Backend::select(self.engine.backend, self.engine.precision, sw.model.gpu_support())?;
        let opt = RefineOptions { coarse: self.coarse, keep: self.keep, metric: self.metric.clone(), minimize: self.minimize.then_some(true) };
        let r = refine(&sw, &opt, &backend)?;
        let dir = self.out.clone().unwrap_or_else(|| sw.out_dir(None).join("refine"));
        let js = write(&sw, &opt, &r, &backend, &dir)?;
        say!(
            "softsweep refine: best {} {:.6} at case {} after {} evaluations ({:.1} % of the {}-case grid, {} levels) -> {}",
            r.metric, r.best, r.best_case, r.evaluations, 100.0 * r.evaluations as f64 / r.fine_cases as f64, r.fine_cases, r.levels.len(), dir.display()
        );
        say!("best: {}", js["best"]);
        Ok(())
    }
}

/// Run the command.
pub fn run(a: Args) -> Result<(), Error> {
    let path = a.scene.clone();
    with_scene(path.as_deref(), a)
}
