//! Typed table cells: one results row is a list of [`Cell`]s under a header of [`Column`]s.
//! The CSV text of a cell round-trips ([`Cell::parse`] reads it back under its column's kind),
//! so outputs assembled from chunk files equal those built from outcomes in memory.

use super::fmt_f64;
use serde_json::Value;
use std::borrow::Cow;

/// The type of a column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A whole number (indices, counts, flags).
    Int,
    /// A float (NaN allowed; empty when absent).
    Float,
    /// Text (statuses, messages).
    Text,
}

/// A column of a results table.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Header name.
    pub name: String,
    /// Type.
    pub kind: Kind,
    /// Whether the column is part of a case's JSON (summary.json `best`).
    pub summary: bool,
}

impl Column {
    /// A column.
    pub fn new(name: impl Into<String>, kind: Kind, summary: bool) -> Column {
        Column { name: name.into(), kind, summary }
    }
}

/// One cell.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// Whole number.
    Int(i64),
    /// Float (NaN written as `NaN`).
    Float(f64),
    /// Static text (a status name).
    Str(&'static str),
    /// Text.
    Text(String),
    /// Absent value (written empty; null in JSON).
    Empty,
}

impl Cell {
    /// An optional float: empty when absent.
    pub fn opt(v: Option<f64>) -> Cell {
        v.map(Cell::Float).unwrap_or(Cell::Empty)
    }
    /// The CSV text.
    pub fn text(&self) -> Cow<'_, str> {
        match self {
            Cell::Int(v) => Cow::Owned(v.to_string()),
            Cell::Float(v) => Cow::Owned(fmt_f64(*v)),
            Cell::Str(s) => Cow::Borrowed(s),
            Cell::Text(s) => Cow::Borrowed(s),
            Cell::Empty => Cow::Borrowed(""),
        }
    }
    /// The JSON value (non-finite floats and absent values are null).
    pub fn json(&self) -> Value {
        match self {
            Cell::Int(v) => Value::from(*v),
            Cell::Float(v) => super::json_num(*v),
            Cell::Str(s) => Value::from(*s),
            Cell::Text(s) => Value::from(s.as_str()),
            Cell::Empty => Value::Null,
        }
    }
    /// The numeric value (NaN for text and absent values).
    pub fn number(&self) -> f64 {
        match self {
            Cell::Int(v) => *v as f64,
            Cell::Float(v) => *v,
            _ => f64::NAN,
        }
    }
    /// Read a cell back from its CSV text under `kind`.
    pub fn parse(s: &str, kind: Kind) -> Cell {
        if s.is_empty() && kind != Kind::Text {
            return Cell::Empty;
        }
        match kind {
            Kind::Int => s.parse().map(Cell::Int).unwrap_or_else(|_| Cell::Text(s.to_string())),
            Kind::Float => s.parse().map(Cell::Float).unwrap_or_else(|_| Cell::Text(s.to_string())),
            Kind::Text => Cell::Text(s.to_string()),
        }
    }
}

/// The JSON object of a row's summary columns.
pub fn row_json(columns: &[Column], row: &[Cell]) -> Value {
    let mut m = serde_json::Map::new();
    for (c, v) in columns.iter().zip(row) {
        if c.summary {
            m.insert(c.name.clone(), v.json());
        }
    }
    Value::Object(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_round_trip_through_their_text() {
        for (c, k) in [
            (Cell::Int(-42), Kind::Int),
            (Cell::Float(0.16015856604137627), Kind::Float),
            (Cell::Float(3.609146178412524e-7), Kind::Float),
            (Cell::Float(1e300), Kind::Float),
            (Cell::Empty, Kind::Float),
            (Cell::Text("a, \"quoted\" message".into()), Kind::Text),
        ] {
            assert_eq!(Cell::parse(&c.text(), k), c);
        }
        assert!(Cell::parse("NaN", Kind::Float).number().is_nan());
        assert_eq!(Cell::Float(f64::NAN).json(), Value::Null);
        assert_eq!(Cell::Int(3).json(), serde_json::json!(3));
    }
}
