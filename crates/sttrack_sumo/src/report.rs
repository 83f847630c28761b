//! The outputs of a co-simulation: `summary.json`, `vehicles.csv`, `merges.csv`.

use crate::cosim::{CosimRun, CosimSettings, Kind, files};
use crate::network::CosimNetwork;
use crate::outputs::{
    OutputFileError, SumoWarnings, ThroughputCheck, count_collisions, emergency_braking, read_ssm,
    read_trips,
};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;
use sttrack::merging::Envelope;

/// Format tag of `summary.json`.
pub const SUMMARY_FORMAT: &str = "sttrack-merge-cosim/1";

/// `summary.json` of a co-simulation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CosimSummary {
    /// Format tag.
    pub format: &'static str,
    /// SUMO's identification.
    pub sumo: String,
    /// Seed.
    pub seed: u64,
    /// Simulated time, s.
    pub duration_s: f64,
    /// SUMO step, s.
    pub step_s: f64,
    /// Control period of the connected vehicles, s.
    pub control_period_s: f64,
    /// Mainline demand, veh/h.
    pub demand_mainline_veh_h: f64,
    /// Ramp demand, veh/h.
    pub demand_ramp_veh_h: f64,
    /// Share of connected vehicles.
    pub cav_share: f64,
    /// Whether the coordinator drove the connected vehicles.
    pub coordinated: bool,
    /// Controller of the connected vehicles.
    pub controller: String,
    /// Vehicle preset of their plant.
    pub vehicle: String,
    /// Their localisation profile.
    pub localisation: String,
    /// Where the slots' envelopes came from: `scenario`, `perfect` or the file given.
    pub envelopes_source: String,
    /// Envelope of the slots.
    pub envelope: Envelope,
    /// Vehicles crossing the section `throughput_section_m` after the warm-up, per hour.
    pub throughput_veh_h: f64,
    /// Station of the throughput section, m.
    pub throughput_section_m: f64,
    /// Warm-up excluded from the throughput (free-flow travel time to the section), s.
    pub warmup_s: f64,
    /// Collisions in SUMO's collision output.
    pub collisions: usize,
    /// Merge pairs whose measured gap fell below the spacing rule's gap.
    pub gaps_below_required: usize,
    /// Merge pairs whose measured gap fell below the full safe distance (spacing plus
    /// envelopes).
    pub gaps_below_safe_distance: usize,
    /// Merges (lane changes from the acceleration lane into the mainline lane).
    pub merges: usize,
    /// Of which planned by the coordinator.
    pub coordinated_merges: usize,
    /// Ramp slots re-planned.
    pub replans: u32,
    /// Connected vehicles handed back without a safe slot.
    pub no_safe_slot: u32,
    /// Slot re-checks that found no safe replacement (the slot was kept).
    pub infeasible_kept: u32,
    /// Connected vehicles whose closed loop diverged.
    pub diverged: u32,
    /// Times a ramp vehicle without a safe slot was held (stopped before the taper, re-planned
    /// at every check) instead of being released into traffic.
    pub held: u32,
    /// Times the following guard started braking a controlled vehicle.
    pub guard_actions: u32,
    /// Times the lane-change gate made a ramp vehicle's lane change wait for its gap.
    pub gate_deferrals: u32,
    /// Steps the gate found the gap shut with no room left on the acceleration lane to wait.
    pub gate_exhausted: u32,
    /// Vehicles inserted.
    pub vehicles: usize,
    /// Vehicles that arrived.
    pub arrived: usize,
    /// Mean delay against free flow of the arrived vehicles (SUMO's `timeLoss`), s.
    pub delay_mean_s: Option<f64>,
    /// 95th percentile (nearest rank) of the same, s.
    pub delay_p95_s: Option<f64>,
    /// Smallest PET of SUMO's SSM device, s.
    pub min_pet_s: Option<f64>,
    /// Smallest TTC of SUMO's SSM device, s.
    pub min_ttc_s: Option<f64>,
    /// Largest DRAC of SUMO's SSM device, m/s².
    pub max_drac_mps2: Option<f64>,
    /// Smallest PET measured at the merges, s.
    pub min_merge_pet_s: Option<f64>,
    /// Emergency braking events (SUMO's statistics).
    pub emergency_braking: u64,
    /// SUMO's own warnings and the vehicles' long waits.
    pub sumo_warnings: SumoWarnings,
    /// Throughput against the demand that entered (flagged below 80 %).
    pub throughput_check: ThroughputCheck,
    /// SUMO's own files kept in the output directory.
    pub sumo_files: Vec<&'static str>,
}

