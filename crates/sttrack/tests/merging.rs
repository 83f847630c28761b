//! Hand-computed merging cases: exact gaps, margins, surrogate measures, slot planning.

use sttrack::merging::*;

const SPEC: VehicleSpec = VehicleSpec {
    length_m: 5.0,
    width_m: 2.0,
    envelope: Envelope {
        max_lead_m: 1.0,
        max_lag_m: 2.0,
        max_lateral_m: 0.2,
    },
};
const RULE: SpacingRule = SpacingRule::TimeGap {
    time_gap_s: 1.0,
    standstill_m: 2.0,
};
const GEO: MergeGeometry = MergeGeometry {
    merge_station_m: 300.0,
    road_start_m: 0.0,
    road_end_m: 1000.0,
};

fn veh(id: &str, t1: f64, s0: f64, v: f64, n: f64) -> PlannedVehicle {
    PlannedVehicle {
        id: id.into(),
        spec: SPEC,
        track: LaneTrack::constant_speed(id, 0.0, t1, 0.1, s0, v, n).unwrap(),
    }
}

fn close(a: f64, b: f64) {
    assert!((a - b).abs() < 1e-9, "{a} != {b}");
}

fn some_close(a: Option<f64>, b: f64) {
    close(a.expect("defined"), b);
}

#[test]
fn constant_speed_leader_ahead_gives_exact_gap_margin_and_measures() {
    let ramp = veh("r", 20.0, 200.0, 25.0, 0.0);
    let m1 = veh("m1", 20.0, 260.0, 25.0, 0.0);
    let a = analyze_merge(&ramp, &[m1], &GEO, &RULE, 0.1).unwrap();
    close(a.ramp_merge_time_s, 4.0);
    assert_eq!(a.pairs.len(), 1);
    let p = &a.pairs[0];
    assert_eq!(
        (p.side, p.leader.as_str(), p.follower.as_str()),
        (PairSide::Ahead, "m1", "r")
    );
    close(p.merge_time_s, 4.0);
    close(p.planned_gap_m, 55.0); // 360 − 5 − 300
    close(p.worst_gap_m, 52.0); // − lag(m1) 2 − lead(r) 1
    close(p.spacing_m, 27.0); // 2 + 1 s · 25 m/s
    close(p.required_gap_m, 30.0);
    some_close(p.required_gap_s, 1.2);
    close(p.margin_m, 25.0);
    close(p.min_margin_m, 25.0); // constant over the window
    assert!(p.safe && a.safe);
    close(p.window_start_s, 0.0);
    close(p.window_end_s, 20.0);
    some_close(p.headway_s, 2.4); // m1 at 300 m at 1.6 s, r at 4 s
    some_close(p.worst_headway_s, 3.96 - 1.68); // r at 299 m, m1 at 302 m
    some_close(p.pet_s, 4.0 - 1.8); // m1's rear leaves 300 m at 1.8 s
    some_close(p.worst_pet_s, 3.96 - 1.88);
    assert_eq!((p.ttc_s, p.worst_ttc_s), (None, None));
    assert_eq!((p.drac_mps2, p.worst_drac_mps2), (Some(0.0), Some(0.0)));
    close(p.capacity_veh_h, 3600.0 * 25.0 / 35.0);
    close(p.capacity_no_error_veh_h, 2812.5);
    close(
        a.capacity_cost_veh_h.unwrap(),
        2812.5 - 3600.0 * 25.0 / 35.0,
    );
}

