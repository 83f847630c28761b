//! The co-simulation loop: SUMO moves the human-driven vehicles; every connected vehicle in the
//! control zone is a closed-loop vehicle stepped in sttrack on the slot the coordinator gave it,
//! its pose pushed to SUMO with `moveToXY`, the others' poses read back by subscription.
//!
//! Each step (SUMO at `t_k = k·dt`): observe every vehicle; admit connected vehicles reaching
//! the control zone (the start of the mapped mainline road, where ramp and mainline lanes run
//! side by side) and re-check ramp slots; step every controlled vehicle's plant and controller
//! to `t_{k+1}` (control period `dt / substeps`); send all `moveToXY` and the simulation step in
//! one TraCI message. A controlled vehicle is handed back to SUMO (speed and lane-change modes
//! restored) `release_after_m` after the merge station, when no safe slot exists, or when its
//! closed loop diverges.

use crate::demand::{CAV_TYPE, Demand, routes_xml};
use crate::locate::SumoTools;
use crate::network::{CosimNetwork, LaneKind};
use crate::process::{ProcessError, SumoProcess, last_line};
use crate::routecheck::nearest_lane;
use crate::setup::{RunNumbers, check_run_numbers};
use crate::traci::{Answers, TraciError, Value, ids};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use sttrack::closed_loop::{Stepper, StepperSettings};
use sttrack::control::ControllerConfig;
use sttrack::merging::{
    Coordinator, CoordinatorSettings, GateOutcome, GuardSettings, LeaderGap, MergeGeometry,
    MergeLane, Observation, SlotSettings, SlotStatus, TaperedLane, VehicleSpec,
};
use sttrack::road::ReferencePath;
use sttrack::time::step_time;
use sttrack::vehicle::{LocalisationSettings, ModelKind, VehicleParams, VehicleState};

/// Settings of a co-simulation run.
#[derive(Debug, Clone, PartialEq)]
pub struct CosimSettings {
    /// Simulated time, s.
    pub duration_s: f64,
    /// SUMO step, s (the control period is `step_s / substeps`).
    pub step_s: f64,
    /// Controller steps per SUMO step (≥ 1).
    pub substeps: u32,
    /// Seed of SUMO and of the localisation noise.
    pub seed: u64,
    /// Demand.
    pub mainline_veh_h: f64,
    /// Ramp demand, veh/h.
    pub ramp_veh_h: f64,
    /// Share of connected vehicles, 0–1.
    pub cav_share: f64,
    /// `false`: no coordinator, every vehicle keeps SUMO's own models (SUMO's own merging).
    pub coordinate: bool,
    /// Plant parameters of connected vehicles.
    pub vehicle: VehicleParams,
    /// Controller of connected vehicles.
    pub controller: ControllerConfig,
    /// Plant model.
    pub model: ModelKind,
    /// Localisation noise.
    pub localisation: LocalisationSettings,
    /// Dimensions and tracking-error envelope of every vehicle (the safe spatiotemporal
    /// distance of the slots).
    pub spec: VehicleSpec,
    /// Slot planning (spacing rule, limits, taper).
    pub slot: SlotSettings,
    /// Merge station, m.
    pub merge_station_m: f64,
    /// Hand back to SUMO this far after the merge station, m.
    pub release_after_m: f64,
    /// Ramp slots are re-checked every this many seconds.
    pub verify_every_s: f64,
    /// Prediction horizon of unslotted vehicles, s.
    pub horizon_s: f64,
    /// Measured merge gaps: minimum over this long after the lane change, s.
    pub gap_window_s: f64,
    /// FCD output period, s.
    pub fcd_period_s: f64,
    /// What the run was asked for, by name (recorded in `summary.json`).
    pub labels: RunLabels,
}

/// The names a co-simulation was asked for (controller, vehicle preset, localisation profile,
/// envelope source), as given: recorded in `summary.json` so that runs can be told apart and
/// compared ([`crate::compare`]).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RunLabels {
    /// Controller of the connected vehicles (`paper`, `speed-pid`, `mpc`, ...).
    pub controller: String,
    /// Vehicle preset of their plant.
    pub vehicle: String,
    /// Localisation profile.
    pub localisation: String,
    /// Where the slots' envelopes came from: `scenario`, `perfect` or the file's path.
    pub envelopes: String,
}

/// A failed co-simulation.
#[derive(Debug, thiserror::Error)]
pub enum CosimError {
    /// SUMO could not be started.
    #[error(transparent)]
    Start(#[from] ProcessError),
    /// SUMO ended or the connection broke during the run.
    #[error("SUMO stopped at t = {t_s} s ({status}): {detail}")]
    Died {
        /// Simulation time, s.
        t_s: f64,
        /// Exit status or `running`.
        status: String,
        /// The TraCI error and SUMO's last log line.
        detail: String,
    },
    /// A file could not be written.
    #[error("{path}: {message}")]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        message: String,
    },
    /// Bad settings or a failed set-up.
    #[error("co-simulation settings: {0}")]
    Settings(String),
}

