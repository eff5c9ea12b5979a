//! Response surfaces (`softsweep rsm`): least-squares fits of responses in coded factors
//! ([`ols`]), their model comparison, ANOVA and coefficients ([`analysis`]), optima and
//! desirability ([`optimize`]), and the report ([`report`]): rsm.md, rsm.json,
//! coefficients.csv, anova.csv and surface plots. The data is a run folder of a design (its
//! summary.json names the factors and their coding) or any CSV with `--factors` ([`data`]).
//! Conventions are Design-Expert's and statsmodels' (`docs/RSM.md`).

pub mod analysis;
pub mod data;
pub mod ols;
pub mod optimize;
pub mod report;

use crate::error::{Error, SceneError};
use crate::output::fmt_f64;
use analysis::{analyse, Analysis, ModelChoice};
use data::Data;
use optimize::{Aim, Criterion, Goal, Optimum};
use std::path::{Path, PathBuf};

/// A goal given on the command line.
#[derive(Debug, Clone, PartialEq)]
pub enum GoalArg {
    /// `--maximize r`.
    Maximize(String),
    /// `--minimize r`.
    Minimize(String),
    /// `--target r=v`.
    Target(String, f64),
}

impl GoalArg {
    fn response(&self) -> &str {
        match self {
            GoalArg::Maximize(r) | GoalArg::Minimize(r) | GoalArg::Target(r, _) => r,
        }
    }
    /// The goal as the command line gives it.
    fn flag(&self) -> String {
        match self {
            GoalArg::Maximize(r) => format!("--maximize {r}"),
            GoalArg::Minimize(r) => format!("--minimize {r}"),
            GoalArg::Target(r, v) => format!("--target {r}={v}"),
        }
    }
}

/// What `softsweep rsm` is asked.
#[derive(Debug, Clone)]
pub struct Request {
    /// Run folder or CSV.
    pub source: PathBuf,
    /// Responses to fit (goal responses are added).
    pub responses: Vec<String>,
    /// Model.
    pub model: ModelChoice,
    /// Factor columns (default: the design's).
    pub factors: Vec<String>,
    /// Goals from the command line.
    pub goals: Vec<GoalArg>,
    /// Desirability file.
    pub desirability: Option<PathBuf>,
    /// Statuses whose rows are fitted besides `ok`.
    pub accept_status: Vec<String>,
    /// Seed of the random Nelder-Mead starts.
    pub seed: u64,
    /// Output folder.
    pub out: PathBuf,
}

/// The outcome of `softsweep rsm`.
#[derive(Debug, Clone)]
pub struct Study {
    /// The data.
    pub data: Data,
    /// One analysis per response.
    pub analyses: Vec<Analysis>,
    /// The optimum, when a goal was given.
    pub optimum: Option<Optimum>,
    /// Files written (names in `out`).
    pub files: Vec<String>,
}

/// One goal of a desirability file.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct GoalFile {
    response: String,
    goal: Goal,
    lower: Option<f64>,
    upper: Option<f64>,
    target: Option<f64>,
    weight: Option<f64>,
    weight_upper: Option<f64>,
    importance: Option<f64>,
}

#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct DesirabilityFile {
    goal: Vec<GoalFile>,
}

/// Observed (min, max) of a response.
fn observed(y: &[f64]) -> (f64, f64) {
    y.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)))
}

/// Read a desirability file (`[[goal]]` tables).
fn load_desirability(path: &Path) -> Result<(String, DesirabilityFile), Error> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io { file: file.clone(), source })?;
    let df: DesirabilityFile = crate::scene::parse_toml(&text, &file)?;
    if df.goal.is_empty() {
        return Err(Error::Scene(SceneError::Invalid { file, key: "goal".into(), message: "expected at least one [[goal]]".into() }));
    }
    Ok((file, df))
}

/// Criteria of a desirability file; L and U default to the smallest and largest observed
/// values, weights to 1 and importance to 3 (Design-Expert's defaults).
fn criteria(file: &str, df: &DesirabilityFile, observed_of: &dyn Fn(&str) -> Option<(f64, f64)>) -> Result<Vec<Criterion>, Error> {
    let mut out = vec![];
    for (i, g) in df.goal.iter().enumerate() {
        let inv = |k: &str, m: String| Error::Scene(SceneError::Invalid { file: file.to_string(), key: format!("goal[{}].{k}", i + 1), message: m });
        if let Some(j) = df.goal[..i].iter().position(|h| h.response == g.response) {
            return Err(inv("response", format!("`{}` already has a goal in goal[{}]: give one goal per response", g.response, j + 1)));
        }
        let (lo, hi) = observed_of(&g.response).ok_or_else(|| inv("response", format!("no fitted response `{}` with values", g.response)))?;
        let c = Criterion {
            response: g.response.clone(),
            goal: g.goal,
            lower: g.lower.unwrap_or(lo),
            upper: g.upper.unwrap_or(hi),
            target: g.target,
            weight: g.weight.unwrap_or(1.0),
            weight_upper: g.weight_upper.unwrap_or(g.weight.unwrap_or(1.0)),
            importance: g.importance.unwrap_or(3.0),
        };
        check_criterion(&c).map_err(|(k, m)| inv(k, m))?;
        out.push(c);
    }
    Ok(out)
}

