//! Target trajectories: speed profiles on a reference path and their time parameterisation.
//!
//! [`plan`] turns a [`ReferencePath`] and [`PlanSettings`] into a time-indexed target
//! [`Trajectory`], the way the paper builds its expressway target: accelerate from the initial
//! speed to the desired speed, hold it (slowing for curves so that the lateral acceleration
//! `v²·|κ|` stays below its limit, and braking *before* each curve), decelerate towards the end,
//! and superimpose a seeded, band-limited relative speed error (2 % in the paper).
//!
//! # Method
//!
//! The profile lives on a uniform station grid (spacing [`PlanSettings::grid_step_m`], default
//! 0.5 m, adjusted so that the last node is the path's end) as `u = v²/2`, piecewise linear in
//! the station: inside each cell the acceleration `a = du/ds` is constant, so the motion is exact
//! constant-acceleration kinematics and distance equals `∫ v dt` to rounding.
//!
//! 1. Envelope: `u ≤ min(v_des², a_lat/|κ|)/2` at every node (curvature taken as the largest of
//!    the node and its neighbours, which bounds it over the whole cell for lines, arcs and
//!    clothoids); a forward pass (`u_{i+1} ≤ u_i + a_acc·h`) from the initial speed and a backward
//!    pass (`u_i ≤ u_{i+1} + a_dec·h`) from the final speed give the fastest acceleration-limited
//!    profile — the backward pass is the look-ahead that brakes before curves and the end.
//! 2. Jerk: a jerk-limited tracker runs backwards from the end and then forwards from the start,
//!    each time choosing the largest acceleration whose change from the previous cell stays within
//!    `j·Δt` (Δt bounded below from the node speed) and from which a jerk-limited emergency brake still stays
//!    under the envelope. The forward run starts with zero acceleration and, riding the backward
//!    run's profile, reaches the final speed at the end.
//! 3. Noise: `v ← v·(1 + ε(s))` with ε a uniform cubic B-spline whose control points are seeded
//!    ChaCha8 draws in `[-amplitude, amplitude]`, spaced `v_des·τ_c` metres apart (τ_c the
//!    correlation time). ε and its first two derivatives vanish at both ends, so the initial and
//!    final speeds are exact. The limits used in steps 1–2 are reduced by the noise's measured
//!    derivative bounds so that the noisy profile's acceleration and jerk stay within the limits;
//!    only speed and lateral acceleration may exceed theirs, by at most the amplitude.
//! 4. Sampling at a fixed time step (times `k·dt` by [`step_time`], plus the end point) or a fixed
//!    spacing: the station of each sample follows from the cell's kinematics and `x, y, heading,
//!    curvature` from [`ReferencePath::pose_at`] at that station, so positions never drift from
//!    the stations.
//!
//! "Jerk" is discrete: the acceleration of consecutive cells differs by at most `j` times the
//! time between the cells' centres.

use crate::road::ReferencePath;
use crate::time::{Timestamp, step_time};
use crate::trajectory::{Sample, Trajectory, TrajectoryError};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use thiserror::Error;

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
    /// Desired cruising speed, m/s (must be positive).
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

