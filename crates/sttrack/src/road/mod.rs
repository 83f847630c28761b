//! Road geometry: arc-length-parameterised reference paths.
//!
//! [`ReferencePath`] is what planners and controllers need from a road: its length, the pose
//! and curvature at a station, and the projection of a point onto it. Alignments (chains of
//! lines, arcs, clothoids and OpenDRIVE polynomials) implement it.

mod path;

pub use path::{PathPose, Projection, ReferencePath};
