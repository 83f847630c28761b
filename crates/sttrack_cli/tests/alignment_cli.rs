//! `sttrack alignment` end to end.

use assert_cmd::Command;
use std::path::PathBuf;

fn fx(p: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../sttrack_io/tests/fixtures")
        .join(p)
        .display()
        .to_string()
}

fn sttrack() -> Command {
    Command::cargo_bin("sttrack").unwrap()
}

#[test]
fn stakeout_m1k_stretch() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("stations.csv");
    sttrack()
        .args([
            "alignment",
            "stakeout",
            &fx("cn_alignment_srbpy/M1K-0312.JD"),
        ])
        .args([
            "--from", "K5+000", "--to", "K6+600", "--step", "20m", "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let text = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "station,x,y,heading,curvature");
    // 81 multiples of 20 m plus ZH? no: HY K5+440.501, QZ-free: HY 5640.501, YH 6187.274, HZ 6387.274 and ZH 5440.501
    let stations: Vec<f64> = lines[1..]
        .iter()
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(stations.first(), Some(&5000.0));
    assert_eq!(stations.last(), Some(&6600.0));
    assert_eq!(stations.len(), 81 + 4);
    assert!(stations.iter().any(|s| (s - 5440.5014).abs() < 1e-3));
    // on the circular arc of JD2 (R 1255, right turn): curvature -1/1255
    let row = lines.iter().find(|l| l.starts_with("6000.0000,")).unwrap();
    let k: f64 = row.split(',').nth(4).unwrap().parse().unwrap();
    assert!((k + 1.0 / 1255.0).abs() < 1e-10, "{row}");
}

#[test]
fn stakeout_survey_layout() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.csv");
    sttrack()
        .args([
            "-q",
            "alignment",
            "stakeout",
            &fx("cn_alignment_srbpy/M1K-0312.ICD"),
            "--survey",
            "--step",
            "100",
            "--to",
            "200",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success()
        .stderr("");
    let text = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "station,pile,X,Y,azimuth_deg");
    // start point of the ICD: X 9845273.193055, Y 484401.678521, azimuth 5.7825639707 rad
    assert_eq!(
        lines[1],
        format!(
            "0.0000,K0+000.000,9845273.1931,484401.6785,{:.8}",
            5.7825639707f64.to_degrees()
        )
    );
    assert!(lines[2].starts_with("100.0000,K0+100.000,"));
}

#[test]
fn table_of_m1k_curves() {
    let out = sttrack()
        .args(["alignment", "table", &fx("cn_alignment_srbpy/M1K-0312.JD")])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let body: String = text.lines().skip(1).collect::<Vec<_>>().join("\n");
    insta::assert_snapshot!("m1k_curve_table", body);
}

#[test]
fn element_list_and_info() {
    let out = sttrack()
        .args(["alignment", "table", &fx("esmini/curves.xodr")])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains(" clothoid "), "{text}");
    let out = sttrack()
        .args(["alignment", "info", &fx("esmini/highway_merge.xodr")])
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("5 roads"));
    assert!(text.contains("road 4 \"\": length 30.000 m, junction 1, 1 geometry records, predecessor road 1, successor road 2"), "{text}");
}

#[test]
fn bad_input_one_line_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.ICD");
    std::fs::write(&bad, "0\n1, 2, 0\n1, 10\n9, 1\n0,0,0\n").unwrap();
    let out = dir.path().join("o.csv");
    let a = sttrack()
        .args(["alignment", "stakeout"])
        .arg(&bad)
        .arg("--out")
        .arg(&out)
        .assert()
        .failure();
    let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("bad.ICD:4: unknown element code \"9\""),
        "{err}"
    );
    assert!(!out.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    // unknown lane
    let a = sttrack()
        .args([
            "alignment",
            "stakeout",
            &fx("esmini/highway_merge.xodr"),
            "--road-id",
            "1",
            "--lane",
            "-4",
            "--out",
        ])
        .arg(&out)
        .assert()
        .failure();
    let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    assert!(err.contains("no lane with id -4"), "{err}");
    assert!(!out.exists());
}

/// `alignment table --format csv|json`: the curve table of a JD file and the element list of
/// any road, machine-readable.
#[test]
fn table_as_csv_and_json() {
    let out = sttrack()
        .args([
            "alignment",
            "table",
            &fx("cn_alignment_srbpy/M1K-0312.JD"),
            "--format",
            "csv",
        ])
        .assert()
        .success();
    let csv = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    assert!(
        csv.starts_with("pi,north,east,station,deflection_deg,radius,"),
        "{csv}"
    );
    let out = sttrack()
        .args([
            "alignment",
            "table",
            &fx("cn_alignment_srbpy/M1K-0312.ICD"),
            "--format",
            "json",
        ])
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    let els = v["elements"].as_array().unwrap();
    assert_eq!(els[0]["kind"], "line");
    // the first element of M1K is a 412.4268 m straight (the text table's first row)
    assert!((els[0]["length"].as_f64().unwrap() - 412.4268).abs() < 5e-5);
    let bad = sttrack()
        .args([
            "alignment",
            "table",
            &fx("cn_alignment_srbpy/M1K-0312.ICD"),
            "--format",
            "xml",
        ])
        .assert()
        .failure();
    let err = String::from_utf8(bad.get_output().stderr.clone()).unwrap();
    assert!(
        err.contains("xml") && err.contains("text, csv, json"),
        "{err}"
    );
}

