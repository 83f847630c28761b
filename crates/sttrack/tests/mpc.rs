//! The MPC in closed loop on the highway-like test road of `tests/closed_loop.rs` (1.6 km,
//! R = 1000 m and 800 m arcs between clothoids, 100 km/h, 2 % speed noise) with the default
//! car: the issue's accuracy bounds, model error with real-vehicle sensing against `paper`,
//! constraints that bind, the fallback law and determinism.

use sttrack::closed_loop::{InitialOffset, RunStatus, SimSettings, run, run_with_model};
use sttrack::control::ControllerConfig;
use sttrack::judgement::{JudgementSettings, evaluate};
use sttrack::metrics::Summary;
use sttrack::planning::{PlanSettings, Sampling, SpeedNoise, plan};
use sttrack::road::{Alignment, ElementSpec};
use sttrack::trajectory::Trajectory;
use sttrack::vehicle::{LocalisationSettings, VehicleParams};

fn road() -> Alignment {
    let specs = [
        ElementSpec::Line { length: 300.0 },
        ElementSpec::Clothoid {
            length: 100.0,
            curvature_start: 0.0,
            curvature_end: 1e-3,
        },
        ElementSpec::Arc {
            length: 400.0,
            curvature: 1e-3,
        },
        ElementSpec::Clothoid {
            length: 100.0,
            curvature_start: 1e-3,
            curvature_end: 0.0,
        },
        ElementSpec::Line { length: 200.0 },
        ElementSpec::Clothoid {
            length: 80.0,
            curvature_start: 0.0,
            curvature_end: -1.25e-3,
        },
        ElementSpec::Arc {
            length: 200.0,
            curvature: -1.25e-3,
        },
        ElementSpec::Clothoid {
            length: 80.0,
            curvature_start: -1.25e-3,
            curvature_end: 0.0,
        },
        ElementSpec::Line { length: 134.0 },
    ];
    Alignment::from_elements(0.0, 0.0, 0.3, 0.0, &specs).unwrap()
}

fn target(road: &Alignment) -> Trajectory {
    let ps = PlanSettings {
        noise: Some(SpeedNoise::default()),
        ..Default::default()
    };
    plan(road, &ps, Sampling::Time { dt: 0.01 }).unwrap()
}

fn cfg(name: &str) -> ControllerConfig {
    ControllerConfig::named(name).unwrap()
}

fn summary(target: &Trajectory, r: &sttrack::closed_loop::ClosedLoopRun) -> Summary {
    let act = r.trajectory(target).unwrap();
    Summary::from_deviations(&evaluate(target, &act, &JudgementSettings::default()).deviations)
}

/// The issue's bounds: max |Δp| ≤ 0.05 m and max |Δn| ≤ 0.01 m with ideal sensing (on the
/// real `highway100` the CLI measures 0.028 m and 0.6 mm; `paper` 0.304 m), every step
/// solved, no fallback.
#[test]
fn mpc_meets_the_issue_bounds_on_the_highway() {
    let (road, tg) = (road(), target(&road()));
    let r = run(&tg, &road, &VehicleParams::default(), &cfg("mpc"), &SimSettings::default()).unwrap();
    assert_eq!(r.status, RunStatus::Completed);
    let s = summary(&tg, &r);
    let (dp, dn) = (s.lead_lag.unwrap().max_abs, s.lateral.unwrap().max_abs);
    assert!(dp <= 0.05, "max |Δp| {dp}");
    assert!(dn <= 0.01, "max |Δn| {dn}");
    assert_eq!(r.faults.total(), 0, "{:?}", r.faults);
    assert!(r.log.iter().all(|c| c.mpc_status == 1 || c.mpc_status == 2));
}

