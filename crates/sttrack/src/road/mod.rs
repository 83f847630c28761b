//! Road geometry: arc-length-parameterised reference paths.
//!
//! [`ReferencePath`] is what planners and controllers need from a road: its length, the pose
//! and curvature at a station, and the projection of a point onto it. [`Alignment`] is the one
//! concrete implementation: a chain of [`Element`]s (lines, arcs, clothoids and OpenDRIVE
//! polynomials), optionally offset laterally (lane centre lines) and concatenated from pieces
//! traversed forwards or backwards (routes through several roads). Every importer of
//! `sttrack_io::road` returns an [`Alignment`].

mod alignment;
mod element;
mod fit;
mod gaps;
mod offset;
mod path;

pub use alignment::{
    Alignment, AlignmentError, ElementRow, ElementSpec, JOINT_GAP_REPORT_M, JOINT_KINK_REPORT_RAD,
    Joint, MAX_CURVATURE, MAX_ELEMENT_LENGTH, MAX_SPIRAL_TURNING, MAX_TURNING,
};
pub use element::{Element, ElementPose, Geometry, PRange, ParamCurve, clothoid_delta};
pub use fit::{
    FIT_WARN_DEVIATION_M, FitError, FitOptions, FitReport, MAX_FIT_LENGTH_RATIO, MAX_KNOTS,
    fit_points, fit_report, reversals,
};
pub use gaps::{GAP_MIN_M, GAP_SPACING_FACTOR, PathGap, path_gaps};
pub use offset::{CubicProfile, CubicRecord, LateralOffset};
pub use path::{PathPose, Projection, ReferencePath, StationOutOfRange};
