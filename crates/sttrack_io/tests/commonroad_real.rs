//! CommonRoad scenarios read from the real files of commonroad-io (NGSIM US-101 in the 2018b
//! format, NGSIM Peachtree Street in the 2020a format). Expected numbers were read off the XML
//! by hand (first states) or computed from the raw bound points with a separate script
//! (mid-point polyline lengths, successor chains).

use std::path::{Path, PathBuf};
use sttrack::road::ReferencePath;
use sttrack_io::commonroad::CommonRoad;
use sttrack_io::road::{RoadError, RoadOptions, load_road};

fn fx(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/commonroad")
        .join(name)
}

fn read(name: &str) -> CommonRoad {
    let p = fx(name);
    let text = std::fs::read_to_string(&p).unwrap();
    CommonRoad::parse(&text, &p.display().to_string()).unwrap()
}

const US101: &str = "USA_US101-3_3_T-1.xml";
const PEACH: &str = "USA_Peach-4_8_T-1.xml";

#[test]
fn us101_2018b_obstacles_are_trajectories() {
    let cr = read(US101);
    assert_eq!(cr.version, "2018b");
    assert_eq!(cr.time_step_ns, 100_000_000);
    assert_eq!(cr.lanelets.len(), 12);
    assert_eq!(cr.obstacles.len(), 12);
    let tr = cr.obstacle_trajectory("363").unwrap();
    // <initialState> at time step 0 and 31 <state>s at steps 1..31
    assert_eq!(tr.len(), 32);
    assert_eq!(tr.epoch().0, 0);
    let s = tr.samples();
    assert_eq!(
        (s[0].t, s[0].x, s[0].y, s[0].heading, s[0].v),
        (0.0, 20.3796, -18.5216, -0.7727, 10.6621)
    );
    assert_eq!(
        (s[1].x, s[1].y, s[1].heading, s[1].v),
        (21.1431, -19.2659, -0.7596, 10.7105)
    );
    assert_eq!(s[31].t, 3.1);
    assert!(tr.has_velocity());
    assert_eq!(s[0].accel, None);
}

#[test]
fn peach_2020a_obstacles_with_acceleration() {
    let cr = read(PEACH);
    assert_eq!(cr.version, "2020a");
    assert_eq!(cr.location, Some((33.785445, -84.383005)));
    assert_eq!(cr.lanelets.len(), 79);
    assert_eq!(cr.obstacles.len(), 9);
    let o = cr.obstacle("512").unwrap();
    assert_eq!(o.role, "dynamic");
    assert_eq!(o.kind, "car");
    let tr = cr.obstacle_trajectory("512").unwrap();
    assert_eq!(tr.len(), 10);
    let s = tr.samples()[0];
    assert_eq!(
        (s.x, s.y, s.heading, s.v),
        (-3.0386, -0.8063, -1.5866, 11.5336)
    );
    assert_eq!(s.accel, Some(1.5027));
    assert_eq!(tr.samples()[9].t, 0.9);
}

#[test]
fn missing_obstacle_lists_the_dynamic_ones() {
    let cr = read(PEACH);
    let e = cr.obstacle_trajectory("1").unwrap_err().to_string();
    assert!(
        e.ends_with(
            "no obstacle `1` (dynamic obstacles: 507, 512, 520, 560, 564, 566, 569, 601, 605)"
        ),
        "{e}"
    );
}

#[test]
fn uncertain_states_are_a_clear_error() {
    // The real 2018b file with state 4 of obstacle 363 made uncertain the way DEU_A9 writes
    // it: a time interval instead of an exact step.
    let text = std::fs::read_to_string(fx(US101)).unwrap();
    let needle = "<time>\n          <exact>4</exact>\n        </time>";
    assert!(text.contains(needle));
    let edited = text.replacen(
        needle,
        "<time>\n          <intervalStart>3</intervalStart>\n          <intervalEnd>5</intervalEnd>\n        </time>",
        1,
    );
    let cr = CommonRoad::parse(&edited, "a9.xml").unwrap();
    let e = cr.obstacle_trajectory("363").unwrap_err().to_string();
    assert_eq!(
        e,
        "a9.xml: /commonRoad/obstacle[@id='363']/trajectory/state[4]: obstacle `363` has an uncertain state (/commonRoad/obstacle[@id='363']/trajectory/state[4]/time: an interval, not an exact value); sttrack judges against exact states only"
    );
    // the other obstacles stay usable
    assert_eq!(cr.obstacle_trajectory("376").unwrap().len(), 32);
    // a position given as a shape
    let edited = text.replacen(
        "<position>\n          <point>\n            <x>21.1431</x>\n            <y>-19.2659</y>\n          </point>\n        </position>",
        "<position>\n          <circle><radius>1</radius><center><x>21.1</x><y>-19.3</y></center></circle>\n        </position>",
        1,
    );
    assert_ne!(edited, text);
    let cr = CommonRoad::parse(&edited, "a9.xml").unwrap();
    let e = cr.obstacle_trajectory("363").unwrap_err().to_string();
    assert!(
        e.contains("state[1]/position: a <circle>, not a <point> (an uncertain position)"),
        "{e}"
    );
}

