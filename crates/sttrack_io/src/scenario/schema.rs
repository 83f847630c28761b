//! The scenario schema: `[road]`, `[profile]`, `[sampling]`, `[target]` and the closed-loop
//! sections, and planning a target from them.

use super::{BUILTIN_ROADS, ScenarioError};
use crate::quantity::*;
use crate::road::{CsvPathOptions, RoadFormat, RoadOptions};
use crate::trajectory_csv::HeadingColumn;
use crate::units::LengthUnit;
use serde::{Deserialize, Deserializer, Serialize};
use std::path::{Path, PathBuf};
use sttrack::planning::vehicle_limits::{self, LimitWarning};
use sttrack::planning::{self, DecelStart, PlanSettings, Sampling, SpeedNoise, SpeedZone};
use sttrack::road::{Alignment, ElementSpec};
use sttrack::trajectory::Trajectory;

/// A scenario: road, speed profile and sampling (plus the closed-loop sections).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name (default: the file stem or built-in name).
    #[serde(default)]
    pub name: Option<String>,
    /// One line describing the scenario (shown by `sttrack scenarios`).
    #[serde(default)]
    pub description: String,
    /// The road (may be left out with a recorded `[target]`: its fitted path is the road).
    #[serde(default)]
    pub road: RoadSection,
    /// The speed profile of the target.
    #[serde(default)]
    pub profile: ProfileSection,
    /// How the target is sampled.
    #[serde(default)]
    pub sampling: SamplingSection,
    /// A recorded drive as the target instead of a planned profile.
    #[serde(default)]
    pub target: Option<TargetSection>,
    /// `[vehicle]`: `preset` (`default`, `bmw320i`, `lincoln-mkz`, `ideal`) and any vehicle
    /// parameter by its field name (`mass_kg = 1600`, `steer_delay_s = 0.15`). Keys are
    /// canonical after loading ([`crate::settings`]); `sttrack settings` lists every key.
    #[serde(default)]
    #[schemars(skip)]
    pub vehicle: Option<toml::Table>,
    /// `[controller]`: `name` (`paper`, `dual-pid`, `speed-pid`, `speed-pid+comp`, `stanley`,
    /// `pure-pursuit`) and settings as nested tables or dotted keys (`compensation.t_omega_s =
    /// 3`, `lqr.r = 10`, `longitudinal.station.kp = 0.3`; short forms such as `comp.t_omega_s`
    /// are accepted).
    #[serde(default)]
    #[schemars(skip)]
    pub controller: Option<toml::Table>,
    /// `[simulation]`: `dt_s`, `seed`, `model`, `localisation.profile` (`off` /
    /// `real-vehicle`), `localisation.latency_s`, `initial.speed_mps`, ... (SI numbers, or
    /// quantities with units for fields with a unit suffix).
    #[serde(default)]
    #[schemars(skip)]
    pub simulation: Option<toml::Table>,
    /// Largest number of points planning may hold, counted separately for the station grid
    /// and the sampled target ([`PlanSettings::max_samples`], default
    /// [`planning::DEFAULT_MAX_SAMPLES`] = 10⁷). A resource limit of the run, not a setting of
    /// the scenario: never read from nor written to a file; the command line's `--max-samples`.
    #[serde(skip, default = "default_max_samples")]
    pub max_samples: u64,
}

/// A planned (or recorded) target with its road and what was found on the way.
#[derive(Debug, Clone)]
pub struct Planned {
    /// The road.
    pub road: Alignment,
    /// The target.
    pub target: Trajectory,
    /// Limits of the requested profile (capped) or of the recorded target beyond the
    /// vehicle's (empty without a vehicle).
    pub warnings: Vec<LimitWarning>,
    /// A recorded CSV target's heading column: the unit taken and why.
    pub target_heading: Option<HeadingColumn>,
}

fn default_max_samples() -> u64 {
    planning::DEFAULT_MAX_SAMPLES
}

