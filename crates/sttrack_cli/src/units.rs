//! Quantities with unit suffixes on the command line (`100km/h`, `27.8m/s`, `0.5m`, `10ms`).

/// Parses a number with an optional unit suffix into SI, given the accepted suffixes and their
/// factors to the SI unit (the first entry is the SI unit itself).
fn parse_with_units(text: &str, units: &[(&str, f64)], what: &str) -> Result<f64, String> {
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
    let value: f64 = num.parse().map_err(|_| {
        format!(
            "`{text}` is not a {what} (expected a number such as {})",
            example(units)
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
            let names: Vec<&str> = units.iter().map(|(u, _)| *u).collect();
            format!(
                "`{text}`: unknown {what} unit `{unit}` (expected one of {})",
                names.join(", ")
            )
        })
}

fn example(units: &[(&str, f64)]) -> String {
    units
        .get(1)
        .or(units.first())
        .map_or_else(|| "1.0".into(), |(u, _)| format!("1.0{u}"))
}

/// A speed in m/s; accepts `m/s`, `km/h` (also `kph`, `kmh`) and `mph`; a bare number is m/s.
#[allow(dead_code)]
pub fn speed(text: &str) -> Result<f64, String> {
    parse_with_units(
        text,
        &[
            ("m/s", 1.0),
            ("km/h", 1.0 / 3.6),
            ("kph", 1.0 / 3.6),
            ("kmh", 1.0 / 3.6),
            ("mph", 0.44704),
        ],
        "speed",
    )
}

/// A length in m; accepts `m`, `km`, `cm`, `mm`; a bare number is metres.
#[allow(dead_code)]
pub fn length(text: &str) -> Result<f64, String> {
    parse_with_units(
        text,
        &[("m", 1.0), ("km", 1000.0), ("cm", 0.01), ("mm", 0.001)],
        "length",
    )
}

/// A duration in s; accepts `s`, `ms`, `min`; a bare number is seconds.
#[allow(dead_code)]
pub fn duration(text: &str) -> Result<f64, String> {
    parse_with_units(
        text,
        &[("s", 1.0), ("ms", 0.001), ("min", 60.0)],
        "duration",
    )
}

/// An acceleration in m/s²; accepts `m/s2`, `m/s^2`, `m/s²`, `g`; a bare number is m/s².
#[allow(dead_code)]
pub fn acceleration(text: &str) -> Result<f64, String> {
    parse_with_units(
        text,
        &[
            ("m/s2", 1.0),
            ("m/s^2", 1.0),
            ("m/s²", 1.0),
            ("g", 9.806_65),
        ],
        "acceleration",
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speeds() {
        assert!((speed("100km/h").unwrap() - 27.777_777_777_777_78).abs() < 1e-12);
        assert_eq!(speed("27.5m/s").unwrap(), 27.5);
        assert_eq!(speed(" 3 ").unwrap(), 3.0);
        assert_eq!(speed("1e1").unwrap(), 10.0);
        assert!(speed("fast").unwrap_err().contains("not a speed"));
        assert!(
            speed("10furlong")
                .unwrap_err()
                .contains("unknown speed unit")
        );
        assert_eq!(length("1.5km").unwrap(), 1500.0);
        assert_eq!(duration("10ms").unwrap(), 0.01);
        assert!((acceleration("1g").unwrap() - 9.80665).abs() < 1e-12);
    }
}
