//! Jerk-limited longitudinal profiles (piecewise constant jerk, integrated exactly).

use serde::{Deserialize, Serialize};

/// A stretch of constant jerk.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JerkSegment {
    /// Duration, s (≥ 0).
    pub duration_s: f64,
    /// Jerk, m/s³.
    pub jerk_mps3: f64,
}

/// The state of a [`JerkProfile`] at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ProfileState {
    /// Time, s.
    pub t: f64,
    /// Station, m.
    pub s: f64,
    /// Speed, m/s.
    pub v: f64,
    /// Acceleration, m/s².
    pub a: f64,
    /// Jerk, m/s³.
    pub j: f64,
}

/// A speed change from `v_from` to `v_to` within `|a| ≤ a_max` and `|j| ≤ j_max`, as fast as
/// possible: jerk up, hold `a_max` if reached, jerk down (an S-curve). Its velocity is
/// point-symmetric about the midpoint, so the distance is exactly the mean speed times the
/// duration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpeedChange {
    /// The constant-jerk segments (two or three; none for no change).
    pub segments: Vec<JerkSegment>,
    /// Duration, s.
    pub duration_s: f64,
    /// Distance covered, m.
    pub distance_m: f64,
}

impl SpeedChange {
    /// Plans the change (`a_max`, `j_max` positive).
    ///
    /// ```
    /// use sttrack::merging::SpeedChange;
    /// // 20 → 30 m/s with 2 m/s², 1 m/s³: 2 s jerk-up, 3 s at 2 m/s², 2 s jerk-down
    /// let c = SpeedChange::new(20.0, 30.0, 2.0, 1.0);
    /// assert!((c.duration_s - 7.0).abs() < 1e-12);
    /// assert!((c.distance_m - 175.0).abs() < 1e-12);
    /// ```
    pub fn new(v_from: f64, v_to: f64, a_max: f64, j_max: f64) -> Self {
        let dv = (v_to - v_from).abs();
        let sign = if v_to >= v_from { 1.0 } else { -1.0 };
        let segments = if dv == 0.0 {
            Vec::new()
        } else if dv * j_max >= a_max * a_max {
            let tj = a_max / j_max;
            vec![
                JerkSegment {
                    duration_s: tj,
                    jerk_mps3: sign * j_max,
                },
                JerkSegment {
                    duration_s: dv / a_max - tj,
                    jerk_mps3: 0.0,
                },
                JerkSegment {
                    duration_s: tj,
                    jerk_mps3: -sign * j_max,
                },
            ]
        } else {
            let tj = (dv / j_max).sqrt();
            vec![
                JerkSegment {
                    duration_s: tj,
                    jerk_mps3: sign * j_max,
                },
                JerkSegment {
                    duration_s: tj,
                    jerk_mps3: -sign * j_max,
                },
            ]
        };
        let duration_s: f64 = segments.iter().map(|g| g.duration_s).sum();
        Self {
            segments,
            duration_s,
            distance_m: 0.5 * (v_from + v_to) * duration_s,
        }
    }
}

/// A longitudinal profile: initial state and constant-jerk segments. After the last segment the
/// profile continues with its final acceleration held at zero jerk (for a profile ending at zero
/// acceleration: constant speed); before `t0` it reports the initial state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JerkProfile {
    /// Start time, s.
    pub t0: f64,
    /// Initial station, m.
    pub s0: f64,
    /// Initial speed, m/s.
    pub v0: f64,
    /// Initial acceleration, m/s².
    pub a0: f64,
    /// The segments.
    pub segments: Vec<JerkSegment>,
}

