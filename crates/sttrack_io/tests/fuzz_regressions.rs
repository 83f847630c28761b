//! Minimised crashers found by the fuzz targets of `fuzz/` (`fuzz/run.sh`), one folder per
//! target under `tests/fuzz_regressions/<target>/`. Each input must now give `Ok` or a typed
//! `Err` without panicking; the test fails if a folder names no known target.

use std::path::{Path, PathBuf};
use sttrack::road::ReferencePath;
use sttrack_io::road::{RoadOptions, parse_road};

/// Runs the reader of fuzz target `target` on `data` the way the target does; `None` for an
/// unknown target.
fn read(target: &str, data: &[u8]) -> Option<Result<(), String>> {
    let text = || String::from_utf8_lossy(data).into_owned();
    let road = |name: &str| {
        parse_road(data, name, &RoadOptions::default()).map(|a| {
            let p = a.pose_at(a.start_station() + a.length() / 2.0);
            assert!(p.heading.is_finite() && p.curvature.is_finite());
        })
    };
    let r = match target {
        "jd" => road("fuzz.JD").map_err(|e| e.to_string()),
        "icd" => road("fuzz.ICD").map_err(|e| e.to_string()),
        "xodr" => road("fuzz.xodr").map_err(|e| e.to_string()),
        "landxml" => road("fuzz.xml").map_err(|e| e.to_string()),
        "csv_path" => road("fuzz.csv").map_err(|e| e.to_string()),
        "mcap_log" => {
            sttrack_io::mcap_log::parse_mcap_trajectory(data, Path::new("fuzz.mcap"), None, None)
                .map(|_| ())
                .map_err(|e| e.to_string())
        }
        "trajectory_csv" => {
            let opts = sttrack_io::trajectory_csv::CsvOptions {
                time_from_speed_min_mps: Some(0.5),
                ..Default::default()
            };
            sttrack_io::trajectory_csv::parse_trajectory(data, Path::new("fuzz.csv"), &opts)
                .map(|_| ())
                .map_err(|e| e.to_string())
        }
        "merge_scenario" => merge_scenario(data),
        "sweep_grid" => sttrack::sweep::Grid::parse(&text(), |_, _| Ok(()))
            .map(|g| assert!(g.case(g.len() - 1).is_some()))
            .map_err(|e| e.to_string()),
        "merge_envelopes" => {
            sttrack_io::merging::parse_envelopes(&text(), Path::new("/nonexistent/env.toml"))
                .map(|_| ())
                .map_err(|e| e.to_string())
        }
        "merge_track_csv" => {
            sttrack_io::merging::parse_track_csv(&text(), Path::new("fuzz.csv"), "v1")
                .map(|_| ())
                .map_err(|e| e.to_string())
        }
        "scenario" => scenario(&text()),
        _ => return None,
    };
    Some(r)
}

/// Writes `data` as `merge.toml` beside the bundled scenario's road, as the fuzz target does.
fn merge_scenario(data: &[u8]) -> Result<(), String> {
    let dir = tempfile::tempdir().unwrap();
    let xodr = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/merge/highway_merge_100/highway_merge.xodr");
    std::fs::copy(xodr, dir.path().join("highway_merge.xodr")).unwrap();
    let path = dir.path().join("merge.toml");
    std::fs::write(&path, data).unwrap();
    sttrack_io::merging::read_scenario(&path)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

fn scenario(text: &str) -> Result<(), String> {
    use sttrack_io::scenario::{Origin, ScenarioSource};
    let (toml, sets) = text.split_once("\n%%\n").unwrap_or((text, ""));
    let sets: Vec<&str> = sets.lines().filter(|l| !l.is_empty()).collect();
    let mut s = ScenarioSource::from_text(toml, "fuzz.toml", Origin::CommandLine)
        .map_err(|e| e.to_string())?;
    s.set_all(&sets).map_err(|e| e.to_string())?;
    let sc = s.parse().map_err(|e| e.to_string())?;
    sc.run_setup().map(|_| ()).map_err(|e| e.to_string())
}

#[test]
fn every_minimised_crasher_is_ok_or_a_one_line_error() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_regressions");
    let mut seen = 0;
    let mut dirs: Vec<_> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    dirs.sort();
    for dir in dirs.iter().filter(|d| d.is_dir()) {
        let target = dir.file_name().unwrap().to_string_lossy().into_owned();
        let mut files: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        files.sort();
        for f in files {
            let data = std::fs::read(&f).unwrap();
            let r = read(&target, &data)
                .unwrap_or_else(|| panic!("{}: no fuzz target {target}", dir.display()));
            if let Err(e) = r {
                assert!(
                    !e.contains('\n'),
                    "{}: message spans lines: {e}",
                    f.display()
                );
            }
            seen += 1;
        }
    }
    assert!(seen > 0, "no regression inputs under {}", root.display());
}

