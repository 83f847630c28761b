//! The one settings vocabulary: every listed key is accepted, profiles and fields combine in
//! either order, short forms resolve to canonical keys, and the generated reference page is
//! current.

use sttrack::closed_loop::RunSetup;
use sttrack_io::scenario::ScenarioSource;
use sttrack_io::settings::{
    ALIASES, SettingsError, all_settings, canonical_key, closed_loop_settings, resolve_overrides,
    scenario_settings, settings_markdown, setup_to_json,
};

/// A value different from `default` of the same type that every setting accepts (a small
/// relative change for numbers, the other boolean, another accepted name for choices).
fn changed(kind: &str, default: &str) -> Option<String> {
    if kind.contains(" | ") {
        return kind
            .split(" | ")
            .find(|n| *n != default)
            .map(str::to_string);
    }
    match kind {
        "boolean" => Some(if default == "true" { "false" } else { "true" }.to_string()),
        "integer" => default.parse::<u64>().ok().map(|d| (d + 1).to_string()),
        "number" => {
            let d: f64 = default.parse().ok()?;
            Some(if d.is_infinite() {
                "5".to_string()
            } else if d == 0.0 {
                "0.01".to_string()
            } else {
                format!("{}", d * 1.01)
            })
        }
        _ => None,
    }
}

#[test]
fn every_closed_loop_key_is_accepted_with_its_default_and_changes_only_itself() {
    let keys = closed_loop_settings();
    assert!(keys.len() > 60, "{} keys", keys.len());
    let base = setup_to_json(&RunSetup::default());
    let mut changed_count = 0;
    for k in &keys {
        // the default itself round-trips to the default settings
        let s = resolve_overrides([(k.key.as_str(), k.default.as_str())])
            .unwrap_or_else(|e| panic!("{}={}: {e}", k.key, k.default));
        assert_eq!(setup_to_json(&s), base, "{} = its default", k.key);
        if k.key.ends_with(".name") && k.kind == "string" || k.kind.starts_with("array") {
            continue;
        }
        let Some(v) = changed(&k.kind, &k.default) else {
            panic!("{}: no test value for type {}", k.key, k.kind);
        };
        // profile keys change many fields at once; every other key changes exactly one
        let s = match resolve_overrides([(k.key.as_str(), v.as_str())]) {
            Ok(s) => s,
            // a changed value may be out of the setting's range; the error must name the key
            Err(SettingsError::Invalid(m)) => {
                panic!("{}={v}: rejected as invalid: {m}", k.key)
            }
            Err(e) => panic!("{}={v}: {e}", k.key),
        };
        let after = setup_to_json(&s);
        let diff: Vec<&String> = after
            .iter()
            .filter(|(key, val)| base.get(*key) != Some(*val))
            .map(|(key, _)| key)
            .collect();
        if [
            "vehicle.preset",
            "controller.name",
            "simulation.localisation.profile",
        ]
        .contains(&k.key.as_str())
        {
            assert!(diff.len() > 1, "{}: {diff:?}", k.key);
        } else if k.key == "controller.model.preset" {
            // `default` as the model of the default plant: the same values, another name
            assert_eq!(diff, vec![&k.key], "{}={v}", k.key);
        } else if k.key == "simulation.localisation.latency_s" {
            // the controller is told the localisation's latency unless set on its own
            assert_eq!(
                diff,
                vec!["controller.nominal_latency_s", k.key.as_str()],
                "{}={v}",
                k.key
            );
        } else if let Some(field) = k.key.strip_prefix("vehicle.") {
            // the model follows the plant unless it names its own preset
            let model_key = format!("controller.model.{field}");
            assert_eq!(diff, vec![&model_key, &k.key], "{}={v}", k.key);
        } else {
            assert_eq!(diff, vec![&k.key], "{}={v}", k.key);
        }
        changed_count += 1;
    }
    assert!(changed_count > 55);
}

#[test]
fn every_scenario_key_is_known_to_the_schema() {
    let keys = scenario_settings();
    for want in [
        "profile.desired_speed",
        "profile.noise.seed",
        "road.from_station",
        "sampling.dt",
        "target.recorded",
    ] {
        assert!(keys.iter().any(|k| k.key == want), "{want} not listed");
    }
    for k in &keys {
        let mut src = ScenarioSource::open("straight_20").unwrap();
        let value = if k.default.is_empty() {
            "1"
        } else {
            k.default.as_str()
        };
        src.set(&k.key, value).unwrap();
        if let Err(e) = src.parse() {
            let m = e.to_string();
            assert!(!m.contains("unknown"), "{}={value}: {m}", k.key);
        }
    }
}

