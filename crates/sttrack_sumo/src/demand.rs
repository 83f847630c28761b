//! Demand of a co-simulation: SUMO's route file with seeded Poisson flows of human-driven and
//! connected vehicles on the mainline and the ramp.

use crate::network::CosimNetwork;
use std::fmt::Write as _;

/// Vehicle type id of connected vehicles.
pub const CAV_TYPE: &str = "cav";
/// Vehicle type id of human-driven vehicles.
pub const HUMAN_TYPE: &str = "human";

/// Demand of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Demand {
    /// Mainline flow, veh/h.
    pub mainline_veh_h: f64,
    /// Ramp flow, veh/h.
    pub ramp_veh_h: f64,
    /// Share of connected vehicles, 0–1.
    pub cav_share: f64,
    /// Insertion ends at this time, s.
    pub end_s: f64,
    /// Vehicle length, m.
    pub length_m: f64,
    /// Vehicle width, m.
    pub width_m: f64,
}

/// The route file: two vehicle types (`human`: Krauss with SUMO's default imperfection σ 0.5
/// and speed deviation 0.1; `cav`: σ 0 and no speed deviation while SUMO drives it, before and
/// after the control zone) and one Poisson flow per origin and type (`period="exp(λ)"`, SUMO's
/// seeded random number generator).
pub fn routes_xml(net: &CosimNetwork, d: &Demand) -> String {
    let mut s = String::from("<routes>\n");
    let _ = writeln!(
        s,
        "  <vType id=\"{HUMAN_TYPE}\" length=\"{}\" width=\"{}\" minGap=\"2.5\" tau=\"1.0\" sigma=\"0.5\" speedDev=\"0.1\"/>",
        d.length_m, d.width_m
    );
    let _ = writeln!(
        s,
        "  <vType id=\"{CAV_TYPE}\" length=\"{}\" width=\"{}\" minGap=\"2.5\" tau=\"1.0\" sigma=\"0\" speedDev=\"0\" color=\"0,0,255\"/>",
        d.length_m, d.width_m
    );
    let _ = writeln!(
        s,
        "  <route id=\"mainline\" edges=\"{}\"/>\n  <route id=\"ramp\" edges=\"{}\"/>",
        net.mainline_route.join(" "),
        net.ramp_route.join(" ")
    );
    let share = d.cav_share.clamp(0.0, 1.0);
    for (route, rate, lane) in [
        ("mainline", d.mainline_veh_h, "random"),
        ("ramp", d.ramp_veh_h, "0"),
    ] {
        for (ty, part) in [(HUMAN_TYPE, 1.0 - share), (CAV_TYPE, share)] {
            let per_s = rate * part / 3600.0;
            if per_s > 0.0 {
                let _ = writeln!(
                    s,
                    "  <flow id=\"{route}_{ty}\" type=\"{ty}\" route=\"{route}\" begin=\"0\" end=\"{}\" period=\"exp({per_s})\" departLane=\"{lane}\" departSpeed=\"desired\"/>",
                    d.end_s
                );
            }
        }
    }
    s.push_str("</routes>\n");
    s
}
