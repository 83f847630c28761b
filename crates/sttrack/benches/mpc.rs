//! MPC benchmarks: one control step at the default horizon (3 s at 0.1 s: 30 steps, 60
//! variables) when no limit binds (the screened unconstrained minimiser is the solution), the
//! same step solved by Clarabel every time (screening off), a step with binding limits
//! (Clarabel), and the whole highway-like run at 100 Hz.
//!
//! `cargo bench -p sttrack --bench mpc`

use std::sync::LazyLock;
use sttrack::closed_loop::{SimSettings, run};
use sttrack::control::{ControlInput, Controller, ControllerConfig};
use sttrack::planning::{PlanSettings, Sampling, SpeedNoise, plan};
use sttrack::road::{Alignment, ElementSpec, ReferencePath};
use sttrack::trajectory::Trajectory;
use sttrack::vehicle::{Measured, VehicleParams};

fn main() {
    divan::main();
}

/// The 1.594 km highway-like road of `benches/closed_loop.rs` (a 1000 m and an 800 m curve
/// between clothoids) with its 100 km/h target.
static ROAD: LazyLock<(Alignment, Trajectory)> = LazyLock::new(|| {
    let specs = vec![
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
    let r = Alignment::from_elements(0.0, 0.0, 0.3, 0.0, &specs).unwrap();
    let ps = PlanSettings {
        noise: Some(SpeedNoise::default()),
        ..Default::default()
    };
    let t = plan(&r, &ps, Sampling::Time { dt: 0.01 }).unwrap();
    (r, t)
});

fn mpc_config(screen: bool) -> ControllerConfig {
    let mut c = ControllerConfig::named("mpc").unwrap();
    c.mpc.screen_unconstrained = screen;
    c
}

/// One step at t = 20 s (in the first curve at 100 km/h), the vehicle `offset_m` left of the
/// target and slightly off in heading and speed.
fn bench_step(b: divan::Bencher, cfg: &ControllerConfig, offset_m: f64) {
    let (road, target) = &*ROAD;
    let p = VehicleParams::default();
    let mut c = Controller::new(cfg, &p, 0.01).unwrap();
    let st = target.state_at(20.0).unwrap();
    let (sh, ch) = st.heading.sin_cos();
    let (x, y) = (st.x - offset_m * sh, st.y + offset_m * ch);
    let matched = road.project(x, y, st.s).unwrap();
    let meas = Measured {
        x,
        y,
        yaw: st.heading + 0.001,
        vx: st.v - 0.2,
        vy: 0.01,
        yaw_rate: 0.02,
        steer: 0.003,
    };
    let inp = ControlInput {
        t: 20.0,
        meas,
        target: st,
        matched,
        path: road,
        preview: Some(target),
        measurement_age_s: 0.0,
    };
    b.bench_local(|| c.step(divan::black_box(&inp)));
}

/// The default horizon, no limit binding: the screened unconstrained minimiser is the
/// solution.
#[divan::bench]
fn mpc_step(b: divan::Bencher) {
    bench_step(b, &mpc_config(true), 0.05);
}

/// The same step with Clarabel solving it (screening off).
#[divan::bench]
fn mpc_step_clarabel(b: divan::Bencher) {
    bench_step(b, &mpc_config(false), 0.05);
}

/// A step 1.5 m off the target: the steering-rate limit binds and Clarabel solves it.
#[divan::bench]
fn mpc_step_rate_limit_binding(b: divan::Bencher) {
    bench_step(b, &mpc_config(true), 1.5);
}

/// The whole 1.594 km, 100 km/h run at 100 Hz with `mpc`.
#[divan::bench(sample_count = 10)]
fn highway_closed_loop_mpc_100hz() -> usize {
    let (road, target) = &*ROAD;
    let p = VehicleParams::default();
    run(target, road, &p, &mpc_config(true), &SimSettings::default())
        .unwrap()
        .actual
        .len()
}
