//! Sinks fed from each chunk's outcomes as it is evaluated: status counts, the model's totals,
//! the best cases ([`Partial`], mergeable and stored in each chunk's footer, so resumed chunks
//! and merged parts feed them without their rows), and the heatmap views ([`Views`]: the
//! metric values of every cell, and with slice tables the cells' rows).

use super::Sweep;
use crate::model::{CaseOutcome, Model, Sense};
use crate::output::table::{Cell, Kind};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// One of the best cases: its score, flat index, results row (CSV text) and summary JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TopEntry {
    /// The objective's value.
    pub score: f64,
    /// Flat case index.
    pub case: usize,
    /// The results row as written.
    pub row: Vec<String>,
    /// The case as summary.json writes it.
    pub json: serde_json::Value,
}

/// Aggregates of a set of cases (a chunk's footer, or the merge of all).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(bound(serialize = "T: Serialize", deserialize = "T: serde::de::DeserializeOwned"))]
pub struct Partial<T> {
    /// Cases.
    pub cases: u64,
    /// Cases per status (only statuses that occur).
    pub status_counts: BTreeMap<String, u64>,
    /// The model's totals.
    pub tally: T,
    /// The best cases, best first (at most `keep`).
    pub top: Vec<TopEntry>,
    /// Cases evaluated again under the retry policy.
    #[serde(default)]
    pub retried: u64,
    /// Evaluation time of these cases, s.
    pub elapsed_s: f64,
}

impl<T: Default> Default for Partial<T> {
    fn default() -> Self {
        Partial { cases: 0, status_counts: BTreeMap::new(), tally: T::default(), top: vec![], retried: 0, elapsed_s: 0.0 }
    }
}

/// Whether `a` ranks before `b` (better score, then lower case index).
fn before(sense: Sense, a: (f64, usize), b: (f64, usize)) -> bool {
    sense.better(a.0, b.0) || (a.0 == b.0 && a.1 < b.1)
}

/// How many best cases the sinks keep: best.csv's rows, at least the summary's one.
pub fn keep<M: Model>(sw: &Sweep<M>) -> usize {
    sw.env.output.best.max(1)
}

impl<T: Default + Clone> Partial<T> {
    /// The aggregate of a chunk's outcomes (`first` = flat index of the first); the rows of
    /// its best cases come from `row` (already built when the chunk writes its rows).
    pub fn of<M: Model<Tally = T>>(sw: &Sweep<M>, first: usize, outcomes: &[M::Outcome], elapsed_s: f64, row: &dyn Fn(usize) -> Vec<Cell>) -> Partial<T>
    where
        T: Send,
    {
        use rayon::prelude::*;
        let obj = sw.model.objective();
        let k = keep(sw);
        // Counts, totals and the best `k` of each split of the chunk, merged in case order.
        let scan = |lo: usize, part: &[M::Outcome]| {
            let mut counts = vec![0u64; M::STATUSES.len()];
            let mut tally = T::default();
            let mut best: Vec<(f64, usize)> = Vec::with_capacity(k + 1);
            for (j, o) in part.iter().enumerate() {
                let st = o.status();
                let at = st.min(counts.len() - 1);
                counts[at] += 1;
                sw.model.tally(&mut tally, o);
                if !sw.model.status_has_values(st) {
                    continue;
                }
                let s = sw.model.metric(o, &obj.metric);
                if !s.is_finite() {
                    continue;
                }
                let e = (s, lo + j);
                if best.len() == k && !before(obj.sense, e, best[k - 1]) {
                    continue;
                }
                let pos = best.partition_point(|b| before(obj.sense, *b, e));
                best.insert(pos, e);
                best.truncate(k);
            }
            (counts, tally, best)
        };
        const SPLIT: usize = 16_384;
        let parts: Vec<(Vec<u64>, T, Vec<(f64, usize)>)> = outcomes.par_chunks(SPLIT).enumerate().map(|(i, p)| scan(first + i * SPLIT, p)).collect();
        let mut counts = vec![0u64; M::STATUSES.len()];
        let mut tally = T::default();
        let mut best: Vec<(f64, usize)> = vec![];
        for (c, t, b) in parts {
            for (x, y) in counts.iter_mut().zip(c) {
                *x += y;
            }
            M::merge_tally(&mut tally, &t);
            best.extend(b);
        }
        best.sort_by(|a, b| if before(obj.sense, *a, *b) { std::cmp::Ordering::Less } else if before(obj.sense, *b, *a) { std::cmp::Ordering::Greater } else { std::cmp::Ordering::Equal });
        best.truncate(k);
        let top = best
            .into_iter()
            .map(|(score, case)| {
                let cells = row(case);
                TopEntry { score, case, row: cells.iter().map(|c| c.text().into_owned()).collect(), json: sw.row_json(&cells) }
            })
            .collect();
        let status_counts = counts.iter().enumerate().filter(|(_, c)| **c > 0).map(|(s, c)| (M::STATUSES[s].to_string(), *c)).collect();
        Partial { cases: outcomes.len() as u64, status_counts, tally, top, retried: 0, elapsed_s }
    }

