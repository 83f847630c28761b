//! Parameter sweeps: grids, case enumeration, sharding and per-case seeds. The parallel executor
//! that runs the cases is `sttrack_io::executor::run_cases` (this crate runs no threads).
//!
//! # The grid language
//!
//! A grid is a list of *axes* separated by `;`. Each axis is `key=spec` where `key` is one of
//! the `--set` keys of `sttrack simulate` (dotted, e.g. `comp.t_omega`) and `spec` is one of
//!
//! | spec | meaning | example |
//! |---|---|---|
//! | `v1,v2,...` | a list of values | `controller=paper,dual-pid` |
//! | `a:step:b` | inclusive range `a + k·step` for `k = 0, 1, ...` while `≤ b` | `comp.t_omega=1:0.5:5` |
//! | `a..b` | inclusive integer range | `seed=1..200` |
//!
//! Values are typed like TOML scalars: `true`/`false`, integers, floats (anything with `.`, `e`
//! or `inf`-free decimal syntax) and strings (bare words such as `dual-pid` or `100km/h`, or
//! `"quoted"`). A token that looks like a number but does not parse (`1.2.3`, `1e`) is an error,
//! not a string. A float range is computed as `a + k·step` (never by accumulation) and each value
//! is rounded to the number of decimals written in `a` and `step`, so `0.1:0.1:0.3` gives exactly
//! `0.1, 0.2, 0.3`; if `a`, `step` and `b` are all integers the values are integers.
//!
//! Every error (unknown key — checked by the caller's key checker —, empty range, bad number,
//! zero or negative step, duplicate key, empty list item) is found by [`Grid::parse`], before any
//! case runs.
//!
//! # Cases, ids and seeds
//!
//! [`Grid::cases`] enumerates the cartesian product in the order the axes are written, the last
//! axis varying fastest. Each [`Case`] has a canonical text `key=value;key=value` (axes in grid
//! order, values in canonical form), an id — the FNV-1a 64-bit hash of that text as 16 hex
//! digits — and a seed: the value of the grid's `seed` axis if there is one (so that cases on the
//! same seed share their noise and can be compared pairwise), otherwise the SplitMix64 finaliser
//! of that FNV-1a hash, shifted right one bit (63 bits). Neither depends on the process, the machine, the scheduling or the
//! thread count.
//!
//! ```
//! use sttrack::sweep::{Grid, Value};
//! let grid = Grid::parse("controller=paper,dual-pid; comp.t_omega=1:0.5:2", |_, _| Ok(())).unwrap();
//! let cases = grid.cases();
//! assert_eq!(cases.len(), 6);
//! assert_eq!(cases[1].canonical(), "controller=paper;comp.t_omega=1.5");
//! assert_eq!(cases[1].params[1].1, Value::Float(1.5));
//! assert_eq!(cases[1].id().len(), 16);
//! ```

use std::fmt;
use thiserror::Error;

use crate::metrics::{Stats, Summary};

mod inert;
pub mod judgement_case;

pub use inert::{ineffective_axes, inert_axes};

/// A typed parameter value.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// `true` or `false`.
    Bool(bool),
    /// An integer.
    Int(i64),
    /// A finite float.
    Float(f64),
    /// A string (bare word or quoted).
    Str(String),
}

impl Value {
    /// The value as `f64` where it is numeric (for statistics and figures).
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            #[allow(clippy::cast_precision_loss)]
            Value::Int(i) => Some(*i as f64),
            Value::Float(f) => Some(*f),
            _ => None,
        }
    }

    /// The canonical text of the value, which is also valid `--set` syntax: integers in
    /// decimal, floats in Rust's shortest round-trip form with a `.0` on whole numbers, strings
    /// bare.
    pub fn canonical(&self) -> String {
        self.to_string()
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Bool(b) => write!(f, "{b}"),
            Value::Int(i) => write!(f, "{i}"),
            Value::Float(x) => write!(f, "{x:?}"),
            Value::Str(s) => f.write_str(s),
        }
    }
}

