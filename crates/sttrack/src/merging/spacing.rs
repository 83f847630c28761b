//! Spacing rules: the gap a follower needs behind a leader, beyond the tracking errors.

use super::MergeError;
use serde::{Deserialize, Serialize};

/// Parameters of the RSS safe longitudinal distance (Shalev-Shwartz, Shammah, Shashua 2017,
/// "On a Formal Model of Safe and Scalable Self-driving Cars", Definition 1).
///
/// During the response time `ρ` the rear vehicle may still accelerate at up to
/// `accel_max_mps2`; afterwards it brakes with at least `brake_min_mps2` while the front
/// vehicle brakes with at most `brake_max_mps2`.
///
/// | parameter | ad-rss-lib default ([`RssParams::AD_RSS_LIB`]) | connected vehicles ([`RssParams::CONNECTED`]) |
/// |---|---|---|
/// | `response_time_s` ρ | 1.0 s (ego; ad-rss-lib uses 2.0 s for other objects) | 0.3 s (V2X message + actuator latency) |
/// | `accel_max_mps2` | 3.5 m/s² | 1.5 m/s² (plans bound acceleration, vehicles follow them) |
/// | `brake_min_mps2` | 4.0 m/s² | 4.0 m/s² |
/// | `brake_max_mps2` | 8.0 m/s² | 8.0 m/s² |
///
/// Tuning: ρ dominates at highway speed (each 0.1 s costs `0.1·v` plus the growth of the
/// braking term); lowering `brake_min_mps2` or raising `brake_max_mps2` is conservative.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RssParams {
    /// Response time ρ, s.
    pub response_time_s: f64,
    /// Maximum acceleration of the rear vehicle during the response time, m/s².
    pub accel_max_mps2: f64,
    /// Minimum braking the rear vehicle is guaranteed to apply after ρ, m/s² (positive).
    pub brake_min_mps2: f64,
    /// Maximum braking the front vehicle may apply, m/s² (positive).
    pub brake_max_mps2: f64,
}

impl RssParams {
    /// ad-rss-lib's default longitudinal dynamics (`alphaLon`: accelMax 3.5, brakeMin 4,
    /// brakeMax 8 m/s²; response time 1 s).
    pub const AD_RSS_LIB: Self = Self {
        response_time_s: 1.0,
        accel_max_mps2: 3.5,
        brake_min_mps2: 4.0,
        brake_max_mps2: 8.0,
    };

    /// Values suited to connected automated vehicles following centrally assigned plans (our
    /// choice, see the table above).
    pub const CONNECTED: Self = Self {
        response_time_s: 0.3,
        accel_max_mps2: 1.5,
        brake_min_mps2: 4.0,
        brake_max_mps2: 8.0,
    };

    /// The RSS safe longitudinal distance, m, for a rear vehicle at `v_rear` behind a front
    /// vehicle at `v_front` (both m/s, same direction):
    ///
    /// `d = [v_r ρ + ½ a ρ² + (v_r + ρ a)² / (2 b_min) − v_f² / (2 b_max)]₊`
    ///
    /// ```
    /// use sttrack::merging::RssParams;
    /// // 20 m/s both: 20 + 1.75 + 23.5²/8 − 20²/16 = 65.78125 m
    /// let d = RssParams::AD_RSS_LIB.safe_distance_m(20.0, 20.0);
    /// assert!((d - 65.78125).abs() < 1e-12);
    /// ```
    pub fn safe_distance_m(&self, v_rear: f64, v_front: f64) -> f64 {
        let rho = self.response_time_s;
        let a = self.accel_max_mps2;
        let v_after = v_rear + rho * a;
        let d =
            v_rear * rho + 0.5 * a * rho * rho + v_after * v_after / (2.0 * self.brake_min_mps2)
                - v_front * v_front / (2.0 * self.brake_max_mps2);
        d.max(0.0)
    }
}

/// How much longitudinal gap a follower needs behind a leader, on top of the tracking errors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "rule", rename_all = "snake_case")]
pub enum SpacingRule {
    /// `standstill_m + time_gap_s · v_follower`. Typical: 1.0–1.5 s and 2 m for connected
    /// vehicles, 2 s for human drivers.
    TimeGap {
        /// Constant time gap, s.
        time_gap_s: f64,
        /// Gap at standstill, m.
        standstill_m: f64,
    },
    /// The RSS safe longitudinal distance.
    Rss(RssParams),
}

