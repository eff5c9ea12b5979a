//! Dotted keys naming the scalars of a scene, for sweep axes and `--set` overrides.
//!
//! Forms (indices are 1-based segment numbers):
//! `fluid.density`, `fluid.discharge_coefficient`,
//! `valves.<i>.k|area|cd` (also `valves.k<i>`, `valves.area<i>`, `valves.cd<i>`),
//! `accumulators.<i>.vref|radius|length|scale|c<n>` (also `accumulators.scale<i>` etc.),
//! `laminar.pressure`, `input.low|amplitude|period|frequency|duty|rise`,
//! `locomotion.alpha|beta|length`, `events.contact|anchor`,
//! `objective.c1|c2|c3`, `solver.rtol|atol|dt|steady_tol|cycles|max_cycles`.

/// A scalar of the scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Key {
    /// fluid.density
    Density,
    /// fluid.discharge_coefficient
    Cd,
    /// valves.<i>.k
    ValveK(usize),
    /// valves.<i>.area
    ValveArea(usize),
    /// valves.<i>.cd
    ValveCd(usize),
    /// accumulators.<i>.vref
    Vref(usize),
    /// accumulators.<i>.radius
    Radius(usize),
    /// accumulators.<i>.length
    Length(usize),
    /// accumulators.<i>.scale
    Scale(usize),
    /// accumulators.<i>.c<n> (n 1-based)
    Coeff(usize, usize),
    /// laminar.pressure
    Laminar,
    /// input.low
    Low,
    /// input.amplitude
    Amplitude,
    /// input.period
    Period,
    /// input.frequency in Hz (sets the period to 1 / f; the seed names input frequency as
    /// future work).
    Frequency,
    /// input.duty
    Duty,
    /// input.rise
    Rise,
    /// locomotion.alpha (deg)
    LocoAlpha,
    /// locomotion.beta (deg)
    LocoBeta,
    /// locomotion.length (m)
    LocoLength,
    /// events.contact
    Contact,
    /// events.anchor
    Anchor,
    /// objective.c1..c3 (0-based index)
    Weight(usize),
    /// solver.rtol
    Rtol,
    /// solver.atol
    Atol,
    /// solver.dt
    Dt,
    /// solver.steady_tol
    SteadyTol,
    /// solver.warp
    Warp,
    /// solver.cycles (a whole number; 0 means: run to the steady state)
    Cycles,
    /// solver.max_cycles
    MaxCycles,
}

/// Help text listing the key forms.
pub const KEY_FORMS: &str = "fluid.density, fluid.discharge_coefficient, valves.<i>.k|area|cd (or valves.k<i>, valves.area<i>), \
accumulators.<i>.vref|radius|length|scale|c<n> (or accumulators.scale<i>), laminar.pressure, \
input.low|amplitude|period|duty|rise, events.contact|anchor, objective.c1|c2|c3, solver.rtol|atol|dt|steady_tol|cycles|max_cycles";

fn split_index(s: &str) -> Option<(&str, usize)> {
    let pos = s.find(|c: char| c.is_ascii_digit())?;
    let (f, i) = s.split_at(pos);
    i.parse().ok().map(|i| (f, i))
}

/// Parse a dotted key for a scene with `n` segments and `orders[i]` coefficients per accumulator.
pub fn parse_key(key: &str, n: usize, orders: &[usize]) -> Result<Key, String> {
    let parts: Vec<&str> = key.split('.').collect();
    let seg = |i: usize| -> Result<usize, String> {
        if i >= 1 && i <= n {
            Ok(i - 1)
        } else {
            Err(format!("segment index {i} is out of range 1..={n}"))
        }
    };
    let unknown = || format!("unknown key `{key}`; expected one of: {KEY_FORMS}");
    let (group, idx, field): (&str, Option<usize>, &str) = match parts.as_slice() {
        [g, f] => match *g {
            "valves" | "accumulators" => match split_index(f) {
                Some((f, i)) if !f.is_empty() && f != "c" => (g, Some(i), f),
                _ => return Err(unknown()),
            },
            _ => (g, None, f),
        },
        [g, i, f] if *g == "valves" || *g == "accumulators" => match i.parse::<usize>() {
            Ok(i) => (g, Some(i), f),
            Err(_) => return Err(unknown()),
        },
        _ => return Err(unknown()),
    };
    let k = match (group, idx, field) {
        ("fluid", None, "density") => Key::Density,
        ("fluid", None, "discharge_coefficient") => Key::Cd,
        ("valves", Some(i), "k") => Key::ValveK(seg(i)?),
        ("valves", Some(i), "area") => Key::ValveArea(seg(i)?),
        ("valves", Some(i), "cd") => Key::ValveCd(seg(i)?),
        ("accumulators", Some(i), "vref") => Key::Vref(seg(i)?),
        ("accumulators", Some(i), "radius") => Key::Radius(seg(i)?),
        ("accumulators", Some(i), "length") => Key::Length(seg(i)?),
        ("accumulators", Some(i), "scale") => Key::Scale(seg(i)?),
        ("accumulators", Some(i), f) if f.starts_with('c') && f[1..].parse::<usize>().is_ok() => {
            let s = seg(i)?;
            let c: usize = f[1..].parse().unwrap();
            if c == 0 || c > orders[s] {
                return Err(format!("accumulator {i} has coefficients c1..c{}, not c{c}", orders[s]));
            }
            Key::Coeff(s, c - 1)
        }
        ("laminar", None, "pressure") => Key::Laminar,
        ("input", None, "low") => Key::Low,
        ("input", None, "amplitude") => Key::Amplitude,
        ("input", None, "period") => Key::Period,
        ("input", None, "frequency") => Key::Frequency,
        ("input", None, "duty") => Key::Duty,
        ("input", None, "rise") => Key::Rise,
        ("locomotion", None, "alpha") => Key::LocoAlpha,
        ("locomotion", None, "beta") => Key::LocoBeta,
        ("locomotion", None, "length") => Key::LocoLength,
        ("events", None, "contact") => Key::Contact,
        ("events", None, "anchor") => Key::Anchor,
        ("objective", None, "c1") => Key::Weight(0),
        ("objective", None, "c2") => Key::Weight(1),
        ("objective", None, "c3") => Key::Weight(2),
        ("solver", None, "rtol") => Key::Rtol,
        ("solver", None, "atol") => Key::Atol,
        ("solver", None, "dt") => Key::Dt,
        ("solver", None, "steady_tol") => Key::SteadyTol,
        ("solver", None, "warp") => Key::Warp,
        ("solver", None, "cycles") => Key::Cycles,
        ("solver", None, "max_cycles") => Key::MaxCycles,
        _ => return Err(unknown()),
    };
    Ok(k)
}

