//! `sttrack reproduce paper`: every experiment of the paper with `paper` and the baselines, in
//! the ideal and real-vehicle profiles, measured beside the paper's reported figures.

use crate::Global;
use anyhow::Context;
use std::fmt::Write as _;
use std::path::PathBuf;
use sttrack::metrics::{Stats, Summary};
use sttrack::sweep::Grid;
use sttrack_io::executor::run_cases;
use sttrack_io::output::StagedDir;
use sttrack_io::sweep::Runner;

/// Arguments of `sttrack reproduce`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// What to reproduce (only `paper`).
    #[arg(value_parser = ["paper"])]
    what: String,
    /// Output directory: `REPRODUCTION.md` and `reproduction.csv` are written there.
    #[arg(long)]
    out: PathBuf,
    /// Worker threads (0: one per core).
    #[arg(long, default_value_t = 0)]
    threads: usize,
}

/// The paper's experiments: Table 1 / §3 test field and §4 highway.
const SCENARIOS: [&str; 10] = [
    "straight_20",
    "straight_25",
    "straight_30",
    "curve_10",
    "curve_12",
    "curve_15",
    "mix2010",
    "mix2512",
    "mix3015",
    "highway100",
];
const GRID: &str =
    "controller=paper,dual-pid,speed-pid,speed-pid+comp,mpc; localisation=off,real-vehicle";

/// The paper's highway ranges (§4): (series, unit, min, max).
const PAPER_HIGHWAY: [(&str, &str, f64, f64); 3] = [
    ("speed error", "m/s", -0.1, 0.5),
    ("heading error", "rad", -0.0005, 0.0015),
    ("lateral error", "m", -0.0001, 0.00026),
];
const PAPER_HIGHWAY_LEAD_LAG_M: f64 = 1.21;
const PAPER_TRACK_LEAD_LAG_M: f64 = 2.0;

struct Measured {
    scenario: &'static str,
    controller: String,
    profile: String,
    summary: Result<Summary, String>,
}

fn range(s: &Option<Stats>) -> (f64, f64) {
    s.map_or((f64::NAN, f64::NAN), |x| (x.min, x.max))
}

fn fmt_range(r: (f64, f64), digits: usize) -> String {
    format!("[{:.*}, {:.*}]", digits, r.0, digits, r.1)
}

/// Runs the command.
pub fn run(args: Args, global: Global) -> anyhow::Result<()> {
    let mut measured = Vec::new();
    for sc in SCENARIOS {
        let runner =
            Runner::load::<&str>(sc, &[], GRID).with_context(|| format!("scenario {sc}"))?;
        let grid = Grid::parse(GRID, |k, v| runner.check(k, v)).context("grid")?;
        let out = run_cases(&grid.cases(), args.threads, |c| runner.summary(c), |_| {})?;
        for o in out {
            let get = |k: &str| o.case.get(k).map(|v| v.canonical()).unwrap_or_default();
            measured.push(Measured {
                scenario: sc,
                controller: get("controller"),
                profile: if get("localisation") == "off" {
                    "ideal".into()
                } else {
                    "real-vehicle".into()
                },
                summary: o.result,
            });
        }
        if !global.quiet {
            eprintln!("reproduce: {sc} done");
        }
    }
    let mut md = render(&measured);
    let csv = render_csv(&measured);
    let stage = StagedDir::new(&args.out)?;
    md.push_str(&write_paper_figures(&stage)?);
    stage.write("REPRODUCTION.md", md)?;
    stage.write("reproduction.csv", csv)?;
    stage.commit()?;
    if !global.quiet {
        println!(
            "{} runs -> {}",
            measured.len(),
            args.out.join("REPRODUCTION.md").display()
        );
    }
    Ok(())
}

