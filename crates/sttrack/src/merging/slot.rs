//! Merge-slot planning: the earliest safe slot and the ramp vehicle's plan to reach it.

use super::{
    JerkProfile, JerkSegment, LaneTrack, MergeAnalysis, MergeError, MergeGeometry, PlannedVehicle,
    SpacingRule, SpeedChange, TrackSample, VehicleSpec, analyze_merge,
};
use serde::{Deserialize, Serialize};

/// Who yields at the merge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Priority {
    /// Mainline plans are kept; the ramp vehicle takes the earliest safe gap.
    Mainline,
    /// The ramp vehicle keeps its natural arrival (cruising at its arrival speed until it
    /// adapts to the merge speed); the mainline vehicles that would conflict get later plans
    /// (their whole plan shifted in time — preemptive, assigned before they reach the merge).
    Ramp,
}

/// A mainline vehicle given by its arrival at a reference station (constant speed through the
/// merge area).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScheduledArrival {
    /// Vehicle id.
    pub id: String,
    /// Dimensions and envelope.
    pub spec: VehicleSpec,
    /// Time the front passes the reference station, s.
    pub t_s: f64,
    /// Speed, m/s.
    pub v_mps: f64,
}

impl ScheduledArrival {
    /// The constant-speed plan from `t_from_s` to `t_to_s` (step `dt_s`) passing
    /// `reference_station_m` at `t_s`, on the lane centre line.
    pub fn to_planned(
        &self,
        reference_station_m: f64,
        t_from_s: f64,
        t_to_s: f64,
        dt_s: f64,
    ) -> Result<PlannedVehicle, MergeError> {
        let s0 = reference_station_m + self.v_mps * (t_from_s - self.t_s);
        Ok(PlannedVehicle {
            id: self.id.clone(),
            spec: self.spec,
            track: LaneTrack::constant_speed(
                &self.id, t_from_s, t_to_s, dt_s, s0, self.v_mps, 0.0,
            )?,
        })
    }
}

/// The ramp vehicle as it comes under the merge planner's control.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RampArrival {
    /// Vehicle id.
    pub id: String,
    /// Dimensions and envelope.
    pub spec: VehicleSpec,
    /// Time, s.
    pub t_s: f64,
    /// Distance along the ramp route to the merge point, m.
    pub distance_to_merge_m: f64,
    /// Speed, m/s (acceleration zero).
    pub v_mps: f64,
}

/// Settings of [`plan_merge`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SlotSettings {
    /// Who yields.
    pub priority: Priority,
    /// Spacing rule for the required gaps.
    pub spacing: SpacingRule,
    /// Speed the ramp vehicle has at the merge point and keeps afterwards, m/s (usually the
    /// mainline speed).
    pub merge_speed_mps: f64,
    /// Acceleration limit (both signs), m/s². 1.5–2.5 is comfortable.
    pub accel_max_mps2: f64,
    /// Jerk limit (both signs), m/s³. 1–2 is comfortable.
    pub jerk_max_mps3: f64,
    /// Lowest cruise speed allowed on the ramp, m/s (> 0).
    pub speed_min_mps: f64,
    /// Highest speed allowed on the ramp, m/s.
    pub speed_max_mps: f64,
    /// Latest merge time after the ramp arrival, s.
    pub horizon_s: f64,
    /// Step between candidate merge times (and delays), s. 0.1 s is fine.
    pub search_step_s: f64,
    /// Sampling step of generated tracks and of the check, s.
    pub dt_s: f64,
    /// Lateral offset of the ramp lane centre from the mainline lane centre before the taper, m
    /// (negative: ramp on the right).
    pub ramp_offset_m: f64,
    /// Length over which the ramp vehicle's offset closes to zero at the merge point (a smooth
    /// cubic lane change, [`taper_offset`]), m. 100–150 m at highway speed keeps the lateral
    /// acceleration near 1 m/s².
    pub taper_length_m: f64,
    /// How long the ramp vehicle's plan continues after the merge point, s.
    pub after_merge_s: f64,
}

