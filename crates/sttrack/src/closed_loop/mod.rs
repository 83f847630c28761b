//! The closed-loop runner: the one place where a vehicle model and a controller are stepped
//! together.
//!
//! Each control period `dt` (times `t_k = t₀ + k·dt`, never accumulated):
//! 1. record the true state at `t_k`;
//! 2. the localisation model turns it into the measurement the controller sees;
//! 3. the measured centre of gravity is projected on the reference path, warm-started from
//!    the previous step's station (O(1) per step: never a scan of the whole path);
//! 4. the controller computes steering and acceleration commands against the target state at
//!    `t_k`;
//! 5. the plant integrates to `t_{k+1}` (RK4 sub-steps, actuator delays and lags).
//!
//! The run stops at the target's end or when it diverges (non-finite state, lateral error
//! beyond [`SimSettings::max_lateral_error_m`], the vehicle leaving the path); divergence is a
//! typed [`RunStatus`], and everything up to it is returned.

mod replan;
mod setup;
mod stepper;

pub use replan::{Replan, TargetSchedule};
pub use setup::{
    LOCALISATION_PROFILES, MODEL_IS_PLANT, MODEL_PRESETS, PresetError, Presets, RunSetup,
};
pub use stepper::{Stepper, StepperSettings};

use crate::angle::wrap_pi;
use crate::control::{
    ControlError, ControlFaults, ControlInput, ControlTerms, Controller, ControllerConfig,
};
use crate::road::ReferencePath;
use crate::time::step_time;
use crate::trajectory::{OutOfSpan, Sample, Trajectory, TrajectoryError};
use crate::vehicle::{
    Commands, Localisation, LocalisationSettings, ModelKind, ParamError, Vehicle, VehicleParams,
    VehicleState,
};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Offsets of the initial state from the target's first state.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct InitialOffset {
    /// Speed offset, m/s (−7 starts 7 m/s slower than the target).
    pub speed_mps: f64,
    /// Lateral offset, m (left positive).
    pub lateral_m: f64,
    /// Heading offset, rad.
    pub heading_rad: f64,
    /// Longitudinal offset along the target's direction, m (lead positive).
    pub station_m: f64,
}

/// Simulation settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct SimSettings {
    /// Control period, s (0.001–1).
    pub dt_s: f64,
    /// Largest RK4 sub-step of the plant, s.
    pub max_substep_s: f64,
    /// Plant model.
    pub model: ModelKind,
    /// Initial offsets.
    pub initial: InitialOffset,
    /// Localisation noise and latency.
    pub localisation: LocalisationSettings,
    /// Seed of every random number of the run (ChaCha8).
    pub seed: u64,
    /// Divergence bound on the lateral error, m.
    pub max_lateral_error_m: f64,
    /// The plant feels the road's grade where the road has a vertical profile (an OpenDRIVE
    /// `elevationProfile`, a `.SQX` beside a `.JD`/`.ICD`): gravity pulls it back by
    /// `g·sin θ` at its true position (default true). `false` drives every road flat.
    pub road_grade: bool,
    /// Largest number of control steps a run may take (`target duration / dt_s + 1`), checked
    /// before its records are allocated (about 0.5 kB a step with the outputs): default 10⁷
    /// (27.8 h at 0.01 s); raise it for longer runs.
    pub max_steps: u64,
}

impl Default for SimSettings {
    fn default() -> Self {
        Self {
            dt_s: 0.01,
            max_substep_s: Vehicle::DEFAULT_MAX_SUBSTEP_S,
            model: ModelKind::Dynamic,
            initial: InitialOffset::default(),
            localisation: LocalisationSettings::default(),
            seed: 0,
            max_lateral_error_m: 5.0,
            road_grade: true,
            max_steps: 10_000_000,
        }
    }
}

