//! Property: any valid pair of trajectories draws every figure and the report without failing.

use proptest::prelude::*;
use sttrack::judgement::JudgementSettings;
use sttrack::time::Timestamp;
use sttrack::trajectory::{Sample, Trajectory};
use sttrack_plot::*;

fn trajectory() -> impl Strategy<Value = Trajectory> {
    (
        -100.0..100.0f64,
        prop::collection::vec(
            (
                1e-3..5.0f64,
                -1e7..1e7f64,
                -1e7..1e7f64,
                0.0..1e3f64,
                -10.0..10.0f64,
                prop::option::of(-1.0..1.0f64),
            ),
            2..40,
        ),
    )
        .prop_map(|(t0, rows)| {
            let mut t = t0;
            let samples = rows
                .into_iter()
                .map(|(dt, x, y, v, h, k)| {
                    t += dt;
                    Sample {
                        curvature: k,
                        ..Sample::new(t, x, y, v, h)
                    }
                })
                .collect();
            Trajectory::new(Timestamp::default(), samples).unwrap()
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn any_run_draws(target in trajectory(), actual in trajectory()) {
        let run = RunData::from_evaluation(
            RunMeta::named("prop", "c", "v"),
            target,
            actual,
            &JudgementSettings::default(),
        );
        let svg = run_figure(&run, Format::Svg).unwrap();
        prop_assert!(svg.starts_with(b"<svg"));
        spatiotemporal_figure(&run, &default_windows(&run), Format::Svg).unwrap();
        boxplot_figure(std::slice::from_ref(&run), Format::Svg).unwrap();
        comparison_figure(std::slice::from_ref(&run), Format::Svg).unwrap();
        let html = report_html(std::slice::from_ref(&run));
        prop_assert!(!html.contains("NaN") && !html.contains("inf,"));
        for &(a, b) in &run.curves {
            prop_assert!(a <= b);
        }
    }
}
