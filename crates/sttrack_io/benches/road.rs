//! Road benchmarks: stakeout of 20 km at 1 m, loading a 3 MB OpenDRIVE file, 10⁶ projections.
//!
//! Run: `cargo bench -p sttrack_io --bench road`.

use std::hint::black_box;
use sttrack::road::{Alignment, ElementSpec, ReferencePath};
use sttrack_io::road::{RoadOptions, parse_road, stakeout_csv, stakeout_stations};

fn main() {
    divan::main();
}

/// A 20 km expressway: repeated line – spiral – arc – spiral groups, alternating turns.
fn road_20km() -> Alignment {
    let mut specs = Vec::new();
    let mut total = 0.0;
    let mut sign = 1.0;
    while total < 20_000.0 {
        let k = sign / 1200.0;
        specs.push(ElementSpec::Line { length: 800.0 });
        specs.push(ElementSpec::Clothoid {
            length: 200.0,
            curvature_start: 0.0,
            curvature_end: k,
        });
        specs.push(ElementSpec::Arc {
            length: 600.0,
            curvature: k,
        });
        specs.push(ElementSpec::Clothoid {
            length: 200.0,
            curvature_start: k,
            curvature_end: 0.0,
        });
        total += 1800.0;
        sign = -sign;
    }
    let a = Alignment::from_elements(484_401.0, 9_845_273.0, 1.0, 0.0, &specs).unwrap();
    a.sub(0.0, 20_000.0).unwrap()
}

#[divan::bench(sample_count = 20)]
fn stakeout_20km_1m(b: divan::Bencher) {
    let a = road_20km();
    b.bench(|| {
        let st = stakeout_stations(&a, 1.0);
        black_box(stakeout_csv(&a, &st, false))
    });
}

/// multi_intersections.xodr (0.5 MB) with its roads repeated under new ids up to ~3 MB.
fn big_xodr() -> Vec<u8> {
    let src = include_str!("../tests/fixtures/esmini/multi_intersections.xodr");
    let start = src.find("<road ").unwrap();
    let end = src.rfind("</road>").unwrap() + "</road>".len();
    let roads = &src[start..end];
    let mut out = String::with_capacity(3_200_000);
    out.push_str(&src[..end]);
    let mut copy = 1;
    while out.len() < 3_000_000 {
        out.push('\n');
        out.push_str(&roads.replace("<road id=\"", &format!("<road id=\"c{copy}_")));
        copy += 1;
    }
    out.push_str(&src[end..]);
    out.into_bytes()
}

#[divan::bench(sample_count = 10)]
fn load_opendrive_3mb(b: divan::Bencher) {
    let bytes = big_xodr();
    assert!(bytes.len() >= 3_000_000);
    let opts = RoadOptions::default();
    b.bench(|| black_box(parse_road(&bytes, "big.xodr", &opts).unwrap()));
}

#[divan::bench(sample_count = 5)]
fn project_1e6_sequential(b: divan::Bencher) {
    let a = road_20km();
    // a vehicle 1.5 m left of the centre line, one query every 2 cm, warm-started
    let pts: Vec<(f64, f64)> = (0..1_000_000)
        .map(|i| {
            let p = a.pose_at(i as f64 * 0.02);
            let (s, c) = p.heading.sin_cos();
            (p.x - 1.5 * s, p.y + 1.5 * c)
        })
        .collect();
    let _ = a.project(pts[0].0, pts[0].1, None); // builds the sample table
    b.bench(|| {
        let mut hint = None;
        let mut acc = 0.0;
        for &(x, y) in &pts {
            let q = a.project(x, y, hint).unwrap();
            hint = Some(q.pose.s);
            acc += q.offset;
        }
        black_box(acc)
    });
}
