//! Exact time stamps.
//!
//! Recorded drives carry Unix time stamps around 1.5·10⁹ s. An `f64` holds those to about
//! 0.2 µs, and sums of `+= dt` drift further; sttrack therefore keeps absolute time as integer
//! nanoseconds ([`Timestamp`]) and works in `f64` seconds only as an *offset from a trajectory's
//! epoch*, where an `f64` is exact to well below a nanosecond over days.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// An absolute time stamp in integer nanoseconds (for example since the Unix epoch, or since
/// an arbitrary start for simulated runs).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize,
)]
pub struct Timestamp(pub i64);

/// The largest time a [`Timestamp`] holds, s: `i64::MAX` nanoseconds (about 292 years).
pub const MAX_TIMESTAMP_S: f64 = 9_223_372_036.854_775;

/// A time stamp text that is not a time sttrack can hold.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ParseTimeError {
    /// Not a decimal number.
    #[error(
        "`{text}` is not a time in seconds (expected a decimal number such as 1496957374.6146)"
    )]
    NotANumber {
        /// The offending text.
        text: String,
    },
    /// A number beyond what integer nanoseconds hold.
    #[error(
        "`{text}` {unit} is out of range: a time must lie within ±{MAX_TIMESTAMP_S:.2} s (integer nanoseconds, about ±292 years) of 0"
    )]
    OutOfRange {
        /// The offending text.
        text: String,
        /// Its unit (`s`, `ms`).
        unit: &'static str,
    },
}

impl Timestamp {
    /// The time stamp `secs` seconds after zero, rounded to the nearest nanosecond.
    /// Returns `None` when `secs` is not finite or out of the ±292-year range of `i64` ns.
    pub fn from_secs_f64(secs: f64) -> Option<Self> {
        let ns = (secs * 1e9).round();
        if ns.is_finite() && ns.abs() < 9.2e18 {
            #[allow(clippy::cast_possible_truncation)]
            Some(Self(ns as i64))
        } else {
            None
        }
    }

    /// Parses decimal seconds (`1496957374.614000`, `-3.5`, `12`, `1.5e3`) into exact nanoseconds:
    /// plain decimals are parsed digit by digit without passing through `f64`, so
    /// `1496957374.6146` becomes exactly `1_496_957_374_614_600_000` ns; digits beyond the ninth
    /// decimal are rounded half away from zero. Exponent forms fall back to `f64`. A number
    /// beyond ±[`MAX_TIMESTAMP_S`] is [`ParseTimeError::OutOfRange`].
    ///
    /// ```
    /// use sttrack::Timestamp;
    /// let t = Timestamp::parse_secs("1496957374.6146").unwrap();
    /// assert_eq!(t.0, 1_496_957_374_614_600_000);
    /// assert!(Timestamp::parse_secs("1e12").unwrap_err().to_string().contains("out of range"));
    /// ```
    pub fn parse_secs(text: &str) -> Result<Self, ParseTimeError> {
        parse_decimal(text, 9, "s").map(Self)
    }

    /// Parses decimal milliseconds (`1700000000123.5`) into exact nanoseconds, as
    /// [`Timestamp::parse_secs`] parses seconds (digits beyond the sixth decimal rounded).
    ///
    /// ```
    /// use sttrack::Timestamp;
    /// assert_eq!(Timestamp::parse_millis("1700000000123.5").unwrap().0, 1_700_000_000_123_500_000);
    /// ```
    pub fn parse_millis(text: &str) -> Result<Self, ParseTimeError> {
        parse_decimal(text, 6, "ms").map(Self)
    }

    /// Seconds from `earlier` to `self`, as `f64` (exact for differences below ~100 days).
    pub fn secs_since(self, earlier: Timestamp) -> f64 {
        // i128 avoids overflow for any pair of i64 values.
        let d = i128::from(self.0) - i128::from(earlier.0);
        #[allow(clippy::cast_precision_loss)]
        let r = d as f64 / 1e9;
        r
    }

