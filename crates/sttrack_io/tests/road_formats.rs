//! Lanes, routes, LandXML, CSV paths, encodings and bad input.

use std::path::PathBuf;
use sttrack::road::{Alignment, ReferencePath};
use sttrack_io::road::{
    CsvPathOptions, OpenDrive, RoadError, RoadFormat, RoadOptions, fit_path, load_road, parse_road,
};

fn fx(p: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(p)
}

fn err_text(bytes: &[u8], name: &str, opts: &RoadOptions) -> String {
    match parse_road(bytes, name, opts) {
        Ok(_) => panic!("{name}: accepted {:?}", String::from_utf8_lossy(bytes)),
        Err(e) => e.to_string(),
    }
}

#[test]
fn lane_width_and_offset_centre_line() {
    let opts = RoadOptions {
        road: Some("4".into()),
        lane: Some(-1),
        ..Default::default()
    };
    let a = load_road(&fx("esmini/lane_width_and_offset.xodr"), &opts).unwrap();
    // laneOffset = s, width = s: centre offset s/2, a straight line
    assert!(
        (a.length() - 10.0 * 1.25f64.sqrt()).abs() < 1e-9,
        "{}",
        a.length()
    );
    let p = a.pose_at(a.end_station());
    let (h, o) = (1.0f64, 5.0);
    assert!((p.x - (10.0 + 10.0 * h.cos() - o * h.sin())).abs() < 1e-9);
    assert!((p.y - (-10.0 + 10.0 * h.sin() + o * h.cos())).abs() < 1e-9);
    let m = a.pose_at(0.5 * a.end_station());
    assert!((m.heading - (1.0 + 0.5f64.atan())).abs() < 1e-9);
    assert!(m.curvature.abs() < 1e-9);
}

#[test]
fn highway_merge_on_ramp_route() {
    let bytes = std::fs::read(fx("esmini/highway_merge.xodr")).unwrap();
    let text = String::from_utf8(bytes.clone()).unwrap();
    let od = OpenDrive::parse(&text, "highway_merge.xodr").unwrap();
    let steps = od.find_route("1", -1).unwrap();
    let roads: Vec<(&str, Option<i32>, bool)> = steps
        .iter()
        .map(|s| (s.road.as_str(), s.lane, s.reversed))
        .collect();
    assert_eq!(
        roads,
        vec![
            ("1", Some(-1), false),
            ("4", Some(-1), false),
            ("2", Some(-3), false)
        ]
    );
    let route = od.route_alignment(&steps).unwrap();
    // continuity at the two joins (100 m and 130 m on the reference lines)
    let joins = route.boundaries();
    for &s in &joins[1..joins.len() - 1] {
        let (a, b) = (route.pose_at(s - 1e-7), route.pose_at(s + 1e-7));
        assert!((a.x - b.x).hypot(a.y - b.y) < 2e-3, "gap at {s}");
        assert!(sttrack::angle::wrap_pi(a.heading - b.heading).abs() < 2e-3);
    }
    // ends in the centre of lane -3 of road 2: 3 + 3 + 1.5 m right of its reference line
    let main = od.reference_line("2").unwrap();
    let e = route.pose_at(route.end_station());
    let q = main.project(e.x, e.y, None).unwrap();
    assert!((q.offset + 7.5).abs() < 1e-6, "{}", q.offset);
    assert!((q.pose.s - 100.0).abs() < 1e-6);
    // explicit route = found route
    let explicit = RoadOptions {
        lane: Some(-1),
        route: Some(vec!["1".into(), "4".into(), "2".into()]),
        ..Default::default()
    };
    let b = parse_road(&bytes, "highway_merge.xodr", &explicit).unwrap();
    assert!((b.length() - route.length()).abs() < 1e-12);
    // a road that does not connect
    let bad = RoadOptions {
        lane: Some(-1),
        route: Some(vec!["1".into(), "0".into()]),
        ..Default::default()
    };
    let m = err_text(&bytes, "highway_merge.xodr", &bad);
    assert!(m.contains("road 1 does not connect to road 0"), "{m}");
}

