//! The files a driver reads and writes: the parameters file (JSON, TOML or Dakota's standard
//! format) and the results file (JSON by name, or Dakota's one value per line).
//!
//! Dakota's standard parameters file, as its fork interface writes it (values right-aligned,
//! one `value label` pair per line):
//!
//! ```text
//!                      2 variables
//!  5.000000000000000e+00 wall
//!  3.000000000000000e+01 angle
//!                      1 functions
//!                      1 ASV_1:elongation
//!                      2 derivative_variables
//!                      1 DVV_1:wall
//!                      2 DVV_2:angle
//!                      0 analysis_components
//!                      8 eval_id
//! ```
//!
//! (ASV 1: the value only; `eval_id` counts from 1, so it is the case index + 1.)

use super::scene::{ParamsFormat, Response, ResultsFormat};

/// The text of a parameters file for values `values` of parameters `names`.
pub fn parameters_text(format: ParamsFormat, names: &[&str], values: &[f64], responses: &[Response], case: usize) -> String {
    match format {
        ParamsFormat::Json => {
            let mut m = serde_json::Map::new();
            for (n, v) in names.iter().zip(values) {
                m.insert(n.to_string(), serde_json::json!(v));
            }
            let mut s = serde_json::to_string_pretty(&serde_json::Value::Object(m)).unwrap_or_default();
            s.push('\n');
            s
        }
        ParamsFormat::Toml => names.iter().zip(values).map(|(n, v)| format!("{n} = {}\n", toml_float(*v))).collect(),
        ParamsFormat::Dakota => {
            let mut s = String::new();
            let line = |s: &mut String, v: &str, label: &str| s.push_str(&format!("{v:>22} {label}\n"));
            line(&mut s, &names.len().to_string(), "variables");
            for (n, v) in names.iter().zip(values) {
                line(&mut s, &c_exp(*v), n);
            }
            line(&mut s, &responses.len().to_string(), "functions");
            for (i, r) in responses.iter().enumerate() {
                line(&mut s, "1", &format!("ASV_{}:{}", i + 1, r.name));
            }
            line(&mut s, &names.len().to_string(), "derivative_variables");
            for (i, n) in names.iter().enumerate() {
                line(&mut s, &(i + 1).to_string(), &format!("DVV_{}:{n}", i + 1));
            }
            line(&mut s, "0", "analysis_components");
            line(&mut s, &(case + 1).to_string(), "eval_id");
            s
        }
    }
}

/// A float as C's `%.15e` writes it (`5.000000000000000e+00`), as Dakota writes its values.
fn c_exp(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let s = format!("{v:.15e}");
    let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
    let e: i32 = e.parse().unwrap_or(0);
    format!("{m}e{}{:02}", if e < 0 { '-' } else { '+' }, e.abs())
}

/// A float as TOML writes it (always with a decimal point or exponent).
fn toml_float(v: f64) -> String {
    let s = format!("{v:?}");
    if s.contains(['.', 'e', 'E', 'n', 'i']) {
        s
    } else {
        format!("{s}.0")
    }
}

