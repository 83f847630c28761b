//! `sttrack merge cosim`: preemptive merging at traffic scale, co-simulated with SUMO.

use crate::Global;
use crate::units;
use anyhow::{Context, Result, bail};
use std::collections::BTreeMap;
use std::path::PathBuf;
use sttrack_io::output::StagedDir;
use sttrack_plot::{
    Fact, Format, SensitivityLine, TrafficMerge, TrafficReport, TrafficTrack, capacity_figure,
    traffic_report_html, traffic_time_space,
};
use sttrack_sumo::compare::{
    capacity_lines, group, groups_csv, groups_markdown, read_run, runs_csv,
};
use sttrack_sumo::cosim::{CosimRun, Kind, files, run_cosim};
use sttrack_sumo::report::{CosimSummary, key_figures, merges_csv, summarize, vehicles_csv};
use sttrack_sumo::setup::{CosimRequest, EnvelopeSource, prepare};

/// Arguments of `sttrack merge cosim`.
#[derive(Debug, clap::Args)]
pub struct CosimArgs {
    /// Merge scenario (TOML on an OpenDRIVE road, see scenarios/merge/).
    #[arg(long)]
    scenario: PathBuf,
    /// Simulated time (`10min`, `180s`).
    #[arg(long, value_parser = units::duration, default_value = "10min")]
    duration: f64,
    /// Demand per origin: `mainline=1500/h,ramp=400/h`.
    #[arg(long, value_parser = parse_demand, default_value = "mainline=1500/h,ramp=400/h")]
    demand: (f64, f64),
    /// Share of connected vehicles driven by sttrack (0–1); 0 is SUMO's own merging.
    #[arg(long, default_value_t = 1.0)]
    cav_share: f64,
    /// Controller of the connected vehicles (`paper`, `speed-pid`, `dual-pid`, ...).
    #[arg(long, default_value = "paper")]
    controller: String,
    /// Vehicle preset of the connected vehicles' plant.
    #[arg(long, default_value = "midsize")]
    vehicle: String,
    /// Localisation profile of the connected vehicles (`off`, `real-vehicle`).
    #[arg(long, default_value = "real-vehicle")]
    localisation: String,
    /// Envelope file for the slots (`envelopes.toml`, `summary.json`), or `perfect` (all
    /// zero); default: the scenario's `[envelopes]`.
    #[arg(long)]
    envelopes: Option<String>,
    /// Seed of SUMO and of the localisation noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// SUMO step (the controllers run at an integer divisor of it, ≤ 20 ms).
    #[arg(long, value_parser = units::duration, default_value = "0.05s")]
    step: f64,
    /// The `sumo` executable (else `$SUMO_HOME/bin`, then `PATH`).
    #[arg(long)]
    sumo: Option<PathBuf>,
    /// Cache of converted networks (default: `$XDG_CACHE_HOME/sttrack/sumo` or
    /// `~/.cache/sttrack/sumo`).
    #[arg(long)]
    cache: Option<PathBuf>,
    /// Straight mainline inserted upstream of the scenario's road (`500m`, `3km`): a longer
    /// approach holds more vehicles in the network without changing the merge area.
    #[arg(long, value_parser = units::length, default_value = "500m")]
    approach: f64,
    /// Straight mainline after the acceleration lane's end.
    #[arg(long, value_parser = units::length, default_value = "500m")]
    exit: f64,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
}

fn parse_demand(text: &str) -> Result<(f64, f64), String> {
    let mut main = None;
    let mut ramp = None;
    for part in text.split(',') {
        let (k, v) = part
            .split_once('=')
            .ok_or_else(|| format!("`{part}`: expected origin=FLOW/h"))?;
        let n = v
            .trim()
            .strip_suffix("/h")
            .ok_or_else(|| format!("`{v}`: expected a flow in veh/h such as 1500/h"))?;
        let q: f64 = n
            .trim()
            .parse()
            .ok()
            .filter(|q: &f64| q.is_finite() && *q >= 0.0)
            .ok_or_else(|| format!("`{v}`: not a flow ≥ 0"))?;
        match k.trim() {
            "mainline" => main = Some(q),
            "ramp" => ramp = Some(q),
            other => return Err(format!("unknown origin `{other}` (mainline, ramp)")),
        }
    }
    Ok((main.unwrap_or(0.0), ramp.unwrap_or(0.0)))
}

