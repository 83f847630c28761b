//! The in-memory path of the Python package's `sttrack.evaluate` on 10⁶ samples a side — the
//! two trajectories built from column slices, the judgement with its summary, the `errors`
//! columns — and each of its parts, with the package's allocator (mimalloc, which keeps and
//! reuses the memory of one call for the next instead of returning it to the kernel and
//! taking page faults on fresh pages again).
//!
//! `cargo bench -p sttrack_io --bench evaluate_arrays`

use divan::Bencher;
use sttrack_io::evaluation;

#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    divan::main();
}

/// Straight drive at 20 m/s, 10⁶ samples a side, the actual 0.4 m ahead and 0.25 m left: the
/// columns handed over by the Python package's `sttrack.evaluate`.
struct ArrayPair {
    t: Vec<f64>,
    x: Vec<f64>,
    xa: Vec<f64>,
    y: Vec<f64>,
    ya: Vec<f64>,
    v: Vec<f64>,
    h: Vec<f64>,
}

impl ArrayPair {
    fn new(n: usize) -> Self {
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
        let x: Vec<f64> = t.iter().map(|t| 20.0 * t).collect();
        let xa = x.iter().map(|x| x + 0.4).collect();
        Self {
            t,
            x,
            xa,
            y: vec![0.0; n],
            ya: vec![0.25; n],
            v: vec![20.0; n],
            h: vec![0.0; n],
        }
    }
    fn side(&self, actual: bool) -> sttrack_io::columns::TrajectoryArrays<'_> {
        sttrack_io::columns::TrajectoryArrays {
            t: &self.t,
            x: if actual { &self.xa } else { &self.x },
            y: if actual { &self.ya } else { &self.y },
            v: Some(&self.v),
            heading: Some(&self.h),
            acceleration: None,
            curvature: None,
            s: None,
        }
    }
    fn trajectories(&self) -> (sttrack::Trajectory, sttrack::Trajectory) {
        use sttrack_io::columns::trajectory_from_arrays;
        rayon::join(
            || trajectory_from_arrays(&self.side(false), "target").unwrap(),
            || trajectory_from_arrays(&self.side(true), "actual").unwrap(),
        )
    }
}

/// The in-memory path of the Python package's `sttrack.evaluate` on 10⁶ samples per side:
/// both trajectories built from column slices, the judgement with its summary, and the
/// `errors` columns.
#[divan::bench(sample_count = 10)]
fn evaluate_1e6_arrays_in_memory(b: Bencher) {
    let pair = ArrayPair::new(1_000_000);
    let settings = evaluation::judgement_settings(0.5).unwrap();
    b.bench(|| {
        let (t, a) = pair.trajectories();
        let (ev, report) = evaluation::judge(&t, &a, &settings, "target", "actual").unwrap();
        let cols = sttrack_io::columns::errors_columns(&ev.deviations);
        (report.summary.samples, cols.1.len())
    });
}

/// Its parts: the two trajectories from the columns.
#[divan::bench(sample_count = 10)]
fn evaluate_1e6_arrays_part_trajectories(b: Bencher) {
    let pair = ArrayPair::new(1_000_000);
    b.bench(|| pair.trajectories().1.len());
}

/// Its parts: the judgement record alone (`sttrack::judgement::evaluate`).
#[divan::bench(sample_count = 10)]
fn evaluate_1e6_arrays_part_judgement(b: Bencher) {
    let pair = ArrayPair::new(1_000_000);
    let (t, a) = pair.trajectories();
    let settings = evaluation::judgement_settings(0.5).unwrap();
    b.bench(|| {
        sttrack::judgement::evaluate(&t, &a, &settings)
            .deviations
            .len()
    });
}

/// Its parts: the summary of 10⁶ judged samples.
#[divan::bench(sample_count = 10)]
fn evaluate_1e6_arrays_part_summary(b: Bencher) {
    let pair = ArrayPair::new(1_000_000);
    let (t, a) = pair.trajectories();
    let settings = evaluation::judgement_settings(0.5).unwrap();
    let d = sttrack::judgement::evaluate(&t, &a, &settings).deviations;
    b.bench(|| sttrack::metrics::Summary::from_deviations(&d).samples);
}

/// Its parts: the `errors` columns of 10⁶ judged samples.
#[divan::bench(sample_count = 10)]
fn evaluate_1e6_arrays_part_errors_columns(b: Bencher) {
    let pair = ArrayPair::new(1_000_000);
    let (t, a) = pair.trajectories();
    let settings = evaluation::judgement_settings(0.5).unwrap();
    let d = sttrack::judgement::evaluate(&t, &a, &settings).deviations;
    b.bench(|| sttrack_io::columns::errors_columns(&d).1.len());
}
