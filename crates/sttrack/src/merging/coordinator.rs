//! The central merge coordinator of a co-simulation: space-time slots for connected vehicles
//! entering a control zone before the merge, checked every step against what the other
//! vehicles actually do, re-planned when a slot becomes infeasible.
//!
//! Pure logic: the caller observes the vehicles (station of the front in the merge frame,
//! lateral offset, speed) and asks for targets. Vehicles without a slot are predicted on their
//! lane: mainline vehicles at constant speed, vehicles on the acceleration lane at constant
//! speed until they stop at its end ([`lane_end_track`]) *and*, as a second prediction, merged
//! into the mainline lane at constant speed (they may do either). Mainline connected vehicles
//! get a slot at their entry speed, or at the highest lower speed that keeps every ramp slot
//! already given safe; a ramp vehicle gets the earliest safe merge slot of [`plan_merge`]
//! against the predictions and the slots already given (with the merge speed lowered to what it
//! can still reach), so no slot is ever assigned whose planned gap is below the required one
//! (the safe spatiotemporal distance). A ramp vehicle without a safe slot is *held*: it stops
//! before the taper on the acceleration lane ([`hold_profile`]) and is re-planned at every
//! check. The following guard ([`Coordinator::guard`]) re-bases a slot to brake behind a
//! vehicle that came too close, and back up to the slot's own speed once the way is clear.

use super::gate::Deferral;
use super::guard::{
    GuardSettings, LeaderGap, brake_profile, guard_decel_mps2, guard_gap_m, guard_speed,
    hold_profile, lane_end_track, ramp_offset_at, reachable_speed, sample_profile,
};
use super::{
    JerkProfile, LaneTrack, MergeAnalysis, MergeError, MergeGeometry, PlannedVehicle, ProfileState,
    RampArrival, SlotOutcome, SlotSettings, SpeedChange, VehicleSpec, analyze_merge, plan_merge,
    taper_offset,
};
use std::collections::BTreeMap;

/// Which lane a vehicle drives on, as far as the merge is concerned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MergeLane {
    /// The mainline lane the ramp joins (lateral offset 0).
    Mainline,
    /// The ramp / acceleration lane (lateral offset [`SlotSettings::ramp_offset_m`] until it
    /// merges).
    Ramp,
}

/// One observed vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    /// Vehicle id.
    pub id: String,
    /// Its lane.
    pub lane: MergeLane,
    /// Station of its front in the merge frame, m (on the ramp: merge station minus the
    /// distance still to go to the merge point).
    pub s_m: f64,
    /// Speed, m/s.
    pub v_mps: f64,
    /// Dimensions and the envelope its motion is known to.
    pub spec: VehicleSpec,
}

/// Settings of the [`Coordinator`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoordinatorSettings {
    /// Slot planning (priority, spacing rule, limits, taper).
    pub slot: SlotSettings,
    /// Merge geometry in the merge frame.
    pub geometry: MergeGeometry,
    /// How far ahead vehicles without a slot are predicted, s. 30–40 s covers a ramp vehicle's
    /// approach and the mainline vehicles behind it.
    pub horizon_s: f64,
    /// Station of the acceleration lane's end in the merge frame, m (where an unplanned ramp
    /// vehicle is predicted to stop).
    pub ramp_end_m: f64,
    /// Station where the control zone starts, m: unplanned vehicles on the acceleration lane
    /// from here on may change into the mainline lane (and are predicted there too).
    pub zone_start_m: f64,
    /// The following guard's braking.
    pub guard: GuardSettings,
}

/// Held ramp vehicles stop this far before the start of the taper, m.
pub const HOLD_BEFORE_TAPER_M: f64 = 2.0;

/// Lowest merge speed offered to a ramp vehicle that cannot reach the settings' one, as a share
/// of what it can reach (room for a cruise).
const REACHABLE_SHARE: f64 = 0.9;

/// A space-time slot: the plan a connected vehicle follows.
#[derive(Debug, Clone, PartialEq)]
pub struct Slot {
    /// Vehicle id.
    pub id: String,
    /// Its lane at admission.
    pub lane: MergeLane,
    /// When the slot was (last) assigned, s.
    pub assigned_at_s: f64,
    /// The longitudinal profile (station of the front in the merge frame).
    pub profile: JerkProfile,
    /// The plan in the merge frame.
    pub plan: PlannedVehicle,
    /// Ramp vehicles: planned merge time, s.
    pub merge_time_s: Option<f64>,
    /// Ramp vehicles: the check of the slot when it was assigned (required and planned gaps).
    pub analysis: Option<MergeAnalysis>,
    /// The first assigned merge time (before any re-plan), s.
    pub first_merge_time_s: Option<f64>,
    /// Number of re-plans.
    pub replans: u32,
    /// A held ramp vehicle (no safe slot yet): it stops before the taper on the ramp lane.
    pub held: bool,
    /// Speed the slot returns to once the guard has braked it and the way ahead is clear
    /// again, m/s: a mainline slot's own speed, a ramp slot's merge speed.
    pub cruise_mps: f64,
}

/// A target point of a slot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlotTarget {
    /// Longitudinal state of the front (station in the merge frame).
    pub profile: ProfileState,
    /// Lateral offset from the mainline lane centre, its slope dn/ds and d²n/ds².
    pub offset: [f64; 3],
}

/// What [`Coordinator::admit`] or [`Coordinator::verify`] did.
#[derive(Debug, Clone, PartialEq)]
pub enum SlotStatus {
    /// The slot stands (or was assigned now).
    Assigned,
    /// The old slot became infeasible and a new one was assigned.
    Replanned,
    /// No safe slot exists (the vehicle keeps none; the caller hands it back).
    NoSafeSlot,
    /// No safe slot exists: the ramp vehicle is held (stops before the taper) and re-planned
    /// at every check.
    Held,
}

