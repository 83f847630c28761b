//! Fuzz target: the ROS 2 MCAP trajectory reader must never panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;
use sttrack_io::mcap_log::parse_mcap_trajectory;

fuzz_target!(|data: &[u8]| {
    if let Ok((t, _)) = parse_mcap_trajectory(data, Path::new("fuzz.mcap"), None, None) {
        assert!(t.len() >= 2);
    }
});
