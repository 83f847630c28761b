//! SUMO floating car data (`--fcd-output`) as trajectories: one vehicle's
//! `<timestep time="…"><vehicle id x y angle speed …/></timestep>` records.
//!
//! SUMO positions are the front bumper in SUMO's network frame (the scenario's ENU frame plus
//! the network's `netOffset`, which the FCD file does not carry: give it as `offset`); angles
//! are degrees clockwise from north and become headings counter-clockwise from east.

use std::path::{Path, PathBuf};
use sttrack::time::Timestamp;
use sttrack::trajectory::{Sample, Trajectory};

/// An FCD file could not be read as a trajectory.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{path}: {message}")]
pub struct FcdError {
    /// File.
    pub path: PathBuf,
    /// What is wrong (line, element, attribute).
    pub message: String,
}

/// Whether `text` looks like an FCD file (root element `<fcd-export>`). Cheap: looks only at
/// the first element tag.
pub fn is_fcd(text: &str) -> bool {
    crate::road::xml::root_is(text, "fcd-export")
}

/// The first `max` distinct vehicle ids of an FCD document, in order of appearance, with `…`
/// appended when there are more (empty when `text` is not XML).
pub fn fcd_vehicle_ids(text: &str, max: usize) -> Vec<String> {
    let Ok(doc) = roxmltree::Document::parse(text) else {
        return Vec::new();
    };
    let mut ids: Vec<String> = Vec::new();
    let all = doc
        .descendants()
        .filter(|n| n.has_tag_name("vehicle"))
        .filter_map(|n| n.attribute("id"));
    for id in all {
        if !ids.iter().any(|x| x == id) {
            if ids.len() == max {
                ids.push("…".into());
                break;
            }
            ids.push(id.to_string());
        }
    }
    ids
}

/// The trajectory of vehicle `vehicle` in an FCD document; positions minus `offset`.
pub fn parse_fcd(
    text: &str,
    path: &Path,
    vehicle: &str,
    offset: [f64; 2],
) -> Result<Trajectory, FcdError> {
    let err = |message: String| FcdError {
        path: path.into(),
        message,
    };
    let doc = roxmltree::Document::parse(text).map_err(|e| err(format!("not XML: {e}")))?;
    let root = doc.root_element();
    if !root.has_tag_name("fcd-export") {
        return Err(err(format!(
            "root element <{}> is not <fcd-export>",
            root.tag_name().name()
        )));
    }
    let line = |n: roxmltree::Node<'_, '_>| doc.text_pos_at(n.range().start).row;
    let num = |n: roxmltree::Node<'_, '_>, name: &str| -> Result<f64, FcdError> {
        let v = n.attribute(name).ok_or_else(|| {
            err(format!(
                "line {}: <{}> has no `{name}`",
                line(n),
                n.tag_name().name()
            ))
        })?;
        v.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| err(format!("line {}: {name}=\"{v}\" is not a number", line(n))))
    };
    let mut samples = Vec::new();
    for ts in root.children().filter(|n| n.has_tag_name("timestep")) {
        let t = num(ts, "time")?;
        for v in ts
            .children()
            .filter(|n| n.has_tag_name("vehicle") && n.attribute("id") == Some(vehicle))
        {
            let heading = (90.0 - num(v, "angle")?).to_radians();
            samples.push(Sample::new(
                t,
                num(v, "x")? - offset[0],
                num(v, "y")? - offset[1],
                num(v, "speed")?,
                sttrack::angle::wrap_pi(heading),
            ));
        }
    }
    if samples.len() < 2 {
        return Err(err(format!(
            "vehicle `{vehicle}` has {} samples (at least 2 needed)",
            samples.len()
        )));
    }
    Trajectory::new(Timestamp::default(), samples)
        .map_err(|e| err(format!("vehicle `{vehicle}`: {e}")))
}

/// Reads vehicle `vehicle` of an FCD file.
pub fn read_fcd(path: &Path, vehicle: &str, offset: [f64; 2]) -> Result<Trajectory, FcdError> {
    let text = std::fs::read_to_string(path).map_err(|e| FcdError {
        path: path.into(),
        message: e.to_string(),
    })?;
    parse_fcd(&text, path, vehicle, offset)
}

#[cfg(test)]
mod tests {
    use super::*;

    const FCD: &str = r#"<?xml version="1.0"?>
<fcd-export>
  <timestep time="0.00">
    <vehicle id="a" x="100.0" y="50.0" angle="90.00" type="t" speed="10.00" pos="1" lane="e_0" slope="0"/>
    <vehicle id="b" x="0" y="0" angle="0" type="t" speed="0" pos="1" lane="e_0" slope="0"/>
  </timestep>
  <timestep time="0.50">
    <vehicle id="a" x="105.0" y="50.0" angle="90.00" type="t" speed="10.00" pos="6" lane="e_0" slope="0"/>
  </timestep>
</fcd-export>"#;

    #[test]
    fn one_vehicle_becomes_a_trajectory_in_enu() {
        let t = parse_fcd(FCD, Path::new("f.xml"), "a", [100.0, 0.0]).unwrap();
        let s = t.samples();
        assert_eq!(s.len(), 2);
        // east: SUMO angle 90° (clockwise from north) = heading 0
        assert!(s[0].heading.abs() < 1e-12);
        assert_eq!((s[1].t, s[1].x, s[1].y, s[1].v), (0.5, 5.0, 50.0, 10.0));
        assert!(is_fcd(FCD));
    }

    #[test]
    fn vehicle_ids_in_order_of_appearance() {
        assert_eq!(fcd_vehicle_ids(FCD, 20), ["a", "b"]);
        assert_eq!(fcd_vehicle_ids(FCD, 1), ["a", "…"]);
        assert!(fcd_vehicle_ids("<not xml", 5).is_empty());
    }

    #[test]
    fn bad_input_is_a_one_line_error() {
        let e = parse_fcd(FCD, Path::new("f.xml"), "b", [0.0; 2]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "f.xml: vehicle `b` has 1 samples (at least 2 needed)"
        );
        let bad = FCD.replace("x=\"105.0\"", "x=\"oops\"");
        let e = parse_fcd(&bad, Path::new("f.xml"), "a", [0.0; 2]).unwrap_err();
        assert_eq!(e.to_string(), "f.xml: line 8: x=\"oops\" is not a number");
    }
}
