//! Fuzz target: the merge scenario reader (`merge.toml`) must never panic. The input is written
//! to `merge.toml` in a scratch directory holding the real esmini `highway_merge.xodr`, so
//! `[road.xodr]` references resolve as they do for the bundled scenario.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::PathBuf;
use std::sync::OnceLock;
use sttrack::road::ReferencePath;
use sttrack_io::merging::read_scenario;

fn scratch() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("sttrack-fuzz-merge-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let xodr = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../scenarios/merge/highway_merge_100/highway_merge.xodr"
        );
        std::fs::copy(xodr, dir.join("highway_merge.xodr")).unwrap();
        dir.join("merge.toml")
    })
}

fuzz_target!(|data: &[u8]| {
    let path = scratch();
    std::fs::write(path, data).unwrap();
    if let Ok(s) = read_scenario(path) {
        for a in [&s.mainline, &s.ramp] {
            assert!(a.length().is_finite() && a.length() >= 0.0);
        }
    }
});
