//! `softsweep robust` (issue 7, part 4) on the paper's design (Table IV valves): zero
//! tolerance collapses to the nominal value; under the seed's 2 % tuning error the spread
//! agrees with the linearisation from the measured sensitivities; draws are reproducible.

mod common;
use softsweep::studies::robust::{study, Distribution, RobustOptions};
use common::Scene;
use softsweep::model::Precision;

fn paper_case() -> softsweep::models::robot::Case {
    common::default_scene().model.base.resolve()
}

fn opts(tol: f64, dist: Distribution, seed: u64, valves: Vec<usize>) -> RobustOptions {
    RobustOptions { tolerance: tol, draws: 200, distribution: dist, seed, valves }
}

#[test]
fn zero_tolerance_collapses_to_the_nominal_value() {
    let r = study(&paper_case(), &opts(0.0, Distribution::Uniform, 1, vec![]), &common::cpu(Precision::F64)).unwrap();
    assert_eq!(r.j_vol.n, 200);
    assert_eq!((r.j_vol.min, r.j_vol.max, r.j_vol.p5, r.j_vol.p95), (r.nominal, r.nominal, r.nominal, r.nominal));
    assert_eq!(r.j_vol.std, 0.0);
}

#[test]
fn two_percent_valve_error_spreads_j_as_the_sensitivities_predict() {
    let c = paper_case();
    let r = study(&c, &opts(0.02, Distribution::Uniform, 7, vec![]), &common::cpu(Precision::F64)).unwrap();
    assert_eq!(r.status_counts.get("ok"), Some(&200), "{:?}", r.status_counts);
    assert!((r.nominal - 0.15131).abs() < 1e-4, "Table IV design J {}", r.nominal);
    // Linearisation: d uniform in [-tol, tol] has sd tol / sqrt(3); J ~ J0 + sum s_i d_i.
    let lin = 0.02 / 3f64.sqrt() * r.sensitivity.iter().map(|s| s * s).sum::<f64>().sqrt();
    assert!((r.j_vol.std / lin - 1.0).abs() < 0.25, "std {} vs linearised {lin}", r.j_vol.std);
    assert!(r.j_vol.p5 < r.nominal && r.nominal < r.j_vol.p95);
    assert!(r.sensitivity.iter().all(|s| s.is_finite() && *s > 0.0), "{:?}", r.sensitivity);
    // Locomotion (the default scene has a [locomotion] section) spreads around its nominal.
    let (l0, l) = (r.nominal_locomotion_mm.unwrap(), r.locomotion_mm.clone().unwrap());
    assert_eq!(l.n, 200);
    assert!(l.p5 < l0 && l0 < l.p95 && l.std > 0.0, "{l0} {l:?}");
    // Reproducible: the same seed gives the same draws; another seed others.
    let again = study(&c, &opts(0.02, Distribution::Uniform, 7, vec![]), &common::cpu(Precision::F64)).unwrap();
    assert_eq!(again.j_vol, r.j_vol);
    let other = study(&c, &opts(0.02, Distribution::Uniform, 8, vec![]), &common::cpu(Precision::F64)).unwrap();
    assert_ne!(other.j_vol.mean, r.j_vol.mean);
    // Only valve 2 perturbed, normally distributed: sd tol |s_2|.
    let v2 = study(&c, &opts(0.02, Distribution::Normal, 3, vec![1]), &common::cpu(Precision::F64)).unwrap();
    let lin2 = 0.02 * r.sensitivity[1].abs();
    assert!((v2.j_vol.std / lin2 - 1.0).abs() < 0.25, "std {} vs {lin2}", v2.j_vol.std);
    assert!(v2.draws.iter().all(|(d, _)| d[0] == 0.0 && d[2] == 0.0 && d[1] != 0.0));
}

