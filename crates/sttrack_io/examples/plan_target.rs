//! Plan a time-indexed target on a real road: the built-in `highway100` scenario (1594.433 m of
//! the M1K expressway at 100 km/h with a seeded 2 % speed error), as `sttrack plan` does.
//!
//! `cargo run -p sttrack_io --example plan_target`

use sttrack::road::ReferencePath;
use sttrack::trajectory::Trajectory;
use sttrack_io::scenario::{ScenarioError, ScenarioSource};

/// Opens the built-in scenario, overrides its noise seed and plans the target.
fn plan() -> Result<(sttrack::road::Alignment, Trajectory), ScenarioError> {
    let mut src = ScenarioSource::open("highway100")?;
    src.set("profile.noise.seed", "8")?;
    let sc = src.parse()?;
    sc.plan_target(src.base_dir())
}

fn main() -> Result<(), ScenarioError> {
    let (road, target) = plan()?;
    let last = target
        .samples()
        .last()
        .and_then(|s| s.s)
        .unwrap_or(f64::NAN);
    let v_max = target.samples().iter().map(|s| s.v).fold(0.0, f64::max);
    println!(
        "road K{:.3}..K{:.3} ({:.3} m); target: {} samples over {:.2} s, top speed {:.2} m/s, ends at station {:.3}",
        road.start_station(),
        road.end_station(),
        road.length(),
        target.len(),
        target.duration(),
        v_max,
        last
    );
    Ok(())
}

#[test]
fn the_target_covers_the_road_within_the_speed_noise() {
    let (road, target) = plan().unwrap();
    assert!((road.length() - 1594.433).abs() < 1e-6);
    let last = target.samples().last().and_then(|s| s.s).unwrap();
    // it drives the whole stretch and stops at its end
    assert!((last - road.end_station()).abs() < 1e-6, "{last}");
    // 100 km/h with at most 2 % noise
    let v_max = target.samples().iter().map(|s| s.v).fold(0.0, f64::max);
    assert!(
        v_max <= 100.0 / 3.6 * 1.02 + 1e-9 && v_max > 100.0 / 3.6 * 0.98,
        "{v_max}"
    );
}