#[test]
fn left_lanes_run_against_the_reference_line() {
    let opts = |lane| RoadOptions {
        road: Some("0".into()),
        lane: Some(lane),
        ..Default::default()
    };
    let f = fx("esmini/highway_merge.xodr");
    let right = load_road(&f, &opts(-1)).unwrap();
    let left = load_road(&f, &opts(1)).unwrap();
    let (r0, l0) = (right.pose_at(0.0), left.pose_at(0.0));
    assert!((r0.x - 0.0).abs() < 1e-9 && (r0.y + 1.5).abs() < 1e-9 && r0.heading.abs() < 1e-12);
    assert!((l0.x - 100.0).abs() < 1e-9 && (l0.y - 1.5).abs() < 1e-9);
    assert!((l0.heading.abs() - std::f64::consts::PI).abs() < 1e-12);
    let m = err_text(&std::fs::read(&f).unwrap(), "highway_merge.xodr", &opts(-7));
    assert!(m.contains("no lane with id -7"), "{m}");
    let m = err_text(
        &std::fs::read(&f).unwrap(),
        "highway_merge.xodr",
        &RoadOptions {
            road: Some("99".into()),
            ..Default::default()
        },
    );
    assert!(m.contains("no road with id \"99\""), "{m}");
}

/// LandXML written from the M1K element list must give the same road.
#[test]
fn landxml_matches_icd() {
    let icd = load_road(
        &fx("cn_alignment_srbpy/M1K-0312.ICD"),
        &RoadOptions::default(),
    )
    .unwrap();
    let mut xml = String::from(
        "<?xml version=\"1.0\"?>\n<LandXML xmlns=\"http://www.landxml.org/schema/LandXML-1.2\" version=\"1.2\">\n<Alignments>\n<Alignment name=\"M1K\" staStart=\"0\">\n<CoordGeom>\n",
    );
    let pt = |s: f64| {
        let p = icd.pose_at(s);
        (format!("{:.6} {:.6}", p.y, p.x), p)
    };
    for row in icd.element_table() {
        let (a, pa) = pt(row.station_start);
        let (b, pb) = pt(row.station_end);
        let len = row.station_end - row.station_start;
        let rot = |k: f64| if k < 0.0 { "cw" } else { "ccw" };
        let rad = |k: f64| {
            if k == 0.0 {
                "INF".to_string()
            } else {
                format!("{:.9}", 1.0 / k.abs())
            }
        };
        match row.kind {
            "line" => {
                xml +=
                    &format!("<Line length=\"{len:.9}\"><Start>{a}</Start><End>{b}</End></Line>\n")
            }
            "arc" => {
                let k = row.curvature_start;
                let (sn, cs) = pa.heading.sin_cos();
                let c = format!("{:.6} {:.6}", pa.y + cs / k, pa.x - sn / k);
                xml += &format!(
                    "<Curve rot=\"{}\" radius=\"{}\" length=\"{len:.9}\"><Start>{a}</Start><Center>{c}</Center><End>{b}</End></Curve>\n",
                    rot(k),
                    rad(k)
                );
            }
            _ => {
                let k = if row.curvature_start != 0.0 {
                    row.curvature_start
                } else {
                    row.curvature_end
                };
                // PI: intersection of the start and end tangents
                let (d0, d1) = (pa.heading.sin_cos(), pb.heading.sin_cos());
                let det = d0.1 * d1.0 - d0.0 * d1.1;
                let t = ((pb.x - pa.x) * d1.0 - (pb.y - pa.y) * d1.1) / det;
                let pi = format!("{:.6} {:.6}", pa.y + t * d0.0, pa.x + t * d0.1);
                xml += &format!(
                    "<Spiral rot=\"{}\" spiType=\"clothoid\" length=\"{len:.9}\" radiusStart=\"{}\" radiusEnd=\"{}\"><Start>{a}</Start><PI>{pi}</PI><End>{b}</End></Spiral>\n",
                    rot(k),
                    rad(row.curvature_start),
                    rad(row.curvature_end)
                );
            }
        }
    }
    xml += "</CoordGeom>\n</Alignment>\n</Alignments>\n</LandXML>\n";
    let lx = parse_road(xml.as_bytes(), "m1k.xml", &RoadOptions::default()).unwrap();
    assert!((lx.length() - icd.length()).abs() < 1e-5);
    let mut worst: f64 = 0.0;
    for i in 0..=186 {
        let s = i as f64 * 100.0;
        let (a, b) = (icd.pose_at(s), lx.pose_at(s));
        worst = worst.max((a.x - b.x).hypot(a.y - b.y));
    }
    assert!(worst < 1e-3, "{worst}");
    // the same file as some Chinese design tools export it, every <Curve> without `radius`:
    // the radii come from <Start>/<Center> (written to 1 µm) and are checked against `length`
    let no_radius: String = xml
        .lines()
        .map(|l| match (l.starts_with("<Curve"), l.find(" radius=\"")) {
            (true, Some(i)) => {
                let end = l[i + 9..].find('"').unwrap() + i + 10;
                format!("{}{}\n", &l[..i], &l[end..])
            }
            _ => format!("{l}\n"),
        })
        .collect();
    assert!(!no_radius.contains(" radius=\"") && no_radius.contains("<Curve"));
    let nr = parse_road(no_radius.as_bytes(), "m1k.xml", &RoadOptions::default()).unwrap();
    let mut worst: f64 = 0.0;
    for i in 0..=186 {
        let s = i as f64 * 100.0;
        let (a, b) = (icd.pose_at(s), nr.pose_at(s));
        worst = worst.max((a.x - b.x).hypot(a.y - b.y));
    }
    assert!(worst < 1e-3, "without radius: {worst}");
    // bad attribute: named by XML path
    let bad = xml.replacen("rot=\"cw\"", "rot=\"left\"", 1);
    let m = err_text(bad.as_bytes(), "m1k.xml", &RoadOptions::default());
    assert!(
        m.starts_with("m1k.xml: /LandXML/Alignments/Alignment[@name='M1K']/CoordGeom/"),
        "{m}"
    );
    assert!(m.contains("`rot` must be `cw` or `ccw`"), "{m}");
}

