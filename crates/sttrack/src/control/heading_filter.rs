//! Heading filter: smooths the measured yaw over a time constant, carried between fixes by
//! the measured yaw rate.
//!
//! A GNSS/INS heading carries an error that drifts over a correlation time (2 mrad over 0.5 s
//! for the `real-vehicle` profile). Fed straight to the LQR, it steers the car off the lane to
//! correct a heading error that is not there: on `highway100` with `real-vehicle` sensing the
//! heading noise alone gives 64–75 mm of lateral error, the 2 cm position noise alone 45–61 mm
//! (seeds 7–9). The filter is a complementary filter on the sequence of stamped measurements:
//! from one fix to the next the previous estimate is turned by the measured yaw rate
//! (trapezoidal rule, exact for a constant rate), then pulled towards the new fix by
//! `α = 1 − exp(−h / T)`. The estimate's error e_k = (1 − α) e_{k−1} + α n_k; for a
//! Gauss–Markov heading error of correlation time `T_c` its σ shrinks to about
//! `√(T_c / (T_c + T))` (0.22 for 0.5 s and T = 10 s).
//!
//! Position is passed through: carrying it between fixes needs the heading, whose residual
//! error times the speed integrates across the lane faster than the position noise averages
//! out (measured: a 2 s position filter doubled the cross-track error at 100 km/h). The yaw
//! rate is trusted over `T`, so a gyro bias `b` biases the heading by `b·T` (0.5 mrad for an
//! automotive 10 °/h gyro at 10 s).
//!
//! ```
//! use sttrack::control::HeadingFilter;
//! use sttrack::vehicle::Measured;
//! let m = |t: f64, yaw: f64| Measured { stamp_s: t, x: 0.0, y: 0.0, yaw, vx: 20.0, vy: 0.0, yaw_rate: 0.0, steer: 0.0 };
//! let mut f = HeadingFilter::new(10.0, 0.01);
//! f.filter(&m(0.0, 0.0));
//! // a 10 mrad jump passes by 1 − exp(−0.01/10) = 0.1 %
//! let out = f.filter(&m(0.01, 0.01));
//! assert!((out.yaw - 0.01 * (1.0 - (-0.001f64).exp())).abs() < 1e-15);
//! ```

use crate::angle::wrap_pi;
use crate::vehicle::Measured;

/// Complementary filter of the measured heading (see the module documentation).
#[derive(Debug, Clone)]
pub struct HeadingFilter {
    t_s: f64,
    dt: f64,
    /// Last estimated yaw (rad) and the raw measurement it came from.
    last: Option<(f64, Measured)>,
}

impl HeadingFilter {
    /// A filter with time constant `t_s` (s; 0 = pass measurements through) for a controller
    /// of period `dt` (s; the spacing assumed between unstamped measurements).
    pub fn new(t_s: f64, dt: f64) -> Self {
        Self {
            t_s,
            dt,
            last: None,
        }
    }

    /// `m` with its yaw filtered. A measurement with the stamp of the last one (a fix held
    /// between arrivals) or an older one gets the last estimate unchanged.
    pub fn filter(&mut self, m: &Measured) -> Measured {
        if self.t_s <= 0.0 {
            return *m;
        }
        let Some((yaw, raw)) = self.last else {
            self.last = Some((m.yaw, *m));
            return *m;
        };
        let h = if m.stamp_s.is_finite() && raw.stamp_s.is_finite() {
            m.stamp_s - raw.stamp_s
        } else {
            self.dt
        };
        let yaw = if h > 0.0 {
            let turned = yaw + 0.5 * h * (raw.yaw_rate + m.yaw_rate);
            let alpha = 1.0 - (-h / self.t_s).exp();
            let est = turned + alpha * wrap_pi(m.yaw - turned);
            self.last = Some((est, *m));
            est
        } else {
            yaw
        };
        Measured { yaw, ..*m }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::{Localisation, LocalisationSettings, VehicleState};

    fn at(t: f64, yaw: f64, yaw_rate: f64) -> Measured {
        Measured {
            stamp_s: t,
            x: 0.0,
            y: 0.0,
            yaw,
            vx: 20.0,
            vy: 0.0,
            yaw_rate,
            steer: 0.0,
        }
    }

    /// On a noise-free turn at a constant 0.4 rad/s the trapezoidal rule is exact: the
    /// estimate stays on the fixes (to rounding) for 10 s, across the ±π wrap.
    #[test]
    fn follows_a_noise_free_turn() {
        let mut f = HeadingFilter::new(10.0, 0.01);
        for k in 0..=1000 {
            let t = crate::time::step_time(k, 0.01);
            let m = at(t, wrap_pi(0.4 * t), 0.4);
            let e = f.filter(&m);
            assert!(wrap_pi(e.yaw - m.yaw).abs() < 1e-12, "step {k}");
        }
    }

    /// A held fix (same stamp) changes nothing; a 10 mrad step decays as exp(−t/T): after
    /// 1 s at T = 2 s, 10·exp(−0.5) = 6.065 mrad remain.
    #[test]
    fn heading_step_decays_with_the_time_constant() {
        let mut f = HeadingFilter::new(2.0, 0.01);
        f.filter(&at(0.0, 0.0, 0.0));
        let mut last = 0.0;
        for k in 1..=100 {
            let t = crate::time::step_time(k, 0.01);
            let e = f.filter(&at(t, 0.01, 0.0));
            assert_eq!(f.filter(&at(t, 0.01, 0.0)), e, "held fix");
            last = e.yaw;
        }
        let left = 0.01 - last;
        assert!((left - 0.01 * (-0.5f64).exp()).abs() < 1e-12, "{left}");
    }

    /// The `real-vehicle` heading error (σ 2 mrad, AR(1) with φ = exp(−0.01/0.5) per 10 ms
    /// step) through the filter at T = 2 s (β = exp(−0.005), α = 1 − β): the recursion
    /// e_k = β e_{k−1} + α n_k has Var(e) = α²σ²(1 + βφ) / ((1 − β²)(1 − βφ)), σ_e = 0.4473σ
    /// (the continuous-time √(T_c/(T_c + T)) = 0.4472). 4·10⁵ steps hold N(1 − β) ≈ 2000
    /// effectively independent samples, so s/σ_e has σ ≈ √(1/4000) = 1.6 %: bound 6.4 %. The
    /// raw heading's s/σ is 1 within 4.5 % (the sensor's own test).
    #[test]
    fn filtered_heading_noise_has_the_closed_form_sigma() {
        let (t_c, t_f, dt, sigma) = (0.5f64, 2.0f64, 0.01f64, 0.002f64);
        let (phi, beta) = ((-dt / t_c).exp(), (-dt / t_f).exp());
        let alpha = 1.0 - beta;
        let want = sigma
            * (alpha * alpha * (1.0 + beta * phi) / ((1.0 - beta * beta) * (1.0 - beta * phi)))
                .sqrt();
        assert!((want / sigma - (t_c / (t_c + t_f)).sqrt()).abs() < 1e-3);
        let mut l = Localisation::new(LocalisationSettings::real_vehicle(), dt, 21);
        let mut f = HeadingFilter::new(t_f, dt);
        let (mut s2, mut n) = (0.0, 0.0);
        for k in 0..401_000usize {
            let t = crate::time::step_time(k, dt);
            let e = f.filter(&l.measure(t, &VehicleState::default()));
            if k >= 1000 {
                s2 += e.yaw * e.yaw;
                n += 1.0;
            }
        }
        let s = (s2 / n).sqrt();
        assert!((s / want - 1.0).abs() < 0.064, "σ {s} vs {want}");
    }
}