/// Why a run could not start.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SetupError {
    /// Bad vehicle parameters.
    #[error(transparent)]
    Vehicle(#[from] ParamError),
    /// Bad controller settings or a failed gain design.
    #[error(transparent)]
    Controller(#[from] ControlError),
    /// A bad simulation setting.
    #[error("simulation setting `{field}` = {value}: {expected}")]
    Setting {
        /// Setting.
        field: &'static str,
        /// Value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// The run would take more control steps than `simulation.max_steps`.
    #[error(
        "a target of {horizon_s:.3} s at `simulation.dt_s` = {dt_s} s takes {steps:.4e} control steps, more than `simulation.max_steps` = {limit}"
    )]
    TooManySteps {
        /// The target's duration, s.
        horizon_s: f64,
        /// The control period, s.
        dt_s: f64,
        /// Steps the run would take.
        steps: f64,
        /// The limit.
        limit: u64,
    },
    /// The target trajectory could not be evaluated at its start.
    #[error("target trajectory: {0}")]
    Target(#[from] TrajectoryError),
    /// A re-plan whose arrival time is not finite or not later than the previous one's.
    #[error(
        "re-plan {index}: arrival time {arrives_s} s must be finite and later than the previous re-plan's"
    )]
    Replan {
        /// Index of the re-plan (0 = the first after the initial target).
        index: usize,
        /// Its arrival time, s.
        arrives_s: f64,
    },
}

/// Why a run stopped early.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "cause")]
pub enum DivergenceCause {
    /// The plant state became NaN or infinite.
    NonFinite,
    /// |lateral error| exceeded the bound.
    LateralError {
        /// The error, m.
        value_m: f64,
        /// The bound, m.
        bound_m: f64,
    },
    /// The measured position has no foot point on the reference path.
    LeftPath,
}

impl std::fmt::Display for DivergenceCause {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DivergenceCause::NonFinite => f.write_str("non-finite vehicle state"),
            DivergenceCause::LateralError { value_m, bound_m } => {
                write!(f, "lateral error {value_m:.3} m beyond ±{bound_m} m")
            }
            DivergenceCause::LeftPath => f.write_str("vehicle left the reference path"),
        }
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "status")]
pub enum RunStatus {
    /// Reached the end of the target.
    Completed,
    /// Stopped at time `t_s` (target base) because of `cause`.
    Diverged {
        /// Time, s.
        t_s: f64,
        /// Cause.
        cause: DivergenceCause,
    },
}

impl std::fmt::Display for RunStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunStatus::Completed => f.write_str("completed"),
            RunStatus::Diverged { t_s, cause } => write!(f, "diverged at t = {t_s:.2} s: {cause}"),
        }
    }
}

/// One recorded actual sample (true state, target time base).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ActualSample {
    /// Time, s.
    pub t: f64,
    /// East, m.
    pub x: f64,
    /// North, m.
    pub y: f64,
    /// Speed of the centre of gravity, m/s.
    pub v: f64,
    /// Yaw wrapped to (−π, π], rad.
    pub heading: f64,
    /// Net longitudinal acceleration, m/s².
    pub accel: f64,
    /// Yaw rate, rad/s.
    pub yaw_rate: f64,
    /// Actual road-wheel angle, rad.
    pub steer: f64,
    /// Station of the true position on the path, m (from the measured projection).
    pub s: f64,
    /// Steering command issued at this time, rad (last step: repeated).
    pub steer_cmd: f64,
    /// Acceleration command issued at this time, m/s² (last step: repeated).
    pub accel_cmd: f64,
}

/// Result of a closed-loop run.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoopRun {
    /// The actual trajectory samples.
    pub actual: Vec<ActualSample>,
    /// One row of controller internals per control step.
    pub log: Vec<ControlTerms>,
    /// How the run ended.
    pub status: RunStatus,
    /// Numeric failures the controller recovered from (all zero in a healthy run).
    pub faults: ControlFaults,
}

impl ClosedLoopRun {
    /// The actual samples as a [`Trajectory`] in the target's epoch (with acceleration,
    /// curvature = yaw rate / speed, and station).
    pub fn trajectory(&self, target: &Trajectory) -> Result<Trajectory, TrajectoryError> {
        let samples = self
            .actual
            .iter()
            .map(|a| Sample {
                t: a.t,
                x: a.x,
                y: a.y,
                v: a.v,
                heading: a.heading,
                accel: Some(a.accel),
                curvature: Some(if a.v > 0.1 { a.yaw_rate / a.v } else { 0.0 }),
                s: Some(a.s),
            })
            .collect();
        Trajectory::new(target.epoch(), samples)
    }
}

fn setting(
    field: &'static str,
    value: f64,
    ok: bool,
    expected: &'static str,
) -> Result<(), SetupError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(SetupError::Setting {
            field,
            value,
            expected,
        })
    }
}

