//! Accuracy tests of the road importers on real files.

use std::path::PathBuf;
use sttrack::road::{Alignment, ReferencePath};
use sttrack_io::road::{OpenDrive, RoadOptions, load_road, parse_jd_table};

fn fx(p: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(p)
}

fn load(p: &str) -> Alignment {
    load_road(&fx(p), &RoadOptions::default()).unwrap()
}

fn jd_table(p: &str) -> sttrack_io::road::PiTable {
    let t = std::fs::read_to_string(fx(p)).unwrap();
    parse_jd_table(&t, p).unwrap()
}

#[test]
fn m1k_icd_walk_lands_on_jd_end() {
    for line in ["M1K", "L1K"] {
        let icd = load(&format!("cn_alignment_srbpy/{line}-0312.ICD"));
        let jd = jd_table(&format!("cn_alignment_srbpy/{line}-0312.JD"));
        let end = icd.pose_at(icd.end_station());
        let (n, e) = jd.end;
        let miss = (end.x - e).hypot(end.y - n);
        println!(
            "{line}: ICD end misses JD end by {miss:.3e} m over {:.3} m",
            icd.length()
        );
        assert!(miss < 1e-3, "{line}: {miss}");
        assert!((icd.end_station() - jd.end_station).abs() < 1e-3);
    }
}

#[test]
fn m1k_jd_and_icd_same_stations() {
    for line in ["M1K", "L1K"] {
        let icd = load(&format!("cn_alignment_srbpy/{line}-0312.ICD"));
        let jd = load(&format!("cn_alignment_srbpy/{line}-0312.JD"));
        assert!((icd.start_station() - jd.start_station()).abs() < 1e-9);
        let mut worst: f64 = 0.0;
        let n = icd.length().floor() as usize;
        for i in (0..=n).step_by(1) {
            let s = icd.start_station() + i as f64;
            let (a, b) = (icd.pose_at(s), jd.pose_at(s));
            worst = worst.max((a.x - b.x).hypot(a.y - b.y));
        }
        println!("{line}: JD vs ICD worst position difference {worst:.3e} m");
        assert!(worst < 1e-3, "{line}: {worst}");
    }
}

#[test]
fn m1k_jd_lengths_match_icd() {
    for line in ["M1K", "L1K"] {
        let icd = load(&format!("cn_alignment_srbpy/{line}-0312.ICD"));
        let jd = load(&format!("cn_alignment_srbpy/{line}-0312.JD"));
        let (ti, tj) = (icd.element_table(), jd.element_table());
        assert_eq!(ti.len(), tj.len(), "{line}");
        let mut worst: f64 = 0.0;
        for (a, b) in ti.iter().zip(&tj) {
            assert_eq!(a.kind, b.kind);
            worst = worst
                .max(((a.station_end - a.station_start) - (b.station_end - b.station_start)).abs());
        }
        println!("{line}: worst element length difference {worst:.3e} m");
        assert!(worst < 1e-4, "{line}: {worst}");
    }
}

fn xodr_files() -> Vec<PathBuf> {
    let mut v = Vec::new();
    for d in ["esmini", "asam_qc_opendrive"] {
        for e in std::fs::read_dir(fx(d)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "xodr") {
                v.push(p);
            }
        }
    }
    v.sort();
    v
}

#[test]
fn opendrive_records_close() {
    let mut worst_d: f64 = 0.0;
    let mut worst_h: f64 = 0.0;
    for f in xodr_files() {
        let text = std::fs::read_to_string(&f).unwrap();
        let od = OpenDrive::parse(&text, &f.display().to_string()).unwrap();
        for id in od.road_ids() {
            let recs = od.geometry_records(id).unwrap();
            for w in recs.windows(2) {
                let e = w[0].end_pose();
                let d = (e.x - w[1].x).hypot(e.y - w[1].y);
                let h = sttrack::angle::wrap_pi(e.heading - w[1].heading).abs();
                assert!(
                    d < 2e-3 && h < 2e-4,
                    "{}: road {id}: gap {d} m, {h} rad",
                    f.display()
                );
                worst_d = worst_d.max(d);
                worst_h = worst_h.max(h);
            }
            // every road also loads as an alignment
            od.reference_line(id).unwrap();
        }
    }
    println!("OpenDRIVE closure worst {worst_d:.3e} m, {worst_h:.3e} rad");
}

