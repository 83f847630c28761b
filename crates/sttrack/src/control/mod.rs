//! Controllers: LQR lateral (+ Stanley and pure-pursuit baselines), dual-PID longitudinal and
//! the lead–lag acceleration compensation (eq. 7 and the band guard), combined behind one [`Controller::step`].
//!
//! Every named configuration ([`ControllerConfig::named`]) runs through the same code path;
//! they differ only in settings:
//!
//! | name | lateral | longitudinal | compensation |
//! |---|---|---|---|
//! | `paper` | LQR | station PID → speed PID + accel feedforward | eq. 7 + band guard |
//! | `dual-pid` | LQR | station PID → speed PID + feedforward | off |
//! | `speed-pid` | LQR | speed PID + feedforward (Autoware-style, no station loop) | off |
//! | `speed-pid+comp` | LQR | speed PID + feedforward | eq. 7 + band guard |
//! | `stanley` | Stanley | as `paper` | as `paper` |
//! | `pure-pursuit` | pure pursuit | as `paper` | as `paper` |
//! | `mpc` | MPC (steering and acceleration together, [`mpc`]); `paper` as its fallback | | |

pub mod compensation;
mod config;
mod controller;
pub mod dare;
pub mod heading_filter;
pub mod lqr;
pub mod mpc;
pub mod pid;
pub mod predictor;

pub use config::{
    CONTROLLER_NAMES, ControlError, ControllerConfig, LateralKind, LongitudinalSettings,
    PurePursuitSettings, StanleySettings,
};
pub use controller::{ControlFaults, ControlInput, ControlTerms, Controller, steady_turn};
pub use heading_filter::HeadingFilter;

#[cfg(test)]
mod tests {
    use super::compensation::a_compensation;
    use super::dare::{DareOptions, Discrete, design};
    use super::pid::{Pid, PidGains};
    use nalgebra::{Matrix2, Matrix2x1};
    use proptest::prelude::*;

    proptest! {
        /// Eq. 7's structure without restating its formula: zero inside the band, opposing the
        /// error outside it, proportional to the excess beyond the band (doubling the excess
        /// doubles it), inversely proportional to T_ω² (doubling T_ω quarters it), odd in Δp.
        /// Together with one hand-worked value (the doc test: 1 m beyond the band at T_ω = 2 s
        /// → −2·1/4 = −0.5 m/s²) these fix eq. 7 completely; the closed-loop effect is checked
        /// against a hand-derived closed form in tests/closed_loop.rs.
        #[test]
        fn compensation_opposes_the_error_and_scales_with_excess_and_t_omega(dp in -20.0..20.0_f64, th in 0.0..2.0_f64, tw in 0.5..10.0_f64) {
            let a = a_compensation(dp, th, tw);
            if dp.abs() <= th {
                prop_assert_eq!(a, 0.0);
            } else {
                prop_assert!(a * dp < 0.0);
                let excess = dp - th * dp.signum();
                let a2 = a_compensation(dp + excess, th, tw);
                prop_assert!((a2 - 2.0 * a).abs() <= 1e-12 * a.abs().max(1.0));
                let a4 = a_compensation(dp, th, 2.0 * tw);
                prop_assert!((4.0 * a4 - a).abs() <= 1e-12 * a.abs().max(1.0));
                prop_assert_eq!(a_compensation(-dp, th, tw), -a);
            }
        }

        #[test]
        fn dare_on_random_controllable_pairs(a11 in -1.5..1.5_f64, a12 in -1.0..1.0_f64, a21 in -1.0..1.0_f64,
                                             a22 in -1.5..1.5_f64, b2 in 0.1..2.0_f64, r in 0.01..100.0_f64) {
            let a = Matrix2::new(a11, a12, a21, a22);
            let b = Matrix2x1::new(0.0, b2);
            // controllable iff a12 ≠ 0 (B = [0, b2])
            prop_assume!(a12.abs() > 0.05);
            let d = design(Discrete { phi: a, gamma: b }, Matrix2::identity(), r, &DareOptions::default()).unwrap();
            prop_assert!(d.dare.residual < 1e-9);
            prop_assert!(d.closed_loop_radius < 1.0);
        }

        #[test]
        fn pid_respects_limits(errors in proptest::collection::vec(-100.0..100.0_f64, 1..50)) {
            let g = PidGains { kp: 3.0, ki: 2.0, kd: 0.1, integral_limit: 0.5, output_limit: 2.0 };
            let mut pid = Pid::new(g);
            for e in errors {
                let t = pid.step(e, 0.01, 0);
                prop_assert!(t.out.abs() <= 2.0 && t.i.abs() <= 0.5);
            }
        }
    }
}
