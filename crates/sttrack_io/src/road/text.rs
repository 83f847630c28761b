//! Text decoding (UTF-8 / GBK) and Chinese station notation (`K12+345.678`).

use std::borrow::Cow;

/// Decodes file bytes: UTF-8 (with or without BOM) when valid, otherwise GBK (files from
/// Chinese design tools). Never fails: undecodable bytes become U+FFFD.
///
/// ```
/// // "直线" in GBK
/// let gbk = [0xD6, 0xB1, 0xCF, 0xDF];
/// assert_eq!(sttrack_io::road::decode_text(&gbk), "直线");
/// assert_eq!(sttrack_io::road::decode_text("K1+000".as_bytes()), "K1+000");
/// ```
pub fn decode_text(bytes: &[u8]) -> Cow<'_, str> {
    let bytes = bytes.strip_prefix(&[0xEF, 0xBB, 0xBF]).unwrap_or(bytes);
    match std::str::from_utf8(bytes) {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => {
            let (s, _, _) = encoding_rs::GBK.decode(bytes);
            s
        }
    }
}

/// Parses a station: `K12+345.678` (any letter prefix such as `AK`, `ZK`), `12+345.678` or a
/// plain number of metres. Returns `None` if malformed.
///
/// ```
/// use sttrack_io::road::parse_station;
/// assert_eq!(parse_station("K12+345.678"), Some(12345.678));
/// assert_eq!(parse_station("ZK0+020"), Some(20.0));
/// assert_eq!(parse_station("-12.5"), Some(-12.5));
/// assert_eq!(parse_station("K1+2x"), None);
/// ```
pub fn parse_station(s: &str) -> Option<f64> {
    let t = s.trim();
    if let Some(plus) = t.find('+') {
        let (head, tail) = (&t[..plus], &t[plus + 1..]);
        let km_txt = head.trim_start_matches(|c: char| c.is_ascii_alphabetic());
        if km_txt.is_empty() || !km_txt.chars().all(|c| c.is_ascii_digit()) {
            return None;
        }
        let km: f64 = km_txt.parse().ok()?;
        if tail.is_empty() || tail.starts_with(['+', '-']) {
            return None;
        }
        let m: f64 = tail.parse().ok()?;
        if !m.is_finite() || m < 0.0 {
            return None;
        }
        Some(km * 1000.0 + m)
    } else {
        let v: f64 = t.parse().ok()?;
        v.is_finite().then_some(v)
    }
}

/// Formats a station as `K12+345.678` with `decimals` decimals (negative stations get a `-`).
///
/// ```
/// assert_eq!(sttrack_io::road::format_station(12345.6784, 3), "K12+345.678");
/// assert_eq!(sttrack_io::road::format_station(999.9999, 3), "K1+000.000");
/// ```
pub fn format_station(s: f64, decimals: usize) -> String {
    let scale = 10f64.powi(decimals as i32);
    let total = (s.abs() * scale).round();
    let km = (total / (1000.0 * scale)).floor();
    let rest = (total - km * 1000.0 * scale) / scale;
    let sign = if s < 0.0 && total > 0.0 { "-" } else { "" };
    let w = if decimals > 0 { 4 + decimals } else { 3 };
    format!("{sign}K{km}+{rest:0w$.decimals$}")
}
