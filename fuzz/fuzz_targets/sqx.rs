//! Fuzz target: the .SQX vertical-profile parser must never panic, and a profile it accepts,
//! given to a straight road over its stations, must evaluate to finite elevations and grades
//! (or be refused by the alignment with an error).
#![no_main]

use libfuzzer_sys::fuzz_target;
use sttrack::road::{Alignment, ElementSpec};
use sttrack_io::road::{decode_text, parse_sqx};

fuzz_target!(|data: &[u8]| {
    let text = decode_text(data);
    let Ok(v) = parse_sqx(&text, "fuzz.SQX") else {
        return;
    };
    let (Some(first), Some(last)) = (
        v.profile.records.first().copied(),
        v.profile.records.last().copied(),
    ) else {
        panic!("an accepted profile has records");
    };
    let length = (last.s - first.s).clamp(1.0, 1e6);
    let Ok(road) = Alignment::from_elements(0.0, 0.0, 0.0, first.s, &[ElementSpec::Line { length }])
    else {
        return;
    };
    if let Ok(road) = road.with_elevation(v.profile) {
        for i in 0..=32 {
            let s = first.s + length * f64::from(i) / 32.0;
            assert!(road.elevation_at(s).is_some_and(f64::is_finite));
            assert!(road.grade_at(s).is_finite());
        }
    }
});
