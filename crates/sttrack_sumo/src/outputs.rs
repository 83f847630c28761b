//! Readers of SUMO's own output files: collisions, statistics, trip information, SSM.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A SUMO output file could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{path}: {message}")]
pub struct OutputFileError {
    /// File.
    pub path: PathBuf,
    /// Cause (line, element).
    pub message: String,
}

fn parse<T>(
    path: &Path,
    f: impl FnOnce(&roxmltree::Document<'_>) -> Result<T, String>,
) -> Result<T, OutputFileError> {
    let err = |message| OutputFileError {
        path: path.into(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| err(e.to_string()))?;
    let doc = roxmltree::Document::parse(&text).map_err(|e| err(format!("not XML: {e}")))?;
    f(&doc).map_err(err)
}

fn num(n: roxmltree::Node<'_, '_>, name: &str) -> Result<Option<f64>, String> {
    match n.attribute(name) {
        None | Some("NA" | "-" | "") => Ok(None),
        Some(v) => v.trim().parse::<f64>().map(Some).map_err(|_| {
            format!(
                "line {}: <{}> {name}=\"{v}\" is not a number",
                n.document().text_pos_at(n.range().start).row,
                n.tag_name().name()
            )
        }),
    }
}

/// Number of `<collision>` elements of a `--collision-output` file.
pub fn count_collisions(path: &Path) -> Result<usize, OutputFileError> {
    parse(path, |d| {
        Ok(d.descendants()
            .filter(|n| n.has_tag_name("collision"))
            .count())
    })
}

/// `emergencyBraking` of the `<safety>` element of a `--statistic-output` file.
pub fn emergency_braking(path: &Path) -> Result<u64, OutputFileError> {
    parse(path, |d| {
        let s = d
            .descendants()
            .find(|n| n.has_tag_name("safety"))
            .ok_or("no <safety> element")?;
        let v = num(s, "emergencyBraking")?.ok_or("<safety> has no emergencyBraking")?;
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        Ok(v.max(0.0) as u64)
    })
}

/// One `<tripinfo>`.
#[derive(Debug, Clone, PartialEq)]
pub struct Trip {
    /// Departure time, s.
    pub depart_s: f64,
    /// Arrival time, s (`None`: still driving at the end).
    pub arrival_s: Option<f64>,
    /// Time lost against driving at the ideal speed (SUMO's `timeLoss`), s.
    pub time_loss_s: f64,
    /// Time spent at speeds below 0.1 m/s (SUMO's `waitingTime`), s.
    pub waiting_s: f64,
    /// Vehicle type.
    pub vtype: String,
}

/// The trips of a `--tripinfo-output` file by vehicle id.
pub fn read_trips(path: &Path) -> Result<BTreeMap<String, Trip>, OutputFileError> {
    parse(path, |d| {
        let mut out = BTreeMap::new();
        for t in d.descendants().filter(|n| n.has_tag_name("tripinfo")) {
            let id = t.attribute("id").ok_or("<tripinfo> without id")?;
            let arrival = num(t, "arrival")?.filter(|a| *a >= 0.0);
            out.insert(
                id.to_owned(),
                Trip {
                    depart_s: num(t, "depart")?.unwrap_or(f64::NAN),
                    arrival_s: arrival,
                    time_loss_s: num(t, "timeLoss")?.unwrap_or(f64::NAN),
                    waiting_s: num(t, "waitingTime")?.unwrap_or(0.0),
                    vtype: t.attribute("vType").unwrap_or("").to_owned(),
                },
            );
        }
        Ok(out)
    })
}

/// Extremes of the SSM device's conflicts.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SsmExtremes {
    /// Smallest time to collision over all conflicts, s.
    pub min_ttc_s: Option<f64>,
    /// Smallest post-encroachment time, s.
    pub min_pet_s: Option<f64>,
    /// Largest deceleration rate to avoid a crash, m/s².
    pub max_drac_mps2: Option<f64>,
    /// Number of conflicts recorded.
    pub conflicts: usize,
}

/// Minimum TTC and PET and maximum DRAC of an SSM file (`--device.ssm.file`). SUMO writes the
/// file only once a vehicle carrying the device existed: a missing file is a run in which no
/// vehicle was inserted (no conflicts).
pub fn read_ssm(path: &Path) -> Result<SsmExtremes, OutputFileError> {
    if !path.exists() {
        return Ok(SsmExtremes::default());
    }
    parse(path, |d| {
        let mut e = SsmExtremes::default();
        let fold = |acc: Option<f64>, v: f64, min: bool| {
            Some(acc.map_or(v, |a| if min { a.min(v) } else { a.max(v) }))
        };
        for c in d.descendants().filter(|n| n.has_tag_name("conflict")) {
            e.conflicts += 1;
            for m in c.children().filter(|n| n.is_element()) {
                let Some(v) = num(m, "value")? else { continue };
                if !v.is_finite() {
                    continue;
                }
                match m.tag_name().name() {
                    "minTTC" => e.min_ttc_s = fold(e.min_ttc_s, v, true),
                    "PET" => e.min_pet_s = fold(e.min_pet_s, v, true),
                    "maxDRAC" => e.max_drac_mps2 = fold(e.max_drac_mps2, v, false),
                    _ => {}
                }
            }
        }
        Ok(e)
    })
}

/// A vehicle waiting longer than this in total (SUMO's `waitingTime`: time at speeds below
/// 0.1 m/s) is a long wait in [`SumoWarnings`], s.
pub const LONG_WAIT_S: f64 = 10.0;

/// SUMO's own warnings of a run (its log, `sumo-log.txt`) and the vehicles' waiting times
/// (trip information): what SUMO's models had to do to cope with the run.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct SumoWarnings {
    /// `Vehicle '…' performs emergency braking …` warnings (SUMO warns when a vehicle brakes
    /// harder than its `decel`; the statistics' `emergencyBraking` counts the same events).
    pub emergency_brakings: usize,
    /// Largest deceleration of those warnings (`decel=`), m/s².
    pub max_emergency_decel_mps2: Option<f64>,
    /// `… performs emergency stop at the end of lane …` warnings.
    pub emergency_stops: usize,
    /// `Teleporting vehicle …` warnings (SUMO moved a stuck or colliding vehicle on).
    pub teleports: usize,
    /// `… is inserted in an emergency situation` warnings.
    pub emergency_insertions: usize,
    /// Other warning lines.
    pub other_warnings: usize,
    /// Vehicles that waited longer than [`LONG_WAIT_S`] in total.
    pub long_waits: usize,
    /// Longest total waiting time of a vehicle, s.
    pub max_wait_s: Option<f64>,
}

