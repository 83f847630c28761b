//! Closed-loop benchmarks: one control step, a DARE solve, a per-step design, the whole
//! highway-like run at 100 Hz, per-step cost on a 1.6 km and a 20 km road, a 1,000-run
//! seeded batch on all cores, and the MPC: one step at the default horizon (3 s at 0.1 s: 30
//! steps, 60 variables) when no limit binds (the screened unconstrained minimiser is the
//! solution), the same step solved by Clarabel every time (screening off), a step with a
//! binding limit (Clarabel), and the whole highway-like run with `mpc`.
//!
//! `cargo bench -p sttrack --bench closed_loop` (`-- mpc` for the MPC ones)

use rayon::prelude::*;
use std::sync::LazyLock;
use sttrack::closed_loop::{RunSetup, SimSettings, run};
use sttrack::control::dare::{DareOptions, solve_dare, zoh};
use sttrack::control::lqr::{self, LqrSettings, error_model_with_actuator};
use sttrack::control::{ControlInput, Controller, ControllerConfig};
use sttrack::planning::{PlanSettings, Sampling, SpeedNoise, plan};
use sttrack::road::{Alignment, ElementSpec, ReferencePath};
use sttrack::trajectory::{Sample, Trajectory};
use sttrack::vehicle::{Commands, Measured, ModelKind, Vehicle, VehicleParams, VehicleState};

fn main() {
    divan::main();
}

fn block() -> Vec<ElementSpec> {
    vec![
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
    ]
}

/// The 1.594 km highway-like road, or `n` copies of it chained.
fn road(n: usize) -> Alignment {
    let specs: Vec<ElementSpec> = (0..n).flat_map(|_| block()).collect();
    Alignment::from_elements(0.0, 0.0, 0.3, 0.0, &specs).unwrap()
}

static SHORT: LazyLock<(Alignment, Trajectory)> = LazyLock::new(|| {
    let r = road(1);
    let ps = PlanSettings {
        noise: Some(SpeedNoise::default()),
        ..Default::default()
    };
    let t = plan(&r, &ps, Sampling::Time { dt: 0.01 }).unwrap();
    (r, t)
});

/// 20 s of cruising at 100 km/h starting at station 0 of a road of `n` blocks.
fn cruise(n: usize) -> (Alignment, Trajectory) {
    let r = road(n);
    let v = 100.0 / 3.6;
    let samples = (0..=2000)
        .map(|k| {
            let t = sttrack::time::step_time(k, 0.01);
            let p = r.pose_at(v * t);
            Sample {
                accel: Some(0.0),
                curvature: Some(p.curvature),
                s: Some(v * t),
                ..Sample::new(t, p.x, p.y, v, p.heading)
            }
        })
        .collect();
    (r, Trajectory::new(sttrack::Timestamp(0), samples).unwrap())
}

/// One `paper` control step at t = 40 s, the vehicle 5 cm east of the target and slightly off
/// in heading and speed.
#[divan::bench]
fn control_step(b: divan::Bencher) {
    let cfg = ControllerConfig::named("paper").unwrap();
    bench_step(b, &cfg, 40.0, |st| (st.x + 0.05, st.y));
}

#[divan::bench]
fn dare_solve_5_state() -> f64 {
    let p = VehicleParams::default();
    let (a, bm) = error_model_with_actuator(&p, 27.78);
    let d = zoh(&a, &bm, 0.01);
    let q = nalgebra::SMatrix::<f64, 5, 5>::from_diagonal(&nalgebra::SVector::<f64, 5>::new(
        1.0, 0.0, 1.0, 0.0, 0.0,
    ));
    let r = nalgebra::Matrix1::new(10.0);
    let s = solve_dare(
        divan::black_box(&d.phi),
        &d.gamma,
        &q,
        &r,
        &DareOptions::default(),
    )
    .unwrap();
    s.x[(0, 0)]
}

#[divan::bench]
fn dare_solve_4_state() -> f64 {
    let p = VehicleParams::default();
    let (a, bm) = lqr::error_model(&p, 27.78);
    let d = zoh(&a, &bm, 0.01);
    let q = nalgebra::SMatrix::<f64, 4, 4>::from_diagonal(&nalgebra::SVector::<f64, 4>::new(
        1.0, 0.0, 1.0, 0.0,
    ));
    let r = nalgebra::Matrix1::new(10.0);
    let s = solve_dare(
        divan::black_box(&d.phi),
        &d.gamma,
        &q,
        &r,
        &DareOptions::default(),
    )
    .unwrap();
    s.x[(0, 0)]
}

#[divan::bench]
fn per_step_design() -> f64 {
    let g = lqr::gain_point(
        &VehicleParams::default(),
        divan::black_box(27.78),
        0.01,
        &LqrSettings::default(),
    )
    .unwrap();
    g.k[0]
}

#[divan::bench]
fn gain_table_build() -> usize {
    let t =
        lqr::GainTable::build(&VehicleParams::default(), 0.01, &LqrSettings::default()).unwrap();
    std::mem::size_of_val(&t)
}