/// The bytes of the regression input `rel` (under `tests/fuzz_regressions/`).
fn regression_input(rel: &str) -> Vec<u8> {
    std::fs::read(
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fuzz_regressions")
            .join(rel),
    )
    .unwrap()
}

/// The error of importing the regression input `rel` (under `tests/fuzz_regressions/`) as a
/// road file called `name`; panics if it imports.
fn road_refusal(rel: &str, name: &str) -> String {
    parse_road(&regression_input(rel), name, &RoadOptions::default())
        .map(|_| ())
        .unwrap_err()
        .to_string()
}

/// The fuzzed 5 km spiral at 1 m radius (5003.75 rad of turning) that made an import run for
/// minutes is refused at once, naming the element and the limit.
#[test]
fn a_spiral_that_winds_for_kilometres_is_refused() {
    let e = road_refusal("xodr/timeout-5b40f70f.xodr", "fuzz.xodr");
    // 0.5 · (1.0 + 1.0015) · 5000 = 5003.75 rad
    assert!(e.contains("element 1: spiral turns 5003.75 rad"), "{e}");
    assert!(e.contains("at most 50 rad"), "{e}");
}

/// The fuzzed road of four points 6.7 km, 1 m and 62 km apart, whose fit at 2 m knots lost its
/// accuracy and wandered 3300 km (48 times the points' 69 km polyline; its import ran 18.8 s
/// in the fuzz build), is refused at once: solved about the middle of its points, the normal
/// equations of 34,350 intervals pinned by four points show as singular.
#[test]
fn a_fit_of_sparse_points_is_refused() {
    let e = road_refusal("csv_path/slow-unit-6cb88047.csv", "fuzz.csv");
    // polyline: hypot(1772.89, 6458.74) + hypot(0.9525, 0.3753) + hypot(0.9680, 61999.61)
    // = 6697.65 + 1.02 + 61999.61 = 68698.3 m, 34,350 intervals at 2 m
    assert!(e.contains("path fit is singular"), "{e}");
    // the advice holds: at 5 m knots the same four points fit, within 1.2 times the polyline
    let pts = [
        (3542.4989950883, 7831.95536352694),
        (1769.60761825024, 1373.2133949073),
        (1768.65511824138, 1372.83805615082),
        (1767.6870662812, 63372.45299195871),
    ];
    let opts = sttrack::road::FitOptions {
        knot_spacing_m: 5.0,
        ..Default::default()
    };
    let a = sttrack::road::fit_points(&pts, &opts).unwrap();
    assert!(
        a.length() > 68698.0 && a.length() < 1.2 * 68698.3,
        "{}",
        a.length()
    );
}

/// The fuzzed road of 15 points whose first lies 1718 km from the rest (polyline 1,727,148 m,
/// so 863,574 knot intervals at 2 m; its import ran 16 s in the fuzz build, 780 MB) is refused
/// at once for needing more than `MAX_KNOTS` = 250,000 intervals.
#[test]
fn a_road_of_too_many_knot_intervals_is_refused() {
    let e = road_refusal("csv_path/timeout-93fd20ed.csv", "fuzz.csv");
    // first chord: hypot(1719489.80 − 1770.55, 1373.96 − 1373.58) = 1717719.25 m; with the
    // other 13 chords (9428.3 m, most of it 3968.3 + 4000.3 m to and from (5716, 1393), and
    // the last 1391.9 m) 1727147.5 m
    assert!(
        e.contains("path of 1.727e6 m needs more than 250000 knot intervals at 2 m spacing"),
        "{e}"
    );
    assert_eq!(sttrack::road::MAX_KNOTS, 250_000);
}

/// The fuzzed road of five points that runs 170 km north and back (its import ran 4 s in the
/// fuzz build and timed out under load) is within the limits and imports, with the warnings a
/// user needs: the points reverse at points 2 and 3, and the fit strays far from them.
#[test]
fn a_road_that_runs_170_km_and_back_imports_with_warnings() {
    let road = sttrack_io::road::parse_road_with(
        &regression_input("csv_path/timeout-10fa68a8.csv"),
        "fuzz.csv",
        &RoadOptions::default(),
        &Default::default(),
    )
    .unwrap();
    // chords 1.02, 169992.60, 169972.31 and 1391.91 m: 341357.8 m, 170,679 intervals
    let len = road.alignment.length();
    assert!(len > 341357.8 && len < 3.0 * 341357.8, "{len}");
    let notes = road.notes.join("\n");
    // chord 1 runs west (−0.95, −0.38), chord 2 north (−18, +169993): their dot product is
    // −63900, a reversal at point 2; chord 3 runs south (−36, −169972), a reversal at point 3;
    // chord 4 (−0.32, −1392) runs on south
    assert!(
        notes.contains("reverse direction at point 2, 3 (2 reversal(s))"),
        "{notes}"
    );
    assert!(notes.contains("the fitted path strays"), "{notes}");
}

