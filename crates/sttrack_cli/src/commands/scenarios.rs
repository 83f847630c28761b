//! `sttrack scenarios`: the built-in scenarios, one line each, or one scenario's TOML text.

use crate::Global;
use anyhow::{Result, bail};
use sttrack_io::scenario::{BUILTINS, list_builtins};

/// Arguments of `sttrack scenarios`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print this built-in scenario's TOML text (a template for your own) instead of the list.
    #[arg(long)]
    pub show: Option<String>,
}

/// Runs the command.
pub fn run(args: Args, _global: Global) -> Result<()> {
    if let Some(name) = &args.show {
        let Some(b) = BUILTINS.iter().find(|b| b.name == name.as_str()) else {
            let names: Vec<&str> = BUILTINS.iter().map(|b| b.name).collect();
            bail!(
                "`{name}` is not a built-in scenario (built-ins: {})",
                names.join(", ")
            );
        };
        print!("{}", b.text);
        return Ok(());
    }
    let list = list_builtins();
    let width = list.iter().map(|(n, _)| n.len()).max().unwrap_or(0);
    for (name, description) in list {
        println!("{name:width$}  {description}");
    }
    Ok(())
}
