//! Planning settings: speeds, limits, noise, speed zones, the deceleration start and the
//! sampling of the target.

use super::PlanError;
use serde::{Deserialize, Serialize};

/// Where the final deceleration starts.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum DecelStart {
    /// As late as the deceleration limit allows, so that the final speed is reached exactly at
    /// the end of the path.
    #[default]
    Auto,
    /// At this absolute station (m): from there the speed falls with a constant deceleration
    /// chosen to reach the final speed at the end (an error if that exceeds the limit).
    Station(f64),
}

/// The seeded, band-limited relative speed error of the paper ("a 2 % random speed error").
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpeedNoise {
    /// Largest relative speed error, dimensionless (0.02 = 2 %); `|ε| ≤ amplitude` everywhere.
    pub amplitude: f64,
    /// Correlation time τ_c, s: the B-spline control points are `v_des·τ_c` metres apart. Shorter
    /// times give faster fluctuations and eat more of the acceleration and jerk budget
    /// (the margin grows like `v²·amplitude/(v·τ_c)`); 3–10 s looks like a human driver.
    pub correlation_time_s: f64,
    /// Seed of the ChaCha8 generator; the same seed gives bit-identical output everywhere.
    pub seed: u64,
}

impl Default for SpeedNoise {
    fn default() -> Self {
        Self {
            amplitude: 0.02,
            correlation_time_s: 4.0,
            seed: 7,
        }
    }
}

/// A station range with its own speed limit (for example the curve part of the paper's
/// combined straight-and-curve track, driven at 10 km/h after a 20 km/h straight).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpeedZone {
    /// First absolute station of the zone, m.
    pub from_station: f64,
    /// Last absolute station of the zone, m.
    pub to_station: f64,
    /// Largest speed inside the zone, m/s (positive); the profile brakes before the zone.
    pub max_speed: f64,
}

/// Settings of the speed profile. All speeds in m/s, accelerations in m/s², jerk in m/s³.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanSettings {
    /// Speed at the start of the path, m/s (0 = start from rest).
    pub initial_speed: f64,
    /// Desired cruising speed, m/s (positive, at most [`MAX_SPEED_MPS`]).
    pub desired_speed: f64,
    /// Speed at the end of the path, m/s (0 = stop at the end).
    pub final_speed: f64,
    /// Largest acceleration, m/s² (positive). 1–1.5 m/s² is comfortable.
    pub max_accel: f64,
    /// Largest deceleration magnitude, m/s² (positive). 1–2 m/s² is comfortable.
    pub max_decel: f64,
    /// Largest jerk, m/s³ (positive), or `None` for unlimited (acceleration steps between cells).
    /// 0.5–1 m/s³ is comfortable; smaller values lengthen every speed change.
    pub max_jerk: Option<f64>,
    /// Largest lateral acceleration `v²·|κ|`, m/s², or `None` to ignore curvature. 1.5–3 m/s²
    /// is comfortable for passenger cars.
    pub max_lateral_accel: Option<f64>,
    /// Smallest acceptable curve speed, m/s: a curve whose lateral limit allows less is an error
    /// ([`PlanError::CurveTooTight`]) rather than a crawl.
    pub min_curve_speed: f64,
    /// Where the final deceleration starts.
    pub decel_start: DecelStart,
    /// Station ranges with lower speed limits (empty = none).
    pub zones: Vec<SpeedZone>,
    /// The random speed error, or `None` for a clean profile.
    pub noise: Option<SpeedNoise>,
    /// Station grid spacing, m (default 0.5). Smaller is more exact for tight curves and
    /// slower; the cost is linear in `length / grid_step_m`.
    pub grid_step_m: f64,
    /// Largest number of points a plan may hold, counted separately for the station grid
    /// (`length / grid_step_m + 1` nodes) and for the sampled target (`duration / dt + 1` or
    /// `length / spacing + 1` samples, plus the end point); estimated before allocating, beyond
    /// it [`PlanError::TooManySamples`] names the setting and the count. A resource limit, not
    /// part of the model: default [`DEFAULT_MAX_SAMPLES`] (10⁷, about 0.7 GB of target samples
    /// and 1 GB of CSV); raise it for very long or very finely sampled targets.
    #[serde(default = "default_max_samples")]
    pub max_samples: u64,
}

/// The default of [`PlanSettings::max_samples`]: 10⁷ points (a 100 km road at 0.01 m
/// spacing, or 27.8 h at 0.01 s).
pub const DEFAULT_MAX_SAMPLES: u64 = 10_000_000;

fn default_max_samples() -> u64 {
    DEFAULT_MAX_SAMPLES
}

impl Default for PlanSettings {
    /// Start and stop at rest, 100 km/h, 1 m/s² both ways, 1 m/s³ jerk, 2 m/s² lateral,
    /// no noise, 0.5 m grid, at most [`DEFAULT_MAX_SAMPLES`] points.
    fn default() -> Self {
        Self {
            initial_speed: 0.0,
            desired_speed: 100.0 / 3.6,
            final_speed: 0.0,
            max_accel: 1.0,
            max_decel: 1.0,
            max_jerk: Some(1.0),
            max_lateral_accel: Some(2.0),
            min_curve_speed: 0.5,
            decel_start: DecelStart::Auto,
            zones: Vec::new(),
            noise: None,
            grid_step_m: 0.5,
            max_samples: DEFAULT_MAX_SAMPLES,
        }
    }
}

/// How the planned trajectory is sampled.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Sampling {
    /// Every `dt` seconds (times `k·dt`), plus the end point.
    Time {
        /// Time step, s (default 0.01).
        dt: f64,
    },
    /// Every `spacing` metres along the path (the paper's recorded targets: 1 m), plus the end
    /// point.
    Distance {
        /// Spacing, m.
        spacing: f64,
    },
}

