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

use super::{Observation, SpacingRule};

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
