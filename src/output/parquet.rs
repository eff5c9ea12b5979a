//! results.parquet: the results table as Apache Parquet, written as a run's chunks are
//! assembled (one row group per chunk, so memory stays at one chunk), with the columns' real
//! types: `Int` columns as INT64, `Float` as DOUBLE (an empty cell is null, `NaN` stays NaN),
//! `Text` as UTF-8 strings (dictionary-encoded by the writer: a status column of a million
//! rows is a few bytes per row group). Snappy compression. The key-value metadata carries
//! what identifies the run (the scene's hash, the resolved scene, the run identity).
//!
//! Published like every other output: written to a temporary name, fsynced, renamed.

use super::atomic::TEMP_MARK;
use super::table::{Column, Kind};
use crate::error::Error;
use parquet::basic::{Compression, LogicalType, Repetition, Type as PhysicalType};
use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::file::metadata::KeyValue;
use parquet::schema::types::Type;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The values of an optional column and its definition levels (0: null, for an empty cell),
/// or the first cell that is not a number.
fn optional<T: std::str::FromStr>(cells: &[String]) -> Result<(Vec<T>, Vec<i16>), &str> {
    let mut vals = Vec::with_capacity(cells.len());
    let mut def = Vec::with_capacity(cells.len());
    for v in cells {
        if v.is_empty() {
            def.push(0);
        } else {
            vals.push(v.parse::<T>().map_err(|_| v.as_str())?);
            def.push(1);
        }
    }
    Ok((vals, def))
}

/// A Parquet table being written.
pub struct ParquetTable {
    writer: Option<SerializedFileWriter<BufWriter<File>>>,
    kinds: Vec<Kind>,
    path: PathBuf,
    tmp: PathBuf,
    rows: u64,
}

fn perr(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Output { path: path.to_path_buf(), source: std::io::Error::other(e.to_string()) }
}

impl ParquetTable {
    /// Start `path` with `columns` and key-value `metadata`.
    pub fn create(path: &Path, columns: &[Column], metadata: &[(String, String)]) -> Result<ParquetTable, Error> {
        let fields: Vec<Arc<Type>> = columns
            .iter()
            .map(|c| {
                let (t, rep, logical) = match c.kind {
                    Kind::Int => (PhysicalType::INT64, Repetition::OPTIONAL, None),
                    Kind::Float => (PhysicalType::DOUBLE, Repetition::OPTIONAL, None),
                    Kind::Text => (PhysicalType::BYTE_ARRAY, Repetition::REQUIRED, Some(LogicalType::String)),
                };
                Type::primitive_type_builder(&c.name, t).with_repetition(rep).with_logical_type(logical).build().map(Arc::new).map_err(|e| perr(path, e))
            })
            .collect::<Result<_, _>>()?;
        let schema = Arc::new(Type::group_type_builder("softsweep_results").with_fields(fields).build().map_err(|e| perr(path, e))?);
        let kv: Vec<KeyValue> = metadata.iter().map(|(k, v)| KeyValue::new(k.clone(), v.clone())).collect();
        let props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_created_by(format!("softsweep {}", env!("CARGO_PKG_VERSION")))
            .set_key_value_metadata(Some(kv))
            .build();
        let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let tmp = dir.join(format!(".{name}{TEMP_MARK}{}", std::process::id()));
        let f = File::create(&tmp).map_err(|source| Error::Output { path: path.to_path_buf(), source })?;
        let writer = SerializedFileWriter::new(BufWriter::new(f), schema, Arc::new(props)).map_err(|e| perr(path, e))?;
        Ok(ParquetTable { writer: Some(writer), kinds: columns.iter().map(|c| c.kind).collect(), path: path.to_path_buf(), tmp, rows: 0 })
    }