fn p95(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    #[allow(
        clippy::cast_possible_truncation,
        clippy::cast_sign_loss,
        clippy::cast_precision_loss
    )]
    let rank = ((0.95 * v.len() as f64).ceil() as usize).clamp(1, v.len());
    Some(v[rank - 1])
}

fn min(it: impl Iterator<Item = f64>) -> Option<f64> {
    it.filter(|v| v.is_finite())
        .fold(None, |a, v| Some(a.map_or(v, |a: f64| a.min(v))))
}

/// Reads SUMO's files in `dir`, joins the trips into `run.vehicles` and builds the summary.
pub fn summarize(
    run: &mut CosimRun,
    net: &CosimNetwork,
    s: &CosimSettings,
    dir: &Path,
) -> Result<CosimSummary, OutputFileError> {
    let trips = read_trips(&dir.join(files::TRIPINFO))?;
    for v in &mut run.vehicles {
        if let Some(t) = trips.get(&v.id) {
            v.entry_s = t.depart_s;
            v.exit_s = t.arrival_s;
            v.delay_s = Some(t.time_loss_s);
        }
    }
    let mut delays: Vec<f64> = trips
        .values()
        .filter(|t| t.arrival_s.is_some() && t.time_loss_s.is_finite())
        .map(|t| t.time_loss_s)
        .collect();
    #[allow(clippy::cast_precision_loss)]
    let mean = (!delays.is_empty()).then(|| delays.iter().sum::<f64>() / delays.len() as f64);
    let ssm = read_ssm(&dir.join(files::SSM))?;
    let entry = net
        .lanes
        .get(&format!(
            "{}_0",
            net.mainline_route.first().map_or("", |e| e.as_str())
        ))
        .map_or(net.zone_start_m, |l| l.start_station_m);
    let warmup = ((run.section_station_m - entry) / s.slot.merge_speed_mps).ceil();
    let counted = run
        .section_crossings
        .iter()
        .filter(|c| c.0 >= warmup)
        .count();
    let span = s.duration_s - warmup;
    #[allow(clippy::cast_precision_loss)]
    let throughput = if span > 0.0 {
        counted as f64 * 3600.0 / span
    } else {
        0.0
    };
    let pairs = || run.merges.iter().flat_map(|m| m.pairs.iter());
    Ok(CosimSummary {
        format: SUMMARY_FORMAT,
        sumo: run.sumo_version.clone(),
        seed: s.seed,
        duration_s: s.duration_s,
        step_s: s.step_s,
        control_period_s: s.step_s / f64::from(s.substeps),
        demand_mainline_veh_h: s.mainline_veh_h,
        demand_ramp_veh_h: s.ramp_veh_h,
        cav_share: s.cav_share,
        coordinated: s.coordinate,
        controller: s.labels.controller.clone(),
        vehicle: s.labels.vehicle.clone(),
        localisation: s.labels.localisation.clone(),
        envelopes_source: s.labels.envelopes.clone(),
        envelope: s.spec.envelope,
        throughput_veh_h: throughput,
        throughput_section_m: run.section_station_m,
        warmup_s: warmup,
        collisions: count_collisions(&dir.join(files::COLLISIONS))?,
        gaps_below_required: pairs().filter(|p| p.below_required).count(),
        gaps_below_safe_distance: pairs()
            .filter(|p| p.measured_min_gap_m < p.required_gap_m)
            .count(),
        merges: run.merges.len(),
        coordinated_merges: run.merges.iter().filter(|m| m.coordinated).count(),
        replans: run.replans,
        no_safe_slot: run.no_safe_slot,
        infeasible_kept: run.infeasible_kept,
        diverged: run.diverged,
        held: run.held,
        guard_actions: run.guard_actions,
        gate_deferrals: run.gate_deferrals,
        gate_exhausted: run.gate_exhausted,
        vehicles: run.vehicles.len(),
        arrived: trips.values().filter(|t| t.arrival_s.is_some()).count(),
        delay_mean_s: mean,
        delay_p95_s: p95(&mut delays),
        min_pet_s: ssm.min_pet_s,
        min_ttc_s: ssm.min_ttc_s,
        max_drac_mps2: ssm.max_drac_mps2,
        min_merge_pet_s: min(pairs().filter_map(|p| p.pet_s)),
        emergency_braking: emergency_braking(&dir.join(files::STATISTICS))?,
        sumo_warnings: SumoWarnings::read(&dir.join(files::LOG), &trips)?,
        throughput_check: ThroughputCheck::read(
            &dir.join(files::STATISTICS),
            s.duration_s,
            warmup,
            throughput,
        )?,
        sumo_files: vec![
            files::FCD,
            files::SSM,
            files::COLLISIONS,
            files::TRIPINFO,
            files::STATISTICS,
            files::ROUTES,
            files::LOG,
        ],
    })
}

