use super::*;
use crate::road::{PathPose, Projection, ReferencePath};
use crate::time::Timestamp;
use crate::trajectory::{Sample, Trajectory};
use approx::assert_relative_eq;

/// A straight of `l1` metres heading east from the origin, then a left arc of radius `r` and
/// length `l2`.
struct LineArc {
    l1: f64,
    r: f64,
    l2: f64,
}

impl ReferencePath for LineArc {
    fn start_station(&self) -> f64 {
        100.0
    }
    fn length(&self) -> f64 {
        self.l1 + self.l2
    }
    fn pose_at(&self, s: f64) -> PathPose {
        let s = s.clamp(100.0, 100.0 + self.length());
        let d = s - 100.0;
        if d <= self.l1 {
            PathPose {
                s,
                x: d,
                y: 0.0,
                heading: 0.0,
                curvature: 0.0,
            }
        } else {
            let phi = (d - self.l1) / self.r;
            PathPose {
                s,
                x: self.l1 + self.r * phi.sin(),
                y: self.r * (1.0 - phi.cos()),
                heading: phi,
                curvature: 1.0 / self.r,
            }
        }
    }
    fn project(&self, _x: f64, _y: f64, _hint: Option<f64>) -> Option<Projection> {
        None
    }
}

fn straight(l: f64) -> LineArc {
    LineArc {
        l1: l,
        r: 1.0,
        l2: 0.0,
    }
}

fn kmh(v: f64) -> f64 {
    v / 3.6
}

/// Discrete jerk between consecutive cells: Δa over the time between the cells' centres.
fn max_cell_jerk(p: &SpeedProfile) -> f64 {
    let t = p.node_times();
    let a = p.cell_accels();
    let mut worst = 0.0f64;
    for i in 1..a.len() {
        let dt = 0.5 * (t[i + 1] - t[i - 1]);
        worst = worst.max((a[i] - a[i - 1]).abs() / dt);
    }
    worst
}

#[test]
fn constant_speed_straight_is_exact() {
    let v = kmh(25.0);
    let st = PlanSettings {
        initial_speed: v,
        desired_speed: v,
        final_speed: v,
        ..PlanSettings::default()
    };
    let tr = plan(&straight(200.0), &st, Sampling::Time { dt: 0.01 }).unwrap();
    for s in tr.samples() {
        assert_relative_eq!(s.x, v * s.t, epsilon = 1e-9);
        assert_eq!(s.y, 0.0);
        assert_relative_eq!(s.v, v, epsilon = 1e-12);
        assert_eq!(s.accel, Some(0.0));
        assert_relative_eq!(s.s.unwrap(), 100.0 + v * s.t, epsilon = 1e-9);
    }
    // t = k·0.01 exactly, then the end point at 200/v s
    assert_eq!(tr.samples()[2879].t, 28.79);
    assert_relative_eq!(tr.end(), 200.0 / v, epsilon = 1e-9);
    assert_eq!(tr.samples().last().unwrap().x, 200.0);
}

#[test]
fn trapezoid_time_matches_closed_form() {
    // 0 → v → 0 with a = 1.25, d = 0.8, no jerk limit: T = v/a + v/d + (L − v²/2a − v²/2d)/v
    // (the corners at 160 m and 750 m are grid nodes, so the profile is exact)
    let v = 20.0;
    let st = PlanSettings {
        desired_speed: v,
        max_accel: 1.25,
        max_decel: 0.8,
        max_jerk: None,
        ..PlanSettings::default()
    };
    let l = 1000.0;
    let p = SpeedProfile::plan(&straight(l), &st).unwrap();
    let expected = v / 1.25 + v / 0.8 + (l - v * v / 2.5 - v * v / 1.6) / v;
    assert_relative_eq!(p.duration(), expected, epsilon = 1e-9);
    // peak speed is the desired one, reached exactly
    let vmax = p.node_speeds().iter().copied().fold(0.0, f64::max);
    assert_relative_eq!(vmax, v, epsilon = 1e-12);
}

