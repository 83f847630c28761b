//! The plant against CommonRoad's single-track model (`vehicle_dynamics_st` of the
//! commonroad-vehicle-models package, BSD-3), integrated independently by scipy in
//! `tests/reference/commonroad_st.py`, on CommonRoad's BMW 320i parameters. CommonRoad's
//! axles carry the load the acceleration leaves on them (`F_zf = m·(g·l_r − a·h)/L`), and its
//! cornering stiffness `μ·C_S·F_z` follows that load; sttrack's does with `cg_height_m` set.
//! Fails, naming the install step, where the Python in use lacks the package.

use std::path::{Path, PathBuf};
use sttrack::vehicle::{Commands, ModelKind, Vehicle, VehicleParams, VehicleState};

/// The Python the cross-checks run: `STTRACK_PYTHON`, else the workspace's `.venv` (made by
/// `scripts/test`), else `python3` on PATH.
fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("STTRACK_PYTHON") {
        return p.into();
    }
    let venv = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../.venv/bin/python");
    if venv.is_file() {
        return venv;
    }
    "python3".into()
}

/// CommonRoad's trajectory: (parameters, states every 0.1 s).
fn commonroad(v0: f64, delta: f64, accel: f64, secs: f64) -> serde_json::Value {
    let py = python();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/reference/commonroad_st.py");
    let out = std::process::Command::new(&py)
        .arg(&script)
        .args([v0, delta, accel, secs].map(|v| v.to_string()))
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", py.display()));
    assert!(
        out.status.success(),
        "{} could not run CommonRoad's model ({}): run `scripts/test`, which installs \
         scripts/requirements-test.txt (commonroad-vehicle-models, scipy) into .venv, or \
         `pip install -r scripts/requirements-test.txt` and set STTRACK_PYTHON to that python",
        py.display(),
        String::from_utf8_lossy(&out.stderr)
            .lines()
            .last()
            .unwrap_or("no output")
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// sttrack's plant on CommonRoad's parameters, steering and acceleration held from the start
/// (no actuator dynamics, no driving resistance), centre of gravity at `h_m`.
fn sttrack_run(
    p: &serde_json::Value,
    h_m: f64,
    v0: f64,
    delta: f64,
    accel: f64,
) -> Vec<VehicleState> {
    let f = |k: &str| p[k].as_f64().unwrap();
    let (m, lf, lr, mu, cs, g) = (f("m"), f("lf"), f("lr"), f("mu"), f("c_s"), f("g"));
    let l = lf + lr;
    let params = VehicleParams {
        name: "commonroad-2".into(),
        mass_kg: m,
        yaw_inertia_kgm2: f("i_z"),
        lf_m: lf,
        lr_m: lr,
        cf_n_per_rad: mu * cs * m * g * lr / l,
        cr_n_per_rad: mu * cs * m * g * lf / l,
        cg_height_m: h_m,
        friction_mu: mu,
        max_steer_rad: 1.066,
        steer_delay_s: 0.0,
        accel_delay_s: 0.0,
        max_accel_mps2: 11.5,
        min_accel_mps2: -11.5,
        drag_n_per_mps2: 0.0,
        rolling_resistance: 0.0,
        ..VehicleParams::default()
    };
    params.validate().unwrap();
    let mut veh = Vehicle::new(
        params,
        ModelKind::Dynamic,
        VehicleState {
            vx: v0,
            steer: delta,
            accel,
            ..Default::default()
        },
    )
    .with_max_substep(1e-3);
    let cmd = Commands {
        steer_rad: delta,
        accel_mps2: accel,
    };
    let mut out = vec![*veh.state()];
    for k in 0..400 {
        veh.step(sttrack::time::step_time(k, 0.01), 0.01, cmd);
        if (k + 1) % 10 == 0 {
            out.push(*veh.state());
        }
    }
    out
}

/// Largest yaw-rate difference (rad/s) and position difference (m) over the run.
fn differences(cr: &serde_json::Value, ours: &[VehicleState]) -> (f64, f64) {
    let states = cr["states"].as_array().unwrap();
    assert_eq!(states.len(), ours.len());
    let mut worst = (0.0_f64, 0.0_f64);
    for (c, s) in states.iter().zip(ours) {
        let f = |k: &str| c[k].as_f64().unwrap();
        worst.0 = worst.0.max((s.yaw_rate - f("yaw_rate")).abs());
        worst.1 = worst.1.max((s.x - f("x")).hypot(s.y - f("y")));
    }
    worst
}

/// Accelerating at 2 m/s² from 20 m/s and braking at 4 m/s² from 25 m/s, 0.01 rad of steering
/// held for 4 s: with CommonRoad's centre-of-gravity height the yaw rates agree to 1 % of the
/// peak yaw rate (measured 4.1·10⁻⁵ of 0.085 rad/s accelerating, 6.1·10⁻⁴ of 0.138 braking);
/// without load transfer they differ by more than a fifth of it (measured 26 % and 35 %) — the
/// error issue 12 found. The positions differ by under 0.2 m after about 100 m (measured 0.10
/// and 0.18 m; CommonRoad's speed is the path speed with `v̇ = a`, sttrack's forward speed also
/// loses the front lateral force's component: 0.06 m/s after 4 s).
#[test]
fn load_transfer_matches_commonroad_single_track() {
    for (v0, delta, accel) in [(20.0, 0.01, 2.0), (25.0, 0.01, -4.0)] {
        let cr = commonroad(v0, delta, accel, 4.0);
        let p = &cr["params"];
        let r_peak = cr["states"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["yaw_rate"].as_f64().unwrap().abs())
            .fold(0.0, f64::max);
        let with = sttrack_run(p, p["h_cg"].as_f64().unwrap(), v0, delta, accel);
        let without = sttrack_run(p, 0.0, v0, delta, accel);
        let (dr_with, dp_with) = differences(&cr, &with);
        let (dr_without, dp_without) = differences(&cr, &without);
        let case = format!(
            "a = {accel} m/s²: CommonRoad peak r {r_peak:.6} rad/s; with load transfer max \
             |Δr| {dr_with:.2e} rad/s, max |Δp| {dp_with:.4} m; without {dr_without:.2e} rad/s, \
             {dp_without:.4} m"
        );
        eprintln!("{case}");
        assert!(dr_with < 0.01 * r_peak && dp_with < 0.2, "{case}");
        assert!(dr_without > 0.2 * r_peak && dp_without > 2.0, "{case}");
    }
}
