//! The LQR gains match independent reference gains (scipy `solve_discrete_are` with an
//! `expm` zero-order hold, `tests/reference/lqr_gains.py`) to 1e-6, and every DARE solution's
//! relative residual is below 1e-9.

use sttrack::control::lqr::{LqrSettings, design4, design5};
use sttrack::vehicle::VehicleParams;

#[test]
fn gains_match_scipy_reference() {
    let text = include_str!("reference/lqr_gains.json");
    let json: serde_json::Value = serde_json::from_str(text).unwrap();
    let cases = json["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 40);
    let s = LqrSettings::default();
    assert_eq!(json["r"].as_f64().unwrap(), s.r);
    for c in cases {
        let p = VehicleParams::preset(c["vehicle"].as_str().unwrap()).unwrap();
        let (dt, v) = (c["dt"].as_f64().unwrap(), c["v"].as_f64().unwrap());
        let k_ref: Vec<f64> = c["k"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let (k, residual): (Vec<f64>, f64) = if c["actuator_state"].as_bool().unwrap() {
            let d = design5(&p, v, dt, &s).unwrap();
            (d.k.iter().copied().collect(), d.dare.residual)
        } else {
            let d = design4(&p, v, dt, &s).unwrap();
            (d.k.iter().copied().collect(), d.dare.residual)
        };
        assert!(residual < 1e-9, "residual {residual:e} at {c}");
        assert_eq!(k.len(), k_ref.len());
        for (a, b) in k.iter().zip(&k_ref) {
            assert!(
                (a - b).abs() <= 1e-6 * b.abs().max(1.0),
                "{a} vs {b} at {c}"
            );
        }
    }
}
