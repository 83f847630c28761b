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
        /// For constant-speed pairs in one lane: worst = planned − lag − lead, margin = planned −
        /// required, and enlarging an envelope never increases the margin.
        #[test]
        fn gap_bookkeeping(gap0 in 10.0..120.0f64, v in 5.0..35.0f64, dv in -3.0..3.0f64,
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
            prop_assert!((p.worst_gap_m - (p.planned_gap_m - lag - lead)).abs() < 1e-9);
            prop_assert!((p.margin_m - (p.planned_gap_m - p.required_gap_m)).abs() < 1e-9);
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
        // planned gap 50 − 4.8 = 45.2 m; each vehicle starts up to 0.3 m off its plan and
        // overshoots a little while it settles
        assert!((p.min_gap_m - 45.2).abs() < 0.7, "{}", p.min_gap_m);
        for (_, e) in &r.envelopes {
            assert!(
                e.max_lead_m <= 0.6 && e.max_lag_m <= 0.6 && e.max_lateral_m < 0.05,
                "{e:?}"
            );
        }
        assert!(!r.violated());
    }
    // the two seeds draw different initial offsets
    assert_ne!(runs[0].envelopes, runs[1].envelopes);
}
