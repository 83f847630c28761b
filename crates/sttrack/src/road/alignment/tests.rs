use super::*;
use crate::road::{LateralOffset, ReferencePath};

fn test_road() -> Alignment {
    Alignment::from_elements(
        10.0,
        20.0,
        0.3,
        5000.0,
        &[
            ElementSpec::Line { length: 100.0 },
            ElementSpec::Clothoid {
                length: 60.0,
                curvature_start: 0.0,
                curvature_end: 1.0 / 150.0,
            },
            ElementSpec::Arc {
                length: 200.0,
                curvature: 1.0 / 150.0,
            },
            ElementSpec::Clothoid {
                length: 80.0,
                curvature_start: 1.0 / 150.0,
                curvature_end: -1.0 / 300.0,
            },
            ElementSpec::Arc {
                length: 100.0,
                curvature: -1.0 / 300.0,
            },
        ],
    )
    .unwrap()
}

#[test]
fn stations_and_round_trip() {
    let a = test_road();
    assert_eq!(a.start_station(), 5000.0);
    assert!((a.length() - 540.0).abs() < 1e-12);
    for i in 0..=540 {
        let s = 5000.0 + i as f64;
        let p = a.pose_at(s);
        let (sn, cs) = p.heading.sin_cos();
        for off in [-3.0, 0.0, 2.5] {
            let (x, y) = (p.x - off * sn, p.y + off * cs);
            let q = a.project(x, y, None).unwrap();
            assert!((q.pose.s - s).abs() < 1e-7, "{s} {off} {}", q.pose.s);
            assert!((q.offset - off).abs() < 1e-7);
            let q2 = a.project(x, y, Some(s - 3.0)).unwrap();
            assert!((q2.pose.s - s).abs() < 1e-7);
        }
    }
    assert!(a.project(0.0, 0.0, None).is_none());
}

#[test]
fn is_shareable() {
    fn check<T: Clone + Send + Sync + std::fmt::Debug + 'static>() {}
    check::<Alignment>();
    let a = test_road();
    assert_eq!(
        a.reversed(0.0).offset(LateralOffset::constant(1.0), 0.0),
        Err(AlignmentError::OffsetOfComposite)
    );
}

#[test]
fn tight_curves_and_joins() {
    // a hairpin: line, R 5 m half circle without spirals, line back, R 8 m the other way
    let a = Alignment::from_elements(
        0.0,
        0.0,
        0.0,
        0.0,
        &[
            ElementSpec::Line { length: 20.0 },
            ElementSpec::Arc {
                length: std::f64::consts::PI * 5.0,
                curvature: 0.2,
            },
            ElementSpec::Line { length: 20.0 },
            ElementSpec::Arc {
                length: std::f64::consts::PI * 8.0,
                curvature: -0.125,
            },
        ],
    )
    .unwrap();
    let mut s = 0.05;
    while s < a.length() - 0.05 {
        let p = a.pose_at(s);
        let r = 1.0 / p.curvature.abs().max(1e-9);
        for off in [-4.0, -1.0, 0.0, 1.0, 4.0] {
            // the other straight of the hairpin is 10 m away: stay nearer than 5 m
            if p.curvature != 0.0 && off * p.curvature.signum() >= r - 0.5 {
                continue;
            }
            let (sn, cs) = p.heading.sin_cos();
            let (x, y) = (p.x - off * sn, p.y + off * cs);
            for hint in [None, Some(s - 0.3), Some(s + 2.0)] {
                let q = a.project(x, y, hint).unwrap();
                assert!(
                    (q.pose.s - s).abs() < 1e-7 && (q.offset - off).abs() < 1e-7,
                    "s {s} off {off} hint {hint:?}: {q:?}"
                );
            }
        }
        s += 0.37;
    }
}

#[test]
fn sub_keeps_stations() {
    let a = test_road();
    let b = a.sub(5050.0, 5300.0).unwrap();
    assert_eq!(b.start_station(), 5050.0);
    assert!((b.length() - 250.0).abs() < 1e-12);
    for s in [5050.0, 5123.4, 5299.0] {
        let (p, q) = (a.pose_at(s), b.pose_at(s));
        assert!((p.x - q.x).abs() < 1e-12 && (p.heading - q.heading).abs() < 1e-12);
    }
    assert_eq!(b.boundaries(), vec![5050.0, 5100.0, 5160.0, 5300.0]);
    assert!(a.sub(4000.0, 5100.0).is_err());
}

