//! Scenario files: parsing (TOML), validation and the validated [`Scenario`].
//!
//! Parsing goes in two stages. The TOML text is first read into plain `Raw*` structs that keep
//! the byte span of every value (`toml::Spanned`) and reject unknown keys; then each value is
//! checked and converted into the core library's validated types (`PlanarArm`,
//! `CartesianGains`, `ForceSegment`, ...). Every error names the file, the 1-based line and the
//! dotted key (`gains.mass`, `force.segments[1].duration`) and says what would be valid.
//!
//! The format is documented key by key in `scenarios/paper-simulation.toml`, which is also
//! the canonical scenario embedded in the binary ([`Scenario::canonical`]).

use crate::error::{AppError, AppResult};
use crate::io::provenance::LogRecord;
use crate::io::toml_util::{
    core_reason, equilibrium, file_name, finite, gains, methods_listed, robot, two, CoreTable, Locator,
    RawEquilibrium, RawGains, RawRobot, SPair, MAX_OUTPUT_ROWS, MAX_STEPS,
};
use impmap::force::{ForceInput, ForceProfile, ForceSegment, PulseShape, SampledForce};
use impmap::integrate::Solver;
use impmap::law::DEFAULT_SINGULARITY_THRESHOLD;
use impmap::mapping::Method;
use impmap::robot::PlanarArm;
use impmap::{CartesianGains, Vector};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// The canonical scenario of spec §5, as shipped in `scenarios/paper-simulation.toml`.
pub const CANONICAL_TOML: &str = include_str!("../../../../scenarios/paper-simulation.toml");

/// File label used in messages about the embedded canonical scenario.
pub const CANONICAL_FILE: &str = "<embedded>/paper-simulation.toml";

/// Default output interval [s] when a scenario gives none (rounded to a whole number of steps).
pub const DEFAULT_OUTPUT_INTERVAL: f64 = 0.01;

pub use crate::io::toml_util::RobotKind;

/// The external force of a scenario, in base-frame task coordinates [N].
#[derive(Debug, Clone, PartialEq)]
pub enum ScenarioForce {
    /// A sum of analytic pulses.
    Segments(ForceProfile<2>),
    /// A recorded log, linearly interpolated (zero outside its time range).
    Log {
        /// The CSV file it was read from (resolved against the scenario's folder).
        path: PathBuf,
        /// The samples.
        samples: SampledForce<2>,
        /// The file's size, line count and SHA-256, for the summary's provenance.
        record: LogRecord,
    },
}

impl ScenarioForce {
    /// Time windows `[start, end]` [s] over which error maxima are kept separately: one per
    /// pulse, or the whole run `[0, end_time]` for a log.
    #[must_use]
    pub fn windows(&self, end_time: f64) -> Vec<(f64, f64)> {
        match self {
            ScenarioForce::Segments(p) => p.segments().iter().map(|s| (s.start(), s.end())).collect(),
            ScenarioForce::Log { .. } => vec![(0.0, end_time)],
        }
    }
}

impl ForceInput<2> for ScenarioForce {
    fn force(&self, t: f64) -> Vector<2> {
        match self {
            ScenarioForce::Segments(p) => p.force(t),
            ScenarioForce::Log { samples, .. } => samples.force(t),
        }
    }
}

/// A validated scenario: everything a run needs, in SI units (angles in radians).
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Scenario name (the file's `name`, else the file stem).
    pub name: String,
    /// Free-text description (may be empty).
    pub description: String,
    /// Where it came from, as shown in messages (a path, or [`CANONICAL_FILE`]).
    pub file: String,
    /// The TOML text it was parsed from.
    pub toml: String,
    /// Robot kind.
    pub robot_kind: RobotKind,
    /// The robot.
    pub robot: PlanarArm<2>,
    /// Equilibrium (initial) joint positions `θ₀` [rad].
    pub equilibrium: Vector<2>,
    /// Validated Cartesian gains `(M_x, D_x, K_x)`.
    pub gains: CartesianGains<2>,
    /// External force.
    pub force: ScenarioForce,
    /// Fixed-step solver.
    pub solver: Solver,
    /// Step size `h` [s].
    pub step: f64,
    /// End time [s] (`steps · h`, see [`Scenario::steps`]).
    pub end_time: f64,
    /// Output interval [s], a whole multiple of `h` (see [`Scenario::output_stride`]).
    pub output_interval: f64,
    /// Joint models run beside the CIC reference, in file order.
    pub methods: Vec<Method>,
    /// Singularity threshold of the joint models (dimensionless).
    pub singularity_threshold: f64,
    /// 1-based line of `simulation.step`, for the stability preflight's messages.
    pub step_line: usize,
    /// 1-based line of each force pulse's `duration` (empty for a force log).
    pub pulse_lines: Vec<usize>,
}

