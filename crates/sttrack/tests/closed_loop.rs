//! Closed-loop behaviour on a highway-like test road (1.6 km: lines, clothoids, R = 1000 m
//! and R = 800 m arcs in both directions) at 100 km/h with the default car (steering delay
//! 0.1 s, steering lag 0.2 s, acceleration lag 0.3 s, drag and rolling resistance).

use sttrack::closed_loop::{
    InitialOffset, Replan, RunSetup, RunStatus, SimSettings, TargetSchedule, run, run_schedule,
    run_with_model,
};
use sttrack::control::ControllerConfig;
use sttrack::judgement::{JudgementSettings, evaluate};
use sttrack::metrics::Summary;
use sttrack::planning::{PlanSettings, Sampling, SpeedNoise, plan};
use sttrack::road::{Alignment, ElementSpec};
use sttrack::trajectory::{Sample, Trajectory};
use sttrack::vehicle::{LocalisationSettings, VehicleParams};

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

/// Regression detector: `value` may not exceed the value `measured` with this code (recorded
/// in the call) by more than `rel` (relative). Used where no independent bound exists; a
/// legitimate improvement should lower the recorded value.
fn regression(value: f64, measured: f64, rel: f64, what: &str) {
    eprintln!("{what}: measured {value}");
    assert!(
        value <= measured * (1.0 + rel),
        "{what}: {value} (recorded {measured}, allowed +{}%)",
        rel * 100.0
    );
}

/// Change detector: `value` within `rel` (relative) of the value `measured` with this code.
fn change(value: f64, measured: f64, rel: f64, what: &str) {
    eprintln!("{what}: measured {value}");
    assert!(
        (value - measured).abs() <= rel * measured.abs(),
        "{what}: {value} (recorded {measured}, allowed ±{}%)",
        rel * 100.0
    );
}

/// On this road the station loop keeps |Δp| below eq. 7's 0.5 m dead band at every control
/// period, so (dead-band argument) the compensation outputs exactly 0 at every step and
/// `paper` must be bit-identical to `dual-pid`: that is checked, and is what the 0.5 m bound
/// means. The error sizes themselves have no independent bound: regression detectors at +3 %
/// over the values measured with this code (max |Δp| / lateral RMS / max |lateral|):
///
/// | dt, s | max \|Δp\|, m | lateral RMS, mm | max \|lateral\|, mm |
/// |---|---|---|---|
/// | 0.01 | 0.0843 | 0.958 | 4.28 |
/// | 0.02 | 0.0785 | 0.999 | 4.46 |
/// | 0.05 | 0.0776 | 1.134 | 5.08 |
/// | 0.1 | 0.0493 | 1.398 | 6.28 |
///
/// (Before latency compensation and the actuator-aware loop: 0.3039 / 1.825 / 8.39 at 0.01 s,
/// 0.3046 / 1.885 / 8.67, 0.3067 / 2.077 / 9.55, 0.3107 / 2.451 / 11.27.)
#[test]
fn paper_tracks_within_paper_bounds_at_every_period() {
    let road = road();
    let tg = target(&road, 0.0);
    for (dt, ll_max, lat_rms, lat_max) in [
        (0.01, 0.0843, 0.958e-3, 4.28e-3),
        (0.02, 0.0785, 0.999e-3, 4.46e-3),
        (0.05, 0.0776, 1.134e-3, 5.08e-3),
        (0.1, 0.0493, 1.398e-3, 6.28e-3),
    ] {
        let sim = SimSettings {
            dt_s: dt,
            ..Default::default()
        };
        let cfg = ControllerConfig::named("paper").unwrap();
        let r = run(&tg, &road, &VehicleParams::default(), &cfg, &sim).unwrap();
        assert_eq!(r.status, RunStatus::Completed, "dt {dt}");
        let (_, s, _) = judge(&tg, "paper", sim, &road);
        let (ll, lat) = (s.lead_lag.unwrap(), s.lateral.unwrap());
        assert!(
            ll.max_abs < 0.5,
            "dt {dt}: max |Δp| {} in eq. 7's band",
            ll.max_abs
        );
        assert!(r.log.iter().all(|c| c.accel_compensation_mps2 == 0.0));
        let dual = run(
            &tg,
            &road,
            &VehicleParams::default(),
            &ControllerConfig::named("dual-pid").unwrap(),
            &sim,
        )
        .unwrap();
        assert_eq!(
            r.actual, dual.actual,
            "dt {dt}: paper ≠ dual-pid inside the band"
        );
        regression(ll.max_abs, ll_max, 0.03, &format!("dt {dt} max |Δp|"));
        regression(lat.rms, lat_rms, 0.03, &format!("dt {dt} lateral RMS"));
        regression(
            lat.max_abs,
            lat_max,
            0.03,
            &format!("dt {dt} max |lateral|"),
        );
    }
}

