//! Measured gaps and post-encroachment times of the merges of a co-simulation, from the
//! vehicles' station histories.

use crate::cosim::{CosimRun, CosimSettings, HistorySample, MergePair};
use std::collections::BTreeMap;
use sttrack::merging::{MergeAnalysis, PairSide};

/// Time at which a history first reaches station `s` (linear between samples).
fn crossing(h: &[HistorySample], s: f64) -> Option<f64> {
    h.windows(2).find_map(|w| {
        let (a, b) = (w[0], w[1]);
        (a.s_m < s && b.s_m >= s).then(|| a.t_s + (b.t_s - a.t_s) * (s - a.s_m) / (b.s_m - a.s_m))
    })
}

fn at(h: &[HistorySample], t: f64) -> Option<HistorySample> {
    h.iter().find(|p| (p.t_s - t).abs() < 1e-9).copied()
}

/// Fills the pairs of every merge of `run`: the new neighbours in the mainline lane at the
/// lane change, their gaps then and over `gap_window_s` after, the required gaps, PET.
pub fn measure_merges(
    run: &mut CosimRun,
    s: &CosimSettings,
    planned: &BTreeMap<String, MergeAnalysis>,
) {
    let len = s.spec.length_m;
    let env = s.spec.envelope;
    let rule = s.slot.spacing;
    for m in &mut run.merges {
        let Some(own) = run.histories.get(&m.id) else {
            continue;
        };
        let Some(me) = at(own, m.t_s) else { continue };
        let mut ahead: Option<(&String, HistorySample)> = None;
        let mut behind: Option<(&String, HistorySample)> = None;
        for (id, h) in &run.histories {
            if *id == m.id {
                continue;
            }
            let Some(p) = at(h, m.t_s) else { continue };
            if !p.in_merge_lane {
                continue;
            }
            if p.s_m >= me.s_m {
                if ahead.is_none_or(|a| p.s_m < a.1.s_m) {
                    ahead = Some((id, p));
                }
            } else if behind.is_none_or(|b| p.s_m > b.1.s_m) {
                behind = Some((id, p));
            }
        }
        let plan = planned.get(&m.id);
        let planned_gap = |side: PairSide| {
            plan.and_then(|a| a.pairs.iter().find(|p| p.side == side))
                .map(|p| p.planned_gap_m)
        };
        for (side, nb) in [(PairSide::Ahead, ahead), (PairSide::Behind, behind)] {
            let Some((nid, p)) = nb else { continue };
            let Some(nh) = run.histories.get(nid) else {
                continue;
            };
            let (leader, follower) = match side {
                PairSide::Ahead => ((nid, p, nh), (&m.id, me, own)),
                PairSide::Behind => ((&m.id, me, own), (nid, p, nh)),
            };
            let gap = |l: f64, f: f64| l - len - f;
            let measured = gap(leader.1.s_m, follower.1.s_m);
            let mut min_gap = measured;
            for q in leader
                .2
                .iter()
                .filter(|q| q.t_s > m.t_s && q.t_s <= m.t_s + s.gap_window_s)
            {
                if let Some(fq) = at(follower.2, q.t_s) {
                    min_gap = min_gap.min(gap(q.s_m, fq.s_m));
                }
            }
            let spacing = rule.spacing_m(follower.1.v_mps, leader.1.v_mps);
            let required = env.max_lag_m + env.max_lead_m + spacing;
            // PET at the lane-change station: the follower's front arrives after the
            // leader's rear (its front at station + length) has left
            let pet = match (crossing(leader.2, me.s_m + len), side) {
                (Some(tl), PairSide::Ahead) => Some(m.t_s - tl),
                (Some(tl), PairSide::Behind) => crossing(follower.2, me.s_m).map(|tf| tf - tl),
                (None, _) => None,
            };
            m.pairs.push(MergePair {
                side: match side {
                    PairSide::Ahead => "ahead",
                    PairSide::Behind => "behind",
                },
                leader: leader.0.clone(),
                follower: follower.0.clone(),
                required_gap_m: required,
                required_spacing_m: spacing,
                planned_gap_m: planned_gap(side),
                measured_gap_m: measured,
                measured_min_gap_m: min_gap,
                pet_s: pet,
                below_required: min_gap < spacing,
            });
        }
    }
}