#[test]
fn jerk_limited_time_matches_s_curve() {
    // symmetric S-curve 0 → v → 0, a = d = 1, j = 0.5: each ramp lasts v/a + a/j and covers
    // v·(v/a + a/j)/2.
    let (v, a, j, l) = (15.0, 1.0, 0.5, 1000.0);
    let st = PlanSettings {
        desired_speed: v,
        max_accel: a,
        max_decel: a,
        max_jerk: Some(j),
        ..PlanSettings::default()
    };
    let p = SpeedProfile::plan(&straight(l), &st).unwrap();
    let ramp_t = v / a + a / j;
    let ramp_s = v * ramp_t / 2.0;
    let expected = 2.0 * ramp_t + (l - 2.0 * ramp_s) / v;
    // the discrete jerk (cell to cell) differs from the continuous S-curve only in the
    // first and last metre, where a cell lasts over a second
    assert_relative_eq!(p.duration(), expected, max_relative = 0.01);
    assert!(
        max_cell_jerk(&p) <= j * (1.0 + 1e-9),
        "{}",
        max_cell_jerk(&p)
    );
    let acc = p.cell_accels();
    assert!(acc.iter().all(|&x| (-a - 1e-12..=a + 1e-12).contains(&x)));
    assert_eq!(p.node_speeds()[0], 0.0);
    assert_eq!(*p.node_speeds().last().unwrap(), 0.0);
}

fn curve_road() -> LineArc {
    LineArc {
        l1: 300.0,
        r: 50.0,
        l2: 150.0,
    }
}

fn curve_settings() -> PlanSettings {
    PlanSettings {
        desired_speed: 20.0,
        max_accel: 1.5,
        max_decel: 1.5,
        max_jerk: Some(1.0),
        max_lateral_accel: Some(2.0),
        ..PlanSettings::default()
    }
}

fn assert_limits(tr: &Trajectory, p: &SpeedProfile, st: &PlanSettings, noise: f64) {
    let alat = st.max_lateral_accel.unwrap();
    for s in tr.samples() {
        assert!(s.v <= st.desired_speed * (1.0 + noise) + 1e-9, "v {}", s.v);
        let lat = s.v * s.v * s.curvature.unwrap().abs();
        assert!(
            lat <= alat * (1.0 + noise).powi(2) + 1e-9,
            "lateral {lat} at {}",
            s.s.unwrap()
        );
        let a = s.accel.unwrap();
        assert!(
            a <= st.max_accel + 1e-9 && a >= -st.max_decel - 1e-9,
            "a {a}"
        );
    }
    let j = max_cell_jerk(p);
    assert!(j <= st.max_jerk.unwrap() * (1.0 + 1e-6), "jerk {j}");
}

#[test]
fn limits_hold_and_brakes_before_curve() {
    let road = curve_road();
    let st = curve_settings();
    let p = SpeedProfile::plan(&road, &st).unwrap();
    let tr = sample(&p, &road, Sampling::Time { dt: 0.01 }).unwrap();
    assert_limits(&tr, &p, &st, 0.0);
    // at the curve entry (station 400) the speed is already the curve speed √(2·50) = 10 m/s
    let mut cell = 0;
    let at_entry = p.at_station(400.0, &mut cell);
    assert!(at_entry.v <= 10.0 + 1e-9, "{}", at_entry.v);
    assert!(at_entry.v > 9.9, "{}", at_entry.v);
    // and it reached the desired speed on the straight
    let vmax = p.node_speeds().iter().copied().fold(0.0, f64::max);
    assert!(vmax > 19.99, "{vmax}");
}

