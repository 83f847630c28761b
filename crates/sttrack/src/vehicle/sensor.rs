//! Localisation as a controller sees it: seeded noise and latency.

use rand::SeedableRng;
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
}

impl Default for LocalisationSettings {
    fn default() -> Self {
        Self {
            position_sigma_m: 0.0,
            heading_sigma_rad: 0.0,
            speed_sigma_mps: 0.0,
            correlation_time_s: 0.0,
            latency_s: 0.0,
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

/// Seeded localisation filter: feed it the true state each control step, get the measurement.
#[derive(Debug, Clone)]
pub struct Localisation {
    s: LocalisationSettings,
    rng: ChaCha8Rng,
    err: [f64; 4],
    history: std::collections::VecDeque<(f64, VehicleState)>,
    lag_steps: usize,
    dt: f64,
}

impl Localisation {
    /// A filter for control period `dt` seeded with `seed` (ChaCha8).
    pub fn new(settings: LocalisationSettings, dt: f64, seed: u64) -> Self {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let lag_steps = (settings.latency_s / dt).round().max(0.0) as usize;
        Self {
            s: settings,
            rng: ChaCha8Rng::seed_from_u64(seed),
            err: [0.0; 4],
            history: std::collections::VecDeque::with_capacity(lag_steps + 1),
            lag_steps,
            dt,
        }
    }

    /// The measurement of this step (control time `t`, s) given the true state: the state of
    /// `latency_s` ago (the oldest one held at the start of a run) with noise, stamped with
    /// its own time.
    pub fn measure(&mut self, t: f64, truth: &VehicleState) -> Measured {
        self.history.push_back((t, *truth));
        while self.history.len() > self.lag_steps + 1 {
            self.history.pop_front();
        }
        let (stamp_s, st) = self.history.front().copied().unwrap_or((t, *truth));
        let sig = [
            self.s.position_sigma_m,
            self.s.position_sigma_m,
            self.s.heading_sigma_rad,
            self.s.speed_sigma_mps,
        ];
        let phi = if self.s.correlation_time_s > 0.0 {
            (-self.dt / self.s.correlation_time_s).exp()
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
        Measured {
            stamp_s,
            x: st.x + self.err[0],
            y: st.y + self.err[1],
            yaw: st.yaw + self.err[2],
            vx: (st.vx + self.err[3]).max(0.0),
            vy: st.vy,
            yaw_rate: st.yaw_rate,
            steer: st.steer,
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
}