/// Checks the simulation settings that do not depend on the target; errors name the setting
/// by its dotted key.
pub(crate) fn check_sim(sim: &SimSettings) -> Result<(), SetupError> {
    setting(
        "simulation.dt_s",
        sim.dt_s,
        sim.dt_s >= 1e-3 && sim.dt_s <= 1.0,
        "must be in [0.001, 1] s",
    )?;
    setting(
        "simulation.max_substep_s",
        sim.max_substep_s,
        sim.max_substep_s >= 1e-4 && sim.max_substep_s <= 1.0,
        "must be in [0.0001, 1] s",
    )?;
    #[allow(clippy::cast_precision_loss)]
    setting(
        "simulation.max_steps",
        sim.max_steps as f64,
        sim.max_steps >= 1,
        "must be at least 1",
    )?;
    setting(
        "simulation.max_lateral_error_m",
        sim.max_lateral_error_m,
        sim.max_lateral_error_m > 0.0,
        "must be > 0",
    )?;
    let l = &sim.localisation;
    setting(
        "simulation.localisation.latency_s",
        l.latency_s,
        (0.0..=10.0).contains(&l.latency_s),
        "must be in [0, 10] s",
    )?;
    setting(
        "simulation.localisation.latency_jitter_s",
        l.latency_jitter_s,
        (0.0..=10.0).contains(&l.latency_jitter_s),
        "must be in [0, 10] s",
    )?;
    setting(
        "simulation.localisation.yaw_rate_bias_radps",
        l.yaw_rate_bias_radps,
        l.yaw_rate_bias_radps.abs() <= 0.1,
        "must be in [-0.1, 0.1] rad/s",
    )?;
    setting(
        "simulation.localisation.rate_hz",
        l.rate_hz,
        l.rate_hz >= 0.0 && l.rate_hz * sim.dt_s <= 1.0 + 1e-9,
        "must be 0 (a fix every control step) or in (0, 1 / simulation.dt_s] Hz",
    )?;
    for (field, v) in [
        (
            "simulation.localisation.position_sigma_m",
            l.position_sigma_m,
        ),
        (
            "simulation.localisation.heading_sigma_rad",
            l.heading_sigma_rad,
        ),
        ("simulation.localisation.speed_sigma_mps", l.speed_sigma_mps),
        (
            "simulation.localisation.correlation_time_s",
            l.correlation_time_s,
        ),
    ] {
        setting(field, v, v >= 0.0, "must be finite and ≥ 0")?;
    }
    Ok(())
}

/// The index of the last control step of a run of `horizon` seconds (steps `0..=n`), checked
/// against `simulation.max_steps` before the run's records are allocated.
fn last_step(horizon: f64, sim: &SimSettings) -> Result<usize, SetupError> {
    let steps = (horizon / sim.dt_s + 1e-9).floor() + 1.0;
    // a NaN horizon is refused too
    #[allow(clippy::cast_precision_loss)]
    if steps.is_nan() || steps > sim.max_steps as f64 {
        return Err(SetupError::TooManySteps {
            horizon_s: horizon,
            dt_s: sim.dt_s,
            steps,
            limit: sim.max_steps,
        });
    }
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    Ok((horizon / sim.dt_s + 1e-9).floor() as usize)
}

/// Runs `controller` on `vehicle` along `target` (positions on `path`).
///
/// ```
/// use sttrack::closed_loop::{run, SimSettings, RunStatus};
/// use sttrack::road::{Alignment, ElementSpec};
/// use sttrack::trajectory::{Sample, Trajectory};
/// let road = Alignment::from_elements(0.0, 0.0, 0.0, 0.0, &[ElementSpec::Line { length: 400.0 }]).unwrap();
/// // 20 m/s along the x axis for 10 s
/// let target = Trajectory::new(sttrack::Timestamp(0),
///     (0..=100).map(|k| { let t = 0.1 * k as f64; Sample::new(t, 20.0 * t, 0.0, 20.0, 0.0) }).collect()).unwrap();
/// let sim = SimSettings { initial: sttrack::closed_loop::InitialOffset { lateral_m: 0.5, ..Default::default() }, ..Default::default() };
/// let r = run(&target, &road, &Default::default(), &Default::default(), &sim).unwrap();
/// assert_eq!(r.status, RunStatus::Completed);
/// let last = r.actual.last().unwrap();
/// assert!(last.y.abs() < 0.02 && (last.x - 200.0).abs() < 0.5, "{last:?}");
/// ```
pub fn run(
    target: &Trajectory,
    path: &dyn ReferencePath,
    vehicle: &VehicleParams,
    controller: &ControllerConfig,
    sim: &SimSettings,
) -> Result<ClosedLoopRun, SetupError> {
    run_with_model(target, path, vehicle, vehicle, controller, sim)
}

