//! `impmap`: reproduce the paper's simulation and its hardware experiment, run scenario files,
//! replay recorded force logs, and print the joint-space impedance of each mapping method.
//! See `impmap --help`. Everything but the dispatch lives in the library crate `impmap_app`.

use clap::Parser;
use cli::{Cli, Command, ReplayMethod, ReplayPlant};
use error::AppResult;
use impmap::control::Mode;
use impmap::mapping::Method;
use impmap_app::render::text::{human_numbers, tidy_numbers};
use impmap_app::simulate::chain::scenario::ChainScenario;
use impmap_app::{
    cli, commands, error, experiment, explore, io::output, kinematics, simulate::scenario, sweep, verdict,
};
use output::refuse_overwriting_inputs;
use scenario::Scenario;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// The fixed output files of `paper` and `simulate` (figures and the report aside).
const SIMULATE_OUTPUTS: &[&str] = &["timeseries.csv", "summary.json", "scenario.toml"];
/// The fixed output files of `experiment`.
const EXPERIMENT_OUTPUTS: &[&str] = &["timeseries.csv", "summary.json", "experiment.toml"];
/// The fixed output files of `replay`.
const REPLAY_OUTPUTS: &[&str] = &["commands.csv", "summary.json", "timeseries.csv"];

/// Text for the terminal with its numbers in [`human_numbers`]' form; JSON as it is (its
/// numbers are data, in their shortest round-trip form already).
fn for_people(text: String, json: bool) -> String {
    if json {
        text
    } else {
        human_numbers(&text)
    }
}

/// Prints warnings to stderr, each on its own line.
fn warn_all(warnings: Vec<String>) {
    for w in warnings {
        eprintln!("warning: {w}");
    }
}

/// Prints the preflight's warnings of a scenario, or refuses it.
fn preflight(p: &verdict::Preflight, allow_unstable: bool) -> AppResult<()> {
    for w in verdict::preflight(p, allow_unstable)? {
        eprintln!("warning: {w}");
    }
    Ok(())
}