/// The ranges of the scenario settings that size an allocation: `(key, least, largest, unit,
/// what)`. Within them, [`Scenario::max_samples`] bounds what their combination holds.
pub const SIZE_RANGES: [(&str, f64, f64, &str, &str); 4] = [
    ("sampling.dt", 1e-4, 3600.0, "s", "a time step"),
    ("sampling.spacing", 1e-3, 1e4, "m", "a spacing"),
    ("profile.grid_step", 1e-3, 100.0, "m", "a grid step"),
    ("profile.laps", 1.0, 1e4, "", "a number of laps"),
];

/// `[target]`: a recorded drive (trajectory CSV, any of the reader's column aliases) used as
/// the target — as it is, or resampled and smoothed onto the road (for a recording, usually
/// `[road] file = ` the same CSV, fitted as a path).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TargetSection {
    /// The recorded trajectory, relative to the scenario file: a trajectory CSV, a ROS 2 MCAP
    /// log (`.mcap`, its first Odometry topic) or a CommonRoad scenario (`.xml`, with
    /// `obstacle`).
    pub recorded: String,
    /// The obstacle id whose trajectory is the target when `recorded` is a CommonRoad
    /// scenario (required there; an error elsewhere).
    #[serde(default)]
    pub obstacle: Option<String>,
    /// Resample onto the road with the `[sampling]` step (default false: use as it is).
    #[serde(default)]
    pub resample: bool,
    /// Moving-average window of the recorded speed along the road when resampling, m
    /// (default 5).
    #[serde(default = "default_smoothing", deserialize_with = "de_length")]
    #[schemars(extend("unit" = "m"))]
    pub smoothing: f64,
    /// A recorded CSV without a time column (a waypoint recording): reconstruct its time from
    /// distance and speed, `dt = 2·ds / (vᵢ + vᵢ₊₁)`, with speeds floored at this value, m/s
    /// (default: none, a CSV without `t` is an error). 0.5 m/s suits drives that stop; a
    /// higher floor shortens stops that the recording's speed column shows as near zero.
    #[serde(default, deserialize_with = "de_opt_speed")]
    #[schemars(extend("unit" = "m/s"))]
    pub time_from_speed: Option<f64>,
    /// Unit of a recorded CSV's heading column, `"rad"` or `"deg"` (default: degrees when
    /// the column's name says so, `…_deg`, `bearing`, `course`, or its values leave ±2π, which
    /// headings in radians never do; radians otherwise). What was taken is printed and written
    /// to `run.json`.
    #[serde(default)]
    #[schemars(with = "Option<String>")]
    pub heading_unit: Option<crate::trajectory_csv::AngleUnit>,
}

fn default_smoothing() -> f64 {
    5.0
}

