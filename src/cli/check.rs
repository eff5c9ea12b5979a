//! `softsweep check`.

use super::{with_scene, SceneVisit};
use crate::error::Error;
use crate::model::Model;
use crate::sweep::Sweep;
use std::path::PathBuf;

#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// Scene file (default: the embedded sweeps/paper-valves.toml).
    scene: Option<PathBuf>,
}

impl SceneVisit for Args {
    type Out = ();
    fn visit<M: Model>(self, sw: Sweep<M>) -> Result<(), Error> {
        say!("{}: {}, {} cases", sw.env.source, sw.model.describe(), sw.count());
        if let Some(d) = &sw.space.design {
            say!("  design {}: {} points ({} design rows)", d.kind.as_str(), d.points.len(), d.rows);
            for f in &d.factors {
                say!("  factor {} ({}, {}): [{}, {}]{}", f.name, sw.model.canonical(f.key), sw.model.unit(f.key), f.low, f.high, if f.log { " log-coded" } else { "" });
            }
        }
        for a in &sw.space.axes {
            let (lo, hi) = a.values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(*v), h.max(*v)));
            say!("  axis {} ({}, {}): {} values in [{lo}, {hi}]", a.name, sw.model.canonical(a.key), sw.model.unit(a.key), a.values.len());
        }
        for l in sw.model.describe_more() {
            say!("  {l}");
        }
        Ok(())
    }
}

/// Run the command.
pub fn run(a: Args) -> Result<(), Error> {
    let path = a.scene.clone();
    with_scene(path.as_deref(), a)
}