impl Scenario {
    /// What the stability and pulse preflight needs ([`crate::verdict::preflight`]).
    #[must_use]
    pub fn preflight(&self) -> crate::verdict::Preflight<'_> {
        let (pulses, log_interval) = match &self.force {
            ScenarioForce::Segments(p) => (
                p.segments()
                    .iter()
                    .zip(&self.pulse_lines)
                    .enumerate()
                    .map(|(i, (seg, &line))| (i, line, seg.end() - seg.start()))
                    .collect(),
                None,
            ),
            ScenarioForce::Log { samples, .. } => (
                Vec::new(),
                samples.times().windows(2).map(|w| w[1] - w[0]).reduce(f64::min),
            ),
        };
        crate::verdict::Preflight {
            file: &self.file,
            step_line: self.step_line,
            solver: self.solver,
            step: self.step,
            steps: self.steps(),
            stability: impmap::integrate::stability::check(self.solver, self.step, &self.gains),
            pulses,
            log_interval,
        }
    }

    /// The canonical scenario embedded in the binary.
    ///
    /// # Errors
    /// Only if the embedded file were invalid (a build defect); see [`Scenario::parse`].
    pub fn canonical() -> AppResult<Self> {
        Self::parse(CANONICAL_TOML, CANONICAL_FILE, None)
    }

    /// Reads and validates the scenario file at `path`; a force CSV is resolved against the
    /// file's folder.
    ///
    /// # Errors
    /// [`AppError::Io`] when the file cannot be read; see [`Scenario::parse`].
    pub fn load(path: &Path) -> AppResult<Self> {
        crate::io::toml_util::load_named(path, Self::parse, |s| &mut s.name)
    }

    /// Parses and validates scenario text `src`; `file` labels messages, `base_dir` resolves a
    /// relative force CSV path (the current folder when `None`).
    ///
    /// # Errors
    /// [`AppError::Scenario`] naming file, line and key; [`AppError::Csv`] for a malformed
    /// force log; [`AppError::Io`] when the force log cannot be read.
    pub fn parse(src: &str, file: &str, base_dir: Option<&Path>) -> AppResult<Self> {
        let loc = Locator { src, file };
        let raw: Raw = toml::from_str(src).map_err(|e| loc.toml_error(&e))?;
        build(&loc, raw, base_dir)
    }

    /// Number of integration steps, `round(end_time / h)`.
    #[must_use]
    pub fn steps(&self) -> u64 {
        (self.end_time / self.step).round() as u64
    }

    /// Steps between two output samples, `round(output_interval / h)` (≥ 1).
    #[must_use]
    pub fn output_stride(&self) -> u64 {
        ((self.output_interval / self.step).round() as u64).max(1)
    }

    /// The force's error windows (see [`ScenarioForce::windows`]).
    #[must_use]
    pub fn windows(&self) -> Vec<(f64, f64)> {
        self.force.windows(self.end_time)
    }
}

// ---------------------------------------------------------------------------------------------
// Raw (spanned) form

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    name: Option<Spanned<String>>,
    description: Option<String>,
    robot: RawRobot,
    equilibrium: RawEquilibrium,
    gains: RawGains,
    force: RawForce,
    simulation: RawSimulation,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawForce {
    segments: Option<Vec<RawSegment>>,
    csv: Option<Spanned<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSegment {
    shape: Spanned<String>,
    start: Spanned<f64>,
    duration: Spanned<f64>,
    amplitude: Spanned<f64>,
    direction: SPair,
    rise: Option<Spanned<f64>>,
}

/// `[simulation]`: solver, step, end time, output interval, methods and threshold; shared by
/// the planar and the URDF scenarios.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSimulation {
    solver: Option<Spanned<Solver>>,
    pub(crate) step: Spanned<f64>,
    end_time: Spanned<f64>,
    output_interval: Option<Spanned<f64>>,
    methods: Option<Spanned<Vec<Spanned<Method>>>>,
    singularity_threshold: Option<Spanned<f64>>,
}

// ---------------------------------------------------------------------------------------------
// Validation

