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
    after_help = "Examples:\n  impmap paper                          reproduce the paper's simulation into out/paper-simulation\n  impmap simulate my.toml --out res     run a scenario file\n  impmap check my.toml                  validate a scenario file\n  impmap map --q1 0 --q2 90 --fy -20    joint impedance of each method at one state\n  impmap experiment                     the paper's hardware experiment, in software, into out/paper-experiment\n  impmap replay push.csv --method ldmm  a recorded force log through the controller"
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
    /// The paper's experiment on the real robot, in software (spec §5): a simulated operator
    /// pushes the end-effector along −y; SMM, CCT and LDMM run one after another through the
    /// admittance controller, the joint position controller and the rigid-body arm, each
    /// compared with the CIC response to its own measured force. Writes timeseries.csv,
    /// summary.json, the figures and report.html.
    Experiment {
        /// Experiment file (TOML; see scenarios/paper-experiment.toml for every key)
        /// [default: the embedded paper experiment].
        #[arg(value_name = "FILE")]
        file: Option<PathBuf>,
        /// Output folder [default: out/<experiment name>, i.e. out/paper-experiment].
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
    /// Feed a recorded force log (CSV with header t,Fx,Fy: time [s], raw force [N]) through the
    /// admittance controller and write the joint commands it would have sent (commands.csv)
    /// and their error against the CIC response to the same processed force (summary.json).
    Replay(ReplayArgs),
}

/// Controller mode of `impmap replay`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ReplayMethod {
    /// Large-displacement mapping (the paper's).
    Ldmm,
    /// Salisbury's mapping.
    Smm,
    /// Chen & Kao's conservative congruence transformation.
    Cct,
    /// Cartesian impedance in task space followed by exact inverse kinematics.
    Cic,
}

/// Which robot `impmap replay` drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ReplayPlant {
    /// A robot that follows every command exactly.
    Ideal,
    /// The plant of the experiment file (`[plant]`).
    Scenario,
}

/// Arguments of `impmap replay`.
#[derive(Debug, clap::Args)]
pub struct ReplayArgs {
    /// The force log (CSV: header t,Fx,Fy; times strictly increasing; # starts a comment).
    #[arg(value_name = "FORCE.csv")]
    pub log: PathBuf,
    /// Controller mode.
    #[arg(long, value_enum, default_value_t = ReplayMethod::Ldmm)]
    pub method: ReplayMethod,
    /// Output folder [default: out/replay-<log file stem>].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Experiment file whose controller (gains, equilibrium, sensor processing, limits) and
    /// plant to use [default: the embedded paper experiment].
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// Robot: the ideal plant, or the experiment file's own plant.
    #[arg(long, value_enum, default_value_t = ReplayPlant::Ideal)]
    pub plant: ReplayPlant,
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