#[divan::bench(sample_count = 20)]
fn highway_closed_loop_100hz() -> usize {
    let (road, target) = &*SHORT;
    let s = RunSetup::default();
    run(target, road, &s.vehicle, &s.controller, &s.sim)
        .unwrap()
        .actual
        .len()
}

/// 20 s (2,000 steps) at 100 km/h at the start of a 1.6 km and a 20 km road: the same
/// per-step cost because the projection is warm-started.
#[divan::bench(args = [1, 13], sample_count = 20)]
fn cruise_2000_steps_on_road_blocks(b: divan::Bencher, n: usize) {
    let (road, target) = cruise(n);
    let s = RunSetup::default();
    b.bench(|| {
        run(&target, &road, &s.vehicle, &s.controller, &s.sim)
            .unwrap()
            .actual
            .len()
    });
}

/// 1,000 seeded runs (real-vehicle localisation noise, seeds 0..999) of a 10 s, 100 km/h
/// stretch on all cores.
#[divan::bench(sample_count = 3)]
fn batch_1000_seeded_runs_rayon() -> f64 {
    let (road, full) = cruise(1);
    let target = Trajectory::new(full.epoch(), full.samples()[..=1000].to_vec()).unwrap();
    let mut base = RunSetup::default();
    base.sim.localisation = sttrack::vehicle::LocalisationSettings::real_vehicle();
    (0..1000u64)
        .into_par_iter()
        .map(|seed| {
            let sim = SimSettings { seed, ..base.sim };
            let r = run(&target, &road, &base.vehicle, &base.controller, &sim).unwrap();
            r.actual.last().map_or(0.0, |a| a.x)
        })
        .sum()
}

/// One vehicle-model step of 0.01 s (dynamic single-track, actuator delays and lags, RK4) at
/// 100 km/h in a gentle left turn.
#[divan::bench(args = [ModelKind::Dynamic, ModelKind::Kinematic])]
fn vehicle_model_step(b: divan::Bencher, kind: ModelKind) {
    let state = VehicleState {
        vx: 27.8,
        ..VehicleState::default()
    };
    let mut v = Vehicle::new(VehicleParams::default(), kind, state);
    let cmd = Commands {
        steer_rad: 0.002,
        accel_mps2: 0.1,
    };
    let mut k = 0usize;
    b.bench_local(|| {
        k += 1;
        v.step(
            sttrack::time::step_time(k, 0.01),
            0.01,
            divan::black_box(cmd),
        );
        v.state().x
    });
}

fn mpc_config(screen: bool) -> ControllerConfig {
    let mut c = ControllerConfig::named("mpc").unwrap();
    c.mpc.screen_unconstrained = screen;
    c
}

/// The position `offset_m` left of the target state `st`.
fn left_of(st: &sttrack::trajectory::State, offset_m: f64) -> (f64, f64) {
    let (sh, ch) = st.heading.sin_cos();
    (st.x - offset_m * sh, st.y + offset_m * ch)
}

/// One control step at time `t` (s; 20 s is in the first curve at 100 km/h), the vehicle at
/// `at(target state)` and slightly off in heading and speed.
fn bench_step(
    b: divan::Bencher,
    cfg: &ControllerConfig,
    t: f64,
    at: impl Fn(&sttrack::trajectory::State) -> (f64, f64),
) {
    let (road, target) = &*SHORT;
    let p = VehicleParams::default();
    let mut c = Controller::new(cfg, &p, 0.01).unwrap();
    let st = target.state_at(t).unwrap();
    let (x, y) = at(&st);
    let matched = road.project(x, y, st.s).unwrap();
    let meas = Measured {
        stamp_s: t,
        x,
        y,
        yaw: st.heading + 0.001,
        vx: st.v - 0.2,
        vy: 0.01,
        yaw_rate: 0.02,
        steer: 0.003,
    };
    let inp = ControlInput {
        t,
        meas,
        target: st,
        matched,
        path: road,
        preview: Some(target),
        target_ahead: None,
    };
    b.bench_local(|| c.step(divan::black_box(&inp)));
}

/// The default horizon, no limit binding: the screened unconstrained minimiser is the
/// solution.
#[divan::bench]
fn mpc_step(b: divan::Bencher) {
    bench_step(b, &mpc_config(true), 20.0, |st| left_of(st, 0.05));
}

/// The same step with Clarabel solving it (screening off).
#[divan::bench]
fn mpc_step_clarabel(b: divan::Bencher) {
    bench_step(b, &mpc_config(false), 20.0, |st| left_of(st, 0.05));
}

/// A step 1.5 m off the target: the steering-rate limit binds and Clarabel solves it.
#[divan::bench]
fn mpc_step_rate_limit_binding(b: divan::Bencher) {
    bench_step(b, &mpc_config(true), 20.0, |st| left_of(st, 1.5));
}

/// The whole 1.594 km, 100 km/h run at 100 Hz with `mpc`.
#[divan::bench(sample_count = 10)]
fn highway_closed_loop_mpc_100hz() -> usize {
    let (road, target) = &*SHORT;
    let p = VehicleParams::default();
    run(target, road, &p, &mpc_config(true), &SimSettings::default())
        .unwrap()
        .actual
        .len()
}
