//! Sweep results: one row per case in `results.csv` and `results.parquet`, resumption after a
//! kill, shard merging and per-parameter statistics.
//!
//! # Files of a sweep directory
//!
//! - `sweep.json` — the [`Manifest`]: scenario, its fingerprint, the grid text, the shard and
//!   the metric names. A re-run into the same directory must have the same manifest.
//! - `results.csv` — columns `case, case_id, case_seed, <one per grid key>, status, error,
//!   <metrics>` (`case` is the index in the full grid, `case_seed` the seed the case ran with).
//!   While the sweep runs, a row is appended and flushed as each case finishes (in finishing
//!   order), so a kill loses at most the cases in flight; at the end the file is rewritten in
//!   case order. Floats are written in Rust's shortest round-trip form, a missing value (a
//!   failed case, or a series without values) is an empty field.
//! - `results.parquet` — the same table (written at the end), typed: `case` int64, `case_id`
//!   string, `case_seed` uint64, each parameter int64, float64, boolean or string (the narrowest type that
//!   holds all of the axis' values), `status` string (`ok` or `error`), `error` nullable string,
//!   every metric nullable float64. Uncompressed, one row group; readable by pandas/pyarrow,
//!   Polars, DuckDB and Spark.
//!
//! Both final files depend only on the set of rows, so an interrupted and resumed sweep, a
//! sweep on any number of threads and the [`merge`] of its shards give byte-identical files.

