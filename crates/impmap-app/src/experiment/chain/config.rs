//! URDF experiment files: the arm tables of a URDF scenario (`[robot]`, `[task]`,
//! `[equilibrium]`, `[gains]`, `[nullspace]`, read by the same code), the admittance
//! controller (`[controller]`, `[controller.sensor]` in six axes, `[controller.limits]`), the
//! simulated arm (`[plant]` with per-joint tables keyed by joint name,
//! `[plant.position_controller]`), the operator pushing in 3-D (`[operator]`), the simulated
//! six-axis sensor (`[sensor]`) and the run (`[run]`).
//!
//! Unknown keys are errors, and every error names the file, the 1-based line and the dotted
//! key. Errors of the URDF's inertials (a negative mass, an inertia tensor that is not positive
//! semi-definite, a moving body without `<inertial>`) point at `robot.urdf` and name the URDF
//! file, its line and the link. The format is documented key by key in
//! `scenarios/panda-experiment.toml`.

// `!(x > t)` is deliberate: it is true for NaN, which must count as failing.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::error::AppResult;
use crate::experiment::config::{controller_cycle, hand_params, plant_timing, HandKeys, PlantKeys};
use crate::io::provenance::LogRecord;
use crate::io::toml_util::{
    core_reason, file_name, finite, non_negative, numbers, positive, CoreTable, Locator, MAX_OUTPUT_ROWS,
    MAX_STEPS,
};
use crate::simulate::chain::scenario::{
    build_arm, ArmTables, NullSpaceSpec, RawEquilibrium, RawGains, RawNullSpace, RawRobot, RawTask,
    TaskGains, TaskKind,
};
use impmap::control::wrench::{SensorMount, Tool};
use impmap::control::{SensorConfig, DEFAULT_SINGULARITY_WARNING};
use impmap::integrate::Solver;
use impmap::law::DEFAULT_SINGULARITY_THRESHOLD;
use impmap::mapping::Method;
use impmap::plant::{ChainDrive, ChainPlant, ChainPlantConfig, PlantKind, PositionGains, SimTiming};
use impmap::robot::{so3, AnyChain, GRAVITY};
use impmap::{with_chain, Matrix, Vector};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// Most control cycles of one run (the statistics are folded and the CSV streamed, so memory
/// does not grow with the run; this caps the run time).
pub const MAX_CYCLES: f64 = 1e7;

/// The admittance controller's settings shared by every run.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainControllerSettings {
    /// Solver of one control cycle (the twins use it too).
    pub solver: Solver,
    /// Solver steps per cycle, `≥ 1`.
    pub substeps: usize,
    /// Six-axis force processing (mount, tool gravity, bias, low-pass, dead band, axes).
    pub sensor: SensorConfig<6>,
    /// Per-joint command velocity limits [rad/s] (`N` values), if any.
    pub max_velocity: Option<Vec<f64>>,
    /// Per-joint command acceleration limits [rad/s²] (`N` values), if any.
    pub max_acceleration: Option<Vec<f64>>,
    /// Singularity stop threshold (dimensionless, the measure is 1 at `θ₀`).
    pub singularity_threshold: f64,
    /// Singularity warning threshold (dimensionless).
    pub singularity_warning: f64,
}

/// The simulated arm.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainPlantSettings {
    /// Rigid-body dynamics under the position controller, or a perfect servo.
    pub kind: PlantKind,
    /// Plant step, control period and plant solver.
    pub timing: SimTiming,
    /// Per-joint drives (armature [kg·m²], viscous [N·m·s/rad], Coulomb [N·m]), base to tip.
    pub drives: Vec<ChainDrive>,
    /// Coulomb smoothing velocity `v_ε` [rad/s].
    pub coulomb_smoothing: f64,
    /// Effort limits in force [N·m] (the URDF's, or the file's override), base to tip.
    pub effort_limits: Vec<f64>,
    /// Velocity limits [rad/s] (the URDF's, or the file's override): periods that end with a
    /// joint faster than its limit are counted.
    pub velocity_limits: Vec<f64>,
    /// Position-controller natural frequency `ω_n` [rad/s].
    pub natural_frequency: f64,
    /// Position-controller damping ratio `ζ`.
    pub damping_ratio: f64,
}

