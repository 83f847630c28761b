//! The seeded speed noise of a target and the limits it leaves for the clean profile.

use super::envelope::Grid;
use super::{PlanError, PlanSettings};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Relative speed error on the grid: value and first two station derivatives at each node.
struct NoiseField {
    eps: Vec<f64>,
    max_d1: f64,
    max_d2: f64,
}

/// Uniform cubic B-spline noise with control points `spacing` apart, zero (with its first two
/// derivatives) at both ends.
fn noise_field(
    n_nodes: usize,
    h: f64,
    length: f64,
    spacing: f64,
    amp: f64,
    seed: u64,
) -> NoiseField {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let segments = ((length / spacing).ceil() as usize).max(1);
    let spacing = length / segments as f64;
    // segment m uses control points m..m+3; points 0..=2 and the last three are zero
    let n_ctrl = segments + 3;
    let mut c = vec![0.0; n_ctrl];
    for (m, cm) in c.iter_mut().enumerate() {
        let draw = amp * (2.0 * rng.random::<f64>() - 1.0);
        if m >= 3 && m + 3 < n_ctrl {
            *cm = draw;
        }
    }
    let mut eps = Vec::with_capacity(n_nodes);
    let (mut max_d1, mut max_d2) = (0.0f64, 0.0f64);
    for i in 0..n_nodes {
        let s = (i as f64 * h).min(length);
        let x = s / spacing;
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let m = (x.floor() as usize).min(segments - 1);
        let u = x - m as f64;
        let (p0, p1, p2, p3) = (c[m], c[m + 1], c[m + 2], c[m + 3]);
        let u2 = u * u;
        let u3 = u2 * u;
        let val = ((1.0 - u).powi(3) * p0
            + (3.0 * u3 - 6.0 * u2 + 4.0) * p1
            + (-3.0 * u3 + 3.0 * u2 + 3.0 * u + 1.0) * p2
            + u3 * p3)
            / 6.0;
        let d1 = (-(1.0 - u).powi(2) * p0
            + (3.0 * u2 - 4.0 * u) * p1
            + (-3.0 * u2 + 2.0 * u + 1.0) * p2
            + u2 * p3)
            / (2.0 * spacing);
        let d2 = ((1.0 - u) * p0 + (3.0 * u - 2.0) * p1 + (1.0 - 3.0 * u) * p2 + u * p3)
            / (spacing * spacing);
        eps.push(val);
        max_d1 = max_d1.max(d1.abs());
        max_d2 = max_d2.max(d2.abs());
    }
    NoiseField {
        eps,
        max_d1,
        max_d2,
    }
}

/// The acceleration and jerk limits left for the clean profile once the noise's share is
/// taken, and the noise itself (relative speed error at every node).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Limits {
    /// Acceleration limit of the clean profile, m/s².
    pub a_acc: f64,
    /// Deceleration limit of the clean profile, m/s².
    pub a_dec: f64,
    /// Jerk limit of the clean profile, m/s³.
    pub jerk: Option<f64>,
    /// The larger of the two acceleration limits, m/s².
    pub big_a: f64,
    /// Relative speed error at every node, if the settings have noise.
    pub noise: Option<Vec<f64>>,
}

impl Limits {
    /// The settings' limits reduced by the noise's measured derivative bounds (so that the
    /// noisy profile's acceleration and jerk stay within the settings' limits); an error when
    /// the noise would need half or more of a limit.
    pub fn with_noise(settings: &PlanSettings, grid: &Grid) -> Result<Self, PlanError> {
        let vd = settings.desired_speed;
        let (mut a_acc, mut a_dec, mut jerk) =
            (settings.max_accel, settings.max_decel, settings.max_jerk);
        let noise = match settings.noise {
            Some(nz) if nz.amplitude > 0.0 => {
                let f = noise_field(
                    grid.n,
                    grid.h,
                    grid.length,
                    vd * nz.correlation_time_s,
                    nz.amplitude,
                    nz.seed,
                );
                let g = 1.0 + nz.amplitude;
                let extra_a = vd * vd * g * f.max_d1;
                let too_strong = |what, needed, limit| PlanError::NoiseTooStrong {
                    amplitude: nz.amplitude,
                    correlation_time_s: nz.correlation_time_s,
                    what,
                    needed,
                    limit,
                };
                let lim = settings.max_accel.min(settings.max_decel);
                if extra_a >= 0.5 * lim {
                    return Err(too_strong("acceleration", extra_a, lim));
                }
                a_acc = (settings.max_accel - extra_a) / (g * g);
                a_dec = (settings.max_decel - extra_a) / (g * g);
                if let Some(j) = settings.max_jerk {
                    let extra_j = vd
                        * g
                        * (4.0 * a_acc.max(a_dec) * g * f.max_d1
                            + vd * vd * (f.max_d1 * f.max_d1 + g * f.max_d2));
                    if extra_j >= 0.5 * j {
                        return Err(too_strong("jerk", extra_j, j));
                    }
                    jerk = Some((j - extra_j) / (g * g * g));
                }
                Some(f.eps)
            }
            _ => None,
        };
        Ok(Self {
            a_acc,
            a_dec,
            jerk,
            big_a: a_acc.max(a_dec),
            noise,
        })
    }
}