    /// Merge another set's aggregate (the best cases keep their total order).
    pub fn merge<M: Model<Tally = T>>(&mut self, o: &Partial<T>, sense: Sense, keep: usize) {
        self.cases += o.cases;
        for (s, c) in &o.status_counts {
            *self.status_counts.entry(s.clone()).or_default() += c;
        }
        M::merge_tally(&mut self.tally, &o.tally);
        self.top.extend(o.top.iter().cloned());
        self.top.sort_by(|a, b| {
            if before(sense, (a.score, a.case), (b.score, b.case)) {
                std::cmp::Ordering::Less
            } else if before(sense, (b.score, b.case), (a.score, a.case)) {
                std::cmp::Ordering::Greater
            } else {
                std::cmp::Ordering::Equal
            }
        });
        self.top.truncate(keep);
        self.retried += o.retried;
        self.elapsed_s += o.elapsed_s;
    }
}

/// A 2-D view of a sweep drawn as heatmaps: row and column axes and every cell's case.
#[derive(Debug, Clone)]
pub struct View {
    /// Row axis.
    pub rows: usize,
    /// Column axis.
    pub cols: usize,
    /// Flat case of every cell, row-major.
    pub cases: Vec<usize>,
    /// File name suffix (`-<rows>-<columns>` for a named slice).
    pub suffix: String,
    /// The other axes' values.
    pub note: String,
    /// (case, cell) sorted by case.
    order: Vec<(usize, usize)>,
    /// Per metric, per cell.
    pub values: Vec<Vec<f64>>,
    /// Whether each cell is filled.
    pub filled: Vec<bool>,
    /// With slice tables: each cell's results row.
    pub table: Option<Vec<Vec<String>>>,
}

impl View {
    fn new(rows: usize, cols: usize, cases: Vec<usize>, suffix: String, note: String, metrics: usize, table: bool) -> View {
        let mut order: Vec<(usize, usize)> = cases.iter().enumerate().map(|(k, &c)| (c, k)).collect();
        order.sort_unstable();
        let n = cases.len();
        View { rows, cols, cases, suffix, note, order, values: vec![vec![f64::NAN; n]; metrics], filled: vec![false; n], table: table.then(|| vec![vec![]; n]) }
    }
    /// Cells of this view among the flat cases [lo, hi), as (case, cell).
    fn in_range(&self, lo: usize, hi: usize) -> &[(usize, usize)] {
        let a = self.order.partition_point(|e| e.0 < lo);
        let b = self.order.partition_point(|e| e.0 < hi);
        &self.order[a..b]
    }
    /// Cases not filled yet.
    pub fn missing(&self) -> Vec<usize> {
        self.order.iter().filter(|(_, k)| !self.filled[*k]).map(|e| e.0).collect()
    }
}

/// The heatmap views of a run.
#[derive(Debug, Clone)]
pub struct Views {
    /// Metrics drawn.
    pub metrics: Vec<String>,
    /// The views.
    pub views: Vec<View>,
    /// Views not drawn (too many cells), with the reason.
    pub skipped: Vec<String>,
}

/// Largest heatmap view drawn (cells); 8 bytes per cell and metric are held.
pub const MAX_HEATMAP_CELLS: usize = 4 << 20;

impl Views {
    /// The views of a sweep: with `best` None only those that do not depend on the best case
    /// (the whole of a 2-D sweep; slices whose other axes are all given in `at`); with the
    /// best case, the others (at the best case's values).
    pub fn of<M: Model>(sw: &Sweep<M>, best: Option<Option<usize>>) -> Views {
        use crate::scene::DefaultView;
        let out = &sw.env.output;
        let d = sw.space.axes.len();
        if sw.space.design.is_some() {
            // A design has no 2-D grid to draw (softsweep rsm draws fitted surfaces).
            let skipped = if out.heatmaps.is_empty() || best.is_some() { vec![] } else { vec!["heatmaps not drawn: a design has no grid (use softsweep rsm for fitted surfaces)".to_string()] };
            return Views { metrics: out.heatmaps.clone(), views: vec![], skipped };
        }
        let mut specs: Vec<(usize, usize, BTreeMap<String, f64>, String, bool)> = vec![];
        let named = |s: &crate::scene::SliceSpec| {
            let r = sw.space.axes.iter().position(|a| a.name == s.rows).expect("validated slice");
            let c = sw.space.axes.iter().position(|a| a.name == s.columns).expect("validated slice");
            (r, c, s.at.clone(), format!("-{}-{}", s.rows, s.columns), s.at.len() + 2 >= d)
        };
        match out.default_view {
            DefaultView::WholeIf2D => {
                if d == 2 {
                    specs.push((0, 1, BTreeMap::new(), String::new(), true));
                }
                specs.extend(out.slices.iter().map(named));
            }
            DefaultView::FirstTwoAtBest => {
                if out.slices.is_empty() && d >= 2 {
                    specs.push((0, 1, BTreeMap::new(), String::new(), d == 2));
                }
                specs.extend(out.slices.iter().map(named));
            }
        }
        let mut views = vec![];
        let mut skipped = vec![];
        for (r, c, at, suffix, independent) in specs {
            let fixed = match best {
                None if !independent => continue,
                Some(_) if independent => continue,
                None => vec![0; d],
                Some(b) => b.map(|b| sw.space.indices(b)).unwrap_or_else(|| vec![0; d]),
            };
            let cells = sw.space.axes[r].values.len() * sw.space.axes[c].values.len();
            if cells > MAX_HEATMAP_CELLS {
                skipped.push(format!("heatmap{suffix} not drawn: {cells} cells (at most {MAX_HEATMAP_CELLS})"));
                continue;
            }
            let (cases, note) = sw.slice_cells(r, c, fixed, &at);
            views.push(View::new(r, c, cases, suffix, note, out.heatmaps.len(), out.slice_tables));
        }
        Views { metrics: out.heatmaps.clone(), views, skipped }
    }

