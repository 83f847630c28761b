//! The co-simulation network of the shipped scenario: SUMO's lanes against sttrack's lane
//! centre lines. Needs SUMO (`python3 -m venv .venv && .venv/bin/pip install -r
//! scripts/requirements-test.txt`); fails with that instruction when it is missing.

use std::path::{Path, PathBuf};
use sttrack::road::{Alignment, ElementSpec, ReferencePath};
use sttrack_sumo::locate::{locate, workspace_venv_bin};
use sttrack_sumo::network::{
    LaneKind, NetworkError, NetworkSettings, build_network, lane_deviation,
};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn tools() -> sttrack_sumo::locate::SumoTools {
    locate(
        None,
        &[workspace_venv_bin(Path::new(env!("CARGO_MANIFEST_DIR")))],
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

fn settings(cache: &Path) -> NetworkSettings {
    NetworkSettings {
        merge_station_m: 250.0,
        accel_tail_m: 50.0,
        out_length_m: 500.0,
        in_length_m: 500.0,
        mainline_speed_mps: 27.78,
        ramp_speed_mps: 13.89,
        tolerance_m: 0.05,
        cache_dir: cache.into(),
    }
}

fn scenario() -> sttrack_io::merging::LoadedScenario {
    sttrack_io::merging::read_scenario(&root().join("scenarios/merge/highway_merge_100/merge.toml"))
        .unwrap()
}

#[test]
fn sumo_lanes_match_the_scenario_lanes() {
    let l = scenario();
    let ext = l.scenario.road.extend_m;
    let xodr = root().join("scenarios/merge/highway_merge_100/highway_merge.xodr");
    let cache = tempfile::tempdir().unwrap();
    let m = |p: &Alignment| [p.start_station() + ext, p.end_station() - ext];
    let net = build_network(
        &tools(),
        &xodr,
        &l.mainline,
        m(&l.mainline),
        &l.ramp,
        m(&l.ramp),
        &settings(cache.path()),
    )
    .unwrap();
    // OpenDRIVE road 2 lane −2 is SUMO's middle lane of edge −2, lane −3 (acceleration) lane 0
    assert_eq!(net.merge_lane, "-2_1");
    assert_eq!(net.accel_lane, "-2_0");
    // the SUMO lane shapes (netOffset removed) lie on sttrack's centre lines within 5 cm
    let (dev, _, aligned) = lane_deviation(&net.net.lanes["-2_1"], &l.mainline).unwrap();
    assert!(aligned && dev < 0.05, "-2_1: {dev} m");
    for id in ["-1_0", "-2_0"] {
        let (dev, _, aligned) = lane_deviation(&net.net.lanes[id], &l.ramp).unwrap();
        assert!(aligned && dev < 0.05, "{id}: {dev} m");
    }
    // the extension follows the scenario's straight extension of the mainline lane
    for id in ["st_acc_1", "st_out_0"] {
        let (dev, _, _) = lane_deviation(&net.net.lanes[id], &l.mainline).unwrap();
        assert!(dev < 0.05, "{id}: {dev} m");
    }
    // lanes are 3 m wide: the acceleration lane is 3 m to the right
    assert!(
        (net.ramp_offset_m + 3.0).abs() < 0.05,
        "{}",
        net.ramp_offset_m
    );
    // the network offset: the converted network shifts x by the 500 m inserted upstream
    assert_eq!(net.net.offset, [500.0, 76.19]);
    // the merge-frame stations: road 2 starts at station 0 and so does its SUMO lane (SUMO
    // shortens it at the far end, at the junction with the extension), the upstream mainline
    // lane ends where the junction lane begins
    let st = |id: &str| net.lanes[id].start_station_m;
    assert!(st("-2_1").abs() < 0.05, "{}", st("-2_1"));
    let junction = net.net.lanes[":1_2_0"].length_m;
    let up = net.net.lanes["-0_0"].length_m;
    assert!((st("-0_0") - (st("-2_1") - junction - up)).abs() < 1e-9);
    assert_eq!(net.lanes["-0_0"].kind, LaneKind::Merge);
    assert_eq!(net.lanes["-1_0"].kind, LaneKind::Ramp);
    assert_eq!(net.lanes["-2_2"].kind, LaneKind::Other);
    assert_eq!(net.lanes["st_acc_0"].kind, LaneKind::Ramp);
    // cached: a second build reuses the file
    let again = build_network(
        &tools(),
        &xodr,
        &l.mainline,
        m(&l.mainline),
        &l.ramp,
        m(&l.ramp),
        &settings(cache.path()),
    )
    .unwrap();
    assert_eq!(again.net_file, net.net_file);
}

#[test]
fn a_scenario_lane_sumo_lacks_is_a_one_line_error() {
    let l = scenario();
    let ext = l.scenario.road.extend_m;
    // the mainline lane shifted 1.5 m to the left: between two SUMO lanes
    let p = l.mainline.pose_at(l.mainline.start_station());
    let (sh, ch) = p.heading.sin_cos();
    let shifted = Alignment::from_elements(
        p.x - 1.5 * sh,
        p.y + 1.5 * ch,
        p.heading,
        p.s,
        &[ElementSpec::Line {
            length: l.mainline.length(),
        }],
    )
    .unwrap();
    let cache = tempfile::tempdir().unwrap();
    let xodr = root().join("scenarios/merge/highway_merge_100/highway_merge.xodr");
    let e = build_network(
        &tools(),
        &xodr,
        &shifted,
        [shifted.start_station() + ext, shifted.end_station() - ext],
        &l.ramp,
        [l.ramp.start_station() + ext, l.ramp.end_station() - ext],
        &settings(cache.path()),
    )
    .unwrap_err();
    assert!(matches!(
        e,
        NetworkError::LaneMissing {
            which: "mainline",
            ..
        }
    ));
    let msg = e.to_string();
    assert!(!msg.contains('\n'));
    assert!(msg.contains("the scenario's mainline lane has no lane in SUMO's network within 0.05 m (closest: lane -2_"), "{msg}");
}
