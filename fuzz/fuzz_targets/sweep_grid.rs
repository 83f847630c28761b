//! Fuzz target: the sweep grid language (`sttrack sweep --grid`) must never panic; a grid it
//! accepts has at least one case, and its first and last cases exist.
#![no_main]

use libfuzzer_sys::fuzz_target;
use sttrack::sweep::Grid;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(grid) = Grid::parse(text, |_, _| Ok(())) else {
        return;
    };
    let n = grid.len();
    assert!(n >= 1, "a parsed grid has {n} cases");
    let first = grid.case(0).expect("case 0");
    let _overrides = first.overrides();
    assert!(grid.case(n - 1).is_some());
    assert!(grid.case(n).is_none());
});