/// Runs the settings of `setup` along `target`: the plant is `setup.vehicle`, the controller
/// is built from [`RunSetup::controller_model`].
pub fn run_setup(
    target: &Trajectory,
    path: &dyn ReferencePath,
    setup: &RunSetup,
) -> Result<ClosedLoopRun, SetupError> {
    run_with_model(
        target,
        path,
        &setup.vehicle,
        setup.controller_model(),
        &setup.controller,
        &setup.sim,
    )
}

/// Checks the plant, the model and the simulation settings of a run along `target`: each
/// delay must be shorter than the target's duration.
fn check_run(
    target: &Trajectory,
    vehicle: &VehicleParams,
    model: &VehicleParams,
    sim: &SimSettings,
) -> Result<(), SetupError> {
    vehicle.validate()?;
    model.validate()?;
    check_sim(sim)?;
    for (field, d) in [
        ("vehicle.steer_delay_s", vehicle.steer_delay_s),
        ("vehicle.accel_delay_s", vehicle.accel_delay_s),
        (
            "simulation.localisation.latency_s",
            sim.localisation.latency_s,
        ),
    ] {
        setting(
            field,
            d,
            d < target.duration(),
            "delay must be shorter than the target's duration",
        )?;
    }
    Ok(())
}

/// The plant's start: the target's first state moved by the initial offset (station and
/// lateral along the target's heading, heading and speed added), at rest in yaw and steering.
fn initial_state(first: &crate::trajectory::State, off: &InitialOffset) -> VehicleState {
    let (sh, ch) = first.heading.sin_cos();
    VehicleState {
        x: first.x + off.station_m * ch - off.lateral_m * sh,
        y: first.y + off.station_m * sh + off.lateral_m * ch,
        yaw: first.heading + off.heading_rad,
        vx: (first.v + off.speed_mps).max(0.0),
        vy: 0.0,
        yaw_rate: 0.0,
        steer: 0.0,
        accel: 0.0,
    }
}

/// Runs `controller`, designed for the vehicle `model`, on the plant `vehicle` along `target`
/// ([`run`] is this with the model equal to the plant).
pub fn run_with_model(
    target: &Trajectory,
    path: &dyn ReferencePath,
    vehicle: &VehicleParams,
    model: &VehicleParams,
    controller: &ControllerConfig,
    sim: &SimSettings,
) -> Result<ClosedLoopRun, SetupError> {
    run_schedule(
        &TargetSchedule::single(target),
        path,
        vehicle,
        model,
        controller,
        sim,
    )
}

