//! Safety profiles of the [`Coordinator`](super::Coordinator)'s slots: the following guard's
//! braking, the hold of a ramp vehicle without a safe slot, the highest merge speed a ramp
//! vehicle can still reach, and the lane-end prediction of vehicles nobody plans.
//!
//! Pure closed-form kinematics on [`JerkProfile`]s (piecewise constant jerk).

use super::{
    JerkProfile, JerkSegment, LaneTrack, MergeError, ProfileState, SpacingRule, SpeedChange,
};
use super::{TrackSample, taper_offset};

/// Settings of the following guard.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuardSettings {
    /// Deceleration the guard brakes with, m/s² (positive). Must be within the plant's limits;
    /// 3–4 m/s² is firm but not an emergency stop. Default 4.
    pub brake_mps2: f64,
    /// Jerk of the guard's braking, m/s³ (positive). 5–10 reaches the deceleration within
    /// about half a second. Default 10.
    pub jerk_mps3: f64,
    /// Hardest deceleration the guard may ask when `brake_mps2` would not stop the vehicle
    /// behind a leader that itself brakes with `brake_mps2` ([`guard_decel_mps2`]), m/s²
    /// (positive, at least `brake_mps2`). Keep it a little inside the vehicle's own braking
    /// limit so the controller still has authority. Default 5.5 (the default car brakes at 6).
    pub emergency_mps2: f64,
}

impl Default for GuardSettings {
    fn default() -> Self {
        Self {
            brake_mps2: 4.0,
            jerk_mps3: 10.0,
            emergency_mps2: 5.5,
        }
    }
}

/// The deceleration the guard brakes a vehicle at `v_mps` with, m/s²: the settings'
/// `brake_mps2`, or more (up to `emergency_mps2`) when that would not stop it 1 m behind where
/// the leader stops if the leader brakes with `brake_mps2` from now, after the guard's
/// response time [`GUARD_RESPONSE_S`]: the stop needs `v² / (2 (gap − 1 − v ρ + v_l² / 2b))`,
/// asked for with a fifth in reserve.
///
/// ```
/// use sttrack::merging::{GuardSettings, LeaderGap, guard_decel_mps2};
/// let g = GuardSettings::default();
/// // 17 m/s, 23.8 m behind a leader at 13.6 m/s: room 23.8 − 1 − 8.5 + 23.12 = 37.42 m,
/// // 289 / 74.84 = 3.86 m/s², × 1.2 = 4.63 m/s²
/// let a = guard_decel_mps2(&g, 17.0, &LeaderGap { gap_m: 23.8, v_mps: 13.6 });
/// let room = 23.8 - 1.0 - 17.0 * 0.5 + 13.6f64.powi(2) / 8.0;
/// assert!((a - 1.2 * 289.0 / (2.0 * room)).abs() < 1e-12);
/// // at 19 m/s the same gap would need 5.95 m/s²: the emergency 5.5
/// assert_eq!(guard_decel_mps2(&g, 19.0, &LeaderGap { gap_m: 23.8, v_mps: 13.6 }), 5.5);
/// // plenty of room: the ordinary braking
/// assert_eq!(guard_decel_mps2(&g, 19.0, &LeaderGap { gap_m: 80.0, v_mps: 13.6 }), 4.0);
/// ```
pub fn guard_decel_mps2(guard: &GuardSettings, v_mps: f64, leader: &LeaderGap) -> f64 {
    let b = guard.brake_mps2;
    let hardest = guard.emergency_mps2.max(b);
    let v = v_mps.max(0.0);
    let vl = leader.v_mps.max(0.0);
    let room = leader.gap_m - 1.0 - v * GUARD_RESPONSE_S + vl * vl / (2.0 * b);
    if room <= 0.0 {
        return hardest;
    }
    (1.2 * v * v / (2.0 * room)).clamp(b, hardest)
}

/// The vehicle ahead of a guarded vehicle in its lane, as observed (or predicted).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeaderGap {
    /// Gap from the leader's rear to the guarded vehicle's front, m.
    pub gap_m: f64,
    /// Leader's speed, m/s.
    pub v_mps: f64,
}

/// Response time of the guard, s: one co-simulation step (0.05 s), the vehicle's acceleration
/// delay and lag (0.05 s + 0.3 s for the default car) and a margin. With 0.3 s, queued
/// connected vehicles at 2–6 m/s ran into a leader braking to a stop in 10-minute
/// co-simulations at 1500–2000 + 400–550 veh/h.
pub const GUARD_RESPONSE_S: f64 = 0.5;

