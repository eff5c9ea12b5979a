//! Peer baselines in the same run (`softsweep bench --peers`): the Python scripts of
//! ../shared/baselines (numba fixed-step RK4, SciPy solve_ivp) on the same cases of the
//! default scene (seed 000 Fig. 10 grid), when Python and the packages are present.
//!
//! The scripts draw their sample with numpy, `default_rng(1).choice(13924, N, replace=False)`;
//! softsweep asks numpy for the same indices (the scripts' grid is row-major over A2, A3 like
//! the default scene's) and checks them against the K2, K3 that the numba script writes. The
//! reference for errors is RODAS4 at rtol 1e-11 on those cases.

use crate::error::Error;
use crate::model::Model;
use super::Scene;
use crate::model::Precision;
use crate::models::robot::sim::Outcome;
use crate::models::robot::Case;
use std::path::PathBuf;
use std::process::{Command, Stdio};

/// Options of the peer comparison.
#[derive(Debug, Clone)]
pub struct PeerOptions {
    /// Folder holding valve_sweep_numba.py and valve_sweep_scipy.py.
    pub dir: PathBuf,
    /// Cases for the numba baseline.
    pub numba_cases: usize,
    /// Cases for the SciPy baseline (25 s to over 60 s a case on some).
    pub scipy_cases: usize,
    /// Wall-clock limit of each baseline run, s.
    pub timeout_s: u64,
    /// Folder for the baselines' outputs.
    pub work: PathBuf,
}

/// One peer measurement.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PeerRow {
    /// Baseline and its settings.
    pub peer: String,
    /// Cases both evaluated.
    pub cases: usize,
    /// Peer wall time per case, s (as the script prints it; 1 core).
    pub peer_s_per_case: f64,
    /// softsweep (default setting, all threads) wall time per case on the same cases, s.
    pub softsweep_s_per_case: f64,
    /// softsweep on 1 thread, s per case.
    pub softsweep_1t_s_per_case: f64,
    /// peer / softsweep (all threads).
    pub ratio: f64,
    /// peer / softsweep (1 thread): the per-core ratio.
    pub ratio_per_core: f64,
    /// Peer's max |dJ_vol| against the reference (None: the script writes no values).
    pub peer_max_dj: Option<f64>,
    /// softsweep's max |dJ_vol| against the reference.
    pub softsweep_max_dj: f64,
}

fn python_has(module: &str) -> bool {
    Command::new("python3").args(["-c", &format!("import {module}")]).stdout(Stdio::null()).stderr(Stdio::null()).status().map(|s| s.success()).unwrap_or(false)
}

/// Run a command with a wall-clock limit; returns (stdout, finished in time).
fn run_limited(cmd: &mut Command, timeout_s: u64) -> Result<(String, bool), Error> {
    let mut child = cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().map_err(|e| Error::Unsupported(format!("bench --peers: cannot start python3: {e}")))?;
    let t0 = std::time::Instant::now();
    loop {
        match child.try_wait() {
            Ok(Some(_)) => break,
            Ok(None) if t0.elapsed().as_secs() >= timeout_s => {
                let _ = child.kill();
                let _ = child.wait();
                return Ok((String::new(), false));
            }
            Ok(None) => std::thread::sleep(std::time::Duration::from_millis(100)),
            Err(e) => return Err(Error::Unsupported(format!("bench --peers: {e}"))),
        }
    }
    let out = child.wait_with_output().map_err(|e| Error::Unsupported(format!("bench --peers: {e}")))?;
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    if !out.status.success() {
        return Err(Error::Unsupported(format!("bench --peers: baseline failed: {}", String::from_utf8_lossy(&out.stderr).lines().last().unwrap_or(""))));
    }
    Ok((text, true))
}

