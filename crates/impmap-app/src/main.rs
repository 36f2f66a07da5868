//! The `impmap` command-line tool (being built).
mod error;
mod output;
mod plots;
mod record;
mod report;
fn main() {}
