//! Outputs people read without glue: tidy results.csv, heatmap CSV (pivot of the tidy file),
//! heatmap and trajectory figures (PNG and SVG, `[output] figures`), the summary sidecar (snapshot with volatile fields redacted),
//! and failed cases kept visible.

mod common;
use softsweep::output::figure::{HeatLayout, FAILED, FAILED_HATCH};
use std::process::Command;

static SCENE: std::sync::LazyLock<String> = std::sync::LazyLock::new(|| common::small_scene("outputs", ""));

fn run_scene(text: &str, dir: &std::path::Path) -> std::path::PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, text).unwrap();
    let out = dir.join("out");
    let r = Command::new(common::bin()).args(["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap(), "-q"]).output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    out
}

fn read_csv(p: &std::path::Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut rd = csv::Reader::from_path(p).unwrap();
    let h = rd.headers().unwrap().iter().map(String::from).collect();
    let rows = rd.records().map(|r| r.unwrap().iter().map(String::from).collect()).collect();
    (h, rows)
}

/// Whether a pixel is a failed cell's colour: its grey, its red hatch, or an antialiased blend
/// of the two (green = blue, red from 198 up; no viridis colour is so).
fn is_failed_colour(p: &[u8]) -> bool {
    let on_segment = (0..=20).any(|k| {
        let t = k as f64 / 20.0;
        (0..3).all(|i| ((FAILED[i] as f64 * (1.0 - t) + FAILED_HATCH[i] as f64 * t) - p[i] as f64).abs() <= 3.0)
    });
    on_segment || p == FAILED || p == FAILED_HATCH
}

fn png_size_and_pixels(p: &std::path::Path) -> (u32, u32, Vec<u8>) {
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(p).unwrap()));
    let mut rd = dec.read_info().unwrap();
    let mut buf = vec![0; rd.output_buffer_size().unwrap()];
    let info = rd.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    (info.width, info.height, buf)
}

#[test]
fn heatmap_csv_is_the_pivot_of_the_tidy_results() {
    let dir = tempfile::tempdir().unwrap();
    let out = run_scene(&SCENE, dir.path());
    let (h, rows) = read_csv(&out.join("results.csv"));
    assert_eq!(&h[..5], ["case", "i_valves.area2", "i_valves.area3", "valves.area2", "valves.area3"]);
    for metric in ["j_vol", "v_fwd", "v_rev"] {
        let (mh, mrows) = read_csv(&out.join(format!("heatmap-{metric}.csv")));
        assert_eq!(mh, ["valves.area2\\valves.area3", "1e-6", "2e-6", "3e-6"]);
        assert_eq!(mrows.len(), 2);
        assert_eq!(mrows[0][0], "1e-5");
        assert_eq!(mrows[1][0], "1.2e-5");
        let col = h.iter().position(|c| c == metric).unwrap();
        for r in &rows {
            let (i, j): (usize, usize) = (r[1].parse().unwrap(), r[2].parse().unwrap());
            assert_eq!(mrows[i][j + 1], r[col], "{metric} at ({i}, {j})");
        }
        let (w, hgt, _) = png_size_and_pixels(&out.join(format!("heatmap-{metric}.png")));
        assert_eq!((w, hgt), (900, 700));
        // The SVG beside it: real text, the shared power of ten raised in the axis label, the
        // six cells as rectangles (few cells: no embedded image).
        let svg = std::fs::read_to_string(out.join(format!("heatmap-{metric}.svg"))).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains("valves.area3 (×10⁻⁶ m²)"), "axis label with raised exponent and unit");
        assert!(svg.contains("valves.area2 (×10⁻⁵ m²)"));
        assert!(!svg.contains("<image"), "six cells are drawn as shapes");
    }
}

#[test]
fn summary_sidecar_snapshot() {
    let dir = tempfile::tempdir().unwrap();
    let out = run_scene(&SCENE, dir.path());
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    insta::assert_json_snapshot!(s, {
        ".elapsed_s" => "[elapsed]",
        ".cases_per_s" => "[rate]",
        ".device" => "[device]",
        ".threads" => "[threads]",
        ".scene.source" => "[path]",
        ".evaluation_s" => "[elapsed]",
        ".version" => "[version]",
        ".work" => "[work]",
        ".best.j_vol" => insta::rounded_redaction(6),
        ".best.v_fwd" => insta::rounded_redaction(6),
        ".best.v_rev" => insta::rounded_redaction(6),
        ".best.t_b" => insta::rounded_redaction(5),
        ".best.t_c" => insta::rounded_redaction(5),
        ".best.t_e" => insta::rounded_redaction(5),
        ".best.t_f" => insta::rounded_redaction(5),
    });
}

