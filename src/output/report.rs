//! report.html: one self-contained page per run folder (inline CSS, figures inlined as SVG, or
//! as PNG data URIs where a run writes no SVG; no script, no font or style from a network: lab clusters are often offline) with the
//! scene's name and hash, the command that reproduces the run, the status counts, the best
//! cases, every figure and links to the files.

use super::atomic::write_atomic;
use crate::error::Error;
use base64::Engine as _;
use std::fmt::Write as _;
use std::path::Path;

/// What a report shows.
#[derive(Debug, Clone, Default)]
pub struct Report {
    /// Scene name.
    pub name: String,
    /// Model name.
    pub model: String,
    /// Scene description.
    pub description: String,
    /// Scene SHA-256.
    pub hash: String,
    /// Where the scene came from.
    pub source: String,
    /// The command that reproduces the outputs.
    pub command: String,
    /// Facts as (label, value): cases, backend, precision, times.
    pub facts: Vec<(String, String)>,
    /// Status counts (status, count), in the model's order.
    pub statuses: Vec<(String, u64)>,
    /// The objective in words ("j_vol, largest first").
    pub objective: String,
    /// Header of the best cases' table.
    pub best_header: Vec<String>,
    /// Best cases, best first.
    pub best_rows: Vec<Vec<String>>,
    /// Figures: (caption, its files in the run folder: one figure's PNG and/or SVG). The SVG
    /// is inlined where there is one, else the PNG.
    pub figures: Vec<(String, Vec<String>)>,
    /// Every file of the run folder.
    pub files: Vec<String>,
}

/// `s` with `& < > " '` escaped for HTML text and attributes.
pub fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c => o.push(c),
        }
    }
    o
}

const STYLE: &str = "body{font-family:system-ui,-apple-system,'Segoe UI',Helvetica,Arial,sans-serif;margin:2rem auto;max-width:1100px;padding:0 1rem;color:#1b1b1b;background:#fff}\
h1{font-size:1.6rem;margin-bottom:.2rem}h2{font-size:1.2rem;margin-top:2rem;border-bottom:1px solid #ddd;padding-bottom:.2rem}\
.sub{color:#555;margin-top:0}code,pre{font-family:ui-monospace,Menlo,Consolas,monospace;font-size:.9rem}\
pre{background:#f5f5f5;padding:.6rem .8rem;overflow-x:auto;border-radius:4px}\
table{border-collapse:collapse;font-size:.85rem;margin:.5rem 0}td,th{border:1px solid #ccc;padding:.2rem .5rem;text-align:right}\
th{background:#f0f0f0}td.t,th.t{text-align:left}.scroll{overflow-x:auto}\
figure{margin:1rem 0}figure img,figure svg{max-width:100%;height:auto;border:1px solid #eee}figcaption{color:#444;font-size:.9rem}\
ul.files{columns:2;font-size:.9rem}";

