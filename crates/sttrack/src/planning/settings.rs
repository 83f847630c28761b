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
}

impl Default for PlanSettings {
    /// Start and stop at rest, 100 km/h, 1 m/s² both ways, 1 m/s³ jerk, 2 m/s² lateral,
    /// no noise, 0.5 m grid.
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
