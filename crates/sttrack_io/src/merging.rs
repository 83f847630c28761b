//! Files of the merge commands: envelope files, merge scenarios, plan directories, `pairs.csv`
//! and the merge `summary.json`.
//!
//! A **plan directory** holds `merge.json` (format `sttrack-merge-plan/1`: the merge geometry,
//! the ramp vehicle's id and every vehicle's role, dimensions and files), one merge-frame track
//! per vehicle (`<id>.track.csv`, columns `t,s,n,v`: time s, station of the front along the
//! merge lane m, lateral offset m, speed m/s) and, when written by `sttrack merge plan`, the
//! ENU target trajectory (`<id>.csv`, the trajectory CSV format).
//!
//! An **envelope file** (TOML) gives each vehicle's tracking-error envelope, by hand or from a
//! judged run's `summary.json` (paths relative to the envelope file):
//!
//! ```toml
//! [default]
//! max_lead_m = 0.6
//! max_lag_m = 1.2
//! max_lateral_m = 0.15
//!
//! [vehicles.r]
//! summary = "runs/ramp/summary.json"
//!
//! [vehicles.m1]            # p99.9 over the seeds of a sweep, `paper` cases only
//! sweep = "sweeps/highway"
//! quantile = 0.999
//! where = { controller = "paper" }
//! ```

use crate::evaluation::read_summary_json;
use crate::trajectory_csv::{push_f64, push_opt};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use sttrack::merging::{
    Envelope, JerkProfile, LaneTrack, MergeAnalysis, MergeError, MergeGeometry, PairSide,
    PlannedVehicle, Priority, SpacingRule, TrackSample, VehicleSpec,
};
use sttrack::road::{Alignment, AlignmentError, ElementSpec};
use thiserror::Error;

/// Format marker of `merge.json`.
pub const PLAN_FORMAT: &str = "sttrack-merge-plan/1";
/// Format marker of the merge `summary.json`.
pub const SUMMARY_FORMAT: &str = "sttrack-merge-summary/1";

/// Why a merge file could not be read or used. Every variant names the file.
#[derive(Debug, Error)]
pub enum MergeFileError {
    /// I/O failure.
    #[error("{path}: {source}")]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        #[source]
        source: std::io::Error,
    },
    /// Bad TOML or JSON, or a value of the wrong type.
    #[error("{path}: {message}")]
    Syntax {
        /// File.
        path: PathBuf,
        /// The parser's message (with line and column).
        message: String,
    },
    /// A CSV line is wrong.
    #[error("{path}: line {line}: {message}")]
    Line {
        /// File.
        path: PathBuf,
        /// Line (1 = header).
        line: u64,
        /// What is wrong.
        message: String,
    },
    /// A value is semantically wrong (for example a negative envelope).
    #[error("{path}: {source}")]
    Merge {
        /// File.
        path: PathBuf,
        /// Cause.
        #[source]
        source: MergeError,
    },
    /// A road alignment of a scenario is invalid.
    #[error("{path}: road `{which}`: {source}")]
    Road {
        /// File.
        path: PathBuf,
        /// `mainline` or `ramp`.
        which: &'static str,
        /// Cause.
        #[source]
        source: AlignmentError,
    },
    /// A referenced `summary.json` could not be read.
    #[error("{path}: vehicle `{vehicle}`: {source}")]
    Summary {
        /// Envelope file.
        path: PathBuf,
        /// Vehicle id.
        vehicle: String,
        /// Cause.
        #[source]
        source: crate::evaluation::EvaluationFileError,
    },
}

fn read_text(path: &Path) -> Result<String, MergeFileError> {
    std::fs::read_to_string(path).map_err(|source| MergeFileError::Io {
        path: path.into(),
        source,
    })
}

fn syntax(path: &Path, message: impl std::fmt::Display) -> MergeFileError {
    MergeFileError::Syntax {
        path: path.into(),
        message: message.to_string().trim_end().replace('\n', " "),
    }
}

// ---------------------------------------------------------------- envelopes

