//! Reading the real ROS 2 MCAP log of the comma2k19 drive.

mod common;

use std::path::{Path, PathBuf};
use sttrack::judgement::{JudgementSettings, evaluate};
use sttrack::metrics::Summary;
use sttrack_io::mcap_log::{TopicKind, read_mcap_trajectory};
use sttrack_io::trajectory_csv::GeoOrigin;

fn log() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/comma2k19/comma2k19_segment40_odom_fix.mcap")
}

#[test]
fn odometry_and_fixes_from_the_real_log() {
    let (odom, oi) = read_mcap_trajectory(&log(), None, None).unwrap();
    assert_eq!(
        (oi.topic.as_str(), oi.kind, oi.messages),
        ("/odom", TopicKind::Odometry, 1200)
    );
    assert!(odom.has_velocity());
    // 60 s at 20 Hz
    assert!(
        (odom.duration() - 59.95).abs() < 0.05,
        "{}",
        odom.duration()
    );
    // the drive heads north at 8–17 m/s
    let mid = odom.state_at(30.0).unwrap();
    assert!(
        (mid.heading - std::f64::consts::FRAC_PI_2).abs() < 0.3,
        "{mid:?}"
    );
    assert!(mid.v > 7.0 && mid.v < 18.0);
    // /odom is ENU about the first fused pose (frame `enu_origin`, 37.721000009 N, 122.472299089 W
    // per global_pose.csv): convert the fixes about the same point
    let origin = GeoOrigin {
        lat_deg: 37.721000009,
        lon_deg: -122.472299089,
        alt_m: 31.639247387,
    };
    let (fix, fi) = read_mcap_trajectory(&log(), Some("/gps/fix"), Some(origin)).unwrap();
    assert_eq!((fi.kind, fi.messages), (TopicKind::NavSatFix, 579));
    let ev = evaluate(&odom, &fix, &JudgementSettings::default());
    assert!(ev.deviations.len() > 570);
    let s = Summary::from_deviations(&ev.deviations);
    // the GNSS latency seen in the CSV export shows up here too: the fixes lag the fused pose
    let llt = s.lead_lag_time.unwrap();
    // independent estimate: the time shift that overlays the fixes on /odom by position alone
    // (see real_drives.rs for the 5 ms bound)
    let tau = common::position_delay_s(&odom, &fix, 0.3);
    assert!(
        (tau - llt.mean).abs() < 0.005,
        "position cross-correlation {tau} s vs judgement {} s",
        llt.mean
    );
    // Change detectors (measured with this code on this file, not derived): the same drive as
    // the CSV export, the same ≈ 83 ms GNSS latency, ≈ 1.39 m of lag, ≈ 0.39 m left
    assert!((llt.mean + 0.0833).abs() < 0.001, "{llt:?}");
    assert!((s.lead_lag.unwrap().mean + 1.3915).abs() < 0.001);
    assert!((s.lateral.unwrap().mean - 0.3944).abs() < 0.001);
}

#[test]
fn unknown_topic_lists_the_topics() {
    let e = read_mcap_trajectory(&log(), Some("/nope"), None).unwrap_err();
    let m = e.to_string();
    assert!(m.contains("no topic /nope; topics: /odom (nav_msgs/msg/Odometry), /gps/fix (sensor_msgs/msg/NavSatFix)"), "{m}");
    let e = sttrack_io::mcap_log::parse_mcap_trajectory(
        b"not an mcap",
        Path::new("x.mcap"),
        None,
        None,
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .starts_with("x.mcap: not a readable MCAP file"),
        "{e}"
    );
}

#[test]
fn corrupt_chunk_found_by_fuzzing_is_an_error_not_a_panic() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fuzz_regressions/mcap_log/fuzz-crash-05477f8f.mcap");
    let e = read_mcap_trajectory(&p, None, None).unwrap_err();
    assert!(e.to_string().contains("not a readable MCAP file"), "{e}");
}
