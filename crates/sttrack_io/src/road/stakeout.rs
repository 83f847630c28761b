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
///
/// ```
/// use sttrack::road::{Alignment, ElementSpec};
/// let a = Alignment::from_elements(0.0, 0.0, 0.0, 95.0, &[
///     ElementSpec::Line { length: 12.5 },
///     ElementSpec::Arc { length: 10.0, curvature: 0.01 },
/// ]).unwrap();
/// let s = sttrack_io::road::stakeout_stations(&a, 5.0);
/// assert_eq!(s, vec![95.0, 100.0, 105.0, 107.5, 110.0, 115.0, 117.5]);
/// ```
pub fn stakeout_stations(a: &Alignment, step: f64) -> Vec<f64> {
    let (s0, s1) = (a.start_station(), a.end_station());
    let mut st = a.boundaries();
    if step > 0.0 && step.is_finite() {
        let k0 = (s0 / step).ceil() as i64;
        let k1 = (s1 / step).floor() as i64;
        st.reserve((k1 - k0 + 1).max(0) as usize);
        for k in k0..=k1 {
            // each station from its integer index: no accumulated rounding
            st.push(k as f64 * step);
        }
    }
    st.sort_by(f64::total_cmp);
    st.dedup_by(|b, a| (*b - *a).abs() < 1e-6);
    st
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
