//! One module per subcommand: each has an `Args` (clap derive) and a `run`.

pub mod alignment;
pub mod demo;
pub mod evaluate;
pub mod gains;
pub mod plan;
pub mod report;
pub mod reproduce;
pub mod scenarios;
pub mod simulate;
pub mod sweep;
