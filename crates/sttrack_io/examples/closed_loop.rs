//! Simulate the closed loop on `highway100` and judge it: the planned target, the
//! dynamic single-track plant with its actuators, the `paper` controller (LQR + dual PID +
//! eq. 7 compensation) and the `mpc`, then the lead–lag judgement of the true vehicle against
//! the target.
//!
//! `cargo run --release -p sttrack_io --example closed_loop`

use std::error::Error;
use sttrack::closed_loop::{self, RunStatus};
use sttrack::judgement::{self, JudgementSettings};
use sttrack::metrics::Summary;
use sttrack_io::scenario::ScenarioSource;

/// Runs the scenario with `controller` and returns the status and the error summary.
fn simulate(controller: &str) -> Result<(RunStatus, Summary), Box<dyn Error>> {
    let mut src = ScenarioSource::open("highway100")?;
    src.set("controller", controller)?;
    let sc = src.parse()?;
    let setup = sc.run_setup()?;
    let (road, target) = sc.plan_target(src.base_dir())?;
    let run = closed_loop::run_setup(&target, &road, &setup)?;
    let actual = run.trajectory(&target)?;
    let ev = judgement::evaluate(&target, &actual, &JudgementSettings::default());
    Ok((run.status, Summary::from_deviations(&ev.deviations)))
}

fn main() -> Result<(), Box<dyn Error>> {
    for controller in ["paper", "speed-pid", "mpc"] {
        let (status, s) = simulate(controller)?;
        let (dp, dn) = (
            s.lead_lag.map_or(f64::NAN, |x| x.max_abs),
            s.lateral.map_or(f64::NAN, |x| x.max_abs),
        );
        println!("{controller:>10}: {status}, max |Δp| {dp:.3} m, max |Δn| {dn:.4} m");
    }
    Ok(())
}

#[test]
fn both_controllers_track_where_and_when() {
    // the done-when bounds of the fidelity and MPC issues on highway100 (default car, ideal
    // sensing): `paper` max |Δp| ≤ 0.15 m and |Δn| ≤ 0.01 m, `mpc` ≤ 0.05 m and ≤ 0.01 m, both
    // inside the paper's 0.5 m dead band, and the MPC the closer in time
    let (status, paper) = simulate("paper").unwrap();
    assert_eq!(status, RunStatus::Completed);
    let (status, mpc) = simulate("mpc").unwrap();
    assert_eq!(status, RunStatus::Completed);
    let (p, m) = (
        paper.lead_lag.unwrap().max_abs,
        mpc.lead_lag.unwrap().max_abs,
    );
    assert!(p <= 0.15 && m <= 0.05 && m < p, "paper {p} m, mpc {m} m");
    assert!(paper.lateral.unwrap().max_abs <= 0.01 && mpc.lateral.unwrap().max_abs <= 0.01);
}