#[test]
fn closing_follower_behind_gives_analytic_ttc_drac_and_window_minimum() {
    let ramp = veh("r", 8.0, 200.0, 25.0, 0.0);
    let m2 = veh("m2", 8.0, 100.0, 30.0, 0.0);
    let a = analyze_merge(&ramp, &[m2], &GEO, &RULE, 0.1).unwrap();
    let p = &a.pairs[0];
    assert_eq!(
        (p.side, p.leader.as_str(), p.follower.as_str()),
        (PairSide::Behind, "r", "m2")
    );
    let t_mp = 200.0 / 30.0;
    close(p.merge_time_s, t_mp);
    let gap = 200.0 + 25.0 * t_mp - 5.0 - 300.0; // 61.667
    close(p.planned_gap_m, gap);
    close(p.worst_gap_m, gap - 3.0);
    close(p.required_gap_m, 2.0 + 1.0 + 2.0 + 30.0);
    some_close(p.ttc_s, gap / 5.0);
    some_close(p.worst_ttc_s, (gap - 3.0) / 5.0);
    some_close(p.drac_mps2, 25.0 / (2.0 * gap));
    some_close(p.worst_drac_mps2, 25.0 / (2.0 * (gap - 3.0)));
    // the gap shrinks at 5 m/s: smallest margin at the end of the plans, t = 8 s:
    // (400 − 5 − 340) − 35 = 20 m
    close(p.min_margin_m, 20.0);
    close(p.min_gap_m, 55.0);
    close(p.min_margin_time_s, 8.0);
    assert!(p.safe && p.violations_s.is_empty());
    // ramp at 300 m at t = 4 s; m2 at 300 m at 6.667 s
    some_close(p.headway_s, t_mp - 4.0);
    some_close(p.pet_s, t_mp - 4.2); // r's rear leaves 300 m at 305/25 − 8 = 4.2 s
}

#[test]
fn larger_envelopes_make_the_same_plan_unsafe() {
    let ramp = veh("r", 20.0, 200.0, 25.0, 0.0);
    let mut m1 = veh("m1", 20.0, 260.0, 25.0, 0.0);
    m1.spec.envelope.max_lag_m = 27.5; // required 55.5 > 55
    let a = analyze_merge(&ramp, &[m1], &GEO, &RULE, 0.1).unwrap();
    close(a.pairs[0].margin_m, -0.5);
    assert!(!a.pairs[0].safe && !a.safe);
    // constant gap: violated over the whole common span
    assert_eq!(a.pairs[0].violations_s, vec![[0.0, 20.0]]);
}

#[test]
fn closing_gap_violates_from_the_exact_instant() {
    // gap(t) = 200 + 25 t − 5 − (100 + 30 t) = 95 − 5 t; required 35 m:
    // margin = 60 − 5 t < 0 ⇔ t > 12 s (first grid instant 12.1 s), −20 m at t = 16 s
    let ramp = veh("r", 16.0, 200.0, 25.0, 0.0);
    let m2 = veh("m2", 16.0, 100.0, 30.0, 0.0);
    let a = analyze_merge(&ramp, &[m2], &GEO, &RULE, 0.1).unwrap();
    let p = &a.pairs[0];
    assert!(!p.safe);
    assert_eq!(p.violations_s.len(), 1);
    close(p.violations_s[0][0], 12.1);
    close(p.violations_s[0][1], 16.0);
    close(p.min_margin_m, -20.0);
}

#[test]
fn lateral_window_starts_when_bands_overlap() {
    // ramp offset closes from −5 m to 0 m over t = 0..4 s; bands overlap when |n| < 2.4 m
    let samples: Vec<TrackSample> = (0..=100)
        .map(|k| {
            let t = f64::from(k) * 0.1;
            TrackSample {
                t,
                s: 200.0 + 25.0 * t,
                n: (-5.0 + 1.25 * t).min(0.0),
                v: 25.0,
            }
        })
        .collect();
    let ramp = PlannedVehicle {
        id: "r".into(),
        spec: SPEC,
        track: LaneTrack::new("r", samples).unwrap(),
    };
    let m1 = veh("m1", 10.0, 260.0, 25.0, 0.0);
    let a = analyze_merge(&ramp, &[m1], &GEO, &RULE, 0.1).unwrap();
    // |−5 + 1.25 t| < 2.4 ⇔ t > 2.08 s: first grid time 2.1 s
    close(a.pairs[0].window_start_s, 2.1);
}

