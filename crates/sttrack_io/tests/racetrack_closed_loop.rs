//! The closed loop on a real race-track centre line (TUMFTM racetrack-database, Norisring,
//! LGPL-3.0, see tests/fixtures/tumftm_racetrack): a target at up to 4 m/s² lateral planned
//! within each car's limits, driven by `paper` on every preset.

use std::path::Path;
use sttrack::closed_loop::{RunStatus, SimSettings, run};
use sttrack::control::ControllerConfig;
use sttrack::control::lqr::LqrSettings;
use sttrack::judgement::{JudgementSettings, evaluate};
use sttrack::metrics::Summary;
use sttrack::planning::vehicle_limits::{cap_to_vehicle, check_target};
use sttrack::planning::{PlanSettings, Sampling, plan};
use sttrack::vehicle::{PRESET_NAMES, VehicleParams};
use sttrack_io::road::{CsvPathOptions, RoadOptions, load_road_with};

/// Measured with this code (max |Δp|, max |Δn| in m); the bounds asserted are +10 % over
/// these, and within the done-when (|Δp| ≤ 1.0 m, |Δn| ≤ 0.3 m).
const MEASURED: [(&str, f64, f64); 4] = [
    ("default", 0.169, 0.085),
    ("bmw320i", 0.163, 0.133),
    ("lincoln-mkz", 0.144, 0.135),
    ("ideal", 0.581, 0.052),
];

/// The track's centre line (a file of `tests/fixtures/tumftm_racetrack`).
fn track(name: &str) -> sttrack::road::Alignment {
    let file = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/tumftm_racetrack")
        .join(name);
    load_road_with(&file, &RoadOptions::default(), &CsvPathOptions::default())
        .unwrap()
        .alignment
}

/// `paper` (with `lqr` settings) on `road` with preset `name`: 35 m/s desired, 3 m/s² up,
/// 4 m/s² down, 2 m/s³, 4 m/s² lateral, capped to the car; (max |Δp|, max |Δn|), m.
fn drive(road: &sttrack::road::Alignment, name: &str, lqr: Option<LqrSettings>) -> (f64, f64) {
    let asked = PlanSettings {
        desired_speed: 35.0,
        max_accel: 3.0,
        max_decel: 4.0,
        max_jerk: Some(2.0),
        max_lateral_accel: Some(4.0),
        ..PlanSettings::default()
    };
    let p = VehicleParams::preset(name).unwrap();
    let (settings, _) = cap_to_vehicle(&asked, &p);
    let tg = plan(road, &settings, Sampling::Time { dt: 0.01 }).unwrap();
    assert!(
        check_target(&tg, &p).is_empty(),
        "{name}: {:?}",
        check_target(&tg, &p)
    );
    let mut config = ControllerConfig::named("paper").unwrap();
    if let Some(l) = lqr {
        config.lqr = l;
    }
    let r = run(&tg, road, &p, &config, &SimSettings::default()).unwrap();
    assert_eq!(r.status, RunStatus::Completed, "{name}");
    let ev = evaluate(
        &tg,
        &r.trajectory(&tg).unwrap(),
        &JudgementSettings::default(),
    );
    let s = Summary::from_deviations(&ev.deviations);
    let (dp, dn) = (s.lead_lag.unwrap().max_abs, s.lateral.unwrap().max_abs);
    eprintln!(
        "{name}: {} max|dp| {dp:.3} max|dn| {dn:.3} accel cap {:.3}",
        r.status, settings.max_accel
    );
    (dp, dn)
}

/// Shanghai's turn-14 hairpin (radius about 12 m, entered at 5.8 m/s while braking), the
/// largest lateral error of `paper` on the 25 TUMFTM tracks: 0.404 m (bmw320i) and 0.434 m
/// (lincoln-mkz) with one lateral weight for every speed (the default), 0.237 and 0.259 m with
/// the low-speed weight ×10 at rest, blended out at 20 m/s (`controller.lqr.low_speed_q_factor
/// = 10`): within the 0.3 m.
#[test]
fn shanghai_hairpin_within_0_3_m_lateral_with_the_low_speed_weight() {
    let road = track("Shanghai.csv");
    let low_speed = LqrSettings {
        low_speed_q_factor: 10.0,
        low_speed_mps: 20.0,
        ..LqrSettings::default()
    };
    for (name, before, now) in [("bmw320i", 0.404, 0.237), ("lincoln-mkz", 0.434, 0.259)] {
        let (_, dn_flat) = drive(&road, name, None);
        assert!((dn_flat - before).abs() < 0.01, "{name}: {dn_flat}");
        let (dp, dn) = drive(&road, name, Some(low_speed));
        assert!(
            (dn - now).abs() < 0.01 && dn <= 0.3,
            "{name}: max |Δn| {dn}"
        );
        assert!(dp <= 1.0, "{name}: max |Δp| {dp}");
    }
}

#[test]
fn norisring_at_4_mps2_lateral_on_every_preset() {
    let road = track("Norisring.csv");
    assert_eq!(PRESET_NAMES.len(), MEASURED.len());
    for (name, dp_rec, dn_rec) in MEASURED {
        let (dp, dn) = drive(&road, name, None);
        assert!(dp <= 1.1 * dp_rec && dp <= 1.0, "{name}: max |Δp| {dp}");
        assert!(dn <= 1.1 * dn_rec && dn <= 0.3, "{name}: max |Δn| {dn}");
    }
}
