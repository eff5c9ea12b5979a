//! Valve coefficient from bench data (seed 000 Sec. III-B): the pressure drop across the
//! flow restrictor and either the flow or the piston position of the linear actuator that
//! pushes the fluid, over a cascade of voltage steps. As in the seed: an optional zero-phase
//! 4th-order Butterworth low-pass (seed: 10 Hz), segmentation into strokes, the first third of
//! each stroke's length dropped as acceleration transient, the flow from a noise-robust
//! derivative of the position (local linear regression over a window), and the least-squares
//! K of the signed square-root law q = K sgn(dP) sqrt(|dP|) (eq. 7); its equivalent orifice
//! area by eq. 8.

use super::{err, Table};
use crate::error::Error;

/// Options of `softsweep fit valve`.
#[derive(Debug, Clone)]
pub struct ValveFitOptions {
    /// Pressure unit of the pressure-drop column (else from its header).
    pub unit: Option<String>,
    /// Piston area in m^2 (needed with a position column; flow = area x velocity).
    pub piston_area: Option<f64>,
    /// Low-pass cutoff in Hz (None: no filter).
    pub filter_hz: Option<f64>,
    /// Fraction of each stroke dropped at its start (seed: 1/3).
    pub trim: f64,
    /// Half-width in samples of the differentiation window.
    pub window: usize,
    /// Discharge coefficient and density for the equivalent area (eq. 8).
    pub cd: f64,
    /// Fluid density, kg/m^3.
    pub rho: f64,
}

impl Default for ValveFitOptions {
    fn default() -> Self {
        ValveFitOptions {
            unit: None,
            piston_area: None,
            filter_hz: None,
            trim: 1.0 / 3.0,
            window: 5,
            cd: crate::models::robot::constants::CD,
            rho: crate::models::robot::constants::RHO_WATER,
        }
    }
}

/// Result of a valve fit.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ValveFit {
    /// Valve coefficient K in m^3 Pa^-1/2 s^-1.
    pub k: f64,
    /// Equivalent orifice area in m^2 (eq. 8 with cd, rho).
    pub area: f64,
    /// RMS of q - K sgn(dP) sqrt|dP| relative to the RMS flow, over the samples used.
    pub relative_rms: f64,
    /// Samples used (after trimming).
    pub samples: usize,
    /// Strokes found.
    pub strokes: usize,
}

/// One biquad section (direct form II transposed).
#[derive(Debug, Clone, Copy)]
struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
}

impl Biquad {
    fn run(&self, x: &[f64]) -> Vec<f64> {
        let (mut z1, mut z2) = (0.0, 0.0);
        x.iter()
            .map(|&v| {
                let y = self.b[0] * v + z1;
                z1 = self.b[1] * v - self.a[0] * y + z2;
                z2 = self.b[2] * v - self.a[1] * y;
                y
            })
            .collect()
    }
}

/// 4th-order Butterworth low-pass at `fc` for sample rate `fs` as two biquads (bilinear
/// transform with prewarping; section Qs 1/(2 cos(pi/8)) and 1/(2 cos(3 pi/8))).
fn butterworth4(fc: f64, fs: f64) -> [Biquad; 2] {
    let k = (std::f64::consts::PI * fc / fs).tan();
    [std::f64::consts::PI / 8.0, 3.0 * std::f64::consts::PI / 8.0].map(|a| {
        let q = 1.0 / (2.0 * a.cos());
        let norm = 1.0 / (1.0 + k / q + k * k);
        let b0 = k * k * norm;
        Biquad { b: [b0, 2.0 * b0, b0], a: [2.0 * (k * k - 1.0) * norm, (1.0 - k / q + k * k) * norm] }
    })
}

/// Zero-phase filtering: forward and backward through the cascade, with odd reflection of
/// 3 x 4 x (samples per cutoff period) at both ends to settle the edges.
pub fn filtfilt(x: &[f64], fc: f64, fs: f64) -> Vec<f64> {
    let n = x.len();
    if n < 4 {
        return x.to_vec();
    }
    let pad = ((12.0 * fs / fc).ceil() as usize).min(n - 1);
    let mut ext = Vec::with_capacity(n + 2 * pad);
    for i in (1..=pad).rev() {
        ext.push(2.0 * x[0] - x[i]);
    }
    ext.extend_from_slice(x);
    for i in 1..=pad {
        ext.push(2.0 * x[n - 1] - x[n - 1 - i]);
    }
    let f = butterworth4(fc, fs);
    let mut y = f[1].run(&f[0].run(&ext));
    y.reverse();
    let mut y = f[1].run(&f[0].run(&y));
    y.reverse();
    y[pad..pad + n].to_vec()
}

