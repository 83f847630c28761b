//! Closed-loop behaviour on a highway-like test road (1.6 km: lines, clothoids, R = 1000 m
//! and R = 800 m arcs in both directions) at 100 km/h with the default car (steering delay
//! 0.1 s, steering lag 0.2 s, acceleration lag 0.3 s, drag and rolling resistance).

use sttrack::closed_loop::{InitialOffset, RunSetup, RunStatus, SimSettings, run};
use sttrack::control::ControllerConfig;
use sttrack::judgement::{JudgementSettings, evaluate};
use sttrack::metrics::Summary;
use sttrack::planning::{PlanSettings, Sampling, SpeedNoise, plan};
use sttrack::road::{Alignment, ElementSpec};
use sttrack::trajectory::Trajectory;
use sttrack::vehicle::VehicleParams;

fn road() -> Alignment {
    Alignment::from_elements(
        0.0,
        0.0,
        0.3,
        0.0,
        &[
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
        ],
    )
    .unwrap()
}

fn target(road: &Alignment, initial_speed: f64) -> Trajectory {
    let ps = PlanSettings {
        noise: Some(SpeedNoise::default()),
        initial_speed,
        ..Default::default()
    };
    plan(road, &ps, Sampling::Time { dt: 0.01 }).unwrap()
}

fn judge(
    target: &Trajectory,
    name: &str,
    sim: SimSettings,
    road: &Alignment,
) -> (RunStatus, Summary, Vec<(f64, f64)>) {
    let cfg = ControllerConfig::named(name).unwrap();
    let r = run(target, road, &VehicleParams::default(), &cfg, &sim).unwrap();
    let act = r.trajectory(target).unwrap();
    let ev = evaluate(target, &act, &JudgementSettings::default());
    let dp = ev.deviations.iter().map(|d| (d.t, d.lead_lag)).collect();
    (r.status, Summary::from_deviations(&ev.deviations), dp)
}

#[test]
fn paper_tracks_within_paper_bounds_at_every_period() {
    let road = road();
    let tg = target(&road, 0.0);
    for dt in [0.01, 0.02, 0.05, 0.1] {
        let (status, s, _) = judge(
            &tg,
            "paper",
            SimSettings {
                dt_s: dt,
                ..Default::default()
            },
            &road,
        );
        assert_eq!(status, RunStatus::Completed, "dt {dt}");
        let (ll, lat) = (s.lead_lag.unwrap(), s.lateral.unwrap());
        assert!(ll.max_abs < 0.6, "dt {dt}: max |Δp| {}", ll.max_abs);
        assert!(
            lat.rms < 0.01 && lat.max_abs < 0.05,
            "dt {dt}: lateral {lat:?}"
        );
    }
}

#[test]
fn four_state_model_that_ignores_the_actuator_diverges_at_100_kmh() {
    // the textbook design: 4-state error model, no actuator lag, no delay prediction
    let road = road();
    let tg = target(&road, 0.0);
    let mut setup = RunSetup::default();
    setup.controller.lqr.actuator_state = false;
    setup.controller.lqr.delay_compensation = false;
    setup.sim.dt_s = 0.1;
    let r = run(&tg, &road, &setup.vehicle, &setup.controller, &setup.sim).unwrap();
    let RunStatus::Diverged { t_s, .. } = r.status else {
        panic!("expected divergence, got {:?}", r.status);
    };
    // it diverges once the car is at highway speed, and the run stops there with a status
    assert!(t_s > 20.0 && t_s < 60.0, "{t_s}");
    assert!((r.actual.last().unwrap().t - t_s).abs() < 1e-9);
}

