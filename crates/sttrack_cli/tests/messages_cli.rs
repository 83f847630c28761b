//! Messages that must send the user the right way (issue 31 item 5): every refusal names an
//! option the command takes, or the setting and its range, exits non-zero and writes nothing.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn fx(p: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../sttrack_io/tests/fixtures")
        .join(p)
        .display()
        .to_string()
}

/// Runs `sttrack ARGS` in `dir`, expects a failure with a one-line message, returns it.
fn refused(dir: &Path, args: &[&str]) -> String {
    let out = Command::cargo_bin("sttrack")
        .unwrap()
        .current_dir(dir)
        .args(args)
        .assert()
        .failure()
        .get_output()
        .clone();
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    stderr
}

/// Nothing was written into `dir`.
fn empty(dir: &Path) {
    let left: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(left.is_empty(), "nothing may be written: {left:?}");
}

/// `simulate --road` of a CommonRoad scenario without a lanelet: the hint names `--road-id`
/// and `--route`, which `simulate` takes, not `--lanelet`, which it rejects.
#[test]
fn commonroad_road_hint_names_options_simulate_takes() {
    let t = tempfile::tempdir().unwrap();
    let cr = fx("commonroad/USA_US101-3_3_T-1.xml");
    let msg = refused(
        t.path(),
        &[
            "simulate", "--road", &cr, "--speed", "10m/s", "--out", "run",
        ],
    );
    assert!(
        msg.contains("--road-id ID") && msg.contains("--route ID,ID"),
        "{msg}"
    );
    assert!(!msg.contains("--lanelet"), "{msg}");
    empty(t.path());
    // the option named works: a lanelet of the message's list by --road-id
    let id = msg
        .rsplit("lanelets: ")
        .next()
        .and_then(|l| l.split(", ").next())
        .unwrap()
        .trim()
        .to_string();
    Command::cargo_bin("sttrack")
        .unwrap()
        .current_dir(t.path())
        .args(["-q", "plan", "--road", &cr, "--road-id", &id])
        .args(["--speed", "5m/s", "--out", "t.csv"])
        .assert()
        .success();
}

/// A road file whose format the extension does not tell: the hint names `--road-format`
/// (the option of `alignment`, `plan` and `simulate`), not `--format`; an `.SQX` says it is a
/// vertical profile and which file to give instead.
#[test]
fn unknown_road_format_names_road_format() {
    let t = tempfile::tempdir().unwrap();
    std::fs::write(t.path().join("road.dat"), "JD1,0,0\n").unwrap();
    let msg = refused(
        t.path(),
        &["alignment", "stakeout", "road.dat", "--out", "s.csv"],
    );
    assert!(msg.contains("give --road-format jd|icd"), "{msg}");
    assert!(!msg.contains("use --format"), "{msg}");
    std::fs::remove_file(t.path().join("road.dat")).unwrap();
    empty(t.path());
    let sqx = fx("cn_alignment_srbpy/M1K-0312.SQX");
    let msg = refused(t.path(), &["alignment", "stakeout", &sqx, "--out", "s.csv"]);
    assert!(
        msg.contains("M1K-0312.SQX: an .SQX file is a vertical profile, not a road; give the .JD or .ICD file"),
        "{msg}"
    );
    empty(t.path());
}

/// A CSV time of 1e12 s is a number, just beyond the ±9223372036.85 s that integer
/// nanoseconds hold: the message says so, with the limit; a millisecond column holds
/// today's Unix times (1.7·10¹² ms) exactly.
#[test]
fn csv_time_out_of_range_says_so_with_the_limit() {
    let t = tempfile::tempdir().unwrap();
    let rows = |t0: &str, t1: &str| format!("t,x,y,v,heading\n{t0},0,0,1,0\n{t1},1,0,1,0\n");
    std::fs::write(t.path().join("a.csv"), rows("1e12", "1000000000001")).unwrap();
    let msg = refused(
        t.path(),
        &[
            "evaluate", "--target", "a.csv", "--actual", "a.csv", "--out", "run",
        ],
    );
    assert!(
        msg.contains(
            "a.csv: line 2, column `t`: `1e12` s is out of range: a time must lie within ±9223372036.85 s"
        ),
        "{msg}"
    );
    assert!(!msg.contains("not a finite number"), "{msg}");
    assert!(!t.path().join("run").exists());
    // milliseconds of 2025: 1766000000000 ms = 1766000000 s, well in range
    let ms = "timestamp_ms,x,y,v,heading\n1766000000000,0,0,1,0\n1766000001000,1,0,1,0\n";
    std::fs::write(t.path().join("ms.csv"), ms).unwrap();
    Command::cargo_bin("sttrack")
        .unwrap()
        .current_dir(t.path())
        .args(["-q", "evaluate", "--no-plots", "--target", "ms.csv"])
        .args(["--actual", "ms.csv", "--out", "ok"])
        .assert()
        .success();
    let s = std::fs::read_to_string(t.path().join("ok/summary.json")).unwrap();
    assert!(s.contains("\"epoch_s\": \"1766000000.000000000\""), "{s}");
}

/// `--speed 1e12` (10¹² m/s) is refused before anything is planned or written, naming the
/// setting and its range, by `plan` and by `simulate`.
#[test]
fn absurd_speed_is_an_error_naming_setting_and_range() {
    let t = tempfile::tempdir().unwrap();
    let road = fx("cn_alignment_srbpy/M1K-0312.JD");
    for args in [
        vec!["plan", "--road", &road, "--speed", "1e12", "--out", "t.csv"],
        vec![
            "simulate", "--road", &road, "--speed", "1e12", "--out", "run",
        ],
    ] {
        let msg = refused(t.path(), &args);
        assert!(
            msg.contains(
                "setting `desired_speed` = 1000000000000: expected a speed in [0, 150] m/s (0–540 km/h)"
            ),
            "{args:?}: {msg}"
        );
        empty(t.path());
    }
}

/// `--speed -50km/h` reaches the speed parser (not clap's "unexpected argument") and is
/// refused as a speed below the range; a negative station `--from -100m` is accepted as a
/// value too.
#[test]
fn negative_speed_is_a_value_refused_by_range() {
    let t = tempfile::tempdir().unwrap();
    let road = fx("cn_alignment_srbpy/M1K-0312.JD");
    for args in [
        vec![
            "plan", "--road", &road, "--speed", "-50km/h", "--out", "t.csv",
        ],
        vec![
            "simulate", "--road", &road, "--speed", "-50km/h", "--out", "run",
        ],
    ] {
        let msg = refused(t.path(), &args);
        assert!(
            msg.contains("setting `desired_speed` = -13.88")
                && msg.contains("expected a speed in [0, 150] m/s"),
            "{args:?}: {msg}"
        );
        empty(t.path());
    }
    let msg = refused(
        t.path(),
        &[
            "plan", "--road", &road, "--speed", "50km/h", "--from", "-100m", "--out", "t.csv",
        ],
    );
    assert!(!msg.contains("unexpected argument"), "{msg}");
    empty(t.path());
}