impl SlotSettings {
    fn validate(&self) -> Result<(), MergeError> {
        self.spacing.validate()?;
        let pos: [(&'static str, f64); 7] = [
            ("merge_speed_mps", self.merge_speed_mps),
            ("accel_max_mps2", self.accel_max_mps2),
            ("jerk_max_mps3", self.jerk_max_mps3),
            ("speed_min_mps", self.speed_min_mps),
            ("horizon_s", self.horizon_s),
            ("search_step_s", self.search_step_s),
            ("dt_s", self.dt_s),
        ];
        for (field, value) in pos {
            if !(value.is_finite() && value > 0.0) {
                return Err(MergeError::InvalidSetting {
                    field,
                    value,
                    expected: "a finite positive number",
                });
            }
        }
        if !(self.speed_max_mps.is_finite() && self.speed_max_mps >= self.speed_min_mps) {
            return Err(MergeError::InvalidSetting {
                field: "speed_max_mps",
                value: self.speed_max_mps,
                expected: "a finite speed not below speed_min_mps",
            });
        }
        for (field, value) in [
            ("taper_length_m", self.taper_length_m),
            ("after_merge_s", self.after_merge_s),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(MergeError::InvalidSetting {
                    field,
                    value,
                    expected: "a finite non-negative number",
                });
            }
        }
        if !self.ramp_offset_m.is_finite() {
            return Err(MergeError::InvalidSetting {
                field: "ramp_offset_m",
                value: self.ramp_offset_m,
                expected: "a finite offset",
            });
        }
        Ok(())
    }
}

/// A planned merge.
#[derive(Debug, Clone, PartialEq)]
pub struct SlotPlan {
    /// When the ramp vehicle's front passes the merge point, s.
    pub merge_time_s: f64,
    /// Its speed there, m/s.
    pub merge_speed_mps: f64,
    /// The cruise speed between the two speed changes, m/s.
    pub cruise_speed_mps: f64,
    /// The ramp vehicle's longitudinal profile (station in the merge frame).
    pub profile: JerkProfile,
    /// The ramp vehicle's plan in the merge frame.
    pub ramp: PlannedVehicle,
    /// The mainline plans (shifted in time under ramp priority).
    pub mainline: Vec<PlannedVehicle>,
    /// Delay given to each mainline vehicle, s (all zero under mainline priority), in input order.
    pub delays_s: Vec<(String, f64)>,
    /// The check of the plan.
    pub analysis: MergeAnalysis,
}

/// The result of [`plan_merge`]: a plan, or the typed status that no slot is safe.
#[derive(Debug, Clone, PartialEq)]
pub enum SlotOutcome {
    /// A safe slot was found.
    Planned(Box<SlotPlan>),
    /// No merge time within the horizon is both reachable and safe.
    NoSafeSlot {
        /// The horizon searched, s after the arrival.
        horizon_s: f64,
        /// Earliest reachable merge time, s (`None`: the merge point is unreachable within the
        /// limits, for example too close for the speed change).
        earliest_reachable_s: Option<f64>,
        /// Number of candidate merge times checked.
        candidates: usize,
    },
}

/// Chooses the earliest safe merge slot and generates the ramp vehicle's jerk-limited plan to
/// hit it.
///
/// The ramp plan is an S-curve from the arrival speed to a cruise speed, a cruise, and an S-curve
/// to `merge_speed_mps` ending exactly at the merge point, then constant speed; for a candidate
/// merge time the cruise speed is solved for (the one nearest the arrival speed). Candidates are
/// checked with [`analyze_merge`] against the mainline plans, earliest first.
///
/// ```
/// use sttrack::merging::*;
/// let spec = VehicleSpec::car(Envelope { max_lead_m: 0.5, max_lag_m: 1.0, max_lateral_m: 0.1 });
/// let v = 25.0;
/// let main: Vec<_> = [0.0, 3.0].iter().enumerate().map(|(i, &t)| ScheduledArrival {
///     id: format!("m{i}"), spec, t_s: 10.0 + t, v_mps: v }
///     .to_planned(500.0, 0.0, 40.0, 0.1).unwrap()).collect();
/// let ramp = RampArrival { id: "r".into(), spec, t_s: 0.0, distance_to_merge_m: 250.0, v_mps: 25.0 };
/// let geo = MergeGeometry { merge_station_m: 500.0, road_start_m: 0.0, road_end_m: 2000.0 };
/// let settings = SlotSettings { priority: Priority::Mainline,
///     spacing: SpacingRule::TimeGap { time_gap_s: 1.0, standstill_m: 2.0 },
///     merge_speed_mps: v, accel_max_mps2: 2.0, jerk_max_mps3: 1.5, speed_min_mps: 5.0,
///     speed_max_mps: 33.0, horizon_s: 30.0, search_step_s: 0.1, dt_s: 0.1,
///     ramp_offset_m: -3.5, taper_length_m: 100.0, after_merge_s: 5.0 };
/// let SlotOutcome::Planned(plan) = plan_merge(&ramp, &main, &geo, &settings).unwrap() else { panic!() };
/// assert!(plan.analysis.safe);
/// assert!(plan.merge_time_s > 10.0); // not before m0 has passed
/// ```
pub fn plan_merge(
    ramp: &RampArrival,
    mainline: &[PlannedVehicle],
    geometry: &MergeGeometry,
    settings: &SlotSettings,
) -> Result<SlotOutcome, MergeError> {
    settings.validate()?;
    geometry.validate()?;
    ramp.spec.validate(&ramp.id)?;
    for (field, value) in [
        ("distance_to_merge_m", ramp.distance_to_merge_m),
        ("v_mps", ramp.v_mps),
    ] {
        if !(value.is_finite() && value >= 0.0) {
            return Err(MergeError::InvalidValue {
                vehicle: ramp.id.clone(),
                field,
                value,
            });
        }
    }
    let planner = RampPlanner::new(ramp, geometry, settings);
    match settings.priority {
        Priority::Mainline => plan_mainline_priority(&planner, mainline, geometry, settings),
        Priority::Ramp => plan_ramp_priority(&planner, mainline, geometry, settings),
    }
}

