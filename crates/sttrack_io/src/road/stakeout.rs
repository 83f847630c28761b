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

/// A multiple of the step closer than this to an element boundary (or the start or end) is
/// the same pile: only the boundary is written, m. (L1K-0312 ends 0.4 mm after K20+060.)
pub const STAKEOUT_MERGE_M: f64 = 1e-3;

/// Stations of a stakeout: the multiples of `step` (m, positive) inside the alignment, its
/// start and end, and every element boundary, increasing. A multiple within
/// [`STAKEOUT_MERGE_M`] of a boundary is left out (the boundary stands for it), so no two rows
/// print the same station. `None` if `step` is not positive and finite or would give more
/// than 10⁸ stations.
///
/// ```
/// use sttrack::road::{Alignment, ElementSpec};
/// let a = Alignment::from_elements(0.0, 0.0, 0.0, 95.0, &[
///     ElementSpec::Line { length: 12.5 },
///     ElementSpec::Arc { length: 10.0, curvature: 0.01 },
/// ]).unwrap();
/// let s = sttrack_io::road::stakeout_stations(&a, 5.0).unwrap();
/// assert_eq!(s, vec![95.0, 100.0, 105.0, 107.5, 110.0, 115.0, 117.5]);
/// // a boundary 16 µm before a multiple of the step replaces it
/// let b = Alignment::from_elements(0.0, 0.0, 0.0, 0.0, &[
///     ElementSpec::Line { length: 9.999984 },
///     ElementSpec::Arc { length: 5.0, curvature: 0.01 },
/// ]).unwrap();
/// let s = sttrack_io::road::stakeout_stations(&b, 5.0).unwrap();
/// assert_eq!(s, vec![0.0, 5.0, 9.999984, 14.999984]);
/// ```
pub fn stakeout_stations(a: &Alignment, step: f64) -> Option<Vec<f64>> {
    let (s0, s1) = (a.start_station(), a.end_station());
    if !(step.is_finite() && step > 0.0) || (s1 - s0) / step > 1e8 {
        return None;
    }
    let bounds = a.boundaries();
    let near_boundary = |s: f64| {
        let i = bounds.partition_point(|&b| b < s);
        [i.checked_sub(1), Some(i)]
            .into_iter()
            .flatten()
            .filter_map(|j| bounds.get(j))
            .any(|&b| (b - s).abs() < STAKEOUT_MERGE_M)
    };
    let k0 = (s0 / step).ceil() as i64;
    let k1 = (s1 / step).floor() as i64;
    let mut st = bounds.clone();
    st.reserve((k1 - k0 + 1).max(0) as usize);
    for k in k0..=k1 {
        // each station from its integer index: no accumulated rounding
        let s = k as f64 * step;
        if !near_boundary(s) {
            st.push(s);
        }
    }
    st.sort_by(f64::total_cmp);
    st.dedup_by(|b, a| (*b - *a).abs() < 1e-6);
    Some(st)
}

/// `(station, curvature)` of every element boundary by the one rule of the stakeout and the
/// curve tables: at a boundary the curvature of the element that starts there (in travel
/// direction); at the end station that of the last element's end. Sorted by station.
pub fn boundary_curvatures(a: &Alignment) -> Vec<(f64, f64)> {
    let rows = a.element_table();
    let mut out: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (r.station_start, r.curvature_start))
        .collect();
    if let Some(last) = rows.last() {
        out.push((last.station_end, last.curvature_end));
    }
    out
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
/// 1/m, left positive; at an element boundary the curvature of the element starting there, see
/// [`boundary_curvatures`]). Survey layout (`survey = true`): `station,pile,X,Y,azimuth_deg` with
/// X north, Y east and the azimuth clockwise from north in degrees, `pile` as `K12+345.678`.
/// Fixed decimals: the output is byte-identical on every machine.
pub fn stakeout_csv(a: &Alignment, stations: &[f64], survey: bool) -> String {
    let mut out = String::with_capacity(stations.len() * 64 + 40);
    if survey {
        out.push_str("station,pile,X,Y,azimuth_deg\n");
    } else {
        out.push_str("station,x,y,heading,curvature\n");
    }
    let bounds = boundary_curvatures(a);
    for &s in stations {
        let mut p = a.pose_at(s);
        // at a boundary, the curvature of the element that starts there
        if let Ok(i) = bounds.binary_search_by(|b| b.0.total_cmp(&s)) {
            p.curvature = bounds.get(i).map_or(p.curvature, |b| b.1);
        }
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
