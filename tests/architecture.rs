//! The crate's shape, checked on every CI run: no import cycle between the top-level modules
//! of src/, no `super::` path that climbs out of its top-level module, and a thin main.rs and
//! short command files.
//!
//! How the imports are read: every `.rs` file under `src/<top>` (or `src/<top>.rs`) is
//! stripped of comments (line comments, and doc comments with their intra-doc links, which
//! are not imports), and each `crate::<name>` path in what remains is an edge `<top> -> <name>`
//! when `<name>` is another top-level module. The graph must be acyclic.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn rs_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rs_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The code of a file without its comments (string literals are kept; a `//` inside one is
/// rare enough in this crate that the lines holding it are checked by hand when it happens).
fn code(text: &str) -> String {
    let mut out = String::new();
    let mut in_block = false;
    for line in text.lines() {
        let mut l = line;
        if in_block {
            match l.find("*/") {
                Some(i) => {
                    l = &l[i + 2..];
                    in_block = false;
                }
                None => continue,
            }
        }
        let mut kept = String::new();
        loop {
            match l.find("/*") {
                Some(i) => {
                    kept.push_str(&l[..i]);
                    match l[i..].find("*/") {
                        Some(j) => l = &l[i + j + 2..],
                        None => {
                            in_block = true;
                            l = "";
                            break;
                        }
                    }
                }
                None => break,
            }
        }
        kept.push_str(l);
        let cut = kept.find("//").map(|i| &kept[..i]).unwrap_or(&kept);
        out.push_str(cut);
        out.push('\n');
    }
    out
}

/// Top-level modules and, per module, its files.
fn modules() -> BTreeMap<String, Vec<PathBuf>> {
    let mut m = BTreeMap::new();
    for e in std::fs::read_dir(src()).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_stem().unwrap().to_string_lossy().into_owned();
        if p.is_dir() {
            let mut v = vec![];
            rs_files(&p, &mut v);
            m.insert(name, v);
        } else if p.extension().is_some_and(|x| x == "rs") && name != "lib" && name != "main" {
            m.insert(name, vec![p]);
        }
    }
    m
}

fn edges() -> BTreeMap<String, BTreeSet<String>> {
    let mods = modules();
    let names: BTreeSet<String> = mods.keys().cloned().collect();
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (top, files) in &mods {
        let set = g.entry(top.clone()).or_default();
        for f in files {
            let c = code(&std::fs::read_to_string(f).unwrap());
            for (i, _) in c.match_indices("crate::") {
                let rest = &c[i + 7..];
                let name: String = rest.chars().take_while(|ch| ch.is_alphanumeric() || *ch == '_').collect();
                if names.contains(&name) && &name != top {
                    set.insert(name);
                }
            }
        }
    }
    g
}

/// A cycle of the graph, if any (depth-first search with colours).
fn cycle(g: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn dfs(n: &str, g: &BTreeMap<String, BTreeSet<String>>, state: &mut BTreeMap<String, u8>, stack: &mut Vec<String>) -> Option<Vec<String>> {
        state.insert(n.to_string(), 1);
        stack.push(n.to_string());
        for m in g.get(n).into_iter().flatten() {
            match state.get(m).copied().unwrap_or(0) {
                1 => {
                    let at = stack.iter().position(|x| x == m).unwrap();
                    let mut c = stack[at..].to_vec();
                    c.push(m.clone());
                    return Some(c);
                }
                0 => {
                    if let Some(c) = dfs(m, g, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(n.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for n in g.keys() {
        if state.get(n).copied().unwrap_or(0) == 0 {
            if let Some(c) = dfs(n, g, &mut state, &mut vec![]) {
                return Some(c);
            }
        }
    }
    None
}

#[test]
fn no_import_cycle_between_top_level_modules() {
    let g = edges();
    // The check itself sees the layers: the engine uses the model contract, the models use it.
    assert!(g["sweep"].contains("model") && g["models"].contains("model") && g["cli"].contains("sweep"), "{g:?}");
    if let Some(c) = cycle(&g) {
        panic!("import cycle between top-level modules: {}\nedges: {g:#?}", c.join(" -> "));
    }
    // The engine and the model contract know no model: their only way to one is the registry.
    for layer in ["model", "scene", "gpu", "output", "ode", "backend"] {
        assert!(!g[layer].contains("models"), "{layer} imports models: {:?}", g[layer]);
    }
}

#[test]
fn the_cycle_check_finds_a_cycle() {
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    g.entry("a".into()).or_default().insert("b".into());
    g.entry("b".into()).or_default().insert("c".into());
    g.entry("c".into()).or_default().insert("a".into());
    assert_eq!(cycle(&g).unwrap(), vec!["a", "b", "c", "a"]);
    g.get_mut("c").unwrap().clear();
    assert!(cycle(&g).is_none());
    assert_eq!(code("let x = 1; // crate::y\n/// [`crate::z`]\n/* crate::w */ crate::v"), "let x = 1; \n\n crate::v\n");
}

#[test]
fn no_super_path_leaves_its_top_level_module() {
    for (top, files) in modules() {
        for f in files {
            let rel = f.strip_prefix(src()).unwrap();
            // Module depth below the crate root: src/a/b/c.rs is a::b::c (3), src/a/b/mod.rs a::b (2).
            let comps = rel.components().count();
            let depth = if rel.file_name().is_some_and(|n| n == "mod.rs") { comps - 1 } else { comps };
            let c = code(&std::fs::read_to_string(&f).unwrap());
            for (i, _) in c.match_indices("super::") {
                let mut k = 1;
                while c[i + 7 * k..].starts_with("super::") {
                    k += 1;
                }
                // Inline `mod tests` add a level; allow one more there.
                let extra = usize::from(c[..i].contains("mod tests"));
                assert!(k < depth + extra, "{} (module {top}): `super::` x{k} climbs out of its top-level module", rel.display());
            }
        }
    }
}

#[test]
fn main_is_thin_and_every_command_file_short() {
    let main = std::fs::read_to_string(src().join("main.rs")).unwrap();
    assert!(main.lines().count() <= 20, "main.rs has {} lines", main.lines().count());
    let mut files = vec![];
    rs_files(&src().join("cli"), &mut files);
    for f in files {
        let n = std::fs::read_to_string(&f).unwrap().lines().count();
        assert!(n <= 150, "{}: {n} lines; a command file parses its arguments and calls the library", f.display());
    }
}
