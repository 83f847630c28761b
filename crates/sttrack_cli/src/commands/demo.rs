//! `sttrack demo`.

use crate::Global;

/// Arguments of `sttrack demo`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs the command.
pub fn run(_args: Args, _global: Global) -> anyhow::Result<()> {
    anyhow::bail!("`demo` is being built in this commit series")
}
