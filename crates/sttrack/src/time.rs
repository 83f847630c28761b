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

/// A time stamp text that is not a decimal number of seconds.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("`{text}` is not a time in seconds (expected a decimal number such as 1496957374.6146)")]
pub struct ParseTimeError {
    /// The offending text.
    pub text: String,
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
    /// decimal are rounded half away from zero. Exponent forms fall back to `f64`.
    ///
    /// ```
    /// use sttrack::Timestamp;
    /// let t = Timestamp::parse_secs("1496957374.6146").unwrap();
    /// assert_eq!(t.0, 1_496_957_374_614_600_000);
    /// ```
    pub fn parse_secs(text: &str) -> Result<Self, ParseTimeError> {
        let err = || ParseTimeError {
            text: text.to_string(),
        };
        let s = text.trim();
        if s.is_empty() {
            return Err(err());
        }
        if s.contains(['e', 'E']) {
            let v: f64 = s.parse().map_err(|_| err())?;
            return Self::from_secs_f64(v).ok_or_else(err);
        }
        let (neg, body) = match s.as_bytes().first() {
            Some(b'-') => (true, &s[1..]),
            Some(b'+') => (false, &s[1..]),
            _ => (false, s),
        };
        let (int_part, frac_part) = match body.split_once('.') {
            Some((i, f)) => (i, f),
            None => (body, ""),
        };
        if (int_part.is_empty() && frac_part.is_empty())
            || !int_part.bytes().all(|b| b.is_ascii_digit())
            || !frac_part.bytes().all(|b| b.is_ascii_digit())
        {
            return Err(err());
        }
        let mut secs: i64 = 0;
        for b in int_part.bytes() {
            secs = secs
                .checked_mul(10)
                .and_then(|v| v.checked_add(i64::from(b - b'0')))
                .ok_or_else(err)?;
        }
        let mut frac_ns: i64 = 0;
        let fb = frac_part.as_bytes();
        for i in 0..9 {
            let d = fb.get(i).map_or(0, |b| i64::from(b - b'0'));
            frac_ns = frac_ns * 10 + d;
        }
        if fb.get(9).is_some_and(|&b| b >= b'5') {
            frac_ns += 1;
        }
        let total = secs
            .checked_mul(1_000_000_000)
            .and_then(|v| v.checked_add(frac_ns))
            .ok_or_else(err)?;
        Ok(Self(if neg { -total } else { total }))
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
        for bad in ["", "-", ".", "1.2.3", "abc", "1,5", "nan", "inf"] {
            assert!(Timestamp::parse_secs(bad).is_err(), "{bad}");
        }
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