fn build(loc: &Locator, raw: Raw, base_dir: Option<&Path>) -> AppResult<Scenario> {
    let name = file_name(loc, &raw.name, "paper-simulation")?;

    let (robot_kind, robot) = build_robot(loc, &raw.robot)?;
    let gains = gains(loc, &raw.gains)?;
    let SimulationParts {
        solver,
        step,
        end_time,
        output_interval,
        methods,
        singularity_threshold: threshold,
    } = build_simulation(loc, &raw.simulation)?;
    let equilibrium = equilibrium(loc, &raw.equilibrium, &robot, threshold)?;
    let force = build_force(loc, &raw.force, base_dir, end_time)?;

    Ok(Scenario {
        name,
        description: raw.description.unwrap_or_default(),
        file: loc.file.to_string(),
        toml: loc.src.to_string(),
        robot_kind,
        robot,
        equilibrium,
        gains,
        force,
        solver,
        step,
        end_time,
        output_interval,
        methods,
        singularity_threshold: threshold,
        step_line: loc.line(raw.simulation.step.span().start),
        pulse_lines: raw
            .force
            .segments
            .as_ref()
            .map(|segs| segs.iter().map(|s| loc.line(s.duration.span().start)).collect())
            .unwrap_or_default(),
    })
}

fn build_robot(loc: &Locator, r: &RawRobot) -> AppResult<(RobotKind, PlanarArm<2>)> {
    match robot(loc, r)? {
        (RobotKind::FumScara, _) => Ok((RobotKind::FumScara, PlanarArm::fum_scara())),
        (kind, ls) => {
            let span = r
                .link_lengths
                .as_ref()
                .map_or_else(|| r.kind.span(), Spanned::span);
            let arm = PlanarArm::new(ls).map_err(|e| loc.err(span, "robot.link_lengths", core_reason(&e)))?;
            Ok((kind, arm))
        }
    }
}

/// The force of `[force]`; every pulse's window must overlap the run `[0, end_time]` [s].
fn build_force(
    loc: &Locator,
    f: &RawForce,
    base_dir: Option<&Path>,
    end_time: f64,
) -> AppResult<ScenarioForce> {
    match (&f.segments, &f.csv) {
        (Some(_), Some(c)) => Err(loc.err(
            c.span(),
            "force.csv",
            "give either [[force.segments]] or force.csv, not both",
        )),
        (None, None) => Err(loc.table_err(
            "force",
            "needs either [[force.segments]] tables (analytic pulses) or csv = \"file.csv\" (a force log with columns t,Fx,Fy)",
        )),
        (Some(segs), None) => {
            let mut out = Vec::with_capacity(segs.len());
            for (i, s) in segs.iter().enumerate() {
                let seg = build_segment(loc, s, i)?;
                if !(seg.end() > 0.0 && seg.start() < end_time) {
                    return Err(loc.err(
                        s.start.span(),
                        &format!("force.segments[{i}].start"),
                        format!(
                            "the window [{}, {}] s lies outside the run [0, {end_time}] s, so this pulse never acts; move it into the run or remove it",
                            seg.start(),
                            seg.end()
                        ),
                    ));
                }
                out.push(seg);
            }
            Ok(ScenarioForce::Segments(ForceProfile::new(out)))
        }
        (None, Some(c)) => {
            let rel = Path::new(c.get_ref());
            if c.get_ref().trim().is_empty() {
                return Err(loc.err(c.span(), "force.csv", "must name a CSV file with columns t,Fx,Fy"));
            }
            let path = match base_dir {
                Some(d) if rel.is_relative() => d.join(rel),
                _ => rel.to_path_buf(),
            };
            let text = crate::io::input::read_input_text(&path).map_err(|e| {
                let why = match e {
                    AppError::Io { source, .. } => format!("cannot read {}: {source}", path.display()),
                    e => e.to_string(),
                };
                loc.err(
                    c.span(),
                    "force.csv",
                    format!("{why}; the path is relative to the scenario file"),
                )
            })?;
            let samples = read_force_csv(&text, &path.display().to_string())?;
            let record = LogRecord::of(&path.display().to_string(), text.as_bytes());
            Ok(ScenarioForce::Log {
                path,
                samples,
                record,
            })
        }
    }
}

fn build_segment(loc: &Locator, s: &RawSegment, i: usize) -> AppResult<ForceSegment<2>> {
    let key = |k: &str| format!("force.segments[{i}].{k}");
    let shape = pulse_shape(loc, &s.shape, &s.rise, i)?;
    // The values are the core's to check (`ForceSegment::new`); its paths name the keys.
    let (start, duration, amplitude) = (*s.start.get_ref(), *s.duration.get_ref(), *s.amplitude.get_ref());
    let d = two(
        loc,
        &s.direction,
        &key("direction"),
        "a non-zero direction [ux, uy]",
    )?;
    let table = format!("force.segments[{i}]");
    ForceSegment::new(shape, start, duration, amplitude, Vector::<2>::new(d[0], d[1]))
        .map_err(|e| loc.core_err(&e, &CoreTable::at(&table)))
}

