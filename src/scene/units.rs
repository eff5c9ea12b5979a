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

/// Value of a pressure unit in Pa.
pub fn pressure_unit(name: &str) -> Option<f64> {
    PRESSURE_UNITS.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
}

/// Value of a length unit in m.
pub fn length_unit(name: &str) -> Option<f64> {
    LENGTH_UNITS.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
}

/// The names of a unit table, for messages ("Pa, kPa, ...").
pub fn names(table: &[(&str, f64)]) -> String {
    table.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
}