fn opt(v: Option<f64>) -> String {
    v.map_or_else(String::new, |v| format!("{v:.3}"))
}

/// `vehicles.csv`: id, kind, origin, entry and exit time, delay, slot, re-plans, hand-over.
pub fn vehicles_csv(run: &CosimRun) -> String {
    let mut s = String::from(
        "id,kind,origin,entry_s,exit_s,delay_s,slot_merge_s,first_slot_merge_s,replans,handover\n",
    );
    for v in &run.vehicles {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{}",
            v.id,
            match v.kind {
                Kind::Cav => "cav",
                Kind::Human => "human",
            },
            v.origin,
            opt(Some(v.entry_s).filter(|x| x.is_finite())),
            opt(v.exit_s),
            opt(v.delay_s),
            opt(v.slot_s),
            opt(v.slot_first_s),
            v.replans,
            serde_json::to_value(v.handover)
                .ok()
                .and_then(|x| x.as_str().map(str::to_owned))
                .unwrap_or_default()
        );
    }
    s
}

/// `merges.csv`: one row per merge pair (required, planned and measured gaps, PET).
pub fn merges_csv(run: &CosimRun) -> String {
    let mut s = String::from(
        "merging,kind,coordinated,t_s,station_m,side,leader,follower,required_gap_m,required_spacing_m,planned_gap_m,measured_gap_m,measured_min_gap_m,pet_s,below_required\n",
    );
    for m in &run.merges {
        for p in &m.pairs {
            let _ = writeln!(
                s,
                "{},{},{},{:.3},{:.3},{},{},{},{:.3},{:.3},{},{:.3},{:.3},{},{}",
                m.id,
                if m.kind == Kind::Cav { "cav" } else { "human" },
                m.coordinated,
                m.t_s,
                m.station_m,
                p.side,
                p.leader,
                p.follower,
                p.required_gap_m,
                p.required_spacing_m,
                opt(p.planned_gap_m),
                p.measured_gap_m,
                p.measured_min_gap_m,
                opt(p.pet_s),
                p.below_required
            );
        }
        if m.pairs.is_empty() {
            let _ = writeln!(
                s,
                "{},{},{},{:.3},{:.3},,,,,,,,,,false",
                m.id,
                if m.kind == Kind::Cav { "cav" } else { "human" },
                m.coordinated,
                m.t_s,
                m.station_m
            );
        }
    }
    s
}

/// One row of the key-figures table of a co-simulation's `report.html`: a group heading, a
/// name, the value rounded for reading, its unit (empty for counts and text).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KeyFigure {
    /// Group the row belongs to (`Run`, `Traffic`, `Safety`, `Coordinator`, `SUMO`, `Other`).
    pub group: &'static str,
    /// What the figure is.
    pub name: String,
    /// The value as shown: rounded, `–` where there is none, `yes`/`no`, lists joined by `, `.
    pub value: String,
    /// Its unit (`s`, `m`, `veh/h`, `m/s²`, `%`), empty for counts and text.
    pub unit: String,
}

