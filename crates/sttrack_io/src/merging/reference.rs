//! The merge scenario's schema: the check that lists every missing key at once
//! ([`check_scenario_table`]) and the book's reference page `docs/src/merge-scenario.md`
//! ([`merge_scenario_markdown`], printed by `sttrack settings --merge-scenario`).
//!
//! The spacing rule and the priority are types of `sttrack::merging` without a schema; the
//! schema-only mirrors here ([`SpacingSchema`], [`PrioritySchema`]) describe their TOML form,
//! and a test round-trips every variant through both so that the two cannot drift apart.

use super::MergeScenario;
use crate::settings::{SchemaRow, check_table, schema_rows};
use serde::{Deserialize, Serialize};

/// The TOML form of [`sttrack::merging::SpacingRule`] (`[spacing]`), for the schema only.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "rule", rename_all = "snake_case", deny_unknown_fields)]
pub enum SpacingSchema {
    /// Constant time gap: `standstill_m + time_gap_s · v_follower`.
    TimeGap {
        /// Time gap, s: 1.0–1.5 s for connected vehicles, 2 s for human drivers.
        time_gap_s: f64,
        /// Gap at standstill, m (typically 2).
        standstill_m: f64,
    },
    /// The RSS safe longitudinal distance (Shalev-Shwartz et al. 2017, Definition 1).
    Rss {
        /// Response time ρ, s: ad-rss-lib 1.0; 0.3 for connected vehicles (V2X + actuator
        /// latency). It dominates at highway speed.
        response_time_s: f64,
        /// The rear vehicle's largest acceleration during ρ, m/s² (ad-rss-lib 3.5; 1.5 for
        /// vehicles following plans).
        accel_max_mps2: f64,
        /// Braking the rear vehicle is guaranteed to apply after ρ, m/s², positive (4.0);
        /// lower is more conservative.
        brake_min_mps2: f64,
        /// Hardest braking of the front vehicle, m/s², positive (8.0); higher is more
        /// conservative.
        brake_max_mps2: f64,
    },
}

/// The TOML form of [`sttrack::merging::Priority`] (`planning.priority`), for the schema only.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum PrioritySchema {
    /// Mainline plans are kept; the ramp vehicle takes the earliest safe gap.
    Mainline,
    /// The ramp vehicle keeps its natural arrival; conflicting mainline vehicles get later
    /// plans.
    Ramp,
}

fn schema() -> &'static schemars::Schema {
    static SCHEMA: std::sync::OnceLock<schemars::Schema> = std::sync::OnceLock::new();
    SCHEMA.get_or_init(|| schemars::schema_for!(MergeScenario))
}

/// Checks a merge scenario's table against [`MergeScenario`]'s schema: `Err` is one line
/// naming every missing key and every unknown key of every table, and a `[[ramp]]` given
/// more than once (see [`check_table`]).
pub fn check_scenario_table(table: &toml::Table) -> Result<(), String> {
    check_table(schema(), table)
}

/// Every key of a merge scenario, in schema order.
pub fn merge_scenario_keys() -> Vec<SchemaRow> {
    schema_rows(schema())
}

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|")
}

const INTRO: &str = "# Merge scenario reference\n\n\
Every key of a merge scenario (`merge.toml`, read by `sttrack merge plan|simulate|cosim \
--scenario FILE`), generated from the schema by `sttrack settings --merge-scenario` (a test \
checks this page against it); the [merging chapter](merging.md) shows how the keys work \
together. Values are plain numbers in the unit the key's suffix names (no unit suffixes in \
this file); relative paths are relative to the scenario file.\n\n\
What one scenario contains:\n\n\
- one `[road]`: either both inline lane centre lines `[road.mainline]` and `[road.ramp]`, or \
`[road.xodr]` (both lanes from one OpenDRIVE file), plus the merge station;\n\
- one `[spacing]` rule (`rule = \"time_gap\"` or `rule = \"rss\"`, each with its own keys), \
one `[planning]` and one `[vehicle]` (the dimensions of every vehicle);\n\
- any number of `[[mainline]]` vehicles (each at constant speed, timed at \
`reference_station_m`);\n\
- **exactly one** `[ramp]` vehicle: the slot planner plans one ramp vehicle against the \
mainline schedule, so a second `[[ramp]]` is an error (write one scenario per ramp vehicle);\n\
- `[envelopes]`: the tracking-error envelopes for planning, a `default` and/or one entry per \
vehicle id (`[envelopes.vehicles.m1]`); every vehicle needs one.\n\n\
A file missing keys is refused with one line naming all of them (`[spacing] with rule = \
\"rss\" is missing `response_time_s`, `accel_max_mps2`, …`); unknown keys are refused the same \
way.\n";

