//! Lateral offset functions (OpenDRIVE `laneOffset` and lane `width` records).

use serde::{Deserialize, Serialize};

/// One cubic record `a + b·ds + c·ds² + d·ds³`, valid from `s` (reference-line station, m)
/// to the next record, with `ds = s_ref − s`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CubicRecord {
    /// Start of the record, reference-line station (m, relative to the reference chain start).
    pub s: f64,
    /// Constant term, m.
    pub a: f64,
    /// Linear term.
    pub b: f64,
    /// Quadratic term, 1/m.
    pub c: f64,
    /// Cubic term, 1/m².
    pub d: f64,
}

/// A piecewise cubic profile (records sorted by `s`), multiplied by `factor`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CubicProfile {
    /// The records, sorted by start.
    pub records: Vec<CubicRecord>,
    /// Factor applied to the profile (for example `0.5` for half a lane width, `-1` for a lane
    /// on the right).
    pub factor: f64,
}

impl CubicProfile {
    /// Value, first and second derivative at reference station `s`.
    pub fn eval(&self, s: f64) -> (f64, f64, f64) {
        let idx = self.records.partition_point(|r| r.s <= s);
        // before the first record: extrapolate the first one
        let Some(r) = self.records.get(idx.saturating_sub(1)) else {
            return (0.0, 0.0, 0.0);
        };
        let t = s - r.s;
        let v = r.a + t * (r.b + t * (r.c + t * r.d));
        let d1 = r.b + t * (2.0 * r.c + 3.0 * r.d * t);
        let d2 = 2.0 * r.c + 6.0 * r.d * t;
        (self.factor * v, self.factor * d1, self.factor * d2)
    }
}

/// A lateral offset from a reference line: the sum of cubic profiles (m, left positive), as a
/// function of the reference-line station.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct LateralOffset {
    /// Terms of the sum.
    pub terms: Vec<CubicProfile>,
}

impl LateralOffset {
    /// A constant offset (m, left positive).
    pub fn constant(offset: f64) -> Self {
        LateralOffset {
            terms: vec![CubicProfile {
                records: vec![CubicRecord {
                    s: 0.0,
                    a: offset,
                    b: 0.0,
                    c: 0.0,
                    d: 0.0,
                }],
                factor: 1.0,
            }],
        }
    }

    /// Offset, its first and second derivative with respect to the reference station.
    pub fn eval(&self, s: f64) -> (f64, f64, f64) {
        let mut acc = (0.0, 0.0, 0.0);
        for t in &self.terms {
            let (a, b, c) = t.eval(s);
            acc.0 += a;
            acc.1 += b;
            acc.2 += c;
        }
        acc
    }
}
