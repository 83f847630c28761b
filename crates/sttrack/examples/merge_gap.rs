//! The safe spatiotemporal distance of one merge pair: a ramp vehicle merging 40 m behind a
//! mainline vehicle, both at 25 m/s, with measured tracking-error envelopes.
//!
//! `cargo run -p sttrack --example merge_gap`

use sttrack::merging::{
    Envelope, LaneTrack, MergeAnalysis, MergeError, MergeGeometry, PlannedVehicle, SpacingRule,
    VehicleSpec, analyze_merge,
};

/// Plans the pair and checks it; the ramp vehicle (the follower) rides in the lane (n = 0).
fn merge_pair() -> Result<MergeAnalysis, MergeError> {
    // the leader lags its plan by up to 0.75 m, the follower leads its plan by up to 2.25 m
    let leader_env = Envelope {
        max_lead_m: 0.5,
        max_lag_m: 0.75,
        max_lateral_m: 0.1,
    };
    let follower_env = Envelope {
        max_lead_m: 2.25,
        max_lag_m: 0.5,
        max_lateral_m: 0.1,
    };
    let leader = PlannedVehicle {
        id: "m1".into(),
        spec: VehicleSpec::car(leader_env),
        track: LaneTrack::constant_speed("m1", 0.0, 20.0, 0.05, 40.0, 25.0, 0.0)?,
    };
    let ramp = PlannedVehicle {
        id: "r1".into(),
        spec: VehicleSpec::car(follower_env),
        track: LaneTrack::constant_speed("r1", 0.0, 20.0, 0.05, 0.0, 25.0, 0.0)?,
    };
    let geometry = MergeGeometry {
        merge_station_m: 250.0,
        road_start_m: 0.0,
        road_end_m: 600.0,
    };
    let spacing = SpacingRule::TimeGap {
        time_gap_s: 1.0,
        standstill_m: 2.0,
    };
    analyze_merge(&ramp, &[leader], &geometry, &spacing, 0.05)
}

fn main() -> Result<(), MergeError> {
    let a = merge_pair()?;
    for p in &a.pairs {
        println!(
            "{} → {}: planned gap {:.2} m, required {:.2} m ({:.2} s), margin {:+.2} m, safe: {}",
            p.leader,
            p.follower,
            p.planned_gap_m,
            p.required_gap_m,
            p.required_gap_s.unwrap_or(f64::NAN),
            p.margin_m,
            p.safe
        );
        println!(
            "lane capacity at this gap {:.0} veh/h (perfect tracking {:.0} veh/h)",
            p.capacity_veh_h, p.capacity_no_error_veh_h
        );
    }
    Ok(())
}

#[test]
fn the_pair_matches_the_hand_computation() {
    let a = merge_pair().unwrap();
    let p = &a.pairs[0];
    // by hand: gap = 40 − 4.8 = 35.2 m; required = lag(leader) 0.75 + lead(follower) 2.25
    // + (2 + 1 s · 25 m/s) = 30 m; margin 5.2 m; 30 m / 25 m/s = 1.2 s;
    // capacity 3600 · 25 / (4.8 + 30) = 2586.2 veh/h, without errors 3600 · 25 / 31.8
    assert!((p.planned_gap_m - 35.2).abs() < 1e-9, "{}", p.planned_gap_m);
    assert!((p.required_gap_m - 30.0).abs() < 1e-9);
    assert!((p.margin_m - 5.2).abs() < 1e-9);
    assert!((p.required_gap_s.unwrap() - 1.2).abs() < 1e-9);
    assert!((p.capacity_veh_h - 3600.0 * 25.0 / 34.8).abs() < 1e-6);
    assert!((p.capacity_no_error_veh_h - 3600.0 * 25.0 / 31.8).abs() < 1e-6);
    assert!(p.safe && a.safe);
}
