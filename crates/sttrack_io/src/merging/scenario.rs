//! Merge scenarios (`merge.toml`): road, spacing rule, planning settings, dimensions, the
//! mainline arrival schedule and the ramp vehicle.

use super::envelopes::{EnvelopeEntry, resolve_entry};
use super::{Envelopes, MergeFileError, read_text, syntax};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use sttrack::merging::{
    MergeGeometry, MergeRoads, PlannedVehicle, Priority, RampArrival, ScheduledArrival,
    SlotSettings, SpacingRule, VehicleSpec,
};
use sttrack::road::{Alignment, AlignmentError, ElementSpec, ReferencePath};

/// Start pose of an inline alignment.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StartPose {
    /// East, m.
    #[schemars(extend("unit" = "m"))]
    pub x: f64,
    /// North, m.
    #[schemars(extend("unit" = "m"))]
    pub y: f64,
    /// Heading, degrees counter-clockwise from east.
    pub heading_deg: f64,
    /// Station at the start, m.
    #[serde(default)]
    #[schemars(extend("unit" = "m"))]
    pub station: f64,
}

/// An inline alignment: start pose and G1-chained elements.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InlineAlignment {
    /// Start pose.
    pub start: StartPose,
    /// Elements chained G1 from the start pose: `{ kind = "line", length }`, `{ kind = "arc",
    /// length, curvature }`, `{ kind = "clothoid", length, curvature_start, curvature_end }`
    /// (lengths m, curvatures 1/m, positive left).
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct XodrRoads {
    /// The `.xodr` file, relative to the scenario file.
    pub file: PathBuf,
    /// Road ids of the mainline route in travel order (strings or integers: `["2"]` or `[2]`).
    #[serde(deserialize_with = "crate::scenario::ids::de_ids")]
    #[schemars(with = "crate::scenario::ids::IdsSchema")]
    pub mainline_route: Vec<String>,
    /// Lane id on the first mainline road whose centre line the mainline vehicles follow.
    pub mainline_lane: i32,
    /// Road ids of the ramp route (on-ramp, junction, mainline road) in travel order.
    #[serde(deserialize_with = "crate::scenario::ids::de_ids")]
    #[schemars(with = "crate::scenario::ids::IdsSchema")]
    pub ramp_route: Vec<String>,
    /// Lane id on the first ramp road.
    pub ramp_lane: i32,
}

/// The merge road of a scenario: the mainline lane's centre line and the ramp lane's centre
/// line, either inline (`mainline` and `ramp`) or from an OpenDRIVE file (`xodr`). Both are
/// extended by straight lines of `extend_m` at each end (before the start, after the end,
/// stations kept) so that plans can begin before and end after the mapped road.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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
    /// Straight extension of both lanes at each end, m (stations kept): lets plans begin
    /// before and end after the mapped road; 0 (the default) keeps the road as mapped.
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
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Dimensions {
    /// Length, m.
    pub length_m: f64,
    /// Width, m.
    pub width_m: f64,
}

/// A mainline vehicle of a scenario: when and how fast its front passes the reference station.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ScenarioPlanning {
    /// Who yields: `mainline` (the ramp vehicle takes the earliest safe gap) or `ramp` (the
    /// conflicting mainline vehicles get later plans).
    #[schemars(with = "super::reference::PrioritySchema")]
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

impl ScenarioPlanning {
    /// The slot planner's settings of this planning section, with the scenario's spacing rule
    /// and the ramp lane's lateral offset from the mainline lane at the taper start, m.
    pub fn slot_settings(&self, spacing: SpacingRule, ramp_offset_m: f64) -> SlotSettings {
        SlotSettings {
            priority: self.priority,
            spacing,
            merge_speed_mps: self.merge_speed_mps,
            accel_max_mps2: self.accel_max_mps2,
            jerk_max_mps3: self.jerk_max_mps3,
            speed_min_mps: self.speed_min_mps,
            speed_max_mps: self.speed_max_mps,
            horizon_s: self.horizon_s,
            search_step_s: self.search_step_s,
            dt_s: self.dt_s,
            ramp_offset_m,
            taper_length_m: self.taper_length_m,
            after_merge_s: self.after_merge_s,
        }
    }
}

