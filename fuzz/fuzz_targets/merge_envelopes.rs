//! Fuzz target: the merge envelope file reader (`sttrack merge --envelopes FILE`) must never
//! panic, and every envelope it accepts must be finite and non-negative.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;
use sttrack_io::merging::parse_envelopes;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    // a directory with nothing in it: `summary`/`sweep` references resolve to missing files
    let path = Path::new("/nonexistent-sttrack-fuzz/envelopes.toml");
    if let Ok(e) = parse_envelopes(text, path) {
        for env in e.default.iter().chain(e.vehicles.values()) {
            for v in [env.max_lead_m, env.max_lag_m, env.max_lateral_m] {
                assert!(v.is_finite() && v >= 0.0, "accepted envelope value {v}");
            }
        }
    }
});
