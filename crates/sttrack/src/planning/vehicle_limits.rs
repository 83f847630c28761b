//! Targets the car can follow: the planner's limits capped by the vehicle's, and recorded
//! targets checked against them.
//!
//! - Acceleration: what the powertrain command limit leaves after driving resistance and the
//!   steepest climb of the road, `a_avail(v) = max_accel_mps2 − c_rr·g − ½ρc_dA·v²/m −
//!   g·sin θ_climb`. The planner's acceleration limit is one constant, so it is capped by the
//!   smallest value over the profile's speeds, `a_avail` at its highest speed (resistance
//!   grows with speed): every speed and station of the plan then has at least that much
//!   available.
//! - Braking: `−min_accel_mps2` less the pull of the steepest descent `g·sin θ_descent`
//!   (resistance helps braking and is not counted: conservative).
//! - Lateral: tyre friction, `μ·g` with μ = `friction_mu`.
//!
//! A requested limit beyond the vehicle's is capped and reported as a [`LimitWarning`]
//! naming the limit; a recorded target whose own acceleration, deceleration or lateral
//! acceleration exceeds them is reported the same way.
//!
//! ```
//! use sttrack::planning::{PlanSettings, vehicle_limits::cap_to_vehicle};
//! use sttrack::vehicle::VehicleParams;
//! let p = VehicleParams::default();
//! let asked = PlanSettings { max_accel: 4.0, ..PlanSettings::default() };
//! let (capped, warnings) = cap_to_vehicle(&asked, &p);
//! // 3 m/s² powertrain minus 0.118 rolling and 0.204 drag at 100 km/h
//! assert!((capped.max_accel - 2.6786).abs() < 1e-3);
//! assert_eq!(warnings[0].limit, "acceleration");
//! ```

use super::PlanSettings;
use crate::road::ReferencePath;
use crate::trajectory::Trajectory;
use crate::vehicle::VehicleParams;
use crate::vehicle::{G, grade_decel_mps2};
use serde::{Deserialize, Serialize};

/// A requested or recorded limit beyond what the vehicle can do.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LimitWarning {
    /// Which limit: `acceleration`, `braking` or `lateral acceleration`.
    pub limit: &'static str,
    /// What was asked (planning) or found (recorded target), m/s².
    pub requested_mps2: f64,
    /// What the vehicle has, m/s².
    pub available_mps2: f64,
    /// Where the vehicle's value comes from.
    pub source: String,
}

impl std::fmt::Display for LimitWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} {:.3} m/s² is beyond the vehicle's {:.3} m/s² ({})",
            self.limit, self.requested_mps2, self.available_mps2, self.source
        )
    }
}

/// The vehicle's limits for a profile whose highest speed is `v_top_mps`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleLimits {
    /// Acceleration available at `v_top_mps` after driving resistance, m/s².
    pub accel_mps2: f64,
    /// Braking (positive), m/s².
    pub decel_mps2: f64,
    /// Lateral acceleration from tyre friction μ·g, m/s².
    pub lateral_mps2: f64,
    /// The speed the acceleration is taken at, m/s.
    pub v_top_mps: f64,
}

impl VehicleLimits {
    /// The limits of `p` over the speeds up to `v_top_mps` on a flat road.
    pub fn of(p: &VehicleParams, v_top_mps: f64) -> Self {
        Self::on(p, v_top_mps, Grades::FLAT)
    }

    /// The limits of `p` over the speeds up to `v_top_mps` on a road with `grades`.
    pub fn on(p: &VehicleParams, v_top_mps: f64, grades: Grades) -> Self {
        Self {
            accel_mps2: p.max_accel_mps2
                - p.resistance_mps2(v_top_mps)
                - grade_decel_mps2(grades.climb.max(0.0)),
            decel_mps2: -p.min_accel_mps2 + grade_decel_mps2(grades.descent.min(0.0)),
            lateral_mps2: p.friction_mu * G,
            v_top_mps,
        }
    }
}

/// The steepest climb and descent of a road, dz/ds in the direction of travel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grades {
    /// Steepest climb (≥ 0 where the road climbs anywhere).
    pub climb: f64,
    /// Steepest descent (≤ 0 where the road falls anywhere).
    pub descent: f64,
}

impl Grades {
    /// A flat road.
    pub const FLAT: Grades = Grades {
        climb: 0.0,
        descent: 0.0,
    };

    /// The steepest grades of `path`, sampled every metre (flat without a vertical profile).
    pub fn of(path: &dyn ReferencePath) -> Grades {
        if !path.has_grade() {
            return Self::FLAT;
        }
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let n = path.length().ceil().max(1.0) as usize;
        let mut g = Self::FLAT;
        for i in 0..=n {
            #[allow(clippy::cast_precision_loss)]
            let s = path.start_station() + path.length() * i as f64 / n as f64;
            let x = path.grade_at(s);
            g.climb = g.climb.max(x);
            g.descent = g.descent.min(x);
        }
        g
    }
}

