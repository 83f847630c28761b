//! Preemptive on-ramp merging: safe spatiotemporal distances from tracking-error envelopes.
//!
//! In a preemptive holistic collaborative system a central unit assigns every vehicle a
//! trajectory in space and time before it reaches the merge. The gap it must reserve between a
//! ramp vehicle and the mainline vehicles depends on how well the vehicles track those plans:
//! this module turns measured tracking-error envelopes (maximum lead, lag and lateral
//! deviation, see [`Envelope`]) into that *safe spatiotemporal distance*, checks plans against
//! it ([`analyze_merge`]) and plans merges with it ([`plan_merge`]).
//!
//! # Model
//!
//! All vehicles are described in one *merge frame*: station `s` (m) along the mainline lane that
//! the ramp joins and signed lateral offset `n` (m, left positive) from its centre line
//! ([`LaneTrack`]). `s` is the position of the vehicle's **front**. Under its envelope a vehicle
//! occupies the tube `[s − lag − length, s + lead]` longitudinally and
//! `[n − width/2 − lateral, n + width/2 + lateral]` laterally. While the lateral bands of the
//! ramp vehicle and a mainline vehicle overlap, the longitudinal gap between the leader's rear
//! and the follower's front must be at least
//!
//! `required = lag(leader) + lead(follower) + spacing(v_follower, v_leader)`
//!
//! where the spacing rule is a constant time gap plus standstill distance or the RSS safe
//! longitudinal distance ([`SpacingRule`]). This is checked for the mainline vehicle ahead of
//! the ramp vehicle and the one behind it ([`PairAnalysis`]).

mod analysis;
mod coordinator;
mod error;
mod feasibility;
mod gate;
mod guard;
mod lane_path;
mod on_road;
mod profile;
mod simulate;
mod slot;
mod spacing;
mod start_bound;
mod track;
mod vehicle;

pub use analysis::{
    MergeAnalysis, MergeGeometry, PairAnalysis, PairSide, PlannedVehicle, TTC_HORIZON_S,
    analyze_merge, lane_capacity_veh_h,
};
pub use coordinator::HOLD_BEFORE_TAPER_M;
pub use coordinator::{
    Coordinator, CoordinatorSettings, MergeLane, Observation, Slot, SlotStatus, SlotTarget,
};
pub use error::MergeError;
pub use feasibility::{
    DEFAULT_MAX_LATERAL_ACCEL_MPS2, Infeasible, Limit, LimitExcess, MotionLimits, RampCurves,
    RampOnRoad, check_plan_limits, limit_excesses, ramp_curves,
};
pub use gate::{
    GATE_END_MARGIN_M, GATE_HOLD_S, GATE_LOOKAHEAD_S, GATE_SAMPLES, GateOutcome, gap_is_open,
};
pub use guard::{
    GUARD_RESPONSE_S, GuardSettings, LeaderGap, brake_profile, guard_decel_mps2, guard_gap_m,
    guard_speed, hold_profile, lane_end_track, reachable_speed, sample_profile,
};
pub use lane_path::TaperedLane;
pub use on_road::{MergeRoads, UNPROJECTED_RAMP_OFFSET_M, lane_trajectory};
pub use profile::{JerkProfile, JerkSegment, ProfileState, SpeedChange};
pub use simulate::{
    MergeSimSettings, SeedRun, SimVehicle, max_envelope, measured_envelopes, simulate_merge,
    simulate_merge_observed, with_envelope,
};
pub use slot::{
    Priority, RampArrival, ScheduledArrival, SlotOutcome, SlotPlan, SlotSettings, plan_merge,
    taper_offset,
};
pub use spacing::{RssParams, SpacingRule};
pub use start_bound::{BrakingResponse, forced_lead_m};
pub use track::{LaneTrack, TrackSample};
pub use vehicle::{Envelope, VehicleSpec};