/// How a known field of `summary.json` is shown.
#[derive(Debug, Clone, Copy)]
enum Show {
    /// A number with this many decimals.
    Fixed(usize),
    /// A share shown in per cent (three significant digits).
    Percent,
    /// Anything else: [`generic`].
    Generic,
}

/// A known field: its dotted path in `summary.json`, group, name, unit and rounding.
type Known = (&'static str, &'static str, &'static str, &'static str, Show);

/// The known fields of `summary.json`, in the order the table shows them.
#[rustfmt::skip]
const KNOWN: &[Known] = &[
    ("duration_s", "Run", "simulated time", "s", Show::Generic),
    ("seed", "Run", "seed", "", Show::Generic),
    ("demand_mainline_veh_h", "Run", "demand, mainline", "veh/h", Show::Fixed(0)),
    ("demand_ramp_veh_h", "Run", "demand, ramp", "veh/h", Show::Fixed(0)),
    ("cav_share", "Run", "connected share", "%", Show::Percent),
    ("coordinated", "Run", "coordinated", "", Show::Generic),
    ("controller", "Run", "controller", "", Show::Generic),
    ("vehicle", "Run", "vehicle", "", Show::Generic),
    ("localisation", "Run", "localisation", "", Show::Generic),
    ("envelopes_source", "Run", "envelopes from", "", Show::Generic),
    ("envelope.max_lead_m", "Run", "envelope, largest lead", "m", Show::Fixed(3)),
    ("envelope.max_lag_m", "Run", "envelope, largest lag", "m", Show::Fixed(3)),
    ("envelope.max_lateral_m", "Run", "envelope, largest |lateral|", "m", Show::Fixed(3)),
    ("step_s", "Run", "SUMO step", "s", Show::Generic),
    ("control_period_s", "Run", "control period", "s", Show::Generic),
    ("vehicles", "Traffic", "vehicles inserted", "", Show::Generic),
    ("arrived", "Traffic", "vehicles arrived", "", Show::Generic),
    ("throughput_veh_h", "Traffic", "throughput", "veh/h", Show::Fixed(0)),
    ("throughput_section_m", "Traffic", "throughput section (station)", "m", Show::Fixed(1)),
    ("warmup_s", "Traffic", "warm-up not counted", "s", Show::Fixed(0)),
    ("delay_mean_s", "Traffic", "delay, mean", "s", Show::Fixed(2)),
    ("delay_p95_s", "Traffic", "delay, 95th percentile", "s", Show::Fixed(2)),
    ("merges", "Traffic", "merges", "", Show::Generic),
    ("coordinated_merges", "Traffic", "merges planned by the coordinator", "", Show::Generic),
    ("collisions", "Safety", "collisions", "", Show::Generic),
    ("gaps_below_required", "Safety", "merge pairs below the spacing rule's gap", "", Show::Generic),
    ("gaps_below_safe_distance", "Safety", "merge pairs below the safe distance", "", Show::Generic),
    ("min_merge_pet_s", "Safety", "PET at the merges, smallest", "s", Show::Fixed(2)),
    ("min_pet_s", "Safety", "PET (SSM), smallest", "s", Show::Fixed(2)),
    ("min_ttc_s", "Safety", "TTC (SSM), smallest", "s", Show::Fixed(2)),
    ("max_drac_mps2", "Safety", "DRAC (SSM), largest", "m/s²", Show::Fixed(2)),
    ("emergency_braking", "Safety", "emergency brakings (SUMO)", "", Show::Generic),
    ("sumo_warnings.emergency_brakings", "SUMO", "warnings: emergency brakings", "", Show::Generic),
    ("sumo_warnings.max_emergency_decel_mps2", "SUMO", "warnings: largest emergency deceleration", "m/s²", Show::Fixed(1)),
    ("sumo_warnings.emergency_stops", "SUMO", "warnings: emergency stops", "", Show::Generic),
    ("sumo_warnings.teleports", "SUMO", "warnings: teleports", "", Show::Generic),
    ("sumo_warnings.emergency_insertions", "SUMO", "warnings: emergency insertions", "", Show::Generic),
    ("sumo_warnings.other_warnings", "SUMO", "warnings: other", "", Show::Generic),
    ("sumo_warnings.long_waits", "SUMO", "vehicles waiting > 10 s", "", Show::Generic),
    ("sumo_warnings.max_wait_s", "SUMO", "longest wait", "s", Show::Fixed(2)),
    ("replans", "Coordinator", "ramp slots re-planned", "", Show::Generic),
    ("held", "Coordinator", "ramp vehicles held", "", Show::Generic),
    ("guard_actions", "Coordinator", "following-guard episodes", "", Show::Generic),
    ("gate_deferrals", "Coordinator", "lane changes made to wait for their gap", "", Show::Generic),
    ("gate_exhausted", "Coordinator", "steps with the gap shut and no room to wait", "", Show::Generic),
    ("infeasible_kept", "Coordinator", "infeasible slots kept (no replacement)", "", Show::Generic),
    ("no_safe_slot", "Coordinator", "handed back without a safe slot", "", Show::Generic),
    ("diverged", "Coordinator", "closed loops diverged", "", Show::Generic),
    ("throughput_check.entered_veh_h", "Traffic", "vehicles loaded by SUMO", "veh/h", Show::Fixed(0)),
    ("throughput_check.served_share", "Traffic", "throughput / loaded", "%", Show::Percent),
    ("throughput_check.below_demand", "Traffic", "throughput far below demand", "", Show::Generic),
    ("sumo", "SUMO", "version", "", Show::Generic),
    ("sumo_files", "SUMO", "files kept", "", Show::Generic),
    ("format", "SUMO", "summary format", "", Show::Generic),
];

