//! Envelopes for merging taken from a real sweep's results at a quantile.

use assert_cmd::Command;
use std::collections::BTreeMap;
use sttrack_io::merging::{envelope_from_sweep, read_envelopes};

#[test]
fn envelope_is_the_quantile_over_the_sweep_cases() {
    let tmp = tempfile::tempdir().unwrap();
    Command::cargo_bin("sttrack")
        .unwrap()
        .current_dir(tmp.path())
        .args(["-q", "sweep", "--scenario", "straight_30", "--out", "sw"])
        .args([
            "--grid",
            "controller=paper,speed-pid; localisation=real-vehicle; seed=1..4",
        ])
        .assert()
        .success();
    let (manifest, _, rows) = sttrack_io::results::read_dir(&tmp.path().join("sw")).unwrap();
    let col = |n: &str| manifest.metrics.iter().position(|m| m == n).unwrap();
    let paper: Vec<&Vec<f64>> = rows
        .iter()
        .filter(|r| r.case.get("controller").unwrap().canonical() == "paper")
        .map(|r| r.result.as_ref().unwrap())
        .collect();
    assert_eq!(paper.len(), 4);
    let max_of =
        |i: usize, f: fn(f64) -> f64| paper.iter().map(|m| f(m[i])).fold(f64::MIN, f64::max);
    std::fs::write(
        tmp.path().join("env.toml"),
        "[vehicles.m1]\nsweep = \"sw\"\nquantile = 1.0\nwhere = { controller = \"paper\" }\n\n\
         [vehicles.m2]\nsweep = \"sw\"\nquantile = 0.5\n",
    )
    .unwrap();
    let env = read_envelopes(&tmp.path().join("env.toml")).unwrap();
    let m1 = env.get("m1").unwrap();
    // quantile 1 = the largest over the four paper cases
    assert_eq!(m1.max_lead_m, max_of(col("lead_lag_max"), |x| x.max(0.0)));
    assert_eq!(m1.max_lag_m, max_of(col("lead_lag_min"), |x| (-x).max(0.0)));
    assert_eq!(m1.max_lateral_m, max_of(col("lateral_max_abs"), |x| x));
    assert!(
        m1.max_lateral_m > 0.0,
        "real-vehicle noise gives a lateral envelope"
    );
    // the median over all eight cases lies within the range of the cases
    let m2 = env.get("m2").unwrap();
    assert!(
        m2.max_lateral_m
            <= envelope_from_sweep(&tmp.path().join("sw"), 1.0, &BTreeMap::new())
                .unwrap()
                .max_lateral_m
    );
    // the book's example (docs/src/merging.md, the `toml` block after "`sweep = "DIR"`"), read
    // beside this very sweep: the type-7 quantile 0.999 of the four paper cases, h = 3 · 0.999
    // = 2.997 between the third and fourth smallest value
    let book = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/src/merging.md"),
    )
    .unwrap();
    let from = book
        .find("`sweep = \"DIR\"`")
        .expect("merging.md explains `sweep`");
    let block = book[from..]
        .split_once("```toml\n")
        .and_then(|(_, rest)| rest.split_once("```"))
        .expect("a toml block after it")
        .0;
    assert!(
        !book.contains("Not done: envelopes from a sweep"),
        "merging.md must not call the sweep envelopes not done"
    );
    std::fs::write(tmp.path().join("book.toml"), block).unwrap();
    let r1 = read_envelopes(&tmp.path().join("book.toml"))
        .unwrap()
        .get("r1")
        .unwrap();
    let p999 = |i: usize, f: fn(f64) -> f64| {
        let mut v: Vec<f64> = paper.iter().map(|m| f(m[i])).collect();
        v.sort_by(f64::total_cmp);
        v[2] + 0.997 * (v[3] - v[2])
    };
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
    assert!(
        close(r1.max_lead_m, p999(col("lead_lag_max"), |x| x.max(0.0))),
        "{r1:?}"
    );
    assert!(
        close(r1.max_lag_m, p999(col("lead_lag_min"), |x| (-x).max(0.0))),
        "{r1:?}"
    );
    assert!(
        close(r1.max_lateral_m, p999(col("lateral_max_abs"), |x| x)),
        "{r1:?}"
    );
    // a filter that matches nothing and a bad quantile are errors naming the vehicle
    std::fs::write(
        tmp.path().join("bad.toml"),
        "[vehicles.r]\nsweep = \"sw\"\nwhere = { controller = \"nope\" }\n",
    )
    .unwrap();
    let e = read_envelopes(&tmp.path().join("bad.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("vehicle `r`") && e.contains("no successful case matches"),
        "{e}"
    );
    std::fs::write(
        tmp.path().join("bad2.toml"),
        "[vehicles.r]\nsweep = \"sw\"\nquantile = 2.0\n",
    )
    .unwrap();
    let e = read_envelopes(&tmp.path().join("bad2.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("quantile 2 is not within 0..1"), "{e}");
}
