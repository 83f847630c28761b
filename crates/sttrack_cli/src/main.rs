//! The `sttrack` command-line tool: a thin layer over the `sttrack`, `sttrack_io` and
//! `sttrack_plot` crates. Raw arguments (clap derive) are turned into validated plans, then
//! each command runs; every error is reported once, as one line, with a non-zero exit.

mod commands;
mod progress;
mod units;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Spatiotemporal trajectory tracking of vehicles.
#[derive(Debug, Parser)]
#[command(name = "sttrack", version, about, long_about = None)]
struct Cli {
    /// Print nothing but errors (no tables, no progress bars).
    #[arg(long, short, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
enum Command {
    /// Judge an actual trajectory against its target (lead–lag, lateral, speed, heading errors).
    Evaluate(commands::evaluate::Args),
    /// Road alignments: stakeout tables, curve tables, OpenDRIVE road lists.
    Alignment(commands::alignment::Args),
    /// Drive a simulated vehicle along a scenario's target with a named controller.
    Simulate(commands::simulate::Args),
    /// Print the LQR design (discrete A, B, Q, R and gain K) per speed as JSON.
    Gains(commands::gains::Args),
    /// Run the main job on built-in data and write everything under ./sttrack-demo/.
    Demo(commands::demo::Args),
    /// (Re)draw figures and report.html from run directories; several directories are compared.
    Report(commands::report::Args),
    /// Plan and check preemptive on-ramp merges with the safe spatiotemporal distance.
    Merge(commands::merge::Args),
    /// Plan a target trajectory (speed profile on a road) from a scenario or from the command line.
    Plan(Box<commands::plan::Args>),
    /// List the built-in scenarios (the paper's experiments), one line each.
    Scenarios(commands::scenarios::Args),
    /// Run a scenario over a grid of parameters in parallel (resumable, shardable); `merge` and
    /// `summarize` the results.
    Sweep(commands::sweep::Args),
    /// Run every experiment of the paper and write REPRODUCTION.md beside the paper's figures.
    Reproduce(commands::reproduce::Args),
    /// List every settable key (scenario, vehicle, controller, simulation) with type, unit,
    /// default and meaning.
    Settings(commands::settings::Args),
    /// Print the reference of every command and option as Markdown (the book's `commands.md`).
    #[command(hide = true)]
    CliReference,
}

/// Options shared by every command.
#[derive(Debug, Clone, Copy)]
pub struct Global {
    /// Suppress all non-error output.
    pub quiet: bool,
}

fn main() -> ExitCode {
    quiet_broken_pipe();
    let cli = Cli::parse();
    let global = Global { quiet: cli.quiet };
    let result = match cli.command {
        Command::Evaluate(a) => commands::evaluate::run(a, global),
        Command::Simulate(a) => commands::simulate::run(a, global),
        Command::Gains(a) => commands::gains::run(a, global),
        Command::Demo(a) => commands::demo::run(a, global),
        Command::Report(a) => commands::report::run(a, global),
        Command::Merge(a) => commands::merge::run(a, global),
        Command::Alignment(a) => commands::alignment::run(a, global),
        Command::Plan(a) => commands::plan::run(*a, global),
        Command::Scenarios(a) => commands::scenarios::run(a, global),
        Command::Sweep(a) => commands::sweep::run(a, global),
        Command::Reproduce(a) => commands::reproduce::run(a, global),
        Command::Settings(a) => commands::settings::run(a, global),
        Command::CliReference => {
            print!("{}", cli_reference());
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", one_line(&e));
            ExitCode::FAILURE
        }
    }
}

/// Every command and option as Markdown: `docs/src/commands.md` (the hidden command itself is
/// left out).
fn cli_reference() -> String {
    let options = clap_markdown::MarkdownOptions::new()
        .title("Commands".to_string())
        .show_footer(false)
        .show_table_of_contents(true);
    clap_markdown::help_markdown_custom::<Cli>(&options)
}

/// `sttrack ... | head` closes stdout early; `println!` then panics with "Broken pipe". Such a
/// panic ends the process quietly with status 141 (128 + SIGPIPE), as a C tool would.
fn quiet_broken_pipe() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let msg = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if msg.contains("Broken pipe") {
            std::process::exit(141);
        }
        default(info);
    }));
}

/// The error and its causes on one line ([`sttrack_io::one_line`]).
fn one_line(e: &anyhow::Error) -> String {
    sttrack_io::one_line(e.as_ref())
}