impl JerkProfile {
    /// The S-curve of [`SpeedChange`] from `v_from` to `v_to` (m/s, `a_max` m/s², `j_max`
    /// m/s³) starting at time `t0` (s) and station `s0` (m) with zero acceleration, then
    /// constant speed.
    ///
    /// ```
    /// use sttrack::merging::JerkProfile;
    /// // 20 → 30 m/s with 2 m/s², 1 m/s³ from 5 s at 100 m: 7 s over 175 m
    /// let p = JerkProfile::speed_change(5.0, 100.0, 20.0, 30.0, 2.0, 1.0);
    /// let e = p.end_state();
    /// assert!((e.t - 12.0).abs() < 1e-12 && (e.s - 275.0).abs() < 1e-9 && (e.v - 30.0).abs() < 1e-12);
    /// ```
    pub fn speed_change(t0: f64, s0: f64, v_from: f64, v_to: f64, a_max: f64, j_max: f64) -> Self {
        Self {
            t0,
            s0,
            v0: v_from,
            a0: 0.0,
            segments: SpeedChange::new(v_from, v_to, a_max, j_max).segments,
        }
    }

    /// The state at the end of the last segment ([`end_time`](Self::end_time)).
    pub fn end_state(&self) -> ProfileState {
        self.state_at(self.end_time())
    }

    /// Time at the end of the last segment, s.
    pub fn end_time(&self) -> f64 {
        self.t0 + self.segments.iter().map(|g| g.duration_s).sum::<f64>()
    }

    /// The state at `t`, by exact integration (`s += vτ + aτ²/2 + jτ³/6`, ...).
    ///
    /// ```
    /// use sttrack::merging::{JerkProfile, JerkSegment};
    /// let p = JerkProfile { t0: 0.0, s0: 0.0, v0: 10.0, a0: 0.0,
    ///     segments: vec![JerkSegment { duration_s: 2.0, jerk_mps3: 1.5 }] };
    /// let e = p.state_at(2.0);
    /// assert!((e.a - 3.0).abs() < 1e-12 && (e.v - 13.0).abs() < 1e-12);
    /// assert!((e.s - 22.0).abs() < 1e-12); // 10·2 + 1.5·8/6
    /// ```
    pub fn state_at(&self, t: f64) -> ProfileState {
        let (mut s, mut v, mut a) = (self.s0, self.v0, self.a0);
        let mut start = self.t0;
        let mut rest = (t - self.t0).max(0.0);
        for g in &self.segments {
            let tau = rest.min(g.duration_s);
            let j = g.jerk_mps3;
            if rest <= g.duration_s {
                let st = advance(s, v, a, j, tau);
                return ProfileState {
                    t: t.max(self.t0),
                    s: st.0,
                    v: st.1,
                    a: st.2,
                    j,
                };
            }
            (s, v, a) = advance(s, v, a, j, tau);
            rest -= tau;
            start += tau;
        }
        let (s, v, a) = advance(s, v, a, 0.0, rest);
        ProfileState {
            t: start + rest,
            s,
            v,
            a,
            j: 0.0,
        }
    }
}

fn advance(s: f64, v: f64, a: f64, j: f64, tau: f64) -> (f64, f64, f64) {
    (
        s + v * tau + 0.5 * a * tau * tau + j * tau * tau * tau / 6.0,
        v + a * tau + 0.5 * j * tau * tau,
        a + j * tau,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_speed_change_is_triangular_and_exact() {
        // 20 → 19 m/s with a_max 2, j_max 1: dv·j = 1 < 4 → tj = 1 s, peak 1 m/s²
        let c = SpeedChange::new(20.0, 19.0, 2.0, 1.0);
        assert_eq!(c.segments.len(), 2);
        assert!((c.duration_s - 2.0).abs() < 1e-12);
        let p = JerkProfile {
            t0: 5.0,
            s0: 100.0,
            v0: 20.0,
            a0: 0.0,
            segments: c.segments.clone(),
        };
        let mid = p.state_at(6.0);
        assert!((mid.a + 1.0).abs() < 1e-12);
        let end = p.state_at(7.0);
        assert!((end.v - 19.0).abs() < 1e-12 && end.a.abs() < 1e-12);
        assert!((end.s - 100.0 - c.distance_m).abs() < 1e-9);
        assert!((c.distance_m - 39.0).abs() < 1e-12);
        // after the end: constant speed
        let later = p.state_at(9.0);
        assert!((later.s - end.s - 38.0).abs() < 1e-9);
    }
}
