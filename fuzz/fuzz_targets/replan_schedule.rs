//! Fuzz target: the re-plan schedule reader (`simulate --replan`) and the schedule built from
//! it must never panic. The input is the schedule text, a NUL byte, then the trajectory CSV
//! every row's target is read as.
#![no_main]

use libfuzzer_sys::fuzz_target;
use sttrack::closed_loop::TargetSchedule;
use sttrack::trajectory::{Sample, Trajectory};
use sttrack_io::replan_schedule::parse_schedule_in_memory;

fuzz_target!(|data: &[u8]| {
    let (schedule, target) = match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (data, &b""[..]),
    };
    let Ok(replans) = parse_schedule_in_memory(schedule, target) else {
        return;
    };
    let first = Trajectory::new(
        sttrack::Timestamp(0),
        vec![Sample::new(0.0, 0.0, 0.0, 1.0, 0.0), Sample::new(1.0, 1.0, 0.0, 1.0, 0.0)],
    )
    .expect("a valid two-sample trajectory");
    if let Ok(s) = TargetSchedule::new(first, replans) {
        let _ = s.index_at(0.5);
        let _ = s.end();
    }
});