/// The scripts' sample: numpy's default_rng(1).choice(n, k, replace=False).
fn numpy_sample(n: usize, k: usize) -> Result<Vec<usize>, Error> {
    let code = format!("import numpy as np; print(' '.join(str(int(i)) for i in np.random.default_rng(1).choice({n}, {k}, replace=False)))");
    let out = Command::new("python3").args(["-c", &code]).output().map_err(|e| Error::Unsupported(format!("bench --peers: {e}")))?;
    String::from_utf8_lossy(&out.stdout).split_whitespace().map(|s| s.parse().map_err(|_| Error::Unsupported(format!("bench --peers: numpy printed `{s}`")))).collect()
}

/// "N cases in X s" from a baseline's output: seconds per case.
fn seconds_per_case(text: &str) -> Option<f64> {
    let line = text.lines().find(|l| l.contains(" cases in "))?;
    let after = line.split(": ").nth(1).unwrap_or(line);
    let mut w = after.split_whitespace();
    let n: f64 = w.next()?.parse().ok()?;
    let _ = w.next(); // "cases"
    let _ = w.next(); // "in"
    let s: f64 = w.next()?.parse().ok()?;
    (n > 0.0).then_some(s / n)
}

fn softsweep_on(cases: &[Case], threads: Option<usize>) -> Result<(Vec<Outcome>, f64), Error> {
    let go = || super::evaluate(cases, Precision::F64, "cpu", None).map(|(o, w, _)| (o, w));
    match threads {
        None => go(),
        Some(t) => rayon::ThreadPoolBuilder::new().num_threads(t).build().map_err(|e| Error::Unsupported(format!("bench: {e}")))?.install(go),
    }
}

/// A peer row: softsweep's default setting on the same cases, on all threads and on one,
/// against the peer's time per case as its script printed it.
fn measure(peer: &str, text: &str, cases: &[Case], reference: &[Outcome], peer_max_dj: Option<f64>) -> Result<PeerRow, Error> {
    let (ours, wall) = softsweep_on(cases, None)?;
    let (_, wall1) = softsweep_on(cases, Some(1))?;
    let k = cases.len();
    let ps = seconds_per_case(text).unwrap_or(f64::NAN);
    let (s, s1) = (wall / k as f64, wall1 / k as f64);
    Ok(PeerRow {
        peer: peer.into(),
        cases: k,
        peer_s_per_case: ps,
        softsweep_s_per_case: s,
        softsweep_1t_s_per_case: s1,
        ratio: ps / s,
        ratio_per_core: ps / s1,
        peer_max_dj,
        softsweep_max_dj: super::compare(reference, &ours).max_dj,
    })
}

