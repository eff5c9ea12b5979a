//! report.html: written into every run folder, self-contained, and rendered by a real
//! browser (headless Chromium) without console messages into a screenshot that is not blank.
//!
//! The browser check skips (saying so) where Chromium is not installed, unless
//! SOFTSWEEP_REQUIRE_BROWSER=1 (CI sets it; .ci/run installs Debian's chromium).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn run(dir: &Path, args: &[&str]) {
    let out = Command::new(common::bin()).args(args).current_dir(dir).output().unwrap();
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

fn chromium() -> Option<PathBuf> {
    ["/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome"].iter().map(PathBuf::from).find(|p| p.is_file())
}

#[test]
fn every_run_writes_a_self_contained_report() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), common::small_scene("rep", "")).unwrap();
    run(dir.path(), &["run", "s.toml", "--out", "o", "--set", "input.period=2.5", "-q"]);
    let h = std::fs::read_to_string(dir.path().join("o/report.html")).unwrap();
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("o/summary.json")).unwrap()).unwrap();
    assert!(h.contains("<h1>rep</h1>"));
    assert!(h.contains(summary["scene"]["sha256"].as_str().unwrap()), "the scene's hash");
    assert!(h.contains("softsweep run s.toml --set input.period=2.5 --chunk 65536 --on-failure record --out o"), "the command that reproduces it");
    for (status, n) in summary["status_counts"].as_object().unwrap() {
        assert!(h.contains(&format!("<td class=\"t\">{status}</td><td>{n}</td>")), "status {status}");
    }
    for f in summary["files"].as_array().unwrap().iter().map(|f| f.as_str().unwrap()) {
        assert!(h.contains(&format!("<a href=\"{f}\">")), "a link to {f}");
        // Each figure inlined once, as its SVG (the PNG beside it is linked, not repeated).
        if f.ends_with(".svg") {
            let svg = std::fs::read_to_string(dir.path().join("o").join(f)).unwrap();
            let body = svg.split_once('>').unwrap().1;
            assert!(h.contains(body), "{f} is inlined");
        }
        if f.ends_with(".png") {
            let png = std::fs::read(dir.path().join("o").join(f)).unwrap();
            assert!(!h.contains(&base64_of(&png)), "{f} is not inlined beside its SVG");
        }
    }
    assert!(!h.contains("<script") && !h.contains("http://") && !h.contains("https://") && !h.contains("<link"), "nothing loaded from elsewhere");
    // The same outputs again from the command the report gives (it names every option).
    let cmd = h.split("<pre>").nth(1).unwrap().split("</pre>").next().unwrap().replace("--out o", "--out again");
    let args: Vec<&str> = cmd.split_whitespace().skip(1).collect();
    run(dir.path(), &[&args[..], &["-q"]].concat());
    assert_eq!(std::fs::read(dir.path().join("again/results.csv")).unwrap(), std::fs::read(dir.path().join("o/results.csv")).unwrap());
}

/// Standard base64 (the test's own encoder, to check what the report inlines).
fn base64_of(b: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut o = String::new();
    for c in b.chunks(3) {
        let n = (c[0] as u32) << 16 | (*c.get(1).unwrap_or(&0) as u32) << 8 | *c.get(2).unwrap_or(&0) as u32;
        for i in 0..4 {
            if i <= c.len() {
                o.push(A[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                o.push('=');
            }
        }
    }
    o
}

#[test]
fn the_report_renders_in_headless_chromium() {
    let Some(browser) = chromium() else {
        assert!(std::env::var("SOFTSWEEP_REQUIRE_BROWSER").map(|v| v != "1").unwrap_or(true), "SOFTSWEEP_REQUIRE_BROWSER=1 but no Chromium (Debian: chromium)");
        eprintln!("SKIP: no Chromium");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), common::small_scene("render", "")).unwrap();
    run(dir.path(), &["run", "s.toml", "--out", "o", "-q"]);
    let page = dir.path().join("o/report.html");
    let shot = dir.path().join("shot.png");
    let profile = dir.path().join("profile");
    let out = Command::new(&browser)
        .args(["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync", "--hide-scrollbars"])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(["--enable-logging=stderr", "--v=0", "--window-size=1200,1600"])
        .arg(format!("--screenshot={}", shot.display()))
        .arg(format!("file://{}", page.display()))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "chromium: {err}");
    // Console messages (a page error, a resource that did not load) are logged as CONSOLE lines.
    let console: Vec<&str> = err.lines().filter(|l| l.contains("CONSOLE") || l.contains("Failed to load resource")).collect();
    assert!(console.is_empty(), "console messages: {console:?}");
    // The screenshot shows the page: text and a viridis heatmap, not one flat colour.
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&shot).unwrap()));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let px = info.color_type.samples();
    let mut colours = std::collections::BTreeSet::new();
    let mut dark = 0usize;
    for p in buf[..info.buffer_size()].chunks(px) {
        colours.insert((p[0] / 16, p[1] / 16, p[2] / 16));
        if p[0] < 100 && p[1] < 100 && p[2] < 100 {
            dark += 1;
        }
    }
    assert!((info.width, info.height) == (1200, 1600), "{}x{}", info.width, info.height);
    assert!(colours.len() > 40, "a rendered page has text and figures: {} colours", colours.len());
    assert!(dark > 1000, "text is drawn ({dark} dark pixels)");
}