/// `alignment routes`: every route from a road and lane, one a line; `--format json`.
#[test]
fn routes_lists_every_reachable_route() {
    let file = fx("asam_qc_opendrive/Ex_Entry_Exit.xodr");
    let out = sttrack()
        .args([
            "alignment",
            "routes",
            &file,
            "--road-id",
            "300",
            "--lane",
            "-3",
        ])
        .assert()
        .success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 3, "{text}");
    assert_eq!(lines[0], format!("{file}: 2 routes from road 300 lane -3"));
    // junction 2 lists the exit (road 308) first; the driving lane goes on along road 305 first
    assert!(
        lines[1].starts_with("1: road 300 lane -3 (fwd, ")
            && lines[1].contains(" → road 305 lane -3 (fwd, ")
            && lines[1].ends_with("(ends: road 305 has no link at its end)"),
        "{}",
        lines[1]
    );
    assert!(
        lines[2].starts_with("2: road 300 lane -3 (fwd, ")
            && lines[2].contains(" → road 308 lane -1 (fwd, ")
            && lines[2].ends_with("(ends: road 308 has no link at its end)"),
        "{}",
        lines[2]
    );
    let out = sttrack()
        .args(["alignment", "routes"])
        .arg(fx("carla/Town06.xodr"))
        .args(["--road-id", "40", "--lane=-5", "--format", "json"])
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    assert_eq!(v["complete"], true);
    let routes = v["routes"].as_array().unwrap();
    assert_eq!(routes.len(), 2);
    let roads = |i: usize| -> Vec<String> {
        routes[i]["steps"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["road"].as_str().unwrap().to_string())
            .collect()
    };
    // both through junction 838: on along the carriageway (888 → 39 → 1190), or off onto
    // road 33 (863) and round the turning loop of junction 747 back to it
    assert_eq!(roads(0)[25..], ["19", "888", "39", "1190"]);
    assert_eq!(
        roads(1)[25..],
        ["19", "863", "33", "749", "26", "64", "62", "754"]
    );
    assert_eq!(roads(0)[0], "40");
    // the text totals are the JSON lengths
    let len0 = routes[0]["length_m"].as_f64().unwrap();
    let out = sttrack()
        .args(["alignment", "routes"])
        .arg(fx("carla/Town06.xodr"))
        .args(["--road-id", "40", "--lane=-5"])
        .assert()
        .success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    assert!(
        text.contains(&format!(
            "; {len0:.3} m (ends: road 40 is already on the route)"
        )),
        "{text}"
    );
    // an unknown road is one error line
    let bad = sttrack()
        .args(["alignment", "routes", &file, "--road-id", "999"])
        .assert()
        .failure();
    let err = String::from_utf8(bad.get_output().stderr.clone()).unwrap();
    assert!(err.contains("no road with id \"999\""), "{err}");
}

/// A followed route prints the roads it took, the ways not taken and the joints above
/// 1 mm / 0.1° to stderr (not with -q).
#[test]
fn followed_route_notes_on_stderr() {
    let file = fx("asam_qc_opendrive/Ex_Entry_Exit.xodr");
    let run = |quiet: bool, route: &str, lane: &str| {
        let mut c = sttrack();
        if quiet {
            c.arg("-q");
        }
        let out = c
            .args([
                "alignment",
                "table",
                &file,
                "--format",
                "csv",
                "--route",
                route,
            ])
            .arg(format!("--lane={lane}"))
            .assert()
            .success();
        String::from_utf8(out.get_output().stderr.clone()).unwrap()
    };
    let err = run(false, "300", "-3");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 3, "{err}");
    assert!(lines[0].starts_with(&format!("{file}: route: road 300 lane -3 (fwd, ")));
    assert_eq!(
        lines[1],
        "  junction 2 after road 300: took road 305 lane -3; not taken: road 308 lane -1"
    );
    assert_eq!(lines[2], "  route ends: road 305 has no link at its end");
    let err = run(false, "292", "-1");
    assert!(
        err.contains("  joint road 292 → road 313: gap 19.7 mm, kink 0.00°\n"),
        "{err}"
    );
    assert_eq!(run(true, "292", "-1"), "");
}