/// Plant with 30 % less cornering stiffness, 1800 kg and a 0.15 s steering delay, sensed with
/// the real-vehicle profile (50 ms latency, noise); both controllers designed for the default
/// car. The MPC completes and its lead/lag RMS is below `paper`'s (on the real `highway100`
/// the CLI measures 0.034 m against 0.988 m: `paper` leads by about v·latency).
#[test]
fn mpc_beats_paper_with_model_error_and_real_sensing() {
    let (road, tg) = (road(), target(&road()));
    let model = VehicleParams::default();
    let plant = VehicleParams {
        cf_n_per_rad: 0.7 * model.cf_n_per_rad,
        cr_n_per_rad: 0.7 * model.cr_n_per_rad,
        mass_kg: 1800.0,
        steer_delay_s: 0.15,
        ..model.clone()
    };
    let sim = SimSettings {
        localisation: LocalisationSettings::real_vehicle(),
        ..SimSettings::default()
    };
    let rms = |name: &str| {
        let r = run_with_model(&tg, &road, &plant, &model, &cfg(name), &sim).unwrap();
        assert_eq!(r.status, RunStatus::Completed, "{name}");
        summary(&tg, &r).lead_lag.unwrap().rms
    };
    let (mpc, paper) = (rms("mpc"), rms("paper"));
    assert!(mpc < paper, "mpc {mpc} vs paper {paper}");
    assert!(mpc < 0.1, "mpc lead/lag RMS {mpc}");
}

/// 1.5 m off to the side at the start: the steering-rate limit binds (counted), the plant's
/// steering never exceeds its rate limit by more than its own clamp allows, and the MPC
/// recovers the line.
#[test]
fn binding_limits_are_counted_and_the_line_is_recovered() {
    let (road, tg) = (road(), target(&road()));
    let p = VehicleParams::default();
    let sim = SimSettings {
        initial: InitialOffset {
            lateral_m: 1.5,
            ..InitialOffset::default()
        },
        ..SimSettings::default()
    };
    let r = run(&tg, &road, &p, &cfg("mpc"), &sim).unwrap();
    assert_eq!(r.status, RunStatus::Completed);
    assert!(r.faults.mpc_active_constraints > 0 && r.faults.mpc_constrained_steps > 0);
    assert_eq!(r.faults.mpc_solve_failures, 0);
    let max_rate = r
        .actual
        .windows(2)
        .map(|w| (w[1].steer - w[0].steer).abs() / 0.01)
        .fold(0.0, f64::max);
    assert!(max_rate <= p.max_steer_rate_radps * (1.0 + 1e-9), "{max_rate}");
    let late: Vec<_> = r.log.iter().filter(|c| c.t > 20.0).collect();
    assert!(late.iter().all(|c| c.lateral_error_m.abs() < 0.01));
}

/// A corridor narrower than the start offset cannot be kept: every such step is an
/// infeasible solve, counted, and the LQR + PID fallback drives; the run completes.
#[test]
fn infeasible_steps_fall_back_to_the_lqr_and_pid() {
    let (road, tg) = (road(), target(&road()));
    let mut c = cfg("mpc");
    c.mpc.corridor_m = 0.05;
    let sim = SimSettings {
        initial: InitialOffset {
            lateral_m: 0.5,
            ..InitialOffset::default()
        },
        ..SimSettings::default()
    };
    let r = run(&tg, &road, &VehicleParams::default(), &c, &sim).unwrap();
    assert_eq!(r.status, RunStatus::Completed);
    assert!(r.faults.mpc_solve_failures > 0, "{:?}", r.faults);
    let failed = r.log.iter().filter(|t| t.mpc_status >= 4).count() as u64;
    assert_eq!(failed, r.faults.mpc_solve_failures);
    // a failed step steers by the fallback law: its speed PID terms are filled in
    assert!(r.log.iter().any(|t| t.mpc_status >= 4 && t.speed_p != 0.0));
}

/// Same input, same bits (localisation noise on).
#[test]
fn reruns_are_bit_identical() {
    let (road, tg) = (road(), target(&road()));
    let sim = SimSettings {
        localisation: LocalisationSettings::real_vehicle(),
        ..SimSettings::default()
    };
    let go = || run(&tg, &road, &VehicleParams::default(), &cfg("mpc"), &sim).unwrap();
    let (a, b) = (go(), go());
    assert_eq!(a.actual.len(), b.actual.len());
    for (x, y) in a.actual.iter().zip(&b.actual) {
        assert_eq!(x.x.to_bits(), y.x.to_bits());
        assert_eq!(x.y.to_bits(), y.y.to_bits());
        assert_eq!(x.steer_cmd.to_bits(), y.steer_cmd.to_bits());
        assert_eq!(x.accel_cmd.to_bits(), y.accel_cmd.to_bits());
    }
}
