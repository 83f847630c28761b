//! A synthetic run shared by the tests and the benchmark: a straight, a 50 m-radius left turn
//! and a straight, driven at 8 m/s with a known lead/lag and lateral error.
#![allow(dead_code)]

use std::f64::consts::FRAC_PI_2;
use sttrack::judgement::JudgementSettings;
use sttrack::time::{Timestamp, step_time};
use sttrack::trajectory::{Sample, Trajectory};
use sttrack_plot::{RunData, RunMeta};

const R: f64 = 50.0;
const L1: f64 = 100.0;

/// Pose `(x, y, heading, curvature)` at station `s` of the test road.
pub fn road(s: f64) -> (f64, f64, f64, f64) {
    let arc = FRAC_PI_2 * R;
    if s <= L1 {
        (s, 0.0, 0.0, 0.0)
    } else if s <= L1 + arc {
        let a = (s - L1) / R;
        (L1 + R * a.sin(), R * (1.0 - a.cos()), a, 1.0 / R)
    } else {
        (L1 + R, R + (s - L1 - arc), FRAC_PI_2, 0.0)
    }
}

/// Target and actual of `n` samples every `dt` seconds; the actual is the target displaced by
/// `lead_m(t)` along and `lat_m(t)` across the path.
pub fn trajectories(
    n: usize,
    dt: f64,
    lead_m: impl Fn(f64) -> f64,
    lat_m: impl Fn(f64) -> f64,
) -> (Trajectory, Trajectory) {
    let v = 8.0;
    let mut tgt = Vec::with_capacity(n);
    let mut act = Vec::with_capacity(n);
    for k in 0..n {
        let t = step_time(k, dt);
        let s = v * t;
        let (x, y, h, c) = road(s);
        tgt.push(Sample {
            curvature: Some(c),
            s: Some(s),
            ..Sample::new(t, x, y, v, h)
        });
        let (xa, ya, ha, _) = road(s + lead_m(t));
        let lat = lat_m(t);
        act.push(Sample::new(
            t,
            xa - lat * ha.sin(),
            ya + lat * ha.cos(),
            v + 0.3 * (0.4 * t).sin(),
            ha,
        ));
    }
    (
        Trajectory::new(Timestamp::default(), tgt).unwrap(),
        Trajectory::new(Timestamp::default(), act).unwrap(),
    )
}

/// The standard synthetic run: `n` samples at 50 Hz, lead/lag 0.8 sin(0.3 t) m, lateral
/// 0.3 sin(0.5 t) m.
pub fn synthetic_run(n: usize, controller: &str) -> RunData {
    let (target, actual) = trajectories(
        n,
        0.02,
        |t| 0.8 * (0.3 * t).sin(),
        |t| 0.3 * (0.5 * t).sin(),
    );
    RunData::from_evaluation(
        RunMeta::named("synthetic-turn", controller, "sedan"),
        target,
        actual,
        &JudgementSettings::default(),
    )
}