#[test]
fn typed_errors_for_bad_merges() {
    let m1 = veh("m1", 20.0, 260.0, 25.0, 0.0);
    // paths never meet: the ramp stays 10 m to the right
    let far = veh("r", 20.0, 200.0, 25.0, -10.0);
    let e = analyze_merge(&far, std::slice::from_ref(&m1), &GEO, &RULE, 0.1).unwrap_err();
    assert_eq!(
        e,
        MergeError::PathsNeverMeet {
            ramp: "r".into(),
            mainline: "m1".into()
        }
    );
    // no time overlap
    let mut late = veh("r", 20.0, 200.0, 25.0, 0.0);
    late.track = late.track.delayed(100.0);
    assert!(matches!(
        analyze_merge(&late, std::slice::from_ref(&m1), &GEO, &RULE, 0.1),
        Err(MergeError::NoTimeOverlap { .. })
    ));
    // merge station off the road
    let ramp = veh("r", 20.0, 200.0, 25.0, 0.0);
    let geo = MergeGeometry {
        merge_station_m: 1200.0,
        ..GEO
    };
    let e = analyze_merge(&ramp, std::slice::from_ref(&m1), &geo, &RULE, 0.1).unwrap_err();
    assert_eq!(
        e.to_string(),
        "merge station 1200 m is off the road (stations 0 .. 1000 m)"
    );
    // a ramp vehicle that stops short of the merge station
    let short = veh("r", 2.0, 200.0, 25.0, 0.0);
    assert!(matches!(
        analyze_merge(&short, std::slice::from_ref(&m1), &GEO, &RULE, 0.1),
        Err(MergeError::MissesMergeStation { .. })
    ));
    // negative envelope
    let mut bad = veh("r", 20.0, 200.0, 25.0, 0.0);
    bad.spec.envelope.max_lead_m = -1.0;
    assert!(matches!(
        analyze_merge(&bad, std::slice::from_ref(&m1), &GEO, &RULE, 0.1),
        Err(MergeError::InvalidValue {
            field: "max_lead_m",
            ..
        })
    ));
    // duplicate ids
    let dup = veh("m1", 20.0, 200.0, 25.0, 0.0);
    assert_eq!(
        analyze_merge(&dup, &[m1], &GEO, &RULE, 0.1).unwrap_err(),
        MergeError::DuplicateId("m1".into())
    );
}

