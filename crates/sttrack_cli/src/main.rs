//! The `sttrack` command-line tool.
fn main() {}