/// A merge scenario (`merge.toml`): road, spacing rule, planning settings, dimensions,
/// mainline arrival schedule and the ramp vehicle. Envelopes for planning are an envelope-file
/// section (`[envelopes.default]`, `[envelopes.vehicles.<id>]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MergeScenario {
    /// Name.
    pub name: String,
    /// The road.
    pub road: ScenarioRoad,
    /// The spacing rule: the gap a follower needs behind its leader beyond the tracking
    /// errors, `rule = "time_gap"` or `rule = "rss"` with that rule's keys.
    #[schemars(with = "super::reference::SpacingSchema")]
    pub spacing: SpacingRule,
    /// Planning settings.
    pub planning: ScenarioPlanning,
    /// Dimensions of every vehicle.
    pub vehicle: Dimensions,
    /// Mainline station at which the `[[mainline]]` times `t_s` apply, m (usually the merge
    /// station).
    pub reference_station_m: f64,
    /// The mainline schedule: any number of `[[mainline]]` vehicles, each at constant speed.
    pub mainline: Vec<ScenarioMainline>,
    /// The one ramp vehicle: a single `[ramp]` table (the slot planner plans one ramp vehicle
    /// against the mainline schedule).
    #[schemars(extend(
        "single" = "one ramp vehicle per scenario: the slot planner plans a single ramp vehicle against the mainline schedule; write one scenario per ramp vehicle"
    ))]
    pub ramp: ScenarioRamp,
    /// Envelopes for planning.
    pub envelopes: EnvelopeEntries,
    /// Start and end time of the mainline vehicles' plans, s (`[0.0, 35.0]`): their tracks
    /// cover this window, which should contain the ramp vehicle's plan.
    pub plan_span_s: [f64; 2],
    /// Limits every plan must keep on the road (optional, see [`ScenarioLimits`](super::limits::ScenarioLimits)).
    #[serde(default)]
    pub limits: super::ScenarioLimits,
}

/// Envelope entries inside a scenario.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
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
    /// The scenario file (for messages).
    pub path: PathBuf,
    /// The scenario as written.
    pub scenario: MergeScenario,
    /// The mainline lane.
    pub mainline: Alignment,
    /// The ramp lane.
    pub ramp: Alignment,
    /// Envelopes.
    pub envelopes: Envelopes,
    /// What reading an OpenDRIVE `[road] xodr` noticed (each route taken with its lengths,
    /// joints above 1 mm / 0.1°), each line prefixed `mainline:` or `ramp:`; empty for
    /// inline alignments.
    pub notes: Vec<String>,
}

/// The mainline and ramp alignments of `road` (inline or from OpenDRIVE), not yet extended,
/// and the notes of reading them.
fn build_roads(
    path: &Path,
    road: &ScenarioRoad,
) -> Result<(Alignment, Alignment, Vec<String>), MergeFileError> {
    match (&road.mainline, &road.ramp, &road.xodr) {
        (Some(m), Some(r), None) => Ok((
            m.build(path, "mainline")?,
            r.build(path, "ramp")?,
            Vec::new(),
        )),
        (None, None, Some(x)) => {
            let file = path.parent().unwrap_or(Path::new(".")).join(&x.file);
            let load = |route: &[String], lane: i32| {
                crate::road::load_road_with(
                    &file,
                    &crate::road::RoadOptions {
                        format: Some(crate::road::RoadFormat::Xodr),
                        road: route.first().cloned(),
                        lane: Some(lane),
                        route: Some(route.to_vec()),
                        from_station: None,
                        to_station: None,
                    },
                    &crate::road::CsvPathOptions::default(),
                )
                .map_err(|e| syntax(path, e))
            };
            let main = load(&x.mainline_route, x.mainline_lane)?;
            let ramp = load(&x.ramp_route, x.ramp_lane)?;
            let notes = (main.notes.iter().map(|n| format!("mainline: {n}")))
                .chain(ramp.notes.iter().map(|n| format!("ramp: {n}")))
                .collect();
            Ok((main.alignment, ramp.alignment, notes))
        }
        _ => Err(syntax(
            path,
            "[road] needs either both `mainline` and `ramp` alignments or `xodr`",
        )),
    }
}

/// The station on the (extended) ramp abreast of the merge station: as given, else the
/// projection of the mainline's merge point; both merge points checked to lie on their roads.
fn resolve_ramp_merge(
    path: &Path,
    road: &ScenarioRoad,
    mainline: &Alignment,
    ramp: &Alignment,
) -> Result<f64, MergeFileError> {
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
    Ok(ramp_merge)
}

/// The scenario's `[envelopes]` section resolved (summary and sweep references read).
fn resolve_envelopes(path: &Path, e: &EnvelopeEntries) -> Result<Envelopes, MergeFileError> {
    let default = match &e.default {
        Some(d) => Some(resolve_entry(path, "default", d)?),
        None => None,
    };
    let mut vehicles = BTreeMap::new();
    for (id, v) in &e.vehicles {
        vehicles.insert(id.clone(), resolve_entry(path, id, v)?);
    }
    Ok(Envelopes {
        path: path.into(),
        default,
        vehicles,
    })
}