/// Unit suffixes of field names (longest first) and the units they stand for.
const UNIT_SUFFIXES: &[(&str, &str)] = &[
    ("_veh_h", "veh/h"),
    ("_mps2", "m/s²"),
    ("_mps", "m/s"),
    ("_kmh", "km/h"),
    ("_rad", "rad"),
    ("_pct", "%"),
    ("_ns", "ns"),
    ("_hz", "Hz"),
    ("_m", "m"),
    ("_s", "s"),
];

/// The groups in the order the table shows them; fields not in [`KNOWN`] go to `Other`.
const GROUPS: &[&str] = &["Run", "Traffic", "Safety", "Coordinator", "SUMO", "Other"];

/// The key figures of a co-simulation's `summary.json` (as JSON, so that a summary with more
/// fields than this build knows is shown too): the known fields with their names, units and
/// rounding (counts as integers, delays, PET and TTC to 0.01 s, throughput to 1 veh/h,
/// envelopes to 1 mm), grouped as Run, Traffic, Safety, Coordinator, SUMO; every other field in the group `Other`,
/// named after its key (a nested field as `parent: child`), its unit taken from the key's
/// suffix (`_s`, `_m`, `_veh_h`, …) and its number to three significant digits. No value is
/// ever a JSON text: objects are split into rows and lists joined by `, `.
///
/// ```
/// use sttrack_sumo::report::key_figures;
/// let s = serde_json::json!({"delay_mean_s": 1.4908450704225358, "merges": 21,
///     "sumo_notes": {"teleports": 2}, "wait_max_s": 40.123});
/// let rows: Vec<[String; 3]> = key_figures(&s).into_iter()
///     .map(|k| [k.name, k.value, k.unit]).collect();
/// assert_eq!(rows, [
///     ["delay, mean", "1.49", "s"], ["merges", "21", ""],
///     ["sumo notes: teleports", "2", ""], ["wait max", "40.1", "s"],
/// ].map(|r| r.map(String::from)));
/// ```
pub fn key_figures(summary: &serde_json::Value) -> Vec<KeyFigure> {
    let mut leaves = Vec::new();
    flatten(String::new(), summary, &mut leaves);
    let mut rows: Vec<(usize, usize, KeyFigure)> = leaves
        .into_iter()
        .map(|(path, v)| match KNOWN.iter().position(|k| k.0 == path) {
            Some(i) => {
                let (_, group, name, unit, show) = KNOWN[i];
                let row = KeyFigure {
                    group,
                    name: name.into(),
                    value: shown(v, show),
                    unit: unit.into(),
                };
                (group_rank(group), i, row)
            }
            None => (group_rank("Other"), KNOWN.len(), unknown(&path, v)),
        })
        .collect();
    // stable: unknown fields keep the summary's (key) order
    rows.sort_by_key(|r| (r.0, r.1));
    rows.into_iter().map(|r| r.2).collect()
}