/// Read a results file's values, one per response in order, or why it cannot be read.
pub fn read_results(format: ResultsFormat, text: &str, responses: &[Response]) -> Result<Vec<f64>, String> {
    let values = match format {
        ResultsFormat::Json => {
            let v: serde_json::Value = serde_json::from_str(text).map_err(|e| {
                if ["NaN", "Infinity"].iter().any(|t| text.contains(t)) {
                    format!("holds NaN or Infinity, which are not JSON numbers ({e}); every response must be a finite number")
                } else {
                    format!("not JSON: {e}")
                }
            })?;
            let obj = v.as_object().ok_or("expected a JSON object {\"response\": value, ...}")?;
            responses
                .iter()
                .map(|r| match obj.get(&r.name) {
                    None => Err(format!("no `{}` in the results file", r.name)),
                    Some(x) => x.as_f64().ok_or_else(|| format!("`{}` is {x}, expected a number", r.name)),
                })
                .collect::<Result<Vec<f64>, String>>()?
        }
        ResultsFormat::Dakota => {
            // One value per line (blank lines skipped), optionally followed by a label that must
            // name the response in that position.
            let lines: Vec<(usize, &str)> = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty()).collect();
            if lines.len() < responses.len() {
                return Err(format!("{} value lines, expected {} ({})", lines.len(), responses.len(), responses.iter().map(|r| r.name.as_str()).collect::<Vec<_>>().join(", ")));
            }
            responses
                .iter()
                .zip(&lines)
                .map(|(r, (ln, l))| {
                    let mut it = l.split_whitespace();
                    let tok = it.next().unwrap_or("");
                    let v: f64 = tok.parse().map_err(|_| format!("line {}: expected a number, got {tok:?}", ln + 1))?;
                    if let Some(label) = it.next() {
                        if label != r.name {
                            return Err(format!("line {}: labelled `{label}`, expected `{}` (values are read in the order of [[command.responses]])", ln + 1, r.name));
                        }
                    }
                    Ok(v)
                })
                .collect::<Result<Vec<f64>, String>>()?
        }
    };
    if let Some((r, v)) = responses.iter().zip(&values).find(|(_, v)| !v.is_finite()) {
        return Err(format!("`{}` is {v}, expected a finite number", r.name));
    }
    Ok(values)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn resp(n: &[&str]) -> Vec<Response> {
        n.iter().map(|n| Response { name: n.to_string(), unit: "-".into() }).collect()
    }

    #[test]
    fn dakota_parameters_layout() {
        let t = parameters_text(ParamsFormat::Dakota, &["wall", "angle"], &[5.0, -0.25], &resp(&["elongation"]), 7);
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines[0].split_whitespace().collect::<Vec<_>>(), vec!["2", "variables"]);
        assert_eq!(lines[1].split_whitespace().collect::<Vec<_>>(), vec!["5.000000000000000e+00", "wall"]);
        assert_eq!(lines[2].split_whitespace().collect::<Vec<_>>(), vec!["-2.500000000000000e-01", "angle"]);
        assert_eq!(lines[4].trim(), "1 ASV_1:elongation");
        assert_eq!(lines.last().unwrap().trim(), "8 eval_id");
        assert_eq!(lines[1].find("wall"), Some(23));
    }

    #[test]
    fn json_and_toml_round_trip() {
        let j = parameters_text(ParamsFormat::Json, &["a", "b"], &[0.1, 3.0], &[], 0);
        let v: serde_json::Value = serde_json::from_str(&j).unwrap();
        assert_eq!(v["a"].as_f64(), Some(0.1));
        let t = parameters_text(ParamsFormat::Toml, &["a", "b"], &[0.1, 3.0], &[], 0);
        let v: toml::Value = toml::from_str(&t).unwrap();
        assert_eq!(v["b"].as_float(), Some(3.0));
    }

    #[test]
    fn results_are_checked() {
        let r = resp(&["e", "f"]);
        assert_eq!(read_results(ResultsFormat::Json, r#"{"e": 1.5, "f": 2, "x": "y"}"#, &r).unwrap(), vec![1.5, 2.0]);
        assert!(read_results(ResultsFormat::Json, r#"{"e": 1.5}"#, &r).unwrap_err().contains("no `f`"));
        assert!(read_results(ResultsFormat::Json, r#"{"e": 1.5, "f": "x"}"#, &r).is_err());
        assert!(read_results(ResultsFormat::Json, "garbage", &r).unwrap_err().contains("not JSON"));
        assert_eq!(read_results(ResultsFormat::Dakota, "1.5 e\n\n  2e0\n", &r).unwrap(), vec![1.5, 2.0]);
        assert!(read_results(ResultsFormat::Dakota, "1.5 f\n2 e\n", &r).unwrap_err().contains("labelled"));
        assert!(read_results(ResultsFormat::Dakota, "1.5\n", &r).is_err());
        assert!(read_results(ResultsFormat::Dakota, "nan\n1\n", &r).unwrap_err().contains("finite"));
    }
}
