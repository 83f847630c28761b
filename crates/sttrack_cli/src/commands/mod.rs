//! One module per subcommand: each has an `Args` (clap derive) and a `run`.

pub mod alignment;
pub mod demo;
pub mod evaluate;
pub mod gains;
pub mod merge;
pub mod plan;
pub mod scenarios;
pub mod simulate;