/// `[road]`: exactly one of `builtin`, `file` or `elements`, optionally cut to a station range.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RoadSection {
    /// Name of an embedded road ([`BUILTIN_ROADS`], e.g. `"m1k"`).
    #[serde(default)]
    pub builtin: Option<String>,
    /// A road file (.JD, .ICD, LandXML, OpenDRIVE, path CSV), relative to the scenario file.
    #[serde(default)]
    pub file: Option<String>,
    /// The file's format when the extension does not tell (`jd`, `icd`, `landxml`, `xodr`, `csv`).
    #[serde(default)]
    #[schemars(with = "Option<String>")]
    pub format: Option<RoadFormat>,
    /// OpenDRIVE road id or LandXML alignment name (a string, or an integer for a numeric
    /// id: `road = 40` is the road `id="40"`).
    #[serde(default, deserialize_with = "super::ids::de_opt_id")]
    #[schemars(with = "Option<super::ids::IdSchema>")]
    pub road: Option<String>,
    /// OpenDRIVE lane id whose centre line to follow (positive left).
    #[serde(default)]
    pub lane: Option<i32>,
    /// OpenDRIVE route: road ids in travel order, a list (`[39, "1190", 40]`) or
    /// comma-separated text (`"39,1190,40"`, as `--set road.route=39,1190,40`).
    #[serde(default, deserialize_with = "super::ids::de_opt_ids")]
    #[schemars(with = "Option<super::ids::IdsSchema>")]
    pub route: Option<Vec<String>>,
    /// Inline elements chained from the start pose (`{ kind = "line", length = 200.0 }`,
    /// `{ kind = "arc", length, curvature }`, `{ kind = "clothoid", length, curvature_start,
    /// curvature_end }`; curvature 1/m, positive left).
    #[serde(default)]
    #[schemars(with = "Option<Vec<serde_json::Map<String, serde_json::Value>>>")]
    pub elements: Option<Vec<ElementSpec>>,
    /// Inline road: start east, m.
    #[serde(default)]
    pub start_x: f64,
    /// Inline road: start north, m.
    #[serde(default)]
    pub start_y: f64,
    /// Inline road: start heading, degrees counter-clockwise from east.
    #[serde(default)]
    pub start_heading_deg: f64,
    /// Inline road: station of the start, m.
    #[serde(default)]
    pub start_station: f64,
    /// Keep only the stretch from this absolute station, m.
    #[serde(default, deserialize_with = "de_opt_length")]
    #[schemars(extend("unit" = "m"))]
    pub from_station: Option<f64>,
    /// Keep only the stretch up to this absolute station, m.
    #[serde(default, deserialize_with = "de_opt_length")]
    #[schemars(extend("unit" = "m"))]
    pub to_station: Option<f64>,
    /// Path CSV: unit of the x/y columns, `m` (default), `ft` (0.3048 m) or `us-ft`
    /// (1200/3937 m, US state-plane coordinates; NGSIM files take `ft`, as NGSIM.jl does).
    #[serde(default)]
    #[schemars(with = "Option<String>")]
    pub length_unit: Option<LengthUnit>,
    /// Path CSV: knot spacing of the smoothing spline, m (default 2); smaller follows the
    /// points more closely, larger smooths more noise away.
    #[serde(default, deserialize_with = "de_opt_length")]
    #[schemars(extend("unit" = "m"))]
    pub knot_spacing: Option<f64>,
    /// Path CSV: smoothing weight of the fit (default 1); 0 is a least-squares spline, larger
    /// is straighter.
    #[serde(default)]
    pub smoothing: Option<f64>,
    /// Path CSV: the points describe a closed track, fitted periodically (continuous across the
    /// start line); `[profile] laps` then drives it several times. Default false.
    #[serde(default)]
    pub closed: bool,
}

impl RoadSection {
    /// The path-CSV reading and fit options of this section.
    pub fn path_options(&self) -> CsvPathOptions {
        CsvPathOptions::new(
            self.length_unit.unwrap_or_default(),
            self.knot_spacing,
            self.smoothing,
            self.closed,
        )
    }
}

