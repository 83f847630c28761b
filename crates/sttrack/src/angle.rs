//! Angle helpers (radians).

use std::f64::consts::{PI, TAU};

/// Wraps an angle in radians to the half-open interval (−π, π].
///
/// ```
/// use sttrack::angle::wrap_pi;
/// assert!((wrap_pi(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
/// assert!((wrap_pi(-std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
/// ```
pub fn wrap_pi(a: f64) -> f64 {
    if a > -PI && a <= PI {
        return a;
    }
    let mut r = a.rem_euclid(TAU); // [0, 2π)
    if r > PI {
        r -= TAU;
    }
    if r <= -PI {
        r += TAU;
    }
    r
}

/// Interpolates between two headings (radians) along the shorter angular path;
/// `u = 0` gives `a`, `u = 1` gives `a` plus the wrapped difference (the result is wrapped to (−π, π]).
///
/// ```
/// use sttrack::angle::lerp_angle;
/// let h = lerp_angle(3.0, -3.0, 0.5); // across ±π, not through 0
/// assert!(h.abs() > 3.0);
/// ```
pub fn lerp_angle(a: f64, b: f64, u: f64) -> f64 {
    wrap_pi(a + u * wrap_pi(b - a))
}

/// Converts a heading from the survey convention (degrees or radians measured clockwise from
/// north) to the ENU convention (radians counter-clockwise from east): ψ = π/2 − azimuth.
pub fn enu_heading_from_azimuth(azimuth_rad: f64) -> f64 {
    wrap_pi(PI / 2.0 - azimuth_rad)
}

/// Converts an ENU heading (radians counter-clockwise from east) to an azimuth in radians
/// clockwise from north in [0, 2π).
pub fn azimuth_from_enu_heading(heading_rad: f64) -> f64 {
    (PI / 2.0 - heading_rad).rem_euclid(TAU)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_range() {
        for k in -50..50 {
            let a = f64::from(k) * 0.37;
            let w = wrap_pi(a);
            assert!(w > -PI && w <= PI, "{a} -> {w}");
            assert!(((a - w) / TAU - ((a - w) / TAU).round()).abs() < 1e-9);
        }
    }

    #[test]
    fn azimuth_round_trip() {
        assert!((enu_heading_from_azimuth(0.0) - PI / 2.0).abs() < 1e-15); // north
        assert!(enu_heading_from_azimuth(PI / 2.0).abs() < 1e-15); // east
        assert!((azimuth_from_enu_heading(PI) - 1.5 * PI).abs() < 1e-15); // west
    }
}