impl ChainPlantSettings {
    /// The core's plant configuration for `N` joints (the drives and limits are `N` long for
    /// a validated experiment; missing entries would be the defaults).
    #[must_use]
    pub fn config<const N: usize>(&self) -> ChainPlantConfig<N> {
        ChainPlantConfig {
            drives: std::array::from_fn(|i| self.drives.get(i).copied().unwrap_or_default()),
            coulomb_smoothing: self.coulomb_smoothing,
            effort_limits: Some(std::array::from_fn(|i| {
                self.effort_limits.get(i).copied().unwrap_or(f64::INFINITY)
            })),
            gravity: GRAVITY,
            omega_n: self.natural_frequency,
            zeta: self.damping_ratio,
            timing: self.timing,
        }
    }
}

pub use impmap_sim::chain::{Operator3, SimSensor};

/// A validated URDF experiment: everything a run needs, in SI units (angles in radians).
#[derive(Debug, Clone)]
pub struct ChainExperiment {
    /// Name (the file's `name`, else the file stem).
    pub name: String,
    /// Free-text description (may be empty).
    pub description: String,
    /// Where it came from, as shown in messages.
    pub file: String,
    /// The TOML text it was parsed from.
    pub toml: String,
    /// The URDF file, resolved against the experiment's folder.
    pub urdf: PathBuf,
    /// Size, lines and SHA-256 of the URDF.
    pub urdf_record: LogRecord,
    /// Base link (`None`: the URDF's root).
    pub base: Option<String>,
    /// Tip link.
    pub tip: String,
    /// Locked joints and their values [rad or m].
    pub lock: BTreeMap<String, f64>,
    /// The compiled chain (singularity measure normalised at `θ₀`).
    pub chain: AnyChain,
    /// The task: a pose, or a position (the force part of the sensor's wrench drives it).
    pub task: TaskKind,
    /// Equilibrium joint positions `θ₀` [rad, m]; every run starts there at rest.
    pub equilibrium: Vec<f64>,
    /// Cartesian gains of the task: 6×6 `[linear; angular]` for a pose, 3×3 for a position.
    pub gains: TaskGains,
    /// Null-space gains of a redundant arm.
    pub nullspace: Option<NullSpaceSpec>,
    /// Methods, in file order; each is run with its own arm, operator, sensor and CIC twin.
    pub methods: Vec<Method>,
    /// The admittance controller.
    pub controller: ChainControllerSettings,
    /// The simulated arm.
    pub plant: ChainPlantSettings,
    /// The operator.
    pub operator: Operator3,
    /// The simulated sensor.
    pub sensor: SimSensor,
    /// Duration of each run [s], a whole number of control periods.
    pub end_time: f64,
    /// Interval of the rows of `timeseries.csv` [s], a whole number of control periods.
    pub output_interval: f64,
    /// 1-based line and dotted key of the written value that sets the controller's step
    /// `control_period / substeps`: `controller.substeps` when given, else
    /// `plant.control_period` (for the stability check's messages).
    pub controller_step_at: (usize, &'static str),
}

impl ChainExperiment {
    /// Whether experiment text `src` is a URDF experiment (`[robot]` has `urdf`).
    #[must_use]
    pub fn is_urdf_experiment(src: &str) -> bool {
        crate::simulate::chain::scenario::ChainScenario::is_urdf_scenario(src)
    }

    /// Reads and validates the experiment file at `path`; the URDF path is resolved against
    /// the file's folder.
    ///
    /// # Errors
    /// [`AppError::Io`] when the file cannot be read; see [`ChainExperiment::parse`].
    pub fn load(path: &Path) -> AppResult<Self> {
        crate::io::toml_util::load_named(path, Self::parse, |s| &mut s.name)
    }

    /// Parses and validates experiment text `src`; `file` labels messages, `base_dir`
    /// resolves the URDF path (the current folder when `None`).
    ///
    /// # Errors
    /// [`AppError::Scenario`] naming file, line and key.
    pub fn parse(src: &str, file: &str, base_dir: Option<&Path>) -> AppResult<Self> {
        let loc = Locator { src, file };
        let raw: Raw = toml::from_str(src).map_err(|e| loc.toml_error(&e))?;
        build(&loc, raw, base_dir)
    }

    /// Number of joints `N`.
    #[must_use]
    pub fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// Control period [s].
    #[must_use]
    pub fn control_period(&self) -> f64 {
        self.plant.timing.control_period
    }