/// A truck ahead, the ramp car, a faster car behind; different lengths, widths and envelopes on
/// every vehicle; the RSS rule for connected vehicles (ρ 0.3 s, a_accel 1.5, b_min 4, b_max 8
/// m/s²). Every number below is worked by hand from the model's definitions (gap = leader's
/// rear − follower's front; required = lag(leader) + lead(follower) + spacing; worst case =
/// leader late by its lag, follower early by its lead, planned speeds), not from the code.
///
/// Vehicles (front station s(t) = s₀ + v t, all in the lane centre, plans over 0..10 s):
///
/// | id | length | width | lead / lag / lateral | s₀ | v |
/// |---|---|---|---|---|---|
/// | m1 (truck) | 12 m | 2.5 m | 0.4 / 1.5 / 0.2 m | 399 m | 20 m/s |
/// | r (ramp) | 4.5 m | 1.8 m | 0.8 / 0.6 / 0.1 m | 300 m | 25 m/s |
/// | m2 | 4.8 m | 1.9 m | 1.2 / 0.3 / 0.15 m | 150 m | 28 m/s |
///
/// Merge station 400 m: r passes it at (400 − 300)/25 = 4 s, when m1 is at 399 + 80 = 479 m
/// (ahead) and m2 at 150 + 112 = 262 m (behind).
///
/// **m1 → r** (r follows), at t = 4 s:
/// - RSS(v_r = 25, v_f = 20) = 25·0.3 + ½·1.5·0.3² + (25 + 0.3·1.5)²/(2·4) − 20²/(2·8)
///   = 7.5 + 0.0675 + 647.7025/8 − 25 = 7.5 + 0.0675 + 80.9628125 − 25 = 63.5303125 m;
/// - required = 1.5 + 0.8 + 63.5303125 = 65.8303125 m = 65.8303125/25 = 2.6332125 s;
/// - planned gap = 479 − 12 − 400 = 67 m, worst = 67 − 1.5 − 0.8 = 64.7 m, margin = 1.1696875 m;
/// - closing 25 − 20 = 5 m/s: TTC 67/5 = 13.4 s, worst 64.7/5 = 12.94 s; DRAC 5²/(2·67)
///   = 25/134, worst 25/129.4;
/// - headway: m1's front passes 400 m at (400 − 399)/20 = 0.05 s → 4 − 0.05 = 3.95 s; worst:
///   r early by its lead reaches 400 m when its plan is at 400 − 0.8 = 399.2 m, t = 99.2/25 =
///   3.968 s; m1 late by its lag reaches 400 m when its plan is at 401.5 m, t = 2.5/20 =
///   0.125 s → 3.843 s;
/// - PET: m1's rear (s − 12) leaves 400 m at 13/20 = 0.65 s → 4 − 0.65 = 3.35 s; worst, m1's
///   rear late by 1.5 m: 3.968 − (400 + 1.5 + 12 − 399)/20 = 3.968 − 0.725 = 3.243 s;
/// - over the plans the gap is 399 + 20t − 12 − (300 + 25t) = 87 − 5t against a constant
///   65.8303125 m (constant speeds): margin 21.1696875 − 5t < 0 for t > 4.2339375 s → the
///   violation runs from the 4.3 s grid instant to the end, 10 s, where the margin is
///   21.1696875 − 50 = −28.8303125 m and the gap 37 m. Safe at the merge point, unsafe 0.24 s
///   later: the pair is unsafe;
/// - capacity 3600·25/(12 + 65.8303125) veh/h, with perfect tracking 3600·25/(12 + 63.5303125).
///
/// **r → m2** (m2 follows): m2 passes 400 m at 250/28 = 8.928571… s, when r is at
/// 300 + 25·250/28 = 523.2142857… m:
/// - RSS(28, 25) = 8.4 + 0.0675 + 28.45²/8 − 25²/16 = 8.4 + 0.0675 + 101.1753125 − 39.0625
///   = 70.5803125 m; required = 0.6 + 1.2 + 70.5803125 = 72.3803125 m;
/// - planned gap = 523.2142857 − 4.5 − 400 = 118.7142857 m (= 250·25/28 − 104.5), worst
///   − 1.8 m; margin 46.3339732 m; over the plans 145.5 − 3t, smallest at 10 s: 115.5 −
///   72.3803125 = 43.1196875 m;
/// - closing 3 m/s: TTC gap/3, DRAC 9/(2·gap);
/// - headway 250/28 − 4; worst 248.8/28 − 100.6/25; PET 250/28 − 104.5/25; worst PET
///   248.8/28 − 105.1/25.
#[test]
fn truck_ramp_car_under_rss_worked_by_hand() {
    let spec = |length_m, width_m, lead, lag, lat| VehicleSpec {
        length_m,
        width_m,
        envelope: Envelope {
            max_lead_m: lead,
            max_lag_m: lag,
            max_lateral_m: lat,
        },
    };
    let mk = |id: &str, s: VehicleSpec, s0: f64, v: f64| PlannedVehicle {
        id: id.into(),
        spec: s,
        track: LaneTrack::constant_speed(id, 0.0, 10.0, 0.1, s0, v, 0.0).unwrap(),
    };
    let m1 = mk("m1", spec(12.0, 2.5, 0.4, 1.5, 0.2), 399.0, 20.0);
    let r = mk("r", spec(4.5, 1.8, 0.8, 0.6, 0.1), 300.0, 25.0);
    let m2 = mk("m2", spec(4.8, 1.9, 1.2, 0.3, 0.15), 150.0, 28.0);
    let geo = MergeGeometry {
        merge_station_m: 400.0,
        road_start_m: 0.0,
        road_end_m: 1000.0,
    };
    let rule = SpacingRule::Rss(RssParams::CONNECTED);
    let a = analyze_merge(&r, &[m2, m1], &geo, &rule, 0.1).unwrap();
    close(a.ramp_merge_time_s, 4.0);
    assert_eq!(a.pairs.len(), 2);
    assert!(!a.safe);

    let p = &a.pairs[0];
    assert_eq!(
        (p.side, p.leader.as_str(), p.follower.as_str()),
        (PairSide::Ahead, "m1", "r")
    );
    close(p.merge_time_s, 4.0);
    close(p.spacing_m, 63.530_312_5);
    close(p.required_gap_m, 65.830_312_5);
    some_close(p.required_gap_s, 2.633_212_5);
    close(p.planned_gap_m, 67.0);
    close(p.worst_gap_m, 64.7);
    close(p.margin_m, 1.169_687_5);
    some_close(p.ttc_s, 13.4);
    some_close(p.worst_ttc_s, 12.94);
    some_close(p.drac_mps2, 25.0 / 134.0);
    some_close(p.worst_drac_mps2, 25.0 / 129.4);
    some_close(p.headway_s, 3.95);
    some_close(p.worst_headway_s, 3.843);
    some_close(p.pet_s, 3.35);
    some_close(p.worst_pet_s, 3.243);
    close(p.window_start_s, 0.0);
    close(p.window_end_s, 10.0);
    close(p.min_gap_m, 37.0);
    close(p.min_worst_gap_m, 37.0 - 2.3);
    close(p.min_margin_m, -28.830_312_5);
    close(p.min_margin_time_s, 10.0);
    assert!(!p.safe);
    assert_eq!(p.violations_s.len(), 1);
    close(p.violations_s[0][0], 4.3);
    close(p.violations_s[0][1], 10.0);
    close(p.capacity_veh_h, 90_000.0 / 77.830_312_5);
    close(p.capacity_no_error_veh_h, 90_000.0 / 75.530_312_5);

    let q = &a.pairs[1];
    assert_eq!(
        (q.side, q.leader.as_str(), q.follower.as_str()),
        (PairSide::Behind, "r", "m2")
    );
    let t_mp = 250.0 / 28.0;
    close(q.merge_time_s, t_mp);
    close(q.spacing_m, 70.580_312_5);
    close(q.required_gap_m, 72.380_312_5);
    let gap = 250.0 * 25.0 / 28.0 - 104.5;
    close(q.planned_gap_m, gap);
    close(q.worst_gap_m, gap - 1.8);
    close(q.margin_m, gap - 72.380_312_5);
    some_close(q.ttc_s, gap / 3.0);
    some_close(q.worst_ttc_s, (gap - 1.8) / 3.0);
    some_close(q.drac_mps2, 9.0 / (2.0 * gap));
    some_close(q.headway_s, t_mp - 4.0);
    some_close(q.worst_headway_s, 248.8 / 28.0 - 100.6 / 25.0);
    some_close(q.pet_s, t_mp - 104.5 / 25.0);
    some_close(q.worst_pet_s, 248.8 / 28.0 - 105.1 / 25.0);
    close(q.min_gap_m, 115.5);
    close(q.min_margin_m, 43.119_687_5);
    close(q.min_margin_time_s, 10.0);
    assert!(q.safe && q.violations_s.is_empty());
    close(q.capacity_veh_h, 3600.0 * 28.0 / (4.5 + 72.380_312_5));
    // the merge's capacity is the smaller of the two pairs'
    close(a.capacity_veh_h.unwrap(), 90_000.0 / 77.830_312_5);
}

