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
//! The position across the heading is filtered the same way
//! ([`HeadingFilter::with_position`], `controller.position_filter_s`): from one fix to the
//! next the estimate is carried by the measured velocity turned by the estimated headings
//! (trapezoidal rule), then pulled towards the new fix by `1 − exp(−h / T_p)`. The position noise shrinks like the heading's, and the
//! residual heading error `e_ψ` moves the estimate across the lane by about `v·e_ψ·T_p`, so
//! the position filter needs the heading filter: on `highway100` with `real-vehicle` sensing
//! (seeds 0–9) a 1 s position filter after the 10 s heading filter gave 0.035–0.075 m, after
//! a 30 s one 0.031–0.053 m, against 0.040–0.070 m with the 10 s heading filter alone. Along
//! the heading the fix is taken as it is (carried by the noisy speed the estimate drifts along
//! the lane more than the fixes do). The yaw rate is trusted over `T`, so a gyro bias `b`
//! biases the heading by `b·T`: 1.5 mrad for 10 °/h at 30 s, which the position filter turns
//! into 0.049–0.101 m (the same seeds; 0.041–0.078 m with the 10 s heading filter and no
//! position filter). The defaults assume a calibrated gyro (≤ 1 °/h: 0.032–0.058 m).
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

/// Complementary filter of the measured heading and, optionally, position (see the module
/// documentation).
#[derive(Debug, Clone)]
pub struct HeadingFilter {
    t_s: f64,
    /// Time constant of the position part, s (0 = position passed through).
    t_pos_s: f64,
    dt: f64,
    /// Last estimated yaw (rad), estimated position (m, m) and the raw measurement they came
    /// from.
    last: Option<(f64, (f64, f64), Measured)>,
}

impl HeadingFilter {
    /// A filter with time constant `t_s` (s; 0 = pass measurements through) for a controller
    /// of period `dt` (s; the spacing assumed between unstamped measurements).
    pub fn new(t_s: f64, dt: f64) -> Self {
        Self::with_position(t_s, 0.0, dt)
    }

    /// A filter of the heading over `t_s` and of the position across the heading over
    /// `t_pos_s` (s; 0 = pass the position through): from one fix to the next the position
    /// estimate is carried by the measured velocity turned by the estimated headings
    /// (trapezoidal rule), then pulled towards the new fix by `1 − exp(−h / t_pos_s)` across
    /// the heading; along it the estimate is the fix.
    pub fn with_position(t_s: f64, t_pos_s: f64, dt: f64) -> Self {
        Self {
            t_s,
            t_pos_s,
            dt,
            last: None,
        }
    }

    /// `m` with its yaw filtered. A measurement with the stamp of the last one (a fix held
    /// between arrivals) or an older one gets the last estimate unchanged.
    pub fn filter(&mut self, m: &Measured) -> Measured {
        if self.t_s <= 0.0 && self.t_pos_s <= 0.0 {
            return *m;
        }
        let Some((yaw, pos, raw)) = self.last else {
            self.last = Some((m.yaw, (m.x, m.y), *m));
            return *m;
        };
        let h = if m.stamp_s.is_finite() && raw.stamp_s.is_finite() {
            m.stamp_s - raw.stamp_s
        } else {
            self.dt
        };
        if h <= 0.0 {
            return Measured {
                yaw,
                x: pos.0,
                y: pos.1,
                ..*m
            };
        }
        let est_yaw = if self.t_s > 0.0 {
            let turned = yaw + 0.5 * h * (raw.yaw_rate + m.yaw_rate);
            turned + gain(h, self.t_s) * wrap_pi(m.yaw - turned)
        } else {
            m.yaw
        };
        let est_pos = if self.t_pos_s > 0.0 {
            let world = |yaw: f64, m: &Measured| {
                let (s, c) = yaw.sin_cos();
                (m.vx * c - m.vy * s, m.vx * s + m.vy * c)
            };
            let (a, b) = (world(yaw, &raw), world(est_yaw, m));
            let carried = (pos.0 + 0.5 * h * (a.0 + b.0), pos.1 + 0.5 * h * (a.1 + b.1));
            // across the heading the estimate takes the share g of the fix; along it, the fix
            // (carrying along the lane by the noisy speed would add more than it averages)
            let (s, c) = est_yaw.sin_cos();
            let across = -(m.x - carried.0) * s + (m.y - carried.1) * c;
            let keep = (1.0 - gain(h, self.t_pos_s)) * across;
            (m.x + keep * s, m.y - keep * c)
        } else {
            (m.x, m.y)
        };
        self.last = Some((est_yaw, est_pos, *m));
        Measured {
            yaw: est_yaw,
            x: est_pos.0,
            y: est_pos.1,
            ..*m
        }
    }
}