/// The coordinator: the slots given so far.
#[derive(Debug, Clone)]
pub struct Coordinator {
    pub(super) settings: CoordinatorSettings,
    pub(super) slots: BTreeMap<String, Slot>,
    /// Lane changes moved downstream by the gate, by vehicle (kept over re-plans).
    pub(super) deferred: BTreeMap<String, Deferral>,
}

impl Coordinator {
    /// A coordinator without slots.
    pub fn new(settings: CoordinatorSettings) -> Self {
        Self {
            settings,
            slots: BTreeMap::new(),
            deferred: BTreeMap::new(),
        }
    }

    /// The slot of `id`.
    pub fn slot(&self, id: &str) -> Option<&Slot> {
        self.slots.get(id)
    }

    /// Removes the slot of `id` (the vehicle left the zone); returns it.
    pub fn release(&mut self, id: &str) -> Option<Slot> {
        self.deferred.remove(id);
        self.slots.remove(id)
    }

    /// The target of `id` at `t` (s).
    pub fn target(&self, id: &str, t: f64) -> Option<SlotTarget> {
        let slot = self.slots.get(id)?;
        let p = slot.profile.state_at(t);
        let offset = match slot.lane {
            MergeLane::Mainline => [0.0; 3],
            MergeLane::Ramp if slot.held => [self.settings.slot.ramp_offset_m, 0.0, 0.0],
            MergeLane::Ramp => taper_offset(
                self.taper_end_m(id) - p.s,
                self.settings.slot.taper_length_m,
                self.settings.slot.ramp_offset_m,
            ),
        };
        Some(SlotTarget { profile: p, offset })
    }

    /// Gives `who`, entering the zone at `t`, a slot; `others` are every other vehicle.
    pub fn admit(
        &mut self,
        t: f64,
        who: &Observation,
        others: &[Observation],
    ) -> Result<SlotStatus, MergeError> {
        match who.lane {
            MergeLane::Mainline => {
                let (profile, plan) = self.mainline_slot(t, who, others)?;
                let cruise_mps = profile.end_state().v;
                self.slots.insert(
                    who.id.clone(),
                    Slot {
                        id: who.id.clone(),
                        lane: MergeLane::Mainline,
                        assigned_at_s: t,
                        profile,
                        plan,
                        merge_time_s: None,
                        analysis: None,
                        first_merge_time_s: None,
                        replans: 0,
                        held: false,
                        cruise_mps,
                    },
                );
                Ok(SlotStatus::Assigned)
            }
            // a plan the merge check cannot judge counts as no safe slot
            MergeLane::Ramp => match self.plan_ramp(t, who, others, None) {
                Ok(SlotStatus::NoSafeSlot) | Err(_) => self.hold(t, who, None),
                st => st,
            },
        }
    }

    /// The mainline slot of `who`: its entry speed, or the highest speed below it (steps of
    /// 0.5 m/s, reached with the slot settings' S-curve) that keeps every ramp slot given so far
    /// safe; the lowest tried when none does (the guard then protects it).
    fn mainline_slot(
        &self,
        t: f64,
        who: &Observation,
        others: &[Observation],
    ) -> Result<(JerkProfile, PlannedVehicle), MergeError> {
        let st = &self.settings.slot;
        let v0 = who.v_mps.max(0.0);
        let ramps = self.open_ramp_slots(t);
        let mut k = 0u32;
        let mut first = None;
        loop {
            let v = (v0 - 0.5 * f64::from(k)).max(st.speed_min_mps.min(v0));
            let profile =
                JerkProfile::speed_change(t, who.s_m, v0, v, st.accel_max_mps2, st.jerk_max_mps3);
            let plan = PlannedVehicle {
                id: who.id.clone(),
                spec: who.spec,
                track: resample(
                    &self.settings,
                    &who.id,
                    MergeLane::Mainline,
                    false,
                    &profile,
                    t,
                )?,
            };
            if ramps.is_empty() || self.keeps_ramp_slots(t, &who.id, &plan, &ramps, others)? {
                return Ok((profile, plan));
            }
            if first.is_none() {
                first = Some((profile, plan));
            }
            if v <= st.speed_min_mps.min(v0) {
                // no speed helps: the entry speed (the guard protects it)
                return first.ok_or(MergeError::InvalidValue {
                    vehicle: who.id.clone(),
                    field: "v_mps",
                    value: v0,
                });
            }
            k += 1;
        }
    }

    /// Whether every ramp slot in `ramps` stays safe with `plan` for vehicle `id`.
    fn keeps_ramp_slots(
        &self,
        t: f64,
        id: &str,
        plan: &PlannedVehicle,
        ramps: &[&Slot],
        others: &[Observation],
    ) -> Result<bool, MergeError> {
        let check = |mainline: &[PlannedVehicle], r: &Slot| {
            match analyze_merge(
                &r.plan,
                mainline,
                &self.settings.geometry,
                &self.settings.slot.spacing,
                self.settings.slot.dt_s,
            ) {
                Ok(a) => a.safe,
                // a plan the check cannot judge does not constrain this vehicle
                Err(_) => true,
            }
        };
        for r in ramps {
            let mut mainline = self.predictions(t, &r.id, others)?;
            mainline.retain(|p| p.id != id);
            // only slots this vehicle can spoil (safe without it)
            if !check(&mainline, r) {
                continue;
            }
            mainline.push(plan.clone());
            if !check(&mainline, r) {
                return Ok(false);
            }
        }
        Ok(true)
    }

    /// Station where held ramp vehicles stop, m: [`HOLD_BEFORE_TAPER_M`] before the taper, or
    /// further upstream when that is too short to reach the merge speed from rest again (the
    /// S-curve of [`SpeedChange`] with the slot limits, plus 5 m).
    pub fn hold_station_m(&self) -> f64 {
        let st = &self.settings.slot;
        let restart =
            SpeedChange::new(0.0, st.merge_speed_mps, st.accel_max_mps2, st.jerk_max_mps3)
                .distance_m
                + 5.0;
        self.settings.geometry.merge_station_m
            - (st.taper_length_m + HOLD_BEFORE_TAPER_M).max(restart)
    }

