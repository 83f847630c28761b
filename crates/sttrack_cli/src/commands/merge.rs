//! `sttrack merge`: plan on-ramp merges with the safe spatiotemporal distance, check plans
//! against tracking-error envelopes.

use crate::Global;
use crate::units;
use anyhow::{Context, Result, bail};
use clap::{Subcommand, ValueEnum};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use sttrack::merging::{
    MergeAnalysis, MergeGeometry, PlannedVehicle, Priority, RssParams, SlotOutcome, SpacingRule,
    VehicleSpec, analyze_merge, lane_trajectory, plan_merge,
};
use sttrack::trajectory::Trajectory;
use sttrack_io::merging::{
    self as mio, MergeInputs, MergeSummary, PLAN_FORMAT, PlanManifest, PlanVehicle, Role,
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
    /// every vehicle's plan (merge.json, `<id>.track.csv`, `<id>.csv`, plan.json, pairs.csv,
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
    /// Compare co-simulation runs by merge strategy and demand, seeds averaged
    /// (comparison.csv, runs.csv, the capacity-versus-demand figure capacity.svg/.png).
    Compare(super::cosim::CompareArgs),
}

#[derive(Debug, clap::Args)]
struct SimulateArgs {
    /// Plan directory written by `sttrack merge plan` (needs the `<id>.csv` trajectories).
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
    #[command(flatten)]
    spacing: SpacingArgs,
}

/// The spacing rule's arguments (`merge check`, `merge simulate`).
#[derive(Debug, clap::Args)]
struct SpacingArgs {
    /// Spacing rule (default: the plan's own rule and parameters, from its summary.json).
    #[arg(long, value_enum)]
    spacing: Option<SpacingArg>,
    /// Time gap of `--spacing time-gap` (default `1.0s`).
    #[arg(long, value_parser = units::duration)]
    time_gap: Option<f64>,
    /// Standstill distance of `--spacing time-gap` (default `2m`).
    #[arg(long, value_parser = units::length)]
    standstill: Option<f64>,
}

impl SpacingArgs {
    /// The rule to judge the plans in `plans` by and where it comes from: the command line's,
    /// else the plan's own (its summary.json).
    fn rule(&self, plans: &Path) -> Result<(SpacingRule, String)> {
        let tuned = self.time_gap.is_some() || self.standstill.is_some();
        match self.spacing {
            Some(SpacingArg::TimeGap) => Ok((
                SpacingRule::TimeGap {
                    time_gap_s: self.time_gap.unwrap_or(1.0),
                    standstill_m: self.standstill.unwrap_or(2.0),
                },
                "from the command line".into(),
            )),
            Some(_) | None if tuned => {
                bail!("--time-gap and --standstill belong to `--spacing time-gap`; give it too")
            }
            Some(SpacingArg::Rss) => Ok((
                SpacingRule::Rss(RssParams::AD_RSS_LIB),
                "from the command line".into(),
            )),
            Some(SpacingArg::RssConnected) => Ok((
                SpacingRule::Rss(RssParams::CONNECTED),
                "from the command line".into(),
            )),
            None => {
                let file = plans.join("summary.json");
                match mio::read_plan_spacing(plans)? {
                    Some(rule) => Ok((rule, format!("the plan's, from {}", file.display()))),
                    None => bail!(
                        "{}: no such file, so the plan's spacing rule is unknown; give --spacing",
                        file.display()
                    ),
                }
            }
        }
    }
}

/// Refuses an output directory that is the plan directory (its files would be replaced).
fn refuse_plan_dir(out: &Path, plans: &Path) -> Result<()> {
    let same = match (std::fs::canonicalize(out), std::fs::canonicalize(plans)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if same {
        bail!(
            "--out {} is the plan directory: its files would be replaced; give a new directory",
            out.display()
        );
    }
    Ok(())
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
    /// Envelope file (TOML: `[default]` and `[vehicles.<id>]` with max_lead_m, max_lag_m,
    /// max_lateral_m, or summary = "path/to/summary.json").
    #[arg(long)]
    envelopes: PathBuf,
    /// Output directory (not the plan directory: the plan is never overwritten).
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    spacing: SpacingArgs,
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
        MergeCommand::Compare(a) => super::cosim::compare(a, global),
    }
}

