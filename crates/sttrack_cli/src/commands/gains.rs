//! `sttrack gains`: the LQR design per speed as JSON (discrete A and B, Q, R, K).

use crate::Global;
use anyhow::{Context, Result, bail};
use serde_json::json;
use sttrack::control::lqr::{self, LqrSettings};
use sttrack::vehicle::VehicleParams;

/// Arguments of `sttrack gains`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Vehicle parameter set (default, bmw320i, lincoln-mkz, ideal).
    #[arg(long, default_value = "default")]
    pub vehicle: String,
    /// Comma-separated speeds (unit suffixes allowed: `5,10m/s,100km/h`; bare numbers are m/s).
    #[arg(long, default_value = "1,5,10,20,30")]
    pub speeds: String,
    /// Control period (e.g. `0.01`, `10ms`).
    #[arg(long, default_value = "0.01", value_parser = crate::units::duration)]
    pub dt: f64,
    /// Design on the 4-state error model only (no steering-lag state).
    #[arg(long)]
    pub four_state: bool,
}

/// Runs the command.
pub fn run(args: Args, _global: Global) -> Result<()> {
    let p = VehicleParams::preset(&args.vehicle)?;
    p.validate()?;
    let speeds = args
        .speeds
        .split(',')
        .map(|s| crate::units::speed(s.trim()).map_err(anyhow::Error::msg))
        .collect::<Result<Vec<f64>>>()
        .context("--speeds")?;
    if speeds.is_empty() || speeds.iter().any(|v| v.is_nan() || *v <= 0.0) {
        bail!("--speeds: every speed must be positive");
    }
    if args.dt.is_nan() || args.dt <= 0.0 || args.dt > 1.0 {
        bail!("--dt: control period must be in (0, 1] s, got {}", args.dt);
    }
    let s = LqrSettings {
        actuator_state: !args.four_state,
        ..LqrSettings::default()
    };
    let mut out = Vec::new();
    for &v in &speeds {
        let entry = if s.actuator_state {
            let d = lqr::design5(&p, v, args.dt, &s).with_context(|| format!("speed {v} m/s"))?;
            design_json(v, &d)
        } else {
            let d = lqr::design4(&p, v, args.dt, &s).with_context(|| format!("speed {v} m/s"))?;
            design_json(v, &d)
        };
        out.push(entry);
    }
    let doc = json!({
        "vehicle": p.name,
        "dt_s": args.dt,
        "states": if s.actuator_state { vec!["e", "e_dot", "e_psi", "e_psi_dot", "delta"] } else { vec!["e", "e_dot", "e_psi", "e_psi_dot"] },
        "discretisation": "zoh",
        "designs": out,
    });
    println!("{}", serde_json::to_string_pretty(&doc)?);
    Ok(())
}

fn design_json<const N: usize>(
    v: f64,
    d: &sttrack::control::dare::LqrDesign<N>,
) -> serde_json::Value {
    let mat = |m: &nalgebra::SMatrix<f64, N, N>| -> Vec<Vec<f64>> {
        (0..N)
            .map(|i| (0..N).map(|j| m[(i, j)]).collect())
            .collect()
    };
    json!({
        "speed_mps": v,
        "a": mat(&d.model.phi),
        "b": d.model.gamma.iter().copied().collect::<Vec<f64>>(),
        "q": mat(&d.q),
        "r": d.r,
        "k": d.k.iter().copied().collect::<Vec<f64>>(),
        "dare_iterations": d.dare.iterations,
        "dare_relative_residual": d.dare.residual,
        "closed_loop_spectral_radius": d.closed_loop_radius,
    })
}