/// Kind of a vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    /// Connected vehicle.
    Cav,
    /// Human-driven vehicle.
    Human,
}

/// What happened to a connected vehicle's control.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Handover {
    /// Never controlled (human, or never reached the zone).
    None,
    /// Controlled through the merge area and handed back.
    Completed,
    /// Still controlled at the end.
    Controlled,
    /// No safe slot: handed back to SUMO.
    NoSafeSlot,
    /// Its closed loop diverged: handed back to SUMO.
    Diverged,
}

/// One vehicle of the run.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct VehicleRecord {
    /// SUMO id.
    pub id: String,
    /// Kind.
    pub kind: Kind,
    /// Origin (`mainline` or `ramp`).
    pub origin: String,
    /// Departure, s.
    pub entry_s: f64,
    /// Arrival, s (`None`: still driving).
    pub exit_s: Option<f64>,
    /// Delay against free flow (SUMO's `timeLoss`), s.
    pub delay_s: Option<f64>,
    /// First assigned merge time, s.
    pub slot_first_s: Option<f64>,
    /// Last assigned merge time, s.
    pub slot_s: Option<f64>,
    /// Re-plans.
    pub replans: u32,
    /// Control outcome.
    pub handover: Handover,
}

/// One measured pair of a merge.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MergePair {
    /// `ahead` or `behind`.
    pub side: &'static str,
    /// Leader id.
    pub leader: String,
    /// Follower id.
    pub follower: String,
    /// Required gap with the envelopes (the safe spatiotemporal distance), m.
    pub required_gap_m: f64,
    /// Gap the spacing rule alone requires (the measured motion already has its tracking
    /// errors), m.
    pub required_spacing_m: f64,
    /// Planned gap at the merge station (coordinated merges), m.
    pub planned_gap_m: Option<f64>,
    /// Measured gap at the lane change, m.
    pub measured_gap_m: f64,
    /// Smallest measured gap over the window after it, m.
    pub measured_min_gap_m: f64,
    /// Measured post-encroachment time at the lane-change station, s.
    pub pet_s: Option<f64>,
    /// `measured_min_gap_m < required_spacing_m`.
    pub below_required: bool,
}

/// One merge (a vehicle changing from the acceleration lane into the mainline lane).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MergeRecord {
    /// Merging vehicle.
    pub id: String,
    /// Its kind.
    pub kind: Kind,
    /// Whether the coordinator planned it.
    pub coordinated: bool,
    /// Time of the lane change, s.
    pub t_s: f64,
    /// Station of its front then, m.
    pub station_m: f64,
    /// The pairs with the new neighbours.
    pub pairs: Vec<MergePair>,
}

/// Everything a run measured (SUMO's own files are in the output directory).
#[derive(Debug, Clone, PartialEq)]
pub struct CosimRun {
    /// Vehicles by id.
    pub vehicles: Vec<VehicleRecord>,
    /// Merges in time order.
    pub merges: Vec<MergeRecord>,
    /// Crossings of the throughput section: (time, id).
    pub section_crossings: Vec<(f64, String)>,
    /// Station histories of vehicles in the merge area: id → (t, s, lane kind is merge).
    pub histories: BTreeMap<String, Vec<HistorySample>>,
    /// Ramp slots re-planned.
    pub replans: u32,
    /// Connected vehicles handed back for want of a safe slot.
    pub no_safe_slot: u32,
    /// Re-checks that found a slot infeasible without a safe replacement (the slot was kept).
    pub infeasible_kept: u32,
    /// Connected vehicles whose closed loop diverged.
    pub diverged: u32,
    /// Times a ramp vehicle without a safe slot was held (stopped before the taper).
    pub held: u32,
    /// Times the following guard started braking a controlled vehicle (one per episode of
    /// consecutive steps it acted in).
    pub guard_actions: u32,
    /// Times the lane-change gate made a ramp vehicle's lateral motion wait for its gap (one
    /// per episode of consecutive steps), and steps it could not wait any longer.
    pub gate_deferrals: u32,
    /// Steps the gate found the gap shut with no room left to wait.
    pub gate_exhausted: u32,
    /// Station of the throughput section, m.
    pub section_station_m: f64,
    /// SUMO's identification.
    pub sumo_version: String,
    /// Wall time of the loop, s (not part of any deterministic output).
    pub wall_s: f64,
}

/// One sample of a vehicle's motion in the merge frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HistorySample {
    /// Time, s.
    pub t_s: f64,
    /// Station of the front, m.
    pub s_m: f64,
    /// Speed, m/s.
    pub v_mps: f64,
    /// Whether SUMO has it on the mainline lane (or a lane leading into or following it).
    pub in_merge_lane: bool,
}

/// A connected vehicle under sttrack's control.
struct Controlled {
    stepper: Stepper,
    lane: TaperedLane,
}