/// The gap the guard keeps, m: the larger of the spacing rule's gap `spacing_m(v, v_l)` and
/// the kinematic one, `2 m + v·ρ + (v² − v_l²)₊ / (2 · ¾ b)` (ρ = [`GUARD_RESPONSE_S`], `b` the
/// guard's deceleration, a quarter of it kept in reserve): enough room to come down to the
/// leader's speed braking at ¾ b.
///
/// ```
/// use sttrack::merging::{GuardSettings, SpacingRule, guard_gap_m};
/// let rule = SpacingRule::TimeGap { time_gap_s: 1.0, standstill_m: 2.0 };
/// let g = GuardSettings::default(); // 4 m/s²
/// // 25 behind 20 m/s: spacing 27 m; kinematic 2 + 12.5 + 225 / 6 = 52 m
/// assert!((guard_gap_m(&rule, &g, 25.0, 20.0) - 52.0).abs() < 1e-12);
/// assert!((guard_gap_m(&rule, &g, 20.0, 20.0) - 22.0).abs() < 1e-12);
/// ```
pub fn guard_gap_m(
    rule: &SpacingRule,
    guard: &GuardSettings,
    v_mps: f64,
    v_leader_mps: f64,
) -> f64 {
    let v = v_mps.max(0.0);
    let vl = v_leader_mps.max(0.0);
    let kinematic =
        2.0 + v * GUARD_RESPONSE_S + (v * v - vl * vl).max(0.0) / (1.5 * guard.brake_mps2);
    rule.spacing_m(v, vl).max(kinematic)
}

/// The speed the guard brakes to, m/s, or `None` when the gap is at least [`guard_gap_m`]:
/// below it the target is the leader's speed scaled by the share of that gap that is left,
/// `v_l · gap / required` (so the gap opens again), 0 at or below a zero gap.
///
/// ```
/// use sttrack::merging::{GuardSettings, LeaderGap, SpacingRule, guard_speed};
/// let rule = SpacingRule::TimeGap { time_gap_s: 1.0, standstill_m: 2.0 };
/// let g = GuardSettings::default();
/// // 25 m/s behind a 20 m/s leader 26 m ahead: required 52 m, half of it left → 10 m/s
/// let v = guard_speed(&rule, &g, 25.0, &LeaderGap { gap_m: 26.0, v_mps: 20.0 }).unwrap();
/// assert!((v - 10.0).abs() < 1e-12);
/// assert!(guard_speed(&rule, &g, 25.0, &LeaderGap { gap_m: 52.0, v_mps: 20.0 }).is_none());
/// ```
pub fn guard_speed(
    rule: &SpacingRule,
    guard: &GuardSettings,
    v_mps: f64,
    leader: &LeaderGap,
) -> Option<f64> {
    let required = guard_gap_m(rule, guard, v_mps, leader.v_mps);
    if leader.gap_m >= required || required <= 0.0 {
        return None;
    }
    Some((leader.v_mps.max(0.0) * leader.gap_m / required).clamp(0.0, leader.v_mps.max(0.0)))
}

/// End speed of braking from `from` with peak deceleration `peak` (jerk `j`): ramp the
/// acceleration to `−peak`, then straight back to 0.
fn end_speed(from: &ProfileState, peak: f64, j: f64) -> f64 {
    let t1 = (from.a + peak).abs() / j;
    let v1 = from.v + 0.5 * (from.a - peak) * t1;
    v1 - peak * peak / (2.0 * j)
}

