//! Whether a merge plan asks more of a car than it has: lateral acceleration on the road's
//! curves, acceleration and braking.
//!
//! The slot planner ([`plan_merge`](super::plan_merge)) works in the merge frame and bounds
//! only the plan's own acceleration and jerk; the curves of the real ramp are not part of it.
//! [`limit_excesses`] checks a vehicle's planned trajectory on the road (from
//! [`MergeRoads::ramp_on_road`](super::MergeRoads::ramp_on_road) or
//! [`lane_trajectory`](super::lane_trajectory)) sample by sample against the same limits the
//! target planner keeps ([`crate::planning::vehicle_limits`]):
//!
//! - lateral acceleration `v²·|κ|` at most [`MotionLimits::lateral_mps2`]: the plan's
//!   `max_lateral_accel_mps2` (default [`DEFAULT_MAX_LATERAL_ACCEL_MPS2`], the target
//!   planner's default) capped by tyre friction `μ·g`;
//! - acceleration at most what the powertrain leaves after driving resistance at the sample's
//!   speed, `max_accel_mps2 − c_rr·g − ½ρc_dA·v²/m` (flat road);
//! - braking at most `−min_accel_mps2`.

use super::on_road::MergeRoads;
use crate::road::ReferencePath;
use crate::trajectory::Trajectory;
use crate::vehicle::{G, VehicleParams};
use serde::Serialize;

/// Default largest lateral acceleration of a merge plan, m/s²: the target planner's default
/// (`PlanSettings::default().max_lateral_accel`). 1.5–3 m/s² is comfortable for passenger cars;
/// tyre friction (`μ·g`, 9.81 m/s² on a dry road) caps whatever is asked.
pub const DEFAULT_MAX_LATERAL_ACCEL_MPS2: f64 = 2.0;

/// The limits a merge plan must keep.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionLimits {
    /// The car: acceleration (`max_accel_mps2` less driving resistance), braking
    /// (`min_accel_mps2`) and friction (`friction_mu`).
    pub vehicle: VehicleParams,
    /// Largest lateral acceleration asked of the plan, m/s² (before the friction cap).
    pub max_lateral_accel_mps2: f64,
}

impl MotionLimits {
    /// Lateral acceleration allowed, m/s²: `max_lateral_accel_mps2` capped by `μ·g`.
    pub fn lateral_mps2(&self) -> f64 {
        self.max_lateral_accel_mps2
            .min(self.vehicle.friction_mu * G)
    }

    /// Acceleration the car has at `v_mps`, m/s² (flat road).
    pub fn accel_mps2(&self, v_mps: f64) -> f64 {
        self.vehicle.max_accel_mps2 - self.vehicle.resistance_mps2(v_mps)
    }

    /// Braking the car has, m/s² (positive).
    pub fn decel_mps2(&self) -> f64 {
        -self.vehicle.min_accel_mps2
    }
}

/// Which limit a plan exceeds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Limit {
    /// `v²·|κ|` on a curve.
    LateralAcceleration,
    /// Speeding up.
    Acceleration,
    /// Slowing down.
    Braking,
}

impl Limit {
    /// The limit's name in messages.
    pub fn name(self) -> &'static str {
        match self {
            Self::LateralAcceleration => "lateral acceleration",
            Self::Acceleration => "acceleration",
            Self::Braking => "braking",
        }
    }
}

/// The worst sample of a plan beyond one limit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LimitExcess {
    /// Vehicle id.
    pub vehicle: String,
    /// The limit.
    pub limit: Limit,
    /// Time of the sample, s.
    pub t_s: f64,
    /// Station of the sample on the vehicle's own route (the trajectory's station column), m.
    pub station_m: f64,
    /// Planned speed there, m/s.
    pub speed_mps: f64,
    /// Path curvature there, 1/m.
    pub curvature_1pm: f64,
    /// What the plan needs, m/s² (`v²·|κ|`, the acceleration or the deceleration).
    pub needed_mps2: f64,
    /// What is allowed there, m/s².
    pub allowed_mps2: f64,
    /// Where the allowed value comes from.
    pub source: String,
}

impl LimitExcess {
    /// For a lateral excess, the highest speed the curve allows at that station,
    /// `√(allowed / |κ|)`, m/s.
    pub fn allowed_speed_mps(&self) -> Option<f64> {
        (self.limit == Limit::LateralAcceleration && self.curvature_1pm != 0.0)
            .then(|| (self.allowed_mps2 / self.curvature_1pm.abs()).sqrt())
    }
}

