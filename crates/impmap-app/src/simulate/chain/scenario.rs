//! URDF scenario files: a serial chain read from a URDF, a pose, position or planar task, its
//! N-joint equilibrium, 3×3 or 6×6 Cartesian gains, null-space gains for a redundant arm, and
//! force/moment pulses. The same format family as the planar scenarios (`[simulation]` is
//! shared key by key); unknown keys are errors, and every error names file, line and key.
//!
//! The format is documented key by key in `scenarios/ur5-pose.toml`.

// `!(x > t)` is deliberate: it is true for NaN, which must count as failing.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::error::{AppError, AppResult};
use crate::io::provenance::LogRecord;
use crate::io::toml_util::{core_message, core_reason, file_name, finite, numbers, CoreTable, Locator};
use crate::simulate::scenario::{build_simulation, pulse_shape, RawSimulation, SimulationParts};
use impmap::control::damping_from_ratio;
use impmap::force::{ForceProfile, ForceSegment, PulseShape};
use impmap::integrate::Solver;
use impmap::law::nullspace::NullSpaceGains;
use impmap::mapping::Method;
use impmap::robot::{
    chain_from_urdf_str, AnyChain, Chain, ChainSelection, JointKind, PlanarChain, SerialChain,
};
use impmap::{with_chain, CartesianGains, CartesianImpedance, Matrix, Vector};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// The task a URDF scenario controls.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TaskKind {
    /// The tip's full pose on SE(3): `[p; log(R R₀ᵀ)^∨]`, 6-D; wrench `[f; m]` [N, N·m].
    Pose,
    /// The tip's position `p` [m], 3-D; force `f` [N].
    Position,
    /// The tip's `(x, y)` [m] in the base plane, for chains whose joints all turn about the
    /// base z axis (the paper's planar setting); force `(Fx, Fy)` [N].
    Planar,
}

impl TaskKind {
    /// The name used in scenario files (`"pose"`, `"position"`, `"planar"`).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            TaskKind::Pose => "pose",
            TaskKind::Position => "position",
            TaskKind::Planar => "planar",
        }
    }

    /// Task dimension `M`: 6, 3 or 2.
    #[must_use]
    pub const fn dim(self) -> usize {
        match self {
            TaskKind::Pose => 6,
            TaskKind::Position => 3,
            TaskKind::Planar => 2,
        }
    }

    /// Names of the task coordinates, as in CSV headers: `x, y, z, rx, ry, rz` (position [m],
    /// then the rotation vector [rad]) for a pose; `x, y, z`; `x, y`.
    #[must_use]
    pub fn coordinates(self) -> Vec<String> {
        ["x", "y", "z", "rx", "ry", "rz"][..self.dim()]
            .iter()
            .map(|s| (*s).to_string())
            .collect()
    }
}

/// The Cartesian gains of a URDF scenario, sized by its task (built once per scenario, so the
/// variants' sizes do not matter).
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(clippy::large_enum_variant)]
pub enum TaskGains {
    /// 6×6, `[linear; angular]`.
    Pose(CartesianGains<6>),
    /// 3×3.
    Position(CartesianGains<3>),
    /// 2×2.
    Planar(CartesianGains<2>),
}

/// Null-space gains `M_n`, `D_n`, `K_n` of a redundant arm, `N×N` row-major each
/// [kg·m², N·m·s/rad, N·m/rad].
#[derive(Debug, Clone, PartialEq)]
pub struct NullSpaceSpec {
    /// `M_n`, row-major.
    pub mass: Vec<f64>,
    /// `D_n`, row-major.
    pub damping: Vec<f64>,
    /// `K_n`, row-major.
    pub stiffness: Vec<f64>,
}

impl NullSpaceSpec {
    /// The validated gains for `N` joints.
    ///
    /// # Errors
    /// The core's [`impmap::Error::InvalidGain`] when a matrix is not symmetric positive
    /// (semi-)definite, or the sizes are not `N×N`.
    pub fn gains<const N: usize>(&self) -> impmap::Result<NullSpaceGains<N>> {
        if self.mass.len() != N * N {
            return Err(impmap::Error::InvalidParameter {
                field: "nullspace".into(),
                reason: format!("the gains are {} numbers; expected {N}×{N}", self.mass.len()),
            });
        }
        let m = |v: &[f64]| Matrix::<N, N>::from_row_slice(v);
        NullSpaceGains::new(m(&self.mass), m(&self.damping), m(&self.stiffness))
    }
}