/// A malformed grid or shard specification.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GridError {
    /// An axis without `=`.
    #[error("grid axis {axis} `{text}`: expected `key=values`")]
    MissingEquals {
        /// 1-based axis number.
        axis: usize,
        /// The axis text.
        text: String,
    },
    /// The key checker rejected the key or one of its values.
    #[error("grid axis {axis}: {message}")]
    Rejected {
        /// 1-based axis number.
        axis: usize,
        /// The checker's message.
        message: String,
    },
    /// The same key twice.
    #[error("grid axis {axis}: key `{key}` is already given")]
    DuplicateKey {
        /// 1-based axis number.
        axis: usize,
        /// The key.
        key: String,
    },
    /// The same value twice on one axis (two cases would share an id).
    #[error("grid axis {axis} `{key}`: value `{value}` is listed twice")]
    DuplicateValue {
        /// 1-based axis number.
        axis: usize,
        /// The key.
        key: String,
        /// The repeated value.
        value: String,
    },
    /// A token that looks like a number but is not one.
    #[error("grid axis {axis} `{key}`: bad number `{token}`")]
    BadNumber {
        /// 1-based axis number.
        axis: usize,
        /// The key.
        key: String,
        /// The offending token.
        token: String,
    },
    /// A range with no values (end before start) or an empty list item.
    #[error("grid axis {axis} `{key}`: empty {what}")]
    Empty {
        /// 1-based axis number.
        axis: usize,
        /// The key.
        key: String,
        /// What is empty (`range 5..1`, `list item`).
        what: String,
    },
    /// A range step that is zero, negative or not finite.
    #[error("grid axis {axis} `{key}`: range step must be positive, got `{step}`")]
    BadStep {
        /// 1-based axis number.
        axis: usize,
        /// The key.
        key: String,
        /// The step as written.
        step: String,
    },
    /// A range with too many values (over [`MAX_AXIS_VALUES`]).
    #[error("grid axis {axis} `{key}`: range has more than {max} values")]
    TooLarge {
        /// 1-based axis number.
        axis: usize,
        /// The key.
        key: String,
        /// The limit.
        max: usize,
    },
    /// A grid with too many cases (the product of its axis lengths over [`MAX_CASES`]).
    #[error("grid axis {axis} `{key}`: the grid would have more than {max} cases")]
    TooManyCases {
        /// 1-based number of the axis that takes the product over the limit.
        axis: usize,
        /// Its key.
        key: String,
        /// The limit.
        max: usize,
    },
    /// A malformed `--shard i/n`.
    #[error("shard `{0}`: expected `i/n` with 0 ≤ i < n")]
    BadShard(String),
}

/// The largest number of values one axis may have (a guard against typos such as `1..1e9`).
pub const MAX_AXIS_VALUES: usize = 1_000_000;

/// The largest number of cases a grid may have, 10^12 (a guard against typos such as one
/// axis too many: a sweep of 10^12 closed-loop runs would not end, and the case indices of a
/// larger product could overflow).
pub const MAX_CASES: usize = 1_000_000_000_000;

/// One axis of a grid: a key and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The `--set` key.
    pub key: String,
    /// The values, in the order written.
    pub values: Vec<Value>,
}

/// A parsed grid: the axes in the order written.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Grid {
    /// The axes.
    pub axes: Vec<Axis>,
}

fn looks_numeric(t: &str) -> bool {
    let body = t.strip_prefix(['+', '-']).unwrap_or(t);
    body.starts_with(|c: char| c.is_ascii_digit() || c == '.')
        && body
            .chars()
            .all(|c| c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '+' | '-' | '_'))
}

fn parse_number(t: &str) -> Option<Value> {
    let clean: String = t.chars().filter(|&c| c != '_').collect();
    if let Ok(i) = clean.parse::<i64>() {
        return Some(Value::Int(i));
    }
    clean
        .parse::<f64>()
        .ok()
        .filter(|x| x.is_finite())
        .map(Value::Float)
}

/// Parses one scalar token; `Err(())` for a bad number.
fn parse_scalar(t: &str) -> Result<Value, ()> {
    match t {
        "true" => return Ok(Value::Bool(true)),
        "false" => return Ok(Value::Bool(false)),
        _ => {}
    }
    if t.len() >= 2 && t.starts_with('"') && t.ends_with('"') {
        return Ok(Value::Str(t[1..t.len() - 1].to_string()));
    }
    if looks_numeric(t) {
        return parse_number(t).ok_or(());
    }
    Ok(Value::Str(t.to_string()))
}

