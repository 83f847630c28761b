//! `.ICD` element lists (HintCAD / EICAD).
//!
//! Line 1: start station; line 2: `X, Y, azimuth` (X north, Y east, metres; azimuth in radians
//! clockwise from north); then one element per line: `1, L` straight; `2, R, L, d` arc;
//! `3, A, R, d` clothoid ∞ → R; `4, A, R, d` clothoid R → ∞; `6, A, R1, R2, d` clothoid
//! R1 → R2 (`d` = +1 right turn, −1 left); `0, 0, 0` ends the list.

use super::{RoadError, geometry_err, parse_station};
use std::f64::consts::FRAC_PI_2;
use sttrack::road::{Alignment, Element, Geometry};

fn fields(line: &str) -> Vec<&str> {
    line.split([',', ' ', '\t', ';'])
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect()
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
    let f = fields(second);
    let num = |ln: usize, s: &str, what: &str| -> Result<f64, RoadError> {
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| err(ln, format!("expected a number for {what}, got {s:?}")))
    };
    if f.len() != 3 {
        return Err(err(
            ln,
            format!(
                "expected `X, Y, azimuth` (3 numbers), got {} fields",
                f.len()
            ),
        ));
    }
    let north = num(ln, f[0], "X (north)")?;
    let east = num(ln, f[1], "Y (east)")?;
    let az = num(ln, f[2], "azimuth")?;
    let (mut x, mut y, mut h) = (east, north, FRAC_PI_2 - az);
    let mut elements = Vec::new();
    let mut ended = false;
    for (ln, line) in lines {
        if ended {
            return Err(err(ln, "data after the `0, 0, 0` end marker".into()));
        }
        let f = fields(line);
        let code = f.first().copied().unwrap_or("");
        let need = |n: usize, what: &str| -> Result<(), RoadError> {
            if f.len() == n {
                Ok(())
            } else {
                Err(err(
                    ln,
                    format!("element code {code} expects {what}, got {} fields", f.len()),
                ))
            }
        };
        let positive = |v: f64, what: &str| -> Result<f64, RoadError> {
            if v > 0.0 {
                Ok(v)
            } else {
                Err(err(ln, format!("{what} must be positive, got {v}")))
            }
        };
        let dir = |s: &str| -> Result<f64, RoadError> {
            let d = num(ln, s, "direction")?;
            // right turn (d = 1) = negative (clockwise) curvature
            if d == 1.0 {
                Ok(-1.0)
            } else if d == -1.0 {
                Ok(1.0)
            } else {
                Err(err(ln, format!("direction must be 1 or -1, got {d}")))
            }
        };
        let (length, geometry) = match code {
            "0" => {
                ended = true;
                continue;
            }
            "1" => {
                need(2, "`1, L`")?;
                (
                    positive(num(ln, f[1], "length")?, "length")?,
                    Geometry::Line,
                )
            }
            "2" => {
                need(4, "`2, R, L, d`")?;
                let r = positive(num(ln, f[1], "radius")?, "radius")?;
                let l = positive(num(ln, f[2], "length")?, "length")?;
                let s = dir(f[3])?;
                (l, Geometry::Arc { curvature: s / r })
            }
            "3" | "4" => {
                need(4, "`3|4, A, R, d`")?;
                let a = positive(num(ln, f[1], "clothoid parameter A")?, "A")?;
                let r = positive(num(ln, f[2], "radius")?, "radius")?;
                let s = dir(f[3])?;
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
                need(5, "`6, A, R1, R2, d`")?;
                let a = positive(num(ln, f[1], "clothoid parameter A")?, "A")?;
                let r1 = positive(num(ln, f[2], "radius R1")?, "R1")?;
                let r2 = positive(num(ln, f[3], "radius R2")?, "R2")?;
                let s = dir(f[4])?;
                let l = a * a * (1.0 / r1 - 1.0 / r2).abs();
                if l <= 0.0 {
                    return Err(err(
                        ln,
                        "clothoid R1 → R2 with R1 = R2 has no length".into(),
                    ));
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
                return Err(err(
                    ln,
                    format!("unknown element code {other:?}, expected 0, 1, 2, 3, 4 or 6"),
                ));
            }
        };
        let e = Element {
            x,
            y,
            heading: h,
            length,
            geometry,
        };
        let end = e.end_pose();
        x = end.x;
        y = end.y;
        h = end.heading;
        elements.push(e);
    }
    if elements.is_empty() {
        return Err(err(1, "no elements".into()));
    }
    Alignment::from_placed(station, elements).map_err(geometry_err(name))
}