fn cache_dir() -> PathBuf {
    std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))
        .unwrap_or_else(std::env::temp_dir)
        .join("sttrack")
        .join("sumo")
}

/// Arguments of `sttrack merge compare`.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// Run directories of `sttrack merge cosim` (each with its `summary.json`).
    #[arg(required = true)]
    runs: Vec<PathBuf>,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
}

/// Runs `sttrack merge compare`: reads every run (all must be readable before anything is
/// written), groups them, writes the tables and the capacity figure, prints the Markdown table.
pub fn compare(a: CompareArgs, global: Global) -> Result<()> {
    let runs = a
        .runs
        .iter()
        .map(|d| read_run(d))
        .collect::<Result<Vec<_>, _>>()?;
    let groups = group(&runs);
    let lines: Vec<SensitivityLine> = capacity_lines(&groups)
        .into_iter()
        .map(|(label, points)| SensitivityLine { label, points })
        .collect();
    let svg = capacity_figure(&lines, Format::Svg)?;
    let png = capacity_figure(&lines, Format::Png)?;
    let stage = StagedDir::new(&a.out)?;
    stage.write("comparison.csv", groups_csv(&groups))?;
    stage.write("runs.csv", runs_csv(&runs))?;
    stage.write("capacity.svg", svg)?;
    stage.write("capacity.png", png)?;
    stage.commit()?;
    if !global.quiet {
        print!("{}", groups_markdown(&groups));
    }
    Ok(())
}

/// Runs the command.
pub fn run(a: CosimArgs, global: Global) -> Result<()> {
    let envelopes = match a.envelopes.as_deref() {
        None => EnvelopeSource::Scenario,
        Some("perfect") => EnvelopeSource::Perfect,
        Some(f) => EnvelopeSource::File(f.into()),
    };
    let req = CosimRequest {
        scenario: a.scenario.clone(),
        sumo: a.sumo.clone(),
        search_dirs: Vec::new(),
        duration_s: a.duration,
        step_s: a.step,
        seed: a.seed,
        mainline_veh_h: a.demand.0,
        ramp_veh_h: a.demand.1,
        cav_share: a.cav_share,
        controller: Some(a.controller.clone()),
        vehicle: a.vehicle.clone(),
        localisation: a.localisation.clone(),
        envelopes,
        cache_dir: a.cache.clone().unwrap_or_else(cache_dir),
        approach_m: a.approach,
        exit_m: a.exit,
    };
    let p = prepare(&req)?;
    let stage = StagedDir::new(&a.out)?;
    let dir = stage
        .path(files::LOG)?
        .parent()
        .map(PathBuf::from)
        .context("staging directory")?;
    let result = run_cosim(
        &p.tools,
        &p.network,
        &p.scenario.mainline,
        &p.settings,
        &dir,
    )
    .map_err(anyhow::Error::from)
    .and_then(|mut run| {
        let summary = summarize(&mut run, &p.network, &p.settings, &dir)?;
        Ok((run, summary))
    });
    let (run, summary) = match result {
        Ok(r) => r,
        Err(e) => {
            // keep what SUMO wrote, marked incomplete
            stage.write("INCOMPLETE", format!("{e:#}\n"))?;
            stage.commit()?;
            bail!(
                "{e:#} (partial SUMO output in {} marked INCOMPLETE)",
                a.out.display()
            );
        }
    };
    stage.write(
        "summary.json",
        format!("{}\n", serde_json::to_string_pretty(&summary)?),
    )?;
    let (vehicles, merges) = (vehicles_csv(&run), merges_csv(&run));
    write_figures(
        &stage,
        &run,
        &summary,
        p.settings.merge_station_m,
        &vehicles,
        &merges,
    )?;
    stage.write("vehicles.csv", vehicles)?;
    stage.write("merges.csv", merges)?;
    stage.commit()?;
    if !global.quiet {
        let w = &summary.sumo_warnings;
        println!(
            "{} s at {}+{} veh/h, CAV share {}: {} vehicles, {} merges ({} coordinated, {} re-plans), {} collisions, {} gaps below required, throughput {:.0} veh/h, delay mean {} s p95 {} s, min merge PET {} s, SSM min PET {} s, min TTC {} s; SUMO: {} emergency brakings (max {} m/s²), {} teleports, {} vehicles waiting > {} s; wall {:.1} s",
            summary.duration_s,
            summary.demand_mainline_veh_h,
            summary.demand_ramp_veh_h,
            summary.cav_share,
            summary.vehicles,
            summary.merges,
            summary.coordinated_merges,
            summary.replans,
            summary.collisions,
            summary.gaps_below_required,
            summary.throughput_veh_h,
            fmt(summary.delay_mean_s),
            fmt(summary.delay_p95_s),
            fmt(summary.min_merge_pet_s),
            fmt(summary.min_pet_s),
            fmt(summary.min_ttc_s),
            w.emergency_brakings,
            fmt(w.max_emergency_decel_mps2),
            w.teleports,
            w.long_waits,
            sttrack_sumo::outputs::LONG_WAIT_S,
            run.wall_s
        );
    }
    let tc = &summary.throughput_check;
    if tc.below_demand {
        eprintln!(
            "warning: throughput {:.0} veh/h is {:.0} % of the {:.0} veh/h that entered (below {:.0} %): the merge did not carry its demand (summary.json throughput_check)",
            summary.throughput_veh_h,
            100.0 * tc.served_share.unwrap_or(0.0),
            tc.entered_veh_h,
            100.0 * sttrack_sumo::outputs::MIN_SERVED_SHARE
        );
    }
    Ok(())
}

