//! Road and lanelet ids in scenario files: OpenDRIVE road ids are strings (`id="40"`), but a
//! user writes `road = 40`, `--set road.road=40` or `road=40` in Python; all mean the road
//! whose id is `40`. A route is a list of such ids (`route = [39, "1190", 40]`) or, as on the
//! command line, one comma-separated text (`--set road.route=39,1190,40`).

use serde::Deserializer;
use serde::de::{self, SeqAccess, Visitor};
use std::fmt;

/// An id given as a string or an integer, as its text.
struct IdVisitor;

impl<'de> Visitor<'de> for IdVisitor {
    type Value = String;
    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("an id (a string such as \"40\" or an integer such as 40)")
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<String, E> {
        Ok(v.to_string())
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<String, E> {
        Ok(v.to_string())
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<String, E> {
        Ok(v.to_string())
    }
}

/// A route: a sequence of ids, one comma-separated text of ids, or a single integer id.
struct IdsVisitor;

impl<'de> Visitor<'de> for IdsVisitor {
    type Value = Vec<String>;
    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(
            "a route: a list of ids ([39, \"1190\", 40]) or comma-separated ids (\"39,1190,40\")",
        )
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<String>, A::Error> {
        let mut out = Vec::new();
        while let Some(id) = seq.next_element_seed(IdSeed)? {
            out.push(id);
        }
        Ok(out)
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<Vec<String>, E> {
        let ids: Vec<String> = v.split(',').map(|p| p.trim().to_string()).collect();
        if ids.iter().any(String::is_empty) {
            return Err(E::custom(format!(
                "route `{v}` has an empty id (expected comma-separated ids such as 39,1190,40)"
            )));
        }
        Ok(ids)
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Vec<String>, E> {
        Ok(vec![v.to_string()])
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Vec<String>, E> {
        Ok(vec![v.to_string()])
    }
}

struct IdSeed;

impl<'de> de::DeserializeSeed<'de> for IdSeed {
    type Value = String;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<String, D::Error> {
        d.deserialize_any(IdVisitor)
    }
}

/// `Option<String>` id field: a string or an integer (see the module doc).
pub(crate) fn de_opt_id<'de, D: Deserializer<'de>>(d: D) -> Result<Option<String>, D::Error> {
    d.deserialize_any(IdVisitor).map(Some)
}

/// `Vec<String>` route field: a list of ids or comma-separated ids (see the module doc).
pub(crate) fn de_ids<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<String>, D::Error> {
    d.deserialize_any(IdsVisitor)
}

/// `Option<Vec<String>>` route field (see [`de_ids`]).
pub(crate) fn de_opt_ids<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<String>>, D::Error> {
    de_ids(d).map(Some)
}

/// The schema of an id: `string or integer`.
pub struct IdSchema;

impl schemars::JsonSchema for IdSchema {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "Id".into()
    }
    fn inline_schema() -> bool {
        true
    }
    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({ "type": ["string", "integer"] })
    }
}

/// The schema of a route: `array of string or integer` (comma-separated text is accepted too).
pub struct IdsSchema;

impl schemars::JsonSchema for IdsSchema {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "Ids".into()
    }
    fn inline_schema() -> bool {
        true
    }
    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({ "type": "array", "items": { "type": ["string", "integer"] } })
    }
}

#[cfg(test)]
mod tests {
    #[derive(serde::Deserialize, Debug, PartialEq)]
    struct T {
        #[serde(default, deserialize_with = "super::de_opt_id")]
        road: Option<String>,
        #[serde(default, deserialize_with = "super::de_opt_ids")]
        route: Option<Vec<String>>,
    }

    fn parse(text: &str) -> Result<T, String> {
        toml::from_str::<T>(text).map_err(|e| e.to_string())
    }

    #[test]
    fn ids_are_strings_or_integers_and_routes_lists_or_comma_text() {
        let ids = |v: &[&str]| Some(v.iter().map(|s| (*s).to_string()).collect::<Vec<_>>());
        let t = parse("road = 40\nroute = [39, \"1190\", 40]").unwrap();
        assert_eq!(t.road.as_deref(), Some("40"));
        assert_eq!(t.route, ids(&["39", "1190", "40"]));
        let t = parse("road = \"-1\"\nroute = \"39, 1190,40\"").unwrap();
        assert_eq!(t.road.as_deref(), Some("-1"));
        assert_eq!(t.route, ids(&["39", "1190", "40"]));
        assert_eq!(parse("route = 7").unwrap().route, ids(&["7"]));
        assert_eq!(
            parse("").unwrap(),
            T {
                road: None,
                route: None
            }
        );
        let e = parse("road = 4.5").unwrap_err();
        assert!(
            e.contains("invalid type: floating point `4.5`, expected an id (a string such as \"40\" or an integer such as 40)"),
            "{e}"
        );
        let e = parse("route = \"39,,40\"").unwrap_err();
        assert!(e.contains("route `39,,40` has an empty id"), "{e}");
    }

    /// `--set road.road=40` (the value read as the integer 40) is the road `id="40"` of CARLA's
    /// Town06, as `road.road="40"` is; `--set road.route=39,1190,40` is the route of three.
    #[test]
    fn set_road_ids_as_the_command_line_writes_them() {
        use crate::scenario::{Origin, ScenarioSource, split_set};
        use sttrack::road::ReferencePath;
        let town06 = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/fixtures/carla/Town06.xodr"
        );
        let scenario = |sets: &[&str]| {
            let mut s = ScenarioSource::from_text("", "t", Origin::CommandLine).unwrap();
            s.set_typed("road.file", toml::Value::String(town06.into()))
                .unwrap();
            for a in sets {
                let (k, v) = split_set(a).unwrap();
                s.set(k, v).unwrap();
            }
            s.parse().unwrap()
        };
        let int = scenario(&["road.road=40", "road.lane=-5"]);
        assert_eq!(int.road.road.as_deref(), Some("40"));
        let quoted = scenario(&["road.road=\"40\"", "road.lane=-5"]);
        let (a, b) = (
            int.load_road(None).unwrap(),
            quoted.load_road(None).unwrap(),
        );
        // Town06's road 40: <road length="4.7058000954686560e+2" id="40">
        assert!(
            (a.length() - 470.5800095468656).abs() < 1e-6,
            "{}",
            a.length()
        );
        assert_eq!(
            (a.length(), a.pose_at(100.0)),
            (b.length(), b.pose_at(100.0))
        );
        let route = scenario(&["road.route=39,1190,40", "road.lane=-5"]);
        assert_eq!(
            route.road.route.as_deref(),
            Some(&["39".to_string(), "1190".into(), "40".into()][..])
        );
        let list = scenario(&["road.route=[39, \"1190\", 40]", "road.lane=-5"]);
        assert_eq!(list.road.route, route.road.route);
    }
}
