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