    /// Where `who` must stop behind the held ramp vehicles ahead of it at `t` (their stop
    /// minus a length and 3 m), if there are any.
    fn held_ahead(&self, t: f64, who: &Observation) -> Option<f64> {
        self.slots
            .values()
            .filter(|s| s.held && s.id != who.id && s.profile.state_at(t).s > who.s_m)
            .map(|s| s.profile.state_at(s.profile.end_time()).s)
            .filter(|&s_stop| s_stop > who.s_m)
            .map(|s_stop| s_stop - who.spec.length_m - 3.0)
            .min_by(f64::total_cmp)
    }

    /// Holds the ramp vehicle `who` (see [`hold_profile`]).
    fn hold(
        &mut self,
        t: f64,
        who: &Observation,
        previous: Option<&Slot>,
    ) -> Result<SlotStatus, MergeError> {
        let st = &self.settings.slot;
        let profile = hold_profile(
            t,
            who.s_m,
            who.v_mps,
            self.held_ahead(t, who)
                .map_or(self.hold_station_m(), |s| s.min(self.hold_station_m()))
                .max(who.s_m),
            st.accel_max_mps2,
            st.jerk_max_mps3,
            &self.settings.guard,
        );
        let track = resample(&self.settings, &who.id, MergeLane::Ramp, true, &profile, t)?;
        self.slots.insert(
            who.id.clone(),
            Slot {
                id: who.id.clone(),
                lane: MergeLane::Ramp,
                assigned_at_s: t,
                profile,
                plan: PlannedVehicle {
                    id: who.id.clone(),
                    spec: who.spec,
                    track,
                },
                merge_time_s: None,
                analysis: None,
                first_merge_time_s: previous.and_then(|p| p.first_merge_time_s),
                replans: previous.map_or(0, |p| p.replans),
                held: true,
                cruise_mps: 0.0,
            },
        );
        Ok(SlotStatus::Held)
    }

    /// The following guard of the sttrack-driven vehicle `id` at `t`: when `leader` (the
    /// vehicle ahead in its lane, observed or predicted) is closer than the spacing rule's gap,
    /// the slot is re-based on a braking profile ([`brake_profile`] with [`guard_decel_mps2`]
    /// and the guard's jerk) from the slot's own state at `t` to [`guard_speed`], and its plan
    /// re-sampled; a held slot still stops at its hold station. Once a slot has come to its
    /// braked speed and the way ahead is clear again (no leader, or a gap of at least 1.5 ×
    /// the guard's gap at its cruise speed; or a leader more than 0.5 m/s faster with at least
    /// 1.2 × the guard's gap: then up to the leader's speed), it is re-based on the slot
    /// settings' S-curve back up towards its [`Slot::cruise_mps`], a mainline slot only where
    /// that keeps every ramp slot in `others`' predictions safe. Returns whether the guard
    /// braked. A ramp slot so re-based is re-checked (and re-planned) by
    /// [`verify`](Self::verify).
    pub fn guard(
        &mut self,
        id: &str,
        t: f64,
        v_observed_mps: f64,
        leader: Option<LeaderGap>,
        others: &[Observation],
    ) -> Result<bool, MergeError> {
        let settings = self.settings;
        let Some(slot) = self.slots.get(id) else {
            return Ok(false);
        };
        let now = slot.profile.state_at(t);
        let v = now.v.max(v_observed_mps);
        let brake = leader.as_ref().and_then(|l| {
            guard_speed(&settings.slot.spacing, &settings.guard, v, l)
                .map(|v_to| (v_to, guard_decel_mps2(&settings.guard, v, l)))
        });
        let profile = match brake {
            Some((v_to, decel)) => {
                brake_profile(&now, v_to, decel, settings.guard.jerk_mps3).map(|b| {
                    if slot.held {
                        still_holding(&settings, &slot.profile, b)
                    } else {
                        b
                    }
                })
            }
            None if !slot.held && t >= slot.profile.end_time() => {
                resume_speed(&settings, slot.cruise_mps, v, leader.as_ref()).map(|v_to| {
                    let st = &settings.slot;
                    JerkProfile::speed_change(
                        t,
                        now.s,
                        now.v,
                        v_to,
                        st.accel_max_mps2,
                        st.jerk_max_mps3,
                    )
                })
            }
            None => None,
        };
        let Some(profile) = profile else {
            return Ok(false);
        };
        let (lane, held) = (slot.lane, slot.held);
        let track = resample(&settings, id, lane, held, &profile, t)?;
        if brake.is_none() && lane == MergeLane::Mainline {
            // a mainline vehicle speeds up again only where that spoils no ramp slot
            let plan = PlannedVehicle {
                id: id.into(),
                spec: slot.plan.spec,
                track: track.clone(),
            };
            let ramps = self.open_ramp_slots(t);
            if !ramps.is_empty() && !self.keeps_ramp_slots(t, id, &plan, &ramps, others)? {
                return Ok(false);
            }
        }
        let merge = settings.geometry.merge_station_m;
        if let Some(slot) = self.slots.get_mut(id) {
            if lane == MergeLane::Ramp && !held {
                slot.merge_time_s = track
                    .time_at_station(merge)
                    .or(Some(t + settings.horizon_s));
            }
            slot.profile = profile;
            slot.plan.track = track;
        }
        Ok(brake.is_some())
    }

    /// The ramp slots (not held) whose merge is still ahead at `t`.
    fn open_ramp_slots(&self, t: f64) -> Vec<&Slot> {
        self.slots
            .values()
            .filter(|s| {
                s.lane == MergeLane::Ramp && !s.held && s.merge_time_s.is_some_and(|m| m > t)
            })
            .collect()
    }

