//! Buffer layouts declared once in Rust: a per-case record of named fields (lengths in REAL
//! values), whose offsets the host uses to pack and decode and the kernel reads from the
//! prelude as `const <PREFIX>_<FIELD>: u32` (and `<PREFIX>_STRIDE`), so neither side writes an
//! offset by hand.

/// A per-case record layout.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    prefix: &'static str,
    fields: Vec<(&'static str, usize, usize)>,
    stride: usize,
}

impl Layout {
    /// An empty layout; its constants are named `<prefix>_<FIELD>`.
    pub fn new(prefix: &'static str) -> Layout {
        Layout { prefix, fields: vec![], stride: 0 }
    }
    /// Append a field of `len` values.
    pub fn field(mut self, name: &'static str, len: usize) -> Layout {
        self.fields.push((name, self.stride, len));
        self.stride += len;
        self
    }
    /// Offset of a field within a record. Panics on a name the layout does not declare (a
    /// programming error, caught by the layout tests).
    pub fn at(&self, name: &str) -> usize {
        self.fields.iter().find(|f| f.0 == name).map(|f| f.1).unwrap_or_else(|| panic!("layout {}: no field `{name}`", self.prefix))
    }
    /// Length of a field.
    pub fn len(&self, name: &str) -> usize {
        self.fields.iter().find(|f| f.0 == name).map(|f| f.2).unwrap_or_else(|| panic!("layout {}: no field `{name}`", self.prefix))
    }
    /// Values per record.
    pub fn stride(&self) -> usize {
        self.stride
    }
    /// Whether the layout has no fields.
    pub fn is_empty(&self) -> bool {
        self.fields.is_empty()
    }
    /// The WGSL constants naming each field's offset, and the stride.
    pub fn wgsl(&self) -> String {
        let mut s = String::new();
        for (name, off, _) in &self.fields {
            s += &format!("const {}_{}: u32 = {off}u;\n", self.prefix, name.to_uppercase());
        }
        s += &format!("const {}_STRIDE: u32 = {}u;\n", self.prefix, self.stride);
        s
    }
    /// The WGSL constant names of the fields (for the tests that every field is used).
    pub fn constant_names(&self) -> Vec<String> {
        self.fields.iter().map(|(n, _, _)| format!("{}_{}", self.prefix, n.to_uppercase())).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_follow_the_declaration_order() {
        let l = Layout::new("ST").field("y", 3).field("ev", 8).field("cycle", 1);
        assert_eq!((l.at("y"), l.at("ev"), l.at("cycle"), l.stride()), (0, 3, 11, 12));
        assert!(l.wgsl().contains("const ST_EV: u32 = 3u;\n"));
        assert!(l.wgsl().ends_with("const ST_STRIDE: u32 = 12u;\n"));
    }
}