#[test]
fn profiles_and_fields_combine_in_either_order() {
    let a = resolve_overrides([("vehicle", "bmw320i"), ("vehicle.mass_kg", "1800")]).unwrap();
    let b = resolve_overrides([("vehicle.mass_kg", "1800"), ("vehicle", "bmw320i")]).unwrap();
    assert_eq!(a, b);
    assert_eq!((a.vehicle.mass_kg, a.vehicle.lf_m), (1800.0, 1.156));
    // the case the issue reports: a profile then one of its fields, both orders
    for pairs in [
        [
            ("localisation", "real-vehicle"),
            ("simulation.localisation.latency_s", "0.1"),
        ],
        [
            ("localisation.latency_s", "0.1"),
            ("localisation", "real-vehicle"),
        ],
    ] {
        let s = resolve_overrides(pairs).unwrap();
        assert_eq!(s.sim.localisation.latency_s, 0.1);
        assert_eq!(s.sim.localisation.position_sigma_m, 0.02);
        assert_eq!(s.presets.localisation, "real-vehicle");
    }
    // and through a scenario file's section plus --set on top
    let mut src = ScenarioSource::open("highway100").unwrap();
    src.set("localisation", "real-vehicle").unwrap();
    src.set("simulation.localisation.latency_s", "100ms")
        .unwrap();
    src.set("controller", "speed-pid").unwrap();
    src.set("comp.t_omega", "2.5").unwrap();
    let s = src.parse().unwrap().run_setup().unwrap();
    assert_eq!(s.sim.localisation.latency_s, 0.1);
    assert_eq!(s.controller.compensation.t_omega_s, 2.5);
    assert!(!s.controller.longitudinal.station_loop);
}

/// `vehicle.*` is the plant, `controller.model.*` the controller's model: a copy of the plant
/// after its overrides unless a model preset is named; model presets and fields combine in
/// either order like the other profiles.
#[test]
fn plant_and_model_are_separate_settings() {
    let s = resolve_overrides([("vehicle.mass_kg", "1800")]).unwrap();
    assert_eq!(
        (s.vehicle.mass_kg, s.controller_model().mass_kg),
        (1800.0, 1800.0)
    );
    assert!(s.model.is_none(), "a copy of the plant is stored as None");
    for pairs in [
        [("controller.model", "default"), ("vehicle.mass_kg", "1800")],
        [("vehicle.mass_kg", "1800"), ("controller.model", "default")],
    ] {
        let s = resolve_overrides(pairs).unwrap();
        assert_eq!(
            (s.vehicle.mass_kg, s.controller_model().mass_kg),
            (1800.0, 1500.0)
        );
        assert_eq!(s.presets.model, "default");
    }
    for pairs in [
        [
            ("controller.model.cf_n_per_rad", "77000"),
            ("vehicle", "bmw320i"),
        ],
        [
            ("vehicle", "bmw320i"),
            ("controller.model.cf_n_per_rad", "77000"),
        ],
    ] {
        let s = resolve_overrides(pairs).unwrap();
        let m = s.controller_model();
        assert_eq!((m.cf_n_per_rad, m.mass_kg), (77000.0, 1093.0));
        assert_eq!(
            s.vehicle.cf_n_per_rad,
            sttrack::vehicle::VehicleParams::bmw320i().cf_n_per_rad
        );
    }
    let s = resolve_overrides([
        ("vehicle", "lincoln-mkz"),
        ("controller.model", "bmw320i"),
        ("controller.model.mass_kg", "1200"),
    ])
    .unwrap();
    assert_eq!(s.vehicle.mass_kg, 2080.0);
    assert_eq!(
        (s.controller_model().mass_kg, s.controller_model().lf_m),
        (1200.0, 1.156)
    );
    // run.json's flat settings hold both
    let j = setup_to_json(&s);
    assert_eq!(j["vehicle.mass_kg"], 2080.0);
    assert_eq!(j["controller.model.mass_kg"], 1200.0);
    assert_eq!(j["controller.model.preset"], "bmw320i");
    let e = resolve_overrides([("controller.model", "tank")]).unwrap_err();
    assert!(e.to_string().contains("tank"), "{e}");
    let e = resolve_overrides([("controller.model.mass_kgg", "1")]).unwrap_err();
    assert!(e.to_string().contains("controller.model.mass_kg"), "{e}");
    // a scenario file's [controller.model] table
    let mut src = ScenarioSource::open("highway100").unwrap();
    src.set("controller.model.steer_delay_s", "0.2").unwrap();
    src.set("vehicle.steer_delay_s", "0.15").unwrap();
    let s = src.parse().unwrap().run_setup().unwrap();
    assert_eq!(
        (s.vehicle.steer_delay_s, s.controller_model().steer_delay_s),
        (0.15, 0.2)
    );
}