    /// Re-checks the slot of the ramp vehicle `who` at `t` against the current predictions of
    /// `others`; re-plans from its observed state when the slot is no longer safe.
    pub fn verify(
        &mut self,
        t: f64,
        who: &Observation,
        others: &[Observation],
    ) -> Result<SlotStatus, MergeError> {
        let Some(slot) = self.slots.get(&who.id) else {
            return Ok(SlotStatus::NoSafeSlot);
        };
        if slot.held {
            let previous = self.slots.remove(&who.id);
            return match self.plan_ramp(t, who, others, previous.as_ref()) {
                Ok(SlotStatus::Assigned) => Ok(SlotStatus::Replanned),
                _ => {
                    if let Some(p) = previous {
                        self.slots.insert(who.id.clone(), p);
                    }
                    Ok(SlotStatus::Held)
                }
            };
        }
        let Some(t_merge) = slot.merge_time_s else {
            return Ok(SlotStatus::Assigned);
        };
        if t >= t_merge {
            return Ok(SlotStatus::Assigned);
        }
        let mainline = self.predictions(t, &who.id, others)?;
        let safe = match analyze_merge(
            &slot.plan,
            &mainline,
            &self.settings.geometry,
            &self.settings.slot.spacing,
            self.settings.slot.dt_s,
        ) {
            Ok(a) => a.safe,
            Err(MergeError::NoTimeOverlap { .. }) => true,
            Err(e) => return Err(e),
        };
        if safe {
            return Ok(SlotStatus::Assigned);
        }
        let previous = self.slots.remove(&who.id);
        match self.plan_ramp(t, who, others, previous.as_ref())? {
            SlotStatus::Assigned => Ok(SlotStatus::Replanned),
            // still before the hold station with room to stop: hold it
            _ if who.s_m
                + SpeedChange::new(
                    who.v_mps.max(0.0),
                    0.0,
                    self.settings.guard.brake_mps2,
                    self.settings.guard.jerk_mps3,
                )
                .distance_m
                <= self.hold_station_m() =>
            {
                self.hold(t, who, previous.as_ref())
            }
            other => {
                if let Some(p) = previous {
                    self.slots.insert(who.id.clone(), p);
                }
                Ok(other)
            }
        }
    }

    fn plan_ramp(
        &mut self,
        t: f64,
        who: &Observation,
        others: &[Observation],
        previous: Option<&Slot>,
    ) -> Result<SlotStatus, MergeError> {
        if self.held_ahead(t, who).is_some() {
            return Ok(SlotStatus::NoSafeSlot);
        }
        let mainline = self.predictions(t, &who.id, others)?;
        let arrival = RampArrival {
            id: who.id.clone(),
            spec: who.spec,
            t_s: t,
            distance_to_merge_m: (self.settings.geometry.merge_station_m - who.s_m).max(0.0),
            v_mps: who.v_mps.max(0.0),
        };
        let mut slot_settings = self.settings.slot;
        let reach = reachable_speed(
            arrival.v_mps,
            arrival.distance_to_merge_m,
            slot_settings.accel_max_mps2,
            slot_settings.jerk_max_mps3,
            slot_settings.merge_speed_mps,
        );
        if reach < slot_settings.merge_speed_mps {
            slot_settings.merge_speed_mps = (REACHABLE_SHARE * reach).max(arrival.v_mps).max(0.1);
        }
        let outcome = plan_merge(&arrival, &mainline, &self.settings.geometry, &slot_settings)?;
        let SlotOutcome::Planned(plan) = outcome else {
            return Ok(SlotStatus::NoSafeSlot);
        };
        let first = previous
            .and_then(|p| p.first_merge_time_s)
            .unwrap_or(plan.merge_time_s);
        self.slots.insert(
            who.id.clone(),
            Slot {
                id: who.id.clone(),
                lane: MergeLane::Ramp,
                assigned_at_s: t,
                profile: plan.profile.clone(),
                plan: plan.ramp.clone(),
                merge_time_s: Some(plan.merge_time_s),
                analysis: Some(plan.analysis.clone()),
                first_merge_time_s: Some(first),
                replans: previous.map_or(0, |p| p.replans + 1),
                held: false,
                cruise_mps: plan.profile.end_state().v,
            },
        );
        Ok(SlotStatus::Assigned)
    }

    fn constant_speed(&self, t: f64, o: &Observation) -> Result<PlannedVehicle, MergeError> {
        let n = match o.lane {
            MergeLane::Mainline => 0.0,
            MergeLane::Ramp => self.settings.slot.ramp_offset_m,
        };
        let dt = self.settings.slot.dt_s;
        Ok(PlannedVehicle {
            id: o.id.clone(),
            spec: o.spec,
            track: LaneTrack::constant_speed(
                &o.id,
                t,
                t + self.settings.horizon_s.max(2.0 * dt),
                dt,
                o.s_m,
                o.v_mps.max(0.0),
                n,
            )?,
        })
    }

    /// An unplanned vehicle on the acceleration lane: stopping at the lane's end, and merged
    /// into the mainline lane at constant speed (id `<id>~merged`).
    fn unplanned_ramp(&self, t: f64, o: &Observation) -> Result<[PlannedVehicle; 2], MergeError> {
        let dt = self.settings.slot.dt_s;
        let t1 = t + self.settings.horizon_s.max(2.0 * dt);
        let stay = lane_end_track(
            &o.id,
            t,
            t1,
            dt,
            o.s_m,
            o.v_mps,
            self.settings.ramp_end_m,
            self.settings.slot.ramp_offset_m,
        )?;
        let merged_id = format!("{}~merged", o.id);
        let merged =
            LaneTrack::constant_speed(&merged_id, t, t1, dt, o.s_m, o.v_mps.max(0.0), 0.0)?;
        Ok([
            PlannedVehicle {
                id: o.id.clone(),
                spec: o.spec,
                track: stay,
            },
            PlannedVehicle {
                id: merged_id,
                spec: o.spec,
                track: merged,
            },
        ])
    }

