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
    after_help = "Examples:\n  impmap paper                          reproduce the paper's simulation into out/paper-simulation\n  impmap simulate my.toml --out res     run a scenario file\n  impmap check my.toml                  validate a scenario file\n  impmap map --q1 0 --q2 90 --fy -20    joint impedance of each method at one state\n  impmap kinematics --urdf robots/ur5/ur5.urdf --tip tool0 --q 0,-1.2,1.5,-1.9,-1.5,0.4 --json\n  impmap experiment                     the paper's hardware experiment, in software, into out/paper-experiment\n  impmap replay push.csv --method ldmm  a recorded force log through the controller"
)]
pub struct Cli {
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
    /// No progress bar (none is shown anyway when stdout is not a terminal).
    #[arg(long, short, global = true)]
    pub quiet: bool,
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
        /// Run even when the step is so far beyond the solver's stability limit for the gains
        /// that the run would diverge (it is refused otherwise); a diverging model then stops
        /// with the reason.
        #[arg(long)]
        allow_unstable: bool,
    },
    /// Validate an input without running it: a scenario (planar or URDF), an experiment file
    /// or a force log, told apart by content. Prints what the run would do when it is valid,
    /// or the first error with its file, line and key. Warns about a step beyond the solver's
    /// stability limit and about pulses too short for the step.
    Check {
        /// The scenario, experiment (TOML) or force-log (CSV) file.
        #[arg(value_name = "FILE")]
        file: PathBuf,
        /// Accept a step that would make the run diverge (reported as a warning instead).
        #[arg(long)]
        allow_unstable: bool,
    },
    /// Print the joint-space impedance (M_θ, D_θ, K_θ; LDMM: K'_θ) of every method at one
    /// state (θ, θ̇, F): of the planar arm of a scenario (--q1, --q2), or of a URDF chain
    /// (--urdf, --tip, --q and the Cartesian gains).
    Map(MapArgs),
    /// Print the exact kinematics of a URDF chain at one state: the tip pose (p, R), the 6×N
    /// Jacobian J, its time derivative J̇ and the geometric stiffness K_g = ∂(Jᵀw)/∂θ, in
    /// Pinocchio's LOCAL_WORLD_ALIGNED convention, and the singularity measure.
    Kinematics(KinematicsArgs),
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
    /// Workspace error maps: run a sweep file (a planar scenario plus a [sweep] table of axes:
    /// equilibrium poses on a joint or Cartesian grid, force amplitudes and directions, gain
    /// scales, solver steps; see scenarios/sweep-fum-scara.toml), or a URDF pose-task scenario
    /// plus a grid of tip positions at a fixed orientation (scenarios/sweep-ur5.toml), cell by
    /// cell in parallel, and write sweep.csv (one row per cell), summary.json (worst and median cells), heat maps
    /// over the workspace, the error-versus-amplitude figure and report.html. Exit codes as
    /// for simulate over all cells; 5 after --max-cells, 130 after Ctrl-C (the finished cells
    /// are kept for --resume).
    Sweep(SweepArgs),
    /// Serve the interactive explorer (the four models in the browser, the core compiled to
    /// WebAssembly) on 127.0.0.1 and print its address. Build the page first with
    /// `tools/build-explorer`.
    Explore {
        /// The built explorer folder [default: target/explorer].
        #[arg(long, value_name = "DIR")]
        dir: Option<PathBuf>,
        /// Port on 127.0.0.1 (0 picks a free one).
        #[arg(long, value_name = "PORT", default_value_t = 8765)]
        port: u16,
    },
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
    /// The force log (CSV with a header naming at least t, Fx and Fy; extra columns, such as a
    /// six-axis log's Fz,Mx,My,Mz, are ignored; times strictly increasing; # starts a comment).
    #[arg(value_name = "FORCE.csv")]
    pub log: PathBuf,
    /// Controller mode. With a URDF experiment, a comma-separated list (`ldmm,cic`): each mode
    /// runs on its own arm beside its own CIC twin, and commands.csv holds them side by side.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "ldmm")]
    pub method: Vec<ReplayMethod>,
    /// Output folder [default: out/replay-<log file stem>].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Experiment file whose controller (gains, equilibrium, sensor processing, limits) and
    /// plant to use [default: the embedded paper experiment]. A URDF experiment (its
    /// `[robot]` names a URDF) replays a six-axis log `t,Fx,Fy,Fz,Mx,My,Mz` (sensor axes).
    #[arg(long, alias = "config", value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// Robot: the ideal plant, or the experiment file's own plant.
    #[arg(long, value_enum, default_value_t = ReplayPlant::Ideal)]
    pub plant: ReplayPlant,
    /// Write every K-th control cycle to commands.csv (and the last); the summary still covers
    /// every cycle. For long logs: a 1e7-cycle replay is 4 GB of CSV at K = 1.
    #[arg(long, value_name = "K", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    pub every: u64,
    /// The log's columns read as time [s], x force and y force [N], by header name (any case),
    /// comma-separated; every other column is ignored. `--columns t,Fy,Fz` replays a six-axis
    /// log's y and z forces as the planar arm's x and y. With a URDF experiment, seven names:
    /// time, then Fx, Fy, Fz, Mx, My, Mz [default there: t,Fx,Fy,Fz,Mx,My,Mz].
    #[arg(long, value_name = "T,X,Y", default_value = "t,Fx,Fy")]
    pub columns: String,
}