/// `settings` with acceleration, deceleration and lateral acceleration capped by the vehicle's
/// (see the module documentation), and one warning per limit that had to be capped.
pub fn cap_to_vehicle(
    settings: &PlanSettings,
    p: &VehicleParams,
) -> (PlanSettings, Vec<LimitWarning>) {
    cap_to_vehicle_on(settings, p, Grades::FLAT)
}

/// [`cap_to_vehicle`] on a road with `grades` ([`Grades::of`] the road): the steepest climb
/// takes its pull off the acceleration, the steepest descent off the braking.
pub fn cap_to_vehicle_on(
    settings: &PlanSettings,
    p: &VehicleParams,
    grades: Grades,
) -> (PlanSettings, Vec<LimitWarning>) {
    let v_top = settings
        .desired_speed
        .max(settings.initial_speed)
        .max(settings.final_speed);
    let lim = VehicleLimits::on(p, v_top, grades);
    let mut out = settings.clone();
    let mut warnings = Vec::new();
    let climb = if grades.climb > 0.0 {
        format!(" and the {:.2} % climb", 100.0 * grades.climb)
    } else {
        String::new()
    };
    let accel_src = format!(
        "max_accel_mps2 {} minus driving resistance at {:.2} m/s{climb}",
        p.max_accel_mps2, v_top
    );
    if out.max_accel > lim.accel_mps2 {
        warnings.push(warning(
            "acceleration",
            out.max_accel,
            lim.accel_mps2,
            accel_src,
        ));
        out.max_accel = lim.accel_mps2.max(1e-3);
    }
    if out.max_decel > lim.decel_mps2 {
        let src = if grades.descent < 0.0 {
            format!(
                "min_accel_mps2 {} on the {:.2} % descent",
                p.min_accel_mps2,
                100.0 * grades.descent
            )
        } else {
            format!("min_accel_mps2 {}", p.min_accel_mps2)
        };
        warnings.push(warning("braking", out.max_decel, lim.decel_mps2, src));
        out.max_decel = lim.decel_mps2;
    }
    let lat_src = format!("friction μ·g, μ = {}", p.friction_mu);
    match out.max_lateral_accel {
        Some(a) if a > lim.lateral_mps2 => {
            warnings.push(warning(
                "lateral acceleration",
                a,
                lim.lateral_mps2,
                lat_src,
            ));
            out.max_lateral_accel = Some(lim.lateral_mps2);
        }
        None => {
            // ignoring curvature would ask for any lateral acceleration: the friction bounds it
            out.max_lateral_accel = Some(lim.lateral_mps2);
        }
        Some(_) => {}
    }
    (out, warnings)
}

fn warning(limit: &'static str, requested: f64, available: f64, source: String) -> LimitWarning {
    LimitWarning {
        limit,
        requested_mps2: requested,
        available_mps2: available,
        source,
    }
}