fn tartu() -> String {
    std::fs::read_to_string(fx("autoware_mini_tartu/waypoints_erm_utm_1m.csv")).unwrap()
}

fn points(text: &str) -> Vec<(f64, f64)> {
    text.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<f64> = l.split(',').take(2).map(|x| x.parse().unwrap()).collect();
            (f[0], f[1])
        })
        .collect()
}

#[test]
fn tartu_path_fit_is_close_and_smooth() {
    let text = tartu();
    let a = fit_path(&text, "tartu.csv", &CsvPathOptions::default()).unwrap();
    let (mut sum, mut n, mut worst) = (0.0, 0, 0.0f64);
    for (x, y) in points(&text) {
        if let Some(q) = a.project(x, y, None) {
            sum += q.offset * q.offset;
            n += 1;
            worst = worst.max(q.offset.abs());
        }
    }
    let rms = (sum / n as f64).sqrt();
    assert!(
        n >= 714 && rms < 0.03 && worst < 0.2,
        "n {n} rms {rms} worst {worst}"
    );
    // heading and curvature continuous at every element join
    let b = a.boundaries();
    for &s in &b[1..b.len() - 1] {
        let (p, q) = (a.pose_at(s - 1e-6), a.pose_at(s + 1e-6));
        assert!(sttrack::angle::wrap_pi(p.heading - q.heading).abs() < 1e-6);
        assert!(
            (p.curvature - q.curvature).abs() < 1e-5,
            "{s}: {} {}",
            p.curvature,
            q.curvature
        );
    }
    // 5 cm of noise does not become curvature spikes
    let mut seed: u64 = 7;
    let mut gauss = || {
        let mut s = 0.0;
        for _ in 0..12 {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            s += (seed >> 11) as f64 / (1u64 << 53) as f64;
        }
        s - 6.0
    };
    let mut noisy = String::from("x,y\n");
    for (x, y) in points(&text) {
        noisy += &format!("{},{}\n", x + 0.05 * gauss(), y + 0.05 * gauss());
    }
    let b = fit_path(&noisy, "noisy.csv", &CsvPathOptions::default()).unwrap();
    let mut dk = 0.0f64;
    let mut s = 2.0;
    while s < b.length() - 2.0 {
        let p = b.pose_at(s);
        let q = a.project(p.x, p.y, None).unwrap();
        dk = dk.max((p.curvature - q.pose.curvature).abs());
        s += 0.5;
    }
    assert!(dk < 0.015, "curvature changed by {dk} 1/m");
}