fn check(a: CheckArgs, global: Global) -> Result<()> {
    refuse_plan_dir(&a.out, &a.plans)?;
    let (rule, from) = a.spacing.rule(&a.plans)?;
    let plans = mio::read_plans(&a.plans)?;
    let envelopes = mio::read_envelopes(&a.envelopes)?;
    let (ramp, mainline) = plans
        .vehicles(&envelopes)
        .with_context(|| format!("{}", a.plans.join("merge.json").display()))?;
    let analysis = analyze_merge(&ramp, &mainline, &plans.manifest.geometry, &rule, a.dt)
        .with_context(|| format!("checking the plans in {}", a.plans.display()))?;
    let format = match a.format {
        FormatArg::Svg => sttrack_plot::Format::Svg,
        FormatArg::Png => sttrack_plot::Format::Png,
    };
    let stage = StagedDir::new(&a.out)?;
    write_check_outputs(&stage, &ramp, &mainline, &rule, &analysis, format)?;
    stage.commit()?;
    if !global.quiet {
        println!("spacing rule {rule}, {from}");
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

/// A TTC for printing: `–` when undefined (not closing in) or beyond
/// [`TTC_HORIZON_S`](sttrack::merging::TTC_HORIZON_S).
fn ttc(v: Option<f64>) -> String {
    opt(v.filter(|t| *t <= sttrack::merging::TTC_HORIZON_S), "s")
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
            ttc(p.worst_ttc_s),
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
    if !global.quiet {
        crate::commands::print_notes(&loaded.notes);
    }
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
    let MergeInputs {
        geometry,
        settings,
        arrival,
        mainline,
    } = loaded.merge_inputs(priority)?;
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
    let (ramp_traj, ramp_track) = loaded.roads().ramp_on_road(
        &plan.ramp,
        &plan.profile,
        settings.taper_length_m,
        settings.ramp_offset_m,
    )?;
    let ramp_real = PlannedVehicle {
        track: ramp_track,
        ..plan.ramp.clone()
    };
    let main_trajs = plan
        .mainline
        .iter()
        .map(|m| lane_trajectory(&m.id, &loaded.mainline, &m.track))
        .collect::<Result<Vec<_>, _>>()?;
    let named: Vec<(&str, &Trajectory)> = plan
        .mainline
        .iter()
        .map(|m| m.id.as_str())
        .zip(&main_trajs)
        .collect();
    loaded.check_limits(&plan, &ramp_traj, &named)?;
    let analysis = analyze_merge(
        &ramp_real,
        &plan.mainline,
        &geometry,
        &settings.spacing,
        settings.dt_s,
    )
    .with_context(|| format!("{}: checking the plan on the road", a.scenario.display()))?;

    let stage = StagedDir::new(&a.out)?;
    write_plan_files(
        &stage,
        &loaded,
        &plan,
        (&ramp_real, &ramp_traj),
        &main_trajs,
        (geometry, priority),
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

/// Stages every vehicle's track and trajectory, `merge.json` and `plan.json`; `ramp` is the
/// ramp vehicle's plan on the road and its trajectory, `mainline` the mainline vehicles'
/// trajectories in plan order.
fn write_plan_files(
    stage: &StagedDir,
    loaded: &mio::LoadedScenario,
    plan: &sttrack::merging::SlotPlan,
    ramp: (&PlannedVehicle, &Trajectory),
    mainline: &[Trajectory],
    (geometry, priority): (MergeGeometry, Priority),
) -> Result<()> {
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
    add(ramp.0, Role::Ramp, ramp.1)?;
    for (m, traj) in plan.mainline.iter().zip(mainline) {
        add(m, Role::Mainline, traj)?;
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
            scenario: loaded.scenario.name.clone(),
            priority,
            merge_time_s: plan.merge_time_s,
            merge_speed_mps: plan.merge_speed_mps,
            cruise_speed_mps: plan.cruise_speed_mps,
            delays_s: plan.delays_s.iter().cloned().collect(),
            profile: plan.profile.clone(),
        }),
    )?;
    Ok(())
}

// ------------------------------------------------------------------ simulate

fn simulate(a: SimulateArgs, global: Global) -> Result<()> {
    use sttrack::merging::{
        SimVehicle, measured_envelopes, simulate_merge_observed, with_envelope,
    };
    refuse_plan_dir(&a.out, &a.plans)?;
    let (rule, from) = a.spacing.rule(&a.plans)?;
    let plans = mio::read_plans(&a.plans)?;
    let targets = mio::read_plan_targets(&a.plans, &plans)?;
    let vehicles = without_envelopes(&plans);
    let sims: Vec<SimVehicle<'_>> = vehicles
        .iter()
        .zip(&targets)
        .map(|(plan, t)| SimVehicle {
            plan,
            target: &t.trajectory,
            path: &t.path,
        })
        .collect();
    let ramp_idx = plans
        .manifest
        .vehicles
        .iter()
        .position(|v| v.role == Role::Ramp)
        .context("no ramp vehicle in merge.json")?;
    let ramp = sims[ramp_idx];
    let mainline: Vec<SimVehicle<'_>> = sims
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != ramp_idx)
        .map(|(_, s)| *s)
        .collect();
    let settings = sim_settings(&a, plans.manifest.geometry, rule)?;
    let progress = crate::progress::Progress::new(
        global,
        Some(settings.seeds.len() as u64 * sims.len() as u64),
        &format!("merge simulate ({})", a.controller),
    );
    let runs = simulate_merge_observed(ramp, &mainline, &settings, &mut |seed: u64, id: &str| {
        progress.set_message(&format!(
            "merge simulate ({}): seed {seed}, {id}",
            a.controller
        ));
        progress.inc(1);
    })?;
    progress.finish();
    let (per_vehicle, overall) = measured_envelopes(&runs);
    // the planned worst case under the measured envelopes
    let ramp_plan = with_envelope(ramp.plan, &per_vehicle, overall);
    let main_plans: Vec<PlannedVehicle> = mainline
        .iter()
        .map(|m| with_envelope(m.plan, &per_vehicle, overall))
        .collect();
    let planned = analyze_merge(
        &ramp_plan,
        &main_plans,
        &plans.manifest.geometry,
        &rule,
        0.05,
    )
    .context("checking the plans with the measured envelopes")?;
    let violations = mio::violations(&runs);
    let env_toml = mio::envelopes_to_toml(
        &format!(
            "measured tracking-error envelopes: controller {}, vehicle {}, seeds {}..{}",
            a.controller,
            a.vehicle,
            a.seed,
            a.seed + a.seeds
        ),
        &overall,
        &per_vehicle,
    );
    let stage = StagedDir::new(&a.out)?;
    stage.write("runs.csv", mio::runs_to_csv(&runs, &planned))?;
    stage.write("envelopes.toml", env_toml)?;
    let summary = mio::MergeSimulationSummary {
        format: mio::SIMULATION_FORMAT.into(),
        controller: a.controller.clone(),
        vehicle: a.vehicle.clone(),
        seeds: settings.seeds.clone(),
        spacing: rule,
        envelope: overall,
        envelopes: per_vehicle,
        planned_with_measured_envelopes: planned,
        runs,
        violations,
    };
    stage.write("summary.json", summary.to_json())?;
    stage.commit()?;
    if !global.quiet {
        println!("spacing rule {rule}, {from}");
        print_simulation(&a, &summary);
    }
    let bad = summary.runs.iter().filter(|r| r.violated()).count();
    if bad > 0 {
        bail!(
            "{bad} of {} runs violated the merge (a measured gap below the required one, or a merge that could not be checked; see the VIOLATION lines); the outputs in {} are the evidence",
            summary.runs.len(),
            a.out.display()
        );
    }
    Ok(())
}

/// Every vehicle of a plan directory as planned, with no tracking-error envelope (the
/// closed loop measures them).
fn without_envelopes(plans: &mio::PlanSet) -> Vec<PlannedVehicle> {
    plans
        .manifest
        .vehicles
        .iter()
        .zip(&plans.tracks)
        .map(|(v, track)| PlannedVehicle {
            id: v.id.clone(),
            spec: VehicleSpec {
                length_m: v.length_m,
                width_m: v.width_m,
                envelope: sttrack::merging::Envelope::ZERO,
            },
            track: track.clone(),
        })
        .collect()
}

/// The closed-loop settings of `merge simulate` from its arguments.
fn sim_settings(
    a: &SimulateArgs,
    geometry: sttrack::merging::MergeGeometry,
    spacing: SpacingRule,
) -> Result<sttrack::merging::MergeSimSettings> {
    let dt = a.control_period.to_string();
    let setup = sttrack_io::settings::resolve_overrides([
        ("controller", a.controller.as_str()),
        ("vehicle", a.vehicle.as_str()),
        ("localisation", a.localisation.as_str()),
        ("simulation.dt_s", dt.as_str()),
    ])?;
    Ok(sttrack::merging::MergeSimSettings {
        vehicle: setup.vehicle,
        controller: setup.controller,
        sim: setup.sim,
        seeds: (a.seed..a.seed + a.seeds).collect(),
        initial_station_spread_m: a.station_spread,
        initial_speed_spread_mps: a.speed_spread,
        geometry,
        spacing,
        dt_s: 0.05,
    })
}

fn print_simulation(a: &SimulateArgs, s: &mio::MergeSimulationSummary) {
    let overall = &s.envelope;
    println!(
        "controller {}: measured envelope lead {:.3} m, lag {:.3} m, lateral {:.3} m over {} seeds",
        a.controller, overall.max_lead_m, overall.max_lag_m, overall.max_lateral_m, a.seeds
    );
    let forced = s
        .runs
        .iter()
        .flat_map(|r| r.forced_leads.iter().map(move |(id, l)| (*l, id, r.seed)))
        .max_by(|x, y| x.0.total_cmp(&y.0));
    if let Some((lead, id, seed)) = forced {
        println!(
            "  the start offsets alone force a lead of {lead:.3} m on any controller ({id}, seed {seed}: full braking from the first instant)"
        );
    }
    let planned = &s.planned_with_measured_envelopes;
    let measured_pairs = || {
        s.runs
            .iter()
            .filter_map(|r| r.measured.as_ref().ok())
            .flat_map(|m| m.pairs.iter())
    };
    let min = |it: &mut dyn Iterator<Item = f64>| it.fold(f64::INFINITY, f64::min);
    for p in &planned.pairs {
        let measured =
            || measured_pairs().filter(|q| q.leader == p.leader && q.follower == p.follower);
        println!(
            "  {} → {}: at the merge point: required {:.2} m ({}), measured {:.2} m (smallest of {} runs); over the lateral-overlap window: planned worst-case min gap {:.2} m, measured min gap {:.2} m, smallest measured margin {:.2} m (gap − the gap required at the same instant); min PET {:.2} s (planned worst case {})",
            p.leader,
            p.follower,
            p.required_gap_m,
            opt(p.required_gap_s, "s"),
            min(&mut measured().map(|q| q.planned_gap_m)),
            measured().count(),
            p.min_worst_gap_m,
            min(&mut measured().map(|q| q.min_gap_m)),
            min(&mut measured().map(|q| q.min_margin_m)),
            min(&mut measured().filter_map(|q| q.pet_s)),
            opt(p.worst_pet_s, "s"),
        );
    }
    if let (Some(c), Some(c0)) = (planned.capacity_veh_h, planned.capacity_no_error_veh_h) {
        println!("  capacity {c:.0} veh/h ({c0:.0} with perfect tracking)");
    }
    if s.violations.is_empty() {
        println!(
            "  no run had a measured gap below the gap required at the same instant anywhere in the lateral-overlap window (smallest margin {:.2} m)",
            min(&mut measured_pairs().map(|q| q.min_margin_m))
        );
    }
    for v in &s.violations {
        println!("  VIOLATION {v}");
    }
}

#[cfg(test)]
mod ttc_tests {
    use super::ttc;

    /// The issue's `TTC 386493.40 s` (two vehicles closing at a few mm/s) is beyond the 60 s
    /// horizon and prints as `–`, as an undefined TTC does; 60 s itself still prints.
    #[test]
    fn a_ttc_beyond_the_horizon_prints_as_a_dash() {
        assert_eq!(ttc(Some(386_493.40)), "–");
        assert_eq!(ttc(None), "–");
        assert_eq!(ttc(Some(60.0)), "60.00 s");
        assert_eq!(ttc(Some(2.5)), "2.50 s");
    }
}
