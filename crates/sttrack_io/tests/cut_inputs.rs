//! Truncated and gapped road inputs on real files: an `.ICD` cut short is refused, a path with
//! a hole is read with a warning naming the hole, and `closed` on a format whose geometry is
//! given is refused. Expected figures computed from the raw points by a separate script.

use std::path::{Path, PathBuf};
use sttrack::road::FitOptions;
use sttrack_io::road::{CsvPathOptions, RoadError, RoadOptions, parse_road, parse_road_with};

fn fx(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(p)
}

/// The M1K `.ICD` (25 elements on lines 3–27, `0, 0, 0` on line 28) cut at half its bytes
/// (637 of 1275) ends with line 14, its 12th element: without the end marker it read silently
/// as a road of 12 elements. Now it is refused, naming the file and the last line read; so is
/// the whole file without its end marker.
#[test]
fn an_icd_cut_short_is_refused() {
    let bytes = std::fs::read(fx("cn_alignment_srbpy/M1K-0312.ICD")).unwrap();
    let whole = parse_road(&bytes, "M1K-0312.ICD", &RoadOptions::default());
    assert!(whole.is_ok(), "{whole:?}");
    let half = &bytes[..bytes.len() / 2];
    let e = parse_road(half, "cut.ICD", &RoadOptions::default()).unwrap_err();
    let last_line = String::from_utf8_lossy(half).trim_end().lines().count();
    assert_eq!(last_line, 14);
    assert_eq!(
        e.to_string(),
        format!(
            "cut.ICD:{last_line}: the element list ends without the `0, 0, 0` end marker after {} elements: the file looks cut short",
            last_line - 2
        )
    );
    // every element line kept, the end marker dropped
    let text = String::from_utf8(bytes.clone()).unwrap();
    let no_marker = text.trim_end().trim_end_matches("0, 0, 0");
    let e = parse_road(no_marker.as_bytes(), "m.ICD", &RoadOptions::default()).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("m.ICD:27: the element list ends without"),
        "{e}"
    );
    assert!(e.to_string().contains("after 25 elements"), "{e}");
}

fn closed() -> CsvPathOptions {
    CsvPathOptions {
        fit: FitOptions {
            closed: true,
            ..FitOptions::default()
        },
        ..CsvPathOptions::default()
    }
}

/// `closed` applies to the fitted formats only; on a given geometry it is refused, not ignored.
#[test]
fn closed_on_a_given_geometry_is_refused() {
    for (file, what) in [
        (
            "asam_qc_opendrive/Ex_Line-Spiral-Arc.xodr",
            "an OpenDRIVE road",
        ),
        ("cn_alignment_srbpy/M1K-0312.ICD", "an .ICD element list"),
        ("cn_alignment_srbpy/M1K-0312.JD", "a .JD PI table"),
    ] {
        let bytes = std::fs::read(fx(file)).unwrap();
        let e = parse_road_with(&bytes, file, &RoadOptions::default(), &closed()).unwrap_err();
        assert!(matches!(e, RoadError::NotApplicable { .. }), "{e}");
        assert_eq!(
            e.to_string(),
            format!(
                "{file}: `closed` (--closed, [road] closed) applies to path CSV files and CommonRoad lanelets only, whose points are fitted; {what} gives its geometry and is not fitted: leave `closed` out"
            )
        );
        assert!(
            parse_road_with(
                &bytes,
                file,
                &RoadOptions::default(),
                &CsvPathOptions::default()
            )
            .is_ok()
        );
    }
}

/// The Norisring centre line (460 points 4.33–5.41 m apart, median 5.00 m) with points 51 to
/// 410 taken out: 1801.1 m of the track is missing and a 494.1 m chord joins points 50 and 51
/// of the rest, 244.8 m along it, 99 times the median spacing. Closed, the fit bridges it with a
/// warning naming the gap; the whole track has none. Cut after its first 100 points instead,
/// the hole is the closing chord, 487.6 m (98 times the median): a warning when closed, none
/// when open.
#[test]
fn a_track_with_a_hole_warns_naming_the_gap() {
    let text = std::fs::read_to_string(fx("tumftm_racetrack/Norisring.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let (header, rows) = (lines[0], &lines[1..]);
    assert_eq!(rows.len(), 460);
    let join = |rows: Vec<&str>| format!("{header}\n{}\n", rows.join("\n"));
    let whole =
        parse_road_with(text.as_bytes(), "n.csv", &RoadOptions::default(), &closed()).unwrap();
    assert!(whole.notes.is_empty(), "{:?}", whole.notes);

    let holed = join(rows[..50].iter().chain(&rows[410..]).copied().collect());
    let r = parse_road_with(
        holed.as_bytes(),
        "holed.csv",
        &RoadOptions::default(),
        &closed(),
    )
    .unwrap();
    let gap = "holed.csv: a gap of 494.1 m between points 50 and 51 (244.8 m along the points), 99 times the median point spacing of 5.00 m: the fit bridges it with a curve no point supports; check the file for missing points";
    assert!(r.notes.iter().any(|n| n == gap), "{:?}", r.notes);

    let cut = join(rows[..100].to_vec());
    let r = parse_road_with(
        cut.as_bytes(),
        "cut.csv",
        &RoadOptions::default(),
        &closed(),
    )
    .unwrap();
    let closing = "cut.csv: the closing chord from the last point (100) back to the first is 487.6 m, 98 times the median point spacing of 5.00 m: the points do not go round the loop, and `closed` bridges the gap with a curve no point supports; add the missing points or leave `closed` out";
    assert!(r.notes.iter().any(|n| n == closing), "{:?}", r.notes);
    let open = parse_road_with(
        cut.as_bytes(),
        "cut.csv",
        &RoadOptions::default(),
        &CsvPathOptions::default(),
    )
    .unwrap();
    assert!(open.notes.is_empty(), "{:?}", open.notes);
}
