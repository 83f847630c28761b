//! A file's TOML table against the JSON schema of the serde type that reads it (schemars):
//! every missing and unknown key of every table reported at once ([`check_table`]) before
//! serde, which stops at the first, and the schema as reference rows for the book
//! ([`schema_rows`]).

use super::keys::{Walker, first_line, schema_defs, unit_of};
use serde_json::Value as Json;

/// The variants of an internally tagged enum (`#[serde(tag = "rule")]`): the tag's name and
/// each variant's tag value with its object schema.
fn tagged<'a: 'b, 'b>(w: &Walker<'a>, s: &'b Json) -> Option<(String, Vec<(String, &'b Json)>)> {
    let alts = s.get("oneOf").or_else(|| s.get("anyOf"))?.as_array()?;
    let mut tag: Option<String> = None;
    let mut out = Vec::new();
    for a in alts {
        let a = w.resolve(a);
        let props = a.get("properties")?.as_object()?;
        let (name, value) = props.iter().find_map(|(k, p)| {
            w.resolve(p)
                .get("const")
                .and_then(Json::as_str)
                .map(|c| (k.clone(), c.to_string()))
        })?;
        if tag.as_ref().is_some_and(|t| *t != name) {
            return None;
        }
        tag = Some(name);
        out.push((value, a));
    }
    Some((tag?, out))
}

/// The names of an object schema's properties, in schema order.
fn property_names(s: &Json) -> Vec<String> {
    s.get("properties")
        .and_then(Json::as_object)
        .map(|p| p.keys().cloned().collect())
        .unwrap_or_default()
}

fn required(s: &Json) -> Vec<String> {
    s.get("required")
        .and_then(Json::as_array)
        .map(|r| {
            r.iter()
                .filter_map(Json::as_str)
                .map(str::to_string)
                .collect()
        })
        .unwrap_or_default()
}

/// Where in the file a table is: its dotted path (array entries 1-based, `mainline #2`) and,
/// inside a tagged variant, the tag (`rule = "rss"`).
#[derive(Clone, Default)]
struct Place {
    path: String,
    tag: Option<String>,
}

impl Place {
    fn child(&self, key: &str) -> Self {
        Self {
            path: if self.path.is_empty() {
                key.to_string()
            } else {
                format!("{}.{key}", self.path)
            },
            tag: None,
        }
    }
    fn entry(&self, i: usize) -> Self {
        Self {
            path: format!("{} #{}", self.path, i + 1),
            tag: None,
        }
    }
    fn label(&self) -> String {
        let base = if self.path.is_empty() {
            "the top level".to_string()
        } else {
            format!("[{}]", self.path)
        };
        match &self.tag {
            Some(t) => format!("{base} with {t}"),
            None => base,
        }
    }
}

fn ticked(names: &[String]) -> String {
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

struct Checker<'a> {
    w: Walker<'a>,
    problems: Vec<String>,
}

impl Checker<'_> {
    fn value(&mut self, at: &Place, schema: &Json, v: &toml::Value) {
        let s = self.w.non_null(schema);
        if let (Some((tag, variants)), toml::Value::Table(t)) = (tagged(&self.w, s), v) {
            match t.get(&tag) {
                None => self.problems.push(format!(
                    "{} is missing `{tag}` (one of {})",
                    at.label(),
                    variants
                        .iter()
                        .map(|(name, _)| format!("\"{name}\""))
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
                Some(toml::Value::String(name)) => {
                    if let Some((_, variant)) = variants.iter().find(|(n, _)| n == name) {
                        let place = Place {
                            tag: Some(format!("{tag} = \"{name}\"")),
                            ..at.clone()
                        };
                        self.table(&place, variant, t);
                    }
                    // an unknown tag value: serde names it and the accepted ones
                }
                Some(_) => {}
            }
            return;
        }
        match (s.get("type").and_then(Json::as_str), v) {
            (Some("object"), toml::Value::Table(t)) => self.table(at, s, t),
            (Some("object"), toml::Value::Array(a))
                if s.get("properties").is_some() && a.iter().all(toml::Value::is_table) =>
            {
                let given = match a.len() {
                    1 => "is an array of tables".to_string(),
                    n => format!("is given {n} times"),
                };
                let mut msg = format!("[[{}]] {given}: expected one [{}] table", at.path, at.path);
                if let Some(why) = schema
                    .get("single")
                    .or_else(|| s.get("single"))
                    .and_then(Json::as_str)
                {
                    msg.push_str(&format!(" ({why})"));
                }
                self.problems.push(msg);
            }
            (Some("array"), toml::Value::Array(a)) => {
                if let Some(items) = s.get("items") {
                    for (i, item) in a.iter().enumerate() {
                        self.value(&at.entry(i), items, item);
                    }
                }
            }
            (Some("array"), toml::Value::Table(_))
                if s.get("items")
                    .is_some_and(|i| self.w.non_null(i).get("properties").is_some()) =>
            {
                self.problems.push(format!(
                    "[{}] is one table: expected an array of tables, [[{}]] for each entry",
                    at.path, at.path
                ));
            }
            // a value of the wrong type: serde names it and the expected type
            _ => {}
        }
    }

    fn table(&mut self, at: &Place, s: &Json, t: &toml::Table) {
        let props = s.get("properties").and_then(Json::as_object);
        let missing: Vec<String> = required(s)
            .into_iter()
            .filter(|k| !t.contains_key(k))
            .collect();
        if !missing.is_empty() {
            self.problems
                .push(format!("{} is missing {}", at.label(), ticked(&missing)));
        }
        let additional = s.get("additionalProperties");
        let mut unknown = Vec::new();
        for (k, v) in t {
            match props.and_then(|p| p.get(k)) {
                Some(sub) => self.value(&at.child(k), sub, v),
                None => match additional {
                    Some(Json::Bool(false)) => unknown.push(k.clone()),
                    Some(sub @ Json::Object(_)) => self.value(&at.child(k), sub, v),
                    _ => {}
                },
            }
        }
        if !unknown.is_empty() {
            self.problems.push(format!(
                "{} has unknown {} (expected {})",
                at.label(),
                ticked(&unknown),
                ticked(&property_names(s))
            ));
        }
    }
}

/// Checks `table` against `schema` (from `schemars::schema_for!`): every required key that is
/// missing and every key an object without extra keys does not know, in every table, plus a
/// table given as an array of tables (`[[ramp]]` twice where one `[ramp]` is expected; a
/// field's schema extension `"single"` says why) and one table where an array of tables is
/// expected. `Err` is one line listing them all (`[spacing] with rule = "rss" is missing
/// `response_time_s`, …; [mainline #2] is missing `speed_mps``); values of a wrong type are
/// left to serde, which names them.
pub fn check_table(schema: &schemars::Schema, table: &toml::Table) -> Result<(), String> {
    let value = schema.as_value();
    let mut c = Checker {
        w: Walker::new(schema_defs(value)),
        problems: Vec::new(),
    };
    let root = c.w.non_null(value);
    c.table(&Place::default(), root, table);
    if c.problems.is_empty() {
        Ok(())
    } else {
        Err(c.problems.join("; "))
    }
}

/// One key of a file's schema, for the book.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct SchemaRow {
    /// Dotted key; `[]` after an array of tables (`mainline[].id`), `<id>` for a map's keys
    /// (`envelopes.vehicles.<id>.max_lead_m`).
    pub key: String,
    /// The value's type (as `sttrack settings` shows it: `number`, `string or integer`,
    /// `array of 2 number`, `time_gap | rss`).
    #[serde(rename = "type")]
    pub kind: String,
    /// The SI unit (from the name's suffix or the schema's `unit`), empty if none.
    pub unit: String,
    /// `required`, `default X` or `optional`.
    pub need: String,
    /// The tag value the key belongs to (`rule = "rss"`), empty outside a tagged variant.
    pub when: String,
    /// The first paragraph of the field's documentation.
    pub doc: String,
}

