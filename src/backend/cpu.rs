//! CPU sweep backend: every case in parallel over all cores, in deterministic case order.
//! Each case keeps its own step control, so results do not depend on the thread count.

use crate::scene::Scene;
use crate::sim::{run_case, Outcome, Precision};
use rayon::prelude::*;

/// Evaluate one case of a scene by flat index.
pub fn eval_case(scene: &Scene, idx: usize, precision: Precision) -> Outcome {
    let p = scene.params(idx);
    match p.validate() {
        Err((k, m)) => Outcome::invalid(p.n(), format!("{k}: {m}")),
        Ok(()) => {
            let c = p.resolve();
            run_case(&c.robot, &c.events, &c.solver, precision)
        }
    }
}

/// Evaluate every case of a scene; `progress` is called with the number of cases finished
/// (from worker threads, at most about 100 times).
pub fn run_sweep(scene: &Scene, precision: Precision, progress: &(dyn Fn(usize) + Sync)) -> Vec<Outcome> {
    let n = scene.case_count();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let every = (n / 100).max(1);
    (0..n)
        .into_par_iter()
        .map(|i| {
            let o = eval_case(scene, i, precision);
            let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            if d % every == 0 || d == n {
                progress(d);
            }
            o
        })
        .collect()
}
