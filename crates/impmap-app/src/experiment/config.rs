//! Experiment files: parsing (TOML), validation and the validated [`Experiment`].
//!
//! As for simulation scenarios, the TOML text is first read into `Raw*` structs that keep the
//! byte span of every value (`toml::Spanned`) and reject unknown keys, then every value is
//! checked and turned into the core library's validated types (`CartesianGains`,
//! `PlantParams`, `PositionController`, `SensorConfig`, `Controller` configurations). Every
//! error names the file, the 1-based line and the dotted key (`plant.link_masses`,
//! `plant.control_period`) and says what would be valid; nothing is run or written before the
//! whole file is valid.
//!
//! The format is documented key by key in `scenarios/paper-experiment.toml`, which is also the
//! experiment embedded in the binary ([`Experiment::paper`]).

// `!(x > t)` is deliberate: it is true for NaN, which must count as failing.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::error::{AppError, AppResult};
use crate::io::toml_util::{
    core_message, core_reason, equilibrium, file_name, finite, gains, methods_listed, non_negative, pair,
    pair_with, positive, robot, two, vec2, CoreTable, Locator, RawEquilibrium, RawGains, RawRobot, SPair,
    MAX_OUTPUT_ROWS, MAX_STEPS,
};
use impmap::control::{
    Controller, ControllerConfig, Limits, Mode, SensorConfig, DEFAULT_SINGULARITY_WARNING,
};
use impmap::integrate::Solver;
use impmap::law::DEFAULT_SINGULARITY_THRESHOLD;
use impmap::mapping::Method;
use impmap::plant::{
    JointDrive, LinkInertia, PlantKind, PlantParams, PositionController, PositionControllerConfig,
    PositionGains, PositionLaw, SimTiming,
};
use impmap::robot::PlanarArm;
use impmap::{CartesianGains, Matrix, Vector};
use impmap_sim::operator::{HandParams, SensorParams};
use serde::Deserialize;
use std::path::Path;
use toml::Spanned;

/// The paper's hardware experiment (spec §5), as shipped in `scenarios/paper-experiment.toml`.
pub const PAPER_TOML: &str = include_str!("../../../../scenarios/paper-experiment.toml");

/// File label used in messages about the embedded experiment.
pub const PAPER_FILE: &str = "<embedded>/paper-experiment.toml";

/// Most control cycles of one run. Every cycle of every run is kept at full rate (about
/// 270 B per cycle and run, with the impedance history) for the statistics and figures, so
/// 1e7 cycles of three runs already take about 8 GB.
pub const MAX_CYCLES: f64 = 1e7;

/// The admittance controller's settings shared by every run (everything of a
/// [`ControllerConfig`] but the mode).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerSettings {
    /// Solver of one control cycle.
    pub solver: Solver,
    /// Solver steps per cycle, `≥ 1`.
    pub substeps: usize,
    /// Force processing (bias, low-pass, dead-band, axis selection, range).
    pub sensor: SensorConfig<2>,
    /// Joint command limits.
    pub limits: Limits<2>,
    /// Singularity stop threshold (dimensionless).
    pub singularity_threshold: f64,
    /// Singularity warning threshold (dimensionless).
    pub singularity_warning: f64,
}

/// The simulated robot: plant, joint position controller and rates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantSettings {
    /// Dynamic plant or ideal position servo.
    pub kind: PlantKind,
    /// The plant model.
    pub params: PlantParams,
    /// The position controller's own model of the plant (`params` with link masses, link
    /// inertias and armatures scaled by `plant.position_controller.model_mass_scale`).
    pub model: PlantParams,
    /// Law and gains of the joint position controller.
    pub position: PositionControllerConfig,
    /// Plant step, control period and plant solver.
    pub timing: SimTiming,
    /// Plant steps per control period.
    pub steps_per_period: usize,
}

