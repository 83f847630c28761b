//! Time-indexed trajectories.
//!
//! A [`Trajectory`] is a validated sequence of [`Sample`]s with strictly increasing time.
//! Time inside a trajectory is an `f64` offset in seconds from its [`Trajectory::epoch`] (an exact
//! [`Timestamp`]), so Unix-time recordings keep nanosecond precision.
//!
//! Evaluation between samples ([`Trajectory::state_at`]):
//! - position by cubic Hermite interpolation with the sampled velocity vectors
//!   `v·(cos ψ, sin ψ)` as end tangents when speed and heading were given
//!   ([`Trajectory::has_velocity`]), linear otherwise;
//! - speed, acceleration, curvature and station linearly; heading along the shorter angular path.

use crate::angle::{lerp_angle, wrap_pi};
use crate::time::Timestamp;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// One trajectory sample. Time `t` is seconds since the trajectory's epoch; positions in metres
/// (ENU), speed in m/s, heading in radians counter-clockwise from east.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Time since the trajectory epoch, s.
    pub t: f64,
    /// East, m.
    pub x: f64,
    /// North, m.
    pub y: f64,
    /// Speed along the heading, m/s (non-negative for forward driving).
    pub v: f64,
    /// Heading, rad, counter-clockwise from east.
    pub heading: f64,
    /// Longitudinal acceleration, m/s², if known.
    pub accel: Option<f64>,
    /// Path curvature, 1/m (left turn positive), if known.
    pub curvature: Option<f64>,
    /// Station (arc length along the path), m, if known.
    pub s: Option<f64>,
}

impl Sample {
    /// A sample with the required fields and no optional ones.
    pub fn new(t: f64, x: f64, y: f64, v: f64, heading: f64) -> Self {
        Self {
            t,
            x,
            y,
            v,
            heading,
            accel: None,
            curvature: None,
            s: None,
        }
    }
}

/// The interpolated state of a trajectory at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// Time since the trajectory epoch, s.
    pub t: f64,
    /// East, m.
    pub x: f64,
    /// North, m.
    pub y: f64,
    /// Speed, m/s (linear between samples).
    pub v: f64,
    /// Heading, rad (shorter angular path between samples).
    pub heading: f64,
    /// East velocity component, m/s: the derivative of the interpolated position.
    pub vx: f64,
    /// North velocity component, m/s: the derivative of the interpolated position.
    pub vy: f64,
    /// Acceleration, m/s², when both neighbouring samples have it.
    pub accel: Option<f64>,
    /// Curvature, 1/m, when both neighbouring samples have it.
    pub curvature: Option<f64>,
    /// Station, m, when both neighbouring samples have it.
    pub s: Option<f64>,
}

/// Which field of a sample failed validation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Field {
    /// Time.
    T,
    /// East.
    X,
    /// North.
    Y,
    /// Speed.
    V,
    /// Heading.
    Heading,
    /// Acceleration.
    Accel,
    /// Curvature.
    Curvature,
    /// Station.
    S,
}

impl std::fmt::Display for Field {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Field::T => "t",
            Field::X => "x",
            Field::Y => "y",
            Field::V => "v",
            Field::Heading => "heading",
            Field::Accel => "acceleration",
            Field::Curvature => "curvature",
            Field::S => "s",
        })
    }
}

/// Why a trajectory could not be built or evaluated. Sample indices are 0-based.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrajectoryError {
    /// Fewer than two samples.
    #[error("a trajectory needs at least 2 samples, got {0}")]
    TooFewSamples(usize),
    /// A value is NaN or infinite.
    #[error("sample {index}: {field} is not finite ({value})")]
    NotFinite {
        /// Sample index.
        index: usize,
        /// The field.
        field: Field,
        /// The value.
        value: f64,
    },
    /// Time does not strictly increase.
    #[error("sample {index}: time {t} s does not increase after {previous} s")]
    TimeNotIncreasing {
        /// Sample index.
        index: usize,
        /// Its time, s.
        t: f64,
        /// The previous sample's time, s.
        previous: f64,
    },
    /// Evaluation outside the time span.
    #[error("time {t} s is outside the trajectory span [{start}, {end}] s")]
    OutOfSpan {
        /// Requested time, s.
        t: f64,
        /// First sample time, s.
        start: f64,
        /// Last sample time, s.
        end: f64,
    },
}

