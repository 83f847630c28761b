//! The closed loop on a real race-track centre line (TUMFTM racetrack-database, Norisring,
//! LGPL-3.0, see tests/fixtures/tumftm_racetrack): a target at up to 4 m/s² lateral planned
//! within each car's limits, driven by `paper` on every preset.

use std::path::Path;
use sttrack::closed_loop::{RunStatus, SimSettings, run};
use sttrack::control::ControllerConfig;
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

#[test]
fn norisring_at_4_mps2_lateral_on_every_preset() {
    let file =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/tumftm_racetrack/Norisring.csv");
    let road = load_road_with(&file, &RoadOptions::default(), &CsvPathOptions::default())
        .unwrap()
        .alignment;
    let asked = PlanSettings {
        desired_speed: 35.0,
        max_accel: 3.0,
        max_decel: 4.0,
        max_jerk: Some(2.0),
        max_lateral_accel: Some(4.0),
        ..PlanSettings::default()
    };
    assert_eq!(PRESET_NAMES.len(), MEASURED.len());
    for (name, dp_rec, dn_rec) in MEASURED {
        let p = VehicleParams::preset(name).unwrap();
        let (settings, _) = cap_to_vehicle(&asked, &p);
        let tg = plan(&road, &settings, Sampling::Time { dt: 0.01 }).unwrap();
        assert!(
            check_target(&tg, &p).is_empty(),
            "{name}: {:?}",
            check_target(&tg, &p)
        );
        let r = run(
            &tg,
            &road,
            &p,
            &ControllerConfig::named("paper").unwrap(),
            &SimSettings::default(),
        )
        .unwrap();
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
        assert_eq!(r.status, RunStatus::Completed, "{name}");
        assert!(dp <= 1.1 * dp_rec && dp <= 1.0, "{name}: max |Δp| {dp}");
        assert!(dn <= 1.1 * dn_rec && dn <= 0.3, "{name}: max |Δn| {dn}");
    }
}
