//! From a merge scenario and the command-line choices to a ready co-simulation: SUMO found,
//! network built and matched, settings filled in.

use crate::cosim::{CosimSettings, RunLabels};
use crate::locate::{NotFound, SumoTools, locate};
use crate::network::{CosimNetwork, NetworkError, NetworkSettings, build_network};
use std::path::{Path, PathBuf};
use sttrack::merging::{Envelope, SlotSettings, VehicleSpec};
use sttrack::road::ReferencePath;
use sttrack_io::merging::{LoadedScenario, MergeFileError, read_envelopes, read_scenario};

/// Where the tracking-error envelopes of the slots come from.
#[derive(Debug, Clone, PartialEq)]
pub enum EnvelopeSource {
    /// The scenario's `[envelopes]` (entry `cav`, else the default).
    Scenario,
    /// An envelope file (`envelopes.toml` of `merge simulate`, a `summary.json`, a sweep).
    File(PathBuf),
    /// Perfect tracking (all zero).
    Perfect,
}

/// What the user asked for.
#[derive(Debug, Clone, PartialEq)]
pub struct CosimRequest {
    /// Merge scenario file.
    pub scenario: PathBuf,
    /// `--sumo`.
    pub sumo: Option<PathBuf>,
    /// Further directories searched for SUMO (after `SUMO_HOME`, before `PATH`).
    pub search_dirs: Vec<PathBuf>,
    /// Simulated time, s.
    pub duration_s: f64,
    /// SUMO step, s.
    pub step_s: f64,
    /// Seed.
    pub seed: u64,
    /// Mainline demand, veh/h.
    pub mainline_veh_h: f64,
    /// Ramp demand, veh/h.
    pub ramp_veh_h: f64,
    /// Share of connected vehicles.
    pub cav_share: f64,
    /// Controller name (`paper`, `speed-pid`, ...), or `None` for SUMO's own merging.
    pub controller: Option<String>,
    /// Vehicle preset of the connected vehicles' plant.
    pub vehicle: String,
    /// Localisation profile.
    pub localisation: String,
    /// Envelopes.
    pub envelopes: EnvelopeSource,
    /// Cache of converted networks.
    pub cache_dir: PathBuf,
    /// Straight mainline inserted upstream of the scenario's road, m (> 0; default
    /// [`DEFAULT_APPROACH_M`]). Longer approaches hold more vehicles in the network at once
    /// without changing the merge area.
    pub approach_m: f64,
    /// Straight mainline after the acceleration lane's end, m (> 0; default
    /// [`DEFAULT_EXIT_M`]).
    pub exit_m: f64,
}

/// Default [`CosimRequest::approach_m`], m.
pub const DEFAULT_APPROACH_M: f64 = 500.0;
/// Default [`CosimRequest::exit_m`], m.
pub const DEFAULT_EXIT_M: f64 = 500.0;

