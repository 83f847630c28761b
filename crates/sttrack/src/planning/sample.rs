//! Target trajectories: a planned profile sampled on a path, and recorded drives resampled.

use super::settings::check_non_negative;
use super::{PlanError, PlanSettings, SampleEstimate, Sampling, SpeedProfile};
use crate::road::ReferencePath;
use crate::time::Timestamp;
use crate::trajectory::{Sample, Trajectory};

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

/// A recorded drive resampled and smoothed onto a (fitted) path: each recorded sample is
/// projected onto `path` (sequentially, with the previous station as hint; stations are made
/// non-decreasing), the recorded speed is interpolated onto a 0.5 m station grid over the
/// recorded stretch and smoothed by a centred moving average over `smoothing_m` metres, and
/// the result is time-parameterised exactly on the path like [`plan`] and sampled as
/// `sampling` says. The output keeps the recording's epoch and starts at its first sample
/// time, so it stays comparable with the raw recording. A recording that stops in the
/// middle is [`PlanError::Stalled`] (a station-indexed target cannot wait).
///
/// At most `max_samples` points are held (the 0.5 m grid over the recorded stretch and the
/// samples each, see [`PlanSettings::max_samples`]); beyond it [`PlanError::TooManySamples`].
///
/// Use it when the recording is noisy (GNSS jitter in position and speed) but its path and
/// pace are the target; use the recording as it is when it is already clean.
///
/// ```
/// use sttrack::planning::{resample_recorded, Sampling, DEFAULT_MAX_SAMPLES};
/// use sttrack::road::{Alignment, ElementSpec};
/// use sttrack::{Sample, Timestamp, Trajectory};
/// let road = Alignment::from_elements(0.0, 0.0, 0.0, 0.0, &[ElementSpec::Line { length: 100.0 }])
///     .unwrap();
/// // 1 Hz at 5 m/s, 0.2 m left of the road
/// let rec: Vec<Sample> = (0..=10)
///     .map(|k| Sample::new(f64::from(k), 5.0 * f64::from(k), 0.2, 5.0, 0.0))
///     .collect();
/// let rec = Trajectory::new(Timestamp(0), rec).unwrap();
/// let dt = Sampling::Time { dt: 0.1 };
/// let target = resample_recorded(&rec, &road, 5.0, dt, DEFAULT_MAX_SAMPLES).unwrap();
/// let s = &target.samples()[25]; // t = 2.5 s
/// assert!((s.x - 12.5).abs() < 1e-9 && s.y == 0.0);
/// ```
pub fn resample_recorded(
    recorded: &Trajectory,
    path: &impl ReferencePath,
    smoothing_m: f64,
    sampling: Sampling,
    max_samples: u64,
) -> Result<Trajectory, PlanError> {
    check_non_negative("smoothing_m", smoothing_m)?;
    let mut st: Vec<(f64, f64)> = Vec::with_capacity(recorded.len());
    let mut hint = None;
    let mut last = f64::NEG_INFINITY;
    for (i, smp) in recorded.samples().iter().enumerate() {
        let q = path.project(smp.x, smp.y, hint).ok_or(PlanError::OffPath {
            index: i,
            x: smp.x,
            y: smp.y,
        })?;
        let s = q.pose.s.max(last);
        last = s;
        hint = Some(s);
        st.push((s, smp.v.max(0.0)));
    }
    let (s_first, s_last) = match (st.first(), st.last()) {
        (Some(a), Some(b)) => (a.0, b.0),
        _ => return Err(PlanError::EmptyPath { length: 0.0 }),
    };
    let length = s_last - s_first;
    if length.is_nan() || length <= 0.0 {
        return Err(PlanError::EmptyPath { length });
    }
    SampleEstimate {
        setting: "the recorded target's 0.5 m resampling grid",
        value: 0.5,
        unit: "m",
        extent: length,
        extent_unit: "m",
        what: "grid nodes",
        count: (length / 0.5).ceil().max(1.0) + 1.0,
    }
    .check(max_samples)?;
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let cells = ((length / 0.5).ceil() as usize).max(1);
    let h = length / cells as f64;
    let n = cells + 1;
    // speed at each node: linear in station between recorded samples
    let mut raw = Vec::with_capacity(n);
    let mut j = 0;
    for i in 0..n {
        let s = (s_first + i as f64 * h).min(s_last);
        while j + 2 < st.len() && st[j + 1].0 <= s {
            j += 1;
        }
        let (a, b) = (st[j], st[(j + 1).min(st.len() - 1)]);
        let v = if b.0 > a.0 {
            a.1 + (b.1 - a.1) * ((s - a.0) / (b.0 - a.0)).clamp(0.0, 1.0)
        } else {
            b.1
        };
        raw.push(v);
    }
    // centred moving average (prefix sums), keeping the end speeds
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let half = ((0.5 * smoothing_m / h).round() as usize).min(n / 2);
    let mut v = raw.clone();
    if half > 0 {
        let mut prefix = Vec::with_capacity(n + 1);
        prefix.push(0.0);
        for x in &raw {
            let p = prefix.last().copied().unwrap_or(0.0);
            prefix.push(p + x);
        }
        for (i, vi) in v.iter_mut().enumerate().take(n - 1).skip(1) {
            let k = half.min(i).min(n - 1 - i);
            *vi = (prefix[i + k + 1] - prefix[i - k]) / (2 * k + 1) as f64;
        }
    }
    let profile =
        SpeedProfile::from_node_speeds(s_first, h, length, v)?.with_max_samples(max_samples);
    let out = sample(&profile, path, sampling)?;
    let t0 = recorded.start();
    let shifted: Vec<Sample> = out
        .samples()
        .iter()
        .map(|s| Sample { t: s.t + t0, ..*s })
        .collect();
    Ok(Trajectory::new(recorded.epoch(), shifted)?)
}