/// The share `1 − exp(−h/T)` of a fix `h` s after the last one that a filter of time constant
/// `T` takes.
fn gain(h: f64, t: f64) -> f64 {
    1.0 - (-h / t).exp()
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

    /// Noise-free straight driving at 20 m/s on heading 0.3 rad: the carried position is the
    /// next fix (trapezoidal rule, exact for a constant velocity), so the estimate stays on
    /// the fixes; a 0.1 m jump of the fixes to the left of the heading then decays as
    /// exp(−t/T_p) (0.1·exp(−0.5) left after 0.5 s at T_p = 1 s), one along the heading passes
    /// at once (the along-lane position is not filtered).
    #[test]
    fn position_follows_straight_driving_and_a_step_decays() {
        let (s, c) = 0.3f64.sin_cos();
        let fix = |k: usize, jump: (f64, f64)| {
            let t = crate::time::step_time(k, 0.01);
            Measured {
                x: 20.0 * t * c + jump.0,
                y: 20.0 * t * s + jump.1,
                ..at(t, 0.3, 0.0)
            }
        };
        for (jump, left_after) in [
            ((-0.1 * s, 0.1 * c), 0.1 * (-0.5f64).exp()),
            ((0.1 * c, 0.1 * s), 0.0),
        ] {
            let mut f = HeadingFilter::with_position(30.0, 1.0, 0.01);
            for k in 0..=100 {
                let e = f.filter(&fix(k, (0.0, 0.0)));
                let m = fix(k, (0.0, 0.0));
                assert!(
                    (e.x - m.x).abs() < 1e-9 && (e.y - m.y).abs() < 1e-9,
                    "step {k}"
                );
            }
            let mut last = fix(100, (0.0, 0.0));
            for k in 101..=150 {
                last = f.filter(&fix(k, jump));
            }
            let m = fix(150, jump);
            let (dx, dy) = (m.x - last.x, m.y - last.y);
            let left = (dx * dx + dy * dy).sqrt();
            assert!((left - left_after).abs() < 1e-9, "{jump:?}: {left}");
        }
    }

    /// The `real-vehicle` position error (σ 2 cm per axis, AR(1), T_c = 0.5 s) of a car at
    /// rest heading east (no speed noise, so nothing is carried) through the position filter
    /// at T_p = 1 s: across the heading (north) the recursion of
    /// `filtered_heading_noise_has_the_closed_form_sigma`, σ_e = 0.5774σ
    /// (√(T_c/(T_c + T_p)) = 0.5774); along it (east) the raw σ. 4·10⁵ steps hold about 4000
    /// independent samples: bound 6 %.
    #[test]
    fn filtered_position_noise_has_the_closed_form_sigma() {
        let (t_c, t_f, dt) = (0.5f64, 1.0f64, 0.01f64);
        let settings = LocalisationSettings {
            speed_sigma_mps: 0.0,
            latency_s: 0.0,
            ..LocalisationSettings::real_vehicle()
        };
        let sigma = settings.position_sigma_m;
        let (phi, beta) = ((-dt / t_c).exp(), (-dt / t_f).exp());
        let alpha = 1.0 - beta;
        let want = sigma
            * (alpha * alpha * (1.0 + beta * phi) / ((1.0 - beta * beta) * (1.0 - beta * phi)))
                .sqrt();
        assert!((want / sigma - (t_c / (t_c + t_f)).sqrt()).abs() < 2e-3);
        let mut l = Localisation::new(settings, dt, 5);
        let mut f = HeadingFilter::with_position(30.0, t_f, dt);
        let (mut north, mut east, mut n) = (0.0, 0.0, 0.0);
        for k in 0..401_000usize {
            let t = crate::time::step_time(k, dt);
            let e = f.filter(&l.measure(t, &VehicleState::default()));
            if k >= 1000 {
                north += e.y * e.y;
                east += e.x * e.x;
                n += 1.0;
            }
        }
        let (north, east) = ((north / n).sqrt(), (east / n).sqrt());
        assert!((north / want - 1.0).abs() < 0.06, "σ {north} vs {want}");
        assert!((east / sigma - 1.0).abs() < 0.06, "σ {east} vs {sigma}");
    }

    /// A gyro bias `b` with exact fixes: the heading estimate settles at the fixed point of
    /// e = β(e + b·h), e = b·h·β/(1 − β) ≈ b·T (0.0048 mrad/s · 30 s = 1.45 mrad for 10 °/h),
    /// the figure the module documentation gives. The bias comes from the localisation model.
    #[test]
    fn gyro_bias_settles_at_b_times_t() {
        let b = 10.0f64.to_radians() / 3600.0;
        let (t_f, dt) = (30.0f64, 0.01f64);
        let settings = LocalisationSettings {
            yaw_rate_bias_radps: b,
            ..LocalisationSettings::default()
        };
        let mut l = Localisation::new(settings, dt, 1);
        let mut f = HeadingFilter::new(t_f, dt);
        let mut e = 0.0;
        for k in 0..60_000usize {
            let m = l.measure(crate::time::step_time(k, dt), &VehicleState::default());
            assert_eq!(m.yaw_rate, b);
            e = f.filter(&m).yaw;
        }
        let beta = (-dt / t_f).exp();
        let want = b * dt * beta / (1.0 - beta);
        assert!((want - b * t_f).abs() < 1e-3 * want);
        // 600 s = 20 T: within exp(−20) of the fixed point
        assert!((e - want).abs() < 1e-8 * want.max(1.0), "{e} vs {want}");
        assert!((e - 1.454e-3).abs() < 1e-6, "{e}");
    }
}
