//! Writing trajectory CSV: deterministic shortest round-trip floats.

use std::fmt::Write as _;
use sttrack::trajectory::{Sample, Trajectory};

/// Appends a float to `out` in the shortest representation that round-trips (deterministic).
#[inline]
pub fn push_f64(out: &mut String, v: f64) {
    if v.is_finite() {
        let mut b = ryu::Buffer::new();
        let s = b.format_finite(v);
        out.push_str(s.strip_suffix(".0").unwrap_or(s));
    } else {
        let _ = write!(out, "{v}");
    }
}

/// Appends an optional float (empty cell for `None`).
#[inline]
pub fn push_opt(out: &mut String, v: Option<f64>) {
    if let Some(v) = v {
        push_f64(out, v);
    }
}

/// The columns of a trajectory CSV after `t`, in order.
pub const TRAJECTORY_COLUMNS: [&str; 7] =
    ["x", "y", "v", "heading", "acceleration", "curvature", "s"];

/// The values of one trajectory CSV row after `t` ([`TRAJECTORY_COLUMNS`]).
pub fn sample_row(s: &Sample) -> [Option<f64>; 7] {
    [
        Some(s.x),
        Some(s.y),
        Some(s.v),
        Some(s.heading),
        s.accel,
        s.curvature,
        s.s,
    ]
}

/// Writes a trajectory as CSV with header `t,x,y,v,heading,acceleration,curvature,s`
/// (t in seconds since the trajectory epoch; empty cells for absent optional fields).
pub fn trajectory_to_csv(traj: &Trajectory) -> String {
    trajectory_to_csv_counting(traj, &mut |_| {})
}

/// Bytes a trajectory CSV row takes on average (the capacity reserved per sample; a planned
/// target's rows are 80–100 bytes): what [`csv_size_estimate`] multiplies.
pub const CSV_BYTES_PER_ROW: usize = 96;

/// The size of a trajectory CSV of `samples` rows, estimated before writing it, bytes.
pub fn csv_size_estimate(samples: usize) -> u64 {
    (samples as u64).saturating_mul(CSV_BYTES_PER_ROW as u64) + 64
}

/// [`trajectory_to_csv`], calling `rows_done(n)` after every block of `n` rows (65,536, the
/// last one shorter): for a progress bar on a large target.
pub fn trajectory_to_csv_counting(traj: &Trajectory, rows_done: &mut dyn FnMut(u64)) -> String {
    const BLOCK: usize = 1 << 16;
    let mut out = String::with_capacity(traj.len() * CSV_BYTES_PER_ROW + 64);
    out.push_str("t,x,y,v,heading,acceleration,curvature,s\n");
    for block in traj.samples().chunks(BLOCK) {
        for s in block {
            sttrack::time::push_secs(&mut out, s.t);
            for v in sample_row(s) {
                out.push(',');
                push_opt(&mut out, v);
            }
            out.push('\n');
        }
        rows_done(block.len() as u64);
    }
    out
}