/// A validated experiment: everything a run needs, in SI units (angles in radians).
#[derive(Debug, Clone)]
pub struct Experiment {
    /// Name (the file's `name`, else the file stem).
    pub name: String,
    /// Free-text description (may be empty).
    pub description: String,
    /// Where it came from, as shown in messages.
    pub file: String,
    /// The TOML text it was parsed from.
    pub toml: String,
    /// Kinematics of the arm (the plant's link lengths).
    pub robot: PlanarArm<2>,
    /// Equilibrium joint positions `θ₀` [rad]; the arm starts there at rest.
    pub equilibrium: Vector<2>,
    /// Cartesian gains `(M_x, D_x, K_x)`.
    pub gains: CartesianGains<2>,
    /// Methods run one after another, in file order.
    pub methods: Vec<Method>,
    /// The admittance controller's settings.
    pub controller: ControllerSettings,
    /// The simulated robot.
    pub plant: PlantSettings,
    /// The operator's hand.
    pub hand: HandParams,
    /// The force sensor.
    pub sensor: SensorParams,
    /// Duration of each run [s], a whole number of control periods.
    pub end_time: f64,
    /// Interval of the rows of `timeseries.csv` [s], a whole number of control periods.
    pub output_interval: f64,
    /// 1-based line and dotted key of the written value that sets the controller's step
    /// `control_period / substeps`: `controller.substeps` when given, else
    /// `plant.control_period` (for the stability check's messages).
    pub controller_step_at: (usize, &'static str),
}

impl Experiment {
    /// The experiment embedded in the binary.
    ///
    /// # Errors
    /// Only if the embedded file were invalid (a build defect); see [`Experiment::parse`].
    pub fn paper() -> AppResult<Self> {
        Self::parse(PAPER_TOML, PAPER_FILE)
    }

    /// Reads and validates the experiment file at `path`.
    ///
    /// # Errors
    /// [`AppError::Io`] when the file cannot be read; see [`Experiment::parse`].
    pub fn load(path: &Path) -> AppResult<Self> {
        let text = crate::io::input::read_input_text(path)?;
        let mut e = Self::parse(&text, &path.display().to_string())?;
        if e.name.is_empty() {
            e.name = path
                .file_stem()
                .map_or_else(|| "experiment".into(), |n| n.to_string_lossy().into_owned());
        }
        Ok(e)
    }

    /// Parses and validates experiment text `src`; `file` labels messages.
    ///
    /// # Errors
    /// [`AppError::Scenario`] naming file, line and key.
    pub fn parse(src: &str, file: &str) -> AppResult<Self> {
        let loc = Locator { src, file };
        let raw: Raw = toml::from_str(src).map_err(|e| loc.toml_error(&e))?;
        build(&loc, raw)
    }

    /// Control period [s].
    #[must_use]
    pub fn control_period(&self) -> f64 {
        self.plant.timing.control_period
    }

    /// Control cycles per run, `round(end_time / control_period)`.
    #[must_use]
    pub fn cycles(&self) -> usize {
        (self.end_time / self.control_period()).round() as usize
    }

    /// What the stability check of the controller's integration needs: its solver with
    /// `substeps` steps of `control_period / substeps` per cycle on the gains' modes
    /// ([`crate::verdict::controller_preflight`]).
    #[must_use]
    pub fn preflight(&self) -> crate::verdict::ControllerPreflight<'_> {
        let c = &self.controller;
        let h = self.control_period() / c.substeps.max(1) as f64;
        crate::verdict::ControllerPreflight {
            file: &self.file,
            line: self.controller_step_at.0,
            key: self.controller_step_at.1,
            solver: c.solver,
            period: self.control_period(),
            substeps: c.substeps,
            cycles: self.cycles() as u64,
            stability: impmap::integrate::stability::check(c.solver, h, &self.gains),
        }
    }

    /// Control cycles between two rows of `timeseries.csv` (≥ 1).
    #[must_use]
    pub fn output_stride(&self) -> usize {
        ((self.output_interval / self.control_period()).round() as usize).max(1)
    }

    /// The controller configuration of one run in `mode`.
    #[must_use]
    pub fn controller_config(&self, mode: Mode) -> ControllerConfig<PlanarArm<2>, 2, 2> {
        let c = &self.controller;
        let mut cfg = ControllerConfig::new(self.robot, mode, self.gains, self.equilibrium);
        cfg.solver = c.solver;
        cfg.substeps = c.substeps;
        cfg.sensor = c.sensor;
        cfg.limits = c.limits;
        cfg.singularity_threshold = c.singularity_threshold;
        cfg.singularity_warning = c.singularity_warning;
        // A cycle is never longer than the control period; allow some slack for replayed logs.
        cfg.max_dt = cfg.max_dt.max(2.0 * self.control_period());
        cfg
    }