/// The pulse shape of segment `i` (`shape`, and `rise` for a trapezoid), checked.
pub(crate) fn pulse_shape(
    loc: &Locator,
    shape: &Spanned<String>,
    rise: &Option<Spanned<f64>>,
    i: usize,
) -> AppResult<PulseShape> {
    let key = |k: &str| format!("force.segments[{i}].{k}");
    Ok(match (shape.get_ref().as_str(), rise) {
        ("sin2", None) => PulseShape::Sin2,
        ("constant", None) => PulseShape::Constant,
        ("ramp", None) => PulseShape::Ramp,
        // The core checks the rise time against the duration (`ForceSegment::new`).
        ("trapezoid", Some(r)) => PulseShape::Trapezoid { rise: *r.get_ref() },
        ("trapezoid", None) => {
            return Err(loc.err(
                shape.span(),
                &key("rise"),
                "shape \"trapezoid\" needs rise = <seconds>, with 0 < rise <= duration / 2",
            ))
        }
        ("sin2" | "constant" | "ramp", Some(r)) => {
            return Err(loc.err(
                r.span(),
                &key("rise"),
                "only shape \"trapezoid\" takes a rise time",
            ))
        }
        (other, _) => {
            return Err(loc.err(
                shape.span(),
                &key("shape"),
                format!(
                    "unknown shape `{other}`; valid shapes: \"sin2\", \"constant\", \"ramp\", \"trapezoid\""
                ),
            ))
        }
    })
}

/// `v` rounded to 12 significant digits (`3 × 1e-4` reads `0.0003`, not
/// `0.00030000000000000003`), for suggested values in messages.
pub(crate) fn tidy(v: f64) -> f64 {
    format!("{v:.11e}").parse().unwrap_or(v)
}

/// The checked `[simulation]` table, shared by the planar and URDF scenarios.
#[derive(Debug, Clone)]
pub(crate) struct SimulationParts {
    /// The fixed-step solver (default ode3).
    pub solver: Solver,
    /// The step `h` \[s\], `0 < h ≤ end_time`.
    pub step: f64,
    /// The run's end time \[s\], `> 0`.
    pub end_time: f64,
    /// The interval between `timeseries.csv` rows \[s\], a whole multiple of `step`.
    pub output_interval: f64,
    /// The joint methods run beside CIC, in the file's order.
    pub methods: Vec<Method>,
    /// The singularity measure below which a model stops.
    pub singularity_threshold: f64,
}

