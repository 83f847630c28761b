//! Truncated and gapped road inputs through the CLI: a refusal is one line and writes nothing;
//! a gap is a warning on stderr naming it (figures from crates/sttrack_io/tests/cut_inputs.rs).

use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn fx(p: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../sttrack_io/tests/fixtures")
        .join(p)
}

fn sttrack(dir: &Path) -> Command {
    let mut c = Command::cargo_bin("sttrack").unwrap();
    c.current_dir(dir);
    c
}

/// Runs `args` in `dir`, expecting a one-line refusal containing `message`, and checks that
/// `dir` holds only the files it held before.
fn refuses(dir: &Path, args: &[&str], message: &str) {
    let before = std::fs::read_dir(dir).unwrap().count();
    let a = sttrack(dir).args(args).assert().failure();
    let err = String::from_utf8_lossy(&a.get_output().stderr).into_owned();
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    assert!(err.contains(message), "{args:?}: {err}");
    assert_eq!(
        std::fs::read_dir(dir).unwrap().count(),
        before,
        "{args:?} wrote"
    );
}

#[test]
fn a_cut_icd_and_closed_on_opendrive_are_refused_and_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let icd = std::fs::read(fx("cn_alignment_srbpy/M1K-0312.ICD")).unwrap();
    std::fs::write(d.join("cut.ICD"), &icd[..icd.len() / 2]).unwrap();
    let cut =
        "cut.ICD:14: the element list ends without the `0, 0, 0` end marker after 12 elements";
    refuses(
        d,
        &["alignment", "stakeout", "cut.ICD", "--out", "o.csv"],
        cut,
    );
    refuses(
        d,
        &[
            "plan", "--road", "cut.ICD", "--speed", "36km/h", "--out", "p.csv",
        ],
        cut,
    );
    let xodr = fx("asam_qc_opendrive/Ex_Line-Spiral-Arc.xodr");
    let xodr = xodr.to_str().unwrap();
    let closed =
        "`closed` (--closed, [road] closed) applies to path CSV files and CommonRoad lanelets only";
    refuses(
        d,
        &["alignment", "stakeout", xodr, "--closed", "--out", "o.csv"],
        closed,
    );
    std::fs::write(
        d.join("ring.toml"),
        format!("[road]\nfile = {xodr:?}\n[profile]\ndesired_speed = \"36km/h\"\n"),
    )
    .unwrap();
    refuses(
        d,
        &[
            "plan",
            "--scenario",
            "ring.toml",
            "--set",
            "road.closed=true",
            "--out",
            "p.csv",
        ],
        closed,
    );
    // without `closed` the same scenario plans
    sttrack(d)
        .args(["-q", "plan", "--scenario", "ring.toml", "--out", "p.csv"])
        .assert()
        .success();
}

/// The Norisring centre line with points 51 to 410 taken out, read as a closed track: the
/// command succeeds and warns naming the 494.1 m gap, where it is and the median spacing;
/// `plan` on a scenario with that road says the same.
#[test]
fn a_closed_track_with_a_hole_warns_naming_the_gap() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let text = std::fs::read_to_string(fx("tumftm_racetrack/Norisring.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let kept: Vec<&str> = lines[..51].iter().chain(&lines[411..]).copied().collect();
    std::fs::write(d.join("holed.csv"), kept.join("\n") + "\n").unwrap();
    let gap = "holed.csv: a gap of 494.1 m between points 50 and 51 (244.8 m along the points), 99 times the median point spacing of 5.00 m";
    let a = sttrack(d)
        .args([
            "alignment",
            "stakeout",
            "holed.csv",
            "--closed",
            "--step",
            "5m",
        ])
        .args(["--out", "lap.csv"])
        .assert()
        .success();
    let err = String::from_utf8_lossy(&a.get_output().stderr).into_owned();
    assert!(err.contains(gap), "{err}");
    assert!(d.join("lap.csv").is_file());
    std::fs::write(
        d.join("track.toml"),
        "[road]\nfile = \"holed.csv\"\nclosed = true\n[profile]\ndesired_speed = \"36km/h\"\n",
    )
    .unwrap();
    let a = sttrack(d)
        .args(["plan", "--scenario", "track.toml", "--out", "p.csv"])
        .assert()
        .success();
    let err = String::from_utf8_lossy(&a.get_output().stderr).into_owned();
    assert!(err.contains(gap), "{err}");
}
