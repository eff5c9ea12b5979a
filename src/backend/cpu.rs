//! CPU sweep backend: every case in parallel over all cores, in deterministic case order.
//! Each case keeps its own step control, so results do not depend on the thread count.

use crate::scene::Scene;
use crate::sim::{run_case, Outcome, Precision};
use rayon::prelude::*;

/// Evaluate one case of a scene by flat index.
pub fn eval_case(scene: &Scene, idx: usize, precision: Precision) -> Outcome {
    eval_case_at(scene, idx, precision, false)
}

/// Evaluate one case, at the scene's setting or (`tight`) at [`crate::sim::tighter`]'s.
pub fn eval_case_at(scene: &Scene, idx: usize, precision: Precision, tight: bool) -> Outcome {
    let p = scene.params(idx);
    match p.validate() {
        Err((k, m)) => Outcome::invalid(p.n(), format!("{k}: {m}")),
        Ok(()) => {
            let c = p.resolve();
            let s = if tight { crate::sim::tighter(&c.solver) } else { c.solver };
            run_case(&c.robot, &c.events, &s, precision)
        }
    }
}

/// Evaluate every case of a scene; `progress` is called with the number of cases finished
/// (from worker threads, at most about 100 times).
pub fn run_sweep(scene: &Scene, precision: Precision, progress: &(dyn Fn(usize) + Sync)) -> Vec<Outcome> {
    run_sweep_at(scene, precision, false, progress)
}

/// [`run_sweep`] at the scene's setting or (`tight`) at the tighter one.
pub fn run_sweep_at(scene: &Scene, precision: Precision, tight: bool, progress: &(dyn Fn(usize) + Sync)) -> Vec<Outcome> {
    let n = scene.case_count();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let every = (n / 100).max(1);
    (0..n)
        .into_par_iter()
        .map(|i| {
            let o = eval_case_at(scene, i, precision, tight);
            let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            if d % every == 0 || d == n {
                progress(d);
            }
            o
        })
        .collect()
}

/// Evaluate the cases `range` of a scene (all threads, in case order); `progress` gets the
/// number finished.
pub fn run_range(scene: &Scene, precision: Precision, range: std::ops::Range<usize>, tight: bool, progress: &(dyn Fn(usize) + Sync)) -> Vec<Outcome> {
    let n = range.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let every = (n / 100).max(1);
    range
        .into_par_iter()
        .map(|i| {
            let o = eval_case_at(scene, i, precision, tight);
            let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            if d % every == 0 || d == n {
                progress(d);
            }
            o
        })
        .collect()
}

/// The FREE wrap-angle sweep on the CPU (seed 000 eq. 9-20), generic over the precision.
pub mod free {
    use crate::model::free::{finish, solve, Fiber, FreeOutcome, Kinematics, Objective, Status};
    use crate::real::Real;
    use crate::scene::free::FreeScene;
    use rayon::prelude::*;

    /// The k best cases by (cost, case index), and the count of each status.
    #[derive(Debug, Clone, Default, PartialEq)]
    pub struct Ranking {
        /// (cost, case), best first; only `ok` cases with a finite cost.
        pub best: Vec<(f64, usize)>,
        /// Cases per status code.
        pub counts: [u64; 5],
    }

    impl Ranking {
        /// Offer one case (keeps the k smallest (cost, idx) pairs; a total order, so the
        /// result does not depend on chunking).
        #[inline]
        pub fn offer(&mut self, k: usize, cost: f64, idx: usize, status: Status) {
            self.counts[status as usize] += 1;
            if status == Status::Ok && cost.is_finite() {
                self.insert(k, cost, idx);
            }
        }
        #[inline]
        fn insert(&mut self, k: usize, cost: f64, idx: usize) {
            if k == 0 {
                return;
            }
            if self.best.len() == k {
                let w = self.best[k - 1];
                if (cost, idx) >= w {
                    return;
                }
                self.best.pop();
            }
            let pos = self.best.partition_point(|&e| e < (cost, idx));
            self.best.insert(pos, (cost, idx));
        }
        /// Merge another ranking.
        pub fn merge(mut self, k: usize, o: Ranking) -> Ranking {
            for (c, i) in o.best {
                self.insert(k, c, i);
            }
            for (a, b) in self.counts.iter_mut().zip(o.counts) {
                *a += b;
            }
            self
        }
    }