/// One envelope-file entry: the three values, or a `summary.json` to take them from.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvelopeEntry {
    /// Largest lead, m.
    pub max_lead_m: Option<f64>,
    /// Largest lag, m.
    pub max_lag_m: Option<f64>,
    /// Largest absolute lateral deviation, m.
    pub max_lateral_m: Option<f64>,
    /// A judged run's `summary.json` (relative to the envelope file).
    pub summary: Option<PathBuf>,
    /// A sweep directory (`sttrack sweep --out DIR`, relative to the envelope file): the
    /// envelope is the [`EnvelopeEntry::quantile`] over its successful cases of each case's
    /// largest lead, largest lag and largest |lateral|.
    pub sweep: Option<PathBuf>,
    /// Quantile over the sweep's cases, 0..1 (default 0.999, i.e. p99.9 over seeds).
    pub quantile: Option<f64>,
    /// Only the sweep cases whose parameters have these values (for example
    /// `where = { controller = "paper" }`), compared as the grid writes them.
    #[serde(rename = "where", default)]
    pub filter: BTreeMap<String, toml::Value>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct EnvelopeFileToml {
    default: Option<EnvelopeEntry>,
    #[serde(default)]
    vehicles: BTreeMap<String, EnvelopeEntry>,
}

/// Resolved envelopes: a default and per-vehicle values.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelopes {
    /// The file they came from (for messages).
    pub path: PathBuf,
    /// For vehicles without their own entry.
    pub default: Option<Envelope>,
    /// Per vehicle id.
    pub vehicles: BTreeMap<String, Envelope>,
}

impl Envelopes {
    /// The envelope of vehicle `id`: its own entry, else the default, else an error.
    pub fn get(&self, id: &str) -> Result<Envelope, MergeFileError> {
        self.vehicles
            .get(id)
            .copied()
            .or(self.default)
            .ok_or_else(|| MergeFileError::Merge {
                path: self.path.clone(),
                source: MergeError::MissingEnvelope {
                    vehicle: id.into(),
                    reason: "no [vehicles.<id>] entry and no [default]".into(),
                },
            })
    }
}

fn resolve_entry(
    path: &Path,
    vehicle: &str,
    e: &EnvelopeEntry,
) -> Result<Envelope, MergeFileError> {
    let merge = |source| MergeFileError::Merge {
        path: path.into(),
        source,
    };
    if let Some(dir) = &e.sweep {
        if e.summary.is_some()
            || e.max_lead_m.is_some()
            || e.max_lag_m.is_some()
            || e.max_lateral_m.is_some()
        {
            return Err(syntax(
                path,
                format!(
                    "vehicle `{vehicle}`: give `sweep` alone, without `summary` or max_* values"
                ),
            ));
        }
        let dir = path.parent().unwrap_or(Path::new(".")).join(dir);
        let env =
            envelope_from_sweep(&dir, e.quantile.unwrap_or(0.999), &e.filter).map_err(|m| {
                syntax(
                    path,
                    format!("vehicle `{vehicle}`: sweep {}: {m}", dir.display()),
                )
            })?;
        env.validate(vehicle).map_err(merge)?;
        return Ok(env);
    }
    if let Some(summary) = &e.summary {
        if e.max_lead_m.is_some() || e.max_lag_m.is_some() || e.max_lateral_m.is_some() {
            return Err(syntax(
                path,
                format!(
                    "vehicle `{vehicle}`: give either `summary` or the three max_* values, not both"
                ),
            ));
        }
        let file = path.parent().unwrap_or(Path::new(".")).join(summary);
        let report = read_summary_json(&file).map_err(|source| MergeFileError::Summary {
            path: path.into(),
            vehicle: vehicle.into(),
            source,
        })?;
        return Envelope::from_summary(&report.summary, vehicle).map_err(merge);
    }
    let need = |field: &'static str, v: Option<f64>| {
        v.ok_or_else(|| {
            merge(MergeError::MissingEnvelope {
                vehicle: vehicle.into(),
                reason: format!("`{field}` is missing"),
            })
        })
    };
    let env = Envelope {
        max_lead_m: need("max_lead_m", e.max_lead_m)?,
        max_lag_m: need("max_lag_m", e.max_lag_m)?,
        max_lateral_m: need("max_lateral_m", e.max_lateral_m)?,
    };
    env.validate(vehicle).map_err(merge)?;
    Ok(env)
}

