//! The speed profile on a station grid: planning (envelope, jerk limit, noise) and exact
//! constant-acceleration evaluation at a time or a station.

use super::envelope::{Grid, accel_envelope, speed_envelope};
use super::jerk::jerk_limited;
use super::noise::Limits;
use super::settings::check_positive;
use super::{DEFAULT_MAX_SAMPLES, PlanError, PlanSettings, SampleEstimate, Sampling};
use crate::road::ReferencePath;
use crate::time::step_time;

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
    /// Largest number of samples [`SpeedProfile::points`] may give.
    max_samples: u64,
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
        if !(length.is_finite() && length > 0.0) {
            return Err(PlanError::EmptyPath { length });
        }
        if settings.desired_speed <= 0.0 {
            return Err(PlanError::ZeroDesiredSpeed { length });
        }
        SampleEstimate {
            setting: "profile.grid_step",
            value: settings.grid_step_m,
            unit: "m",
            extent: length,
            extent_unit: "m",
            what: "grid nodes",
            count: (length / settings.grid_step_m).ceil().max(1.0) + 1.0,
        }
        .check(settings.max_samples)?;
        let grid = Grid::new(path.start_station(), length, settings.grid_step_m);
        let limits = Limits::with_noise(settings, &grid)?;
        let env = speed_envelope(path, settings, &grid)?;
        let env = accel_envelope(env, settings, &grid, &limits)?;
        let u = if limits.jerk.is_some() {
            jerk_limited(&env, settings, &grid, &limits)?
        } else {
            env
        };
        // speeds with noise
        let n = grid.n;
        let mut v: Vec<f64> = u.iter().map(|&u| (2.0 * u.max(0.0)).sqrt()).collect();
        if let Some(eps) = &limits.noise {
            for (vi, e) in v.iter_mut().zip(eps) {
                *vi *= 1.0 + e;
            }
        }
        v[0] = settings.initial_speed;
        v[n - 1] = settings.final_speed;
        Ok(Self::from_node_speeds(grid.s0, grid.h, length, v)?
            .with_max_samples(settings.max_samples))
    }

    /// The profile with a different limit on the samples [`SpeedProfile::points`] may give
    /// (default [`DEFAULT_MAX_SAMPLES`]; [`SpeedProfile::plan`] takes
    /// [`PlanSettings::max_samples`]).
    #[must_use]
    pub fn with_max_samples(self, max_samples: u64) -> Self {
        Self {
            max_samples,
            ..self
        }
    }

    /// A profile from speeds at the nodes of a uniform station grid (`start_station`,
    /// `start_station + step`, …, `start_station + length`; `speeds.len() = length/step + 1`
    /// rounded), with exact constant-acceleration cells between them. Speeds must be
    /// non-negative and no two consecutive ones zero ([`PlanError::Stalled`]).
    pub fn from_node_speeds(
        start_station: f64,
        step: f64,
        length: f64,
        v: Vec<f64>,
    ) -> Result<Self, PlanError> {
        let n = v.len();
        if n < 2 || !(step > 0.0 && length > 0.0) {
            return Err(PlanError::EmptyPath { length });
        }
        let station = |i: usize| {
            if i + 1 == n {
                start_station + length
            } else {
                start_station + i as f64 * step
            }
        };
        let mut t = Vec::with_capacity(n);
        let mut a = Vec::with_capacity(n - 1);
        t.push(0.0);
        let mut acc_t = 0.0;
        for i in 0..n - 1 {
            let (va, vb) = (v[i], v[i + 1]);
            if !(va >= 0.0 && vb >= 0.0 && va.is_finite() && vb.is_finite()) || va + vb <= 0.0 {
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
            start_station,
            step,
            v,
            t,
            a,
            max_samples: DEFAULT_MAX_SAMPLES,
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

    /// The profile sampled as `sampling` says, as profile points (plus the end point). More
    /// samples than the profile's limit (see [`SpeedProfile::with_max_samples`]) are
    /// [`PlanError::TooManySamples`], found before any is computed.
    pub fn points(&self, sampling: Sampling) -> Result<Vec<ProfilePoint>, PlanError> {
        let nc = self.a.len();
        match sampling {
            Sampling::Time { dt } => check_positive("dt", dt)?,
            Sampling::Distance { spacing } => check_positive("spacing", spacing)?,
        }
        #[allow(clippy::cast_precision_loss)]
        sampling
            .estimate(self.duration(), self.step * nc as f64)
            .check(self.max_samples)?;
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