use std::collections::BTreeMap;
use std::fs::{self, File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use arrow_array::{
    ArrayRef, BooleanArray, Float64Array, Int64Array, RecordBatch, StringArray, UInt64Array,
};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::file::properties::WriterProperties;
use serde::{Deserialize, Serialize};
use sttrack::metrics::quantile;
use sttrack::sweep::{Case, Grid, Outcome, Value};
use thiserror::Error;

/// The CSV file name inside a sweep directory.
pub const CSV_NAME: &str = "results.csv";
/// The Parquet file name inside a sweep directory.
pub const PARQUET_NAME: &str = "results.parquet";
/// The manifest file name inside a sweep directory.
pub const MANIFEST_NAME: &str = "sweep.json";

/// One result row: a case and its metrics (in [`Manifest::metrics`] order) or its error.
pub type Row = Outcome<Vec<f64>>;

/// A failure reading or writing sweep results.
#[derive(Debug, Error)]
pub enum ResultsError {
    /// An I/O failure on a path.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A malformed row of `results.csv`.
    #[error("{path}: line {line}: {message}")]
    Row {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: u64,
        /// What is wrong.
        message: String,
    },
    /// A malformed or mismatching manifest or directory.
    #[error("{path}: {message}")]
    Invalid {
        /// The file or directory.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A Parquet/Arrow failure.
    #[error("{path}: parquet: {message}")]
    Parquet {
        /// The file.
        path: PathBuf,
        /// The cause.
        message: String,
    },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> ResultsError + '_ {
    move |source| ResultsError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn invalid(path: &Path, message: impl Into<String>) -> ResultsError {
    ResultsError::Invalid {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// What a sweep directory holds; stored as `sweep.json`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// The scenario as given (built-in name or path).
    pub scenario: String,
    /// A fingerprint of the resolved scenario (so that an edited scenario file is not mixed
    /// with old results), e.g. FNV-1a 64 of its canonical TOML as hex.
    pub fingerprint: String,
    /// The grid text as given.
    pub grid: String,
    /// `i/n` of a sharded run; `None` for a whole or merged sweep.
    pub shard: Option<String>,
    /// Metric column names, in order.
    pub metrics: Vec<String>,
}

impl Manifest {
    /// The grid, parsed without key checks (the keys were checked when the sweep started).
    pub fn parse_grid(&self, path: &Path) -> Result<Grid, ResultsError> {
        Grid::parse(&self.grid, |_, _| Ok(()))
            .map_err(|e| invalid(path, format!("grid `{}`: {e}", self.grid)))
    }

    /// Reads `DIR/sweep.json`.
    pub fn read(dir: &Path) -> Result<Self, ResultsError> {
        let path = dir.join(MANIFEST_NAME);
        let text = fs::read_to_string(&path).map_err(io(&path))?;
        serde_json::from_str(&text).map_err(|e| invalid(&path, e.to_string()))
    }

    /// The `sweep.json` text (pretty JSON with a trailing newline).
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).unwrap_or_default();
        s.push('\n');
        s
    }
}

/// Parquet type of a parameter column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnType {
    /// All values integers.
    Int,
    /// All values numeric, some floats.
    Float,
    /// All values booleans.
    Bool,
    /// Anything else (canonical text).
    Str,
}

/// The narrowest column type holding every value.
pub fn column_type(values: &[Value]) -> ColumnType {
    if values.iter().all(|v| matches!(v, Value::Int(_))) {
        ColumnType::Int
    } else if values.iter().all(|v| v.as_f64().is_some()) {
        ColumnType::Float
    } else if values.iter().all(|v| matches!(v, Value::Bool(_))) {
        ColumnType::Bool
    } else {
        ColumnType::Str
    }
}

fn header(grid: &Grid, metrics: &[String]) -> Vec<String> {
    let mut h: Vec<String> = ["case", "case_id", "case_seed"].map(String::from).to_vec();
    h.extend(grid.axes.iter().map(|a| a.key.clone()));
    h.extend(["status", "error"].map(String::from));
    h.extend(metrics.iter().cloned());
    h
}

fn fmt_f64(x: f64) -> String {
    if x.is_finite() {
        format!("{x:?}")
    } else {
        String::new()
    }
}

fn csv_record(row: &Row) -> Vec<String> {
    let c = &row.case;
    let mut r = vec![c.index.to_string(), c.id(), c.seed().to_string()];
    r.extend(c.params.iter().map(|(_, v)| v.canonical()));
    match &row.result {
        Ok(m) => {
            r.extend(["ok".to_string(), String::new()]);
            r.extend(m.iter().map(|&x| fmt_f64(x)));
        }
        Err(e) => {
            r.extend(["error".to_string(), e.clone()]);
        }
    }
    r
}

fn csv_bytes(records: impl IntoIterator<Item = Vec<String>>, ncols: usize) -> Vec<u8> {
    let mut w = csv::WriterBuilder::new()
        .flexible(false)
        .from_writer(Vec::new());
    for mut r in records {
        r.resize(ncols, String::new());
        // writing to a Vec cannot fail
        let _ = w.write_record(&r);
    }
    w.into_inner().unwrap_or_default()
}

/// Parses `results.csv` content against the grid: rows keyed by case index. A last line
/// without its newline (a write cut by a kill) is ignored; its byte offset is returned so the
/// caller can truncate it away.
fn parse_csv(
    path: &Path,
    text: &[u8],
    grid: &Grid,
    metrics: &[String],
) -> Result<(BTreeMap<usize, Row>, usize), ResultsError> {
    let complete = text.iter().rposition(|&b| b == b'\n').map_or(0, |p| p + 1);
    let mut rd = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(false)
        .from_reader(&text[..complete]);
    let want = header(grid, metrics);
    let got: Vec<String> = rd
        .headers()
        .map_err(|e| invalid(path, e.to_string()))?
        .iter()
        .map(String::from)
        .collect();
    if complete > 0 && got != want {
        return Err(invalid(
            path,
            format!(
                "columns `{}` differ from this sweep's `{}`",
                got.join(","),
                want.join(",")
            ),
        ));
    }
    let np = grid.axes.len();
    let mut rows = BTreeMap::new();
    for rec in rd.records() {
        let rec = rec.map_err(|e| ResultsError::Row {
            path: path.to_path_buf(),
            line: e.position().map_or(0, csv::Position::line),
            message: e.to_string(),
        })?;
        let line = rec.position().map_or(0, csv::Position::line);
        let bad = |message: String| ResultsError::Row {
            path: path.to_path_buf(),
            line,
            message,
        };
        let field = |i: usize| rec.get(i).unwrap_or("");
        let index: usize = field(0)
            .parse()
            .map_err(|_| bad(format!("bad case index `{}`", field(0))))?;
        let case = grid
            .case(index)
            .ok_or_else(|| bad(format!("case {index} is not in the grid")))?;
        if case.id() != field(1) {
            return Err(bad(format!(
                "case {index} has id `{}`, the grid gives `{}`",
                field(1),
                case.id()
            )));
        }
        let result = match field(3 + np) {
            "ok" => {
                let m = (0..metrics.len())
                    .map(|k| {
                        let t = field(5 + np + k);
                        if t.is_empty() {
                            Ok(f64::NAN)
                        } else {
                            t.parse::<f64>()
                                .map_err(|_| bad(format!("bad number `{t}` in `{}`", metrics[k])))
                        }
                    })
                    .collect::<Result<Vec<f64>, _>>()?;
                Ok(m)
            }
            "error" => Err(field(4 + np).to_string()),
            s => return Err(bad(format!("status `{s}`: expected ok or error"))),
        };
        rows.insert(index, Outcome { case, result });
    }
    Ok((rows, complete))
}

/// Reads a finished (or interrupted) sweep directory: manifest, grid and rows in case order.
pub fn read_dir(dir: &Path) -> Result<(Manifest, Grid, Vec<Row>), ResultsError> {
    let manifest = Manifest::read(dir)?;
    let mpath = dir.join(MANIFEST_NAME);
    let grid = manifest.parse_grid(&mpath)?;
    let path = dir.join(CSV_NAME);
    let text = fs::read(&path).map_err(io(&path))?;
    let (rows, _) = parse_csv(&path, &text, &grid, &manifest.metrics)?;
    Ok((manifest, grid, rows.into_values().collect()))
}

/// An open sweep directory that rows are appended to as cases finish.
#[derive(Debug, Clone)]
pub struct ResultsWriter {
    dir: PathBuf,
    manifest: Manifest,
    grid: Grid,
    ncols: usize,
    file: Arc<Mutex<File>>,
}

impl ResultsWriter {
    /// Opens (creating) the sweep directory `dir` for `manifest`, and returns the rows already
    /// done there (an earlier, interrupted or finished run of the same sweep), in case order.
    /// A directory holding a different sweep is an error.
    pub fn open(dir: &Path, manifest: &Manifest) -> Result<(Self, Vec<Row>), ResultsError> {
        let mpath = dir.join(MANIFEST_NAME);
        let grid = manifest.parse_grid(&mpath)?;
        fs::create_dir_all(dir).map_err(io(dir))?;
        let path = dir.join(CSV_NAME);
        let cols = header(&grid, &manifest.metrics);
        if let Some(dup) = cols
            .iter()
            .enumerate()
            .find(|(i, c)| cols[..*i].contains(c))
        {
            return Err(invalid(
                dir,
                format!("grid key `{}` clashes with a results column", dup.1),
            ));
        }
        let ncols = cols.len();
        let mut done = Vec::new();
        if mpath.exists() {
            let old = Manifest::read(dir)?;
            if &old != manifest {
                return Err(invalid(
                    dir,
                    format!(
                        "holds another sweep (scenario `{}`, grid `{}`, shard {}); use another --out",
                        old.scenario,
                        old.grid,
                        old.shard.as_deref().unwrap_or("all")
                    ),
                ));
            }
        } else if path.exists() {
            return Err(invalid(
                dir,
                format!("has a {CSV_NAME} but no {MANIFEST_NAME}"),
            ));
        } else {
            fs::write(&mpath, manifest.to_json()).map_err(io(&mpath))?;
        }
        let file = if path.exists() {
            let mut f = OpenOptions::new()
                .read(true)
                .write(true)
                .open(&path)
                .map_err(io(&path))?;
            let mut text = Vec::new();
            f.read_to_end(&mut text).map_err(io(&path))?;
            let (rows, complete) = parse_csv(&path, &text, &grid, &manifest.metrics)?;
            if complete == 0 {
                f.set_len(0).map_err(io(&path))?;
                f.write_all(&csv_bytes([header(&grid, &manifest.metrics)], ncols))
                    .map_err(io(&path))?;
            } else if complete < text.len() {
                f.set_len(complete as u64).map_err(io(&path))?;
            }
            f.seek(SeekFrom::End(0)).map_err(io(&path))?;
            done = rows.into_values().collect();
            f
        } else {
            let mut f = File::create(&path).map_err(io(&path))?;
            f.write_all(&csv_bytes([header(&grid, &manifest.metrics)], ncols))
                .map_err(io(&path))?;
            f
        };
        Ok((
            Self {
                dir: dir.to_path_buf(),
                manifest: manifest.clone(),
                grid,
                ncols,
                file: Arc::new(Mutex::new(file)),
            },
            done,
        ))
    }

    /// The grid of the sweep.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Appends one finished case to `results.csv` and flushes it to the OS.
    pub fn append(&self, row: &Row) -> Result<(), ResultsError> {
        let path = self.dir.join(CSV_NAME);
        let bytes = csv_bytes([csv_record(row)], self.ncols);
        let mut f = self
            .file
            .lock()
            .map_err(|_| invalid(&path, "writer poisoned"))?;
        f.write_all(&bytes).map_err(io(&path))?;
        f.flush().map_err(io(&path))
    }

    /// Rewrites `results.csv` in case order and writes `results.parquet` from `rows` (every
    /// row of the sweep, done earlier or now).
    pub fn finish(self, rows: &[Row]) -> Result<(), ResultsError> {
        write_final(&self.dir, &self.manifest, &self.grid, rows)
    }
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ResultsError> {
    crate::output::write_file_atomic(path, bytes).map_err(|e| ResultsError::Io {
        path: e.path,
        source: e.source,
    })
}

/// Writes the final `sweep.json`, `results.csv` and `results.parquet` of `dir` from `rows`
/// (sorted by case index here; duplicates are an error).
pub fn write_final(
    dir: &Path,
    manifest: &Manifest,
    grid: &Grid,
    rows: &[Row],
) -> Result<(), ResultsError> {
    fs::create_dir_all(dir).map_err(io(dir))?;
    let mut sorted: Vec<&Row> = rows.iter().collect();
    sorted.sort_by_key(|r| r.case.index);
    if let Some(w) = sorted
        .windows(2)
        .find(|w| w[0].case.index == w[1].case.index)
    {
        return Err(invalid(
            dir,
            format!("case {} given twice", w[0].case.index),
        ));
    }
    let ncols = header(grid, &manifest.metrics).len();
    let csv = csv_bytes(
        std::iter::once(header(grid, &manifest.metrics))
            .chain(sorted.iter().map(|r| csv_record(r))),
        ncols,
    );
    let ppath = dir.join(PARQUET_NAME);
    let parquet = parquet_bytes(&ppath, grid, &manifest.metrics, &sorted)?;
    write_atomic(&dir.join(MANIFEST_NAME), manifest.to_json().as_bytes())?;
    write_atomic(&dir.join(CSV_NAME), &csv)?;
    write_atomic(&ppath, &parquet)
}

/// One typed column of the results table: the types of `results.parquet` (see the module
/// docs), `None` where a value is missing.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    /// 64-bit integers (`case`, integer parameters).
    Int(Vec<Option<i64>>),
    /// Unsigned 64-bit integers (`case_seed`).
    UInt(Vec<u64>),
    /// Floats (float parameters, metrics; a non-finite metric is missing).
    Float(Vec<Option<f64>>),
    /// Booleans (boolean parameters).
    Bool(Vec<Option<bool>>),
    /// Text (`case_id`, `status`, `error`, name parameters).
    Str(Vec<Option<String>>),
}

/// The results table of `rows` (in the order given): the columns of `results.csv`, named and
/// typed as in `results.parquet`.
pub fn table(grid: &Grid, metrics: &[String], rows: &[&Row]) -> Vec<(String, Column)> {
    let mut cols: Vec<(String, Column)> = vec![
        (
            "case".into(),
            Column::Int(
                rows.iter()
                    .map(|r| Some(i64::try_from(r.case.index).unwrap_or(i64::MAX)))
                    .collect(),
            ),
        ),
        (
            "case_id".into(),
            Column::Str(rows.iter().map(|r| Some(r.case.id())).collect()),
        ),
        (
            "case_seed".into(),
            Column::UInt(rows.iter().map(|r| r.case.seed()).collect()),
        ),
    ];
    for (k, axis) in grid.axes.iter().enumerate() {
        let vals = rows.iter().map(|r| r.case.params.get(k).map(|(_, v)| v));
        let col = match column_type(&axis.values) {
            ColumnType::Int => Column::Int(
                vals.map(|v| match v {
                    Some(Value::Int(i)) => Some(*i),
                    _ => None,
                })
                .collect(),
            ),
            ColumnType::Float => Column::Float(vals.map(|v| v.and_then(Value::as_f64)).collect()),
            ColumnType::Bool => Column::Bool(
                vals.map(|v| match v {
                    Some(Value::Bool(b)) => Some(*b),
                    _ => None,
                })
                .collect(),
            ),
            ColumnType::Str => Column::Str(vals.map(|v| v.map(Value::canonical)).collect()),
        };
        cols.push((axis.key.clone(), col));
    }
    cols.push((
        "status".into(),
        Column::Str(
            rows.iter()
                .map(|r| Some(if r.result.is_ok() { "ok" } else { "error" }.to_string()))
                .collect(),
        ),
    ));
    cols.push((
        "error".into(),
        Column::Str(
            rows.iter()
                .map(|r| r.result.as_ref().err().cloned())
                .collect(),
        ),
    ));
    for (k, name) in metrics.iter().enumerate() {
        cols.push((
            name.clone(),
            Column::Float(
                rows.iter()
                    .map(|r| {
                        r.result
                            .as_ref()
                            .ok()
                            .and_then(|m| m.get(k).copied())
                            .filter(|x| x.is_finite())
                    })
                    .collect(),
            ),
        ));
    }
    cols
}

fn parquet_bytes(
    path: &Path,
    grid: &Grid,
    metrics: &[String],
    rows: &[&Row],
) -> Result<Vec<u8>, ResultsError> {
    let perr = |e: &dyn std::fmt::Display| ResultsError::Parquet {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let mut fields = Vec::new();
    let mut arrays: Vec<ArrayRef> = Vec::new();
    for (name, col) in table(grid, metrics, rows) {
        // `error` and the metrics may be missing; parameters and ids never are
        let nullable = name == "error" || metrics.contains(&name);
        let (dt, array): (DataType, ArrayRef) = match col {
            Column::Int(v) => (DataType::Int64, Arc::new(Int64Array::from(v))),
            Column::UInt(v) => (DataType::UInt64, Arc::new(UInt64Array::from(v))),
            Column::Float(v) => (DataType::Float64, Arc::new(Float64Array::from(v))),
            Column::Bool(v) => (DataType::Boolean, Arc::new(BooleanArray::from(v))),
            Column::Str(v) => (DataType::Utf8, Arc::new(StringArray::from(v))),
        };
        fields.push(Field::new(name, dt, nullable));
        arrays.push(array);
    }
    let schema = Arc::new(Schema::new(fields));
    let batch = RecordBatch::try_new(schema.clone(), arrays).map_err(|e| perr(&e))?;
    let props = WriterProperties::builder()
        .set_created_by(format!("sttrack {}", env!("CARGO_PKG_VERSION")))
        .build();
    let mut w = ArrowWriter::try_new(Vec::new(), schema, Some(props)).map_err(|e| perr(&e))?;
    w.write(&batch).map_err(|e| perr(&e))?;
    w.into_inner().map_err(|e| perr(&e))
}

/// What [`merge`] found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MergeReport {
    /// Rows written.
    pub rows: usize,
    /// Cases of the grid present in no shard (0 when every shard was complete).
    pub missing: usize,
}

/// Joins shard directories of one sweep into `out`: the union of their rows, written as an
/// unsharded sweep (so a complete union is byte-identical with the unsharded run). The shards
/// must share scenario, fingerprint, grid and metrics; a case in two shards is an error.
pub fn merge(shards: &[PathBuf], out: &Path) -> Result<MergeReport, ResultsError> {
    let Some(first) = shards.first() else {
        return Err(invalid(out, "no shard directory given"));
    };
    let mut base = Manifest::read(first)?;
    base.shard = None;
    let mut all: BTreeMap<usize, Row> = BTreeMap::new();
    let mut grid = None;
    for dir in shards {
        let (mut m, g, rows) = read_dir(dir)?;
        m.shard = None;
        if m != base {
            return Err(invalid(
                dir,
                format!(
                    "is a different sweep from {} (scenario, grid or metrics)",
                    first.display()
                ),
            ));
        }
        for r in rows {
            let i = r.case.index;
            if all.insert(i, r).is_some() {
                return Err(invalid(dir, format!("case {i} is also in another shard")));
            }
        }
        grid = Some(g);
    }
    let grid = grid.unwrap_or_default();
    let rows: Vec<Row> = all.into_values().collect();
    write_final(out, &base, &grid, &rows)?;
    Ok(MergeReport {
        rows: rows.len(),
        missing: grid.len() - rows.len(),
    })
}

/// Statistics of one metric over the successful cases sharing one parameter value.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricStats {
    /// Metric name.
    pub metric: String,
    /// Cases with a finite value.
    pub count: usize,
    /// Mean.
    pub mean: f64,
    /// 95th percentile (type 7).
    pub p95: f64,
    /// Maximum.
    pub max: f64,
}