    /// Whether any cell is wanted.
    pub fn is_empty(&self) -> bool {
        self.views.is_empty()
    }

    /// Feed the outcomes of the cases `first..first + outcomes.len()`.
    pub fn feed<M: Model>(&mut self, sw: &Sweep<M>, first: usize, outcomes: &[M::Outcome]) {
        for v in &mut self.views {
            let cells: Vec<(usize, usize)> = v.in_range(first, first + outcomes.len()).to_vec();
            for (case, k) in cells {
                let o = &outcomes[case - first];
                for (m, name) in self.metrics.iter().enumerate() {
                    v.values[m][k] = sw.model.metric(o, name);
                }
                if let Some(t) = &mut v.table {
                    t[k] = sw.row(case, o).iter().map(|c| c.text().into_owned()).collect();
                }
                v.filled[k] = true;
            }
        }
    }

    /// Feed the outcomes of the listed cases (sorted, distinct).
    pub fn feed_list<M: Model>(&mut self, sw: &Sweep<M>, cases: &[usize], outcomes: &[M::Outcome]) {
        use rayon::prelude::*;
        for v in &mut self.views {
            let cells: Vec<(usize, usize, usize)> = v.order.iter().filter_map(|&(case, k)| cases.binary_search(&case).ok().map(|j| (case, k, j))).collect();
            let metrics = &self.metrics;
            let got: Vec<(usize, Vec<f64>, Option<Vec<String>>)> = cells
                .par_iter()
                .map(|&(case, k, j)| {
                    let o = &outcomes[j];
                    let m = metrics.iter().map(|name| sw.model.metric(o, name)).collect();
                    let row = v.table.is_some().then(|| sw.row(case, o).iter().map(|c| c.text().into_owned()).collect());
                    (k, m, row)
                })
                .collect();
            for (k, m, row) in got {
                for (i, x) in m.into_iter().enumerate() {
                    v.values[i][k] = x;
                }
                if let (Some(t), Some(r)) = (&mut v.table, row) {
                    t[k] = r;
                }
                v.filled[k] = true;
            }
        }
    }

    /// Feed cells from results rows (CSV text under the sweep's header), as read back from
    /// chunk files: metrics parsed from their columns (NaN where the status has no values).
    pub fn feed_rows<M: Model>(&mut self, sw: &Sweep<M>, rows: &BTreeMap<usize, Vec<String>>) {
        let header = sw.header();
        let col = |name: &str| header.iter().position(|c| c.name == name);
        let status_col = col("status");
        let metric_cols: Vec<Option<(usize, Kind)>> = self.metrics.iter().map(|m| col(m).map(|c| (c, header[c].kind))).collect();
        for v in &mut self.views {
            for &(case, k) in &v.order {
                let Some(row) = rows.get(&case) else { continue };
                let valued = status_col.and_then(|c| row.get(c)).and_then(|s| M::STATUSES.iter().position(|x| x == s)).is_none_or(|s| sw.model.status_has_values(s));
                for (m, mc) in metric_cols.iter().enumerate() {
                    v.values[m][k] = match mc {
                        Some((c, kind)) if valued => row.get(*c).map(|s| Cell::parse(s, *kind).number()).unwrap_or(f64::NAN),
                        _ => f64::NAN,
                    };
                }
                if let Some(t) = &mut v.table {
                    t[k] = row.clone();
                }
                v.filled[k] = true;
            }
        }
    }

    /// Every case some view still lacks, sorted.
    pub fn missing(&self) -> Vec<usize> {
        let mut m: Vec<usize> = self.views.iter().flat_map(|v| v.missing()).collect();
        m.sort_unstable();
        m.dedup();
        m
    }

    /// Add more views (those known once the best case is).
    pub fn extend(&mut self, o: Views) {
        self.views.extend(o.views);
        self.skipped.extend(o.skipped);
    }
}
