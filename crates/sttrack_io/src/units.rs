//! Length units of input files.

use serde::{Deserialize, Serialize};

/// Unit of the x/y (and station) columns of a path or trajectory CSV.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum LengthUnit {
    /// Metres (the default).
    #[default]
    #[serde(rename = "m")]
    M,
    /// International foot, exactly 0.3048 m.
    #[serde(rename = "ft")]
    Ft,
    /// US survey foot, exactly 1200/3937 m: the legal foot of most US state-plane coordinate
    /// systems of NAD83. NGSIM's files in feet match NGSIM.jl's metre roadway with [`LengthUnit::Ft`],
    /// not with this unit (see the roads chapter, "Feet").
    #[serde(rename = "us-ft")]
    UsFt,
}

impl LengthUnit {
    /// Metres per unit.
    ///
    /// ```
    /// use sttrack_io::units::LengthUnit;
    /// assert_eq!(LengthUnit::UsFt.metres(), 1200.0 / 3937.0);
    /// ```
    pub fn metres(self) -> f64 {
        match self {
            LengthUnit::M => 1.0,
            LengthUnit::Ft => 0.3048,
            LengthUnit::UsFt => 1200.0 / 3937.0,
        }
    }

    /// Parses `m`, `ft` or `us-ft` (also `usft`, `survey-ft`).
    pub fn parse(s: &str) -> Option<LengthUnit> {
        match s.trim().to_ascii_lowercase().as_str() {
            "m" | "metre" | "meter" => Some(LengthUnit::M),
            "ft" | "foot" | "feet" => Some(LengthUnit::Ft),
            "us-ft" | "usft" | "survey-ft" | "us_ft" => Some(LengthUnit::UsFt),
            _ => None,
        }
    }
}

/// CSV text whose header line may start with `#` (`# x_m,y_m,w_tr_right_m,w_tr_left_m`, the
/// race-track database format): the `#` of the first non-blank line is dropped so that line
/// is read as the header.
pub fn hash_header(text: &[u8]) -> std::borrow::Cow<'_, [u8]> {
    let start = text
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .unwrap_or(text.len());
    if text.get(start) == Some(&b'#') {
        let mut v = text.to_vec();
        v[start] = b' ';
        std::borrow::Cow::Owned(v)
    } else {
        std::borrow::Cow::Borrowed(text)
    }
}
