//! The pressure source u(t): square wave (seed 000: 0 / 83 kPa, 0.5 Hz, high first), sine,
//! and trapezoid with a finite rise time. A cycle is split at the input's breakpoints into
//! smooth pieces; integrators run piece by piece, so none steps across a discontinuity.

use crate::real::Real;

/// Waveform shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WaveKind {
    /// `high` for t mod period < duty * period, else `low`.
    Square,
    /// low + (high - low) (1 + sin(2 pi t / period)) / 2.
    Sine,
    /// Linear rise from low to high over `rise` s, hold to duty * period, linear fall over
    /// `rise` s, hold low.
    Trapezoid,
}

/// Which event window a piece belongs to: inflation (events t_B, t_C) or deflation (t_E, t_F).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Window {
    /// From the start of the cycle until the input starts to fall.
    Inflate,
    /// From the fall of the input to the end of the cycle.
    Deflate,
}

/// Periodic input pressure, in Pa.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Waveform {
    /// Shape.
    pub kind: WaveKind,
    /// Low level in Pa.
    pub low: f64,
    /// High level in Pa.
    pub high: f64,
    /// Period in s.
    pub period: f64,
    /// Fraction of the period spent rising and high (square, trapezoid).
    pub duty: f64,
    /// Rise (and fall) time of the trapezoid in s.
    pub rise: f64,
}

/// The input on one smooth piece in piece-local time t (0 at the piece's start):
/// u(t) = p0 + p1 (t - p2) (kind 0) or u(t) = p0 + p1 sin(p2 t + p3) (kind 1), in the model's
/// scaled pressure unit. Local time keeps f32 resolution right after every input edge, where
/// the fast transients are.
#[derive(Debug, Clone, Copy)]
pub struct Piece<T: Real> {
    /// 0 linear, 1 sine.
    pub kind: u8,
    /// Parameters (see above).
    pub p: [T; 4],
}

impl<T: Real> Piece<T> {
    /// A constant level.
    pub fn constant(u: T) -> Self {
        Piece { kind: 0, p: [u, T::zero(), T::zero(), T::zero()] }
    }
    /// u(t).
    #[inline(always)]
    pub fn u(&self, t: T) -> T {
        if self.kind == 0 {
            self.p[0] + self.p[1] * (t - self.p[2])
        } else {
            self.p[0] + self.p[1] * (self.p[2] * t + self.p[3]).sin()
        }
    }
    /// du/dt.
    #[inline(always)]
    pub fn du(&self, t: T) -> T {
        if self.kind == 0 {
            self.p[1]
        } else {
            self.p[1] * self.p[2] * (self.p[2] * t + self.p[3]).cos()
        }
    }
}

/// One smooth piece of a cycle in f64: [t0, t1] in cycle-local time, its window and input.
#[derive(Debug, Clone, Copy)]
pub struct Span {
    /// Start (cycle-local time, s).
    pub t0: f64,
    /// End.
    pub t1: f64,
    /// Event window.
    pub window: Window,
    /// Input kind (0 linear, 1 sine) and parameters in Pa.
    pub kind: u8,
    /// Parameters in Pa (see [`Piece`]).
    pub p: [f64; 3],
    /// Whether the span starts at a breakpoint where u or du/dt jumps (square and trapezoid
    /// pieces; a sine is smooth across its split).
    pub edge: bool,
    /// Whether the span is integrated in the warped time t - t0 = s^2 (crate::ode::warp).
    pub warped: bool,
}

impl Span {
    /// The input in Pa at cycle-local time t on this span.
    pub fn u_at(&self, t: f64) -> f64 {
        if self.kind == 0 {
            self.p[0] + self.p[1] * (t - self.p[2])
        } else {
            self.p[0] + self.p[1] * (self.p[2] * t).sin()
        }
    }
}

impl Waveform {
    /// Time (cycle-local) at which the deflation window begins.
    pub fn fall_time(&self) -> f64 {
        match self.kind {
            WaveKind::Square | WaveKind::Trapezoid => self.duty * self.period,
            WaveKind::Sine => 0.5 * self.period,
        }
    }

    /// u(t) in Pa at cycle-local time t (the right-continuous value at a breakpoint).
    pub fn value(&self, t: f64) -> f64 {
        let t = t.rem_euclid(self.period);
        for s in self.spans() {
            if t >= s.t0 && t < s.t1 {
                return if s.kind == 0 { s.p[0] + s.p[1] * (t - s.p[2]) } else { s.p[0] + s.p[1] * (s.p[2] * t).sin() };
            }
        }
        self.low
    }