/// The `q`-quantile over a sweep's successful cases (optionally only those whose parameters
/// match `filter`) of each case's largest lead (`lead_lag_max`, floored at 0), largest lag
/// (`−lead_lag_min`, floored at 0) and largest |lateral| (`lateral_max_abs`).
pub fn envelope_from_sweep(
    dir: &Path,
    q: f64,
    filter: &BTreeMap<String, toml::Value>,
) -> Result<Envelope, String> {
    if !(0.0..=1.0).contains(&q) {
        return Err(format!("quantile {q} is not within 0..1"));
    }
    let (manifest, _, rows) = crate::results::read_dir(dir).map_err(|e| e.to_string())?;
    let col = |name: &str| {
        manifest
            .metrics
            .iter()
            .position(|m| m == name)
            .ok_or_else(|| format!("no `{name}` column"))
    };
    let (lmax, lmin, lat) = (
        col("lead_lag_max")?,
        col("lead_lag_min")?,
        col("lateral_max_abs")?,
    );
    let want = |v: &toml::Value| match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    };
    let (mut lead, mut lag, mut lateral) = (Vec::new(), Vec::new(), Vec::new());
    for row in &rows {
        let keep = filter.iter().all(|(k, v)| {
            row.case
                .get(k)
                .is_some_and(|have| have.canonical() == want(v))
        });
        let Ok(m) = &row.result else { continue };
        if !keep {
            continue;
        }
        let get = |i: usize| m.get(i).copied().filter(|x| x.is_finite());
        if let (Some(a), Some(b), Some(c)) = (get(lmax), get(lmin), get(lat)) {
            lead.push(a.max(0.0));
            lag.push((-b).max(0.0));
            lateral.push(c);
        }
    }
    if lead.is_empty() {
        return Err("no successful case matches".into());
    }
    use sttrack::metrics::quantile;
    Ok(Envelope {
        max_lead_m: quantile(&mut lead, q),
        max_lag_m: quantile(&mut lag, q),
        max_lateral_m: quantile(&mut lateral, q),
    })
}

/// Parses envelope-file text; `path` names it and anchors relative `summary` paths.
pub fn parse_envelopes(text: &str, path: &Path) -> Result<Envelopes, MergeFileError> {
    let raw: EnvelopeFileToml = toml::from_str(text).map_err(|e| syntax(path, e))?;
    let default = raw
        .default
        .as_ref()
        .map(|e| resolve_entry(path, "default", e))
        .transpose()?;
    let mut vehicles = BTreeMap::new();
    for (id, e) in &raw.vehicles {
        vehicles.insert(id.clone(), resolve_entry(path, id, e)?);
    }
    Ok(Envelopes {
        path: path.into(),
        default,
        vehicles,
    })
}

/// Reads an envelope file.
pub fn read_envelopes(path: &Path) -> Result<Envelopes, MergeFileError> {
    parse_envelopes(&read_text(path)?, path)
}

// ---------------------------------------------------------------- plan directories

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

/// Renders `merge.json`.
pub fn manifest_to_json(m: &PlanManifest) -> String {
    let mut s =
        serde_json::to_string_pretty(m).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
    s.push('\n');
    s
}

// ---------------------------------------------------------------- outputs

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
    /// Always [`SUMMARY_FORMAT`].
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

// ---------------------------------------------------------------- scenarios

/// Start pose of an inline alignment.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartPose {
    /// East, m.
    pub x: f64,
    /// North, m.
    pub y: f64,
    /// Heading, degrees counter-clockwise from east.
    pub heading_deg: f64,
    /// Station at the start, m.
    #[serde(default)]
    pub station: f64,
}

/// An inline alignment: start pose and G1-chained elements.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InlineAlignment {
    /// Start pose.
    pub start: StartPose,
    /// Elements (`{ kind = "line", length = 300.0 }`, `arc`, `clothoid`).
    pub elements: Vec<ElementSpec>,
}

impl InlineAlignment {
    fn build(&self, path: &Path, which: &'static str) -> Result<Alignment, MergeFileError> {
        Alignment::from_elements(
            self.start.x,
            self.start.y,
            self.start.heading_deg.to_radians(),
            self.start.station,
            &self.elements,
        )
        .map_err(|source| MergeFileError::Road {
            path: path.into(),
            which,
            source,
        })
    }
}

/// Mainline lane and ramp route taken from an OpenDRIVE file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct XodrRoads {
    /// The `.xodr` file, relative to the scenario file.
    pub file: PathBuf,
    /// Road ids of the mainline route in travel order.
    pub mainline_route: Vec<String>,
    /// Lane id on the first mainline road whose centre line the mainline vehicles follow.
    pub mainline_lane: i32,
    /// Road ids of the ramp route (on-ramp, junction, mainline road) in travel order.
    pub ramp_route: Vec<String>,
    /// Lane id on the first ramp road.
    pub ramp_lane: i32,
}