fn group_rank(group: &str) -> usize {
    GROUPS
        .iter()
        .position(|g| *g == group)
        .unwrap_or(GROUPS.len())
}

/// `(dotted path, value)` of every scalar (or list of scalars) in `v`.
fn flatten<'a>(
    path: String,
    v: &'a serde_json::Value,
    out: &mut Vec<(String, &'a serde_json::Value)>,
) {
    use serde_json::Value;
    let child = |k: &str| {
        if path.is_empty() {
            k.to_owned()
        } else {
            format!("{path}.{k}")
        }
    };
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                flatten(child(k), x, out);
            }
        }
        Value::Array(a) if a.iter().any(|x| x.is_object() || x.is_array()) => {
            for (i, x) in a.iter().enumerate() {
                flatten(child(&(i + 1).to_string()), x, out);
            }
        }
        _ => out.push((path, v)),
    }
}

/// A field this build does not know: named after its path, unit from its suffix.
fn unknown(path: &str, v: &serde_json::Value) -> KeyFigure {
    let last = path.rsplit('.').next().unwrap_or(path);
    let (stem, unit) = UNIT_SUFFIXES
        .iter()
        .find_map(|(suffix, unit)| {
            last.strip_suffix(suffix)
                .filter(|s| !s.is_empty())
                .map(|s| (s, *unit))
        })
        .unwrap_or((last, ""));
    let parents = &path[..path.len() - last.len()];
    let name = format!("{}{stem}", parents.replace('.', ": ")).replace('_', " ");
    KeyFigure {
        group: "Other",
        name,
        value: shown(v, Show::Generic),
        unit: unit.into(),
    }
}

fn shown(v: &serde_json::Value, show: Show) -> String {
    match (show, v.as_f64()) {
        (Show::Fixed(d), Some(x)) => format!("{x:.d$}"),
        (Show::Percent, Some(x)) => significant(100.0 * x),
        _ => generic(v),
    }
}

/// A value without a known rounding: `–` for none, `yes`/`no`, integers as they are, other
/// numbers to three significant digits (never fewer than their integer digits), text as it
/// is, lists of these joined by `, `.
fn generic(v: &serde_json::Value) -> String {
    use serde_json::Value;
    match v {
        Value::Null => "–".into(),
        Value::Bool(true) => "yes".into(),
        Value::Bool(false) => "no".into(),
        Value::Number(n) if n.is_i64() || n.is_u64() => n.to_string(),
        Value::Number(n) => n.as_f64().map_or_else(|| n.to_string(), significant),
        Value::String(s) => s.clone(),
        Value::Array(a) if a.is_empty() => "–".into(),
        Value::Array(a) => a.iter().map(generic).collect::<Vec<_>>().join(", "),
        Value::Object(_) => String::new(), // flattened before; never reached
    }
}

/// `x` to three significant digits (at most 6 decimals), trailing zeros dropped, never `-0`.
fn significant(x: f64) -> String {
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let decimals = if x == 0.0 || !x.is_finite() {
        0
    } else {
        (2.0 - x.abs().log10().floor()).clamp(0.0, 6.0) as usize
    };
    let s = format!("{x:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s.as_str()
    };
    if s == "-0" { "0".into() } else { s.into() }
}
