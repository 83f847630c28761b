//! Summary statistics of a judged run.

use crate::judgement::{Deviation, LateralClass, LongitudinalClass};
use serde::{Deserialize, Serialize};

/// Statistics of one error series (values in the error's unit).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// Number of defined values.
    pub count: usize,
    /// Minimum (most negative).
    pub min: f64,
    /// Maximum.
    pub max: f64,
    /// Arithmetic mean.
    pub mean: f64,
    /// Root mean square.
    pub rms: f64,
    /// 95th percentile of the absolute value (linear interpolation between order statistics).
    pub p95_abs: f64,
    /// Maximum absolute value.
    pub max_abs: f64,
}

impl Stats {
    /// Statistics of the finite values; `None` when there is none.
    ///
    /// ```
    /// let s = sttrack::metrics::Stats::from_values([1.0, -3.0, 2.0]).unwrap();
    /// assert_eq!((s.min, s.max, s.max_abs, s.count), (-3.0, 2.0, 3.0, 3));
    /// assert_eq!(s.mean, 0.0);
    /// ```
    pub fn from_values(values: impl IntoIterator<Item = f64>) -> Option<Self> {
        let values = values.into_iter();
        // one allocation of the largest size the input can have (no regrowing for 10⁶ values)
        let (lower, upper) = values.size_hint();
        let mut acc = StatsAccumulator::with_capacity(upper.unwrap_or(lower));
        for v in values {
            acc.push(v);
        }
        acc.finish()
    }
}

/// [`Stats`] built one value at a time, so that several series can be gathered in one pass
/// over their records (the summary of 10⁶ judged samples reads them once, not once per error).
/// Non-finite values are skipped. The result equals [`Stats::from_values`] of the same values
/// bit for bit.
#[derive(Debug, Clone, Default)]
pub struct StatsAccumulator {
    abs: Vec<f64>,
    min: f64,
    max: f64,
    sum: f64,
    sum2: f64,
}

impl StatsAccumulator {
    /// An empty accumulator with room for `capacity` values.
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            abs: Vec::with_capacity(capacity),
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            sum: 0.0,
            sum2: 0.0,
        }
    }

    /// Adds one value (skipped unless finite).
    #[inline]
    pub fn push(&mut self, v: f64) {
        if v.is_finite() {
            self.min = self.min.min(v);
            self.max = self.max.max(v);
            self.sum += v;
            self.sum2 += v * v;
            self.abs.push(v.abs());
        }
    }

    /// The statistics of the values pushed; `None` when there is none.
    pub fn finish(mut self) -> Option<Stats> {
        let count = self.abs.len();
        if count == 0 {
            return None;
        }
        #[allow(clippy::cast_precision_loss)]
        let n = count as f64;
        Some(Stats {
            count,
            min: self.min,
            max: self.max,
            mean: self.sum / n,
            rms: (self.sum2 / n).sqrt(),
            p95_abs: quantile(&mut self.abs, 0.95),
            max_abs: self.min.abs().max(self.max.abs()),
        })
    }
}

/// The `q`-quantile (0 ≤ q ≤ 1) of finite values by linear interpolation between order
/// statistics (Hyndman–Fan type 7, as numpy's default); reorders `values`. `NaN` for an empty slice.
pub fn quantile(values: &mut [f64], q: f64) -> f64 {
    let n = values.len();
    if n == 0 {
        return f64::NAN;
    }
    #[allow(clippy::cast_precision_loss)]
    let h = (n - 1) as f64 * q.clamp(0.0, 1.0);
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let lo = h.floor() as usize;
    let (_, &mut a, rest) = values.select_nth_unstable_by(lo, f64::total_cmp);
    let b = rest.iter().copied().min_by(f64::total_cmp).unwrap_or(a);
    #[allow(clippy::cast_precision_loss)]
    let frac = h - lo as f64;
    a + (b - a) * frac
}

/// Counts and time shares of a set of classes.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ClassShares {
    /// Samples in the class.
    pub count: usize,
    /// Time in the class, s (each sample stands for half the interval to each neighbour).
    pub time_s: f64,
    /// Share of the evaluated time, 0..1.
    pub share: f64,
}