/// What [`Trajectory::state_at_with`] does outside the time span.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OutOfSpan {
    /// Return [`TrajectoryError::OutOfSpan`] (the default).
    #[default]
    Error,
    /// Hold the first or last sample (speed and position frozen at the end point).
    Clamp,
}

/// A validated, time-indexed trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    epoch: Timestamp,
    samples: Vec<Sample>,
    has_velocity: bool,
    /// Velocity vector `v·(cos ψ, sin ψ)` of each sample, precomputed for Hermite interpolation.
    velocity: Vec<[f64; 2]>,
}

fn velocities(samples: &[Sample]) -> Vec<[f64; 2]> {
    samples
        .iter()
        .map(|s| {
            let (sn, cs) = s.heading.sin_cos();
            [s.v * cs, s.v * sn]
        })
        .collect()
}

impl Trajectory {
    /// Builds a trajectory from samples whose `t` is relative to `epoch`; speed and heading
    /// are taken as given (Hermite interpolation). Validates: at least two samples, all values
    /// finite, time strictly increasing.
    pub fn new(epoch: Timestamp, samples: Vec<Sample>) -> Result<Self, TrajectoryError> {
        validate(&samples)?;
        Ok(Self {
            epoch,
            velocity: velocities(&samples),
            samples,
            has_velocity: true,
        })
    }

    /// Builds a trajectory from samples whose speed and heading were *not* measured: they are
    /// derived from the positions (central differences; one-sided at the ends; where the
    /// vehicle does not move the heading of the nearest moving sample is kept) and positions are
    /// interpolated linearly.
    pub fn from_positions(
        epoch: Timestamp,
        mut samples: Vec<Sample>,
    ) -> Result<Self, TrajectoryError> {
        // Validate times and positions first (v/heading may be placeholders).
        for s in &mut samples {
            s.v = 0.0;
            s.heading = 0.0;
        }
        validate(&samples)?;
        let n = samples.len();
        let mut headings: Vec<Option<f64>> = vec![None; n];
        for i in 0..n {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            let (pa, pb) = (samples[a], samples[b]);
            let (dx, dy, dt) = (pb.x - pa.x, pb.y - pa.y, pb.t - pa.t);
            let d = dx.hypot(dy);
            samples[i].v = d / dt;
            if d > 1e-9 {
                headings[i] = Some(dy.atan2(dx));
            }
        }
        fill_headings(&mut headings);
        for (s, h) in samples.iter_mut().zip(headings) {
            s.heading = h.unwrap_or(0.0);
        }
        Ok(Self {
            epoch,
            velocity: velocities(&samples),
            samples,
            has_velocity: false,
        })
    }

    /// The absolute time of `t = 0`.
    pub fn epoch(&self) -> Timestamp {
        self.epoch
    }

