//! Opens report.html in headless Chromium: no console errors, every chart drawn, screenshot
//! kept under target/test-artifacts/sttrack_plot/.

mod common;

use common::{synthetic_run, trajectories};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;
use sttrack::judgement::JudgementSettings;
use sttrack_plot::{RunData, RunMeta, write_report_html};

fn artefacts() -> PathBuf {
    let dir =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/test-artifacts/sttrack_plot");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn chromium() -> Option<PathBuf> {
    ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .find_map(|name| {
            std::env::var_os("PATH").and_then(|paths| {
                std::env::split_paths(&paths)
                    .map(|p| p.join(name))
                    .find(|p| p.is_file())
            })
        })
}

/// Runs headless Chromium on `page` (URL fragment `hash`) with `extra` flags; returns (stdout, stderr).
fn run_chromium(browser: &Path, page: &Path, hash: &str, extra: &[String]) -> (String, String) {
    let profile = tempfile::tempdir().unwrap();
    let started = Instant::now();
    let out = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-extensions",
            "--hide-scrollbars",
            "--enable-logging=stderr",
            "--v=0",
            "--virtual-time-budget=5000",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(extra)
        .arg(format!("file://{}{hash}", page.display()))
        .output()
        .unwrap();
    eprintln!("chromium took {:?}", started.elapsed());
    (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Loads `runs`' report (with the hover self-test when `hover`) and checks it.
fn check_page(name: &str, runs: &[RunData], hover: bool) {
    let Some(browser) = chromium() else {
        panic!(
            "chromium not found on PATH (tried chromium, chromium-browser, google-chrome): \
             run `scripts/test`, which installs it, or `apt-get install chromium`"
        );
    };
    let dir = artefacts();
    let page = dir.join(format!("{name}.html"));
    write_report_html(&page, runs).unwrap();
    let page = page.canonicalize().unwrap();
    let shot = dir.join(format!("{name}-screenshot.png"));
    if shot.exists() {
        std::fs::remove_file(&shot).unwrap();
    }
    let (dom, stderr) = run_chromium(
        &browser,
        &page,
        if hover { "#selftest-hover" } else { "" },
        &[
            "--dump-dom".to_owned(),
            format!("--screenshot={}", shot.display()),
            "--window-size=1400,3300".to_owned(),
        ],
    );
    std::fs::write(dir.join(format!("{name}-chromium.log")), &stderr).unwrap();
    let console: Vec<&str> = stderr
        .lines()
        .filter(|l| l.contains("CONSOLE") || l.contains("Uncaught"))
        .collect();
    assert!(console.is_empty(), "console messages: {console:#?}");
    assert!(
        dom.contains("data-status=\"ready\""),
        "page did not report ready: {}",
        dom.lines()
            .find(|l| l.contains("<body"))
            .unwrap_or("(no body)")
    );
    assert!(dom.contains("data-charts=\"6\""), "not every chart drew");
    // uPlot made one canvas per time chart, plus the path canvas
    assert_eq!(dom.matches("<canvas").count(), 6);
    assert!(dom.contains("[ready]</title>"));
    // the read-out starts at the largest |lead/lag| and lists every run's errors there
    let readout = dom.split_once("id=\"readout\">").unwrap().1;
    let readout = readout.split_once("</table>").unwrap().0;
    assert_eq!(readout.matches("<tr>").count(), 1 + runs.len(), "{readout}");
    assert!(readout.contains("lead/lag Δp (m)"));
    let attr = |name: &str| {
        dom.split_once(&format!("{name}=\""))
            .map(|(_, r)| r.split('"').next().unwrap_or("").to_owned())
    };
    if hover {
        // before the hover, the read-out stood at the first run's largest |Δp| (0.8 m here)
        let initial = attr("data-readout-initial").expect("hover self-test did not run");
        assert!(
            initial == "0.800" || initial == "-0.800",
            "initial read-out {initial}"
        );
        // a mouse move over the middle of the lead/lag chart moved it to mid-axis
        let t: f64 = attr("data-hover")
            .unwrap_or_default()
            .parse()
            .unwrap_or(f64::NAN);
        let mid = runs[0]
            .deviations
            .last()
            .map_or(0.0, |d| d.t - runs[0].t0())
            / 2.0;
        assert!(
            (t - mid).abs() < 1.0,
            "read-out at {t} s after hovering, expected ≈ {mid} s"
        );
    } else {
        // first run's row: its largest |Δp| (0.8 m for the synthetic runs)
        let first_row = readout.split("<tr>").nth(2).unwrap();
        assert!(
            first_row.contains("<td>0.800</td>") || first_row.contains("<td>-0.800</td>"),
            "{first_row}"
        );
    }
    let png = std::fs::read(&shot).expect("chromium wrote no screenshot");
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(png.len() > 20_000, "screenshot suspiciously small");
}

#[test]
fn report_loads_and_draws_in_chromium() {
    check_page("report", &[synthetic_run(2000, "paper")], true);
}

#[test]
fn comparison_report_loads_and_draws_in_chromium() {
    let (t, a) = trajectories(1500, 0.02, |t| -0.04 * t, |_| 0.1);
    let other = RunData::from_evaluation(
        RunMeta::named("synthetic-turn", "speed-pid", "sedan"),
        t,
        a,
        &JudgementSettings::default(),
    );
    check_page(
        "report-compare",
        &[synthetic_run(1800, "paper"), other],
        false,
    );
}