/// The Markdown page `docs/src/merge-scenario.md`: the introduction, then one table per
/// top-level section (`required`, `default X` or `optional`; a key of one spacing rule says
/// which).
pub fn merge_scenario_markdown() -> String {
    let mut out = String::from(INTRO);
    let mut section: Option<String> = None;
    for k in merge_scenario_keys() {
        let s = k.key.split(['.', '[']).next().unwrap_or("");
        let s = if s == k.key { "" } else { s };
        if section.as_deref() != Some(s) {
            section = Some(s.to_string());
            let title = if s.is_empty() {
                "Top level".to_string()
            } else {
                format!("`{s}`")
            };
            out.push_str(&format!(
                "\n## {title}\n\n| key | type | unit | | meaning |\n|---|---|---|---|---|\n"
            ));
        }
        let need = if k.when.is_empty() {
            k.need.clone()
        } else {
            format!("{} with `{}`", k.need, k.when)
        };
        out.push_str(&format!(
            "| `{}` | {} | {} | {} | {} |\n",
            k.key,
            md_cell(&k.kind),
            k.unit,
            md_cell(&need),
            md_cell(&k.doc)
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use sttrack::merging::{Priority, RssParams, SpacingRule};

    /// Every spacing rule and priority goes through its schema mirror and back unchanged: a
    /// field added to, renamed in or removed from either side fails here.
    #[test]
    fn schema_mirrors_round_trip_every_variant() {
        let rules = [
            SpacingRule::TimeGap {
                time_gap_s: 1.2,
                standstill_m: 2.0,
            },
            SpacingRule::Rss(RssParams::AD_RSS_LIB),
        ];
        for rule in rules {
            let v = toml::Value::try_from(rule).unwrap();
            let mirror: SpacingSchema = v.clone().try_into().unwrap();
            let back: SpacingRule = toml::Value::try_from(mirror).unwrap().try_into().unwrap();
            assert_eq!(back, rule);
        }
        for p in [Priority::Mainline, Priority::Ramp] {
            let v = toml::Value::try_from(p).unwrap();
            let mirror: PrioritySchema = v.try_into().unwrap();
            let back: Priority = toml::Value::try_from(mirror).unwrap().try_into().unwrap();
            assert_eq!(back, p);
        }
    }

    /// The shipped scenario with `edit` applied to its text, read from a temporary copy next
    /// to its OpenDRIVE file's copy; the error's message (file name stripped).
    fn read_edited(edit: impl Fn(&str) -> String) -> Result<super::super::LoadedScenario, String> {
        let root = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenarios/merge/highway_merge_100"
        );
        let text = std::fs::read_to_string(format!("{root}/merge.toml")).unwrap();
        let dir = tempfile::tempdir().unwrap();
        std::fs::copy(
            format!("{root}/highway_merge.xodr"),
            dir.path().join("highway_merge.xodr"),
        )
        .unwrap();
        let path = dir.path().join("merge.toml");
        std::fs::write(&path, edit(&text)).unwrap();
        super::super::read_scenario(&path).map_err(|e| {
            let m = e.to_string();
            let prefix = format!("{}: ", path.display());
            assert!(m.starts_with(&prefix), "{m}");
            m[prefix.len()..].to_string()
        })
    }

    fn spacing_rss(text: &str, keys: &str) -> String {
        text.replace(
            "rule = \"time_gap\"\ntime_gap_s = 1.0\nstandstill_m = 2.0",
            &format!("rule = \"rss\"\n{keys}"),
        )
    }

    #[test]
    fn the_shipped_scenario_passes_the_check() {
        let l = read_edited(str::to_string).unwrap();
        assert_eq!(l.scenario.mainline.len(), 6);
        // a route of integer ids is the same route
        let ints =
            read_edited(|t| t.replace("mainline_route = [\"2\"]", "mainline_route = [2]")).unwrap();
        assert_eq!(ints.scenario.road.xodr.unwrap().mainline_route, ["2"]);
    }

    #[test]
    fn every_missing_key_is_named_at_once() {
        let err = read_edited(|t| {
            spacing_rss(t, "")
                .replacen("speed_mps = 27.777777777777779\n", "", 1)
                .replace("plan_span_s = [0.0, 35.0]\n", "")
        })
        .unwrap_err();
        assert_eq!(
            err,
            "the top level is missing `plan_span_s`; \
             [mainline #1] is missing `speed_mps`; \
             [spacing] with rule = \"rss\" is missing `response_time_s`, `accel_max_mps2`, `brake_min_mps2`, `brake_max_mps2`"
        );
        let err = read_edited(|t| spacing_rss(t, "response_time_s = 0.3\nbrake_mn_mps2 = 4.0"))
            .unwrap_err();
        assert_eq!(
            err,
            "[spacing] with rule = \"rss\" is missing `accel_max_mps2`, `brake_min_mps2`, `brake_max_mps2`; \
             [spacing] with rule = \"rss\" has unknown `brake_mn_mps2` (expected `accel_max_mps2`, `brake_max_mps2`, `brake_min_mps2`, `response_time_s`, `rule`)"
        );
        // complete RSS keys are accepted and reach the planner's rule
        let l = read_edited(|t| {
            spacing_rss(
                t,
                "response_time_s = 0.3\naccel_max_mps2 = 1.5\nbrake_min_mps2 = 4.0\nbrake_max_mps2 = 8.0",
            )
        })
        .unwrap();
        assert_eq!(l.scenario.spacing, SpacingRule::Rss(RssParams::CONNECTED));
    }

    #[test]
    fn a_second_ramp_vehicle_is_refused_with_the_reason() {
        let err = read_edited(|t| {
            t.replace("[ramp]\n", "[[ramp]]\n").replace(
                "# tracking-error envelopes",
                "[[ramp]]\nid = \"r2\"\nt_s = 2.0\nstation_m = 130.0\nspeed_mps = 13.9\n# tracking-error envelopes",
            )
        })
        .unwrap_err();
        assert_eq!(
            err,
            "[[ramp]] is given 2 times: expected one [ramp] table (one ramp vehicle per scenario: \
             the slot planner plans a single ramp vehicle against the mainline schedule; write one \
             scenario per ramp vehicle)"
        );
    }

    /// `docs/src/merge-scenario.md` is `sttrack settings --merge-scenario --format markdown`;
    /// regenerate it with
    /// `cargo run -- settings --merge-scenario --format markdown > docs/src/merge-scenario.md`
    /// (or run this test with `STTRACK_WRITE_REFERENCE=1`).
    #[test]
    fn the_reference_page_is_current() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../docs/src/merge-scenario.md"
        );
        if std::env::var_os("STTRACK_WRITE_REFERENCE").is_some() {
            // the same page as the command writes, without building the binary
            std::fs::write(path, merge_scenario_markdown()).unwrap();
        }
        let page = std::fs::read_to_string(path).unwrap_or_default();
        assert!(
            page == merge_scenario_markdown(),
            "docs/src/merge-scenario.md is out of date: run `cargo run -- settings --merge-scenario --format markdown > docs/src/merge-scenario.md`"
        );
        // the keys the issue found undocumented are on it
        for key in [
            "reference_station_m",
            "plan_span_s",
            "road.extend_m",
            "spacing.response_time_s",
            "spacing.brake_max_mps2",
        ] {
            assert!(page.contains(&format!("| `{key}` |")), "{key}");
        }
    }
}
