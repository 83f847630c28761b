//! The `[limits]` section of a merge scenario: the car whose acceleration, braking and
//! friction bound the plans, and the largest lateral acceleration a plan may ask.

use super::scenario::LoadedScenario;
use super::{MergeFileError, syntax};
use serde::{Deserialize, Serialize};
use sttrack::merging::{
    DEFAULT_MAX_LATERAL_ACCEL_MPS2, MergeError, MotionLimits, RampOnRoad, SlotPlan,
    check_plan_limits,
};
use sttrack::trajectory::Trajectory;
use sttrack::vehicle::VehicleParams;

/// Limits every merge plan must keep on the road (`[limits]`, optional; every key has a
/// default): a plan that asks more lateral acceleration on a curve, more acceleration or more
/// braking than these is refused, naming the vehicle, the station and what would work.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct ScenarioLimits {
    /// Vehicle preset whose acceleration (`max_accel_mps2` less driving resistance), braking
    /// (`min_accel_mps2`) and tyre friction (`friction_mu`) bound the plans (default
    /// `default`, the mid-size car of `sttrack simulate`: 3 m/s², 6 m/s², μ = 1; also
    /// `bmw320i`, `lincoln-mkz`, `ideal`).
    pub vehicle: String,
    /// Largest lateral acceleration `v²·|κ|` a plan may ask, m/s² (default 2.0, the target
    /// planner's default; capped by friction μ·g). 1.5–3 m/s² is comfortable.
    pub max_lateral_accel_mps2: f64,
}

impl Default for ScenarioLimits {
    fn default() -> Self {
        Self {
            vehicle: "default".into(),
            max_lateral_accel_mps2: DEFAULT_MAX_LATERAL_ACCEL_MPS2,
        }
    }
}

impl LoadedScenario {
    /// The scenario's motion limits (`[limits]` or its defaults).
    pub fn motion_limits(&self) -> Result<MotionLimits, MergeFileError> {
        let l = &self.scenario.limits;
        let vehicle = VehicleParams::preset(&l.vehicle)
            .map_err(|e| syntax(&self.path, format!("limits.vehicle: {e}")))?;
        let a = l.max_lateral_accel_mps2;
        if !(a.is_finite() && a > 0.0) {
            return Err(syntax(
                &self.path,
                format!("limits.max_lateral_accel_mps2 = {a}: expected a finite positive number"),
            ));
        }
        Ok(MotionLimits {
            vehicle,
            max_lateral_accel_mps2: a,
        })
    }

    /// Refuses `plan` when a vehicle's trajectory on the road (`ramp` for the ramp vehicle,
    /// `mainline` by id in plan order) asks more than [`Self::motion_limits`]
    /// ([`check_plan_limits`]); the error names the scenario file, the vehicle, the station,
    /// needed against allowed and what would work.
    pub fn check_limits(
        &self,
        plan: &SlotPlan,
        ramp: &Trajectory,
        mainline: &[(&str, &Trajectory)],
    ) -> Result<(), MergeFileError> {
        let limits = self.motion_limits()?;
        let p = &plan.profile;
        let top = p.v0.max(plan.cruise_speed_mps).max(plan.merge_speed_mps);
        let on_road = RampOnRoad {
            id: &plan.ramp.id,
            trajectory: ramp,
            start_station_m: self.scenario.ramp.station_m,
            top_speed_mps: top,
            taper_length_m: self.scenario.planning.taper_length_m,
        };
        match check_plan_limits(&self.roads(), &on_road, mainline, &limits) {
            Some(why) => Err(MergeFileError::Merge {
                path: self.path.clone(),
                source: MergeError::Infeasible(why),
            }),
            None => Ok(()),
        }
    }
}
