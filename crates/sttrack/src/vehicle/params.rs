//! Vehicle parameter sets.

use super::tyre::TyreModel;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Standard gravity, m/s².
pub const G: f64 = 9.806_65;

/// Names accepted by [`VehicleParams::preset`].
pub const PRESET_NAMES: [&str; 4] = ["default", "bmw320i", "lincoln-mkz", "ideal"];

/// Physical and actuator parameters of a single-track vehicle model. SI units.
///
/// Cornering stiffnesses are per **axle** (both tyres together), N/rad.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleParams {
    /// Name of the set (for reports).
    pub name: String,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Yaw moment of inertia about the centre of gravity, kg·m².
    pub yaw_inertia_kgm2: f64,
    /// Distance from the centre of gravity to the front axle, m.
    pub lf_m: f64,
    /// Distance from the centre of gravity to the rear axle, m.
    pub lr_m: f64,
    /// Front axle cornering stiffness, N/rad.
    pub cf_n_per_rad: f64,
    /// Rear axle cornering stiffness, N/rad.
    pub cr_n_per_rad: f64,
    /// Road-wheel steering angle limit (±), rad.
    pub max_steer_rad: f64,
    /// Road-wheel steering rate limit (±), rad/s.
    pub max_steer_rate_radps: f64,
    /// Steering first-order lag time constant, s (≥ 1 ms).
    pub steer_tau_s: f64,
    /// Steering pure delay, s.
    pub steer_delay_s: f64,
    /// Acceleration first-order lag time constant, s (≥ 1 ms).
    pub accel_tau_s: f64,
    /// Acceleration pure delay, s.
    pub accel_delay_s: f64,
    /// Maximum commanded acceleration, m/s² (> 0).
    pub max_accel_mps2: f64,
    /// Minimum commanded acceleration (strongest braking), m/s² (< 0).
    pub min_accel_mps2: f64,
    /// Aerodynamic drag ½·ρ·c_d·A, N/(m/s)²; 0 disables drag.
    pub drag_n_per_mps2: f64,
    /// Rolling resistance coefficient (force = c_rr·m·g while moving); 0 disables it.
    pub rolling_resistance: f64,
    /// Tyre–road friction coefficient μ (default 1.0, a dry road; 0.5 wet, 0.1–0.2 ice): the
    /// lateral acceleration a target may ask of this vehicle is μ·g, and with `fiala` tyres
    /// (`tyre_model`) the plant's axles saturate at μ times their load.
    pub friction_mu: f64,
    /// How the plant's tyres turn slip into force (default `linear`, which never saturates;
    /// `fiala` saturates at `friction_mu` times the axle load, shares the grip with the
    /// longitudinal force and caps acceleration and braking at μ·g). Choose `fiala` to see what
    /// happens near the limit (a hairpin, an evasive manoeuvre, a wet road). At equal slip the
    /// linear tyre gives 3.5 % more force than Fiala's at a tenth of the friction limit and
    /// 24 % more at half of it, so the controller (which believes linear tyres) steers a
    /// little short in brisk corners.
    pub tyre_model: TyreModel,
    /// Height of the centre of gravity above the road, m (default 0: no load transfer). With
    /// a height, acceleration moves load from the front axle to the rear
    /// (`ΔF_z = m·a_x·h/L`) and each axle's cornering stiffness and grip scale with its load, as
    /// in CommonRoad's single-track model; typical cars 0.5–0.6 m (CommonRoad's BMW 320i:
    /// 0.614 m).
    pub cg_height_m: f64,
    /// Below this forward speed the kinematic model is used alone, m/s.
    pub blend_low_mps: f64,
    /// Above this forward speed the dynamic model is used alone, m/s (linear blend between).
    pub blend_high_mps: f64,
    /// Steering actuator dead band, rad (default 0: none): a steering command closer than this
    /// to straight ahead is not executed (the actuator holds 0), one outside it is executed as
    /// given. Electric power steering with friction ignores corrections of about 1 mrad; the
    /// lateral loop then settles into a small limit cycle instead of on the line.
    pub steer_deadband_rad: f64,
    /// Steering actuator resolution, rad (default 0: continuous): the executed command is the
    /// nearest multiple. By-wire steering interfaces resolve 0.1–1 mrad of road-wheel angle.
    pub steer_quantum_rad: f64,
    /// Acceleration actuator dead band, m/s² (default 0: none): a command closer than this to
    /// zero is not executed (neither throttle nor brake acts), one outside it is executed as
    /// given. The switch between throttle and brake of a real car has about 0.05–0.1 m/s².
    pub accel_deadband_mps2: f64,
    /// Acceleration actuator resolution, m/s² (default 0: continuous): the executed command is
    /// the nearest multiple.
    pub accel_quantum_mps2: f64,
}