#[test]
fn latitude_longitude_csv() {
    // points 10 m apart going north-east around 58.38 N
    let mut csv = String::from("latitude,longitude\n");
    for i in 0..40 {
        let d = i as f64 * 10.0;
        let lat = 58.385345 + d * std::f64::consts::FRAC_1_SQRT_2 / 111_300.0;
        let lon = 26.726272
            + d * std::f64::consts::FRAC_1_SQRT_2 / (111_300.0 * 58.385345f64.to_radians().cos());
        csv += &format!("{lat:.9},{lon:.9}\n");
    }
    let a = parse_road(csv.as_bytes(), "ll.csv", &RoadOptions::default()).unwrap();
    assert!((a.length() - 390.0).abs() < 2.0, "{}", a.length());
    let p = a.pose_at(200.0);
    assert!(
        (p.heading - std::f64::consts::FRAC_PI_4).abs() < 0.01,
        "{}",
        p.heading
    );
}

#[test]
fn gbk_and_station_notation() {
    let icd = "K1+000.000\n1000.0, 2000.0, 0.0\n1, 50.0\n0, 0, 0\n";
    let (gbk, _, _) = encoding_rs::GBK.encode(icd);
    let a = parse_road(&gbk, "a.ICD", &RoadOptions::default()).unwrap();
    assert_eq!(a.start_station(), 1000.0);
    // a GBK-only byte sequence (not UTF-8) in a CSV header still decodes
    let mut csv = encoding_rs::GBK.encode("x,y,备注\n").0.into_owned();
    for i in 0..10 {
        csv.extend_from_slice(format!("{},{},a\n", i as f64, 0.0).as_bytes());
    }
    assert!(std::str::from_utf8(&csv).is_err());
    let b = parse_road(&csv, "p.csv", &RoadOptions::default()).unwrap();
    assert!((b.length() - 9.0).abs() < 1e-6);
}

#[test]
fn bad_input_names_file_and_line() {
    let o = RoadOptions::default();
    let cases: &[(&str, &str, &str)] = &[
        (
            "0\n1, 2, 0\n1, abc\n0,0,0\n",
            "a.ICD",
            "a.ICD:3: expected a number for length, got \"abc\"",
        ),
        (
            "0\n1, 2, 0\n5, 3\n0,0,0\n",
            "a.ICD",
            "a.ICD:3: unknown element code \"5\"",
        ),
        (
            "0\n1, 2, 0\n1, -3\n0,0,0\n",
            "a.ICD",
            "a.ICD:3: length must be positive, got -3",
        ),
        (
            "0\n1, 2, 0\n2, 100, 10, 3\n",
            "a.ICD",
            "a.ICD:3: direction must be 1 or -1",
        ),
        (
            "-1 0 0 K0+0x0\n-2 100 0\n",
            "a.JD",
            "a.JD:1: expected a station for K0",
        ),
        (
            "-1 0 0 0\n7 1 1\n-2 100 0\n",
            "a.JD",
            "a.JD:2: unknown row code \"7\"",
        ),
        (
            "-1 0 0 0\n3 100 0 1e10 L0 200 L0 1e10\n-2 100 100\n",
            "a.JD",
            "a.JD: JD1: tangent JD0→JD1 is 100.000000 m",
        ),
        (
            "-1 0 0 0\n3 100 0 1e10 L0 100 L0 1e10\n",
            "a.JD",
            "a.JD:2: missing `-2 X Y` end row",
        ),
        (
            "-1 0 0 0\n3 100 0 1e10 0 100 L0 1e10\n-2 100 100\n",
            "a.JD",
            "a.JD:2: spiral lengths must be written `L<length>`",
        ),
        (
            "<OpenDRIVE><road id=\"1\" length=\"x\"/></OpenDRIVE>",
            "r.xodr",
            "r.xodr: /OpenDRIVE/road[@id='1']: attribute `length`: expected a number, got \"x\"",
        ),
        (
            "<OpenDRIVE><road id=\"1\" length=\"1\"><planView><geometry s=\"0\" x=\"0\" y=\"0\" length=\"1\"><line/></geometry></planView></road></OpenDRIVE>",
            "r.xodr",
            "r.xodr: /OpenDRIVE/road[@id='1']/planView/geometry[1]: missing attribute `hdg`",
        ),
        (
            "<OpenDRIVE><road id=\"1\" length=\"1\"><planView><geometry s=\"0\" x=\"0\" y=\"0\" hdg=\"0\" length=\"1\"><clothoid/></geometry></planView></road></OpenDRIVE>",
            "r.xodr",
            "r.xodr: /OpenDRIVE/road[@id='1']/planView/geometry[1]/clothoid: unknown geometry <clothoid>",
        ),
        (
            "x,y\n1,2\n3,oops\n",
            "p.csv",
            "p.csv:3: expected a number for y, got \"oops\"",
        ),
    ];
    for (text, name, want) in cases {
        let m = err_text(text.as_bytes(), name, &o);
        assert!(m.starts_with(want), "{name}: got {m:?}, want {want:?}");
        assert!(!m.contains('\n'));
    }
    assert!(matches!(
        parse_road(b"", "x.dat", &o),
        Err(RoadError::UnknownFormat { .. })
    ));
    assert_eq!(RoadFormat::from_name("A.JD"), Some(RoadFormat::Jd));
}

