//! The lane-change gate: a ramp vehicle crosses into the mainline lane only into a gap that
//! keeps the spacing rule's distance to the vehicles in that lane as they drive.
//!
//! A slot's lane change is a taper fixed in space (it ends at the merge station), and the slot
//! is checked against the plans and predictions the coordinator had when it gave or re-checked
//! it. When the traffic in the lane does something else (a mainline vehicle braked behind
//! another merge, a held vehicle restarts into a queue), the vehicle would still cross the lane
//! line at the same station. The gate looks at the crossing shortly before it: with every
//! vehicle in the lane at its measured speed, is the gap at the crossing and over the seconds
//! after it at least the spacing rule's distance plus the two envelopes? If not, the lateral
//! motion waits (the taper moves downstream with the vehicle) until it is, as long as the
//! acceleration lane leaves room to finish it.

use super::{Coordinator, MergeLane, Observation, SpacingRule};

/// How long before its front crosses the lane line the gate judges a lane change, s. The gap
/// is judged from measured speeds held constant, which stay good for a few seconds; 2 s at
/// 25 m/s is 50 m, a third of a 150 m taper.
pub const GATE_LOOKAHEAD_S: f64 = 2.0;

/// How long after the crossing the gap must still hold at constant speeds, s (a faster
/// follower closes in after the crossing).
pub const GATE_HOLD_S: f64 = 3.0;

/// A deferred lane change must still end this far before the acceleration lane's end, m.
pub const GATE_END_MARGIN_M: f64 = 5.0;

/// Instants at which [`gap_is_open`] judges the gap: the crossing and this many more, evenly
/// over [`GATE_HOLD_S`] after it.
pub const GATE_SAMPLES: usize = 6;

/// Whether `me` keeps at least the spacing rule's gap plus both vehicles' envelopes (the
/// follower's lag, the leader's lead) to every vehicle of `in_lane` when its front crosses into
/// the lane in `in_s` seconds and over [`GATE_HOLD_S`] after it. `me_at` is `me`'s front
/// station (merge frame, m) and speed (m/s) at the crossing and at the [`GATE_SAMPLES`]
/// instants after it (its slot's plan); the others drive at their measured speed. A vehicle
/// level with `me` (neither a length ahead nor behind) closes the gate.
///
/// ```
/// use sttrack::merging::{Envelope, Observation, MergeLane, SpacingRule, VehicleSpec, gap_is_open};
/// let rule = SpacingRule::TimeGap { time_gap_s: 1.0, standstill_m: 2.0 };
/// let car = VehicleSpec::car(Envelope::ZERO);
/// let obs = |id: &str, s_m: f64, v_mps: f64| Observation {
///     id: id.into(), lane: MergeLane::Mainline, s_m, v_mps, spec: car,
/// };
/// let me = obs("r", 150.0, 20.0);
/// // crossing at 170 m in 1 s at a constant 20 m/s
/// let at: Vec<(f64, f64)> = (0..=6).map(|k| (170.0 + 20.0 * 0.5 * k as f64, 20.0)).collect();
/// // a leader at 25 m/s whose rear is 20 m ahead at the crossing: 2 + 1·20 = 22 m are needed
/// // (the gap then grows)
/// let lead = obs("m", 170.0 + 20.0 + 4.8 - 25.0, 25.0);
/// assert!(!gap_is_open(&rule, &me, 1.0, &at, &[lead.clone()]));
/// let lead = obs("m", 170.0 + 22.5 + 4.8 - 25.0, 25.0);
/// assert!(gap_is_open(&rule, &me, 1.0, &at, &[lead]));
/// ```
pub fn gap_is_open(
    rule: &SpacingRule,
    me: &Observation,
    in_s: f64,
    me_at: &[(f64, f64)],
    in_lane: &[Observation],
) -> bool {
    me_at.iter().enumerate().all(|(k, &(s_me, v_me))| {
        #[allow(clippy::cast_precision_loss)]
        let dt = GATE_HOLD_S * k as f64 / GATE_SAMPLES as f64;
        in_lane.iter().filter(|o| o.id != me.id).all(|o| {
            let s_o = o.s_m + o.v_mps * (in_s + dt);
            if s_o >= s_me {
                let gap = s_o - o.spec.length_m - s_me;
                gap >= rule.spacing_m(v_me, o.v_mps)
                    + me.spec.envelope.max_lead_m
                    + o.spec.envelope.max_lag_m
            } else {
                let gap = s_me - me.spec.length_m - s_o;
                gap >= rule.spacing_m(o.v_mps, v_me)
                    + o.spec.envelope.max_lead_m
                    + me.spec.envelope.max_lag_m
            }
        })
    })
}