/// The number after `key` in `line` (`decel=12.50,` → 12.5).
fn number_after(line: &str, key: &str) -> Option<f64> {
    let rest = &line[line.find(key)? + key.len()..];
    let end = rest
        .find(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | 'E')))
        .unwrap_or(rest.len());
    rest[..end].trim_end_matches('.').parse().ok()
}

/// Counts SUMO's warnings in the text of its log; aggregated lines (`Warning: N total messages
/// of type: …`) count N in all for their kind.
pub fn count_warnings(log: &str) -> SumoWarnings {
    let mut w = SumoWarnings::default();
    let mut aggregated: Vec<(&'static str, usize)> = Vec::new();
    for line in log.lines() {
        let Some(msg) = line.trim().strip_prefix("Warning: ") else {
            continue;
        };
        let (kind, total) = match msg.split_once(" total messages of type: ") {
            Some((n, rest)) => (warning_kind(rest), n.trim().parse::<usize>().ok()),
            None => (warning_kind(msg), None),
        };
        if let Some(n) = total {
            aggregated.push((kind, n));
            continue;
        }
        if kind == "emergency braking" {
            let d = number_after(msg, "decel=");
            w.max_emergency_decel_mps2 = match (w.max_emergency_decel_mps2, d) {
                (Some(a), Some(b)) => Some(a.max(b)),
                (a, b) => a.or(b),
            };
        }
        *w.count(kind) += 1;
    }
    for (kind, n) in aggregated {
        let c = w.count(kind);
        *c = (*c).max(n);
    }
    w
}

fn warning_kind(msg: &str) -> &'static str {
    if msg.contains("performs emergency braking") {
        "emergency braking"
    } else if msg.contains("performs emergency stop") {
        "emergency stop"
    } else if msg.starts_with("Teleporting ") {
        "teleport"
    } else if msg.contains("inserted in an emergency situation") {
        "emergency insertion"
    } else {
        "other"
    }
}