#[test]
fn noise_is_bounded_band_limited_and_deterministic() {
    let road = curve_road();
    let nz = SpeedNoise {
        amplitude: 0.02,
        correlation_time_s: 4.0,
        seed: 7,
    };
    let st = PlanSettings {
        noise: Some(nz),
        ..curve_settings()
    };
    let clean = SpeedProfile::plan(&road, &curve_settings()).unwrap();
    let p = SpeedProfile::plan(&road, &st).unwrap();
    let tr = sample(&p, &road, Sampling::Time { dt: 0.01 }).unwrap();
    assert_limits(&tr, &p, &st, 0.02);
    // the noise is really there: it moves the speed by more than 0.5 % somewhere
    let mut cell = 0;
    let mut biggest = 0.0f64;
    for (i, &v) in p.node_speeds().iter().enumerate() {
        let s = p.start_station() + i as f64 * p.step();
        let c = clean.at_station(s, &mut cell).v;
        if c > 1.0 {
            biggest = biggest.max((v / c - 1.0).abs());
        }
    }
    assert!(biggest > 0.005, "{biggest}");
    assert_eq!(p.node_speeds()[0], 0.0);
    // same seed, same bits, also from another thread; another seed differs
    let st2 = st.clone();
    let again = std::thread::spawn(move || SpeedProfile::plan(&curve_road(), &st2).unwrap())
        .join()
        .unwrap();
    assert_eq!(p, again);
    let other = SpeedProfile::plan(
        &road,
        &PlanSettings {
            noise: Some(SpeedNoise { seed: 8, ..nz }),
            ..curve_settings()
        },
    )
    .unwrap();
    assert_ne!(p.node_speeds(), other.node_speeds());
}

#[test]
fn distance_equals_integral_of_speed() {
    let road = curve_road();
    let st = PlanSettings {
        noise: Some(SpeedNoise::default()),
        ..curve_settings()
    };
    let tr = plan(&road, &st, Sampling::Time { dt: 0.01 }).unwrap();
    let s = tr.samples();
    let mut dist = 0.0;
    for w in s.windows(2) {
        dist += 0.5 * (w[0].v + w[1].v) * (w[1].t - w[0].t);
    }
    assert_relative_eq!(dist, road.length(), max_relative = 1e-6);
    // and every sample lies on the path at its own station
    for x in s {
        let pose = road.pose_at(x.s.unwrap());
        assert_eq!((x.x, x.y, x.heading), (pose.x, pose.y, pose.heading));
    }
}

#[test]
fn spacing_output_is_one_point_per_metre() {
    let road = curve_road();
    let tr = plan(
        &road,
        &curve_settings(),
        Sampling::Distance { spacing: 1.0 },
    )
    .unwrap();
    let s = tr.samples();
    assert_eq!(s.len(), 451);
    for (k, x) in s.iter().enumerate() {
        assert_relative_eq!(x.s.unwrap(), 100.0 + k as f64, epsilon = 1e-9);
    }
    // times are consistent with the time-sampled plan
    let p = SpeedProfile::plan(&road, &curve_settings()).unwrap();
    let mut cell = 0;
    let q = p.at_time(s[200].t, &mut cell);
    assert_relative_eq!(q.s, 300.0, epsilon = 1e-9);
}

#[test]
fn decel_start_station() {
    let st = PlanSettings {
        desired_speed: 10.0,
        max_jerk: None,
        decel_start: DecelStart::Station(400.0),
        ..PlanSettings::default()
    };
    let road = straight(500.0); // stations 100..600
    let p = SpeedProfile::plan(&road, &st).unwrap();
    let mut cell = 0;
    assert_relative_eq!(p.at_station(399.0, &mut cell).v, 10.0, epsilon = 1e-9);
    // uniform deceleration 100/(2·200) = 0.25 m/s² from 400 to 600
    assert_relative_eq!(p.at_station(500.0, &mut cell).accel, -0.25, epsilon = 1e-9);
    assert_relative_eq!(
        p.at_station(500.0, &mut cell).v,
        (100.0f64 - 2.0 * 0.25 * 100.0).sqrt(),
        epsilon = 1e-9
    );
    let late = PlanSettings {
        decel_start: DecelStart::Station(590.0),
        ..st.clone()
    };
    assert!(matches!(
        SpeedProfile::plan(&road, &late),
        Err(PlanError::DecelTooStrong { .. })
    ));
    let outside = PlanSettings {
        decel_start: DecelStart::Station(50.0),
        ..st.clone()
    };
    assert!(matches!(
        SpeedProfile::plan(&road, &outside),
        Err(PlanError::DecelStartOutside { .. })
    ));
}