/// The unit of joint angles on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum AngleUnit {
    /// Radians (and rad/s for velocities).
    Rad,
    /// Degrees (and deg/s for velocities).
    Deg,
}

impl AngleUnit {
    /// Factor from this unit to radians.
    #[must_use]
    pub fn to_rad(self) -> f64 {
        match self {
            AngleUnit::Rad => 1.0,
            AngleUnit::Deg => std::f64::consts::PI / 180.0,
        }
    }
}

/// Which URDF chain to use: file, tip, base and locked joints (shared by `kinematics` and
/// `map`).
#[derive(Debug, Clone, clap::Args)]
pub struct ChainArgs {
    /// The URDF file.
    #[arg(long, value_name = "FILE")]
    pub urdf: Option<PathBuf>,
    /// The tip link: the frame whose origin and orientation are the pose.
    #[arg(long, value_name = "LINK")]
    pub tip: Option<String>,
    /// The base link, whose frame p, R and J are expressed in [default: the root link].
    #[arg(long, value_name = "LINK")]
    pub base: Option<String>,
    /// Hold a joint at a value [rad or m; --unit does not apply], e.g.
    /// --lock panda_finger_joint1=0. Repeatable.
    #[arg(long, value_name = "JOINT=VALUE", allow_hyphen_values = true)]
    pub lock: Vec<String>,
    /// Joint positions, one per moving joint in chain order, comma-separated [--unit for
    /// revolute joints; m for prismatic joints].
    #[arg(long, value_name = "Q1,Q2,...", allow_hyphen_values = true)]
    pub q: Option<String>,
    /// Joint velocities [--unit per second; m/s for prismatic joints] [default: zero].
    #[arg(long, value_name = "V1,V2,...", allow_hyphen_values = true)]
    pub qd: Option<String>,
    /// The wrench w = [f; m] at the tip origin in base axes [N, N·m] [default: zero]. `map`
    /// with a position task takes the force (3 values) alone.
    #[arg(long, value_name = "FX,FY,FZ,MX,MY,MZ", allow_hyphen_values = true)]
    pub wrench: Option<String>,
    /// The unit of joint angles and angular velocities: --q, --qd and --q0 of a URDF chain
    /// [default: rad]; for the planar arm of `map`, given explicitly, --q1/--q2 and
    /// --qd1/--qd2 alike [default there: deg for --q1/--q2 and rad/s for --qd1/--qd2, as
    /// documented on each].
    #[arg(long, value_enum)]
    pub unit: Option<AngleUnit>,
    /// Where the singularity measure is 1 (same units as --q) [default: the first regular pose
    /// of θ = 0, the middle of the joint limits, and the middle plus 0.5 rad on each revolute
    /// joint; with none regular the measure is σ_min itself, not normalised].
    #[arg(long, value_name = "Q1,Q2,...", allow_hyphen_values = true)]
    pub q0: Option<String>,
}

/// Arguments of `impmap kinematics`.
#[derive(Debug, clap::Args)]
pub struct KinematicsArgs {
    /// The chain and the state.
    #[command(flatten)]
    pub chain: ChainArgs,
    /// Print one JSON object (joint_names, p, R, J, J_dot, K_g, singularity_measure, …)
    /// instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The task of a URDF chain in `impmap map`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TaskKind {
    /// Position and orientation of the tip (6-D; gains 6×6).
    Pose,
    /// Position of the tip origin (3-D; gains 3×3).
    Position,
}