fn check_criterion(c: &Criterion) -> Result<(), (&'static str, String)> {
    if !(c.lower.is_finite() && c.upper.is_finite() && c.upper > c.lower) {
        return Err(("upper", format!("expected lower < upper, got lower = {} and upper = {}", fmt_f64(c.lower), fmt_f64(c.upper))));
    }
    for (k, v) in [("weight", c.weight), ("weight_upper", c.weight_upper)] {
        if !(v.is_finite() && v > 0.0) {
            return Err((k, format!("expected a positive number, got {}", fmt_f64(v))));
        }
    }
    if !(c.importance.is_finite() && (1.0..=5.0).contains(&c.importance)) {
        return Err(("importance", format!("expected 1 to 5 (Design-Expert's + to +++++), got {}", fmt_f64(c.importance))));
    }
    match (c.goal, c.target) {
        (Goal::Target, None) => return Err(("target", "goal = \"target\" needs `target`".into())),
        (Goal::Target, Some(t)) if !(c.lower..=c.upper).contains(&t) => {
            return Err(("target", format!("expected a target within [lower, upper] = [{}, {}], got {}", fmt_f64(c.lower), fmt_f64(c.upper), fmt_f64(t))))
        }
        (g, Some(_)) if g != Goal::Target => return Err(("target", "a target is only for goal = \"target\"".into())),
        _ => {}
    }
    Ok(())
}

/// Fit, analyse, optimise and write the report.
pub fn study(req: &Request) -> Result<Study, Error> {
    if req.desirability.is_some() && !req.goals.is_empty() {
        return Err(Error::Override { arg: "--desirability".into(), message: "give goals either on the command line or in the desirability file, not both".into() });
    }
    // One goal per response: `--maximize y --minimize y` (or the same goal twice) is refused.
    for (i, g) in req.goals.iter().enumerate() {
        if let Some(h) = req.goals[..i].iter().find(|h| h.response() == g.response()) {
            return Err(Error::Override { arg: format!("{} {}", h.flag(), g.flag()), message: format!("two goals for the response `{}`: give one goal per response", g.response()) });
        }
    }
    let data = Data::read(&req.source, &req.factors)?;
    let dfile = req.desirability.as_deref().map(load_desirability).transpose()?;
    let mut responses: Vec<String> = req.responses.clone();
    let goal_responses = req.goals.iter().map(|g| g.response().to_string()).chain(dfile.iter().flat_map(|(_, d)| d.goal.iter().map(|g| g.response.clone())));
    for r in goal_responses.collect::<Vec<_>>() {
        if !responses.contains(&r) {
            responses.push(r);
        }
    }
    if responses.is_empty() {
        return Err(Error::Override { arg: "--response".into(), message: "name at least one response column to fit".into() });
    }
    let mut analyses = vec![];
    let mut ys = vec![];
    for r in &responses {
        let (keep, y, left) = data.response_with(r, &req.accept_status)?;
        let x: Vec<Vec<f64>> = keep.iter().map(|&i| data.x[i].clone()).collect();
        let a = analyse(r, &data.factors, &x, &y, left, req.model).map_err(|m| Error::Data { file: data.source.clone(), line: None, message: format!("response `{r}`: {m}") })?;
        analyses.push(a);
        ys.push(y);
    }
    let observed_of = |r: &str| responses.iter().position(|x| x == r).map(|i| observed(&ys[i]));
    let aim = if let Some((file, df)) = &dfile {
        Some(Aim::Desirability(criteria(file, df, &observed_of)?))
    } else {
        match req.goals.as_slice() {
            [] => None,
            [GoalArg::Maximize(r)] => Some(Aim::Single { response: r.clone(), maximize: true }),
            [GoalArg::Minimize(r)] => Some(Aim::Single { response: r.clone(), maximize: false }),
            goals => {
                let mut cs = vec![];
                for g in goals {
                    let (lo, hi) = observed_of(g.response()).expect("fitted above");
                    let (goal, target) = match g {
                        GoalArg::Maximize(_) => (Goal::Maximize, None),
                        GoalArg::Minimize(_) => (Goal::Minimize, None),
                        GoalArg::Target(_, v) => (Goal::Target, Some(*v)),
                    };
                    let c = Criterion { response: g.response().to_string(), goal, lower: lo, upper: hi, target, weight: 1.0, weight_upper: 1.0, importance: 3.0 };
                    check_criterion(&c).map_err(|(_, m)| Error::Override { arg: format!("goal for `{}`", g.response()), message: format!("{m} (L and U are the observed range)") })?;
                    cs.push(c);
                }
                Some(Aim::Desirability(cs))
            }
        }
    };
    let optimum = aim.map(|aim| {
        let fits: Vec<(&str, &ols::Fit)> = analyses.iter().map(|a| (a.response.as_str(), a.fit.as_ref().expect("fitted"))).collect();
        let names: Vec<String> = data.factors.iter().map(|f| f.name.clone()).collect();
        let decode = |i: usize, x: f64| data.factors[i].decode(x);
        let (pts, _) = crate::scene::design::distinct(data.x.clone());
        optimize::optimize(&fits, &names, &decode, &aim, &pts, req.seed)
    });
    std::fs::create_dir_all(&req.out).map_err(|source| Error::Output { path: req.out.clone(), source })?;
    let files = report::write(&req.out, &data, &analyses, optimum.as_ref(), &req.accept_status)?;
    Ok(Study { data, analyses, optimum, files })
}
