//! Outputs of the merge commands: `pairs.csv`, the merge `summary.json` and `plan.json`.

use crate::trajectory_csv::push_opt;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use sttrack::merging::{
    Envelope, JerkProfile, MergeAnalysis, PairSide, Priority, SeedRun, SpacingRule,
};

/// Columns of `pairs.csv`.
pub const PAIRS_HEADER: &str = "side,leader,follower,merge_time_s,leader_speed_mps,follower_speed_mps,spacing_m,required_gap_m,required_gap_s,planned_gap_m,worst_gap_m,margin_m,window_start_s,window_end_s,min_gap_m,min_margin_m,min_margin_time_s,safe,headway_s,worst_headway_s,pet_s,worst_pet_s,ttc_s,worst_ttc_s,drac_mps2,worst_drac_mps2,capacity_veh_h,capacity_no_error_veh_h";

/// Renders the pairs of an analysis as CSV (empty cells where undefined).
pub fn pairs_to_csv(a: &MergeAnalysis) -> String {
    let mut out = String::from(PAIRS_HEADER);
    out.push('\n');
    for p in &a.pairs {
        out.push_str(match p.side {
            PairSide::Ahead => "ahead",
            PairSide::Behind => "behind",
        });
        out.push(',');
        out.push_str(&p.leader);
        out.push(',');
        out.push_str(&p.follower);
        let vals = [
            Some(p.merge_time_s),
            Some(p.leader_speed_mps),
            Some(p.follower_speed_mps),
            Some(p.spacing_m),
            Some(p.required_gap_m),
            p.required_gap_s,
            Some(p.planned_gap_m),
            Some(p.worst_gap_m),
            Some(p.margin_m),
            Some(p.window_start_s),
            Some(p.window_end_s),
            Some(p.min_gap_m),
            Some(p.min_margin_m),
            Some(p.min_margin_time_s),
        ];
        for v in vals {
            out.push(',');
            push_opt(&mut out, v);
        }
        out.push_str(if p.safe { ",true" } else { ",false" });
        for v in [
            p.headway_s,
            p.worst_headway_s,
            p.pet_s,
            p.worst_pet_s,
            p.ttc_s,
            p.worst_ttc_s,
            p.drac_mps2,
            p.worst_drac_mps2,
            Some(p.capacity_veh_h),
            Some(p.capacity_no_error_veh_h),
        ] {
            out.push(',');
            push_opt(&mut out, v);
        }
        out.push('\n');
    }
    out
}

/// The content of the merge `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MergeSummary {
    /// Always [`SUMMARY_FORMAT`](super::SUMMARY_FORMAT).
    pub format: String,
    /// The spacing rule used.
    pub spacing: SpacingRule,
    /// Envelope of every vehicle, by id.
    pub envelopes: BTreeMap<String, Envelope>,
    /// The analysis.
    pub analysis: MergeAnalysis,
}

/// Format marker of `plan.json`.
pub const SLOT_FORMAT: &str = "sttrack-merge-slot/1";

/// The content of `plan.json`: the chosen slot and the ramp vehicle's profile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SlotReport {
    /// Always [`SLOT_FORMAT`].
    pub format: String,
    /// Scenario name.
    pub scenario: String,
    /// Who yielded.
    pub priority: Priority,
    /// When the ramp vehicle's front passes the merge point, s.
    pub merge_time_s: f64,
    /// Its speed there, m/s.
    pub merge_speed_mps: f64,
    /// Its cruise speed before the final speed change, m/s.
    pub cruise_speed_mps: f64,
    /// Delay of each mainline vehicle, s.
    pub delays_s: BTreeMap<String, f64>,
    /// The ramp vehicle's jerk-limited profile (station in the merge frame).
    pub profile: JerkProfile,
}

/// Renders any serialisable report as pretty JSON with a trailing newline.
pub fn to_json<T: Serialize>(value: &T) -> String {
    let mut s =
        serde_json::to_string_pretty(value).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
    s.push('\n');
    s
}

/// Columns of `runs.csv` (`sttrack merge simulate`): per seed and pair the measured gap at the
/// merge point and its minimum, the required gap, the measured minimum margin, the measured
/// PET, the planned worst case under the measured envelopes, and whether the measured gap fell
/// below the required one. Lengths m, times s, 4 decimals; empty cells where undefined.
pub const RUNS_HEADER: &str = "seed,side,leader,follower,measured_gap_at_merge_m,measured_min_gap_m,required_gap_m,measured_min_margin_m,measured_pet_s,planned_worst_min_gap_m,planned_worst_pet_s,below_required";

