//! Result files (`runs.csv`, `summary.json`) written whole, and plain-text tables for the terminal.
//!
//! Every file is written to a temporary name in its destination folder, flushed to disk, then
//! renamed over the final name (by `altruist-io`): an interrupted run leaves either the previous
//! file or the complete new one, never a truncated file under the final name.

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// File name of the per-run table.
pub const RUNS_CSV: &str = "runs.csv";
/// File name of the summary.
pub const SUMMARY_JSON: &str = "summary.json";

/// Errors of the output functions.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum OutputError {
    /// A row with a different number of fields than there are columns.
    #[error("row {row} has {got} fields, the table has {expected} columns")]
    RowWidth {
        /// Index of the row.
        row: usize,
        /// Number of columns.
        expected: usize,
        /// Number of fields of the row.
        got: usize,
    },
    /// Two columns with the same name.
    #[error("duplicate column name {0:?}")]
    DuplicateColumn(String),
    /// A path without a file name.
    #[error("{0} has no file name")]
    NoFileName(PathBuf),
    /// An I/O failure, with the path concerned.
    #[error("{path}: {source}")]
    Io {
        /// File or folder.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// Serialisation to JSON failed.
    #[error("cannot serialise to JSON: {0}")]
    Json(#[from] serde_json::Error),
}

/// One cell of a [`Table`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Value {
    /// No value (an empty CSV field, JSON `null`).
    Missing,
    /// A boolean.
    Bool(bool),
    /// A signed integer.
    Int(i64),
    /// An unsigned integer (seeds).
    UInt(u64),
    /// A float, written with round-trip precision.
    Float(f64),
    /// Text.
    Text(String),
}

impl Value {
    /// The number it holds (integers as `f64`), if any.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Self::Float(x) => Some(*x),
            Self::Int(i) => Some(*i as f64),
            Self::UInt(u) => Some(*u as f64),
            _ => None,
        }
    }

    /// The CSV field, unquoted: integers in decimal, floats as the shortest text that parses back
    /// to the same `f64` (`NaN`, `inf`, `-inf` for the non-finite), booleans `true`/`false`.
    fn raw(&self) -> String {
        match self {
            Self::Missing => String::new(),
            Self::Bool(b) => b.to_string(),
            Self::Int(v) => v.to_string(),
            Self::UInt(v) => v.to_string(),
            // `Debug` is Rust's shortest round-trip form, with an exponent for large and small.
            Self::Float(v) => format!("{v:?}"),
            Self::Text(s) => s.clone(),
        }
    }

    fn is_numeric(&self) -> bool {
        matches!(self, Self::Int(_) | Self::UInt(_) | Self::Float(_))
    }

    fn display(&self, float_digits: usize) -> String {
        match self {
            Self::Float(v) if v.is_finite() => format!("{v:.float_digits$}"),
            Self::Float(v) => format!("{v:?}"),
            other => other.raw(),
        }
    }
}

macro_rules! value_from {
    ($($t:ty => $variant:ident via $conv:expr),* $(,)?) => {$(
        impl From<$t> for Value {
            fn from(v: $t) -> Self {
                Self::$variant($conv(v))
            }
        }
    )*};
}

value_from! {
    bool => Bool via std::convert::identity,
    i32 => Int via i64::from,
    i64 => Int via std::convert::identity,
    u32 => UInt via u64::from,
    u64 => UInt via std::convert::identity,
    f32 => Float via f64::from,
    f64 => Float via std::convert::identity,
    String => Text via std::convert::identity,
    &str => Text via String::from,
}

impl From<usize> for Value {
    fn from(v: usize) -> Self {
        // Lossless on every supported target (pointers ≤ 64 bits).
        Self::UInt(v as u64)
    }
}

impl<T: Into<Value>> From<Option<T>> for Value {
    fn from(v: Option<T>) -> Self {
        v.map_or(Self::Missing, Into::into)
    }
}

/// A table of named columns, one row per run; every row has one value per column.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Table {
    columns: Vec<String>,
    rows: Vec<Vec<Value>>,
}