/// Builds ramp plans for candidate merge times.
struct RampPlanner<'a> {
    ramp: &'a RampArrival,
    settings: &'a SlotSettings,
    merge_station_m: f64,
    /// (cruise speed, merge time) for the feasible cruise speeds, ascending speed.
    grid: Vec<(f64, f64)>,
}

impl<'a> RampPlanner<'a> {
    fn new(ramp: &'a RampArrival, geometry: &MergeGeometry, settings: &'a SlotSettings) -> Self {
        let mut speeds = Vec::new();
        let (lo, hi) = (settings.speed_min_mps, settings.speed_max_mps);
        let mut k = 0u32;
        loop {
            let v = lo + f64::from(k) * 0.05;
            if v >= hi {
                break;
            }
            speeds.push(v);
            k += 1;
        }
        speeds.push(hi);
        // the merge speed itself: a plan that goes straight to it without a second, tiny
        // speed change (from rest just before the taper, a 0.03 m/s change at 27.8 m/s costs
        // 8 m, more than the room a held vehicle has)
        let vm = settings.merge_speed_mps;
        if vm > lo && vm < hi && !speeds.contains(&vm) {
            let at = speeds.partition_point(|&v| v < vm);
            speeds.insert(at, vm);
        }
        let mut planner = Self {
            ramp,
            settings,
            merge_station_m: geometry.merge_station_m,
            grid: Vec::new(),
        };
        planner.grid = speeds
            .into_iter()
            .filter_map(|v| planner.merge_time(v).map(|t| (v, t)))
            .collect();
        planner
    }

    fn changes(&self, v_c: f64) -> (SpeedChange, SpeedChange) {
        let s = self.settings;
        (
            SpeedChange::new(self.ramp.v_mps, v_c, s.accel_max_mps2, s.jerk_max_mps3),
            SpeedChange::new(v_c, s.merge_speed_mps, s.accel_max_mps2, s.jerk_max_mps3),
        )
    }

    /// Merge time with cruise speed `v_c`, if the two changes fit into the distance.
    fn merge_time(&self, v_c: f64) -> Option<f64> {
        let (c1, c2) = self.changes(v_c);
        let cruise = self.ramp.distance_to_merge_m - c1.distance_m - c2.distance_m;
        (cruise >= 0.0 && v_c > 0.0)
            .then(|| self.ramp.t_s + c1.duration_s + c2.duration_s + cruise / v_c)
    }

    fn earliest(&self) -> Option<f64> {
        self.grid.iter().map(|g| g.1).min_by(f64::total_cmp)
    }

