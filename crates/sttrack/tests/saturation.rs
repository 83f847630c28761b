//! Saturation: low-speed hairpins where the steering sits at its rate limit, on every preset.

use sttrack::closed_loop::{RunStatus, SimSettings, run};
use sttrack::control::ControllerConfig;
use sttrack::judgement::{JudgementSettings, evaluate};
use sttrack::metrics::Summary;
use sttrack::planning::{PlanSettings, Sampling, plan};
use sttrack::road::{Alignment, ElementSpec};
use sttrack::vehicle::VehicleParams;

/// A hairpin: 80 m straight, a 180° arc of radius `r` entered and left without a transition
/// curve (a curvature step: the steering must swing by about L/r, 0.13–0.22 rad, which takes
/// the 0.4 rad/s steering of `bmw320i` a third to half a second), 80 m straight.
fn hairpin(r: f64) -> Alignment {
    Alignment::from_elements(
        0.0,
        0.0,
        0.0,
        0.0,
        &[
            ElementSpec::Line { length: 80.0 },
            ElementSpec::Arc {
                length: std::f64::consts::PI * r,
                curvature: 1.0 / r,
            },
            ElementSpec::Line { length: 80.0 },
        ],
    )
    .unwrap()
}

/// Drives the hairpin planned at 4 m/s² lateral (8.9 m/s at R = 20 m, 6.9 m/s at R = 12 m).
fn drive(road: &Alignment, p: &VehicleParams, cfg: &ControllerConfig) -> (RunStatus, Summary) {
    let ps = PlanSettings {
        desired_speed: 20.0,
        max_lateral_accel: Some(4.0),
        max_accel: 1.5,
        max_decel: 2.0,
        ..Default::default()
    };
    let tg = plan(road, &ps, Sampling::Time { dt: 0.01 }).unwrap();
    let r = run(&tg, road, p, cfg, &SimSettings::default()).unwrap();
    let act = r.trajectory(&tg).unwrap();
    let ev = evaluate(&tg, &act, &JudgementSettings::default());
    (r.status, Summary::from_deviations(&ev.deviations))
}

/// Every preset completes both hairpins with `paper` (anti-windup on: the command kept in the
/// actuator's linear band, the feedforward a ramp the rate limit can follow). Regression
/// detectors on max |Δn| and max |Δp|, +10 % over the values measured with this code:
///
/// | preset | R, m | max \|Δp\|, m | max \|Δn\|, m |
/// |---|---|---|---|
/// | default | 12 | 0.149 | 0.201 |
/// | default | 20 | 0.173 | 0.069 |
/// | bmw320i | 12 | 0.125 | 0.278 |
/// | bmw320i | 20 | 0.112 | 0.128 |
/// | lincoln-mkz | 12 | 0.125 | 0.286 |
/// | lincoln-mkz | 20 | 0.188 | 0.122 |
/// | ideal | 12 | 0.137 | 0.053 |
/// | ideal | 20 | 0.132 | 0.022 |
///
/// With `controller.steer_anti_windup = false` (the behaviour before) `bmw320i` and
/// `lincoln-mkz` diverge on both: the steering oscillates at its rate limit after the exit
/// and the oscillation grows (measured: beyond 5 m at 22–25 s).
#[test]
fn hairpins_complete_on_every_preset_with_the_rate_limit_active() {
    let table = [
        ("default", 12.0, 0.149, 0.201),
        ("default", 20.0, 0.173, 0.069),
        ("bmw320i", 12.0, 0.125, 0.278),
        ("bmw320i", 20.0, 0.112, 0.128),
        ("lincoln-mkz", 12.0, 0.125, 0.286),
        ("lincoln-mkz", 20.0, 0.188, 0.122),
        ("ideal", 12.0, 0.137, 0.053),
        ("ideal", 20.0, 0.132, 0.022),
    ];
    for (name, r, dp, dn) in table {
        let p = VehicleParams::preset(name).unwrap();
        let cfg = ControllerConfig::named("paper").unwrap();
        let (st, s) = drive(&hairpin(r), &p, &cfg);
        assert_eq!(st, RunStatus::Completed, "{name} R {r}");
        let (got_dp, got_dn) = (s.lead_lag.unwrap().max_abs, s.lateral.unwrap().max_abs);
        assert!(
            got_dp <= 1.1 * dp,
            "{name} R {r}: max |Δp| {got_dp} (recorded {dp})"
        );
        assert!(
            got_dn <= 1.1 * dn,
            "{name} R {r}: max |Δn| {got_dn} (recorded {dn})"
        );
        if name == "bmw320i" || name == "lincoln-mkz" {
            let mut old = cfg;
            old.steer_anti_windup = false;
            let (st, _) = drive(&hairpin(r), &p, &old);
            assert!(
                matches!(st, RunStatus::Diverged { .. }),
                "{name} R {r} without anti-windup: {st}"
            );
        }
    }
}