impl Table {
    /// An empty table with these columns (names must be distinct).
    pub fn new<I, S>(columns: I) -> Result<Self, OutputError>
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        let columns: Vec<String> = columns.into_iter().map(Into::into).collect();
        for (i, c) in columns.iter().enumerate() {
            if columns[..i].contains(c) {
                return Err(OutputError::DuplicateColumn(c.clone()));
            }
        }
        Ok(Self { columns, rows: Vec::new() })
    }

    /// Appends a row, which must have one value per column.
    pub fn push_row(&mut self, row: Vec<Value>) -> Result<(), OutputError> {
        if row.len() != self.columns.len() {
            return Err(OutputError::RowWidth { row: self.rows.len(), expected: self.columns.len(), got: row.len() });
        }
        self.rows.push(row);
        Ok(())
    }

    /// Column names.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// Rows, in insertion order.
    pub fn rows(&self) -> &[Vec<Value>] {
        &self.rows
    }

    /// The table as CSV (RFC 4180 quoting, `\n` line ends, a header line first).
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        push_csv_line(&mut out, self.columns.iter().map(|c| csv_field(c)));
        for row in &self.rows {
            push_csv_line(&mut out, row.iter().map(|v| csv_field(&v.raw())));
        }
        out
    }

    /// The table as aligned plain text: numbers right-aligned with `float_digits` decimals for
    /// floats, text left-aligned, a dashed rule under the header.
    pub fn render_text(&self, float_digits: usize) -> String {
        let cells: Vec<Vec<String>> =
            self.rows.iter().map(|r| r.iter().map(|v| v.display(float_digits)).collect()).collect();
        let widths: Vec<usize> = (0..self.columns.len())
            .map(|j| {
                cells
                    .iter()
                    .map(|r| r[j].chars().count())
                    .chain(std::iter::once(self.columns[j].chars().count()))
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        // A column is right-aligned when all its present values are numbers.
        let right: Vec<bool> = (0..self.columns.len())
            .map(|j| self.rows.iter().all(|r| r[j].is_numeric() || r[j] == Value::Missing) && !self.rows.is_empty())
            .collect();
        let mut out = String::new();
        let line = |out: &mut String, fields: &mut dyn Iterator<Item = &str>| {
            let mut s = String::new();
            for (j, f) in fields.enumerate() {
                if j > 0 {
                    s.push_str("  ");
                }
                let pad = widths[j] - f.chars().count();
                if right[j] {
                    s.extend(std::iter::repeat_n(' ', pad));
                    s.push_str(f);
                } else {
                    s.push_str(f);
                    s.extend(std::iter::repeat_n(' ', pad));
                }
            }
            let _ = writeln!(out, "{}", s.trim_end());
        };
        line(&mut out, &mut self.columns.iter().map(String::as_str));
        let rule: Vec<String> = widths.iter().map(|w| "-".repeat(*w)).collect();
        line(&mut out, &mut rule.iter().map(String::as_str));
        for r in &cells {
            line(&mut out, &mut r.iter().map(String::as_str));
        }
        out
    }
}

fn push_csv_line<I: Iterator<Item = String>>(out: &mut String, fields: I) {
    for (i, f) in fields.enumerate() {
        if i > 0 {
            out.push(',');
        }
        out.push_str(&f);
    }
    out.push('\n');
}

/// A CSV field, quoted (quotes doubled) when it holds a comma, a quote or a line break.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.to_owned() }
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |source| OutputError::Io { path: path.to_path_buf(), source }
}

/// Writes `contents` to `path` whole, through the workspace's one atomic writer,
/// [`altruist_io::write_atomic`]: a temporary file beside it, flushed to disk, renamed over `path`
/// (at the commit of an open [`altruist_io::Transaction`]). On failure nothing is left.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), OutputError> {
    altruist_io::write_atomic(path, contents).map_err(|e| match e {
        altruist_io::WriteError::NoFileName(p) => OutputError::NoFileName(p),
        altruist_io::WriteError::Io { path, error } => OutputError::Io { path, source: error },
        other => OutputError::Io { path: path.to_path_buf(), source: std::io::Error::other(other.to_string()) },
    })
}

/// Writes `table` as `dir/runs.csv` (creating `dir`), whole; returns the file's path.
pub fn write_runs_csv(dir: &Path, table: &Table) -> Result<PathBuf, OutputError> {
    write_into(dir, RUNS_CSV, table.to_csv().as_bytes())
}