impl std::fmt::Display for SpacingRule {
    /// The rule with its parameters under their scenario keys, for messages:
    /// `time_gap (time_gap_s 1, standstill_m 2)`, `rss (response_time_s 1, accel_max_mps2 3.5,
    /// brake_min_mps2 4, brake_max_mps2 8)`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::TimeGap {
                time_gap_s,
                standstill_m,
            } => write!(
                f,
                "time_gap (time_gap_s {time_gap_s}, standstill_m {standstill_m})"
            ),
            Self::Rss(p) => write!(
                f,
                "rss (response_time_s {}, accel_max_mps2 {}, brake_min_mps2 {}, brake_max_mps2 {})",
                p.response_time_s, p.accel_max_mps2, p.brake_min_mps2, p.brake_max_mps2
            ),
        }
    }
}

impl SpacingRule {
    /// The spacing, m, for a follower at `v_follower` behind a leader at `v_leader` (m/s).
    ///
    /// ```
    /// use sttrack::merging::SpacingRule;
    /// let rule = SpacingRule::TimeGap { time_gap_s: 1.2, standstill_m: 2.0 };
    /// assert!((rule.spacing_m(25.0, 20.0) - 32.0).abs() < 1e-12);
    /// ```
    pub fn spacing_m(&self, v_follower: f64, v_leader: f64) -> f64 {
        match self {
            Self::TimeGap {
                time_gap_s,
                standstill_m,
            } => standstill_m + time_gap_s * v_follower.max(0.0),
            Self::Rss(p) => p.safe_distance_m(v_follower.max(0.0), v_leader.max(0.0)),
        }
    }

    /// Checks the parameters (finite; gaps and response time ≥ 0; braking > 0).
    pub fn validate(&self) -> Result<(), MergeError> {
        let nonneg = |field, value: f64| {
            if value.is_finite() && value >= 0.0 {
                Ok(())
            } else {
                Err(MergeError::InvalidSetting {
                    field,
                    value,
                    expected: "a finite non-negative number",
                })
            }
        };
        let pos = |field, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(MergeError::InvalidSetting {
                    field,
                    value,
                    expected: "a finite positive number",
                })
            }
        };
        match self {
            Self::TimeGap {
                time_gap_s,
                standstill_m,
            } => {
                nonneg("time_gap_s", *time_gap_s)?;
                nonneg("standstill_m", *standstill_m)
            }
            Self::Rss(p) => {
                nonneg("response_time_s", p.response_time_s)?;
                nonneg("accel_max_mps2", p.accel_max_mps2)?;
                pos("brake_min_mps2", p.brake_min_mps2)?;
                pos("brake_max_mps2", p.brake_max_mps2)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rss_matches_published_formula_at_sample_points() {
        let p = RssParams::AD_RSS_LIB;
        // 100 km/h behind 100 km/h: v = 250/9 m/s
        let v = 250.0 / 9.0;
        let expect = v + 1.75 + (v + 3.5) * (v + 3.5) / 8.0 - v * v / 16.0;
        assert!((p.safe_distance_m(v, v) - expect).abs() < 1e-12);
        assert!((expect - 103.589_891_975_308_6).abs() < 1e-9);
        // standstill rear vehicle, fast leader: the formula goes negative → 0
        assert_eq!(p.safe_distance_m(0.0, 30.0), 0.0);
        // rear at 10, front stopped: 10 + 1.75 + 13.5²/8 = 34.53125
        assert!((p.safe_distance_m(10.0, 0.0) - 34.53125).abs() < 1e-12);
        // connected values at 25 m/s both: 7.5 + 0.0675 + 25.45²/8 − 625/16
        let c = RssParams::CONNECTED.safe_distance_m(25.0, 25.0);
        let expect_c = 7.5 + 0.0675 + 25.45 * 25.45 / 8.0 - 625.0 / 16.0;
        assert!((c - expect_c).abs() < 1e-12);
        assert!((c - 49.467_812_5).abs() < 1e-9);
    }

    #[test]
    fn time_gap_uses_follower_speed() {
        let r = SpacingRule::TimeGap {
            time_gap_s: 1.0,
            standstill_m: 2.0,
        };
        assert_eq!(r.spacing_m(20.0, 30.0), 22.0);
        assert_eq!(r.spacing_m(0.0, 30.0), 2.0);
    }

    #[test]
    fn bad_rule_is_rejected() {
        let mut p = RssParams::AD_RSS_LIB;
        p.brake_min_mps2 = 0.0;
        assert!(matches!(
            SpacingRule::Rss(p).validate(),
            Err(MergeError::InvalidSetting {
                field: "brake_min_mps2",
                ..
            })
        ));
    }
}