/// What is known of a vehicle in SUMO.
struct Seen {
    kind: Kind,
    lane: String,
    lane_pos: f64,
    pos: [f64; 2],
    angle_deg: f64,
    speed: f64,
    controlled: Option<Controlled>,
    done: bool,
    last_kind: Option<LaneKind>,
    crossed: bool,
    /// Whether it came from the ramp (route `ramp`).
    origin_ramp: bool,
}

/// SUMO output file names in the output directory.
pub mod files {
    /// Floating car data.
    pub const FCD: &str = "sumo-fcd.xml";
    /// SSM device output.
    pub const SSM: &str = "sumo-ssm.xml";
    /// Collisions.
    pub const COLLISIONS: &str = "sumo-collisions.xml";
    /// Trip information.
    pub const TRIPINFO: &str = "sumo-tripinfo.xml";
    /// Statistics.
    pub const STATISTICS: &str = "sumo-statistics.xml";
    /// Route file (demand).
    pub const ROUTES: &str = "sumo-routes.rou.xml";
    /// SUMO's log.
    pub const LOG: &str = "sumo-log.txt";
}

fn sumo_args(net: &CosimNetwork, s: &CosimSettings, dir: &Path) -> Vec<String> {
    let f = |n: &str| dir.join(n).display().to_string();
    let mut a: Vec<String> = vec![
        "-n".into(),
        net.net_file.display().to_string(),
        "--route-files".into(),
        f(files::ROUTES),
        "--step-length".into(),
        s.step_s.to_string(),
        "--begin".into(),
        "0".into(),
        "--end".into(),
        s.duration_s.to_string(),
        "--seed".into(),
        s.seed.to_string(),
        "--no-step-log".into(),
        "true".into(),
        // every warning on its own line (counted in the summary's `sumo_warnings`)
        "--aggregate-warnings".into(),
        "-1".into(),
        "--xml-validation".into(),
        "never".into(),
        "--collision.action".into(),
        "warn".into(),
        "--collision.check-junctions".into(),
        "true".into(),
        // only physical contact is a collision (SUMO's default also counts every gap below
        // the follower's minGap of 2.5 m, which a queue at standstill keeps at 2 m)
        "--collision.mingap-factor".into(),
        "0".into(),
        "--collision-output".into(),
        f(files::COLLISIONS),
        "--device.ssm.probability".into(),
        "1".into(),
        "--device.ssm.measures".into(),
        "TTC DRAC PET".into(),
        "--device.ssm.file".into(),
        f(files::SSM),
        "--fcd-output".into(),
        f(files::FCD),
        "--device.fcd.period".into(),
        s.fcd_period_s.to_string(),
        "--tripinfo-output".into(),
        f(files::TRIPINFO),
        "--tripinfo-output.write-unfinished".into(),
        "true".into(),
        "--statistic-output".into(),
        f(files::STATISTICS),
    ];
    a.shrink_to_fit();
    a
}

const SUBSCRIBED: [u8; 7] = [
    ids::VAR_TYPE,
    ids::VAR_LANE_ID,
    ids::VAR_LANEPOSITION,
    ids::VAR_POSITION,
    ids::VAR_ANGLE,
    ids::VAR_SPEED,
    ids::VAR_ACCELERATION,
];

/// Runs a co-simulation; SUMO writes its files into `dir`.
pub fn run_cosim(
    tools: &SumoTools,
    net: &CosimNetwork,
    mainline: &dyn ReferencePath,
    settings: &CosimSettings,
    dir: &Path,
) -> Result<CosimRun, CosimError> {
    validate(settings)?;
    let routes = routes_xml(
        net,
        &Demand {
            mainline_veh_h: settings.mainline_veh_h,
            ramp_veh_h: settings.ramp_veh_h,
            cav_share: settings.cav_share,
            end_s: settings.duration_s,
            length_m: settings.spec.length_m,
            width_m: settings.spec.width_m,
        },
    );
    let rf = dir.join(files::ROUTES);
    std::fs::write(&rf, routes).map_err(|e| CosimError::Io {
        path: rf.clone(),
        message: e.to_string(),
    })?;
    let wall = std::time::Instant::now();
    let mut sumo =
        SumoProcess::start(tools, &sumo_args(net, settings, dir), &dir.join(files::LOG))?;
    sumo.client.get_version();
    sumo.client.subscribe_simulation(&[
        ids::VAR_DEPARTED_VEHICLES_IDS,
        ids::VAR_ARRIVED_VEHICLES_IDS,
    ]);
    let first = send(&mut sumo, 0.0)?;
    let sumo_version = first.version.clone().map(|v| v.1).unwrap_or_default();
    let mut lp = Loop::new(net, mainline, settings);
    lp.absorb(&first, &mut sumo);
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let n = (settings.duration_s / settings.step_s).round() as usize;
    for k in 0..n {
        let t = step_time(k, settings.step_s);
        lp.step(k, t, &mut sumo)?;
        sumo.client.simulation_step();
        let answers = send(&mut sumo, t)?;
        lp.absorb(&answers, &mut sumo);
    }
    let t_end = step_time(n, settings.step_s);
    sumo.finish()
        .map_err(|e| died(e, t_end, "running".into(), ""))?;
    let mut run = lp.finish();
    run.sumo_version = sumo_version;
    run.wall_s = wall.elapsed().as_secs_f64();
    Ok(run)
}