    /// Append one row group from CSV text (records without a header, as in a chunk file).
    pub fn push_csv(&mut self, text: &str) -> Result<(), Error> {
        let path = self.path.clone();
        let mut r = csv::ReaderBuilder::new().has_headers(false).from_reader(text.as_bytes());
        let n = self.kinds.len();
        let mut cols: Vec<Vec<String>> = vec![vec![]; n];
        for rec in r.records() {
            let rec = rec.map_err(|e| perr(&path, format!("a chunk row: {e}")))?;
            if rec.len() != n {
                return Err(perr(&path, format!("a chunk row has {} cells, the header {n}", rec.len())));
            }
            for (c, v) in cols.iter_mut().zip(rec.iter()) {
                c.push(v.to_string());
            }
        }
        let count = cols.first().map(Vec::len).unwrap_or(0);
        if count == 0 {
            return Ok(());
        }
        let w = self.writer.as_mut().ok_or_else(|| perr(&path, "the table is closed"))?;
        let mut rg = w.next_row_group().map_err(|e| perr(&path, e))?;
        let mut k = 0;
        while let Some(mut col) = rg.next_column().map_err(|e| perr(&path, e))? {
            let cells = &cols[k];
            let bad = |v: &str| perr(&path, format!("column {}: `{v}` is not a number", k + 1));
            match self.kinds[k] {
                Kind::Int => {
                    let (vals, def) = optional::<i64>(cells).map_err(bad)?;
                    col.typed::<Int64Type>().write_batch(&vals, Some(&def), None).map_err(|e| perr(&path, e))?;
                }
                Kind::Float => {
                    let (vals, def) = optional::<f64>(cells).map_err(bad)?;
                    col.typed::<DoubleType>().write_batch(&vals, Some(&def), None).map_err(|e| perr(&path, e))?;
                }
                Kind::Text => {
                    let vals: Vec<ByteArray> = cells.iter().map(|v| ByteArray::from(v.as_str())).collect();
                    col.typed::<ByteArrayType>().write_batch(&vals, None, None).map_err(|e| perr(&path, e))?;
                }
            }
            col.close().map_err(|e| perr(&path, e))?;
            k += 1;
        }
        rg.close().map_err(|e| perr(&path, e))?;
        self.rows += count as u64;
        Ok(())
    }

    /// Close the file, fsync it and rename it into place; the rows written.
    pub fn finish(mut self) -> Result<u64, Error> {
        let path = self.path.clone();
        let w = self.writer.take().ok_or_else(|| perr(&path, "the table is closed"))?;
        let buf = w.into_inner().map_err(|e| perr(&path, e))?;
        let f = buf.into_inner().map_err(|e| perr(&path, e.error()))?;
        let io = |source| Error::Output { path: path.clone(), source };
        f.sync_all().map_err(io)?;
        std::fs::rename(&self.tmp, &path).map_err(io)?;
        if let Some(d) = path.parent().and_then(|d| File::open(if d.as_os_str().is_empty() { Path::new(".") } else { d }).ok()) {
            let _ = d.sync_all();
        }
        Ok(self.rows)
    }
}

impl Drop for ParquetTable {
    /// A table dropped unfinished leaves no file.
    fn drop(&mut self) {
        if self.writer.is_some() {
            self.writer = None;
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;

    #[test]
    fn typed_columns_nulls_and_metadata_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.parquet");
        let cols = vec![Column::new("case", Kind::Int, true), Column::new("x", Kind::Float, true), Column::new("status", Kind::Text, true)];
        let mut t = ParquetTable::create(&p, &cols, &[("softsweep.scene_sha256".into(), "abc".into())]).unwrap();
        t.push_csv("0,1.5,ok\n1,,\"failed, twice\"\n").unwrap();
        t.push_csv("2,NaN,ok\n").unwrap();
        assert_eq!(t.finish().unwrap(), 3);
        let r = SerializedFileReader::new(File::open(&p).unwrap()).unwrap();
        let md = r.metadata();
        assert_eq!(md.num_row_groups(), 2);
        let kv = md.file_metadata().key_value_metadata().unwrap();
        assert_eq!(kv[0].value.as_deref(), Some("abc"));
        let rows: Vec<Vec<Field>> = r.get_row_iter(None).unwrap().map(|row| row.unwrap().get_column_iter().map(|(_, f)| f.clone()).collect()).collect();
        assert_eq!(rows[0], vec![Field::Long(0), Field::Double(1.5), Field::Str("ok".into())]);
        assert_eq!(rows[1], vec![Field::Long(1), Field::Null, Field::Str("failed, twice".into())]);
        assert!(matches!(rows[2][1], Field::Double(v) if v.is_nan()));
    }

    #[test]
    fn an_unfinished_table_leaves_no_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.parquet");
        let mut t = ParquetTable::create(&p, &[Column::new("case", Kind::Int, true)], &[]).unwrap();
        assert!(t.push_csv("x\n").is_err());
        drop(t);
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
