//! Fuzz target: the .xml road parser must never panic, and what it accepts must evaluate to
//! finite poses.
#![no_main]

use libfuzzer_sys::fuzz_target;
use sttrack::road::ReferencePath;
use sttrack_io::road::{RoadOptions, parse_road};

fuzz_target!(|data: &[u8]| {
    if let Ok(a) = parse_road(data, "fuzz.xml", &RoadOptions::default()) {
        let (s0, l) = (a.start_station(), a.length());
        for i in 0..=8 {
            let p = a.pose_at(s0 + l * f64::from(i) / 8.0);
            assert!(p.heading.is_finite() && p.curvature.is_finite());
            if p.x.is_finite() && p.y.is_finite() {
                if let Some(q) = a.project(p.x + 1.0, p.y - 1.0, Some(p.s)) {
                    assert!(q.offset.is_finite() && q.pose.s.is_finite());
                }
            }
        }
    }
});
