//! `sttrack settings`: every settable key with type, unit, default and one line of doc.

use crate::Global;
use anyhow::Result;
use sttrack_io::merging::{merge_scenario_keys, merge_scenario_markdown};
use sttrack_io::settings::{ALIASES, all_settings, settings_markdown};

/// Output format of `sttrack settings`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Aligned text columns.
    Text,
    /// A JSON array of `{key, type, unit, default, doc}`.
    Json,
    /// The Markdown page `docs/src/settings.md`.
    Markdown,
}

/// Arguments of `sttrack settings`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output format.
    #[arg(long, value_enum, default_value = "text")]
    pub format: Format,
    /// Only keys that start with this prefix (`controller.lqr`).
    #[arg(long)]
    pub prefix: Option<String>,
    /// List the short forms (`seed` → `simulation.seed`) instead of the keys.
    #[arg(long)]
    pub aliases: bool,
    /// List the keys of a merge scenario (`merge.toml`) instead; `--format markdown` is the page `docs/src/merge-scenario.md`.
    #[arg(long, conflicts_with = "aliases")]
    pub merge_scenario: bool,
}

/// Runs the command.
pub fn run(args: Args, _global: Global) -> Result<()> {
    if args.aliases {
        let w = ALIASES.iter().map(|(a, _)| a.len()).max().unwrap_or(0);
        for (short, long) in ALIASES {
            let (short, long) = if short.ends_with('.') {
                (format!("{short}*"), format!("{long}*"))
            } else {
                ((*short).to_string(), (*long).to_string())
            };
            println!("{short:w$}  {long}", w = w + 1);
        }
        return Ok(());
    }
    if args.merge_scenario {
        return merge_scenario(&args);
    }
    let mut keys = all_settings();
    if let Some(p) = &args.prefix {
        keys.retain(|k| k.key.starts_with(p.as_str()));
    }
    match args.format {
        Format::Json => println!("{}", serde_json::to_string_pretty(&keys)?),
        Format::Markdown => print!("{}", settings_markdown(&keys)),
        Format::Text => {
            let wk = keys.iter().map(|k| k.key.len()).max().unwrap_or(0);
            let wt = keys
                .iter()
                .map(|k| k.kind.chars().count())
                .max()
                .unwrap_or(0)
                .min(28);
            let wd = keys
                .iter()
                .map(|k| k.default.len())
                .max()
                .unwrap_or(0)
                .min(14);
            for k in &keys {
                println!(
                    "{:wk$}  {:wt$}  {:7}  {:wd$}  {}",
                    k.key, k.kind, k.unit, k.default, k.doc
                );
            }
        }
    }
    Ok(())
}

/// `sttrack settings --merge-scenario`: the merge scenario's keys.
fn merge_scenario(args: &Args) -> Result<()> {
    let mut keys = merge_scenario_keys();
    if let Some(p) = &args.prefix {
        keys.retain(|k| k.key.starts_with(p.as_str()));
    }
    match args.format {
        Format::Json => println!("{}", serde_json::to_string_pretty(&keys)?),
        Format::Markdown => print!("{}", merge_scenario_markdown()),
        Format::Text => {
            let wk = keys.iter().map(|k| k.key.len()).max().unwrap_or(0);
            let wt = (keys.iter().map(|k| k.kind.chars().count()).max()).unwrap_or(0);
            let wn = (keys.iter().map(|k| k.need.chars().count()).max()).unwrap_or(0);
            for k in &keys {
                let when = if k.when.is_empty() {
                    String::new()
                } else {
                    format!("[{}] ", k.when)
                };
                println!(
                    "{:wk$}  {:wt$}  {:6}  {:wn$}  {when}{}",
                    k.key,
                    k.kind,
                    k.unit,
                    k.need,
                    k.doc,
                    wt = wt.min(28),
                    wn = wn.min(18)
                );
            }
        }
    }
    Ok(())
}
