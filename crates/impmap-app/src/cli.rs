//! Command-line interface: flags and subcommands (clap). Each command is parsed here, then a
//! validated scenario is built from it and handed to the library.

use clap::{Parser, Subcommand};
use std::path::PathBuf;

/// Cartesian ↔ joint impedance mapping (SMM, CCT, LDMM): reproduce the paper's simulation,
/// run scenario files, and inspect the joint-space impedance of each method.
#[derive(Debug, Parser)]
#[command(
    name = "impmap",
    version,
    propagate_version = true,
    after_help = "Examples:\n  impmap paper                          reproduce the paper's simulation into out/paper-simulation\n  impmap simulate my.toml --out res     run a scenario file\n  impmap check my.toml                  validate a scenario file\n  impmap map --q1 0 --q2 90 --fy -20    joint impedance of each method at one state"
)]
pub struct Cli {
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Reproduce the paper's simulation: run the canonical scenario embedded in the binary
    /// (CIC, SMM, CCT, LDMM side by side; spec §5) and write timeseries.csv, summary.json,
    /// the figures and report.html.
    Paper {
        /// Output folder (created if missing; files in it are replaced whole).
        #[arg(long, value_name = "DIR", default_value = "out/paper-simulation")]
        out: PathBuf,
    },
    /// Run a scenario file the same way as `paper`.
    Simulate {
        /// The scenario file (TOML; see scenarios/paper-simulation.toml for every key).
        #[arg(value_name = "FILE")]
        file: PathBuf,
        /// Output folder [default: out/<scenario name>].
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
    /// Validate a scenario file without running it; prints a short summary when it is valid,
    /// or the first error with its file, line and key.
    Check {
        /// The scenario file (TOML).
        #[arg(value_name = "FILE")]
        file: PathBuf,
    },
    /// Print the joint-space impedance (M_θ, D_θ, K_θ; LDMM: K'_θ) of every method at one
    /// state (θ, θ̇, F), using the gains and robot of a scenario.
    Map(MapArgs),
}

/// Arguments of `impmap map`.
#[derive(Debug, clap::Args)]
pub struct MapArgs {
    /// Joint position θ1 [deg].
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub q1: f64,
    /// Joint position θ2 [deg].
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub q2: f64,
    /// Joint velocity θ̇1 [rad/s] (enters LDMM's damping through J̇).
    #[arg(
        long,
        value_name = "RAD/S",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub qd1: f64,
    /// Joint velocity θ̇2 [rad/s].
    #[arg(
        long,
        value_name = "RAD/S",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub qd2: f64,
    /// External force along x, base frame [N] (enters CCT's stiffness through K_g).
    #[arg(long, value_name = "N", default_value_t = 0.0, allow_negative_numbers = true)]
    pub fx: f64,
    /// External force along y, base frame [N].
    #[arg(long, value_name = "N", default_value_t = 0.0, allow_negative_numbers = true)]
    pub fy: f64,
    /// Scenario whose robot and Cartesian gains to use [default: the embedded canonical
    /// scenario: FUM SCARA, M_x = diag(10, 10), D_x = diag(100, 100), K_x = diag(100, 100)].
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}
