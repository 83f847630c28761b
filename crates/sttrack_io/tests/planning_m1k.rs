//! Planning on the real M1K expressway stretch of the `highway100` scenario.

use sttrack::planning::{self, PlanSettings, Sampling, SpeedProfile};
use sttrack::road::{Alignment, ReferencePath};
use sttrack_io::scenario::ScenarioSource;

fn m1k_stretch() -> Alignment {
    ScenarioSource::open("highway100")
        .unwrap()
        .parse()
        .unwrap()
        .load_road(None)
        .unwrap()
}

/// Time to drive `length` m from rest to rest — accelerate at `a` up to `v`, cruise, brake at
/// `d` as late as possible — by explicit time stepping of a point mass (independent of the
/// planner's station grid and its closed-form cells).
fn simulate(length: f64, v_des: f64, a: f64, d: f64, dt: f64) -> f64 {
    let (mut s, mut v, mut k) = (0.0f64, 0.0f64, 0u64);
    let mut braking = false;
    loop {
        if !braking && v * v / (2.0 * d) >= length - s {
            braking = true;
        }
        let acc = if braking {
            -d
        } else if v < v_des {
            a.min((v_des - v) / dt)
        } else {
            0.0
        };
        let v_next = v + acc * dt;
        if braking && v_next <= 0.0 {
            // final partial step to rest
            return k as f64 * dt + v / d;
        }
        s += v * dt + 0.5 * acc * dt * dt;
        v = v_next;
        k += 1;
    }
}

#[test]
fn m1k_stretch_is_the_paper_length_with_the_1255_m_curve() {
    let road = m1k_stretch();
    assert!((road.length() - 1594.433).abs() < 1e-6, "{}", road.length());
    assert_eq!(road.start_station(), 5000.0);
    // the circular part: κ = −1/1255 (a right turn) between HY K5+640.501 and YH K6+187.274
    for s in [5650.0, 5900.0, 6180.0] {
        assert!((road.pose_at(s).curvature + 1.0 / 1255.0).abs() < 1e-9);
    }
    assert!(road.pose_at(5400.0).curvature.abs() < 1e-12);
    // halfway along the first spiral the curvature is half the arc's
    let k = road.pose_at(5440.501 + 100.0).curvature;
    assert!((k + 0.5 / 1255.0).abs() < 1e-6, "{k}");
}

#[test]
fn planned_time_matches_independent_integration() {
    let road = m1k_stretch();
    let v = 100.0 / 3.6;
    let st = PlanSettings {
        desired_speed: v,
        max_accel: 1.0,
        max_decel: 0.8,
        max_jerk: None,
        max_lateral_accel: Some(2.0), // 27.8²/1255 = 0.61 m/s²: the curve does not bind
        ..PlanSettings::default()
    };
    let p = SpeedProfile::plan(&road, &st).unwrap();
    let sim = simulate(road.length(), v, 1.0, 0.8, 1e-4);
    assert!(
        (p.duration() - sim).abs() < 2e-3,
        "planned {} s, simulated {sim} s",
        p.duration()
    );
    // and the closed form: v/a + v/d + (L − v²/2a − v²/2d)/v = 88.85 s
    let closed = v / 1.0 + v / 0.8 + (road.length() - v * v / 2.0 - v * v / 1.6) / v;
    assert!(
        (p.duration() - closed).abs() < 1e-3,
        "{} vs {closed}",
        p.duration()
    );
}

#[test]
fn highway_target_is_consistent_and_within_limits() {
    let src = ScenarioSource::open("highway100").unwrap();
    let sc = src.parse().unwrap();
    let (road, target) = sc.plan_target(None).unwrap();
    let settings = sc.profile.plan_settings();
    let s = target.samples();
    // distance = ∫ v dt (trapezoid on the 0.01 s samples)
    let dist: f64 = s
        .windows(2)
        .map(|w| 0.5 * (w[0].v + w[1].v) * (w[1].t - w[0].t))
        .sum();
    assert!(
        ((dist - road.length()) / road.length()).abs() < 1e-6,
        "{dist}"
    );
    // positions are the alignment's at each station: no drift
    for x in s.iter().step_by(97) {
        let p = road.pose_at(x.s.unwrap());
        assert_eq!((x.x, x.y), (p.x, p.y));
    }
    // limits, except speed and lateral acceleration by the stated 2 %
    for x in s {
        assert!(x.v <= settings.desired_speed * 1.02 + 1e-9);
        let a = x.accel.unwrap();
        assert!(a <= settings.max_accel + 1e-9 && a >= -settings.max_decel - 1e-9);
    }
    // sampled every 0.01 s exactly (k·dt), plus the end point
    assert_eq!(s[7000].t, 70.0);
    assert!(s.len() > 9000);
    // same seed → same bytes, from another thread too
    let again = std::thread::spawn(move || {
        let sc = ScenarioSource::open("highway100").unwrap().parse().unwrap();
        sc.plan_target(None).unwrap().1
    })
    .join()
    .unwrap();
    assert_eq!(target, again);
    // the 1 m spacing form of the same plan has one sample per station metre
    let spaced = planning::plan(&road, &settings, Sampling::Distance { spacing: 1.0 }).unwrap();
    assert_eq!(spaced.len(), 1596);
    assert_eq!(spaced.samples()[1000].s, Some(6000.0));
}
