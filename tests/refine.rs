//! Refinement (issue 7, part 5): a multi-level grid finds the fine-grid optimum of a sweep with
//! far fewer evaluations than the fine grid.

mod common;
use softsweep::studies::refine::{refine, RefineOptions};
use common::Scene;
use softsweep::model::Precision;

/// The paper's scene with its own sweep replaced by `axes`.
fn paper_with_axes(axes: &str) -> Scene {
    let text = include_str!("../sweeps/paper-valves.toml");
    let cut = text.find("[[sweep.axes]]").unwrap();
    Scene::parse(&format!("{}{axes}", &text[..cut]), "grid.toml", "grid").unwrap()
}

fn full_argmax(s: &Scene, metric: &str) -> (usize, f64) {
    let all: Vec<usize> = (0..s.count()).collect();
    let out = s.evaluate_with(&all, Precision::F64, None).unwrap();
    let mut best = (0, f64::NEG_INFINITY);
    for (i, o) in out.iter().enumerate() {
        let v = softsweep::model::Model::metric(&s.model, o, metric);
        if v > best.1 {
            best = (i, v);
        }
    }
    best
}

fn opts(metric: &str) -> RefineOptions {
    RefineOptions { coarse: 9, keep: 4, metric: Some(metric.into()), minimize: None }
}

#[test]
fn refinement_finds_the_fine_grid_optimum_with_fewer_evaluations() {
    // A 40 x 40 corner of the paper's grid (A2, A3 up to 2e-5 m^2) holding its optimum region.
    let s = paper_with_axes(
        "[[sweep.axes]]\nkey = \"valves.area2\"\nstart = 5e-7\nstop = 2e-5\nstep = 5e-7\n\
         [[sweep.axes]]\nkey = \"valves.area3\"\nstart = 5e-7\nstop = 2e-5\nstep = 5e-7\n",
    );
    assert_eq!(s.count(), 1600);
    for metric in ["j_vol", "locomotion_mm"] {
        let (fine, fine_best) = full_argmax(&s, metric);
        let r = refine(&s, &opts(metric), &common::cpu(Precision::F64)).unwrap();
        let (a, b) = (s.space.indices(fine), s.space.indices(r.best_case));
        let cheb = a.iter().zip(&b).map(|(x, y)| x.abs_diff(*y)).max().unwrap();
        assert!(cheb <= 1, "{metric}: refined case {} ({b:?}, {}) vs fine-grid optimum {fine} ({a:?}, {fine_best})", r.best_case, r.best);
        assert!(r.best <= fine_best && r.best >= fine_best - 1e-3 * fine_best.abs(), "{metric}: {} vs {fine_best}", r.best);
        assert!(r.evaluations * 3 < 1600, "{metric}: {} evaluations of 1600", r.evaluations);
        // Every evaluated case is distinct and the count adds up over the levels.
        assert_eq!(r.levels.iter().map(|l| l.evaluated).sum::<usize>(), r.evaluations);
        assert_eq!(r.evaluated.len(), r.evaluations);
        assert_eq!(r.levels.last().unwrap().stride, vec![1, 1]);
    }
}

#[test]
fn one_and_three_axes_and_small_grids() {
    // 1-D: 30 values of A3 at Table IV's A2.
    let s = paper_with_axes("[[sweep.axes]]\nkey = \"valves.area3\"\nstart = 5e-7\nstop = 1.5e-5\nstep = 5e-7\n");
    let (fine, _) = full_argmax(&s, "j_vol");
    let r = refine(&s, &opts("j_vol"), &common::cpu(Precision::F64)).unwrap();
    assert!(fine.abs_diff(r.best_case) <= 1, "{} vs {fine}", r.best_case);
    assert!(r.evaluations < 30);
    // 3-D: A2 x A3 x amplitude.
    let s = paper_with_axes(
        "[[sweep.axes]]\nkey = \"valves.area2\"\nstart = 8e-6\nstop = 1.6e-5\nstep = 1e-6\n\
         [[sweep.axes]]\nkey = \"valves.area3\"\nstart = 1e-6\nstop = 4e-6\nstep = 5e-7\n\
         [[sweep.axes]]\nkey = \"input.amplitude\"\nvalues = [70.0, 83.0, 96.0]\n",
    );
    let (fine, _) = full_argmax(&s, "j_vol");
    let r = refine(&s, &RefineOptions { coarse: 3, keep: 2, metric: Some("j_vol".into()), minimize: None }, &common::cpu(Precision::F64)).unwrap();
    let cheb = s.space.indices(fine).iter().zip(s.space.indices(r.best_case)).map(|(x, y)| x.abs_diff(y)).max().unwrap();
    assert!(cheb <= 1, "{} vs {fine}", r.best_case);
    assert!(r.evaluations < s.count());
    // A grid smaller than the coarse grid is simply evaluated whole.
    let s = paper_with_axes("[[sweep.axes]]\nkey = \"valves.area3\"\nvalues = [1e-6, 2e-6, 3e-6]\n");
    let r = refine(&s, &opts("j_vol"), &common::cpu(Precision::F64)).unwrap();
    assert_eq!((r.evaluations, r.best_case), (3, full_argmax(&s, "j_vol").0));
}

#[test]
fn refine_cli_writes_its_files_and_refuses_bad_options() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    let r = std::process::Command::new(common::bin()).args(["refine", "--out", out.to_str().unwrap()]).output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let js: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("refine.json")).unwrap()).unwrap();
    assert_eq!(js["fine_cases"], 13924);
    let n = js["evaluations"].as_u64().unwrap() as usize;
    let rows = std::fs::read_to_string(out.join("refine.csv")).unwrap();
    assert_eq!(rows.lines().count(), n + 1);
    assert!(rows.lines().next().unwrap().ends_with(",level"));
    for (args, want) in [
        (vec!["refine", "--metric", "speed"], "expected one of"),
        (vec!["refine", "--coarse", "1"], "coarse >= 2"),
        (vec!["refine", "--set", "valves.area2=1e-5", "--set", "valves.area3=1e-6"], "no sweep axes"),
    ] {
        let r = std::process::Command::new(common::bin()).args(&args).args(["--out", dir.path().join("x").to_str().unwrap()]).output().unwrap();
        assert_eq!(r.status.code(), Some(2), "{args:?}");
        assert!(String::from_utf8_lossy(&r.stderr).contains(want), "{args:?}: {}", String::from_utf8_lossy(&r.stderr));
        assert!(!dir.path().join("x").exists());
    }
}

#[test]
fn refinement_on_the_gpu_finds_the_cpu_optimum() {
    let Some(ctx) = common::gpu_context() else { return };
    let s = paper_with_axes(
        "[[sweep.axes]]\nkey = \"valves.area2\"\nstart = 8e-6\nstop = 1.8e-5\nstep = 5e-7\n\
         [[sweep.axes]]\nkey = \"valves.area3\"\nstart = 5e-7\nstop = 5e-6\nstep = 5e-7\n",
    );
    let c = refine(&s, &opts("j_vol"), &common::cpu(Precision::F64)).unwrap();
    let g = refine(&s, &opts("j_vol"), &softsweep::backend::Backend { gpu: Some(ctx), precision: Precision::F64, note: None }).unwrap();
    assert_eq!(c.best_case, g.best_case);
    assert!((c.best - g.best).abs() < 1e-7, "{} vs {}", c.best, g.best);
}
