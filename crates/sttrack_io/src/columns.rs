//! The tables of a run directory as columns instead of CSV text, for bindings that hand them
//! to data-frame libraries (the Python package): the same column names and the same values as
//! `target.csv`, `actual.csv`, `control.csv` and `errors.csv` — `t` as the exact decimal the
//! CSV prints (the nearest nanosecond, see [`sttrack::time::push_secs`]), every other float as
//! is (the CSV prints shortest round-trip floats), an empty cell as NaN — and, the other way,
//! trajectories from columns as the CSV reader builds them.

use crate::evaluation::{ERRORS_HEADER, deviation_row, lateral_code, longitudinal_code};
use crate::run_dir::{ACTUAL_HEADER, CONTROL_HEADER, actual_row, control_row};
use crate::trajectory_csv::{TRAJECTORY_COLUMNS, sample_row};
use sttrack::Timestamp;
use sttrack::closed_loop::ClosedLoopRun;
use sttrack::judgement::Deviation;
use sttrack::trajectory::{Sample, Trajectory, TrajectoryError};
use thiserror::Error;

/// Named float columns, in file order.
pub type Columns = Vec<(String, Vec<f64>)>;

/// `t` as the CSV prints it: the time rounded to the nearest nanosecond (non-finite as is).
pub fn csv_time(t: f64) -> f64 {
    Timestamp::from_secs_f64(t).map_or(t, |ts| ts.secs_since(Timestamp(0)))
}

/// Columns from rows: `names` (the CSV header, `t` first), `rows` of `(t, values)`.
fn build<const N: usize>(
    header: &str,
    rows: impl ExactSizeIterator<Item = (f64, [f64; N])>,
) -> Columns {
    let n = rows.len();
    let mut cols: Vec<Vec<f64>> = (0..=N).map(|_| Vec::with_capacity(n)).collect();
    for (t, values) in rows {
        if let Some(c) = cols.first_mut() {
            c.push(csv_time(t));
        }
        for (c, v) in cols.iter_mut().skip(1).zip(values) {
            c.push(v);
        }
    }
    header.split(',').map(String::from).zip(cols).collect()
}

/// The columns of `target.csv` (`t,x,y,v,heading,acceleration,curvature,s`).
pub fn trajectory_columns(traj: &Trajectory) -> Columns {
    let header = std::iter::once("t")
        .chain(TRAJECTORY_COLUMNS)
        .collect::<Vec<_>>()
        .join(",");
    build(
        &header,
        traj.samples()
            .iter()
            .map(|s| (s.t, sample_row(s).map(|v| v.unwrap_or(f64::NAN)))),
    )
}

/// The columns of `target.csv` with `t` absolute: the epoch plus `t`, in seconds as `f64`
/// (exact to the nanosecond below about 104 days of absolute time, so boot-time clocks keep
/// every nanosecond and Unix times about a quarter of a microsecond).
pub fn absolute_trajectory_columns(traj: &Trajectory) -> Columns {
    let mut cols = trajectory_columns(traj);
    if let Some((_, t)) = cols.first_mut() {
        let epoch = traj.epoch();
        for (v, s) in t.iter_mut().zip(traj.samples()) {
            *v = epoch.offset_secs(s.t).as_secs_f64();
        }
    }
    cols
}

/// The columns of `actual.csv` ([`ACTUAL_HEADER`]).
pub fn actual_columns(run: &ClosedLoopRun) -> Columns {
    build(
        ACTUAL_HEADER,
        run.actual.iter().map(|a| (a.t, actual_row(a))),
    )
}

/// The columns of `control.csv` ([`CONTROL_HEADER`]).
pub fn control_columns(run: &ClosedLoopRun) -> Columns {
    build(
        CONTROL_HEADER,
        run.log.iter().map(|c| (c.t, control_row(c))),
    )
}

/// One block of rows of the `errors` columns: a slice of each float column, then of the two
/// class-code columns.
type RowBlock<'a> = (Vec<&'a mut [f64]>, &'a mut [u8], &'a mut [u8]);

/// The columns of `errors.csv` ([`ERRORS_HEADER`]): the float columns, then the codes of the
/// longitudinal and lateral classes (indices into
/// [`crate::evaluation::LONGITUDINAL_CLASSES`] and [`crate::evaluation::LATERAL_CLASSES`]).
pub fn errors_columns(d: &[Deviation]) -> (Columns, Vec<u8>, Vec<u8>) {
    use rayon::prelude::*;
    // rows in blocks of 2¹⁶ filled in parallel: each value is a function of its own record,
    // so the columns are the same on any number of threads
    const BLOCK: usize = 1 << 16;
    let n = d.len();
    let names: Vec<&str> = ERRORS_HEADER.split(',').take(12).collect();
    let mut cols: Vec<Vec<f64>> = names.iter().map(|_| vec![0.0; n]).collect();
    let (mut lon, mut lat) = (vec![0u8; n], vec![0u8; n]);
    let mut blocks: Vec<RowBlock<'_>> = lon
        .chunks_mut(BLOCK)
        .zip(lat.chunks_mut(BLOCK))
        .map(|(a, b)| (Vec::with_capacity(names.len()), a, b))
        .collect();
    for c in &mut cols {
        for (b, part) in blocks.iter_mut().zip(c.chunks_mut(BLOCK)) {
            b.0.push(part);
        }
    }
    blocks
        .into_par_iter()
        .zip(d.par_chunks(BLOCK))
        .for_each(|((mut parts, lon, lat), rows)| {
            for (j, r) in rows.iter().enumerate() {
                let (v, o) = deviation_row(r);
                let values = std::iter::once(csv_time(r.t))
                    .chain(v)
                    .chain(o.map(|x| x.unwrap_or(f64::NAN)));
                for (c, x) in parts.iter_mut().zip(values) {
                    if let Some(slot) = c.get_mut(j) {
                        *slot = x;
                    }
                }
                if let (Some(a), Some(b)) = (lon.get_mut(j), lat.get_mut(j)) {
                    *a = longitudinal_code(r.longitudinal);
                    *b = lateral_code(r.lateral_class);
                }
            }
        });
    let cols = names.into_iter().map(String::from).zip(cols).collect();
    (cols, lon, lat)
}