/// The merge road of a scenario: the mainline lane's centre line and the ramp lane's centre
/// line, either inline (`mainline` and `ramp`) or from an OpenDRIVE file (`xodr`). Both are
/// extended by straight lines of `extend_m` at each end (before the start, after the end,
/// stations kept) so that plans can begin before and end after the mapped road.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioRoad {
    /// Inline mainline lane centre line.
    #[serde(default)]
    pub mainline: Option<InlineAlignment>,
    /// Inline ramp lane centre line.
    #[serde(default)]
    pub ramp: Option<InlineAlignment>,
    /// Mainline and ramp from OpenDRIVE.
    #[serde(default)]
    pub xodr: Option<XodrRoads>,
    /// Straight extension at both ends, m.
    #[serde(default)]
    pub extend_m: f64,
    /// Merge station on the mainline lane, m: where the ramp vehicle's front enters it.
    pub merge_station_m: f64,
    /// Station on the ramp alignment abreast of the merge station, m (default: the projection
    /// of the mainline merge point onto the ramp alignment).
    #[serde(default)]
    pub ramp_merge_station_m: Option<f64>,
}

fn extend(a: Alignment, by: f64) -> Result<Alignment, AlignmentError> {
    use sttrack::road::ReferencePath;
    if by <= 0.0 {
        return Ok(a);
    }
    let p0 = a.pose_at(a.start_station());
    let p1 = a.pose_at(a.end_station());
    let (c, s) = (p0.heading.cos(), p0.heading.sin());
    let pre = Alignment::from_elements(
        p0.x - by * c,
        p0.y - by * s,
        p0.heading,
        a.start_station() - by,
        &[ElementSpec::Line { length: by }],
    )?;
    let post = Alignment::from_elements(
        p1.x,
        p1.y,
        p1.heading,
        a.end_station(),
        &[ElementSpec::Line { length: by }],
    )?;
    Alignment::concat(&[pre, a, post], p0.s - by)
}

/// Vehicle dimensions of a scenario.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dimensions {
    /// Length, m.
    pub length_m: f64,
    /// Width, m.
    pub width_m: f64,
}

/// A mainline vehicle of a scenario: when and how fast its front passes the reference station.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioMainline {
    /// Id.
    pub id: String,
    /// Time at the reference station, s.
    pub t_s: f64,
    /// Speed, m/s.
    pub speed_mps: f64,
}

/// The ramp vehicle of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioRamp {
    /// Id.
    pub id: String,
    /// Time it comes under the planner's control, s.
    pub t_s: f64,
    /// Its station on the ramp alignment then, m.
    pub station_m: f64,
    /// Its speed then, m/s.
    pub speed_mps: f64,
}

/// Planning settings of a scenario (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioPlanning {
    /// Who yields.
    pub priority: Priority,
    /// Ramp vehicle's speed at the merge point, m/s.
    pub merge_speed_mps: f64,
    /// Acceleration limit, m/s².
    pub accel_max_mps2: f64,
    /// Jerk limit, m/s³.
    pub jerk_max_mps3: f64,
    /// Lowest ramp speed, m/s.
    pub speed_min_mps: f64,
    /// Highest ramp speed, m/s.
    pub speed_max_mps: f64,
    /// Latest merge after the ramp arrival, s.
    pub horizon_s: f64,
    /// Candidate step, s.
    pub search_step_s: f64,
    /// Track sampling step, s.
    pub dt_s: f64,
    /// Length of the ramp lane's taper into the mainline lane, m.
    pub taper_length_m: f64,
    /// Plan length after the merge, s.
    pub after_merge_s: f64,
}

/// A merge scenario (`merge.toml`): road, spacing rule, planning settings, dimensions,
/// mainline arrival schedule and the ramp vehicle. Envelopes for planning are an envelope-file
/// section (`[envelopes.default]`, `[envelopes.vehicles.<id>]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MergeScenario {
    /// Name.
    pub name: String,
    /// The road.
    pub road: ScenarioRoad,
    /// Spacing rule.
    pub spacing: SpacingRule,
    /// Planning settings.
    pub planning: ScenarioPlanning,
    /// Dimensions of every vehicle.
    pub vehicle: Dimensions,
    /// Station (mainline) at which the schedule's times apply, m.
    pub reference_station_m: f64,
    /// Mainline schedule.
    pub mainline: Vec<ScenarioMainline>,
    /// Ramp vehicle.
    pub ramp: ScenarioRamp,
    /// Envelopes for planning.
    pub envelopes: EnvelopeEntries,
    /// Start and end of the mainline plans, s.
    pub plan_span_s: [f64; 2],
}