/// Format marker of the `summary.json` of `sttrack merge simulate`.
pub const SIMULATION_FORMAT: &str = "sttrack-merge-simulation/2";

fn opt4(v: Option<f64>) -> String {
    v.map_or_else(String::new, |v| format!("{v:.4}"))
}

/// `runs.csv` ([`RUNS_HEADER`]) of seeded merge runs; `planned` is the check of the plans under
/// the measured envelopes (its pairs give the planned worst case of each measured pair). A
/// seed whose driven merge could not be checked has no rows.
pub fn runs_to_csv(runs: &[SeedRun], planned: &MergeAnalysis) -> String {
    use std::fmt::Write as _;
    let mut csv = String::from(RUNS_HEADER);
    csv.push('\n');
    for r in runs {
        let Ok(m) = &r.measured else { continue };
        for p in &m.pairs {
            let plan_pair = planned
                .pairs
                .iter()
                .find(|q| q.leader == p.leader && q.follower == p.follower);
            let _ = writeln!(
                csv,
                "{},{},{},{},{:.4},{:.4},{:.4},{:.4},{},{},{},{}",
                r.seed,
                if p.side == PairSide::Ahead {
                    "ahead"
                } else {
                    "behind"
                },
                p.leader,
                p.follower,
                p.planned_gap_m,
                p.min_gap_m,
                p.required_gap_m,
                p.min_margin_m,
                opt4(p.pet_s),
                opt4(plan_pair.map(|q| q.min_worst_gap_m)),
                opt4(plan_pair.and_then(|q| q.worst_pet_s)),
                p.min_margin_m < 0.0
            );
        }
    }
    csv
}

/// One line per measured gap below the required one, and per seed whose driven merge could not
/// be checked, in seed order.
pub fn violations(runs: &[SeedRun]) -> Vec<String> {
    let mut out = Vec::new();
    for r in runs {
        match &r.measured {
            Ok(m) => out.extend(m.pairs.iter().filter(|p| p.min_margin_m < 0.0).map(|p| {
                format!(
                    "seed {}: {} → {} measured gap {:.2} m below the required {:.2} m",
                    r.seed,
                    p.leader,
                    p.follower,
                    p.min_gap_m,
                    p.min_gap_m - p.min_margin_m
                )
            })),
            Err(e) => out.push(format!("seed {}: not checkable: {e}", r.seed)),
        }
    }
    out
}

/// An envelope file (the format [`read_envelopes`](super::read_envelopes) reads): a `#`
/// comment line, `[default]` = `overall` and one `[vehicles.<id>]` section per entry of
/// `per_vehicle`, values with 4 decimals.
pub fn envelopes_to_toml(
    comment: &str,
    overall: &Envelope,
    per_vehicle: &BTreeMap<String, Envelope>,
) -> String {
    use std::fmt::Write as _;
    let values = |out: &mut String, e: &Envelope| {
        let _ = write!(
            out,
            "max_lead_m = {:.4}\nmax_lag_m = {:.4}\nmax_lateral_m = {:.4}\n",
            e.max_lead_m, e.max_lag_m, e.max_lateral_m
        );
    };
    let mut out = format!("# {comment}\n[default]\n");
    values(&mut out, overall);
    for (id, e) in per_vehicle {
        let _ = write!(out, "\n[vehicles.{id}]\n");
        values(&mut out, e);
    }
    out
}

/// The content of the `summary.json` of `sttrack merge simulate`; written by
/// [`MergeSimulationSummary::to_json`] with the keys of every object sorted.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MergeSimulationSummary {
    /// [`SIMULATION_FORMAT`].
    pub format: String,
    /// Controller of every vehicle.
    pub controller: String,
    /// Vehicle preset.
    pub vehicle: String,
    /// The seeds run.
    pub seeds: Vec<u64>,
    /// The spacing rule the measured gaps were compared with.
    pub spacing: SpacingRule,
    /// The envelope measured over every vehicle and seed.
    pub envelope: Envelope,
    /// The envelope measured per vehicle over the seeds.
    pub envelopes: BTreeMap<String, Envelope>,
    /// The check of the plans under the measured envelopes.
    pub planned_with_measured_envelopes: MergeAnalysis,
    /// Every seed's outcome.
    pub runs: Vec<SeedRun>,
    /// See [`violations`].
    pub violations: Vec<String>,
}

impl MergeSimulationSummary {
    /// Pretty JSON with a trailing newline, the keys of every object (also nested ones) in
    /// alphabetical order.
    pub fn to_json(&self) -> String {
        match serde_json::to_value(self) {
            Ok(v) => to_json(&v),
            Err(e) => format!("{{\"error\": \"{e}\"}}\n"),
        }
    }
}
