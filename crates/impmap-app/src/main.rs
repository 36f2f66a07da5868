//! `impmap`: reproduce the paper's simulation, run scenario files, and print the joint-space
//! impedance of each mapping method. See `impmap --help`.

mod cli;
mod commands;
mod error;
mod export;
mod output;
mod plots;
mod record;
mod report;
mod run;
mod scenario;
mod summary;
mod table;

use clap::Parser;
use cli::{Cli, Command};
use error::AppResult;
use scenario::Scenario;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

fn dispatch(cli: Cli, started: Instant) -> AppResult<()> {
    match cli.command {
        Command::Paper { out } => {
            let scn = Scenario::canonical()?;
            commands::simulate(&scn, &out, started)
        }
        Command::Simulate { file, out } => {
            let scn = Scenario::load(&file)?;
            let out = out.unwrap_or_else(|| PathBuf::from("out").join(&scn.name));
            commands::simulate(&scn, &out, started)
        }
        Command::Check { file } => {
            let scn = Scenario::load(&file)?;
            print!("{}", commands::check_summary(&scn));
            Ok(())
        }
        Command::Map(args) => {
            print!("{}", commands::map(&args)?);
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    let started = Instant::now();
    let cli = Cli::parse();
    match dispatch(cli, started) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
