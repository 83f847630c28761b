//! Reading the real recordings in `tests/fixtures/` and judging them.

mod common;

use std::path::{Path, PathBuf};
use sttrack::Timestamp;
use sttrack::judgement::{self, JudgementSettings};
use sttrack::metrics::Summary;
use sttrack_io::trajectory_csv::{AngleUnit, CsvOptions, PositionSource, read_trajectory};

fn fixture(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(p)
}

#[test]
fn apollo_rtk_recording_keeps_unix_time_exact() {
    let (tr, info) = read_trajectory(
        &fixture("apollo_garage_rtk/garage_offset.csv"),
        &CsvOptions::default(),
    )
    .unwrap();
    assert_eq!(info.rows, 2082);
    assert_eq!(tr.epoch(), Timestamp(1_496_957_374_614_000_000));
    // last stamp 1496957395.424500 → exactly 20.8105 s after the first
    assert_eq!(tr.end(), 20.8105);
    assert!(tr.has_velocity());
    let first = tr.samples()[0];
    assert_eq!(
        (first.x, first.y, first.v, first.heading),
        (0.858607, 0.7357, 0.216667, 2.834701)
    );
    assert_eq!(
        (first.accel, first.curvature, first.s),
        (Some(0.887545), Some(0.022767), Some(0.002167))
    );
    // judged against itself, every error is exactly zero
    let ev = judgement::evaluate(&tr, &tr, &JudgementSettings::default());
    assert_eq!(ev.deviations.len(), 2082);
    let s = Summary::from_deviations(&ev.deviations);
    assert_eq!(s.lead_lag.unwrap().max_abs, 0.0);
    assert_eq!(s.lateral.unwrap().max_abs, 0.0);
}

#[test]
fn apollo_recording_delayed_by_100ms_lags_by_speed_times_delay() {
    let (tr, _) = read_trajectory(
        &fixture("apollo_garage_rtk/garage_offset.csv"),
        &CsvOptions::default(),
    )
    .unwrap();
    // the same drive, 0.1 s late: at time t it is where the target was at t − 0.1 s
    let late =
        sttrack::Trajectory::new(tr.epoch().offset_secs(0.1), tr.samples().to_vec()).unwrap();
    let ev = judgement::evaluate(&tr, &late, &JudgementSettings::default());
    assert_eq!(ev.skipped_after, 10); // the last 0.1 s lie past the target's end (≈100 Hz)
    for d in ev.deviations.iter().filter(|d| d.t > 2.0 && d.t < 18.0) {
        let v = tr.state_at(d.t).unwrap().v;
        // Δp ≈ −v·0.1 s (to within the speed change over 0.1 s)
        assert!(
            (d.lead_lag + 0.1 * v).abs() < 0.02 + 0.02 * v,
            "t={} Δp={} v={v}",
            d.t,
            d.lead_lag
        );
        // late where defined; left out only where the target passed the foot (0.1 s
        // earlier) slower than 0.5 m/s, so where it is slow now too
        match d.arrival_time_error {
            Some(a) => assert!(a > 0.0 || v < 0.5, "t={} {a} v={v}", d.t),
            None => assert!(v < 1.0, "t={} v={v}: no arrival time", d.t),
        }
    }
}

#[test]
fn tartu_waypoints_time_reconstructed_from_speed() {
    let opts = CsvOptions {
        heading_unit: Some(AngleUnit::Deg),
        time_from_speed_min_mps: Some(0.5),
        ..CsvOptions::default()
    };
    let (tr, info) = read_trajectory(
        &fixture("autoware_mini_tartu/waypoints_erm_utm_1m.csv"),
        &opts,
    )
    .unwrap();
    assert!(info.time_from_speed);
    assert_eq!(tr.len(), 716);
    // yaw −159.298623981188° → ENU heading in radians
    assert!((tr.samples()[0].heading - (-159.298_623_981_188f64).to_radians()).abs() < 1e-12);
    let len = *tr.cumulative_length().last().unwrap();
    assert!((740.0..790.0).contains(&len), "{len}");
    // travel time = Σ 2ds/(v_i+v_{i+1}) is between length/max speed and length/0.5
    assert!(tr.duration() > len / 10.7 && tr.duration() < len / 0.5);
}

