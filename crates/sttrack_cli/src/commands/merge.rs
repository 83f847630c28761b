//! `sttrack merge`: plan on-ramp merges with the safe spatiotemporal distance, check plans
//! against tracking-error envelopes.

use crate::Global;
use crate::units;
use anyhow::{Context, Result, bail};
use clap::{Subcommand, ValueEnum};
use std::collections::BTreeMap;
use std::path::PathBuf;
use sttrack::merging::{
    LaneTrack, MergeAnalysis, MergeGeometry, PlannedVehicle, Priority, RampArrival, RssParams,
    ScheduledArrival, SlotOutcome, SlotPlan, SlotSettings, SpacingRule, TrackSample, VehicleSpec,
    analyze_merge, plan_merge,
};
use sttrack::road::{Alignment, ReferencePath};
use sttrack::time::Timestamp;
use sttrack::trajectory::{Sample, Trajectory};
use sttrack_io::merging::{
    self as mio, LoadedScenario, MergeSummary, PLAN_FORMAT, PlanManifest, PlanVehicle, Role,
    SUMMARY_FORMAT,
};
use sttrack_io::output::StagedDir;
use sttrack_io::trajectory_csv::trajectory_to_csv;

/// Arguments of `sttrack merge`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: MergeCommand,
}

#[derive(Debug, Subcommand)]
enum MergeCommand {
    /// Choose the earliest safe merge slot for the ramp vehicle of a merge scenario and write
    /// every vehicle's plan (merge.json, <id>.track.csv, <id>.csv, plan.json, pairs.csv,
    /// summary.json, diagram.svg).
    Plan(PlanArgs),
    /// Check given plans against tracking-error envelopes (pairs.csv, summary.json, diagram).
    Check(CheckArgs),
    /// Drive every vehicle of a plan in closed loop with seeded disturbances; compare the
    /// measured gaps and PET with the planned worst case (runs.csv, envelopes.toml,
    /// summary.json).
    Simulate(SimulateArgs),
    /// Co-simulate the merge at traffic scale with SUMO: connected vehicles driven by sttrack
    /// on coordinator slots, human drivers by SUMO (summary.json, vehicles.csv, merges.csv,
    /// SUMO's FCD and SSM files).
    Cosim(super::cosim::CosimArgs),
}

#[derive(Debug, clap::Args)]
struct SimulateArgs {
    /// Plan directory written by `sttrack merge plan` (needs the <id>.csv trajectories).
    #[arg(long)]
    plans: PathBuf,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    /// Controller of every vehicle (`paper`, `dual-pid`, `speed-pid`, ...).
    #[arg(long, default_value = "paper")]
    controller: String,
    /// Vehicle preset (`midsize`, `bmw320i`, `lincoln-mkz`, `ideal`).
    #[arg(long, default_value = "midsize")]
    vehicle: String,
    /// Number of seeds (runs of every vehicle).
    #[arg(long, default_value_t = 5)]
    seeds: u64,
    /// First seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Localisation profile: `off` or `real-vehicle` (RTK-grade noise, 50 ms latency).
    #[arg(long, default_value = "real-vehicle")]
    localisation: String,
    /// Initial longitudinal offset spread (uniform ±), e.g. `0.5m`.
    #[arg(long, value_parser = units::length, default_value = "0.5m")]
    station_spread: f64,
    /// Initial speed offset spread (uniform ±), e.g. `0.5m/s`.
    #[arg(long, value_parser = units::speed, default_value = "0.5m/s")]
    speed_spread: f64,
    /// Control period.
    #[arg(long, value_parser = units::duration, default_value = "0.02s")]
    control_period: f64,
    /// Spacing rule.
    #[arg(long, value_enum, default_value = "time-gap")]
    spacing: SpacingArg,
    /// Time gap of the time-gap rule.
    #[arg(long, value_parser = units::duration, default_value = "1.0s")]
    time_gap: f64,
    /// Standstill distance of the time-gap rule.
    #[arg(long, value_parser = units::length, default_value = "2m")]
    standstill: f64,
}

/// Priority on the command line.
#[derive(Debug, Clone, Copy, ValueEnum)]
enum PriorityArg {
    /// Mainline plans are kept; the ramp vehicle takes the earliest safe gap.
    Mainline,
    /// The ramp vehicle keeps its natural arrival; conflicting mainline vehicles get later plans.
    Ramp,
}