    /// Everybody but `except`: slotted vehicles by their plans (held ones left out), unplanned
    /// ramp vehicles by [`Self::unplanned_ramp`], the others at constant speed.
    fn predictions(
        &self,
        t: f64,
        except: &str,
        others: &[Observation],
    ) -> Result<Vec<PlannedVehicle>, MergeError> {
        let mut out = Vec::with_capacity(others.len());
        for o in others.iter().filter(|o| o.id != except) {
            match self.slots.get(&o.id) {
                // held vehicles stay on the ramp lane before the taper (the guard keeps the
                // ones behind them apart)
                Some(s) if s.held => {}
                Some(s) if s.plan.track.end() > t => out.push(s.plan.clone()),
                _ if o.lane == MergeLane::Ramp && o.s_m >= self.settings.zone_start_m => {
                    out.extend(self.unplanned_ramp(t, o)?);
                }
                _ => out.push(self.constant_speed(t, o)?),
            }
        }
        Ok(out)
    }
}

/// The speed a slot braked by the guard (now at `v_mps`, cruising) resumes to, m/s, if any:
/// its cruise speed when there is no leader or the gap is at least 1.5 × the guard's gap at
/// that speed; else the leader's speed (at most the cruise speed) when the leader is more than
/// 0.5 m/s faster and the gap at least 1.2 × the guard's gap (hysteresis over the braking
/// threshold, so guard and resume do not alternate); else none. Nothing below 0.25 m/s under
/// the cruise speed.
fn resume_speed(
    settings: &CoordinatorSettings,
    cruise_mps: f64,
    v_mps: f64,
    leader: Option<&LeaderGap>,
) -> Option<f64> {
    if v_mps >= cruise_mps - 0.25 {
        return None;
    }
    let (rule, guard) = (&settings.slot.spacing, &settings.guard);
    let Some(l) = leader else {
        return Some(cruise_mps);
    };
    if l.gap_m >= 1.5 * guard_gap_m(rule, guard, cruise_mps, l.v_mps) {
        return Some(cruise_mps);
    }
    (l.v_mps > v_mps + 0.5 && l.gap_m >= 1.2 * guard_gap_m(rule, guard, v_mps, l.v_mps))
        .then_some(l.v_mps.min(cruise_mps))
}

/// A held slot braked by the guard still stops where its hold did: the braking `brake`
/// followed by [`hold_profile`] from where it ends to the end station of `held` (at once, with
/// the guard's braking, when that is already passed).
fn still_holding(
    settings: &CoordinatorSettings,
    held: &JerkProfile,
    brake: JerkProfile,
) -> JerkProfile {
    let stop = held.end_state().s;
    let e = brake.end_state();
    let st = &settings.slot;
    let hold = hold_profile(
        e.t,
        e.s,
        e.v,
        stop.max(e.s),
        st.accel_max_mps2,
        st.jerk_max_mps3,
        &settings.guard,
    );
    let mut segments = brake.segments;
    segments.extend(hold.segments);
    JerkProfile { segments, ..brake }
}