#[test]
fn comma2k19_gnss_lags_the_fused_pose() {
    // the file's own ENU columns take precedence over latitude/longitude by default
    let (pose_enu, info) = read_trajectory(
        &fixture("comma2k19/global_pose.csv"),
        &CsvOptions::default(),
    )
    .unwrap();
    assert!(info.origin.is_none());
    // both files have latitude/longitude: read both about one origin (the pose's first row)
    let geo = CsvOptions {
        positions: PositionSource::Geodetic,
        ..CsvOptions::default()
    };
    let (pose, info) = read_trajectory(&fixture("comma2k19/global_pose.csv"), &geo).unwrap();
    let origin = info.origin.unwrap();
    assert_eq!(
        (origin.lat_deg, origin.lon_deg),
        (37.721000009, -122.472299089)
    );
    // the file's ENU columns were computed about the same first frame: they agree to millimetres
    for (a, b) in pose.samples().iter().zip(pose_enu.samples()) {
        assert!(
            (a.x - b.x).abs() < 5e-3 && (a.y - b.y).abs() < 5e-3,
            "{a:?} {b:?}"
        );
    }
    let (gnss, ginfo) = read_trajectory(
        &fixture("comma2k19/gnss_ublox.csv"),
        &CsvOptions {
            origin: Some(origin),
            ..geo
        },
    )
    .unwrap();
    assert!(ginfo.origin.is_some());
    assert_eq!(ginfo.heading_unit, Some(AngleUnit::Deg)); // `bearing_deg`
    let ev = judgement::evaluate(&pose, &gnss, &JudgementSettings::default());
    assert_eq!(ev.deviations.len(), 579);
    let s = Summary::from_deviations(&ev.deviations);
    let llt = s.lead_lag_time.unwrap();
    // Independent estimate of the GNSS delay: the time shift that best overlays the fixes on the
    // fused pose by position alone (no tangent, no projection, no division by speed; see
    // `common::position_delay_s`). The judgement's mean lead–lag time must agree with it to
    // 5 ms: the delay itself is only known to about that — estimated on each third of the drive
    // separately it is −91, −81 and −73 ms (σ ≈ 9 ms per third → ≈ 5 ms for the whole drive).
    // (The u-blox *speed* is no use for this: it trails the fused speed by ≈ 137 ms, some 55 ms
    // more than its positions, as a Doppler speed filtered in the receiver would.)
    let tau = common::position_delay_s(&pose, &gnss, 0.3);
    assert!(
        (tau - llt.mean).abs() < 0.005,
        "position cross-correlation {tau} s vs judgement {} s",
        llt.mean
    );
    assert!((-0.09..-0.075).contains(&tau), "{tau}");
    // Change detectors (values measured with this code on this file, not derived): the mean
    // lead–lag time −83.4 ms (≈ 1.39 m at 8–17 m/s), its extremes, the lateral lever arm.
    // u-blox fixes trail the fused pose by about 83 ms …
    assert!((llt.mean + 0.0834).abs() < 0.001, "{llt:?}");
    let ll = s.lead_lag.unwrap();
    assert!((ll.mean + 1.394).abs() < 0.005, "{ll:?}");
    assert!(ll.max < -0.5 && ll.min > -2.45, "{ll:?}");
    assert!(s.lag.share > 0.999);
    // … and sit about 0.39 m to the left (antenna lever arm against the camera frame)
    let lat = s.lateral.unwrap();
    assert!(
        (lat.mean - 0.388).abs() < 0.005 && lat.max_abs < 0.55,
        "{lat:?}"
    );
    // same-place view agrees: arrival-time error ≈ +83 ms (late)
    assert!((s.arrival_time_error.unwrap().mean - 0.0834).abs() < 0.001);
}
