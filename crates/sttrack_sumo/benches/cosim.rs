//! Wall time of a 10-minute co-simulation at a 0.05 s step on `highway_merge_100`
//! (1500 + 400 veh/h, all connected vehicles, 4 km of approach and 3 km of exit so that about
//! a hundred vehicles are in the network at once): `cargo bench -p sttrack_sumo --bench cosim`.
//! Needs SUMO in the workspace `.venv` (or `SUMO_HOME` / `PATH`).

use std::path::Path;
use sttrack_sumo::cosim::run_cosim;
use sttrack_sumo::locate::workspace_venv_bin;
use sttrack_sumo::setup::{CosimRequest, EnvelopeSource, prepare};

fn main() {
    divan::main();
}

#[divan::bench(sample_count = 1, sample_size = 1)]
fn ten_minutes_at_50_ms(b: divan::Bencher) {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    let tmp = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let req = CosimRequest {
        scenario: manifest.join("../../scenarios/merge/highway_merge_100/merge.toml"),
        sumo: None,
        search_dirs: vec![workspace_venv_bin(manifest)],
        duration_s: 600.0,
        step_s: 0.05,
        seed: 1,
        mainline_veh_h: 1500.0,
        ramp_veh_h: 400.0,
        cav_share: 1.0,
        controller: Some("paper".into()),
        vehicle: "midsize".into(),
        localisation: "real-vehicle".into(),
        envelopes: EnvelopeSource::Scenario,
        cache_dir: tmp.path().join("cache"),
        approach_m: 4000.0,
        exit_m: 3000.0,
    };
    let p = prepare(&req).unwrap_or_else(|e| panic!("{e}"));
    b.bench(|| {
        let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
        run_cosim(
            &p.tools,
            &p.network,
            &p.scenario.mainline,
            &p.settings,
            dir.path(),
        )
        .unwrap_or_else(|e| panic!("{e}"))
    });
}