/// `[profile]`: the speed profile ([`PlanSettings`] with unit-suffixed quantities).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct ProfileSection {
    /// Speed at the start, m/s (default 0).
    #[serde(deserialize_with = "de_speed")]
    #[schemars(extend("unit" = "m/s"))]
    pub initial_speed: f64,
    /// Desired cruising speed, m/s (default 100 km/h).
    #[serde(deserialize_with = "de_speed")]
    #[schemars(extend("unit" = "m/s"))]
    pub desired_speed: f64,
    /// Speed at the end, m/s (default 0).
    #[serde(deserialize_with = "de_speed")]
    #[schemars(extend("unit" = "m/s"))]
    pub final_speed: f64,
    /// Largest acceleration, m/s² (default 1).
    #[serde(deserialize_with = "de_accel")]
    #[schemars(extend("unit" = "m/s²"))]
    pub max_accel: f64,
    /// Largest deceleration magnitude, m/s² (default 1).
    #[serde(deserialize_with = "de_accel")]
    #[schemars(extend("unit" = "m/s²"))]
    pub max_decel: f64,
    /// Largest jerk, m/s³, or `"none"` (default 1).
    #[serde(deserialize_with = "de_opt_jerk")]
    #[schemars(extend("unit" = "m/s³"))]
    pub max_jerk: Option<f64>,
    /// Largest lateral acceleration, m/s², or `"none"` (default 2).
    #[serde(deserialize_with = "de_opt_accel")]
    #[schemars(extend("unit" = "m/s²"))]
    pub max_lateral_accel: Option<f64>,
    /// Smallest acceptable curve speed, m/s (default 0.5).
    #[serde(deserialize_with = "de_speed")]
    #[schemars(extend("unit" = "m/s"))]
    pub min_curve_speed: f64,
    /// `"auto"` or the absolute station where the final deceleration starts, m.
    #[schemars(with = "String")]
    pub decel_start: DecelStartField,
    /// Station grid spacing, m (default 0.5; 0.001–100, and at most `--max-samples` nodes).
    #[serde(deserialize_with = "de_length")]
    #[schemars(extend("unit" = "m"))]
    pub grid_step: f64,
    /// Station ranges with lower speed limits.
    pub zones: Vec<ZoneSection>,
    /// The random speed error; absent = none.
    pub noise: Option<NoiseSection>,
    /// Laps of a closed track (`[road] closed = true`) the target drives, one after the
    /// other with stations continuing (default 1; 1–10,000, and at most `--max-samples`
    /// grid nodes over all laps).
    pub laps: u32,
}

impl Default for ProfileSection {
    fn default() -> Self {
        let p = PlanSettings::default();
        Self {
            initial_speed: p.initial_speed,
            desired_speed: p.desired_speed,
            final_speed: p.final_speed,
            max_accel: p.max_accel,
            max_decel: p.max_decel,
            max_jerk: p.max_jerk,
            max_lateral_accel: p.max_lateral_accel,
            min_curve_speed: p.min_curve_speed,
            decel_start: DecelStartField::Auto,
            grid_step: p.grid_step_m,
            zones: Vec::new(),
            noise: None,
            laps: 1,
        }
    }
}

/// `decel_start = "auto"` or a station.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum DecelStartField {
    /// As late as possible.
    #[default]
    Auto,
    /// At this absolute station, m.
    Station(f64),
}

impl Serialize for DecelStartField {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            DecelStartField::Auto => s.serialize_str("auto"),
            DecelStartField::Station(v) => s.serialize_f64(*v),
        }
    }
}

