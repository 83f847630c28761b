//! Fuzz target: a scenario TOML with `--set` overrides must parse to a typed error or a
//! scenario whose closed-loop setup is checked, never a panic.
//!
//! Input: the TOML text, optionally followed by a line `%%` and then one `KEY=VALUE` override a
//! line (what `--set KEY=VALUE` passes).
#![no_main]

use libfuzzer_sys::fuzz_target;
use sttrack_io::scenario::{Origin, ScenarioSource};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let (toml, sets) = text.split_once("\n%%\n").unwrap_or((text, ""));
    let sets: Vec<&str> = sets.lines().filter(|l| !l.is_empty()).collect();
    let Ok(mut source) = ScenarioSource::from_text(toml, "fuzz.toml", Origin::CommandLine) else {
        return;
    };
    if source.set_all(&sets).is_err() {
        return;
    }
    if let Ok(scenario) = source.parse() {
        let _setup = scenario.run_setup();
    }
});