/// Runs the command; returns its exit code (see [`verdict`]: 0, or 3 and 4 for runs whose
/// models or reference stopped: `simulate`, `paper`, `sweep`, `experiment` and `replay`).
fn dispatch(cli: Cli, started: Instant) -> AppResult<u8> {
    let quiet = cli.quiet;
    match cli.command {
        Command::Paper { out } => {
            let scn = Scenario::canonical()?;
            preflight(&scn.preflight(), false)?;
            commands::simulate("paper", &scn, &out, started, quiet)
        }
        Command::Simulate {
            file,
            out,
            allow_unstable,
        } => {
            expect_kind(&file, InputKind::Scenario)?;
            if is_urdf_scenario(&file) {
                let scn = ChainScenario::load(&file)?;
                preflight(&scn.preflight(), allow_unstable)?;
                let out = out.unwrap_or_else(|| PathBuf::from("out").join(&scn.name));
                refuse_overwriting_inputs(&out, SIMULATE_OUTPUTS, &[&file, &scn.urdf])?;
                return impmap_app::simulate::chain::simulate("simulate", &scn, &out, started, quiet);
            }
            let scn = Scenario::load(&file)?;
            preflight(&scn.preflight(), allow_unstable)?;
            let out = out.unwrap_or_else(|| PathBuf::from("out").join(&scn.name));
            let mut inputs: Vec<&std::path::Path> = vec![&file];
            if let scenario::ScenarioForce::Log { path, .. } = &scn.force {
                inputs.push(path);
            }
            refuse_overwriting_inputs(&out, SIMULATE_OUTPUTS, &inputs)?;
            commands::simulate("simulate", &scn, &out, started, quiet)
        }
        Command::Check { file, allow_unstable } => {
            match input_kind(&file) {
                InputKind::Experiment => {
                    if is_urdf_scenario(&file) {
                        let exp = experiment::chain::config::ChainExperiment::load(&file)?;
                        warn_all(verdict::controller_preflight(&exp.preflight(), allow_unstable)?);
                        print!("{}", human_numbers(&experiment::chain::check_summary(&exp)));
                        return Ok(verdict::EXIT_OK);
                    }
                    let exp = experiment::config::Experiment::load(&file)?;
                    warn_all(verdict::controller_preflight(&exp.preflight(), allow_unstable)?);
                    print!("{}", human_numbers(&check_experiment(&exp)));
                    return Ok(verdict::EXIT_OK);
                }
                InputKind::ForceLog => {
                    let log = experiment::replay::read_log(&file)?;
                    let t = log.force.times();
                    println!(
                        "OK: {}: a force log (t,Fx,Fy) of {} samples over {:.6} s, from t = {} s (last row on line {}); `impmap replay {}` feeds it through the controller, or a scenario's force.csv names it",
                        log.file,
                        t.len(),
                        t.last().copied().unwrap_or(0.0),
                        log.t0,
                        log.last_line,
                        file.display()
                    );
                    return Ok(verdict::EXIT_OK);
                }
                InputKind::Sweep => {
                    let text = sweep::check(&file, allow_unstable)?;
                    print!("{text}");
                    return Ok(verdict::EXIT_OK);
                }
                InputKind::Scenario => {}
            }
            if is_urdf_scenario(&file) {
                let scn = ChainScenario::load(&file)?;
                preflight(&scn.preflight(), allow_unstable)?;
                print!(
                    "{}",
                    human_numbers(&impmap_app::simulate::chain::check_summary(&scn))
                );
                return Ok(verdict::EXIT_OK);
            }
            let scn = Scenario::load(&file)?;
            preflight(&scn.preflight(), allow_unstable)?;
            print!("{}", human_numbers(&commands::check_summary(&scn)));
            Ok(verdict::EXIT_OK)
        }
        Command::Map(args) => {
            if args.chain.urdf.is_some() {
                print!("{}", for_people(kinematics::map(&args)?, args.json));
            } else {
                print!("{}", for_people(commands::map(&args)?, args.json));
            }
            Ok(verdict::EXIT_OK)
        }
        Command::Kinematics(args) => {
            let text = kinematics::kinematics(&args)?;
            // Full precision for copying (no rounding), but never a 300-digit number.
            print!("{}", if args.json { text } else { tidy_numbers(&text) });
            Ok(verdict::EXIT_OK)
        }
        Command::Experiment { file, out } => {
            if let Some(f) = &file {
                expect_kind(f, InputKind::Experiment)?;
            }
            if let Some(f) = file.as_ref().filter(|f| is_urdf_scenario(f)) {
                let exp = experiment::chain::config::ChainExperiment::load(f)?;
                // `experiment` has no --allow-unstable: beyond the limit is a warning here.
                warn_all(verdict::controller_preflight(&exp.preflight(), true)?);
                let out = out.unwrap_or_else(|| PathBuf::from("out").join(&exp.name));
                refuse_overwriting_inputs(&out, EXPERIMENT_OUTPUTS, &[f, &exp.urdf])?;
                let (text, code) = experiment::chain::command(&exp, &out, started, quiet)?;
                print!("{text}");
                return Ok(code);
            }
            let exp = match &file {
                Some(f) => experiment::config::Experiment::load(f)?,
                None => experiment::config::Experiment::paper()?,
            };
            warn_all(verdict::controller_preflight(&exp.preflight(), true)?);
            let out = out.unwrap_or_else(|| PathBuf::from("out").join(&exp.name));
            if let Some(f) = &file {
                refuse_overwriting_inputs(&out, EXPERIMENT_OUTPUTS, &[f])?;
            }
            let (text, code) = experiment::command(&exp, &out, started, quiet)?;
            print!("{text}");
            Ok(code)
        }
        Command::Sweep(args) => match args.action {
            Some(cli::SweepAction::Merge { dirs, out }) => sweep::merge(&dirs, out.as_deref(), quiet),
            None => {
                let Some(file) = args.file else {
                    return Err(error::AppError::Usage("impmap sweep: give a sweep file".into()));
                };
                expect_kind(&file, InputKind::Sweep)?;
                let shard = args.shard.as_deref().map(sweep::parse_shard).transpose()?;
                let name = file
                    .file_stem()
                    .map_or_else(|| "sweep".into(), |n| n.to_string_lossy().into_owned());
                let opts = sweep::Options {
                    out: args.out.unwrap_or_else(|| PathBuf::from("out").join(name)),
                    shard,
                    resume: args.resume,
                    discard_partial: args.discard_partial,
                    max_cells: args.max_cells,
                    threads: args.threads.map(usize::from),
                    quiet,
                };
                sweep::command(&file, args.allow_unstable, &opts)
            }
        },
        Command::Explore { dir, port } => {
            explore::command(dir.as_deref(), port)?;
            Ok(verdict::EXIT_OK)
        }
        Command::Replay(args) => {
            if let Some(f) = &args.scenario {
                expect_kind(f, InputKind::Experiment)?;
            }
            if let Some(f) = args.scenario.as_ref().filter(|f| is_urdf_scenario(f)) {
                return replay_urdf(&args, f, started, quiet);
            }
            let exp = match &args.scenario {
                Some(f) => experiment::config::Experiment::load(f)?,
                None => experiment::config::Experiment::paper()?,
            };
            warn_all(verdict::controller_preflight(&exp.preflight(), true)?);
            let exp = match args.plant {
                ReplayPlant::Ideal => exp.with_ideal_plant(),
                ReplayPlant::Scenario => exp,
            };
            let mode = match args.method[..] {
                [m] => replay_mode(m),
                _ => {
                    return Err(error::AppError::Usage(format!(
                        "--method {}: a planar replay runs one mode (ldmm, smm, cct or cic); several side by side need a URDF experiment (--config)",
                        method_list(&args.method)
                    )))
                }
            };
            let out = args.out.unwrap_or_else(|| {
                let stem = args
                    .log
                    .file_stem()
                    .map_or_else(|| "log".into(), |s| s.to_string_lossy().into_owned());
                PathBuf::from("out").join(format!("replay-{stem}"))
            });
            let mut inputs: Vec<&std::path::Path> = vec![&args.log];
            if let Some(f) = &args.scenario {
                inputs.push(f);
            }
            refuse_overwriting_inputs(&out, REPLAY_OUTPUTS, &inputs)?;
            let names: Vec<&str> = args.columns.split(',').map(str::trim).collect();
            let columns: [&str; 3] = match names[..] {
                [t, x, y] if !t.is_empty() && !x.is_empty() && !y.is_empty() => [t, x, y],
                _ => {
                    return Err(error::AppError::Usage(format!(
                    "--columns {}: expected three column names, time, x force and y force, e.g. `t,Fx,Fy`",
                    args.columns
                )))
                }
            };
            let (text, code) = experiment::replay::command(
                &exp,
                mode,
                &args.log,
                &out,
                experiment::replay::ReplayOptions {
                    every: args.every as usize,
                    columns,
                    quiet,
                },
                started,
            )?;
            print!("{text}");
            Ok(code)
        }
    }
}