/// Spacing rule on the command line.
#[derive(Debug, Clone, Copy, ValueEnum)]
enum SpacingArg {
    /// `--standstill + --time-gap · v_follower`.
    TimeGap,
    /// RSS safe distance with ad-rss-lib's defaults (ρ 1 s, 3.5 / 4 / 8 m/s²).
    Rss,
    /// RSS safe distance with values for connected vehicles (ρ 0.3 s, 1.5 / 4 / 8 m/s²).
    RssConnected,
}

#[derive(Debug, clap::Args)]
struct PlanArgs {
    /// Merge scenario (TOML; see scenarios/merge/).
    #[arg(long)]
    scenario: PathBuf,
    /// Output plan directory.
    #[arg(long)]
    out: PathBuf,
    /// Override the scenario's priority.
    #[arg(long, value_enum)]
    priority: Option<PriorityArg>,
    /// Envelope file replacing the scenario's `[envelopes]` (for example the `envelopes.toml`
    /// measured by `sttrack merge simulate`).
    #[arg(long)]
    envelopes: Option<PathBuf>,
}

#[derive(Debug, clap::Args)]
struct CheckArgs {
    /// Plan directory (merge.json and the track files it names).
    #[arg(long)]
    plans: PathBuf,
    /// Envelope file (TOML: [default] and [vehicles.<id>] with max_lead_m, max_lag_m,
    /// max_lateral_m, or summary = "path/to/summary.json").
    #[arg(long)]
    envelopes: PathBuf,
    /// Output directory (default: the plan directory).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Spacing rule.
    #[arg(long, value_enum, default_value = "time-gap")]
    spacing: SpacingArg,
    /// Time gap of the time-gap rule (`1.0s`).
    #[arg(long, value_parser = units::duration, default_value = "1.0s")]
    time_gap: f64,
    /// Standstill distance of the time-gap rule (`2m`).
    #[arg(long, value_parser = units::length, default_value = "2m")]
    standstill: f64,
    /// Check step (`0.05s`).
    #[arg(long, value_parser = units::duration, default_value = "0.05s")]
    dt: f64,
    /// Diagram format.
    #[arg(long, value_enum, default_value = "svg")]
    format: FormatArg,
}

/// Figure format on the command line.
#[derive(Debug, Clone, Copy, ValueEnum)]
enum FormatArg {
    /// SVG.
    Svg,
    /// PNG.
    Png,
}

/// Runs the command.
pub fn run(args: Args, global: Global) -> Result<()> {
    match args.command {
        MergeCommand::Plan(a) => plan(a, global),
        MergeCommand::Check(a) => check(a, global),
        MergeCommand::Simulate(a) => simulate(a, global),
        MergeCommand::Cosim(a) => super::cosim::run(a, global),
    }
}

fn spacing_rule(arg: SpacingArg, time_gap_s: f64, standstill_m: f64) -> SpacingRule {
    match arg {
        SpacingArg::TimeGap => SpacingRule::TimeGap {
            time_gap_s,
            standstill_m,
        },
        SpacingArg::Rss => SpacingRule::Rss(RssParams::AD_RSS_LIB),
        SpacingArg::RssConnected => SpacingRule::Rss(RssParams::CONNECTED),
    }
}

fn check(a: CheckArgs, global: Global) -> Result<()> {
    let plans = mio::read_plans(&a.plans)?;
    let envelopes = mio::read_envelopes(&a.envelopes)?;
    let (ramp, mainline) = plans
        .vehicles(&envelopes)
        .with_context(|| format!("{}", a.plans.join("merge.json").display()))?;
    let rule = spacing_rule(a.spacing, a.time_gap, a.standstill);
    let analysis = analyze_merge(&ramp, &mainline, &plans.manifest.geometry, &rule, a.dt)
        .with_context(|| format!("checking the plans in {}", a.plans.display()))?;
    let format = match a.format {
        FormatArg::Svg => sttrack_plot::Format::Svg,
        FormatArg::Png => sttrack_plot::Format::Png,
    };
    let out = a.out.unwrap_or_else(|| a.plans.clone());
    let stage = StagedDir::new(&out)?;
    write_check_outputs(&stage, &ramp, &mainline, &rule, &analysis, format)?;
    stage.commit()?;
    if !global.quiet {
        print_analysis(&analysis);
    }
    Ok(())
}

