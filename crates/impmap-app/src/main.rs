//! `impmap`: reproduce the paper's simulation and its hardware experiment, run scenario files,
//! replay recorded force logs, and print the joint-space impedance of each mapping method.
//! See `impmap --help`.

mod cli;
mod commands;
mod error;
mod experiment;
mod explore;
mod export;
mod kinematics;
mod output;
mod plots;
mod provenance;
mod record;
mod report;
mod run;
mod scenario;
mod summary;
mod table;
mod toml_util;

use clap::Parser;
use cli::{Cli, Command, ReplayMethod, ReplayPlant};
use error::AppResult;
use impmap::control::Mode;
use impmap::mapping::Method;
use scenario::Scenario;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

fn dispatch(cli: Cli, started: Instant) -> AppResult<()> {
    match cli.command {
        Command::Paper { out } => {
            let scn = Scenario::canonical()?;
            commands::simulate("paper", &scn, &out, started)
        }
        Command::Simulate { file, out } => {
            let scn = Scenario::load(&file)?;
            let out = out.unwrap_or_else(|| PathBuf::from("out").join(&scn.name));
            commands::simulate("simulate", &scn, &out, started)
        }
        Command::Check { file } => {
            let scn = Scenario::load(&file)?;
            print!("{}", commands::check_summary(&scn));
            Ok(())
        }
        Command::Map(args) => {
            if args.chain.urdf.is_some() {
                print!("{}", kinematics::map(&args)?);
            } else {
                print!("{}", commands::map(&args)?);
            }
            Ok(())
        }
        Command::Kinematics(args) => {
            print!("{}", kinematics::kinematics(&args)?);
            Ok(())
        }
        Command::Experiment { file, out } => {
            let exp = match &file {
                Some(f) => experiment::config::Experiment::load(f)?,
                None => experiment::config::Experiment::paper()?,
            };
            let out = out.unwrap_or_else(|| PathBuf::from("out").join(&exp.name));
            print!("{}", experiment::command(&exp, &out, started)?);
            Ok(())
        }
        Command::Explore { dir, port } => explore::command(dir.as_deref(), port),
        Command::Replay(args) => {
            let exp = match &args.scenario {
                Some(f) => experiment::config::Experiment::load(f)?,
                None => experiment::config::Experiment::paper()?,
            };
            let exp = match args.plant {
                ReplayPlant::Ideal => exp.with_ideal_plant(),
                ReplayPlant::Scenario => exp,
            };
            let mode = match args.method {
                ReplayMethod::Ldmm => Mode::Joint(Method::Ldmm),
                ReplayMethod::Smm => Mode::Joint(Method::Smm),
                ReplayMethod::Cct => Mode::Joint(Method::Cct),
                ReplayMethod::Cic => Mode::Cic,
            };
            let out = args.out.unwrap_or_else(|| {
                let stem = args
                    .log
                    .file_stem()
                    .map_or_else(|| "log".into(), |s| s.to_string_lossy().into_owned());
                PathBuf::from("out").join(format!("replay-{stem}"))
            });
            print!(
                "{}",
                experiment::replay::command(&exp, mode, &args.log, &out, started)?
            );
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
            ExitCode::from(e.exit_code())
        }
    }
}