/// `time-space.svg`/`.png` of the merge area and `report.html` (the figure, the key figures
/// of `summary.json` with their units, the merges and vehicles tables).
fn write_figures(
    stage: &StagedDir,
    run: &CosimRun,
    summary: &CosimSummary,
    merge_station_m: f64,
    vehicles: &str,
    merges: &str,
) -> Result<()> {
    let ramp: BTreeMap<&str, (bool, bool)> = run
        .vehicles
        .iter()
        .map(|v| (v.id.as_str(), (v.origin == "ramp", v.kind == Kind::Cav)))
        .collect();
    let tracks: Vec<TrafficTrack> = run
        .histories
        .iter()
        .map(|(id, h)| {
            let (ramp, connected) = ramp.get(id.as_str()).copied().unwrap_or_default();
            TrafficTrack {
                id: id.clone(),
                ramp,
                connected,
                samples: h.iter().map(|x| (x.t_s, x.s_m)).collect(),
            }
        })
        .collect();
    let marks: Vec<TrafficMerge> = run
        .merges
        .iter()
        .map(|m| TrafficMerge {
            t_s: m.t_s,
            s_m: m.station_m,
            coordinated: m.coordinated,
        })
        .collect();
    let caption = format!(
        "{} s at {} + {} veh/h, connected share {}, seed {}",
        summary.duration_s,
        summary.demand_mainline_veh_h,
        summary.demand_ramp_veh_h,
        summary.cav_share,
        summary.seed
    );
    let svg = traffic_time_space(&tracks, &marks, merge_station_m, &caption, Format::Svg)?;
    let png = traffic_time_space(&tracks, &marks, merge_station_m, &caption, Format::Png)?;
    let figures = key_figures(&serde_json::to_value(summary)?);
    let facts: Vec<Fact> = figures
        .iter()
        .map(|k| Fact {
            group: k.group,
            name: &k.name,
            value: &k.value,
            unit: &k.unit,
        })
        .collect();
    let svg_text = String::from_utf8_lossy(&svg).into_owned();
    let html = traffic_report_html(&TrafficReport {
        title: &format!("sttrack merge cosim · {caption}"),
        facts: &facts,
        figure_svg: &svg_text,
        tables: &[("Merges", merges), ("Vehicles", vehicles)],
    });
    stage.write("time-space.svg", svg)?;
    stage.write("time-space.png", png)?;
    stage.write("report.html", html)?;
    Ok(())
}

fn fmt(v: Option<f64>) -> String {
    v.map_or_else(|| "–".into(), |v| format!("{v:.2}"))
}