    /// The samples, in time order.
    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }

    /// Whether speed and heading were given (positions use Hermite interpolation) rather than derived.
    pub fn has_velocity(&self) -> bool {
        self.has_velocity
    }

    /// Number of samples (at least 2).
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Always `false`: a trajectory has at least two samples.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// First sample time, s since epoch.
    pub fn start(&self) -> f64 {
        self.samples.first().map_or(0.0, |s| s.t)
    }

    /// Last sample time, s since epoch.
    pub fn end(&self) -> f64 {
        self.samples.last().map_or(0.0, |s| s.t)
    }

    /// Duration, s.
    pub fn duration(&self) -> f64 {
        self.end() - self.start()
    }

    /// Converts a time offset of another trajectory (with epoch `other_epoch`) into this
    /// trajectory's time base, exactly to the nanosecond.
    pub fn rebase_time(&self, other_epoch: Timestamp, t_other: f64) -> f64 {
        other_epoch.secs_since(self.epoch) + t_other
    }

    /// The same trajectory with its epoch moved to `epoch` (sample times shifted so that
    /// absolute times are unchanged).
    pub fn with_epoch(mut self, epoch: Timestamp) -> Self {
        let shift = self.epoch.secs_since(epoch);
        for s in &mut self.samples {
            s.t += shift;
        }
        self.epoch = epoch;
        self
    }

    /// The same samples counted from another `epoch` (sample times unchanged, so every
    /// absolute time moves by `epoch − self.epoch()`): a file whose time origin is given
    /// separately.
    ///
    /// ```
    /// use sttrack::{Timestamp, trajectory::{Sample, Trajectory}};
    /// let t = Trajectory::new(Timestamp(0), vec![Sample::new(0.0, 0.0, 0.0, 1.0, 0.0), Sample::new(1.0, 1.0, 0.0, 1.0, 0.0)]).unwrap();
    /// let moved = t.clone().with_origin(Timestamp(2_000_000_000));
    /// assert_eq!((moved.epoch(), moved.samples()), (Timestamp(2_000_000_000), t.samples()));
    /// ```
    #[must_use]
    pub fn with_origin(mut self, epoch: Timestamp) -> Self {
        self.epoch = epoch;
        self
    }

    /// The state at time `t` (s since epoch); an error outside the span.
    pub fn state_at(&self, t: f64) -> Result<State, TrajectoryError> {
        self.state_at_with(t, OutOfSpan::Error)
    }

    /// The state at time `t`, with an explicit policy outside the span.
    pub fn state_at_with(&self, t: f64, policy: OutOfSpan) -> Result<State, TrajectoryError> {
        let i = self.segment_index(t, policy)?;
        Ok(self.interpolate(i, t, policy))
    }

    /// A cursor for evaluating at (mostly) increasing times in amortised O(1).
    pub fn cursor(&self) -> Cursor<'_> {
        Cursor {
            traj: self,
            index: 0,
        }
    }

    /// Index `i` of the segment `[t_i, t_{i+1}]` holding `t`.
    fn segment_index(&self, t: f64, policy: OutOfSpan) -> Result<usize, TrajectoryError> {
        let (start, end) = (self.start(), self.end());
        if !(t >= start && t <= end) {
            if policy == OutOfSpan::Error || t.is_nan() {
                return Err(TrajectoryError::OutOfSpan { t, start, end });
            }
            return Ok(if t < start { 0 } else { self.samples.len() - 2 });
        }
        let p = self.samples.partition_point(|s| s.t <= t);
        Ok(p.saturating_sub(1).min(self.samples.len() - 2))
    }

    fn interpolate(&self, i: usize, t: f64, policy: OutOfSpan) -> State {
        let a = &self.samples[i];
        let b = &self.samples[i + 1];
        if policy == OutOfSpan::Clamp && (t < a.t || t > b.t) {
            let p = if t < a.t { a } else { b };
            let (sh, ch) = p.heading.sin_cos();
            return State {
                t,
                x: p.x,
                y: p.y,
                v: p.v,
                heading: p.heading,
                vx: p.v * ch,
                vy: p.v * sh,
                accel: p.accel,
                curvature: p.curvature,
                s: p.s,
            };
        }
        let h = b.t - a.t;
        let u = ((t - a.t) / h).clamp(0.0, 1.0);
        let lin = |p: f64, q: f64| p + (q - p) * u;
        let opt = |p: Option<f64>, q: Option<f64>| match (p, q) {
            (Some(p), Some(q)) => Some(lin(p, q)),
            _ => None,
        };
        let heading = lerp_angle(a.heading, b.heading, u);
        let v = lin(a.v, b.v);
        let (x, y, vx, vy) = if self.has_velocity {
            let [m0x, m0y] = self.velocity[i];
            let [m1x, m1y] = self.velocity[i + 1];
            let u2 = u * u;
            let u3 = u2 * u;
            let h00 = 2.0 * u3 - 3.0 * u2 + 1.0;
            let h10 = u3 - 2.0 * u2 + u;
            let h01 = -2.0 * u3 + 3.0 * u2;
            let h11 = u3 - u2;
            // derivatives with respect to u
            let d00 = 6.0 * u2 - 6.0 * u;
            let d10 = 3.0 * u2 - 4.0 * u + 1.0;
            let d01 = -d00;
            let d11 = 3.0 * u2 - 2.0 * u;
            let x = h00 * a.x + h10 * h * m0x + h01 * b.x + h11 * h * m1x;
            let y = h00 * a.y + h10 * h * m0y + h01 * b.y + h11 * h * m1y;
            let vx = (d00 * a.x + d01 * b.x) / h + d10 * m0x + d11 * m1x;
            let vy = (d00 * a.y + d01 * b.y) / h + d10 * m0y + d11 * m1y;
            (x, y, vx, vy)
        } else {
            (
                lin(a.x, b.x),
                lin(a.y, b.y),
                (b.x - a.x) / h,
                (b.y - a.y) / h,
            )
        };
        State {
            t,
            x,
            y,
            v,
            heading: wrap_pi(heading),
            vx,
            vy,
            accel: opt(a.accel, b.accel),
            curvature: opt(a.curvature, b.curvature),
            s: opt(a.s, b.s),
        }
    }

    /// Cumulative path length at each sample (chord lengths summed), m.
    pub fn cumulative_length(&self) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.samples.len());
        let mut acc = 0.0;
        let mut prev: Option<&Sample> = None;
        for s in &self.samples {
            if let Some(p) = prev {
                acc += (s.x - p.x).hypot(s.y - p.y);
            }
            out.push(acc);
            prev = Some(s);
        }
        out
    }
}