fn slot_settings(priority: Priority) -> SlotSettings {
    SlotSettings {
        priority,
        spacing: SpacingRule::TimeGap {
            time_gap_s: 1.0,
            standstill_m: 2.0,
        },
        merge_speed_mps: 25.0,
        accel_max_mps2: 2.0,
        jerk_max_mps3: 1.5,
        speed_min_mps: 5.0,
        speed_max_mps: 33.0,
        horizon_s: 30.0,
        search_step_s: 0.1,
        dt_s: 0.1,
        ramp_offset_m: -3.5,
        taper_length_m: 0.0,
        after_merge_s: 5.0,
    }
}

const CAR: VehicleSpec = VehicleSpec {
    length_m: 4.8,
    width_m: 1.9,
    envelope: Envelope {
        max_lead_m: 0.5,
        max_lag_m: 1.0,
        max_lateral_m: 0.1,
    },
};

fn schedule(times: &[f64]) -> Vec<PlannedVehicle> {
    times
        .iter()
        .enumerate()
        .map(|(i, &t)| {
            ScheduledArrival {
                id: format!("m{i}"),
                spec: CAR,
                t_s: t,
                v_mps: 25.0,
            }
            .to_planned(500.0, -10.0, 60.0, 0.1)
            .unwrap()
        })
        .collect()
}