/// A braking profile from the state `from` (its station, speed and acceleration) to `v_to`
/// (m/s) with deceleration at most `brake_mps2` and jerk `jerk_mps3`: the acceleration is
/// ramped to `−brake`, held, and ramped back to 0 so the speed ends exactly at `v_to`; when the
/// speed change is too small for the full deceleration, the peak is lowered (bisection) so it
/// still ends at `v_to`. Returns `None` when `from.v ≤ v_to` (nothing to brake).
///
/// ```
/// use sttrack::merging::{ProfileState, brake_profile};
/// let from = ProfileState { t: 0.0, s: 0.0, v: 20.0, a: 0.0, j: 0.0 };
/// let p = brake_profile(&from, 10.0, 4.0, 10.0).unwrap();
/// let e = p.state_at(p.end_time());
/// // 0.4 s ramp, 2.1 s at −4 m/s², 0.4 s ramp: 2.9 s, mean speed 15 m/s
/// assert!((p.end_time() - 2.9).abs() < 1e-9 && (e.v - 10.0).abs() < 1e-9);
/// assert!((e.s - 43.5).abs() < 1e-9 && e.a.abs() < 1e-9);
/// ```
pub fn brake_profile(
    from: &ProfileState,
    v_to: f64,
    brake_mps2: f64,
    jerk_mps3: f64,
) -> Option<JerkProfile> {
    if from.v <= v_to || brake_mps2 <= 0.0 || jerk_mps3 <= 0.0 {
        return None;
    }
    let j = jerk_mps3;
    let mut peak = brake_mps2.max(-from.a);
    let mut hold = 0.0;
    if end_speed(from, peak, j) >= v_to {
        hold = (end_speed(from, peak, j) - v_to) / peak;
    } else {
        // lower peak (not below the present deceleration)
        let (mut lo, mut hi) = ((-from.a).max(0.0), peak);
        for _ in 0..60 {
            let m = 0.5 * (lo + hi);
            if end_speed(from, m, j) >= v_to {
                lo = m;
            } else {
                hi = m;
            }
        }
        peak = lo;
    }
    let t1 = (from.a + peak).abs() / j;
    let j1 = if from.a > -peak { -j } else { j };
    // already braking at `peak` and too close to `v_to` for the ramp back at `j`: ramp back
    // faster (the speed never drops below `v_to`)
    let v1 = from.v + 0.5 * (from.a - peak) * t1;
    let j3 = if hold == 0.0 && v1 - peak * peak / (2.0 * j) < v_to && v1 > v_to && peak > 0.0 {
        peak * peak / (2.0 * (v1 - v_to))
    } else {
        j
    };
    Some(JerkProfile {
        t0: from.t,
        s0: from.s,
        v0: from.v,
        a0: from.a,
        segments: vec![
            JerkSegment {
                duration_s: t1,
                jerk_mps3: j1,
            },
            JerkSegment {
                duration_s: hold,
                jerk_mps3: 0.0,
            },
            JerkSegment {
                duration_s: if peak > 0.0 { peak / j3 } else { 0.0 },
                jerk_mps3: j3,
            },
        ],
    })
}

/// The hold of a ramp vehicle without a safe slot: from station `s0` (m) at speed `v0` (m/s)
/// at time `t0` it cruises, then brakes with the S-curve of [`SpeedChange`] (`a_max`, `j_max`)
/// to a stop with its front exactly at `s_stop`; when that stop needs more room than is left
/// it brakes at once with `guard` (and stops a little later).
///
/// ```
/// use sttrack::merging::{GuardSettings, hold_profile};
/// // 14 m/s, 100 m to go, 2 m/s², 1.5 m/s³: the stop takes 8.33 s over 58.33 m, after 2.98 s
/// let p = hold_profile(0.0, 0.0, 14.0, 100.0, 2.0, 1.5, &GuardSettings::default());
/// let e = p.state_at(p.end_time());
/// assert!((e.s - 100.0).abs() < 1e-9 && e.v.abs() < 1e-9);
/// assert!((p.segments[0].duration_s - (100.0 - 7.0 * (7.0 + 4.0 / 3.0)) / 14.0).abs() < 1e-9);
/// ```
pub fn hold_profile(
    t0: f64,
    s0: f64,
    v0: f64,
    s_stop: f64,
    a_max: f64,
    j_max: f64,
    guard: &GuardSettings,
) -> JerkProfile {
    let v0 = v0.max(0.0);
    let stop = SpeedChange::new(v0, 0.0, a_max, j_max);
    let room = s_stop - s0;
    let from = ProfileState {
        t: t0,
        s: s0,
        v: v0,
        a: 0.0,
        j: 0.0,
    };
    if v0 > 0.0
        && stop.distance_m > room
        && let Some(p) = brake_profile(&from, 0.0, guard.brake_mps2, guard.jerk_mps3)
    {
        return p;
    }
    let cruise = if v0 > 0.0 {
        ((room - stop.distance_m) / v0).max(0.0)
    } else {
        0.0
    };
    let mut segments = vec![JerkSegment {
        duration_s: cruise,
        jerk_mps3: 0.0,
    }];
    segments.extend(stop.segments);
    JerkProfile {
        t0,
        s0,
        v0,
        a0: 0.0,
        segments,
    }
}