/// A warm-started evaluator over one trajectory: queries at non-decreasing times cost O(1)
/// amortised; a jump backwards falls back to binary search.
#[derive(Debug, Clone)]
pub struct Cursor<'a> {
    traj: &'a Trajectory,
    index: usize,
}

impl Cursor<'_> {
    /// The state at time `t` (s since the trajectory's epoch).
    pub fn state_at(&mut self, t: f64, policy: OutOfSpan) -> Result<State, TrajectoryError> {
        let s = &self.traj.samples;
        let n = s.len();
        let (start, end) = (self.traj.start(), self.traj.end());
        if !(t >= start && t <= end) {
            return self.traj.state_at_with(t, policy);
        }
        let mut i = self.index.min(n - 2);
        if s[i].t > t {
            i = self.traj.segment_index(t, policy)?;
        } else {
            let mut steps = 0;
            while i + 2 < n && s[i + 1].t <= t {
                i += 1;
                steps += 1;
                if steps > 16 {
                    i = self.traj.segment_index(t, policy)?;
                    break;
                }
            }
        }
        self.index = i;
        Ok(self.traj.interpolate(i, t, policy))
    }
}

fn validate(samples: &[Sample]) -> Result<(), TrajectoryError> {
    if samples.len() < 2 {
        return Err(TrajectoryError::TooFewSamples(samples.len()));
    }
    let mut prev_t: Option<f64> = None;
    for (index, s) in samples.iter().enumerate() {
        let fields = [
            (Field::T, Some(s.t)),
            (Field::X, Some(s.x)),
            (Field::Y, Some(s.y)),
            (Field::V, Some(s.v)),
            (Field::Heading, Some(s.heading)),
            (Field::Accel, s.accel),
            (Field::Curvature, s.curvature),
            (Field::S, s.s),
        ];
        for (field, value) in fields {
            if let Some(value) = value
                && !value.is_finite()
            {
                return Err(TrajectoryError::NotFinite {
                    index,
                    field,
                    value,
                });
            }
        }
        if let Some(previous) = prev_t
            && s.t <= previous
        {
            return Err(TrajectoryError::TimeNotIncreasing {
                index,
                t: s.t,
                previous,
            });
        }
        prev_t = Some(s.t);
    }
    Ok(())
}

