//! `.SQX` vertical alignments (the vertical-curve tables beside Chinese `.JD`/`.ICD` files).
//!
//! One PVI (point of vertical intersection) per line: `station elevation [radius]`, metres,
//! separated by spaces, tabs or commas; the first and last rows have no radius. Between PVIs the
//! grade is constant; at an interior PVI with radius `R` a parabolic vertical curve of length
//! `L = R·|g₂ − g₁|` replaces the corner, from `L/2` before the PVI to `L/2` after it (a crest
//! where the grade falls, a sag where it rises). A PVI without radius is a plain grade break.

use super::RoadError;
use sttrack::road::{CubicProfile, CubicRecord};

/// How far one vertical curve may run into the next (tables round stations and radii), m.
const OVERLAP_TOLERANCE_M: f64 = 1e-3;

/// One PVI as read: station, elevation, radius (0 = none), line number.
struct Pvi {
    s: f64,
    z: f64,
    r: f64,
    line: usize,
}

/// A vertical profile read from an `.SQX` file.
#[derive(Debug, Clone, PartialEq)]
pub struct VerticalProfile {
    /// The profile as piecewise polynomials of absolute station (tangents and parabolas; give
    /// it to [`sttrack::road::Alignment::with_elevation`]).
    pub profile: CubicProfile,
    /// Number of PVIs in the file.
    pub pvis: usize,
    /// Steepest falling and rising grade, dz/ds.
    pub grade_range: (f64, f64),
}

/// Parses an `.SQX` table; `file` names it in error messages.
///
/// ```
/// // a 2 % climb, a crest of radius 10 000 m at K0+500, a 1 % fall
/// let sqx = "0 100\n500 110 10000\n1000 105\n";
/// let v = sttrack_io::road::parse_sqx(sqx, "demo.SQX").unwrap();
/// // the curve runs 300 m (10 000 · |−0.01 − 0.02|) centred on the PVI; at the PVI the road
/// // lies A·L/8 = 0.03 · 300 / 8 = 1.125 m below it
/// let r = &v.profile.records[1];
/// assert_eq!(r.s, 350.0);
/// let (z, g, _) = v.profile.eval(500.0);
/// assert!((z - (110.0 - 1.125)).abs() < 1e-9);
/// assert!((g - 0.005).abs() < 1e-12); // halfway through the grade change
/// assert_eq!(v.grade_range, (-0.01, 0.02));
/// ```
pub fn parse_sqx(text: &str, file: &str) -> Result<VerticalProfile, RoadError> {
    let pvis = read_rows(text, file)?;
    let err = |line: usize, message: String| RoadError::Line {
        file: file.to_string(),
        line,
        message,
    };
    let (first, last) = match (pvis.first(), pvis.last()) {
        (Some(f), Some(l)) if pvis.len() >= 2 => (f, l),
        (f, _) => {
            let line = f.map_or(1, |p| p.line);
            return Err(err(line, "an .SQX table needs at least two PVIs".into()));
        }
    };
    for p in [first, last] {
        if p.r != 0.0 {
            return Err(err(
                p.line,
                format!(
                    "the first and last PVI take no vertical curve radius (got {})",
                    p.r
                ),
            ));
        }
    }
    let grades: Vec<f64> = pvis
        .windows(2)
        .map(|w| (w[1].z - w[0].z) / (w[1].s - w[0].s))
        .collect();
    let mut records = vec![CubicRecord {
        s: first.s,
        a: first.z,
        b: grades[0],
        c: 0.0,
        d: 0.0,
    }];
    let mut reach = first.s;
    for (i, p) in pvis.iter().enumerate().take(pvis.len() - 1).skip(1) {
        let (g1, g2) = (grades[i - 1], grades[i]);
        let half = 0.5 * p.r * (g2 - g1).abs();
        if p.s - half < reach - OVERLAP_TOLERANCE_M {
            return Err(err(
                p.line,
                format!(
                    "vertical curve of radius {} m starts at {:.3} m, before the previous one ends or the table starts ({:.3} m)",
                    p.r,
                    p.s - half,
                    reach
                ),
            ));
        }
        if half > 0.0 {
            // curves that meet (a compound vertical curve, rounded in the table to a
            // fraction of a millimetre): the tangent between them has no length
            if records.len() > 1 && records.last().is_some_and(|r| r.s >= p.s - half) {
                records.pop();
            }
            records.push(CubicRecord {
                s: p.s - half,
                a: p.z - g1 * half,
                b: g1,
                c: (g2 - g1) / (4.0 * half),
                d: 0.0,
            });
        }
        records.push(CubicRecord {
            s: p.s + half,
            a: p.z + g2 * half,
            b: g2,
            c: 0.0,
            d: 0.0,
        });
        reach = p.s + half;
    }
    if last.s < reach - OVERLAP_TOLERANCE_M {
        return Err(err(
            last.line,
            format!(
                "the table ends at {} m, inside the vertical curve before it (ends at {reach:.3} m)",
                last.s
            ),
        ));
    }
    let lo = grades.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = grades.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Ok(VerticalProfile {
        profile: CubicProfile {
            records,
            factor: 1.0,
        },
        pvis: pvis.len(),
        grade_range: (lo, hi),
    })
}

