//! Property tests of alignments: station → point → station round trips and the lateral sign.

use proptest::prelude::*;
use sttrack::road::{Alignment, ElementSpec, LateralOffset, ReferencePath};

fn spec() -> impl Strategy<Value = ElementSpec> {
    let k = -0.02f64..0.02; // radius ≥ 50 m
    prop_oneof![
        (5.0f64..200.0).prop_map(|length| ElementSpec::Line { length }),
        (5.0f64..200.0, k.clone())
            .prop_map(|(length, curvature)| ElementSpec::Arc { length, curvature }),
        (5.0f64..200.0, k.clone(), k).prop_map(|(length, curvature_start, curvature_end)| {
            ElementSpec::Clothoid {
                length,
                curvature_start,
                curvature_end,
            }
        }),
    ]
}

fn road() -> impl Strategy<Value = Alignment> {
    (
        -1e5f64..1e5,
        -1e5f64..1e5,
        -4.0f64..4.0,
        0.0f64..2e4,
        prop::collection::vec(spec(), 1..8),
    )
        .prop_map(|(x, y, h, s0, specs)| Alignment::from_elements(x, y, h, s0, &specs).unwrap())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn station_point_station(a in road(), u in 0.0f64..1.0, off in -20.0f64..20.0) {
        let s = a.start_station() + u * a.length();
        let p = a.pose_at(s);
        let (sn, cs) = p.heading.sin_cos();
        let (x, y) = (p.x - off * sn, p.y + off * cs);
        // exclude points beyond the ends (no foot point) and near a centre of curvature
        prop_assume!(u * a.length() > 1e-3 && (1.0 - u) * a.length() > 1e-3);
        // by design an end the point lies beyond, when it is the nearest candidate, means
        // "no foot point" (a farther foot is not substituted): only then may it be None
        let Some(q) = a.project(x, y, None) else {
            let end = |st: f64| {
                let e = a.pose_at(st);
                (e.x - x).hypot(e.y - y)
            };
            let nearest_end = end(a.start_station()).min(end(a.start_station() + a.length()));
            prop_assert!(nearest_end < off.abs() + 1e-6, "no foot for an interior point: off {}, nearest end {}", off, nearest_end);
            return Ok(());
        };
        // the foot may legitimately be elsewhere if another part of the road is nearer
        if q.offset.abs() >= off.abs() - 1e-9 {
            prop_assert!((q.pose.s - s).abs() < 1e-6, "s {} -> {}", s, q.pose.s);
            prop_assert!((q.offset - off).abs() < 1e-6, "offset {} -> {}", off, q.offset);
        }
        // warm-started from a nearby station: the local foot point (or a nearer one)
        let w = a.project(x, y, Some(s + 3.0)).unwrap();
        prop_assert!(
            ((w.pose.s - s).abs() < 1e-6 && (w.offset - off).abs() < 1e-6)
                || w.offset.abs() < off.abs() - 1e-9
        );
    }

    #[test]
    fn left_is_positive(a in road(), u in 0.01f64..0.99, off in 0.01f64..10.0) {
        let s = a.start_station() + u * a.length();
        let p = a.pose_at(s);
        let (sn, cs) = p.heading.sin_cos();
        let l = a.project(p.x - off * sn, p.y + off * cs, Some(s)).unwrap();
        let r = a.project(p.x + off * sn, p.y - off * cs, Some(s)).unwrap();
        prop_assert!(l.offset > 0.0 && r.offset < 0.0);
    }

    #[test]
    fn lane_round_trip(a in road(), u in 0.01f64..0.99, lane in -5.0f64..5.0) {
        let lane_line = a.offset(LateralOffset::constant(lane), 0.0).unwrap();
        let s = u * lane_line.length();
        let p = lane_line.pose_at(s);
        let q = lane_line.project(p.x, p.y, Some(s)).unwrap();
        prop_assert!((q.pose.s - s).abs() < 1e-6 && q.offset.abs() < 1e-6);
        // the lane point lies `lane` left of the reference line
        // (unless another part of the road is nearer)
        let r = a.project(p.x, p.y, None).unwrap();
        prop_assert!((r.offset - lane).abs() < 1e-6 || r.offset.abs() < lane.abs() - 1e-9);
        // reversed: same point, right becomes left
        let rev = lane_line.reversed(0.0);
        let t = rev.pose_at(lane_line.length() - s);
        prop_assert!((t.x - p.x).abs() < 1e-6 && (t.y - p.y).abs() < 1e-6);
    }
}