fn write_check_outputs(
    stage: &StagedDir,
    ramp: &PlannedVehicle,
    mainline: &[PlannedVehicle],
    rule: &SpacingRule,
    analysis: &MergeAnalysis,
    format: sttrack_plot::Format,
) -> Result<()> {
    let envelopes: BTreeMap<_, _> = std::iter::once(ramp)
        .chain(mainline)
        .map(|v| (v.id.clone(), v.spec.envelope))
        .collect();
    stage.write("pairs.csv", mio::pairs_to_csv(analysis))?;
    stage.write(
        "summary.json",
        mio::to_json(&MergeSummary {
            format: SUMMARY_FORMAT.into(),
            spacing: *rule,
            envelopes,
            analysis: analysis.clone(),
        }),
    )?;
    let fig = sttrack_plot::merge_diagram(ramp, mainline, analysis, format)?;
    stage.write(&format!("diagram.{}", format.extension()), fig)?;
    Ok(())
}

fn opt(v: Option<f64>, unit: &str) -> String {
    v.map_or_else(|| "–".into(), |v| format!("{v:.2} {unit}"))
}

fn print_analysis(a: &MergeAnalysis) {
    println!(
        "merge of {} at {:.1} m, t = {:.2} s: {}",
        a.ramp,
        a.merge_station_m,
        a.ramp_merge_time_s,
        if a.safe { "safe" } else { "UNSAFE" }
    );
    for p in &a.pairs {
        println!(
            "  {:>3} → {:<3} required {:.2} m ({}), planned {:.2} m, worst {:.2} m, min margin {:.2} m{}; headway {}, PET {} (worst {}), TTC {}, DRAC {}",
            p.leader,
            p.follower,
            p.required_gap_m,
            opt(p.required_gap_s, "s"),
            p.planned_gap_m,
            p.worst_gap_m,
            p.min_margin_m,
            if p.safe { "" } else { " VIOLATED" },
            opt(p.headway_s, "s"),
            opt(p.pet_s, "s"),
            opt(p.worst_pet_s, "s"),
            opt(p.worst_ttc_s, "s"),
            opt(p.worst_drac_mps2, "m/s²"),
        );
    }
    if let (Some(c), Some(c0)) = (a.capacity_veh_h, a.capacity_no_error_veh_h) {
        println!(
            "  merge-lane capacity {c:.0} veh/h ({c0:.0} veh/h with perfect tracking: the tracking errors cost {:.0} veh/h)",
            c0 - c
        );
    }
}

// ------------------------------------------------------------------ plan

