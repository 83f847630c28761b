//! OpenDRIVE routes through junctions: the way on preferred at branches, the ways not taken,
//! every reachable route, and the gaps and kinks at route joints — on CARLA's Town06 and
//! ASAM's Ex_Entry_Exit.

// geometry and width records are quoted digit for digit as the file writes them
#![allow(clippy::excessive_precision)]

use std::path::PathBuf;
use sttrack::road::{Alignment, ReferencePath};
use sttrack_io::road::{CsvPathOptions, OpenDrive, RoadOptions, RouteOption, parse_road_with};

fn fx(p: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(p)
}

fn open(p: &str) -> (String, OpenDrive) {
    let text = std::fs::read_to_string(fx(p)).unwrap();
    let name = p.rsplit('/').next().unwrap().to_string();
    let od = OpenDrive::parse(&text, &name).unwrap();
    (text, od)
}

fn ids(steps: &[sttrack_io::road::RouteStep]) -> Vec<&str> {
    steps.iter().map(|s| s.road.as_str()).collect()
}

fn notes(p: &str, route: &[&str], lane: i32) -> Vec<String> {
    let bytes = std::fs::read(fx(p)).unwrap();
    let opts = RoadOptions {
        lane: Some(lane),
        route: Some(route.iter().map(|s| s.to_string()).collect()),
        ..Default::default()
    };
    parse_road_with(&bytes, p, &opts, &CsvPathOptions::default())
        .unwrap()
        .notes
}

/// Town06, highway road 40 lane −5, read by hand from the file: at every junction on the way
/// only one connection has a laneLink from the current lane, except junction 838 after road 19
/// (lane −4 there), where connection 863 (→ road 33, three lanes each way) comes before 888
/// (→ road 39, the five-lane carriageway) in the file.
const TOWN06_40_M5: [&str; 29] = [
    "40", "71", "6", "333", "5", "269", "4", "47", "1206", "48", "49", "1164", "50", "680", "51",
    "52", "415", "53", "66", "11", "65", "17", "823", "18", "438", "19", "888", "39", "1190",
];

#[test]
fn town06_highway_lane_stays_on_the_carriageway() {
    let (text, od) = open("carla/Town06.xodr");
    // file order alone would take connection 863 into road 33
    let (c863, c888) = (
        text.find("connectingRoad=\"863\"").unwrap(),
        text.find("connectingRoad=\"888\"").unwrap(),
    );
    assert!(c863 < c888);
    let f = od.follow_route("40", -5).unwrap();
    assert_eq!(ids(&f.steps), TOWN06_40_M5);
    let lanes: Vec<Option<i32>> = f.steps.iter().map(|s| s.lane).collect();
    assert_eq!(
        &lanes[24..],
        [Some(-5), Some(-4), Some(-1), Some(-4), Some(-4)]
    );
    assert_eq!(f.end, "road 40 is already on the route");
    assert_eq!(f.branches.len(), 1);
    let b = &f.branches[0];
    assert_eq!((b.step, b.junction.as_str()), (25, "838"));
    let opt = |road: &str, onward: &str| RouteOption {
        road: road.into(),
        lane: Some(-1),
        onward: Some(onward.into()),
    };
    assert_eq!(b.taken, opt("888", "39"));
    assert_eq!(b.alternatives, vec![opt("863", "33")]);
    // the route is what the notes print
    let n = notes("carla/Town06.xodr", &["40"], -5);
    assert!(
        n[0].starts_with(
            "carla/Town06.xodr: route: road 40 lane -5 (fwd, 470.580 m) → road 71 lane -5 (fwd, "
        ),
        "{}",
        n[0]
    );
    assert!(n[0].contains("→ road 6 lane 5 (rev, "), "{}", n[0]);
    assert_eq!(
        n[1],
        "  junction 838 after road 19: took road 888 lane -1 (→ road 39); not taken: road 863 lane -1 (→ road 33)"
    );
    assert_eq!(n[2], "  route ends: road 40 is already on the route");
}