impl std::fmt::Display for LimitExcess {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "vehicle `{}` at station {:.1} m (t = {:.2} s, {:.2} m/s): ",
            self.vehicle, self.station_m, self.t_s, self.speed_mps
        )?;
        match self.allowed_speed_mps() {
            Some(v_max) => write!(
                f,
                "lateral acceleration v²/R = ({:.2} m/s)² / {:.2} m = {:.2} m/s² needed, {:.2} m/s² allowed ({}); the curve allows at most {:.2} m/s there",
                self.speed_mps,
                1.0 / self.curvature_1pm.abs(),
                self.needed_mps2,
                self.allowed_mps2,
                self.source,
                v_max
            ),
            None => write!(
                f,
                "{} {:.2} m/s² needed, {:.2} m/s² available ({})",
                self.limit.name(),
                self.needed_mps2,
                self.allowed_mps2,
                self.source
            ),
        }
    }
}

/// The samples of `traj` (vehicle `vehicle`) beyond `limits`: the worst sample per limit
/// (largest excess), in the order lateral acceleration, acceleration, braking; empty when the
/// plan keeps every limit. Samples without curvature or acceleration are not checked for it;
/// the station is the trajectory's station column (its arc length from the first sample
/// where it has none).
pub fn limit_excesses(vehicle: &str, traj: &Trajectory, limits: &MotionLimits) -> Vec<LimitExcess> {
    let mut worst: [Option<(f64, LimitExcess)>; 3] = [None, None, None];
    let lat = limits.lateral_mps2();
    let lat_src = format!(
        "max_lateral_accel_mps2 {}, friction μ·g = {:.2} m/s²",
        limits.max_lateral_accel_mps2,
        limits.vehicle.friction_mu * G
    );
    let mut arc = 0.0;
    let mut prev: Option<(f64, f64)> = None;
    for p in traj.samples() {
        if let Some((x, y)) = prev {
            arc += (p.x - x).hypot(p.y - y);
        }
        prev = Some((p.x, p.y));
        let mut consider =
            |i: usize, limit, needed: f64, allowed: f64, source: &dyn Fn() -> String| {
                let excess = needed - allowed;
                if excess > 1e-9
                    && let Some(slot) = worst.get_mut(i)
                    && slot.as_ref().is_none_or(|w| excess > w.0)
                {
                    *slot = Some((
                        excess,
                        LimitExcess {
                            vehicle: vehicle.into(),
                            limit,
                            t_s: p.t,
                            station_m: p.s.unwrap_or(arc),
                            speed_mps: p.v,
                            curvature_1pm: p.curvature.unwrap_or(0.0),
                            needed_mps2: needed,
                            allowed_mps2: allowed,
                            source: source(),
                        },
                    ));
                }
            };
        if let Some(k) = p.curvature {
            consider(
                0,
                Limit::LateralAcceleration,
                p.v * p.v * k.abs(),
                lat,
                &|| lat_src.clone(),
            );
        }
        if let Some(a) = p.accel {
            let v = p.v;
            consider(1, Limit::Acceleration, a, limits.accel_mps2(v), &|| {
                format!(
                    "max_accel_mps2 {} minus driving resistance at {v:.2} m/s",
                    limits.vehicle.max_accel_mps2
                )
            });
            consider(2, Limit::Braking, -a, limits.decel_mps2(), &|| {
                format!("min_accel_mps2 {}", limits.vehicle.min_accel_mps2)
            });
        }
    }
    worst.into_iter().flatten().map(|w| w.1).collect()
}

/// Where the curves of a ramp stop the ramp vehicle's plans.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RampCurves {
    /// The lowest speed the ramp's curves allow between the vehicle's start and the start of
    /// the taper, `min √(a_lat / |κ|)`, m/s: the highest start speed that could be held
    /// through every curve.
    pub max_start_speed_mps: f64,
    /// The ramp station where that lowest speed applies, m.
    pub tightest_station_m: f64,
    /// Radius there, m.
    pub tightest_radius_m: f64,
    /// The last ramp station before the taper where `v_top` needs more than the allowed
    /// lateral acceleration, m (`None`: the curves allow `v_top` everywhere): a start beyond it
    /// keeps the plan's speeds on the ramp.
    pub last_too_tight_m: Option<f64>,
}

/// Step of the curvature scan of [`ramp_curves`], m.
const CURVE_SCAN_STEP_M: f64 = 0.5;

