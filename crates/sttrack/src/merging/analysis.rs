//! The merge check: required gaps, margins and surrogate safety measures per vehicle pair.

use super::{LaneTrack, MergeError, SpacingRule, TrackSample, VehicleSpec};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;

/// One vehicle of a merge: id, dimensions and envelope, planned track.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedVehicle {
    /// Unique id (appears in every output).
    pub id: String,
    /// Dimensions and tracking-error envelope.
    pub spec: VehicleSpec,
    /// Planned motion in the merge frame.
    pub track: LaneTrack,
}

/// Where the ramp joins the mainline lane.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MergeGeometry {
    /// Merge station on the mainline lane, m: where the ramp vehicle enters the lane (surrogate
    /// measures — headway, PET, required gap in seconds — are evaluated there).
    pub merge_station_m: f64,
    /// First station of the mainline lane, m.
    pub road_start_m: f64,
    /// Last station of the mainline lane, m.
    pub road_end_m: f64,
}

impl MergeGeometry {
    /// Checks that the merge station lies on the road.
    pub fn validate(&self) -> Result<(), MergeError> {
        let s = self.merge_station_m;
        if s.is_finite() && s >= self.road_start_m && s <= self.road_end_m {
            Ok(())
        } else {
            Err(MergeError::MergeStationOffRoad {
                station_m: s,
                start_m: self.road_start_m,
                end_m: self.road_end_m,
            })
        }
    }
}

/// Which neighbour of the ramp vehicle a pair describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PairSide {
    /// The mainline vehicle ahead leads, the ramp vehicle follows.
    Ahead,
    /// The ramp vehicle leads, the mainline vehicle behind follows.
    Behind,
}

/// The check of one leader–follower pair.
///
/// "At the merge point" means the instant the follower's planned front passes the merge
/// station. Gaps are bumper to bumper (leader's rear minus follower's front); the worst case
/// puts the leader at its maximum lag and the follower at its maximum lead, with planned speeds.
/// Optional values are `None` when undefined: TTC when the follower is not closing in; DRAC when
/// the gap is already closed; headway and PET when a plan does not cover the crossing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairAnalysis {
    /// Ahead or behind the ramp vehicle.
    pub side: PairSide,
    /// Leader id.
    pub leader: String,
    /// Follower id.
    pub follower: String,
    /// Time the follower passes the merge point, s.
    pub merge_time_s: f64,
    /// Leader speed at that time, m/s.
    pub leader_speed_mps: f64,
    /// Follower speed at that time, m/s.
    pub follower_speed_mps: f64,
    /// Spacing-rule distance `spacing(v_follower, v_leader)` at the merge point, m.
    pub spacing_m: f64,
    /// Required gap `lag(leader) + lead(follower) + spacing` at the merge point, m.
    pub required_gap_m: f64,
    /// The required gap as time at the follower's speed, s.
    pub required_gap_s: Option<f64>,
    /// Planned gap at the merge point, m.
    pub planned_gap_m: f64,
    /// Worst-case gap under the envelopes at the merge point, m.
    pub worst_gap_m: f64,
    /// Planned minus required gap at the merge point, m.
    pub margin_m: f64,
    /// Start of the time window in which the lateral bands overlap, s.
    pub window_start_s: f64,
    /// End of that window, s.
    pub window_end_s: f64,
    /// Smallest planned gap over the window, m.
    pub min_gap_m: f64,
    /// Smallest worst-case gap over the window (`min_gap_m − lag(leader) − lead(follower)`), m.
    pub min_worst_gap_m: f64,
    /// Smallest planned-minus-required margin over the window, m.
    pub min_margin_m: f64,
    /// When that smallest margin occurs, s.
    pub min_margin_time_s: f64,
    /// Whether the margin never goes negative over the window.
    pub safe: bool,
    /// The stretches `[from, to]` (s, check-grid instants) in which the margin is negative.
    pub violations_s: Vec<[f64; 2]>,
    /// Planned front-to-front time headway at the merge station, s.
    pub headway_s: Option<f64>,
    /// Worst-case headway (leader late by its lag, follower early by its lead), s.
    pub worst_headway_s: Option<f64>,
    /// Planned post-encroachment time at the merge station (follower's front arrives minus
    /// leader's rear leaves), s.
    pub pet_s: Option<f64>,
    /// Worst-case PET (tube ends instead of the vehicle), s.
    pub worst_pet_s: Option<f64>,
    /// Planned time to collision at the merge point, s.
    pub ttc_s: Option<f64>,
    /// Worst-case time to collision at the merge point, s.
    pub worst_ttc_s: Option<f64>,
    /// Planned deceleration rate to avoid a crash `(v_f − v_l)² / (2 gap)`, m/s².
    pub drac_mps2: Option<f64>,
    /// Worst-case DRAC, m/s².
    pub worst_drac_mps2: Option<f64>,
    /// Lane capacity implied by this pair's required headway, veh/h.
    pub capacity_veh_h: f64,
    /// Lane capacity with perfect tracking (spacing rule only), veh/h.
    pub capacity_no_error_veh_h: f64,
}