#[test]
fn robust_cli_writes_its_files_and_refuses_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    let r = std::process::Command::new(common::bin()).args(["robust", "--draws", "16", "--tolerance", "2%", "--out", out.to_str().unwrap()]).output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let rows = std::fs::read_to_string(out.join("robust.csv")).unwrap();
    assert_eq!(rows.lines().count(), 17);
    assert!(rows.starts_with("draw,dk1,dk2,dk3,k1,k2,k3,j_vol,v_fwd,v_rev,locomotion_mm,locomotion_status,status,message"), "{rows}");
    let js: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("robust.json")).unwrap()).unwrap();
    assert_eq!(js["tolerance"], 0.02);
    assert_eq!(js["j_vol"]["n"], 16);
    for (args, want) in [(vec!["robust", "--tolerance", "two"], "expected a fraction"), (vec!["robust", "--valves", "4"], "3 valves"), (vec!["robust", "--case", "99999"], "13924 cases")] {
        let r = std::process::Command::new(common::bin()).args(&args).args(["--out", dir.path().join("x").to_str().unwrap()]).output().unwrap();
        assert_ne!(r.status.code(), Some(0));
        assert!(String::from_utf8_lossy(&r.stderr).contains(want), "{args:?}: {}", String::from_utf8_lossy(&r.stderr));
    }
}

/// The paper's scene on a 6 x 5 patch of its grid around the optimum.
fn patch() -> Scene {
    let text = include_str!("../sweeps/paper-valves.toml");
    let cut = text.find("[[sweep.axes]]").unwrap();
    let axes = "[[sweep.axes]]\nkey = \"valves.area2\"\nstart = 1.1e-5\nstop = 1.35e-5\nstep = 5e-7\n\
                [[sweep.axes]]\nkey = \"valves.area3\"\nstart = 1e-6\nstop = 3e-6\nstep = 5e-7\n";
    let s = Scene::parse(&format!("{}{axes}", &text[..cut]), "patch.toml", "patch").unwrap();
    assert_eq!(s.count(), 30);
    s
}

fn rank_opts(top: usize) -> softsweep::studies::robust::RankOptions {
    softsweep::studies::robust::RankOptions { top, quantile: 0.05, max_candidates: 30 }
}

#[test]
fn zero_tolerance_ranks_by_the_nominal_objective() {
    let s = patch();
    let o = RobustOptions { tolerance: 0.0, draws: 8, distribution: Distribution::Uniform, seed: 1, valves: vec![] };
    let r = softsweep::studies::robust::rank(&s, &o, &rank_opts(5), &common::cpu(Precision::F64)).unwrap();
    // Every score is the nominal J; no undrawn design beats the best, so only the top 5 are drawn.
    assert!(r.complete);
    assert_eq!(r.designs.len(), 5);
    for (j, d) in r.designs.iter().enumerate() {
        assert_eq!(d.nominal_rank, j + 1);
        assert_eq!(d.score, Some(d.nominal));
    }
    assert_eq!(r.evaluations, 30 + 5 * 8);
}

#[test]
fn robust_ranking_uses_common_draws_and_covers_every_design_that_could_win() {
    let s = patch();
    let o = RobustOptions { tolerance: 0.2, draws: 40, distribution: Distribution::Uniform, seed: 5, valves: vec![] };
    let r = softsweep::studies::robust::rank(&s, &o, &rank_opts(2), &common::cpu(Precision::F64)).unwrap();
    let best = r.designs[0].score.unwrap();
    assert!(r.designs.windows(2).all(|w| w[0].score.unwrap_or(f64::NEG_INFINITY) >= w[1].score.unwrap_or(f64::NEG_INFINITY)));
    // Complete: every design whose nominal J_vol exceeds the best score was drawn.
    assert!(r.complete);
    let all: Vec<usize> = (0..30).collect();
    let nominal = s.evaluate_with(&all, Precision::F64, None).unwrap();
    for (i, n) in nominal.iter().enumerate() {
        if n.j_vol > best {
            assert!(r.designs.iter().any(|d| d.case == i), "case {i} (J {}) above the best score {best} was not drawn", n.j_vol);
        }
    }
    assert!(r.designs.len() > 2, "20 % errors spread J beyond the top two");
    // A design's score is the p5 of `study` on that design with the same draws.
    for d in r.designs.iter().take(3) {
        let st = study(&s.params(d.case).resolve(), &o, &common::cpu(Precision::F64)).unwrap();
        assert_eq!(st.nominal, d.nominal);
        let failed = o.draws - st.j_vol.n;
        assert_eq!(softsweep::studies::robust::quantile_with_failures(&st.draws.iter().filter(|(_, x)| x.status.has_objective()).map(|(_, x)| x.j_vol).collect::<Vec<_>>(), failed, 0.05), d.score);
        assert_eq!(st.j_vol, d.j_vol);
    }
}