/// The checked `[simulation]` table.
pub(crate) fn build_simulation(loc: &Locator, s: &RawSimulation) -> AppResult<SimulationParts> {
    let solver = s.solver.as_ref().map_or(Solver::Ode3, |s| *s.get_ref());
    let end_time = finite(loc, &s.end_time, "simulation.end_time", "an end time [s] > 0")?;
    if end_time <= 0.0 {
        return Err(loc.err(
            s.end_time.span(),
            "simulation.end_time",
            format!("{end_time} is not > 0; expected an end time [s] > 0"),
        ));
    }
    let step = finite(loc, &s.step, "simulation.step", "a step size [s] > 0")?;
    if step <= 0.0 {
        return Err(loc.err(
            s.step.span(),
            "simulation.step",
            format!("{step} is not > 0; expected a step size h [s] with 0 < h <= end_time"),
        ));
    }
    if step > end_time {
        return Err(loc.err(
            s.step.span(),
            "simulation.step",
            format!("h = {step} s is larger than end_time = {end_time} s; expected 0 < h <= end_time"),
        ));
    }
    if end_time / step > MAX_STEPS {
        return Err(loc.err(
            s.step.span(),
            "simulation.step",
            format!(
                "end_time / h = {:.3e} steps is too many; at most {MAX_STEPS:.0e} steps",
                end_time / step
            ),
        ));
    }
    let output_interval = match &s.output_interval {
        None => (DEFAULT_OUTPUT_INTERVAL / step).round().max(1.0) * step,
        Some(v) => {
            let dt = finite(
                loc,
                v,
                "simulation.output_interval",
                "an output interval [s] >= h",
            )?;
            if dt <= 0.0 {
                return Err(loc.err(
                    v.span(),
                    "simulation.output_interval",
                    format!(
                        "{dt} is not > 0; expected an interval [s] that is a whole multiple of h = {step} s"
                    ),
                ));
            }
            if dt < step * (1.0 - 1e-9) {
                return Err(loc.err(
                    v.span(),
                    "simulation.output_interval",
                    format!("{dt} s is smaller than the step h = {step} s; expected a whole multiple of h"),
                ));
            }
            let k = (dt / step).round();
            if (k * step - dt).abs() > 1e-6 * dt {
                return Err(loc.err(
                    v.span(),
                    "simulation.output_interval",
                    format!(
                        "{dt:?} s is not a whole multiple of the step h = {step:?} s; try {:?}",
                        // The nearest multiple that also keeps timeseries.csv within its cap.
                        tidy(
                            (k.max(1.0)
                                .max(((end_time / step).round() / (MAX_OUTPUT_ROWS - 1.0)).ceil())
                                * step)
                                .min((end_time / step).round() * step)
                        )
                    ),
                ));
            }
            if dt > end_time * (1.0 + 1e-9) {
                return Err(loc.err(
                    v.span(),
                    "simulation.output_interval",
                    format!(
                        "{dt} s is longer than the run (end_time = {end_time} s), so only t = 0 would be written; expected an interval <= end_time"
                    ),
                ));
            }
            dt
        }
    };
    let rows = ((end_time / step).round() / (output_interval / step).round().max(1.0)).floor() + 1.0;
    if rows > MAX_OUTPUT_ROWS {
        let span = s
            .output_interval
            .as_ref()
            .map_or_else(|| s.end_time.span(), Spanned::span);
        return Err(loc.err(
            span,
            "simulation.output_interval",
            format!(
                "an output every {output_interval:?} s over {end_time:?} s is {rows:.3e} rows of timeseries.csv; at most {MAX_OUTPUT_ROWS:.0e}: choose output_interval >= {:?} s",
                // A whole multiple of h, so the suggestion is itself valid.
                tidy(((end_time / step).round() / (MAX_OUTPUT_ROWS - 1.0)).ceil() * step)
            ),
        ));
    }
    let methods = methods_listed(
        loc,
        &s.methods,
        "simulation.methods",
        "CIC always runs as the reference",
    )?;
    let threshold = match &s.singularity_threshold {
        None => DEFAULT_SINGULARITY_THRESHOLD,
        Some(v) => {
            let th = finite(loc, v, "simulation.singularity_threshold", "a number in [0, 1)")?;
            if !(0.0..1.0).contains(&th) {
                return Err(loc.err(
                    v.span(),
                    "simulation.singularity_threshold",
                    format!("{th} is outside [0, 1); the measure |sin θ2| lies in [0, 1]"),
                ));
            }
            th
        }
    };
    let steps = (end_time / step).round() * step;
    Ok(SimulationParts {
        solver,
        step,
        end_time: steps,
        output_interval,
        methods,
        singularity_threshold: threshold,
    })
}

/// Reads a force log: a header naming at least the columns `t`, `Fx` and `Fy` (in any order,
/// any case; a six-axis log `t,Fx,Fy,Fz,Mx,My,Mz` or any other extra columns are ignored),
/// then rows of time [s] and force [N]; times strictly increasing, every used value finite.
/// `#` starts a comment line.
///
/// # Errors
/// [`AppError::Csv`] naming `file` and the 1-based line of the first malformed row.
pub fn read_force_csv(text: &str, file: &str) -> AppResult<SampledForce<2>> {
    read_force_rows(text, file).map(|(samples, _)| samples)
}

/// [`read_force_csv`], also returning the 1-based line of the last data row (where an error
/// about the log as a whole, e.g. that it is too short, points).
///
/// # Errors
/// As [`read_force_csv`].
pub fn read_force_rows(text: &str, file: &str) -> AppResult<(SampledForce<2>, usize)> {
    read_force_columns(text, file, &DEFAULT_LOG_COLUMNS, ForceGaps::Refuse)
}

/// The columns a force log is read from by default: time, then the force along x and y.
pub const DEFAULT_LOG_COLUMNS: [&str; 3] = ["t", "Fx", "Fy"];

/// What a force log reader does with a non-finite force cell (`NaN`, `inf`); a non-finite
/// time is always refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ForceGaps {
    /// Refuse it, naming its line: a scenario's force drives every model and must be finite.
    Refuse,
    /// Keep it: a replay feeds it to the admittance controller, which holds its command on a
    /// non-finite wrench and counts the held cycles.
    Keep,
}