/// The check of one merge: the ramp vehicle against its mainline neighbours.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MergeAnalysis {
    /// Ramp vehicle id.
    pub ramp: String,
    /// Merge station, m.
    pub merge_station_m: f64,
    /// When the ramp vehicle's planned front passes the merge station, s.
    pub ramp_merge_time_s: f64,
    /// The pairs (ahead first, then behind; a side is absent without a neighbour there).
    pub pairs: Vec<PairAnalysis>,
    /// Whether every pair is safe.
    pub safe: bool,
    /// Smallest capacity implied over the pairs, veh/h (`None` without pairs).
    pub capacity_veh_h: Option<f64>,
    /// The same with perfect tracking, veh/h.
    pub capacity_no_error_veh_h: Option<f64>,
    /// Capacity the tracking errors cost, veh/h.
    pub capacity_cost_veh_h: Option<f64>,
}

/// Time-to-collision horizon, s: a TTC above it is no conflict and is printed as `–` (a merge
/// at equal speeds closes a 30 m gap at 1e-4 m/s in 300 000 s). Critical TTCs are below
/// 1.5–3 s; the files (`pairs.csv`, `summary.json`) keep the computed value.
pub const TTC_HORIZON_S: f64 = 60.0;

/// Capacity of one lane, veh/h, at speed `v_mps` when each vehicle of length `length_m` keeps
/// `gap_m` to the one ahead: `3600 · v / (length + gap)`.
///
/// ```
/// // 25 m/s, 5 m cars, 45 m gaps: one vehicle every 2 s → 1800 veh/h
/// assert!((sttrack::merging::lane_capacity_veh_h(25.0, 5.0, 45.0) - 1800.0).abs() < 1e-9);
/// ```
pub fn lane_capacity_veh_h(v_mps: f64, length_m: f64, gap_m: f64) -> f64 {
    let d = length_m + gap_m;
    if d > 0.0 { 3600.0 * v_mps / d } else { 0.0 }
}