fn ramp_arrival() -> RampArrival {
    RampArrival {
        id: "r".into(),
        spec: CAR,
        t_s: -10.0,
        distance_to_merge_m: 500.0,
        v_mps: 25.0,
    }
}

const GEO2: MergeGeometry = MergeGeometry {
    merge_station_m: 500.0,
    road_start_m: 0.0,
    road_end_m: 3000.0,
};

#[test]
fn mainline_priority_takes_the_first_gap_that_fits_within_limits() {
    // m0 at 10 s, m1 1.5 s later (no room between), m2 at 20 s. Required gaps 1 + 0.5 + 27 =
    // 28.5 m → the ramp must pass 500 m at least (4.8 + 28.5)/25 = 1.332 s after m1.
    let main = schedule(&[10.0, 11.5, 20.0]);
    let mut s = slot_settings(Priority::Mainline);
    s.speed_max_mps = 26.0; // too slow to get ahead of m0
    let SlotOutcome::Planned(plan) = plan_merge(&ramp_arrival(), &main, &GEO2, &s).unwrap() else {
        panic!("expected a slot")
    };
    let earliest = 11.5 + 33.3 / 25.0;
    assert!(
        plan.merge_time_s >= earliest - 1e-6,
        "{}",
        plan.merge_time_s
    );
    assert!(
        plan.merge_time_s <= earliest + 0.1 + 1e-6,
        "{}",
        plan.merge_time_s
    );
    assert!(plan.analysis.safe);
    let leaders: Vec<_> = plan
        .analysis
        .pairs
        .iter()
        .map(|p| p.leader.as_str())
        .collect();
    assert_eq!(leaders, ["m1", "r"]);
    // the profile reaches the merge point at the merge time with the merge speed, within limits
    let end = plan.profile.state_at(plan.merge_time_s);
    assert!((end.s - 500.0).abs() < 1e-6, "{}", end.s);
    assert!((end.v - 25.0).abs() < 1e-9 && end.a.abs() < 1e-9);
    let mut k = 0;
    while f64::from(k) * 0.01 <= plan.merge_time_s + 10.0 {
        let p = plan.profile.state_at(f64::from(k) * 0.01 - 10.0);
        assert!(p.a.abs() <= 2.0 + 1e-9 && p.j.abs() <= 1.5 + 1e-9);
        assert!(p.v >= 5.0 - 1e-9 && p.v <= 26.0 + 1e-9);
        k += 1;
    }
    assert!(plan.delays_s.iter().all(|d| d.1 == 0.0));
}

#[test]
fn dense_mainline_has_no_safe_slot_within_the_horizon() {
    let times: Vec<f64> = (0..40).map(|k| f64::from(k) * 1.5).collect();
    let main = schedule(&times);
    let mut s = slot_settings(Priority::Mainline);
    s.horizon_s = 40.0;
    s.search_step_s = 0.5;
    let out = plan_merge(&ramp_arrival(), &main, &GEO2, &s).unwrap();
    let SlotOutcome::NoSafeSlot {
        horizon_s,
        earliest_reachable_s,
        candidates,
    } = out
    else {
        panic!("expected no slot")
    };
    assert_eq!(horizon_s, 40.0);
    assert!(earliest_reachable_s.unwrap() < 10.0 && candidates > 10);
}