#[test]
fn time_recovery_from_seven_mps_below_target() {
    // the target cruises at 100 km/h from the start; the car starts 7 m/s slower
    let road = road();
    let tg = target(&road, 27.77);
    let sim = SimSettings {
        initial: InitialOffset {
            speed_mps: -7.0,
            ..Default::default()
        },
        ..Default::default()
    };
    let last_outside = |dp: &[(f64, f64)]| {
        dp.iter()
            .filter(|(_, p)| p.abs() > 0.5)
            .map(|(t, _)| *t)
            .fold(0.0, f64::max)
    };
    let (st, s, dp) = judge(&tg, "paper", sim, &road);
    assert_eq!(st, RunStatus::Completed);
    assert!(s.lead_lag.unwrap().min < -8.0, "starts metres behind");
    let rec = last_outside(&dp);
    assert!(
        rec < 30.0,
        "paper back inside ±0.5 m for good after {rec} s"
    );
    let (_, _, dp_speed) = judge(&tg, "speed-pid", sim, &road);
    // the speed-only controller never makes up the lost distance
    let behind_at_end = dp_speed.iter().rev().nth(600).unwrap().1;
    assert!(
        behind_at_end < -5.0,
        "speed-pid Δp 6 s before the end: {behind_at_end}"
    );
    assert!(last_outside(&dp_speed) > tg.duration() - 10.0);
}

#[test]
fn compensation_reduces_lag_of_a_speed_only_controller() {
    let road = road();
    let tg = target(&road, 0.0);
    let sim = SimSettings::default();
    let (_, plain, _) = judge(&tg, "speed-pid", sim, &road);
    let (_, comp, _) = judge(&tg, "speed-pid+comp", sim, &road);
    let (a, b) = (
        plain.lead_lag.unwrap().max_abs,
        comp.lead_lag.unwrap().max_abs,
    );
    assert!(b < a - 0.1, "speed-pid {a} vs speed-pid+comp {b}");
}

#[test]
fn same_seed_same_bits_with_noise_on() {
    let road = road();
    let tg = target(&road, 0.0);
    let mut setup = RunSetup::default();
    setup.sim.localisation = sttrack::vehicle::LocalisationSettings::real_vehicle();
    setup.sim.seed = 7;
    let go = |s: &RunSetup| run(&tg, &road, &s.vehicle, &s.controller, &s.sim).unwrap();
    let (a, b) = (go(&setup), go(&setup));
    assert_eq!(a, b);
    setup.sim.seed = 8;
    let c = go(&setup);
    assert_ne!(a.actual, c.actual);
    // noise is realistic: still tracks well
    let act = a.trajectory(&tg).unwrap();
    let s =
        Summary::from_deviations(&evaluate(&tg, &act, &JudgementSettings::default()).deviations);
    assert!(s.lateral.unwrap().rms < 0.1, "{:?}", s.lateral);
}

#[test]
fn baselines_complete() {
    let road = road();
    let tg = target(&road, 0.0);
    for name in ["stanley", "pure-pursuit", "dual-pid"] {
        let (st, s, _) = judge(&tg, name, SimSettings::default(), &road);
        assert_eq!(st, RunStatus::Completed, "{name}");
        assert!(s.lateral.unwrap().max_abs < 0.6, "{name}: {:?}", s.lateral);
    }
}

#[test]
fn bad_parameters_fail_before_running() {
    let road = road();
    let tg = target(&road, 0.0);
    let v = VehicleParams {
        mass_kg: 0.0,
        ..Default::default()
    };
    let e = run(
        &tg,
        &road,
        &v,
        &ControllerConfig::default(),
        &SimSettings::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("mass_kg"), "{e}");
    let mut c = ControllerConfig::default();
    c.compensation.t_omega_s = 0.0;
    let e = run(
        &tg,
        &road,
        &VehicleParams::default(),
        &c,
        &SimSettings::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("t_omega"), "{e}");
    let v = VehicleParams {
        steer_delay_s: 1.9,
        ..Default::default()
    };
    let short = Trajectory::new(tg.epoch(), tg.samples()[..100].to_vec()).unwrap();
    let e = run(
        &short,
        &road,
        &v,
        &ControllerConfig::default(),
        &SimSettings::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("steer_delay_s"), "{e}");
}
