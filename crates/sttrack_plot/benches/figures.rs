//! Rendering time of the figures for a 2000-sample run (target: < 300 ms for the six-panel figure).

#[path = "../tests/common/mod.rs"]
mod common;

use std::sync::LazyLock;
use sttrack_plot::{
    Format, RunData, default_windows, report_html, run_figure, spatiotemporal_figure,
};

static RUN: LazyLock<RunData> = LazyLock::new(|| common::synthetic_run(2000, "paper"));

fn main() {
    divan::main();
}

#[divan::bench(sample_count = 10)]
fn run_figure_png() -> Vec<u8> {
    run_figure(&RUN, Format::Png).unwrap()
}

#[divan::bench(sample_count = 10)]
fn run_figure_svg() -> Vec<u8> {
    run_figure(&RUN, Format::Svg).unwrap()
}

#[divan::bench(sample_count = 10)]
fn spatiotemporal_png() -> Vec<u8> {
    spatiotemporal_figure(&RUN, &default_windows(&RUN), Format::Png).unwrap()
}

#[divan::bench(sample_count = 10)]
fn report() -> String {
    report_html(std::slice::from_ref(&*RUN))
}
