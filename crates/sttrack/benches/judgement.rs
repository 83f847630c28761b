//! Benchmarks of the lead–lag judgement and trajectory interpolation.
//!
//! `cargo bench -p sttrack --bench judgement`

use divan::{Bencher, black_box};
use sttrack::Timestamp;
use sttrack::judgement::{JudgementSettings, evaluate};
use sttrack::trajectory::{OutOfSpan, Sample, Trajectory};

fn main() {
    divan::main();
}

/// A 100 Hz target on a gently curving road and an actual that wanders around it.
fn pair(n: usize) -> (Trajectory, Trajectory) {
    let dt = 0.01;
    let mut tg = Vec::with_capacity(n);
    let mut ac = Vec::with_capacity(n);
    let (mut x, mut y, mut h) = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..n {
        let t = sttrack::time::step_time(k, dt);
        let v = 27.0 + (t * 0.05).sin();
        tg.push(Sample::new(t, x, y, v, h));
        let e = 0.3 * (t * 0.7).sin();
        let l = 0.05 * (t * 1.3).cos();
        ac.push(Sample::new(
            t,
            x + e * h.cos() - l * h.sin(),
            y + e * h.sin() + l * h.cos(),
            v + 0.1,
            h + 0.001,
        ));
        x += v * dt * h.cos();
        y += v * dt * h.sin();
        h += 0.0005 * (t * 0.01).sin();
    }
    (
        Trajectory::new(Timestamp(0), tg).unwrap(),
        Trajectory::new(Timestamp(0), ac).unwrap(),
    )
}

/// The judgement (same-time and same-place views) over 10⁶ samples; divide by 10⁶ for per-sample.
#[divan::bench(sample_count = 10)]
fn judgement_1e6_samples(b: Bencher) {
    let (tg, ac) = pair(1_000_000);
    let st = JudgementSettings::default();
    b.bench(|| {
        evaluate(black_box(&tg), black_box(&ac), &st)
            .deviations
            .len()
    });
}

/// One Hermite interpolation at a random time (binary search).
#[divan::bench]
fn interpolation_random_access(b: Bencher) {
    let (tg, _) = pair(100_000);
    let mut k = 0u64;
    b.bench_local(|| {
        k = k
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let t = (k >> 11) as f64 / (1u64 << 53) as f64 * tg.end();
        tg.state_at(black_box(t)).map(|s| s.x).unwrap_or(0.0)
    });
}

/// One Hermite interpolation at increasing times through a cursor (the closed-loop access pattern).
#[divan::bench]
fn interpolation_sequential_cursor(b: Bencher) {
    let (tg, _) = pair(100_000);
    let mut c = tg.cursor();
    let mut t = 0.0;
    b.bench_local(|| {
        t += 0.0037;
        if t > tg.end() {
            t = 0.0;
        }
        c.state_at(black_box(t), OutOfSpan::Error)
            .map(|s| s.x)
            .unwrap_or(0.0)
    });
}

/// The paper's same-time judgement alone (interpolate the target, Δp and Δn) over 10⁶ samples.
#[divan::bench(sample_count = 10)]
fn lead_lag_core_1e6_samples(b: Bencher) {
    let (tg, ac) = pair(1_000_000);
    b.bench(|| {
        let mut c = tg.cursor();
        let mut acc = 0.0;
        for a in ac.samples() {
            if let Ok(st) = c.state_at(a.t, OutOfSpan::Error) {
                let (dp, dn) = sttrack::judgement::lead_lag(&st, a.x, a.y, 1e-3);
                acc += dp + dn;
            }
        }
        black_box(acc)
    });
}