fn plan(a: PlanArgs, global: Global) -> Result<()> {
    let mut loaded = mio::read_scenario(&a.scenario)?;
    if let Some(e) = &a.envelopes {
        loaded.envelopes = mio::read_envelopes(e)?;
    }
    let loaded = loaded;
    let sc = &loaded.scenario;
    let priority = match a.priority {
        Some(PriorityArg::Mainline) => Priority::Mainline,
        Some(PriorityArg::Ramp) => Priority::Ramp,
        None => sc.planning.priority,
    };
    let spec = |id: &str| -> Result<VehicleSpec> {
        Ok(VehicleSpec {
            length_m: sc.vehicle.length_m,
            width_m: sc.vehicle.width_m,
            envelope: loaded.envelopes.get(id)?,
        })
    };
    let p = &sc.planning;
    let [span0, span1] = sc.plan_span_s;
    let mainline: Vec<PlannedVehicle> = sc
        .mainline
        .iter()
        .map(|m| {
            ScheduledArrival {
                id: m.id.clone(),
                spec: spec(&m.id)?,
                t_s: m.t_s,
                v_mps: m.speed_mps,
            }
            .to_planned(sc.reference_station_m, span0, span1, p.dt_s)
            .with_context(|| format!("{}: mainline vehicle `{}`", a.scenario.display(), m.id))
        })
        .collect::<Result<_>>()?;
    let geometry = MergeGeometry {
        merge_station_m: sc.road.merge_station_m,
        road_start_m: loaded.mainline.start_station(),
        road_end_m: loaded.mainline.end_station(),
    };
    let ramp_merge = mio::ramp_merge_station(&loaded);
    let to_go = ramp_merge - sc.ramp.station_m;
    if to_go.is_nan() || to_go <= 0.0 {
        bail!(
            "{}: ramp.station_m {} m is not before ramp_merge_station_m {} m",
            a.scenario.display(),
            sc.ramp.station_m,
            ramp_merge
        );
    }
    let ramp_offset_m = ramp_offset(&loaded, p.taper_length_m);
    let settings = SlotSettings {
        priority,
        spacing: sc.spacing,
        merge_speed_mps: p.merge_speed_mps,
        accel_max_mps2: p.accel_max_mps2,
        jerk_max_mps3: p.jerk_max_mps3,
        speed_min_mps: p.speed_min_mps,
        speed_max_mps: p.speed_max_mps,
        horizon_s: p.horizon_s,
        search_step_s: p.search_step_s,
        dt_s: p.dt_s,
        ramp_offset_m,
        taper_length_m: p.taper_length_m,
        after_merge_s: p.after_merge_s,
    };
    let arrival = RampArrival {
        id: sc.ramp.id.clone(),
        spec: spec(&sc.ramp.id)?,
        t_s: sc.ramp.t_s,
        distance_to_merge_m: to_go,
        v_mps: sc.ramp.speed_mps,
    };
    let outcome = plan_merge(&arrival, &mainline, &geometry, &settings)
        .with_context(|| format!("{}: planning the merge", a.scenario.display()))?;
    let plan = match outcome {
        SlotOutcome::Planned(p) => p,
        SlotOutcome::NoSafeSlot {
            horizon_s,
            earliest_reachable_s,
            candidates,
        } => bail!(
            "{}: no safe merge slot within the {horizon_s} s horizon ({candidates} candidates checked; earliest reachable merge {})",
            a.scenario.display(),
            earliest_reachable_s.map_or_else(|| "none".into(), |t| format!("at {t:.2} s"))
        ),
    };
    // real geometry: the ramp vehicle on its route, its lateral offset from the mainline lane
    let (ramp_traj, ramp_track) = ramp_on_road(&loaded, &plan, &settings)?;
    let ramp_real = PlannedVehicle {
        track: ramp_track,
        ..plan.ramp.clone()
    };
    let analysis = analyze_merge(
        &ramp_real,
        &plan.mainline,
        &geometry,
        &settings.spacing,
        p.dt_s,
    )
    .with_context(|| format!("{}: checking the plan on the road", a.scenario.display()))?;

    let stage = StagedDir::new(&a.out)?;
    let mut vehicles = Vec::new();
    let mut add = |v: &PlannedVehicle, role: Role, traj: &Trajectory| -> Result<()> {
        let track = format!("{}.track.csv", v.id);
        let tfile = format!("{}.csv", v.id);
        stage.write(&track, mio::track_to_csv(&v.track))?;
        stage.write(&tfile, trajectory_to_csv(traj))?;
        vehicles.push(PlanVehicle {
            id: v.id.clone(),
            role,
            length_m: v.spec.length_m,
            width_m: v.spec.width_m,
            track,
            trajectory: Some(tfile),
        });
        Ok(())
    };
    add(&ramp_real, Role::Ramp, &ramp_traj)?;
    for m in &plan.mainline {
        add(
            m,
            Role::Mainline,
            &mainline_trajectory(&loaded.mainline, &m.track)?,
        )?;
    }
    stage.write(
        "merge.json",
        mio::manifest_to_json(&PlanManifest {
            format: PLAN_FORMAT.into(),
            geometry,
            vehicles,
        }),
    )?;
    stage.write(
        "plan.json",
        mio::to_json(&mio::SlotReport {
            format: mio::SLOT_FORMAT.into(),
            scenario: sc.name.clone(),
            priority,
            merge_time_s: plan.merge_time_s,
            merge_speed_mps: plan.merge_speed_mps,
            cruise_speed_mps: plan.cruise_speed_mps,
            delays_s: plan.delays_s.iter().cloned().collect(),
            profile: plan.profile.clone(),
        }),
    )?;
    write_check_outputs(
        &stage,
        &ramp_real,
        &plan.mainline,
        &settings.spacing,
        &analysis,
        sttrack_plot::Format::Svg,
    )?;
    stage.commit()?;
    if !global.quiet {
        println!(
            "{}: ramp vehicle {} merges at {:.2} s at {:.1} km/h (cruise {:.1} km/h)",
            sc.name,
            plan.ramp.id,
            plan.merge_time_s,
            plan.merge_speed_mps * 3.6,
            plan.cruise_speed_mps * 3.6
        );
        for (id, d) in plan.delays_s.iter().filter(|d| d.1 > 0.0) {
            println!("  {id} delayed by {d:.2} s");
        }
        print_analysis(&analysis);
    }
    Ok(())
}