/// One force pulse of a URDF scenario: a shape over `[start, start + duration]` [s] scaling a
/// wrench `[f; m]` ([N], [N·m], base axes, at the tip).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WrenchPulse {
    /// Pulse shape.
    pub shape: PulseShape,
    /// Start time [s].
    pub start: f64,
    /// Duration [s].
    pub duration: f64,
    /// Peak wrench `[fx, fy, fz, mx, my, mz]`.
    pub wrench: [f64; 6],
}

/// A validated URDF scenario: everything a run needs, in SI units (angles in radians).
#[derive(Debug, Clone)]
pub struct ChainScenario {
    /// Scenario name (the file's `name`, else the file stem).
    pub name: String,
    /// Free-text description (may be empty).
    pub description: String,
    /// Where it came from, as shown in messages.
    pub file: String,
    /// The TOML text it was parsed from.
    pub toml: String,
    /// The URDF file, resolved against the scenario's folder.
    pub urdf: PathBuf,
    /// Size, lines and SHA-256 of the URDF, for the summary's provenance.
    pub urdf_record: LogRecord,
    /// Base link (`None`: the URDF's root).
    pub base: Option<String>,
    /// Tip link.
    pub tip: String,
    /// Locked joints and their values [rad or m].
    pub lock: BTreeMap<String, f64>,
    /// The compiled chain.
    pub chain: AnyChain,
    /// The task.
    pub task: TaskKind,
    /// Equilibrium (initial) joint positions `θ₀`, `N` of them [rad, or m for prismatic].
    pub equilibrium: Vec<f64>,
    /// Validated Cartesian gains, sized by the task.
    pub gains: TaskGains,
    /// Null-space gains; `Some` exactly for a redundant arm (`N > M`).
    pub nullspace: Option<NullSpaceSpec>,
    /// The force pulses.
    pub pulses: Vec<WrenchPulse>,
    /// Fixed-step solver.
    pub solver: Solver,
    /// Step size `h` [s].
    pub step: f64,
    /// End time [s].
    pub end_time: f64,
    /// Output interval [s], a whole multiple of `h`.
    pub output_interval: f64,
    /// Joint models run beside the CIC reference, in file order.
    pub methods: Vec<Method>,
    /// Singularity threshold of the joint models (dimensionless).
    pub singularity_threshold: f64,
    /// 1-based line of `simulation.step`, for the stability preflight's messages.
    pub step_line: usize,
    /// 1-based line of each force pulse's `duration`.
    pub pulse_lines: Vec<usize>,
}