/// Checks a ramp vehicle's plan against the mainline plans.
///
/// The ramp vehicle's neighbours are the mainline vehicles just ahead and just behind it when
/// it passes the merge station. For each pair the lateral-overlap window is found on a grid of
/// step `dt_s` (plus the merge instant), the gap is compared with the required gap over it, and
/// the surrogate measures are evaluated at the merge point. `dt_s` of 0.05–0.1 s resolves
/// highway merges to centimetres.
///
/// ```
/// use sttrack::merging::*;
/// let spec = VehicleSpec { length_m: 5.0, width_m: 2.0,
///     envelope: Envelope { max_lead_m: 1.0, max_lag_m: 2.0, max_lateral_m: 0.2 } };
/// let main = PlannedVehicle { id: "m1".into(), spec,
///     track: LaneTrack::constant_speed("m1", 0.0, 20.0, 0.1, 260.0, 25.0, 0.0).unwrap() };
/// let ramp = PlannedVehicle { id: "r".into(), spec,
///     track: LaneTrack::constant_speed("r", 0.0, 20.0, 0.1, 200.0, 25.0, 0.0).unwrap() };
/// let geo = MergeGeometry { merge_station_m: 300.0, road_start_m: 0.0, road_end_m: 1000.0 };
/// let rule = SpacingRule::TimeGap { time_gap_s: 1.0, standstill_m: 2.0 };
/// let a = analyze_merge(&ramp, &[main], &geo, &rule, 0.1).unwrap();
/// // gap 60 − 5 = 55 m; required 2 + 1 + (2 + 25) = 30 m; margin 25 m
/// assert!((a.pairs[0].margin_m - 25.0).abs() < 1e-9);
/// assert!(a.safe);
/// ```
pub fn analyze_merge(
    ramp: &PlannedVehicle,
    mainline: &[PlannedVehicle],
    geometry: &MergeGeometry,
    spacing: &SpacingRule,
    dt_s: f64,
) -> Result<MergeAnalysis, MergeError> {
    geometry.validate()?;
    spacing.validate()?;
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(MergeError::InvalidSetting {
            field: "dt_s",
            value: dt_s,
            expected: "a finite positive step",
        });
    }
    let mut ids = BTreeSet::new();
    for v in std::iter::once(ramp).chain(mainline) {
        v.spec.validate(&v.id)?;
        if !ids.insert(v.id.as_str()) {
            return Err(MergeError::DuplicateId(v.id.clone()));
        }
    }
    let s_m = geometry.merge_station_m;
    let no_overlap = || MergeError::NoTimeOverlap {
        ramp: ramp.id.clone(),
        ramp_from_s: ramp.track.start(),
        ramp_to_s: ramp.track.end(),
    };
    if !mainline
        .iter()
        .any(|m| m.track.start() <= ramp.track.end() && m.track.end() >= ramp.track.start())
    {
        return Err(no_overlap());
    }
    let t_rm = crossing(ramp, s_m)?;
    let r_at = ramp.track.at(t_rm).ok_or_else(no_overlap)?;
    // neighbours at the ramp's merge instant
    let mut ahead: Option<(&PlannedVehicle, f64)> = None;
    let mut behind: Option<(&PlannedVehicle, f64)> = None;
    let mut any = false;
    for m in mainline {
        let Some(p) = m.track.at(t_rm) else { continue };
        any = true;
        if p.s >= r_at.s {
            if ahead.is_none_or(|(_, s)| p.s < s) {
                ahead = Some((m, p.s));
            }
        } else if behind.is_none_or(|(_, s)| p.s > s) {
            behind = Some((m, p.s));
        }
    }
    if !any {
        return Err(no_overlap());
    }
    let mut pairs = Vec::new();
    if let Some((m, _)) = ahead {
        pairs.push(analyze_pair(
            PairSide::Ahead,
            m,
            ramp,
            ramp,
            s_m,
            spacing,
            dt_s,
        )?);
    }
    if let Some((m, _)) = behind {
        pairs.push(analyze_pair(
            PairSide::Behind,
            ramp,
            m,
            ramp,
            s_m,
            spacing,
            dt_s,
        )?);
    }
    let safe = pairs.iter().all(|p| p.safe);
    let worst = pairs
        .iter()
        .min_by(|a, b| a.capacity_veh_h.total_cmp(&b.capacity_veh_h));
    Ok(MergeAnalysis {
        ramp: ramp.id.clone(),
        merge_station_m: s_m,
        ramp_merge_time_s: t_rm,
        safe,
        capacity_veh_h: worst.map(|p| p.capacity_veh_h),
        capacity_no_error_veh_h: worst.map(|p| p.capacity_no_error_veh_h),
        capacity_cost_veh_h: worst.map(|p| p.capacity_no_error_veh_h - p.capacity_veh_h),
        pairs,
    })
}