/// Lateral offset of the ramp lane from the mainline lane where the taper starts.
fn ramp_offset(l: &LoadedScenario, taper_m: f64) -> f64 {
    let s = (mio::ramp_merge_station(l) - taper_m).max(l.ramp.start_station());
    let p = l.ramp.pose_at(s);
    l.mainline
        .project(p.x, p.y, Some(l.scenario.road.merge_station_m - taper_m))
        .map_or(-3.5, |q| q.offset)
}

fn epoch() -> Timestamp {
    Timestamp::default()
}

/// The ramp vehicle's ENU trajectory and merge-frame track: on the ramp alignment until the
/// taper starts, then along the mainline lane with its lateral offset closing smoothly to zero
/// at the merge station (a lane change), then in the mainline lane.
fn ramp_on_road(
    l: &LoadedScenario,
    plan: &SlotPlan,
    settings: &SlotSettings,
) -> Result<(Trajectory, LaneTrack)> {
    let s_m = l.scenario.road.merge_station_m;
    let ramp_merge = mio::ramp_merge_station(l);
    let taper = settings.taper_length_m;
    let off = settings.ramp_offset_m;
    let mut samples = Vec::new();
    let mut track = Vec::new();
    let mut hint = None;
    for p in plan.ramp.track.samples() {
        let st = plan.profile.state_at(p.t);
        let to_go = s_m - st.s;
        let (x, y, heading, curvature, n, station) = if to_go >= taper {
            let r = ramp_merge - to_go;
            let pose = l.ramp.pose_at(r);
            let q = l.mainline.project(pose.x, pose.y, hint);
            hint = q.map(|q| q.pose.s);
            let n = q.map_or(off, |q| q.offset);
            (pose.x, pose.y, pose.heading, pose.curvature, n, r)
        } else {
            let mp = l.mainline.pose_at(st.s);
            let [n, slope, bend] = sttrack::merging::taper_offset(to_go, taper, off);
            let (sn, cs) = mp.heading.sin_cos();
            (
                mp.x - n * sn,
                mp.y + n * cs,
                mp.heading + slope.atan(),
                mp.curvature + bend,
                n,
                ramp_merge - to_go,
            )
        };
        let mut smp = Sample::new(p.t, x, y, st.v, heading);
        smp.accel = Some(st.a);
        smp.curvature = Some(curvature);
        smp.s = Some(station);
        samples.push(smp);
        track.push(TrackSample {
            t: p.t,
            s: st.s,
            n,
            v: st.v,
        });
    }
    let id = &plan.ramp.id;
    Ok((
        Trajectory::new(epoch(), samples).with_context(|| format!("ramp vehicle `{id}`"))?,
        LaneTrack::new(id, track)?,
    ))
}

fn mainline_trajectory(lane: &Alignment, track: &LaneTrack) -> Result<Trajectory> {
    let samples = track
        .samples()
        .iter()
        .map(|p| {
            let pose = lane.pose_at(p.s);
            let mut smp = Sample::new(p.t, pose.x, pose.y, p.v, pose.heading);
            smp.accel = Some(0.0);
            smp.curvature = Some(pose.curvature);
            smp.s = Some(p.s);
            smp
        })
        .collect();
    Ok(Trajectory::new(epoch(), samples)?)
}

// ------------------------------------------------------------------ simulate

fn fit_own_path(id: &str, traj: &Trajectory) -> Result<Alignment> {
    use std::fmt::Write as _;
    let mut text = String::from("x,y\n");
    let mut last: Option<(f64, f64)> = None;
    for p in traj.samples() {
        if last.is_none_or(|q| (q.0 - p.x).hypot(q.1 - p.y) > 0.5) {
            let _ = writeln!(text, "{},{}", p.x, p.y);
            last = Some((p.x, p.y));
        }
    }
    Ok(sttrack_io::road::fit_path(
        &text,
        &format!("{id} target path"),
        &sttrack_io::road::CsvPathOptions::default(),
    )?)
}

