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

/// Minimum TTC and PET and maximum DRAC of an SSM file (`--device.ssm.file`).
pub fn read_ssm(path: &Path) -> Result<SsmExtremes, OutputFileError> {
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