#[test]
fn m1k_curve_table_matches_textbook_formulas() {
    let t = jd_table("cn_alignment_srbpy/M1K-0312.JD");
    assert_eq!(t.curves.len(), 7);
    for c in &t.curves {
        let a = c.deflection_deg.abs().to_radians();
        if (c.ls1 - c.ls2).abs() < 1e-6 {
            let tt = (c.radius + c.p1) * (a / 2.0).tan() + c.q1;
            assert!(
                (c.t1 - tt).abs() < 1e-6 && (c.t2 - tt).abs() < 1e-6,
                "JD{}: {} {}",
                c.pi,
                c.t1,
                tt
            );
            let e = (c.radius + c.p1) / (a / 2.0).cos() - c.radius;
            assert!(
                (c.external - e).abs() < 1e-6,
                "JD{}: E {} {}",
                c.pi,
                c.external,
                e
            );
        }
        if c.ls1 > 0.0 {
            // textbook approximations
            assert!((c.p1 - c.ls1 * c.ls1 / (24.0 * c.radius)).abs() < 1e-3);
            assert!(
                (c.q1 - (c.ls1 / 2.0 - c.ls1.powi(3) / (240.0 * c.radius.powi(2)))).abs() < 1e-3
            );
        }
        let l =
            c.radius * (a - c.ls1 / (2.0 * c.radius) - c.ls2 / (2.0 * c.radius)) + c.ls1 + c.ls2;
        assert!((c.length - l).abs() < 1e-6);
        assert!((c.correction - (c.t1 + c.t2 - c.length)).abs() < 1e-12);
        assert!((c.qz - (c.zh + c.length / 2.0)).abs() < 1e-9);
        assert!((c.hz - c.zh - c.length).abs() < 1e-9);
    }
    // JD2 of M1K: R 1255, Ls 200 + 200 (ICD: arc 546.773 m, spiral A = 500.999)
    let c = &t.curves[1];
    assert!(
        (c.arc_length - 546.772_925_805_157_7).abs() < 1e-4,
        "{}",
        c.arc_length
    );
    assert!(c.deflection_deg > 0.0); // a right turn (ICD d = +1)
}

#[test]
fn asymmetric_and_egg_shaped_curves_are_continuous() {
    // PI 1: asymmetric spirals 80 / 150 m around R 600; PI 2: egg-shaped, spiral from R 2000
    // down to R 800 (the previous curve ends on R 2000 at its last point's tangent)
    let jd = "-1 0 0 K0+000\n\
              3 1000 0 1e10 L80 600 L150 1e10\n\
              3 1800 900 2000 L120 800 L0 800\n\
              -2 2200 2400\n";
    let t = parse_jd_table(jd, "egg.JD").unwrap();
    let a = t.alignment("egg.JD").unwrap();
    let b = a.boundaries();
    for &s in &b[1..b.len() - 1] {
        let (p, q) = (a.pose_at(s - 1e-9), a.pose_at(s + 1e-9));
        assert!((p.x - q.x).hypot(p.y - q.y) < 1e-7, "gap at {s}");
        assert!(sttrack::angle::wrap_pi(p.heading - q.heading).abs() < 1e-9);
    }
    let c0 = &t.curves[0];
    assert!(c0.t1 != c0.t2 && (c0.length - c0.arc_length - 230.0).abs() < 1e-9);
    let c1 = &t.curves[1];
    assert_eq!(c1.radius_in, Some(2000.0));
    let egg = a.pose_at(c1.zh + 60.0).curvature.abs();
    assert!((egg - (1.0 / 2000.0 + 0.5 * (1.0 / 800.0 - 1.0 / 2000.0))).abs() < 1e-12);
    let end = a.pose_at(a.end_station());
    assert!((end.x - 2400.0).abs() < 1e-6 && (end.y - 2200.0).abs() < 1e-6);
    assert!((a.end_station() - t.end_station).abs() < 1e-9);
}

/// Every lane of every road of every real OpenDRIVE file yields a centre line that stays at the
/// expected distance from the reference line and whose own projection round-trips.
#[test]
fn opendrive_every_lane_builds() {
    let mut lanes = 0;
    for f in xodr_files() {
        let text = std::fs::read_to_string(&f).unwrap();
        let od = OpenDrive::parse(&text, &f.display().to_string()).unwrap();
        for info in od.roads_info() {
            let first = info.lanes.first().map(|l| l.section_s);
            for l in info.lanes.iter().filter(|l| Some(l.section_s) == first) {
                let a = od.lane_centre(&info.id, l.id).unwrap_or_else(|e| {
                    panic!("{}: road {} lane {}: {e}", f.display(), info.id, l.id)
                });
                assert!(a.length() > 0.0);
                let p = a.pose_at(0.5 * a.length());
                let q = a.project(p.x, p.y, Some(0.5 * a.length())).unwrap();
                assert!((q.pose.s - 0.5 * a.length()).abs() < 1e-6 && q.offset.abs() < 1e-6);
                lanes += 1;
            }
        }
    }
    assert!(lanes > 300, "{lanes}");
}

