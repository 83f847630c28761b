//! Step 1 of planning: the station grid and the envelope of `u = v²/2` from the speed,
//! curvature and zone limits and the acceleration limits (forward and backward passes, the
//! deceleration start).

use super::noise::Limits;
use super::{DecelStart, PlanError, PlanSettings};
use crate::road::ReferencePath;

/// The uniform station grid of a profile: `n` nodes `s0, s0 + h, …, s0 + length` (the last node
/// exactly at the end).
#[derive(Debug, Clone, Copy)]
pub(super) struct Grid {
    /// First station, m.
    pub s0: f64,
    /// Length, m.
    pub length: f64,
    /// Node spacing, m.
    pub h: f64,
    /// Number of nodes (cells + 1).
    pub n: usize,
}

impl Grid {
    /// The grid of `length` from `s0` with the spacing nearest `step` from below that divides
    /// the length (at least one cell).
    pub fn new(s0: f64, length: f64, step: f64) -> Self {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let cells = ((length / step).ceil() as usize).max(1);
        Self {
            s0,
            length,
            h: length / cells as f64,
            n: cells + 1,
        }
    }

    /// Station of node `i`, m.
    pub fn station(&self, i: usize) -> f64 {
        if i + 1 == self.n {
            self.s0 + self.length
        } else {
            self.s0 + i as f64 * self.h
        }
    }

    /// Last station, m.
    pub fn end(&self) -> f64 {
        self.s0 + self.length
    }
}

/// `u` at every node from the desired speed, the lateral-acceleration limit (curvature taken
/// as the largest of the node and its neighbours) and the speed zones; a curve too tight for
/// the minimum curve speed is an error.
pub(super) fn speed_envelope(
    path: &impl ReferencePath,
    settings: &PlanSettings,
    grid: &Grid,
) -> Result<Vec<f64>, PlanError> {
    let n = grid.n;
    let mut kappa = Vec::with_capacity(n);
    for i in 0..n {
        let p = path.pose_at(grid.station(i));
        if !(p.x.is_finite() && p.y.is_finite() && p.curvature.is_finite()) {
            return Err(PlanError::NonFinitePath {
                station: grid.station(i),
            });
        }
        kappa.push(p.curvature.abs());
    }
    let vd = settings.desired_speed;
    let mut env = vec![0.5 * vd * vd; n];
    if let Some(alat) = settings.max_lateral_accel {
        let mut worst: Option<(usize, f64)> = None;
        for i in 0..n {
            let k = kappa[i]
                .max(kappa[i.saturating_sub(1)])
                .max(kappa[(i + 1).min(n - 1)]);
            if k > 0.0 {
                let u = 0.5 * alat / k;
                env[i] = env[i].min(u);
                if worst.is_none_or(|(_, w)| kappa[i] > w) {
                    worst = Some((i, kappa[i]));
                }
            }
        }
        if let Some((i, k)) = worst {
            let vmax = (alat / k).sqrt();
            if vmax < settings.min_curve_speed {
                return Err(PlanError::CurveTooTight {
                    station: grid.station(i),
                    radius: 1.0 / k,
                    max_speed: vmax,
                    min_speed: settings.min_curve_speed,
                });
            }
        }
    }
    for z in &settings.zones {
        let uz = 0.5 * z.max_speed * z.max_speed;
        for (i, e) in env.iter_mut().enumerate() {
            // a node limits both of its cells: cap it if either cell touches the zone
            let (a, b) = (
                grid.station(i.saturating_sub(1)),
                grid.station((i + 1).min(n - 1)),
            );
            if b >= z.from_station && a <= z.to_station {
                *e = e.min(uz);
            }
        }
    }
    Ok(env)
}

/// `env[i] ← min(env[i], env[i−1] + a·h)` from `env[0] ≤ u0`: the acceleration limit.
fn forward_pass(env: &mut [f64], u0: f64, a_acc: f64, h: f64) {
    env[0] = env[0].min(u0);
    for i in 1..env.len() {
        env[i] = env[i].min(env[i - 1] + a_acc * h);
    }
}

/// `env[i] ← min(env[i], env[i+1] + a·h)` backwards: the deceleration limit (look-ahead).
fn backward_pass(env: &mut [f64], a_dec: f64, h: f64) {
    for i in (0..env.len() - 1).rev() {
        env[i] = env[i].min(env[i + 1] + a_dec * h);
    }
}

/// The final deceleration from a fixed station: from the speed reached there without the end
/// constraint, a constant deceleration to the final speed at the end (capping `env` after it).
fn decel_from_station(
    env: &mut [f64],
    sd: f64,
    settings: &PlanSettings,
    grid: &Grid,
    a_dec: f64,
) -> Result<(), PlanError> {
    let (s0, end, h, n) = (grid.s0, grid.end(), grid.h, grid.n);
    if !(sd >= s0 && sd < end) {
        return Err(PlanError::DecelStartOutside {
            station: sd,
            start: s0,
            end,
        });
    }
    let (_, uf) = settings.end_energies();
    // speed at sd without the end constraint: backward pass without the final speed
    let mut free = env.to_vec();
    backward_pass(&mut free, a_dec, h);
    let x = (sd - s0) / h;
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let k = (x.floor() as usize).min(n - 2);
    let w = x - k as f64;
    let ud = free[k] * (1.0 - w) + free[k + 1] * w;
    let needed = (ud - uf) / (end - sd);
    if needed > a_dec * (1.0 + 1e-12) {
        return Err(PlanError::DecelTooStrong {
            station: sd,
            final_speed: settings.final_speed,
            needed: needed * settings.max_decel / a_dec,
            limit: settings.max_decel,
        });
    }
    for (i, e) in env.iter_mut().enumerate() {
        let s = grid.station(i);
        if s > sd {
            *e = e.min(ud - needed * (s - sd));
        }
    }
    Ok(())
}

/// The fastest acceleration-limited profile under `env` from the initial to the final speed:
/// forward pass from the initial speed, the deceleration start if fixed, backward pass from the
/// final speed. Unreachable initial or final speeds are errors.
pub(super) fn accel_envelope(
    mut env: Vec<f64>,
    settings: &PlanSettings,
    grid: &Grid,
    lim: &Limits,
) -> Result<Vec<f64>, PlanError> {
    let (h, n) = (grid.h, grid.n);
    let (u0, uf) = settings.end_energies();
    let too_high = |u: f64| PlanError::InitialSpeedTooHigh {
        initial_speed: settings.initial_speed,
        max_speed: (2.0 * u).sqrt(),
    };
    if u0 > env[0] * (1.0 + 1e-12) {
        return Err(too_high(env[0]));
    }
    forward_pass(&mut env, u0, lim.a_acc, h);
    if let DecelStart::Station(sd) = settings.decel_start {
        decel_from_station(&mut env, sd, settings, grid, lim.a_dec)?;
        forward_pass(&mut env, u0, lim.a_acc, h);
    }
    if env[n - 1] < uf * (1.0 - 1e-12) {
        return Err(PlanError::FinalSpeedUnreachable {
            final_speed: settings.final_speed,
            reachable: (2.0 * env[n - 1]).sqrt(),
            station: grid.end(),
        });
    }
    env[n - 1] = uf;
    backward_pass(&mut env, lim.a_dec, h);
    if env[0] < u0 * (1.0 - 1e-12) {
        return Err(too_high(env[0]));
    }
    Ok(env)
}