#[test]
fn town06_reachable_routes_are_the_carriageway_and_the_loop_off_it() {
    let (_, od) = open("carla/Town06.xodr");
    let r = od.reachable_routes("40", -5).unwrap();
    assert!(r.complete);
    assert_eq!(r.routes.len(), 2);
    assert_eq!(ids(&r.routes[0].steps), TOWN06_40_M5);
    assert_eq!(r.routes[0].end, "road 40 is already on the route");
    // the other: off at 863 onto road 33 (entered at its end, so driven backwards), round the
    // turning loop 749 → 26 → 64 → 62 → 754 (junction 747) and back onto road 33
    let mut other: Vec<&str> = TOWN06_40_M5[..26].to_vec();
    other.extend(["863", "33", "749", "26", "64", "62", "754"]);
    assert_eq!(ids(&r.routes[1].steps), other);
    assert!(r.routes[1].steps[27].reversed);
    assert_eq!(r.routes[1].end, "road 33 is already on the route");
    for route in &r.routes {
        let sum: f64 = route.lengths_m.iter().sum();
        assert!((route.length_m - sum).abs() < 1e-9);
        // the lengths are those of the concatenated route
        let a = od.route_alignment(&route.steps).unwrap();
        assert!((a.length() - route.length_m).abs() < 1e-6);
    }
}

#[test]
fn ex_entry_exit_driving_lane_keeps_off_the_exit() {
    let (text, od) = open("asam_qc_opendrive/Ex_Entry_Exit.xodr");
    // junction 2 lists the exit (linkedRoad 308, lane -3 → exit lane -1) first
    assert!(text.find("linkedRoad=\"308\"").unwrap() < text.find("linkedRoad=\"305\"").unwrap());
    let f = od.follow_route("300", -3).unwrap();
    assert_eq!(ids(&f.steps), ["300", "305"]);
    assert_eq!(f.branches.len(), 1);
    let b = &f.branches[0];
    assert_eq!(b.junction, "2");
    assert_eq!(
        (
            b.taken.road.as_str(),
            b.taken.lane,
            b.taken.onward.as_deref()
        ),
        ("305", Some(-3), None)
    );
    assert_eq!(b.alternatives.len(), 1);
    assert_eq!(
        (b.alternatives[0].road.as_str(), b.alternatives[0].lane),
        ("308", Some(-1))
    );
    assert_eq!(f.end, "road 305 has no link at its end");
    let r = od.reachable_routes("300", -3).unwrap();
    let got: Vec<Vec<&str>> = r.routes.iter().map(|r| ids(&r.steps)).collect();
    assert_eq!(got, [["300", "305"], ["300", "308"]]);
}

/// End of a planView arc record: (x, y, heading).
fn arc_end(x: f64, y: f64, h: f64, k: f64, len: f64) -> (f64, f64, f64) {
    let e = h + k * len;
    (x + (e.sin() - h.sin()) / k, y - (e.cos() - h.cos()) / k, e)
}

/// The point `offset` m left of pose (x, y, h).
fn left(p: (f64, f64, f64), offset: f64) -> (f64, f64) {
    (p.0 - offset * p.2.sin(), p.1 + offset * p.2.cos())
}

