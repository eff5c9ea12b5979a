//! results.parquet (`[output] format`, `--format`): typed columns equal to results.csv cell for
//! cell, a row group per chunk, the run's identity in the metadata; resume, shards and merge
//! as for CSV.

mod common;

use parquet::basic::Type as PhysicalType;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::record::Field;
use std::path::Path;
use std::process::Command;

fn run(dir: &Path, args: &[&str]) {
    let out = Command::new(common::bin()).args(args).current_dir(dir).output().unwrap();
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

/// Every row of a Parquet file as fields.
fn parquet_rows(p: &Path) -> Vec<Vec<(String, Field)>> {
    let r = SerializedFileReader::new(std::fs::File::open(p).unwrap()).unwrap();
    r.get_row_iter(None).unwrap().map(|row| row.unwrap().get_column_iter().map(|(n, f)| (n.clone(), f.clone())).collect()).collect()
}

/// A Parquet field as results.csv writes the cell.
fn as_csv(f: &Field) -> String {
    match f {
        Field::Null => String::new(),
        Field::Long(v) => v.to_string(),
        Field::Double(v) => softsweep::output::fmt_f64(*v),
        Field::Str(s) => s.clone(),
        other => panic!("unexpected field {other:?}"),
    }
}

#[test]
fn parquet_equals_csv_with_types_metadata_and_a_row_group_per_chunk() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), common::small_scene("pq", "[output]\nwork = true\nformat = \"both\"\n")).unwrap();
    run(dir.path(), &["run", "s.toml", "--out", "o", "--chunk", "4", "-q"]);
    let pq = dir.path().join("o/results.parquet");
    let mut csv = csv::Reader::from_path(dir.path().join("o/results.csv")).unwrap();
    let header: Vec<String> = csv.headers().unwrap().iter().map(String::from).collect();
    let records: Vec<Vec<String>> = csv.records().map(|r| r.unwrap().iter().map(String::from).collect()).collect();
    let rows = parquet_rows(&pq);
    assert_eq!(rows.len(), records.len());
    for (row, rec) in rows.iter().zip(&records) {
        assert_eq!(row.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>(), header);
        assert_eq!(row.iter().map(|(_, f)| as_csv(f)).collect::<Vec<_>>(), *rec);
    }
    let r = SerializedFileReader::new(std::fs::File::open(&pq).unwrap()).unwrap();
    let md = r.metadata();
    assert_eq!(md.num_row_groups(), 2, "6 cases in chunks of 4: two row groups");
    let schema = md.file_metadata().schema_descr();
    let ty = |name: &str| schema.columns().iter().find(|c| c.name() == name).map(|c| c.physical_type()).unwrap();
    assert_eq!(ty("case"), PhysicalType::INT64);
    assert_eq!(ty("j_vol"), PhysicalType::DOUBLE);
    assert_eq!(ty("status"), PhysicalType::BYTE_ARRAY);
    assert_eq!(ty("steps"), PhysicalType::INT64);
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("o/summary.json")).unwrap()).unwrap();
    let kv = md.file_metadata().key_value_metadata().unwrap();
    let meta = |k: &str| kv.iter().find(|e| e.key == k).and_then(|e| e.value.clone()).unwrap();
    assert_eq!(meta("softsweep.scene_sha256"), summary["scene"]["sha256"].as_str().unwrap());
    assert_eq!(meta("softsweep.model"), "robot");
    assert!(meta("softsweep.scene_text").contains("name = \"pq\""));
    assert!(summary["files"].as_array().unwrap().iter().any(|f| f == "results.parquet"));
}

#[test]
fn parquet_alone_resumes_and_merges_as_csv_does() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), common::small_scene("pqm", "")).unwrap();
    run(dir.path(), &["run", "s.toml", "--out", "one", "--format", "parquet", "--chunk", "2", "--keep-chunks", "-q"]);
    assert!(!dir.path().join("one/results.csv").exists(), "--format parquet writes no results.csv");
    let one = std::fs::read(dir.path().join("one/results.parquet")).unwrap();
    // Every chunk kept: a resume rebuilds the same file byte for byte.
    run(dir.path(), &["run", "s.toml", "--out", "one", "--format", "parquet", "--chunk", "2", "--resume", "-q"]);
    assert_eq!(std::fs::read(dir.path().join("one/results.parquet")).unwrap(), one);
    // Three shards merged to Parquet hold the single run's rows.
    for k in 1..=3 {
        run(dir.path(), &["run", "s.toml", "--shard", &format!("{k}/3"), "--out", &format!("parts/{k}"), "--chunk", "2", "-q"]);
    }
    run(dir.path(), &["merge", "parts/3", "parts/1", "parts/2", "--out", "merged", "--format", "parquet"]);
    assert_eq!(parquet_rows(&dir.path().join("merged/results.parquet")), parquet_rows(&dir.path().join("one/results.parquet")));
    // Byte for byte, as docs/CLUSTER.md promises, also where the shards cut the chunks
    // (4 cases a chunk, shards of 2: the parts' chunks end at cases 2 and 4).
    run(dir.path(), &["run", "s.toml", "--out", "four", "--format", "parquet", "--chunk", "4", "-q"]);
    for k in 1..=3 {
        run(dir.path(), &["run", "s.toml", "--shard", &format!("{k}/3"), "--out", &format!("p4/{k}"), "--chunk", "4", "-q"]);
    }
    run(dir.path(), &["merge", "p4/1", "p4/2", "p4/3", "--out", "m4", "--format", "parquet"]);
    assert_eq!(std::fs::read(dir.path().join("m4/results.parquet")).unwrap(), std::fs::read(dir.path().join("four/results.parquet")).unwrap());
    // A later CSV run into the same folder retires the stale Parquet file.
    run(dir.path(), &["run", "s.toml", "--out", "one", "--chunk", "2", "-q"]);
    assert!(dir.path().join("one/results.csv").exists() && !dir.path().join("one/results.parquet").exists());
}

#[test]
fn a_design_run_in_parquet_keeps_results_csv_for_rsm() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    run(dir.path(), &["run", root.join("sweeps/robot-bbd.toml").to_str().unwrap(), "--out", "bbd", "--format", "parquet", "-q"]);
    assert!(dir.path().join("bbd/results.csv").exists() && dir.path().join("bbd/results.parquet").exists());
    assert_eq!(parquet_rows(&dir.path().join("bbd/results.parquet")).len(), 13);
}
