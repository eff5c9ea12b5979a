//! The FREE sweep on the CPU (seed 000 eq. 9-20), generic over the precision. The kinematics
//! (eq. 12-14) depend on alpha, beta and V only, so a chunk solves each (alpha, beta, V) it
//! meets once and reuses it for every gamma (the "hoisting" that makes the 5.9 M-case grid a
//! fraction of a second); the result of a case does not depend on the chunk it is in.

use super::kinematics::{finish, solve, Fiber, FreeOutcome, Kinematics};
use super::scene::{FreeParams, Slot};
use super::FreeKey;
use crate::model::Cases;
use crate::real::Real;
use crate::scene::Space;
use rayon::prelude::*;

/// Per slot (alpha, beta, gamma, volume): (values, stride, length) such that the slot's index
/// in case `i` is `(i / stride) % length`; an unswept slot has its one fixed value.
pub fn slot_tables(space: &Space<FreeKey>, base: &FreeParams) -> [(Vec<f64>, usize, usize); 4] {
    Slot::ALL.map(|s| match space.axes.iter().position(|a| a.key == FreeKey::Slot(s)) {
        Some(k) => (space.axes[k].values.clone(), space.stride(k), space.axes[k].values.len()),
        None => (vec![base.fixed[s as usize]], 1, 1),
    })
}

/// Fibers per angle slot and V values, in precision `T`, with strides and lengths.
struct Tables<T> {
    fib: [Vec<Fiber<T>>; 3],
    vol: Vec<T>,
    stride: [usize; 4],
    len: [usize; 4],
}

fn tables<T: Real>(space: &Space<FreeKey>, base: &FreeParams) -> Tables<T> {
    let t = slot_tables(space, base);
    let fib = [0, 1, 2].map(|s| t[s].0.iter().map(|d| if d.is_nan() { Fiber::from_deg(0.0) } else { Fiber::from_deg(*d) }.to::<T>()).collect());
    Tables { fib, vol: t[3].0.iter().map(|v| T::c(*v)).collect(), stride: [t[0].1, t[1].1, t[2].1, t[3].1], len: [t[0].2, t[1].2, t[2].2, t[3].2] }
}

impl<T: Real> Tables<T> {
    #[inline(always)]
    fn slot(&self, idx: usize, s: usize) -> usize {
        (idx / self.stride[s]) % self.len[s]
    }
    fn solve_key(&self, key: usize) -> Kinematics<T> {
        let iv = key % self.len[3];
        let ib = (key / self.len[3]) % self.len[1];
        let ia = key / (self.len[3] * self.len[1]);
        solve(&self.fib[0][ia], &self.fib[1][ib], self.vol[iv])
    }
}

/// The slot indices (alpha, beta, gamma, volume) of consecutive cases: the axes' indices
/// advanced like an odometer, the last axis fastest.
struct Odometer {
    /// Per axis: (index, length, slot).
    axes: Vec<(usize, usize, usize)>,
    slots: [usize; 4],
}

impl Odometer {
    fn new<T: Real>(t: &Tables<T>, space: &Space<FreeKey>, first: usize) -> Odometer {
        let ix = space.indices(first.min(space.count().saturating_sub(1)));
        let axes = space
            .axes
            .iter()
            .zip(ix)
            .map(|(a, i)| (i, a.values.len(), match a.key { FreeKey::Slot(s) => s as usize, _ => unreachable!("only slots are axes") }))
            .collect();
        Odometer { axes, slots: [0, 1, 2, 3].map(|s| t.slot(first, s)) }
    }
    #[inline(always)]
    fn step(&mut self) {
        for a in self.axes.iter_mut().rev() {
            a.0 += 1;
            if a.0 < a.1 {
                self.slots[a.2] = a.0;
                return;
            }
            a.0 = 0;
            self.slots[a.2] = 0;
        }
    }
}

/// Evaluate cases of a FREE space in precision `T` on every core, in case order. When gamma is
/// the fastest axis the kinematics change only every len(gamma) cases, so each block of cases
/// solves them once per change (the paper grid: 32,761 solves for 5.9 M cases); otherwise, when
/// the (alpha, beta, V) combinations are few against the cases, they are solved once into a
/// table; else per case.
pub fn evaluate<T: Real>(space: &Space<FreeKey>, base: &FreeParams, obj: &super::kinematics::Objective<f64>, cases: Cases, progress: &(dyn Fn(usize) + Sync)) -> Vec<FreeOutcome> {
    let t = tables::<T>(space, base);
    let (r, l, obj) = (T::c(base.radius), T::c(base.length), obj.to::<T>());
    let n = cases.len();
    let spiral = base.spiral;
    let combos = t.len[0] * t.len[1] * t.len[3];
    let gamma_last = space.axes.last().is_some_and(|a| a.key == FreeKey::Slot(Slot::Gamma));
    let table: Option<Vec<Kinematics<T>>> = (!gamma_last && combos <= n / 8).then(|| (0..combos).into_par_iter().map(|k| t.solve_key(k)).collect());
    // Each rayon split walks its cases in order: the odometer and the last kinematics are
    // per split (map_init), re-synced when a split starts elsewhere.
    const MIN_SPLIT: usize = 4096;
    let done = std::sync::atomic::AtomicUsize::new(0);
    let every = (n / 100).max(MIN_SPLIT);
    let range_start = match &cases {
        Cases::Range(r) => Some(r.start),
        Cases::List(_) => None,
    };
    struct Walk<T> {
        next: usize,
        odo: Option<Odometer>,
        last: Option<(usize, Kinematics<T>)>,
    }
    (0..n)
        .into_par_iter()
        .with_min_len(MIN_SPLIT)
        .map_init(
            || Walk::<T> { next: usize::MAX, odo: None, last: None },
            |w, k| {
                let s = match range_start {
                    Some(first) => {
                        if w.next != k || w.odo.is_none() {
                            w.odo = Some(Odometer::new(&t, space, first + k));
                        }
                        let od = w.odo.as_mut().expect("set above");
                        let s = od.slots;
                        od.step();
                        s
                    }
                    None => {
                        let i = cases.get(k);
                        [0, 1, 2, 3].map(|q| t.slot(i, q))
                    }
                };
                w.next = k + 1;
                let key = (s[0] * t.len[1] + s[1]) * t.len[3] + s[3];
                let kk = match &table {
                    Some(tab) => tab[key],
                    None => match w.last {
                        Some((k0, kin)) if k0 == key => kin,
                        _ => {
                            let kin = t.solve_key(key);
                            w.last = Some((key, kin));
                            kin
                        }
                    },
                };
                if (k + 1) % every == 0 {
                    let d = done.fetch_add(every, std::sync::atomic::Ordering::Relaxed) + every;
                    progress(d.min(n));
                }
                finish(&kk, spiral.then(|| &t.fib[2][s[2]]), r, l, &obj)
            },
        )
        .collect()
}

