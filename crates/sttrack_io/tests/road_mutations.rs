//! Deterministic mutation smoke test of every road parser (the cargo-fuzz targets in `fuzz/`
//! search much further): mutated real files must give a value or an error, never a panic, and
//! whatever is accepted must evaluate to finite poses.

use std::path::PathBuf;
use sttrack::road::ReferencePath;
use sttrack_io::road::{RoadOptions, parse_road};

fn fx(p: &str) -> Vec<u8> {
    std::fs::read(
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fixtures")
            .join(p),
    )
    .unwrap()
}

struct Lcg(u64);
impl Lcg {
    fn next(&mut self, n: usize) -> usize {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 33) as usize) % n.max(1)
    }
}

const TOKENS: &[&[u8]] = &[
    b"nan", b"-1", b"0", b"1e400", b"inf", b"K1+2", b"\"", b"<", b"L", b",", b"\n", b"-0",
];

fn mutate(src: &[u8], rng: &mut Lcg) -> Vec<u8> {
    let mut v = src.to_vec();
    for _ in 0..1 + rng.next(4) {
        let at = rng.next(v.len());
        match rng.next(4) {
            0 => v.truncate(at),
            1 => {
                let t = TOKENS[rng.next(TOKENS.len())];
                let end = (at + 1 + rng.next(6)).min(v.len());
                v.splice(at..end, t.iter().copied());
            }
            2 => {
                if let Some(b) = v.get_mut(at) {
                    *b ^= 1 << rng.next(8);
                }
            }
            _ => {
                let end = (at + rng.next(200)).min(v.len());
                let chunk = v[at..end].to_vec();
                v.splice(at..at, chunk);
            }
        }
    }
    v
}

#[test]
fn mutated_road_files_never_panic() {
    let files = [
        ("cn_alignment_srbpy/L1K-0312.JD", "m.JD"),
        ("cn_alignment_srbpy/L1K-0312.ICD", "m.ICD"),
        ("esmini/highway_merge.xodr", "m.xodr"),
        ("esmini/lane_width_and_offset.xodr", "m.xodr"),
        ("asam_qc_opendrive/Ex_Line-Spiral-Arc.xodr", "m.xodr"),
    ];
    let mut rng = Lcg(2024);
    let mut accepted = 0;
    for (f, name) in files {
        let src = fx(f);
        for _ in 0..100 {
            let m = mutate(&src, &mut rng);
            for opts in [
                RoadOptions::default(),
                RoadOptions {
                    lane: Some(-1),
                    route: Some(vec!["1".into()]),
                    ..Default::default()
                },
            ] {
                let r = parse_road(&m, name, &opts);
                if let Ok(a) = r {
                    accepted += 1;
                    for i in 0..=4 {
                        let p = a.pose_at(a.start_station() + a.length() * f64::from(i) / 4.0);
                        assert!(p.heading.is_finite() && p.curvature.is_finite(), "{f}");
                    }
                }
            }
        }
    }
    // enough mutants get through to exercise the road code (50 with this seed; .ICD mutants
    // that lose the `0,0,0` end marker are refused as cut short)
    assert!(accepted >= 40, "{accepted}");
    // a short CSV path
    let mut csv = String::from("x,y\n");
    for i in 0..40 {
        csv += &format!("{},{}\n", i as f64, (i as f64 * 0.1).sin());
    }
    let a = parse_road(csv.as_bytes(), "m.csv", &RoadOptions::default()).unwrap();
    assert!((a.length() - 39.0).abs() < 0.5, "{}", a.length());
    for _ in 0..100 {
        let m = mutate(csv.as_bytes(), &mut rng);
        if let Ok(a) = parse_road(&m, "m.csv", &RoadOptions::default()) {
            let p = a.pose_at(a.start_station() + a.length() / 2.0);
            assert!(p.heading.is_finite() && p.curvature.is_finite());
        }
    }
}
