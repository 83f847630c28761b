//! Verification by simulation: every vehicle of a merge plan driven in closed loop.

use super::{
    Envelope, LaneTrack, MergeAnalysis, MergeError, MergeGeometry, PlannedVehicle, SpacingRule,
    TrackSample, VehicleSpec, analyze_merge,
};
use crate::closed_loop::{RunStatus, SimSettings, run};
use crate::control::ControllerConfig;
use crate::judgement::{JudgementSettings, evaluate};
use crate::road::ReferencePath;
use crate::trajectory::Trajectory;
use crate::vehicle::VehicleParams;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// One vehicle to simulate: its plan (merge frame), target trajectory (ENU) and the path the
/// controller projects on.
#[derive(Clone, Copy)]
pub struct SimVehicle<'a> {
    /// The plan in the merge frame (id, dimensions, planned track).
    pub plan: &'a PlannedVehicle,
    /// The target trajectory in ENU (same time base as the track).
    pub target: &'a Trajectory,
    /// The reference path of the target.
    pub path: &'a dyn ReferencePath,
}

/// Settings of [`simulate_merge`].
#[derive(Debug, Clone, PartialEq)]
pub struct MergeSimSettings {
    /// Vehicle model of every vehicle.
    pub vehicle: VehicleParams,
    /// Controller of every vehicle.
    pub controller: ControllerConfig,
    /// Simulation settings; `seed` is replaced per run and vehicle.
    pub sim: SimSettings,
    /// Seeds, one closed-loop run of every vehicle each.
    pub seeds: Vec<u64>,
    /// Initial longitudinal offset drawn uniformly from ±this, m (seeded disturbance).
    pub initial_station_spread_m: f64,
    /// Initial speed offset drawn uniformly from ±this, m/s.
    pub initial_speed_spread_mps: f64,
    /// Merge geometry.
    pub geometry: MergeGeometry,
    /// Spacing rule the measured gaps are compared with.
    pub spacing: SpacingRule,
    /// Check step, s.
    pub dt_s: f64,
}

/// The outcome of one seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeedRun {
    /// The seed.
    pub seed: u64,
    /// How each vehicle's run ended, by id.
    pub status: Vec<(String, RunStatus)>,
    /// Measured envelope of each vehicle (its actual against its target), by id.
    pub envelopes: Vec<(String, Envelope)>,
    /// The lead each vehicle's start offsets force on any controller, m, by id
    /// ([`forced_lead_m`](super::forced_lead_m) of its drawn station and speed offsets with
    /// its actuator and braking): its measured envelope lead is at least this.
    #[serde(default)]
    pub forced_leads: Vec<(String, f64)>,
    /// The check of the driven (actual) motions with zero envelopes: its gaps, PET and margins
    /// are measured values; a negative margin means a measured gap fell below the required one.
    /// `Err` carries the message when the actual motions could not be checked (for example a
    /// diverged run that never reached the merge station).
    pub measured: Result<MergeAnalysis, String>,
}

impl SeedRun {
    /// Whether a measured gap fell below the required one (or the run could not be checked).
    pub fn violated(&self) -> bool {
        self.measured.as_ref().map_or(true, |a| !a.safe)
    }
}

