//! Fuzz target: the SUMO FCD reader must never panic; what it accepts is a valid trajectory.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;
use sttrack_io::sumo_fcd::parse_fcd;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data)
        && let Ok(t) = parse_fcd(text, Path::new("fuzz.xml"), "v", [0.0, 0.0])
    {
        assert!(t.samples().len() >= 2);
        assert!(t.samples().iter().all(|s| s.x.is_finite() && s.y.is_finite()));
    }
});