/// Decimals written after the point of a plain decimal token (0 for exponent notation).
fn decimals(t: &str) -> i32 {
    if t.contains(['e', 'E']) {
        return 0;
    }
    t.split_once('.').map_or(0, |(_, f)| {
        i32::try_from(f.chars().filter(char::is_ascii_digit).count()).unwrap_or(0)
    })
}

impl Grid {
    /// Parses a grid, checking every key and value with `check(key, value)` (return a message
    /// naming what is wrong; it is prefixed with the axis number). See the module docs for the
    /// syntax. An empty or blank grid is valid and has one case with no parameters.
    pub fn parse(
        text: &str,
        mut check: impl FnMut(&str, &Value) -> Result<(), String>,
    ) -> Result<Self, GridError> {
        let mut axes: Vec<Axis> = Vec::new();
        let mut cases = 1_usize; // product of the axis lengths so far, at most MAX_CASES
        for (i, raw) in text.split(';').enumerate() {
            let axis_no = i + 1;
            let raw = raw.trim();
            if raw.is_empty() {
                continue;
            }
            let Some((key, spec)) = raw.split_once('=') else {
                return Err(GridError::MissingEquals {
                    axis: axis_no,
                    text: raw.to_string(),
                });
            };
            let (key, spec) = (key.trim(), spec.trim());
            if key.is_empty() {
                return Err(GridError::MissingEquals {
                    axis: axis_no,
                    text: raw.to_string(),
                });
            }
            if axes.iter().any(|a| a.key == key) {
                return Err(GridError::DuplicateKey {
                    axis: axis_no,
                    key: key.to_string(),
                });
            }
            let Spec { values, ascending } = parse_spec(axis_no, key, spec)?;
            if let Some(value) = first_duplicate(&values, ascending) {
                return Err(GridError::DuplicateValue {
                    axis: axis_no,
                    key: key.to_string(),
                    value,
                });
            }
            for v in &values {
                check(key, v).map_err(|message| GridError::Rejected {
                    axis: axis_no,
                    message,
                })?;
            }
            cases = match cases.checked_mul(values.len()) {
                Some(n) if n <= MAX_CASES => n,
                _ => {
                    return Err(GridError::TooManyCases {
                        axis: axis_no,
                        key: key.to_string(),
                        max: MAX_CASES,
                    });
                }
            };
            axes.push(Axis {
                key: key.to_string(),
                values,
            });
        }
        Ok(Self { axes })
    }

    /// Number of cases (product of the axis lengths; 1 for an empty grid; `usize::MAX` for a
    /// grid built by hand whose product overflows).
    pub fn len(&self) -> usize {
        // a parsed grid stays within MAX_CASES; one built by hand saturates
        self.axes
            .iter()
            .try_fold(1_usize, |n, a| n.checked_mul(a.values.len()))
            .unwrap_or(usize::MAX)
    }

    /// Whether the grid has no case (never true for a parsed grid).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether the grid has a `seed` axis.
    pub fn has_seed_axis(&self) -> bool {
        self.axes.iter().any(|a| a.key == "seed")
    }

    /// The case with index `index` (cartesian order, last axis fastest), if in range.
    pub fn case(&self, index: usize) -> Option<Case> {
        if index >= self.len() {
            return None;
        }
        let mut rest = index;
        let mut params = vec![(String::new(), Value::Bool(false)); self.axes.len()];
        for (slot, axis) in params.iter_mut().zip(&self.axes).rev() {
            let n = axis.values.len();
            let v = axis.values.get(rest % n)?;
            *slot = (axis.key.clone(), v.clone());
            rest /= n;
        }
        Some(Case::new(index, params))
    }

    /// Every case, in index order.
    pub fn cases(&self) -> Vec<Case> {
        (0..self.len()).filter_map(|i| self.case(i)).collect()
    }
}

/// An axis's values as written, and whether they come from a range.
struct Spec {
    values: Vec<Value>,
    /// From a range: ascending (a float range's rounding may repeat a value, never go back).
    ascending: bool,
}