#[test]
fn failed_cases_keep_their_rows_are_nan_in_the_matrix_and_distinct_in_the_png() {
    let dir = tempfile::tempdir().unwrap();
    // A step budget too small for the cases with the smallest valve 3 (their Act 3 fills slowly).
    let out = run_scene(&SCENE.replace("rtol = 1e-7", "rtol = 1e-7\nmax_steps = 1500"), dir.path());
    let (h, rows) = read_csv(&out.join("results.csv"));
    assert_eq!(rows.len(), 6, "failed cases keep their rows");
    let st = h.iter().position(|c| c == "status").unwrap();
    let msg = h.iter().position(|c| c == "message").unwrap();
    let failed: Vec<&Vec<String>> = rows.iter().filter(|r| r[st] == "max_steps").collect();
    assert!(!failed.is_empty(), "the scene must make some cases fail");
    assert!(failed.len() < rows.len());
    let (_, m) = read_csv(&out.join("heatmap-j_vol.csv"));
    let (w, _, px) = png_size_and_pixels(&out.join("heatmap-j_vol.png"));
    let l = HeatLayout::new(900, 700);
    for r in &rows {
        let (i, j): (usize, usize) = (r[1].parse().unwrap(), r[2].parse().unwrap());
        let (x0, y0, _x1, y1) = l.cell(i, j, 2, 3);
        // A pixel inside the cell, off its diagonal and away from the optimum ring.
        let (x, y) = ((x0 + 3) as usize, (y0 + (y1 - y0) / 2) as usize);
        let p = &px[(y * w as usize + x) * 3..(y * w as usize + x) * 3 + 3];
        if r[st] == "max_steps" {
            assert_eq!(m[i][j + 1], "NaN");
            assert!(!r[msg].is_empty());
            assert!(is_failed_colour(p), "failed cell ({i},{j}) has colour {p:?}");
            // The red hatch shows somewhere in the cell.
            let (x0, y0, x1, y1) = l.cell(i, j, 2, 3);
            let red = (y0 + 1..y1 - 1).any(|y| (x0 + 1..x1 - 1).any(|x| {
                let k = (y as usize * w as usize + x as usize) * 3;
                px[k] as i32 - px[k + 1] as i32 > 100
            }));
            assert!(red, "failed cell ({i},{j}) is hatched");
        } else {
            assert_ne!(m[i][j + 1], "NaN");
            assert!(!is_failed_colour(p), "ok cell ({i},{j}) drawn as failed ({p:?})");
        }
    }
    let n_failed = failed.len();
    let svg = std::fs::read_to_string(out.join("heatmap-j_vol.svg")).unwrap();
    assert!(svg.contains(&format!("failed ({n_failed})")), "the legend counts the failed cells");
}

#[test]
fn simulate_draws_a_trajectory_png() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sim");
    let r = Command::new(common::bin())
        .args(["simulate", "--set", "valves.k2=3.05e-7", "--set", "valves.k3=4.3e-8", "--samples", "500", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(r.status.success());
    let (w, h, px) = png_size_and_pixels(&out.join("trajectory.png"));
    assert_eq!((w, h), (900, 560));
    // The three series colours appear.
    for c in &softsweep::output::figure::PALETTE[..3] {
        assert!(px.chunks(3).any(|p| p == c), "series colour {c:?} missing");
    }
}

#[test]
fn slices_of_a_3d_sweep_are_the_matching_rows() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        "{}\n[[sweep.axes]]\nkey = \"input.amplitude\"\nvalues = [60.0, 83.0]\n\n[[output.slices]]\nrows = \"valves.area2\"\ncolumns = \"valves.area3\"\nat = {{ \"input.amplitude\" = 83.0 }}\n", &*SCENE
    );
    let out = run_scene(&text, dir.path());
    let (h, rows) = read_csv(&out.join("results.csv"));
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (m_h, m) = read_csv(&out.join("heatmap-j_vol-valves.area2-valves.area3.csv"));
    assert_eq!(m_h.len(), 4);
    assert_eq!(m.len(), 2);
    for r in rows.iter().filter(|r| r[col("input.amplitude")] == "83") {
        let (i, j): (usize, usize) = (r[col("i_valves.area2")].parse().unwrap(), r[col("i_valves.area3")].parse().unwrap());
        assert_eq!(m[i][j + 1], r[col("j_vol")]);
    }
    assert!(!out.join("heatmap-j_vol.csv").exists(), "a 3-D sweep has no whole-sweep heatmap");
    // A slice naming an unswept key is refused.
    let bad = text.replace("rows = \"valves.area2\"", "rows = \"valves.area1\"");
    let scene = dir.path().join("bad.toml");
    std::fs::write(&scene, bad).unwrap();
    let r = Command::new(common::bin()).args(["check", scene.to_str().unwrap()]).output().unwrap();
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("output.slices[1].rows"));
}

#[test]
fn figures_key_picks_the_formats() {
    let dir = tempfile::tempdir().unwrap();
    let svg_only = run_scene(&SCENE.replace("[solver]", "[output]\nfigures = [\"svg\"]\n[solver]"), &dir.path().join("a"));
    assert!(svg_only.join("heatmap-j_vol.svg").exists() && !svg_only.join("heatmap-j_vol.png").exists());
    let report = std::fs::read_to_string(svg_only.join("report.html")).unwrap();
    assert!(report.contains("<svg role=\"img\""), "report.html inlines the SVG");
    let none = run_scene(&SCENE.replace("[solver]", "[output]\nfigures = []\n[solver]"), &dir.path().join("b"));
    assert!(!none.join("heatmap-j_vol.svg").exists() && !none.join("heatmap-j_vol.png").exists());
    assert!(none.join("heatmap-j_vol.csv").exists(), "matrices are written whatever the figures");
    // An unknown format is refused with its key path.
    let scene = dir.path().join("bad.toml");
    std::fs::write(&scene, SCENE.replace("[solver]", "[output]\nfigures = [\"jpg\"]\n[solver]")).unwrap();
    let r = Command::new(common::bin()).args(["check", scene.to_str().unwrap()]).output().unwrap();
    assert_eq!(r.status.code(), Some(2));
    let e = String::from_utf8_lossy(&r.stderr);
    assert!(e.contains("bad.toml:") && e.contains("unknown variant `jpg`, expected `png` or `svg`"), "{e}");
}