fn row_need(parent_required: &[String], name: &str, sub: &Json) -> String {
    if parent_required.iter().any(|r| r == name) {
        return "required".into();
    }
    match sub.get("default") {
        None | Some(Json::Null) => "optional".into(),
        Some(Json::String(x)) => format!("default `\"{x}\"`"),
        Some(other) => format!("default `{other}`"),
    }
}

struct Rows<'a> {
    w: Walker<'a>,
    out: Vec<SchemaRow>,
}

impl Rows<'_> {
    fn object(&mut self, prefix: &str, when: &str, s: &Json) {
        let req = required(s);
        let Some(props) = s.get("properties").and_then(Json::as_object) else {
            return;
        };
        for (name, sub) in props {
            let key = super::keys::child_key(prefix, name);
            let doc = sub
                .get("description")
                .or_else(|| self.w.non_null(sub).get("description"))
                .and_then(Json::as_str)
                .map(first_line)
                .unwrap_or_default();
            let need = row_need(&req, name, sub);
            self.field(&key, when, sub, need, doc);
        }
    }

    fn field(&mut self, key: &str, when: &str, sub: &Json, need: String, doc: String) {
        let target = self.w.non_null(sub).clone();
        let nested = |t: &Json| t.get("properties").is_some();
        let row = |kind: String, key: String| SchemaRow {
            unit: unit_of(&key, sub),
            key,
            kind,
            need: need.clone(),
            when: when.to_string(),
            doc: doc.clone(),
        };
        if let Some((tag, variants)) = tagged(&self.w, &target) {
            let names: Vec<&str> = variants.iter().map(|(n, _)| n.as_str()).collect();
            self.out.push(SchemaRow {
                // a tagged table always needs its tag
                need: "required".into(),
                ..row(names.join(" | "), format!("{key}.{tag}"))
            });
            let variants: Vec<(String, Json)> =
                variants.into_iter().map(|(n, v)| (n, v.clone())).collect();
            for (name, mut v) in variants {
                if let Some(p) = v.get_mut("properties").and_then(Json::as_object_mut) {
                    p.remove(&tag);
                }
                self.object(key, &format!("{tag} = \"{name}\""), &v);
            }
            return;
        }
        if nested(&target) {
            return self.object(key, when, &target);
        }
        let item = target.get("items").map(|i| self.w.non_null(i).clone());
        if let Some(item) = item.filter(|i| nested(i) || tagged(&self.w, i).is_some()) {
            self.out
                .push(row("array of tables".into(), key.to_string()));
            let (need, doc) = (String::from("required"), String::new());
            return self.field(&format!("{key}[]"), when, &item, need, doc);
        }
        let map = (target.get("additionalProperties")).map(|a| self.w.non_null(a).clone());
        if let Some(map) = map.filter(|a| nested(a)) {
            return self.object(&format!("{key}.<id>"), when, &map);
        }
        let kind = self.w.kind(sub);
        self.out.push(row(kind, key.to_string()));
    }
}

/// The keys of `schema` as reference rows, in schema order (nested tables, arrays of tables
/// and tagged variants expanded).
pub fn schema_rows(schema: &schemars::Schema) -> Vec<SchemaRow> {
    let value = schema.as_value();
    let mut r = Rows {
        w: Walker::new(schema_defs(value)),
        out: Vec::new(),
    };
    r.object("", "", value);
    r.out
}