/// The canonical text of the first value that repeats an earlier one (in the order given).
///
/// A range's values ascend, so a repeat can only follow its equal: comparing neighbours
/// finds it without formatting or hashing the up to [`MAX_AXIS_VALUES`] values. A list is
/// checked with a set of canonical texts (so `1` and `"1"` are the same value, as in a case's
/// canonical text).
fn first_duplicate(values: &[Value], ascending: bool) -> Option<String> {
    if ascending {
        // same canonical text: a float's `{:?}` is shortest round-trip, one text per bit pattern
        let same = |a: &Value, b: &Value| match (a, b) {
            (Value::Float(x), Value::Float(y)) => x.to_bits() == y.to_bits(),
            (Value::Int(i), Value::Int(j)) => i == j,
            _ => a.canonical() == b.canonical(),
        };
        return values
            .windows(2)
            .find(|w| same(&w[0], &w[1]))
            .map(|w| w[1].canonical());
    }
    let mut seen = std::collections::HashSet::with_capacity(values.len());
    values
        .iter()
        .map(Value::canonical)
        .find(|c| !seen.insert(c.clone()))
}

fn parse_spec(axis: usize, key: &str, spec: &str) -> Result<Spec, GridError> {
    let ascending = |values: Vec<Value>| Spec {
        values,
        ascending: true,
    };
    let bad = |token: &str| GridError::BadNumber {
        axis,
        key: key.to_string(),
        token: token.to_string(),
    };
    let empty = |what: String| GridError::Empty {
        axis,
        key: key.to_string(),
        what,
    };
    let too_large = || GridError::TooLarge {
        axis,
        key: key.to_string(),
        max: MAX_AXIS_VALUES,
    };
    if spec.is_empty() {
        return Err(empty("value list".into()));
    }
    // integer range a..b
    if !spec.contains(',') && !spec.starts_with('"') {
        if let Some((a, b)) = spec.split_once("..") {
            let (a, b) = (a.trim(), b.trim());
            let pa = a.replace('_', "").parse::<i64>().map_err(|_| bad(a))?;
            let pb = b.replace('_', "").parse::<i64>().map_err(|_| bad(b))?;
            if pb < pa {
                return Err(empty(format!("range {a}..{b}")));
            }
            let n = pb.abs_diff(pa).saturating_add(1);
            if n > MAX_AXIS_VALUES as u64 {
                return Err(too_large());
            }
            return Ok(ascending((pa..=pb).map(Value::Int).collect()));
        }
        let parts: Vec<&str> = spec.split(':').map(str::trim).collect();
        if parts.len() == 3 {
            let (ta, ts, tb) = (parts[0], parts[1], parts[2]);
            let num = |t: &str| match parse_number(t) {
                Some(v) if looks_numeric(t) => Ok(v),
                _ => Err(bad(t)),
            };
            let (va, vs, vb) = (num(ta)?, num(ts)?, num(tb)?);
            let (a, s, b) = (
                va.as_f64().unwrap_or(f64::NAN),
                vs.as_f64().unwrap_or(f64::NAN),
                vb.as_f64().unwrap_or(f64::NAN),
            );
            if s.is_nan() || s <= 0.0 {
                return Err(GridError::BadStep {
                    axis,
                    key: key.to_string(),
                    step: ts.to_string(),
                });
            }
            if b < a {
                return Err(empty(format!("range {ta}:{ts}:{tb}")));
            }
            let count = ((b - a) / s * (1.0 + 1e-12) + 1e-9).floor() + 1.0;
            if count.is_nan() || count > MAX_AXIS_VALUES as f64 {
                return Err(too_large());
            }
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let count = count as usize;
            if let (Value::Int(ia), Value::Int(is), Value::Int(_)) = (&va, &vs, &vb) {
                return Ok(ascending(
                    (0..count)
                        .map(|k| Value::Int(ia + is * i64::try_from(k).unwrap_or(i64::MAX)))
                        .collect(),
                ));
            }
            let scale = 10f64.powi(decimals(ta).max(decimals(ts)).min(15));
            return Ok(ascending(
                (0..count)
                    .map(|k| {
                        #[allow(clippy::cast_precision_loss)]
                        let x = a + k as f64 * s;
                        Value::Float((x * scale).round() / scale)
                    })
                    .collect(),
            ));
        }
        if parts.len() != 1 {
            return Err(GridError::BadNumber {
                axis,
                key: key.to_string(),
                token: spec.to_string(),
            });
        }
    }
    let values = spec
        .split(',')
        .map(str::trim)
        .map(|t| {
            if t.is_empty() {
                Err(empty("list item".into()))
            } else {
                parse_scalar(t).map_err(|()| bad(t))
            }
        })
        .collect::<Result<_, _>>()?;
    Ok(Spec {
        values,
        ascending: false,
    })
}

