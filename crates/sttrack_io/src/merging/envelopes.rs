//! Envelope files: each vehicle's tracking-error envelope, by hand, from a judged run's
//! `summary.json` or from a sweep's results at a quantile.

use super::{MergeFileError, read_text, syntax};
use crate::evaluation::read_summary_json;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use sttrack::merging::{Envelope, MergeError};

/// One envelope-file entry: the three values, or a `summary.json` to take them from.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EnvelopeEntry {
    /// Largest lead, m.
    pub max_lead_m: Option<f64>,
    /// Largest lag, m.
    pub max_lag_m: Option<f64>,
    /// Largest absolute lateral deviation, m.
    pub max_lateral_m: Option<f64>,
    /// A judged run's `summary.json` (relative to the envelope file).
    pub summary: Option<PathBuf>,
    /// A sweep directory (`sttrack sweep --out DIR`, relative to the envelope file): the
    /// envelope is the [`EnvelopeEntry::quantile`] over its successful cases of each case's
    /// largest lead, largest lag and largest |lateral|.
    pub sweep: Option<PathBuf>,
    /// Quantile over the sweep's cases, 0..1 (default 0.999, i.e. p99.9 over seeds).
    pub quantile: Option<f64>,
    /// Only the sweep cases whose parameters have these values (for example
    /// `where = { controller = "paper" }`), compared as the grid writes them.
    #[serde(rename = "where", default)]
    #[schemars(with = "BTreeMap<String, serde_json::Value>")]
    pub filter: BTreeMap<String, toml::Value>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct EnvelopeFileToml {
    default: Option<EnvelopeEntry>,
    #[serde(default)]
    vehicles: BTreeMap<String, EnvelopeEntry>,
}

/// Resolved envelopes: a default and per-vehicle values.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelopes {
    /// The file they came from (for messages).
    pub path: PathBuf,
    /// For vehicles without their own entry.
    pub default: Option<Envelope>,
    /// Per vehicle id.
    pub vehicles: BTreeMap<String, Envelope>,
}

impl Envelopes {
    /// The envelope of vehicle `id`: its own entry, else the default, else an error.
    pub fn get(&self, id: &str) -> Result<Envelope, MergeFileError> {
        self.vehicles
            .get(id)
            .copied()
            .or(self.default)
            .ok_or_else(|| MergeFileError::Merge {
                path: self.path.clone(),
                source: MergeError::MissingEnvelope {
                    vehicle: id.into(),
                    reason: "no [vehicles.<id>] entry and no [default]".into(),
                },
            })
    }
}

pub(super) fn resolve_entry(
    path: &Path,
    vehicle: &str,
    e: &EnvelopeEntry,
) -> Result<Envelope, MergeFileError> {
    let merge = |source| MergeFileError::Merge {
        path: path.into(),
        source,
    };
    if let Some(dir) = &e.sweep {
        if e.summary.is_some()
            || e.max_lead_m.is_some()
            || e.max_lag_m.is_some()
            || e.max_lateral_m.is_some()
        {
            return Err(syntax(
                path,
                format!(
                    "vehicle `{vehicle}`: give `sweep` alone, without `summary` or max_* values"
                ),
            ));
        }
        let dir = path.parent().unwrap_or(Path::new(".")).join(dir);
        let env =
            envelope_from_sweep(&dir, e.quantile.unwrap_or(0.999), &e.filter).map_err(|m| {
                syntax(
                    path,
                    format!("vehicle `{vehicle}`: sweep {}: {m}", dir.display()),
                )
            })?;
        env.validate(vehicle).map_err(merge)?;
        return Ok(env);
    }
    if let Some(summary) = &e.summary {
        if e.max_lead_m.is_some() || e.max_lag_m.is_some() || e.max_lateral_m.is_some() {
            return Err(syntax(
                path,
                format!(
                    "vehicle `{vehicle}`: give either `summary` or the three max_* values, not both"
                ),
            ));
        }
        let file = path.parent().unwrap_or(Path::new(".")).join(summary);
        let report = read_summary_json(&file).map_err(|source| MergeFileError::Summary {
            path: path.into(),
            vehicle: vehicle.into(),
            source,
        })?;
        return Envelope::from_summary(&report.summary, vehicle).map_err(merge);
    }
    let need = |field: &'static str, v: Option<f64>| {
        v.ok_or_else(|| {
            merge(MergeError::MissingEnvelope {
                vehicle: vehicle.into(),
                reason: format!("`{field}` is missing"),
            })
        })
    };
    let env = Envelope {
        max_lead_m: need("max_lead_m", e.max_lead_m)?,
        max_lag_m: need("max_lag_m", e.max_lag_m)?,
        max_lateral_m: need("max_lateral_m", e.max_lateral_m)?,
    };
    env.validate(vehicle).map_err(merge)?;
    Ok(env)
}

