//! Plan directories: `merge.json` and one merge-frame track (`<id>.track.csv`) per vehicle.

use super::{Envelopes, MergeFileError, PLAN_FORMAT, SUMMARY_FORMAT, read_text, syntax};
use crate::road::{CsvPathOptions, fit_path};
use crate::trajectory_csv::{CsvOptions, push_f64, read_trajectory};
use serde::{Deserialize, Serialize};
use std::path::Path;
use sttrack::merging::{
    LaneTrack, MergeError, MergeGeometry, PlannedVehicle, SpacingRule, TrackSample, VehicleSpec,
};
use sttrack::road::Alignment;
use sttrack::trajectory::Trajectory;

/// A vehicle's role at the merge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// On the mainline lane.
    Mainline,
    /// Coming from the on-ramp.
    Ramp,
}

/// One vehicle of `merge.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanVehicle {
    /// Unique id.
    pub id: String,
    /// Role.
    pub role: Role,
    /// Length, m.
    pub length_m: f64,
    /// Width, m.
    pub width_m: f64,
    /// Merge-frame track file, relative to the plan directory.
    pub track: String,
    /// ENU target trajectory file, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectory: Option<String>,
}

/// The content of `merge.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanManifest {
    /// Always [`PLAN_FORMAT`].
    pub format: String,
    /// Merge station and road range.
    pub geometry: MergeGeometry,
    /// The vehicles (mainline and the one ramp vehicle).
    pub vehicles: Vec<PlanVehicle>,
}

/// A read plan directory.
#[derive(Debug, Clone)]
pub struct PlanSet {
    /// The manifest.
    pub manifest: PlanManifest,
    /// Tracks in manifest order.
    pub tracks: Vec<LaneTrack>,
}

impl PlanSet {
    /// The ramp vehicle and the mainline vehicles with the given envelopes.
    pub fn vehicles(
        &self,
        envelopes: &Envelopes,
    ) -> Result<(PlannedVehicle, Vec<PlannedVehicle>), MergeFileError> {
        let mut ramp = None;
        let mut main = Vec::new();
        for (v, track) in self.manifest.vehicles.iter().zip(&self.tracks) {
            let pv = PlannedVehicle {
                id: v.id.clone(),
                spec: VehicleSpec {
                    length_m: v.length_m,
                    width_m: v.width_m,
                    envelope: envelopes.get(&v.id)?,
                },
                track: track.clone(),
            };
            match v.role {
                Role::Ramp => ramp = Some(pv),
                Role::Mainline => main.push(pv),
            }
        }
        let ramp =
            ramp.ok_or_else(|| syntax(Path::new("merge.json"), "no vehicle has role `ramp`"))?;
        Ok((ramp, main))
    }
}

/// Header of `<id>.track.csv`.
pub const TRACK_HEADER: &str = "t,s,n,v";

/// Renders a merge-frame track as CSV (`t,s,n,v`).
pub fn track_to_csv(track: &LaneTrack) -> String {
    let mut out = String::from(TRACK_HEADER);
    out.push('\n');
    for p in track.samples() {
        for (i, v) in [p.t, p.s, p.n, p.v].into_iter().enumerate() {
            if i > 0 {
                out.push(',');
            }
            push_f64(&mut out, v);
        }
        out.push('\n');
    }
    out
}

/// Parses a track CSV; `path` and `vehicle` name it in messages.
pub fn parse_track_csv(
    text: &str,
    path: &Path,
    vehicle: &str,
) -> Result<LaneTrack, MergeFileError> {
    let line_err = |line: u64, message: String| MergeFileError::Line {
        path: path.into(),
        line,
        message,
    };
    let mut lines = text.lines();
    let header = lines.next().unwrap_or("").trim();
    if header != TRACK_HEADER {
        return Err(line_err(
            1,
            format!("header is `{header}`, expected `{TRACK_HEADER}`"),
        ));
    }
    let mut samples = Vec::new();
    for (i, l) in lines.enumerate() {
        let line = i as u64 + 2;
        if l.trim().is_empty() {
            continue;
        }
        let mut vals = [0.0; 4];
        let mut cells = l.split(',');
        for (k, name) in ["t", "s", "n", "v"].iter().enumerate() {
            let cell = cells.next().unwrap_or("").trim();
            let v: f64 = cell.parse().map_err(|_| {
                line_err(line, format!("column `{name}`: `{cell}` is not a number"))
            })?;
            if !v.is_finite() {
                return Err(line_err(
                    line,
                    format!("column `{name}`: `{cell}` is not finite"),
                ));
            }
            if let Some(x) = vals.get_mut(k) {
                *x = v;
            }
        }
        if cells.next().is_some() {
            return Err(line_err(line, "more than 4 cells".into()));
        }
        let [t, s, n, v] = vals;
        samples.push(TrackSample { t, s, n, v });
    }
    LaneTrack::new(vehicle, samples).map_err(|source| match source {
        MergeError::InvalidTrack { index, reason, .. } => {
            line_err(index as u64 + 2, reason.to_string())
        }
        source => MergeFileError::Merge {
            path: path.into(),
            source,
        },
    })
}