/// FNV-1a, 64 bit (offset basis 0xcbf29ce484222325, prime 0x100000001b3) of `bytes`.
///
/// ```
/// assert_eq!(sttrack::sweep::fnv1a64(b""), 0xcbf29ce484222325);
/// assert_eq!(sttrack::sweep::fnv1a64(b"a"), 0xaf63dc4c8601ec8c);
/// ```
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The SplitMix64 finaliser (Steele, Lea & Flood 2014) of `x + 0x9e3779b97f4a7c15`.
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// One case of a sweep: its index in the full grid and its parameters in grid order.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// Index in the full (unsharded) grid, from 0.
    pub index: usize,
    /// `(key, value)` in grid order.
    pub params: Vec<(String, Value)>,
    canonical: String,
}

impl Case {
    /// A case from its index and parameters.
    pub fn new(index: usize, params: Vec<(String, Value)>) -> Self {
        let canonical = params
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join(";");
        Self {
            index,
            params,
            canonical,
        }
    }

    /// The canonical text `key=value;...` (empty for a case without parameters).
    pub fn canonical(&self) -> &str {
        &self.canonical
    }

    /// The stable case id: FNV-1a 64 of the canonical text, 16 lower-case hex digits.
    pub fn id(&self) -> String {
        format!("{:016x}", fnv1a64(self.canonical.as_bytes()))
    }

    /// The case's seed: the `seed` parameter if present (as an unsigned integer), otherwise
    /// [`splitmix64`] of the FNV-1a hash of the canonical text shifted right by one bit (so that
    /// it fits a TOML integer, which is signed 64-bit, when passed on as `seed=...`).
    pub fn seed(&self) -> u64 {
        match self.get("seed") {
            Some(Value::Int(s)) => s.cast_unsigned(),
            _ => splitmix64(fnv1a64(self.canonical.as_bytes())) >> 1,
        }
    }

    /// The value of `key`, if the case has it.
    pub fn get(&self, key: &str) -> Option<&Value> {
        self.params.iter().find(|(k, _)| k == key).map(|(_, v)| v)
    }

    /// The parameters as `--set` overrides `key=value`.
    pub fn overrides(&self) -> Vec<String> {
        self.params
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect()
    }
}

/// A deterministic 1/n of a sweep: the cases whose index mod `count` equals `index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 0-based shard number, `< count`.
    pub index: usize,
    /// Number of shards, ≥ 1.
    pub count: usize,
}

impl Shard {
    /// The whole sweep.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parses `i/n` (0 ≤ i < n).
    ///
    /// ```
    /// let s = sttrack::sweep::Shard::parse("1/4").unwrap();
    /// assert!(s.contains(5) && !s.contains(4));
    /// assert!(sttrack::sweep::Shard::parse("4/4").is_err());
    /// ```
    pub fn parse(text: &str) -> Result<Self, GridError> {
        let bad = || GridError::BadShard(text.to_string());
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let index = i.trim().parse::<usize>().map_err(|_| bad())?;
        let count = n.trim().parse::<usize>().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }

    /// Whether the case with index `case_index` belongs to this shard.
    pub fn contains(&self, case_index: usize) -> bool {
        case_index % self.count == self.index
    }