fn validate(s: &CosimSettings) -> Result<(), CosimError> {
    if s.substeps == 0 {
        return Err(CosimError::Settings("substeps must be ≥ 1".into()));
    }
    check_run_numbers(&RunNumbers {
        duration_s: s.duration_s,
        step_s: s.step_s,
        cav_share: s.cav_share,
        mainline_veh_h: s.mainline_veh_h,
        ramp_veh_h: s.ramp_veh_h,
    })
    .map_err(CosimError::Settings)
}

fn died(e: TraciError, t: f64, status: String, log: &str) -> CosimError {
    CosimError::Died {
        t_s: t,
        status,
        detail: if log.is_empty() {
            e.to_string()
        } else {
            format!("{e}; SUMO log: {log}")
        },
    }
}

fn send(sumo: &mut SumoProcess, t: f64) -> Result<Answers, CosimError> {
    sumo.client.send().map_err(|e| {
        std::thread::sleep(std::time::Duration::from_millis(100));
        let status = sumo.exit_status().unwrap_or_else(|| "running".into());
        died(e, t, status, &last_line(sumo.log()))
    })
}

struct Loop<'a> {
    net: &'a CosimNetwork,
    s: &'a CosimSettings,
    coord: Coordinator,
    seen: BTreeMap<String, Seen>,
    records: BTreeMap<String, VehicleRecord>,
    merges: Vec<MergeRecord>,
    histories: BTreeMap<String, Vec<HistorySample>>,
    planned: BTreeMap<String, sttrack::merging::MergeAnalysis>,
    crossings: Vec<(f64, String)>,
    replans: u32,
    no_safe_slot: u32,
    infeasible_kept: u32,
    diverged: u32,
    held: u32,
    guard_actions: u32,
    guarding: std::collections::BTreeSet<String>,
    gate_deferrals: u32,
    gate_exhausted: u32,
    gated: std::collections::BTreeSet<String>,
    heading: f64,
    origin: [f64; 2],
    origin_s: f64,
    section_m: f64,
    verify_every: usize,
}

impl<'a> Loop<'a> {
    fn new(net: &'a CosimNetwork, mainline: &dyn ReferencePath, s: &'a CosimSettings) -> Self {
        let p = mainline.pose_at(net.zone_start_m);
        let mut slot = s.slot;
        slot.ramp_offset_m = net.ramp_offset_m;
        let coord = Coordinator::new(CoordinatorSettings {
            slot,
            geometry: MergeGeometry {
                merge_station_m: s.merge_station_m,
                road_start_m: mainline.start_station(),
                road_end_m: mainline.end_station(),
            },
            horizon_s: s.horizon_s,
            ramp_end_m: acceleration_lane_end_m(net, s.merge_station_m),
            zone_start_m: net.zone_start_m,
            // the hardest braking a little inside the vehicle's own limit
            guard: GuardSettings {
                emergency_mps2: (0.9 * -s.vehicle.min_accel_mps2).max(4.0),
                ..GuardSettings::default()
            },
        });
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let verify_every = ((s.verify_every_s / s.step_s).round() as usize).max(1);
        Self {
            net,
            s,
            coord,
            seen: BTreeMap::new(),
            records: BTreeMap::new(),
            merges: Vec::new(),
            histories: BTreeMap::new(),
            planned: BTreeMap::new(),
            crossings: Vec::new(),
            replans: 0,
            no_safe_slot: 0,
            infeasible_kept: 0,
            diverged: 0,
            held: 0,
            guard_actions: 0,
            guarding: std::collections::BTreeSet::new(),
            gate_deferrals: 0,
            gate_exhausted: 0,
            gated: std::collections::BTreeSet::new(),
            heading: p.heading,
            origin: [p.x, p.y],
            origin_s: p.s,
            section_m: s.merge_station_m + s.release_after_m,
            verify_every,
        }
    }

