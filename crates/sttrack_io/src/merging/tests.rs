use super::*;
use std::path::Path;
use sttrack::merging::{Envelope, LaneTrack, SpacingRule};

#[test]
fn envelope_file_resolves_default_and_vehicles() {
    let e = parse_envelopes(
        "[default]\nmax_lead_m = 0.5\nmax_lag_m = 1.0\nmax_lateral_m = 0.1\n[vehicles.r]\nmax_lead_m = 2.0\nmax_lag_m = 3.0\nmax_lateral_m = 0.2\n",
        Path::new("env.toml"),
    )
    .unwrap();
    assert_eq!(e.get("m1").unwrap().max_lag_m, 1.0);
    assert_eq!(e.get("r").unwrap().max_lag_m, 3.0);
}

#[test]
fn negative_or_missing_envelope_names_file_and_vehicle() {
    let err = parse_envelopes(
        "[vehicles.m2]\nmax_lead_m = -0.5\nmax_lag_m = 1.0\nmax_lateral_m = 0.1\n",
        Path::new("env.toml"),
    )
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "env.toml: vehicle `m2`: max_lead_m must be a finite non-negative number, got -0.5"
    );
    let err =
        parse_envelopes("[vehicles.m2]\nmax_lead_m = 0.5\n", Path::new("env.toml")).unwrap_err();
    assert_eq!(
        err.to_string(),
        "env.toml: vehicle `m2`: no tracking-error envelope: `max_lag_m` is missing"
    );
    let e = parse_envelopes("", Path::new("env.toml")).unwrap();
    assert!(e.get("x").unwrap_err().to_string().contains("vehicle `x`"));
}

#[test]
fn pairs_csv_snapshot() {
    use sttrack::merging::{MergeGeometry, PlannedVehicle, VehicleSpec, analyze_merge};
    let spec = VehicleSpec {
        length_m: 5.0,
        width_m: 2.0,
        envelope: Envelope {
            max_lead_m: 1.0,
            max_lag_m: 2.0,
            max_lateral_m: 0.2,
        },
    };
    let v = |id: &str, s0: f64, speed: f64| PlannedVehicle {
        id: id.into(),
        spec,
        track: LaneTrack::constant_speed(id, 0.0, 8.0, 0.5, s0, speed, 0.0).unwrap(),
    };
    let geo = MergeGeometry {
        merge_station_m: 300.0,
        road_start_m: 0.0,
        road_end_m: 1000.0,
    };
    let rule = SpacingRule::TimeGap {
        time_gap_s: 1.0,
        standstill_m: 2.0,
    };
    let a = analyze_merge(
        &v("r", 200.0, 25.0),
        &[v("m1", 260.0, 25.0), v("m2", 100.0, 30.0)],
        &geo,
        &rule,
        0.5,
    )
    .unwrap();
    insta::assert_snapshot!(pairs_to_csv(&a));
}

#[test]
fn track_csv_round_trips_and_bad_cells_name_the_line() {
    let tr = LaneTrack::constant_speed("a", 0.0, 1.0, 0.5, 10.0, 20.0, -0.25).unwrap();
    let text = track_to_csv(&tr);
    assert_eq!(
        text,
        "t,s,n,v\n0,10,-0.25,20\n0.5,20,-0.25,20\n1,30,-0.25,20\n"
    );
    let back = parse_track_csv(&text, Path::new("a.track.csv"), "a").unwrap();
    assert_eq!(back, tr);
    let err =
        parse_track_csv("t,s,n,v\n0,1,0,1\n1,x,0,1\n", Path::new("a.track.csv"), "a").unwrap_err();
    assert_eq!(
        err.to_string(),
        "a.track.csv: line 3: column `s`: `x` is not a number"
    );
    let err =
        parse_track_csv("t,s,n,v\n1,1,0,1\n1,2,0,1\n", Path::new("a.track.csv"), "a").unwrap_err();
    assert_eq!(
        err.to_string(),
        "a.track.csv: line 3: time must increase strictly"
    );
}