impl SumoWarnings {
    fn count(&mut self, kind: &str) -> &mut usize {
        match kind {
            "emergency braking" => &mut self.emergency_brakings,
            "emergency stop" => &mut self.emergency_stops,
            "teleport" => &mut self.teleports,
            "emergency insertion" => &mut self.emergency_insertions,
            _ => &mut self.other_warnings,
        }
    }

    /// The warnings of SUMO's log file and the waits of the trips.
    pub fn read(log: &Path, trips: &BTreeMap<String, Trip>) -> Result<Self, OutputFileError> {
        let text = std::fs::read_to_string(log).map_err(|e| OutputFileError {
            path: log.into(),
            message: e.to_string(),
        })?;
        let mut w = count_warnings(&text);
        w.long_waits = trips.values().filter(|t| t.waiting_s > LONG_WAIT_S).count();
        w.max_wait_s = trips
            .values()
            .map(|t| t.waiting_s)
            .filter(|v| v.is_finite())
            .reduce(f64::max);
        Ok(w)
    }
}

/// A run's throughput is flagged when it carries less than this share of the demand that
/// entered the network.
pub const MIN_SERVED_SHARE: f64 = 0.8;

/// Throughput against the demand that entered: whether the merge carried what came.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ThroughputCheck {
    /// Vehicles SUMO loaded from the flows (its statistics' `loaded`) per hour of the run,
    /// veh/h.
    pub entered_veh_h: f64,
    /// Throughput over that (`None` when nothing entered or the run was not longer than its
    /// warm-up).
    pub served_share: Option<f64>,
    /// `served_share < MIN_SERVED_SHARE` ([`MIN_SERVED_SHARE`] = 0.8).
    pub below_demand: bool,
}

impl ThroughputCheck {
    /// The check of a run of `duration_s` with `throughput_veh_h` counted after `warmup_s`,
    /// from the statistics file (nothing is judged when the run is not longer than the
    /// warm-up: no throughput was counted).
    pub fn read(
        statistics: &Path,
        duration_s: f64,
        warmup_s: f64,
        throughput_veh_h: f64,
    ) -> Result<Self, OutputFileError> {
        let loaded = parse(statistics, |d| {
            let v = d
                .descendants()
                .find(|n| n.has_tag_name("vehicles"))
                .ok_or("no <vehicles> element")?;
            num(v, "loaded")?.ok_or_else(|| "<vehicles> has no loaded".to_string())
        })?;
        let entered = if duration_s > 0.0 {
            loaded * 3600.0 / duration_s
        } else {
            0.0
        };
        let share = (entered > 0.0 && duration_s > warmup_s).then(|| throughput_veh_h / entered);
        Ok(Self {
            entered_veh_h: entered,
            served_share: share,
            below_demand: share.is_some_and(|s| s < MIN_SERVED_SHARE),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn warnings_are_counted_by_kind_with_the_largest_deceleration() {
        let log = "\
Warning: Vehicle 'a' performs emergency braking on lane 'e_0' with decel=9.50, wished=4.50, severity=1.00, time=3.00.
Warning: Vehicle 'b' performs emergency braking on lane 'e_1' with decel=120.25, wished=4.50, severity=1.00, time=4.00.
Warning: Teleporting vehicle 'c'; waited too long (jam), lane='e_0', time=300.00.
Warning: Vehicle 'c' ends teleporting on edge 'f', time=301.00.
Warning: Vehicle 'd' is inserted in an emergency situation, time=5.00.
Loading done.
";
        let w = count_warnings(log);
        assert_eq!(w.emergency_brakings, 2);
        assert_eq!(w.max_emergency_decel_mps2, Some(120.25));
        assert_eq!((w.teleports, w.emergency_insertions), (1, 1));
        assert_eq!(w.other_warnings, 1);
        let agg = "Warning: Vehicle 'a' performs emergency braking on lane 'e_0' with decel=9.50, wished=4.50, severity=1.00, time=3.00.\n\
                   Warning: 7 total messages of type: Vehicle '%' performs emergency braking on lane '%' with decel=%, wished=%, severity=%, time=%.\n";
        assert_eq!(count_warnings(agg).emergency_brakings, 7);
    }
}