/// Reads a plan directory (`merge.json` and the track files it names).
pub fn read_plans(dir: &Path) -> Result<PlanSet, MergeFileError> {
    let mpath = dir.join("merge.json");
    let manifest: PlanManifest =
        serde_json::from_str(&read_text(&mpath)?).map_err(|e| syntax(&mpath, e))?;
    if manifest.format != PLAN_FORMAT {
        return Err(syntax(
            &mpath,
            format!("format is `{}`, expected `{PLAN_FORMAT}`", manifest.format),
        ));
    }
    let ramps = manifest
        .vehicles
        .iter()
        .filter(|v| v.role == Role::Ramp)
        .count();
    if ramps != 1 {
        return Err(syntax(
            &mpath,
            format!("expected exactly one vehicle with role `ramp`, found {ramps}"),
        ));
    }
    let mut tracks = Vec::new();
    for v in &manifest.vehicles {
        let p = dir.join(&v.track);
        tracks.push(parse_track_csv(&read_text(&p)?, &p, &v.id)?);
    }
    Ok(PlanSet { manifest, tracks })
}

/// The part of a plan directory's `summary.json` (format [`SUMMARY_FORMAT`]) that says how the
/// plan was judged.
#[derive(Deserialize)]
struct RecordedRule {
    format: String,
    spacing: SpacingRule,
}

/// The spacing rule a plan directory was planned and checked with: the `spacing` of its
/// `summary.json` (written by `sttrack merge plan`, format [`SUMMARY_FORMAT`]); `None` when
/// the directory has no `summary.json` (a plan made by hand). A `summary.json` of another
/// format or without a valid `spacing` is an error naming the file.
pub fn read_plan_spacing(dir: &Path) -> Result<Option<SpacingRule>, MergeFileError> {
    let path = dir.join("summary.json");
    if !path.exists() {
        return Ok(None);
    }
    let r: RecordedRule = serde_json::from_str(&read_text(&path)?).map_err(|e| syntax(&path, e))?;
    if r.format != SUMMARY_FORMAT {
        return Err(syntax(
            &path,
            format!("format is `{}`, expected `{SUMMARY_FORMAT}`", r.format),
        ));
    }
    r.spacing
        .validate()
        .map_err(|source| MergeFileError::Merge {
            path: path.clone(),
            source,
        })?;
    Ok(Some(r.spacing))
}

/// Renders `merge.json`.
pub fn manifest_to_json(m: &PlanManifest) -> String {
    let mut s =
        serde_json::to_string_pretty(m).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
    s.push('\n');
    s
}

/// A vehicle's ENU target trajectory from a plan directory and the reference path its
/// controller follows.
#[derive(Debug, Clone)]
pub struct PlanTarget {
    /// The target trajectory (`<id>.csv`).
    pub trajectory: Trajectory,
    /// A path fitted through the trajectory's positions ([`fit_path`] through points at least
    /// 0.5 m apart).
    pub path: Alignment,
}

/// Minimum spacing of the points a target path is fitted through, m.
const PATH_POINT_SPACING_M: f64 = 0.5;

/// A reference path fitted through the positions of `traj` (points closer than
/// [`PATH_POINT_SPACING_M`] to the previous kept one are skipped).
fn fit_own_path(id: &str, traj: &Trajectory, file: &Path) -> Result<Alignment, MergeFileError> {
    use std::fmt::Write as _;
    let mut text = String::from("x,y\n");
    let mut last: Option<(f64, f64)> = None;
    for p in traj.samples() {
        if last.is_none_or(|q| (q.0 - p.x).hypot(q.1 - p.y) > PATH_POINT_SPACING_M) {
            let _ = writeln!(text, "{},{}", p.x, p.y);
            last = Some((p.x, p.y));
        }
    }
    fit_path(
        &text,
        &format!("{id} target path"),
        &CsvPathOptions::default(),
    )
    .map_err(|source| MergeFileError::TargetPath {
        path: file.into(),
        vehicle: id.into(),
        source,
    })
}

/// Reads the target trajectory of every vehicle of `plans` (read from `dir`), in manifest
/// order, and fits its reference path. A vehicle without a trajectory file is an error naming
/// `merge.json`.
pub fn read_plan_targets(dir: &Path, plans: &PlanSet) -> Result<Vec<PlanTarget>, MergeFileError> {
    plans
        .manifest
        .vehicles
        .iter()
        .map(|v| {
            let file = v.trajectory.as_ref().ok_or_else(|| {
                syntax(
                    &dir.join("merge.json"),
                    format!("vehicle `{}` has no trajectory file", v.id),
                )
            })?;
            let file = dir.join(file);
            let (trajectory, _) = read_trajectory(&file, &CsvOptions::default())?;
            let path = fit_own_path(&v.id, &trajectory, &file)?;
            Ok(PlanTarget { trajectory, path })
        })
        .collect()
}