impl Key {
    /// Whether two keys set the same model quantity (a valve's K by `k` or by `area`; an
    /// accumulator's reference volume by `vref` or by `radius`/`length`).
    pub fn overlaps(&self, other: &Key) -> bool {
        use Key::*;
        match (*self, *other) {
            (ValveK(a) | ValveArea(a), ValveK(b) | ValveArea(b)) => a == b,
            (Vref(a) | Radius(a) | Length(a), Vref(b) | Radius(b) | Length(b)) => a == b,
            (Period | Frequency, Period | Frequency) => true,
            (a, b) => a == b,
        }
    }

    /// Canonical dotted name (1-based indices).
    pub fn canonical(&self) -> String {
        match *self {
            Key::Density => "fluid.density".into(),
            Key::Cd => "fluid.discharge_coefficient".into(),
            Key::ValveK(i) => format!("valves.{}.k", i + 1),
            Key::ValveArea(i) => format!("valves.{}.area", i + 1),
            Key::ValveCd(i) => format!("valves.{}.cd", i + 1),
            Key::Vref(i) => format!("accumulators.{}.vref", i + 1),
            Key::Radius(i) => format!("accumulators.{}.radius", i + 1),
            Key::Length(i) => format!("accumulators.{}.length", i + 1),
            Key::Scale(i) => format!("accumulators.{}.scale", i + 1),
            Key::Coeff(i, n) => format!("accumulators.{}.c{}", i + 1, n + 1),
            Key::Laminar => "laminar.pressure".into(),
            Key::Low => "input.low".into(),
            Key::Amplitude => "input.amplitude".into(),
            Key::Period => "input.period".into(),
            Key::Frequency => "input.frequency".into(),
            Key::Duty => "input.duty".into(),
            Key::Rise => "input.rise".into(),
            Key::LocoAlpha => "locomotion.alpha".into(),
            Key::LocoBeta => "locomotion.beta".into(),
            Key::LocoLength => "locomotion.length".into(),
            Key::Contact => "events.contact".into(),
            Key::Anchor => "events.anchor".into(),
            Key::Weight(j) => format!("objective.c{}", j + 1),
            Key::Rtol => "solver.rtol".into(),
            Key::Atol => "solver.atol".into(),
            Key::Dt => "solver.dt".into(),
            Key::SteadyTol => "solver.steady_tol".into(),
            Key::Warp => "solver.warp".into(),
            Key::Cycles => "solver.cycles".into(),
            Key::MaxCycles => "solver.max_cycles".into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_index_forms_parse_to_the_same_key() {
        let o = [4, 4, 4];
        assert_eq!(parse_key("valves.area2", 3, &o).unwrap(), Key::ValveArea(1));
        assert_eq!(parse_key("valves.2.area", 3, &o).unwrap(), Key::ValveArea(1));
        assert_eq!(parse_key("accumulators.3.c4", 3, &o).unwrap(), Key::Coeff(2, 3));
        assert_eq!(parse_key("accumulators.scale1", 3, &o).unwrap(), Key::Scale(0));
        assert_eq!(parse_key("input.amplitude", 3, &o).unwrap(), Key::Amplitude);
    }

    #[test]
    fn bad_keys_say_what_is_expected() {
        let o = [4, 4, 4];
        assert!(parse_key("valves.area4", 3, &o).unwrap_err().contains("out of range"));
        assert!(parse_key("accumulators.1.c5", 3, &o).unwrap_err().contains("c1..c4"));
        assert!(parse_key("valve.area2", 3, &o).unwrap_err().contains("expected one of"));
        assert!(parse_key("input.ampl", 3, &o).unwrap_err().contains("unknown key"));
    }
}
