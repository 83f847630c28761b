//! Stakeout tables (逐桩坐标表): poses at an interval plus every element boundary.

use super::format_station;
use std::fmt::Write as _;
use sttrack::angle::azimuth_from_enu_heading;
use sttrack::road::{Alignment, ReferencePath};

/// Appends `v` with exactly `decimals` decimals (round half away from zero), much faster than
/// `format!("{:.N}")` and as deterministic. Falls back to `format!` beyond ±9e15 scaled.
fn push_fixed(out: &mut String, v: f64, decimals: u32) {
    let scale = 10f64.powi(decimals as i32);
    let scaled = (v * scale).round();
    if !scaled.is_finite() || scaled.abs() > 9e15 {
        let _ = write!(out, "{:.*}", decimals as usize, v);
        return;
    }
    let n = scaled as i64;
    if n < 0 {
        out.push('-');
    }
    let m = n.unsigned_abs();
    let p = 10u64.pow(decimals);
    let _ = write!(out, "{}", m / p);
    if decimals > 0 {
        let _ = write!(out, ".{:0w$}", m % p, w = decimals as usize);
    }
}

/// Stations of a stakeout: the multiples of `step` (m, positive) inside the alignment, its
/// start and end, and every element boundary, increasing and without duplicates (1e-6 m).
/// `None` if `step` is not positive and finite or would give more than 10⁸ stations.
///
/// ```
/// use sttrack::road::{Alignment, ElementSpec};
/// let a = Alignment::from_elements(0.0, 0.0, 0.0, 95.0, &[
///     ElementSpec::Line { length: 12.5 },
///     ElementSpec::Arc { length: 10.0, curvature: 0.01 },
/// ]).unwrap();
/// let s = sttrack_io::road::stakeout_stations(&a, 5.0).unwrap();
/// assert_eq!(s, vec![95.0, 100.0, 105.0, 107.5, 110.0, 115.0, 117.5]);
/// ```
pub fn stakeout_stations(a: &Alignment, step: f64) -> Option<Vec<f64>> {
    let (s0, s1) = (a.start_station(), a.end_station());
    if !(step.is_finite() && step > 0.0) || (s1 - s0) / step > 1e8 {
        return None;
    }
    let mut st = a.boundaries();
    let k0 = (s0 / step).ceil() as i64;
    let k1 = (s1 / step).floor() as i64;
    st.reserve((k1 - k0 + 1).max(0) as usize);
    for k in k0..=k1 {
        // each station from its integer index: no accumulated rounding
        st.push(k as f64 * step);
    }
    st.sort_by(f64::total_cmp);
    st.dedup_by(|b, a| (*b - *a).abs() < 1e-6);
    Some(st)
}

/// Why a stakeout step is not usable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StakeoutError {
    /// The step is zero, negative or NaN.
    #[error("--step must be positive, got {0}")]
    NotPositive(f64),
    /// The step gives more than 5·10⁷ stations.
    #[error("--step {step} m gives {stations} stations; use a larger step")]
    TooMany {
        /// The step, m.
        step: f64,
        /// Stations it would give.
        stations: usize,
    },
    /// [`stakeout_stations`] refused the step.
    #[error("--step {step} m is not usable for {length:.3} m")]
    Unusable {
        /// The step, m.
        step: f64,
        /// The road's length, m.
        length: f64,
    },
}

/// The stations of `sttrack alignment stakeout --step STEP` ([`stakeout_stations`]), with the
/// step checked: positive, and at most 5·10⁷ stations.
pub fn checked_stakeout_stations(a: &Alignment, step: f64) -> Result<Vec<f64>, StakeoutError> {
    if step.is_nan() || step <= 0.0 {
        return Err(StakeoutError::NotPositive(step));
    }
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let n_est = (a.length() / step) as usize;
    if n_est > 50_000_000 {
        return Err(StakeoutError::TooMany {
            step,
            stations: n_est,
        });
    }
    stakeout_stations(a, step).ok_or(StakeoutError::Unusable {
        step,
        length: a.length(),
    })
}

/// The stakeout CSV. ENU layout: `station,x,y,heading,curvature` (m, m, m, rad CCW from east,
/// 1/m, left positive). Survey layout (`survey = true`): `station,pile,X,Y,azimuth_deg` with
/// X north, Y east and the azimuth clockwise from north in degrees, `pile` as `K12+345.678`.
/// Fixed decimals: the output is byte-identical on every machine.
pub fn stakeout_csv(a: &Alignment, stations: &[f64], survey: bool) -> String {
    let mut out = String::with_capacity(stations.len() * 64 + 40);
    if survey {
        out.push_str("station,pile,X,Y,azimuth_deg\n");
    } else {
        out.push_str("station,x,y,heading,curvature\n");
    }
    for &s in stations {
        let p = a.pose_at(s);
        if survey {
            let az = azimuth_from_enu_heading(p.heading)
                .to_degrees()
                .rem_euclid(360.0);
            push_fixed(&mut out, s, 4);
            out.push(',');
            out.push_str(&format_station(s, 3));
            out.push(',');
            push_fixed(&mut out, p.y, 4);
            out.push(',');
            push_fixed(&mut out, p.x, 4);
            out.push(',');
            push_fixed(&mut out, az, 8);
            out.push('\n');
        } else {
            push_fixed(&mut out, s, 4);
            out.push(',');
            push_fixed(&mut out, p.x, 6);
            out.push(',');
            push_fixed(&mut out, p.y, 6);
            out.push(',');
            push_fixed(&mut out, p.heading, 10);
            out.push(',');
            push_fixed(&mut out, p.curvature, 10);
            out.push('\n');
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::push_fixed;

    #[test]
    fn fixed_decimals() {
        let f = |v: f64, d: u32| {
            let mut s = String::new();
            push_fixed(&mut s, v, d);
            s
        };
        assert_eq!(f(1.5, 4), "1.5000");
        assert_eq!(f(-0.00001, 4), "0.0000");
        assert_eq!(f(-2.25, 1), "-2.3");
        assert_eq!(f(484401.6785214, 6), "484401.678521");
        assert_eq!(f(-0.0007142857142857, 10), "-0.0007142857");
        assert_eq!(f(12.0, 0), "12");
    }
}