#[test]
fn ramp_priority_delays_the_conflicting_mainline_vehicles() {
    // the ramp keeps 25 m/s and passes 500 m at 10 s, exactly when m0 does: m0 and everyone
    // behind it are delayed until m0 is 1.332 s behind → 1.4 s on the 0.1 s grid
    let main = schedule(&[10.0, 11.5, 20.0]);
    let s = slot_settings(Priority::Ramp);
    let SlotOutcome::Planned(plan) = plan_merge(&ramp_arrival(), &main, &GEO2, &s).unwrap() else {
        panic!("expected a slot")
    };
    assert!((plan.merge_time_s - 10.0).abs() < 1e-9);
    assert!((plan.cruise_speed_mps - 25.0).abs() < 1e-12);
    for (id, d) in &plan.delays_s {
        assert!((d - 1.4).abs() < 1e-9, "{id}: {d}");
    }
    assert!(plan.analysis.safe);
    assert_eq!(plan.analysis.pairs.len(), 1);
    assert_eq!(plan.analysis.pairs[0].follower, "m0");
}

#[test]
fn planning_rejects_a_merge_station_off_the_road() {
    let geo = MergeGeometry {
        merge_station_m: -5.0,
        ..GEO2
    };
    assert!(matches!(
        plan_merge(
            &ramp_arrival(),
            &schedule(&[10.0]),
            &geo,
            &slot_settings(Priority::Mainline)
        ),
        Err(MergeError::MergeStationOffRoad { .. })
    ));
}

mod invariants {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        /// For constant-speed pairs in one lane: the smallest margin over the window is never
        /// above the margin at the merge point, and enlarging an envelope never increases the
        /// smallest margin nor the capacity. (The gap and margin formulas themselves are checked
        /// against hand-worked numbers above, not restated here.)
        #[test]
        fn larger_envelopes_never_help(gap0 in 10.0..120.0f64, v in 5.0..35.0f64, dv in -3.0..3.0f64,
                           lead in 0.0..3.0f64, lag in 0.0..3.0f64, extra in 0.0..2.0f64) {
            let spec = |lead: f64, lag: f64| VehicleSpec { length_m: 5.0, width_m: 2.0,
                envelope: Envelope { max_lead_m: lead, max_lag_m: lag, max_lateral_m: 0.1 } };
            let leader = PlannedVehicle { id: "m".into(), spec: spec(lead, lag),
                track: LaneTrack::constant_speed("m", 0.0, 10.0, 0.5, 200.0 + gap0 + 5.0, v + dv, 0.0).unwrap() };
            let ramp = PlannedVehicle { id: "r".into(), spec: spec(lead, lag),
                track: LaneTrack::constant_speed("r", 0.0, 10.0, 0.5, 200.0, v, 0.0).unwrap() };
            let geo = MergeGeometry { merge_station_m: 210.0, road_start_m: 0.0, road_end_m: 2000.0 };
            let a = analyze_merge(&ramp, std::slice::from_ref(&leader), &geo, &RULE, 0.5).unwrap();
            let p = &a.pairs[0];
            prop_assert!(p.min_margin_m <= p.margin_m + 1e-9);
            let mut bigger = leader.clone();
            bigger.spec.envelope.max_lag_m += extra;
            let b = analyze_merge(&ramp, &[bigger], &geo, &RULE, 0.5).unwrap();
            prop_assert!(b.pairs[0].min_margin_m <= p.min_margin_m + 1e-9);
            prop_assert!(b.pairs[0].capacity_veh_h <= p.capacity_veh_h + 1e-9);
        }

        /// The RSS distance never decreases with the rear speed nor increases with the front speed.
        #[test]
        fn rss_monotone(vr in 0.0..40.0f64, vf in 0.0..40.0f64, d in 0.0..5.0f64) {
            let p = RssParams::AD_RSS_LIB;
            prop_assert!(p.safe_distance_m(vr + d, vf) >= p.safe_distance_m(vr, vf) - 1e-12);
            prop_assert!(p.safe_distance_m(vr, vf + d) <= p.safe_distance_m(vr, vf) + 1e-12);
        }
    }
}