#[test]
fn quantiles_count_failed_draws_as_worst() {
    use softsweep::studies::robust::quantile_with_failures as q;
    let v = [3.0, 1.0, 2.0, 4.0];
    assert_eq!(q(&v, 0, 0.25), Some(1.0));
    assert_eq!(q(&v, 0, 0.5), Some(2.0));
    assert_eq!(q(&v, 1, 0.2), None, "the lowest of 5 is a failure");
    assert_eq!(q(&v, 1, 0.4), Some(1.0));
    assert_eq!(q(&[], 0, 0.05), None);
}

#[test]
fn rank_cli_writes_its_files_and_refuses_bad_options() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("patch.toml");
    let text = include_str!("../sweeps/paper-valves.toml");
    let cut = text.find("[[sweep.axes]]").unwrap();
    std::fs::write(&scene, format!("{}[[sweep.axes]]\nkey = \"valves.area3\"\nvalues = [1.5e-6, 2e-6, 2.5e-6]\n", &text[..cut])).unwrap();
    let out = dir.path().join("r");
    let run = |extra: &[&str]| {
        std::process::Command::new(common::bin()).args(["robust", scene.to_str().unwrap(), "--rank", "--draws", "8", "--out", out.to_str().unwrap()]).args(extra).output().unwrap()
    };
    let r = run(&["--top", "2"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let csv_text = std::fs::read_to_string(out.join("rank.csv")).unwrap();
    assert!(csv_text.starts_with("rank,case,valves.area3,k1,k2,k3,nominal_j_vol,nominal_rank,score_p5,"), "{csv_text}");
    assert!(csv_text.contains("locomotion_p5_mm"));
    let js: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("rank.json")).unwrap()).unwrap();
    assert_eq!(js["cases"], 3);
    assert_eq!(js["robust_best"]["case"], csv_text.lines().nth(1).unwrap().split(',').nth(1).unwrap().parse::<u64>().unwrap());
    for (extra, want) in [(vec!["--quantile", "1.5"], "--quantile"), (vec!["--top", "0"], "--top"), (vec!["--case", "1"], "leave --case out")] {
        let r = run(&extra);
        assert_eq!(r.status.code(), Some(2), "{extra:?}");
        assert!(String::from_utf8_lossy(&r.stderr).contains(want), "{extra:?}: {}", String::from_utf8_lossy(&r.stderr));
    }
}

#[test]
fn robust_study_on_the_gpu_matches_the_cpu() {
    let Some(ctx) = common::gpu_context() else { return };
    let o = opts(0.02, Distribution::Uniform, 11, vec![]);
    let o = RobustOptions { draws: 24, ..o };
    let c = study(&paper_case(), &o, &common::cpu(Precision::F64)).unwrap();
    let g = study(&paper_case(), &o, &softsweep::backend::Backend { gpu: Some(ctx), precision: Precision::F64, note: None }).unwrap();
    assert_eq!(c.status_counts, g.status_counts);
    assert!((c.j_vol.mean - g.j_vol.mean).abs() < 1e-7 && (c.j_vol.p5 - g.j_vol.p5).abs() < 1e-7, "{:?} vs {:?}", c.j_vol, g.j_vol);
    for (a, b) in c.sensitivity.iter().zip(&g.sensitivity) {
        assert!((a - b).abs() < 1e-4, "{a} vs {b}");
    }
}
