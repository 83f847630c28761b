//! Sweep results: thread-count independence, kill-and-resume, shard union, Parquet read-back.

use std::path::Path;
use sttrack::sweep::{Grid, Shard, judgement_case, summary_metric_names, summary_metrics};
use sttrack_io::executor::run_cases;
use sttrack_io::results::{self, Manifest, ResultsWriter, Row};

const GRID: &str = "noise_m=0,0.1; delay_s=0:0.05:0.1; speed_mps=5,20; seed=1..3; duration_s=2";

fn manifest(shard: Option<&str>) -> Manifest {
    Manifest {
        scenario: "judgement-case".into(),
        fingerprint: "0".into(),
        grid: GRID.into(),
        shard: shard.map(String::from),
        metrics: summary_metric_names(),
    }
}

fn case_fn(c: &sttrack::sweep::Case) -> Result<Vec<f64>, String> {
    // one deterministic failure so error rows are covered
    if c.get("speed_mps").and_then(|v| v.as_f64()) == Some(20.0)
        && c.get("seed") == Some(&sttrack::sweep::Value::Int(2))
        && c.get("noise_m").and_then(|v| v.as_f64()) == Some(0.1)
    {
        return Err("injected failure, with a comma".into());
    }
    judgement_case::run(c).map(|s| summary_metrics(&s))
}

/// Runs the sweep into `dir`; `stop_after` simulates a kill after that many newly finished cases.
fn sweep(dir: &Path, shard: Shard, threads: usize, stop_after: Option<usize>) -> usize {
    let m = manifest((shard.count > 1).then(|| shard.to_string()).as_deref());
    let (w, done) = ResultsWriter::open(dir, &m).unwrap();
    let todo = results::remaining(shard.cases(w.grid()), &done);
    let todo = match stop_after {
        Some(k) => todo[..k.min(todo.len())].to_vec(),
        None => todo,
    };
    let ran = todo.len();
    let out: Vec<Row> = run_cases(&todo, threads, case_fn, |o| w.append(o).unwrap()).unwrap();
    if stop_after.is_none() {
        let mut all = done;
        all.extend(out);
        w.finish(&all).unwrap();
    }
    ran
}

fn files(dir: &Path) -> (Vec<u8>, Vec<u8>) {
    (
        std::fs::read(dir.join("results.csv")).unwrap(),
        std::fs::read(dir.join("results.parquet")).unwrap(),
    )
}

#[test]
fn one_and_two_threads_give_identical_files() {
    let t = tempfile::tempdir().unwrap();
    assert_eq!(sweep(&t.path().join("a"), Shard::ALL, 1, None), 36);
    sweep(&t.path().join("b"), Shard::ALL, 2, None);
    let (csv, pq) = files(&t.path().join("a"));
    assert_eq!((csv.clone(), pq.clone()), files(&t.path().join("b")));
    let text = String::from_utf8(csv).unwrap();
    assert_eq!(text.lines().count(), 37);
    assert!(text.starts_with("case,case_id,case_seed,noise_m,delay_s,speed_mps,seed,duration_s,status,error,eval_samples,"));
    assert_eq!(
        text.matches(",error,\"injected failure, with a comma\"")
            .count(),
        3
    );
    // row 0: no noise, no delay: exact zero errors over 201 samples
    let row0: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(&row0[3..10], ["0", "0.0", "5", "1", "2", "ok", ""]);
    assert_eq!(row0[10], "201.0");
}

#[test]
fn kill_and_resume_gives_identical_files() {
    let t = tempfile::tempdir().unwrap();
    let (full, part) = (t.path().join("full"), t.path().join("part"));
    sweep(&full, Shard::ALL, 2, None);
    assert_eq!(sweep(&part, Shard::ALL, 2, Some(20)), 20);
    // a write cut mid-row by the kill
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(part.join("results.csv"))
        .unwrap();
    std::io::Write::write_all(&mut f, b"21,deadbeef,12").unwrap();
    drop(f);
    assert_eq!(sweep(&part, Shard::ALL, 1, Some(5)), 5);
    assert_eq!(sweep(&part, Shard::ALL, 2, None), 36 - 25);
    assert_eq!(files(&full), files(&part));
    // finished: a re-run does nothing and changes nothing
    assert_eq!(sweep(&part, Shard::ALL, 2, None), 0);
    assert_eq!(files(&full), files(&part));
}