/// Drives every vehicle of a plan in closed loop, once per seed, and measures the merge.
///
/// Each vehicle gets its own seed (`seed · 1000 + index`) for localisation noise and the
/// initial offsets. Its actual motion is mapped into the merge frame with the lead–lag
/// judgement against its own target (`s = s_plan + Δp`, `n = n_plan + Δn`), and the driven
/// merge is checked like a plan with zero envelopes.
pub fn simulate_merge(
    ramp: SimVehicle<'_>,
    mainline: &[SimVehicle<'_>],
    settings: &MergeSimSettings,
) -> Result<Vec<SeedRun>, MergeError> {
    simulate_merge_observed(ramp, mainline, settings, &mut |_, _| {})
}

/// [`simulate_merge`], calling `done(seed, vehicle id)` after each vehicle's closed-loop run
/// (`seeds × vehicles` calls in all; for a progress display).
pub fn simulate_merge_observed(
    ramp: SimVehicle<'_>,
    mainline: &[SimVehicle<'_>],
    settings: &MergeSimSettings,
    done: &mut dyn FnMut(u64, &str),
) -> Result<Vec<SeedRun>, MergeError> {
    let all: Vec<SimVehicle<'_>> = std::iter::once(ramp)
        .chain(mainline.iter().copied())
        .collect();
    let mut out = Vec::with_capacity(settings.seeds.len());
    let judge = JudgementSettings::default();
    for &seed in &settings.seeds {
        let mut status = Vec::new();
        let mut envelopes = Vec::new();
        let mut forced_leads = Vec::new();
        let mut actual_plans = Vec::new();
        for (idx, v) in all.iter().enumerate() {
            let vseed = seed.wrapping_mul(1000).wrapping_add(idx as u64);
            let mut rng = ChaCha8Rng::seed_from_u64(vseed);
            let mut sim = settings.sim;
            sim.seed = vseed;
            let ds = settings.initial_station_spread_m;
            let dv = settings.initial_speed_spread_mps;
            if ds > 0.0 {
                sim.initial.station_m += rng.random_range(-ds..=ds);
            }
            if dv > 0.0 {
                sim.initial.speed_mps += rng.random_range(-dv..=dv);
            }
            forced_leads.push((
                v.plan.id.clone(),
                start_forced_lead(v, &settings.vehicle, &sim)?,
            ));
            let r = run(
                v.target,
                v.path,
                &settings.vehicle,
                &settings.controller,
                &sim,
            )
            .map_err(|e| MergeError::Simulation {
                vehicle: v.plan.id.clone(),
                message: e.to_string(),
            })?;
            done(seed, &v.plan.id);
            status.push((v.plan.id.clone(), r.status));
            let actual = r.trajectory(v.target).map_err(|e| MergeError::Simulation {
                vehicle: v.plan.id.clone(),
                message: e.to_string(),
            })?;
            let ev = evaluate(v.target, &actual, &judge);
            let mut env = Envelope::ZERO;
            let mut samples = Vec::with_capacity(ev.deviations.len());
            for d in &ev.deviations {
                env.max_lead_m = env.max_lead_m.max(d.lead_lag);
                env.max_lag_m = env.max_lag_m.max(-d.lead_lag);
                env.max_lateral_m = env.max_lateral_m.max(d.lateral.abs());
                if let Some(p) = v.plan.track.at(d.t) {
                    samples.push(TrackSample {
                        t: d.t,
                        s: p.s + d.lead_lag,
                        n: p.n + d.lateral,
                        v: p.v + d.speed_error,
                    });
                }
            }
            envelopes.push((v.plan.id.clone(), env));
            let mut spec = v.plan.spec;
            spec.envelope = Envelope::ZERO;
            actual_plans.push(
                LaneTrack::new(&v.plan.id, samples).map(|track| PlannedVehicle {
                    id: v.plan.id.clone(),
                    spec,
                    track,
                }),
            );
        }
        let measured = (|| {
            let mut it = actual_plans.into_iter();
            let r = it
                .next()
                .ok_or("no vehicles".to_string())?
                .map_err(|e| e.to_string())?;
            let m: Vec<PlannedVehicle> = it
                .collect::<Result<_, _>>()
                .map_err(|e: MergeError| e.to_string())?;
            analyze_merge(&r, &m, &settings.geometry, &settings.spacing, settings.dt_s)
                .map_err(|e| e.to_string())
        })();
        out.push(SeedRun {
            seed,
            status,
            envelopes,
            forced_leads,
            measured,
        });
    }
    Ok(out)
}

/// How long after the start the target's acceleration bounds the braking of
/// [`start_forced_lead`], s (the braking from a ±0.5 m/s start ends within 0.4 s).
const FORCED_LEAD_WINDOW_S: f64 = 3.0;

/// The lead the start offsets of `sim` force on `v` driven by a car `p` (flat road): the
/// plant starts at zero acceleration and its commands at zero, so it can lower its
/// acceleration by `−min_accel`, and from the first instant it has the driving resistance at
/// its start speed plus the target's largest acceleration over the first
/// [`FORCED_LEAD_WINDOW_S`] as head start.
fn start_forced_lead(
    v: &SimVehicle<'_>,
    p: &VehicleParams,
    sim: &SimSettings,
) -> Result<f64, MergeError> {
    let smp = v.target.samples();
    let t0 = smp.first().map_or(0.0, |s| s.t);
    let window = smp
        .iter()
        .take_while(|s| s.t <= t0 + FORCED_LEAD_WINDOW_S)
        .collect::<Vec<_>>();
    let slopes = window
        .windows(2)
        .filter(|w| w[1].t > w[0].t)
        .map(|w| (w[1].v - w[0].v) / (w[1].t - w[0].t));
    let a_target = window
        .iter()
        .filter_map(|s| s.accel)
        .chain(slopes)
        .fold(f64::NEG_INFINITY, f64::max)
        .max(0.0);
    let v0 = smp.first().map_or(0.0, |s| s.v) + sim.initial.speed_mps;
    let b = super::BrakingResponse {
        delay_s: p.accel_delay_s,
        lag_s: p.accel_tau_s,
        braking_mps2: -p.min_accel_mps2,
        head_start_mps2: p.resistance_mps2(v0) + a_target,
    };
    super::forced_lead_m(sim.initial.station_m, sim.initial.speed_mps, &b)
}

/// The element-wise maximum of envelopes.
pub fn max_envelope<'a>(envs: impl IntoIterator<Item = &'a Envelope>) -> Envelope {
    envs.into_iter().fold(Envelope::ZERO, |a, e| Envelope {
        max_lead_m: a.max_lead_m.max(e.max_lead_m),
        max_lag_m: a.max_lag_m.max(e.max_lag_m),
        max_lateral_m: a.max_lateral_m.max(e.max_lateral_m),
    })
}

/// The envelopes measured by a set of seed runs: per vehicle id the element-wise maximum over
/// the seeds ([`max_envelope`]), and the maximum over every vehicle (the envelope for a
/// vehicle not simulated). `(empty, Envelope::ZERO)` for no runs.
pub fn measured_envelopes(runs: &[SeedRun]) -> (BTreeMap<String, Envelope>, Envelope) {
    let mut per_vehicle: BTreeMap<String, Envelope> = BTreeMap::new();
    for r in runs {
        for (id, e) in &r.envelopes {
            let cur = per_vehicle.entry(id.clone()).or_insert(*e);
            *cur = max_envelope([&*cur, e]);
        }
    }
    let overall = max_envelope(per_vehicle.values());
    (per_vehicle, overall)
}

/// `vehicle` with its envelope replaced by `envelopes[id]`, or by `fallback` where the map has
/// no entry for it (for checking plans under measured envelopes).
pub fn with_envelope(
    vehicle: &PlannedVehicle,
    envelopes: &BTreeMap<String, Envelope>,
    fallback: Envelope,
) -> PlannedVehicle {
    PlannedVehicle {
        spec: VehicleSpec {
            envelope: envelopes.get(&vehicle.id).copied().unwrap_or(fallback),
            ..vehicle.spec
        },
        ..vehicle.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(lead: f64, lag: f64, lat: f64) -> Envelope {
        Envelope {
            max_lead_m: lead,
            max_lag_m: lag,
            max_lateral_m: lat,
        }
    }

    #[test]
    fn measured_envelopes_are_maxima_per_vehicle_and_overall() {
        let run = |seed, a: Envelope, b: Envelope| SeedRun {
            seed,
            status: Vec::new(),
            envelopes: vec![("a".into(), a), ("b".into(), b)],
            forced_leads: Vec::new(),
            measured: Err("not checked".into()),
        };
        let runs = [
            run(0, env(0.1, 0.5, 0.02), env(0.3, 0.2, 0.05)),
            run(1, env(0.4, 0.1, 0.01), env(0.2, 0.6, 0.03)),
        ];
        let (per, all) = measured_envelopes(&runs);
        assert_eq!(per["a"], env(0.4, 0.5, 0.02));
        assert_eq!(per["b"], env(0.3, 0.6, 0.05));
        assert_eq!(all, env(0.4, 0.6, 0.05));
        assert_eq!(measured_envelopes(&[]), (BTreeMap::new(), Envelope::ZERO));
        let v = PlannedVehicle {
            id: "c".into(),
            spec: VehicleSpec {
                length_m: 4.0,
                width_m: 1.8,
                envelope: Envelope::ZERO,
            },
            track: LaneTrack::constant_speed("c", 0.0, 10.0, 1.0, 0.0, 20.0, 0.0).unwrap(),
        };
        assert_eq!(with_envelope(&v, &per, all).spec.envelope, all);
    }
}
