//! Target planning: the `highway100` scenario (1594.433 m of M1K, 100 km/h, 2 % noise) and a
//! 20 km synthetic alignment, both sampled every 0.01 s. The road is built once, outside the
//! timed part; the timing covers the speed profile and the sampling into a `Trajectory`.
//!
//! `cargo bench -p sttrack_io --bench planning`

use divan::Bencher;
use sttrack::planning::{self, PlanSettings, Sampling, SpeedNoise};
use sttrack::road::{Alignment, ElementSpec};
use sttrack_io::scenario::ScenarioSource;

fn main() {
    divan::main();
}

#[divan::bench]
fn highway100_dt_10ms(b: Bencher) {
    let sc = ScenarioSource::open("highway100").unwrap().parse().unwrap();
    let road = sc.load_road(None).unwrap();
    let settings = sc.profile.plan_settings();
    let sampling = sc.sampling().unwrap();
    b.bench(|| planning::plan(&road, &settings, sampling).unwrap());
}

/// 20 km of 1 km straights and left/right curves (R 800 m with 150 m spirals).
fn road_20km() -> Alignment {
    let mut specs = Vec::new();
    let mut sign = 1.0;
    let mut len = 0.0;
    while len < 20_000.0 - 1e-9 {
        let k = sign / 800.0;
        specs.push(ElementSpec::Line { length: 500.0 });
        specs.push(ElementSpec::Clothoid {
            length: 150.0,
            curvature_start: 0.0,
            curvature_end: k,
        });
        specs.push(ElementSpec::Arc {
            length: 200.0,
            curvature: k,
        });
        specs.push(ElementSpec::Clothoid {
            length: 150.0,
            curvature_start: k,
            curvature_end: 0.0,
        });
        len += 1000.0;
        sign = -sign;
    }
    Alignment::from_elements(0.0, 0.0, 0.0, 0.0, &specs).unwrap()
}

#[divan::bench]
fn road_20km_dt_10ms(b: Bencher) {
    let road = road_20km();
    let settings = PlanSettings {
        noise: Some(SpeedNoise::default()),
        max_lateral_accel: Some(0.8), // binds in every curve: 25.3 m/s at R 800 m
        ..PlanSettings::default()
    };
    b.bench(|| planning::plan(&road, &settings, Sampling::Time { dt: 0.01 }).unwrap());
}

#[divan::bench]
fn highway100_profile_only(b: Bencher) {
    let sc = ScenarioSource::open("highway100").unwrap().parse().unwrap();
    let road = sc.load_road(None).unwrap();
    let settings = sc.profile.plan_settings();
    b.bench(|| planning::SpeedProfile::plan(&road, &settings).unwrap());
}

#[divan::bench]
fn highway100_pose_at_10k(b: Bencher) {
    use sttrack::road::ReferencePath;
    let sc = ScenarioSource::open("highway100").unwrap().parse().unwrap();
    let road = sc.load_road(None).unwrap();
    b.bench(|| {
        let mut acc = 0.0;
        for k in 0..10_000 {
            acc += road.pose_at(5000.0 + k as f64 * 0.159).x;
        }
        acc
    });
}
