//! The LQR gains match independent reference gains (scipy `solve_discrete_are` with an
//! `expm` zero-order hold, `tests/reference/lqr_gains.py`, which documents how the committed
//! JSON was produced) to 1e-6, and every DARE solution's relative residual is below 1e-9.

use sttrack::control::lqr::{LqrSettings, design4, design5};
use sttrack::vehicle::VehicleParams;

fn reference() -> serde_json::Value {
    serde_json::from_str(include_str!("reference/lqr_gains.json")).unwrap()
}

fn numbers(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// `a` within 1e-6 of `b`, relative to `max(|b|, 1)` (absolute below 1).
fn assert_close(a: &[f64], b: &[f64], what: &str, case: &serde_json::Value) {
    assert_eq!(a.len(), b.len(), "{what} at {case}");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= 1e-6 * y.abs().max(1.0),
            "{what}[{i}]: {x} vs scipy {y} at {case}"
        );
    }
}

#[test]
fn gains_match_scipy_reference() {
    let json = reference();
    let cases = json["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 40);
    let s = LqrSettings::default();
    assert_eq!(json["r"].as_f64().unwrap(), s.r);
    for c in cases {
        let p = VehicleParams::preset(c["vehicle"].as_str().unwrap()).unwrap();
        let (dt, v) = (c["dt"].as_f64().unwrap(), c["v"].as_f64().unwrap());
        let k_ref = numbers(&c["k"]);
        let (k, residual): (Vec<f64>, f64) = if c["actuator_state"].as_bool().unwrap() {
            let d = design5(&p, v, dt, &s).unwrap();
            (d.k.iter().copied().collect(), d.dare.residual)
        } else {
            let d = design4(&p, v, dt, &s).unwrap();
            (d.k.iter().copied().collect(), d.dare.residual)
        };
        assert!(residual < 1e-9, "residual {residual:e} at {c}");
        assert_close(&k, &k_ref, "k", c);
    }
}

/// The 5-state (steering-lag-augmented) design the controller uses by default, for every
/// preset (including `ideal`, whose 10 ms lag makes Φ's last row nearly zero at 0.1 s), the
/// four control periods, speeds 1–45 m/s and q_steer ∈ {0, 1}: the ZOH model Φ, Γ (scipy
/// `expm` of the Van Loan block), the gain K (scipy `solve_discrete_are`) and the closed-loop
/// spectral radius of Φ − ΓK (numpy `eigvals`), all to 1e-6.
#[test]
fn actuator_state_designs_match_scipy_for_every_preset_period_and_speed() {
    let json = reference();
    let cases = json["actuator_cases"].as_array().unwrap();
    assert_eq!(cases.len(), 4 * 4 * 6 * 2);
    let mut presets = std::collections::BTreeSet::new();
    for c in cases {
        let name = c["vehicle"].as_str().unwrap();
        presets.insert(name.to_string());
        let p = VehicleParams::preset(name).unwrap();
        let (dt, v) = (c["dt"].as_f64().unwrap(), c["v"].as_f64().unwrap());
        let s = LqrSettings {
            q_steer: c["q_steer"].as_f64().unwrap(),
            ..LqrSettings::default()
        };
        assert!(s.actuator_state);
        let d = design5(&p, v, dt, &s).unwrap();
        assert!(
            d.dare.residual < 1e-9,
            "residual {:e} at {c}",
            d.dare.residual
        );
        // nalgebra is column-major; the reference is row-major
        let phi: Vec<f64> = (0..5)
            .flat_map(|i| (0..5).map(move |j| (i, j)))
            .map(|(i, j)| d.model.phi[(i, j)])
            .collect();
        let gamma: Vec<f64> = d.model.gamma.iter().copied().collect();
        assert_close(&phi, &numbers(&c["phi"]), "phi", c);
        assert_close(&gamma, &numbers(&c["gamma"]), "gamma", c);
        let k: Vec<f64> = d.k.iter().copied().collect();
        assert_close(&k, &numbers(&c["k"]), "k", c);
        assert_close(
            &[d.closed_loop_radius],
            &[c["closed_loop_radius"].as_f64().unwrap()],
            "closed-loop spectral radius",
            c,
        );
    }
    let expected: std::collections::BTreeSet<String> = sttrack::vehicle::PRESET_NAMES
        .iter()
        .map(|s| s.to_string())
        .collect();
    assert_eq!(presets, expected, "every preset has reference cases");
}
