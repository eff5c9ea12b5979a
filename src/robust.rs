//! Sensitivity and robustness of one design (issue 7, part 4): the seed tunes its real valves
//! to within 2 % of the simulated K (Sec. III-B); how much does J_vol move under such errors?
//!
//! `softsweep robust` draws valve-coefficient perturbations K_i (1 + d_i) with d_i uniform in
//! [-tol, tol] or normal with standard deviation tol (seeded, reproducible), evaluates all
//! draws in one batch on the chosen backend, and reports the distribution of J_vol (mean,
//! standard deviation, p5, p50, p95, min, max, status counts) and the local sensitivity
//! dJ/dln K_i by central differences at +-1 %.
//!
//! The draws come from splitmix64 and Box-Muller, written here rather than taken from `rand`:
//! `rand`'s seeded generators are not promised to give the same stream across its versions,
//! and a robustness study must give the same draws for the same seed in every softsweep build.

use crate::error::Error;
use crate::scene::Case;
use crate::sim::{Outcome, Precision, Status};

/// Distribution of the relative K errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Distribution {
    /// d uniform in [-tol, tol] (a tuning band, as the seed's 2 %).
    Uniform,
    /// d normal with standard deviation tol.
    Normal,
}

/// Options of a robustness study.
#[derive(Debug, Clone)]
pub struct RobustOptions {
    /// Relative tolerance of every perturbed K (0.02 = 2 %).
    pub tolerance: f64,
    /// Number of draws.
    pub draws: usize,
    /// Distribution.
    pub distribution: Distribution,
    /// Seed.
    pub seed: u64,
    /// Valves perturbed (0-based); empty: all.
    pub valves: Vec<usize>,
}

/// Seeded uniform numbers in [0, 1) (splitmix64).
#[derive(Debug, Clone)]
pub struct SplitMix(pub u64);

impl SplitMix {
    /// Next number in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Standard normal (Box-Muller).
    pub fn normal(&mut self) -> f64 {
        let u = 1.0 - self.next_f64();
        let v = self.next_f64();
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// Summary statistics of J_vol over the draws that have an objective.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Stats {
    /// Draws with an objective.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub std: f64,
    /// 5th percentile (nearest rank).
    pub p5: f64,
    /// Median.
    pub p50: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Smallest.
    pub min: f64,
    /// Largest.
    pub max: f64,
}

/// Statistics of a sample (NaN fields when empty).
pub fn stats(v: &[f64]) -> Stats {
    let n = v.len();
    if n == 0 {
        return Stats { n, mean: f64::NAN, std: f64::NAN, p5: f64::NAN, p50: f64::NAN, p95: f64::NAN, min: f64::NAN, max: f64::NAN };
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    // Shifted by the smallest value: exact for a constant sample, and less cancellation.
    let mean = s[0] + s.iter().map(|x| x - s[0]).sum::<f64>() / n as f64;
    let var = s.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n.max(2) - 1) as f64;
    let q = |p: f64| s[((p * n as f64).ceil() as usize).clamp(1, n) - 1];
    Stats { n, mean, std: var.sqrt(), p5: q(0.05), p50: q(0.5), p95: q(0.95), min: s[0], max: s[n - 1] }
}

/// The result of a robustness study of one case.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Robust {
    /// Nominal J_vol.
    pub nominal: f64,
    /// Nominal status.
    pub nominal_status: Status,
    /// J_vol over the draws.
    pub j_vol: Stats,
    /// Draws per status.
    pub status_counts: std::collections::BTreeMap<String, usize>,
    /// dJ/dln K_i by central differences at +-1 % (NaN where a side has no objective).
    pub sensitivity: Vec<f64>,
    /// The draws' relative K errors (draw x valve) and outcomes.
    #[serde(skip)]
    pub draws: Vec<(Vec<f64>, Outcome)>,
}

/// Evaluate cases on the CPU (all threads) or the GPU (RODAS4/DOPRI5/RK4 as the case says).
pub fn evaluate(cases: &[Case], precision: Precision, gpu: Option<&crate::backend::gpu::GpuContext>) -> Result<Vec<Outcome>, Error> {
    let backend = if gpu.is_some() { "gpu" } else { "cpu" };
    crate::bench::evaluate(cases, precision, backend, gpu).map(|r| r.0)
}

/// Run the study on one resolved case.
pub fn study(case: &Case, opt: &RobustOptions, precision: Precision, gpu: Option<&crate::backend::gpu::GpuContext>) -> Result<Robust, Error> {
    let n = case.robot.n();
    let valves: Vec<usize> = if opt.valves.is_empty() { (0..n).collect() } else { opt.valves.clone() };
    if let Some(v) = valves.iter().find(|v| **v >= n) {
        return Err(Error::Override { arg: format!("--valves {}", v + 1), message: format!("the scene has {n} valves") });
    }
    if !(opt.tolerance >= 0.0 && opt.tolerance < 1.0) {
        return Err(Error::Override { arg: format!("--tolerance {}", opt.tolerance), message: "expected a fraction in [0, 1), e.g. 2% or 0.02".into() });
    }
    let mut rng = SplitMix(opt.seed);
    let mut rel = vec![];
    let mut cases = vec![case.clone()];
    for _ in 0..opt.draws {
        let mut d = vec![0.0; n];
        for &i in &valves {
            d[i] = match opt.distribution {
                Distribution::Uniform => opt.tolerance * (2.0 * rng.next_f64() - 1.0),
                Distribution::Normal => opt.tolerance * rng.normal(),
            };
        }
        let mut c = case.clone();
        for i in 0..n {
            c.robot.k[i] *= 1.0 + d[i];
        }
        rel.push(d);
        cases.push(c);
    }
    // Central differences at +-1 % for every valve.
    let h = 0.01;
    for i in 0..n {
        for s in [1.0 + h, 1.0 - h] {
            let mut c = case.clone();
            c.robot.k[i] *= s;
            cases.push(c);
        }
    }
    let out = evaluate(&cases, precision, gpu)?;
    let nominal = &out[0];
    let draws: Vec<(Vec<f64>, Outcome)> = rel.into_iter().zip(out[1..=opt.draws].iter().cloned()).collect();
    let js: Vec<f64> = draws.iter().filter(|(_, o)| o.status.has_objective()).map(|(_, o)| o.j_vol).collect();
    let mut status_counts = std::collections::BTreeMap::new();
    for (_, o) in &draws {
        *status_counts.entry(o.status.as_str().to_string()).or_insert(0) += 1;
    }
    let fd = &out[opt.draws + 1..];
    let sensitivity = (0..n)
        .map(|i| {
            let (p, m) = (&fd[2 * i], &fd[2 * i + 1]);
            if p.status.has_objective() && m.status.has_objective() {
                (p.j_vol - m.j_vol) / ((1.0 + h).ln() - (1.0 - h).ln())
            } else {
                f64::NAN
            }
        })
        .collect();
    Ok(Robust { nominal: nominal.j_vol, nominal_status: nominal.status, j_vol: stats(&js), status_counts, sensitivity, draws })
}

/// Parse a tolerance: `2%` or `0.02`.
pub fn parse_tolerance(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let v = match t.strip_suffix('%') {
        Some(p) => p.trim().parse::<f64>().map(|v| v / 100.0),
        None => t.parse::<f64>(),
    };
    v.map_err(|_| format!("`{s}`: expected a fraction (0.02) or a percentage (2%)"))
}
