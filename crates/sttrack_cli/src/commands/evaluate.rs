//! `sttrack evaluate`.

use crate::Global;

/// Arguments of `sttrack evaluate`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs the command.
pub fn run(_args: Args, _global: Global) -> anyhow::Result<()> {
    anyhow::bail!("`evaluate` is being built in this commit series")
}
