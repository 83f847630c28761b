//! The key figures of a co-simulation's `report.html` (`report::key_figures`): named rows in
//! groups, with units and rounding, for a known summary and for one with fields this build
//! does not know.

use sttrack_sumo::report::key_figures;

/// `(group, name, value, unit)` rows of `summary`.
fn rows(summary: &serde_json::Value) -> Vec<[String; 4]> {
    key_figures(summary)
        .into_iter()
        .map(|k| [k.group.to_owned(), k.name, k.value, k.unit])
        .collect()
}

fn expect(rows: &[(&str, &str, &str, &str)]) -> Vec<[String; 4]> {
    rows.iter()
        .map(|r| [r.0, r.1, r.2, r.3].map(String::from))
        .collect()
}

/// The `summary.json` of the co-simulation chapter's 180 s seed-7 run (fixture copied from a
/// run of `f6028c6` with SUMO 1.28.0), row by row. The rounding worked by hand from the file:
/// `delay_mean_s` 1.4908450704225358 → 1.49 s, `delay_p95_s` 9.4 → 9.40 s, `min_merge_pet_s`
/// 1.2080399794448908 → 1.21 s, `throughput_veh_h` 1925.0 → 1925, `cav_share` 1.0 → 100 %,
/// `step_s` 0.05 and `control_period_s` 0.0125 at three significant digits; `min_pet_s` null →
/// `–`; `envelope` split into its three fields, `sumo_files` joined.
#[test]
fn the_chapter_runs_summary_is_a_table_of_named_rounded_rows_with_units() {
    let text = include_str!("fixtures/cosim-summary-180s-seed7.json");
    let summary: serde_json::Value = serde_json::from_str(text).unwrap();
    let want = expect(&[
        ("Run", "simulated time", "180", "s"),
        ("Run", "seed", "7", ""),
        ("Run", "demand, mainline", "1500", "veh/h"),
        ("Run", "demand, ramp", "400", "veh/h"),
        ("Run", "connected share", "100", "%"),
        ("Run", "coordinated", "yes", ""),
        ("Run", "controller", "paper", ""),
        ("Run", "vehicle", "midsize", ""),
        ("Run", "localisation", "real-vehicle", ""),
        ("Run", "envelopes from", "scenario", ""),
        ("Run", "envelope, largest lead", "0.500", "m"),
        ("Run", "envelope, largest lag", "1.000", "m"),
        ("Run", "envelope, largest |lateral|", "0.100", "m"),
        ("Run", "SUMO step", "0.05", "s"),
        ("Run", "control period", "0.0125", "s"),
        ("Traffic", "vehicles inserted", "102", ""),
        ("Traffic", "vehicles arrived", "71", ""),
        ("Traffic", "throughput", "1925", "veh/h"),
        ("Traffic", "throughput section (station)", "350.0", "m"),
        ("Traffic", "warm-up not counted", "36", "s"),
        ("Traffic", "delay, mean", "1.49", "s"),
        ("Traffic", "delay, 95th percentile", "9.40", "s"),
        ("Traffic", "merges", "21", ""),
        ("Traffic", "merges planned by the coordinator", "21", ""),
        ("Safety", "collisions", "0", ""),
        (
            "Safety",
            "merge pairs below the spacing rule's gap",
            "0",
            "",
        ),
        ("Safety", "merge pairs below the safe distance", "0", ""),
        ("Safety", "PET at the merges, smallest", "1.21", "s"),
        ("Safety", "PET (SSM), smallest", "–", "s"),
        ("Safety", "TTC (SSM), smallest", "1.42", "s"),
        ("Safety", "DRAC (SSM), largest", "7.09", "m/s²"),
        ("Safety", "emergency brakings (SUMO)", "0", ""),
        ("Coordinator", "ramp slots re-planned", "31", ""),
        ("Coordinator", "ramp vehicles held", "13", ""),
        ("Coordinator", "following-guard episodes", "26", ""),
        (
            "Coordinator",
            "infeasible slots kept (no replacement)",
            "56",
            "",
        ),
        ("Coordinator", "handed back without a safe slot", "0", ""),
        ("Coordinator", "closed loops diverged", "0", ""),
        ("SUMO", "version", "SUMO 1.28.0", ""),
        (
            "SUMO",
            "files kept",
            "sumo-fcd.xml, sumo-ssm.xml, sumo-collisions.xml, sumo-tripinfo.xml, \
             sumo-statistics.xml, sumo-routes.rou.xml, sumo-log.txt",
            "",
        ),
        ("SUMO", "summary format", "sttrack-merge-cosim/1", ""),
    ]);
    assert_eq!(rows(&summary), want);
}

/// Fields a later build adds (SUMO's warning counts, a nested list, a share) are shown after
/// the known ones under `Other`: named after their keys, the unit from the key's suffix, the
/// number to three significant digits, never as JSON text; a known field of an unexpected
/// type is shown as it is rather than dropped.
#[test]
fn fields_this_build_does_not_know_are_rows_too_never_json_blobs() {
    let summary = serde_json::json!({
        "merges": "many",
        "sumo_notes": { "emergency_stops": 21, "teleports": 0 },
        "long_waits": [ { "vehicle": "mainline_human.3", "wait_s": 40.5 } ],
        "throughput_share_of_demand": 1.013_157_894_736_842,
        "max_speed_mps": 33.333,
        "throughput_low": false,
    });
    let want = expect(&[
        ("Traffic", "merges", "many", ""),
        ("Other", "long waits: 1: vehicle", "mainline_human.3", ""),
        ("Other", "long waits: 1: wait", "40.5", "s"),
        ("Other", "max speed", "33.3", "m/s"),
        ("Other", "sumo notes: emergency stops", "21", ""),
        ("Other", "sumo notes: teleports", "0", ""),
        ("Other", "throughput low", "no", ""),
        ("Other", "throughput share of demand", "1.01", ""),
    ]);
    let got = rows(&summary);
    assert_eq!(got, want);
    assert!(
        got.iter()
            .all(|r| !r[2].starts_with('{') && !r[2].starts_with('['))
    );
}