/// The latency the controller is told follows the localisation's (after its overrides, in
/// either order) unless given.
#[test]
fn nominal_latency_follows_the_localisation_unless_given() {
    for pairs in [
        [
            ("localisation", "real-vehicle"),
            ("localisation.latency_s", "0.1"),
        ],
        [
            ("localisation.latency_s", "0.1"),
            ("localisation", "real-vehicle"),
        ],
    ] {
        let s = resolve_overrides(pairs).unwrap();
        assert_eq!(s.controller.nominal_latency_s, None);
        assert_eq!(setup_to_json(&s)["controller.nominal_latency_s"], 0.1);
    }
    let s = resolve_overrides([("localisation", "real-vehicle")]).unwrap();
    assert_eq!(setup_to_json(&s)["controller.nominal_latency_s"], 0.05);
    let s = resolve_overrides([
        ("controller.nominal_latency_s", "80ms"),
        ("localisation", "real-vehicle"),
    ])
    .unwrap();
    assert_eq!(s.controller.nominal_latency_s, Some(0.08));
    let s = resolve_overrides([("controller.latency_compensation", "false")]).unwrap();
    assert!(!s.controller.latency_compensation);
}

#[test]
fn quantities_with_units_by_suffix() {
    let s = resolve_overrides([
        ("localisation.latency_s", "50ms"),
        ("initial.speed_mps", "-36km/h"),
        ("vehicle.max_accel_mps2", "0.2g"),
        ("simulation.initial.lateral_m", "20cm"),
    ])
    .unwrap();
    assert_eq!(s.sim.localisation.latency_s, 0.05);
    assert_eq!(s.sim.initial.speed_mps, -10.0);
    assert!((s.vehicle.max_accel_mps2 - 0.2 * 9.806_65).abs() < 1e-15);
    assert_eq!(s.sim.initial.lateral_m, 0.2);
    let e = resolve_overrides([("localisation.latency_s", "50 furlongs")]).unwrap_err();
    assert!(
        e.to_string().contains("simulation.localisation.latency_s"),
        "{e}"
    );
}

#[test]
fn unknown_keys_name_the_nearest_valid_ones() {
    let e = resolve_overrides([("vehicle.mas_kg", "1")]).unwrap_err();
    let SettingsError::UnknownKey { key, nearest } = &e else {
        panic!("{e}");
    };
    assert_eq!(key, "vehicle.mas_kg");
    assert_eq!(nearest.first().map(String::as_str), Some("vehicle.mass_kg"));
    let mut src = ScenarioSource::open("straight_20").unwrap();
    let e = src.set("lqr.rr", "3").unwrap_err().to_string();
    assert!(e.contains("controller.lqr.r"), "{e}");
    let e = src.set("vehicle.foo", "3").unwrap_err().to_string();
    assert!(e.contains("sttrack settings"), "{e}");
}

#[test]
fn bad_values_name_the_key_and_the_type() {
    for (k, v, want) in [
        ("seed", "-3", "simulation.seed"),
        ("comp.enabled", "maybe", "true or false"),
        ("lqr.q", "1,2,3", "4 comma-separated numbers"),
        ("controller.lateral", "mpc-ish", "controller.lateral"),
        ("vehicle", "tank", "unknown vehicle `tank`"),
        (
            "vehicle.steer_delay_s",
            "1e9",
            "vehicle parameter `steer_delay_s`",
        ),
        (
            "simulation.localisation.latency_s",
            "20",
            "simulation.localisation.latency_s",
        ),
    ] {
        let e = resolve_overrides([(k, v)]).unwrap_err().to_string();
        assert!(e.contains(want), "{k}={v}: {e}");
    }
    let s = resolve_overrides([("lqr.q", "2,0,1,0"), ("lqr.q3", "0.5")]).unwrap();
    assert_eq!(s.controller.lqr.q, [2.0, 0.0, 1.0, 0.5]);
}

#[test]
fn aliases_resolve_to_listed_keys() {
    let listed: Vec<String> = all_settings().into_iter().map(|k| k.key).collect();
    for (short, long) in ALIASES {
        if short.ends_with('.') {
            assert!(
                listed.iter().any(|k| k.starts_with(long)),
                "{short} → {long}: no listed key"
            );
        } else {
            let c = canonical_key(short);
            let base = c.trim_end_matches(|ch: char| ch.is_ascii_digit() || ch == '.');
            assert!(
                listed.iter().any(|k| k == &c || k == base),
                "{short} → {c} not listed"
            );
        }
    }
}

/// `docs/src/settings.md` is `sttrack settings --format markdown`; regenerate it with
/// `cargo run --release -- settings --format markdown > docs/src/settings.md`.
#[test]
fn the_reference_page_is_current() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/src/settings.md");
    let page = std::fs::read_to_string(path).unwrap_or_default();
    assert!(
        page == settings_markdown(&all_settings()),
        "docs/src/settings.md is out of date: run `cargo run --release -- settings --format markdown > docs/src/settings.md`"
    );
}
