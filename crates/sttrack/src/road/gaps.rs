//! Gaps in a path's points: chords far longer than the path's usual spacing.
//!
//! A recorded path or a race-track centre line has points at a fairly steady spacing; a chord
//! many times that long is a hole (missing rows, a GNSS dropout, a stretch cut out of a file),
//! and the smoothing spline of [`super::fit_points`] bridges it with a smooth curve that no
//! point supports. A closed track's closing chord (the last point back to the first) is checked
//! like the others: a long one means the points do not go round the loop.
//!
//! **The rule.** A chord is a gap when it is longer than [`GAP_SPACING_FACTOR`] (10) times the
//! median spacing of the points *and* longer than [`GAP_MIN_M`] (20 m). The median (of the
//! chords longer than 1 µm, so a vehicle standing still does not pull it to zero) is the
//! spacing the file keeps; ten times it is a hole of at least nine missing points, and the
//! 20 m floor keeps a densely sampled path (0.1 m points) from flagging a 2 m dropout that the
//! fit's 2 m knots bridge anyway. Measured: the TUMFTM Norisring centre line (460 points,
//! median spacing 5.00 m) has chords of 4.33 to 5.41 m and a closing chord of 5.00 m.

/// A chord longer than [`GAP_SPACING_FACTOR`] times the median spacing and [`GAP_MIN_M`].
pub const GAP_SPACING_FACTOR: f64 = 10.0;

/// Shortest chord that counts as a gap, m (20).
pub const GAP_MIN_M: f64 = 20.0;

/// A gap between two consecutive points of a path ([`path_gaps`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathGap {
    /// 0-based index of the point before the gap (the last point for a closing chord).
    pub index: usize,
    /// Length of the chord, m.
    pub length_m: f64,
    /// Distance along the polyline from the first point to the gap's start, m.
    pub along_m: f64,
    /// Whether the gap is a closed track's closing chord (last point back to the first).
    pub closing: bool,
}

/// The gaps of a path's points and their median spacing, m (0 with fewer than two distinct
/// points); `closed` checks the closing chord too. See the module docs for the rule.
pub fn path_gaps(points: &[(f64, f64)], closed: bool) -> (Vec<PathGap>, f64) {
    let chord = |a: (f64, f64), b: (f64, f64)| (b.0 - a.0).hypot(b.1 - a.1);
    let chords: Vec<f64> = points.windows(2).map(|w| chord(w[0], w[1])).collect();
    let closing = match (points.first(), points.last()) {
        (Some(&f), Some(&l)) if closed && points.len() > 2 => Some(chord(l, f)),
        _ => None,
    };
    let mut spacings: Vec<f64> = chords
        .iter()
        .chain(&closing)
        .copied()
        .filter(|&c| c > 1e-6)
        .collect();
    if spacings.is_empty() {
        return (Vec::new(), 0.0);
    }
    let median = crate::metrics::quantile(&mut spacings, 0.5);
    let is_gap = |c: f64| c > GAP_SPACING_FACTOR * median && c > GAP_MIN_M;
    let mut gaps = Vec::new();
    let mut along = 0.0;
    for (index, &c) in chords.iter().enumerate() {
        if is_gap(c) {
            gaps.push(PathGap {
                index,
                length_m: c,
                along_m: along,
                closing: false,
            });
        }
        along += c;
    }
    if let Some(c) = closing.filter(|&c| is_gap(c)) {
        gaps.push(PathGap {
            index: points.len() - 1,
            length_m: c,
            along_m: along,
            closing: true,
        });
    }
    (gaps, median)
}

/// The warning text of a gap; point numbers are 1-based.
pub(super) fn gap_warning(g: &PathGap, median_m: f64) -> String {
    let ratio = g.length_m / median_m;
    if g.closing {
        format!(
            "the closing chord from the last point ({}) back to the first is {:.1} m, {ratio:.0} times the median point spacing of {median_m:.2} m: the points do not go round the loop, and `closed` bridges the gap with a curve no point supports; add the missing points or leave `closed` out",
            g.index + 1,
            g.length_m
        )
    } else {
        format!(
            "a gap of {:.1} m between points {} and {} ({:.1} m along the points), {ratio:.0} times the median point spacing of {median_m:.2} m: the fit bridges it with a curve no point supports; check the file for missing points",
            g.length_m,
            g.index + 1,
            g.index + 2,
            g.along_m
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 1 m points along x from 0 to 50 and from 80 to 100: one gap of 30 m (30 times the median
    /// 1 m) after point 51 (index 50), 50 m along; closed, the 100 m closing chord is a second.
    /// A 15 m hole is not a gap (under 20 m), nor is a 25 m hole in 5 m points (5 times).
    #[test]
    fn the_rule_on_hand_made_holes() {
        let pts: Vec<(f64, f64)> = (0..=50)
            .chain(80..=100)
            .map(|i| (f64::from(i), 0.0))
            .collect();
        let (gaps, median) = path_gaps(&pts, false);
        assert_eq!(median, 1.0);
        let g = PathGap {
            index: 50,
            length_m: 30.0,
            along_m: 50.0,
            closing: false,
        };
        assert_eq!(gaps, [g]);
        let (gaps, _) = path_gaps(&pts, true);
        let closing = PathGap {
            index: 71,
            length_m: 100.0,
            along_m: 100.0,
            closing: true,
        };
        assert_eq!(gaps, [g, closing]);
        assert!(gap_warning(&g, median).starts_with("a gap of 30.0 m between points 51 and 52"));
        let short: Vec<(f64, f64)> = (0..=50)
            .chain(65..=100)
            .map(|i| (f64::from(i), 0.0))
            .collect();
        assert!(path_gaps(&short, false).0.is_empty());
        let sparse: Vec<(f64, f64)> = (0..=20)
            .chain(25..=40)
            .map(|i| (5.0 * f64::from(i), 0.0))
            .collect();
        assert_eq!(path_gaps(&sparse, false).1, 5.0);
        assert!(path_gaps(&sparse, false).0.is_empty());
        // a vehicle standing still (repeated points) does not pull the median to zero
        let mut stop = pts.clone();
        stop.splice(10..10, std::iter::repeat_n((10.0, 0.0), 200));
        assert_eq!(path_gaps(&stop, false).1, 1.0);
    }
}
