//! The `impmap` command-line tool (being built).
mod error;
mod output;
mod record;
fn main() {}