    /// Precomputed per-slot values of a scene: fibers for the angles, V for the volume.
    struct Tables<T> {
        fib: [Vec<Fiber<T>>; 3],
        stride: [usize; 4],
        len: [usize; 4],
        kin: Vec<Kinematics<T>>,
    }

    fn tables<T: Real>(scene: &FreeScene) -> Tables<T> {
        let t = scene.slot_tables();
        let fib = [0, 1, 2].map(|s| t[s].0.iter().map(|d| if d.is_nan() { Fiber::from_deg(0.0) } else { Fiber::from_deg(*d) }.to::<T>()).collect());
        let vol: Vec<T> = t[3].0.iter().map(|v| T::c(*v)).collect();
        let stride = [t[0].1, t[1].1, t[2].1, t[3].1];
        let len = [t[0].2, t[1].2, t[2].2, t[3].2];
        let (fa, fb): (&Vec<Fiber<T>>, &Vec<Fiber<T>>) = (&fib[0], &fib[1]);
        // Kinematics do not depend on gamma: solve each (alpha, beta, V) once.
        let kin = (0..len[0] * len[1] * len[3])
            .into_par_iter()
            .map(|j| {
                let iv = j % len[3];
                let ib = (j / len[3]) % len[1];
                let ia = j / (len[3] * len[1]);
                solve(&fa[ia], &fb[ib], vol[iv])
            })
            .collect();
        Tables { fib, stride, len, kin }
    }

    impl<T: Real> Tables<T> {
        #[inline(always)]
        fn slot(&self, idx: usize, s: usize) -> usize {
            (idx / self.stride[s]) % self.len[s]
        }
        #[inline(always)]
        fn kin(&self, ia: usize, ib: usize, iv: usize) -> &Kinematics<T> {
            &self.kin[(ia * self.len[1] + ib) * self.len[3] + iv]
        }
    }

    fn geometry<T: Real>(scene: &FreeScene) -> (T, T, Objective<T>) {
        (T::c(scene.radius), T::c(scene.length), scene.objective.to::<T>())
    }

    /// Evaluate the listed cases.
    pub fn evaluate<T: Real>(scene: &FreeScene, cases: &[usize]) -> Vec<FreeOutcome> {
        let t = tables::<T>(scene);
        let (r, l, obj) = geometry::<T>(scene);
        cases
            .par_iter()
            .map(|&i| {
                let [ia, ib, ig, iv] = [0, 1, 2, 3].map(|s| t.slot(i, s));
                finish(t.kin(ia, ib, iv), scene.spiral.then(|| &t.fib[2][ig]), r, l, &obj)
            })
            .collect()
    }

    /// Rank the cases of `cases` by cost (the k best) and count their statuses.
    pub fn rank<T: Real>(
        scene: &FreeScene,
        k: usize,
        cases: std::ops::Range<usize>,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Ranking {
        let t = tables::<T>(scene);
        let (r, l, obj) = geometry::<T>(scene);
        // Rows of the last axis: the slot indices change only along it inside a row.
        let last = scene.axes.last().map(|a| a.slot as usize).unwrap_or(2);
        let row = t.len[last].max(1);
        let rows_start = cases.start / row;
        let rows_end = cases.end.div_ceil(row);
        let done = std::sync::atomic::AtomicUsize::new(0);
        let total = rows_end - rows_start;
        let every = (total / 100).max(1);
        (rows_start..rows_end)
            .into_par_iter()
            .fold(Ranking::default, |mut acc, rw| {
                let i0 = (rw * row).max(cases.start);
                let i1 = ((rw + 1) * row).min(cases.end);
                let mut s = [0, 1, 2, 3].map(|s| t.slot(i0, s));
                for i in i0..i1 {
                    s[last] = i - rw * row;
                    let o = finish(t.kin(s[0], s[1], s[3]), scene.spiral.then(|| &t.fib[2][s[2]]), r, l, &obj);
                    acc.offer(k, o.cost, i, o.status);
                }
                let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                if d % every == 0 || d == total {
                    progress(d * row);
                }
                acc
            })
            .reduce(Ranking::default, |a, b| a.merge(k, b))
    }

    /// Every outcome of a contiguous range of cases, in order.
    pub fn range<T: Real>(scene: &FreeScene, cases: std::ops::Range<usize>) -> Vec<FreeOutcome> {
        let idx: Vec<usize> = cases.collect();
        evaluate::<T>(scene, &idx)
    }
}
