//! Localisation as a controller sees it: seeded noise and latency.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use super::VehicleState;

/// Localisation error model. All zero (the default) means perfect, immediate localisation.
///
/// Noise is a first-order Gauss–Markov process per channel (white when
/// `correlation_time_s` is 0): GNSS/INS errors drift slowly rather than jump every step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct LocalisationSettings {
    /// Standard deviation of the position error per axis, m.
    pub position_sigma_m: f64,
    /// Standard deviation of the yaw error, rad.
    pub heading_sigma_rad: f64,
    /// Standard deviation of the speed error, m/s.
    pub speed_sigma_mps: f64,
    /// Correlation time of the errors, s (0 = white noise).
    pub correlation_time_s: f64,
    /// Age of the measurement the controller receives, s (rounded to whole control periods).
    pub latency_s: f64,
    /// Output rate of the localisation, Hz: a new fix every `1 / rate_hz` s (rounded to whole
    /// control periods), held by the controller until the next one arrives. Default 0: a fix
    /// every control step. GNSS receivers without inertial aiding give 1–20 Hz; at most one
    /// fix per control step (`rate_hz ≤ 1 / simulation.dt_s`).
    pub rate_hz: f64,
    /// Extra latency of each fix, s: uniform in [0, `latency_jitter_s`] (whole control periods,
    /// seeded), on top of `latency_s`. Default 0. A fix that arrives after a newer one is
    /// dropped, as a consumer of a receiver's messages drops stale ones.
    pub latency_jitter_s: f64,
    /// Constant bias of the measured yaw rate, rad/s. Default 0 (an exact gyro). An
    /// automotive MEMS gyro drifts by 1–10 °/h (4.8·10⁻⁶–4.8·10⁻⁵ rad/s) after its start-up
    /// calibration; a filter that carries the heading over `T` by the yaw rate turns it into a
    /// heading bias of about `b·T` (see `controller.heading_filter_s`).
    pub yaw_rate_bias_radps: f64,
}

impl Default for LocalisationSettings {
    fn default() -> Self {
        Self {
            position_sigma_m: 0.0,
            heading_sigma_rad: 0.0,
            speed_sigma_mps: 0.0,
            correlation_time_s: 0.0,
            latency_s: 0.0,
            rate_hz: 0.0,
            latency_jitter_s: 0.0,
            yaw_rate_bias_radps: 0.0,
        }
    }
}

impl LocalisationSettings {
    /// The `real-vehicle` profile, emulating the paper's test-field car: RTK-grade GNSS/INS
    /// (2 cm position, 2 mrad heading, 0.05 m/s speed, correlated over 0.5 s) delivered 50 ms
    /// late.
    pub fn real_vehicle() -> Self {
        Self {
            position_sigma_m: 0.02,
            heading_sigma_rad: 0.002,
            speed_sigma_mps: 0.05,
            correlation_time_s: 0.5,
            latency_s: 0.05,
            rate_hz: 0.0,
            latency_jitter_s: 0.0,
            yaw_rate_bias_radps: 0.0,
        }
    }

    /// `true` when the settings change nothing.
    pub fn is_perfect(&self) -> bool {
        *self == Self::default()
    }
}

/// A measured vehicle state (what the controller uses).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measured {
    /// Time stamp: the time of the state this measurement describes, s (target time base;
    /// earlier than the control time by the localisation latency). `NaN` = unstamped: the
    /// controller then assumes its nominal latency.
    pub stamp_s: f64,
    /// East, m.
    pub x: f64,
    /// North, m.
    pub y: f64,
    /// Yaw, rad.
    pub yaw: f64,
    /// Forward speed, m/s.
    pub vx: f64,
    /// Lateral speed, m/s.
    pub vy: f64,
    /// Yaw rate, rad/s.
    pub yaw_rate: f64,
    /// Actual steering angle, rad.
    pub steer: f64,
}

impl Measured {
    /// The exact measurement of `state`, stamped `stamp_s` (s).
    pub fn from_state(stamp_s: f64, state: &VehicleState) -> Self {
        Self {
            stamp_s,
            x: state.x,
            y: state.y,
            yaw: state.yaw,
            vx: state.vx,
            vy: state.vy,
            yaw_rate: state.yaw_rate,
            steer: state.steer,
        }
    }
}

