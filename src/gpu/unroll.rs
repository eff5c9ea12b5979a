//! Loop unrolling of a kernel's WGSL source before it goes to the driver.
//!
//! Why: the robot kernels loop over the segments (`i < N`), the polynomial's coefficients
//! (`n >= 0` from `i32(NC) - 1`) and the fields of a record, all with trip counts fixed by the
//! prelude. A driver unrolls such loops itself, and Mesa's lavapipe (22.3) spends most of a
//! pipeline's creation doing so: the f32 RODAS4 kernel took 5.8-8.5 s to build with its loops
//! and 1.4-1.8 s with the same loops written out, with identical results on the default sweep
//! (docs/PERFORMANCE.md, twelfth session). So the host writes them out.
//!
//! What is unrolled: a `for` loop whose header is `for (var V = A; V op B; V = V ± 1)` (op one
//! of `<`, `<=`, `>`, `>=`; step `1`, `1u` or `1i`), whose bounds A and B are integer
//! expressions (`+`, `-`, `i32(..)`, `u32(..)`, literals and the `const NAME: u32` declarations
//! of the source, which the prelude writes), which gives at most [`MAX_COPIES`] iterations, and
//! whose body has no `break` or `continue` and does not assign V. Each iteration becomes a
//! block `{ var V = value; body }`, so the body is not rewritten. (A `var`, not a `let`: naga's
//! override pass evaluates a `let` of a constant, and then rejects a constant index out of
//! range in a branch the kernel never takes, such as `q[i + 1u]` under `if (i + 1u < N)` with
//! N = 1; the driver folds the `var` all the same.) Anything else is left as it
//! is (loops with a bound the source cannot say, such as an `override` constant, or that exit
//! early), for the driver to handle as before. Inner loops are unrolled first.
//!
//! Hand-written rather than through naga's IR: naga has no unrolling pass, and rewriting its
//! IR back to WGSL would change every kernel's text; this pass changes only the loops, and
//! every unrolled specialisation is parsed and validated by naga in tests/kernels.rs.

use std::collections::HashMap;

/// Loops with more iterations are left to the driver.
pub const MAX_COPIES: usize = 64;

/// The source with its unrollable loops written out (see the module documentation).
pub fn unroll_loops(src: &str) -> String {
    let consts = integer_constants(src);
    unroll_in(src, &consts)
}

/// The `const NAME: u32 = ...;` declarations whose value is an integer expression of
/// literals and earlier names.
fn integer_constants(src: &str) -> HashMap<String, i64> {
    let mut table = HashMap::new();
    let decls: Vec<(&str, &str)> = src
        .lines()
        .filter_map(|l| {
            let rest = l.trim().strip_prefix("const ")?;
            let (name, rest) = rest.split_once(':')?;
            let (ty, value) = rest.split_once('=')?;
            let ty = ty.trim();
            (ty == "u32" || ty == "i32").then_some((name.trim(), value.trim().strip_suffix(';')?))
        })
        .collect();
    // Declarations may refer to later ones (WGSL's module scope is order-independent).
    loop {
        let before = table.len();
        for (name, value) in &decls {
            if !table.contains_key(*name) {
                if let Some((v, _)) = eval(value, &table) {
                    table.insert(name.to_string(), v);
                }
            }
        }
        if table.len() == before {
            return table;
        }
    }
}

/// Which bytes of `s` are inside a comment (`//` to the end of the line, or `/* */`).
fn comment_mask(s: &str) -> Vec<bool> {
    let b = s.as_bytes();
    let mut m = vec![false; b.len()];
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                m[i] = true;
                i += 1;
            }
        } else if b[i] == b'/' && b.get(i + 1) == Some(&b'*') {
            let mut depth = 0;
            while i < b.len() {
                if b[i] == b'/' && b.get(i + 1) == Some(&b'*') {
                    depth += 1;
                    m[i] = true;
                    m[i + 1] = true;
                    i += 2;
                } else if b[i] == b'*' && b.get(i + 1) == Some(&b'/') {
                    depth -= 1;
                    m[i] = true;
                    m[i + 1] = true;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    m[i] = true;
                    i += 1;
                }
            }
        } else {
            i += 1;
        }
    }
    m
}