impl ChainScenario {
    /// What the stability and pulse preflight needs ([`crate::verdict::preflight`]).
    #[must_use]
    pub fn preflight(&self) -> crate::verdict::Preflight<'_> {
        use impmap::integrate::stability::check;
        let stability = match &self.gains {
            TaskGains::Pose(g) => check(self.solver, self.step, g),
            TaskGains::Position(g) => check(self.solver, self.step, g),
            TaskGains::Planar(g) => check(self.solver, self.step, g),
        };
        crate::verdict::Preflight {
            file: &self.file,
            step_line: self.step_line,
            solver: self.solver,
            step: self.step,
            steps: self.steps(),
            stability,
            pulses: self
                .pulses
                .iter()
                .zip(&self.pulse_lines)
                .enumerate()
                .map(|(i, (p, &line))| (i, line, p.duration))
                .collect(),
            log_interval: None,
        }
    }

    /// Whether scenario text `src` describes a URDF robot (`[robot]` has a `urdf` key); such
    /// text is read by [`ChainScenario::parse`], the rest by the planar reader.
    #[must_use]
    pub fn is_urdf_scenario(src: &str) -> bool {
        toml::from_str::<toml::Table>(src).is_ok_and(|t| {
            t.get("robot")
                .and_then(toml::Value::as_table)
                .is_some_and(|r| r.contains_key("urdf"))
        })
    }

    /// Reads and validates the scenario file at `path`; the URDF path is resolved against the
    /// file's folder.
    ///
    /// # Errors
    /// [`AppError::Io`] when the file cannot be read; see [`ChainScenario::parse`].
    pub fn load(path: &Path) -> AppResult<Self> {
        crate::io::toml_util::load_named(path, Self::parse, |s| &mut s.name)
    }

    /// Parses and validates scenario text `src`; `file` labels messages, `base_dir` resolves
    /// the URDF path (the current folder when `None`).
    ///
    /// # Errors
    /// [`AppError::Scenario`] naming file, line and key, for the scenario and for a URDF that
    /// cannot be read or has no such chain.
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

    /// Number of integration steps, `round(end_time / h)`.
    #[must_use]
    pub fn steps(&self) -> u64 {
        (self.end_time / self.step).round() as u64
    }

    /// Steps between two output samples (≥ 1).
    #[must_use]
    pub fn output_stride(&self) -> u64 {
        ((self.output_interval / self.step).round() as u64).max(1)
    }

    /// The force windows `[start, end]` [s], one per pulse.
    #[must_use]
    pub fn windows(&self) -> Vec<(f64, f64)> {
        self.pulses
            .iter()
            .map(|p| (p.start, p.start + p.duration))
            .collect()
    }

    /// The force profile in the task's `M` coordinates: the wrench's first `M` components
    /// (`[f; m]` for a pose, `f` for a position, `(fx, fy)` for a planar task).
    ///
    /// # Errors
    /// [`impmap::Error::InvalidParameter`] for `M` other than the task's dimension, or a zero
    /// wrench (refused when the file is read).
    pub fn force_profile<const M: usize>(&self) -> impmap::Result<ForceProfile<M>> {
        let mut segs = Vec::with_capacity(self.pulses.len());
        for p in &self.pulses {
            let w = Vector::<M>::from_fn(|i, _| p.wrench[i]);
            segs.push(ForceSegment::new(p.shape, p.start, p.duration, w.norm(), w)?);
        }
        Ok(ForceProfile::new(segs))
    }
}

// ---------------------------------------------------------------------------------------------
// Raw (spanned) form

