//! `softsweep fit`.

use crate::error::Error;
use clap::Subcommand;
use std::path::PathBuf;

#[derive(Subcommand)]
pub enum FitCmd {
    /// Least-squares polynomial P = sum c_n (V - 1)^n; prints the residual per order, the
    /// selected order, monotonicity and a TOML snippet for a scene.
    Accumulator {
        /// CSV with a header: a volume-coefficient column (V = volume / Vref) and a pressure column.
        data: PathBuf,
        /// Volume column name (default: the first starting with `v`).
        #[arg(long)]
        volume_column: Option<String>,
        /// Pressure column name (default: the first starting with `p`).
        #[arg(long)]
        pressure_column: Option<String>,
        /// Pressure unit: Pa, kPa, 100kPa, bar, MPa, psi (or in the header: `pressure [kPa]`).
        #[arg(long)]
        unit: Option<String>,
        /// Relative residual change below which the order stops rising (eq. 5).
        #[arg(long, default_value_t = 0.025, value_parser = super::args::open_fraction)]
        threshold: f64,
        /// Highest order tried.
        #[arg(long, default_value_t = 8, value_parser = super::args::order)]
        max_order: usize,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Least-squares K of q = K sgn(dP) sqrt|dP| from time, pressure drop and flow (or piston
    /// position with --piston-area); prints K, the orifice area (eq. 8) and the fit error.
    Valve {
        /// CSV with a header: `time` (s), `dp` (pressure drop), `flow` (m^3/s) or `position` (m), optional `segment`.
        data: PathBuf,
        /// Pressure unit of dp (or in the header: `dp [kPa]`).
        #[arg(long)]
        unit: Option<String>,
        /// Piston area in m^2 (with a position column).
        #[arg(long, value_parser = super::args::positive)]
        piston_area: Option<f64>,
        /// Zero-phase 4th-order Butterworth low-pass cutoff in Hz (seed: 10).
        #[arg(long, value_parser = super::args::positive)]
        filter_hz: Option<f64>,
        /// Fraction of each stroke dropped at its start (seed: 1/3).
        #[arg(long, default_value_t = 1.0 / 3.0, value_parser = super::args::fraction)]
        trim: f64,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
}

/// Run the command.
pub fn run(what: FitCmd) -> Result<(), Error> {
    match what {
        FitCmd::Accumulator { data, volume_column, pressure_column, unit, threshold, max_order, json } => {
                let t = crate::fit::Table::read(&data)?;
                let f = crate::fit::accumulator::fit(&t, &crate::fit::accumulator::AccumulatorFitOptions { volume_column, pressure_column, unit, threshold, max_order })?;
                if json {
                    say!("{}", serde_json::to_string_pretty(&f).unwrap_or_default());
                } else {
                    say!("{}: {} points, V in [{}, {}], pressure in {}", data.display(), f.points, f.v_range.0, f.v_range.1, f.unit);
                    for o in &f.orders {
                        say!("  order {}: res {:.4e} {}{}", o.order, o.residual, o.change.map(|e| format!("e {:.2} %", 100.0 * e)).unwrap_or_default(), if o.order == f.selected { "  <- selected" } else { "" });
                    }
                    say!("monotone over the data: {}", if f.monotone { "yes" } else { "NO (dP/dV <= 0 somewhere: the model's equilibria may not be unique)" });
                    say!("{}", f.toml().trim_end_matches('\n'));
                }
            }
        FitCmd::Valve { data, unit, piston_area, filter_hz, trim, json } => {
                let t = crate::fit::Table::read(&data)?;
                let o = crate::fit::valve::ValveFitOptions { unit, piston_area, filter_hz, trim, ..Default::default() };
                let f = crate::fit::valve::fit(&t, &o)?;
                if json {
                    say!("{}", serde_json::to_string_pretty(&f).unwrap_or_default());
                } else {
                    say!(
                        "{}: K = {:.5e} m^3 Pa^-1/2 s^-1, orifice area {:.5e} m^2 (Cd {}, rho {}), relative RMS residual {:.2} % over {} samples of {} strokes",
                        data.display(), f.k, f.area, o.cd, o.rho, 100.0 * f.relative_rms, f.samples, f.strokes
                    );
                    say!("[[valves]]\nk = {:.6e}", f.k);
                }
            }
    }
    Ok(())
}