    /// The cases of `grid` in this shard, in index order.
    pub fn cases(&self, grid: &Grid) -> Vec<Case> {
        (self.index..grid.len())
            .step_by(self.count)
            .filter_map(|i| grid.case(i))
            .collect()
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The result of one case.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome<M> {
    /// The case.
    pub case: Case,
    /// Its metrics, or the error that stopped it.
    pub result: Result<M, String>,
}

/// The statistics reported per error series, in column order (suffixes of the metric names).
pub const STAT_NAMES: [&str; 6] = ["min", "max", "mean", "rms", "p95_abs", "max_abs"];
/// The error series of a [`Summary`], in column order (prefixes of the metric names).
pub const SERIES_NAMES: [&str; 4] = ["speed_error", "heading_error", "lateral", "lead_lag"];

/// The metric columns of a sweep result row, in order: `eval_samples`, `eval_duration_s` (samples and seconds judged), then
/// `<series>_<stat>` for every series of [`SERIES_NAMES`] and stat of [`STAT_NAMES`], then
/// `lead_share`, `lag_share`, `on_time_share`.
pub fn summary_metric_names() -> Vec<String> {
    let mut v = vec!["eval_samples".to_string(), "eval_duration_s".to_string()];
    for s in SERIES_NAMES {
        for st in STAT_NAMES {
            v.push(format!("{s}_{st}"));
        }
    }
    v.extend(["lead_share", "lag_share", "on_time_share"].map(String::from));
    v
}

/// The values of [`summary_metric_names`] for one summary (`NaN` for a series without values).
pub fn summary_metrics(s: &Summary) -> Vec<f64> {
    let stat = |st: &Option<Stats>| -> [f64; 6] {
        st.map_or([f64::NAN; 6], |x| {
            [x.min, x.max, x.mean, x.rms, x.p95_abs, x.max_abs]
        })
    };
    #[allow(clippy::cast_precision_loss)]
    let mut v = vec![s.samples as f64, s.duration_s];
    for st in [&s.speed_error, &s.heading_error, &s.lateral, &s.lead_lag] {
        v.extend(stat(st));
    }
    v.extend([s.lead.share, s.lag.share, s.on_time.share]);
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ok(_: &str, _: &Value) -> Result<(), String> {
        Ok(())
    }

    #[test]
    fn lists_ranges_and_types() {
        let g = Grid::parse(
            "controller=paper,dual-pid ; comp.t_omega=1:0.5:5; seed=1..200; x=true,\"a b\",2,2.5,100km/h",
            ok,
        )
        .unwrap();
        assert_eq!(
            g.axes[0].values,
            vec![Value::Str("paper".into()), Value::Str("dual-pid".into())]
        );
        assert_eq!(g.axes[1].values.len(), 9);
        assert_eq!(g.axes[1].values[8], Value::Float(5.0));
        assert_eq!(g.axes[2].values.len(), 200);
        assert_eq!(g.axes[2].values[199], Value::Int(200));
        assert_eq!(
            g.axes[3].values,
            vec![
                Value::Bool(true),
                Value::Str("a b".into()),
                Value::Int(2),
                Value::Float(2.5),
                Value::Str("100km/h".into())
            ]
        );
        assert_eq!(g.len(), 2 * 9 * 200 * 5);
    }

    #[test]
    fn float_range_is_exact_decimals() {
        let g = Grid::parse("a=0.1:0.1:0.7; b=1:2:9; c=0:0.25:1", ok).unwrap();
        let a: Vec<String> = g.axes[0].values.iter().map(Value::canonical).collect();
        assert_eq!(a, ["0.1", "0.2", "0.3", "0.4", "0.5", "0.6", "0.7"]);
        assert_eq!(g.axes[1].values, [1, 3, 5, 7, 9].map(Value::Int).to_vec());
        assert_eq!(g.axes[2].values.len(), 5);
        assert_eq!(g.axes[2].values[4].canonical(), "1.0");
    }

    #[test]
    fn malformed_grids() {
        let e = |s: &str| Grid::parse(s, ok).unwrap_err();
        assert!(matches!(e("a=5..1"), GridError::Empty { .. }));
        assert!(matches!(e("a=2:0.5:1"), GridError::Empty { .. }));
        assert!(matches!(e("a=1:0:3"), GridError::BadStep { .. }));
        assert!(matches!(e("a=1:-1:3"), GridError::BadStep { .. }));
        assert!(matches!(e("a=1.2.3"), GridError::BadNumber { .. }));
        assert!(matches!(e("a=1:x:3"), GridError::BadNumber { .. }));
        assert!(matches!(e("a=1..b"), GridError::BadNumber { .. }));
        assert!(matches!(e("a=1,,2"), GridError::Empty { .. }));
        assert!(matches!(e("a="), GridError::Empty { .. }));
        assert!(matches!(e("a=1; a=2"), GridError::DuplicateKey { .. }));
        assert!(matches!(e("novalue"), GridError::MissingEquals { .. }));
        assert!(matches!(e("a=1,2,1"), GridError::DuplicateValue { .. }));
        assert!(matches!(e("a=1..10000000"), GridError::TooLarge { .. }));
        // 10^6 · 10^6 = 10^12 cases is the limit; one more value on the third axis exceeds it
        assert_eq!(
            Grid::parse("a=1..1000000; b=1..1000000", ok).unwrap().len(),
            1_000_000_000_000
        );
        assert_eq!(
            e("a=1..1000000; b=1..1000000; c=1,2").to_string(),
            "grid axis 3 `c`: the grid would have more than 1000000000000 cases"
        );
        // a list's repeat is named by its text; `1` and `"1"` are one value (one canonical text)
        let dup = |s: &str| match e(s) {
            GridError::DuplicateValue { value, .. } => value,
            other => panic!("{s}: {other:?}"),
        };
        assert_eq!(dup("a=0.5,2,1,\"2\""), "2");
        // doubles near 1e17 lie 16 apart, so 1e17 + 1 rounds back to 1e17: the range's second
        // value repeats its first; 0 and -0 are different texts and no repeat
        assert_eq!(dup("a=1e17:1:1.0000000000001e17"), "1e17");
        assert!(Grid::parse("a=-0.0,0.0", ok).is_ok());
        let r = Grid::parse("controller=paper; bogus=1", |k, _| {
            if k == "bogus" {
                Err(format!("unknown key `{k}`"))
            } else {
                Ok(())
            }
        })
        .unwrap_err();
        assert_eq!(r.to_string(), "grid axis 2: unknown key `bogus`");
    }

    #[test]
    fn enumeration_order_ids_and_seeds() {
        let g = Grid::parse("a=1,2; b=x,y,z", ok).unwrap();
        let c = g.cases();
        let texts: Vec<&str> = c.iter().map(Case::canonical).collect();
        assert_eq!(
            texts,
            [
                "a=1;b=x", "a=1;b=y", "a=1;b=z", "a=2;b=x", "a=2;b=y", "a=2;b=z"
            ]
        );
        // FNV-1a 64 of "a=1;b=x", fixed forever (documented hash)
        assert_eq!(c[0].id(), format!("{:016x}", fnv1a64(b"a=1;b=x")));
        assert_eq!(fnv1a64(b"foobar"), 0x85944171f73967e8);
        assert_eq!(splitmix64(0), 0xe220a8397b1dcdaf);
        assert_ne!(c[0].seed(), c[1].seed());
        let s = Grid::parse("controller=paper,pid; seed=7..8", ok)
            .unwrap()
            .cases();
        assert_eq!(s.iter().map(Case::seed).collect::<Vec<_>>(), [7, 8, 7, 8]);
        assert_eq!(Grid::parse("", ok).unwrap().cases().len(), 1);
    }

    #[test]
    fn shards_partition() {
        let g = Grid::parse("a=0..9", ok).unwrap();
        let mut all: Vec<usize> = (0..3)
            .flat_map(|i| Shard { index: i, count: 3 }.cases(&g))
            .map(|c| c.index)
            .collect();
        all.sort_unstable();
        assert_eq!(all, (0..10).collect::<Vec<_>>());
        assert_eq!(Shard::parse("2/3").unwrap().cases(&g).len(), 3);
        for bad in ["3/3", "0/0", "a/2", "1", "-1/2"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn summary_columns_match_values() {
        let d: Vec<crate::Deviation> = Vec::new();
        let s = Summary::from_deviations(&d);
        assert_eq!(summary_metrics(&s).len(), summary_metric_names().len());
    }
}