#[test]
fn impossible_requests_are_errors() {
    let road = straight(100.0);
    let base = PlanSettings::default();
    // final speed unreachable: 0 → 30 m/s in 100 m at 1 m/s² reaches only √200
    let e = SpeedProfile::plan(
        &road,
        &PlanSettings {
            desired_speed: 30.0,
            final_speed: 30.0,
            ..base.clone()
        },
    )
    .unwrap_err();
    match e {
        PlanError::FinalSpeedUnreachable { reachable, .. } => {
            assert_relative_eq!(reachable, 200f64.sqrt(), epsilon = 1e-9);
        }
        other => panic!("{other}"),
    }
    // negative limit
    let e = SpeedProfile::plan(
        &road,
        &PlanSettings {
            max_decel: -1.0,
            ..base.clone()
        },
    )
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "setting `max_decel` = -1: expected a positive finite number"
    );
    // zero desired speed
    assert!(matches!(
        SpeedProfile::plan(
            &road,
            &PlanSettings {
                desired_speed: 0.0,
                ..base.clone()
            }
        ),
        Err(PlanError::ZeroDesiredSpeed { .. })
    ));
    // curve too tight: R = 0.1 m at 0.01 m/s² allows 0.032 m/s
    let tight = LineArc {
        l1: 10.0,
        r: 0.1,
        l2: 0.2,
    };
    let e = SpeedProfile::plan(
        &tight,
        &PlanSettings {
            max_lateral_accel: Some(0.01),
            ..base.clone()
        },
    )
    .unwrap_err();
    assert!(matches!(e, PlanError::CurveTooTight { .. }), "{e}");
    // initial speed too high to brake for the curve 20 m ahead
    let e = SpeedProfile::plan(
        &LineArc {
            l1: 20.0,
            r: 50.0,
            l2: 100.0,
        },
        &PlanSettings {
            initial_speed: 25.0,
            ..base.clone()
        },
    )
    .unwrap_err();
    assert!(matches!(e, PlanError::InitialSpeedTooHigh { .. }), "{e}");
    // final above desired
    assert!(matches!(
        SpeedProfile::plan(
            &road,
            &PlanSettings {
                final_speed: 40.0,
                ..base.clone()
            }
        ),
        Err(PlanError::InvalidSetting {
            name: "final_speed",
            ..
        })
    ));
    // empty path
    assert!(matches!(
        SpeedProfile::plan(&straight(0.0), &base),
        Err(PlanError::EmptyPath { .. })
    ));
    // noise too strong for the limits
    let e = SpeedProfile::plan(
        &straight(1000.0),
        &PlanSettings {
            noise: Some(SpeedNoise {
                amplitude: 0.3,
                correlation_time_s: 0.5,
                seed: 1,
            }),
            ..base.clone()
        },
    )
    .unwrap_err();
    assert!(matches!(e, PlanError::NoiseTooStrong { .. }), "{e}");
}

#[test]
fn starts_and_stops_with_jerk_limit() {
    // from rest to rest on a short road: the final speed is exact and time is finite
    let p = SpeedProfile::plan(&straight(30.0), &PlanSettings::default()).unwrap();
    assert_eq!(*p.node_speeds().last().unwrap(), 0.0);
    assert!(
        p.duration() > 5.0 && p.duration() < 30.0,
        "{}",
        p.duration()
    );
    assert!(max_cell_jerk(&p) <= 1.0 + 1e-6);
}

#[test]
fn speed_zone_brakes_before_and_holds_inside() {
    // 200 m at 20 km/h then 200 m at 10 km/h (the paper's mix2010 speeds)
    let st = PlanSettings {
        desired_speed: kmh(20.0),
        zones: vec![SpeedZone {
            from_station: 300.0,
            to_station: 500.0,
            max_speed: kmh(10.0),
        }],
        ..PlanSettings::default()
    };
    let p = SpeedProfile::plan(&straight(400.0), &st).unwrap();
    let mut cell = 0;
    assert!(p.at_station(300.0, &mut cell).v <= kmh(10.0) + 1e-9);
    assert!(p.at_station(290.0, &mut cell).v > kmh(10.0));
    assert_relative_eq!(p.at_station(250.0, &mut cell).v, kmh(20.0), epsilon = 1e-9);
    assert_relative_eq!(p.at_station(400.0, &mut cell).v, kmh(10.0), epsilon = 1e-9);
    for (i, &v) in p.node_speeds().iter().enumerate() {
        if p.start_station() + i as f64 * p.step() >= 300.0 {
            assert!(v <= kmh(10.0) + 1e-12);
        }
    }
    let bad = PlanSettings {
        zones: vec![SpeedZone {
            from_station: 300.0,
            to_station: 200.0,
            max_speed: 1.0,
        }],
        ..st
    };
    assert!(SpeedProfile::plan(&straight(400.0), &bad).is_err());
}