    /// The smooth pieces of one cycle, in order, covering [0, period].
    pub fn spans(&self) -> Vec<Span> {
        let (lo, hi, p) = (self.low, self.high, self.period);
        let tf = self.fall_time();
        let lin = |t0: f64, t1: f64, w: Window, u0: f64, slope: f64| Span { t0, t1, window: w, kind: 0, p: [u0, slope, t0], edge: true, warped: false };
        match self.kind {
            WaveKind::Square => vec![lin(0.0, tf, Window::Inflate, hi, 0.0), lin(tf, p, Window::Deflate, lo, 0.0)],
            WaveKind::Sine => {
                let w = 2.0 * std::f64::consts::PI / p;
                let mid = 0.5 * (lo + hi);
                let amp = 0.5 * (hi - lo);
                vec![
                    Span { t0: 0.0, t1: tf, window: Window::Inflate, kind: 1, p: [mid, amp, w], edge: false, warped: false },
                    Span { t0: tf, t1: p, window: Window::Deflate, kind: 1, p: [mid, amp, w], edge: false, warped: false },
                ]
            }
            WaveKind::Trapezoid => {
                let r = self.rise;
                let slope = (hi - lo) / r;
                let mut v = vec![lin(0.0, r, Window::Inflate, lo, slope)];
                if tf > r {
                    v.push(lin(r, tf, Window::Inflate, hi, 0.0));
                }
                v.push(lin(tf, tf + r, Window::Deflate, hi, -slope));
                if p > tf + r {
                    v.push(lin(tf + r, p, Window::Deflate, lo, 0.0));
                }
                v
            }
        }
    }
}

/// The spans an adaptive integrator runs on: each span that starts at an edge is split into
/// its first `tau` seconds (at most half the span), integrated in the warped time
/// (crate::ode::warp: the flows after an edge are roots of the elapsed time), and the rest,
/// so that the number of spans depends on the waveform only (GPU batches share it).
/// `tau` = 0 returns the spans as they are. The input on both parts is the span's own.
pub fn warped_spans(spans: &[Span], tau: f64) -> Vec<Span> {
    let mut out = Vec::with_capacity(2 * spans.len());
    for s in spans {
        if tau > 0.0 && s.edge && s.t1 > s.t0 {
            let mid = s.t0 + tau.min(0.5 * (s.t1 - s.t0));
            out.push(Span { t1: mid, warped: true, ..*s });
            out.push(Span { t0: mid, edge: false, warped: false, ..*s });
        } else {
            out.push(*s);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_wave_is_high_first() {
        let w = Waveform { kind: WaveKind::Square, low: 0.0, high: 83e3, period: 2.0, duty: 0.5, rise: 0.0 };
        assert_eq!(w.value(0.0), 83e3);
        assert_eq!(w.value(0.999), 83e3);
        assert_eq!(w.value(1.0), 0.0);
        assert_eq!(w.value(2.5), 83e3);
        assert_eq!(w.spans().len(), 2);
    }

    #[test]
    fn trapezoid_is_continuous_at_its_breakpoints() {
        let w = Waveform { kind: WaveKind::Trapezoid, low: 1e3, high: 5e4, period: 2.0, duty: 0.5, rise: 0.1 };
        let s = w.spans();
        assert_eq!(s.len(), 4);
        for pair in s.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            let ua = a.p[0] + a.p[1] * (a.t1 - a.p[2]);
            let ub = b.p[0] + b.p[1] * (b.t0 - b.p[2]);
            assert!((ua - ub).abs() < 1e-9, "{ua} vs {ub}");
        }
        assert!((s.last().unwrap().t1 - 2.0).abs() < 1e-15);
    }

    #[test]
    fn warped_spans_split_edges_only_and_keep_the_input() {
        let sq = Waveform { kind: WaveKind::Square, low: 0.0, high: 83e3, period: 2.0, duty: 0.5, rise: 0.0 };
        let w = warped_spans(&sq.spans(), 2e-3);
        assert_eq!(w.len(), 4);
        assert!(w[0].warped && !w[1].warped && w[2].warped && !w[3].warped);
        assert_eq!((w[0].t0, w[0].t1, w[1].t0, w[1].t1), (0.0, 2e-3, 2e-3, 1.0));
        assert_eq!(w[1].u_at(0.5), sq.value(0.5));
        assert_eq!(warped_spans(&sq.spans(), 0.0).len(), 2);
        let tr = Waveform { kind: WaveKind::Trapezoid, low: 1e3, high: 5e4, period: 2.0, duty: 0.5, rise: 0.1 };
        let w = warped_spans(&tr.spans(), 2e-3);
        assert_eq!(w.len(), 8);
        assert!((w[1].u_at(0.05) - tr.value(0.05)).abs() < 1e-9);
        let sine = Waveform { kind: WaveKind::Sine, low: 0.0, high: 1e4, period: 2.0, duty: 0.5, rise: 0.0 };
        assert_eq!(warped_spans(&sine.spans(), 2e-3).len(), 2);
        // A span shorter than 2 tau is split at its middle.
        let w = warped_spans(&tr.spans(), 0.06);
        assert_eq!(w.len(), 8);
        assert_eq!((w[0].t1, w[2].t1), (0.05, 0.16));
    }
}
