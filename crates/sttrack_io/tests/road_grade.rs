//! Road grade from real vertical profiles: esmini's `crest-curve.xodr` (a 6 m crest in a
//! clothoid, MPL-2.0) and the M1K highway's `.SQX` (SmartRoadBridgePy, MIT), read into the
//! alignment and felt by the plant in the closed loop.

use std::path::Path;
use sttrack::closed_loop::{ClosedLoopRun, SimSettings, run};
use sttrack::control::ControllerConfig;
use sttrack::planning::{PlanSettings, Sampling, plan};
use sttrack::road::{Alignment, ReferencePath};
use sttrack::vehicle::VehicleParams;
use sttrack_io::road::{CsvPathOptions, RoadOptions, load_road_with, parse_road};

fn fixture(rel: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(rel)
}

fn crest(text: &str, lane: Option<i32>) -> Alignment {
    let opts = RoadOptions {
        lane,
        ..RoadOptions::default()
    };
    parse_road(text.as_bytes(), "crest-curve.xodr", &opts).unwrap()
}

/// The profile by hand from the file's records: 0 up to s = 200, `c·t² + d·t³` with
/// c = 0.00367346938776, d = −0.0000349854227405 from 200 to 270 (z(270) = 18.0 − 12.0 = 6 m,
/// steepest at t = 35: 2c·35 + 3d·35² = 0.128571), mirrored down to 0 at 340.
#[test]
fn crest_curve_profile_by_hand() {
    let text = std::fs::read_to_string(fixture("esmini/crest-curve.xodr")).unwrap();
    let road = crest(&text, None);
    assert!(road.has_grade());
    assert_eq!(road.elevation_at(100.0), Some(0.0));
    assert!((road.elevation_at(270.0).unwrap() - 6.0).abs() < 1e-9);
    assert!((road.grade_at(235.0) - 0.128_571).abs() < 1e-5);
    assert!((road.grade_at(305.0) + 0.128_571).abs() < 1e-5);
    assert!(road.grade_at(380.0).abs() < 1e-12);
    // the lane centre 1.6 m right of the reference line climbs the same 6 m
    let lane = crest(&text, Some(-1));
    let top = (0..=4000)
        .map(|i| lane.elevation_at(f64::from(i) * 0.1).unwrap())
        .fold(f64::NEG_INFINITY, f64::max);
    // sampled every 0.1 m: within c·0.05² = 9.2e-6 m of the top
    assert!((top - 6.0).abs() < 1e-5, "{top}");
}

/// Drives lane −1 of the crest at 60 km/h with `paper`: the run and its lead–lag Δp per sample
/// against the station of the true position, m.
fn drive(
    text: &str,
    cfg: &ControllerConfig,
    sim: &SimSettings,
) -> (ClosedLoopRun, Vec<(f64, f64)>) {
    let road = crest(text, Some(-1));
    let ps = PlanSettings {
        desired_speed: 60.0 / 3.6,
        ..PlanSettings::default()
    };
    let tg = plan(&road, &ps, Sampling::Time { dt: 0.01 }).unwrap();
    let r = run(&tg, &road, &VehicleParams::default(), cfg, sim).unwrap();
    let act = r.trajectory(&tg).unwrap();
    let ev = sttrack::judgement::evaluate(&tg, &act, &Default::default());
    let dp = r
        .actual
        .iter()
        .zip(&ev.deviations)
        .map(|(a, d)| (a.s, d.lead_lag))
        .collect();
    (r, dp)
}

/// Lead–lag Δp per sample against the station of the true position, m.
fn lead_lag(text: &str, cfg: &ControllerConfig, sim: &SimSettings) -> Vec<(f64, f64)> {
    drive(text, cfg, sim).1
}

