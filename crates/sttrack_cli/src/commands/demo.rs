//! `sttrack demo`: the README's first command.
//!
//! Plans the built-in `highway100` target (1.594 km of a real expressway at 100 km/h with a
//! 2 % speed error, the paper's §4 simulation), drives it with the default car under the
//! `paper` controller (LQR + dual PID + lead–lag compensation), `dual-pid` (the same without
//! compensation), `speed-pid` and `speed-pid+comp` (speed-only baselines), prints a comparison table and writes each run's files
//! (`target.csv`, `actual.csv`, `errors.csv`, `summary.json`, `control.csv`, `run.json`) under
//! `./sttrack-demo/<controller>/`, plus `comparison.csv`, the comparison figures and a
//! `report.html` of the five runs side by side.

use crate::Global;
use crate::commands::simulate::{self, Outcome};
use anyhow::{Context, Result, bail};
use std::path::PathBuf;
use sttrack::closed_loop::RunStatus;
use sttrack_io::trajectory_csv::push_f64;

/// Arguments of `sttrack demo`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output directory.
    #[arg(long, default_value = "sttrack-demo")]
    pub out: PathBuf,
}

/// The controllers compared.
/// `paper` and `dual-pid` side by side, the speed-only baselines with and without
/// compensation, which show what the compensation does when no station loop is there, and the
/// model-predictive controller `mpc`.
pub const CONTROLLERS: [&str; 5] = ["paper", "dual-pid", "speed-pid", "speed-pid+comp", "mpc"];

/// Runs the command.
pub fn run(args: Args, global: Global) -> Result<()> {
    let mut outcomes: Vec<(&str, Outcome)> = Vec::new();
    for name in CONTROLLERS {
        let sc = simulate::load("highway100", Some(name), None, &[])?;
        let dir = args.out.join(name);
        let o = simulate::execute(&sc, &dir, true).with_context(|| format!("controller {name}"))?;
        outcomes.push((name, o));
    }
    let mut csv = String::from(
        "controller,status,lead_lag_max_abs_m,lead_lag_rms_m,lateral_max_abs_m,lateral_rms_m,speed_error_rms_mps,heading_error_max_abs_rad\n",
    );
    for (name, o) in &outcomes {
        let s = &o.summary;
        csv.push_str(name);
        csv.push(',');
        csv.push_str(if o.run.status == RunStatus::Completed {
            "completed"
        } else {
            "diverged"
        });
        for v in [
            s.lead_lag.map(|x| x.max_abs),
            s.lead_lag.map(|x| x.rms),
            s.lateral.map(|x| x.max_abs),
            s.lateral.map(|x| x.rms),
            s.speed_error.map(|x| x.rms),
            s.heading_error.map(|x| x.max_abs),
        ] {
            csv.push(',');
            push_f64(&mut csv, v.unwrap_or(f64::NAN));
        }
        csv.push('\n');
    }
    // next to the per-controller folders, which exist by now
    std::fs::write(args.out.join("comparison.csv"), &csv).context("writing comparison.csv")?;
    write_comparison_report(&args.out)?;
    if !global.quiet {
        println!(
            "highway100: 1594.433 m of the M1K expressway at 100 km/h, 2 % speed noise, default car, 0.01 s"
        );
        println!("{}", simulate::table_header());
        for (name, o) in &outcomes {
            println!("{}", simulate::table_row(name, o));
        }
        println!(
            "the paper's published §4 figures (not this run's): max |Δp| ≈ 1.21 m; lateral within [-0.0001, 0.00026] m"
        );
        println!(
            "wrote {} (open {} for the five runs side by side)",
            args.out.display(),
            args.out.join("report.html").display()
        );
    }
    if let Some((name, o)) = outcomes
        .iter()
        .find(|(_, o)| o.run.status != RunStatus::Completed)
    {
        bail!("{name}: run {}", o.run.status);
    }
    Ok(())
}

/// The comparison of the five runs at the top of `out`: `report.html` (every run's time plots
/// and summary side by side, as `sttrack report DIR... --out OUT` draws it) and the comparison
/// figures, beside the per-controller folders.
fn write_comparison_report(out: &std::path::Path) -> Result<()> {
    let runs = CONTROLLERS
        .iter()
        .map(|name| crate::commands::report::load_run(&out.join(name)))
        .collect::<Result<Vec<_>>>()?;
    for (name, bytes) in sttrack_plot::render_comparison(&runs)? {
        std::fs::write(out.join(&name), bytes).with_context(|| format!("writing {name}"))?;
    }
    std::fs::write(out.join("report.html"), sttrack_plot::report_html(&runs))
        .context("writing report.html")
}