#[test]
fn shard_union_equals_unsharded_run() {
    let t = tempfile::tempdir().unwrap();
    let full = t.path().join("full");
    sweep(&full, Shard::ALL, 2, None);
    let dirs: Vec<_> = (0..3).map(|i| t.path().join(format!("s{i}"))).collect();
    for (i, d) in dirs.iter().enumerate() {
        assert_eq!(sweep(d, Shard { index: i, count: 3 }, 1, None), 12);
    }
    let merged = t.path().join("merged");
    let rep = results::merge(&dirs, &merged).unwrap();
    assert_eq!((rep.rows, rep.missing), (36, 0));
    assert_eq!(files(&full), files(&merged));
    assert_eq!(
        std::fs::read(full.join("sweep.json")).unwrap(),
        std::fs::read(merged.join("sweep.json")).unwrap()
    );
    // a shard given twice is an error
    let e = results::merge(&[dirs[0].clone(), dirs[0].clone()], &t.path().join("x")).unwrap_err();
    assert!(e.to_string().contains("also in another shard"), "{e}");
    // a partial union reports what is missing
    let rep = results::merge(&dirs[..2], &t.path().join("y")).unwrap();
    assert_eq!(rep.missing, 12);
}

#[test]
fn another_sweep_in_the_same_directory_is_refused() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("a");
    sweep(&d, Shard::ALL, 1, Some(2));
    let mut m = manifest(None);
    m.grid = "noise_m=0,0.2".into();
    let e = ResultsWriter::open(&d, &m).unwrap_err();
    assert!(e.to_string().contains("holds another sweep"), "{e}");
}

#[test]
fn parquet_reads_back_typed() {
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("a");
    sweep(&d, Shard::ALL, 2, None);
    let f = std::fs::File::open(d.join("results.parquet")).unwrap();
    let rd = ParquetRecordBatchReaderBuilder::try_new(f)
        .unwrap()
        .build()
        .unwrap();
    let batches: Vec<_> = rd.map(Result::unwrap).collect();
    let rows: usize = batches.iter().map(|b| b.num_rows()).sum();
    assert_eq!(rows, 36);
    let schema = batches[0].schema();
    use arrow_schema::DataType as D;
    let ty = |n: &str| schema.field_with_name(n).unwrap().data_type().clone();
    assert_eq!(ty("noise_m"), D::Float64);
    assert_eq!(ty("speed_mps"), D::Int64);
    assert_eq!(ty("case_seed"), D::UInt64);
    assert_eq!(ty("seed"), D::Int64);
    assert_eq!(ty("lead_lag_max_abs"), D::Float64);
    let (_, grid, rows) = results::read_dir(&d).unwrap();
    let s = results::summarize(&grid, &summary_metric_names(), &rows);
    let delay = &s[1];
    assert_eq!(delay.key, "delay_s");
    let lag_max = |k: usize| {
        delay.values[k]
            .metrics
            .iter()
            .find(|m| m.metric == "lead_lag_max_abs")
            .unwrap()
            .max
    };
    // lag ≈ v·delay: 20 m/s × 0.1 s = 2 m (plus noise up to a few σ)
    assert!(lag_max(2) > 1.9 && lag_max(2) < 2.6, "{}", lag_max(2));
    assert!(lag_max(1) < lag_max(2));
    assert_eq!(delay.values[0].failed, 1);
    // the grid read back from the results directory is the grid the sweep was given
    assert_eq!(grid, Grid::parse(GRID, |_, _| Ok(())).unwrap());
    assert_eq!(grid.len(), 36);
}

/// The Python the cross-checks run: `STTRACK_PYTHON`, else the workspace's `.venv` (made by
/// `scripts/test`), else `python3` on PATH.
fn python() -> std::path::PathBuf {
    if let Some(p) = std::env::var_os("STTRACK_PYTHON") {
        return p.into();
    }
    let venv = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../.venv/bin/python");
    if venv.is_file() {
        return venv;
    }
    "python3".into()
}

/// pandas/pyarrow read the Parquet file and agree with the CSV. Fails, naming the install
/// step, where the Python in use lacks them.
#[test]
fn pandas_reads_parquet() {
    let py = python();
    let probe = std::process::Command::new(&py)
        .args(["-c", "import pyarrow, pandas"])
        .output();
    match probe {
        Ok(o) if o.status.success() => {}
        other => panic!(
            "{} cannot import pyarrow and pandas ({}): run `scripts/test`, which installs \
             scripts/requirements-test.txt into .venv, or `pip install -r \
             scripts/requirements-test.txt` and set STTRACK_PYTHON to that python",
            py.display(),
            match other {
                Ok(o) => String::from_utf8_lossy(&o.stderr)
                    .lines()
                    .last()
                    .unwrap_or("no output")
                    .to_string(),
                Err(e) => e.to_string(),
            }
        ),
    }
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("a");
    sweep(&d, Shard::ALL, 2, None);
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/read_results.py");
    let out = std::process::Command::new(&py)
        .arg(script)
        .arg(&d)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(stdout.trim(), "ok 36 rows");
}
