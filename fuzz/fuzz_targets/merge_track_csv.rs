//! Fuzz target: the merge plan track CSV reader (files of a `sttrack merge plan` directory)
//! must never panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;
use sttrack_io::merging::parse_track_csv;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let _track = parse_track_csv(text, Path::new("fuzz.csv"), "v1");
});