/// Derivative by local linear regression over +-w samples (the slope of the least-squares
/// line; shortened at the ends).
pub fn derivative(t: &[f64], y: &[f64], w: usize) -> Vec<f64> {
    let n = t.len();
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(w), (i + w + 1).min(n));
            let m = (b - a) as f64;
            let tm = t[a..b].iter().sum::<f64>() / m;
            let ym = y[a..b].iter().sum::<f64>() / m;
            let (mut sxy, mut sxx) = (0.0, 0.0);
            for k in a..b {
                sxy += (t[k] - tm) * (y[k] - ym);
                sxx += (t[k] - tm) * (t[k] - tm);
            }
            if sxx > 0.0 {
                sxy / sxx
            } else {
                0.0
            }
        })
        .collect()
}

/// Fit a table: columns `time` (s), a pressure drop (`dp...` / `pressure...`), and `flow`
/// (m^3/s) or `position` (m, with `piston_area`); an optional `segment` (or `step`) column
/// numbers the strokes, else a stroke is a run of samples whose pressure drop keeps its sign.
pub fn fit(t: &Table, opt: &ValveFitOptions) -> Result<ValveFit, Error> {
    if !(0.0..1.0).contains(&opt.trim) {
        return Err(Error::Override { arg: format!("--trim {}", opt.trim), message: "expected a fraction in [0, 1)".into() });
    }
    let (tk, _) = t.column(None, &["t"], "time")?;
    let (dk, unit_h) = t.column(None, &["dp", "delta", "pressure"], "pressure-drop")?;
    let (_, scale) = super::pressure_scale(&t.file, opt.unit.as_deref(), unit_h.as_deref())?;
    let flow_col = t.column(None, &["flow", "q"], "flow").ok();
    let pos_col = t.column(None, &["pos", "x"], "position").ok();
    let seg_col = t.column(None, &["seg", "step"], "segment").ok();
    let n = t.cols[tk].len();
    if n < 4 * opt.window.max(2) {
        return Err(err(&t.file, t.lines.last().copied(), format!("{n} samples; at least {} are needed", 4 * opt.window.max(2))));
    }
    let time = &t.cols[tk];
    if let Some(k) = (1..n).find(|&k| time[k] <= time[k - 1]) {
        return Err(err(&t.file, Some(t.lines[k]), format!("time {} does not increase (previous {})", time[k], time[k - 1])));
    }
    let fs = (n - 1) as f64 / (time[n - 1] - time[0]);
    let filt = |v: &[f64]| match opt.filter_hz {
        Some(fc) if fc > 0.0 && fc < fs / 2.0 => Ok(filtfilt(v, fc, fs)),
        Some(fc) => Err(err(&t.file, None, format!("--filter-hz {fc}: expected 0 < cutoff < half the sample rate ({:.3} Hz)", fs / 2.0))),
        None => Ok(v.to_vec()),
    };
    let dp_pa: Vec<f64> = t.cols[dk].iter().map(|v| v * scale).collect();
    if let Some(k) = dp_pa.iter().position(|v| !v.is_finite()) {
        return Err(err(&t.file, Some(t.lines[k]), format!("column `{}`: {} does not fit in a floating-point number once converted to Pa", t.names[dk], super::num(t.cols[dk][k]))));
    }
    let dp: Vec<f64> = filt(&dp_pa)?;
    let (q, from_position) = match (flow_col, pos_col.clone()) {
        (Some((fk, _)), _) => (filt(&t.cols[fk])?, false),
        (None, Some((pk, _))) => {
            let a = opt.piston_area.ok_or_else(|| err(&t.file, None, format!("column `{}` is a piston position: give --piston-area (m^2)", t.names[pk])))?;
            if !(a > 0.0) {
                return Err(err(&t.file, None, format!("--piston-area {a}: expected > 0")));
            }
            let x = filt(&t.cols[pk])?;
            (derivative(time, &x, opt.window).into_iter().map(|v| v * a).collect(), true)
        }
        (None, None) => {
            return Err(err(&t.file, None, format!("no flow column (`flow`, `q`) and no position column (`position`, `x`): the header has {}", t.names.join(", "))))
        }
    };
    if dp.iter().all(|v| *v == dp[0]) {
        return Err(err(&t.file, Some(t.lines[0]), format!("column `{}` is constant: no pressure drop to fit against", t.names[dk])));
    }
    // Strokes: by the segment column, else by the sign of the pressure drop.
    let key: Vec<i64> = match seg_col {
        Some((sk, _)) => t.cols[sk].iter().map(|v| *v as i64).collect(),
        None => dp.iter().map(|v| if *v > 0.0 { 1 } else if *v < 0.0 { -1 } else { 0 }).collect(),
    };
    let mut strokes: Vec<(usize, usize)> = vec![];
    let mut s = 0;
    for k in 1..=n {
        if k == n || key[k] != key[s] {
            strokes.push((s, k));
            s = k;
        }
    }
    // Drop the first third of each stroke: by travelled length for position data (the
    // seed's "first third of the stroke length"), by time otherwise.
    let (mut sqs, mut sq, mut qq, mut used) = (0.0, 0.0, 0.0, vec![]);
    let pos = pos_col.map(|(pk, _)| &t.cols[pk]);
    for &(a, b) in &strokes {
        if b - a < 3 {
            continue;
        }
        let start = match (from_position, pos) {
            (true, Some(x)) => {
                let len = (x[b - 1] - x[a]).abs();
                (a..b).find(|&k| (x[k] - x[a]).abs() >= opt.trim * len).unwrap_or(b)
            }
            _ => a + ((b - a) as f64 * opt.trim).ceil() as usize,
        };
        // Stay clear of the derivative window at the stroke's end.
        let end = if from_position { b.saturating_sub(opt.window).max(start) } else { b };
        for k in start..end {
            let s = dp[k].signum() * dp[k].abs().sqrt();
            sqs += s * s;
            sq += s * q[k];
            qq += q[k] * q[k];
            used.push(k);
        }
    }
    if used.len() < 3 || !(sqs > 0.0) {
        return Err(err(&t.file, None, format!("{} usable samples after trimming {:.0} % of each of {} strokes", used.len(), 100.0 * opt.trim, strokes.len())));
    }
    let k = sq / sqs;
    if !(k.is_finite() && sqs.is_finite() && qq.is_finite()) {
        return Err(err(&t.file, None, format!("the least-squares sums overflow (K = {k}): the pressure drops or flows are out of floating-point range; check their units")));
    }
    if !(k > 0.0) {
        return Err(err(
            &t.file,
            None,
            format!("the least-squares K is {} (not > 0): the flow runs against the pressure drop; a valve's K is positive, so check the signs of the flow and pressure-drop columns", super::num(k)),
        ));
    }
    let rss: f64 = used.iter().map(|&i| (q[i] - k * dp[i].signum() * dp[i].abs().sqrt()).powi(2)).sum();
    let relative_rms = (rss / qq.max(f64::MIN_POSITIVE)).sqrt();
    if !relative_rms.is_finite() {
        return Err(err(&t.file, None, format!("the fit's residual is not finite (K = {k}): the data are out of floating-point range; check their units")));
    }
    Ok(ValveFit { k, area: crate::models::robot::constants::area_from_k(k, opt.cd, opt.rho), relative_rms, samples: used.len(), strokes: strokes.len() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn butterworth_passes_dc_and_halves_power_at_the_cutoff() {
        let fs = 1000.0;
        let f = butterworth4(10.0, fs);
        // DC gain 1.
        for b in f {
            assert!(((b.b[0] + b.b[1] + b.b[2]) / (1.0 + b.a[0] + b.a[1]) - 1.0).abs() < 1e-12);
        }
        // A sine at the cutoff through filtfilt: |H|^2 twice = 1/4 of the amplitude squared... amplitude 1/2.
        let x: Vec<f64> = (0..20000).map(|i| (2.0 * std::f64::consts::PI * 10.0 * i as f64 / fs).sin()).collect();
        let y = filtfilt(&x, 10.0, fs);
        let amp = y[5000..15000].iter().cloned().fold(0.0f64, |a, v| a.max(v.abs()));
        assert!((amp - 0.5).abs() < 0.01, "filtfilt gain at the cutoff {amp}");
        // Zero phase: the filtered sine peaks where the input does.
        let (i_in, i_out) = ((5000..5100).max_by(|&a, &b| x[a].total_cmp(&x[b])).unwrap(), (5000..5100).max_by(|&a, &b| y[a].total_cmp(&y[b])).unwrap());
        assert!(i_in.abs_diff(i_out) <= 1);
    }

    #[test]
    fn a_negative_k_is_refused() {
        // Flow against the pressure drop (a sign slip in the data): the least-squares K is
        // -2e-9 and no valve has it.
        let mut text = "time,dp [Pa],flow\n".to_string();
        for i in 0..200 {
            let dp = if (i / 50) % 2 == 0 { 4.0e4 } else { -2.5e4 };
            text += &format!("{},{dp},{}\n", i as f64 * 0.01, -2e-9 * f64::signum(dp) * f64::abs(dp).sqrt());
        }
        let t = crate::fit::Table::parse(&text, "neg.csv").unwrap();
        let e = fit(&t, &ValveFitOptions::default()).unwrap_err().to_string();
        assert!(e.contains("neg.csv") && e.contains("K is -") && e.contains("not > 0"), "{e}");
    }

    #[test]
    fn derivative_of_a_line_is_its_slope() {
        let t: Vec<f64> = (0..50).map(|i| i as f64 * 0.01).collect();
        let y: Vec<f64> = t.iter().map(|t| 3.0 * t + 1.0).collect();
        assert!(derivative(&t, &y, 4).iter().all(|d| (d - 3.0).abs() < 1e-9));
    }
}
