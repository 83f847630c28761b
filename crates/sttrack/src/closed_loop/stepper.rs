//! One vehicle stepped one control period at a time, for co-simulations that step many
//! vehicles side by side (the same plant, localisation, projection and controller as [`run`],
//! with the target state and reference path given per step by the caller).
//!
//! [`run`]: super::run

use super::{DivergenceCause, SetupError, project_extended};
use crate::angle::wrap_pi;
use crate::control::{ControlInput, Controller, ControllerConfig};
use crate::road::ReferencePath;
use crate::trajectory::{State, Trajectory};
use crate::vehicle::{
    Commands, Localisation, LocalisationSettings, ModelKind, Vehicle, VehicleParams, VehicleState,
};

/// Settings of a [`Stepper`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepperSettings {
    /// Control period, s (0.001–1).
    pub dt_s: f64,
    /// Plant model.
    pub model: ModelKind,
    /// Largest RK4 sub-step, s.
    pub max_substep_s: f64,
    /// Localisation noise and latency.
    pub localisation: LocalisationSettings,
    /// Seed of the localisation noise.
    pub seed: u64,
    /// Divergence bound on the lateral error from the reference path, m.
    pub max_lateral_error_m: f64,
}

/// A closed-loop vehicle advanced by [`Stepper::step`].
pub struct Stepper {
    plant: Vehicle,
    ctrl: Controller,
    loc: Localisation,
    hint: Option<f64>,
    dt: f64,
    max_lateral: f64,
    last: Commands,
}

impl Stepper {
    /// A vehicle at state `x0` under `controller`.
    pub fn new(
        vehicle: &VehicleParams,
        controller: &ControllerConfig,
        settings: &StepperSettings,
        x0: VehicleState,
    ) -> Result<Self, SetupError> {
        vehicle.validate()?;
        let bad = |field, value: f64, expected| SetupError::Setting {
            field,
            value,
            expected,
        };
        if !(settings.dt_s >= 1e-3 && settings.dt_s <= 1.0) {
            return Err(bad("dt_s", settings.dt_s, "must be in [0.001, 1] s"));
        }
        if !(settings.max_lateral_error_m > 0.0 && settings.max_lateral_error_m.is_finite()) {
            return Err(bad(
                "max_lateral_error_m",
                settings.max_lateral_error_m,
                "must be > 0",
            ));
        }
        if settings.max_substep_s.is_nan() || settings.max_substep_s < 1e-4 {
            return Err(bad(
                "max_substep_s",
                settings.max_substep_s,
                "must be ≥ 0.0001 s",
            ));
        }
        Ok(Self {
            plant: Vehicle::new(vehicle.clone(), settings.model, x0)
                .with_max_substep(settings.max_substep_s),
            ctrl: Controller::new(
                &controller.resolved_for(&settings.localisation),
                vehicle,
                settings.dt_s,
            )?,
            loc: Localisation::new(settings.localisation, settings.dt_s, settings.seed),
            hint: None,
            dt: settings.dt_s,
            max_lateral: settings.max_lateral_error_m,
            last: Commands::default(),
        })
    }

    /// The true plant state (centre of gravity).
    pub fn state(&self) -> &VehicleState {
        self.plant.state()
    }

    /// Heading of the true state wrapped to (−π, π], rad.
    pub fn heading(&self) -> f64 {
        wrap_pi(self.plant.state().yaw)
    }

    /// Net longitudinal acceleration, m/s².
    pub fn net_accel(&self) -> f64 {
        self.plant.net_accel()
    }

    /// The last commands issued.
    pub fn last_commands(&self) -> Commands {
        self.last
    }

    /// One control period from `t` (s): measure, project on `path`, control towards `target`,
    /// integrate the plant to `t + dt`. A divergence leaves the plant where it was. A
    /// previewing controller (the MPC) extrapolates the target; see [`Self::step_with_preview`].
    pub fn step(
        &mut self,
        t: f64,
        target: &State,
        path: &dyn ReferencePath,
    ) -> Result<Commands, DivergenceCause> {
        self.step_with_preview(t, target, None, path)
    }

    /// [`Self::step`] with the whole target trajectory for a previewing controller (the MPC);
    /// `target` is its state at `t`.
    pub fn step_with_preview(
        &mut self,
        t: f64,
        target: &State,
        preview: Option<&Trajectory>,
        path: &dyn ReferencePath,
    ) -> Result<Commands, DivergenceCause> {
        let truth = *self.plant.state();
        if !truth.is_finite() {
            return Err(DivergenceCause::NonFinite);
        }
        let meas = self.loc.measure(t, &truth);
        let matched = project_extended(path, meas.x, meas.y, self.hint, self.max_lateral)
            .ok_or(DivergenceCause::LeftPath)?;
        if matched.offset.abs() > self.max_lateral {
            return Err(DivergenceCause::LateralError {
                value_m: matched.offset,
                bound_m: self.max_lateral,
            });
        }
        self.hint = Some(
            matched
                .pose
                .s
                .clamp(path.start_station(), path.end_station()),
        );
        let (cmd, _) = self.ctrl.step(&ControlInput {
            t,
            meas,
            target: *target,
            matched,
            path,
            preview,
            target_ahead: None,
        });
        self.last = cmd;
        super::feel_grade(&mut self.plant, path, matched.pose.s);
        self.plant.step(t, self.dt, cmd);
        Ok(cmd)
    }
}