    /// The cruise speed reaching the merge point at `t`, nearest the arrival speed.
    fn cruise_speed_for(&self, t: f64) -> Option<f64> {
        let mut best: Option<f64> = None;
        for w in self.grid.windows(2) {
            let [(va, ta), (vb, tb)] = w else { continue };
            if (ta - t) * (tb - t) > 0.0 || (vb - va) > 0.051 {
                continue;
            }
            // bisection on the bracket
            let (mut a, mut b, mut fa) = (*va, *vb, ta - t);
            for _ in 0..60 {
                let m = 0.5 * (a + b);
                let Some(tm) = self.merge_time(m) else { break };
                let fm = tm - t;
                if fa * fm <= 0.0 {
                    b = m;
                } else {
                    (a, fa) = (m, fm);
                }
            }
            let v = 0.5 * (a + b);
            if best.is_none_or(|bv| (v - self.ramp.v_mps).abs() < (bv - self.ramp.v_mps).abs()) {
                best = Some(v);
            }
        }
        best
    }

    fn profile(&self, v_c: f64) -> Option<(JerkProfile, f64)> {
        let t_merge = self.merge_time(v_c)?;
        let (c1, c2) = self.changes(v_c);
        let cruise_s = (t_merge - self.ramp.t_s - c1.duration_s - c2.duration_s).max(0.0);
        let mut segments = c1.segments;
        segments.push(JerkSegment {
            duration_s: cruise_s,
            jerk_mps3: 0.0,
        });
        segments.extend(c2.segments);
        Some((
            JerkProfile {
                t0: self.ramp.t_s,
                s0: self.merge_station_m - self.ramp.distance_to_merge_m,
                v0: self.ramp.v_mps,
                a0: 0.0,
                segments,
            },
            t_merge,
        ))
    }

    /// The ramp plan, sampled until `after_merge_s` past the merge and at least until
    /// `until_s` (the end of the mainline plans, so the follower's passing is covered).
    fn vehicle(
        &self,
        profile: &JerkProfile,
        t_merge: f64,
        until_s: f64,
    ) -> Result<PlannedVehicle, MergeError> {
        let st = self.settings;
        let t_end = (t_merge + st.after_merge_s.max(st.dt_s)).max(until_s);
        let mut samples = Vec::new();
        let mut k = 0u32;
        loop {
            let t = (profile.t0 + f64::from(k) * st.dt_s).min(t_end);
            let p = profile.state_at(t);
            let to_go = self.merge_station_m - p.s;
            let n = taper_offset(to_go, st.taper_length_m, st.ramp_offset_m)[0];
            samples.push(TrackSample {
                t,
                s: p.s,
                n,
                v: p.v,
            });
            if t >= t_end {
                break;
            }
            k += 1;
        }
        Ok(PlannedVehicle {
            id: self.ramp.id.clone(),
            spec: self.ramp.spec,
            track: LaneTrack::new(&self.ramp.id, samples)?,
        })
    }
}