/// The curves of the ramp of `roads` between ramp station `from_m` and the start of a taper of
/// `taper_length_m`, for a plan whose highest speed is `v_top_mps` and a lateral limit
/// `lateral_mps2` (curvature sampled every 0.5 m and at both ends). `None` when the stretch is
/// empty or straight.
pub fn ramp_curves(
    roads: &MergeRoads<'_>,
    from_m: f64,
    taper_length_m: f64,
    v_top_mps: f64,
    lateral_mps2: f64,
) -> Option<RampCurves> {
    let to = roads.ramp_merge_station_m - taper_length_m;
    if to.is_nan() || from_m.is_nan() || to <= from_m {
        return None;
    }
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let n = ((to - from_m) / CURVE_SCAN_STEP_M).ceil() as u32;
    let mut best: Option<RampCurves> = None;
    let mut last_too_tight = None;
    for i in 0..=n {
        let s = (from_m + f64::from(i) * CURVE_SCAN_STEP_M).min(to);
        let k = roads.ramp.pose_at(s).curvature.abs();
        if k <= 0.0 {
            continue;
        }
        let v = (lateral_mps2 / k).sqrt();
        if v_top_mps * v_top_mps * k > lateral_mps2 {
            last_too_tight = Some(s);
        }
        if best.is_none_or(|b| v < b.max_start_speed_mps) {
            best = Some(RampCurves {
                max_start_speed_mps: v,
                tightest_station_m: s,
                tightest_radius_m: 1.0 / k,
                last_too_tight_m: None,
            });
        }
    }
    best.map(|b| RampCurves {
        last_too_tight_m: last_too_tight,
        ..b
    })
}

/// A merge plan refused because a vehicle cannot drive it: the worst excess and what would
/// work instead.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Infeasible {
    /// The worst sample beyond a limit.
    pub excess: LimitExcess,
    /// What would work (a start speed or station, a lower limit or speed).
    pub advice: String,
}

impl std::fmt::Display for Infeasible {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}; {}", self.excess, self.advice)
    }
}

/// The ramp vehicle's plan on the road, for [`check_plan_limits`].
#[derive(Debug, Clone, Copy)]
pub struct RampOnRoad<'a> {
    /// Vehicle id.
    pub id: &'a str,
    /// Its planned trajectory on the road (station column: the ramp station).
    pub trajectory: &'a Trajectory,
    /// Ramp station where the plan starts, m.
    pub start_station_m: f64,
    /// Highest speed of the plan, m/s.
    pub top_speed_mps: f64,
    /// Length of the taper into the mainline lane, m.
    pub taper_length_m: f64,
}

/// Checks every vehicle of a merge plan on the road against `limits` ([`limit_excesses`]):
/// the ramp vehicle first, then the mainline vehicles in order; the first vehicle with an
/// excess refuses the plan with its worst excess (lateral acceleration before acceleration
/// before braking) and advice: for the ramp's curves the highest speed they allow from the
/// start and the ramp station after which they allow the plan's top speed ([`ramp_curves`]);
/// for acceleration or braking the largest `planning.accel_max_mps2` the car has.
pub fn check_plan_limits(
    roads: &MergeRoads<'_>,
    ramp: &RampOnRoad<'_>,
    mainline: &[(&str, &Trajectory)],
    limits: &MotionLimits,
) -> Option<Box<Infeasible>> {
    if let Some(excess) = limit_excesses(ramp.id, ramp.trajectory, limits)
        .into_iter()
        .next()
    {
        let advice = ramp_advice(roads, ramp, &excess, limits);
        return Some(Box::new(Infeasible { excess, advice }));
    }
    for (id, traj) in mainline {
        if let Some(excess) = limit_excesses(id, traj, limits).into_iter().next() {
            let advice = match excess.allowed_speed_mps() {
                Some(v) => format!(
                    "give `{id}` at most {v:.2} m/s on this lane or choose a lane whose curves allow its speed"
                ),
                None => format!("`{id}` keeps a constant speed: its plan is not drivable"),
            };
            return Some(Box::new(Infeasible { excess, advice }));
        }
    }
    None
}