    /// The position controller of the dynamic plant (validated at parse time).
    ///
    /// # Errors
    /// Only for an experiment that bypassed validation.
    pub fn position_controller(&self) -> impmap::Result<PositionController> {
        PositionController::new(self.plant.model, self.plant.position)
    }

    /// The same experiment with an ideal plant (replay's default).
    #[must_use]
    pub fn with_ideal_plant(mut self) -> Self {
        self.plant.kind = PlantKind::Ideal;
        self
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
    controller: RawController,
    plant: RawPlant,
    operator: RawOperator,
    sensor: RawSensor,
    run: RawRun,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawController {
    methods: Option<Spanned<Vec<Spanned<Method>>>>,
    solver: Option<Spanned<Solver>>,
    substeps: Option<Spanned<i64>>,
    singularity_threshold: Option<Spanned<f64>>,
    singularity_warning: Option<Spanned<f64>>,
    sensor: Option<RawProcessing>,
    limits: Option<RawLimits>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawProcessing {
    bias: Option<SPair>,
    rotation_deg: Option<Spanned<f64>>,
    cutoff_hz: Option<Spanned<f64>>,
    dead_band: Option<SPair>,
    keep_axes: Option<Spanned<Vec<Spanned<bool>>>>,
    max_force: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLimits {
    max_velocity: Option<SPair>,
    max_acceleration: Option<SPair>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlant {
    kind: Spanned<PlantKind>,
    plant_step: Spanned<f64>,
    control_period: Spanned<f64>,
    solver: Option<Spanned<Solver>>,
    link_masses: Option<SPair>,
    com_distances: Option<SPair>,
    link_inertias: Option<SPair>,
    armatures: Option<SPair>,
    viscous_friction: Option<SPair>,
    coulomb_friction: Option<SPair>,
    torque_limits: Option<SPair>,
    coulomb_smoothing: Option<Spanned<f64>>,
    position_controller: RawPosition,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPosition {
    law: Spanned<PositionLaw>,
    natural_frequency: SPair,
    damping_ratio: SPair,
    model_mass_scale: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOperator {
    direction: SPair,
    stiffness: Spanned<f64>,
    damping: Spanned<f64>,
    lateral_stiffness: Spanned<f64>,
    lateral_damping: Spanned<f64>,
    start: Spanned<f64>,
    reach_time: Spanned<f64>,
    reach: Spanned<f64>,
    hold_time: Spanned<f64>,
    release_time: Spanned<f64>,
    retract: Spanned<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSensor {
    bias: SPair,
    noise_std: SPair,
    seed: Spanned<i64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRun {
    end_time: Spanned<f64>,
    output_interval: Option<Spanned<f64>>,
}

// ---------------------------------------------------------------------------------------------
// Building

fn build(loc: &Locator, raw: Raw) -> AppResult<Experiment> {
    let name = file_name(loc, &raw.name, "paper-experiment")?;
    let (_, link_lengths) = robot(loc, &raw.robot)?;
    let gains = gains(loc, &raw.gains)?;
    let plant = build_plant(loc, &raw.plant, link_lengths)?;
    let robot = plant
        .params
        .arm()
        .map_err(|e| loc.err(raw.robot.kind.span(), "robot.link_lengths", core_reason(&e)))?;
    let (methods, controller) = build_controller(loc, &raw.controller, plant.timing.control_period)?;
    let equilibrium = equilibrium(loc, &raw.equilibrium, &robot, controller.singularity_threshold)?;
    let hand = build_operator(loc, &raw.operator)?;
    let sensor = build_sensor(loc, &raw.sensor)?;
    let period = plant.timing.control_period;
    let end_time = positive(loc, &raw.run.end_time, "run.end_time", "a run duration [s] > 0")?;
    let cycles = (end_time / period).round();
    if !(1.0..=MAX_CYCLES).contains(&cycles) {
        return Err(loc.err(
            raw.run.end_time.span(),
            "run.end_time",
            format!(
                "{end_time} s is {cycles} control periods of {period} s; expected 1 to {MAX_CYCLES:.0e} periods"
            ),
        ));
    }
    let plant_steps = match plant.kind {
        PlantKind::Dynamic => cycles * plant.steps_per_period as f64,
        PlantKind::Ideal => cycles,
    };
    if plant_steps > MAX_STEPS {
        return Err(loc.err(
            raw.plant.plant_step.span(),
            "plant.plant_step",
            format!(
                "run.end_time / plant_step = {plant_steps:.3e} plant steps per run is too many; at most {MAX_STEPS:.0e}: choose plant_step = {:?} s (it must divide the control period {period:?} s) or a shorter run.end_time",
                // The finest plant step within the cap that still divides the control period.
                crate::simulate::scenario::tidy(period / (period / (cycles * period / MAX_STEPS)).floor().max(1.0))
            ),
        ));
    }
    let output_interval = match &raw.run.output_interval {
        None => period * (0.01 / period).round().max(1.0),
        Some(v) => {
            let dt = positive(
                loc,
                v,
                "run.output_interval",
                "an interval [s] that is a whole number of control periods",
            )?;
            let k = (dt / period).round();
            if k < 1.0 || (k * period - dt).abs() > 1e-6 * dt {
                return Err(loc.err(
                    v.span(),
                    "run.output_interval",
                    format!(
                        "{dt:?} s is not a whole number of control periods of {period:?} s; try {:?}",
                        crate::simulate::scenario::tidy((k.max(1.0) * period).min(cycles * period))
                    ),
                ));
            }
            if dt > cycles * period * (1.0 + 1e-9) {
                return Err(loc.err(
                    v.span(),
                    "run.output_interval",
                    format!(
                        "{dt} s is longer than the run (end_time = {} s), so only t = 0 would be written; expected an interval <= end_time",
                        cycles * period
                    ),
                ));
            }
            dt
        }
    };
    let rows = (cycles / (output_interval / period).round().max(1.0)).floor() + 1.0;
    if rows > MAX_OUTPUT_ROWS {
        let span = raw
            .run
            .output_interval
            .as_ref()
            .map_or_else(|| raw.run.end_time.span(), Spanned::span);
        return Err(loc.err(
            span,
            "run.output_interval",
            format!(
                "an output every {output_interval} s over {} s is {rows:.3e} rows of timeseries.csv; at most {MAX_OUTPUT_ROWS:.0e}: choose output_interval >= {} s",
                cycles * period,
                cycles * period / (MAX_OUTPUT_ROWS - 1.0)
            ),
        ));
    }
    let exp = Experiment {
        name,
        description: raw.description.clone().unwrap_or_default(),
        file: loc.file.to_string(),
        toml: loc.src.to_string(),
        robot,
        equilibrium,
        gains,
        methods,
        controller,
        plant,
        hand,
        sensor,
        end_time: cycles * period,
        output_interval,
        controller_step_at: match &raw.controller.substeps {
            Some(v) => (loc.line(v.span().start), "controller.substeps"),
            None => (
                loc.line(raw.plant.control_period.span().start),
                "plant.control_period",
            ),
        },
    };
    // Build one controller per method now, so that nothing the core rejects reaches a run.
    for &m in &exp.methods {
        Controller::new(exp.controller_config(Mode::Joint(m)))
            .map_err(|e| controller_error(loc, &raw, &e))?;
    }
    Ok(exp)
}

/// Where the core's controller configuration sits in an experiment file: its fields are
/// `[controller]`'s keys, but for the equilibrium (`[equilibrium] joints`) and the sensor's
/// rotation, which the file gives as an angle.
pub(crate) const CONTROLLER_TABLE: CoreTable = CoreTable {
    table: "controller",
    renames: &[
        ("equilibrium", "equilibrium.joints"),
        ("sensor.rotation", "controller.sensor.rotation_deg"),
    ],
};

/// Locates a core error of `Controller::new` at the key it names.
fn controller_error(loc: &Locator, raw: &Raw, e: &impmap::Error) -> AppError {
    match e {
        impmap::Error::Singular { .. } => {
            loc.err(raw.equilibrium.joints.span(), "equilibrium.joints", e.to_string())
        }
        _ => loc.core_err(e, &CONTROLLER_TABLE),
    }
}

/// The controller settings of `[controller]`, for a control period `period` [s] (a sensor
/// cut-off must lie below its Nyquist frequency `1 / (2 period)`).
fn build_controller(
    loc: &Locator,
    c: &RawController,
    period: f64,
) -> AppResult<(Vec<Method>, ControllerSettings)> {
    let (methods, solver, substeps) = controller_cycle(loc, &c.methods, &c.solver, &c.substeps)?;
    let threshold = match &c.singularity_threshold {
        None => DEFAULT_SINGULARITY_THRESHOLD,
        Some(v) => {
            let th = non_negative(loc, v, "controller.singularity_threshold", "a number in [0, 1)")?;
            if th >= 1.0 {
                return Err(loc.err(
                    v.span(),
                    "controller.singularity_threshold",
                    format!("{th} is not below 1; the measure |sin θ2| lies in [0, 1]"),
                ));
            }
            th
        }
    };
    let warning = match &c.singularity_warning {
        None => DEFAULT_SINGULARITY_WARNING.max(threshold * 2.0),
        Some(v) => {
            let w = finite(
                loc,
                v,
                "controller.singularity_warning",
                "a number above singularity_threshold",
            )?;
            if !(w > threshold) {
                return Err(loc.err(
                    v.span(),
                    "controller.singularity_warning",
                    format!("{w} is not above the stop threshold {threshold}"),
                ));
            }
            w
        }
    };
    // The sensor's values and the limits are checked by the core when the controllers are
    // built (`controller_error` locates its errors); here only their shapes and the checks
    // that need the file (the Nyquist frequency of the control period).
    let mut sensor = SensorConfig::<2>::default();
    if let Some(s) = &c.sensor {
        if let Some(b) = &s.bias {
            sensor.bias = Some(vec2(two(
                loc,
                b,
                "controller.sensor.bias",
                "the sensor bias [bx, by] in N",
            )?));
        }
        if let Some(r) = &s.rotation_deg {
            let deg = finite(loc, r, "controller.sensor.rotation_deg", "an angle [deg]")?;
            // Base frame from sensor frame: the sensor's axes turned by `deg` about z.
            let (sn, cs) = deg.to_radians().sin_cos();
            sensor.rotation = Some(Matrix::<2, 2>::new(cs, -sn, sn, cs));
        }
        if let Some(f) = &s.cutoff_hz {
            let hz = *f.get_ref();
            let nyquist = 0.5 / period;
            if hz.is_finite() && hz >= nyquist {
                return Err(loc.err(
                    f.span(),
                    "controller.sensor.cutoff_hz",
                    format!(
                        "{hz} Hz is at or above the Nyquist frequency 1/(2·control_period) = {nyquist} Hz of the control rate; choose a cut-off below it"
                    ),
                ));
            }
            sensor.cutoff_hz = Some(hz);
        }
        if let Some(d) = &s.dead_band {
            sensor.dead_band = Some(vec2(two(
                loc,
                d,
                "controller.sensor.dead_band",
                "two dead-band widths [N], each >= 0",
            )?));
        }
        if let Some(k) = &s.keep_axes {
            let items = k.get_ref();
            if items.len() != 2 {
                return Err(loc.err(
                    k.span(),
                    "controller.sensor.keep_axes",
                    format!(
                        "has {} entries; expected 2 booleans [keep x, keep y]",
                        items.len()
                    ),
                ));
            }
            sensor.keep_axes = Some([*items[0].get_ref(), *items[1].get_ref()]);
        }
        if let Some(m) = &s.max_force {
            sensor.max_force = Some(*m.get_ref());
        }
    }
    let mut limits = Limits::<2>::default();
    if let Some(l) = &c.limits {
        if let Some(v) = &l.max_velocity {
            limits.max_velocity = Some(vec2(two(
                loc,
                v,
                "controller.limits.max_velocity",
                "two joint velocity limits [rad/s], each > 0",
            )?));
        }
        if let Some(a) = &l.max_acceleration {
            limits.max_acceleration = Some(vec2(two(
                loc,
                a,
                "controller.limits.max_acceleration",
                "two joint acceleration limits [rad/s²], each > 0",
            )?));
        }
    }
    Ok((
        methods,
        ControllerSettings {
            solver,
            substeps,
            sensor,
            limits,
            singularity_threshold: threshold,
            singularity_warning: warning,
        },
    ))
}

/// The `[controller]` keys the planar and the URDF experiment share: the methods, the solver
/// of one control cycle (default ode3) and its steps per cycle (default 1, at most
/// [`impmap::control::MAX_SUBSTEPS`]); every error names `controller.<key>`.
pub(crate) fn controller_cycle(
    loc: &Locator,
    methods: &Option<Spanned<Vec<Spanned<Method>>>>,
    solver: &Option<Spanned<Solver>>,
    substeps: &Option<Spanned<i64>>,
) -> AppResult<(Vec<Method>, Solver, usize)> {
    let methods = methods_listed(
        loc,
        methods,
        "controller.methods",
        "each run is compared with its own CIC twin",
    )?;
    let solver = solver.as_ref().map_or(Solver::Ode3, |s| *s.get_ref());
    let substeps = match substeps {
        None => 1,
        Some(s) => {
            let n = *s.get_ref();
            let max = impmap::control::MAX_SUBSTEPS;
            if !(1..=max as i64).contains(&n) {
                return Err(loc.err(
                    s.span(),
                    "controller.substeps",
                    format!("{n} is not in 1..={max}; expected solver steps per control cycle"),
                ));
            }
            n as usize
        }
    };
    Ok((methods, solver, substeps))
}

/// The `[plant]` keys of its kind and timing, which the planar and the URDF experiment share.
pub(crate) struct PlantKeys<'a> {
    pub(crate) kind: &'a Spanned<PlantKind>,
    pub(crate) plant_step: &'a Spanned<f64>,
    pub(crate) control_period: &'a Spanned<f64>,
    pub(crate) solver: &'a Option<Spanned<Solver>>,
}

/// The plant's kind, its timing and the plant steps per control period, validated; every error
/// names `plant.<key>`.
pub(crate) fn plant_timing(loc: &Locator, p: &PlantKeys) -> AppResult<(PlantKind, SimTiming, usize)> {
    let kind = *p.kind.get_ref();
    let plant_step = positive(
        loc,
        p.plant_step,
        "plant.plant_step",
        "a plant integration step [s] > 0",
    )?;
    let control_period = positive(
        loc,
        p.control_period,
        "plant.control_period",
        "a control period [s] > 0",
    )?;
    let solver = p.solver.as_ref().map_or(Solver::Ode4, |s| *s.get_ref());
    let timing = SimTiming {
        plant_step,
        control_period,
        solver,
    };
    let steps_per_period = timing
        .steps_per_period()
        .map_err(|e| loc.core_err(&e, &CoreTable::at("plant")))?;
    Ok((kind, timing, steps_per_period))
}

/// Locates an error of `PlantParams::validate`: the core names a link's parameter
/// `links[i].<name>`, the file lists each parameter over the links (`plant.link_masses[i]`).
fn plant_error(loc: &Locator, e: &impmap::Error) -> AppError {
    use impmap::error::Segment;
    let key = match e.field().map(impmap::FieldPath::segments) {
        Some([Segment::Key(group), Segment::Index(i), Segment::Key(name)]) => {
            let list = match (*group, *name) {
                ("links", "mass") => "link_masses",
                ("links", "com_distance") => "com_distances",
                ("links", "inertia") => "link_inertias",
                ("joints", "armature") => "armatures",
                ("joints", "viscous") => "viscous_friction",
                ("joints", "coulomb") => "coulomb_friction",
                ("joints", "torque_limit") => "torque_limits",
                _ => return loc.core_err(e, &CoreTable::at("plant")),
            };
            format!("plant.{list}[{i}]")
        }
        _ => return loc.core_err(e, &CoreTable::at("plant")),
    };
    loc.key_err(key, &core_message(e))
}

fn build_plant(loc: &Locator, p: &RawPlant, link_lengths: [f64; 2]) -> AppResult<PlantSettings> {
    let (kind, timing, steps_per_period) = plant_timing(
        loc,
        &PlantKeys {
            kind: &p.kind,
            plant_step: &p.plant_step,
            control_period: &p.control_period,
            solver: &p.solver,
        },
    )?;

    let mut params = PlantParams::fum_scara();
    params.link_lengths = link_lengths;
    // Two numbers per key; their ranges are the core's (`PlantParams::validate`, located by
    // `plant_error`).
    let set =
        |v: &Option<SPair>, key: &str, what: &str, apply: &mut dyn FnMut(usize, f64)| -> AppResult<()> {
            if let Some(v) = v {
                let a = two(loc, v, key, what)?;
                apply(0, a[0]);
                apply(1, a[1]);
            }
            Ok(())
        };
    let (mut links, mut joints): ([LinkInertia; 2], [JointDrive; 2]) = (params.links, params.joints);
    set(
        &p.link_masses,
        "plant.link_masses",
        "two link masses [kg], each > 0",
        &mut |i, v| links[i].mass = v,
    )?;
    set(
        &p.com_distances,
        "plant.com_distances",
        "two centre-of-mass distances [m]",
        &mut |i, v| {
            links[i].com_distance = v;
        },
    )?;
    set(
        &p.link_inertias,
        "plant.link_inertias",
        "two link inertias about their centres of mass [kg·m²], each >= 0",
        &mut |i, v| {
            links[i].inertia = v;
        },
    )?;
    set(
        &p.armatures,
        "plant.armatures",
        "two reflected rotor inertias [kg·m²], each >= 0",
        &mut |i, v| {
            joints[i].armature = v;
        },
    )?;
    set(
        &p.viscous_friction,
        "plant.viscous_friction",
        "two viscous friction coefficients [N·m·s/rad], each >= 0",
        &mut |i, v| {
            joints[i].viscous = v;
        },
    )?;
    set(
        &p.coulomb_friction,
        "plant.coulomb_friction",
        "two Coulomb friction torques [N·m], each >= 0",
        &mut |i, v| {
            joints[i].coulomb = v;
        },
    )?;
    set(
        &p.torque_limits,
        "plant.torque_limits",
        "two motor torque limits [N·m], each > 0",
        &mut |i, v| {
            joints[i].torque_limit = v;
        },
    )?;
    params.links = links;
    params.joints = joints;
    if let Some(v) = &p.coulomb_smoothing {
        params.coulomb_smoothing = *v.get_ref();
    }
    params.validate().map_err(|e| plant_error(loc, &e))?;

    let pc = &p.position_controller;
    let law = *pc.law.get_ref();
    let gains = PositionGains {
        natural_frequency: pair_with(
            loc,
            &pc.natural_frequency,
            "plant.position_controller.natural_frequency",
            "two closed-loop natural frequencies ω_n [rad/s], each > 0",
            positive,
        )?,
        damping_ratio: pair_with(
            loc,
            &pc.damping_ratio,
            "plant.position_controller.damping_ratio",
            "two damping ratios ζ, each > 0",
            positive,
        )?,
    };
    gains
        .check_sampled_stability(timing.control_period)
        .map_err(|e| {
            loc.err(
                pc.natural_frequency.span(),
                "plant.position_controller.natural_frequency",
                core_reason(&e),
            )
        })?;
    let scale = match &pc.model_mass_scale {
        None => 1.0,
        Some(v) => positive(
            loc,
            v,
            "plant.position_controller.model_mass_scale",
            "a scale factor > 0 (1 = perfect model)",
        )?,
    };
    let mut model = params;
    for (link, joint) in model.links.iter_mut().zip(model.joints.iter_mut()) {
        link.mass *= scale;
        link.inertia *= scale;
        joint.armature *= scale;
    }
    let position = PositionControllerConfig { law, gains };
    PositionController::new(model, position)
        .map_err(|e| loc.err(pc.law.span(), "plant.position_controller", core_reason(&e)))?;
    Ok(PlantSettings {
        kind,
        params,
        model,
        position,
        timing,
        steps_per_period,
    })
}

fn build_operator(loc: &Locator, o: &RawOperator) -> AppResult<HandParams> {
    let k = |name: &str| format!("operator.{name}");
    let d = pair(
        loc,
        &o.direction,
        &k("direction"),
        "a non-zero push direction [ux, uy]",
    )?;
    let norm = d[0].hypot(d[1]);
    if !(norm > 1e-12) {
        return Err(loc.err(
            o.direction.span(),
            &k("direction"),
            "is zero; expected a non-zero push direction [ux, uy]",
        ));
    }
    hand_params(
        loc,
        &HandKeys {
            stiffness: &o.stiffness,
            damping: &o.damping,
            lateral_stiffness: &o.lateral_stiffness,
            lateral_damping: &o.lateral_damping,
            start: &o.start,
            reach_time: &o.reach_time,
            reach: &o.reach,
            hold_time: &o.hold_time,
            release_time: &o.release_time,
            retract: &o.retract,
        },
        Vector::<2>::new(d[0] / norm, d[1] / norm),
    )
}

/// The `[operator]` keys the planar and the URDF experiment share, borrowed from either file's
/// table.
pub(crate) struct HandKeys<'a> {
    pub(crate) stiffness: &'a Spanned<f64>,
    pub(crate) damping: &'a Spanned<f64>,
    pub(crate) lateral_stiffness: &'a Spanned<f64>,
    pub(crate) lateral_damping: &'a Spanned<f64>,
    pub(crate) start: &'a Spanned<f64>,
    pub(crate) reach_time: &'a Spanned<f64>,
    pub(crate) reach: &'a Spanned<f64>,
    pub(crate) hold_time: &'a Spanned<f64>,
    pub(crate) release_time: &'a Spanned<f64>,
    pub(crate) retract: &'a Spanned<f64>,
}

/// The hand's validated parameters from its `[operator]` keys, pushing along `direction`
/// (a unit vector of the hand's own plane); every error names `operator.<key>`.
pub(crate) fn hand_params(loc: &Locator, o: &HandKeys, direction: Vector<2>) -> AppResult<HandParams> {
    let k = |name: &str| format!("operator.{name}");
    Ok(HandParams {
        direction,
        stiffness: positive(
            loc,
            o.stiffness,
            &k("stiffness"),
            "the hand's stiffness along the push [N/m] > 0",
        )?,
        damping: non_negative(loc, o.damping, &k("damping"), "the hand's damping [N·s/m] >= 0")?,
        lateral_stiffness: non_negative(
            loc,
            o.lateral_stiffness,
            &k("lateral_stiffness"),
            "a lateral stiffness [N/m] >= 0",
        )?,
        lateral_damping: non_negative(
            loc,
            o.lateral_damping,
            &k("lateral_damping"),
            "a lateral damping [N·s/m] >= 0",
        )?,
        start: non_negative(loc, o.start, &k("start"), "the time the reach starts [s] >= 0")?,
        reach_time: positive(loc, o.reach_time, &k("reach_time"), "a reach duration [s] > 0")?,
        reach: positive(loc, o.reach, &k("reach"), "the distance the hand travels [m] > 0")?,
        hold_time: non_negative(loc, o.hold_time, &k("hold_time"), "a hold duration [s] >= 0")?,
        release_time: positive(
            loc,
            o.release_time,
            &k("release_time"),
            "a release duration [s] > 0",
        )?,
        retract: non_negative(loc, o.retract, &k("retract"), "a withdrawal distance [m] >= 0")?,
    })
}

fn build_sensor(loc: &Locator, s: &RawSensor) -> AppResult<SensorParams> {
    let seed = *s.seed.get_ref();
    if seed < 0 {
        return Err(loc.err(
            s.seed.span(),
            "sensor.seed",
            format!("{seed} is negative; expected a seed >= 0"),
        ));
    }
    Ok(SensorParams {
        bias: vec2(pair(
            loc,
            &s.bias,
            "sensor.bias",
            "the sensor's bias [bx, by] in N",
        )?),
        noise_std: vec2(pair_with(
            loc,
            &s.noise_std,
            "sensor.noise_std",
            "two noise standard deviations [N], each >= 0",
            non_negative,
        )?),
        seed: seed as u64,
    })
}
