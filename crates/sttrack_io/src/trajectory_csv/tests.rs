use super::*;
use std::path::Path;
use sttrack::Timestamp;
use sttrack::trajectory::Trajectory;

fn parse(text: &str, opts: &CsvOptions) -> Result<(Trajectory, CsvInfo), CsvError> {
    parse_trajectory(text.as_bytes(), Path::new("in.csv"), opts)
}

#[test]
fn aliases_units_and_conventions() {
    let (tr, info) = parse(
        "Time,East,North,Speed,Yaw_deg\n100.0,0,0,36,90\n100.5,0,5,36,90\n",
        &CsvOptions {
            speed_unit: Some(SpeedUnit::Kmh),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(info.heading_unit, Some(AngleUnit::Deg));
    assert_eq!(tr.epoch(), Timestamp(100_000_000_000));
    let s = tr.samples()[1];
    assert_eq!(s.t, 0.5);
    assert!((s.v - 10.0).abs() < 1e-12);
    assert!((s.heading - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    // course clockwise from north: 90° = east = heading 0
    let (tr, _) = parse(
        "t,x,y,v,course\n0,0,0,1,90\n1,1,0,1,90\n",
        &CsvOptions::default(),
    )
    .unwrap();
    assert!(tr.samples()[0].heading.abs() < 1e-12);
    let (tr, _) = parse(
        "t,x,y,v,heading\n0,0,0,1,0\n1,0,1,1,0\n",
        &CsvOptions {
            heading_from: Some(HeadingFrom::NorthCw),
            ..Default::default()
        },
    )
    .unwrap();
    assert!((tr.samples()[0].heading - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
}

#[test]
fn latlon_to_enu() {
    // 0.001° of latitude is about 110.99 m at 37.7° N (WGS-84 meridian arc)
    let (tr, info) = parse(
        "t,lat,lon\n0,37.7,-122.4\n10,37.701,-122.4\n",
        &CsvOptions::default(),
    )
    .unwrap();
    let s = tr.samples()[1];
    assert!(s.x.abs() < 1e-6);
    assert!((s.y - 110.99).abs() < 0.05, "{}", s.y);
    assert!(info.origin.is_some());
    assert!((s.heading - std::f64::consts::FRAC_PI_2).abs() < 1e-6);
}

#[test]
fn errors_name_file_line_and_column() {
    let e = parse("t,x,y\n0,0,0\n1,abc,0\n", &CsvOptions::default()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "in.csv: line 3, column `x`: `abc` is not a finite number"
    );
    let e = parse("t,x,y\n0,0,0\n1,NaN,0\n", &CsvOptions::default()).unwrap_err();
    assert!(e.to_string().contains("`NaN` is not a finite number"));
    let e = parse("t,x\n0,0\n", &CsvOptions::default()).unwrap_err();
    assert!(
        e.to_string().starts_with("in.csv: no y (north) column"),
        "{e}"
    );
    let e = parse("x,y\n0,0\n1,1\n", &CsvOptions::default()).unwrap_err();
    assert!(e.to_string().starts_with("in.csv: no time column"), "{e}");
    let e = parse("t,x,y\n0,0,0\n1,1,0\n1,2,0\n", &CsvOptions::default()).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("in.csv: line 4: sample 2: time 1 s does not increase"),
        "{e}"
    );
    let e = parse("", &CsvOptions::default()).unwrap_err();
    assert!(matches!(e, CsvError::Empty { .. }), "{e}");
    let e = parse("t,x,y\n", &CsvOptions::default()).unwrap_err();
    assert!(matches!(e, CsvError::Empty { .. }), "{e}");
    let e = parse("t,x,y\n0,0,0\n1,1\n", &CsvOptions::default()).unwrap_err();
    assert!(matches!(e, CsvError::Malformed { line: 3, .. }), "{e}");
}

#[test]
fn time_from_speed() {
    let (tr, info) = parse(
        "x,y,v,yaw\n0,0,1,0\n1,0,1,0\n3,0,3,0\n",
        &CsvOptions {
            time_from_speed_min_mps: Some(0.1),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(info.time_from_speed);
    let t: Vec<f64> = tr.samples().iter().map(|s| s.t).collect();
    assert_eq!(t, vec![0.0, 1.0, 2.0]);
}

#[test]
fn write_round_trip() {
    let (tr, _) = parse(
        "t,x,y,v,heading,s\n0,0.1,0,1,0.25,0\n1,1.1,0,1,0.25,1\n",
        &CsvOptions::default(),
    )
    .unwrap();
    let text = trajectory_to_csv(&tr);
    assert_eq!(
        text,
        "t,x,y,v,heading,acceleration,curvature,s\n0,0.1,0,1,0.25,,,0\n1,1.1,0,1,0.25,,,1\n"
    );
    let (back, _) = parse(&text, &CsvOptions::default()).unwrap();
    assert_eq!(back.samples(), tr.samples());
}