/// Why a target could not be planned. Speeds in m/s, stations in m.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlanError {
    /// A setting is out of range.
    #[error("setting `{name}` = {value}: expected {expected}")]
    InvalidSetting {
        /// The setting's name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// The path has no length.
    #[error("the path is empty (length {length} m)")]
    EmptyPath {
        /// Its length, m.
        length: f64,
    },
    /// The path returned a non-finite pose.
    #[error("the path has a non-finite pose at station {station:.3} m")]
    NonFinitePath {
        /// Station, m.
        station: f64,
    },
    /// The desired speed is zero on a non-empty path.
    #[error("desired speed is zero on a path of {length:.3} m: the target would never move")]
    ZeroDesiredSpeed {
        /// Path length, m.
        length: f64,
    },
    /// A curve allows less than the minimum curve speed under the lateral limit.
    #[error(
        "curve at station {station:.3} m (radius {radius:.3} m) allows only {max_speed:.3} m/s under the lateral-acceleration limit, below the minimum curve speed {min_speed} m/s"
    )]
    CurveTooTight {
        /// Station of the tightest point, m.
        station: f64,
        /// Its radius, m.
        radius: f64,
        /// Largest speed there, m/s.
        max_speed: f64,
        /// The minimum curve speed, m/s.
        min_speed: f64,
    },
    /// The initial speed exceeds what the start allows or what can be braked for what follows.
    #[error(
        "initial speed {initial_speed:.3} m/s is too high: at most {max_speed:.3} m/s can be braked for the limits ahead"
    )]
    InitialSpeedTooHigh {
        /// Requested initial speed, m/s.
        initial_speed: f64,
        /// Largest feasible initial speed, m/s.
        max_speed: f64,
    },
    /// The final speed cannot be reached in the remaining length.
    #[error(
        "final speed {final_speed:.3} m/s is unreachable: at most {reachable:.3} m/s can be reached at the end station {station:.3} m"
    )]
    FinalSpeedUnreachable {
        /// Requested final speed, m/s.
        final_speed: f64,
        /// Reachable speed at the end, m/s.
        reachable: f64,
        /// End station, m.
        station: f64,
    },
    /// The deceleration start station is not on the path.
    #[error(
        "deceleration start station {station:.3} m is outside the path [{start:.3}, {end:.3}] m"
    )]
    DecelStartOutside {
        /// The station, m.
        station: f64,
        /// Path start, m.
        start: f64,
        /// Path end, m.
        end: f64,
    },
    /// Decelerating from the given station to the final speed needs more than the limit.
    #[error(
        "decelerating from station {station:.3} m to {final_speed:.3} m/s at the end needs {needed:.3} m/s², more than the limit {limit} m/s²"
    )]
    DecelTooStrong {
        /// Deceleration start station, m.
        station: f64,
        /// Final speed, m/s.
        final_speed: f64,
        /// Needed deceleration, m/s².
        needed: f64,
        /// The limit, m/s².
        limit: f64,
    },
    /// The noise's own acceleration or jerk leaves no room within the limits.
    #[error(
        "speed noise (amplitude {amplitude}, correlation time {correlation_time_s} s) needs {needed:.3} of the {limit} {what} limit: lower the amplitude or lengthen the correlation time"
    )]
    NoiseTooStrong {
        /// Noise amplitude.
        amplitude: f64,
        /// Correlation time, s.
        correlation_time_s: f64,
        /// `"acceleration"` or `"jerk"`.
        what: &'static str,
        /// What the noise alone needs.
        needed: f64,
        /// The limit.
        limit: f64,
    },
    /// The target would come to rest before the end of the path.
    #[error("the target stops at station {station:.3} m before the end of the path")]
    Stalled {
        /// Station, m.
        station: f64,
    },
    /// The samples do not form a valid trajectory (a bug if it ever happens).
    #[error("planned samples are not a valid trajectory: {0}")]
    Trajectory(#[from] TrajectoryError),
}

/// A planned speed profile on a station grid: exact piecewise-constant-acceleration motion.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedProfile {
    start_station: f64,
    step: f64,
    /// Speed at each node, m/s.
    v: Vec<f64>,
    /// Time at each node, s.
    t: Vec<f64>,
    /// Acceleration in each cell, m/s² (one fewer than nodes).
    a: Vec<f64>,
}

/// One point of a speed profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfilePoint {
    /// Time from the start, s.
    pub t: f64,
    /// Absolute station, m.
    pub s: f64,
    /// Speed, m/s.
    pub v: f64,
    /// Acceleration, m/s² (of the cell holding the point).
    pub accel: f64,
}

