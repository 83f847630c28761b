use super::*;
use sttrack::planning::Sampling;
use sttrack::road::ReferencePath;

fn inline(extra: &str) -> ScenarioSource {
    let text = format!(
        "description = \"t\"\n[road]\nelements = [{{ kind = \"line\", length = 100.0 }}, {{ kind = \"arc\", length = 50.0, curvature = 0.02 }}]\n{extra}"
    );
    ScenarioSource::from_text(&text, "t.toml", Origin::Builtin("t")).unwrap()
}

#[test]
fn quantities_accept_units() {
    let src = inline(
        "[profile]\ndesired_speed = \"36km/h\"\ninitial_speed = 2\nmax_accel = \"0.1g\"\nmax_jerk = \"none\"\n\
         max_lateral_accel = 1.5\ngrid_step = \"25cm\"\ndecel_start = 120\n[profile.noise]\namplitude = \"3%\"\n\
         correlation_time = \"2500ms\"\n[sampling]\nspacing = \"0.5m\"\n",
    );
    let s = src.parse().unwrap();
    let p = &s.profile;
    assert_eq!(p.desired_speed, 10.0);
    assert_eq!(p.initial_speed, 2.0);
    assert!((p.max_accel - 0.980665).abs() < 1e-12);
    assert_eq!(p.max_jerk, None);
    assert_eq!(p.max_lateral_accel, Some(1.5));
    assert_eq!(p.grid_step, 0.25);
    assert_eq!(p.decel_start, DecelStartField::Station(120.0));
    let n = p.noise.unwrap();
    assert_eq!((n.amplitude, n.correlation_time, n.seed), (0.03, 2.5, 7));
    assert_eq!(s.sampling().unwrap(), Sampling::Distance { spacing: 0.5 });
    // defaults
    let d = inline("").parse().unwrap();
    assert_eq!(d.profile, ProfileSection::default());
    assert_eq!(d.sampling().unwrap(), Sampling::Time { dt: 0.01 });
    assert_eq!(d.name.as_deref(), Some("t"));
}

#[test]
fn bad_values_and_unknown_fields_are_named() {
    let e = inline("[profile]\ndesired_speed = \"10 furlongs\"\n")
        .parse()
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown speed unit `furlongs`"), "{e}");
    let e = inline("[profile]\ndesired_sped = 3\n")
        .parse()
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown field `desired_sped`"), "{e}");
    let e = inline("[sampling]\ndt = 0.1\nspacing = 1\n")
        .parse()
        .unwrap()
        .sampling()
        .unwrap_err()
        .to_string();
    assert!(e.contains("not both"), "{e}");
    let e = ScenarioSource::from_text("road = [", "x.toml", Origin::Builtin("x"))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("x.toml: "), "{e}");
}

#[test]
fn overrides_apply_dotted_keys() {
    let mut src = inline("[profile]\ndesired_speed = 10.0\n");
    src.set("profile.desired_speed", "72km/h").unwrap();
    src.set("profile.noise.seed", "8").unwrap(); // creates [profile.noise]
    src.set("road.elements.0.length", "150").unwrap();
    src.set("sampling.dt", "0.05").unwrap();
    src.set_all(&["profile.max_jerk=none", "description = hello world"])
        .unwrap();
    let s = src.parse().unwrap();
    assert_eq!(s.profile.desired_speed, 20.0);
    assert_eq!(s.profile.noise.unwrap().seed, 8);
    assert_eq!(s.profile.max_jerk, None);
    assert_eq!(s.description, "hello world");
    assert_eq!(s.sampling().unwrap(), Sampling::Time { dt: 0.05 });
    let road = s.load_road(None).unwrap();
    assert!((road.length() - 200.0).abs() < 1e-9);

    // an unknown key is an error naming it
    let mut src = inline("");
    src.set("profile.noise.sed", "3").unwrap();
    let e = src.parse().unwrap_err();
    assert!(
        matches!(&e, ScenarioError::UnknownKey { key, .. } if key == "profile.noise.sed"),
        "{e}"
    );
    // walking into a value or past an array's end
    let mut src = inline("");
    let e = src.set("description.x", "1").unwrap_err().to_string();
    assert!(e.contains("`description` is a value"), "{e}");
    let e = src
        .set("road.elements.5.length", "1")
        .unwrap_err()
        .to_string();
    assert!(e.contains("has 2 entries"), "{e}");
    assert!(split_set("novalue").is_err());
    assert_eq!(parse_value("7"), toml::Value::Integer(7));
    assert_eq!(parse_value("0.5"), toml::Value::Float(0.5));
    assert_eq!(parse_value("true"), toml::Value::Boolean(true));
    assert_eq!(
        parse_value("100km/h"),
        toml::Value::String("100km/h".into())
    );
    assert_eq!(parse_value("\"7\""), toml::Value::String("7".into()));
}

#[test]
fn road_sources() {
    let e = inline("").parse().map(|mut s| {
        s.road.builtin = Some("m1k".into());
        s.load_road(None)
    });
    assert!(matches!(e, Ok(Err(ScenarioError::Invalid { .. }))));
    let mut s = inline("").parse().unwrap();
    s.road.elements = None;
    s.road.builtin = Some("nowhere".into());
    let e = s.load_road(None).unwrap_err().to_string();
    assert!(
        e.contains("builtin `nowhere` is unknown (known: m1k)"),
        "{e}"
    );
    // inline elements cut to a station range
    let mut s = inline("").parse().unwrap();
    s.road.from_station = Some(50.0);
    s.road.to_station = Some(120.0);
    let r = s.load_road(None).unwrap();
    assert!((r.start_station() - 50.0).abs() < 1e-12 && (r.length() - 70.0).abs() < 1e-9);
}

#[test]
fn every_builtin_parses_and_plans() {
    let list = list_builtins();
    assert_eq!(list.len(), 10);
    for (name, description) in &list {
        assert!(!description.is_empty(), "{name}");
        let src = ScenarioSource::open(name).unwrap();
        let s = src.parse().unwrap();
        let (road, target) = s.plan_target(None).unwrap();
        let last = target.samples().last().unwrap();
        assert!(
            (last.s.unwrap() - road.end_station()).abs() < 1e-9,
            "{name}: ends at {:?}",
            last.s
        );
        assert_eq!(last.v, 0.0, "{name}");
    }
    assert!(matches!(
        ScenarioSource::open("highway99"),
        Err(ScenarioError::Unknown { .. })
    ));
}