/// One fix: the true state at its epoch, waiting to arrive.
#[derive(Debug, Clone, Copy)]
struct Fix {
    /// Control step of the epoch.
    epoch: usize,
    /// Time of the epoch, s.
    t: f64,
    /// Control step at which the fix reaches the controller.
    arrives: usize,
    state: VehicleState,
}

/// Seeded localisation filter: feed it the true state each control step, get the measurement.
///
/// A fix of the true state is taken every `rate_hz` period (every step by default) and reaches
/// the controller `latency_s` plus a uniform jitter later. Each step the controller gets the
/// newest fix that has arrived, with the localisation error of the moment it arrived; between
/// arrivals it keeps the last one, stamp and error included. Until the first fix arrives it
/// gets the first epoch's state at the fix rate (a receiver reporting its start-up position).
/// The error is a Gauss–Markov process in time, advanced from one output to the next by
/// φ = exp(−Δt / `correlation_time_s`), so its σ does not depend on the rate.
#[derive(Debug, Clone)]
pub struct Localisation {
    s: LocalisationSettings,
    rng: ChaCha8Rng,
    err: [f64; 4],
    /// Fixes taken and not yet arrived, in epoch order (until one arrives, the first is the
    /// first epoch's).
    pending: std::collections::VecDeque<Fix>,
    /// Last output and the epoch of its fix (`None` during start-up).
    held: Option<(Measured, Option<usize>)>,
    /// One more than the step of the last output (0 before the first): the error process
    /// starts at 0 one step before step 0.
    after_output: usize,
    step: usize,
    lag_steps: usize,
    jitter_steps: usize,
    period_steps: usize,
    dt: f64,
}

/// Whole control periods of `d` seconds at period `dt` (negative: 0).
fn whole_steps(d: f64, dt: f64) -> usize {
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let n = (d / dt).round().max(0.0) as usize;
    n
}

impl Localisation {
    /// A filter for control period `dt` seeded with `seed` (ChaCha8).
    pub fn new(settings: LocalisationSettings, dt: f64, seed: u64) -> Self {
        let lag_steps = whole_steps(settings.latency_s, dt);
        let period_steps = if settings.rate_hz > 0.0 {
            whole_steps(1.0 / settings.rate_hz, dt).max(1)
        } else {
            1
        };
        Self {
            s: settings,
            rng: ChaCha8Rng::seed_from_u64(seed),
            err: [0.0; 4],
            pending: std::collections::VecDeque::with_capacity(lag_steps / period_steps + 2),
            held: None,
            after_output: 0,
            step: 0,
            lag_steps,
            jitter_steps: whole_steps(settings.latency_jitter_s, dt),
            period_steps,
            dt,
        }
    }

    /// The measurement of this step (control time `t`, s; one call per control step) given the
    /// true state: the newest fix that has arrived, with noise, stamped with its epoch's time.
    pub fn measure(&mut self, t: f64, truth: &VehicleState) -> Measured {
        let k = self.step;
        self.step += 1;
        if k.is_multiple_of(self.period_steps) {
            let extra = if self.jitter_steps > 0 {
                self.rng.random_range(0..=self.jitter_steps)
            } else {
                0
            };
            let fix = Fix {
                epoch: k,
                t,
                arrives: k + self.lag_steps + extra,
                state: *truth,
            };
            self.pending.push_back(fix);
        }
        // before any fix has arrived (held epoch `None`), the oldest pending one is the first
        let start_up = self.pending.front().copied();
        let mut newest: Option<Fix> = None;
        self.pending.retain(|f| {
            if f.arrives > k {
                return true;
            }
            if newest.is_none_or(|n| f.epoch > n.epoch) {
                newest = Some(*f);
            }
            false
        });
        let held_epoch = self.held.and_then(|(_, e)| e);
        let out = match newest {
            Some(f) if held_epoch.is_none_or(|e| f.epoch > e) => Some((f, Some(f.epoch))),
            _ if held_epoch.is_none() && k.is_multiple_of(self.period_steps) => {
                start_up.map(|f| (f, None))
            }
            _ => None,
        };
        match (out, self.held) {
            (Some((fix, epoch)), _) => {
                let m = self.output(k, &fix);
                self.held = Some((m, epoch));
                m
            }
            (None, Some((m, _))) => m,
            (None, None) => self.output(
                k,
                &Fix {
                    epoch: k,
                    t,
                    arrives: k,
                    state: *truth,
                },
            ),
        }
    }

