//! Rendering tests: every figure in both formats, degenerate inputs, snapshots.

mod common;

use common::{synthetic_run, trajectories};
use std::path::PathBuf;
use sttrack::judgement::JudgementSettings;
use sttrack::time::Timestamp;
use sttrack::trajectory::{Sample, Trajectory};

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

/// Every figure and the report, in both formats, must render for `run`.
fn renders_everything(run: &RunData) {
    let png = run_figure(run, Format::Png).unwrap();
    std::fs::write(
        artefacts().join(format!("degenerate-{}.png", run.meta.scenario)),
        png,
    )
    .unwrap();
    for format in [Format::Png, Format::Svg] {
        run_figure(run, format).unwrap();
        spatiotemporal_figure(run, &default_windows(run), format).unwrap();
        comparison_figure(std::slice::from_ref(run), format).unwrap();
        boxplot_figure(std::slice::from_ref(run), format).unwrap();
    }
    let html = report_html(std::slice::from_ref(run));
    assert!(html.contains("<canvas id=\"path\""));
}

fn straight(n: usize, t_start: f64, offset: f64, scale: f64) -> Trajectory {
    Trajectory::new(
        Timestamp::default(),
        (0..n)
            .map(|k| {
                let t = t_start + 0.1 * k as f64;
                Sample::new(t, scale * t, offset * scale, scale, 0.0)
            })
            .collect(),
    )
    .unwrap()
}

#[test]
fn empty_overlap_renders() {
    let run = RunData::from_evaluation(
        RunMeta::named("apart", "none", "none"),
        straight(20, 0.0, 0.0, 1.0),
        straight(20, 100.0, 0.0, 1.0),
        &JudgementSettings::default(),
    );
    assert!(run.deviations.is_empty());
    assert!(default_windows(&run).is_empty());
    renders_everything(&run);
}

#[test]
fn single_judged_sample_renders() {
    // the actual overlaps the target's span at exactly one instant (t = 1.9 s)
    let run = RunData::from_evaluation(
        RunMeta::named("touch", "x", "y"),
        straight(20, 0.0, 0.0, 1.0),
        straight(20, 1.9, 0.1, 1.0),
        &JudgementSettings::default(),
    );
    assert_eq!(run.deviations.len(), 1);
    let w = default_windows(&run);
    assert_eq!(w.len(), 1);
    assert!((w[0].start_s - 1.9).abs() < 1e-9 && w[0].start_s == w[0].end_s);
    renders_everything(&run);
}

#[test]
fn constant_error_renders() {
    let run = RunData::from_evaluation(
        RunMeta::named("constant", "x", "y"),
        straight(50, 0.0, 0.0, 1.0),
        straight(50, 0.0, 0.2, 1.0),
        &JudgementSettings::default(),
    );
    assert_eq!(run.deviations.len(), 50);
    assert!(
        run.deviations
            .iter()
            .all(|d| (d.lateral - 0.2).abs() < 1e-12)
    );
    assert!(run.deviations.iter().all(|d| d.speed_error == 0.0));
    renders_everything(&run);
}

#[test]
fn extreme_values_render() {
    let run = RunData::from_evaluation(
        RunMeta::named("extreme", "x", "y"),
        straight(30, 0.0, 0.0, 1e9),
        straight(30, 0.0, 1e6, 1e9),
        &JudgementSettings::default(),
    );
    assert!(run.deviations.iter().all(|d| d.lateral > 1e14));
    renders_everything(&run);
}

/// FNV-1a, 64 bit: a stable fingerprint of rendered bytes.
fn fnv(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf29ce484222325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x100000001b3);
    }
    format!("{h:016x}")
}

