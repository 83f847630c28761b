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