fn crossing(v: &PlannedVehicle, s_m: f64) -> Result<f64, MergeError> {
    v.track.time_at_station(s_m).ok_or_else(|| {
        let (from_m, to_m) = v.track.station_range();
        MergeError::MissesMergeStation {
            vehicle: v.id.clone(),
            station_m: s_m,
            from_m,
            to_m,
        }
    })
}

fn gap(leader: &TrackSample, follower: &TrackSample, l: &VehicleSpec) -> f64 {
    leader.s - l.length_m - follower.s
}

fn bands_overlap(a: &TrackSample, b: &TrackSample, sa: &VehicleSpec, sb: &VehicleSpec) -> bool {
    (a.n - b.n).abs() < sa.band_half_width_m() + sb.band_half_width_m()
}

/// Sample instants over `[t0, t1]` every `dt_s` (from `t0`, by index), with `t1` and the
/// merge instant `t_mp` included.
fn scan_times(t0: f64, t1: f64, dt_s: f64, t_mp: f64) -> Vec<f64> {
    let mut times = Vec::new();
    if t1 >= t0 {
        let mut k = 0u32;
        loop {
            let t = t0 + f64::from(k) * dt_s;
            if t >= t1 {
                break;
            }
            times.push(t);
            k += 1;
        }
        times.push(t1);
    }
    if let Some(pos) = times.iter().position(|&t| t > t_mp)
        && times.get(pos.wrapping_sub(1)) != Some(&t_mp)
    {
        times.insert(pos, t_mp);
    }
    times
}

/// What one pass over the instants where the two vehicles' lateral bands overlap found.
struct OverlapScan {
    /// First and last instant of overlap, s.
    window: Option<(f64, f64)>,
    /// Smallest planned gap over the overlap, m.
    min_gap_m: f64,
    /// Smallest margin (gap − required) and its instant.
    min_margin: (f64, f64),
    /// Intervals `[from, to]` (s) of negative margin.
    violations_s: Vec<[f64; 2]>,
}

/// Scans `times` for lateral overlap of `leader` and `follower` and the margin of their gap
/// over the required one (`envelope = (leader's max lag, follower's max lead)`, m).
fn scan_overlap(
    leader: &PlannedVehicle,
    follower: &PlannedVehicle,
    times: &[f64],
    rule: &SpacingRule,
    envelope: (f64, f64),
    t_mp: f64,
) -> OverlapScan {
    let (ls, fs) = (&leader.spec, &follower.spec);
    let mut scan = OverlapScan {
        window: None,
        min_gap_m: f64::INFINITY,
        min_margin: (f64::INFINITY, t_mp),
        violations_s: Vec::new(),
    };
    let mut in_violation = false;
    for &t in times {
        let (Some(l), Some(f)) = (leader.track.at(t), follower.track.at(t)) else {
            continue;
        };
        if !bands_overlap(&l, &f, ls, fs) {
            in_violation = false;
            continue;
        }
        scan.window = Some(scan.window.map_or((t, t), |(a, _)| (a, t)));
        let required = envelope.0 + envelope.1 + rule.spacing_m(f.v, l.v);
        let g = gap(&l, &f, ls);
        scan.min_gap_m = scan.min_gap_m.min(g);
        let margin = g - required;
        if margin < scan.min_margin.0 {
            scan.min_margin = (margin, t);
        }
        if margin < 0.0 {
            match scan.violations_s.last_mut() {
                Some(v) if in_violation => v[1] = t,
                _ => scan.violations_s.push([t, t]),
            }
        }
        in_violation = margin < 0.0;
    }
    scan
}

