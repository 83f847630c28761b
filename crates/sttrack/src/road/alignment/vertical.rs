//! The vertical profile of an alignment: elevation and grade along the road.
//!
//! The profile belongs to the reference line (OpenDRIVE `elevationProfile`, a `.SQX`
//! vertical-curve table) and travels with it through every edit: a lane centre line, a
//! reversed or cut stretch, a route of several roads each see the elevation of the reference
//! station under them.

use super::{Alignment, AlignmentError};
use crate::road::offset::CubicProfile;
use std::sync::Arc;

/// Half the station step of the central difference that gives the grade, m.
const GRADE_HALF_STEP_M: f64 = 0.05;
/// Largest elevation a profile may reach, m (beyond any road on Earth).
const MAX_ELEVATION_M: f64 = 1e5;
/// Steepest grade a profile may have, dz/ds (100 %; the steepest public streets are 35 %).
const MAX_GRADE: f64 = 1.0;

/// Every record, over the part of the alignment it covers, stays within
/// [`MAX_ELEVATION_M`] and [`MAX_GRADE`] at 17 points (a cubic bounded at four or more points
/// of an interval is bounded on all of it, so the profile evaluates finite everywhere).
fn check_plausible(
    records: &[crate::road::CubicRecord],
    factor: f64,
    length: f64,
) -> Result<(), AlignmentError> {
    for (index, r) in records.iter().enumerate() {
        let from = if index == 0 { 0.0 } else { r.s.max(0.0) };
        let to = records.get(index + 1).map_or(length, |n| n.s.min(length));
        if to < from {
            continue;
        }
        let one = CubicProfile {
            records: vec![*r],
            factor,
        };
        for k in 0..=16 {
            let (z, g, _) = one.eval(from + (to - from) * f64::from(k) / 16.0);
            if !(z.abs() <= MAX_ELEVATION_M && g.abs() <= MAX_GRADE) {
                return Err(AlignmentError::BadElevation {
                    index,
                    what: "elevation beyond ±100 km or grade beyond 100 % on the road",
                });
            }
        }
    }
    Ok(())
}

impl Alignment {
    /// This alignment with the vertical profile `profile`: its records' stations are this
    /// alignment's absolute stations (`a + b·ds + c·ds² + d·ds³` from each record's start, in
    /// metres; the first record extends backwards and the last forwards). Only for a plain
    /// alignment as built ([`Alignment::from_elements`], [`Alignment::from_placed`]); edit it
    /// afterwards. Records must be finite and in increasing station order.
    ///
    /// ```
    /// use sttrack::road::{Alignment, CubicProfile, CubicRecord, ElementSpec};
    /// let road = Alignment::from_elements(0.0, 0.0, 0.0, 1000.0, &[ElementSpec::Line { length: 200.0 }])
    ///     .unwrap();
    /// // a 4 % climb from K1+000
    /// let rec = CubicRecord { s: 1000.0, a: 100.0, b: 0.04, c: 0.0, d: 0.0 };
    /// let road = road.with_elevation(CubicProfile { records: vec![rec], factor: 1.0 }).unwrap();
    /// assert!((road.elevation_at(1100.0).unwrap() - 104.0).abs() < 1e-12);
    /// assert!((road.grade_at(1100.0) - 0.04).abs() < 1e-12);
    /// assert!((road.reversed(0.0).grade_at(50.0) + 0.04).abs() < 1e-9);
    /// ```
    pub fn with_elevation(mut self, profile: CubicProfile) -> Result<Alignment, AlignmentError> {
        let plain = matches!(self.pieces.as_slice(), [p] if p.offset.is_none() && !p.reversed
            && p.s_from == 0.0 && p.s_to == p.chain.length);
        if !plain {
            return Err(AlignmentError::ElevationOfComposite);
        }
        let mut last = f64::NEG_INFINITY;
        for (index, r) in profile.records.iter().enumerate() {
            if ![r.s, r.a, r.b, r.c, r.d].iter().all(|v| v.is_finite())
                || !profile.factor.is_finite()
            {
                return Err(AlignmentError::BadElevation {
                    index,
                    what: "non-finite value",
                });
            }
            if r.s < last {
                return Err(AlignmentError::BadElevation {
                    index,
                    what: "station before the previous record's",
                });
            }
            last = r.s;
        }
        let shift = self.start_station;
        let records: Vec<_> = profile
            .records
            .iter()
            .map(|r| crate::road::CubicRecord {
                s: r.s - shift,
                ..*r
            })
            .collect();
        let length = self.length;
        check_plausible(&records, profile.factor, length)?;
        if let Some(p) = self.pieces.first_mut() {
            let mut chain = (*p.chain).clone();
            chain.elevation = Some(CubicProfile {
                records,
                factor: profile.factor,
            });
            p.chain = Arc::new(chain);
        }
        Ok(self)
    }

    /// `true` when any part of this alignment has a vertical profile.
    pub fn has_elevation(&self) -> bool {
        self.pieces.iter().any(|p| p.chain.elevation.is_some())
    }

    /// Elevation of the road at absolute station `s` (clamped to the alignment), m; `None`
    /// where that part of the road has no vertical profile.
    pub fn elevation_at(&self, s: f64) -> Option<f64> {
        let (i, local) = self.locate(s);
        let p = self.pieces.get(i)?;
        let profile = p.chain.elevation.as_ref()?;
        Some(profile.eval(p.ref_station(local)).0)
    }

    /// Grade of the road in the direction of travel at absolute station `s`, dz/ds (0.04 is a
    /// 4 % climb); 0 where the road has no vertical profile. A central difference over
    /// ±5 cm of this alignment's own stations, so that lane centre lines (whose stations run
    /// faster or slower than the reference line's in curves) and reversed stretches see the
    /// grade they drive.
    pub fn grade_at(&self, s: f64) -> f64 {
        let (a, b) = (self.start_station, self.start_station + self.length);
        let lo = (s - GRADE_HALF_STEP_M).max(a);
        let hi = (s + GRADE_HALF_STEP_M).min(b);
        match (self.elevation_at(lo), self.elevation_at(hi)) {
            (Some(z0), Some(z1)) if hi > lo => (z1 - z0) / (hi - lo),
            _ => 0.0,
        }
    }
}