#[test]
fn inconsistent_pi_tables_name_the_pi() {
    let o = RoadOptions::default();
    // two curves whose tangents overlap on a 100 m leg
    let overlap = "-1 0 0 0\n3 0 1000 1e10 L100 500 L100 1e10\n3 100 1000 1e10 L100 500 L100 1e10\n-2 100 2000\n";
    let m = err_text(overlap.as_bytes(), "o.JD", &o);
    assert!(
        m.starts_with("o.JD: JD2: tangent JD1→JD2 is 100.000000 m, shorter than"),
        "{m}"
    );
    // spirals too long for a 10° deflection
    let long = "-1 0 0 0\n3 0 1000 1e10 L300 500 L300 1e10\n-2 173.648 1984.808\n";
    let m = err_text(long.as_bytes(), "l.JD", &o);
    assert!(
        m.starts_with("l.JD: JD1: spirals Ls1 = 300.000 m and Ls2 = 300.000 m turn"),
        "{m}"
    );
}

#[test]
fn sub_range_from_options() {
    let opts = RoadOptions {
        from_station: Some(5000.0),
        to_station: Some(6600.0),
        ..Default::default()
    };
    let a = load_road(&fx("cn_alignment_srbpy/M1K-0312.JD"), &opts).unwrap();
    let full: Alignment = load_road(
        &fx("cn_alignment_srbpy/M1K-0312.JD"),
        &RoadOptions::default(),
    )
    .unwrap();
    assert_eq!(a.start_station(), 5000.0);
    assert!((a.end_station() - 6600.0).abs() < 1e-9);
    let (p, q) = (a.pose_at(6000.0), full.pose_at(6000.0));
    assert_eq!((p.x, p.y), (q.x, q.y));
}

#[test]
fn left_lane_route_runs_backwards_through_the_junction() {
    let text = std::fs::read_to_string(fx("esmini/highway_merge.xodr")).unwrap();
    let od = OpenDrive::parse(&text, "highway_merge.xodr").unwrap();
    let steps = od.find_route("2", 1).unwrap();
    let got: Vec<(&str, Option<i32>, bool)> = steps
        .iter()
        .map(|s| (s.road.as_str(), s.lane, s.reversed))
        .collect();
    assert_eq!(
        got,
        vec![
            ("2", Some(1), true),
            ("3", Some(1), true),
            ("0", Some(1), true)
        ]
    );
    let a = od.route_alignment(&steps).unwrap();
    assert!((a.length() - 230.0).abs() < 1.0, "{}", a.length());
    let b = a.boundaries();
    for &s in &b[1..b.len() - 1] {
        let (p, q) = (a.pose_at(s - 1e-7), a.pose_at(s + 1e-7));
        assert!((p.x - q.x).hypot(p.y - q.y) < 2e-3, "gap at {s}");
    }
    // ends 1.5 m left of road 0's reference line at its start, heading west
    let e = a.pose_at(a.end_station());
    assert!(
        (e.x - 0.0).abs() < 1e-6 && (e.y - 1.5).abs() < 1e-6,
        "{e:?}"
    );
    assert!((e.heading.abs() - std::f64::consts::PI).abs() < 1e-9);
}

