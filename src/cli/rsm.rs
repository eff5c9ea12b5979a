//! `softsweep rsm`.

use crate::error::Error;
use crate::studies::rsm::analysis::ModelChoice;
use crate::studies::rsm::ols::Order;
use crate::studies::rsm::report::g;
use crate::studies::rsm::{study, GoalArg, Request};
use std::path::PathBuf;

#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// A run folder of a design (results.csv + summary.json) or a CSV file (then --factors).
    source: PathBuf,
    /// Response column to fit (repeatable; responses named by goals are fitted too).
    #[arg(long = "response", value_name = "COLUMN")]
    responses: Vec<String>,
    /// Model: auto (the sequential table's suggestion), linear, 2fi, quadratic or cubic.
    #[arg(long, default_value = "auto")]
    model: String,
    /// A polynomial of this degree (1 to 10) in the one factor (seed 002's regressions);
    /// replaces --model. It needs more distinct factor values than the degree.
    #[arg(long, value_parser = degree)]
    degree: Option<usize>,
    /// Factor columns, comma-separated (default: the design's factors), each NAME, NAME:log,
    /// NAME=LOW..HIGH or NAME=LOW..HIGH:log: the values at coded -1 and +1 (Design-Expert's
    /// low and high actual values) and the coding, in X (`:linear`, the default) or in ln X
    /// (`:log`). Without a range the coding is the design's (summary.json, or the
    /// `softsweep design` sidecar beside the CSV), else the column's smallest to largest value.
    #[arg(long, value_delimiter = ',', value_name = "NAME[=LOW..HIGH][:log]")]
    factors: Vec<String>,
    /// Maximise this response (repeatable; with several goals, their overall desirability).
    #[arg(long, value_name = "COLUMN")]
    maximize: Vec<String>,
    /// Minimise this response.
    #[arg(long, value_name = "COLUMN")]
    minimize: Vec<String>,
    /// Bring this response to a target: COLUMN=VALUE.
    #[arg(long, value_name = "COLUMN=VALUE")]
    target: Vec<String>,
    /// Derringer-Suich goals ([[goal]] tables: response, goal, lower, upper, target, weight,
    /// weight_upper, importance).
    #[arg(long, value_name = "FILE.toml")]
    desirability: Option<PathBuf>,
    /// Fit rows of this status too (repeatable; by default only `ok` rows are fitted, the
    /// others are left out and counted).
    #[arg(long = "keep-status", value_name = "STATUS")]
    keep_status: Vec<String>,
    /// Seed of the random Nelder-Mead starts.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output folder (default: <run folder>/rsm, or rsm/ beside a CSV).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Highest `--degree`: a one-factor polynomial of higher degree is ill-conditioned in coded
/// units and beyond what response-surface practice fits (Design-Expert stops at 6).
pub const MAX_DEGREE: usize = 10;

fn degree(s: &str) -> Result<usize, String> {
    match s.trim().parse::<u128>() {
        Ok(d) if (1..=MAX_DEGREE as u128).contains(&d) => Ok(d as usize),
        _ => Err(format!("expected a whole number in 1..={MAX_DEGREE}, got `{s}`")),
    }
}

/// Run the command.
pub fn run(a: Args) -> Result<(), Error> {
    let model = match a.degree {
        Some(d) => ModelChoice::Poly(d),
        None if a.model == "auto" => ModelChoice::Auto,
        None => ModelChoice::Order(Order::parse(&a.model).filter(|o| *o != Order::Mean).ok_or_else(|| Error::Override {
            arg: format!("--model {}", a.model),
            message: "expected auto, linear, 2fi, quadratic or cubic".into(),
        })?),
    };
    let mut goals: Vec<GoalArg> = a.maximize.iter().map(|r| GoalArg::Maximize(r.clone())).chain(a.minimize.iter().map(|r| GoalArg::Minimize(r.clone()))).collect();
    for t in &a.target {
        let (r, v) = t.split_once('=').ok_or_else(|| Error::Override { arg: format!("--target {t}"), message: "expected COLUMN=VALUE".into() })?;
        let v: f64 = v.trim().parse().map_err(|_| Error::Override { arg: format!("--target {t}"), message: format!("expected a number after `=`, got `{v}`") })?;
        goals.push(GoalArg::Target(r.trim().to_string(), v));
    }
    let out = a.out.clone().unwrap_or_else(|| if a.source.is_dir() { a.source.join("rsm") } else { a.source.parent().unwrap_or(std::path::Path::new(".")).join("rsm") });
    let req = Request { source: a.source.clone(), responses: a.responses.clone(), model, factors: a.factors.clone(), goals, desirability: a.desirability.clone(), accept_status: a.keep_status.clone(), seed: a.seed, out: out.clone() };
    let s = study(&req)?;
    say!(
        "softsweep rsm: {} rows, factors {}",
        s.data.rows.len(),
        s.data.factors.iter().map(|f| format!("{} = {} ({}{}..{}, from {})", f.label, f.name, if f.log { "ln " } else { "" }, g(f.low), g(f.high), f.coding_from)).collect::<Vec<_>>().join(", ")
    );
    for (f, n) in &s.data.edited {
        say!("  note: {n} rows of `{f}` differ from their coded column x_{f}: their (edited) `{f}` values are fitted");
    }
    for an in &s.analyses {
        let st = |k: &str| an.statistics.get(k).copied().unwrap_or(f64::NAN);
        say!(
            "{}: {} model{}, R2 {}, adj {}, pred {}, n {}{}",
            an.response,
            an.model,
            if an.sequential.is_empty() { String::new() } else { format!(" ({} suggested)", an.suggested.map(|o| o.as_str()).unwrap_or("none")) },
            g(st("r2")),
            g(st("r2_adj")),
            g(st("r2_pred")),
            an.n,
            if an.left_out.is_empty() { String::new() } else { format!(", left out {:?}", an.left_out) }
        );
        for n in &an.notes {
            say!("  note: {n}");
        }
    }
    if let Some(o) = &s.optimum {
        let at: Vec<String> = s.data.factors.iter().zip(&o.actual).map(|(f, v)| format!("{} = {}", f.name, g(*v))).collect();
        say!("optimum ({}): {} -> {}", o.aim, at.join(", "), g(o.score));
    }
    say!("wrote {} files to {}", s.files.len(), out.display());
    Ok(())
}