/// Arguments of `impmap map`.
#[derive(Debug, clap::Args)]
pub struct MapArgs {
    /// Joint position θ1 of the planar arm [deg, or --unit].
    #[arg(
        long,
        value_name = "DEG",
        allow_negative_numbers = true,
        required_unless_present = "urdf",
        conflicts_with = "urdf"
    )]
    pub q1: Option<f64>,
    /// Joint position θ2 of the planar arm [deg, or --unit].
    #[arg(
        long,
        value_name = "DEG",
        allow_negative_numbers = true,
        required_unless_present = "urdf",
        conflicts_with = "urdf"
    )]
    pub q2: Option<f64>,
    /// A URDF chain instead of the planar arm (with --tip, --q, the gains, …).
    #[command(flatten)]
    pub chain: ChainArgs,
    /// URDF chains: the task the gains are for.
    #[arg(long, value_enum, default_value_t = TaskKind::Pose)]
    pub task: TaskKind,
    /// URDF chains: the Cartesian mass M_x, the diagonal (3 or 6 values) or the whole matrix
    /// row by row (9 or 36), comma-separated [kg; kg·m² for the rotation block].
    #[arg(long, value_name = "LIST", allow_hyphen_values = true)]
    pub mass: Option<String>,
    /// URDF chains: the Cartesian damping D_x, as --mass [N·s/m; N·m·s/rad].
    #[arg(long, value_name = "LIST", allow_hyphen_values = true)]
    pub damping: Option<String>,
    /// URDF chains: the Cartesian stiffness K_x, as --mass [N/m; N·m/rad].
    #[arg(long, value_name = "LIST", allow_hyphen_values = true)]
    pub stiffness: Option<String>,
    /// Joint velocity θ̇1 [rad/s, or --unit per second] (enters LDMM's damping through J̇).
    #[arg(
        long,
        value_name = "RAD/S",
        default_value_t = 0.0,
        allow_negative_numbers = true,
        conflicts_with = "urdf"
    )]
    pub qd1: f64,
    /// Joint velocity θ̇2 [rad/s, or --unit per second].
    #[arg(
        long,
        value_name = "RAD/S",
        default_value_t = 0.0,
        allow_negative_numbers = true,
        conflicts_with = "urdf"
    )]
    pub qd2: f64,
    /// External force along x, base frame [N] (enters CCT's stiffness through K_g).
    #[arg(
        long,
        value_name = "N",
        default_value_t = 0.0,
        allow_negative_numbers = true,
        conflicts_with = "urdf"
    )]
    pub fx: f64,
    /// External force along y, base frame [N].
    #[arg(
        long,
        value_name = "N",
        default_value_t = 0.0,
        allow_negative_numbers = true,
        conflicts_with = "urdf"
    )]
    pub fy: f64,
    /// Scenario whose robot and Cartesian gains to use [default: the embedded canonical
    /// scenario: FUM SCARA, M_x = diag(10, 10), D_x = diag(100, 100), K_x = diag(100, 100)].
    #[arg(long, value_name = "FILE", conflicts_with = "urdf")]
    pub scenario: Option<PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `impmap sweep`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    /// `merge`: join shard outputs.
    #[command(subcommand)]
    pub action: Option<SweepAction>,
    /// The sweep file (TOML: a scenario plus [sweep]).
    #[arg(value_name = "FILE", required = true)]
    pub file: Option<PathBuf>,
    /// Output folder [default: out/<sweep name>].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Run only the cells whose index is I modulo N (0 <= I < N), for job arrays; join the
    /// shards' folders with `impmap sweep merge`.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Continue from the partial results an interrupted run left in the output folder.
    /// Without it (or --discard-partial), partial results there refuse the run.
    #[arg(long)]
    pub resume: bool,
    /// Start over, ignoring the partial results an interrupted run left in the output folder
    /// (this run's replace them).
    #[arg(long, conflicts_with = "resume")]
    pub discard_partial: bool,
    /// Run at most K new cells, then keep them as partial results and exit with code 5 (for
    /// time-boxed jobs; --resume continues).
    #[arg(long, value_name = "K")]
    pub max_cells: Option<usize>,
    /// Worker threads [default: all cores, or RAYON_NUM_THREADS]. The outputs do not depend
    /// on it.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: Option<u16>,
    /// Run even when a step is beyond the solver's stability limit for the gains.
    #[arg(long)]
    pub allow_unstable: bool,
}

/// Subcommands of `impmap sweep`.
#[derive(Debug, Subcommand)]
pub enum SweepAction {
    /// Join the output folders of the shards 0/N … N-1/N of one sweep into the output of the
    /// unsharded run (byte-identical sweep.csv and summary.json, the figures and report).
    Merge {
        /// The shards' output folders.
        #[arg(value_name = "DIR", required = true)]
        dirs: Vec<PathBuf>,
        /// Output folder [default: out/<sweep name>].
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
}