fn analyze_pair(
    side: PairSide,
    leader: &PlannedVehicle,
    follower: &PlannedVehicle,
    ramp: &PlannedVehicle,
    s_m: f64,
    rule: &SpacingRule,
    dt_s: f64,
) -> Result<PairAnalysis, MergeError> {
    let (ls, fs) = (&leader.spec, &follower.spec);
    let (lag_l, lead_f) = (ls.envelope.max_lag_m, fs.envelope.max_lead_m);
    let mainline_id = if side == PairSide::Ahead {
        &leader.id
    } else {
        &follower.id
    };
    let never_meet = || MergeError::PathsNeverMeet {
        ramp: ramp.id.clone(),
        mainline: mainline_id.clone(),
    };
    // the instant the follower passes the merge point
    let t_mp = crossing(follower, s_m)?;
    let f_mp = follower.track.at(t_mp).ok_or_else(never_meet)?;
    let l_mp = leader
        .track
        .at(t_mp)
        .ok_or_else(|| MergeError::PlanTooShort {
            vehicle: leader.id.clone(),
            t_s: t_mp,
            other: follower.id.clone(),
        })?;
    // lateral-overlap window and the smallest margin over it
    let t0 = leader.track.start().max(follower.track.start());
    let t1 = leader.track.end().min(follower.track.end());
    let times = scan_times(t0, t1, dt_s, t_mp);
    let scan = scan_overlap(leader, follower, &times, rule, (lag_l, lead_f), t_mp);
    let (min_gap, min_margin, violations) = (scan.min_gap_m, scan.min_margin, scan.violations_s);
    let (window_start_s, window_end_s) = scan.window.ok_or_else(never_meet)?;

    let spacing_m = rule.spacing_m(f_mp.v, l_mp.v);
    let required_gap_m = lag_l + lead_f + spacing_m;
    let planned_gap_m = gap(&l_mp, &f_mp, ls);
    let worst_gap_m = planned_gap_m - lag_l - lead_f;
    let closing = f_mp.v - l_mp.v;
    let ttc = |g: f64| (closing > 0.0).then(|| g.max(0.0) / closing);
    let drac = |g: f64| {
        if closing <= 0.0 {
            Some(0.0)
        } else if g > 0.0 {
            Some(closing * closing / (2.0 * g))
        } else {
            None
        }
    };
    let lt = |s: f64| leader.track.time_at_station(s);
    let ft = |s: f64| follower.track.time_at_station(s);
    let diff = |a: Option<f64>, b: Option<f64>| a.zip(b).map(|(a, b)| a - b);
    let headway_s = diff(Some(t_mp), lt(s_m));
    let worst_headway_s = diff(ft(s_m - lead_f), lt(s_m + lag_l));
    let pet_s = diff(Some(t_mp), lt(s_m + ls.length_m));
    let worst_pet_s = diff(ft(s_m - lead_f), lt(s_m + lag_l + ls.length_m));
    let v = f_mp.v;
    Ok(PairAnalysis {
        side,
        leader: leader.id.clone(),
        follower: follower.id.clone(),
        merge_time_s: t_mp,
        leader_speed_mps: l_mp.v,
        follower_speed_mps: v,
        spacing_m,
        required_gap_m,
        required_gap_s: (v > 0.0).then(|| required_gap_m / v),
        planned_gap_m,
        worst_gap_m,
        margin_m: planned_gap_m - required_gap_m,
        window_start_s,
        window_end_s,
        min_gap_m: min_gap,
        min_worst_gap_m: min_gap - lag_l - lead_f,
        min_margin_m: min_margin.0,
        min_margin_time_s: min_margin.1,
        safe: min_margin.0 >= 0.0,
        violations_s: violations,
        headway_s,
        worst_headway_s,
        pet_s,
        worst_pet_s,
        ttc_s: ttc(planned_gap_m),
        worst_ttc_s: ttc(worst_gap_m),
        drac_mps2: drac(planned_gap_m),
        worst_drac_mps2: drac(worst_gap_m),
        capacity_veh_h: lane_capacity_veh_h(v, ls.length_m, required_gap_m),
        capacity_no_error_veh_h: lane_capacity_veh_h(v, ls.length_m, spacing_m),
    })
}