/// The paper's figures redrawn from our runs (ideal profile): figs. 2–4 (the combined track at
/// three speeds) and 5 (highway) as six-panel figures with the `paper` controller, fig. 6 (the
/// spatiotemporal diagram of the highway run) and the highway comparison of `paper` with the
/// baselines. Returns the REPRODUCTION.md section that shows them.
fn write_paper_figures(stage: &StagedDir) -> anyhow::Result<String> {
    use sttrack::judgement::{self, JudgementSettings};
    use sttrack_plot::{Format, RunData, RunFigures, RunMeta, render_comparison};
    let drive = |sc: &str, ctl: &str| -> anyhow::Result<RunData> {
        let l = crate::commands::simulate::load(sc, Some(ctl), None, &[])?;
        let run = sttrack::closed_loop::run_setup(&l.target, &l.road, &l.setup)
            .with_context(|| format!("{sc} with {ctl}"))?;
        let actual = run.trajectory(&l.target).context("actual trajectory")?;
        let ev = judgement::evaluate(&l.target, &actual, &JudgementSettings::default());
        let summary = Summary::from_deviations(&ev.deviations);
        let meta = RunMeta::named(sc, ctl, &l.setup.vehicle.name);
        Ok(RunData::new(meta, l.target, actual, ev.deviations, summary))
    };
    let mut md = String::from(
        "\n## Figures (ideal profile)\n\nThe paper's figures 2–6 redrawn from these runs with the `paper` controller.\n\n",
    );
    for (sc, fig) in [
        ("mix2010", 2),
        ("mix2512", 3),
        ("mix3015", 4),
        ("highway100", 5),
    ] {
        let run = drive(sc, "paper")?;
        let name = format!("figures/{sc}-paper.png");
        stage.write(&name, RunFigures::draw(&run, Format::Png)?)?;
        let _ = writeln!(md, "Fig. {fig} — {sc}:\n\n![{sc}]({name})\n");
        if sc == "highway100" {
            let files = RunFigures::render(&run)?;
            if let Some((_, bytes)) = files.iter().find(|(n, _)| n == "spatiotemporal.png") {
                stage.write("figures/highway100-spatiotemporal.png", bytes)?;
                let _ = writeln!(
                    md,
                    "Fig. 6 — highway100, target and actual at the same instants (first 10 s, last 4 s):\n\n![spatiotemporal](figures/highway100-spatiotemporal.png)\n"
                );
            }
            let mut runs = vec![run];
            for ctl in ["dual-pid", "speed-pid"] {
                runs.push(drive(sc, ctl)?);
            }
            let cmp = render_comparison(&runs)?;
            if let Some((_, bytes)) = cmp.iter().find(|(n, _)| n == "compare.png") {
                stage.write("figures/highway100-compare.png", bytes)?;
                let _ = writeln!(
                    md,
                    "highway100, `paper` against `dual-pid` and `speed-pid`:\n\n![compare](figures/highway100-compare.png)\n"
                );
            }
        }
    }
    Ok(md)
}

fn render_csv(m: &[Measured]) -> String {
    let mut s = String::from(
        "scenario,controller,profile,status,speed_error_min,speed_error_max,heading_error_min,heading_error_max,lateral_min,lateral_max,lead_lag_min,lead_lag_max,lead_lag_max_abs\n",
    );
    for r in m {
        let _ = write!(s, "{},{},{},", r.scenario, r.controller, r.profile);
        match &r.summary {
            Ok(x) => {
                let _ = write!(s, "ok");
                for st in [&x.speed_error, &x.heading_error, &x.lateral, &x.lead_lag] {
                    let (a, b) = range(st);
                    let _ = write!(s, ",{a:?},{b:?}");
                }
                let _ = writeln!(s, ",{:?}", x.lead_lag.map_or(f64::NAN, |l| l.max_abs));
            }
            Err(e) => {
                let _ = writeln!(s, "\"error: {}\",,,,,,,,,", e.replace('"', "'"));
            }
        }
    }
    s
}

fn max_abs(s: &Result<Summary, String>) -> f64 {
    s.as_ref()
        .ok()
        .and_then(|x| x.lead_lag)
        .map_or(f64::NAN, |l| l.max_abs)
}