    /// Takes the answers of a TraCI batch: departures (subscribed next), arrivals, states.
    fn absorb(&mut self, a: &Answers, sumo: &mut SumoProcess) {
        for r in &a.subscriptions {
            if r.response == ids::RESPONSE_SUBSCRIBE_SIM_VARIABLE {
                if let Some(Value::List(dep)) = r.get(ids::VAR_DEPARTED_VEHICLES_IDS) {
                    for id in dep {
                        sumo.client.subscribe_vehicle(id, &SUBSCRIBED);
                    }
                }
                if let Some(Value::List(arr)) = r.get(ids::VAR_ARRIVED_VEHICLES_IDS) {
                    for id in arr {
                        if let Some(v) = self.seen.remove(id)
                            && let Some(rec) = self.records.get_mut(id)
                            && v.controlled.is_some()
                        {
                            rec.handover = Handover::Controlled;
                        }
                    }
                }
                continue;
            }
            let id = &r.object;
            let str_of = |var| match r.get(var) {
                Some(Value::Str(s)) => Some(s.clone()),
                _ => None,
            };
            let f = |var| r.get(var).and_then(Value::as_f64).unwrap_or(f64::NAN);
            let pos = match r.get(ids::VAR_POSITION) {
                Some(Value::Pos(x, y)) => [x - self.net.net.offset[0], y - self.net.net.offset[1]],
                _ => [f64::NAN; 2],
            };
            let kind = if str_of(ids::VAR_TYPE).as_deref() == Some(CAV_TYPE) {
                Kind::Cav
            } else {
                Kind::Human
            };
            let lane = str_of(ids::VAR_LANE_ID).unwrap_or_default();
            if kind == Kind::Cav && !self.seen.contains_key(id) {
                // a connected vehicle changes lanes only when sttrack drives it, until it is
                // handed back: SUMO's strategic lane change would otherwise move a ramp vehicle
                // into the mainline lane in its first step on the zone's first road, before the
                // coordinator sees it, and its keep-right rule would move a connected vehicle
                // from the outer mainline lane into the merge lane right behind a merging one
                sumo.client.set_vehicle_int(id, ids::VAR_LANECHANGE_MODE, 0);
            }
            let e = self.seen.entry(id.clone()).or_insert_with(|| Seen {
                kind,
                lane: String::new(),
                lane_pos: 0.0,
                pos,
                angle_deg: 0.0,
                speed: 0.0,
                controlled: None,
                done: false,
                last_kind: None,
                crossed: false,
                origin_ramp: id.starts_with("ramp"),
            });
            e.lane = lane;
            e.lane_pos = f(ids::VAR_LANEPOSITION);
            e.pos = pos;
            e.angle_deg = f(ids::VAR_ANGLE);
            e.speed = f(ids::VAR_SPEED);
            self.records
                .entry(id.clone())
                .or_insert_with(|| VehicleRecord {
                    id: id.clone(),
                    kind,
                    origin: if id.starts_with("ramp") {
                        "ramp".into()
                    } else {
                        "mainline".into()
                    },
                    entry_s: f64::NAN,
                    exit_s: None,
                    delay_s: None,
                    slot_first_s: None,
                    slot_s: None,
                    replans: 0,
                    handover: Handover::None,
                });
        }
    }

    fn front_of(&self, c: &Controlled) -> [f64; 2] {
        let st = c.stepper.state();
        let (sh, ch) = st.yaw.sin_cos();
        let half = 0.5 * self.s.spec.length_m;
        [st.x + half * ch, st.y + half * sh]
    }

    /// Merge-frame observation of a vehicle, if it is on a lane of the merge.
    fn observe(&self, id: &str, v: &Seen) -> Option<(Observation, LaneKind)> {
        let info = self.net.lanes.get(&v.lane)?;
        let (s, lane) = match &v.controlled {
            Some(c) => {
                let f = self.front_of(c);
                let (s, _) = c.lane.frame(f[0], f[1]);
                let lane = self.coord.slot(id).map_or(MergeLane::Mainline, |s| s.lane);
                (s, lane)
            }
            None => {
                let lane = match info.kind {
                    LaneKind::Merge => MergeLane::Mainline,
                    LaneKind::Ramp => MergeLane::Ramp,
                    LaneKind::Other => return None,
                };
                (info.start_station_m + v.lane_pos, lane)
            }
        };
        let speed = v
            .controlled
            .as_ref()
            .map_or(v.speed, |c| c.stepper.state().speed());
        Some((
            Observation {
                id: id.into(),
                lane,
                s_m: s,
                v_mps: speed,
                spec: self.s.spec,
            },
            info.kind,
        ))
    }

    fn step(&mut self, k: usize, t: f64, sumo: &mut SumoProcess) -> Result<(), CosimError> {
        let mut obs: Vec<(Observation, LaneKind)> = Vec::with_capacity(self.seen.len());
        for (id, v) in &self.seen {
            if let Some(o) = self.observe(id, v) {
                obs.push(o);
            }
        }
        self.record_histories(t, &obs);
        let all: Vec<Observation> = obs.iter().map(|o| o.0.clone()).collect();
        if self.s.coordinate {
            self.admit(t, &all, sumo)?;
            if k.is_multiple_of(self.verify_every) {
                self.verify(t, &all, sumo)?;
            }
            self.guard(t, &all);
            self.gate(t, &all);
        }
        self.drive(t, sumo);
        Ok(())
    }

    /// Lateral offset from the mainline lane centre, m: controlled vehicles where sttrack has
    /// them, the others by their lane.
    fn lateral_of(&self, o: &Observation) -> f64 {
        match self.seen.get(&o.id).and_then(|v| v.controlled.as_ref()) {
            Some(c) => {
                let f = self.front_of(c);
                c.lane.frame(f[0], f[1]).1
            }
            None => match o.lane {
                MergeLane::Mainline => 0.0,
                MergeLane::Ramp => self.net.ramp_offset_m,
            },
        }
    }

