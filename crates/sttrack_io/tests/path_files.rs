//! Path and trajectory CSV files: `#` headers, length units, fit controls and warnings, closed
//! tracks — on real files (TUMFTM Norisring centre line, Tartu waypoints, Apollo RTK drive).

use std::path::{Path, PathBuf};
use sttrack::road::{FitOptions, ReferencePath, fit_points, fit_report};
use sttrack_io::road::{CsvPathOptions, RoadOptions, load_road_with};
use sttrack_io::trajectory_csv::{CsvOptions, read_trajectory};
use sttrack_io::units::LengthUnit;

fn fx(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(p)
}

fn norisring(closed: bool) -> sttrack_io::road::LoadedRoad {
    let opts = CsvPathOptions {
        fit: FitOptions {
            closed,
            ..FitOptions::default()
        },
        ..CsvPathOptions::default()
    };
    load_road_with(
        &fx("tumftm_racetrack/Norisring.csv"),
        &RoadOptions::default(),
        &opts,
    )
    .unwrap()
}

#[test]
fn racetrack_hash_header_and_closed_fit() {
    // `# x_m,y_m,w_tr_right_m,w_tr_left_m`, 460 points; polyline 2290.752 m open,
    // 2295.750 m with the closing chord (computed from the raw points by a separate script)
    let open = norisring(false);
    assert!(open.notes.is_empty(), "{:?}", open.notes);
    let l = open.alignment.length();
    assert!((l - 2290.752).abs() < 1.0, "{l}");
    let closed = norisring(true);
    assert!(closed.notes.is_empty(), "{:?}", closed.notes);
    let a = closed.alignment;
    assert!((a.length() - 2295.750).abs() < 1.0, "{}", a.length());
    // periodic: the end is the start, with the same heading and curvature
    let (p0, p1) = (a.pose_at(0.0), a.pose_at(a.length()));
    assert!((p0.x - p1.x).hypot(p0.y - p1.y) < 1e-6, "{p0:?} {p1:?}");
    let dh = sttrack::angle::wrap_pi(p1.heading - p0.heading);
    assert!(dh.abs() < 1e-9, "{dh}");
    assert!((p0.curvature - p1.curvature).abs() < 1e-6, "{p0:?} {p1:?}");
    // the first point (-1.196326, -0.660119) is on the fit
    assert!((p0.x + 1.196326).hypot(p0.y + 0.660119) < 0.2, "{p0:?}");
    // two laps
    let two = a.laps(2).unwrap();
    assert!((two.length() - 2.0 * a.length()).abs() < 1e-6);
}

#[test]
fn unreadable_header_names_what_it_found() {
    let e = sttrack_io::road::parse_road(b"# a,b\n1,2\n", "t.csv", &RoadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("t.csv:1: expected columns `x, y`"), "{e}");
    assert!(e.ends_with("found `a,b`"), "{e}");
}

#[test]
fn length_units_scale_positions_exactly() {
    let f = fx("apollo_garage_rtk/garage_offset.csv");
    let (m, _) = read_trajectory(&f, &CsvOptions::default()).unwrap();
    let (ft, _) = read_trajectory(
        &f,
        &CsvOptions {
            length_unit: LengthUnit::UsFt,
            ..CsvOptions::default()
        },
    )
    .unwrap();
    let k = 1200.0 / 3937.0;
    for (a, b) in m.samples().iter().zip(ft.samples()).step_by(97) {
        assert_eq!(b.x, a.x * k);
        assert_eq!(b.y, a.y * k);
    }
    // the Tartu loop read as international feet is the fit of the points times 0.3048
    let tartu = fx("autoware_mini_tartu/waypoints_erm_utm_1m.csv");
    let pts: Vec<(f64, f64)> = std::fs::read_to_string(&tartu)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let mut c = l.split(',').map(|v| v.parse::<f64>().unwrap());
            (c.next().unwrap() * 0.3048, c.next().unwrap() * 0.3048)
        })
        .collect();
    let o = CsvPathOptions {
        length_unit: LengthUnit::Ft,
        ..Default::default()
    };
    let read = load_road_with(&tartu, &RoadOptions::default(), &o)
        .unwrap()
        .alignment;
    let direct = fit_points(&pts, &FitOptions::default()).unwrap();
    assert_eq!(read.length(), direct.length());
    assert!((read.length() - 231.033).abs() < 1e-3, "{}", read.length());
}