    /// This time stamp shifted by `secs` seconds (rounded to the nearest nanosecond, saturating).
    pub fn offset_secs(self, secs: f64) -> Self {
        let ns = (secs * 1e9).round();
        #[allow(clippy::cast_possible_truncation)]
        let d = ns as i64; // saturating cast
        Self(self.0.saturating_add(d))
    }

    /// Seconds since zero as `f64` (loses sub-microsecond precision for Unix times; for display).
    pub fn as_secs_f64(self) -> f64 {
        #[allow(clippy::cast_precision_loss)]
        let r = self.0 as f64 / 1e9;
        r
    }
}

impl std::fmt::Display for Timestamp {
    /// Seconds with nine decimals, exactly.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let sign = if self.0 < 0 { "-" } else { "" };
        let a = self.0.unsigned_abs();
        write!(f, "{sign}{}.{:09}", a / 1_000_000_000, a % 1_000_000_000)
    }
}

/// `text`, a decimal number (optionally signed, with an exponent), times `10^scale`, as an
/// exact integer (digits beyond the `scale`-th decimal rounded half away from zero); `unit`
/// names the number's unit in the error.
fn parse_decimal(text: &str, scale: u32, unit: &'static str) -> Result<i64, ParseTimeError> {
    let nan = || ParseTimeError::NotANumber {
        text: text.to_string(),
    };
    let range = || ParseTimeError::OutOfRange {
        text: text.to_string(),
        unit,
    };
    let s = text.trim();
    if s.contains(['e', 'E']) {
        let v: f64 = s.parse().map_err(|_| nan())?;
        if !v.is_finite() {
            return Err(nan());
        }
        let scaled = (v * 10f64.powi(scale as i32)).round();
        // 2^63: the first value beyond i64
        if scaled.abs() >= 9_223_372_036_854_775_808.0 {
            return Err(range());
        }
        #[allow(clippy::cast_possible_truncation)]
        return Ok(scaled as i64);
    }
    let (neg, body) = match s.as_bytes().first() {
        Some(b'-') => (true, &s[1..]),
        Some(b'+') => (false, &s[1..]),
        _ => (false, s),
    };
    let (int_part, frac_part) = body.split_once('.').unwrap_or((body, ""));
    if (int_part.is_empty() && frac_part.is_empty())
        || !int_part.bytes().all(|b| b.is_ascii_digit())
        || !frac_part.bytes().all(|b| b.is_ascii_digit())
    {
        return Err(nan());
    }
    let mut whole: i64 = 0;
    for b in int_part.bytes() {
        whole = whole
            .checked_mul(10)
            .and_then(|v| v.checked_add(i64::from(b - b'0')))
            .ok_or_else(range)?;
    }
    let fb = frac_part.as_bytes();
    let mut frac: i64 = 0;
    for i in 0..scale as usize {
        frac = frac * 10 + fb.get(i).map_or(0, |b| i64::from(b - b'0'));
    }
    if fb.get(scale as usize).is_some_and(|&b| b >= b'5') {
        frac += 1;
    }
    let total = whole
        .checked_mul(10_i64.pow(scale))
        .and_then(|v| v.checked_add(frac))
        .ok_or_else(range)?;
    Ok(if neg { -total } else { total })
}

/// Writes an offset in seconds (a trajectory's `t`) as the exact decimal of its nearest
/// nanosecond, without trailing zeros: `34.980000000000004` (the `f64` of step 3498 at
/// 0.01 s) prints as `34.98`. Offsets are exact to well below a nanosecond, so this prints
/// the time the integer-nanosecond clock meant. Non-finite values print as Rust does.
///
/// ```
/// use sttrack::time::{push_secs, step_time};
/// let mut s = String::new();
/// push_secs(&mut s, step_time(3498, 0.01));
/// s.push(',');
/// push_secs(&mut s, 0.0);
/// s.push(',');
/// push_secs(&mut s, -1.5);
/// s.push(',');
/// push_secs(&mut s, 12.000000001);
/// assert_eq!(s, "34.98,0,-1.5,12.000000001");
/// ```
pub fn push_secs(out: &mut String, secs: f64) {
    use std::fmt::Write as _;
    let Some(ts) = Timestamp::from_secs_f64(secs) else {
        let _ = write!(out, "{secs}");
        return;
    };
    let sign = if ts.0 < 0 { "-" } else { "" };
    let a = ts.0.unsigned_abs();
    let (whole, frac) = (a / 1_000_000_000, a % 1_000_000_000);
    if frac == 0 {
        let _ = write!(out, "{sign}{whole}");
    } else {
        let digits = format!("{frac:09}");
        let _ = write!(out, "{sign}{whole}.{}", digits.trim_end_matches('0'));
    }
}