/// The fuzzed grid whose case count (the product of its axis lengths) overflowed `usize` is
/// refused at the axis that takes it over 10^12 cases: its first four axes hold 961
/// (`40..1000`), 9961, 991 and 961 values, 961 · 9961 · 991 = 9.49e9 cases after the third
/// and 9.12e12 after the fourth.
#[test]
fn a_grid_with_too_many_cases_is_refused() {
    let text =
        String::from_utf8_lossy(&regression_input("sweep_grid/crash-996f3022.txt")).into_owned();
    let e = sttrack::sweep::Grid::parse(&text, |_, _| Ok(()))
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "grid axis 4 `0`: the grid would have more than 1000000000000 cases"
    );
}

/// The 51-byte MCAP file the `mcap_log` fuzz target found under AddressSanitizer: its schema
/// record (10 bytes at byte 27) claims an encoding string of 0xc0400000 = 3,225,419,776 bytes,
/// which mcap 0.26 (binrw) reserved before reading. It is refused with a one-line error, and
/// the test runs itself again under `ulimit -v` (1 GiB of address space, a third of the claim)
/// so that the reservation would abort the child without the check.
#[test]
fn a_schema_claiming_a_3_gb_string_is_refused_under_a_memory_limit() {
    const CHILD: &str = "STTRACK_MEMORY_LIMITED_CHILD";
    if std::env::var_os(CHILD).is_some() {
        let data = regression_input("mcap_log/oom-schema-string-3225419776.mcap");
        assert_eq!(data.len(), 51);
        let e = sttrack_io::mcap_log::parse_mcap_trajectory(&data, Path::new("x.mcap"), None, None)
            .unwrap_err()
            .to_string();
        // body: id (2 bytes), name length 0 (4 bytes), then the encoding's length at byte 6
        // with nothing after it
        assert_eq!(
            e,
            "x.mcap: not a readable MCAP file: schema record: a string at byte 6 of the record claims 3225419776 bytes, but only 0 are left"
        );
        return;
    }
    let name = "a_schema_claiming_a_3_gb_string_is_refused_under_a_memory_limit";
    run_memory_limited(name);
}

/// The 126-byte MCAP file the ASan campaign of 2026-12-24 found (`mcap_log`, 274,358
/// executions): a channel record whose metadata map ends right after a key, so that the reader
/// (taking a key and its value while short of the map's end) reads the value's length from
/// past the map: 0xfffffff8 = 4,284,484,363 bytes, reserved before reading. The check of the
/// record's strings now follows the pairs as the reader does; refused with one line, run again
/// under `ulimit -v` (1 GiB) so that the reservation would abort the child without the check.
#[test]
fn a_channel_metadata_value_claiming_4_gb_is_refused_under_a_memory_limit() {
    const CHILD: &str = "STTRACK_MEMORY_LIMITED_CHILD";
    if std::env::var_os(CHILD).is_some() {
        let data = regression_input("mcap_log/oom-channel-metadata-value-4284484363.mcap");
        assert_eq!(data.len(), 126);
        let e = sttrack_io::mcap_log::parse_mcap_trajectory(&data, Path::new("x.mcap"), None, None)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("x.mcap: not a readable MCAP file: channel record: a string at byte "),
            "{e}"
        );
        assert!(e.contains(" claims 4284484363 bytes, but only "), "{e}");
        assert_eq!(e.lines().count(), 1);
        return;
    }
    let name = "a_channel_metadata_value_claiming_4_gb_is_refused_under_a_memory_limit";
    run_memory_limited(name);
}

/// Runs the test `name` of this binary again under `ulimit -v` of 1 GiB (with the child
/// marker `STTRACK_MEMORY_LIMITED_CHILD` set) and fails unless it passes there.
fn run_memory_limited(name: &str) {
    let out = std::process::Command::new("sh")
        .arg("-c")
        .arg(r#"ulimit -v 1048576 && exec "$0" --exact "$1" --test-threads=1"#)
        .arg(std::env::current_exe().unwrap())
        .arg(name)
        .env("STTRACK_MEMORY_LIMITED_CHILD", "1")
        .output()
        .expect("sh runs the test binary under ulimit -v");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && stdout.contains("1 passed"),
        "the memory-limited run failed ({}):\n{stdout}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
}