/// On the crest the grade reaches ±12.9 %, a pull of ±1.25 m/s². Fed forward from the map
/// (the default, taken where the car is when the command acts) the car keeps its slot as on
/// the flat road (max |Δp| ≤ 0.15 m; measured 0.119 m against 0.103 m flat, 0.221 m with the
/// grade taken at the present position); left to the speed PID (and the band guard off) it
/// falls behind on the climb and runs ahead on the descent by metres (measured −2.01 m at
/// s ≈ 250, +2.65 m near the top at 270); with the band guard it stays within 0.7 m.
/// With `road_grade = false` the run is bit for bit the run on the same file without its
/// `<elevationProfile>`.
#[test]
fn crest_curve_closed_loop() {
    let text = std::fs::read_to_string(fixture("esmini/crest-curve.xodr")).unwrap();
    let start = text.find("<elevationProfile>").unwrap();
    let end = text.find("</elevationProfile>").unwrap() + "</elevationProfile>".len();
    let flat_text = format!("{}{}", &text[..start], &text[end..]);
    let paper = ControllerConfig::named("paper").unwrap();
    let sim = SimSettings::default();
    let max_abs = |v: &[(f64, f64)]| v.iter().map(|x| x.1.abs()).fold(0.0, f64::max);
    let graded = lead_lag(&text, &paper, &sim);
    let flat = lead_lag(&flat_text, &paper, &sim);
    assert!(max_abs(&graded) <= 0.15, "{}", max_abs(&graded));
    assert!(max_abs(&flat) <= 0.15, "{}", max_abs(&flat));
    let mut no_ff = paper;
    no_ff.longitudinal.grade_feedforward = false;
    // the band guard is a backstop: it keeps the blind loop near the band
    let guarded = max_abs(&lead_lag(&text, &no_ff, &sim));
    eprintln!("blind loop with the band guard: max |dp| {guarded}");
    assert!(guarded > 0.5 && guarded < 0.7, "{guarded}");
    no_ff.compensation.guard_accel_mps2 = 0.0;
    let blind = lead_lag(&text, &no_ff, &sim);
    let climb = blind
        .iter()
        .filter(|x| x.0 > 200.0 && x.0 < 270.0)
        .map(|x| x.1)
        .fold(f64::INFINITY, f64::min);
    let descent = blind
        .iter()
        .filter(|x| x.0 > 255.0 && x.0 < 340.0)
        .map(|x| x.1)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(climb < -1.5, "{climb}");
    assert!(descent > 1.5, "{descent}");
    let off = SimSettings {
        road_grade: false,
        ..sim
    };
    let (a, _) = drive(&text, &paper, &off);
    let (b, _) = drive(&flat_text, &paper, &sim);
    assert_eq!(a.actual, b.actual);
}

/// The M1K highway with its `.SQX` beside the `.JD`: the profile arrives with the road (grades
/// −3.90 % to +3.00 % in the note), and the car at 100 km/h keeps its slot to within 0.15 m
/// (measured 0.122 m; 0.103 m driven flat; without the grade feedforward the band guard holds
/// the lag at its 0.5 m edge, measured 0.5002 m, 0.564 m before the guard).
#[test]
fn m1k_with_its_sqx() {
    let loaded = load_road_with(
        &fixture("cn_alignment_srbpy/M1K-0312.JD"),
        &RoadOptions::default(),
        &CsvPathOptions::default(),
    )
    .unwrap();
    assert!(loaded.alignment.has_grade());
    assert!(
        loaded
            .notes
            .iter()
            .any(|n| n
                .ends_with("M1K-0312.SQX: vertical profile of 30 PVIs, grades -3.90 % to +3.00 %")),
        "{:?}",
        loaded.notes
    );
    // the elevation at the first PVI, the profile's start
    assert!((loaded.alignment.elevation_at(0.0).unwrap() - 1_592.965_404_14).abs() < 1e-9);
    let road = loaded.alignment;
    let ps = PlanSettings {
        desired_speed: 100.0 / 3.6,
        ..PlanSettings::default()
    };
    let tg = plan(&road, &ps, Sampling::Time { dt: 0.01 }).unwrap();
    let go = |cfg: &ControllerConfig| {
        let r = run(
            &tg,
            &road,
            &VehicleParams::default(),
            cfg,
            &SimSettings::default(),
        )
        .unwrap();
        let ev =
            sttrack::judgement::evaluate(&tg, &r.trajectory(&tg).unwrap(), &Default::default());
        ev.deviations
            .iter()
            .map(|d| d.lead_lag.abs())
            .fold(0.0, f64::max)
    };
    let paper = ControllerConfig::named("paper").unwrap();
    let mut no_ff = paper;
    no_ff.longitudinal.grade_feedforward = false;
    let (with, without) = (go(&paper), go(&no_ff));
    eprintln!("M1K max |dp| with the grade fed forward {with}, without {without}");
    assert!(with <= 0.15, "{with}");
    assert!(without > 0.4 && without < 0.51, "{without}");
}

/// Localisation 50 ms and 100 ms late on the crest (±12.9 %): the latency predictor replays
/// on the road's grade, so with the plant the model and no noise the compensated runs keep the
/// zero-latency run's slot (within 0.02 m of its max |Δp|; measured 0.1190 m at 0, 0.1175 m
/// at 50 ms and 0.1120 m at 100 ms). Replayed on a flat road the prediction misses the pull of
/// the grade over the latency: 0.2217 m and 0.3585 m (measured before the predictor had the
/// grade).
#[test]
fn latency_compensation_on_the_crest_replays_the_grade() {
    let text = std::fs::read_to_string(fixture("esmini/crest-curve.xodr")).unwrap();
    let paper = ControllerConfig::named("paper").unwrap();
    let max_dp = |lat: f64| {
        let mut sim = SimSettings::default();
        sim.localisation.latency_s = lat;
        let cfg = ControllerConfig {
            nominal_latency_s: Some(lat),
            ..paper
        };
        let v = lead_lag(&text, &cfg, &sim);
        v.iter().map(|x| x.1.abs()).fold(0.0, f64::max)
    };
    let base = max_dp(0.0);
    for lat in [0.05, 0.1] {
        let m = max_dp(lat);
        assert!((m - base).abs() < 0.02, "latency {lat}: {m} vs {base}");
    }
}
