//! `softsweep simulate`: one case over time (robot scenes: the cycle; spiral impact scenes: the
//! run from pressurisation to the plate).

use crate::error::{Error, SceneError};
use crate::model::{Model, Precision};
use crate::models::robot::{trajectory, RobotModel};
use crate::sweep::Sweep;
use std::path::PathBuf;

#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// Scene file (default: the embedded sweeps/paper-valves.toml).
    scene: Option<PathBuf>,
    /// Override a scalar: key=value (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Take the values of this flat case index of the scene's sweep.
    #[arg(long)]
    case: Option<usize>,
    /// Output folder (default: out/<scene name>/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Samples per cycle.
    #[arg(long, default_value_t = 2000, value_parser = super::args::samples)]
    samples: usize,
    /// Write every cycle from rest instead of the evaluated steady cycle.
    #[arg(long)]
    all_cycles: bool,
    /// Precision.
    #[arg(long, value_enum, default_value = "f64")]
    precision: Precision,
    /// Integration method (overrides the scene's solver.method): rk4, dopri5, rodas3, rodas4.
    #[arg(long)]
    method: Option<String>,
}

/// A spiral impact case over time: trajectory.csv, trajectory.png and trajectory.svg.
fn spiral(a: &Args) -> Result<(), Error> {
    use crate::models::spiral::{trajectory, SpiralModel};
    let mut sw = Sweep::<SpiralModel>::load(a.scene.as_deref(), "softsweep simulate")?;
    if a.all_cycles || a.method.is_some() {
        return Err(Error::Override { arg: "--all-cycles/--method".into(), message: "a spiral scene has no cycles and no method choice".into() });
    }
    if let Some(c) = a.case {
        if c >= sw.count() {
            return Err(Error::Override { arg: format!("--case {c}"), message: format!("the scene has {} cases", sw.count()) });
        }
        sw.model.scene.base = sw.model.params_at(&sw.space, c);
    }
    if sw.model.scene.kind != crate::models::spiral::scene::Kind::Impact {
        return Err(Error::Unsupported(format!("softsweep simulate: {}: the static analysis has no time history (softsweep run gives its shape)", sw.env.source)));
    }
    sw.prepare(&super::model_options(None, None, false), &a.sets)?;
    let p = sw.model.scene.base.clone();
    let cases = sw.count();
    sw.model.validate(&p).map_err(|e| {
        let hint = if a.case.is_none() && cases > 1 { format!(" (the scene sweeps it: pick one of its {cases} cases with --case IDX)") } else { String::new() };
        Error::Scene(SceneError::Invalid { file: sw.env.source.clone(), key: e.key, message: format!("{}{hint}", e.message) })
    })?;
    let case = sw.model.resolve(&p);
    let (r, samples, at_impact) = trajectory::record(&case, a.precision, a.samples).map_err(|m| Error::Unsupported(format!("softsweep simulate: {}: {m}", sw.env.source)))?;
    let dir = sw.out_dir(a.out.as_deref());
    let path = trajectory::write(&dir, &sw.env.name, &case, &samples, &at_impact)?;
    let ic = case.impact.as_ref().expect("an impact case");
    let o = ic.outcome(&r, f64::NAN, f64::NAN);
    let st = <SpiralModel as Model>::STATUSES[o.status];
    say!(
        "softsweep: {} -> status {st}, time_to_impact {:.6} s, frequency {:.4} Hz, peak_force {:.4} N, tip_speed {:.4} m/s, contact_arc {:.4}, steps {}",
        path.display(), o.time_to_impact, o.frequency, o.peak_force, o.tip_speed, o.contact_arc, r.steps
    );
    Ok(())
}

/// Run the command.
pub fn run(a: Args) -> Result<(), Error> {
    if let Some(path) = &a.scene {
        if let Ok(text) = std::fs::read_to_string(path) {
            if crate::scene::model_name(&text) == "spiral" {
                return spiral(&a);
            }
        }
    }
    let mut sw = Sweep::<RobotModel>::load(a.scene.as_deref(), "softsweep simulate")?;
    if let Some(c) = a.case {
        if c >= sw.count() {
            return Err(Error::Override { arg: format!("--case {c}"), message: format!("the scene has {} cases", sw.count()) });
        }
        sw.model.base = sw.model.params_at(&sw.space, c);
    }
    sw.prepare(&super::model_options(None, a.method.clone(), false), &a.sets)?;
    let p = sw.model.base.clone();
    sw.model.validate(&p).map_err(|e| Error::Scene(SceneError::Invalid { file: sw.env.source.clone(), key: e.key, message: e.message }))?;
    // Every cycle is kept in memory with --all-cycles: bound the rows.
    let rows = a.samples as u128 * p.cycles.unwrap_or(p.max_cycles) as u128;
    if a.all_cycles && rows > super::args::MAX_SAMPLES as u128 * 10 {
        return Err(Error::Override {
            arg: format!("--all-cycles --samples {}", a.samples),
            message: format!(
                "up to {rows} rows ({} samples x {} cycles); at most {} are written: lower --samples or solver.max_cycles",
                a.samples,
                p.cycles.unwrap_or(p.max_cycles),
                super::args::MAX_SAMPLES * 10
            ),
        });
    }
    let (o, samples) = trajectory::record(&p, a.precision, a.samples, a.all_cycles);
    let dir = sw.out_dir(a.out.as_deref());
    let path = trajectory::write(&dir, &sw.env.name, &p, &o, &samples, a.all_cycles)?;
    say!(
        "softsweep: {} -> j_vol {:.6} v_fwd {:.6} v_rev {:.6} t_b {:?} t_c {:?} t_e {:?} t_f {:?} cycles {} status {} steps {} rejected {} rhs {} jac {}",
        path.display(), o.j_vol, o.v_fwd, o.v_rev, o.t_b, o.t_c, o.t_e, o.t_f, o.cycles, o.status.as_str(), o.stats.steps, o.stats.rejected, o.stats.rhs_evals, o.stats.jac_evals
    );
    Ok(())
}
