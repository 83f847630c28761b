//! Fuzz target: the CommonRoad reader must never panic; what it accepts must give finite
//! trajectories and lanelet roads (or typed errors).
#![no_main]

use libfuzzer_sys::fuzz_target;
use sttrack::road::{FitOptions, ReferencePath};
use sttrack_io::commonroad::CommonRoad;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let Ok(cr) = CommonRoad::parse(&text, "fuzz.xml") else {
        return;
    };
    for o in cr.obstacles.iter().take(4) {
        if let Ok(t) = cr.obstacle_trajectory(&o.id) {
            for s in t.samples() {
                assert!(s.t.is_finite() && s.x.is_finite() && s.y.is_finite());
            }
        }
    }
    for l in cr.lanelets.iter().take(4) {
        if let Ok((a, _)) = cr.route_alignment(&[l.id.clone()], true, &FitOptions::default()) {
            let p = a.pose_at(a.start_station() + a.length() / 2.0);
            assert!(p.heading.is_finite() && p.curvature.is_finite());
        }
    }
});