fn plans_end(plans: &[PlannedVehicle]) -> f64 {
    plans
        .iter()
        .map(|p| p.track.end())
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Lateral offset of the ramp vehicle `to_go_m` before the merge station on a smooth (cubic,
/// C¹) taper of length `taper_m` from `offset_m` to 0: `[n, dn/ds, d²n/ds²]` (m, –, 1/m).
/// Zero at and after the merge station, `offset_m` before the taper.
///
/// ```
/// use sttrack::merging::taper_offset;
/// assert_eq!(taper_offset(150.0, 100.0, -3.0), [-3.0, 0.0, 0.0]);
/// assert_eq!(taper_offset(50.0, 100.0, -3.0)[0], -1.5); // half-way
/// assert_eq!(taper_offset(-1.0, 100.0, -3.0), [0.0, 0.0, 0.0]);
/// ```
pub fn taper_offset(to_go_m: f64, taper_m: f64, offset_m: f64) -> [f64; 3] {
    if to_go_m <= 0.0 {
        [0.0; 3]
    } else if to_go_m >= taper_m {
        [offset_m, 0.0, 0.0]
    } else {
        // w = remaining fraction of the offset as a function of u = 1 − to_go / taper
        let u = 1.0 - to_go_m / taper_m;
        let w = 1.0 - u * u * (3.0 - 2.0 * u);
        let dw_du = -6.0 * u * (1.0 - u);
        let d2w_du2 = -6.0 + 12.0 * u;
        [
            offset_m * w,
            offset_m * dw_du / taper_m,
            offset_m * d2w_du2 / (taper_m * taper_m),
        ]
    }
}

/// Checks a candidate; `Ok(None)` when it cannot be shown safe.
fn check(
    ramp: &PlannedVehicle,
    mainline: &[PlannedVehicle],
    geometry: &MergeGeometry,
    settings: &SlotSettings,
) -> Result<Option<MergeAnalysis>, MergeError> {
    match analyze_merge(ramp, mainline, geometry, &settings.spacing, settings.dt_s) {
        Ok(a) => Ok(a.safe.then_some(a)),
        Err(
            MergeError::NoTimeOverlap { .. }
            | MergeError::PlanTooShort { .. }
            | MergeError::MissesMergeStation { .. },
        ) => Ok(None),
        Err(e) => Err(e),
    }
}

fn plan_mainline_priority(
    planner: &RampPlanner<'_>,
    mainline: &[PlannedVehicle],
    geometry: &MergeGeometry,
    settings: &SlotSettings,
) -> Result<SlotOutcome, MergeError> {
    let earliest = planner.earliest();
    let latest = planner.ramp.t_s + settings.horizon_s;
    let mut candidates = 0;
    if let Some(t0) = earliest {
        let mut k = 0u32;
        loop {
            let t = t0 + f64::from(k) * settings.search_step_s;
            if t > latest {
                break;
            }
            k += 1;
            let Some(v_c) = planner.cruise_speed_for(t).or((k == 1).then(|| {
                planner
                    .grid
                    .iter()
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .map_or(settings.speed_max_mps, |g| g.0)
            })) else {
                continue;
            };
            let Some((profile, t_merge)) = planner.profile(v_c) else {
                continue;
            };
            candidates += 1;
            let ramp = planner.vehicle(&profile, t_merge, plans_end(mainline))?;
            if let Some(analysis) = check(&ramp, mainline, geometry, settings)? {
                return Ok(SlotOutcome::Planned(Box::new(SlotPlan {
                    merge_time_s: t_merge,
                    merge_speed_mps: settings.merge_speed_mps,
                    cruise_speed_mps: v_c,
                    profile,
                    ramp,
                    mainline: mainline.to_vec(),
                    delays_s: mainline.iter().map(|m| (m.id.clone(), 0.0)).collect(),
                    analysis,
                })));
            }
        }
    }
    Ok(SlotOutcome::NoSafeSlot {
        horizon_s: settings.horizon_s,
        earliest_reachable_s: earliest,
        candidates,
    })
}

fn plan_ramp_priority(
    planner: &RampPlanner<'_>,
    mainline: &[PlannedVehicle],
    geometry: &MergeGeometry,
    settings: &SlotSettings,
) -> Result<SlotOutcome, MergeError> {
    // the natural arrival: cruise speed nearest the arrival speed
    let natural = planner.grid.iter().min_by(|a, b| {
        (a.0 - planner.ramp.v_mps)
            .abs()
            .total_cmp(&(b.0 - planner.ramp.v_mps).abs())
    });
    let Some(&(v_c, _)) = natural else {
        return Ok(SlotOutcome::NoSafeSlot {
            horizon_s: settings.horizon_s,
            earliest_reachable_s: None,
            candidates: 0,
        });
    };
    let v_c = if planner.merge_time(planner.ramp.v_mps).is_some() {
        planner
            .ramp
            .v_mps
            .clamp(settings.speed_min_mps, settings.speed_max_mps)
    } else {
        v_c
    };
    let Some((profile, t_merge)) = planner.profile(v_c) else {
        return Ok(SlotOutcome::NoSafeSlot {
            horizon_s: settings.horizon_s,
            earliest_reachable_s: None,
            candidates: 0,
        });
    };
    // mainline order at the merge station (vehicles that never reach it keep their plans)
    let s_m = geometry.merge_station_m;
    let mut order: Vec<(usize, f64)> = mainline
        .iter()
        .enumerate()
        .filter_map(|(i, m)| m.track.time_at_station(s_m).map(|t| (i, t)))
        .collect();
    order.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    let mut candidates = 0;
    // split: the vehicles before `k` in `order` stay ahead, the rest are delayed together
    for k in (0..=order.len()).rev() {
        let mut d = 0.0;
        let mut step = 0u32;
        while d <= settings.horizon_s {
            let mut delays = vec![0.0; mainline.len()];
            for &(i, _) in order.iter().skip(k) {
                if let Some(x) = delays.get_mut(i) {
                    *x = d;
                }
            }
            let shifted: Vec<PlannedVehicle> = mainline
                .iter()
                .zip(&delays)
                .map(|(m, &dl)| PlannedVehicle {
                    track: if dl > 0.0 {
                        m.track.delayed(dl)
                    } else {
                        m.track.clone()
                    },
                    ..m.clone()
                })
                .collect();
            candidates += 1;
            let ramp = planner.vehicle(&profile, t_merge, plans_end(&shifted))?;
            match check(&ramp, &shifted, geometry, settings)? {
                Some(analysis) => {
                    return Ok(SlotOutcome::Planned(Box::new(SlotPlan {
                        merge_time_s: t_merge,
                        merge_speed_mps: settings.merge_speed_mps,
                        cruise_speed_mps: v_c,
                        profile,
                        ramp,
                        delays_s: mainline.iter().map(|m| m.id.clone()).zip(delays).collect(),
                        mainline: shifted,
                        analysis,
                    })));
                }
                None if k == order.len() => break, // nothing to delay
                None => {}
            }
            step += 1;
            d = f64::from(step) * settings.search_step_s;
        }
    }
    Ok(SlotOutcome::NoSafeSlot {
        horizon_s: settings.horizon_s,
        earliest_reachable_s: planner.earliest(),
        candidates,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::merging::{Envelope, Priority, ScheduledArrival, SpacingRule, SpeedChange};

    /// A ramp vehicle at rest with just room for one S-curve up to the merge speed (the hold
    /// station of the co-simulation): 0 → 27.78 m/s at 2 m/s² and 1.5 m/s³ takes two 4/3 s
    /// ramps and (27.78 − 8/3) / 2 s at 2 m/s², 15.222 s over 27.78 / 2 · 15.222 = 211.42 m.
    /// With 213.5 m to go the only plan is that S-curve, 2.08 m of cruise and the merge at
    /// 15.222 + 2.08 / 27.78 s; a cruise grid without the merge speed itself (27.75, 27.80)
    /// needs a second, tiny speed change of about 8 m and found no plan at all.
    #[test]
    fn a_ramp_vehicle_at_rest_with_room_for_one_s_curve_gets_its_plan() {
        let vm = 100.0 / 3.6;
        let spec = VehicleSpec::car(Envelope {
            max_lead_m: 0.5,
            max_lag_m: 1.0,
            max_lateral_m: 0.1,
        });
        let settings = SlotSettings {
            priority: Priority::Mainline,
            spacing: SpacingRule::TimeGap {
                time_gap_s: 1.0,
                standstill_m: 2.0,
            },
            merge_speed_mps: vm,
            accel_max_mps2: 2.0,
            jerk_max_mps3: 1.5,
            speed_min_mps: 10.0,
            speed_max_mps: 120.0 / 3.6,
            horizon_s: 40.0,
            search_step_s: 0.1,
            dt_s: 0.1,
            ramp_offset_m: -3.5,
            taper_length_m: 100.0,
            after_merge_s: 5.0,
        };
        let t_curve = 2.0 * 4.0 / 3.0 + (vm - 8.0 / 3.0) / 2.0;
        let d_curve = 0.5 * vm * t_curve;
        assert!((SpeedChange::new(0.0, vm, 2.0, 1.5).distance_m - d_curve).abs() < 1e-9);
        assert!((d_curve - 211.42).abs() < 0.01);
        let geo = MergeGeometry {
            merge_station_m: 500.0,
            road_start_m: 0.0,
            road_end_m: 2000.0,
        };
        let main = [ScheduledArrival {
            id: "m".into(),
            spec,
            t_s: 45.0,
            v_mps: vm,
        }
        .to_planned(500.0, 0.0, 60.0, 0.1)
        .unwrap()];
        let ramp = RampArrival {
            id: "r".into(),
            spec,
            t_s: 0.0,
            distance_to_merge_m: 213.5,
            v_mps: 0.0,
        };
        let SlotOutcome::Planned(plan) = plan_merge(&ramp, &main, &geo, &settings).unwrap() else {
            panic!("no plan");
        };
        let expect = t_curve + (213.5 - d_curve) / vm;
        assert!(
            (plan.merge_time_s - expect).abs() < 1e-6,
            "{}",
            plan.merge_time_s
        );
    }
}
