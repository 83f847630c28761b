//! `evaluate` end to end on a 10⁶-row CSV pair: parse both files, judge, render errors.csv and
//! summary.json, write them through a staged output directory.
//!
//! `cargo bench -p sttrack_io --bench evaluate`

use divan::Bencher;
use std::fmt::Write as _;
use sttrack::judgement::JudgementSettings;
use sttrack_io::evaluation;
use sttrack_io::output::StagedDir;
use sttrack_io::trajectory_csv::CsvOptions;

fn main() {
    divan::main();
}

fn write_pair(dir: &std::path::Path, n: usize) {
    let mut tg = String::from("t,x,y,v,heading\n");
    let mut ac = String::from("t,x,y,v,heading\n");
    let (mut x, mut y, mut h) = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..n {
        let t = 1_700_000_000.0 + k as f64 * 0.01;
        let v = 27.0 + (k as f64 * 0.0005).sin();
        let _ = writeln!(tg, "{t:.3},{x:.4},{y:.4},{v:.4},{h:.6}");
        let _ = writeln!(
            ac,
            "{:.3},{:.4},{:.4},{:.4},{:.6}",
            t + 0.005,
            x + 0.2,
            y - 0.05,
            v + 0.1,
            h + 0.001
        );
        x += v * 0.01 * h.cos();
        y += v * 0.01 * h.sin();
        h += 0.000_005 * (k as f64 * 0.0001).sin();
    }
    std::fs::write(dir.join("target.csv"), tg).unwrap();
    std::fs::write(dir.join("actual.csv"), ac).unwrap();
}

#[divan::bench(sample_count = 5)]
fn evaluate_1e6_rows_end_to_end(b: Bencher) {
    let tmp = tempfile::tempdir().unwrap();
    write_pair(tmp.path(), 1_000_000);
    let (t, a) = (tmp.path().join("target.csv"), tmp.path().join("actual.csv"));
    let out = tmp.path().join("out");
    b.bench(|| {
        let r = evaluation::evaluate_files(
            &t,
            &a,
            &CsvOptions::default(),
            &JudgementSettings::default(),
        )
        .unwrap();
        let stage = StagedDir::new(&out).unwrap();
        stage
            .write(
                "errors.csv",
                evaluation::errors_to_csv(&r.evaluation.deviations),
            )
            .unwrap();
        stage
            .write("summary.json", evaluation::report_to_json(&r.report))
            .unwrap();
        stage.commit().unwrap();
    });
}