#[test]
fn closed_loop_verification_on_a_straight_lane() {
    use sttrack::closed_loop::SimSettings;
    use sttrack::control::ControllerConfig;
    use sttrack::road::{Alignment, ElementSpec};
    use sttrack::trajectory::{Sample, Trajectory};
    use sttrack::vehicle::VehicleParams;
    let road =
        Alignment::from_elements(0.0, 0.0, 0.0, 0.0, &[ElementSpec::Line { length: 2000.0 }])
            .unwrap();
    let mk = |id: &str, s0: f64| {
        let track = LaneTrack::constant_speed(id, 0.0, 12.0, 0.05, s0, 25.0, 0.0).unwrap();
        let samples: Vec<Sample> = track
            .samples()
            .iter()
            .map(|p| Sample::new(p.t, p.s, 0.0, p.v, 0.0))
            .collect();
        let target = Trajectory::new(sttrack::Timestamp(0), samples).unwrap();
        (
            PlannedVehicle {
                id: id.into(),
                spec: CAR,
                track,
            },
            target,
        )
    };
    let (rp, rt) = mk("r", 100.0);
    let (mp, mt) = mk("m", 150.0);
    let settings = MergeSimSettings {
        vehicle: VehicleParams::default(),
        controller: ControllerConfig::named("paper").unwrap(),
        sim: SimSettings {
            dt_s: 0.02,
            ..SimSettings::default()
        },
        seeds: vec![0, 1],
        initial_station_spread_m: 0.3,
        initial_speed_spread_mps: 0.0,
        geometry: MergeGeometry {
            merge_station_m: 200.0,
            road_start_m: 0.0,
            road_end_m: 2000.0,
        },
        spacing: SpacingRule::TimeGap {
            time_gap_s: 1.0,
            standstill_m: 2.0,
        },
        dt_s: 0.05,
    };
    let runs = simulate_merge(
        SimVehicle {
            plan: &rp,
            target: &rt,
            path: &road,
        },
        &[SimVehicle {
            plan: &mp,
            target: &mt,
            path: &road,
        }],
        &settings,
    )
    .unwrap();
    assert_eq!(runs.len(), 2);
    for r in &runs {
        let a = r.measured.as_ref().unwrap();
        let p = &a.pairs[0];
        // planned gap 50 − 4.8 = 45.2 m. Envelope consistency (independent of the numbers):
        // the measured gap can only shrink by the leader's measured lag plus the follower's
        // measured lead, so min gap ≥ 45.2 − lag(m) − lead(r) (the tube model of the merge)
        let env = |id: &str| r.envelopes.iter().find(|(v, _)| v == id).unwrap().1;
        let (em, er) = (env("m"), env("r"));
        assert!(
            p.min_gap_m >= 45.2 - em.max_lag_m - er.max_lead_m - 1e-9,
            "{} vs {em:?} {er:?}",
            p.min_gap_m
        );
        // change detector: 45.016 / 45.019 m for seeds 0 / 1, measured with this code (±1 cm);
        // regression detectors: largest lag 0.493 m and lead 0.290 m (+3 %; the ±0.3 m initial
        // offsets plus the lag built while the speed integrator takes up the drag); no
        // lateral error on a straight lane
        assert!((p.min_gap_m - 45.017).abs() < 0.01, "{}", p.min_gap_m);
        for (_, e) in &r.envelopes {
            assert!(
                e.max_lead_m <= 0.290 * 1.03 && e.max_lag_m <= 0.493 * 1.03,
                "{e:?}"
            );
            assert!(e.max_lateral_m < 1e-9, "{e:?}");
        }
        assert!(!r.violated());
        // the lead the start forces: without a speed offset the drawn station offset itself
        // (|·| ≤ 0.3 m), and never above what was measured
        assert_eq!(r.forced_leads.len(), 2);
        for (id, f) in &r.forced_leads {
            let e = env(id);
            assert!(
                f.abs() <= 0.3 && *f <= e.max_lead_m + 1e-9,
                "{id}: {f} vs {e:?}"
            );
        }
    }
    // the two seeds draw different initial offsets
    assert_ne!(runs[0].envelopes, runs[1].envelopes);
}