/// The PVI rows: finite numbers, stations increasing, radii ≥ 0.
fn read_rows(text: &str, file: &str) -> Result<Vec<Pvi>, RoadError> {
    let mut out: Vec<Pvi> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let err = |message: String| RoadError::Line {
            file: file.to_string(),
            line,
            message,
        };
        let f: Vec<&str> = raw
            .split([',', ' ', '\t', ';'])
            .filter(|s| !s.is_empty())
            .collect();
        if f.is_empty() {
            continue;
        }
        if f.len() > 3 {
            return Err(err(format!(
                "expected `station elevation [radius]`, got {} fields",
                f.len()
            )));
        }
        let num = |k: usize, what: &str| -> Result<f64, RoadError> {
            let s = f.get(k).copied().unwrap_or("");
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && v.abs() < 1e9)
                .ok_or_else(|| err(format!("expected a number for the {what}, got {s:?}")))
        };
        let s = num(0, "station")?;
        let z = num(1, "elevation")?;
        let r = if f.len() == 3 { num(2, "radius")? } else { 0.0 };
        if r < 0.0 {
            return Err(err(format!("vertical curve radius must be ≥ 0, got {r}")));
        }
        if let Some(prev) = out.last().filter(|prev| s <= prev.s) {
            return Err(err(format!(
                "station {s} m must exceed the previous PVI's {} m",
                prev.s
            )));
        }
        out.push(Pvi { s, z, r, line });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const M1K: &str = include_str!("../../tests/fixtures/cn_alignment_srbpy/M1K-0312.SQX");

    /// The real M1K table: the profile passes through every tangent's two PVIs (the tangent
    /// lines extended), is continuous with a continuous grade at every record start, and at
    /// each PVI with a curve lies `A·L/8` off the PVI (the parabola's middle ordinate, with
    /// `A = g₂ − g₁`): worked from the table by hand for the second row, K0+284.413 R 28 000:
    /// g₁ = (1600.48527847 − 1592.96540414)/284.41279604 = 0.026440, g₂ = (1607.19702280 −
    /// 1600.48527847)/(620.00001279 − 284.41279604) = 0.020000, L = 28 000·0.006440 = 180.32 m,
    /// middle ordinate −0.006440·180.32/8 = −0.14516 m.
    #[test]
    fn m1k_profile_through_its_pvis() {
        let v = parse_sqx(M1K, "M1K-0312.SQX").unwrap();
        assert_eq!(v.pvis, 30);
        let p = &v.profile;
        let (z, g, _) = p.eval(284.412_796_04);
        assert!((z - (1_600.485_278_47 - 0.145_16)).abs() < 1e-5, "{z}");
        // halfway through the change, the mean grade
        assert!((g - 0.5 * (0.026_440 + 0.020_000)).abs() < 1e-6, "{g}");
        // the curve starts 90.16 m before the PVI, on the first tangent
        assert!((p.records[1].s - (284.412_796_04 - 90.16)).abs() < 1e-2);
        // continuity of elevation and grade at every record start
        for w in p.records.windows(2) {
            let s = w[1].s;
            let before = CubicProfile {
                records: vec![w[0]],
                factor: 1.0,
            }
            .eval(s);
            let after = p.eval(s);
            assert!((before.0 - after.0).abs() < 1e-6, "z at {s}");
            assert!((before.1 - after.1).abs() < 1e-9, "grade at {s}");
        }
        // the first and last PVIs lie on the profile
        assert!((p.eval(0.0).0 - 1_592.965_404_14).abs() < 1e-9);
        assert!((p.eval(18_645.0).0 - 1_670.393_471_40).abs() < 1e-6);
        assert!(
            v.grade_range.0 < -0.02 && v.grade_range.1 > 0.02,
            "{:?}",
            v.grade_range
        );
    }

    #[test]
    fn bad_tables_name_the_line() {
        let cases = [
            ("0 1\n", "at least two PVIs"),
            ("0 1 500\n100 2\n", "first and last PVI"),
            ("0 1\n100 2 1e7\n200 1\n", "before the previous one ends"),
            ("0 1\n100 x\n", "elevation"),
            ("0 1\n0 2\n", "must exceed"),
            ("0 1\n50 2 -3\n100 1\n", "≥ 0"),
            ("0 1 2 3\n", "fields"),
        ];
        for (text, want) in cases {
            let e = parse_sqx(text, "t.SQX").unwrap_err().to_string();
            assert!(e.starts_with("t.SQX:"), "{e}");
            assert!(e.contains(want), "{text:?}: {e}");
        }
    }
}