fn check_positive(name: &'static str, value: f64) -> Result<(), PlanError> {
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

fn check_non_negative(name: &'static str, value: f64) -> Result<(), PlanError> {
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
    /// Checks every setting's range (independent of the path).
    pub fn validate(&self) -> Result<(), PlanError> {
        check_non_negative("initial_speed", self.initial_speed)?;
        check_non_negative("desired_speed", self.desired_speed)?;
        check_non_negative("final_speed", self.final_speed)?;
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

/// Relative speed error on the grid: value and first two station derivatives at each node.
struct NoiseField {
    eps: Vec<f64>,
    max_d1: f64,
    max_d2: f64,
}

/// Uniform cubic B-spline noise with control points `spacing` apart, zero (with its first two
/// derivatives) at both ends.
fn noise_field(
    n_nodes: usize,
    h: f64,
    length: f64,
    spacing: f64,
    amp: f64,
    seed: u64,
) -> NoiseField {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let segments = ((length / spacing).ceil() as usize).max(1);
    let spacing = length / segments as f64;
    // segment m uses control points m..m+3; points 0..=2 and the last three are zero
    let n_ctrl = segments + 3;
    let mut c = vec![0.0; n_ctrl];
    for (m, cm) in c.iter_mut().enumerate() {
        let draw = amp * (2.0 * rng.random::<f64>() - 1.0);
        if m >= 3 && m + 3 < n_ctrl {
            *cm = draw;
        }
    }
    let mut eps = Vec::with_capacity(n_nodes);
    let (mut max_d1, mut max_d2) = (0.0f64, 0.0f64);
    for i in 0..n_nodes {
        let s = (i as f64 * h).min(length);
        let x = s / spacing;
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let m = (x.floor() as usize).min(segments - 1);
        let u = x - m as f64;
        let (p0, p1, p2, p3) = (c[m], c[m + 1], c[m + 2], c[m + 3]);
        let u2 = u * u;
        let u3 = u2 * u;
        let val = ((1.0 - u).powi(3) * p0
            + (3.0 * u3 - 6.0 * u2 + 4.0) * p1
            + (-3.0 * u3 + 3.0 * u2 + 3.0 * u + 1.0) * p2
            + u3 * p3)
            / 6.0;
        let d1 = (-(1.0 - u).powi(2) * p0
            + (3.0 * u2 - 4.0 * u) * p1
            + (-3.0 * u2 + 2.0 * u + 1.0) * p2
            + u2 * p3)
            / (2.0 * spacing);
        let d2 = ((1.0 - u) * p0 + (3.0 * u - 2.0) * p1 + (1.0 - 3.0 * u) * p2 + u * p3)
            / (spacing * spacing);
        eps.push(val);
        max_d1 = max_d1.max(d1.abs());
        max_d2 = max_d2.max(d2.abs());
    }
    NoiseField {
        eps,
        max_d1,
        max_d2,
    }
}

/// Largest acceleration change between consecutive cells around a node with `u = v²/2`:
/// `j·τ` where `τ = 2h / (v + √(v² + 2A·h))` bounds from below the duration of either cell
/// next to the node (its far end is at most `√(v² + 2A·h)` fast), and hence the time between
/// the cells' centres. Symmetric in the direction of travel.
fn jerk_step(jerk: Option<f64>, u: f64, h: f64, big_a: f64) -> f64 {
    match jerk {
        None => f64::INFINITY,
        Some(j) => {
            let v = (2.0 * u.max(0.0)).sqrt();
            j * 2.0 * h / (v + (v * v + 2.0 * big_a * h).sqrt())
        }
    }
}

/// The jerk-limited tracker: the fastest `u` under `env` from `u0` with zero initial
/// acceleration. `env` must satisfy `env[i+1] ≥ env[i] − a_down·h`.
fn track(
    env: &[f64],
    u0: f64,
    h: f64,
    a_up: f64,
    a_down: f64,
    jerk: Option<f64>,
    big_a: f64,
) -> Vec<f64> {
    let n = env.len();
    let mut u = Vec::with_capacity(n);
    u.push(u0);
    let tol = 1e-9;
    let mut a_prev = 0.0;
    // Fast path: the smallest acceleration step (at the highest speed) bounds the length of
    // any emergency brake, `w` cells; `winmin[i]` is the envelope's minimum over nodes
    // i..=i+w. A state whose brake cannot rise above that minimum is safe without simulating.
    let u_top = env.iter().copied().fold(u0, f64::max);
    let d_min = jerk_step(jerk, u_top, h, big_a);
    let w = if d_min.is_finite() {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let w = ((a_up + a_down) / d_min).ceil() as usize + 2;
        w.min(n)
    } else {
        1
    };
    let winmin = window_min(env, w);
    // Is the state (u_next after applying `a` in the cell starting at node i) safe?
    let safe = |i: usize, ui: f64, a: f64| -> bool {
        let mut uk = ui + a * h;
        let mut k = i + 1;
        if uk > env[k] + tol {
            return false;
        }
        let peak = if a <= 0.0 {
            uk
        } else {
            uk + h * (0.5 * a * a / d_min + a)
        };
        if peak <= winmin[k] + tol {
            return true;
        }
        let mut ap = a;
        while ap > -a_down && uk > 0.0 && k + 1 < n {
            ap = (ap - jerk_step(jerk, uk, h, big_a)).max(-a_down);
            uk += ap * h;
            k += 1;
            if uk > env[k] + tol {
                return false;
            }
            let peak = if ap <= 0.0 {
                uk
            } else {
                uk + h * (0.5 * ap * ap / d_min + ap)
            };
            if peak <= winmin[k] + tol {
                return true;
            }
        }
        true
    };
    for i in 0..n.saturating_sub(1) {
        let ui = u[i];
        let delta = jerk_step(jerk, ui, h, big_a);
        let mut lo = (a_prev - delta).max(-a_down);
        let mut hi = (a_prev + delta).min(a_up).min((env[i + 1] - ui) / h);
        // never below rest
        lo = lo.max(-ui / h);
        if lo > hi {
            lo = hi;
        }
        let a = if safe(i, ui, hi) {
            hi
        } else if !safe(i, ui, lo + (hi - lo) * 1e-9) {
            // braking as hard as the jerk allows is the only safe choice (the common case
            // while rounding into a plateau or a braking curve)
            lo
        } else {
            for _ in 0..40 {
                let mid = 0.5 * (lo + hi);
                if safe(i, ui, mid) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            lo
        };
        let next = (ui + a * h).max(0.0);
        u.push(next);
        a_prev = (next - ui) / h;
    }
    u
}

/// `out[i] = min(x[i..=i+w])` (clamped to the end), by a monotone deque in O(n).
fn window_min(x: &[f64], w: usize) -> Vec<f64> {
    let n = x.len();
    let mut out = vec![0.0; n];
    let mut dq: std::collections::VecDeque<usize> = std::collections::VecDeque::new();
    for i in (0..n).rev() {
        while dq.back().is_some_and(|&j| x[j] >= x[i]) {
            dq.pop_back();
        }
        dq.push_back(i);
        while dq.front().is_some_and(|&j| j > i + w) {
            dq.pop_front();
        }
        out[i] = dq.front().map_or(x[i], |&j| x[j]);
    }
    out
}

impl SpeedProfile {
    /// Plans the speed profile of `settings` along the whole of `path`.
    ///
    /// ```
    /// use sttrack::planning::{PlanSettings, SpeedProfile};
    /// # use sttrack::road::{PathPose, Projection, ReferencePath};
    /// # struct Line(f64);
    /// # impl ReferencePath for Line {
    /// #     fn start_station(&self) -> f64 { 0.0 }
    /// #     fn length(&self) -> f64 { self.0 }
    /// #     fn pose_at(&self, s: f64) -> PathPose {
    /// #         let s = s.clamp(0.0, self.0);
    /// #         PathPose { s, x: s, y: 0.0, heading: 0.0, curvature: 0.0 }
    /// #     }
    /// #     fn project(&self, _x: f64, _y: f64, _h: Option<f64>) -> Option<Projection> { None }
    /// # }
    /// // 1 km straight, 0 → 72 km/h → 0 at 1 m/s², no jerk limit
    /// let v = 20.0;
    /// let settings = PlanSettings { desired_speed: v, max_jerk: None, ..PlanSettings::default() };
    /// let p = SpeedProfile::plan(&Line(1000.0), &settings).unwrap();
    /// // two ramps of v/a seconds and a cruise of the remaining distance
    /// let expected = 2.0 * v / 1.0 + (1000.0 - v * v / 1.0) / v;
    /// assert!((p.duration() - expected).abs() < 1e-9);
    /// ```
    pub fn plan(path: &impl ReferencePath, settings: &PlanSettings) -> Result<Self, PlanError> {
        settings.validate()?;
        let length = path.length();
        let s0 = path.start_station();
        if !(length.is_finite() && length > 0.0) {
            return Err(PlanError::EmptyPath { length });
        }
        if settings.desired_speed <= 0.0 {
            return Err(PlanError::ZeroDesiredSpeed { length });
        }
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let cells = ((length / settings.grid_step_m).ceil() as usize).max(1);
        let h = length / cells as f64;
        let n = cells + 1;
        let station = |i: usize| {
            if i + 1 == n {
                s0 + length
            } else {
                s0 + i as f64 * h
            }
        };

        // noise and the limits left for the clean profile
        let vd = settings.desired_speed;
        let (mut a_acc, mut a_dec, mut jerk) =
            (settings.max_accel, settings.max_decel, settings.max_jerk);
        let noise = match settings.noise {
            Some(nz) if nz.amplitude > 0.0 => {
                let f = noise_field(
                    n,
                    h,
                    length,
                    vd * nz.correlation_time_s,
                    nz.amplitude,
                    nz.seed,
                );
                let g = 1.0 + nz.amplitude;
                let extra_a = vd * vd * g * f.max_d1;
                let too_strong = |what, needed, limit| PlanError::NoiseTooStrong {
                    amplitude: nz.amplitude,
                    correlation_time_s: nz.correlation_time_s,
                    what,
                    needed,
                    limit,
                };
                let lim = settings.max_accel.min(settings.max_decel);
                if extra_a >= 0.5 * lim {
                    return Err(too_strong("acceleration", extra_a, lim));
                }
                a_acc = (settings.max_accel - extra_a) / (g * g);
                a_dec = (settings.max_decel - extra_a) / (g * g);
                if let Some(j) = settings.max_jerk {
                    let extra_j = vd
                        * g
                        * (4.0 * a_acc.max(a_dec) * g * f.max_d1
                            + vd * vd * (f.max_d1 * f.max_d1 + g * f.max_d2));
                    if extra_j >= 0.5 * j {
                        return Err(too_strong("jerk", extra_j, j));
                    }
                    jerk = Some((j - extra_j) / (g * g * g));
                }
                Some(f.eps)
            }
            _ => None,
        };
        let big_a = a_acc.max(a_dec);

        // envelope from the speed and curvature limits
        let mut kappa = Vec::with_capacity(n);
        for i in 0..n {
            let p = path.pose_at(station(i));
            if !(p.x.is_finite() && p.y.is_finite() && p.curvature.is_finite()) {
                return Err(PlanError::NonFinitePath {
                    station: station(i),
                });
            }
            kappa.push(p.curvature.abs());
        }
        let u_des = 0.5 * vd * vd;
        let mut env = vec![u_des; n];
        if let Some(alat) = settings.max_lateral_accel {
            let mut worst: Option<(usize, f64)> = None;
            for i in 0..n {
                let k = kappa[i]
                    .max(kappa[i.saturating_sub(1)])
                    .max(kappa[(i + 1).min(n - 1)]);
                if k > 0.0 {
                    let u = 0.5 * alat / k;
                    env[i] = env[i].min(u);
                    if worst.is_none_or(|(_, w)| kappa[i] > w) {
                        worst = Some((i, kappa[i]));
                    }
                }
            }
            if let Some((i, k)) = worst {
                let vmax = (alat / k).sqrt();
                if vmax < settings.min_curve_speed {
                    return Err(PlanError::CurveTooTight {
                        station: station(i),
                        radius: 1.0 / k,
                        max_speed: vmax,
                        min_speed: settings.min_curve_speed,
                    });
                }
            }
        }
        for z in &settings.zones {
            let uz = 0.5 * z.max_speed * z.max_speed;
            for (i, e) in env.iter_mut().enumerate() {
                // a node limits both of its cells: cap it if either cell touches the zone
                let (a, b) = (station(i.saturating_sub(1)), station((i + 1).min(n - 1)));
                if b >= z.from_station && a <= z.to_station {
                    *e = e.min(uz);
                }
            }
        }
        let u0 = 0.5 * settings.initial_speed * settings.initial_speed;
        let uf = 0.5 * settings.final_speed * settings.final_speed;
        let end = s0 + length;
        if u0 > env[0] * (1.0 + 1e-12) {
            return Err(PlanError::InitialSpeedTooHigh {
                initial_speed: settings.initial_speed,
                max_speed: (2.0 * env[0]).sqrt(),
            });
        }
        let forward = |env: &mut [f64]| {
            env[0] = env[0].min(u0);
            for i in 1..n {
                env[i] = env[i].min(env[i - 1] + a_acc * h);
            }
        };
        forward(&mut env);
        if let DecelStart::Station(sd) = settings.decel_start {
            if !(sd >= s0 && sd < end) {
                return Err(PlanError::DecelStartOutside {
                    station: sd,
                    start: s0,
                    end,
                });
            }
            // speed at sd without the end constraint: backward pass without the final speed
            let mut free = env.clone();
            for i in (0..n - 1).rev() {
                free[i] = free[i].min(free[i + 1] + a_dec * h);
            }
            let x = (sd - s0) / h;
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let k = (x.floor() as usize).min(n - 2);
            let w = x - k as f64;
            let ud = free[k] * (1.0 - w) + free[k + 1] * w;
            let needed = (ud - uf) / (end - sd);
            if needed > a_dec * (1.0 + 1e-12) {
                return Err(PlanError::DecelTooStrong {
                    station: sd,
                    final_speed: settings.final_speed,
                    needed: needed * settings.max_decel / a_dec,
                    limit: settings.max_decel,
                });
            }
            for (i, e) in env.iter_mut().enumerate() {
                let s = station(i);
                if s > sd {
                    *e = e.min(ud - needed * (s - sd));
                }
            }
            forward(&mut env);
        }
        if env[n - 1] < uf * (1.0 - 1e-12) {
            return Err(PlanError::FinalSpeedUnreachable {
                final_speed: settings.final_speed,
                reachable: (2.0 * env[n - 1]).sqrt(),
                station: end,
            });
        }
        env[n - 1] = uf;
        for i in (0..n - 1).rev() {
            env[i] = env[i].min(env[i + 1] + a_dec * h);
        }
        if env[0] < u0 * (1.0 - 1e-12) {
            return Err(PlanError::InitialSpeedTooHigh {
                initial_speed: settings.initial_speed,
                max_speed: (2.0 * env[0]).sqrt(),
            });
        }

        // jerk: backward tracker from the end, then forward tracker from the start
        let u = if jerk.is_some() {
            let rev: Vec<f64> = env.iter().rev().copied().collect();
            let mut back = track(&rev, uf, h, a_dec, a_acc, jerk, big_a);
            back.reverse();
            if back[0] < u0 * (1.0 - 1e-9) - 1e-9 {
                return Err(PlanError::InitialSpeedTooHigh {
                    initial_speed: settings.initial_speed,
                    max_speed: (2.0 * back[0]).sqrt(),
                });
            }
            let mut fwd = track(&back, u0, h, a_acc, a_dec, jerk, big_a);
            let last = fwd[n - 1];
            if (last - uf).abs() > 1e-6 * (uf + 1.0) {
                return Err(PlanError::FinalSpeedUnreachable {
                    final_speed: settings.final_speed,
                    reachable: (2.0 * last).sqrt(),
                    station: end,
                });
            }
            fwd[n - 1] = uf;
            fwd
        } else {
            env
        };

        // speeds with noise
        let mut v: Vec<f64> = u.iter().map(|&u| (2.0 * u.max(0.0)).sqrt()).collect();
        if let Some(eps) = noise {
            for (vi, e) in v.iter_mut().zip(eps) {
                *vi *= 1.0 + e;
            }
        }
        v[0] = settings.initial_speed;
        v[n - 1] = settings.final_speed;

        // exact constant-acceleration cells
        let mut t = Vec::with_capacity(n);
        let mut a = Vec::with_capacity(n - 1);
        t.push(0.0);
        let mut acc_t = 0.0;
        for i in 0..n - 1 {
            let (va, vb) = (v[i], v[i + 1]);
            if va + vb <= 0.0 {
                return Err(PlanError::Stalled {
                    station: station(i),
                });
            }
            let hi = station(i + 1) - station(i);
            acc_t += 2.0 * hi / (va + vb);
            t.push(acc_t);
            a.push((vb * vb - va * va) / (2.0 * hi));
        }
        Ok(Self {
            start_station: s0,
            step: h,
            v,
            t,
            a,
        })
    }

    /// Duration of the profile, s.
    pub fn duration(&self) -> f64 {
        self.t.last().copied().unwrap_or(0.0)
    }

    /// Absolute station of the first node, m.
    pub fn start_station(&self) -> f64 {
        self.start_station
    }

    /// Grid spacing, m.
    pub fn step(&self) -> f64 {
        self.step
    }

    /// Speed at each grid node, m/s.
    pub fn node_speeds(&self) -> &[f64] {
        &self.v
    }

    /// Time at each grid node, s.
    pub fn node_times(&self) -> &[f64] {
        &self.t
    }

    /// Acceleration of each cell (between consecutive nodes), m/s².
    pub fn cell_accels(&self) -> &[f64] {
        &self.a
    }

    fn node_station(&self, i: usize) -> f64 {
        self.start_station + i as f64 * self.step
    }

    fn point_in_cell(&self, i: usize, tau: f64) -> ProfilePoint {
        let (v0, a) = (self.v[i], self.a[i]);
        let cell_len = self.step;
        let cell_dt = self.t[i + 1] - self.t[i];
        let tau = tau.clamp(0.0, cell_dt);
        let ds = (v0 * tau + 0.5 * a * tau * tau).clamp(0.0, cell_len);
        let v = (v0 + a * tau).max(0.0);
        ProfilePoint {
            t: self.t[i] + tau,
            s: self.node_station(i) + ds,
            v,
            accel: a,
        }
    }

    /// The point at time `t` (s from the start, clamped to the profile), given a cell index
    /// to start searching from (updated; pass 0 initially). O(1) amortised for increasing times.
    pub fn at_time(&self, t: f64, cell: &mut usize) -> ProfilePoint {
        let nc = self.a.len();
        let mut i = (*cell).min(nc - 1);
        while i > 0 && self.t[i] > t {
            i -= 1;
        }
        while i + 1 < nc && self.t[i + 1] <= t {
            i += 1;
        }
        *cell = i;
        self.point_in_cell(i, t - self.t[i])
    }

    /// The point at absolute station `s` (clamped to the profile), with a cell hint as in
    /// [`SpeedProfile::at_time`].
    pub fn at_station(&self, s: f64, cell: &mut usize) -> ProfilePoint {
        let nc = self.a.len();
        let x = ((s - self.start_station) / self.step).max(0.0);
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let i = (x.floor() as usize).min(nc - 1);
        *cell = i;
        let ds = (s - self.node_station(i)).clamp(0.0, self.step);
        let (v0, a) = (self.v[i], self.a[i]);
        let v = (v0 * v0 + 2.0 * a * ds).max(0.0).sqrt();
        let tau = if v0 + v > 0.0 {
            2.0 * ds / (v0 + v)
        } else {
            0.0
        };
        ProfilePoint {
            t: self.t[i] + tau,
            s: self.node_station(i) + ds,
            v,
            accel: a,
        }
    }

    /// The profile sampled as `sampling` says, as profile points (plus the end point).
    pub fn points(&self, sampling: Sampling) -> Result<Vec<ProfilePoint>, PlanError> {
        let nc = self.a.len();
        let last = ProfilePoint {
            t: self.duration(),
            s: self.node_station(nc),
            v: self.v[nc],
            accel: self.a[nc - 1],
        };
        let mut out = Vec::new();
        let mut cell = 0;
        match sampling {
            Sampling::Time { dt } => {
                check_positive("dt", dt)?;
                let end = self.duration();
                let mut k = 0;
                loop {
                    let t = step_time(k, dt);
                    if t > end - 1e-9 * dt {
                        break;
                    }
                    out.push(self.at_time(t, &mut cell));
                    k += 1;
                }
            }
            Sampling::Distance { spacing } => {
                check_positive("spacing", spacing)?;
                let len = self.step * nc as f64;
                let mut k = 0;
                loop {
                    let d = step_time(k, spacing);
                    if d > len - 1e-9 * spacing {
                        break;
                    }
                    out.push(self.at_station(self.start_station + d, &mut cell));
                    k += 1;
                }
            }
        }
        out.push(last);
        Ok(out)
    }
}

/// Plans a target trajectory on the whole of `path`: the speed profile of `settings`, sampled
/// as `sampling` says, with positions, heading and curvature from the path at each sample's
/// station. Times start at 0 (epoch [`Timestamp`] 0); `Sample::s` is the absolute station.
///
/// ```
/// use sttrack::planning::{plan, PlanSettings, Sampling};
/// # use sttrack::road::{PathPose, Projection, ReferencePath};
/// # struct Line(f64);
/// # impl ReferencePath for Line {
/// #     fn start_station(&self) -> f64 { 0.0 }
/// #     fn length(&self) -> f64 { self.0 }
/// #     fn pose_at(&self, s: f64) -> PathPose {
/// #         let s = s.clamp(0.0, self.0);
/// #         PathPose { s, x: s, y: 0.0, heading: 0.0, curvature: 0.0 }
/// #     }
/// #     fn project(&self, _x: f64, _y: f64, _h: Option<f64>) -> Option<Projection> { None }
/// # }
/// // 200 m straight at a constant 20 km/h
/// let v = 20.0 / 3.6;
/// let settings = PlanSettings { initial_speed: v, desired_speed: v, final_speed: v,
///                               ..PlanSettings::default() };
/// let target = plan(&Line(200.0), &settings, Sampling::Time { dt: 0.01 }).unwrap();
/// let s = &target.samples()[1000];               // t = 10 s
/// assert!((s.x - 10.0 * v).abs() < 1e-9 && (s.v - v).abs() < 1e-12);
/// assert!((target.duration() - 200.0 / v).abs() < 1e-9);
/// ```
pub fn plan(
    path: &impl ReferencePath,
    settings: &PlanSettings,
    sampling: Sampling,
) -> Result<Trajectory, PlanError> {
    let profile = SpeedProfile::plan(path, settings)?;
    sample(&profile, path, sampling)
}

/// Samples a planned profile on its path (see [`plan`]).
pub fn sample(
    profile: &SpeedProfile,
    path: &impl ReferencePath,
    sampling: Sampling,
) -> Result<Trajectory, PlanError> {
    let pts = profile.points(sampling)?;
    let samples = pts
        .iter()
        .map(|p| {
            let pose = path.pose_at(p.s);
            Sample {
                t: p.t,
                x: pose.x,
                y: pose.y,
                v: p.v,
                heading: pose.heading,
                accel: Some(p.accel),
                curvature: Some(pose.curvature),
                s: Some(p.s),
            }
        })
        .collect();
    Ok(Trajectory::new(Timestamp(0), samples)?)
}

#[cfg(test)]
mod tests;