/// Judged samples left out of the series that are not defined everywhere (see
/// [`crate::judgement`]): each count is the samples minus that series' `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct LeftOut {
    /// Without `lead_lag_time`: the target slower than `min_speed_mps` at that instant.
    pub lead_lag_time: usize,
    /// Without `cross_track`: the actual position before the target path's first point or
    /// beyond its last.
    pub cross_track: usize,
    /// Without `arrival_time_error`: outside the path's span as for `cross_track`, or the
    /// target passed the foot point slower than `min_speed_mps` (it stood there).
    pub arrival_time_error: usize,
}

/// Summary of a judged run: statistics of every error and the class shares.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Evaluated samples.
    pub samples: usize,
    /// Evaluated samples left out of the lead–lag time, cross-track and arrival-time series
    /// (where those are not defined). Absent from summaries written before it (read as 0).
    #[serde(default)]
    pub left_out: LeftOut,
    /// Evaluated duration, s.
    pub duration_s: f64,
    /// Lead–lag Δp, m.
    pub lead_lag: Option<Stats>,
    /// Lateral Δn, m.
    pub lateral: Option<Stats>,
    /// Speed error, m/s.
    pub speed_error: Option<Stats>,
    /// Heading error, rad.
    pub heading_error: Option<Stats>,
    /// Lead–lag as time, s.
    pub lead_lag_time: Option<Stats>,
    /// Cross-track error, m.
    pub cross_track: Option<Stats>,
    /// Arrival-time error, s (positive late).
    pub arrival_time_error: Option<Stats>,
    /// Lead beyond the threshold.
    pub lead: ClassShares,
    /// Lag beyond the threshold.
    pub lag: ClassShares,
    /// Within ±threshold.
    pub on_time: ClassShares,
    /// Left beyond the lateral threshold.
    pub left: ClassShares,
    /// Right beyond the lateral threshold.
    pub right: ClassShares,
    /// Within ±lateral threshold.
    pub on_line: ClassShares,
}