mod props {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        #[test]
        fn limits_hold_for_random_requests(
            v in 2.0f64..30.0,
            a in 0.5f64..3.0,
            d in 0.5f64..3.0,
            j in 0.3f64..3.0,
            r in 30.0f64..400.0,
            v0f in 0.0f64..1.0,
            vff in 0.0f64..1.0,
        ) {
            let road = LineArc { l1: 250.0, r, l2: 150.0 };
            let st = PlanSettings {
                initial_speed: v0f * v,
                desired_speed: v,
                final_speed: vff * v.min((2.0 * r).sqrt()),
                max_accel: a,
                max_decel: d,
                max_jerk: Some(j),
                max_lateral_accel: Some(2.0),
                ..PlanSettings::default()
            };
            match SpeedProfile::plan(&road, &st) {
                Ok(p) => {
                    let tr = sample(&p, &road, Sampling::Time { dt: 0.05 }).unwrap();
                    assert_limits(&tr, &p, &st, 0.0);
                    prop_assert!((tr.samples().last().unwrap().v - st.final_speed).abs() < 1e-12);
                }
                Err(PlanError::FinalSpeedUnreachable { .. } | PlanError::InitialSpeedTooHigh { .. }) => {}
                Err(e) => prop_assert!(false, "{e}"),
            }
        }
    }
}

/// A straight east-west line with projection, for the recorded-drive tests.
struct East(f64);

impl ReferencePath for East {
    fn start_station(&self) -> f64 {
        0.0
    }
    fn length(&self) -> f64 {
        self.0
    }
    fn pose_at(&self, s: f64) -> PathPose {
        let s = s.clamp(0.0, self.0);
        PathPose {
            s,
            x: s,
            y: 0.0,
            heading: 0.0,
            curvature: 0.0,
        }
    }
    fn project(&self, x: f64, y: f64, _hint: Option<f64>) -> Option<Projection> {
        (0.0..=self.0).contains(&x).then(|| Projection {
            pose: self.pose_at(x),
            offset: y,
        })
    }
}

#[test]
fn recorded_drive_resampled_onto_path() {
    // 1 Hz recording at 10 m/s with ±0.3 m lateral jitter and ±0.2 m/s speed jitter
    let samples: Vec<Sample> = (0..=20)
        .map(|k| {
            let t = 100.0 + f64::from(k);
            let jitter = if k % 2 == 0 { 1.0 } else { -1.0 };
            Sample::new(
                t,
                10.0 * f64::from(k),
                0.3 * jitter,
                10.0 + 0.2 * jitter,
                0.0,
            )
        })
        .collect();
    let rec = Trajectory::new(Timestamp(5_000_000_000), samples).unwrap();
    let path = East(250.0);
    let out = resample_recorded(
        &rec,
        &path,
        20.0,
        Sampling::Time { dt: 0.1 },
        DEFAULT_MAX_SAMPLES,
    )
    .unwrap();
    assert_eq!(out.epoch(), rec.epoch());
    assert_eq!(out.start(), 100.0);
    let s = out.samples();
    // on the path, and the smoothed speed stays within the jitter
    assert!(s.iter().all(|x| x.y == 0.0));
    assert!(s.iter().all(|x| (x.v - 10.0).abs() <= 0.2 + 1e-12));
    // the smoothing leaves well under the raw 0.2 m/s in the middle
    let mid = s[s.len() / 2].v;
    assert!((mid - 10.0).abs() < 0.05, "{mid}");
    // covers the recorded stretch 0..200 m in about the recorded 20 s
    assert_eq!(s.last().unwrap().s, Some(200.0));
    assert!((out.duration() - 20.0).abs() < 0.2, "{}", out.duration());
    // a sample off the path is an error naming it
    let mut bad = rec.samples().to_vec();
    bad[3].x = -50.0;
    let rec = Trajectory::new(Timestamp(0), bad).unwrap();
    assert!(matches!(
        resample_recorded(&rec, &path, 5.0, Sampling::default(), DEFAULT_MAX_SAMPLES),
        Err(PlanError::OffPath { index: 3, .. })
    ));
}