fn simulate(a: SimulateArgs, global: Global) -> Result<()> {
    use sttrack::merging::{MergeSimSettings, SimVehicle, max_envelope, simulate_merge};
    let plans = mio::read_plans(&a.plans)?;
    let mut vehicles = Vec::new();
    let mut trajectories = Vec::new();
    for (v, track) in plans.manifest.vehicles.iter().zip(&plans.tracks) {
        let file = v.trajectory.as_ref().with_context(|| {
            format!(
                "{}: vehicle `{}` has no trajectory file",
                a.plans.join("merge.json").display(),
                v.id
            )
        })?;
        let (traj, _) = sttrack_io::trajectory_csv::read_trajectory(
            &a.plans.join(file),
            &sttrack_io::trajectory_csv::CsvOptions::default(),
        )?;
        let path = fit_own_path(&v.id, &traj)?;
        vehicles.push((
            v.role,
            PlannedVehicle {
                id: v.id.clone(),
                spec: VehicleSpec {
                    length_m: v.length_m,
                    width_m: v.width_m,
                    envelope: sttrack::merging::Envelope::ZERO,
                },
                track: track.clone(),
            },
            path,
        ));
        trajectories.push(traj);
    }
    let sims: Vec<SimVehicle<'_>> = vehicles
        .iter()
        .zip(&trajectories)
        .map(|((_, plan, path), target)| SimVehicle { plan, target, path })
        .collect();
    let ramp_idx = vehicles
        .iter()
        .position(|v| v.0 == Role::Ramp)
        .context("no ramp vehicle in merge.json")?;
    let ramp = sims[ramp_idx];
    let mainline: Vec<SimVehicle<'_>> = sims
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != ramp_idx)
        .map(|(_, s)| *s)
        .collect();
    let mut setup = sttrack::closed_loop::RunSetup::default();
    for (k, v) in [
        ("controller", a.controller.as_str()),
        ("vehicle", a.vehicle.as_str()),
        ("localisation", a.localisation.as_str()),
    ] {
        setup.set(k, v).with_context(|| format!("--{k} {v}"))?;
    }
    setup.sim.dt_s = a.control_period;
    let rule = spacing_rule(a.spacing, a.time_gap, a.standstill);
    let settings = MergeSimSettings {
        vehicle: setup.vehicle.clone(),
        controller: setup.controller,
        sim: setup.sim,
        seeds: (a.seed..a.seed + a.seeds).collect(),
        initial_station_spread_m: a.station_spread,
        initial_speed_spread_mps: a.speed_spread,
        geometry: plans.manifest.geometry,
        spacing: rule,
        dt_s: 0.05,
    };
    let runs = simulate_merge(ramp, &mainline, &settings)?;
    // measured envelopes: per vehicle over the seeds, and over everything
    let mut per_vehicle: BTreeMap<String, sttrack::merging::Envelope> = BTreeMap::new();
    for r in &runs {
        for (id, e) in &r.envelopes {
            let cur = per_vehicle.entry(id.clone()).or_insert(*e);
            *cur = max_envelope([&*cur, e]);
        }
    }
    let overall = max_envelope(per_vehicle.values());
    // the planned worst case under the measured envelopes
    let with_env = |v: &PlannedVehicle| PlannedVehicle {
        spec: VehicleSpec {
            envelope: per_vehicle.get(&v.id).copied().unwrap_or(overall),
            ..v.spec
        },
        ..v.clone()
    };
    let ramp_plan = with_env(ramp.plan);
    let main_plans: Vec<PlannedVehicle> = mainline.iter().map(|m| with_env(m.plan)).collect();
    let planned = analyze_merge(
        &ramp_plan,
        &main_plans,
        &plans.manifest.geometry,
        &rule,
        0.05,
    )
    .context("checking the plans with the measured envelopes")?;

    let mut csv = String::from(
        "seed,side,leader,follower,measured_gap_at_merge_m,measured_min_gap_m,required_gap_m,measured_min_margin_m,measured_pet_s,planned_worst_min_gap_m,planned_worst_pet_s,below_required\n",
    );
    let mut violations = Vec::new();
    let fmt = |v: Option<f64>| v.map_or_else(String::new, |v| format!("{v:.4}"));
    for r in &runs {
        match &r.measured {
            Ok(m) => {
                for p in &m.pairs {
                    let plan_pair = planned
                        .pairs
                        .iter()
                        .find(|q| q.leader == p.leader && q.follower == p.follower);
                    let below = p.min_margin_m < 0.0;
                    csv.push_str(&format!(
                        "{},{},{},{},{:.4},{:.4},{:.4},{:.4},{},{},{},{}\n",
                        r.seed,
                        if p.side == sttrack::merging::PairSide::Ahead {
                            "ahead"
                        } else {
                            "behind"
                        },
                        p.leader,
                        p.follower,
                        p.planned_gap_m,
                        p.min_gap_m,
                        p.required_gap_m,
                        p.min_margin_m,
                        fmt(p.pet_s),
                        fmt(plan_pair.map(|q| q.min_worst_gap_m)),
                        fmt(plan_pair.and_then(|q| q.worst_pet_s)),
                        below
                    ));
                    if below {
                        violations.push(format!(
                            "seed {}: {} → {} measured gap {:.2} m below the required {:.2} m",
                            r.seed,
                            p.leader,
                            p.follower,
                            p.min_gap_m,
                            p.min_gap_m - p.min_margin_m
                        ));
                    }
                }
            }
            Err(e) => violations.push(format!("seed {}: not checkable: {e}", r.seed)),
        }
    }
    let mut env_toml = format!(
        "# measured tracking-error envelopes: controller {}, vehicle {}, seeds {}..{}\n[default]\nmax_lead_m = {:.4}\nmax_lag_m = {:.4}\nmax_lateral_m = {:.4}\n",
        a.controller,
        a.vehicle,
        a.seed,
        a.seed + a.seeds,
        overall.max_lead_m,
        overall.max_lag_m,
        overall.max_lateral_m
    );
    for (id, e) in &per_vehicle {
        env_toml.push_str(&format!(
            "\n[vehicles.{id}]\nmax_lead_m = {:.4}\nmax_lag_m = {:.4}\nmax_lateral_m = {:.4}\n",
            e.max_lead_m, e.max_lag_m, e.max_lateral_m
        ));
    }
    let summary = serde_json::json!({
        "format": "sttrack-merge-simulation/1",
        "controller": a.controller,
        "vehicle": a.vehicle,
        "seeds": settings.seeds,
        "envelope": overall,
        "envelopes": per_vehicle,
        "planned_with_measured_envelopes": planned,
        "runs": runs,
        "violations": violations,
    });
    let stage = StagedDir::new(&a.out)?;
    stage.write("runs.csv", csv)?;
    stage.write("envelopes.toml", env_toml)?;
    stage.write("summary.json", mio::to_json(&summary))?;
    stage.commit()?;
    if !global.quiet {
        println!(
            "controller {}: measured envelope lead {:.3} m, lag {:.3} m, lateral {:.3} m over {} seeds",
            a.controller, overall.max_lead_m, overall.max_lag_m, overall.max_lateral_m, a.seeds
        );
        for p in &planned.pairs {
            let measured: Vec<f64> = runs
                .iter()
                .filter_map(|r| r.measured.as_ref().ok())
                .flat_map(|m| m.pairs.iter())
                .filter(|q| q.leader == p.leader && q.follower == p.follower)
                .map(|q| q.min_gap_m)
                .collect();
            let pets: Vec<f64> = runs
                .iter()
                .filter_map(|r| r.measured.as_ref().ok())
                .flat_map(|m| m.pairs.iter())
                .filter(|q| q.leader == p.leader && q.follower == p.follower)
                .filter_map(|q| q.pet_s)
                .collect();
            println!(
                "  {} → {}: required {:.2} m ({}) at the merge point; planned worst-case min gap {:.2} m, PET {}; measured min gap {:.2} m, min PET {:.2} s",
                p.leader,
                p.follower,
                p.required_gap_m,
                opt(p.required_gap_s, "s"),
                p.min_worst_gap_m,
                opt(p.worst_pet_s, "s"),
                measured.iter().copied().fold(f64::INFINITY, f64::min),
                pets.iter().copied().fold(f64::INFINITY, f64::min),
            );
        }
        if let (Some(c), Some(c0)) = (planned.capacity_veh_h, planned.capacity_no_error_veh_h) {
            println!("  capacity {c:.0} veh/h ({c0:.0} with perfect tracking)");
        }
        if violations.is_empty() {
            println!("  no run had a measured gap below the required one");
        }
        for v in &violations {
            println!("  VIOLATION {v}");
        }
    }
    Ok(())
}
