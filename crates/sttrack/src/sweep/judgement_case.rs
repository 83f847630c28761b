//! A closed-loop-free sweep case: the lead–lag judgement of a perturbed copy of a planned target.
//!
//! The target drives a circular arc (or a straight line, radius 0) at constant speed, sampled
//! at 100 Hz. The "actual" trajectory is the target displaced by a constant lead and lateral
//! offset, delayed by `delay_s` (it passes each point that much later, i.e. a lag of about
//! `v·delay_s`), with independent Gaussian position noise of standard deviation `noise_m`
//! (a GNSS-like error; ChaCha8 seeded from the case seed). The case is judged with
//! [`crate::judgement::evaluate`] and summarised. It answers "what does the judgement report for
//! a known error", and it exercises the sweep machinery without a vehicle model.
//!
//! Keys (all optional, SI units): `speed_mps` (default 10), `radius_m` (default 200, 0 for a
//! straight road), `duration_s` (default 20), `lead_m` (0), `lateral_m` (0), `delay_s` (0),
//! `noise_m` (0), `threshold_m` (judgement threshold, default 0.5), `seed` (any integer).
//!
//! ```
//! use sttrack::sweep::{Grid, judgement_case};
//! let grid = Grid::parse("lead_m=0.8; radius_m=0", judgement_case::check).unwrap();
//! let s = judgement_case::run(&grid.cases()[0]).unwrap();
//! let ll = s.lead_lag.unwrap();
//! assert!((ll.mean - 0.8).abs() < 1e-9 && s.lead.share > 0.99);
//! ```

use super::{Case, Value};
use crate::judgement::{JudgementSettings, evaluate};
use crate::metrics::Summary;
use crate::time::Timestamp;
use crate::trajectory::{Sample, Trajectory};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

/// The keys this case understands.
pub const KEYS: [&str; 9] = [
    "speed_mps",
    "radius_m",
    "duration_s",
    "lead_m",
    "lateral_m",
    "delay_s",
    "noise_m",
    "threshold_m",
    "seed",
];

/// Key checker for [`super::Grid::parse`]: known key with a numeric value in range.
pub fn check(key: &str, value: &Value) -> Result<(), String> {
    if !KEYS.contains(&key) {
        return Err(format!("unknown key `{key}` (known: {})", KEYS.join(", ")));
    }
    let x = value
        .as_f64()
        .ok_or_else(|| format!("`{key}` must be a number, got `{value}`"))?;
    let ok = match key {
        "speed_mps" | "duration_s" | "threshold_m" => x > 0.0,
        "radius_m" | "noise_m" | "delay_s" => x >= 0.0,
        _ => true,
    };
    if ok {
        Ok(())
    } else {
        Err(format!("`{key}` out of range: {value}"))
    }
}

fn get(case: &Case, key: &str, default: f64) -> f64 {
    case.get(key).and_then(Value::as_f64).unwrap_or(default)
}

/// Pose at arc length `s` on the arc of radius `r` (0: straight) starting east from the origin.
fn pose(s: f64, r: f64) -> (f64, f64, f64) {
    if r == 0.0 {
        (s, 0.0, 0.0)
    } else {
        let th = s / r;
        (r * th.sin(), r * (1.0 - th.cos()), th)
    }
}

/// Runs the case: builds target and perturbed actual trajectories and judges them.
pub fn run(case: &Case) -> Result<Summary, String> {
    let v = get(case, "speed_mps", 10.0);
    let r = get(case, "radius_m", 200.0);
    let dur = get(case, "duration_s", 20.0);
    let (lead, lat, delay, noise) = (
        get(case, "lead_m", 0.0),
        get(case, "lateral_m", 0.0),
        get(case, "delay_s", 0.0),
        get(case, "noise_m", 0.0),
    );
    let settings = JudgementSettings {
        threshold_m: get(case, "threshold_m", 0.5),
        ..JudgementSettings::default()
    };
    let normal = Normal::new(0.0, noise).map_err(|e| e.to_string())?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(case.seed());
    let dt = 0.01;
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let n = (dur / dt).round() as usize + 1;
    let mut target = Vec::with_capacity(n);
    let mut actual = Vec::with_capacity(n);
    for k in 0..n {
        let t = crate::time::step_time(k, dt);
        let (x, y, h) = pose(v * t, r);
        target.push(Sample::new(t, x, y, v, h));
        let (xa, ya, ha) = pose(v * (t - delay) + lead, r);
        let (nx, ny) = if noise > 0.0 {
            (normal.sample(&mut rng), normal.sample(&mut rng))
        } else {
            (0.0, 0.0)
        };
        actual.push(Sample::new(
            t,
            xa - lat * ha.sin() + nx,
            ya + lat * ha.cos() + ny,
            v,
            ha,
        ));
    }
    let epoch = Timestamp(0);
    let target = Trajectory::new(epoch, target).map_err(|e| e.to_string())?;
    let actual = Trajectory::new(epoch, actual).map_err(|e| e.to_string())?;
    Ok(Summary::from_deviations(
        &evaluate(&target, &actual, &settings).deviations,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::Grid;

    #[test]
    fn known_offsets_are_reported() {
        let g = Grid::parse("lateral_m=-0.3; delay_s=0.1; speed_mps=20", check).unwrap();
        let s = run(&g.cases()[0]).unwrap();
        let ll = s.lead_lag.unwrap();
        let lat = s.lateral.unwrap();
        // a 0.1 s delay at 20 m/s on a 200 m arc: lag of the chord ≈ 2 m
        assert!((ll.mean + 2.0).abs() < 0.01, "{}", ll.mean);
        assert!((lat.mean + 0.3).abs() < 0.02, "{}", lat.mean);
        assert!(s.lag.share > 0.99);
    }

    #[test]
    fn noise_is_seeded() {
        assert!(matches!(
            Grid::parse("noise_m=0.2; seed=1,1,2", check),
            Err(crate::sweep::GridError::DuplicateValue { .. })
        ));
        let g = Grid::parse("noise_m=0.2; seed=1,2", check).unwrap();
        let c = g.cases();
        let (a, b) = (run(&c[0]).unwrap(), run(&c[1]).unwrap());
        assert_eq!(a, run(&c[0]).unwrap());
        assert_ne!(a.lead_lag, b.lead_lag);
        // rms of N(0, 0.2) projected on one axis ≈ 0.2
        assert!((a.lead_lag.unwrap().rms - 0.2).abs() < 0.02);
        assert!(Grid::parse("bogus=1", check).is_err());
        assert!(Grid::parse("noise_m=-1", check).is_err());
        assert!(Grid::parse("speed_mps=fast", check).is_err());
    }
}
