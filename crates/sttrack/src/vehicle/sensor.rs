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
    history: std::collections::VecDeque<VehicleState>,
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

    /// The measurement of this step given the true state.
    pub fn measure(&mut self, truth: &VehicleState) -> Measured {
        self.history.push_back(*truth);
        while self.history.len() > self.lag_steps + 1 {
            self.history.pop_front();
        }
        let st = self.history.front().copied().unwrap_or(*truth);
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
        let m = l.measure(&truth);
        assert_eq!((m.x, m.y, m.yaw, m.vx), (1.0, 2.0, 0.3, 5.0));
        let run = |seed| {
            let mut l = Localisation::new(LocalisationSettings::real_vehicle(), 0.01, seed);
            (0..2000)
                .map(|_| l.measure(&truth).x - 1.0)
                .collect::<Vec<_>>()
        };
        assert_eq!(run(7), run(7));
        assert_ne!(run(7), run(8));
        let xs = run(7);
        let sd = (xs.iter().map(|e| e * e).sum::<f64>() / 2000.0).sqrt();
        assert!(sd > 0.008 && sd < 0.04, "{sd}");
    }

    #[test]
    fn latency_delays_by_whole_steps() {
        let s = LocalisationSettings {
            latency_s: 0.05,
            ..Default::default()
        };
        let mut l = Localisation::new(s, 0.01, 0);
        let xs: Vec<f64> = (0..10)
            .map(|k| {
                l.measure(&VehicleState {
                    x: f64::from(k),
                    ..Default::default()
                })
                .x
            })
            .collect();
        assert_eq!(xs[9], 4.0);
        assert_eq!(xs[2], 0.0);
    }
}