fn find<'a>(m: &'a [Measured], sc: &str, ctl: &str, prof: &str) -> Option<&'a Measured> {
    m.iter()
        .find(|r| r.scenario == sc && r.controller == ctl && r.profile == prof)
}

fn render(m: &[Measured]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Reproduction of the paper's experiments\n\n\
         Generated by `sttrack reproduce paper --out docs` (do not edit by hand). Every run is the\n\
         built-in scenario of the same name, the named controller configuration, the dynamic\n\
         single-track vehicle at 0.01 s, seed 0; *ideal* is `localisation=off`, *real-vehicle*\n\
         is `localisation=real-vehicle` (measurement noise and 50 ms latency). Errors are actual\n\
         minus target (lead and left positive), judged on the true vehicle state.\n"
    );
    render_highway(&mut s, m);
    render_test_field(&mut s, m);
    render_baselines(&mut s, m);
    s
}

/// The highway section (paper §4): the table and the verdicts of the `paper` runs.
fn render_highway(s: &mut String, m: &[Measured]) {
    let _ = writeln!(s, "## Highway, 100 km/h (paper §4)\n");
    let _ = writeln!(
        s,
        "| controller | profile | speed error, m/s | heading error, rad | lateral error, m | lead/lag, m | max \\|lead/lag\\|, m |\n|---|---|---|---|---|---|---|"
    );
    let _ = writeln!(
        s,
        "| **paper (reported)** | test vehicle | [-0.1, 0.5] | [-0.0005, 0.0015] | [-0.0001, 0.00026] | | ≈ {PAPER_HIGHWAY_LEAD_LAG_M} |"
    );
    for r in m.iter().filter(|r| r.scenario == "highway100") {
        row(s, r);
    }
    let _ = writeln!(s);
    for prof in ["ideal", "real-vehicle"] {
        let Some(Measured { summary: Ok(x), .. }) = find(m, "highway100", "paper", prof) else {
            let _ = writeln!(s, "- `paper`, {prof}: the run failed.");
            continue;
        };
        for ((name, unit, lo, hi), st) in
            PAPER_HIGHWAY
                .iter()
                .zip([&x.speed_error, &x.heading_error, &x.lateral])
        {
            let (a, b) = range(st);
            let verdict = if a >= *lo && b <= *hi {
                "lies inside the paper's range".to_string()
            } else if (b - a) > 2.0 * (hi - lo) {
                format!(
                    "is {:.1}× as wide as the paper's; likely cause: the paper's vehicle and road \
                     model are not published in full, so our plant, actuator and noise models differ",
                    (b - a) / (hi - lo)
                )
            } else {
                "overlaps the paper's range with a different position; likely cause: a different \
                 speed profile and initial state"
                    .to_string()
            };
            let _ = writeln!(
                s,
                "- `paper`, {prof}: {name} {} {unit} {verdict}.",
                fmt_range((a, b), 5)
            );
        }
        let ll = x.lead_lag.map_or(f64::NAN, |l| l.max_abs);
        let cause = if prof == "ideal" {
            "without measurement latency the station loop keeps the vehicle close to the target"
        } else {
            "the controller predicts the 50 ms old measurement to the present (latency \
             compensation), so what the ideal run does not have is the localisation noise, mostly \
             its 0.05 m/s speed error, which the station loop follows"
        };
        let _ = writeln!(
            s,
            "- `paper`, {prof}: max |lead/lag| {ll:.3} m against the paper's ≈ {PAPER_HIGHWAY_LEAD_LAG_M} m ({:+.0} %); {cause}.",
            100.0 * (ll / PAPER_HIGHWAY_LEAD_LAG_M - 1.0)
        );
    }
}

