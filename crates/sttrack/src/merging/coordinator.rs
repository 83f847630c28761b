//! The central merge coordinator of a co-simulation: space-time slots for connected vehicles
//! entering a control zone before the merge, checked every step against what the other
//! vehicles actually do, re-planned when a slot becomes infeasible.
//!
//! Pure logic: the caller observes the vehicles (station of the front in the merge frame,
//! lateral offset, speed) and asks for targets. Vehicles without a slot (human drivers,
//! vehicles outside the zone) are predicted at constant speed on their lane. Mainline
//! connected vehicles get a constant-speed slot at their entry speed (mainline priority:
//! their plans are kept); a ramp vehicle gets the earliest safe merge slot of [`plan_merge`]
//! against the predictions and the slots already given, so no slot is ever assigned whose
//! planned gap is below the required one (the safe spatiotemporal distance).

use super::{
    JerkProfile, LaneTrack, MergeAnalysis, MergeError, MergeGeometry, PlannedVehicle, ProfileState,
    RampArrival, SlotOutcome, SlotSettings, VehicleSpec, analyze_merge, plan_merge, taper_offset,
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
}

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
}

/// The coordinator: the slots given so far.
#[derive(Debug, Clone)]
pub struct Coordinator {
    settings: CoordinatorSettings,
    slots: BTreeMap<String, Slot>,
}

impl Coordinator {
    /// A coordinator without slots.
    pub fn new(settings: CoordinatorSettings) -> Self {
        Self {
            settings,
            slots: BTreeMap::new(),
        }
    }

    /// The slot of `id`.
    pub fn slot(&self, id: &str) -> Option<&Slot> {
        self.slots.get(id)
    }

    /// Removes the slot of `id` (the vehicle left the zone); returns it.
    pub fn release(&mut self, id: &str) -> Option<Slot> {
        self.slots.remove(id)
    }

    /// The target of `id` at `t` (s).
    pub fn target(&self, id: &str, t: f64) -> Option<SlotTarget> {
        let slot = self.slots.get(id)?;
        let p = slot.profile.state_at(t);
        let offset = match slot.lane {
            MergeLane::Mainline => [0.0; 3],
            MergeLane::Ramp => taper_offset(
                self.settings.geometry.merge_station_m - p.s,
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
                let profile = JerkProfile {
                    t0: t,
                    s0: who.s_m,
                    v0: who.v_mps,
                    a0: 0.0,
                    segments: Vec::new(),
                };
                let plan = self.constant_speed(t, who)?;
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
                    },
                );
                Ok(SlotStatus::Assigned)
            }
            MergeLane::Ramp => self.plan_ramp(t, who, others, None),
        }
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
            other => Ok(other),
        }
    }

    fn plan_ramp(
        &mut self,
        t: f64,
        who: &Observation,
        others: &[Observation],
        previous: Option<&Slot>,
    ) -> Result<SlotStatus, MergeError> {
        let mainline = self.predictions(t, &who.id, others)?;
        let arrival = RampArrival {
            id: who.id.clone(),
            spec: who.spec,
            t_s: t,
            distance_to_merge_m: (self.settings.geometry.merge_station_m - who.s_m).max(0.0),
            v_mps: who.v_mps.max(0.0),
        };
        let outcome = plan_merge(
            &arrival,
            &mainline,
            &self.settings.geometry,
            &self.settings.slot,
        )?;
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

    /// Everybody but `except`: slotted vehicles by their plans, the others at constant speed.
    fn predictions(
        &self,
        t: f64,
        except: &str,
        others: &[Observation],
    ) -> Result<Vec<PlannedVehicle>, MergeError> {
        let mut out = Vec::with_capacity(others.len());
        for o in others.iter().filter(|o| o.id != except) {
            match self.slots.get(&o.id) {
                Some(s) if s.plan.track.end() > t => out.push(s.plan.clone()),
                _ => out.push(self.constant_speed(t, o)?),
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::merging::{Envelope, Priority, SpacingRule};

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

    #[test]
    fn mainline_slot_is_constant_speed_and_target_follows_it() {
        let mut c = Coordinator::new(settings());
        let m = obs("m", MergeLane::Mainline, 10.0, 20.0);
        c.admit(2.0, &m, &[]).unwrap();
        let tg = c.target("m", 4.5).unwrap();
        assert!((tg.profile.s - 60.0).abs() < 1e-12);
        assert_eq!(tg.offset, [0.0; 3]);
    }
}
