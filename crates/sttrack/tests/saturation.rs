//! Saturation: low-speed hairpins where the steering sits at its rate limit, on every preset.

use sttrack::closed_loop::{DivergenceCause, RunStatus, SimSettings, run};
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

/// Saturating tyres: every preset on Fiala tyres with load transfer (centre of gravity 0.55 m)
/// on a wet road (μ = 0.5, limit 4.90 m/s²) follows both hairpins planned at 4 m/s² lateral
/// (82 % of the limit) within 0.35 m of the lane centre (a 1.8 m car in a 3.5 m lane has 0.85
/// m each side). Measured max |Δn|, m (linear tyres in brackets, from the table above):
/// default 0.243 (0.201) / 0.184 (0.069), bmw320i 0.281 (0.278) / 0.162 (0.128), lincoln-mkz
/// 0.310 (0.286) / 0.190 (0.122), ideal 0.138 (0.053) / 0.121 (0.022) at R 12 / 20 m: at 82 %
/// of the limit a Fiala axle needs 1.6 times the slip the linear tyre the controller believes
/// in needs, so it steers short. On μ = 0.3 (2.94 m/s²) the same target asks more than the
/// tyres have: the smallest circle at 8.9 m/s is v²/(μg) = 26.7 m against the 20 m hairpin,
/// so the car slides out to the right until the run stops at the 5 m bound (measured
/// 14.7–15.2 s).
#[test]
fn fiala_tyres_follow_a_target_within_their_grip_and_run_wide_beyond_it() {
    use sttrack::vehicle::TyreModel;
    let table = [
        ("default", 12.0, 0.201),
        ("default", 20.0, 0.069),
        ("bmw320i", 12.0, 0.278),
        ("bmw320i", 20.0, 0.128),
        ("lincoln-mkz", 12.0, 0.286),
        ("lincoln-mkz", 20.0, 0.122),
        ("ideal", 12.0, 0.053),
        ("ideal", 20.0, 0.022),
    ];
    let cfg = ControllerConfig::named("paper").unwrap();
    for (name, r, dn_linear) in table {
        let wet = |mu: f64| VehicleParams {
            tyre_model: TyreModel::Fiala,
            friction_mu: mu,
            cg_height_m: 0.55,
            ..VehicleParams::preset(name).unwrap()
        };
        let (st, s) = drive(&hairpin(r), &wet(0.5), &cfg);
        let dn = s.lateral.unwrap().max_abs;
        eprintln!("{name} R {r} μ 0.5: {st} max |Δn| {dn:.3} m (linear {dn_linear})");
        assert_eq!(st, RunStatus::Completed, "{name} R {r}");
        assert!(dn <= 0.35, "{name} R {r}: {dn}");
        if r == 20.0 {
            let (st, s) = drive(&hairpin(r), &wet(0.3), &cfg);
            let dn = s.lateral.map_or(f64::INFINITY, |l| l.max_abs);
            eprintln!("{name} R {r} μ 0.3: {st} max |Δn| {dn:.3} m");
            // it slides out of the left-hand hairpin: to the right, a negative lateral error
            assert!(
                matches!(
                    st,
                    RunStatus::Diverged {
                        cause: DivergenceCause::LateralError { value_m, .. },
                        ..
                    } if value_m < -5.0
                ),
                "{name} R {r} μ 0.3: {st}, {dn}"
            );
        }
    }
}