impl Default for VehicleParams {
    /// The `default` preset (mid-size car).
    fn default() -> Self {
        Self::midsize()
    }
}

/// What an actuator with dead band `deadband` and resolution `quantum` executes for `u`.
fn executed(u: f64, deadband: f64, quantum: f64) -> f64 {
    if u.abs() < deadband {
        0.0
    } else if quantum > 0.0 {
        quantum * (u / quantum).round()
    } else {
        u
    }
}

/// One range check: the field, its value, whether it is valid, and what is expected.
type Check = (&'static str, f64, bool, &'static str);

/// A physically meaningless parameter.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParamError {
    /// A value outside its valid range.
    #[error("vehicle parameter `{field}` = {value}: {expected}")]
    OutOfRange {
        /// Field name.
        field: &'static str,
        /// The value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// An unknown preset name.
    #[error("unknown vehicle `{0}` (expected one of: default, bmw320i, lincoln-mkz, ideal)")]
    UnknownPreset(String),
}

impl VehicleParams {
    /// The default mid-size car: 1,500 kg, 2.7 m wheelbase, slightly understeering linear tyres,
    /// and realistic actuators (steering delay 0.1 s, steering time constant 0.2 s, rate limit
    /// 0.6 rad/s; acceleration delay 0.05 s and lag 0.3 s), drag and rolling resistance on.
    /// Values typical of C/D-segment cars in vehicle-dynamics texts (Rajamani, *Vehicle Dynamics
    /// and Control*, ch. 2–3) and of measured by-wire actuators (Apollo's MRAC notes cite
    /// ~0.1 s steering latency).
    pub fn midsize() -> Self {
        Self {
            name: "default".into(),
            mass_kg: 1500.0,
            yaw_inertia_kgm2: 2500.0,
            lf_m: 1.2,
            lr_m: 1.5,
            cf_n_per_rad: 110_000.0,
            cr_n_per_rad: 130_000.0,
            max_steer_rad: 0.55,
            max_steer_rate_radps: 0.6,
            steer_tau_s: 0.2,
            steer_delay_s: 0.1,
            accel_tau_s: 0.3,
            accel_delay_s: 0.05,
            max_accel_mps2: 3.0,
            min_accel_mps2: -6.0,
            drag_n_per_mps2: 0.5 * 1.2 * 0.30 * 2.2,
            rolling_resistance: 0.012,
            friction_mu: 1.0,
            tyre_model: TyreModel::Linear,
            cg_height_m: 0.0,
            blend_low_mps: 2.0,
            blend_high_mps: 5.0,
            steer_deadband_rad: 0.0,
            steer_quantum_rad: 0.0,
            accel_deadband_mps2: 0.0,
            accel_quantum_mps2: 0.0,
        }
    }