/// [`read_force_rows`] with the columns to read named: `columns = [time, x force, y force]`,
/// matched case-insensitively against the header (`replay --columns t,Fy,Fz` takes the y and z
/// forces of a six-axis log as the planar x and y). Every other column is ignored (its cells
/// are not read).
///
/// # Errors
/// As [`read_force_csv`]; a named column that is missing from the header, or named twice,
/// is an error on line 1.
pub fn read_force_columns(
    text: &str,
    file: &str,
    columns: &[&str; 3],
    gaps: ForceGaps,
) -> AppResult<(SampledForce<2>, usize)> {
    read_sampled_columns(
        text,
        file,
        columns,
        gaps,
        "time [s], force [N] along x and y; other columns, such as a six-axis log's Fz,Mx,My,Mz, are ignored",
    )
}

/// [`read_force_columns`] for `D` force components: `columns` names the time column, then
/// the `D` components in order (matched case-insensitively); `what` says in messages what
/// they are. Every other column is ignored.
///
/// # Errors
/// As [`read_force_columns`]; [`AppError::Usage`] when `columns` does not hold `D + 1` names.
pub fn read_sampled_columns<const D: usize>(
    text: &str,
    file: &str,
    columns: &[&str],
    gaps: ForceGaps,
    what: &str,
) -> AppResult<(SampledForce<D>, usize)> {
    if columns.len() != D + 1 || D > 7 {
        return Err(AppError::Usage(format!(
            "{} column names given; expected {} (time, then {D} components)",
            columns.len(),
            D + 1
        )));
    }
    let csv_err = |line: u64, message: String| AppError::Csv {
        file: file.to_string(),
        line: line as usize,
        message,
    };
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let header_line = rdr.position().line();
    let headers = rdr
        .headers()
        .map_err(|e| csv_err(header_line, format!("cannot read the header: {e}")))?
        .clone();
    let names: Vec<String> = headers.iter().map(str::to_ascii_lowercase).collect();
    let mut index = vec![0usize; columns.len()];
    for (slot, want) in index.iter_mut().zip(columns) {
        let found: Vec<usize> = (0..names.len())
            .filter(|&k| names[k] == want.to_ascii_lowercase())
            .collect();
        match found[..] {
            [k] => *slot = k,
            _ => {
                let which = if found.is_empty() {
                    "has no"
                } else {
                    "has more than one"
                };
                return Err(csv_err(
                    1,
                    format!(
                        "header is `{}`, which {which} column `{want}`; expected `{}` ({what})",
                        headers.iter().collect::<Vec<_>>().join(","),
                        columns.join(","),
                    ),
                ));
            }
        }
    }
    if (0..index.len()).any(|a| (a + 1..index.len()).any(|b| index[a] == index[b])) {
        return Err(csv_err(
            1,
            format!(
                "columns `{}` name the same column twice; name {} different columns",
                columns.join(","),
                if columns.len() == 3 {
                    "three".to_string()
                } else {
                    columns.len().to_string()
                }
            ),
        ));
    }
    let mut t = Vec::new();
    let mut f = Vec::new();
    let mut last_line = 1;
    // Newlines in `text[..counted]`, counted as the reader moves on.
    let (mut newlines, mut counted) = (0_u64, 0_usize);
    let mut record = csv::StringRecord::new();
    loop {
        // The reader counts lines without the `#` comment lines it skips, and a record's own
        // position is where the reader stood before those comments; the line of a row is that
        // of the last byte the reader consumed for it.
        let result = rdr.read_record(&mut record);
        let end = (rdr.position().byte() as usize).min(text.len()).saturating_sub(1);
        newlines += bytecount_newlines(&text.as_bytes()[counted.min(end)..end]);
        counted = counted.max(end);
        let line = newlines + 1;
        match result {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => {
                let message = match e.kind() {
                    csv::ErrorKind::UnequalLengths { len, .. } => {
                        format!(
                            "row has {len} fields; expected {} ({})",
                            names.len(),
                            headers.iter().collect::<Vec<_>>().join(",")
                        )
                    }
                    _ => format!("malformed row: {e}"),
                };
                return Err(csv_err(line, message));
            }
        }
        let mut vals = [0.0; 8];
        for ((v, col), &k) in vals.iter_mut().zip(columns).zip(&index) {
            let cell = record.get(k).unwrap_or("");
            *v = match cell.parse::<f64>() {
                Ok(x) if x.is_finite() => x,
                // A force (not the time) the reader keeps non-finite.
                Ok(x) if gaps == ForceGaps::Keep && col != &columns[0] => x,
                Ok(x) => {
                    return Err(csv_err(
                        line,
                        format!("{col} = {x} is not finite; expected a finite number"),
                    ))
                }
                Err(_) => {
                    return Err(csv_err(
                        line,
                        format!("{col} = `{cell}` is not a number; expected a finite number"),
                    ))
                }
            };
        }
        if let Some(&prev) = t.last() {
            if vals[0] <= prev {
                return Err(csv_err(
                    line,
                    format!(
                        "time {} does not increase (previous row: {prev}); times must be strictly increasing",
                        vals[0]
                    ),
                ));
            }
        }
        t.push(vals[0]);
        f.push(Vector::<D>::from_fn(|i, _| vals[i + 1]));
        last_line = line;
    }
    if t.is_empty() {
        return Err(csv_err(
            1,
            format!("the log has no rows; expected rows of {}", columns.join(",")),
        ));
    }
    let samples = match gaps {
        ForceGaps::Refuse => SampledForce::new(t, f),
        ForceGaps::Keep => SampledForce::with_gaps(t, f),
    }
    .map_err(|e| csv_err(last_line, core_reason(&e)))?;
    Ok((samples, last_line as usize))
}