    /// The lane-change gate ([`Coordinator::gate`]) of every controlled ramp vehicle against
    /// the vehicles in the mainline lane (lateral offset within half the ramp's offset of its
    /// centre).
    fn gate(&mut self, t: f64, all: &[Observation]) {
        let half = 0.5 * self.net.ramp_offset_m.abs();
        let in_lane: Vec<Observation> = all
            .iter()
            .filter(|o| self.lateral_of(o).abs() < half)
            .cloned()
            .collect();
        for me in all {
            if self.seen.get(&me.id).is_none_or(|v| v.controlled.is_none()) {
                continue;
            }
            match self.coord.gate(t, me, &in_lane) {
                GateOutcome::Deferred => {
                    if self.gated.insert(me.id.clone()) {
                        self.gate_deferrals += 1;
                    }
                }
                GateOutcome::Exhausted => {
                    self.gate_exhausted += 1;
                    self.gated.remove(&me.id);
                }
                GateOutcome::Open => {
                    self.gated.remove(&me.id);
                }
            }
        }
    }

    /// The following guard of every controlled vehicle against the vehicle ahead in its lane
    /// (lateral bands within a vehicle width plus 0.6 m of each other).
    fn guard(&mut self, t: f64, all: &[Observation]) {
        let lat: Vec<f64> = all.iter().map(|o| self.lateral_of(o)).collect();
        let near = self.s.spec.width_m + 0.6;
        let length = self.s.spec.length_m;
        for (i, me) in all.iter().enumerate() {
            if self.seen.get(&me.id).is_none_or(|v| v.controlled.is_none()) {
                continue;
            }
            let n_me = lat.get(i).copied().unwrap_or(0.0);
            let leader = all
                .iter()
                .zip(&lat)
                .filter(|(o, n)| o.id != me.id && o.s_m > me.s_m && (**n - n_me).abs() < near)
                .min_by(|a, b| a.0.s_m.total_cmp(&b.0.s_m))
                .map(|(o, _)| LeaderGap {
                    gap_m: o.s_m - length - me.s_m,
                    v_mps: o.v_mps,
                });
            let acted = self
                .coord
                .guard(&me.id, t, me.v_mps, leader, all)
                .unwrap_or(false);
            if acted {
                if self.guarding.insert(me.id.clone()) {
                    self.guard_actions += 1;
                }
            } else {
                self.guarding.remove(&me.id);
            }
        }
    }

    fn record_histories(&mut self, t: f64, obs: &[(Observation, LaneKind)]) {
        let lo = self.net.zone_start_m - 100.0;
        let hi = self.section_m + 50.0;
        for (o, kind) in obs {
            let merge_now = *kind == LaneKind::Merge;
            if o.s_m >= lo && o.s_m <= hi {
                self.histories
                    .entry(o.id.clone())
                    .or_default()
                    .push(HistorySample {
                        t_s: t,
                        s_m: o.s_m,
                        v_mps: o.v_mps,
                        in_merge_lane: merge_now,
                    });
            }
            if let Some(v) = self.seen.get_mut(&o.id) {
                if v.last_kind == Some(LaneKind::Ramp) && merge_now {
                    let coordinated = v.controlled.is_some();
                    self.merges.push(MergeRecord {
                        id: o.id.clone(),
                        kind: v.kind,
                        coordinated,
                        t_s: t,
                        station_m: o.s_m,
                        pairs: Vec::new(),
                    });
                }
                v.last_kind = Some(*kind);
                if !v.crossed && o.s_m >= self.section_m && merge_now {
                    v.crossed = true;
                    self.crossings.push((t, o.id.clone()));
                }
            }
        }
        // vehicles on other lanes crossing the section count too
        for (id, v) in &mut self.seen {
            if v.crossed {
                continue;
            }
            if let Some(info) = self.net.lanes.get(&v.lane)
                && info.kind == LaneKind::Other
                && info.start_station_m + v.lane_pos >= self.section_m
                && info.start_station_m >= self.net.zone_start_m - 1.0
            {
                v.crossed = true;
                self.crossings.push((t, id.clone()));
            }
        }
    }

    fn admit(
        &mut self,
        t: f64,
        all: &[Observation],
        sumo: &mut SumoProcess,
    ) -> Result<(), CosimError> {
        let candidates: Vec<Observation> = all
            .iter()
            .filter(|o| {
                self.seen
                    .get(&o.id)
                    .is_some_and(|v| v.kind == Kind::Cav && v.controlled.is_none() && !v.done)
                    && o.s_m >= self.net.zone_start_m
                    && o.s_m < self.s.merge_station_m - 1.0
            })
            .cloned()
            .collect();
        for who in candidates {
            // a plan the merge check cannot judge (for example paths that never meet) gets no
            // slot: the vehicle stays with SUMO
            let status = self
                .coord
                .admit(t, &who, all)
                .unwrap_or(SlotStatus::NoSafeSlot);
            if status == SlotStatus::NoSafeSlot {
                self.no_safe_slot += 1;
                self.hand_back(&who.id, Handover::NoSafeSlot, sumo);
                continue;
            }
            if status == SlotStatus::Held {
                self.held += 1;
            }
            self.take_over(&who, sumo)?;
        }
        Ok(())
    }