/// Envelope entries inside a scenario.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvelopeEntries {
    /// Default entry.
    pub default: Option<EnvelopeEntry>,
    /// Per vehicle.
    #[serde(default)]
    pub vehicles: BTreeMap<String, EnvelopeEntry>,
}

/// A read scenario with its roads built.
#[derive(Debug, Clone)]
pub struct LoadedScenario {
    /// The scenario as written.
    pub scenario: MergeScenario,
    /// The mainline lane.
    pub mainline: Alignment,
    /// The ramp lane.
    pub ramp: Alignment,
    /// Envelopes.
    pub envelopes: Envelopes,
}

/// Reads a merge scenario and builds its roads; the merge station must lie on the mainline and
/// the ramp merge station on the ramp alignment.
pub fn read_scenario(path: &Path) -> Result<LoadedScenario, MergeFileError> {
    use sttrack::road::ReferencePath;
    let text = read_text(path)?;
    let mut scenario: MergeScenario = toml::from_str(&text).map_err(|e| syntax(path, e))?;
    let road = &scenario.road;
    let road_err = |which| {
        move |source| MergeFileError::Road {
            path: path.into(),
            which,
            source,
        }
    };
    let (mainline, ramp) = match (&road.mainline, &road.ramp, &road.xodr) {
        (Some(m), Some(r), None) => (m.build(path, "mainline")?, r.build(path, "ramp")?),
        (None, None, Some(x)) => {
            let file = path.parent().unwrap_or(Path::new(".")).join(&x.file);
            let load = |route: &[String], lane: i32| {
                crate::road::load_road(
                    &file,
                    &crate::road::RoadOptions {
                        format: Some(crate::road::RoadFormat::Xodr),
                        road: route.first().cloned(),
                        lane: Some(lane),
                        route: Some(route.to_vec()),
                        from_station: None,
                        to_station: None,
                    },
                )
                .map_err(|e| syntax(path, e))
            };
            (
                load(&x.mainline_route, x.mainline_lane)?,
                load(&x.ramp_route, x.ramp_lane)?,
            )
        }
        _ => {
            return Err(syntax(
                path,
                "[road] needs either both `mainline` and `ramp` alignments or `xodr`",
            ));
        }
    };
    if !(road.extend_m.is_finite() && road.extend_m >= 0.0) {
        return Err(syntax(
            path,
            format!("road.extend_m = {} must be ≥ 0", road.extend_m),
        ));
    }
    let mainline = extend(mainline, road.extend_m).map_err(road_err("mainline"))?;
    let ramp = extend(ramp, road.extend_m).map_err(road_err("ramp"))?;
    let merge = |source| MergeFileError::Merge {
        path: path.into(),
        source,
    };
    MergeGeometry {
        merge_station_m: road.merge_station_m,
        road_start_m: mainline.start_station(),
        road_end_m: mainline.end_station(),
    }
    .validate()
    .map_err(merge)?;
    let ramp_merge = match road.ramp_merge_station_m {
        Some(s) => s,
        None => {
            let p = mainline.pose_at(road.merge_station_m);
            ramp.project(p.x, p.y, None)
                .map(|q| q.pose.s)
                .ok_or_else(|| {
                    syntax(
                        path,
                        "the merge point does not project onto the ramp alignment; give road.ramp_merge_station_m",
                    )
                })?
        }
    };
    MergeGeometry {
        merge_station_m: ramp_merge,
        road_start_m: ramp.start_station(),
        road_end_m: ramp.end_station(),
    }
    .validate()
    .map_err(merge)?;
    scenario.road.ramp_merge_station_m = Some(ramp_merge);
    let mut default = None;
    if let Some(e) = &scenario.envelopes.default {
        default = Some(resolve_entry(path, "default", e)?);
    }
    let mut vehicles = BTreeMap::new();
    for (id, e) in &scenario.envelopes.vehicles {
        vehicles.insert(id.clone(), resolve_entry(path, id, e)?);
    }
    let envelopes = Envelopes {
        path: path.into(),
        default,
        vehicles,
    };
    Ok(LoadedScenario {
        scenario,
        mainline,
        ramp,
        envelopes,
    })
}