/// The controller mode of a `--method` value.
fn replay_mode(m: ReplayMethod) -> Mode {
    match m {
        ReplayMethod::Ldmm => Mode::Joint(Method::Ldmm),
        ReplayMethod::Smm => Mode::Joint(Method::Smm),
        ReplayMethod::Cct => Mode::Joint(Method::Cct),
        ReplayMethod::Cic => Mode::Cic,
    }
}

/// `--method`'s values as given, comma-separated, for messages.
fn method_list(methods: &[ReplayMethod]) -> String {
    methods
        .iter()
        .map(|&m| experiment::chain::run::mode_label(replay_mode(m)).to_lowercase())
        .collect::<Vec<_>>()
        .join(",")
}

/// `impmap replay` with a URDF experiment: a six-axis log through its controller and arm.
fn replay_urdf(
    args: &cli::ReplayArgs,
    file: &std::path::Path,
    started: Instant,
    quiet: bool,
) -> AppResult<u8> {
    use experiment::chain::{config::ChainExperiment, replay};
    let exp = ChainExperiment::load(file)?;
    warn_all(verdict::controller_preflight(&exp.preflight(), true)?);
    let exp = match args.plant {
        ReplayPlant::Ideal => exp.with_ideal_plant(),
        ReplayPlant::Scenario => exp,
    };
    let mut modes: Vec<Mode> = Vec::with_capacity(args.method.len());
    for &m in &args.method {
        let mode = replay_mode(m);
        if modes.contains(&mode) {
            return Err(error::AppError::Usage(format!(
                "--method {}: `{}` is listed twice; give each mode once",
                method_list(&args.method),
                experiment::chain::run::mode_label(mode).to_lowercase()
            )));
        }
        modes.push(mode);
    }
    let out = args.out.clone().unwrap_or_else(|| {
        let stem = args
            .log
            .file_stem()
            .map_or_else(|| "log".into(), |s| s.to_string_lossy().into_owned());
        PathBuf::from("out").join(format!("replay-{stem}"))
    });
    refuse_overwriting_inputs(&out, REPLAY_OUTPUTS, &[&args.log, file, &exp.urdf])?;
    let names: Vec<&str> = args.columns.split(',').map(str::trim).collect();
    // The planar default `t,Fx,Fy` stands for the six-axis default here.
    let columns: [&str; 7] = if args.columns == "t,Fx,Fy" {
        replay::DEFAULT_COLUMNS
    } else {
        match <[&str; 7]>::try_from(&names[..]) {
            Ok(c) if c.iter().all(|n| !n.is_empty()) => c,
            _ => {
                return Err(error::AppError::Usage(format!(
                    "--columns {}: a URDF experiment reads a six-axis log; expected seven column names, time then Fx, Fy, Fz, Mx, My, Mz, e.g. `t,Fx,Fy,Fz,Mx,My,Mz`",
                    args.columns
                )))
            }
        }
    };
    let (text, code) = replay::command(
        &exp,
        &modes,
        &args.log,
        &out,
        replay::ReplayOptions {
            every: args.every as usize,
            columns,
            quiet,
        },
        started,
    )?;
    print!("{text}");
    Ok(code)
}