/// Reads a merge scenario and builds its roads; the merge station must lie on the mainline and
/// the ramp merge station on the ramp alignment.
pub fn read_scenario(path: &Path) -> Result<LoadedScenario, MergeFileError> {
    let text = read_text(path)?;
    // every missing or unknown key at once (serde stops at the first), then serde's own
    // reading of the text, whose messages carry line and column
    let table: toml::Table = toml::from_str(&text).map_err(|e| syntax(path, e))?;
    super::reference::check_scenario_table(&table).map_err(|m| syntax(path, m))?;
    let mut scenario: MergeScenario = toml::from_str(&text).map_err(|e| syntax(path, e))?;
    let road = &scenario.road;
    let road_err = |which| {
        move |source| MergeFileError::Road {
            path: path.into(),
            which,
            source,
        }
    };
    let (mainline, ramp, notes) = build_roads(path, road)?;
    if !(road.extend_m.is_finite() && road.extend_m >= 0.0) {
        return Err(syntax(
            path,
            format!("road.extend_m = {} must be ≥ 0", road.extend_m),
        ));
    }
    let mainline = extend(mainline, road.extend_m).map_err(road_err("mainline"))?;
    let ramp = extend(ramp, road.extend_m).map_err(road_err("ramp"))?;
    let ramp_merge = resolve_ramp_merge(path, road, &mainline, &ramp)?;
    scenario.road.ramp_merge_station_m = Some(ramp_merge);
    let envelopes = resolve_envelopes(path, &scenario.envelopes)?;
    Ok(LoadedScenario {
        path: path.into(),
        scenario,
        mainline,
        ramp,
        envelopes,
        notes,
    })
}

/// Station on the ramp alignment abreast of the merge station, m (resolved by [`read_scenario`]).
pub fn ramp_merge_station(l: &LoadedScenario) -> f64 {
    l.scenario
        .road
        .ramp_merge_station_m
        .unwrap_or(l.scenario.road.merge_station_m)
}

/// What [`plan_merge`](sttrack::merging::plan_merge) needs, taken from a scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct MergeInputs {
    /// The merge station on the mainline and the mainline lane's station range.
    pub geometry: MergeGeometry,
    /// Planning settings; the ramp offset is measured on the road
    /// ([`MergeRoads::ramp_offset_m`]) where the taper starts.
    pub settings: SlotSettings,
    /// The ramp vehicle's arrival.
    pub arrival: RampArrival,
    /// The mainline vehicles' constant-speed plans over the scenario's `plan_span_s`.
    pub mainline: Vec<PlannedVehicle>,
}

impl LoadedScenario {
    /// The two lanes and their merge stations.
    pub fn roads(&self) -> MergeRoads<'_> {
        MergeRoads {
            mainline: &self.mainline,
            ramp: &self.ramp,
            merge_station_m: self.scenario.road.merge_station_m,
            ramp_merge_station_m: ramp_merge_station(self),
        }
    }

    /// Dimensions and envelope of vehicle `id`.
    fn spec(&self, id: &str) -> Result<VehicleSpec, MergeFileError> {
        Ok(VehicleSpec {
            length_m: self.scenario.vehicle.length_m,
            width_m: self.scenario.vehicle.width_m,
            envelope: self.envelopes.get(id)?,
        })
    }

    /// The planner's inputs under `priority`: geometry, settings, the ramp arrival and the
    /// mainline plans. Errors name the scenario file: a mainline vehicle whose plan is invalid,
    /// a ramp vehicle that does not start before the ramp merge station, a missing envelope.
    pub fn merge_inputs(&self, priority: Priority) -> Result<MergeInputs, MergeFileError> {
        let sc = &self.scenario;
        let p = &sc.planning;
        let [span0, span1] = sc.plan_span_s;
        let mainline = sc
            .mainline
            .iter()
            .map(|m| {
                ScheduledArrival {
                    id: m.id.clone(),
                    spec: self.spec(&m.id)?,
                    t_s: m.t_s,
                    v_mps: m.speed_mps,
                }
                .to_planned(sc.reference_station_m, span0, span1, p.dt_s)
                .map_err(|source| MergeFileError::Merge {
                    path: self.path.clone(),
                    source,
                })
            })
            .collect::<Result<_, _>>()?;
        let geometry = MergeGeometry {
            merge_station_m: sc.road.merge_station_m,
            road_start_m: self.mainline.start_station(),
            road_end_m: self.mainline.end_station(),
        };
        let ramp_merge = ramp_merge_station(self);
        let to_go = ramp_merge - sc.ramp.station_m;
        if to_go.is_nan() || to_go <= 0.0 {
            return Err(syntax(
                &self.path,
                format!(
                    "ramp.station_m {} m is not before ramp_merge_station_m {} m",
                    sc.ramp.station_m, ramp_merge
                ),
            ));
        }
        let settings = SlotSettings {
            priority,
            ..p.slot_settings(sc.spacing, self.roads().ramp_offset_m(p.taper_length_m))
        };
        let arrival = RampArrival {
            id: sc.ramp.id.clone(),
            spec: self.spec(&sc.ramp.id)?,
            t_s: sc.ramp.t_s,
            distance_to_merge_m: to_go,
            v_mps: sc.ramp.speed_mps,
        };
        Ok(MergeInputs {
            geometry,
            settings,
            arrival,
            mainline,
        })
    }
}