#[test]
fn ex_entry_exit_joints_are_reported() {
    let (_, od) = open("asam_qc_opendrive/Ex_Entry_Exit.xodr");
    // entry: road 292 lane -1 (3.9 m wide at its end) into road 313 lane -4 (outside lanes
    // 2.6, 3.9, 3.9 m, itself 3.9 m); road 292 ends with an arc, road 313 starts with one
    let end = arc_end(
        3.4533578496508733e+02,
        1.6639940288551043e+02,
        -2.9031890583726394e-01,
        4.9763622791739240e-04,
        4.6218397279948981e+01,
    );
    let start = (
        3.9253437603690963e+02,
        1.6370461969091548e+02,
        -2.6731927414050283e-01,
    );
    let (a, b) = (left(end, -1.95), left(start, -(2.6 + 3.9 + 3.9 + 1.95)));
    let gap = (b.0 - a.0).hypot(b.1 - a.1);
    assert!((gap - 0.019710).abs() < 1e-6, "{gap}");
    let steps = od.find_route("292", -1).unwrap();
    assert_eq!(ids(&steps), ["292", "313"]);
    let j = Alignment::joints(&od.route_pieces(&steps).unwrap());
    assert!((j[0].gap_m - gap).abs() < 1e-4, "{}", j[0].gap_m);
    assert!((j[0].kink_rad - (start.2 - end.2)).abs() < 0.01f64.to_radians());
    let n = notes("asam_qc_opendrive/Ex_Entry_Exit.xodr", &["292"], -1);
    assert!(
        n.contains(&"  joint road 292 → road 313: gap 19.7 mm, kink 0.00°".to_string()),
        "{n:?}"
    );
    // exit: road 300 lane -4 into road 308 lane -2; the reference lines meet, but on road 308
    // lane -1 widens by 0.02333 m/m and lane -2 narrows by 0.01 m/m, so the centre of lane -2
    // (6.15 m right) turns by atan2(o', 1 − κ·o) with o' = −(0.02333 − 0.01 / 2)
    let end = arc_end(
        6.3814310174728553e+02,
        1.1274791754543708e+02,
        2.9997750871634317e+00,
        -5.0000000000000001e-04,
        2.9700267881187506e+02,
    );
    let (h308, k308, o) = (2.8512737477512875, -5.0163029847002754e-04, -6.15);
    let slope: f64 = -(2.3333333333333324e-02 - 0.5 * 9.9999999999999933e-03);
    let kink = (h308 - end.2) + slope.atan2(1.0 - k308 * o);
    assert!(
        (kink.to_degrees() + 1.0536).abs() < 1e-3,
        "{}",
        kink.to_degrees()
    );
    let steps = od.find_route("300", -4).unwrap();
    assert_eq!(ids(&steps), ["300", "308"]);
    let j = Alignment::joints(&od.route_pieces(&steps).unwrap());
    assert!(j[0].gap_m < 1e-4, "{}", j[0].gap_m);
    assert!(
        (j[0].kink_rad - kink).abs() < 0.01f64.to_radians(),
        "{}",
        j[0].kink_rad
    );
    let n = notes("asam_qc_opendrive/Ex_Entry_Exit.xodr", &["300", "308"], -4);
    assert!(
        n.contains(&"  joint road 300 → road 308: gap 0.0 mm, kink 1.05°".to_string()),
        "{n:?}"
    );
    // a joint within 1 mm and 0.1° says nothing
    let n = notes("asam_qc_opendrive/Ex_Entry_Exit.xodr", &["315"], -1);
    assert!(!n.iter().any(|l| l.contains("joint")), "{n:?}");
}

