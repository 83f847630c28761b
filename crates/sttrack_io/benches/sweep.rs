//! Sweep throughput: 1,000 `highway100` closed-loop cases (real-vehicle profile, seeds 1..1000)
//! on 1 and 2 threads (target: under 10 s on 2 cores), 1,000 synthetic judgement cases, and
//! writing the results of 1,000 cases (CSV + Parquet).
//!
//! `cargo bench -p sttrack_io --bench sweep`

use std::sync::LazyLock;
use sttrack::closed_loop;
use sttrack::judgement::{JudgementSettings, evaluate};
use sttrack::metrics::Summary;
use sttrack::road::Alignment;
use sttrack::sweep::{Case, Grid, judgement_case, summary_metric_names, summary_metrics};
use sttrack::trajectory::Trajectory;
use sttrack_io::executor::run_cases;
use sttrack_io::results::{Manifest, Row, write_final};
use sttrack_io::scenario::ScenarioSource;

struct Highway {
    src: ScenarioSource,
    road: Alignment,
    target: Trajectory,
}

static HIGHWAY: LazyLock<Highway> = LazyLock::new(|| {
    let mut src = ScenarioSource::open("highway100").unwrap();
    src.set("localisation", "real-vehicle").unwrap();
    let sc = src.parse().unwrap();
    let (road, target) = sc.plan_target(None).unwrap();
    Highway { src, road, target }
});

const HIGHWAY_GRID: &str = "seed=1..1000";

/// One case as `sttrack sweep` runs it: overrides, setup, closed loop, judgement.
fn highway_case(c: &Case) -> Result<Summary, String> {
    let h = &*HIGHWAY;
    let mut src = h.src.clone();
    for (k, v) in &c.params {
        src.set(k, &v.canonical()).map_err(|e| e.to_string())?;
    }
    let setup = src
        .parse()
        .and_then(|s| s.run_setup())
        .map_err(|e| e.to_string())?;
    let run = closed_loop::run_setup(&h.target, &h.road, &setup).map_err(|e| e.to_string())?;
    let actual = run.trajectory(&h.target).map_err(|e| e.to_string())?;
    Ok(Summary::from_deviations(
        &evaluate(&h.target, &actual, &JudgementSettings::default()).deviations,
    ))
}

fn main() {
    divan::main();
}

#[divan::bench(args = [1, 2], sample_count = 1, sample_size = 1)]
fn highway100_1000_cases(threads: usize) -> usize {
    let cases = Grid::parse(HIGHWAY_GRID, |_, _| Ok(())).unwrap().cases();
    let _ = &*HIGHWAY;
    let out = run_cases(&cases, threads, highway_case, |_| {}).unwrap();
    assert!(out.iter().all(|o| o.result.is_ok()));
    out.len()
}

#[divan::bench(args = [1, 2], sample_count = 3, sample_size = 1)]
fn synthetic_1000_cases(threads: usize) -> usize {
    let cases = Grid::parse(
        "seed=1..250; noise_m=0,0.1; delay_s=0,0.1; duration_s=2",
        judgement_case::check,
    )
    .unwrap()
    .cases();
    run_cases(&cases, threads, judgement_case::run, |_| {})
        .unwrap()
        .len()
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn write_results_1000_cases(bencher: divan::Bencher) {
    let grid_text = "a=1..1000";
    let grid = Grid::parse(grid_text, |_, _| Ok(())).unwrap();
    let m = summary_metric_names();
    let rows: Vec<Row> = grid
        .cases()
        .into_iter()
        .map(|c| {
            #[allow(clippy::cast_precision_loss)]
            let x = c.index as f64;
            let v = (0..m.len()).map(|k| x.sqrt() * k as f64).collect();
            sttrack::sweep::Outcome {
                case: c,
                result: Ok(v),
            }
        })
        .collect();
    let manifest = Manifest {
        scenario: "bench".into(),
        fingerprint: "0".into(),
        grid: grid_text.into(),
        shard: None,
        metrics: m,
    };
    let dir = tempfile::tempdir().unwrap();
    bencher.bench_local(|| write_final(dir.path(), &manifest, &grid, &rows).unwrap());
    let _ = summary_metrics;
}