/// A request that cannot run.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// SUMO is missing.
    #[error(transparent)]
    NotFound(#[from] NotFound),
    /// The scenario or envelope file is bad.
    #[error(transparent)]
    Scenario(#[from] MergeFileError),
    /// The network could not be built or matched.
    #[error(transparent)]
    Network(#[from] NetworkError),
    /// A setting is bad.
    #[error("{0}")]
    Setting(String),
}

/// A co-simulation ready to run.
pub struct Prepared {
    /// SUMO.
    pub tools: SumoTools,
    /// The scenario.
    pub scenario: LoadedScenario,
    /// The network.
    pub network: CosimNetwork,
    /// Settings of the run.
    pub settings: CosimSettings,
}

/// Controller steps per SUMO step: the smallest count giving a control period ≤ 20 ms that
/// divides the step into whole nanoseconds.
pub fn substeps(step_s: f64) -> u32 {
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let ns = (step_s * 1e9).round() as u64;
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let mut n = ((step_s / 0.02) - 1e-9).ceil().max(1.0) as u64;
    while n < 1000 && !ns.is_multiple_of(n) {
        n += 1;
    }
    u32::try_from(n).unwrap_or(1)
}

/// The numbers of a run that [`check_run_numbers`] checks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunNumbers {
    /// Simulated time, s (> 0).
    pub duration_s: f64,
    /// SUMO step, s (in [0.001, 1]).
    pub step_s: f64,
    /// Share of connected vehicles (in [0, 1]).
    pub cav_share: f64,
    /// Mainline demand, veh/h (≥ 0).
    pub mainline_veh_h: f64,
    /// Ramp demand, veh/h (≥ 0).
    pub ramp_veh_h: f64,
}

/// Checks a run's duration, step, share and demand; the message names the bad setting and
/// its range.
pub fn check_run_numbers(n: &RunNumbers) -> Result<(), String> {
    if !(n.step_s >= 0.001 && n.step_s <= 1.0) {
        return Err(format!("step {} s must be in [0.001, 1] s", n.step_s));
    }
    if !(n.duration_s > 0.0 && n.duration_s.is_finite()) {
        return Err(format!("duration {} s must be positive", n.duration_s));
    }
    if !(0.0..=1.0).contains(&n.cav_share) {
        return Err(format!("cav share {} must be in [0, 1]", n.cav_share));
    }
    for (name, v) in [("mainline", n.mainline_veh_h), ("ramp", n.ramp_veh_h)] {
        if !(v >= 0.0 && v.is_finite()) {
            return Err(format!("{name} demand {v} veh/h must be ≥ 0"));
        }
    }
    Ok(())
}

/// Checks every number of a request (lengths, duration, step, share, demand) before
/// anything is built or written.
pub fn check_request(req: &CosimRequest) -> Result<(), SetupError> {
    for (name, v) in [("approach", req.approach_m), ("exit", req.exit_m)] {
        if !(v.is_finite() && v > 0.0 && v <= 100_000.0) {
            return Err(SetupError::Setting(format!(
                "--{name} = {v} m: expected a length in (0, 100 km]"
            )));
        }
    }
    check_run_numbers(&RunNumbers {
        duration_s: req.duration_s,
        step_s: req.step_s,
        cav_share: req.cav_share,
        mainline_veh_h: req.mainline_veh_h,
        ramp_veh_h: req.ramp_veh_h,
    })
    .map_err(SetupError::Setting)
}

/// Finds SUMO, reads the scenario, builds the network and fills in the settings (after
/// [`check_request`]).
pub fn prepare(req: &CosimRequest) -> Result<Prepared, SetupError> {
    check_request(req)?;
    let tools = locate(req.sumo.as_deref(), &req.search_dirs)?;
    let scenario = read_scenario(&req.scenario)?;
    let sc = &scenario.scenario;
    let xodr = match &sc.road.xodr {
        Some(x) => req
            .scenario
            .parent()
            .unwrap_or(Path::new("."))
            .join(&x.file),
        None => {
            return Err(SetupError::Setting(format!(
                "{}: the co-simulation needs a scenario on an OpenDRIVE road ([road.xodr])",
                req.scenario.display()
            )));
        }
    };
    let ext = sc.road.extend_m;
    let mapped = |p: &dyn ReferencePath| [p.start_station() + ext, p.end_station() - ext];
    let p = &sc.planning;
    let network = build_network(
        &tools,
        &xodr,
        &scenario.mainline,
        mapped(&scenario.mainline),
        &scenario.ramp,
        mapped(&scenario.ramp),
        &NetworkSettings {
            merge_station_m: sc.road.merge_station_m,
            accel_tail_m: 50.0,
            out_length_m: req.exit_m,
            in_length_m: req.approach_m,
            mainline_speed_mps: p.merge_speed_mps,
            ramp_speed_mps: sc.ramp.speed_mps,
            tolerance_m: 0.05,
            cache_dir: req.cache_dir.clone(),
        },
    )?;
    let envelope = match &req.envelopes {
        EnvelopeSource::Perfect => Envelope::ZERO,
        EnvelopeSource::Scenario => scenario.envelopes.get("cav")?,
        EnvelopeSource::File(f) => read_envelopes(f)?.get("cav")?,
    };
    let ctrl = req.controller.clone().unwrap_or_else(|| "paper".into());
    // without connected vehicles nothing of sttrack's drives: SUMO merges on its own
    let coordinate = req.controller.is_some() && req.cav_share > 0.0;
    let label = |s: &str| {
        if coordinate {
            s.to_owned()
        } else {
            "none".into()
        }
    };
    let setup = sttrack_io::settings::resolve_overrides([
        ("controller", ctrl.as_str()),
        ("vehicle", req.vehicle.as_str()),
        ("localisation", req.localisation.as_str()),
    ])
    .map_err(|e| SetupError::Setting(e.to_string()))?;
    let settings = CosimSettings {
        duration_s: req.duration_s,
        step_s: req.step_s,
        substeps: substeps(req.step_s),
        seed: req.seed,
        mainline_veh_h: req.mainline_veh_h,
        ramp_veh_h: req.ramp_veh_h,
        cav_share: req.cav_share,
        coordinate,
        vehicle: setup.vehicle.clone(),
        controller: setup.controller,
        model: setup.sim.model,
        localisation: setup.sim.localisation,
        spec: VehicleSpec {
            length_m: sc.vehicle.length_m,
            width_m: sc.vehicle.width_m,
            envelope,
        },
        slot: SlotSettings {
            search_step_s: p.search_step_s.max(0.1),
            dt_s: p.dt_s.max(0.1),
            ..p.slot_settings(sc.spacing, network.ramp_offset_m)
        },
        merge_station_m: sc.road.merge_station_m,
        release_after_m: 100.0,
        verify_every_s: 0.5,
        horizon_s: 30.0,
        gap_window_s: 5.0,
        fcd_period_s: 0.5,
        labels: RunLabels {
            controller: label(&ctrl),
            vehicle: label(&req.vehicle),
            localisation: label(&req.localisation),
            envelopes: label(&match &req.envelopes {
                EnvelopeSource::Perfect => "perfect".to_owned(),
                EnvelopeSource::Scenario => "scenario".to_owned(),
                EnvelopeSource::File(f) => f.display().to_string(),
            }),
        },
    };
    Ok(Prepared {
        tools,
        scenario,
        network,
        settings,
    })
}
