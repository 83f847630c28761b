//! `.ICD` element lists (HintCAD / EICAD).
//!
//! Line 1: start station; line 2: `X, Y, azimuth` (X north, Y east, metres; azimuth in radians
//! clockwise from north); then one element per line: `1, L` straight; `2, R, L, d` arc;
//! `3, A, R, d` clothoid ∞ → R; `4, A, R, d` clothoid R → ∞; `6, A, R1, R2, d` clothoid
//! R1 → R2 (`d` = +1 right turn, −1 left); `0, 0, 0` ends the list. The end marker is
//! required: a file cut short (a copy broken off, a download stopped) would otherwise read as a
//! shorter road, its last line possibly a number cut in two.

use super::{RoadError, geometry_err, parse_station};
use std::f64::consts::FRAC_PI_2;
use sttrack::road::{Alignment, Element, Geometry};

fn fields(line: &str) -> Vec<&str> {
    line.split([',', ' ', '\t', ';'])
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect()
}

/// One line of the file, split into fields, with its line number for error messages.
struct Row<'a> {
    file: &'a str,
    ln: usize,
    f: Vec<&'a str>,
}

impl Row<'_> {
    fn err(&self, message: String) -> RoadError {
        RoadError::Line {
            file: self.file.to_string(),
            line: self.ln,
            message,
        }
    }
    /// Field `k` as a finite number.
    fn num(&self, k: usize, what: &str) -> Result<f64, RoadError> {
        let s = self.f.get(k).copied().unwrap_or("");
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| self.err(format!("expected a number for {what}, got {s:?}")))
    }
    /// Field `k` as a positive number.
    fn positive(&self, k: usize, what: &str, short: &str) -> Result<f64, RoadError> {
        let v = self.num(k, what)?;
        if v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(format!("{short} must be positive, got {v}")))
        }
    }
    /// Field `k` as a turn direction: the sign of the curvature (right turn `1` = clockwise).
    fn dir(&self, k: usize) -> Result<f64, RoadError> {
        let d = self.num(k, "direction")?;
        if d == 1.0 {
            Ok(-1.0)
        } else if d == -1.0 {
            Ok(1.0)
        } else {
            Err(self.err(format!("direction must be 1 or -1, got {d}")))
        }
    }
    /// Exactly `n` fields.
    fn need(&self, n: usize, what: &str) -> Result<(), RoadError> {
        if self.f.len() == n {
            Ok(())
        } else {
            Err(self.err(format!(
                "element code {} expects {what}, got {} fields",
                self.f.first().copied().unwrap_or(""),
                self.f.len()
            )))
        }
    }
}

/// Parses an `.ICD` text into an alignment.
pub(crate) fn parse_icd(text: &str, name: &str) -> Result<Alignment, RoadError> {
    let err = |line: usize, message: String| RoadError::Line {
        file: name.to_string(),
        line,
        message,
    };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty());
    let (ln, first) = lines
        .next()
        .ok_or_else(|| err(1, "empty file, expected the start station".into()))?;
    let station = parse_station(first)
        .ok_or_else(|| err(ln, format!("expected the start station, got {first:?}")))?;
    let (ln, second) = lines
        .next()
        .ok_or_else(|| err(ln + 1, "expected the start point `X, Y, azimuth`".into()))?;
    let start = Row {
        file: name,
        ln,
        f: fields(second),
    };
    if start.f.len() != 3 {
        return Err(start.err(format!(
            "expected `X, Y, azimuth` (3 numbers), got {} fields",
            start.f.len()
        )));
    }
    let north = start.num(0, "X (north)")?;
    let east = start.num(1, "Y (east)")?;
    let az = start.num(2, "azimuth")?;
    let (mut x, mut y, mut h) = (east, north, FRAC_PI_2 - az);
    let mut elements = Vec::new();
    let mut ended = false;
    let mut last_line = ln;
    for (ln, line) in lines {
        last_line = ln;
        if ended {
            return Err(err(ln, "data after the `0, 0, 0` end marker".into()));
        }
        let row = Row {
            file: name,
            ln,
            f: fields(line),
        };
        let Some((length, geometry)) = element(&row)? else {
            ended = true;
            continue;
        };
        let e = Element {
            x,
            y,
            heading: h,
            length,
            geometry,
        };
        e.check(elements.len())
            .map_err(|cause| err(ln, cause.to_string()))?;
        let end = e.end_pose();
        x = end.x;
        y = end.y;
        h = end.heading;
        elements.push(e);
    }
    if elements.is_empty() {
        return Err(err(1, "no elements".into()));
    }
    if !ended {
        return Err(err(
            last_line,
            format!(
                "the element list ends without the `0, 0, 0` end marker after {} elements: the file looks cut short",
                elements.len()
            ),
        ));
    }
    Alignment::from_placed(station, elements).map_err(geometry_err(name))
}

/// The length and geometry of one element row; `None` for the `0, 0, 0` end marker.
fn element(row: &Row) -> Result<Option<(f64, Geometry)>, RoadError> {
    let code = row.f.first().copied().unwrap_or("");
    Ok(Some(match code {
        "0" => return Ok(None),
        "1" => {
            row.need(2, "`1, L`")?;
            (row.positive(1, "length", "length")?, Geometry::Line)
        }
        "2" => {
            row.need(4, "`2, R, L, d`")?;
            let r = row.positive(1, "radius", "radius")?;
            let l = row.positive(2, "length", "length")?;
            let s = row.dir(3)?;
            (l, Geometry::Arc { curvature: s / r })
        }
        "3" | "4" => {
            row.need(4, "`3|4, A, R, d`")?;
            let a = row.positive(1, "clothoid parameter A", "A")?;
            let r = row.positive(2, "radius", "radius")?;
            let s = row.dir(3)?;
            let (k0, k1) = if code == "3" {
                (0.0, s / r)
            } else {
                (s / r, 0.0)
            };
            (
                a * a / r,
                Geometry::Clothoid {
                    curvature_start: k0,
                    curvature_end: k1,
                },
            )
        }
        "6" => {
            row.need(5, "`6, A, R1, R2, d`")?;
            let a = row.positive(1, "clothoid parameter A", "A")?;
            let r1 = row.positive(2, "radius R1", "R1")?;
            let r2 = row.positive(3, "radius R2", "R2")?;
            let s = row.dir(4)?;
            let l = a * a * (1.0 / r1 - 1.0 / r2).abs();
            if l <= 0.0 {
                return Err(row.err("clothoid R1 → R2 with R1 = R2 has no length".into()));
            }
            (
                l,
                Geometry::Clothoid {
                    curvature_start: s / r1,
                    curvature_end: s / r2,
                },
            )
        }
        other => {
            return Err(row.err(format!(
                "unknown element code {other:?}, expected 0, 1, 2, 3, 4 or 6"
            )));
        }
    }))
}