fn ramp_advice(
    roads: &MergeRoads<'_>,
    ramp: &RampOnRoad<'_>,
    excess: &LimitExcess,
    limits: &MotionLimits,
) -> String {
    let v_top = ramp.top_speed_mps;
    match excess.limit {
        Limit::LateralAcceleration => {
            let curves = ramp_curves(
                roads,
                ramp.start_station_m,
                ramp.taper_length_m,
                v_top,
                limits.lateral_mps2(),
            );
            match curves {
                Some(c) => {
                    let mut a = format!(
                        "from its start at ramp station {:.1} m to the taper the ramp's curves allow at most {:.2} m/s (radius {:.1} m at ramp station {:.1} m), the highest start speed that could be held through them",
                        ramp.start_station_m,
                        c.max_start_speed_mps,
                        c.tightest_radius_m,
                        c.tightest_station_m
                    );
                    if let Some(last) = c.last_too_tight_m {
                        a.push_str(&format!(
                            "; the merge plan does not slow for curves: start the ramp vehicle after ramp station {last:.1} m, beyond which the curves allow the plan's top speed {v_top:.2} m/s"
                        ));
                    }
                    a
                }
                None => format!(
                    "the lane it merges into is too tight there for the plan's speed: keep the plan's speeds (merge speed, highest ramp speed) at or below {:.2} m/s",
                    excess.allowed_speed_mps().unwrap_or(0.0)
                ),
            }
        }
        Limit::Acceleration | Limit::Braking => format!(
            "the plan's acceleration limit (planning.accel_max_mps2) must be at most {:.2} m/s², what the car has up to the plan's top speed {v_top:.2} m/s",
            limits.accel_mps2(v_top).min(limits.decel_mps2())
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::PlanSettings;
    use crate::road::{Alignment, ElementSpec};
    use crate::time::Timestamp;
    use crate::trajectory::Sample;

    #[test]
    fn the_default_lateral_limit_is_the_target_planners() {
        assert_eq!(
            PlanSettings::default().max_lateral_accel,
            Some(DEFAULT_MAX_LATERAL_ACCEL_MPS2)
        );
    }

    /// A 30 m/s sample on R = 50 m needs 900 / 50 = 18 m/s² (2 allowed, the curve allows
    /// √(2·50) = 10 m/s); 2.8 m/s² of acceleration at 20 m/s is beyond the default car's
    /// 3 − 0.012·9.80665 − 0.396·400/1500 = 3 − 0.11768 − 0.1056 = 2.77672 m/s²; 6.5 m/s² of
    /// braking is beyond its 6.
    #[test]
    fn excesses_are_the_hand_computed_ones() {
        let limits = MotionLimits {
            vehicle: VehicleParams::default(),
            max_lateral_accel_mps2: 2.0,
        };
        let mk = |t: f64, v: f64, a: f64, k: f64| {
            let mut s = Sample::new(t, 10.0 * t, 0.0, v, 0.0);
            s.accel = Some(a);
            s.curvature = Some(k);
            s.s = Some(100.0 + 10.0 * t);
            s
        };
        let traj = Trajectory::new(
            Timestamp::default(),
            vec![
                mk(0.0, 10.0, 0.0, 0.0),
                mk(1.0, 30.0, 0.0, 0.02),
                mk(2.0, 20.0, 2.8, 0.0),
                mk(3.0, 20.0, -6.5, 0.0),
            ],
        )
        .unwrap();
        let e = limit_excesses("r", &traj, &limits);
        assert_eq!(e.len(), 3, "{e:?}");
        assert_eq!(e[0].limit, Limit::LateralAcceleration);
        assert!((e[0].needed_mps2 - 18.0).abs() < 1e-9);
        assert_eq!(e[0].station_m, 110.0);
        assert!((e[0].allowed_speed_mps().unwrap() - 10.0).abs() < 1e-9);
        let drag = 0.5 * 1.2 * 0.30 * 2.2 * 400.0 / 1500.0;
        assert!((e[1].allowed_mps2 - (3.0 - 0.012 * G - drag)).abs() < 1e-12);
        assert!((e[1].allowed_mps2 - 2.776_72).abs() < 1e-5);
        assert_eq!((e[2].needed_mps2, e[2].allowed_mps2), (6.5, 6.0));
        assert!(
            e[0].to_string()
                .contains("(30.00 m/s)² / 50.00 m = 18.00 m/s² needed")
        );
        // within the limits: nothing
        let calm = Trajectory::new(
            Timestamp::default(),
            vec![mk(0.0, 10.0, 1.0, 0.01), mk(1.0, 10.0, -1.0, 0.0)],
        )
        .unwrap();
        assert!(limit_excesses("r", &calm, &limits).is_empty());
    }

    /// A ramp of 100 m straight, 20 m of arc R = 25 m, 300 m straight; merge at ramp station
    /// 400, taper 50 m: from station 0 the lowest curve speed is √(2·25) = 7.07 m/s on the
    /// arc, and a plan at 27 m/s is too fast there up to its end at 120 m.
    #[test]
    fn ramp_curves_find_the_arc() {
        let ramp = Alignment::from_elements(
            0.0,
            0.0,
            0.0,
            0.0,
            &[
                ElementSpec::Line { length: 100.0 },
                ElementSpec::Arc {
                    length: 20.0,
                    curvature: -0.04,
                },
                ElementSpec::Line { length: 300.0 },
            ],
        )
        .unwrap();
        let roads = MergeRoads {
            mainline: &ramp,
            ramp: &ramp,
            merge_station_m: 400.0,
            ramp_merge_station_m: 400.0,
        };
        let c = ramp_curves(&roads, 0.0, 50.0, 27.0, 2.0).unwrap();
        assert!((c.max_start_speed_mps - 50f64.sqrt()).abs() < 1e-9);
        assert!((c.tightest_radius_m - 25.0).abs() < 1e-9);
        let last = c.last_too_tight_m.unwrap();
        assert!((119.5..=120.0).contains(&last), "{last}");
        assert!(ramp_curves(&roads, 130.0, 50.0, 27.0, 2.0).is_none());
    }
}