/// The plan of vehicle `id` on `profile` from `t` over the horizon, on its lane's offsets
/// (`held`: a held ramp vehicle stays on the ramp lane).
fn resample(
    settings: &CoordinatorSettings,
    id: &str,
    lane: MergeLane,
    held: bool,
    profile: &JerkProfile,
    t: f64,
) -> Result<LaneTrack, MergeError> {
    let st = &settings.slot;
    let merge = settings.geometry.merge_station_m;
    sample_profile(
        id,
        profile,
        t,
        t + settings.horizon_s.max(2.0 * st.dt_s),
        st.dt_s,
        |s| match lane {
            MergeLane::Mainline => 0.0,
            MergeLane::Ramp if held => st.ramp_offset_m,
            MergeLane::Ramp => ramp_offset_at(s, merge, st.taper_length_m, st.ramp_offset_m),
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::merging::{Envelope, GateOutcome, Priority, SpacingRule};

    fn settings() -> CoordinatorSettings {
        CoordinatorSettings {
            slot: SlotSettings {
                priority: Priority::Mainline,
                spacing: SpacingRule::TimeGap {
                    time_gap_s: 1.0,
                    standstill_m: 2.0,
                },
                merge_speed_mps: 25.0,
                accel_max_mps2: 2.0,
                jerk_max_mps3: 1.5,
                speed_min_mps: 5.0,
                speed_max_mps: 33.0,
                horizon_s: 30.0,
                search_step_s: 0.1,
                dt_s: 0.1,
                ramp_offset_m: -3.0,
                taper_length_m: 100.0,
                after_merge_s: 5.0,
            },
            geometry: MergeGeometry {
                merge_station_m: 250.0,
                road_start_m: -2000.0,
                road_end_m: 2000.0,
            },
            horizon_s: 30.0,
            ramp_end_m: 300.0,
            zone_start_m: 0.0,
            guard: GuardSettings::default(),
        }
    }

    fn obs(id: &str, lane: MergeLane, s_m: f64, v_mps: f64) -> Observation {
        Observation {
            id: id.into(),
            lane,
            s_m,
            v_mps,
            spec: VehicleSpec::car(Envelope {
                max_lead_m: 0.5,
                max_lag_m: 1.0,
                max_lateral_m: 0.1,
            }),
        }
    }

    #[test]
    fn ramp_slot_keeps_the_required_gap_and_replans_when_the_leader_brakes() {
        let mut c = Coordinator::new(settings());
        // a mainline vehicle 40 m ahead of the ramp vehicle's merge-frame position at 25 m/s
        let m = obs("m", MergeLane::Mainline, 40.0, 25.0);
        let r = obs("r", MergeLane::Ramp, 0.0, 25.0);
        assert_eq!(
            c.admit(0.0, &r, std::slice::from_ref(&m)).unwrap(),
            SlotStatus::Assigned
        );
        let slot = c.slot("r").unwrap().clone();
        let a = slot.analysis.as_ref().unwrap();
        assert!(a.safe);
        // required gap at the merge: lag(m) 1.0 + lead(r) 0.5 + 2 m + 1 s · v(r) ≈ 28.5 m
        let ahead = &a.pairs[0];
        let expect = 3.5 + ahead.follower_speed_mps;
        assert!((ahead.required_gap_m - expect).abs() < 1e-9, "{ahead:?}");
        assert!((ahead.follower_speed_mps - 25.0).abs() < 1e-3);
        assert!(ahead.planned_gap_m >= ahead.required_gap_m);
        // unchanged world: the slot stands
        let r1 = obs("r", MergeLane::Ramp, 25.0, 25.0);
        let m1 = obs("m", MergeLane::Mainline, 65.0, 25.0);
        assert_eq!(c.verify(1.0, &r1, &[m1]).unwrap(), SlotStatus::Assigned);
        // the mainline vehicle slowed to 24 m/s: the old slot would leave too little gap
        let m2 = obs("m", MergeLane::Mainline, 65.0, 24.0);
        let st = c.verify(1.0, &r1, &[m2]).unwrap();
        assert_eq!(st, SlotStatus::Replanned);
        let s2 = c.slot("r").unwrap();
        assert_eq!(s2.replans, 1);
        assert!(s2.analysis.as_ref().unwrap().safe);
        assert_eq!(s2.first_merge_time_s, slot.merge_time_s);
    }

    /// The gate: a ramp vehicle's slot (taper 150–250 m, crossing the lane line at 200 m).
    /// Within 2 s of the crossing a mainline vehicle level with it shuts the gate: the lateral
    /// motion waits, its taper end moving by as far as the slot's front moved in the step, so
    /// that its lateral target stands still; with the lane clear it goes on from there. Near
    /// the lane's end (300 m − 5 m) it can wait no longer.
    #[test]
    fn the_gate_makes_the_lane_change_wait_for_its_gap() {
        let mut c = Coordinator::new(settings());
        let r = obs("r", MergeLane::Ramp, 0.0, 25.0);
        // a mainline vehicle far ahead, gone long before the merge
        let far = obs("m0", MergeLane::Mainline, 300.0, 25.0);
        assert_eq!(c.admit(0.0, &r, &[far]).unwrap(), SlotStatus::Assigned);
        let profile = c.slot("r").unwrap().profile.clone();
        let at = |t: f64| {
            let q = profile.state_at(t);
            obs("r", MergeLane::Ramp, q.s, q.v)
        };
        // a mainline vehicle level with the ramp vehicle's plan
        let level = |t: f64| {
            let q = profile.state_at(t);
            obs("m", MergeLane::Mainline, q.s, q.v)
        };
        let t_cross = (0..2000)
            .map(|k| f64::from(k) * 0.01)
            .find(|&t| profile.state_at(t).s >= 200.0)
            .unwrap();
        // too early to judge: the crossing 3 s away
        let t0 = t_cross - 3.0;
        assert_eq!(c.gate(t0, &at(t0), &[level(t0)]), GateOutcome::Open);
        assert_eq!(c.taper_end_m("r"), 250.0);
        let (t1, t2) = (t_cross - 1.5, t_cross - 1.4);
        assert_eq!(c.gate(t1, &at(t1), &[level(t1)]), GateOutcome::Deferred);
        let n1 = c.target("r", t1).unwrap().offset[0];
        assert_eq!(c.gate(t2, &at(t2), &[level(t2)]), GateOutcome::Deferred);
        let moved = profile.state_at(t2).s - profile.state_at(t1).s;
        assert!(moved > 1.0);
        assert!((c.taper_end_m("r") - 250.0 - moved).abs() < 1e-9);
        let n2 = c.target("r", t2).unwrap().offset[0];
        assert!((n2 - n1).abs() < 1e-9, "{n1} {n2}");
        // the lane is clear: the lane change goes on, from where it waited
        let t3 = t2 + 0.1;
        assert_eq!(c.gate(t3, &at(t3), &[]), GateOutcome::Open);
        assert!((c.taper_end_m("r") - 250.0 - moved).abs() < 1e-9);
        assert!(c.target("r", t3 + 0.1).unwrap().offset[0] > n2);
        // kept level all the way: it waits until its lane change would end within 5 m of the
        // lane's end at 300 m, then it cannot wait any longer
        let mut t = t3 + 0.1;
        let mut last = GateOutcome::Deferred;
        while t < t3 + 10.0 && last == GateOutcome::Deferred {
            last = c.gate(t, &at(t), &[level(t)]);
            t += 0.1;
        }
        assert_eq!(last, GateOutcome::Exhausted);
        let end = c.taper_end_m("r");
        assert!(end <= 295.0 && end > 290.0, "{end}");
    }

    #[test]
    fn mainline_slot_is_constant_speed_and_target_follows_it() {
        let mut c = Coordinator::new(settings());
        let m = obs("m", MergeLane::Mainline, 10.0, 20.0);
        c.admit(2.0, &m, &[]).unwrap();
        let tg = c.target("m", 4.5).unwrap();
        assert!((tg.profile.s - 60.0).abs() < 1e-12);
        assert_eq!(tg.offset, [0.0; 3]);
    }

    /// A coordinator whose guard brakes at 4 m/s² only (no escalation) with one mainline slot
    /// "m" at 10 m, 25 m/s from t = 0.
    fn ordinary_braking_with_one_slot() -> Coordinator {
        let mut c = Coordinator::new(CoordinatorSettings {
            guard: GuardSettings {
                emergency_mps2: 4.0,
                ..GuardSettings::default()
            },
            ..settings()
        });
        c.admit(0.0, &obs("m", MergeLane::Mainline, 10.0, 25.0), &[])
            .unwrap();
        c
    }

    #[test]
    fn guard_brakes_a_mainline_slot_to_the_scaled_leader_speed() {
        let mut c = ordinary_braking_with_one_slot();
        // 52 m needed behind a 20 m/s leader (2 + 0.5·25 + 225/6): at 52 m nothing happens
        let far = LeaderGap {
            gap_m: 52.0,
            v_mps: 20.0,
        };
        assert!(!c.guard("m", 0.0, 25.0, Some(far), &[]).unwrap());
        assert!(!c.guard("m", 0.0, 25.0, None, &[]).unwrap());
        // at 26 m: brake to 20 · 26 / 52 = 10 m/s; 0.4 s + 3.35 s at −4 m/s² + 0.4 s,
        // mean 17.5 m/s over 4.15 s = 72.625 m, then 10 m/s
        let near = LeaderGap {
            gap_m: 26.0,
            v_mps: 20.0,
        };
        assert!(c.guard("m", 0.0, 25.0, Some(near), &[]).unwrap());
        let e = c.target("m", 4.15).unwrap().profile;
        assert!((e.v - 10.0).abs() < 1e-9 && e.a.abs() < 1e-9, "{e:?}");
        let tg = c.target("m", 10.0).unwrap().profile;
        assert!(
            (tg.s - (10.0 + 72.625 + 10.0 * 5.85)).abs() < 1e-9,
            "{tg:?}"
        );
        // the plan others are predicted with follows the new profile
        let p = c.slot("m").unwrap().plan.track.at(10.0).unwrap();
        assert!((p.s - tg.s).abs() < 1e-9);
    }

    /// Too close for 4 m/s²: 25 m/s, 26 m behind a 20 m/s leader that may brake at 4 m/s²
    /// needs 625 / (2 · (26 − 1 − 12.5 + 50)) = 5.0 m/s², × 1.2 = 6.0, capped at the
    /// emergency 5.5: 0.55 s ramps at 10 m/s³ (1.5125 m/s each) and 11.975 / 5.5 = 2.177 s at
    /// −5.5 m/s², down to the same 10 m/s in 3.277 s instead of 4.15.
    #[test]
    fn guard_brakes_harder_when_the_ordinary_braking_is_too_late() {
        let mut c = Coordinator::new(settings());
        c.admit(0.0, &obs("m", MergeLane::Mainline, 10.0, 25.0), &[])
            .unwrap();
        let near = LeaderGap {
            gap_m: 26.0,
            v_mps: 20.0,
        };
        assert!(c.guard("m", 0.0, 25.0, Some(near), &[]).unwrap());
        let p = &c.slot("m").unwrap().profile;
        let t_end = 0.55 + 11.975 / 5.5 + 0.55;
        assert!((p.end_time() - t_end).abs() < 1e-9, "{}", p.end_time());
        let e = p.state_at(t_end);
        assert!((e.v - 10.0).abs() < 1e-9 && e.a.abs() < 1e-9, "{e:?}");
        assert!((p.state_at(1.0).a + 5.5).abs() < 1e-9);
    }

    /// A slot the guard braked resumes its own speed once the way is clear: 25 m/s braked to
    /// 10 m/s (as above, ending at 4.15 s); behind a faster leader it comes up to the leader's
    /// speed, and with nobody ahead back to 25 m/s with the S-curve at 2 m/s² and 1.5 m/s³
    /// (15 → 25 m/s: two 1.333 s ramps giving 2.667 m/s, 3.667 s at 2 m/s²).
    #[test]
    fn a_braked_slot_resumes_its_speed_when_the_way_is_clear() {
        let mut c = ordinary_braking_with_one_slot();
        let near = LeaderGap {
            gap_m: 26.0,
            v_mps: 20.0,
        };
        assert!(c.guard("m", 0.0, 25.0, Some(near), &[]).unwrap());
        // still braking at 2 s: nothing resumes before the braking has ended
        assert!(!c.guard("m", 2.0, 17.0, None, &[]).unwrap());
        assert!((c.slot("m").unwrap().profile.end_time() - 4.15).abs() < 1e-9);
        // a leader 30 m ahead at 10.2 m/s: not 0.5 m/s faster, the slot stays at 10 m/s
        let slow = LeaderGap {
            gap_m: 30.0,
            v_mps: 10.2,
        };
        assert!(!c.guard("m", 5.0, 10.0, Some(slow), &[]).unwrap());
        assert!((c.slot("m").unwrap().profile.end_time() - 4.15).abs() < 1e-9);
        // a 15 m/s leader 30 m ahead (≥ 1.2 × the 12 m the guard keeps at 10 m/s behind it;
        // < 1.5 × the 81 m it keeps at 25 m/s): up to the leader's speed
        let faster = LeaderGap {
            gap_m: 30.0,
            v_mps: 15.0,
        };
        assert!(!c.guard("m", 5.0, 10.0, Some(faster), &[]).unwrap());
        let p = c.slot("m").unwrap().profile.clone();
        let e = p.state_at(p.end_time());
        assert!((e.v - 15.0).abs() < 1e-9, "{e:?}");
        // then nobody ahead: back to the slot's own 25 m/s
        assert!(!c.guard("m", p.end_time(), 15.0, None, &[]).unwrap());
        let p2 = c.slot("m").unwrap().profile.clone();
        let dur = 2.0 * 2.0 / 1.5 + (10.0 - 2.0 * 2.0 / 1.5) / 2.0;
        assert!((p2.end_time() - p.end_time() - dur).abs() < 1e-9);
        assert!((p2.state_at(p2.end_time()).v - 25.0).abs() < 1e-9);
    }

    /// A held ramp vehicle the guard brakes still stops at its hold station: r1 (0 m, 14 m/s)
    /// is held to stop at 250 − (12.5 · (12.5 + 4/3) + 5) = 72.08 m; 1 s later, still
    /// cruising, a 4 m/s vehicle 10 m ahead (2 + 0.5 · 14 + (196 − 16) / 6 = 39 m needed) makes
    /// the guard brake it to 4 · 10 / 39 = 1.03 m/s. The plan then ends at rest at 72.08 m,
    /// where the braking profile alone would leave it rolling on at 1.03 m/s past the hold
    /// station (a held vehicle so re-based stood in the taper and blocked the merge, 2000 + 550
    /// veh/h, seed 2).
    #[test]
    fn a_held_vehicle_braked_by_the_guard_still_stops_at_its_hold_station() {
        let mut c = Coordinator::new(settings());
        let r1 = obs("r1", MergeLane::Ramp, 0.0, 14.0);
        assert_eq!(
            c.admit(0.0, &r1, &dense_mainline()).unwrap(),
            SlotStatus::Held
        );
        let stop = 250.0 - (12.5 * (12.5 + 4.0 / 3.0) + 5.0);
        let slow = LeaderGap {
            gap_m: 10.0,
            v_mps: 4.0,
        };
        assert!(c.guard("r1", 1.0, 14.0, Some(slow), &[]).unwrap());
        let p = c.slot("r1").unwrap().profile.clone();
        // braking starts at once from the cruise
        assert!(p.state_at(1.5).a < -1.0, "{:?}", p.state_at(1.5));
        let e = p.state_at(p.end_time());
        assert!((e.s - stop).abs() < 1e-6 && e.v.abs() < 1e-9, "{e:?}");
        assert!(c.slot("r1").unwrap().held);
    }

    /// Mainline vehicles 20 m apart at 25 m/s: no gap for a ramp vehicle anywhere.
    fn dense_mainline() -> Vec<Observation> {
        (0..100)
            .map(|i| {
                let s = -1000.0 + 20.0 * f64::from(i);
                obs(&format!("m{i:03}"), MergeLane::Mainline, s, 25.0)
            })
            .collect()
    }

    #[test]
    fn ramp_vehicles_without_a_safe_slot_are_held_in_a_queue_and_released_when_a_gap_opens() {
        let mut c = Coordinator::new(settings());
        let main = dense_mainline();
        let r1 = obs("r1", MergeLane::Ramp, 0.0, 14.0);
        assert_eq!(c.admit(0.0, &r1, &main).unwrap(), SlotStatus::Held);
        // restart from rest to 25 m/s with 2 m/s², 1.5 m/s³ takes 12.5 · (12.5 + 4/3) m;
        // plus 5 m that is longer than taper + 2 m = 102 m
        let stop = 250.0 - (12.5 * (12.5 + 4.0 / 3.0) + 5.0);
        assert!((c.hold_station_m() - stop).abs() < 1e-9);
        let tg = c.target("r1", 60.0).unwrap();
        assert!((tg.profile.s - stop).abs() < 1e-9 && tg.profile.v.abs() < 1e-9);
        assert_eq!(tg.offset, [-3.0, 0.0, 0.0]);
        // the next ramp vehicle queues a length and 3 m behind it
        let r2 = obs("r2", MergeLane::Ramp, -30.0, 14.0);
        assert_eq!(c.admit(0.0, &r2, &main).unwrap(), SlotStatus::Held);
        let t2 = c.target("r2", 60.0).unwrap().profile;
        assert!((t2.s - (stop - 4.8 - 3.0)).abs() < 1e-9, "{t2:?}");
        // r2 cannot be planned while r1 is held ahead of it
        let r2_stopped = obs("r2", MergeLane::Ramp, stop - 7.8, 0.0);
        let lone = [obs("m", MergeLane::Mainline, 2000.0, 25.0)];
        assert_eq!(
            c.verify(30.0, &r2_stopped, &lone).unwrap(),
            SlotStatus::Held
        );
        // the mainline clears: r1 gets a safe slot from rest, at the full merge speed
        let r1_stopped = obs("r1", MergeLane::Ramp, stop, 0.0);
        assert_eq!(
            c.verify(30.0, &r1_stopped, &lone).unwrap(),
            SlotStatus::Replanned
        );
        let s1 = c.slot("r1").unwrap();
        assert!(!s1.held && s1.analysis.as_ref().unwrap().safe);
        let at = c.target("r1", s1.merge_time_s.unwrap()).unwrap().profile;
        assert!(
            (at.s - 250.0).abs() < 1e-6 && (at.v - 25.0).abs() < 1e-6,
            "{at:?}"
        );
    }

    #[test]
    fn mainline_slot_slows_down_rather_than_spoil_a_ramp_slot() {
        let mut c = Coordinator::new(settings());
        let m1 = obs("m1", MergeLane::Mainline, 1000.0, 25.0);
        let r = obs("r", MergeLane::Ramp, 0.0, 25.0);
        assert_eq!(
            c.admit(0.0, &r, std::slice::from_ref(&m1)).unwrap(),
            SlotStatus::Assigned
        );
        let t_m = c.slot("r").unwrap().merge_time_s.unwrap();
        // a mainline vehicle at 25 m/s that would be 10 m behind r's rear at the merge
        let s0 = 250.0 - 4.8 - 10.0 - 25.0 * t_m;
        let m2 = obs("m2", MergeLane::Mainline, s0, 25.0);
        c.admit(0.0, &m2, &[r.clone(), m1]).unwrap();
        let p = c.target("m2", t_m).unwrap().profile;
        // required behind r: lag 1.0 + lead 0.5 + 2 m + 1 s · v(m2)
        let gap = 250.0 - 4.8 - p.s;
        assert!(gap >= 3.5 + p.v - 1e-6, "gap {gap} at {p:?}");
        // at its entry speed it would have had 10 m < 3.5 + 25 m: it slowed down
        assert!(p.v < 25.0);
    }

    #[test]
    fn unplanned_ramp_vehicles_are_predicted_stopping_at_the_lane_end_and_merged() {
        let c = Coordinator::new(settings());
        let h = obs("h", MergeLane::Ramp, 200.0, 20.0);
        let p = c.predictions(0.0, "x", &[h]).unwrap();
        assert_eq!(p.len(), 2);
        let stay = p[0].track.at(10.0).unwrap();
        assert!((stay.s - 300.0).abs() < 1e-9 && stay.v == 0.0 && stay.n == -3.0);
        assert!((p[0].track.at(3.0).unwrap().s - 260.0).abs() < 1e-9);
        let merged = p[1].track.at(10.0).unwrap();
        assert_eq!(p[1].id, "h~merged");
        assert!((merged.s - 400.0).abs() < 1e-9 && merged.n == 0.0);
    }
}