/// Number of `\n` bytes in `bytes`.
fn bytecount_newlines(bytes: &[u8]) -> u64 {
    bytes.iter().filter(|&&b| b == b'\n').count() as u64
}

#[cfg(test)]
mod tests {
    use super::*;
    use impmap::Matrix;

    const MINIMAL: &str = r#"
name = "unit"
[robot]
kind = "fum-scara"
[equilibrium]
unit = "deg"
joints = [0, 90]
[gains]
mass = [10, 10]
damping = [100, 100]
stiffness = [100, 100]
[force]
[[force.segments]]
shape = "sin2"
start = 0
duration = 5
amplitude = 20
direction = [0, -1]
[simulation]
solver = "ode3"
step = 1e-4
end_time = 20
"#;

    fn parse(src: &str) -> AppResult<Scenario> {
        Scenario::parse(src, "unit.toml", None)
    }

    fn scenario_err(src: &str) -> (usize, String, String) {
        match parse(src) {
            Err(AppError::Scenario {
                line, key, message, ..
            }) => (line, key, message),
            other => panic!("expected a scenario error, got {other:?}"),
        }
    }

    #[test]
    fn canonical_scenario_matches_the_spec() {
        let s = Scenario::canonical().expect("the embedded scenario is valid");
        assert_eq!(s.name, "paper-simulation");
        assert_eq!(s.robot.link_lengths(), &[0.4, 0.3]);
        assert_eq!(s.equilibrium, Vector::<2>::new(0.0, std::f64::consts::FRAC_PI_2));
        assert_eq!(*s.gains.mass(), Matrix::<2, 2>::from_diagonal_element(10.0));
        assert_eq!(*s.gains.damping(), Matrix::<2, 2>::from_diagonal_element(100.0));
        assert_eq!(*s.gains.stiffness(), Matrix::<2, 2>::from_diagonal_element(100.0));
        assert_eq!(s.solver, Solver::Ode3);
        assert_eq!(s.step, 1e-4);
        assert_eq!(s.steps(), 200_000);
        assert_eq!(s.methods, Method::ALL.to_vec());
        assert_eq!(s.windows(), vec![(0.0, 5.0), (10.0, 15.0)]);
        // The profile equals the core library's canonical one at a few times.
        let reference = ForceProfile::canonical();
        for t in [0.0, 1.3, 2.5, 7.0, 12.5, 14.9, 19.0] {
            assert!((s.force.force(t) - reference.force(t)).norm() < 1e-12, "t = {t}");
        }
    }

    #[test]
    fn diagonal_shorthand_equals_full_matrix() {
        let full = MINIMAL.replace("mass = [10, 10]", "mass = [[10, 0], [0, 10.0]]");
        let a = parse(MINIMAL).unwrap();
        let b = parse(&full).unwrap();
        assert_eq!(a.gains.mass(), b.gains.mass());
        let off = MINIMAL.replace("stiffness = [100, 100]", "stiffness = [[100, 20], [20, 50]]");
        let c = parse(&off).unwrap();
        assert_eq!(*c.gains.stiffness(), Matrix::<2, 2>::new(100.0, 20.0, 20.0, 50.0));
    }

