//! The plant against CommonRoad's vehicle models (`vehicle_dynamics_ks`, `_st` and `_mb` of
//! the commonroad-vehicle-models package, BSD-3), integrated independently by scipy in
//! `tests/reference/commonroad_models.py`, on CommonRoad's BMW 320i parameters. CommonRoad's
//! single-track axles carry the load the acceleration leaves on them
//! (`F_zf = m·(g·l_r − a·h)/L`), and its cornering stiffness `μ·C_S·F_z` follows that load;
//! sttrack's does with `cg_height_m` set. Fails, naming the install step, where the Python in
//! use lacks the package.

use std::path::{Path, PathBuf};
use sttrack::vehicle::{Commands, ModelKind, TyreModel, Vehicle, VehicleParams, VehicleState};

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

/// CommonRoad's run of `model` from 20 m/s with the input sequence `args`: its parameters and
/// its states every 0.01 s.
fn commonroad(model: &str, args: &[&str]) -> serde_json::Value {
    let py = python();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/reference/commonroad_models.py");
    let out = std::process::Command::new(&py)
        .arg(&script)
        .args([model, "20"])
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

/// sttrack's plant on CommonRoad's parameters driven through CommonRoad's own steering-angle
/// history `states` and the acceleration `accel(t)` (near-ideal actuators: 1 ms lags, no
/// delays, no rate limit in reach, no driving resistance; the centre of gravity `h_m` high).
/// CommonRoad's angle is linear within each 10 ms step; a command held over the step and
/// lagged by τ follows it best taken half a step plus τ later (6 ms into the step).
fn follow(
    p: &serde_json::Value,
    kind: ModelKind,
    tyres: TyreModel,
    h_m: f64,
    states: &[serde_json::Value],
    accel: impl Fn(f64) -> f64,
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
        max_accel_mps2: 11.5,
        min_accel_mps2: -11.5,
        ..VehicleParams::ideal()
    };
    params.validate().unwrap();
    let delta = |k: usize| states.get(k).map_or(0.0, |s| s["delta"].as_f64().unwrap());
    let mut veh = Vehicle::new(
        params,
        kind,
        VehicleState {
            vx: states[0]["v"].as_f64().unwrap(),
            steer: delta(0),
            accel: accel(0.0),
            ..Default::default()
        },
    )
    .with_max_substep(1e-3);
    let mut out = vec![*veh.state()];
    for k in 1..states.len() {
        let t = sttrack::time::step_time(k - 1, 0.01);
        let cmd = Commands {
            steer_rad: delta(k - 1) + 0.6 * (delta(k) - delta(k - 1)),
            accel_mps2: accel(t),
        };
        veh.step(t, 0.01, cmd);
        out.push(*veh.state());
    }
    out
}

/// Max |Δψ| (rad), max |Δp| (m), max |Δr| (rad/s) and CommonRoad's peak |r| over a run.
fn agreement(cr: &serde_json::Value, ours: &[VehicleState]) -> [f64; 4] {
    let states = cr["states"].as_array().unwrap();
    assert_eq!(states.len(), ours.len());
    let mut worst = [0.0_f64; 4];
    for (c, s) in states.iter().zip(ours) {
        let f = |k: &str| c[k].as_f64().unwrap();
        worst[0] = worst[0].max((s.yaw - f("yaw")).abs());
        worst[1] = worst[1].max((s.x - f("x")).hypot(s.y - f("y")));
        worst[2] = worst[2].max((s.yaw_rate - f("yaw_rate")).abs());
        worst[3] = worst[3].max(f("yaw_rate").abs());
    }
    worst
}

/// Accelerating at 2 m/s² and braking at 4 m/s² from 20 m/s, 0.01 rad of steering held for
/// 4 s, against CommonRoad's single-track model: with CommonRoad's centre-of-gravity height
/// (0.614 m) the yaw rates agree to 1 % of the peak yaw rate (measured 0.05 % and 0.23 %) and
/// the positions to under 0.2 m after about 100 m (measured 0.10 and 0.05 m; CommonRoad's speed
/// is the path speed with `v̇ = a`, sttrack's forward speed also loses the front lateral force's
/// component); without load transfer the yaw rates differ by more than a fifth of the peak
/// (measured 26 % and 24 %) and the positions by more than five times as much (2.32 and
/// 0.93 m) — the error issue 12 found.
#[test]
fn load_transfer_matches_commonroad_single_track() {
    for accel in [2.0, -4.0] {
        let a = accel.to_string();
        let cr = commonroad("st", &["hold", "0.01", &a, "4"]);
        let p = &cr["params"];
        let states = cr["states"].as_array().unwrap();
        assert_eq!(states.len(), 401);
        let h = p["h_cg"].as_f64().unwrap();
        let run = |h: f64| {
            follow(p, ModelKind::Dynamic, TyreModel::Linear, h, states, |_| {
                accel
            })
        };
        let with = agreement(&cr, &run(h));
        let without = agreement(&cr, &run(0.0));
        let case = format!(
            "a = {accel} m/s²: peak r {:.4} rad/s; with load transfer max |Δr| {:.2e} rad/s, max \
             |Δp| {:.4} m; without {:.2e} rad/s, {:.4} m",
            with[3], with[2], with[1], without[2], without[1]
        );
        eprintln!("{case}");
        assert!(with[2] < 0.01 * with[3] && with[1] < 0.2, "{case}");
        assert!(
            without[2] > 0.2 * with[3] && without[1] > 5.0 * with[1],
            "{case}"
        );
    }
}

/// The shared input sequence `swing 0.02` (steering swung 0 → 0.02 → −0.02 → 0 rad at
/// 0.02–0.04 rad/s while accelerating at +1 then −1 m/s², from 20 m/s; about 127 m) through
/// CommonRoad's kinematic (KS), single-track (ST) and multi-body (MB, PAC2002 tyres, roll and
/// pitch) models and through sttrack's kinematic plant, dynamic plant with load transfer, and
/// dynamic plant with load transfer and Fiala tyres. Agreement over the 6 s, measured (bounds
/// asserted in brackets):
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
        let cr = commonroad(model, &["swing", "0.02"]);
        let p = &cr["params"];
        let states = cr["states"].as_array().unwrap();
        assert_eq!(states.len(), 601);
        let h = if transfer {
            p["h_cg"].as_f64().unwrap()
        } else {
            0.0
        };
        let accel = |t: f64| if t < 3.0 { 1.0 } else { -1.0 };
        let worst = agreement(&cr, &follow(p, kind, tyres, h, states, accel));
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