/// The `q`-quantile over a sweep's successful cases (optionally only those whose parameters
/// match `filter`) of each case's largest lead (`lead_lag_max`, floored at 0), largest lag
/// (`−lead_lag_min`, floored at 0) and largest |lateral| (`lateral_max_abs`).
pub fn envelope_from_sweep(
    dir: &Path,
    q: f64,
    filter: &BTreeMap<String, toml::Value>,
) -> Result<Envelope, String> {
    if !(0.0..=1.0).contains(&q) {
        return Err(format!("quantile {q} is not within 0..1"));
    }
    let (manifest, _, rows) = crate::results::read_dir(dir).map_err(|e| e.to_string())?;
    let col = |name: &str| {
        manifest
            .metrics
            .iter()
            .position(|m| m == name)
            .ok_or_else(|| format!("no `{name}` column"))
    };
    let (lmax, lmin, lat) = (
        col("lead_lag_max")?,
        col("lead_lag_min")?,
        col("lateral_max_abs")?,
    );
    let want = |v: &toml::Value| match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    };
    let (mut lead, mut lag, mut lateral) = (Vec::new(), Vec::new(), Vec::new());
    for row in &rows {
        let keep = filter.iter().all(|(k, v)| {
            row.case
                .get(k)
                .is_some_and(|have| have.canonical() == want(v))
        });
        let Ok(m) = &row.result else { continue };
        if !keep {
            continue;
        }
        let get = |i: usize| m.get(i).copied().filter(|x| x.is_finite());
        if let (Some(a), Some(b), Some(c)) = (get(lmax), get(lmin), get(lat)) {
            lead.push(a.max(0.0));
            lag.push((-b).max(0.0));
            lateral.push(c);
        }
    }
    if lead.is_empty() {
        return Err("no successful case matches".into());
    }
    use sttrack::metrics::quantile;
    Ok(Envelope {
        max_lead_m: quantile(&mut lead, q),
        max_lag_m: quantile(&mut lag, q),
        max_lateral_m: quantile(&mut lateral, q),
    })
}

/// Parses envelope-file text; `path` names it and anchors relative `summary` paths.
pub fn parse_envelopes(text: &str, path: &Path) -> Result<Envelopes, MergeFileError> {
    let raw: EnvelopeFileToml = toml::from_str(text).map_err(|e| syntax(path, e))?;
    let default = raw
        .default
        .as_ref()
        .map(|e| resolve_entry(path, "default", e))
        .transpose()?;
    let mut vehicles = BTreeMap::new();
    for (id, e) in &raw.vehicles {
        vehicles.insert(id.clone(), resolve_entry(path, id, e)?);
    }
    Ok(Envelopes {
        path: path.into(),
        default,
        vehicles,
    })
}

/// Reads an envelope file.
pub fn read_envelopes(path: &Path) -> Result<Envelopes, MergeFileError> {
    parse_envelopes(&read_text(path)?, path)
}