fn is_ident(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

/// The index of the bracket closing the one at `open`, outside comments.
fn closing(s: &[u8], mask: &[bool], open: usize, (l, r): (u8, u8)) -> Option<usize> {
    let mut depth = 0usize;
    for i in open..s.len() {
        if mask[i] {
            continue;
        }
        if s[i] == l {
            depth += 1;
        } else if s[i] == r {
            depth -= 1;
            if depth == 0 {
                return Some(i);
            }
        }
    }
    None
}

/// Whether the identifier `word` occurs in `s` outside comments.
fn has_word(s: &str, word: &str) -> bool {
    let mask = comment_mask(s);
    let b = s.as_bytes();
    s.match_indices(word).any(|(i, _)| {
        let end = i + word.len();
        !mask[i] && (i == 0 || !is_ident(b[i - 1])) && (end == b.len() || !is_ident(b[end]))
    })
}

/// Whether the body assigns the loop variable `v` (`v =`, `v +=`, `v++`, ...).
fn assigns(body: &str, v: &str) -> bool {
    let mask = comment_mask(body);
    let b = body.as_bytes();
    body.match_indices(v).any(|(i, _)| {
        let end = i + v.len();
        if mask[i] || (i > 0 && (is_ident(b[i - 1]) || b[i - 1] == b'.')) || (end < b.len() && is_ident(b[end])) {
            return false;
        }
        let rest = body[end..].trim_start();
        (rest.starts_with('=') && !rest.starts_with("==")) || ["+=", "-=", "*=", "/=", "++", "--"].iter().any(|op| rest.starts_with(op))
    })
}

fn unroll_in(src: &str, consts: &HashMap<String, i64>) -> String {
    let b = src.as_bytes();
    let mask = comment_mask(src);
    let mut out = String::with_capacity(src.len());
    let mut pos = 0;
    let mut i = 0;
    while i + 4 <= b.len() {
        let at_for = !mask[i] && b[i..].starts_with(b"for") && (i == 0 || !is_ident(b[i - 1])) && !is_ident(*b.get(i + 3).unwrap_or(&b' '));
        if !at_for {
            i += 1;
            continue;
        }
        let Some(open) = (i + 3..b.len()).find(|&k| !b[k].is_ascii_whitespace()).filter(|&k| b[k] == b'(') else {
            i += 1;
            continue;
        };
        let Some(close) = closing(b, &mask, open, (b'(', b')')) else { break };
        let Some(brace) = (close + 1..b.len()).find(|&k| !b[k].is_ascii_whitespace()).filter(|&k| b[k] == b'{') else {
            i += 1;
            continue;
        };
        let Some(end) = closing(b, &mask, brace, (b'{', b'}')) else { break };
        let body = unroll_in(&src[brace + 1..end], consts);
        out.push_str(&src[pos..i]);
        match iterations(&src[open + 1..close], &body, consts) {
            Some((var, values, suffix)) => {
                for v in values {
                    out.push_str(&format!("{{ var {var} = {v}{suffix};{body}}}"));
                }
            }
            None => {
                out.push_str(&src[i..brace + 1]);
                out.push_str(&body);
                out.push('}');
            }
        }
        pos = end + 1;
        i = end + 1;
    }
    out.push_str(&src[pos..]);
    out
}

/// The loop variable, its values and the literal suffix, where the loop can be unrolled.
fn iterations(header: &str, body: &str, consts: &HashMap<String, i64>) -> Option<(String, Vec<i64>, &'static str)> {
    let parts: Vec<&str> = header.split(';').map(str::trim).collect();
    let [init, cond, update] = parts[..] else { return None };
    let (var, start) = init.strip_prefix("var ")?.split_once('=')?;
    let var = var.trim();
    if var.is_empty() || !var.bytes().all(is_ident) || var.contains(':') {
        return None;
    }
    let (start, ty) = eval(start.trim(), consts)?;
    let rest = cond.strip_prefix(var)?.trim_start();
    let (op, bound) = ["<=", ">=", "<", ">"].iter().find_map(|op| rest.strip_prefix(op).map(|r| (*op, r)))?;
    let (bound, _) = eval(bound.trim(), consts)?;
    let step = {
        let rhs = update.strip_prefix(var)?.trim_start().strip_prefix('=')?.trim_start().strip_prefix(var)?.trim_start();
        let (sign, lit) = if let Some(l) = rhs.strip_prefix('+') { (1, l.trim()) } else { (-1, rhs.strip_prefix('-')?.trim()) };
        if !matches!(lit, "1" | "1u" | "1i") {
            return None;
        }
        sign
    };
    if has_word(body, "break") || has_word(body, "continue") || assigns(body, var) {
        return None;
    }
    let holds = |v: i64| match op {
        "<" => v < bound,
        "<=" => v <= bound,
        ">" => v > bound,
        _ => v >= bound,
    };
    let mut values = vec![];
    let mut v = start;
    while holds(v) {
        if values.len() == MAX_COPIES || (ty == Ty::U && v < 0) {
            return None;
        }
        values.push(v);
        v += step;
    }
    Some((var.to_string(), values, if ty == Ty::U { "u" } else { "i" }))
}

#[derive(Clone, Copy, PartialEq, Debug)]
enum Ty {
    U,
    I,
}

/// An integer expression of literals (`3`, `3u`, `3i`), names of `consts`, `i32(..)`,
/// `u32(..)`, parentheses, `+` and `-`: its value and type (an unsuffixed literal is i32).
fn eval(e: &str, consts: &HashMap<String, i64>) -> Option<(i64, Ty)> {
    let toks = tokens(e)?;
    let mut p = 0;
    let v = sum(&toks, &mut p, consts)?;
    (p == toks.len()).then_some(v)
}

fn tokens(e: &str) -> Option<Vec<String>> {
    let b = e.as_bytes();
    let mut t = vec![];
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c.is_ascii_whitespace() {
            i += 1;
        } else if is_ident(c) {
            let s = i;
            while i < b.len() && is_ident(b[i]) {
                i += 1;
            }
            t.push(e[s..i].to_string());
        } else if matches!(c, b'(' | b')' | b'+' | b'-') {
            t.push((c as char).to_string());
            i += 1;
        } else {
            return None;
        }
    }
    Some(t)
}

