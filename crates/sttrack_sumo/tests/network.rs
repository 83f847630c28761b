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

/// CARLA's Town06 with the merge at 560 m: lane −7 of roads 39/1190/40 (SUMO index 0 of the
/// five driving lanes −3…−7) into lane −6 (index 1). Road 39 starts at junction 838, a
/// signalised junction whose node lies in its middle.
fn town06_560() -> (
    tempfile::TempDir,
    sttrack_io::merging::LoadedScenario,
    PathBuf,
) {
    let dir = tempfile::tempdir().unwrap();
    let xodr = root().join("crates/sttrack_io/tests/fixtures/carla/Town06.xodr");
    let text = std::fs::read_to_string(root().join("scenarios/merge/highway_merge_100/merge.toml"))
        .unwrap()
        .replace("merge_station_m = 250.0", "merge_station_m = 560.0")
        .replace("reference_station_m = 250.0", "reference_station_m = 560.0")
        .replace(
            "\"highway_merge.xodr\"",
            &format!("{:?}", xodr.display().to_string()),
        )
        .replace(
            "mainline_route = [\"2\"]",
            "mainline_route = [\"39\", \"1190\", \"40\"]",
        )
        .replace("mainline_lane = -2", "mainline_lane = -6")
        .replace(
            "ramp_route = [\"1\", \"4\", \"2\"]",
            "ramp_route = [\"39\", \"1190\", \"40\"]",
        )
        .replace("ramp_lane = -1", "ramp_lane = -7");
    let p = dir.path().join("merge.toml");
    std::fs::write(&p, text).unwrap();
    let l = sttrack_io::merging::read_scenario(&p).unwrap();
    (dir, l, xodr)
}

/// The approach continues the lanes it leads into, the lane on lane −6's line leads into
/// SUMO's lane −6 (`-40_1`); before, the approach was drawn from junction 838's node with its
/// lanes spread to the right of it, 9.4 m to the right of road 39's lanes, and its lane on
/// lane −6's line led into `-39_4` → `-40_4` (lane −3). No signal of junction 838 controls the approach's connections,
/// and only the ramp lane of road 39 (mainline and ramp edge at once) has the ramp's speed.
#[test]
fn town06_merge_at_560_m_maps_every_route_lane() {
    let (dir, l, xodr) = town06_560();
    let ext = l.scenario.road.extend_m;
    let m = |p: &Alignment| [p.start_station() + ext, p.end_station() - ext];
    let s = NetworkSettings {
        merge_station_m: 560.0,
        ..settings(dir.path())
    };
    let net = build_network(
        &tools(),
        &xodr,
        &l.mainline,
        m(&l.mainline),
        &l.ramp,
        m(&l.ramp),
        &s,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        (net.merge_lane.as_str(), net.accel_lane.as_str()),
        ("-40_1", "-40_0")
    );
    assert_eq!(
        net.mainline_route,
        ["st_in", "-39", "-40", "st_acc", "st_out"]
    );
    assert_eq!(net.ramp_route, ["-39", "-40", "st_acc", "st_out"]);
    // the approach's lane 1 lies on the straight backward extension of lane −6
    let (dev, s0, aligned) = lane_deviation(&net.net.lanes["st_in_1"], &l.mainline).unwrap();
    assert!(aligned && dev < 0.05, "st_in_1: {dev} m from station {s0}");
    // road 71, the file's continuation of road 40 beside the extension, is removed, and the
    // junction lane from road 40 into the extension is as long as the gap it bridges (SUMO
    // counts its length when it moves a vehicle across; at the node itself netconvert drew
    // 0.1 m lanes over no gap, and each vehicle was seen to brake at 20–40 m/s² there)
    assert!(
        !net.net.edges.contains_key("-71"),
        "{:?}",
        net.net.edges.keys()
    );
    let end = *net.net.lanes["-40_1"].shape.last().unwrap();
    let start = net.net.lanes["st_acc_1"].shape[0];
    let gap = (start[0] - end[0]).hypot(start[1] - end[1]);
    let via = net
        .net
        .connections
        .iter()
        .find(|c| c.from_lane == "-40_1" && c.to_lane == "st_acc_1")
        .and_then(|c| c.via.clone())
        .unwrap();
    let len = net.net.lanes[&via].length_m;
    assert!(
        (len - gap).abs() < 0.02,
        "{via}: {len} m over a gap of {gap} m"
    );
    let text = std::fs::read_to_string(&net.net_file).unwrap();
    // junction 838 is a `traffic_light` node, but no signal controls the approach's
    // connections into road 39 (`tl` absent), so its vehicles are not stopped there
    let from_approach: Vec<&str> = text
        .lines()
        .filter(|l| l.contains("<connection from=\"st_in\""))
        .collect();
    assert!(!from_approach.is_empty());
    assert!(
        from_approach.iter().all(|l| !l.contains(" tl=")),
        "{from_approach:?}"
    );
    let speed_of = |lane: &str| {
        let line = text
            .lines()
            .find(|l| l.contains(&format!("<lane id=\"{lane}\"")))
            .unwrap_or_else(|| panic!("no lane {lane}"));
        line.split("speed=\"")
            .nth(1)
            .and_then(|r| r.split('"').next())
            .map(str::to_owned)
    };
    assert_eq!(speed_of("-39_1").as_deref(), Some("27.78"));
    assert_eq!(speed_of("-39_0").as_deref(), Some("13.89"));
}