/// Checks a recorded (or any) target against the vehicle: its largest acceleration against
/// what is available at the speed it is asked at, its strongest deceleration, and its largest
/// lateral acceleration `v²|κ|`; one warning per exceeded limit (the worst sample). Samples
/// without acceleration or curvature are not checked for it.
pub fn check_target(target: &Trajectory, p: &VehicleParams) -> Vec<LimitWarning> {
    // (excess, requested, available, speed) of the worst sample per limit
    let mut worst: [Option<(f64, f64, f64, f64)>; 3] = [None; 3];
    let lat_avail = p.friction_mu * G;
    for s in target.samples() {
        let mut consider = |i: usize, requested: f64, available: f64| {
            let excess = requested - available;
            if excess > 1e-9 && worst[i].is_none_or(|w| excess > w.0) {
                worst[i] = Some((excess, requested, available, s.v));
            }
        };
        if let Some(a) = s.accel {
            consider(0, a, p.max_accel_mps2 - p.resistance_mps2(s.v));
            consider(1, -a, -p.min_accel_mps2);
        }
        if let Some(k) = s.curvature {
            consider(2, s.v * s.v * k.abs(), lat_avail);
        }
    }
    let names = ["acceleration", "braking", "lateral acceleration"];
    worst
        .iter()
        .zip(names)
        .filter_map(|(w, name)| {
            w.map(|(_, req, avail, v)| {
                let source = match name {
                    "acceleration" => format!(
                        "max_accel_mps2 {} minus driving resistance at {v:.2} m/s",
                        p.max_accel_mps2
                    ),
                    "braking" => format!("min_accel_mps2 {}", p.min_accel_mps2),
                    _ => format!("friction μ·g, μ = {}, at {v:.2} m/s", p.friction_mu),
                };
                warning(name, req, avail, source)
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::{Sampling, plan};
    use crate::road::{Alignment, ElementSpec};

    /// Hand-computed on a road with a 5 % climb and an 8 % descent: the default car at 30 m/s
    /// keeps 2.644720 − 9.80665·0.05/√1.0025 = 2.154999 m/s² of acceleration, and brakes with
    /// 6 − 9.80665·0.08/√1.0064 = 5.217967 m/s²; the warnings name the grades. The grades of a
    /// road come from its profile: a 4 % climb then a 2 % descent, sampled every metre.
    #[test]
    fn grades_take_their_pull_off_acceleration_and_braking() {
        let p = VehicleParams::default();
        let asked = PlanSettings {
            desired_speed: 30.0,
            max_accel: 4.0,
            max_decel: 7.0,
            ..PlanSettings::default()
        };
        let g = Grades {
            climb: 0.05,
            descent: -0.08,
        };
        let (capped, w) = cap_to_vehicle_on(&asked, &p, g);
        assert!(
            (capped.max_accel - 2.154_999).abs() < 1e-6,
            "{}",
            capped.max_accel
        );
        assert!(
            (capped.max_decel - 5.217_967).abs() < 1e-6,
            "{}",
            capped.max_decel
        );
        assert!(w[0].to_string().contains("the 5.00 % climb"), "{}", w[0]);
        assert!(
            w[1].to_string().contains("on the -8.00 % descent"),
            "{}",
            w[1]
        );
        let road =
            Alignment::from_elements(0.0, 0.0, 0.0, 0.0, &[ElementSpec::Line { length: 400.0 }])
                .unwrap()
                .with_elevation(crate::road::CubicProfile {
                    records: vec![
                        crate::road::CubicRecord {
                            s: 0.0,
                            a: 0.0,
                            b: 0.04,
                            c: 0.0,
                            d: 0.0,
                        },
                        crate::road::CubicRecord {
                            s: 200.0,
                            a: 8.0,
                            b: -0.02,
                            c: 0.0,
                            d: 0.0,
                        },
                    ],
                    factor: 1.0,
                })
                .unwrap();
        let got = Grades::of(&road);
        assert!(
            (got.climb - 0.04).abs() < 1e-9 && (got.descent + 0.02).abs() < 1e-9,
            "{got:?}"
        );
        let flat =
            Alignment::from_elements(0.0, 0.0, 0.0, 0.0, &[ElementSpec::Line { length: 400.0 }])
                .unwrap();
        assert_eq!(Grades::of(&flat), Grades::FLAT);
    }

    /// Hand-computed: the default car at 30 m/s has rolling resistance 0.012·9.80665 =
    /// 0.117680 m/s² and drag ½·1.2·0.30·2.2·900/1500 = 0.237600 m/s², so 3 − 0.355280 =
    /// 2.644720 m/s² of acceleration left; braking 6 m/s²; lateral 1.0·9.80665 m/s². A request
    /// of 4 / 7 / 12 m/s² is capped to those with three warnings; a planned profile then never
    /// asks for more than the cap (checked sample by sample on the planned target).
    #[test]
    fn caps_are_the_hand_computed_limits_and_the_plan_keeps_them() {
        let p = VehicleParams::default();
        let asked = PlanSettings {
            desired_speed: 30.0,
            max_accel: 4.0,
            max_decel: 7.0,
            max_lateral_accel: Some(12.0),
            max_jerk: None,
            ..PlanSettings::default()
        };
        let (capped, w) = cap_to_vehicle(&asked, &p);
        assert!(
            (capped.max_accel - 2.644_720).abs() < 1e-6,
            "{}",
            capped.max_accel
        );
        assert_eq!(capped.max_decel, 6.0);
        assert!((capped.max_lateral_accel.unwrap() - 9.806_65).abs() < 1e-12);
        let names: Vec<&str> = w.iter().map(|w| w.limit).collect();
        assert_eq!(names, ["acceleration", "braking", "lateral acceleration"]);
        assert!(
            w[0].to_string()
                .contains("acceleration 4.000 m/s² is beyond"),
            "{}",
            w[0]
        );
        // within the limits: nothing changes, nothing is reported
        let (same, none) = cap_to_vehicle(&PlanSettings::default(), &p);
        assert_eq!(same, PlanSettings::default());
        assert!(none.is_empty());
        // the capped plan is one the car can follow; the uncapped one is reported
        let road =
            Alignment::from_elements(0.0, 0.0, 0.0, 0.0, &[ElementSpec::Line { length: 2000.0 }])
                .unwrap();
        let ok = plan(&road, &capped, Sampling::Time { dt: 0.01 }).unwrap();
        assert!(
            check_target(&ok, &p).is_empty(),
            "{:?}",
            check_target(&ok, &p)
        );
        let too_much = plan(&road, &asked, Sampling::Time { dt: 0.01 }).unwrap();
        let w = check_target(&too_much, &p);
        assert_eq!(w.len(), 2, "{w:?}");
        assert_eq!((w[0].limit, w[1].limit), ("acceleration", "braking"));
        assert!((w[0].requested_mps2 - 4.0).abs() < 1e-6);
    }
}
