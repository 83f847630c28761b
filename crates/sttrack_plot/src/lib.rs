//! Figures (PNG and SVG) and the offline HTML report for sttrack.
#![warn(missing_docs, clippy::unwrap_used, clippy::expect_used)]