impl Sampling {
    /// How many points sampling a profile of `duration_s` seconds over `length_m` metres
    /// gives (every `dt` or `spacing` up to the end, plus the end point), as a float so that
    /// an absurd step cannot overflow, with the scenario key, value and unit of the step.
    pub fn estimate(&self, duration_s: f64, length_m: f64) -> SampleEstimate {
        let (setting, value, unit, extent, extent_unit) = match *self {
            Sampling::Time { dt } => ("sampling.dt", dt, "s", duration_s, "s"),
            Sampling::Distance { spacing } => ("sampling.spacing", spacing, "m", length_m, "m"),
        };
        SampleEstimate {
            setting,
            value,
            unit,
            extent,
            extent_unit,
            what: "samples",
            // steps k·value strictly inside the extent (as the sampler's 1e-9 margin), plus
            // the end point
            count: (extent / value - 1e-9).ceil().max(1.0) + 1.0,
        }
    }
}

/// How many points a setting makes a plan hold, estimated before allocating them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleEstimate {
    /// The scenario key of the setting (`sampling.dt`, `sampling.spacing`,
    /// `profile.grid_step`).
    pub setting: &'static str,
    /// Its value, in `unit`.
    pub value: f64,
    /// `s` or `m`.
    pub unit: &'static str,
    /// The duration (s) or length (m) it divides.
    pub extent: f64,
    /// `s` or `m`.
    pub extent_unit: &'static str,
    /// `samples` or `grid nodes`.
    pub what: &'static str,
    /// The number of points.
    pub count: f64,
}

impl SampleEstimate {
    /// The estimate as a [`PlanError::TooManySamples`] when it exceeds `limit`.
    pub fn check(self, limit: u64) -> Result<(), PlanError> {
        #[allow(clippy::cast_precision_loss)]
        if self.count <= limit as f64 {
            return Ok(());
        }
        Err(PlanError::TooManySamples {
            setting: self.setting,
            value: self.value,
            unit: self.unit,
            extent: self.extent,
            extent_unit: self.extent_unit,
            what: self.what,
            count: self.count,
            limit,
        })
    }
}

impl Default for Sampling {
    fn default() -> Self {
        Sampling::Time { dt: 0.01 }
    }
}

pub(super) fn check_positive(name: &'static str, value: f64) -> Result<(), PlanError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(PlanError::InvalidSetting {
            name,
            value,
            expected: "a positive finite number",
        })
    }
}

/// The largest speed a target may ask for, m/s (540 km/h, beyond any road vehicle): a higher
/// one is a mistake of unit or magnitude, and planning with it only gives absurd accelerations.
pub const MAX_SPEED_MPS: f64 = 150.0;

/// A speed setting: finite, in [0, [`MAX_SPEED_MPS`]].
pub(super) fn check_speed(name: &'static str, value: f64) -> Result<(), PlanError> {
    if value.is_finite() && (0.0..=MAX_SPEED_MPS).contains(&value) {
        Ok(())
    } else {
        Err(PlanError::InvalidSetting {
            name,
            value,
            expected: "a speed in [0, 150] m/s (0–540 km/h)",
        })
    }
}

pub(super) fn check_non_negative(name: &'static str, value: f64) -> Result<(), PlanError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(PlanError::InvalidSetting {
            name,
            value,
            expected: "a non-negative finite number",
        })
    }
}

impl PlanSettings {
    /// `u = v²/2` of the initial and of the final speed, m²/s².
    pub(super) fn end_energies(&self) -> (f64, f64) {
        (
            0.5 * self.initial_speed * self.initial_speed,
            0.5 * self.final_speed * self.final_speed,
        )
    }

    /// Checks every setting's range (independent of the path).
    pub fn validate(&self) -> Result<(), PlanError> {
        check_speed("initial_speed", self.initial_speed)?;
        check_speed("desired_speed", self.desired_speed)?;
        check_speed("final_speed", self.final_speed)?;
        check_positive("max_accel", self.max_accel)?;
        check_positive("max_decel", self.max_decel)?;
        if let Some(j) = self.max_jerk {
            check_positive("max_jerk", j)?;
        }
        if let Some(a) = self.max_lateral_accel {
            check_positive("max_lateral_accel", a)?;
        }
        check_non_negative("min_curve_speed", self.min_curve_speed)?;
        check_positive("grid_step_m", self.grid_step_m)?;
        if self.final_speed > self.desired_speed {
            return Err(PlanError::InvalidSetting {
                name: "final_speed",
                value: self.final_speed,
                expected: "at most the desired speed",
            });
        }
        if let DecelStart::Station(s) = self.decel_start
            && !s.is_finite()
        {
            return Err(PlanError::InvalidSetting {
                name: "decel_start",
                value: s,
                expected: "a finite station",
            });
        }
        for z in &self.zones {
            check_positive("zones.max_speed", z.max_speed)?;
            check_speed("zones.max_speed", z.max_speed)?;
            if !(z.from_station.is_finite()
                && z.to_station.is_finite()
                && z.from_station <= z.to_station)
            {
                return Err(PlanError::InvalidSetting {
                    name: "zones.to_station",
                    value: z.to_station,
                    expected: "a finite station not before the zone's from_station",
                });
            }
        }
        if let Some(n) = self.noise {
            if !(n.amplitude.is_finite() && (0.0..0.5).contains(&n.amplitude)) {
                return Err(PlanError::InvalidSetting {
                    name: "noise.amplitude",
                    value: n.amplitude,
                    expected: "a relative amplitude in [0, 0.5)",
                });
            }
            check_positive("noise.correlation_time_s", n.correlation_time_s)?;
        }
        Ok(())
    }
}