    /// CommonRoad "vehicle 2" (BMW 320i): m = 1093 kg, I_z = 1791 kg·m², l_f = 1.156 m,
    /// l_r = 1.422 m; axle cornering stiffness from the normalised C_S = 20.89 1/rad with
    /// μ = 1.048 and the static axle loads (C_f = μ·C_S·m·g·l_r/L ≈ 129.5 kN/rad, C_r ≈ 105.3
    /// kN/rad); steering ±1.066 rad at ±0.4 rad/s. Source: M. Althoff et al., *CommonRoad:
    /// Vehicle Models*, `parameters_vehicle2`. CommonRoad gives no actuator lags; the default
    /// car's are used.
    pub fn bmw320i() -> Self {
        let (m, lf, lr, mu, cs) = (1093.0, 1.156, 1.422, 1.048, 20.89);
        let l = lf + lr;
        Self {
            name: "bmw320i".into(),
            mass_kg: m,
            yaw_inertia_kgm2: 1791.0,
            lf_m: lf,
            lr_m: lr,
            cf_n_per_rad: mu * cs * m * G * lr / l,
            cr_n_per_rad: mu * cs * m * G * lf / l,
            max_steer_rad: 1.066,
            max_steer_rate_radps: 0.4,
            max_accel_mps2: 3.0,
            friction_mu: mu,
            ..Self::midsize()
        }
    }

    /// An Apollo-style Lincoln MKZ: four corner masses of 520 kg, wheelbase 2.8448 m (so
    /// l_f = l_r = 1.4224 m and I_z = l_f²·m_f + l_r²·m_r ≈ 4208 kg·m², as Apollo's lateral
    /// controller computes it), C_f = C_r = 155,494.663 N/rad, steering-wheel limit 8.203 rad
    /// and 6.981 rad/s at steer ratio 16 (road wheel 0.513 rad, 0.436 rad/s), acceleration
    /// 2.0 / −6.0 m/s². Source: Apollo `mkz_example/vehicle_param.pb.txt` and
    /// `control_conf.pb.txt`.
    pub fn lincoln_mkz() -> Self {
        let (mf, mr, lf, lr) = (1040.0, 1040.0, 1.4224, 1.4224);
        Self {
            name: "lincoln-mkz".into(),
            mass_kg: mf + mr,
            yaw_inertia_kgm2: lf * lf * mf + lr * lr * mr,
            lf_m: lf,
            lr_m: lr,
            cf_n_per_rad: 155_494.663,
            cr_n_per_rad: 155_494.663,
            max_steer_rad: 8.203_047_484_37 / 16.0,
            max_steer_rate_radps: 6.981_317_007_98 / 16.0,
            max_accel_mps2: 2.0,
            min_accel_mps2: -6.0,
            ..Self::midsize()
        }
    }

    /// The default car with near-ideal actuators (no delays, 10 ms lags, no resistances): the
    /// plant most textbook LQR trackers assume. Useful to separate controller from actuator
    /// effects.
    pub fn ideal() -> Self {
        Self {
            name: "ideal".into(),
            steer_tau_s: 0.01,
            steer_delay_s: 0.0,
            accel_tau_s: 0.01,
            accel_delay_s: 0.0,
            max_steer_rate_radps: 10.0,
            drag_n_per_mps2: 0.0,
            rolling_resistance: 0.0,
            ..Self::midsize()
        }
    }

    /// A named preset (see [`PRESET_NAMES`]).
    ///
    /// ```
    /// let p = sttrack::vehicle::VehicleParams::preset("lincoln-mkz").unwrap();
    /// assert_eq!(p.mass_kg, 2080.0);
    /// assert!(sttrack::vehicle::VehicleParams::preset("tractor").is_err());
    /// ```
    pub fn preset(name: &str) -> Result<Self, ParamError> {
        match name {
            "default" | "midsize" => Ok(Self::midsize()),
            "bmw320i" | "commonroad-2" => Ok(Self::bmw320i()),
            "lincoln-mkz" | "mkz" => Ok(Self::lincoln_mkz()),
            "ideal" => Ok(Self::ideal()),
            other => Err(ParamError::UnknownPreset(other.to_string())),
        }
    }

    /// Driving resistance at forward speed `vx` as a deceleration, m/s²: rolling resistance
    /// `c_rr·g` (faded in over the first 0.5 m/s so that standstill is well-posed) plus drag
    /// `½ρc_dA·v²/m`. The plant subtracts it from the powertrain acceleration.
    pub fn resistance_mps2(&self, vx: f64) -> f64 {
        let v = vx.max(0.0);
        let roll = self.rolling_resistance * G * (v / 0.5).min(1.0);
        roll + self.drag_n_per_mps2 * v * v / self.mass_kg
    }