type SList = Spanned<Vec<Spanned<f64>>>;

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
    force: RawForce,
    simulation: RawSimulation,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRobot {
    pub(crate) urdf: Spanned<String>,
    pub(crate) base: Option<Spanned<String>>,
    pub(crate) tip: Spanned<String>,
    pub(crate) lock: Option<Spanned<BTreeMap<String, Spanned<f64>>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawTask {
    pub(crate) kind: Spanned<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawEquilibrium {
    pub(crate) unit: Spanned<String>,
    pub(crate) joints: SList,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawGains {
    mass: Spanned<toml::Value>,
    damping: Option<Spanned<toml::Value>>,
    damping_ratio: Option<Spanned<f64>>,
    stiffness: Spanned<toml::Value>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawNullSpace {
    mass: Spanned<toml::Value>,
    damping: Spanned<toml::Value>,
    stiffness: Spanned<toml::Value>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawForce {
    segments: Option<Vec<RawSegment>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSegment {
    shape: Spanned<String>,
    start: Spanned<f64>,
    duration: Spanned<f64>,
    rise: Option<Spanned<f64>>,
    force: Option<SList>,
    moment: Option<SList>,
    amplitude: Option<Spanned<f64>>,
    direction: Option<SList>,
}

// ---------------------------------------------------------------------------------------------
// Validation

fn build(loc: &Locator, raw: Raw, base_dir: Option<&Path>) -> AppResult<ChainScenario> {
    let name = file_name(loc, &raw.name, "ur5-pose")?;
    let SimulationParts {
        solver,
        step,
        end_time,
        output_interval,
        methods,
        singularity_threshold: threshold,
    } = build_simulation(loc, &raw.simulation)?;
    let ArmParts {
        urdf,
        urdf_record,
        chain,
        lock,
        task,
        equilibrium,
        gains,
        nullspace,
    } = build_arm(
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
    let pulses = build_pulses(loc, &raw.force, task, end_time)?;
    Ok(ChainScenario {
        name,
        description: raw.description.unwrap_or_default(),
        file: loc.file.to_string(),
        toml: loc.src.to_string(),
        urdf,
        urdf_record,
        base: raw.robot.base.as_ref().map(|b| b.get_ref().clone()),
        tip: raw.robot.tip.get_ref().clone(),
        lock,
        chain,
        task,
        equilibrium,
        gains,
        nullspace,
        pulses,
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

/// The arm tables every URDF file shares (`[robot]`, `[task]`, `[equilibrium]`, `[gains]`,
/// `[nullspace]`), as read.
pub(crate) struct ArmTables<'a> {
    pub(crate) robot: &'a RawRobot,
    pub(crate) task: &'a RawTask,
    pub(crate) equilibrium: &'a RawEquilibrium,
    pub(crate) gains: &'a RawGains,
    pub(crate) nullspace: Option<&'a RawNullSpace>,
}

/// The validated arm of a URDF file: the chain (normalised at `θ₀`), its task, equilibrium,
/// gains and null-space gains.
pub(crate) struct ArmParts {
    pub(crate) urdf: PathBuf,
    pub(crate) urdf_record: LogRecord,
    pub(crate) chain: AnyChain,
    pub(crate) lock: BTreeMap<String, f64>,
    pub(crate) task: TaskKind,
    pub(crate) equilibrium: Vec<f64>,
    pub(crate) gains: TaskGains,
    pub(crate) nullspace: Option<NullSpaceSpec>,
}

/// Reads and checks the arm tables `t`; `threshold` is the singularity threshold `θ₀` must
/// lie above, `base_dir` resolves the URDF path.
///
/// # Errors
/// [`AppError::Scenario`] naming file, line and key.
pub(crate) fn build_arm(
    loc: &Locator,
    t: ArmTables<'_>,
    threshold: f64,
    base_dir: Option<&Path>,
) -> AppResult<ArmParts> {
    let (urdf, urdf_record, chain, lock) = build_chain(loc, t.robot, base_dir)?;
    let task = task_kind(loc, t.task)?;
    let n = chain.dof();
    let m = task.dim();
    if n < m {
        return Err(loc.err(
            t.task.kind.span(),
            "task.kind",
            format!(
                "the chain has {n} moving joint(s), fewer than the {m} coordinates of a {} task; choose a smaller task (\"position\", \"planar\") or a longer chain",
                task.name()
            ),
        ));
    }
    if task == TaskKind::Planar {
        with_chain!(&chain, c, _N => planar_task(c).map(|_| ()))
            .map_err(|e| loc.err(t.task.kind.span(), "task.kind", core_reason(&e)))?;
    }
    let equilibrium = build_equilibrium(loc, t.equilibrium, &chain)?;
    // The singularity measure is normalised at θ₀: 1 there, 0 at a singularity, so the
    // threshold is a fraction of the equilibrium's dexterity whatever the arm.
    let chain = chain.with_reference(&equilibrium).map_err(|e| {
        loc.err(
            t.equilibrium.joints.span(),
            "equilibrium.joints",
            format!(
                "{}; move the joints away from the singular configuration",
                core_reason(&e)
            ),
        )
    })?;
    let gains = build_gains(loc, t.gains, task)?;
    let nullspace = match (t.nullspace, n > m) {
        (Some(ns), true) => Some(build_nullspace(loc, ns, n)?),
        (None, true) => {
            return Err(loc.table_err(
                "task",
                format!(
                    "the arm is redundant ({n} joints for {m} task coordinates): Jᵀ M_x J is singular (rank {m} of {n}), so the joint models need a null-space impedance; add a [nullspace] table with mass, damping and stiffness (a scalar, {n} diagonal values or an {n}×{n} matrix each)"
                ),
            ))
        }
        (Some(ns), false) => {
            return Err(loc.err(
                ns.mass.span(),
                "nullspace",
                format!("the arm is not redundant ({n} joints for {m} task coordinates), so it has no null space; remove [nullspace]"),
            ))
        }
        (None, false) => None,
    };
    check_equilibrium(loc, t.equilibrium, &chain, task, &equilibrium, threshold)?;
    Ok(ArmParts {
        urdf,
        urdf_record,
        chain,
        lock,
        task,
        equilibrium,
        gains,
        nullspace,
    })
}

type ChainParts = (PathBuf, LogRecord, AnyChain, BTreeMap<String, f64>);

fn build_chain(loc: &Locator, r: &RawRobot, base_dir: Option<&Path>) -> AppResult<ChainParts> {
    let rel = r.urdf.get_ref();
    if rel.trim().is_empty() {
        return Err(loc.err(r.urdf.span(), "robot.urdf", "must name a URDF file"));
    }
    let path = match base_dir {
        Some(d) if Path::new(rel).is_relative() => d.join(rel),
        _ => PathBuf::from(rel),
    };
    let text = crate::io::input::read_input_text(&path).map_err(|e| {
        let why = match e {
            AppError::Io { source, .. } => format!("cannot read {}: {source}", path.display()),
            e => e.to_string(),
        };
        loc.err(
            r.urdf.span(),
            "robot.urdf",
            format!("{why}; the path is relative to the scenario file"),
        )
    })?;
    let mut lock = BTreeMap::new();
    if let Some(l) = &r.lock {
        for (k, v) in l.get_ref() {
            let value = finite(loc, v, &format!("robot.lock.{k}"), "a joint value [rad or m]")?;
            lock.insert(k.clone(), value);
        }
    }
    let sel = ChainSelection {
        base: r.base.as_ref().map(|b| b.get_ref().clone()),
        tip: r.tip.get_ref().clone(),
        lock: lock.clone().into_iter().collect(),
    };
    let spec = chain_from_urdf_str(&text, &path.display().to_string(), &sel).map_err(|e| {
        let msg = e.to_string();
        // Point at the key the URDF error is about: a link, a locked joint, else the file.
        let (span, key) = if msg.contains(&format!("`{}`", sel.tip)) {
            (r.tip.span(), "robot.tip")
        } else if let Some(b) = r
            .base
            .as_ref()
            .filter(|b| msg.contains(&format!("`{}`", b.get_ref())))
        {
            (b.span(), "robot.base")
        } else if let Some(l) = r
            .lock
            .as_ref()
            .filter(|l| l.get_ref().keys().any(|k| msg.contains(k.as_str())))
        {
            (l.span(), "robot.lock")
        } else {
            (r.urdf.span(), "robot.urdf")
        };
        loc.err(span, key, msg)
    })?;
    let chain = AnyChain::new(&spec).map_err(|e| loc.err(r.urdf.span(), "robot.urdf", core_reason(&e)))?;
    let record = LogRecord::of(&path.display().to_string(), text.as_bytes());
    Ok((path, record, chain, lock))
}

fn task_kind(loc: &Locator, t: &RawTask) -> AppResult<TaskKind> {
    match t.kind.get_ref().as_str() {
        "pose" => Ok(TaskKind::Pose),
        "position" => Ok(TaskKind::Position),
        "planar" => Ok(TaskKind::Planar),
        other => Err(loc.err(
            t.kind.span(),
            "task.kind",
            format!("unknown task `{other}`; valid tasks: \"pose\" (position and orientation, 6-D), \"position\" (3-D), \"planar\" (x, y; joints about the base z axis)"),
        )),
    }
}

/// The equilibrium `θ₀` in SI units: revolute joints in `unit`, prismatic joints in metres.
fn build_equilibrium(loc: &Locator, e: &RawEquilibrium, chain: &AnyChain) -> AppResult<Vec<f64>> {
    let scale = match e.unit.get_ref().as_str() {
        "deg" => std::f64::consts::PI / 180.0,
        "rad" => 1.0,
        other => {
            return Err(loc.err(
                e.unit.span(),
                "equilibrium.unit",
                format!("unknown unit `{other}`; valid units: \"deg\", \"rad\" (prismatic joints are always in metres)"),
            ))
        }
    };
    let n = chain.dof();
    let values = e.joints.get_ref();
    if values.len() != n {
        return Err(loc.err(
            e.joints.span(),
            "equilibrium.joints",
            format!(
                "has {} values; the chain has {n} moving joints ({}), so give {n}",
                values.len(),
                chain.joint_names().join(", ")
            ),
        ));
    }
    let kinds: Vec<JointKind> = with_chain!(chain, c, _N => c.joint_kinds().to_vec());
    let limits: Vec<(f64, f64)> =
        with_chain!(chain, c, _N => c.joint_limits().iter().map(|l| (l.lower, l.upper)).collect());
    let mut q = Vec::with_capacity(n);
    for (i, v) in values.iter().enumerate() {
        let key = format!("equilibrium.joints[{i}]");
        let x = finite(loc, v, &key, "a joint position")?;
        let si = if kinds[i] == JointKind::Revolute {
            x * scale
        } else {
            x
        };
        let (lo, hi) = limits[i];
        if !(si >= lo - 1e-12 && si <= hi + 1e-12) {
            return Err(loc.err(
                v.span(),
                &key,
                format!(
                    "joint `{}` at {si:.6} is outside its URDF limits [{lo:.6}, {hi:.6}] ({})",
                    chain.joint_names()[i],
                    if kinds[i] == JointKind::Revolute {
                        "rad"
                    } else {
                        "m"
                    }
                ),
            ));
        }
        q.push(si);
    }
    Ok(q)
}

/// The singularity measure of the task at `θ₀` must lie above `threshold`, and a planar task
/// needs a planar chain.
fn check_equilibrium(
    loc: &Locator,
    e: &RawEquilibrium,
    chain: &AnyChain,
    task: TaskKind,
    q: &[f64],
    threshold: f64,
) -> AppResult<()> {
    let measure = with_chain!(chain, c, N => {
        let q0 = Vector::<N>::from_column_slice(q);
        measure_at(c, task, &q0).map_err(|msg| loc.table_err("task", msg))?
    });
    if !(measure > threshold) {
        return Err(loc.err(
            e.joints.span(),
            "equilibrium.joints",
            format!(
                "the pose is singular for the {} task: its singularity measure {measure:.3e} is at or below the threshold {threshold:.3e}; move the joints away from the singular configuration",
                task.name()
            ),
        ));
    }
    Ok(())
}

/// The singularity measure of `task` on `c` at `q` (see [`SerialChain::singularity_measure`]).
fn measure_at<const N: usize>(c: &Chain<N>, task: TaskKind, q: &Vector<N>) -> Result<f64, String> {
    Ok(match task {
        TaskKind::Pose => SerialChain::<N, 6>::singularity_measure(c, &c.jacobian6(q)),
        TaskKind::Position => {
            let j: Matrix<3, N> = SerialChain::<N, 3>::jacobian(c, q);
            SerialChain::<N, 3>::singularity_measure(c, &j)
        }
        TaskKind::Planar => {
            let p = planar_task(c).map_err(|e| core_reason(&e))?;
            p.singularity_measure(&p.jacobian(q))
        }
    })
}

fn build_gains(loc: &Locator, g: &RawGains, task: TaskKind) -> AppResult<TaskGains> {
    Ok(match task {
        TaskKind::Pose => TaskGains::Pose(gains_of::<6>(loc, g)?),
        TaskKind::Position => TaskGains::Position(gains_of::<3>(loc, g)?),
        TaskKind::Planar => TaskGains::Planar(gains_of::<2>(loc, g)?),
    })
}

fn gains_of<const D: usize>(loc: &Locator, g: &RawGains) -> AppResult<CartesianGains<D>> {
    let m = |v: &Spanned<toml::Value>, key: &str| -> AppResult<Matrix<D, D>> {
        square(loc, v, key, D, false).map(|e| Matrix::<D, D>::from_row_slice(&e))
    };
    let mass = m(&g.mass, "gains.mass")?;
    let stiffness = m(&g.stiffness, "gains.stiffness")?;
    let damping = match (&g.damping, &g.damping_ratio) {
        (Some(d), None) => m(d, "gains.damping")?,
        (None, Some(z)) => {
            let zeta = finite(loc, z, "gains.damping_ratio", "a damping ratio ζ >= 0")?;
            damping_from_ratio(&mass, &stiffness, zeta).map_err(|e| gain_error(loc, g, &e, Some(z.span())))?
        }
        (Some(d), Some(_)) => return Err(loc.err(
            d.span(),
            "gains.damping",
            "give either damping (a matrix) or damping_ratio (ζ, designed from mass and stiffness), not both",
        )),
        (None, None) => return Err(loc.table_err(
            "gains",
            "needs damping (a matrix [N·s/m; N·m·s/rad]) or damping_ratio (ζ, e.g. 1 for critical damping)",
        )),
    };
    CartesianGains::new(CartesianImpedance {
        mass,
        damping,
        stiffness,
    })
    .map_err(|e| gain_error(loc, g, &e, None))
}

fn gain_error(loc: &Locator, g: &RawGains, e: &impmap::Error, ratio: Option<Range<usize>>) -> AppError {
    match (e, ratio) {
        // `D_x` from a damping ratio: the file's key is the ratio.
        (impmap::Error::InvalidGain { field, .. }, Some(span))
            if g.damping.is_none() && field.leaf() == "damping" =>
        {
            loc.err(span, "gains.damping", core_message(e))
        }
        (impmap::Error::InvalidGain { .. }, _) => loc.core_err(e, &CoreTable::at("gains")),
        (other, Some(span)) => loc.err(span, "gains.damping_ratio", core_reason(other)),
        (other, None) => loc.table_err("gains", other.to_string()),
    }
}

fn build_nullspace(loc: &Locator, ns: &RawNullSpace, n: usize) -> AppResult<NullSpaceSpec> {
    let spec = NullSpaceSpec {
        mass: square(loc, &ns.mass, "nullspace.mass", n, true)?,
        damping: square(loc, &ns.damping, "nullspace.damping", n, true)?,
        stiffness: square(loc, &ns.stiffness, "nullspace.stiffness", n, true)?,
    };
    let check = with_chain_n(n, &spec);
    check.map_err(|e| match e {
        impmap::Error::InvalidGain { .. } => loc.core_err(&e, &CoreTable::at("")),
        other => loc.err(ns.mass.span(), "nullspace", core_reason(&other)),
    })?;
    Ok(spec)
}

/// Validates `spec` as `NullSpaceGains<n>`.
fn with_chain_n(n: usize, spec: &NullSpaceSpec) -> impmap::Result<()> {
    match n {
        1 => spec.gains::<1>().map(|_| ()),
        2 => spec.gains::<2>().map(|_| ()),
        3 => spec.gains::<3>().map(|_| ()),
        4 => spec.gains::<4>().map(|_| ()),
        5 => spec.gains::<5>().map(|_| ()),
        6 => spec.gains::<6>().map(|_| ()),
        _ => spec.gains::<7>().map(|_| ()),
    }
}

/// A number of a TOML value (integers and floats).
fn num(x: &toml::Value) -> Option<f64> {
    match x {
        toml::Value::Integer(i) => Some(*i as f64),
        toml::Value::Float(f) => Some(*f),
        _ => None,
    }
}

/// A `d×d` matrix given as a diagonal `[a₁, …, a_d]`, a full matrix `[[…], …]` (rows), or,
/// when `scalar` is allowed, one number `a` (`a I`); row-major.
fn square(loc: &Locator, v: &Spanned<toml::Value>, key: &str, d: usize, scalar: bool) -> AppResult<Vec<f64>> {
    let shape_msg = format!(
        "expected {}a diagonal of {d} numbers [a1, …, a{d}] or a full {d}×{d} matrix of numbers (rows)",
        if scalar {
            "one number (times the identity), "
        } else {
            ""
        }
    );
    let mut out = vec![0.0; d * d];
    match v.get_ref() {
        x if scalar && num(x).is_some() => {
            let a = num(x).unwrap_or(f64::NAN);
            for i in 0..d {
                out[i * d + i] = a;
            }
        }
        toml::Value::Array(items) if items.len() == d && items.iter().all(|x| num(x).is_some()) => {
            for (i, x) in items.iter().enumerate() {
                out[i * d + i] = num(x).unwrap_or(f64::NAN);
            }
        }
        toml::Value::Array(items)
            if items.len() == d
                && items
                    .iter()
                    .all(|r| matches!(r, toml::Value::Array(row) if row.len() == d && row.iter().all(|x| num(x).is_some()))) =>
        {
            for (i, row) in items.iter().filter_map(toml::Value::as_array).enumerate() {
                for (j, x) in row.iter().enumerate() {
                    out[i * d + j] = num(x).unwrap_or(f64::NAN);
                }
            }
        }
        toml::Value::Array(items) => {
            return Err(loc.err(
                v.span(),
                key,
                format!("has {} entries of the wrong shape; {shape_msg}", items.len()),
            ))
        }
        _ => return Err(loc.err(v.span(), key, shape_msg)),
    }
    // Finiteness and definiteness are the core's (`CartesianGains::new`,
    // `NullSpaceGains::new`), located by the element's path.
    Ok(out)
}

fn build_pulses(loc: &Locator, f: &RawForce, task: TaskKind, end_time: f64) -> AppResult<Vec<WrenchPulse>> {
    let Some(segs) = &f.segments else {
        return Err(loc.table_err(
            "force",
            "needs [[force.segments]] tables, each with shape, start, duration and force = [fx, fy, fz] [N] (and moment = [mx, my, mz] [N·m] for a pose task)",
        ));
    };
    let mut out = Vec::with_capacity(segs.len());
    for (i, s) in segs.iter().enumerate() {
        let key = |k: &str| format!("force.segments[{i}].{k}");
        let shape = pulse_shape(loc, &s.shape, &s.rise, i)?;
        let start = finite(loc, &s.start, &key("start"), "a start time [s]")?;
        let duration = finite(loc, &s.duration, &key("duration"), "a duration [s] > 0")?;
        let mut w = [0.0; 6];
        match (&s.force, &s.amplitude, &s.direction) {
            (Some(fv), None, None) => {
                let f = numbers::<3>(loc, fv, &key("force"), "a force [fx, fy, fz] [N]")?;
                w[..3].copy_from_slice(&f);
                if task == TaskKind::Planar && f[2] != 0.0 {
                    return Err(loc.err(
                        fv.span(),
                        &key("force"),
                        "a planar task takes forces in the base x–y plane; fz must be 0",
                    ));
                }
            }
            (None, Some(a), Some(d)) => {
                let a = finite(loc, a, &key("amplitude"), "a peak force [N]")?;
                let dir = d.get_ref();
                if !(dir.len() == 2 || (dir.len() == 3 && task != TaskKind::Planar)) {
                    return Err(loc.err(
                        d.span(),
                        &key("direction"),
                        "expected a direction [ux, uy] (or [ux, uy, uz] for a pose or position task)",
                    ));
                }
                let mut u = [0.0; 3];
                for (k, x) in dir.iter().enumerate() {
                    u[k] = finite(loc, x, &key("direction"), "a non-zero direction")?;
                }
                let norm = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
                if !(norm > 0.0) {
                    return Err(loc.err(
                        d.span(),
                        &key("direction"),
                        "is zero; expected a non-zero direction",
                    ));
                }
                for k in 0..3 {
                    w[k] = a * u[k] / norm;
                }
            }
            (None, None, None) => {
                return Err(loc.err(
                    s.shape.span(),
                    &key("force"),
                    "needs force = [fx, fy, fz] [N], or amplitude [N] with direction [ux, uy]",
                ))
            }
            _ => {
                let span = s.amplitude.as_ref().map_or_else(|| s.shape.span(), Spanned::span);
                return Err(loc.err(
                    span,
                    &key("force"),
                    "give either force = [fx, fy, fz], or amplitude with direction, not both (and amplitude needs direction)",
                ));
            }
        }
        if let Some(mv) = &s.moment {
            if task != TaskKind::Pose {
                return Err(loc.err(
                    mv.span(),
                    &key("moment"),
                    format!("a {} task has no orientation, so it takes no moment; use task kind \"pose\" or remove it", task.name()),
                ));
            }
            let m = numbers::<3>(loc, mv, &key("moment"), "a moment [mx, my, mz] [N·m]")?;
            w[3..].copy_from_slice(&m);
        }
        if w.iter().all(|x| *x == 0.0) {
            return Err(loc.err(
                s.shape.span(),
                &key("force"),
                "the force and moment are both zero, so this pulse never acts",
            ));
        }
        // The core checks shape, start and duration (the same rules as the planar pulses).
        let table = format!("force.segments[{i}]");
        ForceSegment::new(shape, start, duration, 1.0, Vector::<6>::from_column_slice(&w))
            .map_err(|e| loc.core_err(&e, &CoreTable::at(&table)))?;
        if !(start + duration > 0.0 && start < end_time) {
            return Err(loc.err(
                s.start.span(),
                &key("start"),
                format!(
                    "the window [{start}, {}] s lies outside the run [0, {end_time}] s, so this pulse never acts; move it into the run or remove it",
                    start + duration
                ),
            ));
        }
        out.push(WrenchPulse {
            shape,
            start,
            duration,
            wrench: w,
        });
    }
    Ok(out)
}

/// The planar task of `c`, for a `task = "planar"` scenario.
///
/// # Errors
/// The core's error when a joint does not turn about the base z axis.
pub fn planar_task<const N: usize>(c: &Chain<N>) -> impmap::Result<PlanarChain<N>> {
    PlanarChain::new(c.clone())
}