/// Road 1 (motorway) into junction 9: connection 11 leads on to road 3 (town), connection 12
/// to road 2 (motorway), both with one driving lane.
const SPLIT: &str = r#"<?xml version="1.0"?>
<OpenDRIVE>
  <road id="1" length="100" junction="-1">
    <link><successor elementType="junction" elementId="9"/></link>
    <type s="0" type="motorway"/>
    <planView><geometry s="0" x="0" y="0" hdg="0" length="100"><line/></geometry></planView>
    <lanes><laneSection s="0"><center><lane id="0" type="none"/></center>
      <right><lane id="-1" type="driving"><width sOffset="0" a="3.5" b="0" c="0" d="0"/></lane></right>
    </laneSection></lanes>
  </road>
  <road id="11" length="10" junction="9">
    <link><predecessor elementType="road" elementId="1" contactPoint="end"/>
      <successor elementType="road" elementId="3" contactPoint="start"/></link>
    <planView><geometry s="0" x="100" y="0" hdg="0" length="10"><line/></geometry></planView>
    <lanes><laneSection s="0"><center><lane id="0" type="none"/></center>
      <right><lane id="-1" type="driving"><link><predecessor id="-1"/><successor id="-1"/></link>
        <width sOffset="0" a="3.5" b="0" c="0" d="0"/></lane></right>
    </laneSection></lanes>
  </road>
  <road id="12" length="10" junction="9">
    <link><predecessor elementType="road" elementId="1" contactPoint="end"/>
      <successor elementType="road" elementId="2" contactPoint="start"/></link>
    <planView><geometry s="0" x="100" y="0" hdg="0" length="10"><line/></geometry></planView>
    <lanes><laneSection s="0"><center><lane id="0" type="none"/></center>
      <right><lane id="-1" type="driving"><link><predecessor id="-1"/><successor id="-1"/></link>
        <width sOffset="0" a="3.5" b="0" c="0" d="0"/></lane></right>
    </laneSection></lanes>
  </road>
  <road id="3" length="50" junction="-1">
    <link><predecessor elementType="junction" elementId="9"/></link>
    <type s="0" type="town"/>
    <planView><geometry s="0" x="110" y="0" hdg="0" length="50"><line/></geometry></planView>
    <lanes><laneSection s="0"><center><lane id="0" type="none"/></center>
      <right><lane id="-1" type="driving"><width sOffset="0" a="3.5" b="0" c="0" d="0"/></lane></right>
    </laneSection></lanes>
  </road>
  <road id="2" length="200" junction="-1">
    <link><predecessor elementType="junction" elementId="9"/></link>
    <type s="0" type="motorway"/>
    <planView><geometry s="0" x="110" y="0" hdg="0" length="200"><line/></geometry></planView>
    <lanes><laneSection s="0"><center><lane id="0" type="none"/></center>
      <right><lane id="-1" type="driving"><width sOffset="0" a="3.5" b="0" c="0" d="0"/></lane></right>
    </laneSection></lanes>
  </road>
  <junction id="9">
    <connection id="0" incomingRoad="1" connectingRoad="11" contactPoint="start"><laneLink from="-1" to="-1"/></connection>
    <connection id="1" incomingRoad="1" connectingRoad="12" contactPoint="start"><laneLink from="-1" to="-1"/></connection>
  </junction>
</OpenDRIVE>
"#;

#[test]
fn motorway_stays_on_the_motorway() {
    let od = OpenDrive::parse(SPLIT, "split.xodr").unwrap();
    let f = od.follow_route("1", -1).unwrap();
    assert_eq!(ids(&f.steps), ["1", "12", "2"]);
    assert_eq!(
        f.branches[0].alternatives,
        vec![RouteOption {
            road: "11".into(),
            lane: Some(-1),
            onward: Some("3".into()),
        }]
    );
    let r = od.reachable_routes("1", -1).unwrap();
    let got: Vec<(Vec<&str>, f64)> = r
        .routes
        .iter()
        .map(|r| (ids(&r.steps), r.length_m))
        .collect();
    // straight lines: each lane centre is as long as its road
    assert_eq!(
        got,
        [(vec!["1", "12", "2"], 310.0), (vec!["1", "11", "3"], 160.0)]
    );
    assert!(
        r.routes
            .iter()
            .all(|r| r.end.ends_with("has no link at its end"))
    );
    // with the road types gone, file order decides
    let untyped = SPLIT
        .replace("<type s=\"0\" type=\"motorway\"/>", "")
        .replace("<type s=\"0\" type=\"town\"/>", "");
    let od = OpenDrive::parse(&untyped, "split.xodr").unwrap();
    assert_eq!(ids(&od.find_route("1", -1).unwrap()), ["1", "11", "3"]);
}