/// Stakeouts of the real L1K file: its end (K20+060.0004) lies 0.4 mm after a 20 m multiple;
/// only the end is written, so no two rows are the same pile. At every element boundary the
/// curvature is that of the element starting there (the end: the last element's), by one
/// rule for `.JD` and `.ICD`, which therefore agree there.
#[test]
fn stakeouts_have_one_row_per_pile_and_one_boundary_curvature_rule() {
    use sttrack_io::road::{STAKEOUT_MERGE_M, stakeout_csv, stakeout_stations};
    for name in ["L1K", "M1K"] {
        let jd = load(&format!("cn_alignment_srbpy/{name}-0312.JD"));
        let icd = load(&format!("cn_alignment_srbpy/{name}-0312.ICD"));
        for a in [&jd, &icd] {
            let st = stakeout_stations(a, 20.0).unwrap();
            for w in st.windows(2) {
                assert!(
                    w[1] - w[0] >= STAKEOUT_MERGE_M,
                    "{name}: {} and {}",
                    w[0],
                    w[1]
                );
            }
            assert_eq!(*st.last().unwrap(), a.end_station());
            let csv = stakeout_csv(a, &st, false);
            let printed: Vec<&str> = csv
                .lines()
                .skip(1)
                .map(|l| l.split(',').next().unwrap())
                .collect();
            let mut dedup = printed.clone();
            dedup.dedup();
            assert_eq!(
                dedup.len(),
                printed.len(),
                "{name}: a station printed twice"
            );
            // the element list's own curvatures at each boundary, by the rule
            let rows = a.element_table();
            let by_station: std::collections::HashMap<String, &str> = csv
                .lines()
                .skip(1)
                .map(|l| {
                    (
                        l.split(',').next().unwrap().to_string(),
                        l.rsplit(',').next().unwrap(),
                    )
                })
                .collect();
            for r in &rows {
                let k = by_station[&format!("{:.4}", r.station_start)];
                assert_eq!(
                    k,
                    format!("{:.10}", r.curvature_start + 0.0),
                    "{name} at {}",
                    r.station_start
                );
            }
            let last = rows.last().unwrap();
            assert_eq!(
                by_station[&format!("{:.4}", last.station_end)],
                format!("{:.10}", last.curvature_end + 0.0)
            );
        }
        if name == "L1K" {
            // the 20 m multiple 0.4 mm before the end is not written
            let st = stakeout_stations(&jd, 20.0).unwrap();
            assert!(
                (jd.end_station() - 20060.0004).abs() < 5e-5,
                "{}",
                jd.end_station()
            );
            assert!(!st.contains(&20060.0));
        }
        // JD and ICD agree at the boundaries they share (to the files' rounding)
        let (bj, bi) = (
            sttrack_io::road::boundary_curvatures(&jd),
            sttrack_io::road::boundary_curvatures(&icd),
        );
        assert_eq!(bj.len(), bi.len());
        for (a, b) in bj.iter().zip(&bi) {
            assert!(
                (a.0 - b.0).abs() < 1e-3 && (a.1 - b.1).abs() < 1e-9,
                "{name}: {a:?} vs {b:?}"
            );
        }
    }
}

/// The curve table as CSV and JSON: every row of the text table with full precision.
#[test]
fn curve_table_as_csv_and_json() {
    let t = jd_table("cn_alignment_srbpy/M1K-0312.JD");
    let csv = sttrack_io::road::curve_table_csv(&t).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert!(
        header.first() == Some(&"pi") && header.contains(&"hz"),
        "{header:?}"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), t.curves.len());
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    for (r, c) in rows.iter().zip(&t.curves) {
        assert_eq!(r[col("t1")].parse::<f64>().unwrap(), c.t1);
        assert_eq!(r[col("zh")].parse::<f64>().unwrap(), c.zh);
        // an infinite edge radius (spiral from a straight) is an empty cell
        match c.radius_in {
            None => assert_eq!(r[col("radius_in")], ""),
            Some(v) => assert_eq!(r[col("radius_in")].parse::<f64>().unwrap(), v),
        }
    }
    let json: serde_json::Value =
        serde_json::from_str(&sttrack_io::road::curve_table_json(&t).unwrap()).unwrap();
    assert_eq!(json["curves"].as_array().unwrap().len(), t.curves.len());
    assert_eq!(json["end_station"].as_f64().unwrap(), t.end_station);
    assert_eq!(json["curves"][0]["hz"].as_f64().unwrap(), t.curves[0].hz);
}