/// Run the peers that are installed; returns the rows and notes on what was skipped.
pub fn run(opt: &PeerOptions, say: &dyn Fn(&str)) -> Result<(Vec<PeerRow>, Vec<String>), Error> {
    let mut notes = vec![];
    let mut rows = vec![];
    if !python_has("numpy") {
        notes.push("peers skipped: python3 with numpy not found".into());
        return Ok((rows, notes));
    }
    let scene = Scene::load(None, "the peer baselines")?;
    let n = scene.count();
    std::fs::create_dir_all(&opt.work).map_err(|source| Error::Output { path: opt.work.clone(), source })?;
    let cases_of = |idx: &[usize]| -> Vec<Case> { idx.iter().map(|&i| scene.model.params_at(&scene.space, i).resolve()).collect() };
    let reference_of = |cases: &[Case]| super::evaluate(&super::cases_at(cases, &super::reference_config(1e-11)), Precision::F64, "cpu", None).map(|r| r.0);
    // numba RK4 (dt 2e-5, 6 cycles: the script's defaults).
    let numba = opt.dir.join("valve_sweep_numba.py");
    if !numba.exists() {
        notes.push(format!("numba baseline skipped: {} not found", numba.display()));
    } else if !python_has("numba") {
        notes.push("numba baseline skipped: python3 has no numba".into());
    } else {
        let k = opt.numba_cases.min(n);
        say(&format!("peer: numba RK4 on {k} cases"));
        let csv_path = opt.work.join("numba.csv");
        let (text, done) = run_limited(Command::new("python3").arg(&numba).args(["--sample", &k.to_string(), "--csv"]).arg(&csv_path), opt.timeout_s)?;
        if !done {
            notes.push(format!("numba baseline stopped by the {} s limit", opt.timeout_s));
        } else {
            let idx = numpy_sample(n, k)?;
            let cases = cases_of(&idx);
            // The script's rows are in sample order: check that they are our cases.
            let mut rdr = csv::Reader::from_path(&csv_path).map_err(|e| Error::Unsupported(format!("bench --peers: {}: {e}", csv_path.display())))?;
            let mut peer_j = vec![];
            for (r, c) in rdr.records().zip(&cases) {
                let r = r.map_err(|e| Error::Unsupported(format!("bench --peers: {}: {e}", csv_path.display())))?;
                let num = |i: usize| r.get(i).and_then(|s| s.trim().parse::<f64>().ok()).unwrap_or(f64::NAN);
                let (k2, k3) = (num(0), num(1));
                if ((k2 - c.robot.k[1]).abs() > 1e-9 * k2.abs()) || ((k3 - c.robot.k[2]).abs() > 1e-9 * k3.abs()) {
                    return Err(Error::Unsupported(format!("bench --peers: the numba sample (K2 {k2:e}, K3 {k3:e}) is not the default scene's case order")));
                }
                peer_j.push(num(2));
            }
            let reference = reference_of(&cases)?;
            let peer_dj = reference.iter().zip(&peer_j).filter(|(r, _)| r.status.has_objective()).map(|(r, j)| (r.j_vol - j).abs()).fold(0.0f64, f64::max);
            rows.push(measure("numba RK4 dt 2e-5, 6 cycles (1 core)", &text, &cases, &reference, Some(peer_dj))?);
        }
    }
    // SciPy solve_ivp LSODA (rtol 1e-8, 6 cycles).
    let scipy = opt.dir.join("valve_sweep_scipy.py");
    if !scipy.exists() {
        notes.push(format!("SciPy baseline skipped: {} not found", scipy.display()));
    } else if !python_has("scipy") {
        notes.push("SciPy baseline skipped: python3 has no scipy".into());
    } else if opt.scipy_cases > 0 {
        let k = opt.scipy_cases.min(n);
        say(&format!("peer: SciPy LSODA on {k} cases (limit {} s)", opt.timeout_s));
        let (text, done) = run_limited(Command::new("python3").arg(&scipy).args(["--sample", &k.to_string()]), opt.timeout_s)?;
        if !done {
            notes.push(format!("SciPy baseline ({k} cases) stopped by the {} s limit: slower than {:.1} s a case", opt.timeout_s, opt.timeout_s as f64 / k as f64));
        } else {
            let cases = cases_of(&numpy_sample(n, k)?);
            let reference = reference_of(&cases)?;
            rows.push(measure("SciPy solve_ivp LSODA rtol 1e-8, 6 cycles (1 core)", &text, &cases, &reference, None)?);
        }
    }
    if !python_has("diffrax") {
        notes.push("JAX/diffrax baseline skipped: python3 has no jax/diffrax".into());
    }
    Ok((rows, notes))
}

#[cfg(test)]
mod tests {
    #[test]
    fn seconds_per_case_reads_the_baselines_lines() {
        let t = "numba RK4 dt=2e-05 cycles=6: 200 cases in 12.35 s = 16.2 cases/s\nbest: k2=...";
        assert!((super::seconds_per_case(t).unwrap() - 12.35 / 200.0).abs() < 1e-12);
        let t = "scipy LSODA rtol=1e-08 cycles=6: 5 cases in 520.10 s = 0.01 cases/s";
        assert!((super::seconds_per_case(t).unwrap() - 104.02).abs() < 1e-9);
        assert_eq!(super::seconds_per_case("nothing"), None);
    }
}
