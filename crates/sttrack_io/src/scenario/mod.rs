//! Scenario files (TOML): the road, the speed profile with its noise and seed, the sampling of
//! the target — and, added by the closed-loop commands, the `vehicle`, `controller` and
//! `simulation` sections (one field each on [`Scenario`]).
//!
//! Every section rejects unknown fields. Quantities accept a plain number in SI units or a
//! string with a unit suffix: speeds `"100km/h"`, `"27.8m/s"`, `"30mph"`; accelerations
//! `"1.5m/s2"`, `"0.2g"`; jerks `"1m/s3"`; lengths `"1.5km"`, `"0.5m"`; durations `"10ms"`, `"4s"`;
//! fractions `"2%"`. The full field reference is `docs/src/scenario-files.md` (the book).
//!
//! Scenarios are named by a file path or by the name of a built-in ([`BUILTINS`], the paper's
//! experiments, embedded in the binary so they work from any directory). Before parsing,
//! [`ScenarioSource::set`] applies `key=value` overrides with dotted key paths
//! (`profile.noise.seed=8`, `road.elements.1.length=50`) to the TOML table; the value is read as
//! a TOML value (`8`, `0.02`, `true`, `"x"`, `[1, 2]`) or, failing that, as a string
//! (`100km/h`), and a key the schema does not know is an error naming it.
//!
//! ```
//! use sttrack_io::scenario::ScenarioSource;
//! let mut src = ScenarioSource::open("straight_20").unwrap();
//! src.set("profile.desired_speed", "25km/h").unwrap();
//! let scenario = src.parse().unwrap();
//! assert!((scenario.profile.desired_speed - 25.0 / 3.6).abs() < 1e-12);
//! let (road, target) = scenario.plan_target(src.base_dir()).unwrap();
//! assert_eq!(target.samples().last().unwrap().s, Some(200.0));
//! # let _ = road;
//! assert!(src.set("profile.desired_sped", "1").is_ok()); // checked when parsing:
//! assert!(src.parse().unwrap_err().to_string().contains("profile.desired_sped"));
//! ```

use crate::road::RoadError;
use sttrack::planning::PlanError;
use sttrack::road::AlignmentError;
use thiserror::Error;

/// A built-in scenario: name, one-line description and the TOML text.
#[derive(Debug, Clone, Copy)]
pub struct Builtin {
    /// Name, as given to `--scenario`.
    pub name: &'static str,
    /// The TOML text.
    pub text: &'static str,
}

macro_rules! builtin {
    ($name:literal) => {
        Builtin {
            name: $name,
            text: include_str!(concat!("../../../../scenarios/paper/", $name, ".toml")),
        }
    };
}

/// The shipped scenarios (`scenarios/paper/*.toml`), embedded.
pub const BUILTINS: &[Builtin] = &[
    builtin!("straight_20"),
    builtin!("straight_25"),
    builtin!("straight_30"),
    builtin!("curve_10"),
    builtin!("curve_12"),
    builtin!("curve_15"),
    builtin!("mix2010"),
    builtin!("mix2512"),
    builtin!("mix3015"),
    builtin!("highway100"),
];

/// A built-in road: name, file name (for the format and error messages) and bytes.
#[derive(Debug, Clone, Copy)]
pub struct BuiltinRoad {
    /// Name, as given to `road.builtin`.
    pub name: &'static str,
    /// File name of the embedded data.
    pub file: &'static str,
    /// What it is.
    pub description: &'static str,
    /// The file's bytes.
    pub bytes: &'static [u8],
}

/// The embedded roads.
pub const BUILTIN_ROADS: &[BuiltinRoad] = &[BuiltinRoad {
    name: "m1k",
    file: "M1K-0312.JD",
    description: "M1K main line of a real expressway design (PI table, K0+000..K18+645; SmartRoadBridgePy, MIT)",
    bytes: include_bytes!("../../tests/fixtures/cn_alignment_srbpy/M1K-0312.JD"),
}];

/// Why a scenario could not be read or planned. Each message names the scenario.
#[derive(Debug, Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// Neither a file nor a built-in.
    #[error("`{name}` is neither a scenario file nor a built-in scenario (built-ins: {known})")]
    Unknown {
        /// What was asked for.
        name: String,
        /// The built-in names.
        known: String,
    },
    /// TOML syntax or schema error.
    #[error("{file}: {message}")]
    Parse {
        /// The scenario.
        file: String,
        /// What was wrong.
        message: String,
    },
    /// A malformed `key=value` override.
    #[error("--set `{arg}`: {message}")]
    BadSet {
        /// The override.
        arg: String,
        /// What was wrong.
        message: String,
    },
    /// An override names a key the schema does not know.
    #[error("{file}: --set `{key}`: unknown key ({message})")]
    UnknownKey {
        /// The scenario.
        file: String,
        /// The dotted key.
        key: String,
        /// The schema's complaint.
        message: String,
    },
    /// An inconsistent section.
    #[error("{file}: {message}")]
    Invalid {
        /// The scenario.
        file: String,
        /// What is inconsistent and what was expected.
        message: String,
    },
    /// The road could not be read.
    #[error("{file}: road: {source}")]
    Road {
        /// The scenario.
        file: String,
        /// The cause.
        #[source]
        source: RoadError,
    },
    /// The inline road or its station range is invalid.
    #[error("{file}: road: {source}")]
    Geometry {
        /// The scenario.
        file: String,
        /// The cause.
        #[source]
        source: AlignmentError,
    },
    /// The recorded target could not be read.
    #[error("{file}: target: {source}")]
    Recorded {
        /// The scenario.
        file: String,
        /// The cause.
        #[source]
        source: crate::trajectory_file::InputError,
    },
    /// The target could not be planned.
    #[error("{file}: profile: {source}")]
    Plan {
        /// The scenario.
        file: String,
        /// The cause (boxed: a sample estimate is large).
        #[source]
        source: Box<PlanError>,
    },
}

pub(crate) mod ids;
mod schema;
mod source;

pub use crate::quantity::{
    ACCEL_UNITS, DURATION_UNITS, FRACTION_UNITS, JERK_UNITS, LENGTH_UNITS, SPEED_UNITS,
    parse_quantity,
};
pub use schema::*;
pub use source::*;

#[cfg(test)]
mod tests;