/// A recorded first sample a rounding error before the start of the path fitted through it (the
/// 36 µm of a real recording) is taken as the path's start; 5 mm before it is no foot point.
#[test]
fn recorded_sample_a_rounding_error_before_the_path_start() {
    use crate::road::{Alignment, ElementSpec};
    let road = Alignment::from_elements(0.0, 0.0, 0.0, 0.0, &[ElementSpec::Line { length: 100.0 }])
        .unwrap();
    let rec = |x0: f64| {
        let s: Vec<Sample> = (0..=10)
            .map(|k| {
                let x = if k == 0 { x0 } else { 5.0 * f64::from(k) };
                Sample::new(f64::from(k), x, 0.0, 5.0, 0.0)
            })
            .collect();
        Trajectory::new(Timestamp(0), s).unwrap()
    };
    let out = resample_recorded(
        &rec(-36e-6),
        &road,
        0.0,
        Sampling::Time { dt: 0.5 },
        DEFAULT_MAX_SAMPLES,
    )
    .unwrap();
    let first = out.samples()[0];
    assert_eq!((first.x, first.s), (0.0, Some(0.0)));
    // 0..50 m at the recorded 5 m/s: 10 s
    assert!((out.duration() - 10.0).abs() < 1e-9, "{}", out.duration());
    assert!(matches!(
        resample_recorded(
            &rec(-5e-3),
            &road,
            0.0,
            Sampling::Time { dt: 0.5 },
            DEFAULT_MAX_SAMPLES
        ),
        Err(PlanError::OffPath { index: 0, .. })
    ));
}

/// 500 m at a constant 10 m/s: 50 s.
fn constant_10mps(max_samples: u64) -> PlanSettings {
    PlanSettings {
        initial_speed: 10.0,
        desired_speed: 10.0,
        final_speed: 10.0,
        max_samples,
        ..PlanSettings::default()
    }
}

#[test]
fn sample_count_is_estimated_and_limited_before_sampling() {
    // 50 s / 1e-4 s = 500,000 steps (k = 0 .. 499,999) plus the end point; 500 m / 1 mm the
    // same. At the limit they plan, and the estimate is the count; one below, a typed error.
    for sampling in [
        Sampling::Time { dt: 1e-4 },
        Sampling::Distance { spacing: 1e-3 },
    ] {
        let est = sampling.estimate(50.0, 500.0);
        assert_eq!(est.count, 500_001.0, "{sampling:?}");
        let tr = plan(&straight(500.0), &constant_10mps(500_001), sampling).unwrap();
        assert_eq!(tr.len(), 500_001, "{sampling:?}");
        let e = plan(&straight(500.0), &constant_10mps(500_000), sampling).unwrap_err();
        assert!(
            matches!(e, PlanError::TooManySamples { count, limit: 500_000, what: "samples", .. } if count == 500_001.0),
            "{e:?}"
        );
    }
}

#[test]
fn absurd_steps_are_refused_without_allocating() {
    // the bombs: 1e-12 s on 500 m at 10 m/s (5·10¹³ samples) and a 1 µm grid on
    // 500 m (5·10⁸ nodes, 11.2 GB before); each returns at once under the default 10⁷
    let e = plan(
        &straight(500.0),
        &constant_10mps(DEFAULT_MAX_SAMPLES),
        Sampling::Time { dt: 1e-12 },
    )
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "`sampling.dt` = 0.000000000001 s on 50.000 s gives 5.0000e13 samples, more than the limit of 10000000 (max_samples, the command line's --max-samples)"
    );
    let fine = PlanSettings {
        grid_step_m: 1e-6,
        ..constant_10mps(DEFAULT_MAX_SAMPLES)
    };
    let e = plan(&straight(500.0), &fine, Sampling::default()).unwrap_err();
    // 500 m / 1 µm = 5·10⁸ cells, one more node
    assert!(
        matches!(e, PlanError::TooManySamples { setting: "profile.grid_step", count, .. } if count == 500_000_001.0),
        "{e:?}"
    );
}