fn sum(t: &[String], p: &mut usize, consts: &HashMap<String, i64>) -> Option<(i64, Ty)> {
    let (mut v, ty) = term(t, p, consts)?;
    while *p < t.len() && (t[*p] == "+" || t[*p] == "-") {
        let neg = t[*p] == "-";
        *p += 1;
        let (w, _) = term(t, p, consts)?;
        v = if neg { v - w } else { v + w };
    }
    Some((v, ty))
}

fn term(t: &[String], p: &mut usize, consts: &HashMap<String, i64>) -> Option<(i64, Ty)> {
    let tok = t.get(*p)?.clone();
    *p += 1;
    if tok == "(" {
        let v = sum(t, p, consts)?;
        (t.get(*p)? == ")").then(|| *p += 1)?;
        return Some(v);
    }
    if tok == "i32" || tok == "u32" {
        (t.get(*p)? == "(").then(|| *p += 1)?;
        let (v, _) = sum(t, p, consts)?;
        (t.get(*p)? == ")").then(|| *p += 1)?;
        return Some((v, if tok == "i32" { Ty::I } else { Ty::U }));
    }
    if tok.as_bytes()[0].is_ascii_digit() {
        let (digits, ty) = if let Some(d) = tok.strip_suffix('u') { (d, Ty::U) } else if let Some(d) = tok.strip_suffix('i') { (d, Ty::I) } else { (tok.as_str(), Ty::I) };
        return Some((digits.parse().ok()?, ty));
    }
    consts.get(&tok).map(|v| (*v, Ty::U))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn squash(s: &str) -> String {
        s.split_whitespace().collect::<Vec<_>>().join(" ")
    }

    #[test]
    fn loops_with_prelude_bounds_become_blocks() {
        let src = "const N_SEG: u32 = 3u;\nconst N: u32 = N_SEG;\nfn f() {\n    for (var i = 1u; i < N; i = i + 1u) { a[i] = b[i - 1u]; }\n}\n";
        let out = unroll_loops(src);
        assert!(squash(&out).contains("{ var i = 1u; a[i] = b[i - 1u]; }{ var i = 2u; a[i] = b[i - 1u]; }"), "{out}");
        assert!(!out.contains("for ("));
    }

    #[test]
    fn descending_i32_loops_and_nested_loops() {
        let src = "const NC: u32 = 3u;\nconst N_SEG: u32 = 2u;\nfn f() {\n for (var i = 0u; i < N_SEG; i = i + 1u) {\n  for (var n = i32(NC) - 2; n >= 0; n = n - 1) { s = s + c[i * NC + u32(n)]; }\n }\n}\n";
        let out = squash(&unroll_loops(src));
        let inner = |i: u32| format!("{{ var i = {i}u; {{ var n = 1i; s = s + c[i * NC + u32(n)]; }}{{ var n = 0i; s = s + c[i * NC + u32(n)]; }} }}");
        assert!(out.contains(&format!("{}{}", inner(0), inner(1))), "{out}");
    }

    #[test]
    fn loops_that_cannot_be_written_out_are_kept() {
        let keep = [
            // an override bound, unknown to the source
            "override K: u32;\nfn f() { for (var i = 0u; i < K; i = i + 1u) { x = x + 1.0; } }",
            // an early exit
            "const N: u32 = 3u;\nfn f() { for (var i = 0u; i < N; i = i + 1u) { if (x > 1.0) { break; } x = x * 2.0; } }",
            "const N: u32 = 3u;\nfn f() { for (var i = 0u; i < N; i = i + 1u) { if (x > 1.0) { continue; } x = x * 2.0; } }",
            // the variable assigned in the body
            "const N: u32 = 3u;\nfn f() { for (var i = 0u; i < N; i = i + 1u) { i = i + 1u; } }",
            // too many iterations, and a step other than 1
            "fn f() { for (var it = 0; it < 100; it = it + 1) { x = x * 2.0; } }",
            "const N: u32 = 8u;\nfn f() { for (var i = 0u; i < N; i = i + 2u) { x = x * 2.0; } }",
        ];
        for src in keep {
            assert_eq!(unroll_loops(src), src);
        }
    }

    #[test]
    fn comments_do_not_confuse_the_brackets_or_the_checks() {
        let src = "const N: u32 = 2u;\n// for (var i = 0u; i < N; i = i + 1u) { not code }\nfn f() {\n    for (var i = 0u; i < N; i = i + 1u) {\n        // a brace } and a break in a comment\n        x[i] = 0.0; /* { */\n    }\n}\n";
        let out = unroll_loops(src);
        assert_eq!(out.matches("{ var i = ").count(), 2, "{out}");
        assert!(out.contains("// for (var i = 0u; i < N; i = i + 1u) { not code }"));
    }

    #[test]
    fn a_loop_that_never_runs_disappears() {
        let src = "const N: u32 = 1u;\nfn f() { for (var i = 1u; i < N; i = i + 1u) { x[i] = 0.0; } y = 1.0; }";
        assert_eq!(squash(&unroll_loops(src)), "const N: u32 = 1u; fn f() { y = 1.0; }");
    }

    #[test]
    fn constants_may_refer_to_later_ones() {
        let c = integer_constants("const N: u32 = N_SEG;\nconst N_SEG: u32 = 4u;\nconst L: u32 = N_SEG - 1u;\n");
        assert_eq!((c["N"], c["N_SEG"], c["L"]), (4, 4, 3));
    }
}