/// A LandXML `<Curve>` may omit `radius` (and `length`): the radius is |Start − Center| and the
/// length the swept angle times it. A hand-worked quarter circle: east along a 100 m line, then
/// left around the centre 100 m north of the line's end.
#[test]
fn landxml_curve_without_radius_takes_it_from_the_centre() {
    let xml = r#"<LandXML><Alignments><Alignment name="Q" staStart="0"><CoordGeom>
<Line><Start>0 0</Start><End>0 100</End></Line>
<Curve rot="ccw"><Start>0 100</Start><Center>100 100</Center><End>100 200</End></Curve>
</CoordGeom></Alignment></Alignments></LandXML>"#;
    let road = parse_road(xml.as_bytes(), "q.xml", &RoadOptions::default()).unwrap();
    let quarter = std::f64::consts::FRAC_PI_2 * 100.0;
    assert!(
        (road.length() - (100.0 + quarter)).abs() < 1e-9,
        "{}",
        road.length()
    );
    let end = road.pose_at(road.end_station());
    assert!(
        (end.x - 200.0).abs() < 1e-9 && (end.y - 100.0).abs() < 1e-9,
        "{end:?}"
    );
    assert!((end.heading - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    assert!((end.curvature - 0.01).abs() < 1e-12);
    // a stated length that agrees with the geometry is kept; one that does not is an error
    let with_len = xml.replace(
        "<Curve rot=\"ccw\">",
        &format!("<Curve rot=\"ccw\" length=\"{quarter}\">"),
    );
    let same = parse_road(with_len.as_bytes(), "q.xml", &RoadOptions::default()).unwrap();
    assert!((same.length() - road.length()).abs() < 1e-9);
    let wrong = xml.replace("<Curve rot=\"ccw\">", "<Curve rot=\"ccw\" length=\"150\">");
    let m = err_text(wrong.as_bytes(), "q.xml", &RoadOptions::default());
    assert!(
        m.contains("/CoordGeom/Curve[1]: no `radius`") && m.contains("`length` is 150"),
        "{m}"
    );
    // a centre on the start point gives no radius; the element is named by its own kind and
    // index (the first <Curve>, though the second element)
    let bad = xml.replace("<Center>100 100</Center>", "<Center>0 100</Center>");
    let m = err_text(bad.as_bytes(), "q.xml", &RoadOptions::default());
    assert!(
        m.contains("/CoordGeom/Curve[1]: radius must be positive"),
        "{m}"
    );
}

/// `--lane` without a road id in a file of several roads is an error listing the roads (it
/// used to give the lane of road 0 without a word).
#[test]
fn a_lane_without_its_road_is_an_error_listing_the_roads() {
    let f = fx("esmini/highway_merge.xodr");
    let bytes = std::fs::read(&f).unwrap();
    let opts = RoadOptions {
        lane: Some(-2),
        ..Default::default()
    };
    let m = err_text(&bytes, "highway_merge.xodr", &opts);
    let od = OpenDrive::parse(std::str::from_utf8(&bytes).unwrap(), "highway_merge.xodr").unwrap();
    let ids = od.road_ids();
    assert!(ids.len() > 1);
    assert!(
        m.contains("lane -2 needs a road id (`--road-id`)")
            && m.contains(&format!(
                "the file has {} roads ({})",
                ids.len(),
                ids.join(", ")
            )),
        "{m}"
    );
    // with the road id it is that road's lane
    let with = RoadOptions {
        road: Some("2".into()),
        lane: Some(-2),
        ..Default::default()
    };
    assert!(parse_road(&bytes, "highway_merge.xodr", &with).is_ok());
}