/// Time `k·dt` of step `k` for a fixed step, computed by multiplication (never by
/// accumulating `+= dt`, which drifts).
///
/// ```
/// assert_eq!(sttrack::time::step_time(300_000, 0.01), 3000.0);
/// ```
pub fn step_time(k: usize, dt: f64) -> f64 {
    #[allow(clippy::cast_precision_loss)]
    let kf = k as f64;
    kf * dt
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_exact() {
        assert_eq!(
            Timestamp::parse_secs("1496957374.614000").unwrap().0,
            1_496_957_374_614_000_000
        );
        assert_eq!(Timestamp::parse_secs("-1.5").unwrap().0, -1_500_000_000);
        assert_eq!(Timestamp::parse_secs("0.0000000015").unwrap().0, 2);
        assert_eq!(Timestamp::parse_secs("12").unwrap().0, 12_000_000_000);
        assert_eq!(Timestamp::parse_secs(".5").unwrap().0, 500_000_000);
        assert_eq!(Timestamp::parse_secs("1.5e3").unwrap().0, 1_500_000_000_000);
        for bad in ["", "-", ".", "1.2.3", "abc", "1,5", "nan", "inf", "1e400"] {
            assert!(
                matches!(
                    Timestamp::parse_secs(bad),
                    Err(ParseTimeError::NotANumber { .. })
                ),
                "{bad}"
            );
        }
    }

    /// i64 nanoseconds end at 9223372036.854775807 s: the last whole second fits, the next
    /// does not; milliseconds of today's Unix time (about 1.7·10¹² ms) fit.
    #[test]
    fn range_of_seconds_and_milliseconds() {
        assert_eq!(
            Timestamp::parse_secs("9223372036").unwrap().0,
            9_223_372_036_000_000_000
        );
        for big in ["9223372037", "1e12", "-1e12", "99999999999999999999999"] {
            let e = Timestamp::parse_secs(big).unwrap_err();
            assert!(matches!(e, ParseTimeError::OutOfRange { .. }), "{big}");
            assert_eq!(
                e.to_string(),
                format!(
                    "`{big}` s is out of range: a time must lie within ±9223372036.85 s (integer nanoseconds, about ±292 years) of 0"
                )
            );
        }
        assert_eq!(
            Timestamp::parse_millis("1766000000123").unwrap().0,
            1_766_000_000_123_000_000
        );
        assert_eq!(Timestamp::parse_millis("0.0000015").unwrap().0, 2);
        assert_eq!(Timestamp::parse_millis("1.5e3").unwrap().0, 1_500_000_000);
        assert!(matches!(
            Timestamp::parse_millis("1e16"),
            Err(ParseTimeError::OutOfRange { unit: "ms", .. })
        ));
    }

    #[test]
    fn display_round_trip() {
        let t = Timestamp(1_496_957_374_614_600_123);
        assert_eq!(t.to_string(), "1496957374.614600123");
        assert_eq!(Timestamp::parse_secs(&t.to_string()).unwrap(), t);
        assert_eq!(Timestamp(-1_500_000_000).to_string(), "-1.500000000");
    }

    #[test]
    fn differences_do_not_drift() {
        let a = Timestamp::parse_secs("1496957374.614000").unwrap();
        let b = Timestamp::parse_secs("1496957374.624600").unwrap();
        assert_eq!(b.secs_since(a), 0.0106);
    }
}
