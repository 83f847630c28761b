//! Property tests of the lead–lag judgement: invariance under rigid motions, sign under mirroring.

use proptest::prelude::*;
use sttrack::Timestamp;
use sttrack::judgement::{JudgementSettings, evaluate};
use sttrack::trajectory::{Sample, Trajectory};

/// A smooth-ish random target: heading and speed random-walk, positions integrated exactly per step.
fn target_from(steps: &[(f64, f64)], dt: f64) -> Trajectory {
    let (mut x, mut y, mut h) = (0.0, 0.0, 0.3);
    let mut s = Vec::with_capacity(steps.len() + 1);
    for (k, &(v, dh)) in steps.iter().enumerate() {
        let t = sttrack::time::step_time(k, dt);
        s.push(Sample::new(t, x, y, v, h));
        x += v * dt * h.cos();
        y += v * dt * h.sin();
        h += dh;
    }
    Trajectory::new(Timestamp(0), s).unwrap()
}

fn transform(tr: &Trajectory, f: impl Fn(f64, f64, f64) -> (f64, f64, f64)) -> Trajectory {
    let s = tr.samples().iter().map(|s| {
        let (x, y, h) = f(s.x, s.y, s.heading);
        Sample {
            x,
            y,
            heading: h,
            ..*s
        }
    });
    Trajectory::new(tr.epoch(), s.collect()).unwrap()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()))
}

fn angle_close(a: f64, b: f64) -> bool {
    sttrack::angle::wrap_pi(a - b).abs() < 1e-9
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn invariant_under_rotation_and_translation(
        steps in prop::collection::vec((0.5f64..30.0, -0.05f64..0.05), 8..40),
        offsets in prop::collection::vec((-3.0f64..3.0, -3.0f64..3.0, -0.3f64..0.3, -2.0f64..2.0), 8..40),
        theta in -3.1f64..3.1, tx in -1e4f64..1e4, ty in -1e4f64..1e4,
    ) {
        let tg = target_from(&steps, 0.1);
        let n = tg.len().min(offsets.len());
        let ac: Vec<Sample> = tg.samples()[..n].iter().zip(&offsets).map(|(s, &(dx, dy, dh, dv))| {
            Sample { t: s.t + 0.03, x: s.x + dx, y: s.y + dy, heading: s.heading + dh, v: s.v + dv, ..*s }
        }).collect();
        prop_assume!(ac.len() >= 2);
        let ac = Trajectory::new(Timestamp(0), ac).unwrap();
        let (sn, cs) = theta.sin_cos();
        let rigid = |x: f64, y: f64, h: f64| (cs * x - sn * y + tx, sn * x + cs * y + ty, h + theta);
        let st = JudgementSettings::default();
        let a = evaluate(&tg, &ac, &st);
        let b = evaluate(&transform(&tg, rigid), &transform(&ac, rigid), &st);
        prop_assert_eq!(a.deviations.len(), b.deviations.len());
        for (p, q) in a.deviations.iter().zip(&b.deviations) {
            prop_assert!(close(p.lead_lag, q.lead_lag) || (p.lead_lag - q.lead_lag).abs() < 1e-7, "{} {}", p.lead_lag, q.lead_lag);
            prop_assert!((p.lateral - q.lateral).abs() < 1e-7);
            prop_assert!(close(p.speed_error, q.speed_error));
            prop_assert!(angle_close(p.heading_error, q.heading_error));
            prop_assert_eq!(p.longitudinal, q.longitudinal);
            // defined alike (inside the target's span) and equal where defined
            prop_assert_eq!(p.cross_track.is_some(), q.cross_track.is_some());
            if let (Some(c), Some(d)) = (p.cross_track, q.cross_track) {
                prop_assert!((c - d).abs() < 1e-7);
            }
        }
    }

    #[test]
    fn mirroring_flips_lateral_only(
        steps in prop::collection::vec((0.5f64..30.0, -0.05f64..0.05), 8..40),
        offsets in prop::collection::vec((-3.0f64..3.0, -3.0f64..3.0), 8..40),
    ) {
        let tg = target_from(&steps, 0.1);
        let n = tg.len().min(offsets.len());
        let ac: Vec<Sample> = tg.samples()[..n].iter().zip(&offsets)
            .map(|(s, &(dx, dy))| Sample { x: s.x + dx, y: s.y + dy, heading: s.heading + 0.1, ..*s }).collect();
        prop_assume!(ac.len() >= 2);
        let ac = Trajectory::new(Timestamp(0), ac).unwrap();
        let mirror = |x: f64, y: f64, h: f64| (x, -y, -h);
        let st = JudgementSettings::default();
        let a = evaluate(&tg, &ac, &st);
        let b = evaluate(&transform(&tg, mirror), &transform(&ac, mirror), &st);
        for (p, q) in a.deviations.iter().zip(&b.deviations) {
            prop_assert!((p.lead_lag - q.lead_lag).abs() < 1e-9);
            prop_assert!((p.lateral + q.lateral).abs() < 1e-9);
            prop_assert!(angle_close(p.heading_error, -q.heading_error));
            prop_assert_eq!(p.cross_track.is_some(), q.cross_track.is_some());
            if let (Some(c), Some(d)) = (p.cross_track, q.cross_track) {
                prop_assert!((c + d).abs() < 1e-9);
            }
        }
    }
}