    fn take_over(&mut self, who: &Observation, sumo: &mut SumoProcess) -> Result<(), CosimError> {
        let Some(v) = self.seen.get_mut(&who.id) else {
            return Ok(());
        };
        // the front is where SUMO has it; the body is aligned with the zone's straight lanes
        // (SUMO's angle at the end of a junction lane still turns)
        let yaw = self.heading;
        let half = 0.5 * self.s.spec.length_m;
        let x0 = VehicleState {
            x: v.pos[0] - half * yaw.cos(),
            y: v.pos[1] - half * yaw.sin(),
            yaw,
            vx: v.speed.max(0.0),
            vy: 0.0,
            yaw_rate: 0.0,
            steer: 0.0,
            accel: 0.0,
        };
        let offset_m = match who.lane {
            MergeLane::Ramp => self.net.ramp_offset_m,
            MergeLane::Mainline => 0.0,
        };
        let lane = TaperedLane {
            origin: self.origin,
            origin_station_m: self.origin_s,
            heading_rad: self.heading,
            stations_m: [self.net.zone_start_m - 50.0, self.section_m + 200.0],
            merge_station_m: self.s.merge_station_m,
            taper_m: self.s.slot.taper_length_m,
            offset_m,
            front_offset_m: half,
        };
        let dt_c = self.s.step_s / f64::from(self.s.substeps);
        let seed = self
            .s
            .seed
            .wrapping_mul(1_000_003)
            .wrapping_add(fnv(&who.id));
        let stepper = Stepper::new(
            &self.s.vehicle,
            &self.s.controller,
            &StepperSettings {
                dt_s: dt_c,
                model: self.s.model,
                max_substep_s: sttrack::vehicle::Vehicle::DEFAULT_MAX_SUBSTEP_S,
                localisation: self.s.localisation,
                seed,
                max_lateral_error_m: 2.0,
            },
            x0,
        )
        .map_err(|e| CosimError::Settings(e.to_string()))?;
        v.controlled = Some(Controlled { stepper, lane });
        sumo.client
            .set_vehicle_int(&who.id, ids::VAR_SPEEDSETMODE, 0);
        sumo.client
            .set_vehicle_int(&who.id, ids::VAR_LANECHANGE_MODE, 0);
        if let (Some(rec), Some(slot)) = (self.records.get_mut(&who.id), self.coord.slot(&who.id)) {
            rec.slot_first_s = slot.first_merge_time_s;
            rec.slot_s = slot.merge_time_s;
            rec.handover = Handover::Controlled;
            if let Some(a) = &slot.analysis {
                self.planned.insert(who.id.clone(), a.clone());
            }
        }
        Ok(())
    }

    fn verify(
        &mut self,
        t: f64,
        all: &[Observation],
        sumo: &mut SumoProcess,
    ) -> Result<(), CosimError> {
        let ramp: Vec<Observation> = all
            .iter()
            .filter(|o| {
                o.lane == MergeLane::Ramp
                    && self.seen.get(&o.id).is_some_and(|v| v.controlled.is_some())
            })
            .cloned()
            .collect();
        for who in ramp {
            // a slot that became infeasible without a safe replacement is kept (handing a
            // vehicle back to SUMO in the middle of its lane change is worse)
            let backup = self.coord.clone();
            let st = self
                .coord
                .verify(t, &who, all)
                .unwrap_or(SlotStatus::NoSafeSlot);
            if st == SlotStatus::NoSafeSlot {
                self.coord = backup;
                self.infeasible_kept += 1;
                continue;
            }
            match st {
                SlotStatus::Assigned => {}
                SlotStatus::Held => {
                    if !backup.slot(&who.id).is_some_and(|s| s.held) {
                        self.held += 1;
                    }
                }
                SlotStatus::Replanned => {
                    self.replans += 1;
                    if let (Some(rec), Some(slot)) =
                        (self.records.get_mut(&who.id), self.coord.slot(&who.id))
                    {
                        rec.slot_s = slot.merge_time_s;
                        rec.replans = slot.replans;
                        if let Some(a) = &slot.analysis {
                            self.planned.insert(who.id.clone(), a.clone());
                        }
                    }
                }
                SlotStatus::NoSafeSlot => {
                    self.no_safe_slot += 1;
                    self.hand_back(&who.id, Handover::NoSafeSlot, sumo);
                }
            }
        }
        Ok(())
    }

