//! The report of `softsweep rsm`: rsm.md (the tables in Design-Expert's layout), rsm.json
//! (everything, machine-readable), coefficients.csv, anova.csv, and figures: the fitted
//! surface over each pair of factors (the others at the optimum, or at the centre without one)
//! with the design points and the optimum marked, or the fitted curve with the data for one
//! factor.

use super::analysis::Analysis;
use super::data::Data;
use super::optimize::Optimum;
use crate::error::Error;
use crate::output::atomic::{write_atomic, write_json_atomic};
use crate::output::{file_safe, fmt_f64};
use crate::output::figure::{save, FigureFormat, Heatmap, LinePlot, Series};
use std::fmt::Write as _;
use std::path::Path;

/// A number for a person: 6 significant digits, exponent form when very small or large; blank
/// when not defined.
pub fn g(v: f64) -> String {
    if !v.is_finite() {
        return if v.is_nan() { String::new() } else { format!("{v}") };
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-4..1e6).contains(&a) {
        return format!("{v:.5e}");
    }
    let digits = (5 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A coefficient with its sign (`+0.5`, `-2`), as an equation reads.
fn signed(v: f64) -> String {
    if v >= 0.0 {
        format!("+{}", g(v))
    } else {
        g(v)
    }
}

/// A p-value as Design-Expert prints it.
fn pv(p: f64) -> String {
    if !p.is_finite() {
        String::new()
    } else if p < 1e-4 {
        "< 0.0001".into()
    } else {
        format!("{p:.4}")
    }
}

fn markdown(data: &Data, analyses: &[Analysis], optimum: Option<&Optimum>) -> String {
    let mut m = String::new();
    let _ = writeln!(m, "# Response surface: {}\n", data.source);
    if let Some(d) = &data.design {
        let _ = writeln!(
            m,
            "Design: {} ({} runs, {} distinct points evaluated).\n",
            d["kind"].as_str().unwrap_or("?"),
            d["rows"].as_u64().map(|v| v.to_string()).unwrap_or_else(|| "?".into()),
            d["points"].as_u64().map(|v| v.to_string()).unwrap_or_else(|| "?".into())
        );
        if let Some(n) = d["replicates_note"].as_str() {
            let _ = writeln!(m, "{n}.\n");
        }
    }
    let _ = writeln!(m, "| Factor | Name | Units | Low (-1) | High (+1) | Coding |\n|---|---|---|---|---|---|");
    for f in &data.factors {
        let _ = writeln!(m, "| {} | {} | {} | {} | {} | {} (from {}) |", f.label, f.name, f.unit, g(f.low), g(f.high), if f.log { "coded in ln X" } else { "coded in X" }, f.coding_from);
    }
    for (f, n) in &data.edited {
        let _ = writeln!(m, "\n{n} rows of `{f}` differ from their coded column `x_{f}`: their (edited) `{f}` values are fitted.");
    }
    for a in analyses {
        let _ = writeln!(m, "\n## Response {}\n", a.response);
        let left: Vec<String> = a.left_out.iter().map(|(k, v)| format!("{v} {k}")).collect();
        let _ = writeln!(m, "{} rows fitted{}.\n", a.n, if left.is_empty() { String::new() } else { format!("; left out (status not ok, or no value): {}", left.join(", ")) });
        if !a.sequential.is_empty() {
            let _ = writeln!(m, "### Sequential model sum of squares [Type I]\n\n| Source | Sum of Squares | df | Mean Square | F-value | p-value | |\n|---|---|---|---|---|---|---|");
            for r in &a.sequential {
                let tag = if r.aliased {
                    "Aliased"
                } else if a.suggested.is_some_and(|o| r.source.starts_with(o.label())) {
                    "Suggested"
                } else {
                    ""
                };
                let _ = writeln!(m, "| {} | {} | {} | {} | {} | {} | {} |", r.source, g(r.ss), r.df, g(r.ms), g(r.f), pv(r.p), tag);
            }
            let _ = writeln!(m, "\nSuggested model: {}.\n", a.suggestion);
            let _ = writeln!(m, "### Model summary statistics\n\n| Source | Std. Dev. | R² | Adjusted R² | Predicted R² | PRESS | |\n|---|---|---|---|---|---|---|");
            for s in &a.summaries {
                let tag = if !s.aliased.is_empty() { format!("Aliased: {}", s.aliased.join(", ")) } else { String::new() };
                let _ = writeln!(m, "| {} | {} | {} | {} | {} | {} | {} |", s.order.label(), g(s.std_dev), g(s.r2), g(s.r2_adj), g(s.r2_pred), g(s.press), tag);
            }
        }
        let _ = writeln!(m, "\n### ANOVA for the {} model (partial sum of squares, type III)\n", a.model);
        let _ = writeln!(m, "| Source | Sum of Squares | df | Mean Square | F-value | p-value | |\n|---|---|---|---|---|---|---|");
        for r in &a.anova {
            let tag = if r.p.is_finite() {
                if r.p < 0.05 {
                    "significant"
                } else {
                    "not significant"
                }
            } else {
                ""
            };
            let _ = writeln!(m, "| {} | {} | {} | {} | {} | {} | {} |", r.source, g(r.ss), r.df, g(r.ms), g(r.f), pv(r.p), tag);
        }
        let _ = writeln!(m, "\nLack of fit: {}.\n", a.lack_of_fit);
        let s = &a.statistics;
        let st = |k: &str| s.get(k).copied().unwrap_or(f64::NAN);
        let _ = writeln!(
            m,
            "| Std. Dev. | Mean | C.V. % | R² | Adjusted R² | Predicted R² | Adeq Precision |\n|---|---|---|---|---|---|---|\n| {} | {} | {} | {} | {} | {} | {} |\n",
            g(st("std_dev")),
            g(st("mean")),
            g(st("cv_percent")),
            g(st("r2")),
            g(st("r2_adj")),
            g(st("r2_pred")),
            g(st("adeq_precision"))
        );
        let fit = a.fit.as_ref().expect("fitted");
        let tq = super::ols::t975(fit.df_res);
        let _ = writeln!(m, "### Coefficients in terms of coded factors\n\n| Factor | Coefficient Estimate | df | Standard Error | 95% CI Low | 95% CI High | t | p-value |\n|---|---|---|---|---|---|---|---|");
        for c in &a.coded {
            let _ = writeln!(m, "| {} | {} | 1 | {} | {} | {} | {} | {} |", c.term, g(c.estimate), g(c.se), g(c.estimate - tq * c.se), g(c.estimate + tq * c.se), g(c.t), pv(c.p));
        }
        let _ = writeln!(m, "\n### Final equation in terms of coded factors\n\n```\n{} =", a.response);
        for c in &a.coded {
            let _ = writeln!(m, "  {:>14} {}", signed(c.estimate), if c.term == "Intercept" { "" } else { &c.term });
        }
        let _ = writeln!(m, "```\n\n### Final equation in terms of actual factors\n\n```\n{} =", a.response);
        for c in &a.actual {
            let _ = writeln!(m, "  {:>14} {}", signed(c.estimate), if c.term == "1" { "" } else { &c.term });
        }
        let _ = writeln!(m, "```\n");
        if !a.turning_points.is_empty() || a.maximum_in_range.is_some() {
            let _ = writeln!(m, "### Turning points in the factor's range\n\n| {} | fitted {} | kind |\n|---|---|---|", data.factors[0].name, a.response);
            for t in &a.turning_points {
                let _ = writeln!(m, "| {} | {} | {} |", g(t.at), g(t.value), t.kind);
            }
            if let Some((x, v)) = a.maximum_in_range {
                let _ = writeln!(m, "\nLargest fitted value in [{}, {}]: {} at {} = {}.\n", g(data.factors[0].low), g(data.factors[0].high), g(v), data.factors[0].name, g(x));
            }
        }
        for n in &a.notes {
            let _ = writeln!(m, "Note: {n}.\n");
        }
    }
    if let Some(o) = optimum {
        let _ = writeln!(m, "\n## Optimum ({})\n", o.aim);
        if !o.criteria.is_empty() {
            let _ = writeln!(m, "| Response | Goal | Lower | Upper | Target | Weight | Importance |\n|---|---|---|---|---|---|---|");
            for c in &o.criteria {
                let _ = writeln!(m, "| {} | {:?} | {} | {} | {} | {} | {} |", c.response, c.goal, g(c.lower), g(c.upper), c.target.map(g).unwrap_or_default(), g(c.weight), g(c.importance));
            }
            let _ = writeln!(m);
        }
        let _ = writeln!(m, "| Factor | Optimum | Within 1 % of the best: low | high | Factor range |\n|---|---|---|---|---|");
        for (i, f) in data.factors.iter().enumerate() {
            let fr = &o.flatness[i];
            let _ = writeln!(m, "| {} | {} | {} | {} | {} to {} |", f.name, g(o.actual[i]), g(fr.low), g(fr.high), g(fr.factor_low), g(fr.factor_high));
        }
        let _ = writeln!(
            m,
            "\n{} = {} at the optimum; {} of {} sampled points of the factor box are within 1 % of it ({} Nelder-Mead starts).\n",
            if o.criteria.is_empty() { "The fitted value" } else { "D" },
            g(o.score),
            o.flat_points,
            o.sampled_points,
            o.starts
        );
        let _ = writeln!(m, "| Response | Predicted | SE mean | 95% PI low | 95% PI high | d |\n|---|---|---|---|---|---|");
        for p in &o.predictions {
            let _ = writeln!(m, "| {} | {} | {} | {} | {} | {} |", p.response, g(p.value), g(p.se_mean), g(p.pi_low), g(p.pi_high), p.d.map(g).unwrap_or_default());
        }
        if o.local_optima.len() > 1 {
            let _ = writeln!(m, "\nOther end points of the Nelder-Mead starts (factor values, score):\n");
            for l in o.local_optima.iter().skip(1) {
                let _ = writeln!(m, "- ({}): {}", l.at.iter().map(|v| g(*v)).collect::<Vec<_>>().join(", "), g(l.score));
            }
        }
    }
    m
}

/// Write every output into `out`; returns the file names.
pub fn write(out: &Path, data: &Data, analyses: &[Analysis], optimum: Option<&Optimum>, accept: &[String]) -> Result<Vec<String>, Error> {
    let mut files = vec![];
    let md = markdown(data, analyses, optimum);
    write_atomic(&out.join("rsm.md"), |w| w.write_all(md.as_bytes()))?;
    files.push("rsm.md".to_string());
    // coefficients.csv
    write_atomic(&out.join("coefficients.csv"), |w| {
        writeln!(w, "response,model,units,term,estimate,se,t,p")?;
        for a in analyses {
            for c in &a.coded {
                writeln!(w, "{},{},coded,{},{},{},{},{}", a.response, a.model, c.term, fmt_f64(c.estimate), fmt_f64(c.se), fmt_f64(c.t), fmt_f64(c.p))?;
            }
            for c in &a.actual {
                writeln!(w, "{},{},actual,\"{}\",{},{},,", a.response, a.model, c.term, fmt_f64(c.estimate), fmt_f64(c.se))?;
            }
        }
        Ok(())
    })?;
    files.push("coefficients.csv".into());
    write_atomic(&out.join("anova.csv"), |w| {
        writeln!(w, "response,model,table,source,ss,df,ms,f,p")?;
        for a in analyses {
            for r in &a.sequential {
                writeln!(w, "{},{},sequential,{},{},{},{},{},{}", a.response, a.model, r.source, fmt_f64(r.ss), r.df, fmt_f64(r.ms), fmt_f64(r.f), fmt_f64(r.p))?;
            }
            for r in &a.anova {
                writeln!(w, "{},{},anova,{},{},{},{},{},{}", a.response, a.model, r.source, fmt_f64(r.ss), r.df, fmt_f64(r.ms), fmt_f64(r.f), fmt_f64(r.p))?;
            }
        }
        Ok(())
    })?;
    files.push("anova.csv".into());
    // Figures.
    let k = data.factors.len();
    let at: Vec<f64> = optimum.map(|o| o.coded.clone()).unwrap_or_else(|| vec![0.0; k]);
    for a in analyses {
        let fit = a.fit.as_ref().expect("fitted");
        if k == 1 {
            let f = &data.factors[0];
            let n = 201;
            let xs: Vec<f64> = (0..n).map(|i| f.decode(-1.0 + 2.0 * i as f64 / (n - 1) as f64)).collect();
            let ys: Vec<f64> = (0..n).map(|i| fit.value(&[-1.0 + 2.0 * i as f64 / (n - 1) as f64])).collect();
            let (keep, y, _) = data.response_with(&a.response, accept)?;
            let points: Vec<(f64, f64)> = keep.iter().zip(&y).map(|(&i, &v)| (f.decode(data.x[i][0]), v)).collect();
            let lp = LinePlot {
                series: vec![Series { label: format!("{} fit", a.model), x: &xs, y: &ys }],
                hlines: vec![],
                vlines: a.maximum_in_range.map(|(x, _)| vec![(x, format!("max {}", g(x)))]).unwrap_or_default(),
                x_label: axis_label(f),
                y_label: a.response.clone(),
                title: format!("{}: {} fit, R² {}", a.response, a.model, g(fit.r2())),
                points,
                points_label: "data".into(),
                marks: vec![],
            };
            files.extend(save(&lp, out, &format!("fit-{}-{}", file_safe(&a.response), file_safe(&f.name)), &FigureFormat::ALL)?);
            continue;
        }
        for i in 0..k {
            for j in i + 1..k {
                let (fa, fb) = (&data.factors[i], &data.factors[j]);
                let n = 61;
                let coded: Vec<f64> = (0..n).map(|s| -1.0 + 2.0 * s as f64 / (n - 1) as f64).collect();
                let xs: Vec<f64> = coded.iter().map(|&c| fa.decode(c)).collect();
                let ys: Vec<f64> = coded.iter().map(|&c| fb.decode(c)).collect();
                let mut values = vec![0.0; n * n];
                for (r, &cb) in coded.iter().enumerate() {
                    for (c, &ca) in coded.iter().enumerate() {
                        let mut p = at.clone();
                        p[i] = ca;
                        p[j] = cb;
                        values[r * n + c] = fit.value(&p);
                    }
                }
                let cell = |v: f64| (((v + 1.0) / 2.0 * (n - 1) as f64).round() as usize).min(n - 1);
                let marks: Vec<(f64, f64)> = data.x.iter().map(|p| (fa.decode(p[i]), fb.decode(p[j]))).collect();
                let others: Vec<String> = (0..k).filter(|&m| m != i && m != j).map(|m| format!("{} = {}", data.factors[m].name, g(data.factors[m].decode(at[m])))).collect();
                let hm = Heatmap {
                    values: &values,
                    xs: &xs,
                    ys: &ys,
                    x_log: fa.log,
                    y_log: fb.log,
                    value_label: format!("{} ({} fit)", a.response, a.model),
                    x_label: axis_label(fa),
                    y_label: axis_label(fb),
                    title: if others.is_empty() { format!("{} ({} fit)", a.response, a.model) } else { format!("{} ({}), {}", a.response, a.model, others.join(", ")) },
                    optimum: optimum.map(|o| (cell(o.coded[j]), cell(o.coded[i]))),
                    optimum_label: "optimum".into(),
                    marks,
                    marks_label: "design points".into(),
                };
                files.extend(save(&hm, out, &format!("surface-{}-{}-{}", file_safe(&a.response), file_safe(&fa.name), file_safe(&fb.name)), &FigureFormat::ALL)?);
            }
        }
    }
    files.push("rsm.json".into());
    let json = serde_json::json!({
        "source": data.source,
        "factors": data.factors,
        "design": data.design,
        "analyses": analyses,
        "optimum": optimum,
        "files": files,
    });
    write_json_atomic(&out.join("rsm.json"), &json)?;
    Ok(files)
}

fn axis_label(f: &super::data::FactorInfo) -> String {
    if f.unit.is_empty() {
        f.name.clone()
    } else {
        format!("{} ({})", f.name, f.unit)
    }
}
