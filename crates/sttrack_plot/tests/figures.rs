//! Rendering tests: every figure in both formats, degenerate inputs, snapshots.

mod common;

use common::{synthetic_run, trajectories};
use std::path::PathBuf;
use sttrack::judgement::JudgementSettings;

use sttrack_plot::*;

/// `target/test-artifacts/sttrack_plot/`, kept for people to look at.
fn artefacts() -> PathBuf {
    let dir =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/test-artifacts/sttrack_plot");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn synthetic_run_figures_render_in_both_formats() {
    let run = synthetic_run(2000, "paper");
    assert_eq!(run.deviations.len(), 2000);
    // the road's curve: 100 m..178.5 m at 8 m/s → 12.5 s..22.3 s
    assert_eq!(run.curves.len(), 1);
    let (a, b) = run.curves[0];
    assert!(
        (a - 12.52).abs() < 0.03 && (b - 22.30).abs() < 0.03,
        "{a} {b}"
    );
    let files = RunFigures::render(&run).unwrap();
    let names: Vec<&str> = files.iter().map(|f| f.0.as_str()).collect();
    assert_eq!(
        names,
        [
            "run.png",
            "run.svg",
            "spatiotemporal.png",
            "spatiotemporal.svg"
        ]
    );
    for (name, bytes) in &files {
        if name.ends_with(".png") {
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        } else {
            let s = std::str::from_utf8(bytes).unwrap();
            assert!(s.starts_with("<svg") && s.trim_end().ends_with("</svg>"));
            assert!(s.contains("font-family=\"DejaVu Sans\""));
        }
        std::fs::write(artefacts().join(name), bytes).unwrap();
    }
    let svg = String::from_utf8(files[1].1.clone()).unwrap();
    for text in [
        "synthetic-turn · controller paper · vehicle sedan",
        "(a) path",
        "(b) speed",
        "(c) speed error distribution",
        "(d) heading error",
        "(e) lateral error",
        "(f) lead/lag error",
        "east x (m)",
        "north y (m)",
        "speed (m/s)",
        "lead/lag error Δp (m)",
        "lateral error Δn (m)",
        "heading error (°)",
        "time (s)",
    ] {
        assert!(svg.contains(text), "run.svg lacks {text:?}");
    }
}

#[test]
fn comparison_figures_render() {
    let runs = vec![synthetic_run(600, "paper"), {
        let (t, a) = trajectories(600, 0.02, |t| -0.05 * t, |_| 0.1);
        RunData::from_evaluation(
            RunMeta::named("synthetic-turn", "speed-pid", "sedan"),
            t,
            a,
            &JudgementSettings::default(),
        )
    }];
    let files = render_comparison(&runs).unwrap();
    for (name, bytes) in &files {
        std::fs::write(artefacts().join(name), bytes).unwrap();
    }
    let svg = String::from_utf8(files[3].1.clone()).unwrap();
    assert_eq!(files[3].0, "compare.svg");
    assert!(svg.contains("speed-pid") && svg.contains("paper"));
    assert!(matches!(
        comparison_figure(&[], Format::Png),
        Err(PlotError::NoRuns)
    ));
    assert!(matches!(
        boxplot_figure(&[], Format::Svg),
        Err(PlotError::NoRuns)
    ));
}
