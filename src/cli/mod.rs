//! The command line: one file per command, each parsing its arguments (clap) and calling the
//! library; errors go back to `main`, which alone prints them and sets the exit code.

#[macro_use]
mod console;
mod args;
mod bench;
mod check;
mod design;
mod devices;
mod fit;
mod merge;
mod refine;
mod robust;
mod rsm;
mod run;
mod simulate;
mod sobol;

use crate::backend::BackendChoice;
use crate::error::Error;
use crate::model::{Accuracy, ModelOptions, Precision};
use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "softsweep", version, about = "Design-space sweeps of soft robots and soft actuators on CPU and GPU")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

/// Where and in which precision cases are evaluated.
#[derive(clap::Args, Debug, Clone)]
pub struct EngineArgs {
    /// Backend.
    #[arg(long, value_enum, default_value = "cpu")]
    pub backend: BackendChoice,
    /// Precision.
    #[arg(long, value_enum, default_value = "f64")]
    pub precision: Precision,
    /// Accuracy preset (robot: RODAS4 at rtol 2e-6 fast, 5e-7 balanced, 1e-10 precise; measured
    /// error and speed in docs/PERFORMANCE.md). Applied before --method and --set.
    #[arg(long, value_enum)]
    pub accuracy: Option<Accuracy>,
}

#[derive(Subcommand)]
enum Cmd {
    /// Evaluate every case of a scene; write results.csv (or best.csv), heatmaps and summary.json.
    Run(run::Args),
    /// Combine the parts of a sharded run (folders of `run --shard K/N`) into one run's
    /// outputs, after checking that they belong to one run and cover every case exactly once.
    Merge(merge::Args),
    /// Find the optimum of a sweep without evaluating every case: a multi-level grid from a
    /// coarse grid down to the scene's own (fine) grid; writes refine.csv and refine.json.
    Refine(refine::Args),
    /// Integrate one case and write its trajectory: a robot's (time, input, V_i, P_i, q_i) or a
    /// spiral impact's (time, pressure, tip, tip speed, contact force; trajectory.png and .svg).
    Simulate(simulate::Args),
    /// Measure the robot's speed-accuracy trade: every method, accuracy setting, precision and
    /// backend on a stratified sample of the scene against a tight reference; writes bench.csv,
    /// bench.md and work-precision.png and .svg.
    Bench(bench::Args),
    /// Robustness of one robot design: J_vol over seeded valve-coefficient errors (the seed
    /// tunes its valves to 2 %) and its sensitivity dJ/dlnK; writes robust.csv and robust.json.
    Robust(robust::Args),
    /// Write the runs of a design over any named factors (a `[sweep]` section) as a CSV, for
    /// experiments or FEM runs made elsewhere; fit their results with `rsm FILE.csv --factors`.
    Design(design::Args),
    /// Response surfaces of a design's run (or any CSV): model comparison, ANOVA,
    /// coefficients, optimum or desirability, surface plots; writes rsm.md, rsm.json,
    /// coefficients.csv, anova.csv and PNGs.
    Rsm(rsm::Args),
    /// Sobol indices (first, total, second order) with bootstrap intervals of a Saltelli
    /// design's run; writes sobol.csv, sobol.json and a bar chart.
    Sobol(sobol::Args),
    /// Fit bench data: an actuator's pressure-volume curve (eq. 3, order by eq. 5-6) or a
    /// valve's coefficient K (eq. 7-8).
    Fit {
        #[command(subcommand)]
        what: fit::FitCmd,
    },
    /// List the GPU adapters wgpu finds, with f64 support and limits.
    Devices(devices::Args),
    /// Parse and validate a scene; print its case count and axes.
    Check(check::Args),
}

/// Parse the command line and run the command.
pub fn main() -> Result<(), Error> {
    match Cli::parse().cmd {
        Cmd::Run(a) => run::run(a),
        Cmd::Merge(a) => merge::run(a),
        Cmd::Refine(a) => refine::run(a),
        Cmd::Simulate(a) => simulate::run(a),
        Cmd::Bench(a) => bench::run(a),
        Cmd::Robust(a) => robust::run(a),
        Cmd::Design(a) => design::run(a),
        Cmd::Rsm(a) => rsm::run(a),
        Cmd::Sobol(a) => sobol::run(a),
        Cmd::Fit { what } => fit::run(what),
        Cmd::Devices(a) => devices::run(a),
        Cmd::Check(a) => check::run(a),
    }
}

/// The model options of the command line.
pub fn model_options(accuracy: Option<Accuracy>, method: Option<String>, error_estimate: bool) -> ModelOptions {
    ModelOptions { accuracy, method, error_estimate }
}

/// Run `v` on the scene at `path` (None: the embedded default) with its model's type.
pub fn with_scene<V: SceneVisit>(path: Option<&std::path::Path>, v: V) -> Result<V::Out, Error> {
    let (text, file, stem) = crate::models::scene_text(path)?;
    let name = crate::scene::model_name(&text);
    crate::models::with_model(&name, &file.clone(), Loaded { text, file, stem, v })
}

/// A command's work on a parsed scene of any model.
pub trait SceneVisit {
    /// Its result.
    type Out;
    /// Do it with the scene.
    fn visit<M: crate::model::Model>(self, sw: crate::sweep::Sweep<M>) -> Result<Self::Out, Error>;
}

struct Loaded<V> {
    text: String,
    file: String,
    stem: String,
    v: V,
}

impl<V: SceneVisit> crate::models::Visit for Loaded<V> {
    type Out = V::Out;
    fn visit<M: crate::model::Model>(self) -> Result<V::Out, Error> {
        let sw = crate::sweep::Sweep::<M>::parse(&self.text, &self.file, &self.stem)?;
        self.v.visit(sw)
    }
}
