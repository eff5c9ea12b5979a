//! Bad input gives a clear error naming the file and the line/column or key path, and the CLI
//! writes nothing.

mod common;
use softsweep::error::SceneError;
use common::Scene;
use std::process::Command;

static GOOD: std::sync::LazyLock<String> = std::sync::LazyLock::new(|| common::small_scene("small", ""));

fn parse(text: &str) -> Result<Scene, SceneError> {
    Scene::parse(text, "test.toml", "test")
}

#[test]
fn the_good_scene_parses() {
    let s = parse(&GOOD).unwrap();
    assert_eq!(s.count(), 6);
    assert_eq!(s.space.values(1), vec![1.0e-5, 2e-6]);
    assert_eq!(s.space.values(3), vec![1.2e-5, 1e-6]);
}

fn expect_parse(text: &str, line: usize, what: &str) {
    match parse(text) {
        Err(SceneError::Parse { file, line: l, message, .. }) => {
            assert_eq!(file, "test.toml");
            assert_eq!(l, line, "wrong line for {message}");
            assert!(message.contains(what), "message `{message}` lacks `{what}`");
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
}

fn expect_invalid(text: &str, key: &str, what: &str) {
    match parse(text) {
        Err(SceneError::Invalid { file, key: k, message }) => {
            assert_eq!(file, "test.toml");
            assert!(k.contains(key), "key `{k}` is not `{key}` ({message})");
            assert!(message.contains(what), "message `{message}` lacks `{what}`");
        }
        other => panic!("expected an invalid-value error for {key}, got {other:?}"),
    }
}

#[test]
fn malformed_toml_names_line_and_column() {
    let t = GOOD.replace("[input]", "[input");
    let line = GOOD.lines().position(|l| l == "[input]").unwrap() + 1;
    expect_parse(&t, line, "");
    let err = parse(&t).unwrap_err().to_string();
    assert!(err.starts_with(&format!("test.toml:{line}:")), "{err}");
}

#[test]
fn unknown_key_is_an_error_with_its_line() {
    let t = GOOD.replace("period = 2.0", "period = 2.0\nfrequencyy = 0.5");
    let line = t.lines().position(|l| l.starts_with("frequencyy")).unwrap() + 1;
    expect_parse(&t, line, "unknown field `frequencyy`");
}

#[test]
fn input_frequency_is_the_reciprocal_period_in_the_file_on_an_axis_and_in_set() {
    // In the file: frequency instead of period.
    let s = parse(&GOOD.replace("period = 2.0", "frequency = 0.25")).unwrap();
    assert_eq!(s.model.base.period, 4.0);
    expect_invalid(&GOOD.replace("period = 2.0", "period = 2.0\nfrequency = 0.5"), "input", "not both");
    expect_invalid(&GOOD.replace("period = 2.0", ""), "input", "missing `period`");
    expect_invalid(&GOOD.replace("period = 2.0", "frequency = 0"), "input.frequency", "positive");
    expect_invalid(&GOOD.replace("period = 2.0", "frequency = -2"), "input.frequency", "positive");
    // On an axis: one case per frequency, in Hz.
    let axis = "[[sweep.axes]]\nkey = \"input.frequency\"\nvalues = [0.5, 1.0, 4.0]\n";
    let t = format!("{}\n{axis}", *GOOD);
    let s = parse(&t).unwrap();
    assert_eq!(s.count(), 18);
    let periods: Vec<f64> = (0..18).map(|i| s.params(i).period).collect();
    for p in [2.0, 1.0, 0.25] {
        assert_eq!(periods.iter().filter(|&&x| x == p).count(), 6, "{periods:?}");
    }
    assert_eq!(softsweep::model::Model::unit(&s.model, s.space.axes.last().unwrap().key), "Hz");
    // A frequency axis and a period axis set the same quantity.
    let t = format!("{}\n{axis}[[sweep.axes]]\nkey = \"input.period\"\nvalues = [1.0]\n", *GOOD);
    assert!(parse(&t).is_err());
    // --set input.frequency pins the frequency axis; zero is refused naming the period.
    let mut s = parse(&format!("{}\n{axis}", *GOOD)).unwrap();
    s.apply_overrides(&["input.frequency=8".into()]).unwrap();
    assert_eq!(s.count(), 6);
    assert_eq!(s.model.base.period, 0.125);
    let e = s.apply_overrides(&["input.frequency=0".into()]).unwrap_err().to_string();
    assert!(e.contains("input.period"), "{e}");
}

#[test]
fn wrong_type_is_an_error_with_its_line() {
    let t = GOOD.replace("amplitude = 83.0", "amplitude = \"high\"");
    let line = t.lines().position(|l| l.starts_with("amplitude")).unwrap() + 1;
    expect_parse(&t, line, "");
}

#[test]
fn out_of_range_values_name_their_key() {
    expect_invalid(&GOOD.replace("k = 1.64e-6", "k = -1.64e-6"), "valves[1].k", "expected a number >= 0");
    expect_invalid(&GOOD.replace("coefficients = [1.60, 5.92, -11.14, 7.18]", "coefficients = [1.60]\nvref = -2e-5"), "accumulators[1].vref", "positive");
    expect_invalid(&GOOD.replace("period = 2.0", "period = 0.0"), "input.period", "positive");
    expect_invalid(&GOOD.replace("period = 2.0", "period = -1.0"), "input.period", "positive");
    expect_invalid(&format!("{}\n[events]\ncontact = 1.3\nanchor = 1.2\n", &*GOOD).replace("[[sweep.axes]]\nkey = \"valves.area2\"", "[[sweep.axes]]\nkey = \"valves.area2\""), "events", "");
    expect_invalid(&GOOD.replace("unit = \"kPa\"", "unit = \"kpa\""), "input.unit", "unknown pressure unit");
    expect_invalid(&GOOD.replace("k = 1.64e-6", "k = 1.64e-6\narea = 1e-5"), "valves[1]", "not both");
}

#[test]
fn anchor_at_or_below_contact_is_rejected() {
    let base = GOOD.split("[solver]").collect::<Vec<_>>();
    let t = format!("{}[events]\ncontact = 1.30\nanchor = 1.30\n[solver]{}", base[0], base[1]);
    expect_invalid(&t, "events.anchor", "V_a > the contact volume");
}

#[test]
fn empty_and_bad_axes_are_rejected() {
    expect_invalid(&GOOD.replace("values = [1.0e-5, 1.2e-5]", "values = []"), "sweep.axes[1].values", "empty");
    expect_invalid(&GOOD.replace("step = 1e-6", "count = 0"), "sweep.axes[2].count", "empty");
    expect_invalid(&GOOD.replace("key = \"valves.area2\"", "key = \"valves.area9\""), "sweep.axes[1].key", "out of range");
    expect_invalid(&GOOD.replace("key = \"valves.area2\"", "key = \"valve.area2\""), "sweep.axes[1].key", "expected one of");
    // A swept value that is itself invalid names the axis and the value.
    expect_invalid(&GOOD.replace("values = [1.0e-5, 1.2e-5]", "values = [1.0e-5, -1.2e-5]"), "sweep.axes[1] value 2 (-0.000012) -> valves[2].area", ">= 0");
    expect_invalid(&GOOD.replace("key = \"valves.area3\"", "key = \"valves.k2\""), "sweep.axes[2].key", "same quantity");
}

#[test]
fn a_sweep_beyond_the_index_limit_is_refused() {
    let t = GOOD.replace("values = [1.0e-5, 1.2e-5]", "start = 1e-6\nstop = 2e-5\ncount = 100000000").replace("step = 1e-6", "count = 100000000");
    // 1e16 cases: beyond 2^40 (streamed runs hold one chunk, so memory is not the limit).
    expect_invalid(&t, "sweep.axes", "10000000000000000 cases, more than the 1099511627776 a sweep may index");
    let t = format!("{}\n", GOOD.replace("[[sweep.axes]]\nkey = \"valves.area2\"", "[sweep]\nmax_cases = 3\n[[sweep.axes]]\nkey = \"valves.area2\""));
    expect_invalid(&t, "sweep.axes", "6 cases, more than the 3 allowed by sweep.max_cases");
}

#[test]
fn cli_errors_write_nothing_and_exit_nonzero() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("malformed", GOOD.replace("[input]", "[input"), ":"),
        ("unknown", GOOD.replace("period = 2.0", "period = 2.0\nperiodd = 1"), "unknown field"),
        ("negk", GOOD.replace("k = 1.64e-6", "k = -1e-6"), "valves[1].k"),
        ("period", GOOD.replace("period = 2.0", "period = 0"), "input.period"),
        ("empty", GOOD.replace("values = [1.0e-5, 1.2e-5]", "values = []"), "sweep.axes[1].values"),
    ];
    for (name, text, what) in cases {
        let scene = dir.path().join(format!("{name}.toml"));
        std::fs::write(&scene, text).unwrap();
        let out = dir.path().join(format!("out-{name}"));
        let r = Command::new(common::bin()).args(["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap(), "-q"]).output().unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(scene.to_str().unwrap()), "{name}: the error must name the file: {err}");
        assert!(err.contains(what), "{name}: `{err}` lacks `{what}`");
        assert!(!err.contains("panicked"), "{name}: {err}");
        assert!(!out.exists(), "{name}: an output folder was created");
    }
    // A bad --set names the key.
    let scene = dir.path().join("good.toml");
    std::fs::write(&scene, &*GOOD).unwrap();
    let out = dir.path().join("out-set");
    let r = Command::new(common::bin())
        .args(["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap(), "--set", "valves.k2=-1"])
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("valves[2].k"));
    assert!(!out.exists());
}

mod axes {
    use proptest::prelude::*;
    use softsweep::scene::AxisSpec;
    use softsweep::scene::{axis_len, axis_values};

    fn spec(start: f64, stop: f64, step: Option<f64>, count: Option<u64>, log: bool) -> AxisSpec {
        AxisSpec { key: "input.period".into(), values: None, start: Some(start), stop: Some(stop), step, count, log }
    }

    proptest! {
        #[test]
        fn step_ranges_stay_inside_and_match_their_length(start in -1e3f64..1e3, span in 0.0f64..1e3, n in 1u64..500) {
            let step = (span / n as f64).max(1e-9);
            let a = spec(start, start + span, Some(step), None, false);
            let v = axis_values(&a).unwrap();
            prop_assert_eq!(v.len() as u64, axis_len(&a).unwrap());
            prop_assert!(v.windows(2).all(|w| w[1] > w[0]));
            prop_assert!(v[0] == start || (v[0] - start).abs() <= 1e-11 * start.abs());
            prop_assert!(*v.last().unwrap() <= start + span + 1e-9 * (1.0 + span.abs() + start.abs()));
        }

        #[test]
        fn count_ranges_hit_both_ends(start in 1e-9f64..1e3, factor in 1.0f64..1e6, n in 2u64..300, log in any::<bool>()) {
            let stop = start * factor;
            let a = spec(start, stop, None, Some(n), log);
            let v = axis_values(&a).unwrap();
            prop_assert_eq!(v.len() as u64, n);
            prop_assert_eq!(*v.last().unwrap(), stop);
            prop_assert!((v[0] - start).abs() <= 1e-11 * start);
            prop_assert!(v.windows(2).all(|w| w[1] >= w[0]));
        }
    }
}

#[test]
fn an_unknown_start_is_an_error_with_its_line_and_the_choices() {
    let t = GOOD.replace("[solver]", "[solver]\nstart = \"cold\"");
    let line = t.lines().position(|l| l.starts_with("start = \"cold\"")).unwrap() + 1;
    expect_parse(&t, line, "expected `rest` or `drained`");
    for (v, want) in [("rest", softsweep::models::robot::sim::Start::Rest), ("drained", softsweep::models::robot::sim::Start::Drained)] {
        let s = parse(&GOOD.replace("[solver]", &format!("[solver]\nstart = \"{v}\""))).unwrap();
        assert_eq!(s.params(0).resolve().solver.start, want);
    }
    // The default: drained, steady from the first cycle on.
    let c = parse(&GOOD).unwrap().params(0).resolve();
    assert_eq!((c.solver.start, c.solver.min_cycles), (softsweep::models::robot::sim::Start::Drained, 1));
}