/// What [`Coordinator::gate`] did to a ramp vehicle's lane change.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GateOutcome {
    /// Nothing to judge (no ramp slot, held, already across the lane line, or the crossing
    /// more than [`GATE_LOOKAHEAD_S`](super::GATE_LOOKAHEAD_S) away), or the gap is open.
    Open,
    /// The gap is not open: the lateral motion waits this step.
    Deferred,
    /// The gap is not open, but the acceleration lane leaves no room to wait: the lane
    /// change goes on (the following guard is what is left).
    Exhausted,
}

/// A lane change the gate has moved downstream.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Deferral {
    /// Metres added to the merge station where the vehicle's taper ends.
    pub(super) extra_m: f64,
    /// The slot profile's station when the gate last looked, m.
    pub(super) last_s_m: f64,
    /// Whether the gate made it wait when it last looked.
    pub(super) waiting: bool,
}

impl Coordinator {
    /// Where the lane change of `id` ends, m (merge frame): the merge station, moved
    /// downstream by as far as [`Self::gate`] made it wait.
    pub fn taper_end_m(&self, id: &str) -> f64 {
        self.settings.geometry.merge_station_m + self.deferred.get(id).map_or(0.0, |d| d.extra_m)
    }

    /// The lane-change gate of the ramp vehicle `who` at `t` (s): when its slot's front is
    /// due to cross the lane line (half-way along the taper) within
    /// [`GATE_LOOKAHEAD_S`](GATE_LOOKAHEAD_S), the crossing is judged by
    /// [`gap_is_open`](gap_is_open) against `in_lane` (the vehicles in the mainline
    /// lane, as measured); when the gap is not open the vehicle's lateral motion waits this
    /// step (its taper moves downstream by as far as its slot's front moved), unless the lane
    /// change would then end within [`GATE_END_MARGIN_M`](GATE_END_MARGIN_M) of the
    /// acceleration lane's end. Call it every step for every ramp vehicle with a slot.
    pub fn gate(&mut self, t: f64, who: &Observation, in_lane: &[Observation]) -> GateOutcome {
        let Some(slot) = self.slots.get(&who.id) else {
            return GateOutcome::Open;
        };
        if slot.lane != MergeLane::Ramp || slot.held {
            return GateOutcome::Open;
        }
        let p = slot.profile.state_at(t);
        let st = &self.settings.slot;
        let end = self.taper_end_m(&who.id);
        let d = self.deferred.entry(who.id.clone()).or_insert(Deferral {
            extra_m: 0.0,
            last_s_m: p.s,
            waiting: false,
        });
        // how far its front moved while it waited (from the step it began to wait on)
        let moved = if d.waiting {
            (p.s - d.last_s_m).max(0.0)
        } else {
            0.0
        };
        d.last_s_m = p.s;
        d.waiting = false;
        let cross_m = end - 0.5 * st.taper_length_m;
        let to_cross = cross_m - p.s;
        let v = p.v.max(0.5);
        if to_cross <= 0.0 || to_cross > v * GATE_LOOKAHEAD_S {
            return GateOutcome::Open;
        }
        // the vehicle's own plan from about the crossing on (now + to_cross / v)
        let in_s = to_cross / v;
        let me_at: Vec<(f64, f64)> = (0..=GATE_SAMPLES)
            .map(|k| {
                #[allow(clippy::cast_precision_loss)]
                let dt = GATE_HOLD_S * k as f64 / GATE_SAMPLES as f64;
                let q = slot.profile.state_at(t + in_s + dt);
                (q.s, q.v)
            })
            .collect();
        if gap_is_open(&st.spacing, who, in_s, &me_at, in_lane) {
            return GateOutcome::Open;
        }
        if end + moved > self.settings.ramp_end_m - GATE_END_MARGIN_M {
            return GateOutcome::Exhausted;
        }
        d.extra_m += moved;
        d.waiting = true;
        GateOutcome::Deferred
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::merging::{Envelope, MergeLane, VehicleSpec};

    fn obs(id: &str, s_m: f64, v_mps: f64) -> Observation {
        Observation {
            id: id.into(),
            lane: MergeLane::Mainline,
            s_m,
            v_mps,
            spec: VehicleSpec::car(Envelope::ZERO),
        }
    }

    /// A faster follower: 40 m behind the crossing at 28 m/s against 20 m/s. At the crossing
    /// the gap is 40 − 4.8 = 35.2 m against the 30 m its speed needs (2 + 28), but it closes at
    /// 8 m/s: after 3 s it is 11.2 m. The gate stays shut; 70 m behind (gap 41.2 m after 3 s
    /// ≥ 30) it opens.
    #[test]
    fn a_follower_closing_in_after_the_crossing_shuts_the_gate() {
        let rule = SpacingRule::TimeGap {
            time_gap_s: 1.0,
            standstill_m: 2.0,
        };
        let me = obs("r", 150.0, 20.0);
        let at: Vec<(f64, f64)> = (0..=GATE_SAMPLES)
            .map(|k| (170.0 + 20.0 * 0.5 * k as f64, 20.0))
            .collect();
        let near = obs("m", 170.0 - 40.0 - 28.0, 28.0);
        assert!(!gap_is_open(&rule, &me, 1.0, &at, &[near]));
        let far = obs("m", 170.0 - 70.0 - 28.0, 28.0);
        assert!(gap_is_open(&rule, &me, 1.0, &at, &[far]));
        assert!(gap_is_open(&rule, &me, 1.0, &at, &[]));
    }

    /// The ramp vehicle accelerating after the crossing (its plan, not a constant speed): a
    /// leader 30 m ahead at a constant 20 m/s is enough at the crossing (22 m needed at 20 m/s)
    /// but not once the ramp vehicle has reached 28 m/s 3 s later, having gained 12 m (gap
    /// 18 m against 30 m).
    #[test]
    fn the_ramp_vehicles_own_acceleration_counts() {
        let rule = SpacingRule::TimeGap {
            time_gap_s: 1.0,
            standstill_m: 2.0,
        };
        let me = obs("r", 150.0, 20.0);
        // a = 8/3 m/s² from 20 m/s: s = 170 + 20 t + 4/3 t²
        let at: Vec<(f64, f64)> = (0..=GATE_SAMPLES)
            .map(|k| {
                let t = 0.5 * k as f64;
                (170.0 + 20.0 * t + 4.0 / 3.0 * t * t, 20.0 + 8.0 / 3.0 * t)
            })
            .collect();
        let lead = obs("m", 170.0 + 30.0 + 4.8 - 20.0, 20.0);
        assert!(!gap_is_open(
            &rule,
            &me,
            1.0,
            &at,
            std::slice::from_ref(&lead)
        ));
        let constant: Vec<(f64, f64)> = (0..=GATE_SAMPLES)
            .map(|k| (170.0 + 20.0 * 0.5 * k as f64, 20.0))
            .collect();
        assert!(gap_is_open(&rule, &me, 1.0, &constant, &[lead]));
    }
}