/// What `impmap check` was given.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum InputKind {
    /// A scenario (planar or URDF).
    Scenario,
    /// An experiment file (it has the experiment's `[controller]`, `[plant]` or `[operator]`).
    Experiment,
    /// A force log (CSV, not TOML, with a `t,Fx,Fy` header).
    ForceLog,
    /// A sweep file (a scenario with a `[sweep]` table).
    Sweep,
}

/// The kind of the file at `path`, from its extension and content; a file that cannot be read
/// is left to the scenario reader, whose error names it.
fn input_kind(path: &std::path::Path) -> InputKind {
    let Ok(text) = impmap_app::io::input::read_input_text(path) else {
        return InputKind::Scenario;
    };
    let is_csv = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    let header = text
        .lines()
        .find(|l| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .unwrap_or("");
    if is_csv || header.replace(' ', "").eq_ignore_ascii_case("t,fx,fy") {
        return InputKind::ForceLog;
    }
    match toml::from_str::<toml::Table>(&text) {
        Ok(t) if t.contains_key("sweep") => InputKind::Sweep,
        Ok(t)
            if ["controller", "plant", "operator"]
                .iter()
                .any(|k| t.contains_key(*k)) =>
        {
            InputKind::Experiment
        }
        _ => InputKind::Scenario,
    }
}

impl InputKind {
    /// The kind as named in messages, with its article.
    fn name(self) -> &'static str {
        match self {
            InputKind::Scenario => "a scenario file",
            InputKind::Experiment => "an experiment file",
            InputKind::ForceLog => "a force log",
            InputKind::Sweep => "a sweep file",
        }
    }
}

/// Refuses `file` when it is of another kind than `expected` (told apart as `check` does),
/// naming what it is and the command that reads it; a file that cannot be read is left to the
/// reader, whose error names it.
fn expect_kind(file: &std::path::Path, expected: InputKind) -> AppResult<()> {
    if !file.is_file() {
        return Ok(());
    }
    let found = input_kind(file);
    if found == expected {
        return Ok(());
    }
    let f = file.display();
    let (what, command) = match found {
        InputKind::Sweep => (
            "a sweep file (it has a [sweep] table)",
            format!("impmap sweep {f}"),
        ),
        InputKind::Experiment => (
            "an experiment file (it has [controller], [plant] or [operator])",
            format!("impmap experiment {f}"),
        ),
        InputKind::ForceLog => ("a force log (CSV)", format!("impmap replay {f}")),
        InputKind::Scenario => ("a scenario file", format!("impmap simulate {f}")),
    };
    Err(error::AppError::Usage(format!(
        "{f}: this is {what}, not {}; use `{command}`",
        expected.name()
    )))
}

/// What `check` says about a valid experiment file.
fn check_experiment(exp: &experiment::config::Experiment) -> String {
    let methods: Vec<&str> = exp.methods.iter().map(|m| m.label()).collect();
    format!(
        "OK: {}: experiment `{}`: the admittance controller with {} on the simulated robot, each run beside its own CIC twin, {} s, output every {} s\n",
        exp.file,
        exp.name,
        methods.join(", "),
        exp.end_time,
        exp.output_interval
    )
}

/// Whether the scenario file at `path` names a URDF robot; an unreadable file is left to the
/// planar reader, whose error names it.
fn is_urdf_scenario(path: &std::path::Path) -> bool {
    impmap_app::io::input::read_input_text(path).is_ok_and(|t| ChainScenario::is_urdf_scenario(&t))
}

fn main() -> ExitCode {
    let started = Instant::now();
    output::install_signal_cleanup();
    let cli = Cli::parse();
    match dispatch(cli, started) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!(
                "error: {}",
                impmap_app::render::text::tidy_numbers(&e.to_string())
            );
            ExitCode::from(e.exit_code())
        }
    }
}