#[test]
fn offset_circle_has_scaled_length() {
    let r = 100.0;
    let c = Alignment::from_elements(
        0.0,
        0.0,
        0.0,
        0.0,
        &[ElementSpec::Arc {
            length: 2.0 * std::f64::consts::PI * r,
            curvature: 1.0 / r,
        }],
    )
    .unwrap();
    let lane = c.offset(LateralOffset::constant(-3.5), 0.0).unwrap();
    let expect = 2.0 * std::f64::consts::PI * (r + 3.5);
    assert!((lane.length() - expect).abs() < 1e-9);
    let p = lane.pose_at(0.25 * expect);
    assert!((p.curvature - 1.0 / (r + 3.5)).abs() < 1e-12);
    assert!((p.x - (r + 3.5)).abs() < 1e-9 && (p.y - r).abs() < 1e-9);
    // reversed: same points, opposite heading, negative curvature
    let rev = lane.reversed(0.0);
    let q = rev.pose_at(0.75 * expect);
    assert!((q.x - p.x).abs() < 1e-9 && (q.y - p.y).abs() < 1e-9);
    assert!((q.curvature + 1.0 / (r + 3.5)).abs() < 1e-12);
    assert!(
        (crate::angle::wrap_pi(q.heading - p.heading).abs() - std::f64::consts::PI).abs() < 1e-9
    );
    let pr = rev.project(p.x - 0.2, p.y, None).unwrap();
    assert!((pr.pose.s - 0.75 * expect).abs() < 1e-6);
}

#[test]
fn sub_of_lanes_and_reversed_pieces() {
    let a = test_road();
    let lane = a.offset(LateralOffset::constant(-3.5), 0.0).unwrap();
    let rev = lane.reversed(100.0);
    for road in [&lane, &rev] {
        let (s0, s1) = (road.start_station() + 37.0, road.end_station() - 55.5);
        let part = road.sub(s0, s1).unwrap();
        assert!((part.start_station() - s0).abs() < 1e-12);
        assert!(
            (part.length() - (s1 - s0)).abs() < 1e-9,
            "{}",
            part.length()
        );
        for k in 0..=20 {
            let s = s0 + (s1 - s0) * k as f64 / 20.0;
            let (p, q) = (road.pose_at(s), part.pose_at(s));
            assert!((p.x - q.x).hypot(p.y - q.y) < 1e-9, "{s}");
            assert!(crate::angle::wrap_pi(p.heading - q.heading).abs() < 1e-12);
            assert!((p.curvature - q.curvature).abs() < 1e-12);
        }
    }
}

#[test]
fn concat_and_reverse() {
    let a = test_road();
    let end = a.pose_at(a.end_station());
    let b = Alignment::from_elements(
        end.x,
        end.y,
        end.heading,
        0.0,
        &[ElementSpec::Line { length: 50.0 }],
    )
    .unwrap();
    let ab = Alignment::concat(&[a.clone(), b], 0.0).unwrap();
    assert!((ab.length() - 590.0).abs() < 1e-12);
    let p = ab.pose_at(565.0);
    let q = ab.project(p.x, p.y, None).unwrap();
    assert!((q.pose.s - 565.0).abs() < 1e-8);
    let r = a.reversed(0.0);
    let pa = a.pose_at(5100.0);
    let pr = r.pose_at(440.0);
    assert!((pa.x - pr.x).abs() < 1e-10 && (pa.y - pr.y).abs() < 1e-10);
}