/// Statistics of every metric for one value of one parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct ValueStats {
    /// The parameter value.
    pub value: Value,
    /// Cases with this value.
    pub cases: usize,
    /// Of which failed.
    pub failed: usize,
    /// One entry per metric, in metric order.
    pub metrics: Vec<MetricStats>,
}

/// Per-parameter statistics: for every grid key, every value in grid order.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamStats {
    /// The grid key.
    pub key: String,
    /// One entry per value.
    pub values: Vec<ValueStats>,
}

/// Per-parameter statistics (mean, p95 and max of each metric over the successful cases with
/// each value of each parameter).
///
/// ```
/// use sttrack::sweep::{Grid, Outcome};
/// let grid = Grid::parse("a=1,2; b=1..3", |_, _| Ok(())).unwrap();
/// let rows: Vec<_> = grid.cases().into_iter().map(|c| {
///     let x = c.params.iter().map(|(_, v)| v.as_f64().unwrap()).product::<f64>();
///     Outcome { case: c, result: Ok(vec![x]) }
/// }).collect();
/// let s = sttrack_io::results::summarize(&grid, &["ab".to_string()], &rows);
/// assert_eq!(s[0].values[1].metrics[0].mean, 4.0); // a=2: 2, 4, 6
/// assert_eq!(s[1].values[2].metrics[0].max, 6.0);  // b=3: 3, 6
/// ```
pub fn summarize(grid: &Grid, metrics: &[String], rows: &[Row]) -> Vec<ParamStats> {
    grid.axes
        .iter()
        .enumerate()
        .map(|(k, axis)| ParamStats {
            key: axis.key.clone(),
            values: axis
                .values
                .iter()
                .map(|value| {
                    let sel: Vec<&Row> = rows
                        .iter()
                        .filter(|r| r.case.params.get(k).map(|(_, v)| v) == Some(value))
                        .collect();
                    let ok: Vec<&Vec<f64>> =
                        sel.iter().filter_map(|r| r.result.as_ref().ok()).collect();
                    ValueStats {
                        value: value.clone(),
                        cases: sel.len(),
                        failed: sel.len() - ok.len(),
                        metrics: metrics
                            .iter()
                            .enumerate()
                            .map(|(m, name)| {
                                let mut xs: Vec<f64> = ok
                                    .iter()
                                    .filter_map(|v| v.get(m).copied())
                                    .filter(|x| x.is_finite())
                                    .collect();
                                let n = xs.len();
                                #[allow(clippy::cast_precision_loss)]
                                let mean = xs.iter().sum::<f64>() / n as f64;
                                MetricStats {
                                    metric: name.clone(),
                                    count: n,
                                    mean: if n > 0 { mean } else { f64::NAN },
                                    max: xs.iter().copied().fold(f64::NAN, f64::max),
                                    p95: quantile(&mut xs, 0.95),
                                }
                            })
                            .collect(),
                    }
                })
                .collect(),
        })
        .collect()
}

/// The case list of `grid` restricted to `shard` minus the `done` rows (what a resumed run
/// still has to do).
pub fn remaining(cases: Vec<Case>, done: &[Row]) -> Vec<Case> {
    let have: std::collections::BTreeSet<usize> = done.iter().map(|r| r.case.index).collect();
    cases
        .into_iter()
        .filter(|c| !have.contains(&c.index))
        .collect()
}