impl<'de> Deserialize<'de> for DecelStartField {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = DecelStartField;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("\"auto\" or a station in m")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Self::Value, E> {
                Ok(DecelStartField::Station(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Self::Value, E> {
                #[allow(clippy::cast_precision_loss)]
                Ok(DecelStartField::Station(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Self::Value, E> {
                #[allow(clippy::cast_precision_loss)]
                Ok(DecelStartField::Station(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Self::Value, E> {
                if v.trim().eq_ignore_ascii_case("auto") {
                    Ok(DecelStartField::Auto)
                } else {
                    parse_quantity(v, LENGTH_UNITS, "station")
                        .map(DecelStartField::Station)
                        .map_err(E::custom)
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// `[[profile.zones]]`: a station range with a lower speed limit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ZoneSection {
    /// First absolute station, m.
    #[serde(deserialize_with = "de_length")]
    #[schemars(extend("unit" = "m"))]
    pub from_station: f64,
    /// Last absolute station, m.
    #[serde(deserialize_with = "de_length")]
    #[schemars(extend("unit" = "m"))]
    pub to_station: f64,
    /// Speed limit inside, m/s.
    #[serde(deserialize_with = "de_speed")]
    #[schemars(extend("unit" = "m/s"))]
    pub max_speed: f64,
}

/// `[profile.noise]`: the seeded band-limited relative speed error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct NoiseSection {
    /// Largest relative error (default 0.02 = `"2%"`).
    #[serde(deserialize_with = "de_fraction")]
    pub amplitude: f64,
    /// Correlation time, s (default 4).
    #[serde(deserialize_with = "de_duration")]
    #[schemars(extend("unit" = "s"))]
    pub correlation_time: f64,
    /// Seed (default 7).
    pub seed: u64,
}

impl Default for NoiseSection {
    fn default() -> Self {
        let n = SpeedNoise::default();
        Self {
            amplitude: n.amplitude,
            correlation_time: n.correlation_time_s,
            seed: n.seed,
        }
    }
}

/// `[sampling]`: `dt` (s, default 0.01) or `spacing` (m), not both.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SamplingSection {
    /// Time step, s (0.0001–3600, and at most `--max-samples` samples).
    #[serde(default, deserialize_with = "de_opt_duration")]
    #[schemars(extend("unit" = "s"))]
    pub dt: Option<f64>,
    /// Spacing along the path, m (0.001–10,000, and at most `--max-samples` samples).
    #[serde(default, deserialize_with = "de_opt_length")]
    #[schemars(extend("unit" = "m"))]
    pub spacing: Option<f64>,
}

impl ProfileSection {
    /// The planner settings.
    pub fn plan_settings(&self) -> PlanSettings {
        PlanSettings {
            initial_speed: self.initial_speed,
            desired_speed: self.desired_speed,
            final_speed: self.final_speed,
            max_accel: self.max_accel,
            max_decel: self.max_decel,
            max_jerk: self.max_jerk,
            max_lateral_accel: self.max_lateral_accel,
            min_curve_speed: self.min_curve_speed,
            decel_start: match self.decel_start {
                DecelStartField::Auto => DecelStart::Auto,
                DecelStartField::Station(s) => DecelStart::Station(s),
            },
            zones: self
                .zones
                .iter()
                .map(|z| SpeedZone {
                    from_station: z.from_station,
                    to_station: z.to_station,
                    max_speed: z.max_speed,
                })
                .collect(),
            noise: self.noise.map(|n| SpeedNoise {
                amplitude: n.amplitude,
                correlation_time_s: n.correlation_time,
                seed: n.seed,
            }),
            grid_step_m: self.grid_step,
            max_samples: planning::DEFAULT_MAX_SAMPLES,
        }
    }
}

impl SamplingSection {
    /// The sampling; an error message when both `dt` and `spacing` are given.
    pub fn sampling(&self) -> Result<Sampling, String> {
        match (self.dt, self.spacing) {
            (Some(_), Some(_)) => Err("[sampling]: give `dt` or `spacing`, not both".into()),
            (None, Some(spacing)) => Ok(Sampling::Distance { spacing }),
            (Some(dt), None) => Ok(Sampling::Time { dt }),
            (None, None) => Ok(Sampling::default()),
        }
    }
}

/// Loads the road of a `[road]` section; `base_dir` resolves relative file names; `scenario`
/// names the scenario in errors.
pub fn load_road_section(
    road: &RoadSection,
    base_dir: Option<&Path>,
    scenario: &str,
) -> Result<Alignment, ScenarioError> {
    Ok(load_road_section_with(road, base_dir, scenario)?.alignment)
}

/// [`load_road_section`] with the notes of reading the road (the route an OpenDRIVE route
/// took, joints, path-fit warnings; see [`crate::road::LoadedRoad`]).
pub fn load_road_section_with(
    road: &RoadSection,
    base_dir: Option<&Path>,
    scenario: &str,
) -> Result<crate::road::LoadedRoad, ScenarioError> {
    let invalid = |message: String| ScenarioError::Invalid {
        file: scenario.to_string(),
        message,
    };
    let given = [
        road.builtin.is_some(),
        road.file.is_some(),
        road.elements.is_some(),
    ]
    .iter()
    .filter(|&&b| b)
    .count();
    if given != 1 {
        return Err(invalid(format!(
            "[road] needs exactly one of `builtin`, `file` or `elements` (got {given})"
        )));
    }
    let opts = RoadOptions {
        format: road.format,
        road: road.road.clone(),
        lane: road.lane,
        route: road.route.clone(),
        from_station: road.from_station,
        to_station: road.to_station,
    };
    let road_err = |source| ScenarioError::Road {
        file: scenario.to_string(),
        source,
    };
    if let Some(name) = &road.builtin {
        let b = BUILTIN_ROADS
            .iter()
            .find(|b| b.name.eq_ignore_ascii_case(name))
            .ok_or_else(|| {
                let known: Vec<&str> = BUILTIN_ROADS.iter().map(|b| b.name).collect();
                invalid(format!(
                    "[road] builtin `{name}` is unknown (known: {})",
                    known.join(", ")
                ))
            })?;
        return crate::road::parse_road_with(b.bytes, b.file, &opts, &road.path_options())
            .map_err(road_err);
    }
    if let Some(file) = &road.file {
        let p = Path::new(file);
        let path: PathBuf = match base_dir {
            Some(d) if p.is_relative() => d.join(p),
            _ => p.to_path_buf(),
        };
        return crate::road::load_road_with(&path, &opts, &road.path_options()).map_err(road_err);
    }
    let specs = road.elements.as_deref().unwrap_or_default();
    let geo = |source| ScenarioError::Geometry {
        file: scenario.to_string(),
        source,
    };
    let a = Alignment::from_elements(
        road.start_x,
        road.start_y,
        road.start_heading_deg.to_radians(),
        road.start_station,
        specs,
    )
    .map_err(geo)?;
    let a = if road.from_station.is_some() || road.to_station.is_some() {
        use sttrack::road::ReferencePath;
        let from = road.from_station.unwrap_or(a.start_station());
        let to = road.to_station.unwrap_or(a.end_station());
        a.sub(from, to).map_err(geo)?
    } else {
        a
    };
    Ok(crate::road::LoadedRoad {
        alignment: a,
        notes: Vec::new(),
    })
}

impl Scenario {
    /// Checks the settings that size an allocation against [`SIZE_RANGES`]: an error names
    /// the dotted key, its value and the range (`setting `sampling.dt` = 1e-12 s: expected a
    /// time step in [0.0001, 3600] s`).
    pub fn check_size_ranges(&self) -> Result<(), ScenarioError> {
        let values = [
            self.sampling.dt,
            self.sampling.spacing,
            Some(self.profile.grid_step),
            Some(f64::from(self.profile.laps)),
        ];
        for (&(key, lo, hi, unit, what), v) in SIZE_RANGES.iter().zip(values) {
            match v {
                Some(v) if !(v >= lo && v <= hi) => {
                    let unit = if unit.is_empty() {
                        String::new()
                    } else {
                        format!(" {unit}")
                    };
                    return Err(ScenarioError::Invalid {
                        file: self.display_name("scenario").to_string(),
                        message: format!(
                            "setting `{key}` = {v:e}{unit}: expected {what} in [{lo}, {hi}]{unit}"
                        ),
                    });
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// The planner settings of `[profile]` with this run's [`Scenario::max_samples`].
    fn plan_settings(&self) -> PlanSettings {
        PlanSettings {
            max_samples: self.max_samples,
            ..self.profile.plan_settings()
        }
    }

    /// The closed-loop setup of the `vehicle`, `controller` and `simulation` sections on top of
    /// the defaults (default car, `paper`, 0.01 s), resolved by [`crate::settings::resolve`]:
    /// profile names before fields, so their order does not matter. Every value is checked,
    /// so a bad field fails here, before anything runs.
    pub fn run_setup(&self) -> Result<sttrack::closed_loop::RunSetup, ScenarioError> {
        let mut sections = toml::Table::new();
        for (name, t) in [
            ("vehicle", &self.vehicle),
            ("controller", &self.controller),
            ("simulation", &self.simulation),
        ] {
            if let Some(t) = t {
                sections.insert(name.into(), toml::Value::Table(t.clone()));
            }
        }
        crate::settings::resolve(&sections).map_err(|e| ScenarioError::Invalid {
            file: self.display_name("scenario").to_string(),
            message: e.to_string(),
        })
    }

    /// The name to show: `name` if given, else `fallback`.
    pub fn display_name<'a>(&'a self, fallback: &'a str) -> &'a str {
        self.name.as_deref().unwrap_or(fallback)
    }

    /// The notes of reading a `[road]` that follows an OpenDRIVE route (`route`): the roads
    /// taken with lanes and lengths, the ways not taken at branches, joints above 1 mm /
    /// 0.1°; of a `.JD`/`.ICD` file, the `.SQX` vertical profile found beside it; of a path
    /// CSV, the fit's warnings (straying, reversals, gaps). Empty otherwise, or when the road
    /// cannot be read (loading it reports that).
    pub fn road_notes(&self, base_dir: Option<&Path>) -> Vec<String> {
        let noted_file = self.road.file.as_deref().is_some_and(|f| {
            let format = self.road.format.or_else(|| RoadFormat::from_name(f));
            matches!(
                format,
                Some(RoadFormat::Jd | RoadFormat::Icd | RoadFormat::Csv)
            )
        });
        if self.road.route.is_none() && !noted_file {
            return Vec::new();
        }
        load_road_section_with(&self.road, base_dir, self.display_name("scenario"))
            .map(|r| r.notes)
            .unwrap_or_default()
    }

    /// Loads the road (file names relative to `base_dir`), driven `[profile] laps` times.
    pub fn load_road(&self, base_dir: Option<&Path>) -> Result<Alignment, ScenarioError> {
        let name = self.display_name("scenario");
        let road = load_road_section(&self.road, base_dir, name)?;
        match self.profile.laps {
            1 => Ok(road),
            0 => Err(ScenarioError::Invalid {
                file: name.to_string(),
                message: "[profile] laps must be at least 1".into(),
            }),
            n if !self.road.closed => Err(ScenarioError::Invalid {
                file: name.to_string(),
                message: format!(
                    "[profile] laps = {n} needs a closed track ([road] closed = true)"
                ),
            }),
            n => {
                // the laps multiply the track's elements and the planner's grid: estimated
                // before the laps are built
                use sttrack::road::ReferencePath;
                planning::SampleEstimate {
                    setting: "profile.laps",
                    value: f64::from(n),
                    unit: "laps",
                    extent: road.length(),
                    extent_unit: "m a lap",
                    what: "grid nodes",
                    count: (f64::from(n) * road.length() / self.profile.grid_step).ceil() + 1.0,
                }
                .check(self.max_samples)
                .map_err(|source| ScenarioError::Plan {
                    file: name.to_string(),
                    source: Box::new(source),
                })?;
                road.laps(n as usize)
                    .map_err(|source| ScenarioError::Geometry {
                        file: name.to_string(),
                        source,
                    })
            }
        }
    }

    /// The sampling of the target.
    pub fn sampling(&self) -> Result<Sampling, ScenarioError> {
        self.sampling
            .sampling()
            .map_err(|message| ScenarioError::Invalid {
                file: self.display_name("scenario").to_string(),
                message,
            })
    }

    /// [`Self::plan_target`] for a simulation of `vehicle`: the profile's acceleration,
    /// braking and lateral limits capped by the vehicle's
    /// ([`sttrack::planning::vehicle_limits`]), a recorded target checked against them. The
    /// warnings name each limit that was beyond the vehicle's. With `road_grade` the road's
    /// steepest climb and descent count against acceleration and braking.
    pub fn plan_target_for(
        &self,
        base_dir: Option<&Path>,
        vehicle: &sttrack::vehicle::VehicleParams,
        road_grade: bool,
    ) -> Result<(Alignment, Trajectory, Vec<LimitWarning>), ScenarioError> {
        let p = self.plan(base_dir, Some((vehicle, road_grade)))?;
        Ok((p.road, p.target, p.warnings))
    }

    /// Loads the road and plans the target trajectory (or reads the recorded one, see
    /// [`TargetSection`]). A recorded target without a `[road]` drives the path fitted to its
    /// own positions (with the `[road]` fit options).
    pub fn plan_target(
        &self,
        base_dir: Option<&Path>,
    ) -> Result<(Alignment, Trajectory), ScenarioError> {
        let p = self.plan(base_dir, None)?;
        Ok((p.road, p.target))
    }

    /// [`Self::plan_target`], or with `vehicle` (the vehicle and whether the road's grade
    /// counts) [`Self::plan_target_for`], with everything found on the way ([`Planned`]).
    pub fn plan(
        &self,
        base_dir: Option<&Path>,
        vehicle: Option<(&sttrack::vehicle::VehicleParams, bool)>,
    ) -> Result<Planned, ScenarioError> {
        let sampling = self.sampling()?;
        let name = self.display_name("scenario").to_string();
        let plan_err = |source| ScenarioError::Plan {
            file: name.clone(),
            source: Box::new(source),
        };
        let Some(t) = &self.target else {
            let road = self.load_road(base_dir)?;
            let (settings, warnings) = match vehicle {
                Some((v, road_grade)) => {
                    let grades = if road_grade {
                        vehicle_limits::Grades::of(&road)
                    } else {
                        vehicle_limits::Grades::FLAT
                    };
                    vehicle_limits::cap_to_vehicle_on(&self.plan_settings(), v, grades)
                }
                None => (self.plan_settings(), Vec::new()),
            };
            let target = planning::plan(&road, &settings, sampling).map_err(plan_err)?;
            return Ok(Planned {
                road,
                target,
                warnings,
                target_heading: None,
            });
        };
        let (rec, target_heading) = self.read_recorded(t, base_dir)?;
        let road_given =
            self.road.builtin.is_some() || self.road.file.is_some() || self.road.elements.is_some();
        let road = if road_given {
            self.load_road(base_dir)?
        } else {
            let pts: Vec<(f64, f64)> = rec.samples().iter().map(|s| (s.x, s.y)).collect();
            sttrack::road::fit_points(&pts, &self.road.path_options().fit).map_err(|e| {
                ScenarioError::Invalid {
                    file: name.clone(),
                    message: format!("the path of the recorded target: {e}"),
                }
            })?
        };
        let target = if t.resample {
            planning::resample_recorded(&rec, &road, t.smoothing, sampling, self.max_samples)
                .map_err(plan_err)?
        } else {
            rec
        };
        let warnings =
            vehicle.map_or_else(Vec::new, |(v, _)| vehicle_limits::check_target(&target, v));
        Ok(Planned {
            road,
            target,
            warnings,
            target_heading,
        })
    }

    /// Reads `[target] recorded` (relative to `base_dir`): CSV, MCAP or a CommonRoad obstacle.
    fn read_recorded(
        &self,
        t: &TargetSection,
        base_dir: Option<&Path>,
    ) -> Result<(Trajectory, Option<HeadingColumn>), ScenarioError> {
        let p = Path::new(&t.recorded);
        let path = match base_dir {
            Some(d) if p.is_relative() => d.join(p),
            _ => p.to_path_buf(),
        };
        let source = crate::trajectory_file::Source {
            topic: None,
            obstacle: t.obstacle.as_deref(),
            obstacle_option: "[target] obstacle (plan: --obstacle)",
            ..Default::default()
        };
        if let Some(v) = t.time_from_speed.filter(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(ScenarioError::Invalid {
                file: self.display_name("scenario").to_string(),
                message: format!(
                    "[target] time_from_speed must be a positive speed (the floor of the speeds time is reconstructed from), got {v}"
                ),
            });
        }
        let csv = crate::trajectory_csv::CsvOptions {
            time_from_speed_min_mps: t.time_from_speed,
            heading_unit: t.heading_unit,
            ..Default::default()
        };
        crate::trajectory_file::read_input(&path, &source, &csv)
            .map(|r| (r.trajectory, r.heading))
            .map_err(|source| ScenarioError::Recorded {
                file: self.display_name("scenario").to_string(),
                source,
            })
    }
}