    /// Control cycles per run.
    #[must_use]
    pub fn cycles(&self) -> usize {
        (self.end_time / self.control_period()).round() as usize
    }

    /// What the stability check of the controller's integration needs: its solver with
    /// `substeps` steps of `control_period / substeps` per cycle on the task gains' modes
    /// ([`crate::verdict::controller_preflight`]).
    #[must_use]
    pub fn preflight(&self) -> crate::verdict::ControllerPreflight<'_> {
        use impmap::integrate::stability::check;
        let c = &self.controller;
        let h = self.control_period() / c.substeps.max(1) as f64;
        let stability = match &self.gains {
            TaskGains::Pose(g) => check(c.solver, h, g),
            TaskGains::Position(g) => check(c.solver, h, g),
            TaskGains::Planar(g) => check(c.solver, h, g),
        };
        crate::verdict::ControllerPreflight {
            file: &self.file,
            line: self.controller_step_at.0,
            key: self.controller_step_at.1,
            solver: c.solver,
            period: self.control_period(),
            substeps: c.substeps,
            cycles: self.cycles() as u64,
            stability,
        }
    }

    /// Control cycles between two rows of `timeseries.csv` (≥ 1).
    #[must_use]
    pub fn output_stride(&self) -> usize {
        ((self.output_interval / self.control_period()).round() as usize).max(1)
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

type SList = Spanned<Vec<Spanned<f64>>>;
type JointTable = Spanned<BTreeMap<String, Spanned<f64>>>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    name: Option<Spanned<String>>,
    description: Option<String>,
    robot: RawRobot,
    task: RawTask,
    equilibrium: RawEquilibrium,
    gains: RawGains,
    nullspace: Option<RawNullSpace>,
    controller: RawController,
    plant: RawPlant,
    operator: RawOperator,
    sensor: RawSimSensor,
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
    mount_rpy_deg: Option<SList>,
    mount_offset: Option<SList>,
    tool_mass: Option<Spanned<f64>>,
    tool_com: Option<SList>,
    bias: Option<SList>,
    cutoff_hz: Option<Spanned<f64>>,
    dead_band: Option<SList>,
    keep_axes: Option<Spanned<Vec<Spanned<bool>>>>,
    max_force: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLimits {
    max_velocity: Option<SList>,
    max_acceleration: Option<SList>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlant {
    kind: Spanned<PlantKind>,
    plant_step: Spanned<f64>,
    control_period: Spanned<f64>,
    solver: Option<Spanned<Solver>>,
    coulomb_smoothing: Option<Spanned<f64>>,
    viscous_friction: Option<JointTable>,
    coulomb_friction: Option<JointTable>,
    armature: Option<JointTable>,
    effort_limit: Option<JointTable>,
    velocity_limit: Option<JointTable>,
    position_controller: RawPosition,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPosition {
    natural_frequency: Spanned<f64>,
    damping_ratio: Spanned<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOperator {
    direction: SList,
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
    twist: Option<SList>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSimSensor {
    mount_rpy_deg: Option<SList>,
    mount_offset: Option<SList>,
    tool_mass: Option<Spanned<f64>>,
    tool_com: Option<SList>,
    bias: SList,
    noise_std: SList,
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

fn build(loc: &Locator, raw: Raw, base_dir: Option<&Path>) -> AppResult<ChainExperiment> {
    let name = file_name(loc, &raw.name, "panda-experiment")?;
    let threshold = singularity_threshold(loc, &raw.controller)?;
    let kind = raw.task.kind.get_ref().as_str();
    if kind == "planar" {
        return Err(loc.err(
            raw.task.kind.span(),
            "task.kind",
            format!(
                "an experiment on a URDF arm runs a pose or a position task (its six-axis sensor gives a wrench [f; m]); got \"{kind}\"; use kind = \"pose\" or \"position\""
            ),
        ));
    }
    let arm = build_arm(
        loc,
        ArmTables {
            robot: &raw.robot,
            task: &raw.task,
            equilibrium: &raw.equilibrium,
            gains: &raw.gains,
            nullspace: raw.nullspace.as_ref(),
        },
        threshold,
        base_dir,
    )?;
    check_inertials(loc, &raw.robot, &arm.chain, &arm.urdf)?;
    let names: Vec<String> = arm.chain.joint_names().to_vec();
    let (methods, controller) = build_controller(loc, &raw.controller, threshold, &names)?;
    if arm.task == TaskKind::Position {
        if let (Some(k), Some(spanned)) = (
            controller.sensor.keep_axes,
            raw.controller.sensor.as_ref().and_then(|s| s.keep_axes.as_ref()),
        ) {
            if !k[..3].iter().any(|&a| a) {
                return Err(loc.err(
                    spanned.span(),
                    "controller.sensor.keep_axes",
                    "keeps no force axis; a position task is driven by the force [fx, fy, fz] alone (moments are not part of it), so keep at least one of the first three",
                ));
            }
        }
    }
    let plant = build_plant(loc, &raw.plant, &arm.chain, &names)?;
    let period = plant.timing.control_period;
    if let Some(s) = raw.controller.sensor.as_ref().and_then(|s| s.cutoff_hz.as_ref()) {
        let nyquist = 0.5 / period;
        if !(*s.get_ref() < nyquist) {
            return Err(loc.err(
                s.span(),
                "controller.sensor.cutoff_hz",
                format!(
                    "{} Hz is at or above the Nyquist frequency 1/(2·control_period) = {nyquist} Hz of the control rate; choose a cut-off below it",
                    s.get_ref()
                ),
            ));
        }
    }
    check_plant(loc, &raw, &arm.chain, &arm.equilibrium, &plant)?;
    let operator = build_operator(loc, &raw.operator)?;
    let sensor = build_sim_sensor(loc, &raw.sensor)?;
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
    let steps_per_period = plant
        .timing
        .steps_per_period()
        .map_err(|e| loc.err(raw.plant.plant_step.span(), "plant.plant_step", core_reason(&e)))?;
    let plant_steps = cycles * steps_per_period as f64 * methods.len() as f64;
    if plant.kind == PlantKind::Dynamic && plant_steps > MAX_STEPS {
        return Err(loc.err(
            raw.plant.plant_step.span(),
            "plant.plant_step",
            format!(
                "{plant_steps:.3e} plant steps over every run is too many; at most {MAX_STEPS:.0e}: choose a coarser plant_step or a shorter run.end_time"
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
            if k < 1.0 || (k * period - dt).abs() > 1e-6 * dt || dt > cycles * period * (1.0 + 1e-9) {
                return Err(loc.err(
                    v.span(),
                    "run.output_interval",
                    format!(
                        "{dt:?} s is not a whole number of control periods of {period:?} s within the run of {} s; try {:?}",
                        cycles * period,
                        crate::simulate::scenario::tidy((k.max(1.0) * period).min(cycles * period))
                    ),
                ));
            }
            dt
        }
    };
    let rows = (cycles / (output_interval / period).round().max(1.0)).floor() + 1.0;
    if rows > MAX_OUTPUT_ROWS {
        return Err(loc.err(
            raw.run
                .output_interval
                .as_ref()
                .map_or_else(|| raw.run.end_time.span(), Spanned::span),
            "run.output_interval",
            format!(
                "{rows:.3e} rows of timeseries.csv; at most {MAX_OUTPUT_ROWS:.0e}: choose output_interval >= {} s",
                cycles * period / (MAX_OUTPUT_ROWS - 1.0)
            ),
        ));
    }
    Ok(ChainExperiment {
        name,
        description: raw.description.unwrap_or_default(),
        file: loc.file.to_string(),
        toml: loc.src.to_string(),
        urdf: arm.urdf,
        urdf_record: arm.urdf_record,
        base: raw.robot.base.as_ref().map(|b| b.get_ref().clone()),
        tip: raw.robot.tip.get_ref().clone(),
        lock: arm.lock,
        chain: arm.chain,
        task: arm.task,
        equilibrium: arm.equilibrium,
        gains: arm.gains,
        nullspace: arm.nullspace,
        methods,
        controller,
        plant,
        operator,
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
    })
}

fn singularity_threshold(loc: &Locator, c: &RawController) -> AppResult<f64> {
    match &c.singularity_threshold {
        None => Ok(DEFAULT_SINGULARITY_THRESHOLD),
        Some(v) => {
            let th = non_negative(loc, v, "controller.singularity_threshold", "a number in [0, 1)")?;
            if th >= 1.0 {
                return Err(loc.err(
                    v.span(),
                    "controller.singularity_threshold",
                    format!(
                        "{th} is not below 1; the measure is 1 at the equilibrium and 0 at a singularity"
                    ),
                ));
            }
            Ok(th)
        }
    }
}

/// Every moving body must have mass: a body without `<inertial>` (mass 0, no inertia) makes
/// the mass matrix singular, or the arm weightless where it is not. The URDF reader already
/// refuses negative masses and inertia tensors that are not positive semi-definite (its error
/// names the URDF file, line and link, and is reported at `robot.urdf`).
fn check_inertials(loc: &Locator, r: &RawRobot, chain: &AnyChain, urdf: &Path) -> AppResult<()> {
    let text = crate::io::input::read_input_text(urdf).unwrap_or_default();
    let names = chain.joint_names().to_vec();
    let empty: Option<usize> = with_chain!(chain, c, _N => c
        .inertias()
        .iter()
        .position(|b| !(b.mass > 0.0) && b.inertia.iter().all(|v| *v == 0.0)));
    if let Some(i) = empty {
        let joint = &names[i];
        let (joint_line, child) = joint_child(&text, joint);
        // Point at the link itself where it can be found, else at its joint.
        let line = child.as_deref().and_then(|l| link_line(&text, l)).or(joint_line);
        return Err(loc.err(
            r.urdf.span(),
            "robot.urdf",
            format!(
                "{}{}: link `{}` (moved by joint `{joint}`) has no <inertial> (no mass, no inertia), and no link fixed to it has one: the arm's dynamics need the mass, centre of mass and inertia of every moving link; add an <inertial> element to the link",
                urdf.display(),
                line.map_or_else(String::new, |l| format!(":{l}")),
                child.as_deref().unwrap_or("?"),
            ),
        ));
    }
    Ok(())
}

/// The 1-based line and the child link of `<joint name="joint">` in URDF `text`.
fn joint_child(text: &str, joint: &str) -> (Option<usize>, Option<String>) {
    for quote in ['"', '\''] {
        let needle = format!("name={quote}{joint}{quote}");
        let mut from = 0;
        while let Some(off) = text[from..].find(&needle) {
            let at = from + off;
            from = at + needle.len();
            let Some(lt) = text[..at].rfind('<') else { continue };
            if !text[lt + 1..].starts_with("joint") {
                continue;
            }
            let line = text[..lt].bytes().filter(|&b| b == b'\n').count() + 1;
            let end = text[at..].find("</joint>").map_or(text.len(), |e| at + e);
            let body = &text[at..end];
            let child = body.find("<child").and_then(|c| {
                let rest = &body[c..];
                let k = rest.find("link=")? + 5;
                let q = rest[k..].chars().next()?;
                let val = &rest[k + 1..];
                Some(val[..val.find(q)?].to_string())
            });
            return (Some(line), child);
        }
    }
    (None, None)
}

/// The core's own check of the simulated arm ([`ChainPlant::new`]): what it refuses that the
/// reader did not (a mass matrix that is not positive definite at `θ₀`, a moving body of the
/// URDF without mass or inertia that the other links do not make up for) is reported at the
/// key it comes from.
fn check_plant(
    loc: &Locator,
    raw: &Raw,
    chain: &AnyChain,
    q0: &[f64],
    p: &ChainPlantSettings,
) -> AppResult<()> {
    let result = with_chain!(chain, c, N => {
        ChainPlant::new(c, p.config::<N>(), Vector::<N>::from_column_slice(q0)).map(|_| ())
    });
    result.map_err(|e| match &e {
        impmap::Error::SingularMass => loc.err(
            raw.robot.urdf.span(),
            "robot.urdf",
            "the arm's mass matrix M(θ0) (from the URDF's inertials, armatures added) is not positive definite: a moving link has no mass or inertia; check the <inertial> elements of the chain's links, or add an armature in [plant]",
        ),
        _ => loc.err(raw.plant.kind.span(), "plant", core_reason(&e)),
    })
}

/// The 1-based line of `<link name="link">` in URDF `text`.
fn link_line(text: &str, link: &str) -> Option<usize> {
    ['"', '\''].iter().find_map(|q| {
        let at = text.find(&format!("<link name={q}{link}{q}"))?;
        Some(text[..at].bytes().filter(|&b| b == b'\n').count() + 1)
    })
}

/// `N` numbers at `key`, each passing `check`.
fn joint_list(
    loc: &Locator,
    v: &SList,
    key: &str,
    n: usize,
    what: &str,
    check: crate::io::toml_util::Check,
) -> AppResult<Vec<f64>> {
    let items = v.get_ref();
    if items.len() != n {
        return Err(loc.err(
            v.span(),
            key,
            format!(
                "has {} entries; expected {n} ({what}), one per moving joint",
                items.len()
            ),
        ));
    }
    items.iter().map(|x| check(loc, x, key, what)).collect()
}

/// A rotation from roll, pitch, yaw [deg] (URDF convention, `R = Rz(y) Ry(p) Rx(r)`).
fn rpy_deg(loc: &Locator, v: &Option<SList>, key: &str) -> AppResult<Matrix<3, 3>> {
    Ok(match v {
        None => Matrix::<3, 3>::identity(),
        Some(v) => {
            let a = numbers::<3>(
                loc,
                v,
                key,
                "roll, pitch, yaw [deg] of the sensor in the tip frame",
            )?;
            so3::from_rpy(a[0].to_radians(), a[1].to_radians(), a[2].to_radians())
        }
    })
}

fn vec3(loc: &Locator, v: &Option<SList>, key: &str, what: &str) -> AppResult<Vector<3>> {
    Ok(match v {
        None => Vector::<3>::zeros(),
        Some(v) => Vector::<3>::from(numbers::<3>(loc, v, key, what)?),
    })
}

fn six(loc: &Locator, v: &SList, key: &str, what: &str) -> AppResult<Vector<6>> {
    Ok(Vector::<6>::from(numbers::<6>(loc, v, key, what)?))
}

/// The mount and tool of `[controller.sensor]` or `[sensor]` (table `t`).
fn mount_and_tool(
    loc: &Locator,
    t: &str,
    rpy: &Option<SList>,
    offset: &Option<SList>,
    mass: &Option<Spanned<f64>>,
    com: &Option<SList>,
) -> AppResult<(SensorMount, Option<Tool>)> {
    let mount = SensorMount {
        rotation: rpy_deg(loc, rpy, &format!("{t}.mount_rpy_deg"))?,
        offset: vec3(
            loc,
            offset,
            &format!("{t}.mount_offset"),
            "the sensor origin [x, y, z] in the tip frame [m]",
        )?,
    };
    let tool = match mass {
        None => {
            if let Some(c) = com {
                return Err(loc.err(
                    c.span(),
                    &format!("{t}.tool_com"),
                    "a tool centre of mass needs tool_mass; give both or neither",
                ));
            }
            None
        }
        Some(m) => Some(Tool {
            mass: *m.get_ref(),
            com: vec3(
                loc,
                com,
                &format!("{t}.tool_com"),
                "the tool's centre of mass [x, y, z] in the sensor frame [m]",
            )?,
        }),
    };
    Ok((mount, tool))
}

/// Where the core's sensor configuration sits in a URDF experiment file: `[controller.sensor]`,
/// with the mount and the tool as flat keys.
const SENSOR_TABLE: CoreTable = CoreTable {
    table: "controller.sensor",
    renames: &[
        ("mount.rotation", "controller.sensor.mount_rpy_deg"),
        ("mount.offset", "controller.sensor.mount_offset"),
        ("mount", "controller.sensor.mount_rpy_deg"),
        ("tool.mass", "controller.sensor.tool_mass"),
        ("tool.com", "controller.sensor.tool_com"),
        ("tool", "controller.sensor.tool_mass"),
    ],
};

fn build_controller(
    loc: &Locator,
    c: &RawController,
    threshold: f64,
    names: &[String],
) -> AppResult<(Vec<Method>, ChainControllerSettings)> {
    let n = names.len();
    let (methods, solver, substeps) = controller_cycle(loc, &c.methods, &c.solver, &c.substeps)?;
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
    let mut sensor = SensorConfig::<6>::default();
    if let Some(s) = &c.sensor {
        let t = "controller.sensor";
        let (mount, tool) = mount_and_tool(
            loc,
            t,
            &s.mount_rpy_deg,
            &s.mount_offset,
            &s.tool_mass,
            &s.tool_com,
        )?;
        sensor.mount = Some(mount);
        sensor.tool = tool;
        if let Some(b) = &s.bias {
            sensor.bias = Some(six(
                loc,
                b,
                "controller.sensor.bias",
                "the bias [fx, fy, fz, mx, my, mz] in sensor axes [N, N·m]",
            )?);
        }
        if let Some(f) = &s.cutoff_hz {
            sensor.cutoff_hz = Some(*f.get_ref());
        }
        if let Some(d) = &s.dead_band {
            let what = "six dead-band widths [N, N·m], each >= 0";
            sensor.dead_band = Some(six(loc, d, "controller.sensor.dead_band", what)?);
        }
        if let Some(k) = &s.keep_axes {
            let items = k.get_ref();
            if items.len() != 6 {
                return Err(loc.err(
                    k.span(),
                    "controller.sensor.keep_axes",
                    format!(
                        "has {} entries; expected 6 booleans [fx, fy, fz, mx, my, mz] (base axes)",
                        items.len()
                    ),
                ));
            }
            sensor.keep_axes = Some(std::array::from_fn(|i| *items[i].get_ref()));
        }
        if let Some(m) = &s.max_force {
            sensor.max_force = Some(*m.get_ref());
        }
        // The values are the core's to check; its paths name the file's keys.
        sensor.validate().map_err(|e| loc.core_err(&e, &SENSOR_TABLE))?;
    }
    let (mut max_velocity, mut max_acceleration) = (None, None);
    if let Some(l) = &c.limits {
        if let Some(v) = &l.max_velocity {
            max_velocity = Some(joint_list(
                loc,
                v,
                "controller.limits.max_velocity",
                n,
                "joint velocity limits [rad/s], each > 0",
                positive,
            )?);
        }
        if let Some(a) = &l.max_acceleration {
            max_acceleration = Some(joint_list(
                loc,
                a,
                "controller.limits.max_acceleration",
                n,
                "joint acceleration limits [rad/s²], each > 0",
                positive,
            )?);
        }
    }
    Ok((
        methods,
        ChainControllerSettings {
            solver,
            substeps,
            sensor,
            max_velocity,
            max_acceleration,
            singularity_threshold: threshold,
            singularity_warning: warning,
        },
    ))
}

/// Applies the per-joint table `t` (keyed by joint name) at `key` through `set`; an unknown
/// joint is an error at that entry.
fn per_joint(
    loc: &Locator,
    t: &Option<JointTable>,
    key: &str,
    names: &[String],
    what: &str,
    check: crate::io::toml_util::Check,
    set: &mut dyn FnMut(usize, f64),
) -> AppResult<()> {
    let Some(t) = t else { return Ok(()) };
    for (joint, v) in t.get_ref() {
        let k = format!("{key}.{joint}");
        let Some(i) = names.iter().position(|n| n == joint) else {
            return Err(loc.err(
                v.span(),
                &k,
                format!(
                    "`{joint}` is not a moving joint of the chain; its joints are {}",
                    names.join(", ")
                ),
            ));
        };
        set(i, check(loc, v, &k, what)?);
    }
    Ok(())
}

fn build_plant(
    loc: &Locator,
    p: &RawPlant,
    chain: &AnyChain,
    names: &[String],
) -> AppResult<ChainPlantSettings> {
    let (kind, timing, _) = plant_timing(
        loc,
        &PlantKeys {
            kind: &p.kind,
            plant_step: &p.plant_step,
            control_period: &p.control_period,
            solver: &p.solver,
        },
    )?;
    let n = names.len();
    let mut drives = vec![ChainDrive::default(); n];
    per_joint(
        loc,
        &p.viscous_friction,
        "plant.viscous_friction",
        names,
        "a viscous friction coefficient [N·m·s/rad] >= 0",
        non_negative,
        &mut |i, v| drives[i].viscous = v,
    )?;
    per_joint(
        loc,
        &p.coulomb_friction,
        "plant.coulomb_friction",
        names,
        "a Coulomb friction torque [N·m] >= 0",
        non_negative,
        &mut |i, v| drives[i].coulomb = v,
    )?;
    per_joint(
        loc,
        &p.armature,
        "plant.armature",
        names,
        "a reflected rotor inertia [kg·m²] >= 0",
        non_negative,
        &mut |i, v| drives[i].armature = v,
    )?;
    let (mut effort_limits, mut velocity_limits): (Vec<f64>, Vec<f64>) = with_chain!(chain, c, _N => (
        c.joint_limits().iter().map(|l| l.effort).collect(),
        c.joint_limits().iter().map(|l| l.velocity).collect(),
    ));
    // A URDF effort or velocity limit of 0 means "not given" in many files: no limit.
    for v in effort_limits.iter_mut().chain(velocity_limits.iter_mut()) {
        if !(*v > 0.0) {
            *v = f64::INFINITY;
        }
    }
    per_joint(
        loc,
        &p.effort_limit,
        "plant.effort_limit",
        names,
        "an effort limit [N·m] > 0",
        positive,
        &mut |i, v| effort_limits[i] = v,
    )?;
    per_joint(
        loc,
        &p.velocity_limit,
        "plant.velocity_limit",
        names,
        "a velocity limit [rad/s] > 0",
        positive,
        &mut |i, v| velocity_limits[i] = v,
    )?;
    let coulomb_smoothing = match &p.coulomb_smoothing {
        None => 0.01,
        Some(v) => positive(loc, v, "plant.coulomb_smoothing", "a velocity scale [rad/s] > 0")?,
    };
    let pc = &p.position_controller;
    let key = "plant.position_controller";
    let natural_frequency = positive(
        loc,
        &pc.natural_frequency,
        &format!("{key}.natural_frequency"),
        "a closed-loop natural frequency ω_n [rad/s] > 0",
    )?;
    let damping_ratio = positive(
        loc,
        &pc.damping_ratio,
        &format!("{key}.damping_ratio"),
        "a damping ratio ζ > 0",
    )?;
    PositionGains {
        natural_frequency: [natural_frequency; 2],
        damping_ratio: [damping_ratio; 2],
    }
    .check_sampled_stability(timing.control_period)
    .map_err(|e| {
        loc.err(
            pc.natural_frequency.span(),
            &format!("{key}.natural_frequency"),
            core_reason(&e),
        )
    })?;
    Ok(ChainPlantSettings {
        kind,
        timing,
        drives,
        coulomb_smoothing,
        effort_limits,
        velocity_limits,
        natural_frequency,
        damping_ratio,
    })
}

fn build_operator(loc: &Locator, o: &RawOperator) -> AppResult<Operator3> {
    let k = |name: &str| format!("operator.{name}");
    let d = numbers::<3>(
        loc,
        &o.direction,
        &k("direction"),
        "a non-zero push direction [ux, uy, uz] in base axes",
    )?;
    let u = Vector::<3>::from(d);
    let norm = u.norm();
    if !(norm > 1e-12) {
        return Err(loc.err(
            o.direction.span(),
            &k("direction"),
            "is zero; expected a non-zero push direction [ux, uy, uz]",
        ));
    }
    // The hand's profile along its own push axis; the 3-D direction is applied by the run.
    let hand = hand_params(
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
        Vector::<2>::new(1.0, 0.0),
    )?;
    Ok(Operator3 {
        hand,
        direction: u / norm,
        twist: vec3(
            loc,
            &o.twist,
            &k("twist"),
            "a moment [mx, my, mz] in base axes [N·m]",
        )?,
    })
}

fn build_sim_sensor(loc: &Locator, s: &RawSimSensor) -> AppResult<SimSensor> {
    let (mount, tool) = mount_and_tool(
        loc,
        "sensor",
        &s.mount_rpy_deg,
        &s.mount_offset,
        &s.tool_mass,
        &s.tool_com,
    )?;
    let seed = *s.seed.get_ref();
    if seed < 0 {
        return Err(loc.err(
            s.seed.span(),
            "sensor.seed",
            format!("{seed} is negative; expected a seed >= 0"),
        ));
    }
    let noise_std = six(
        loc,
        &s.noise_std,
        "sensor.noise_std",
        "six noise standard deviations [N, N·m], each >= 0",
    )?;
    if noise_std.iter().any(|v| *v < 0.0) {
        return Err(loc.err(
            s.noise_std.span(),
            "sensor.noise_std",
            "has a negative standard deviation; expected six values >= 0",
        ));
    }
    Ok(SimSensor {
        mount,
        tool: tool.unwrap_or_default(),
        bias: six(
            loc,
            &s.bias,
            "sensor.bias",
            "the bias [fx, fy, fz, mx, my, mz] in sensor axes [N, N·m]",
        )?,
        noise_std,
        seed: seed as u64,
    })
}
