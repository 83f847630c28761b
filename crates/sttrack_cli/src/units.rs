//! Quantities with unit suffixes on the command line (`100km/h`, `27.8m/s`, `0.5m`, `10ms`):
//! the same parser and unit tables as scenario files ([`sttrack_io::scenario::parse_quantity`]).

use sttrack_io::scenario::{
    ACCEL_UNITS, DURATION_UNITS, LENGTH_UNITS, SPEED_UNITS, parse_quantity,
};

/// A speed in m/s; accepts `m/s`, `km/h` and the other speed units; a bare number is m/s.
pub fn speed(text: &str) -> Result<f64, String> {
    parse_quantity(text, SPEED_UNITS, "speed")
}

/// A length in m; accepts `m`, `km`, `cm`, `mm`; a bare number is metres.
pub fn length(text: &str) -> Result<f64, String> {
    parse_quantity(text, LENGTH_UNITS, "length")
}

/// A duration in s; accepts `s`, `ms`, `min`; a bare number is seconds.
pub fn duration(text: &str) -> Result<f64, String> {
    parse_quantity(text, DURATION_UNITS, "duration")
}

/// An acceleration in m/s²; accepts `m/s2`, `m/s^2`, `m/s²`, `g`; a bare number is m/s².
pub fn acceleration(text: &str) -> Result<f64, String> {
    parse_quantity(text, ACCEL_UNITS, "acceleration")
}

/// A length unit of input files: `m`, `ft` or `us-ft` (US survey foot, 1200/3937 m).
pub fn length_unit(s: &str) -> Result<sttrack_io::units::LengthUnit, String> {
    sttrack_io::units::LengthUnit::parse(s)
        .ok_or_else(|| format!("unknown length unit `{s}` (expected m, ft or us-ft)"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantities() {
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