/// A trajectory given as columns (slices of equal length, SI units, heading rad CCW from east):
/// `t` in seconds; `v` and `heading` both or neither (then they are derived from the positions,
/// as for a CSV file without them); the optional columns may hold NaN for a missing value.
#[derive(Debug, Clone, Copy)]
pub struct TrajectoryArrays<'a> {
    /// Time, s (absolute or relative; rounded to the nearest nanosecond).
    pub t: &'a [f64],
    /// East, m.
    pub x: &'a [f64],
    /// North, m.
    pub y: &'a [f64],
    /// Speed, m/s.
    pub v: Option<&'a [f64]>,
    /// Heading, rad.
    pub heading: Option<&'a [f64]>,
    /// Acceleration, m/s².
    pub acceleration: Option<&'a [f64]>,
    /// Curvature, 1/m.
    pub curvature: Option<&'a [f64]>,
    /// Station, m.
    pub s: Option<&'a [f64]>,
}

/// Why columns do not form a trajectory.
#[derive(Debug, Error)]
pub enum ArraysError {
    /// A column's length differs from `t`'s.
    #[error("{name}: column `{column}` has {len} values, `t` has {expected}")]
    Length {
        /// The trajectory's name.
        name: String,
        /// The column.
        column: String,
        /// Its length.
        len: usize,
        /// The length of `t`.
        expected: usize,
    },
    /// Only one of `v` and `heading` was given.
    #[error("{name}: give both `v` and `heading` or neither (got only `{given}`)")]
    HalfVelocity {
        /// The trajectory's name.
        name: String,
        /// The column given.
        given: &'static str,
    },
    /// A time is not finite or beyond the ±292-year nanosecond range.
    #[error("{name}: row {row}: time {t} s is not a usable time")]
    Time {
        /// The trajectory's name.
        name: String,
        /// 0-based row.
        row: usize,
        /// The value.
        t: f64,
    },
    /// The samples do not form a trajectory.
    #[error("{name}: {source}")]
    Trajectory {
        /// The trajectory's name.
        name: String,
        /// The cause.
        #[source]
        source: TrajectoryError,
    },
}

/// Builds a trajectory from columns as the CSV reader builds one from a file: times rounded to
/// the nearest nanosecond, the epoch at the first time, `t` relative to it; `name` names the
/// trajectory in errors.
pub fn trajectory_from_arrays(
    a: &TrajectoryArrays<'_>,
    name: &str,
) -> Result<Trajectory, ArraysError> {
    let n = a.t.len();
    let named = [
        ("x", Some(a.x)),
        ("y", Some(a.y)),
        ("v", a.v),
        ("heading", a.heading),
        ("acceleration", a.acceleration),
        ("curvature", a.curvature),
        ("s", a.s),
    ];
    for (column, c) in named {
        if let Some(c) = c.filter(|c| c.len() != n) {
            return Err(ArraysError::Length {
                name: name.to_string(),
                column: column.to_string(),
                len: c.len(),
                expected: n,
            });
        }
    }
    let given = match (a.v, a.heading) {
        (Some(v), Some(h)) => Some((v, h)),
        (None, None) => None,
        (Some(_), None) => {
            return Err(ArraysError::HalfVelocity {
                name: name.into(),
                given: "v",
            });
        }
        (None, Some(_)) => {
            return Err(ArraysError::HalfVelocity {
                name: name.into(),
                given: "heading",
            });
        }
    };
    let stamp = |row: usize, t: f64| {
        Timestamp::from_secs_f64(t).ok_or_else(|| ArraysError::Time {
            name: name.to_string(),
            row,
            t,
        })
    };
    let epoch = match a.t.first() {
        Some(&t) => stamp(0, t)?,
        None => Timestamp::default(),
    };
    let opt =
        |c: Option<&[f64]>, i: usize| c.and_then(|c| c.get(i).copied()).filter(|v| !v.is_nan());
    let mut samples: Vec<Sample> = Vec::with_capacity(n);
    for (i, &t) in a.t.iter().enumerate() {
        samples.push(Sample {
            t: stamp(i, t)?.secs_since(epoch),
            x: a.x.get(i).copied().unwrap_or(f64::NAN),
            y: a.y.get(i).copied().unwrap_or(f64::NAN),
            v: given.and_then(|(v, _)| v.get(i).copied()).unwrap_or(0.0),
            heading: given.and_then(|(_, h)| h.get(i).copied()).unwrap_or(0.0),
            accel: opt(a.acceleration, i),
            curvature: opt(a.curvature, i),
            s: opt(a.s, i),
        });
    }
    let traj = if given.is_some() {
        Trajectory::new(epoch, samples)
    } else {
        Trajectory::from_positions(epoch, samples)
    };
    traj.map_err(|source| ArraysError::Trajectory {
        name: name.to_string(),
        source,
    })
}