    /// The steering command the actuator executes for the command `u`, rad: 0 inside the
    /// dead band, else the nearest multiple of the resolution (or `u` itself).
    pub fn executed_steer(&self, u: f64) -> f64 {
        executed(u, self.steer_deadband_rad, self.steer_quantum_rad)
    }

    /// The acceleration command the actuator executes for the command `u`, m/s².
    pub fn executed_accel(&self, u: f64) -> f64 {
        executed(u, self.accel_deadband_mps2, self.accel_quantum_mps2)
    }

    /// Wheelbase l_f + l_r, m.
    pub fn wheelbase_m(&self) -> f64 {
        self.lf_m + self.lr_m
    }

    /// Understeer gradient K_V = m·l_r/(C_f·L) − m·l_f/(C_r·L), rad/(m/s²): the extra steering
    /// per unit lateral acceleration in a steady turn (positive = understeer).
    pub fn understeer_gradient(&self) -> f64 {
        let l = self.wheelbase_m();
        self.mass_kg * self.lr_m / (self.cf_n_per_rad * l)
            - self.mass_kg * self.lf_m / (self.cr_n_per_rad * l)
    }

    /// Checks that every parameter is physically meaningful.
    pub fn validate(&self) -> Result<(), ParamError> {
        let checks = self.body_checks().into_iter().chain(self.actuator_checks());
        for (field, value, ok, expected) in checks {
            if !ok || !value.is_finite() {
                return Err(ParamError::OutOfRange {
                    field,
                    value,
                    expected,
                });
            }
        }
        Ok(())
    }

    /// Range checks of the body, tyre and resistance parameters: (field, value, valid, expected).
    fn body_checks(&self) -> [Check; 12] {
        [
            (
                "cg_height_m",
                self.cg_height_m,
                (0.0..=2.0).contains(&self.cg_height_m),
                "must be in [0, 2] m",
            ),
            (
                "friction_mu",
                self.friction_mu,
                self.friction_mu > 0.0 && self.friction_mu <= 3.0,
                "must be in (0, 3]",
            ),
            ("mass_kg", self.mass_kg, self.mass_kg > 0.0, "must be > 0"),
            (
                "yaw_inertia_kgm2",
                self.yaw_inertia_kgm2,
                self.yaw_inertia_kgm2 > 0.0,
                "must be > 0",
            ),
            ("lf_m", self.lf_m, self.lf_m > 0.0, "must be > 0"),
            ("lr_m", self.lr_m, self.lr_m > 0.0, "must be > 0"),
            (
                "cf_n_per_rad",
                self.cf_n_per_rad,
                self.cf_n_per_rad > 0.0,
                "must be > 0",
            ),
            (
                "cr_n_per_rad",
                self.cr_n_per_rad,
                self.cr_n_per_rad > 0.0,
                "must be > 0",
            ),
            (
                "drag_n_per_mps2",
                self.drag_n_per_mps2,
                self.drag_n_per_mps2 >= 0.0,
                "must be ≥ 0",
            ),
            (
                "rolling_resistance",
                self.rolling_resistance,
                (0.0..0.5).contains(&self.rolling_resistance),
                "must be in [0, 0.5)",
            ),
            (
                "blend_low_mps",
                self.blend_low_mps,
                self.blend_low_mps >= 0.1,
                "must be ≥ 0.1 m/s",
            ),
            (
                "blend_high_mps",
                self.blend_high_mps,
                self.blend_high_mps > self.blend_low_mps,
                "must exceed blend_low_mps",
            ),
        ]
    }