/// Spectral radius of the discrete closed loop formed by the 4-state LQR gain K₄ (designed at
/// speed `v` for period `h`, blind to the actuator) acting without delay prediction on the
/// default car's real lateral dynamics: the 5-state error model with the 0.2 s steering lag
/// (ZOH Φ₅, Γ₅, checked against scipy in lqr_reference.rs) fed through the 0.1 s steering
/// delay, d = 0.1/h periods. State [x₅(k), u(k−1), …, u(k−d)]:
/// x₅(k+1) = Φ₅x₅(k) + Γ₅u(k−d), u(k) = −K₄x₄(k).
fn four_state_gain_on_real_plant_radius(v: f64, h: f64) -> f64 {
    use sttrack::control::lqr::{LqrSettings, design4, design5};
    let p = VehicleParams::default();
    let k4 = design4(&p, v, h, &LqrSettings::default()).unwrap().k;
    let plant = design5(&p, v, h, &LqrSettings::default()).unwrap().model;
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let d = (p.steer_delay_s / h).round() as usize;
    let n = 5 + d;
    let mut a = nalgebra::DMatrix::<f64>::zeros(n, n);
    for i in 0..5 {
        for j in 0..5 {
            a[(i, j)] = plant.phi[(i, j)];
        }
        a[(i, n - 1)] = plant.gamma[i];
    }
    for j in 0..4 {
        a[(5, j)] = -k4[j];
    }
    for i in 1..d {
        a[(5 + i, 4 + i)] = 1.0;
    }
    a.complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

/// The textbook design (4-state error model, no actuator lag, no delay prediction) diverges,
/// and the eigenvalues say when. Independent analysis: the closed loop of K₄ with the real
/// plant (steering lag + delay, [`four_state_gain_on_real_plant_radius`]) is stable at 5 m/s
/// but unstable from 10 m/s up (spectral radius ≈ 1.03 at 10 m/s, ≈ 1.19 at 100 km/h, per
/// 0.1 s period). On the road's first 300 m (a straight line) the car starts exactly on the
/// path and only floating-point roundoff excites the unstable mode; it grows at the predicted
/// rate (checked below) but is still below 1e-8 m when the target enters the clothoid, which
/// excites the loop at the millimetre level. From there the error grows by ≥ ρ(v_c) per period
/// (ρ rises with v, and the target does not slow down before the end); from any excitation of
/// at least 1 µm it passes the 5 m divergence bound within ln(5/1e-6)/ln ρ(v_c) periods. So the
/// run must stop after the curve entry and no later than that.
#[test]
fn four_state_model_that_ignores_the_actuator_diverges_at_100_kmh() {
    let road = road();
    let tg = target(&road, 0.0);
    let mut setup = RunSetup::default();
    setup.controller.lqr.actuator_state = false;
    setup.controller.lqr.delay_compensation = false;
    setup.sim.dt_s = 0.1;
    assert!(four_state_gain_on_real_plant_radius(5.0, 0.1) < 1.0);
    for v in [10.0, 20.0, 27.78, 40.0] {
        assert!(
            four_state_gain_on_real_plant_radius(v, 0.1) > 1.0,
            "{v} m/s"
        );
    }
    let r = run(&tg, &road, &setup.vehicle, &setup.controller, &setup.sim).unwrap();
    let RunStatus::Diverged { t_s, .. } = r.status else {
        panic!("expected divergence, got {:?}", r.status);
    };
    assert!((r.actual.last().unwrap().t - t_s).abs() < 1e-9);
    // when the target reaches the first clothoid (station 300 m)
    let t_curve = tg
        .samples()
        .iter()
        .find(|s| s.s.unwrap() >= 300.0)
        .unwrap()
        .t;
    let rho = four_state_gain_on_real_plant_radius(tg.state_at(t_curve).unwrap().v, 0.1);
    let t_grow = (5.0f64 / 1e-6).ln() / rho.ln() * 0.1;
    let ev = evaluate(
        &tg,
        &r.trajectory(&tg).unwrap(),
        &JudgementSettings::default(),
    );
    // on the straight, roundoff (1e-16 m) is all that excites the loop, and it grows at the
    // rate the eigenvalues predict: compare the growth of the envelope of |lateral| (its
    // largest value in the 2 s before) from 15 s to 25 s (≈ 12.3 → 20.6 m/s, still 20 m before
    // the curve) with Σ ln ρ(v(t_k)) over the periods in between
    let window_max = |tc: f64| {
        ev.deviations
            .iter()
            .filter(|d| d.t > tc - 2.0 && d.t <= tc)
            .map(|d| d.lateral.abs())
            .fold(0.0, f64::max)
    };
    let measured_growth = (window_max(25.0) / window_max(15.0)).ln();
    let predicted_growth: f64 = (150..250)
        .map(|k| {
            let v = tg.state_at(f64::from(k) * 0.1).unwrap().v;
            four_state_gain_on_real_plant_radius(v, 0.1).ln()
        })
        .sum();
    // 10 %: the window maximum sits up to half an oscillation of the unstable mode before the
    // envelope's value at the window's end (measured 9.50 against 9.91 predicted)
    assert!(
        (measured_growth - predicted_growth).abs() < 0.1 * predicted_growth,
        "ln growth 15→25 s: measured {measured_growth}, eigenvalues {predicted_growth}"
    );
    assert!(
        t_s > t_curve && t_s < t_curve + t_grow,
        "diverged at {t_s} s, curve entered at {t_curve} s, growth ≤ {t_grow} s"
    );
    // change detector: 32.3 s measured with this code (±3 %)
    change(t_s, 32.3, 0.03, "divergence time");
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
    // Change detectors (values measured with this code, ±3 %): the lag every controller builds
    // up first (−11.51 m), when `paper` and `dual-pid` are back inside ±0.5 m for good (19.37 s
    // and 15.03 s; neither leads by more than 2 mm afterwards), and `speed-pid` / `speed-pid+comp` still 10.21 / 6.83 m behind 6 s
    // before the end. (Before the actuator-aware longitudinal loop: 21.45 s, 15.52 s, 10.29 m,
    // 7.01 m.) Why `speed-pid+comp` keeps a lag: in a steady cruise (ε = 0) the speed
    // integrator J carries the driving resistance a_r and balances eq. 7, J = a_r − a_c = a_r +
    // (2/9)(Δp + 0.5); |J| ≤ 1.5 m/s² allows any lag up to 0.5 + (1.5 + a_r)·4.5 ≈ 8.7 m
    // (a_r ≈ 0.32 m/s² at 100 km/h), so where it settles depends on the transient.
    let (st, s, dp) = judge(&tg, "paper", sim, &road);
    assert_eq!(st, RunStatus::Completed);
    change(s.lead_lag.unwrap().min, -11.515, 0.03, "paper largest lag");
    change(last_outside(&dp), 19.37, 0.03, "paper back inside ±0.5 m");
    // the band guard is on in `paper`; without it the same run is back inside at 20.31 s
    assert!(s.lead_lag.unwrap().max < 0.5);
    let mut unguarded = ControllerConfig::named("paper").unwrap();
    unguarded.compensation.guard_accel_mps2 = 0.0;
    let r = run(&tg, &road, &VehicleParams::default(), &unguarded, &sim).unwrap();
    let ev = evaluate(
        &tg,
        &r.trajectory(&tg).unwrap(),
        &JudgementSettings::default(),
    );
    let dp_off: Vec<(f64, f64)> = ev.deviations.iter().map(|d| (d.t, d.lead_lag)).collect();
    change(
        last_outside(&dp_off),
        20.31,
        0.03,
        "unguarded back inside ±0.5 m",
    );
    let (_, _, dp_dual) = judge(&tg, "dual-pid", sim, &road);
    change(
        last_outside(&dp_dual),
        15.03,
        0.03,
        "dual-pid back inside ±0.5 m",
    );
    for (name, behind) in [("speed-pid", -10.213), ("speed-pid+comp", -6.833)] {
        let (_, _, dp_speed) = judge(&tg, name, sim, &road);
        // the speed-only controllers never make up the lost distance
        let behind_at_end = dp_speed.iter().rev().nth(600).unwrap().1;
        change(
            behind_at_end,
            behind,
            0.03,
            &format!("{name} Δp 6 s before the end"),
        );
        assert!(last_outside(&dp_speed) >= tg.duration() - 0.011, "{name}");
    }
}

#[test]
fn compensation_reduces_lag_of_a_speed_only_controller() {
    let road = road();
    let tg = target(&road, 0.0);
    let sim = SimSettings::default();
    let go = |name: &str, aware: bool| {
        let mut cfg = ControllerConfig::named(name).unwrap();
        cfg.longitudinal.actuator_aware = aware;
        lead_lag_of(&tg, &road, &VehicleParams::default(), &cfg, &sim)
            .1
            .max_abs
    };
    // the loop that ignores its actuator (the behaviour before): compensation cuts the lag.
    // The band guard holds the 0.5 m edge (its design objective, within 1 mm), eq. 7 alone
    // lets it reach 0.872 m (change detector, ±2 %)
    let (a, b) = (go("speed-pid", false), go("speed-pid+comp", false));
    assert!(b < a, "speed-pid {a} vs speed-pid+comp {b}");
    change(a, 1.1127, 0.02, "speed-pid max |Δp|");
    assert!(b > 0.5 && b < 0.501, "speed-pid+comp max |Δp| {b}");
    let mut eq7_only = ControllerConfig::named("speed-pid+comp").unwrap();
    eq7_only.longitudinal.actuator_aware = false;
    eq7_only.compensation.guard_accel_mps2 = 0.0;
    let eq7 = lead_lag_of(&tg, &road, &VehicleParams::default(), &eq7_only, &sim)
        .1
        .max_abs;
    change(
        eq7,
        0.8721,
        0.02,
        "speed-pid+comp without the guard max |Δp|",
    );
    // actuator-aware (the default), the speed-only loop stays inside eq. 7's 0.5 m dead band,
    // so the compensation outputs 0 throughout and both are the same run (measured 0.0994 m)
    let (a, b) = (go("speed-pid", true), go("speed-pid+comp", true));
    assert_eq!(a, b);
    assert!(a < 0.5);
    change(a, 0.0994, 0.02, "actuator-aware speed-pid max |Δp|");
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
    // noise is realistic: still tracks well. Regression detectors (+5 %) over the values
    // measured with this code and seed 7: lateral RMS 16.7 mm (the car follows the 2 cm,
    // 0.5 s-correlated position noise it cannot tell from the truth), max 53.7 mm
    let lateral = |r: &sttrack::closed_loop::ClosedLoopRun| {
        let act = r.trajectory(&tg).unwrap();
        Summary::from_deviations(&evaluate(&tg, &act, &JudgementSettings::default()).deviations)
            .lateral
            .unwrap()
    };
    let lat = lateral(&a);
    regression(lat.rms, 0.0167, 0.05, "lateral RMS with noise");
    regression(lat.max_abs, 0.0537, 0.05, "max |lateral| with noise");
    // the heading filter is what halves it: off, the same noise gives 28.4 mm RMS
    setup.sim.seed = 7;
    setup.controller.heading_filter_s = Some(0.0);
    let off = lateral(&go(&setup));
    assert!(off.rms > 1.5 * lat.rms, "{} vs {}", off.rms, lat.rms);
}

#[test]
fn baselines_complete() {
    let road = road();
    let tg = target(&road, 0.0);
    // regression detectors (+5 %) over max |lateral| measured with this code: Stanley 97.9 mm,
    // pure pursuit 481 mm (it cuts the R = 800–1000 m arcs), dual-pid (the LQR) 8.39 mm; the
    // LQR must beat both geometric baselines by an order of magnitude
    let mut lat_max = Vec::new();
    for (name, measured) in [
        ("stanley", 0.0979),
        ("pure-pursuit", 0.4812),
        ("dual-pid", 0.00839),
    ] {
        let (st, s, _) = judge(&tg, name, SimSettings::default(), &road);
        assert_eq!(st, RunStatus::Completed, "{name}");
        let lat = s.lateral.unwrap().max_abs;
        regression(lat, measured, 0.05, name);
        lat_max.push(lat);
    }
    assert!(lat_max[2] * 10.0 < lat_max[0] && lat_max[0] < lat_max[1]);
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

/// The lead–lag statistics of a run of `cfg` on `p` along `tg`, and its status.
fn lead_lag_of(
    tg: &Trajectory,
    road: &Alignment,
    p: &VehicleParams,
    cfg: &ControllerConfig,
    sim: &SimSettings,
) -> (RunStatus, sttrack::metrics::Stats) {
    let r = run(tg, road, p, cfg, sim).unwrap();
    let ev = evaluate(
        tg,
        &r.trajectory(tg).unwrap(),
        &JudgementSettings::default(),
    );
    let s = Summary::from_deviations(&ev.deviations);
    (r.status, s.lead_lag.unwrap())
}

/// A 1 km straight road along x and a target cruising along it at `v0` m/s from x = 0,
/// `n` samples 0.01 s apart.
fn straight_cruise(v0: f64, n: u32) -> (Alignment, Trajectory) {
    let road =
        Alignment::from_elements(0.0, 0.0, 0.0, 0.0, &[ElementSpec::Line { length: 1000.0 }])
            .unwrap();
    let tg = Trajectory::new(
        sttrack::Timestamp(0),
        (0..=n)
            .map(|k| {
                let t = f64::from(k) * 0.01;
                Sample::new(t, v0 * t, 0.0, v0, 0.0)
            })
            .collect(),
    )
    .unwrap();
    (road, tg)
}

/// Closed-form station error of the `paper` longitudinal loop on a straight road, constant
/// target speed, ideal car; `k_c` = 2/T_ω² while eq. 7 acts (0 otherwise). State
/// z = [e, u, J, a, 1] (see the test below); returns exp(M t)·z₀.
fn station_closed_form(
    k_c: f64,
    z0: &nalgebra::SVector<f64, 5>,
    t: f64,
) -> nalgebra::SVector<f64, 5> {
    // paper defaults: station k_s = 0.3 1/s, speed k_p = 1 1/s, k_i = 0.3 1/s²; ideal car τ = 10 ms
    let (ks, kp, ki, tau) = (0.3, 1.0, 0.3, 0.01);
    #[rustfmt::skip]
    let m = nalgebra::SMatrix::<f64, 5, 5>::new(
        0.0, 1.0, 0.0, 0.0, 0.0,
        0.0, 0.0, 0.0, 1.0, 0.0,
        -ki * ks, -ki, 0.0, 0.0, 0.0,
        (-kp * ks - k_c) / tau, -kp / tau, 1.0 / tau, -1.0 / tau, 0.5 * k_c / tau,
        0.0, 0.0, 0.0, 0.0, 0.0,
    );
    (m * t).exp() * z0
}

/// Eq. 7 firing inside the `paper` controller, its effect on Δp predicted in closed form.
///
/// Straight road along x, target at v₀ = 20 m/s (no acceleration, so no feedforward), the
/// `ideal` car (no delays, acceleration lag τ = 10 ms, no drag or rolling resistance), perfect
/// localisation, starting 3 m **ahead** of the target at the target's speed. Δp = e is then
/// simply x − x_target (no lateral motion). With u = v − v₀ and the paper's longitudinal
/// structure and default gains:
///
/// - station PID (P only): speed correction c = k_s·(−e), k_s = 0.3 1/s (|c| ≤ 0.9 m/s, inside
///   its 3 m/s limit);
/// - speed error ε = v₀ + c − v = −u − k_s e;
/// - speed PID: k_p ε + J with J̇ = k_i ε, k_p = 1 1/s, k_i = 0.3 1/s² (|J| stays below its
///   1.5 m/s² limit: asserted);
/// - eq. 7 (T_ω = 3 s, threshold 0.5 m): a_c = −2(e − 0.5)/T_ω² = −k_c(e − 0.5), k_c = 2/9 s⁻²,
///   while e > 0.5 m, else 0;
/// - plant: ė = u, u̇ = a, ȧ = (a_cmd − a)/τ with a_cmd = k_p ε + J + a_c.
///
/// So ż = M z for z = [e, u, J, a, 1] with
///
/// ```text
///     ⎡ 0          1       0    0     0       ⎤
///     ⎢ 0          0       0    1     0       ⎥
/// M = ⎢ −k_i k_s   −k_i    0    0     0       ⎥
///     ⎢ −(k_p k_s + k_c)/τ  −k_p/τ  1/τ  −1/τ  0.5 k_c/τ ⎥
///     ⎣ 0          0       0    0     0       ⎦
/// ```
///
/// and z(t) = exp(M t) z(0), z(0) = [3, 0, 0, 0, 1], until e reaches 0.5 m at t*; from there
/// on the same with k_c = 0 from z(t*). (For τ → 0 this is e‴ + k_p ë + (k_p k_s + k_i +
/// k_c) ė + k_i k_s e = 0: poles −0.126, −0.438 ± 0.726i with eq. 7 against −0.206,
/// −0.399 ± 0.531i without it, so eq. 7 speeds the entry into the band.)
///
/// Predictions:
/// - first command: ε = −0.9 m/s, J after the first step's integration = 0.3·(−0.9)·0.01 =
///   −0.0027 m/s², a_c = −(2/9)·2.5 = −0.5556 m/s²: a_cmd(0) = −0.9 − 0.0027 − 5/9 =
///   −1.458256 m/s² for `paper`, −0.9027 m/s² for `dual-pid`;
/// - e(t) follows the closed form. Tolerance 1 cm: the controller holds its command for one
///   period, on average a delay of dt/2 = 5 ms, worth |u|·dt/2 ≤ 0.92·0.005 ≈ 5 mm of e;
///   doubled for the rectangle rule of the integrator and RK4 (both O(dt), smaller);
/// - the first instant inside the band, t*, to ±0.02 s (two periods), for both controllers.
#[test]
fn eq7_fires_in_paper_and_shortens_the_recovery_as_the_closed_form_predicts() {
    use nalgebra::SVector;
    let v0 = 20.0;
    let (road, tg) = straight_cruise(v0, 3000);
    let sim = SimSettings {
        initial: InitialOffset {
            station_m: 3.0,
            ..Default::default()
        },
        ..Default::default()
    };
    let z0 = SVector::<f64, 5>::new(3.0, 0.0, 0.0, 0.0, 1.0);
    let k_c = 2.0 / 9.0;
    // t*: first time the closed form reaches 0.5 m (bisection on a bracket found on a grid)
    let entry = |k: f64| {
        let mut hi = 0.0;
        while station_closed_form(k, &z0, hi)[0] > 0.5 {
            hi += 0.01;
        }
        let mut lo = hi - 0.01;
        for _ in 0..50 {
            let mid = 0.5 * (lo + hi);
            if station_closed_form(k, &z0, mid)[0] > 0.5 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        hi
    };
    let (t_paper, t_dual) = (entry(k_c), entry(0.0));
    let z_star = station_closed_form(k_c, &z0, t_paper);
    let predicted = |name: &str, t: f64| -> f64 {
        if name == "dual-pid" {
            station_closed_form(0.0, &z0, t)[0]
        } else if t <= t_paper {
            station_closed_form(k_c, &z0, t)[0]
        } else {
            station_closed_form(0.0, &z_star, t - t_paper)[0]
        }
    };
    for (name, a0, t_entry) in [
        ("paper", -0.9 - 0.0027 - 5.0 / 9.0, t_paper),
        ("dual-pid", -0.9027, t_dual),
    ] {
        let mut cfg = ControllerConfig::named(name).unwrap();
        // the closed form is of the loop without actuator awareness (no preview, no
        // predicted errors, no lag speed-up)
        cfg.longitudinal.actuator_aware = false;
        let r = run(&tg, &road, &VehicleParams::ideal(), &cfg, &sim).unwrap();
        assert_eq!(r.status, RunStatus::Completed);
        let first = r.log[0];
        assert!(
            (first.accel_cmd_mps2 - a0).abs() < 1e-9,
            "{name}: first command {} vs {a0}",
            first.accel_cmd_mps2
        );
        let ev = evaluate(
            &tg,
            &r.trajectory(&tg).unwrap(),
            &JudgementSettings::default(),
        );
        let mut worst: f64 = 0.0;
        for d in &ev.deviations {
            worst = worst.max((d.lead_lag - predicted(name, d.t)).abs());
        }
        assert!(worst < 0.01, "{name}: Δp off the closed form by {worst} m");
        let measured_entry = ev.deviations.iter().find(|d| d.lead_lag <= 0.5).unwrap().t;
        assert!(
            (measured_entry - t_entry).abs() <= 0.02,
            "{name}: inside ±0.5 m at {measured_entry} s, closed form {t_entry} s"
        );
        // the linear model's premises: integral inside its limit, no band re-entry below −0.5 m
        assert!(r.log.iter().all(|c| c.speed_i.abs() < 1.5));
        assert!(ev.deviations.iter().all(|d| d.lead_lag > -0.5));
        if name == "paper" {
            // eq. 7 acts exactly while Δp > 0.5 m and with the predicted size at t = 1 s
            let at1 = r.log.iter().find(|c| (c.t - 1.0).abs() < 1e-9).unwrap();
            let expect = -k_c * (predicted(name, 1.0) - 0.5);
            assert!(
                (at1.accel_compensation_mps2 - expect).abs() < k_c * 0.01,
                "{} vs {expect}",
                at1.accel_compensation_mps2
            );
            assert!(
                r.log
                    .iter()
                    .filter(|c| c.t > t_paper + 0.02)
                    .all(|c| c.accel_compensation_mps2 == 0.0)
            );
        }
    }
    // eq. 7 brings the car into the band 0.94 s sooner (3.60 s against 4.54 s)
    assert!((t_paper - 3.6006).abs() < 1e-3 && (t_dual - 4.54).abs() < 0.01);
}

/// The band guard against the closed form of braking through the actuator
/// ([`sttrack::merging::forced_lead_m`], derived independently of the controller): a car
/// handed over ahead of its target and faster than it on a straight road, the default car
/// (acceleration delay 0.05 s, lag 0.3 s, braking limit 6 m/s², drag and rolling
/// resistance), perfect localisation.
///
/// - 0.5 m and 0.5 m/s ahead: no controller can keep the band; full braking from the first
///   instant peaks at the closed form's bound, 0.597 m with the resistance at 20.5 m/s
///   counted as head start (0.607229 m without it, hand-worked in `start_bound`). With the
///   guard `paper` peaks within 5 mm above the bound (never below it); without it 0.15 m
///   higher.
/// - 0.1 m and 1.2 m/s ahead: the band can be held (a constant 1.8 m/s² would stop the drift
///   at 0.5 m on an ideal actuator, v²/(2·0.4 m)); the guard brakes just enough, so the peak
///   lies at the edge (within 1 cm), where without it the lead goes beyond 0.7 m.
#[test]
fn band_guard_brakes_as_the_closed_form_bounds() {
    use sttrack::merging::{BrakingResponse, forced_lead_m};
    let v0 = 20.0;
    let (road, tg) = straight_cruise(v0, 2000);
    let p = VehicleParams::default();
    let peak = |station_m: f64, speed_mps: f64, guard: f64| {
        let mut cfg = ControllerConfig::named("paper").unwrap();
        cfg.compensation.guard_accel_mps2 = guard;
        let sim = SimSettings {
            initial: InitialOffset {
                station_m,
                speed_mps,
                ..Default::default()
            },
            ..Default::default()
        };
        let (status, lead_lag) = lead_lag_of(&tg, &road, &p, &cfg, &sim);
        assert_eq!(status, RunStatus::Completed);
        lead_lag.max
    };
    let bound = forced_lead_m(
        0.5,
        0.5,
        &BrakingResponse {
            delay_s: p.accel_delay_s,
            lag_s: p.accel_tau_s,
            braking_mps2: -p.min_accel_mps2,
            head_start_mps2: p.resistance_mps2(v0 + 0.5),
        },
    )
    .unwrap();
    // the resistance helps the brakes: below the hand-worked 0.607229 m without it
    assert!(bound < 0.607_229 && bound > 0.59, "{bound}");
    let (guarded, unguarded) = (peak(0.5, 0.5, 6.0), peak(0.5, 0.5, 0.0));
    assert!(
        guarded >= bound - 1e-6 && guarded <= bound + 0.005,
        "{guarded} vs the bound {bound}"
    );
    assert!(unguarded > bound + 0.15, "{unguarded}");
    let (held, loose) = (peak(0.1, 1.2, 6.0), peak(0.1, 1.2, 0.0));
    eprintln!(
        "bound {bound}: guarded {guarded}, unguarded {unguarded}; held {held}, loose {loose}"
    );
    assert!((held - 0.5).abs() < 0.01, "{held}");
    assert!(loose > 0.7, "{loose}");
}

/// Plant ≠ model: the controller is designed for `controller_model()`, the plant integrates
/// `vehicle`. With the model left as the plant's copy, `run_setup` is `run` bit for bit. With a
/// model whose front cornering stiffness is 30 % low, the steady-turn feedforward logged in
/// the R = 1000 m arc is the *model's* `δ_ss = Lκ + K_V v²κ` (Rajamani eq. 3.15; K_V from the
/// model's stiffnesses), not the plant's: at 27.78 m/s and κ = 1e-3 those are 7.10 mrad and
/// 4.59 mrad.
#[test]
fn the_controller_is_built_from_the_model_and_the_plant_from_vehicle() {
    use sttrack::closed_loop::run_setup;
    let road = road();
    let tg = target(&road, 0.0);
    let setup = RunSetup::default();
    let a = run_setup(&tg, &road, &setup).unwrap();
    let b = run(&tg, &road, &setup.vehicle, &setup.controller, &setup.sim).unwrap();
    assert_eq!(a, b);
    let mut wrong = setup.clone();
    let mut model = VehicleParams::default();
    model.cf_n_per_rad *= 0.7;
    wrong.model = Some(model.clone());
    let r = run_setup(&tg, &road, &wrong).unwrap();
    assert_eq!(r.status, RunStatus::Completed);
    // mid-arc (stations 450–750 m of the 1000 m-radius arc from 400 to 800 m)
    let mut checked = 0;
    for (row, act) in r.log.iter().zip(&r.actual) {
        if !(450.0..750.0).contains(&act.s) {
            continue;
        }
        let v = act.v;
        let kappa: f64 = 1e-3;
        let l = model.lf_m + model.lr_m;
        let kv = model.mass_kg * model.lr_m / (model.cf_n_per_rad * l)
            - model.mass_kg * model.lf_m / (model.cr_n_per_rad * l);
        let want = l * kappa + kv * v * v * kappa;
        let plant = setup.vehicle.clone();
        let kv_plant = plant.understeer_gradient();
        let plant_ff = l * kappa + kv_plant * v * v * kappa;
        assert!(
            (row.steer_feedforward_rad - want).abs() < 2e-3 * want,
            "t = {}: feedforward {} vs model {want} (plant {plant_ff})",
            row.t,
            row.steer_feedforward_rad
        );
        checked += 1;
    }
    assert!(checked > 500, "{checked} steps in the arc");
}

// ---- the model-predictive controller (`mpc`) on the same road: the issue's accuracy bounds,
// model error with real-vehicle sensing against `paper`, constraints that bind, the fallback
// law and determinism.

fn mpc_cfg(name: &str) -> ControllerConfig {
    ControllerConfig::named(name).unwrap()
}

fn mpc_summary(target: &Trajectory, r: &sttrack::closed_loop::ClosedLoopRun) -> Summary {
    let act = r.trajectory(target).unwrap();
    Summary::from_deviations(&evaluate(target, &act, &JudgementSettings::default()).deviations)
}

/// The issue's bounds: max |Δp| ≤ 0.05 m and max |Δn| ≤ 0.01 m with ideal sensing (on the
/// real `highway100` the CLI measures 0.028 m and 0.6 mm; `paper` 0.084 m), every step
/// solved, no fallback.
#[test]
fn mpc_meets_the_issue_bounds_on_the_highway() {
    let (road, tg) = (road(), target(&road(), 0.0));
    let r = run(
        &tg,
        &road,
        &VehicleParams::default(),
        &mpc_cfg("mpc"),
        &SimSettings::default(),
    )
    .unwrap();
    assert_eq!(r.status, RunStatus::Completed);
    let s = mpc_summary(&tg, &r);
    let (dp, dn) = (s.lead_lag.unwrap().max_abs, s.lateral.unwrap().max_abs);
    assert!(dp <= 0.05, "max |Δp| {dp}");
    assert!(dn <= 0.01, "max |Δn| {dn}");
    assert_eq!(r.faults.total(), 0, "{:?}", r.faults);
    assert!(r.log.iter().all(|c| c.mpc_status == 1 || c.mpc_status == 2));
}

/// Plant with 30 % less cornering stiffness, 1800 kg and a 0.15 s steering delay, sensed with
/// the real-vehicle profile (50 ms latency, noise); both controllers designed for the default
/// car, both with latency compensation. The MPC completes and its lead/lag RMS is below
/// `paper`'s (on the real `highway100` the CLI measures 0.034 m against 0.080 m).
#[test]
fn mpc_beats_paper_with_model_error_and_real_sensing() {
    let (road, tg) = (road(), target(&road(), 0.0));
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
        let r = run_with_model(&tg, &road, &plant, &model, &mpc_cfg(name), &sim).unwrap();
        assert_eq!(r.status, RunStatus::Completed, "{name}");
        mpc_summary(&tg, &r).lead_lag.unwrap().rms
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
    let (road, tg) = (road(), target(&road(), 0.0));
    let p = VehicleParams::default();
    let sim = SimSettings {
        initial: InitialOffset {
            lateral_m: 1.5,
            ..InitialOffset::default()
        },
        ..SimSettings::default()
    };
    let r = run(&tg, &road, &p, &mpc_cfg("mpc"), &sim).unwrap();
    assert_eq!(r.status, RunStatus::Completed);
    assert!(r.faults.mpc_active_constraints > 0 && r.faults.mpc_constrained_steps > 0);
    assert_eq!(r.faults.mpc_solve_failures, 0);
    let max_rate = r
        .actual
        .windows(2)
        .map(|w| (w[1].steer - w[0].steer).abs() / 0.01)
        .fold(0.0, f64::max);
    assert!(
        max_rate <= p.max_steer_rate_radps * (1.0 + 1e-9),
        "{max_rate}"
    );
    let late: Vec<_> = r.log.iter().filter(|c| c.t > 20.0).collect();
    assert!(late.iter().all(|c| c.lateral_error_m.abs() < 0.01));
}

/// A corridor narrower than the start offset cannot be kept: every such step is an
/// infeasible solve, counted, and the LQR + PID fallback drives; the run completes.
#[test]
fn infeasible_steps_fall_back_to_the_lqr_and_pid() {
    let (road, tg) = (road(), target(&road(), 0.0));
    let mut c = mpc_cfg("mpc");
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
    let (road, tg) = (road(), target(&road(), 0.0));
    let sim = SimSettings {
        localisation: LocalisationSettings::real_vehicle(),
        ..SimSettings::default()
    };
    let go = || run(&tg, &road, &VehicleParams::default(), &mpc_cfg("mpc"), &sim).unwrap();
    let (a, b) = (go(), go());
    assert_eq!(a.actual.len(), b.actual.len());
    for (x, y) in a.actual.iter().zip(&b.actual) {
        assert_eq!(x.x.to_bits(), y.x.to_bits());
        assert_eq!(x.y.to_bits(), y.y.to_bits());
        assert_eq!(x.steer_cmd.to_bits(), y.steer_cmd.to_bits());
        assert_eq!(x.accel_cmd.to_bits(), y.accel_cmd.to_bits());
    }
}

/// A 10 Hz GNSS: fixes every 0.1 s, 80 ms late plus a uniform jitter of up to 30 ms, held
/// between arrivals. Noise-free, with the model equal to the plant, each held fix is stamped
/// with its epoch, so predicting it to the present with the commands sent reconstructs the
/// present state just as for a fix every step: the run must track as with immediate
/// localisation, max |Δp| and max |Δn| within 1 % (+0.1 mm) of the zero-latency run.
#[test]
fn ten_hertz_jittered_fixes_recover_the_zero_latency_run() {
    let road = road();
    let tg = target(&road, 0.0);
    let sim0 = SimSettings::default();
    let (_, sum0, _) = judge(&tg, "paper", sim0, &road);
    let mut sim = sim0;
    sim.localisation.rate_hz = 10.0;
    sim.localisation.latency_s = 0.08;
    sim.localisation.latency_jitter_s = 0.03;
    let (s1, sum1, _) = judge(&tg, "paper", sim, &road);
    assert_eq!(s1, RunStatus::Completed);
    let (dp0, dn0) = (
        sum0.lead_lag.unwrap().max_abs,
        sum0.lateral.unwrap().max_abs,
    );
    let (dp1, dn1) = (
        sum1.lead_lag.unwrap().max_abs,
        sum1.lateral.unwrap().max_abs,
    );
    assert!(
        (dp1 - dp0).abs() <= 0.01 * dp0 + 1e-4,
        "max |Δp| {dp1} vs {dp0}"
    );
    assert!(
        (dn1 - dn0).abs() <= 0.01 * dn0 + 1e-4,
        "max |Δn| {dn1} vs {dn0}"
    );
}

/// Latency compensation. With the model equal to the plant and noise-free stamped
/// measurements, predicting the 0.1 s old measurement to the present with the commands already
/// sent reconstructs the present state (up to the RK4 sub-step of the replay), so the run must
/// track as with immediate localisation: max |Δp| and max |Δn| within 1 % (+0.1 mm) of the
/// zero-latency run. With the compensation off (the behaviour before it), the same latency
/// makes the 100 km/h loop diverge (the issue measured 45.9 s on highway100).
#[test]
fn latency_compensation_recovers_the_zero_latency_run() {
    let road = road();
    let tg = target(&road, 0.0);
    let sim0 = SimSettings::default();
    let (s0, sum0, _) = judge(&tg, "paper", sim0, &road);
    assert_eq!(s0, RunStatus::Completed);
    let mut sim = sim0;
    sim.localisation.latency_s = 0.1;
    let (s1, sum1, _) = judge(&tg, "paper", sim, &road);
    assert_eq!(s1, RunStatus::Completed);
    for (a, b, what) in [
        (
            sum1.lead_lag.unwrap().max_abs,
            sum0.lead_lag.unwrap().max_abs,
            "max |Δp|",
        ),
        (
            sum1.lateral.unwrap().max_abs,
            sum0.lateral.unwrap().max_abs,
            "max |Δn|",
        ),
    ] {
        assert!(
            (a - b).abs() <= 0.01 * b + 1e-4,
            "{what}: {a} with 0.1 s latency vs {b}"
        );
    }
    let mut cfg = ControllerConfig::named("paper").unwrap();
    cfg.latency_compensation = false;
    let r = run(&tg, &road, &VehicleParams::default(), &cfg, &sim).unwrap();
    assert!(
        matches!(r.status, RunStatus::Diverged { .. }),
        "without compensation: {:?}",
        r.status
    );
}

/// Re-plans while driving (issue 12 item 7). A coordinator re-plans every 1 s; each message is
/// made at k s with its time origin restarting at 0 there (epoch = k s, sample times t − k) and
/// arrives 0.1 s late. When every re-plan describes the motion the first target already had,
/// the run must be the single-target run: same status, positions and commands within 1 µm /
/// 1e-9 (only the rounding of t − k + k differs), and the same judged errors against the
/// composite target in force. Read without their epochs (every re-plan's t = 0 taken as the
/// run's t = 0: Autoware's temporal-mode bug), the same messages put the reference k seconds
/// ahead, and the car ends up far behind the motion it was meant to follow (> 10 m).
#[test]
fn consistent_replans_delivered_late_leave_the_run_unchanged() {
    let road = road();
    let tg = target(&road, 0.0);
    let replan = |k: u32, own_origin: bool| {
        let made = f64::from(k);
        let samples: Vec<Sample> = tg
            .samples()
            .iter()
            .filter(|s| s.t >= made - 1e-9)
            .map(|s| Sample {
                t: s.t - made,
                ..*s
            })
            .collect();
        let epoch = if own_origin {
            tg.epoch().offset_secs(made)
        } else {
            tg.epoch()
        };
        Replan {
            arrives_s: made + 0.1,
            target: Trajectory::new(epoch, samples).unwrap(),
        }
    };
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let last = (tg.end() - 1.0).floor() as u32;
    let p = VehicleParams::default();
    let cfg = ControllerConfig::named("paper").unwrap();
    let sim = SimSettings::default();
    let single = run(&tg, &road, &p, &cfg, &sim).unwrap();
    let schedule =
        TargetSchedule::new(tg.clone(), (1..=last).map(|k| replan(k, true)).collect()).unwrap();
    assert_eq!(schedule.len(), 1 + last as usize);
    let replanned = run_schedule(&schedule, &road, &p, &p, &cfg, &sim).unwrap();
    assert_eq!(replanned.status, single.status);
    assert_eq!(replanned.actual.len(), single.actual.len());
    for (a, b) in replanned.actual.iter().zip(&single.actual) {
        assert!(
            (a.x - b.x).abs() < 1e-6 && (a.y - b.y).abs() < 1e-6,
            "t {}",
            a.t
        );
        assert!((a.accel_cmd - b.accel_cmd).abs() < 1e-9, "t {}", a.t);
        assert!((a.steer_cmd - b.steer_cmd).abs() < 1e-9, "t {}", a.t);
    }
    let judged = |r: &sttrack::closed_loop::ClosedLoopRun, against: &Trajectory| {
        let act = r.trajectory(against).unwrap();
        Summary::from_deviations(&evaluate(against, &act, &JudgementSettings::default()).deviations)
    };
    let composite = schedule.composite(sim.dt_s).unwrap();
    let (a, b) = (judged(&replanned, &composite), judged(&single, &tg));
    let (da, db) = (a.lead_lag.unwrap().max_abs, b.lead_lag.unwrap().max_abs);
    assert!((da - db).abs() < 1e-6, "max |Δp| {da} vs {db}");
    // the epoch-blind reading
    let blind =
        TargetSchedule::new(tg.clone(), (1..=last).map(|k| replan(k, false)).collect()).unwrap();
    let r = run_schedule(&blind, &road, &p, &p, &cfg, &sim).unwrap();
    let lag = judged(&r, &tg).lead_lag.unwrap().max_abs;
    eprintln!(
        "replanned max |Δp| {da}, epoch-blind {lag} ({:?})",
        r.status
    );
    assert!(lag > 10.0, "epoch-blind max |Δp| {lag}");
}

/// A slot that moves: the re-plan at 30 s (arriving 30.1 s) is the first target 0.2 s later
/// (the same path, 5.6 m behind at 100 km/h). Judged against the target in force, the car
/// leads by about v·0.2 s just after the switch and then recovers, and the run completes. (The
/// last loop only restates that the controller clamps its command to the model's limits.)
#[test]
fn a_moved_slot_is_judged_against_the_plan_in_force() {
    let road = road();
    let tg = target(&road, 0.0);
    let later: Vec<Sample> = tg
        .samples()
        .iter()
        .map(|s| Sample { t: s.t + 0.2, ..*s })
        .collect();
    let schedule = TargetSchedule::new(
        tg.clone(),
        vec![Replan {
            arrives_s: 30.1,
            target: Trajectory::new(tg.epoch(), later).unwrap(),
        }],
    )
    .unwrap();
    let p = VehicleParams::default();
    let cfg = ControllerConfig::named("paper").unwrap();
    let sim = SimSettings::default();
    let r = run_schedule(&schedule, &road, &p, &p, &cfg, &sim).unwrap();
    assert_eq!(r.status, RunStatus::Completed);
    let composite = schedule.composite(sim.dt_s).unwrap();
    let act = r.trajectory(&composite).unwrap();
    let ev = evaluate(&composite, &act, &JudgementSettings::default());
    let at = |t: f64| {
        ev.deviations
            .iter()
            .find(|d| (d.t - t).abs() < 5e-3)
            .unwrap()
            .lead_lag
    };
    let v = composite.state_at(30.1).unwrap().v;
    eprintln!(
        "Δp at 29.9 / 30.1 / 60 s: {} / {} / {} (v·0.2 s = {})",
        at(29.9),
        at(30.1),
        at(60.0),
        0.2 * v
    );
    assert!(at(29.9).abs() < 0.2, "before the switch {}", at(29.9));
    assert!(
        (at(30.1) - 0.2 * v).abs() < 0.3,
        "just after {} vs v·0.2 s = {}",
        at(30.1),
        0.2 * v
    );
    assert!(at(60.0).abs() < 0.3, "recovered {}", at(60.0));
    for a in &r.actual {
        assert!(a.accel_cmd <= p.max_accel_mps2 + 1e-9 && a.accel_cmd >= p.min_accel_mps2 - 1e-9);
    }
}