/// The element structure of an SVG: tag counts and every text in order.
fn svg_structure(svg: &str) -> String {
    let mut counts = std::collections::BTreeMap::new();
    for part in svg.split('<').skip(1) {
        let tag: String = part
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric())
            .collect();
        if !tag.is_empty() {
            *counts.entry(tag).or_insert(0usize) += 1;
        }
    }
    let mut out = String::new();
    for (tag, n) in &counts {
        out.push_str(&format!("{tag}: {n}\n"));
    }
    out.push_str("texts:\n");
    for part in svg.split("<text").skip(1) {
        if let Some((_, body)) = part.split_once('>')
            && let Some((text, _)) = body.split_once("</text>")
        {
            out.push_str(&format!("  {}\n", text.trim()));
        }
    }
    out
}

#[test]
fn snapshot_run_figure_svg_structure() {
    let run = synthetic_run(300, "paper");
    let svg = String::from_utf8(run_figure(&run, Format::Svg).unwrap()).unwrap();
    insta::assert_snapshot!("run_svg_structure", svg_structure(&svg));
}

/// A decoded RGB image: width, height, pixels row by row.
fn decode_rgb(png_bytes: &[u8]) -> (usize, usize, Vec<[u8; 3]>) {
    let mut reader = png::Decoder::new(std::io::Cursor::new(png_bytes))
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    let px = buf[..info.buffer_size()]
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (info.width as usize, info.height as usize, px)
}

/// How many pixels of exactly `colour` lie in each cell of a `rows × cols` grid over the image.
fn colour_per_cell(
    img: &(usize, usize, Vec<[u8; 3]>),
    rows: usize,
    cols: usize,
    colour: [u8; 3],
) -> Vec<usize> {
    let (w, h, px) = img;
    let mut n = vec![0; rows * cols];
    for (i, p) in px.iter().enumerate() {
        if *p == colour {
            let (x, y) = (i % w, i / w);
            n[(y * rows / h) * cols + x * cols / w] += 1;
        }
    }
    n
}

/// The PNG hashes are change detectors only (values recorded from this code's output: any
/// change of plotters, fonts or layout changes them; review the images in
/// target/test-artefacts and re-record with `cargo insta review`). Next to them, checks of the
/// same images that do not depend on the exact bytes: decoded, the run figure has the size its
/// layout declares (1400 × 1450 px) and its series where the 3 × 2 layout puts them — the
/// target's blue (31, 119, 180) in the path and speed panels (a, b: top row), the actual's red
/// (214, 39, 40) there and in the heading and lateral panels (d, e); the spatiotemporal figure
/// is 1400 × 1150 px and shows both colours too.
#[test]
fn snapshot_png_hashes() {
    let run = synthetic_run(300, "paper");
    let a = run_figure(&run, Format::Png).unwrap();
    let b = run_figure(&run, Format::Png).unwrap();
    assert_eq!(a, b, "PNG output must be deterministic");
    let s = spatiotemporal_figure(&run, &default_windows(&run), Format::Png).unwrap();
    let img = decode_rgb(&a);
    assert_eq!((img.0, img.1), (1400, 1450));
    let (blue, red) = ([31, 119, 180], [214, 39, 40]);
    let blue_cells = colour_per_cell(&img, 3, 2, blue);
    let red_cells = colour_per_cell(&img, 3, 2, red);
    // cells: 0 = (a) path, 1 = (b) speed, 2 = (c) histogram, 3 = (d) heading, 4 = (e) lateral
    for cell in [0, 1] {
        assert!(
            blue_cells[cell] > 200,
            "target colour in panel {cell}: {blue_cells:?}"
        );
    }
    for cell in [0, 1, 3, 4] {
        assert!(
            red_cells[cell] > 200,
            "actual colour in panel {cell}: {red_cells:?}"
        );
    }
    let st = decode_rgb(&s);
    assert_eq!((st.0, st.1), (1400, 1150));
    assert!(colour_per_cell(&st, 1, 1, blue)[0] > 200);
    assert!(colour_per_cell(&st, 1, 1, red)[0] > 200);
    insta::assert_snapshot!(
        "png_hashes",
        format!("run.png {}\nspatiotemporal.png {}\n", fnv(&a), fnv(&s))
    );
}