#[test]
fn spec_from_toml_like_json() {
    let s: ElementSpec = serde_json::from_str(
        r#"{"kind":"clothoid","length":10,"curvature_start":0,"curvature_end":0.1}"#,
    )
    .unwrap();
    assert_eq!(
        s,
        ElementSpec::Clothoid {
            length: 10.0,
            curvature_start: 0.0,
            curvature_end: 0.1
        }
    );
    assert!(
        serde_json::from_str::<ElementSpec>(r#"{"kind":"line","length":10,"radius":3}"#).is_err()
    );
}

#[test]
fn joints_measure_gap_and_kink() {
    // a 10 m line east from the origin, then one starting 20 mm north of its end turned 1° left,
    // then one continuing that exactly
    let line = |x: f64, y: f64, h: f64| {
        Alignment::from_elements(x, y, h, 0.0, &[ElementSpec::Line { length: 10.0 }]).unwrap()
    };
    let h = 1f64.to_radians();
    let a = line(0.0, 0.0, 0.0);
    let b = line(10.0, 0.02, h);
    let c = line(10.0 + 10.0 * h.cos(), 0.02 + 10.0 * h.sin(), h);
    let j = Alignment::joints(&[a, b, c]);
    assert_eq!(j.len(), 2);
    assert_eq!(j[0].index, 0);
    assert!((j[0].gap_m - 0.02).abs() < 1e-12, "{}", j[0].gap_m);
    assert!((j[0].kink_rad - h).abs() < 1e-12);
    assert!(j[0].worth_reporting());
    assert!(j[1].gap_m < 1e-12 && j[1].kink_rad.abs() < 1e-12);
    assert!(!j[1].worth_reporting());
    // 0.9 mm and 0.09° stay below the report thresholds
    let small = Joint {
        index: 0,
        gap_m: 0.9e-3,
        kink_rad: 0.09f64.to_radians(),
    };
    assert!(!small.worth_reporting());
}

/// A 4 % climb from K1+000 on a left arc of radius 100 m: the reference line climbs at
/// 0.04; a lane centre 5 m to the left (inside the turn) covers 1 − κ·n = 0.95 m per metre of
/// reference line, so it climbs at 0.04/0.95; driven backwards, the grade is negative.
#[test]
fn grade_follows_lane_and_direction() {
    use crate::road::{CubicProfile, CubicRecord};
    let arc = Alignment::from_elements(
        0.0,
        0.0,
        0.0,
        1000.0,
        &[ElementSpec::Arc {
            length: 150.0,
            curvature: 0.01,
        }],
    )
    .unwrap();
    let profile = CubicProfile {
        records: vec![CubicRecord {
            s: 1000.0,
            a: 50.0,
            b: 0.04,
            c: 0.0,
            d: 0.0,
        }],
        factor: 1.0,
    };
    let road = arc.clone().with_elevation(profile.clone()).unwrap();
    assert!(road.has_elevation() && road.has_grade() && !arc.has_grade());
    assert!((road.grade_at(1075.0) - 0.04).abs() < 1e-9);
    assert!((road.elevation_at(1075.0).unwrap() - 53.0).abs() < 1e-9);
    assert_eq!(arc.elevation_at(1075.0), None);
    assert_eq!(arc.grade_at(1075.0), 0.0);
    let lane = road.offset(LateralOffset::constant(5.0), 0.0).unwrap();
    assert!((lane.length() - 0.95 * 150.0).abs() < 1e-6);
    assert!(
        (lane.grade_at(70.0) - 0.04 / 0.95).abs() < 1e-7,
        "{}",
        lane.grade_at(70.0)
    );
    // the lane's end lies at the reference line's end elevation
    assert!((lane.elevation_at(lane.end_station()).unwrap() - 56.0).abs() < 1e-6);
    let back = road.reversed(0.0);
    assert!((back.grade_at(20.0) + 0.04).abs() < 1e-9);
    assert!((back.elevation_at(0.0).unwrap() - 56.0).abs() < 1e-9);
    // a cut keeps the profile; an edited alignment takes none
    let cut = road.sub(1050.0, 1100.0).unwrap();
    assert!((cut.elevation_at(1050.0).unwrap() - 52.0).abs() < 1e-9);
    assert_eq!(
        lane.with_elevation(profile),
        Err(AlignmentError::ElevationOfComposite)
    );
}

/// The test road, its reversal, a lane offset from it, a cut, two laps and a cut at odd
/// stations forwards and reversed: the roads the look-ahead curvature tests walk.
fn curvature_test_roads() -> [Alignment; 7] {
    let a = test_road();
    // a cut at stations that are not round numbers, forwards and reversed to an odd start: the
    // station arithmetic rounds differently for each order of the same operations
    let odd = a.sub(5_033.333_333_3, 5_487.777_777_7).unwrap();
    [
        a.clone(),
        a.reversed(0.0),
        a.offset(LateralOffset::constant(-3.5), 0.0).unwrap(),
        a.sub(5050.0, 5400.0).unwrap(),
        a.laps(2).unwrap(),
        odd.reversed(1_234.567_89),
        odd,
    ]
}

/// `curvature_at` (the controller's look-ahead, without the position) is bit for bit the
/// curvature of `pose_at`, on the plain road, its reversal, a lane offset from it, a cut and
/// two laps, at every 0.37 m and beyond both ends.
#[test]
fn curvature_at_is_the_curvature_of_pose_at() {
    let roads = curvature_test_roads();
    for r in &roads {
        let (s0, l) = (r.start_station(), r.length());
        for i in -10..=((l / 0.37) as i64 + 10) {
            let s = s0 + 0.37 * i as f64;
            assert_eq!(
                r.curvature_at(s).to_bits(),
                r.pose_at(s).curvature.to_bits(),
                "s = {s}"
            );
        }
    }
}

/// `curvatures_at` (one walk over the look-ahead stations) is bit for bit `curvature_at` at
/// each station: windows of six increasing stations as the controller asks for them, the same
/// windows backwards, jumps across the whole road and walks over every element joint, on the
/// roads of `curvature_test_roads`.
#[test]
fn curvatures_at_walks_to_the_same_curvatures() {
    let roads = curvature_test_roads();
    for r in &roads {
        let (s0, l) = (r.start_station(), r.length());
        let mut windows: Vec<Vec<f64>> = (-10..=((l / 0.37) as i64 + 10))
            .map(|i| {
                let s = s0 + 0.37 * i as f64;
                (0..6).map(|k| s + 5.6 * k as f64).collect()
            })
            .collect();
        windows.extend(
            windows
                .clone()
                .into_iter()
                .map(|w| w.into_iter().rev().collect()),
        );
        windows.push(
            (0..40)
                .map(|k| s0 + l * ((k * 17) % 40) as f64 / 39.0)
                .collect(),
        );
        // every element joint of these roads is a multiple of 10 m from the start: walks
        // from 5 m before one to just short of, onto and just past it (the span shortcut
        // shortcut must hand over to the element beyond exactly there)
        let near = [
            -5.0, -1e-5, -2e-6, -1e-6, -5e-7, -1e-7, 0.0, 1e-7, 5e-7, 1e-6, 2e-6, 1e-5, 5.0,
        ];
        windows.extend((0..=(l / 10.0) as i64).map(|m| {
            near.iter()
                .map(|d| s0 + 10.0 * m as f64 + d)
                .collect::<Vec<f64>>()
        }));
        windows.push(vec![
            f64::NAN,
            s0 + 10.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            s0 + 1.0,
        ]);
        for w in &windows {
            let mut k = vec![0.0; w.len()];
            r.curvatures_at(w, &mut k);
            for (s, k) in w.iter().zip(&k) {
                assert_eq!(k.to_bits(), r.curvature_at(*s).to_bits(), "s = {s}");
            }
        }
    }
}

/// A clothoid from curvature 0 to 1 1/m turns L/2 rad: 99.8 m (49.9 rad) is built, 100.2 m
/// (50.1 rad) is refused as winding beyond [`super::MAX_SPIRAL_TURNING`].
#[test]
fn spirals_turn_at_most_fifty_radians() {
    let spiral = |length: f64| {
        Alignment::from_elements(
            0.0,
            0.0,
            0.0,
            0.0,
            &[ElementSpec::Clothoid {
                length,
                curvature_start: 0.0,
                curvature_end: 1.0,
            }],
        )
    };
    assert!(spiral(99.8).is_ok());
    match spiral(100.2) {
        Err(super::AlignmentError::SpiralTooLong {
            index, turning_rad, ..
        }) => {
            assert_eq!(index, 0);
            assert!((turning_rad - 50.1).abs() < 1e-12, "{turning_rad}");
        }
        other => panic!("{other:?}"),
    }
}
