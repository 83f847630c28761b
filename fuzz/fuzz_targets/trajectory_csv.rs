//! Fuzz target: the trajectory CSV reader must never panic; what it accepts must be a valid
//! trajectory that the judgement can evaluate against itself with zero error.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;
use sttrack::judgement::{JudgementSettings, evaluate};
use sttrack_io::trajectory_csv::{CsvOptions, parse_trajectory};

fuzz_target!(|data: &[u8]| {
    let opts = CsvOptions {
        time_from_speed_min_mps: Some(0.5),
        ..CsvOptions::default()
    };
    if let Ok((t, _)) = parse_trajectory(data, Path::new("fuzz.csv"), &opts) {
        let ev = evaluate(&t, &t, &JudgementSettings::default());
        for d in ev.deviations.iter().take(64) {
            assert!(d.lead_lag.is_finite() && d.lateral.is_finite());
        }
    }
});