/// The test-field section (paper §3, Table 1): the table and the combined-track verdicts.
fn render_test_field(s: &mut String, m: &[Measured]) {
    let _ = writeln!(s, "\n## Test field (paper §3, Table 1)\n");
    let _ = writeln!(
        s,
        "| scenario | controller | profile | speed error, m/s | heading error, rad | lateral error, m | lead/lag, m | max \\|lead/lag\\|, m |\n|---|---|---|---|---|---|---|---|"
    );
    for r in m.iter().filter(|r| r.scenario != "highway100") {
        let _ = write!(s, "| {} ", r.scenario);
        row(s, r);
    }
    let _ = writeln!(s);
    for prof in ["ideal", "real-vehicle"] {
        let peaks: Vec<f64> = ["mix2010", "mix2512", "mix3015"]
            .iter()
            .map(|sc| find(m, sc, "paper", prof).map_or(f64::NAN, |r| max_abs(&r.summary)))
            .collect();
        let growing = peaks.windows(2).all(|w| w[1] > w[0]);
        let peak = peaks.iter().copied().fold(f64::NAN, f64::max);
        let _ = writeln!(
            s,
            "- Combined track, `paper`, {prof}: lead/lag peaks {:.3} / {:.3} / {:.3} m at 20-10 / 25-12 / 30-15 km/h \
             (paper: ≈ {PAPER_TRACK_LEAD_LAG_M} m, growing with speed). {} {}",
            peaks[0],
            peaks[1],
            peaks[2],
            if growing {
                "They grow with speed, as in the paper."
            } else {
                "They do not grow monotonically with speed, unlike the paper."
            },
            if (peak - PAPER_TRACK_LEAD_LAG_M).abs() <= 0.5 {
                "The peak is within 0.5 m of the paper's.".to_string()
            } else if peak < PAPER_TRACK_LEAD_LAG_M {
                format!(
                    "The peak is {:.0} % lower than the paper's; likely cause: our simulated vehicle \
                     follows the speed profile more closely than the paper's test car (no wheel slip, \
                     no road grade, exact actuator model).",
                    100.0 * (1.0 - peak / PAPER_TRACK_LEAD_LAG_M)
                )
            } else {
                format!(
                    "The peak is {:.0} % higher than the paper's; likely cause: our actuator delays \
                     and localisation latency are larger than the test car's.",
                    100.0 * (peak / PAPER_TRACK_LEAD_LAG_M - 1.0)
                )
            }
        );
    }
}

/// The controllers compared: mean max |lead/lag| over all scenarios.
fn render_baselines(s: &mut String, m: &[Measured]) {
    let _ = writeln!(
        s,
        "\n## Controllers compared (max |lead/lag|, m, mean over all ten scenarios)\n"
    );
    let _ = writeln!(s, "| controller | ideal | real-vehicle |\n|---|---|---|");
    for ctl in ["paper", "dual-pid", "speed-pid", "speed-pid+comp", "mpc"] {
        let mean = |prof: &str| {
            let v: Vec<f64> = m
                .iter()
                .filter(|r| r.controller == ctl && r.profile == prof)
                .map(|r| max_abs(&r.summary))
                .filter(|x| x.is_finite())
                .collect();
            #[allow(clippy::cast_precision_loss)]
            let n = v.len() as f64;
            v.iter().sum::<f64>() / n
        };
        let _ = writeln!(
            s,
            "| {ctl} | {:.3} | {:.3} |",
            mean("ideal"),
            mean("real-vehicle")
        );
    }
}

fn row(s: &mut String, r: &Measured) {
    match &r.summary {
        Ok(x) => {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {:.3} |",
                r.controller,
                r.profile,
                fmt_range(range(&x.speed_error), 3),
                fmt_range(range(&x.heading_error), 5),
                fmt_range(range(&x.lateral), 5),
                fmt_range(range(&x.lead_lag), 3),
                max_abs(&r.summary)
            );
        }
        Err(e) => {
            let _ = writeln!(
                s,
                "| {} | {} | failed: {} | | | | |",
                r.controller, r.profile, e
            );
        }
    }
}
