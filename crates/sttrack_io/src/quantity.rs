//! Quantities with units: `"100km/h"`, `"1.5m/s2"`, `"10ms"`, `"2%"` read into SI numbers, as
//! scenario files, `--set` values and command-line options accept them.
//!
//! ```
//! use sttrack_io::quantity::{parse_quantity, SPEED_UNITS};
//! assert_eq!(parse_quantity("36km/h", SPEED_UNITS, "speed").unwrap(), 10.0);
//! assert!(parse_quantity("36 furlongs", SPEED_UNITS, "speed").is_err());
//! ```

use serde::Deserializer;

/// The unit table of a quantity kind: accepted suffixes and their factors to SI.
pub type Units = &'static [(&'static str, f64)];

/// Speeds: m/s.
pub const SPEED_UNITS: Units = &[
    ("m/s", 1.0),
    ("km/h", 1.0 / 3.6),
    ("kph", 1.0 / 3.6),
    ("kmh", 1.0 / 3.6),
    ("mph", 0.44704),
];
/// Accelerations: m/s².
pub const ACCEL_UNITS: Units = &[
    ("m/s2", 1.0),
    ("m/s^2", 1.0),
    ("m/s²", 1.0),
    ("g", 9.806_65),
];
/// Jerks: m/s³.
pub const JERK_UNITS: Units = &[("m/s3", 1.0), ("m/s^3", 1.0), ("m/s³", 1.0)];
/// Lengths: m.
pub const LENGTH_UNITS: Units = &[("m", 1.0), ("km", 1000.0), ("cm", 0.01), ("mm", 0.001)];
/// Durations: s.
pub const DURATION_UNITS: Units = &[("s", 1.0), ("ms", 0.001), ("min", 60.0)];
/// Dimensionless fractions.
pub const FRACTION_UNITS: Units = &[("", 1.0), ("%", 0.01)];

/// Parses `"100km/h"`-style text with the unit table `units` (a bare number is SI).
pub fn parse_quantity(text: &str, units: Units, what: &str) -> Result<f64, String> {
    let s = text.trim();
    let split = s
        .char_indices()
        .find(|&(i, c)| {
            !(c.is_ascii_digit()
                || c == '.'
                || c == '-'
                || c == '+'
                || ((c == 'e' || c == 'E')
                    && i > 0
                    && s[i + 1..]
                        .starts_with(|d: char| d.is_ascii_digit() || d == '-' || d == '+')))
        })
        .map_or(s.len(), |(i, _)| i);
    let (num, unit) = s.split_at(split);
    let names: Vec<&str> = units
        .iter()
        .map(|(u, _)| *u)
        .filter(|u| !u.is_empty())
        .collect();
    let value: f64 = num.parse().map_err(|_| {
        format!(
            "`{text}` is not a {what} (expected a number with an optional unit: {})",
            names.join(", ")
        )
    })?;
    if !value.is_finite() {
        return Err(format!("`{text}` is not a finite {what}"));
    }
    let unit = unit.trim();
    if unit.is_empty() {
        return Ok(value);
    }
    units
        .iter()
        .find(|(u, _)| u.eq_ignore_ascii_case(unit))
        .map(|(_, f)| value * f)
        .ok_or_else(|| {
            format!(
                "`{text}`: unknown {what} unit `{unit}` (expected one of {})",
                names.join(", ")
            )
        })
}

struct QuantityVisitor {
    units: Units,
    what: &'static str,
    allow_none: bool,
}

impl serde::de::Visitor<'_> for QuantityVisitor {
    type Value = Option<f64>;
    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "a {} (a number or a string such as \"1.5{}\"",
            self.what,
            { self.units.first().map_or("", |u| u.0) }
        )?;
        if self.allow_none {
            f.write_str(", or \"none\"")?;
        }
        f.write_str(")")
    }
    fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Self::Value, E> {
        Ok(Some(v))
    }
    fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Self::Value, E> {
        #[allow(clippy::cast_precision_loss)]
        Ok(Some(v as f64))
    }
    fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Self::Value, E> {
        #[allow(clippy::cast_precision_loss)]
        Ok(Some(v as f64))
    }
    fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Self::Value, E> {
        if self.allow_none && v.trim().eq_ignore_ascii_case("none") {
            return Ok(None);
        }
        parse_quantity(v, self.units, self.what)
            .map(Some)
            .map_err(E::custom)
    }
}

fn quantity<'de, D: Deserializer<'de>>(
    d: D,
    units: Units,
    what: &'static str,
) -> Result<f64, D::Error> {
    d.deserialize_any(QuantityVisitor {
        units,
        what,
        allow_none: false,
    })?
    .ok_or_else(|| serde::de::Error::custom(format!("a {what} is required")))
}

fn opt_quantity<'de, D: Deserializer<'de>>(
    d: D,
    units: Units,
    what: &'static str,
) -> Result<Option<f64>, D::Error> {
    d.deserialize_any(QuantityVisitor {
        units,
        what,
        allow_none: true,
    })
}

macro_rules! quantity_fns {
    ($req:ident, $opt:ident, $units:expr, $what:literal) => {
        #[allow(dead_code)]
        pub(crate) fn $req<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
            quantity(d, $units, $what)
        }
        #[allow(dead_code)]
        pub(crate) fn $opt<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
            opt_quantity(d, $units, $what)
        }
    };
}
quantity_fns!(de_speed, de_opt_speed, SPEED_UNITS, "speed");
quantity_fns!(de_accel, de_opt_accel, ACCEL_UNITS, "acceleration");
quantity_fns!(de_jerk, de_opt_jerk, JERK_UNITS, "jerk");
quantity_fns!(de_length, de_opt_length, LENGTH_UNITS, "length");
quantity_fns!(de_duration, de_opt_duration, DURATION_UNITS, "duration");
quantity_fns!(de_fraction, de_opt_fraction, FRACTION_UNITS, "fraction");
