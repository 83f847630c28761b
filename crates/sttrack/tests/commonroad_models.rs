//! The plant against CommonRoad's vehicle models: the single-track model (`vehicle_dynamics_st` of the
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
    reference(
        "commonroad_st.py",
        &[v0, delta, accel, secs].map(|v| v.to_string()),
    )
}

/// Runs `tests/reference/SCRIPT ARGS` and reads its JSON.
fn reference(script: &str, args: &[String]) -> serde_json::Value {
    let py = python();
    let script = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/reference")
        .join(script);
    let out = std::process::Command::new(&py)
        .arg(&script)
        .args(args)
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

/// sttrack's plant on CommonRoad's parameters driven through CommonRoad's own steering-angle
/// and acceleration history `states` (the command of each 10 ms step is the angle CommonRoad
/// reaches at its end; near-ideal actuators: 1 ms lags, no delays, no rate limit in reach, no
/// driving resistance).
fn follow(
    p: &serde_json::Value,
    kind: ModelKind,
    tyres: sttrack::vehicle::TyreModel,
    h_m: f64,
    states: &[serde_json::Value],
) -> Vec<VehicleState> {
    let f = |k: &str| p[k].as_f64().unwrap();
    let (m, lf, lr, mu, cs, g) = (f("m"), f("lf"), f("lr"), f("mu"), f("c_s"), f("g"));
    let l = lf + lr;
    let params = VehicleParams {
        mass_kg: m,
        yaw_inertia_kgm2: f("i_z"),
        lf_m: lf,
        lr_m: lr,
        cf_n_per_rad: mu * cs * m * g * lr / l,
        cr_n_per_rad: mu * cs * m * g * lf / l,
        cg_height_m: h_m,
        friction_mu: mu,
        tyre_model: tyres,
        max_steer_rad: 1.066,
        max_steer_rate_radps: 10.0,
        steer_tau_s: 1e-3,
        accel_tau_s: 1e-3,
        ..VehicleParams::ideal()
    };
    params.validate().unwrap();
    let v0 = states[0]["v"].as_f64().unwrap();
    let accel = |t: f64| if t < 3.0 { 1.0 } else { -1.0 };
    let mut veh = Vehicle::new(
        params,
        kind,
        VehicleState {
            vx: v0,
            accel: accel(0.0),
            ..Default::default()
        },
    )
    .with_max_substep(1e-3);
    let delta = |k: usize| states.get(k).map_or(0.0, |s| s["delta"].as_f64().unwrap());
    let mut out = vec![*veh.state()];
    for k in 1..states.len() {
        let t = sttrack::time::step_time(k - 1, 0.01);
        // CommonRoad's angle is linear within each step; a command held over the step and
        // lagged by τ follows it best taken half a step plus τ later (6 ms into the step)
        let cmd = Commands {
            steer_rad: delta(k - 1) + 0.6 * (delta(k) - delta(k - 1)),
            accel_mps2: accel(t),
        };
        veh.step(t, 0.01, cmd);
        out.push(*veh.state());
    }
    out
}

/// The shared input sequence of `commonroad_models.py` (steering swung 0 → 0.02 → −0.02 →
/// 0 rad at 0.02–0.04 rad/s while accelerating at +1 then −1 m/s², from 20 m/s; about 127 m)
/// through CommonRoad's kinematic (KS), single-track (ST) and multi-body (MB, PAC2002 tyres,
/// roll and pitch) models and through sttrack's kinematic plant, dynamic plant with load
/// transfer, and dynamic plant with load transfer and Fiala tyres. Agreement over the 6 s,
/// measured (bounds asserted in brackets):
///
/// | CommonRoad | sttrack | max \|Δψ\|, rad | max \|Δp\|, m | max \|Δr\| / peak r |
/// |---|---|---|---|---|
/// | KS | kinematic | 2.8·10⁻⁵ (10⁻⁴) | 0.005 (0.01) | 0.8 % (2 %) |
/// | ST | dynamic, h = 0.614 m | 1.9·10⁻³ (3·10⁻³) | 0.57 (0.7) | 0.8 % (2 %) |
/// | MB | dynamic, h = 0.614 m, Fiala | 2.5·10⁻² (0.03) | 1.80 (2.0) | 5.5 % (7 %) |
///
/// The KS yaw rate differs at the sample instants only by the input's sampling (the angle is
/// commanded as a 10 ms hold). ST's position difference is speed: its `v̇ = a` leaves out the
/// drag of the front lateral force that sttrack's forward speed pays (0.18 m/s by 6 s). MB
/// (roll, pitch, PAC2002 tyres) turns further: sttrack's heading falls up to 0.0245 rad short
/// of it, and the cars end 1.8 m apart.
#[test]
fn shared_inputs_through_ks_st_and_mb() {
    use sttrack::vehicle::TyreModel;
    // model, kind, tyres, load transfer, bounds on max |Δψ|, max |Δp|, max |Δr| / peak r
    let cases = [
        (
            "ks",
            ModelKind::Kinematic,
            TyreModel::Linear,
            false,
            [1e-4, 0.01, 0.02],
        ),
        (
            "st",
            ModelKind::Dynamic,
            TyreModel::Linear,
            true,
            [3e-3, 0.7, 0.02],
        ),
        (
            "mb",
            ModelKind::Dynamic,
            TyreModel::Fiala,
            true,
            [0.03, 2.0, 0.07],
        ),
    ];
    for (model, kind, tyres, transfer, bounds) in cases {
        let cr = reference(
            "commonroad_models.py",
            &[model.to_string(), "20".into(), "0.02".into()],
        );
        let p = &cr["params"];
        let states = cr["states"].as_array().unwrap();
        assert_eq!(states.len(), 601);
        let h = if transfer {
            p["h_cg"].as_f64().unwrap()
        } else {
            0.0
        };
        let ours = follow(p, kind, tyres, h, states);
        // max |Δψ|, max |Δp|, max |Δr|, peak r
        let mut worst = [0.0_f64; 4];
        for (c, s) in states.iter().zip(&ours) {
            let f = |k: &str| c[k].as_f64().unwrap();
            worst[0] = worst[0].max((s.yaw - f("yaw")).abs());
            worst[1] = worst[1].max((s.x - f("x")).hypot(s.y - f("y")));
            worst[2] = worst[2].max((s.yaw_rate - f("yaw_rate")).abs());
            worst[3] = worst[3].max(f("yaw_rate").abs());
        }
        let got = [worst[0], worst[1], worst[2] / worst[3]];
        let case = format!(
            "{model}: max |Δψ| {:.2e} rad, max |Δp| {:.4} m, max |Δr| {:.2e} rad/s = {:.2} % of peak {:.4}",
            worst[0],
            worst[1],
            worst[2],
            100.0 * got[2],
            worst[3]
        );
        eprintln!("{case}");
        for (g, b) in got.iter().zip(bounds) {
            assert!(*g <= b, "{case}");
        }
    }
}
