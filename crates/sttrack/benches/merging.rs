//! Merging benchmarks: one merge check (ramp vehicle against six mainline plans, 35 s at
//! 0.05 s) and one merge-slot planning (mainline priority, the slot after the fourth vehicle).
//!
//! `cargo bench -p sttrack --bench merging`

use sttrack::merging::*;

fn main() {
    divan::main();
}

const CAR: VehicleSpec = VehicleSpec {
    length_m: 4.8,
    width_m: 1.9,
    envelope: Envelope {
        max_lead_m: 0.5,
        max_lag_m: 1.0,
        max_lateral_m: 0.1,
    },
};

const GEO: MergeGeometry = MergeGeometry {
    merge_station_m: 250.0,
    road_start_m: -1500.0,
    road_end_m: 1600.0,
};

fn mainline() -> Vec<PlannedVehicle> {
    [5.0, 7.5, 10.0, 12.5, 17.5, 20.0]
        .iter()
        .enumerate()
        .map(|(i, &t)| {
            ScheduledArrival {
                id: format!("m{i}"),
                spec: CAR,
                t_s: t,
                v_mps: 250.0 / 9.0,
            }
            .to_planned(250.0, 0.0, 35.0, 0.05)
            .unwrap()
        })
        .collect()
}

fn settings() -> SlotSettings {
    SlotSettings {
        priority: Priority::Mainline,
        spacing: SpacingRule::TimeGap {
            time_gap_s: 1.0,
            standstill_m: 2.0,
        },
        merge_speed_mps: 250.0 / 9.0,
        accel_max_mps2: 2.0,
        jerk_max_mps3: 1.5,
        speed_min_mps: 10.0,
        speed_max_mps: 33.3,
        horizon_s: 40.0,
        search_step_s: 0.1,
        dt_s: 0.05,
        ramp_offset_m: -3.0,
        taper_length_m: 150.0,
        after_merge_s: 10.0,
    }
}

fn ramp() -> RampArrival {
    RampArrival {
        id: "r1".into(),
        spec: CAR,
        t_s: 0.0,
        distance_to_merge_m: 250.0,
        v_mps: 125.0 / 9.0,
    }
}

#[divan::bench]
fn plan_slot(b: divan::Bencher) {
    let main = mainline();
    let (r, s) = (ramp(), settings());
    b.bench(|| plan_merge(&r, &main, &GEO, &s).unwrap());
}

#[divan::bench]
fn check_merge(b: divan::Bencher) {
    let main = mainline();
    let SlotOutcome::Planned(plan) = plan_merge(&ramp(), &main, &GEO, &settings()).unwrap() else {
        panic!("no slot")
    };
    b.bench(|| analyze_merge(&plan.ramp, &main, &GEO, &settings().spacing, 0.05).unwrap());
}