/// Largest distance of the points from the alignment.
fn max_off(a: &sttrack::road::Alignment, pts: &[(f64, f64)]) -> f64 {
    pts.iter()
        .map(|&(x, y)| {
            a.project(x, y, None)
                .map_or(f64::INFINITY, |p| p.offset.abs())
        })
        .fold(0.0, f64::max)
}

#[test]
fn lanelet_centre_line_is_a_road() {
    let cr = read(US101);
    let l = cr.lanelet("31").unwrap();
    let c = sttrack_io::commonroad::lanelet::centre_line(l);
    assert_eq!(c.len(), 55);
    assert_eq!(c[0], (-46.0089, 40.6434)); // (-44.8542 + -47.1636) / 2, (41.9582 + 39.3286) / 2
    let a = load_road(
        &fx(US101),
        &RoadOptions {
            road: Some("31".into()),
            ..Default::default()
        },
    )
    .unwrap();
    // polyline length of the mid-points: 175.3595 m
    assert!((a.length() - 175.3595).abs() < 0.01, "{}", a.length());
    let p = a.pose_at(0.0);
    // the fitted start lies 2.3 cm from the first centre point (spline end effect)
    assert!((p.x + 46.0089).hypot(p.y - 40.6434) < 0.03, "{p:?}");
    // interior centre points (the ends have no foot point when the fit is a hair short)
    let off = max_off(&a, &c[1..c.len() - 1]);
    // measured 3.5 cm: the mid-point polyline has small kinks that the 2 m-knot spline smooths
    assert!(off < 0.05, "{off}");
}

#[test]
fn routes_follow_successors() {
    // US-101: 31 -> 29, then no successor: 175.3595 + 21.3948 m of mid-point polyline
    let cr = read(US101);
    let r = cr.route(&["31".into()], true).unwrap();
    assert_eq!(r.ids, ["31", "29"]);
    assert_eq!(r.end.as_deref(), Some("lanelet 29 has no successor"));
    assert!(r.links[0].gap_m < 1e-9);
    let a = load_road(
        &fx(US101),
        &RoadOptions {
            route: Some(vec!["31".into()]),
            ..Default::default()
        },
    )
    .unwrap();
    assert!((a.length() - 196.7544).abs() < 0.02, "{}", a.length());
    // Peachtree (2020a): a left turn through the intersection, 5 lanelets, 137.2204 m
    let cr = read(PEACH);
    let r = cr.route(&["43349".into()], true).unwrap();
    assert_eq!(r.ids, ["43349", "43590", "43652", "43600", "43486"]);
    let total: f64 = r.lengths_m.iter().sum();
    assert!((total - 137.2204).abs() < 1e-3, "{total}");
    let (a, _) = cr
        .route_alignment(&["43349".into()], true, &Default::default())
        .unwrap();
    // the spline rounds the polyline's corners: a little shorter, never longer by much
    assert!((a.length() - 137.2204).abs() < 0.5, "{}", a.length());
    let pts = cr.route_polyline(&r).unwrap();
    let off = max_off(&a, &pts[1..pts.len() - 1]);
    assert!(off < 0.3, "{off}");
    // a branch stops a followed route and names the choices
    let r = cr.route(&["43343".into()], true).unwrap();
    assert_eq!(r.ids, ["43343"]);
    assert_eq!(
        r.end.as_deref(),
        Some("lanelet 43343 branches to 43594, 43640 (give --route 43343,ID to choose)")
    );
    assert_eq!(
        cr.route(&["43343".into(), "43640".into()], false)
            .unwrap()
            .ids
            .len(),
        2
    );
    let e = cr
        .route(&["43343".into(), "43349".into()], false)
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "{}: lanelet 43349 is not a successor of lanelet 43343 (successors: 43594, 43640)",
            fx(PEACH).display()
        )
    );
}

#[test]
fn road_options_without_a_lanelet_list_them() {
    let e = load_road(&fx(US101), &RoadOptions::default()).unwrap_err();
    assert!(matches!(e, RoadError::NotFound { .. }));
    assert!(
        e.to_string()
            .ends_with("lanelets: 31, 29, 33, 27, 35, 26, 37, 25, 39, 24, 23, 22"),
        "{e}"
    );
}
