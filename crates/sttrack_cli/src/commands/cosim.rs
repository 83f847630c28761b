//! `sttrack merge cosim`: preemptive merging at traffic scale, co-simulated with SUMO.

use crate::Global;
use crate::units;
use anyhow::{Context, Result, bail};
use std::path::PathBuf;
use sttrack_io::output::StagedDir;
use sttrack_sumo::cosim::{files, run_cosim};
use sttrack_sumo::report::{merges_csv, summarize, vehicles_csv};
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
    stage.write("vehicles.csv", vehicles_csv(&run))?;
    stage.write("merges.csv", merges_csv(&run))?;
    stage.commit()?;
    if !global.quiet {
        println!(
            "{} s at {}+{} veh/h, CAV share {}: {} vehicles, {} merges ({} coordinated, {} re-plans), {} collisions, {} gaps below required, throughput {:.0} veh/h, delay mean {} s p95 {} s, min PET {} s, min TTC {} s; wall {:.1} s",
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
            fmt(summary.min_pet_s),
            fmt(summary.min_ttc_s),
            run.wall_s
        );
    }
    Ok(())
}

fn fmt(v: Option<f64>) -> String {
    v.map_or_else(|| "–".into(), |v| format!("{v:.2}"))
}