/// Runs `controller` (designed for `model`) on the plant `vehicle` along a target that is
/// re-planned while driving: at each control time the plan in force is the last one arrived
/// ([`TargetSchedule`]), read on the first target's time base; the controller's state carries
/// over a switch. The run starts at the first target's start and ends at the schedule's
/// [`TargetSchedule::end`]; judge it against [`TargetSchedule::composite`].
pub fn run_schedule(
    schedule: &TargetSchedule<'_>,
    path: &dyn ReferencePath,
    vehicle: &VehicleParams,
    model: &VehicleParams,
    controller: &ControllerConfig,
    sim: &SimSettings,
) -> Result<ClosedLoopRun, SetupError> {
    let target = schedule.first();
    check_run(target, vehicle, model, sim)?;
    let mut cfg = controller.resolved_for(&sim.localisation);
    // a road driven flat has no grade to feed forward
    cfg.longitudinal.grade_feedforward &= sim.road_grade;
    let mut ctrl = Controller::new(&cfg, model, sim.dt_s)?;
    let t0 = target.start();
    let horizon = schedule.end() - t0;
    let first = target.state_at(t0)?;
    let x0 = initial_state(&first, &sim.initial);
    let mut plant =
        Vehicle::new(vehicle.clone(), sim.model, x0).with_max_substep(sim.max_substep_s);
    let mut loc = Localisation::new(sim.localisation, sim.dt_s, sim.seed);
    let mut active = 0;
    let mut cursor = target.cursor();
    let mut ahead = target.cursor();
    let n = last_step(horizon, sim)?;
    let mut actual = Vec::with_capacity(n + 1);
    let mut log = Vec::with_capacity(n + 1);
    let mut hint = first.s;
    let mut status = RunStatus::Completed;
    let mut last_cmd = Commands::default();
    for k in 0..=n {
        let t = t0 + step_time(k, sim.dt_s);
        let truth = *plant.state();
        if !truth.is_finite() {
            status = RunStatus::Diverged {
                t_s: t,
                cause: DivergenceCause::NonFinite,
            };
            break;
        }
        let meas = loc.measure(t, &truth);
        let Some(matched) = project_extended(path, meas.x, meas.y, hint, sim.max_lateral_error_m)
        else {
            status = RunStatus::Diverged {
                t_s: t,
                cause: DivergenceCause::LeftPath,
            };
            break;
        };
        hint = Some(
            matched
                .pose
                .s
                .clamp(path.start_station(), path.end_station()),
        );
        let mut sample = ActualSample {
            t,
            x: truth.x,
            y: truth.y,
            v: truth.speed(),
            heading: wrap_pi(truth.yaw),
            accel: plant.net_accel(),
            yaw_rate: truth.yaw_rate,
            steer: truth.steer,
            s: matched.pose.s,
            steer_cmd: last_cmd.steer_rad,
            accel_cmd: last_cmd.accel_mps2,
        };
        if matched.offset.abs() > sim.max_lateral_error_m {
            actual.push(sample);
            status = RunStatus::Diverged {
                t_s: t,
                cause: DivergenceCause::LateralError {
                    value_m: matched.offset,
                    bound_m: sim.max_lateral_error_m,
                },
            };
            break;
        }
        if k == n {
            actual.push(sample);
            break;
        }
        let now = schedule.index_at(t);
        if now != active {
            active = now;
            cursor = schedule.plan(now).cursor();
            ahead = schedule.plan(now).cursor();
        }
        let target = schedule.plan(active);
        let tgt = cursor.state_at(t, OutOfSpan::Clamp)?;
        let target_ahead = match ctrl.preview_s() {
            h if h > 0.0 => Some(ahead.state_at(t + h, OutOfSpan::Clamp)?),
            _ => None,
        };
        let (cmd, terms) = ctrl.step(&ControlInput {
            t,
            meas,
            target: tgt,
            matched,
            path,
            preview: Some(target),
            target_ahead,
        });
        sample.steer_cmd = cmd.steer_rad;
        sample.accel_cmd = cmd.accel_mps2;
        last_cmd = cmd;
        actual.push(sample);
        log.push(terms);
        if sim.road_grade {
            feel_grade(&mut plant, path, matched.pose.s);
        }
        plant.step(t, sim.dt_s, cmd);
    }
    Ok(ClosedLoopRun {
        actual,
        log,
        status,
        faults: ctrl.faults(),
    })
}

/// Gives `plant` the grade of `path` at its true position (projected near `hint`, the
/// measured station), where the path has a vertical profile.
pub(crate) fn feel_grade(plant: &mut Vehicle, path: &dyn ReferencePath, hint: f64) {
    if !path.has_grade() {
        return;
    }
    let truth = plant.state();
    let s = path
        .project(truth.x, truth.y, Some(hint))
        .map_or(hint, |p| p.pose.s);
    plant.set_grade(path.grade_at(s));
}

/// Projection on the path, or — where the point lies beyond either end (the vehicle overruns
/// the end of the road by a few centimetres when it stops) — on the straight extension of that
/// end's tangent, within `max_offset` of it. The returned station may then lie outside the
/// path's range.
pub fn project_extended(
    path: &dyn ReferencePath,
    x: f64,
    y: f64,
    hint: Option<f64>,
    max_offset: f64,
) -> Option<crate::road::Projection> {
    if let Some(p) = path.project(x, y, hint) {
        return Some(p);
    }
    for (s_end, sign) in [(path.end_station(), 1.0), (path.start_station(), -1.0)] {
        let pose = path.pose_at(s_end);
        let (sh, ch) = pose.heading.sin_cos();
        let (dx, dy) = (x - pose.x, y - pose.y);
        let along = dx * ch + dy * sh;
        let offset = -dx * sh + dy * ch;
        if along * sign >= 0.0 && offset.abs() <= max_offset {
            return Some(crate::road::Projection {
                pose: crate::road::PathPose {
                    s: s_end + along,
                    curvature: 0.0,
                    ..pose
                },
                offset,
            });
        }
    }
    None
}
