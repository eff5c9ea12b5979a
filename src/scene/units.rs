//! Units a scene may state, with their value in SI (one table for every model).

/// Pressure (and stress) units with their value in Pa.
pub const PRESSURE_UNITS: &[(&str, f64)] = &[
    ("Pa", 1.0),
    ("kPa", 1e3),
    ("100kPa", 1e5),
    ("bar", 1e5),
    ("MPa", 1e6),
    ("psi", 6894.757293168361),
];

/// Length units with their value in m.
pub const LENGTH_UNITS: &[(&str, f64)] = &[("m", 1.0), ("cm", 1e-2), ("mm", 1e-3), ("in", 0.0254)];

/// The names of a unit table, for messages ("Pa, kPa, ...").
pub fn names(table: &[(&str, f64)]) -> String {
    table.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
}

/// The value in SI of unit `name` from `table`, or the message naming what was expected
/// (`what`: "length", "pressure", "stress").
pub fn lookup(table: &[(&str, f64)], name: &str, what: &str) -> Result<f64, String> {
    table.iter().find(|(n, _)| *n == name).map(|(_, v)| *v).ok_or_else(|| format!("unknown {what} unit `{name}`; expected one of {}", names(table)))
}
