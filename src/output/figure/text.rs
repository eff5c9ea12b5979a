//! Text of figures: numbers in scientific notation with a raised exponent (5×10⁻⁷) and units
//! with raised powers (m³ Pa⁻¹ᐟ² s⁻¹), written with Unicode superscripts so that the PNG (drawn
//! with the embedded DejaVu Sans, which has them all) and the SVG (real, editable text) read
//! the same.

/// Superscript forms of `0`..`9`.
const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];

/// The superscript form of a character of an exponent (digits, signs, `/` and `.`), or None.
fn raised(c: char) -> Option<char> {
    match c {
        '0'..='9' => Some(DIGITS[c as usize - '0' as usize]),
        '-' => Some('⁻'),
        '+' => Some('⁺'),
        // U+141F (CANADIAN SYLLABICS FINAL SLASH) is the slash Unicode offers in raised
        // position; DejaVu Sans draws it.
        '/' => Some('ᐟ'),
        '.' => Some('·'),
        _ => None,
    }
}

/// An exponent written raised: `-7` -> `⁻⁷`.
pub fn superscript(s: &str) -> String {
    s.chars().map(|c| raised(c).unwrap_or(c)).collect()
}

/// Units and labels with `^` powers raised: `m^2` -> `m²`, `m^3 Pa^-1/2 s^-1` -> `m³ Pa⁻¹ᐟ² s⁻¹`.
/// A power is the run of digits, signs, `/` and `.` after `^` (a trailing `.` stays on the
/// line); parentheses around it are dropped (`^(-1/2)` -> `⁻¹ᐟ²`).
pub fn units(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut it = s.chars().peekable();
    while let Some(c) = it.next() {
        if c != '^' {
            out.push(c);
            continue;
        }
        let paren = it.peek() == Some(&'(');
        if paren {
            it.next();
        }
        let mut power = String::new();
        while let Some(&n) = it.peek() {
            if raised(n).is_some() {
                power.push(n);
                it.next();
            } else {
                break;
            }
        }
        let tail = if power.ends_with('.') && !paren { power.pop() } else { None };
        if paren && it.peek() == Some(&')') {
            it.next();
        }
        if power.is_empty() {
            out.push('^');
            if paren {
                out.push('(');
            }
        } else {
            out.push_str(&superscript(&power));
        }
        out.extend(tail);
    }
    out
}

/// A tick or legend number: plain decimals for magnitudes in [0.01, 10⁴), otherwise a
/// mantissa of up to three significant digits times a power of ten with the exponent raised
/// (`5×10⁻⁷`, `1.25×10⁸`; `10⁻⁶` for a mantissa of 1). Rounding noise of tick arithmetic
/// (0.30000000000000004) is dropped.
pub fn sci(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if !v.is_finite() {
        return if v.is_nan() { "NaN".into() } else if v > 0.0 { "∞".into() } else { "-∞".into() };
    }
    let a = v.abs();
    if (1e-2..1e4).contains(&a) {
        let s = format!("{v:.6}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        // 6 decimals keep 4 significant digits at 0.01; more would show noise.
        return s.to_string();
    }
    let s = format!("{v:.2e}");
    let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
    let m = m.trim_end_matches('0').trim_end_matches('.');
    let sign = if m.starts_with('-') { "-" } else { "" };
    let body = m.trim_start_matches('-');
    if body == "1" {
        format!("{sign}10{}", superscript(e))
    } else {
        format!("{m}×10{}", superscript(e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_have_raised_exponents() {
        assert_eq!(sci(5e-7), "5×10⁻⁷");
        assert_eq!(sci(1.5e-5), "1.5×10⁻⁵");
        assert_eq!(sci(-2.25e8), "-2.25×10⁸");
        assert_eq!(sci(1e-6), "10⁻⁶");
        assert_eq!(sci(0.30000000000000004), "0.3");
        assert_eq!(sci(2.0), "2");
        assert_eq!(sci(1234.5), "1234.5");
        assert_eq!(sci(0.0), "0");
        assert_eq!(sci(f64::NAN), "NaN");
    }

    #[test]
    fn units_raise_their_powers() {
        assert_eq!(units("valve area (m^2)"), "valve area (m²)");
        assert_eq!(units("m^3 Pa^-1/2 s^-1"), "m³ Pa⁻¹ᐟ² s⁻¹");
        assert_eq!(units("kg/m^3."), "kg/m³.");
        assert_eq!(units("x^(-1/2)"), "x⁻¹ᐟ²");
        assert_eq!(units("a ^ b"), "a ^ b");
        assert_eq!(units("J_vol"), "J_vol");
    }
}