/// Replaces `None` headings by the nearest known one (earlier first, then later).
fn fill_headings(h: &mut [Option<f64>]) {
    let mut last = None;
    for v in h.iter_mut() {
        if v.is_some() {
            last = *v;
        } else {
            *v = last;
        }
    }
    let mut next = None;
    for v in h.iter_mut().rev() {
        if v.is_some() {
            next = *v;
        } else {
            *v = next;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn line(v: f64, heading: f64, n: usize, dt: f64) -> Trajectory {
        let (sh, ch) = heading.sin_cos();
        let samples = (0..n)
            .map(|k| {
                let t = crate::time::step_time(k, dt);
                Sample::new(t, v * t * ch, v * t * sh, v, heading)
            })
            .collect();
        Trajectory::new(Timestamp(0), samples).unwrap()
    }

    #[test]
    fn validation_names_sample_and_field() {
        let mut s = vec![
            Sample::new(0.0, 0.0, 0.0, 1.0, 0.0),
            Sample::new(1.0, 1.0, 0.0, 1.0, 0.0),
        ];
        s[1].y = f64::NAN;
        let e = Trajectory::new(Timestamp(0), s.clone()).unwrap_err();
        assert_eq!(e.to_string(), "sample 1: y is not finite (NaN)");
        s[1].y = 0.0;
        s[1].t = 0.0;
        assert!(matches!(
            Trajectory::new(Timestamp(0), s).unwrap_err(),
            TrajectoryError::TimeNotIncreasing { index: 1, .. }
        ));
        assert_eq!(
            Trajectory::new(Timestamp(0), vec![]).unwrap_err(),
            TrajectoryError::TooFewSamples(0)
        );
    }

    #[test]
    fn hermite_exact_on_constant_velocity() {
        let tr = line(10.0, 0.7, 11, 0.1);
        let st = tr.state_at(0.537).unwrap();
        assert_relative_eq!(st.x, 5.37 * 0.7f64.cos(), epsilon = 1e-12);
        assert_relative_eq!(st.y, 5.37 * 0.7f64.sin(), epsilon = 1e-12);
        assert_relative_eq!(st.vx.hypot(st.vy), 10.0, epsilon = 1e-12);
        assert!(tr.state_at(1.0001).is_err());
        let c = tr.state_at_with(2.0, OutOfSpan::Clamp).unwrap();
        assert_relative_eq!(c.x, 10.0 * 0.7f64.cos(), epsilon = 1e-12);
    }

    #[test]
    fn hermite_on_circle_is_close() {
        // unit speed on a circle of radius 10, sampled every 0.5 s
        let r = 10.0;
        let samples: Vec<Sample> = (0..40)
            .map(|k| {
                let t = crate::time::step_time(k, 0.5);
                let a = t / r;
                Sample::new(t, r * a.sin(), r * (1.0 - a.cos()), 1.0, a)
            })
            .collect();
        let tr = Trajectory::new(Timestamp(0), samples).unwrap();
        let st = tr.state_at(3.3).unwrap();
        let a = 0.33f64;
        // Hermite error is O(h^4): (0.5)^4 / (384 r^3)·... well under a millimetre
        assert!((st.x - r * a.sin()).abs() < 1e-5);
        assert!((st.y - r * (1.0 - a.cos())).abs() < 1e-5);
        assert_relative_eq!(st.heading, 0.33, epsilon = 1e-12);
    }

    #[test]
    fn heading_takes_short_way() {
        let s = vec![
            Sample::new(0.0, 0.0, 0.0, 1.0, 3.1),
            Sample::new(1.0, -1.0, 0.0, 1.0, -3.1),
        ];
        let tr = Trajectory::new(Timestamp(0), s).unwrap();
        let h = tr.state_at(0.5).unwrap().heading;
        assert_relative_eq!(h.abs(), std::f64::consts::PI, epsilon = 1e-12);
    }

    #[test]
    fn from_positions_derives_speed_and_heading() {
        let s: Vec<Sample> = (0..5)
            .map(|k| Sample::new(f64::from(k), 0.0, 2.0 * f64::from(k), 0.0, 0.0))
            .collect();
        let tr = Trajectory::from_positions(Timestamp(0), s).unwrap();
        assert!(!tr.has_velocity());
        for s in tr.samples() {
            assert_relative_eq!(s.v, 2.0);
            assert_relative_eq!(s.heading, std::f64::consts::FRAC_PI_2);
        }
        let st = tr.state_at(1.25).unwrap();
        assert_relative_eq!(st.y, 2.5);
    }

    #[test]
    fn cursor_matches_binary_search() {
        let tr = line(3.0, -0.2, 200, 0.05);
        let mut c = tr.cursor();
        for k in 0..500 {
            let t = f64::from(k) * 0.0199;
            let a = c.state_at(t, OutOfSpan::Error).unwrap();
            let b = tr.state_at(t).unwrap();
            assert_eq!(a, b);
        }
        // backwards jump
        assert_eq!(
            c.state_at(0.3, OutOfSpan::Error).unwrap(),
            tr.state_at(0.3).unwrap()
        );
    }

    #[test]
    fn rebase_is_exact() {
        let tr = line(1.0, 0.0, 3, 1.0);
        let tr =
            Trajectory::new(Timestamp(1_496_957_374_614_000_000), tr.samples().to_vec()).unwrap();
        let t = tr.rebase_time(Timestamp(1_496_957_374_624_600_000), 0.5);
        assert_eq!(t, 0.0106 + 0.5);
    }
}