/// Station on the ramp alignment abreast of the merge station, m (resolved by [`read_scenario`]).
pub fn ramp_merge_station(l: &LoadedScenario) -> f64 {
    l.scenario
        .road
        .ramp_merge_station_m
        .unwrap_or(l.scenario.road.merge_station_m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn envelope_file_resolves_default_and_vehicles() {
        let e = parse_envelopes(
            "[default]\nmax_lead_m = 0.5\nmax_lag_m = 1.0\nmax_lateral_m = 0.1\n[vehicles.r]\nmax_lead_m = 2.0\nmax_lag_m = 3.0\nmax_lateral_m = 0.2\n",
            Path::new("env.toml"),
        )
        .unwrap();
        assert_eq!(e.get("m1").unwrap().max_lag_m, 1.0);
        assert_eq!(e.get("r").unwrap().max_lag_m, 3.0);
    }

    #[test]
    fn negative_or_missing_envelope_names_file_and_vehicle() {
        let err = parse_envelopes(
            "[vehicles.m2]\nmax_lead_m = -0.5\nmax_lag_m = 1.0\nmax_lateral_m = 0.1\n",
            Path::new("env.toml"),
        )
        .unwrap_err();
        assert_eq!(
            err.to_string(),
            "env.toml: vehicle `m2`: max_lead_m must be a finite non-negative number, got -0.5"
        );
        let err = parse_envelopes("[vehicles.m2]\nmax_lead_m = 0.5\n", Path::new("env.toml"))
            .unwrap_err();
        assert_eq!(
            err.to_string(),
            "env.toml: vehicle `m2`: no tracking-error envelope: `max_lag_m` is missing"
        );
        let e = parse_envelopes("", Path::new("env.toml")).unwrap();
        assert!(e.get("x").unwrap_err().to_string().contains("vehicle `x`"));
    }

    #[test]
    fn pairs_csv_snapshot() {
        use sttrack::merging::{MergeGeometry, PlannedVehicle, VehicleSpec, analyze_merge};
        let spec = VehicleSpec {
            length_m: 5.0,
            width_m: 2.0,
            envelope: Envelope {
                max_lead_m: 1.0,
                max_lag_m: 2.0,
                max_lateral_m: 0.2,
            },
        };
        let v = |id: &str, s0: f64, speed: f64| PlannedVehicle {
            id: id.into(),
            spec,
            track: LaneTrack::constant_speed(id, 0.0, 8.0, 0.5, s0, speed, 0.0).unwrap(),
        };
        let geo = MergeGeometry {
            merge_station_m: 300.0,
            road_start_m: 0.0,
            road_end_m: 1000.0,
        };
        let rule = SpacingRule::TimeGap {
            time_gap_s: 1.0,
            standstill_m: 2.0,
        };
        let a = analyze_merge(
            &v("r", 200.0, 25.0),
            &[v("m1", 260.0, 25.0), v("m2", 100.0, 30.0)],
            &geo,
            &rule,
            0.5,
        )
        .unwrap();
        insta::assert_snapshot!(pairs_to_csv(&a));
    }

    #[test]
    fn track_csv_round_trips_and_bad_cells_name_the_line() {
        let tr = LaneTrack::constant_speed("a", 0.0, 1.0, 0.5, 10.0, 20.0, -0.25).unwrap();
        let text = track_to_csv(&tr);
        assert_eq!(
            text,
            "t,s,n,v\n0,10,-0.25,20\n0.5,20,-0.25,20\n1,30,-0.25,20\n"
        );
        let back = parse_track_csv(&text, Path::new("a.track.csv"), "a").unwrap();
        assert_eq!(back, tr);
        let err = parse_track_csv("t,s,n,v\n0,1,0,1\n1,x,0,1\n", Path::new("a.track.csv"), "a")
            .unwrap_err();
        assert_eq!(
            err.to_string(),
            "a.track.csv: line 3: column `s`: `x` is not a number"
        );
        let err = parse_track_csv("t,s,n,v\n1,1,0,1\n1,2,0,1\n", Path::new("a.track.csv"), "a")
            .unwrap_err();
        assert_eq!(
            err.to_string(),
            "a.track.csv: line 3: time must increase strictly"
        );
    }
}