    /// `fix` as the controller receives it at step `k`: the error process advanced to `k`.
    fn output(&mut self, k: usize, fix: &Fix) -> Measured {
        let sig = [
            self.s.position_sigma_m,
            self.s.position_sigma_m,
            self.s.heading_sigma_rad,
            self.s.speed_sigma_mps,
        ];
        #[allow(clippy::cast_precision_loss)]
        let elapsed = (k + 1 - self.after_output) as f64 * self.dt;
        self.after_output = k + 1;
        let phi = if self.s.correlation_time_s > 0.0 {
            (-elapsed / self.s.correlation_time_s).exp()
        } else {
            0.0
        };
        let drive = (1.0 - phi * phi).sqrt();
        for (e, sg) in self.err.iter_mut().zip(sig) {
            if sg > 0.0 {
                let n: f64 = Normal::new(0.0, sg).map_or(0.0, |d| d.sample(&mut self.rng));
                *e = phi * *e + drive * n;
            }
        }
        let m = Measured::from_state(fix.t, &fix.state);
        Measured {
            x: m.x + self.err[0],
            y: m.y + self.err[1],
            yaw: m.yaw + self.err[2],
            vx: (m.vx + self.err[3]).max(0.0),
            yaw_rate: m.yaw_rate + self.s.yaw_rate_bias_radps,
            ..m
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perfect_is_identity_and_noise_is_seeded() {
        let truth = VehicleState {
            x: 1.0,
            y: 2.0,
            yaw: 0.3,
            vx: 5.0,
            ..Default::default()
        };
        let mut l = Localisation::new(LocalisationSettings::default(), 0.01, 1);
        let m = l.measure(0.0, &truth);
        assert_eq!((m.x, m.y, m.yaw, m.vx), (1.0, 2.0, 0.3, 5.0));
        let run = |seed, n| {
            let mut l = Localisation::new(LocalisationSettings::real_vehicle(), 0.01, seed);
            (0..n)
                .map(|_| {
                    let m = l.measure(0.0, &truth);
                    [m.x - 1.0, m.y - 2.0, m.yaw - 0.3, m.vx - 5.0]
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(run(7, 2000), run(7, 2000));
        assert_ne!(run(7, 2000), run(8, 2000));
    }

    /// The noise has the configured σ and correlation time, checked statistically.
    ///
    /// Each channel is a first-order Gauss–Markov (AR(1)) sequence with φ = exp(−dt/T_c) =
    /// exp(−0.01/0.5) = 0.980 199 at dt = 0.01 s, started at 0. For N samples the variance
    /// estimate s² = Σe²/N of an AR(1) process has Var(s²) ≈ 2σ⁴/N_eff with the effective
    /// sample count N_eff = N(1 − φ²)/(1 + φ²) = 0.019 998·N; with N = 200 000, N_eff ≈ 4000,
    /// so s/σ has standard deviation √(1/(2 N_eff)) = 1.12 %. The process starts at 0, so
    /// E[s²] = σ²(1 − Σφ^{2k}/N) = σ²(1 − 1/(N(1 − φ²))) = σ²·(1 − 1.3e-4): negligible.
    /// Bound: 4 standard deviations, |s/σ − 1| < 4.5 % (two-sided p ≈ 6e-5 per channel; the
    /// seed is fixed, so the test is deterministic — this says the bound is not tuned to it).
    ///
    /// The lag-k autocorrelation at k = 50 (0.5 s = T_c) must be φ^k = e⁻¹ = 0.368: by
    /// Bartlett's formula for AR(1) its estimate has variance ≈ (1/N)[(1 + φ²)(1 − φ^{2k})/(1 −
    /// φ²) − 2kφ^{2k}] = 29.7/N, standard deviation 0.012 → bound ±0.049 (4σ). Channels are
    /// independent: the x–y correlation coefficient of two independent AR(1) sequences has
    /// variance ≈ (1/N)(1 + φ²)/(1 − φ²) = 50/N, standard deviation 0.016 → |ρ_xy| < 0.064.
    #[test]
    fn noise_sigma_and_correlation_time_within_their_confidence_intervals() {
        let truth = VehicleState {
            x: 1.0,
            y: 2.0,
            yaw: 0.3,
            vx: 5.0,
            ..Default::default()
        };
        let set = LocalisationSettings::real_vehicle();
        let n = 200_000;
        let mut l = Localisation::new(set, 0.01, 7);
        let e: Vec<[f64; 4]> = (0..n)
            .map(|_| {
                let m = l.measure(0.0, &truth);
                [m.x - 1.0, m.y - 2.0, m.yaw - 0.3, m.vx - 5.0]
            })
            .collect();
        #[allow(clippy::cast_precision_loss)]
        let nf = n as f64;
        let sigmas = [
            set.position_sigma_m,
            set.position_sigma_m,
            set.heading_sigma_rad,
            set.speed_sigma_mps,
        ];
        for (c, sigma) in sigmas.into_iter().enumerate() {
            let s = (e.iter().map(|v| v[c] * v[c]).sum::<f64>() / nf).sqrt();
            assert!(
                (s / sigma - 1.0).abs() < 0.045,
                "channel {c}: s = {s}, σ = {sigma}"
            );
            let lag = 50;
            let r50 = e.windows(lag + 1).map(|w| w[0][c] * w[lag][c]).sum::<f64>()
                / (nf - 50.0)
                / (s * s);
            assert!(
                (r50 - (-1.0f64).exp()).abs() < 0.049,
                "channel {c}: lag-0.5 s autocorrelation {r50}"
            );
        }
        let sx = (e.iter().map(|v| v[0] * v[0]).sum::<f64>() / nf).sqrt();
        let sy = (e.iter().map(|v| v[1] * v[1]).sum::<f64>() / nf).sqrt();
        let rxy = e.iter().map(|v| v[0] * v[1]).sum::<f64>() / nf / (sx * sy);
        assert!(rxy.abs() < 0.064, "x–y correlation {rxy}");
    }

    #[test]
    fn latency_delays_by_whole_steps() {
        let s = LocalisationSettings {
            latency_s: 0.05,
            ..Default::default()
        };
        let mut l = Localisation::new(s, 0.01, 0);
        let xs: Vec<f64> = (0..10u32)
            .map(|k| {
                let i = usize::try_from(k).unwrap();
                let t = crate::time::step_time(i, 0.01);
                let m = l.measure(
                    t,
                    &VehicleState {
                        x: f64::from(k),
                        ..Default::default()
                    },
                );
                // stamped with the time of the state it describes
                assert_eq!(m.stamp_s, crate::time::step_time(i.saturating_sub(5), 0.01));
                m.x
            })
            .collect();
        assert_eq!(xs[9], 4.0);
        assert_eq!(xs[2], 0.0);
    }

    fn ramp(k: usize) -> VehicleState {
        VehicleState {
            x: f64::from(u32::try_from(k).unwrap()),
            ..Default::default()
        }
    }

    /// 10 Hz fixes 50 ms late at dt = 0.01 s, worked by hand: fixes are taken at steps 0, 10,
    /// 20, … and arrive at 5, 15, 25, …; before step 5 the controller has the first epoch's
    /// state (x = 0, stamp 0). So at step k ≥ 5 it holds the fix of step 10·⌊(k − 5)/10⌋,
    /// stamped with that step's time, with the noise it arrived with unchanged until the next.
    #[test]
    fn ten_hertz_fixes_are_held_between_arrivals() {
        let s = LocalisationSettings {
            rate_hz: 10.0,
            ..LocalisationSettings::real_vehicle()
        };
        let mut l = Localisation::new(s, 0.01, 3);
        let ms: Vec<Measured> = (0..60)
            .map(|k| l.measure(crate::time::step_time(k, 0.01), &ramp(k)))
            .collect();
        for (k, m) in ms.iter().enumerate() {
            let epoch = if k < 5 { 0 } else { 10 * ((k - 5) / 10) };
            assert_eq!(m.stamp_s, crate::time::step_time(epoch, 0.01), "step {k}");
            // the 2 cm noise cannot carry a measurement to the next metre
            assert!((m.x - ramp(epoch).x).abs() < 0.2, "step {k}: x {}", m.x);
            let arrival = k >= 5 && (k - 5) % 10 == 0;
            if !arrival && k > 0 {
                assert_eq!(*m, ms[k - 1], "step {k} must hold step {}", k - 1);
            } else if k >= 5 {
                assert_ne!(m.x, ms[k - 1].x, "step {k} is an arrival");
            }
        }
    }

    /// Jitter: a fix every step, 20 ms late plus J steps, J uniform on {0, …, 4}, stale
    /// arrivals dropped. At step k the controller holds the newest epoch e with e + 2 + J_e ≤ k,
    /// so its extra age A = k − 2 − e exceeds a exactly when none of the epochs k − 2 − i,
    /// i = 0…a, has arrived: P(A > a) = Π_{i≤a} P(J > i) = Π_{i≤a} (4 − i)/5. Hence
    /// P(A ≤ a) = 0.2, 0.52, 0.808, 0.9616, 1 for a = 0…4, and E[A] = 0.8 + 0.48 + 0.192 +
    /// 0.0384 = 1.5104 steps. Over 10⁵ steps (neighbouring steps share epochs, effectively
    /// ~3·10⁴ independent samples, σ of a share ≤ 0.003) the shares must agree to 0.015 and
    /// the mean to 0.03 steps; stamps never go back.
    #[test]
    fn jittered_ages_follow_the_closed_form() {
        let s = LocalisationSettings {
            latency_s: 0.02,
            latency_jitter_s: 0.04,
            ..Default::default()
        };
        let mut l = Localisation::new(s, 0.01, 11);
        let n = 100_000;
        let mut counts = [0usize; 6];
        let mut last = -1.0;
        for k in 0..n + 10 {
            let m = l.measure(crate::time::step_time(k, 0.01), &ramp(k));
            assert!(m.stamp_s >= last, "step {k}: stamp went back");
            last = m.stamp_s;
            if k >= 10 {
                #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
                let e = m.x as usize;
                assert_eq!(m.stamp_s, crate::time::step_time(e, 0.01));
                counts[(k - 2 - e).min(5)] += 1;
            }
        }
        assert_eq!(counts[5], 0, "an extra age over 4 steps");
        #[allow(clippy::cast_precision_loss)]
        let share = |c: usize| c as f64 / n as f64;
        let expected = [0.2, 0.52, 0.808, 0.9616, 1.0];
        let mut cum = 0;
        let mut mean = 0.0;
        for (a, p) in expected.into_iter().enumerate() {
            cum += counts[a];
            #[allow(clippy::cast_precision_loss)]
            let af = a as f64;
            mean += af * share(counts[a]);
            assert!(
                (share(cum) - p).abs() < 0.015,
                "P(A ≤ {a}) = {}",
                share(cum)
            );
        }
        assert!((mean - 1.5104).abs() < 0.03, "mean extra age {mean}");
    }

    /// The error's σ does not depend on the rate: at 10 Hz, T_c = 0.5 s, consecutive outputs
    /// are φ = exp(−0.1/0.5) = 0.8187 correlated. 2·10⁴ fixes (N_eff = N(1 − φ²)/(1 + φ²) ≈
    /// 4000): |s/σ − 1| < 4.5 % (4σ), and the lag-one correlation, whose estimate has σ ≈
    /// √((1 − φ²)/N) = 0.004, within ±0.02 of φ.
    #[test]
    fn ten_hertz_noise_keeps_sigma_and_correlation_time() {
        let s = LocalisationSettings {
            rate_hz: 10.0,
            latency_s: 0.0,
            ..LocalisationSettings::real_vehicle()
        };
        let mut l = Localisation::new(s, 0.01, 5);
        let e: Vec<f64> = (0..200_000)
            .filter_map(|k| {
                let m = l.measure(crate::time::step_time(k, 0.01), &VehicleState::default());
                (k % 10 == 0).then_some(m.x)
            })
            .collect();
        #[allow(clippy::cast_precision_loss)]
        let nf = e.len() as f64;
        let s2 = e.iter().map(|v| v * v).sum::<f64>() / nf;
        assert!((s2.sqrt() / 0.02 - 1.0).abs() < 0.045, "σ {}", s2.sqrt());
        let r1 = e.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / (nf - 1.0) / s2;
        assert!(
            (r1 - (-0.2f64).exp()).abs() < 0.02,
            "lag-one correlation {r1}"
        );
    }
}