    fn hand_back(&mut self, id: &str, how: Handover, sumo: &mut SumoProcess) {
        self.coord.release(id);
        if let Some(v) = self.seen.get_mut(id) {
            if v.controlled.take().is_some() {
                sumo.client.set_vehicle_int(id, ids::VAR_SPEEDSETMODE, 31);
            }
            // SUMO's default lane changing back (also for a ramp vehicle refused at the zone)
            sumo.client
                .set_vehicle_int(id, ids::VAR_LANECHANGE_MODE, 1621);
            v.done = true;
        }
        if let Some(r) = self.records.get_mut(id) {
            r.handover = how;
        }
    }

    /// Steps every controlled vehicle to `t + dt` and queues its `moveToXY`.
    fn drive(&mut self, t: f64, sumo: &mut SumoProcess) {
        let dt_c = self.s.step_s / f64::from(self.s.substeps);
        let ids: Vec<String> = self
            .seen
            .iter()
            .filter(|(_, v)| v.controlled.is_some())
            .map(|(id, _)| id.clone())
            .collect();
        for id in ids {
            let mut outcome = None;
            if let Some(v) = self.seen.get_mut(&id)
                && let Some(c) = v.controlled.as_mut()
            {
                if c.lane.offset_m != 0.0 {
                    // a ramp vehicle's path: the taper where the gate has moved it
                    c.lane.merge_station_m = self.coord.taper_end_m(&id);
                }
                for j in 0..self.s.substeps {
                    let tj = t + step_time(j as usize, dt_c);
                    let Some(tg) = self.coord.target(&id, tj) else {
                        outcome = Some(Handover::Completed);
                        break;
                    };
                    let target = c.lane.target_state(tj, &tg);
                    if c.stepper.step(tj, &target, &c.lane).is_err() {
                        outcome = Some(Handover::Diverged);
                        break;
                    }
                }
            }
            let Some(v) = self.seen.get(&id) else {
                continue;
            };
            let Some(c) = v.controlled.as_ref() else {
                continue;
            };
            let f = self.front_of(c);
            let (s_front, _) = c.lane.frame(f[0], f[1]);
            if outcome.is_none() && s_front >= self.section_m {
                outcome = Some(Handover::Completed);
            }
            match outcome {
                Some(how) => {
                    if how == Handover::Diverged {
                        self.diverged += 1;
                    }
                    self.hand_back(&id, how, sumo);
                }
                None => {
                    let yaw = c.stepper.heading();
                    let route = if v.origin_ramp {
                        &self.net.ramp_route
                    } else {
                        &self.net.mainline_route
                    };
                    // the lane sttrack has it in (SUMO's own lane only off every lane)
                    let (edge, lane) = match nearest_lane(&self.net.net, route, f) {
                        Some((l, d)) if d <= 0.5 * l.width_m => {
                            (l.edge.as_str(), i32::try_from(l.index).unwrap_or(0))
                        }
                        _ => split_lane(&v.lane),
                    };
                    sumo.client.move_to_xy(
                        &id,
                        edge,
                        lane,
                        f[0] + self.net.net.offset[0],
                        f[1] + self.net.net.offset[1],
                        90.0 - yaw.to_degrees(),
                        1,
                    );
                }
            }
        }
    }

    fn finish(self) -> CosimRun {
        let mut run = CosimRun {
            vehicles: self.records.into_values().collect(),
            merges: self.merges,
            section_crossings: self.crossings,
            histories: self.histories,
            replans: self.replans,
            no_safe_slot: self.no_safe_slot,
            infeasible_kept: self.infeasible_kept,
            diverged: self.diverged,
            held: self.held,
            guard_actions: self.guard_actions,
            gate_deferrals: self.gate_deferrals,
            gate_exhausted: self.gate_exhausted,
            section_station_m: self.section_m,
            sumo_version: String::new(),
            wall_s: 0.0,
        };
        crate::measure::measure_merges(&mut run, self.s, &self.planned);
        run
    }
}

/// Station where the acceleration lane ends, m (merge frame): the end of lane 0 of the
/// extension `st_acc`, into which the acceleration lane of the mapped road continues (the end
/// of the mapped road's acceleration lane edge was taken before: 98.5 m on the shipped
/// scenario, before the taper even starts, where the lane goes on to 295 m); `fallback` when
/// the network has no such lane.
fn acceleration_lane_end_m(net: &CosimNetwork, fallback: f64) -> f64 {
    ["st_acc_0", net.accel_lane.as_str()]
        .iter()
        .find_map(|id| {
            net.lanes
                .get(*id)
                .zip(net.net.lanes.get(*id))
                .map(|(i, l)| i.start_station_m + l.length_m)
        })
        .unwrap_or(fallback)
}

fn split_lane(lane: &str) -> (&str, i32) {
    match lane.rsplit_once('_') {
        Some((e, i)) if !e.starts_with(':') => (e, i.parse().unwrap_or(0)),
        _ => ("", 0),
    }
}

fn fnv(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}