impl Summary {
    /// Summarises deviations given in time order.
    pub fn from_deviations(d: &[Deviation]) -> Self {
        let n = d.len();
        let weight = |i: usize| -> f64 {
            let prev = if i > 0 { d[i - 1].t } else { d[i].t };
            let next = if i + 1 < n { d[i + 1].t } else { d[i].t };
            0.5 * (next - prev)
        };
        let mut lon = [ClassShares::default(); 3];
        let mut lat = [ClassShares::default(); 3];
        for (i, dev) in d.iter().enumerate() {
            let w = weight(i);
            let li = match dev.longitudinal {
                LongitudinalClass::Lead => 0,
                LongitudinalClass::Lag => 1,
                LongitudinalClass::OnTime => 2,
            };
            let ri = match dev.lateral_class {
                LateralClass::Left => 0,
                LateralClass::Right => 1,
                LateralClass::OnLine => 2,
            };
            lon[li].count += 1;
            lon[li].time_s += w;
            lat[ri].count += 1;
            lat[ri].time_s += w;
        }
        let duration_s = match (d.first(), d.last()) {
            (Some(a), Some(b)) => b.t - a.t,
            _ => 0.0,
        };
        let total_w: f64 = lon.iter().map(|c| c.time_s).sum();
        for c in lon.iter_mut().chain(lat.iter_mut()) {
            c.share = if total_w > 0.0 {
                (c.time_s / total_w).clamp(0.0, 1.0)
            } else if n > 0 {
                #[allow(clippy::cast_precision_loss)]
                let s = c.count as f64 / n as f64;
                s
            } else {
                0.0
            };
        }
        // the seven series in one pass over the records
        let mut acc: [StatsAccumulator; 7] =
            std::array::from_fn(|_| StatsAccumulator::with_capacity(n));
        for dev in d {
            let values = [
                Some(dev.lead_lag),
                Some(dev.lateral),
                Some(dev.speed_error),
                Some(dev.heading_error),
                dev.lead_lag_time,
                dev.cross_track,
                dev.arrival_time_error,
            ];
            for (a, v) in acc.iter_mut().zip(values) {
                if let Some(v) = v {
                    a.push(v);
                }
            }
        }
        let [
            lead_lag,
            lateral,
            speed_error,
            heading_error,
            lead_lag_time,
            cross_track,
            arrival_time_error,
        ] = acc.map(StatsAccumulator::finish);
        let missing = |s: &Option<Stats>| n - s.map_or(0, |s| s.count);
        Self {
            samples: n,
            left_out: LeftOut {
                lead_lag_time: missing(&lead_lag_time),
                cross_track: missing(&cross_track),
                arrival_time_error: missing(&arrival_time_error),
            },
            duration_s,
            lead_lag,
            lateral,
            speed_error,
            heading_error,
            lead_lag_time,
            cross_track,
            arrival_time_error,
            lead: lon[0],
            lag: lon[1],
            on_time: lon[2],
            left: lat[0],
            right: lat[1],
            on_line: lat[2],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantile_type7() {
        let mut v: Vec<f64> = (1..=20).map(f64::from).collect();
        // numpy.percentile(range(1,21), 95) = 19.05
        assert!((quantile(&mut v, 0.95) - 19.05).abs() < 1e-12);
        assert_eq!(quantile(&mut [4.0], 0.95), 4.0);
        assert!(quantile(&mut [], 0.5).is_nan());
    }

    #[test]
    fn stats_rms() {
        let s = Stats::from_values([3.0, -4.0, f64::NAN]).unwrap();
        assert_eq!(s.count, 2);
        assert!((s.rms - (12.5f64).sqrt()).abs() < 1e-12);
        assert_eq!(s.max_abs, 4.0);
        assert!(Stats::from_values([]).is_none());
    }

    /// The one-pass summary against a hand-worked case: three records 1 s apart, one
    /// without the optional errors.
    #[test]
    fn summary_of_three_records() {
        let rec = |t: f64, lead_lag: f64, lateral: f64, opt: Option<f64>| Deviation {
            t,
            x_target: 0.0,
            y_target: 0.0,
            x: 0.0,
            y: 0.0,
            lead_lag,
            lateral,
            speed_error: -lateral,
            heading_error: 0.0,
            lead_lag_time: opt,
            cross_track: opt.map(|v| 2.0 * v),
            arrival_time_error: None,
            longitudinal: if lead_lag > 0.5 {
                LongitudinalClass::Lead
            } else {
                LongitudinalClass::OnTime
            },
            lateral_class: LateralClass::OnLine,
        };
        let d = [
            rec(0.0, 1.0, 0.1, Some(0.05)),
            rec(1.0, -0.2, -0.3, None),
            rec(2.0, 0.3, 0.2, Some(-0.1)),
        ];
        let s = Summary::from_deviations(&d);
        let ll = s.lead_lag.unwrap();
        assert_eq!((ll.count, ll.min, ll.max, ll.max_abs), (3, -0.2, 1.0, 1.0));
        assert!((ll.mean - 1.1 / 3.0).abs() < 1e-15);
        assert!((ll.rms - (1.13f64 / 3.0).sqrt()).abs() < 1e-15);
        // |Δp| sorted 0.2, 0.3, 1.0: type 7 at h = 2·0.95 = 1.9 → 0.3 + 0.9·0.7
        assert!((ll.p95_abs - 0.93).abs() < 1e-12);
        let sp = s.speed_error.unwrap();
        assert_eq!((sp.min, sp.max), (-0.2, 0.3));
        let lt = s.lead_lag_time.unwrap();
        assert_eq!((lt.count, lt.min, lt.max), (2, -0.1, 0.05));
        assert_eq!(s.cross_track.unwrap().max_abs, 0.2);
        assert!(s.arrival_time_error.is_none());
        // the second record has no lead–lag time or cross-track, no record an arrival time
        let left = LeftOut {
            lead_lag_time: 1,
            cross_track: 1,
            arrival_time_error: 3,
        };
        assert_eq!(s.left_out, left);
        // time shares: the first record stands for 0.5 s of 2 s
        assert_eq!((s.lead.count, s.lead.time_s, s.lead.share), (1, 0.5, 0.25));
        assert_eq!((s.samples, s.duration_s), (3, 2.0));
    }
}
