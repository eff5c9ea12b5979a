//! Progress of a run: a bar with rate and ETA on a terminal (indicatif), plain lines every 2 s
//! when stderr is not a terminal, nothing with --quiet.

/// Progress: a bar with rate and ETA on a terminal (indicatif), plain lines every 2 s when
/// stderr is not a terminal, nothing with --quiet.
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
    /// When the last plain line was printed, and for how many cases.
    plain: Option<std::sync::Mutex<(std::time::Instant, u64)>>,
    t0: std::time::Instant,
    n: u64,
}

impl Progress {
    /// A reporter for `n` cases (silent with `quiet`).
    pub fn new(n: u64, quiet: bool) -> Self {
        use std::io::IsTerminal;
        let t0 = std::time::Instant::now();
        if quiet {
            return Progress { bar: None, plain: None, t0, n };
        }
        if std::io::stderr().is_terminal() {
            let bar = indicatif::ProgressBar::new(n);
            if let Ok(style) =
                indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} cases  {per_sec}  ETA {eta}  {elapsed}")
            {
                bar.set_style(style);
            }
            Progress { bar: Some(bar), plain: None, t0, n }
        } else {
            Progress { bar: None, plain: Some(std::sync::Mutex::new((t0, u64::MAX))), t0, n }
        }
    }
    /// `done` cases finished.
    pub fn update(&self, done: u64) {
        if let Some(b) = &self.bar {
            b.set_position(done);
        } else if let Some(p) = &self.plain {
            if let Ok(mut last) = p.lock() {
                if last.1 != done && (last.0.elapsed().as_secs_f64() >= 2.0 || done == self.n) {
                    *last = (std::time::Instant::now(), done);
                    let el = self.t0.elapsed().as_secs_f64();
                    eprintln!("softsweep: {done}/{} cases, {:.0} cases/s, {el:.1} s", self.n, done as f64 / el.max(1e-9));
                }
            }
        }
    }
    /// Clear the bar.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