/// The highest speed, m/s, a vehicle at `v0` (m/s) can reach within `distance_m` (m) with the
/// S-curve of [`SpeedChange`] (`a_max`, `j_max`), found by bisection on the closed-form
/// distance (capped at `v_cap`).
///
/// ```
/// use sttrack::merging::reachable_speed;
/// // from rest over 102 m with 2 m/s², 1.5 m/s³: v²/4 + 2v/3 = 102 → 18.91 m/s
/// let v = reachable_speed(0.0, 102.0, 2.0, 1.5, 40.0);
/// assert!((v - 2.0 * (-2.0 / 3.0 + (4.0_f64 / 9.0 + 102.0).sqrt())).abs() < 1e-6);
/// ```
pub fn reachable_speed(v0: f64, distance_m: f64, a_max: f64, j_max: f64, v_cap: f64) -> f64 {
    let v0 = v0.max(0.0);
    if v_cap <= v0 || distance_m <= 0.0 {
        return v_cap.min(v0);
    }
    if SpeedChange::new(v0, v_cap, a_max, j_max).distance_m <= distance_m {
        return v_cap;
    }
    let (mut lo, mut hi) = (v0, v_cap);
    for _ in 0..80 {
        let m = 0.5 * (lo + hi);
        if SpeedChange::new(v0, m, a_max, j_max).distance_m <= distance_m {
            lo = m;
        } else {
            hi = m;
        }
    }
    lo
}

/// A vehicle's profile sampled every `dt_s` from `t0` to `t1` (s, the last sample at `t1`),
/// lateral offset `n(s)`.
pub fn sample_profile(
    id: &str,
    profile: &JerkProfile,
    t0: f64,
    t1: f64,
    dt_s: f64,
    n: impl Fn(f64) -> f64,
) -> Result<LaneTrack, MergeError> {
    let mut samples = Vec::new();
    let mut k = 0u32;
    loop {
        let t = (t0 + f64::from(k) * dt_s).min(t1);
        let p = profile.state_at(t);
        samples.push(TrackSample {
            t,
            s: p.s,
            n: n(p.s),
            v: p.v.max(0.0),
        });
        if t >= t1 {
            break;
        }
        k += 1;
    }
    LaneTrack::new(id, samples)
}

/// The prediction of a vehicle on the acceleration lane that nobody plans (a human driver or a
/// vehicle left to SUMO): constant speed `v` (m/s) from `s0` (m) at `t0` (s) at lateral offset
/// `n_m`, until its front reaches the lane's end `lane_end_m`, where it stops; sampled every
/// `dt_s` to `t1`.
///
/// ```
/// use sttrack::merging::lane_end_track;
/// let tr = lane_end_track("h", 0.0, 10.0, 0.1, 200.0, 20.0, 300.0, -3.5).unwrap();
/// assert!((tr.at(3.0).unwrap().s - 260.0).abs() < 1e-9);
/// let end = tr.at(10.0).unwrap();
/// assert!((end.s - 300.0).abs() < 1e-9 && end.v == 0.0);
/// ```
#[allow(clippy::too_many_arguments)]
pub fn lane_end_track(
    id: &str,
    t0: f64,
    t1: f64,
    dt_s: f64,
    s0: f64,
    v: f64,
    lane_end_m: f64,
    n_m: f64,
) -> Result<LaneTrack, MergeError> {
    let v = v.max(0.0);
    let mut samples = Vec::new();
    let mut k = 0u32;
    loop {
        let t = (t0 + f64::from(k) * dt_s).min(t1);
        let free = s0 + v * (t - t0);
        let (s, vv) = if free >= lane_end_m {
            (lane_end_m.max(s0), 0.0)
        } else {
            (free, v)
        };
        samples.push(TrackSample {
            t,
            s,
            n: n_m,
            v: vv,
        });
        if t >= t1 {
            break;
        }
        k += 1;
    }
    LaneTrack::new(id, samples)
}

/// Lateral offset of a ramp slot at front station `s` (m): the taper of
/// [`taper_offset`] ending at `merge_station_m`.
pub(crate) fn ramp_offset_at(s: f64, merge_station_m: f64, taper_m: f64, offset_m: f64) -> f64 {
    taper_offset(merge_station_m - s, taper_m, offset_m)[0]
}