/// Writes `summary` as pretty JSON to `dir/summary.json` (creating `dir`), whole; returns the
/// file's path. Keys keep the order of the serialised struct's fields.
pub fn write_summary_json<T: Serialize + ?Sized>(dir: &Path, summary: &T) -> Result<PathBuf, OutputError> {
    let mut text = serde_json::to_string_pretty(summary)?;
    text.push('\n');
    // The digests of the files this process wrote beside it, and its own (`altruist verify`).
    fs::create_dir_all(dir).map_err(io_err(dir))?;
    let text = altruist_io::digest::seal_summary(dir, SUMMARY_JSON, &text).map_err(io_err(dir))?;
    write_into(dir, SUMMARY_JSON, text.as_bytes())
}

fn write_into(dir: &Path, name: &str, contents: &[u8]) -> Result<PathBuf, OutputError> {
    fs::create_dir_all(dir).map_err(io_err(dir))?;
    let path = dir.join(name);
    write_atomic(&path, contents)?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A fresh folder under the system temp dir, removed on drop.
    struct TempDir(PathBuf);

    impl TempDir {
        fn new(name: &str) -> Self {
            let p = std::env::temp_dir().join(format!("altruist-experiments-{name}-{}", std::process::id()));
            let _ = fs::remove_dir_all(&p);
            fs::create_dir_all(&p).unwrap();
            Self(p)
        }
    }

    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = fs::remove_dir_all(&self.0);
        }
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> =
            fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    }

    /// A minimal RFC 4180 reader, for the round-trip tests.
    fn parse_csv(text: &str) -> Vec<Vec<String>> {
        let mut rows = Vec::new();
        let mut row = Vec::new();
        let mut field = String::new();
        let mut quoted = false;
        let mut chars = text.chars().peekable();
        while let Some(c) = chars.next() {
            match (quoted, c) {
                (true, '"') if chars.peek() == Some(&'"') => {
                    chars.next();
                    field.push('"');
                }
                (true, '"') => quoted = false,
                (true, c) => field.push(c),
                (false, '"') => quoted = true,
                (false, ',') => row.push(std::mem::take(&mut field)),
                (false, '\n') => {
                    row.push(std::mem::take(&mut field));
                    rows.push(std::mem::take(&mut row));
                }
                (false, c) => field.push(c),
            }
        }
        rows
    }

    fn sample_table() -> Table {
        let mut t = Table::new(["run", "seed", "time", "label", "ok"]).unwrap();
        t.push_row(vec![0u64.into(), 42u64.into(), 0.1.into(), "a,b".into(), true.into()]).unwrap();
        t.push_row(vec![1u64.into(), u64::MAX.into(), 1e-7.into(), "say \"hi\"".into(), Value::Missing]).unwrap();
        t.push_row(vec![2u64.into(), 7u64.into(), f64::NAN.into(), "two\nlines".into(), false.into()]).unwrap();
        t
    }

    #[test]
    fn csv_exact_content_and_no_temp_left() {
        let dir = TempDir::new("csv");
        let out = dir.0.join("nested");
        let path = write_runs_csv(&out, &sample_table()).unwrap();
        assert_eq!(path, out.join(RUNS_CSV));
        let text = fs::read_to_string(&path).unwrap();
        assert_eq!(
            text,
            "run,seed,time,label,ok\n\
             0,42,0.1,\"a,b\",true\n\
             1,18446744073709551615,1e-7,\"say \"\"hi\"\"\",\n\
             2,7,NaN,\"two\nlines\",false\n"
        );
        assert_eq!(entries(&out), [RUNS_CSV]);
        let back = parse_csv(&text);
        assert_eq!(back[1][3], "a,b");
        assert_eq!(back[2][3], "say \"hi\"");
        assert_eq!(back[3][3], "two\nlines");
        assert_eq!(back.len(), 4);
    }

    #[test]
    fn rewriting_replaces_whole_file() {
        let dir = TempDir::new("rewrite");
        let mut small = Table::new(["x"]).unwrap();
        small.push_row(vec![1i64.into()]).unwrap();
        write_runs_csv(&dir.0, &sample_table()).unwrap();
        write_runs_csv(&dir.0, &small).unwrap();
        assert_eq!(fs::read_to_string(dir.0.join(RUNS_CSV)).unwrap(), "x\n1\n");
        assert_eq!(entries(&dir.0), [RUNS_CSV]);
    }

    #[test]
    fn failed_write_leaves_nothing() {
        let dir = TempDir::new("fail");
        // The destination is a folder: the rename fails, the temporary file is removed.
        let target = dir.0.join("occupied");
        fs::create_dir(&target).unwrap();
        fs::write(target.join("keep"), "x").unwrap();
        let err = write_atomic(&target, b"data").unwrap_err();
        assert!(matches!(err, OutputError::Io { .. }), "{err}");
        assert_eq!(entries(&dir.0), ["occupied"]);
        assert!(matches!(write_atomic(Path::new("/"), b"x"), Err(OutputError::NoFileName(_))));
    }

    #[derive(Serialize)]
    struct Summary {
        experiment: &'static str,
        runs: u64,
        mean: f64,
        zeta: Option<f64>,
        alpha: Vec<f64>,
    }

    #[test]
    fn summary_json_pretty_in_field_order() {
        let dir = TempDir::new("json");
        let s = Summary { experiment: "corridor", runs: 500, mean: 0.1 + 0.2, zeta: None, alpha: vec![0.7] };
        let path = write_summary_json(&dir.0, &s).unwrap();
        let text = fs::read_to_string(&path).unwrap();
        // The fields in their order, then the digests of the files beside it (none) and the seal.
        let (fields, sealed) = text.split_once("\n  \"files\"").expect("files listed after the fields");
        assert_eq!(
            fields,
            "{\n  \"experiment\": \"corridor\",\n  \"runs\": 500,\n  \"mean\": 0.30000000000000004,\n  \
             \"zeta\": null,\n  \"alpha\": [\n    0.7\n  ],"
        );
        assert!(sealed.starts_with(": {},\n  \"self_sha256\": \""), "{sealed}");
        assert!(text.ends_with("\"\n}\n"), "{text}");
        altruist_io::digest::check_seal(&text).expect("the seal matches the text");
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["mean"].as_f64(), Some(0.1 + 0.2));
        assert_eq!(entries(&dir.0), [SUMMARY_JSON]);
    }

    #[test]
    fn table_checks_shape() {
        assert!(matches!(
            Table::new(["a", "b", "a"]),
            Err(OutputError::DuplicateColumn(c)) if c == "a"
        ));
        let mut t = Table::new(["a", "b"]).unwrap();
        assert!(matches!(t.push_row(vec![1i64.into()]), Err(OutputError::RowWidth { row: 0, expected: 2, got: 1 })));
        assert!(t.rows().is_empty());
        assert_eq!(t.columns(), ["a", "b"]);
        assert_eq!(t.to_csv(), "a,b\n");
    }

    #[test]
    fn text_rendering_is_aligned() {
        let mut t = Table::new(["type", "mean", "improvement %"]).unwrap();
        t.push_row(vec!["1 random".into(), 226.0.into(), Value::Missing]).unwrap();
        t.push_row(vec!["4 all signals".into(), 186.46.into(), 17.5.into()]).unwrap();
        assert_eq!(
            t.render_text(1),
            "type            mean  improvement %\n\
             -------------  -----  -------------\n\
             1 random       226.0\n\
             4 all signals  186.5           17.5\n"
        );
    }

    #[test]
    fn option_and_integer_conversions() {
        assert_eq!(Value::from(None::<f64>), Value::Missing);
        assert_eq!(Value::from(Some(3u32)), Value::UInt(3));
        assert_eq!(Value::from(-3i32), Value::Int(-3));
        assert_eq!(Value::from(5usize), Value::UInt(5));
        assert_eq!(Value::from(String::from("s")), Value::Text("s".into()));
        assert_eq!(Value::Float(f64::INFINITY).raw(), "inf");
        assert_eq!(Value::Float(-0.0).raw(), "-0.0");
    }

    proptest! {
        #[test]
        fn floats_round_trip(v in any::<f64>()) {
            let raw = Value::Float(v).raw();
            let back: f64 = raw.parse().unwrap();
            prop_assert!(back.to_bits() == v.to_bits() || (v.is_nan() && back.is_nan()));
        }

        #[test]
        fn csv_round_trips(
            cells in prop::collection::vec(prop::collection::vec("[a-z,\"\n\r ]{0,6}", 3), 0..8)
        ) {
            let mut t = Table::new(["c0", "c,1", "c\"2"]).unwrap();
            for row in &cells {
                t.push_row(row.iter().map(|s| Value::from(s.as_str())).collect()).unwrap();
            }
            let back = parse_csv(&t.to_csv());
            prop_assert_eq!(&back[0], &vec!["c0".to_owned(), "c,1".into(), "c\"2".into()]);
            prop_assert_eq!(&back[1..], &cells[..]);
        }
    }
}
