//! One module per subcommand: each has an `Args` (clap derive) and a `run`.

pub mod alignment;
pub mod cosim;
pub mod demo;
pub mod evaluate;
pub mod gains;
pub mod merge;
pub mod plan;
pub mod report;
pub mod scenarios;
pub mod settings;
pub mod simulate;

/// Prints the notes of reading a road (the route an OpenDRIVE route took, joints, path-fit
/// warnings) to stderr, one a line.
pub fn print_notes(notes: &[String]) {
    for n in notes {
        eprint!("{n}{}", if n.ends_with('\n') { "" } else { "\n" });
    }
}

/// Prints to stderr, for a heading unit sttrack chose itself (by the values, or radians by
/// default), which one it took and how to choose: `note: target: heading column `yaw` read in degrees: its
/// values reach 159.30, beyond ±2π (--heading-unit rad|deg chooses)`.
pub fn print_heading_note(what: &str, h: &sttrack_io::trajectory_csv::HeadingColumn) {
    use sttrack_io::trajectory_csv::HeadingUnitChoice;
    if matches!(
        h.chosen,
        HeadingUnitChoice::Values | HeadingUnitChoice::Default
    ) {
        eprintln!(
            "note: {what}: {} (--heading-unit rad|deg chooses)",
            h.describe()
        );
    }
}

/// Renders a run's figures and its `report.html` into a staged output directory.
pub fn write_figures(
    stage: &sttrack_io::output::StagedDir,
    run: &sttrack_plot::RunData,
) -> anyhow::Result<()> {
    use anyhow::Context as _;
    for (name, bytes) in sttrack_plot::RunFigures::render(run).context("drawing the figures")? {
        stage.write(&name, bytes)?;
    }
    stage.write(
        "report.html",
        sttrack_plot::report_html(std::slice::from_ref(run)),
    )?;
    Ok(())
}
pub mod reproduce;
pub mod sweep;