    /// Range checks of the actuator parameters: (field, value, valid, expected).
    fn actuator_checks(&self) -> [Check; 12] {
        [
            (
                "max_steer_rad",
                self.max_steer_rad,
                self.max_steer_rad > 0.0 && self.max_steer_rad < 1.5,
                "must be in (0, 1.5) rad",
            ),
            (
                "max_steer_rate_radps",
                self.max_steer_rate_radps,
                self.max_steer_rate_radps > 0.0,
                "must be > 0",
            ),
            (
                "steer_tau_s",
                self.steer_tau_s,
                self.steer_tau_s >= 1e-3,
                "must be ≥ 0.001 s",
            ),
            (
                "steer_delay_s",
                self.steer_delay_s,
                self.steer_delay_s >= 0.0 && self.steer_delay_s <= 2.0,
                "must be in [0, 2] s",
            ),
            (
                "accel_tau_s",
                self.accel_tau_s,
                self.accel_tau_s >= 1e-3,
                "must be ≥ 0.001 s",
            ),
            (
                "accel_delay_s",
                self.accel_delay_s,
                self.accel_delay_s >= 0.0 && self.accel_delay_s <= 2.0,
                "must be in [0, 2] s",
            ),
            (
                "max_accel_mps2",
                self.max_accel_mps2,
                self.max_accel_mps2 > 0.0,
                "must be > 0",
            ),
            (
                "min_accel_mps2",
                self.min_accel_mps2,
                self.min_accel_mps2 < 0.0,
                "must be < 0",
            ),
            (
                "steer_deadband_rad",
                self.steer_deadband_rad,
                self.steer_deadband_rad >= 0.0,
                "must be ≥ 0",
            ),
            (
                "steer_quantum_rad",
                self.steer_quantum_rad,
                self.steer_quantum_rad >= 0.0,
                "must be ≥ 0",
            ),
            (
                "accel_deadband_mps2",
                self.accel_deadband_mps2,
                self.accel_deadband_mps2 >= 0.0,
                "must be ≥ 0",
            ),
            (
                "accel_quantum_mps2",
                self.accel_quantum_mps2,
                self.accel_quantum_mps2 >= 0.0,
                "must be ≥ 0",
            ),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid_and_sourced_values_hold() {
        for n in PRESET_NAMES {
            VehicleParams::preset(n).unwrap().validate().unwrap();
        }
        let b = VehicleParams::bmw320i();
        assert!(
            (b.cf_n_per_rad - 129_475.0).abs() < 100.0,
            "{}",
            b.cf_n_per_rad
        );
        assert!(
            (b.cr_n_per_rad - 105_260.0).abs() < 100.0,
            "{}",
            b.cr_n_per_rad
        );
        let m = VehicleParams::lincoln_mkz();
        assert!((m.yaw_inertia_kgm2 - 4208.3).abs() < 0.1);
        assert!(VehicleParams::midsize().understeer_gradient() > 0.0);
    }

    #[test]
    fn rejects_meaningless_values() {
        let p = VehicleParams {
            mass_kg: -1.0,
            ..VehicleParams::default()
        };
        assert!(p.validate().unwrap_err().to_string().contains("mass_kg"));
        let p = VehicleParams {
            lf_m: 0.0,
            ..VehicleParams::default()
        };
        assert!(p.validate().is_err());
        let p = VehicleParams {
            accel_quantum_mps2: -0.1,
            ..VehicleParams::default()
        };
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains("accel_quantum_mps2") && e.contains("≥ 0"), "{e}");
    }

    #[test]
    fn executed_command_by_hand() {
        // band 0.05, resolution 0.1: 0.049 → 0, −0.049 → 0, 0.05 → 0.1 (0.5 rounds away
        // from zero), 0.26 → 0.3, −0.34 → −0.3; no resolution: the command itself
        let cases = [
            (0.049, 0.0),
            (-0.049, 0.0),
            (0.05, 0.1),
            (0.26, 0.3),
            (-0.34, -0.3),
        ];
        for (u, want) in cases {
            let got = executed(u, 0.05, 0.1);
            assert!((got - want).abs() < 1e-15, "{u} → {got}, want {want}");
        }
        assert_eq!(executed(0.26, 0.05, 0.0), 0.26);
        assert_eq!(executed(0.26, 0.0, 0.0), 0.26);
    }
}