    #[test]
    fn degrees_and_radians_agree() {
        let rad = MINIMAL.replace("unit = \"deg\"", "unit = \"rad\"").replace(
            "joints = [0, 90]",
            "joints = [0.5235987755982988, 1.5707963267948966]",
        );
        let deg = MINIMAL.replace("joints = [0, 90]", "joints = [30, 90]");
        let a = parse(&rad).unwrap();
        let b = parse(&deg).unwrap();
        assert!((a.equilibrium - b.equilibrium).norm() < 1e-15);
        assert!((b.equilibrium[0] - std::f64::consts::PI / 6.0).abs() < 1e-15);
    }

    #[test]
    fn defaults_apply() {
        let s = parse(MINIMAL).unwrap();
        assert_eq!(s.singularity_threshold, DEFAULT_SINGULARITY_THRESHOLD);
        assert_eq!(s.output_stride(), 100);
        assert_eq!(s.methods.len(), 3);
    }

    #[test]
    fn planar_2r_takes_link_lengths() {
        let src = MINIMAL.replace(
            "kind = \"fum-scara\"",
            "kind = \"planar-2r\"\nlink_lengths = [0.5, 0.25]",
        );
        let s = parse(&src).unwrap();
        assert_eq!(s.robot.link_lengths(), &[0.5, 0.25]);
    }

    #[test]
    fn planar_takes_two_link_lengths_and_refuses_other_counts() {
        let with = |ls: &str| {
            MINIMAL.replace(
                "kind = \"fum-scara\"",
                &format!("kind = \"planar\"\nlink_lengths = {ls}"),
            )
        };
        let s = parse(&with("[0.5, 0.25]")).unwrap();
        assert_eq!(s.robot_kind, RobotKind::Planar);
        assert_eq!(s.robot.link_lengths(), &[0.5, 0.25]);
        let line = MINIMAL.lines().position(|l| l.starts_with("kind")).unwrap() + 2;
        for (ls, what) in [
            ("[0.5]", "under-actuated"),
            ("[0.4, 0.3, 0.1]", "null-space gains"),
            ("[0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]", "null-space gains"),
            ("[0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]", "1 to 7"),
        ] {
            let (l, key, msg) = scenario_err(&with(ls));
            assert_eq!((l, key.as_str()), (line, "robot.link_lengths"), "{ls}");
            assert!(msg.contains(what), "{ls}: {msg}");
        }
    }

    #[test]
    fn errors_name_line_and_key() {
        let bad = MINIMAL.replace("mass = [10, 10]", "mass = [10, -1]");
        let (line, key, msg) = scenario_err(&bad);
        let expected = MINIMAL.lines().position(|l| l.starts_with("mass")).unwrap() + 1;
        assert_eq!((line, key.as_str()), (expected, "gains.mass"));
        assert!(msg.contains("positive definite"), "{msg}");

        let bad = MINIMAL.replace("duration = 5", "duration = 5\ncolour = 3");
        let (line, key, _) = scenario_err(&bad);
        let expected = bad.lines().position(|l| l.starts_with("colour")).unwrap() + 1;
        assert_eq!((line, key.as_str()), (expected, "force.segments[0].colour"));
    }

    #[test]
    fn second_segment_is_indexed() {
        let bad = format!(
            "{MINIMAL}\n[[force.segments]]\nshape = \"sin2\"\nstart = 10\nduration = -1\namplitude = 1\ndirection = [1, 0]\n"
        );
        // The [simulation] table precedes the second segment here; that is valid TOML.
        let (line, key, _) = scenario_err(&bad);
        assert_eq!(key, "force.segments[1].duration");
        assert_eq!(line, bad.lines().position(|l| l == "duration = -1").unwrap() + 1);
    }

    #[test]
    fn force_csv_rows_are_checked() {
        let ok = read_force_csv("t,Fx,Fy\n0,0,0\n1,2,-2\n", "f.csv").unwrap();
        assert!((ok.force(0.5) - Vector::<2>::new(1.0, -1.0)).norm() < 1e-15);
        for (text, line) in [
            ("t,Fx,Fy\n0,0,0\n1,x,0\n", 3),
            ("t,Fx,Fy\n0,0,0\n1,0\n", 3),
            ("t,Fx,Fy\n0,0,0\n1,0,0\n1,0,0\n", 4),
            ("t,Fx,Fy\n0,0,0\n1,nan,0\n", 3),
            ("time,a,b\n0,0,0\n", 1),
        ] {
            match read_force_csv(text, "f.csv") {
                Err(AppError::Csv { line: l, .. }) => assert_eq!(l, line, "{text:?}"),
                other => panic!("{text:?}: {other:?}"),
            }
        }
    }
}