#[test]
fn fit_warnings() {
    // the real Tartu recording fits within 0.5 m: no warning
    let tartu = fx("autoware_mini_tartu/waypoints_erm_utm_1m.csv");
    let r = load_road_with(&tartu, &RoadOptions::default(), &CsvPathOptions::default()).unwrap();
    assert!(r.notes.is_empty(), "{:?}", r.notes);
    // x = 0, 1, 2, 1, 0 runs back on itself
    let back = [(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (1.0, 0.0), (0.0, 0.0)];
    let a = fit_points(&back, &FitOptions::default()).unwrap();
    let w = fit_report(&a, &back, false).warnings();
    assert!(
        w.iter()
            .any(|w| w.starts_with("the points reverse direction at point 3 (1 reversal(s))")),
        "{w:?}"
    );
    // the corners of a 100 m square: the spline cuts them by metres
    let square = [
        (0.0, 0.0),
        (100.0, 0.0),
        (100.0, 100.0),
        (0.0, 100.0),
        (0.0, 0.0),
    ];
    let a = fit_points(&square, &FitOptions::default()).unwrap();
    let rep = fit_report(&a, &square, false);
    assert!(rep.max_deviation_m > 10.0, "{rep:?}");
    assert!(
        rep.warnings()[0].starts_with("the fitted path strays"),
        "{rep:?}"
    );
    // a smaller knot spacing and no smoothing follow the square's corners more closely
    let tight = FitOptions {
        knot_spacing_m: 1.0,
        smoothing: 0.01,
        closed: false,
    };
    let dense: Vec<(f64, f64)> = (0..400)
        .map(|i| {
            let s = f64::from(i);
            match i / 100 {
                0 => (s, 0.0),
                1 => (100.0, s - 100.0),
                2 => (300.0 - s, 100.0),
                _ => (0.0, 400.0 - s),
            }
        })
        .collect();
    let loose = fit_report(
        &fit_points(&dense, &FitOptions::default()).unwrap(),
        &dense,
        false,
    );
    let close = fit_report(&fit_points(&dense, &tight).unwrap(), &dense, false);
    assert!(
        close.max_deviation_m < loose.max_deviation_m,
        "{loose:?} {close:?}"
    );
}

/// A scenario from TOML text, files by absolute path.
fn scenario(text: &str) -> sttrack_io::scenario::Scenario {
    use sttrack_io::scenario::{Origin, ScenarioSource};
    ScenarioSource::from_text(text, "test.toml", Origin::CommandLine)
        .unwrap()
        .parse()
        .unwrap()
}

/// `[road] length_unit`, `knot_spacing`, `smoothing`, `closed` and `[profile] laps` in a
/// scenario, on the real Tartu and Norisring files: each gives exactly the road of the same
/// options given to the reader directly.
#[test]
fn scenario_path_keys_and_laps() {
    let tartu = fx("autoware_mini_tartu/waypoints_erm_utm_1m.csv");
    let sc = scenario(&format!(
        "[road]\nfile = {:?}\nlength_unit = \"ft\"\nknot_spacing = \"5m\"\nsmoothing = 0.0\n",
        tartu.display()
    ));
    let road = sc.load_road(None).unwrap();
    let direct = load_road_with(
        &tartu,
        &RoadOptions::default(),
        &CsvPathOptions {
            length_unit: LengthUnit::Ft,
            fit: FitOptions {
                knot_spacing_m: 5.0,
                smoothing: 0.0,
                closed: false,
            },
        },
    )
    .unwrap()
    .alignment;
    assert_eq!(road.length(), direct.length());
    // and it differs from the default fit in metres (the keys are not ignored)
    let metres = scenario(&format!("[road]\nfile = {:?}\n", tartu.display()));
    assert!((metres.load_road(None).unwrap().length() - road.length() / 0.3048).abs() > 1e-6);

    // the Norisring closed, two laps at 20 m/s: the target drives twice the lap
    let nori = fx("tumftm_racetrack/Norisring.csv");
    let lap = norisring(true).alignment;
    let sc = scenario(&format!(
        "[road]\nfile = {:?}\nclosed = true\n[profile]\nlaps = 2\ninitial_speed = \"20m/s\"\ndesired_speed = \"20m/s\"\nfinal_speed = \"20m/s\"\nmax_lateral_accel = \"none\"\n",
        nori.display()
    ));
    let (two, target) = sc.plan_target(None).unwrap();
    assert!(
        (two.length() - 2.0 * lap.length()).abs() < 1e-6,
        "{} vs {}",
        two.length(),
        lap.length()
    );
    let end = two.pose_at(two.end_station());
    let start = two.pose_at(two.start_station());
    assert!((end.x - start.x).hypot(end.y - start.y) < 1e-6);
    // constant 20 m/s: the duration is the distance over the speed
    assert!(
        (target.duration() - two.length() / 20.0).abs() < 1e-6,
        "{}",
        target.duration()
    );
    // laps on an open road are refused
    let open = scenario(&format!(
        "[road]\nfile = {:?}\n[profile]\nlaps = 2\n",
        nori.display()
    ));
    let e = open.load_road(None).unwrap_err().to_string();
    assert!(
        e.contains("laps = 2 needs a closed track ([road] closed = true)"),
        "{e}"
    );
}

/// `[target] recorded` may be a CommonRoad scenario with `obstacle = ID`; without a `[road]` the
/// target drives the path fitted to its own positions. Obstacle 363 of the real US-101 file:
/// 32 states at 0.1 s, the first at (20.3796, …) as written in the XML.
#[test]
fn scenario_target_from_a_commonroad_obstacle() {
    let xml = fx("commonroad/USA_US101-3_3_T-1.xml");
    let sc = scenario(&format!(
        "[target]\nrecorded = {:?}\nobstacle = \"363\"\n",
        xml.display()
    ));
    let (road, target) = sc.plan_target(None).unwrap();
    assert_eq!(target.samples().len(), 32);
    assert!((target.duration() - 3.1).abs() < 1e-12);
    assert_eq!(target.samples()[0].x, 20.3796);
    // the fitted road passes the obstacle's (noisy NGSIM) positions within the fit's own
    // warning distance
    let worst = target
        .samples()
        .iter()
        .map(|s| {
            road.project(s.x, s.y, None)
                .map_or(f64::INFINITY, |q| q.offset.abs())
        })
        .fold(0.0, f64::max);
    assert!(worst < sttrack::road::FIT_WARN_DEVIATION_M, "{worst}");
    // without the obstacle id: an error listing the dynamic obstacles
    let sc = scenario(&format!("[target]\nrecorded = {:?}\n", xml.display()));
    let e = sc.plan_target(None).unwrap_err().to_string();
    assert!(e.contains("[target] obstacle") && e.contains("363"), "{e}");
}

/// `curvature_at` is bit for bit `pose_at(..).curvature` on a fitted path (`paramPoly3`
/// elements): the Norisring centre line, every 0.5 m.
#[test]
fn curvature_at_matches_pose_at_on_a_fitted_track() {
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/tumftm_racetrack/Norisring.csv");
    let road =
        sttrack_io::road::load_road(&file, &sttrack_io::road::RoadOptions::default()).unwrap();
    let n = (road.length() / 0.5) as usize;
    for i in 0..=n {
        let s = road.start_station() + 0.5 * i as f64;
        assert_eq!(
            road.curvature_at(s).to_bits(),
            road.pose_at(s).curvature.to_bits(),
            "{s}"
        );
    }
}

/// NGSIM's centre lines are in feet of the CA State Plane (NAD83); NGSIM.jl's metre roadway
/// converted them with the international foot (0.3048 m). Read as `ft`, US-101 centre line 1
/// lies on the lane of that roadway; read as `us-ft` (1200/3937 m) every point moves by
/// 2 ppm of its coordinates, 4.10 m at (6.45·10⁶, 1.87·10⁶) ft, of which 3.2–3.75 m across the
/// lane (3.247–3.747 m from the raw polylines with numpy): the offset the closed form predicts
/// from the scaling alone.
#[test]
fn ngsim_centre_lines_match_ngsim_jl_in_international_feet() {
    let lane: Vec<(f64, f64)> = std::fs::read_to_string(fx("ngsim_jl/lane_m.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let (x, y) = l.split_once(',').unwrap();
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect();
    let file = fx("ngsim_jl/centerline1_ft.csv");
    let road = |length_unit| {
        let o = CsvPathOptions {
            length_unit,
            ..Default::default()
        };
        load_road_with(&file, &RoadOptions::default(), &o)
            .unwrap()
            .alignment
    };
    let (ft, us) = (road(LengthUnit::Ft), road(LengthUnit::UsFt));
    // the lane's points within the centre line's span, projected on the `ft` road
    let inside = |a: &sttrack::road::Alignment, (x, y): (f64, f64)| {
        a.project(x, y, None)
            .filter(|p| p.pose.s > a.start_station() + 1.0 && p.pose.s < a.end_station() - 1.0)
    };
    let mut n = 0;
    let (mut max_ft, mut min_us, mut max_us, mut max_dev) = (0.0f64, f64::INFINITY, 0.0f64, 0.0f64);
    for &(x, y) in &lane {
        let (Some(pf), Some(pu)) = (inside(&ft, (x, y)), inside(&us, (x, y))) else {
            continue;
        };
        n += 1;
        max_ft = max_ft.max(pf.offset.abs());
        // us-ft scales the road about the state plane's origin by k = (1200/3937)/0.3048:
        // the road point under (x, y) moves by (k - 1)·(x, y), its normal component is the
        // change of the lateral offset
        let k = (1200.0 / 3937.0) / 0.3048 - 1.0;
        let (nx, ny) = (-pf.pose.heading.sin(), pf.pose.heading.cos());
        let predicted = pf.offset - k * (x * nx + y * ny);
        max_dev = max_dev.max((pu.offset - predicted).abs());
        min_us = min_us.min(pu.offset.abs());
        max_us = max_us.max(pu.offset.abs());
    }
    assert!(n > 500, "{n} of {} lane points inside", lane.len());
    assert!(max_ft < 0.15, "ft: {max_ft} m off NGSIM.jl's lane");
    // the spline fit of the scaled points is the scaled fit to a few centimetres
    assert!(
        max_dev < 0.03,
        "us-ft offsets {max_dev} m from the closed form"
    );
    assert!(min_us > 3.2 && max_us < 3.8, "us-ft: {min_us}..{max_us} m");
    eprintln!(
        "{n} points: ft max {max_ft:.3} m; us-ft {min_us:.3}..{max_us:.3} m, {max_dev:.3} m from the closed form"
    );
}