/// The page's HTML (figures read from `dir` and inlined).
pub fn html(r: &Report, dir: &Path) -> String {
    let mut h = String::new();
    let e = escape;
    let _ = write!(h, "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>{} - softsweep</title>\n<style>{STYLE}</style>\n</head>\n<body>\n", e(&r.name));
    let _ = write!(h, "<h1>{}</h1>\n<p class=\"sub\">{} model &middot; scene {} &middot; SHA-256 <code>{}</code></p>\n", e(&r.name), e(&r.model), e(&r.source), e(&r.hash));
    if !r.description.is_empty() {
        let _ = writeln!(h, "<p>{}</p>", e(&r.description));
    }
    let _ = write!(h, "<h2>Reproduce</h2>\n<pre>{}</pre>\n", e(&r.command));
    h.push_str("<h2>Run</h2>\n<table>\n");
    for (k, v) in &r.facts {
        let _ = writeln!(h, "<tr><th class=\"t\">{}</th><td class=\"t\">{}</td></tr>", e(k), e(v));
    }
    h.push_str("</table>\n<h2>Statuses</h2>\n<table>\n<tr><th class=\"t\">status</th><th>cases</th></tr>\n");
    for (s, n) in &r.statuses {
        let _ = writeln!(h, "<tr><td class=\"t\">{}</td><td>{n}</td></tr>", e(s));
    }
    h.push_str("</table>\n");
    if !r.best_rows.is_empty() {
        let _ = write!(h, "<h2>Best cases</h2>\n<p>By {}.</p>\n<div class=\"scroll\"><table>\n<tr><th>rank</th>", e(&r.objective));
        for c in &r.best_header {
            let _ = write!(h, "<th>{}</th>", e(c));
        }
        h.push_str("</tr>\n");
        for (i, row) in r.best_rows.iter().enumerate() {
            let _ = write!(h, "<tr><td>{}</td>", i + 1);
            for c in row {
                let numeric = c.parse::<f64>().is_ok() || c.is_empty();
                let _ = write!(h, "<td{}>{}</td>", if numeric { "" } else { " class=\"t\"" }, e(c));
            }
            h.push_str("</tr>\n");
        }
        h.push_str("</table></div>\n");
    }
    if !r.figures.is_empty() {
        h.push_str("<h2>Figures</h2>\n");
        for (caption, files) in &r.figures {
            let links: Vec<String> = files.iter().map(|f| format!("<a href=\"{}\">{}</a>", e(f), e(f))).collect();
            let svg = files.iter().filter(|f| f.ends_with(".svg")).find_map(|f| std::fs::read_to_string(dir.join(f)).ok());
            let body = if let Some(s) = svg {
                inline_svg(&s, caption)
            } else if let Some(bytes) = files.iter().filter(|f| f.ends_with(".png")).find_map(|f| std::fs::read(dir.join(f)).ok()) {
                format!("<img alt=\"{}\" src=\"data:image/png;base64,{}\">", e(caption), base64::engine::general_purpose::STANDARD.encode(bytes))
            } else {
                continue;
            };
            let _ = writeln!(h, "<figure>{body}<figcaption>{} ({})</figcaption></figure>", e(caption), links.join(", "));
        }
    }
    h.push_str("<h2>Files</h2>\n<ul class=\"files\">\n");
    for f in &r.files {
        let _ = writeln!(h, "<li><a href=\"{}\">{}</a></li>", e(f), e(f));
    }
    h.push_str("</ul>\n<p class=\"sub\">Written by softsweep ");
    h.push_str(env!("CARGO_PKG_VERSION"));
    h.push_str(".</p>\n</body>\n</html>\n");
    h
}

/// An SVG document as an element of the page: the XML declaration and the namespace
/// attribute dropped (an HTML parser puts `<svg>` in the SVG namespace itself), an accessible
/// name added.
fn inline_svg(doc: &str, caption: &str) -> String {
    let s = doc.trim_start();
    let s = if s.starts_with("<?xml") { s.split_once("?>").map(|x| x.1).unwrap_or(s).trim_start() } else { s };
    let s = s.replacen(" xmlns=\"http://www.w3.org/2000/svg\"", "", 1);
    s.replacen("<svg", &format!("<svg role=\"img\" aria-label=\"{}\"", escape(caption)), 1)
}

/// Write `dir/report.html`.
pub fn write(r: &Report, dir: &Path) -> Result<(), Error> {
    let text = html(r, dir);
    write_atomic(&dir.join("report.html"), |w| w.write_all(text.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped_and_figures_inlined() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("heatmap-x.png"), [0x89, b'P', b'N', b'G']).unwrap();
        std::fs::write(dir.path().join("y.svg"), "<?xml version=\"1.0\"?>\n<svg width=\"9\" height=\"9\" viewBox=\"0 0 9 9\" xmlns=\"http://www.w3.org/2000/svg\"><text>y</text></svg>").unwrap();
        let r = Report {
            name: "a<b".into(),
            command: "softsweep run 'x & y.toml'".into(),
            statuses: vec![("ok".into(), 3)],
            figures: vec![("x".into(), vec!["heatmap-x.png".into()]), ("gone".into(), vec!["missing.png".into()]), ("y".into(), vec!["y.png".into(), "y.svg".into()])],
            files: vec!["results.csv".into()],
            ..Default::default()
        };
        let h = html(&r, dir.path());
        assert!(h.contains("<h1>a&lt;b</h1>") && h.contains("&#39;x &amp; y.toml&#39;"));
        assert!(h.contains("src=\"data:image/png;base64,iVBORw==\""));
        assert!(!h.contains("missing.png"), "a figure that cannot be read is left out");
        assert!(h.contains("<figure><svg role=\"img\" aria-label=\"y\" width=\"9\""), "the SVG is inlined, not the PNG beside it");
        assert!(h.contains("<a href=\"y.png\">y.png</a>, <a href=\"y.svg\">y.svg</a>"));
        assert!(!h.contains("<script") && !h.contains("http"), "no script, nothing from a network");
    }
}
