//! The explorer's state — everything the page's controls set, the object kept in the URL — and
//! its validation into a [`Setup`] the comparison runs.
//!
//! The checks are those of a scenario file (`impmap simulate`), so a state that validates here
//! is a scenario the command line accepts ([`crate::toml::scenario_toml`] writes it), and the
//! numbers are converted exactly as the scenario reader converts them (degrees to radians by
//! `θ · (π / 180)`, the end time rounded to a whole number of steps, the default output
//! interval), so both run the same steps on the same values. On top of that the explorer
//! bounds the run so a page never stalls: at most [`MAX_STEPS`] steps and [`MAX_END_TIME`].

use impmap::control::damping_from_ratio;
use impmap::force::{ForceProfile, ForceSegment, PulseShape};
use impmap::integrate::Solver;
use impmap::robot::{PlanarArm, SerialChain};
use impmap::{CartesianGains, CartesianImpedance, Matrix, Vector};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Most integration steps the explorer runs (the canonical scenario takes 200,000).
pub const MAX_STEPS: f64 = 1e6;

/// Longest run the explorer accepts \[s\] (the canonical scenario lasts 20 s).
pub const MAX_END_TIME: f64 = 120.0;

/// Output interval the scenario reader uses when a file gives none \[s\] (rounded to a whole
/// number of steps), as in `impmap simulate`.
pub const DEFAULT_OUTPUT_INTERVAL: f64 = 0.01;

/// Most force pulses the explorer edits.
pub const MAX_PULSES: usize = 8;

/// `[robot]`: the FUM SCARA, or a planar 2R arm with its own link lengths.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotState {
    /// `"fum-scara"` (l₁ = 0.4 m, l₂ = 0.3 m) or `"planar-2r"`.
    pub kind: String,
    /// `[l₁, l₂]` \[m\]; read for `"planar-2r"` only.
    #[serde(default)]
    pub link_lengths: Option<[f64; 2]>,
}

/// `[gains]`: `M_x` \[kg\], `D_x` \[N·s/m\], `K_x` \[N/m\] as rows `[[a11, a12], [a21, a22]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainsState {
    /// `M_x` \[kg\], symmetric positive definite.
    pub mass: [[f64; 2]; 2],
    /// `D_x` \[N·s/m\], symmetric positive semi-definite; ignored when `damping_ratio` is set.
    pub damping: [[f64; 2]; 2],
    /// `K_x` \[N/m\], symmetric positive semi-definite.
    pub stiffness: [[f64; 2]; 2],
    /// When set, `D_x` gives every mode this damping ratio ζ ≥ 0
    /// ([`impmap::control::damping_from_ratio`]).
    #[serde(default)]
    pub damping_ratio: Option<f64>,
}

/// One `[[force.segments]]` pulse.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PulseState {
    /// `"sin2"`, `"constant"`, `"ramp"` or `"trapezoid"`.
    pub shape: String,
    /// Window start \[s\].
    pub start: f64,
    /// Window length \[s\], > 0.
    pub duration: f64,
    /// Peak magnitude \[N\].
    pub amplitude: f64,
    /// Direction `[ux, uy]`, any non-zero vector (normalised by the core).
    pub direction: [f64; 2],
    /// Rise time \[s\] of a trapezoid; ignored by the other shapes.
    #[serde(default)]
    pub rise: Option<f64>,
}

/// The explorer's whole state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct State {
    /// The robot.
    pub robot: RobotState,
    /// Equilibrium (initial) joint positions θ₀ \[deg\].
    pub equilibrium_deg: [f64; 2],
    /// Cartesian gains.
    pub gains: GainsState,
    /// Force pulses (they add).
    pub force: Vec<PulseState>,
    /// `"ode1"` … `"ode5"`.
    pub solver: String,
    /// Step size h \[s\].
    pub step: f64,
    /// End time \[s\].
    pub end_time: f64,
    /// Singularity threshold of the joint models, in `[0, 1)`.
    pub singularity_threshold: f64,
}

impl State {
    /// The canonical scenario of spec §5 (`scenarios/paper-simulation.toml`).
    #[must_use]
    pub fn canonical() -> Self {
        let diag = |a: f64| [[a, 0.0], [0.0, a]];
        let pulse = |start: f64, direction: [f64; 2]| PulseState {
            shape: "sin2".into(),
            start,
            duration: 5.0,
            amplitude: 20.0,
            direction,
            rise: None,
        };
        Self {
            robot: RobotState {
                kind: "fum-scara".into(),
                link_lengths: None,
            },
            equilibrium_deg: [0.0, 90.0],
            gains: GainsState {
                mass: diag(10.0),
                damping: diag(100.0),
                stiffness: diag(100.0),
                damping_ratio: None,
            },
            force: vec![pulse(0.0, [0.0, -1.0]), pulse(10.0, [-1.0, 0.0])],
            solver: "ode3".into(),
            step: 1e-4,
            end_time: 20.0,
            singularity_threshold: impmap::law::DEFAULT_SINGULARITY_THRESHOLD,
        }
    }

    /// Reads a state from JSON.
    ///
    /// # Errors
    /// A [`StateError`] on `state` saying what could not be read.
    pub fn from_json(text: &str) -> Result<Self, StateError> {
        serde_json::from_str(text).map_err(|e| StateError::new("state", format!("cannot be read: {e}")))
    }

    /// The state as JSON.
    #[must_use]
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }
}

/// A control whose value cannot be run: which (`field`, a dotted key such as `gains.mass` or
/// `force[1].duration`) and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StateError {
    /// The dotted key of the offending value.
    pub field: String,
    /// What is wrong and what would be valid.
    pub message: String,
}

impl StateError {
    /// An error on `field`.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            message: message.into(),
        }
    }
}

impl fmt::Display for StateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}`: {}", self.field, self.message)
    }
}

/// The robot kinds and their scenario names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RobotKind {
    /// The FUM SCARA's planar part.
    FumScara,
    /// A planar 2R arm with its own link lengths.
    Planar2R,
}

impl RobotKind {
    /// The name in scenario files and summaries.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            RobotKind::FumScara => "fum-scara",
            RobotKind::Planar2R => "planar-2r",
        }
    }
}

/// A validated state: what the comparison runs.
#[derive(Debug, Clone)]
pub struct Setup {
    /// Robot kind.
    pub robot_kind: RobotKind,
    /// The arm.
    pub arm: PlanarArm<2>,
    /// θ₀ \[rad\].
    pub equilibrium: Vector<2>,
    /// Validated gains (with `D_x` from the damping ratio when one is set).
    pub gains: CartesianGains<2>,
    /// The force.
    pub force: ForceProfile<2>,
    /// Solver.
    pub solver: Solver,
    /// Step h \[s\].
    pub step: f64,
    /// End time, a whole number of steps \[s\].
    pub end_time: f64,
    /// Integration steps.
    pub steps: u64,
    /// Output interval \[s\].
    pub output_interval: f64,
    /// Steps between two samples.
    pub stride: u64,
    /// Singularity threshold.
    pub singularity_threshold: f64,
    /// What `impmap check` would warn about (a step beyond the stability limit whose growth
    /// stays small, a pulse shorter than four steps).
    pub warnings: Vec<String>,
}

impl Setup {
    /// Error windows: one per pulse, `[start, end]` \[s\].
    #[must_use]
    pub fn windows(&self) -> Vec<(f64, f64)> {
        self.force
            .segments()
            .iter()
            .map(|s| (s.start(), s.end()))
            .collect()
    }
}

fn finite(field: &str, x: f64, what: &str) -> Result<f64, StateError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(StateError::new(
            field,
            format!("{x} is not a finite number; expected {what}"),
        ))
    }
}

fn matrix(m: &[[f64; 2]; 2]) -> Matrix<2, 2> {
    Matrix::<2, 2>::new(m[0][0], m[0][1], m[1][0], m[1][1])
}

/// The solver named `name`.
///
/// # Errors
/// On `solver` when the name is unknown.
pub fn solver_named(name: &str) -> Result<Solver, StateError> {
    Solver::ALL.into_iter().find(|s| s.name() == name).ok_or_else(|| {
        StateError::new(
            "solver",
            format!(
                "unknown solver `{name}`; valid solvers: {}",
                Solver::ALL
                    .map(|s| format!("{} ({})", s.name(), s.label()))
                    .join(", ")
            ),
        )
    })
}

/// The explorer's field name of a core validation error: the core's path (see
/// [`impmap::FieldPath`]) inside the part of the state it validated (`part`: `gains`,
/// `robot`, `force[1]`), without element indices, since the page marks a control group by its
/// field (`gains.mass` for any element of `M_x`, `robot.link_lengths` for either length).
/// Errors without a path name `part` itself.
#[must_use]
pub fn field_of(e: &impmap::Error, part: &str) -> String {
    match e.field().map(impmap::FieldPath::without_indices) {
        Some(path) if !path.is_root() => format!("{part}.{path}"),
        _ => part.to_string(),
    }
}

/// A core validation error as the explorer shows it: on [`field_of`] with the core's reason
/// (and for a gain what the matrix must be).
fn core_error(e: &impmap::Error, part: &str) -> StateError {
    let message = match e {
        impmap::Error::InvalidParameter { reason, .. } => reason.clone(),
        impmap::Error::InvalidGain { field, problem } => {
            format!("the matrix {problem}; {}", gain_need(field.leaf()))
        }
        other => other.to_string(),
    };
    StateError::new(field_of(e, part), message)
}

/// The pulse shape named `name`, with its rise time for a trapezoid.
fn shape_of(p: &PulseState, key: &str) -> Result<PulseShape, StateError> {
    match p.shape.as_str() {
        "sin2" => Ok(PulseShape::Sin2),
        "constant" => Ok(PulseShape::Constant),
        "ramp" => Ok(PulseShape::Ramp),
        "trapezoid" => match p.rise {
            // The core checks the rise time (`ForceSegment::new`).
            Some(rise) => Ok(PulseShape::Trapezoid { rise }),
            None => Err(StateError::new(
                format!("{key}.rise"),
                "shape \"trapezoid\" needs a rise time, with 0 < rise <= duration / 2 [s]",
            )),
        },
        other => Err(StateError::new(
            format!("{key}.shape"),
            format!("unknown shape `{other}`; valid shapes: sin2, constant, ramp, trapezoid"),
        )),
    }
}

/// `D_x` for damping ratio `zeta`, from `M_x` and `K_x` (every mode gets `zeta`).
///
/// # Errors
/// On `gains.mass`, `gains.stiffness` or `gains.damping_ratio`.
pub fn damping_for_ratio(g: &GainsState, zeta: f64) -> Result<Matrix<2, 2>, StateError> {
    damping_from_ratio(&matrix(&g.mass), &matrix(&g.stiffness), zeta).map_err(|e| match &e {
        impmap::Error::InvalidGain { .. } => core_error(&e, "gains"),
        impmap::Error::InvalidParameter { reason, .. } => {
            StateError::new("gains.damping_ratio", reason.clone())
        }
        other => StateError::new("gains.damping_ratio", other.to_string()),
    })
}

fn gain_need(field: &str) -> &'static str {
    match field {
        "mass" => "M_x must be symmetric positive definite [kg]",
        "damping" => "D_x must be symmetric positive semi-definite [N·s/m]",
        _ => "K_x must be symmetric positive semi-definite [N/m]",
    }
}

/// The gains the run uses: `D_x` from the damping ratio when one is set.
///
/// # Errors
/// On the offending gain, as the scenario reader words it.
pub fn effective_gains(g: &GainsState) -> Result<CartesianGains<2>, StateError> {
    let damping = match g.damping_ratio {
        Some(zeta) => damping_for_ratio(g, zeta)?,
        None => matrix(&g.damping),
    };
    let imp = CartesianImpedance {
        mass: matrix(&g.mass),
        damping,
        stiffness: matrix(&g.stiffness),
    };
    CartesianGains::new(imp).map_err(|e| core_error(&e, "gains"))
}

/// The robot of `s`.
///
/// # Errors
/// On `robot.kind` or `robot.link_lengths`.
pub fn validate_robot(s: &State) -> Result<(RobotKind, PlanarArm<2>), StateError> {
    Ok(match (s.robot.kind.as_str(), s.robot.link_lengths) {
        ("fum-scara", _) => (RobotKind::FumScara, PlanarArm::fum_scara()),
        ("planar-2r", Some(ls)) => {
            let arm = PlanarArm::new(ls).map_err(|e| core_error(&e, "robot"))?;
            (RobotKind::Planar2R, arm)
        }
        ("planar-2r", None) => {
            return Err(StateError::new(
                "robot.link_lengths",
                "a planar 2R arm needs link_lengths [l1, l2] in metres, each > 0",
            ))
        }
        (other, _) => {
            return Err(StateError::new(
                "robot.kind",
                format!("unknown robot `{other}`; valid kinds: fum-scara, planar-2r"),
            ))
        }
    })
}

/// Validates `s` as the scenario reader validates a file, plus the explorer's bounds.
///
/// # Errors
/// The first offending value.
// `!(x > t)` is deliberate: it is true for NaN, which must count as failing.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub fn validate(s: &State) -> Result<Setup, StateError> {
    let (robot_kind, arm) = validate_robot(s)?;
    let gains = effective_gains(&s.gains)?;
    let solver = solver_named(&s.solver)?;

    let end = finite("end_time", s.end_time, "an end time [s] > 0")?;
    if end <= 0.0 || end > MAX_END_TIME {
        return Err(StateError::new(
            "end_time",
            format!("{end} s is outside the explorer's range; expected 0 < end time <= {MAX_END_TIME} s"),
        ));
    }
    let step = finite("step", s.step, "a step size [s] > 0")?;
    if step <= 0.0 {
        return Err(StateError::new(
            "step",
            format!("{step} is not > 0; expected a step size h [s] with 0 < h <= end time"),
        ));
    }
    if step > end {
        return Err(StateError::new(
            "step",
            format!("h = {step} s is larger than the end time {end} s; expected 0 < h <= end time"),
        ));
    }
    if end / step > MAX_STEPS {
        return Err(StateError::new(
            "step",
            format!(
                "end time / h = {:.3e} steps is more than the explorer runs ({MAX_STEPS:.0e}); choose h >= {:e} s or a shorter run (impmap simulate runs up to 1e9 steps)",
                end / step,
                end / MAX_STEPS
            ),
        ));
    }
    // As the scenario reader: the end time becomes a whole number of steps, and the output
    // interval defaults to 0.01 s rounded to a whole number of steps.
    let end_time = (end / step).round() * step;
    let steps = (end_time / step).round() as u64;
    let output_interval = (DEFAULT_OUTPUT_INTERVAL / step).round().max(1.0) * step;
    let stride = ((output_interval / step).round() as u64).max(1);

    let th = finite(
        "singularity_threshold",
        s.singularity_threshold,
        "a number in [0, 1)",
    )?;
    if !(0.0..1.0).contains(&th) {
        return Err(StateError::new(
            "singularity_threshold",
            format!("{th} is outside [0, 1); the measure |sin θ2| lies in [0, 1]"),
        ));
    }

    let [d1, d2] = s.equilibrium_deg;
    let d1 = finite("equilibrium_deg", d1, "two joint angles [deg]")?;
    let d2 = finite("equilibrium_deg", d2, "two joint angles [deg]")?;
    let scale = std::f64::consts::PI / 180.0;
    let equilibrium = Vector::<2>::new(d1 * scale, d2 * scale);
    let measure = arm.singularity_measure(&arm.jacobian(&equilibrium));
    if !(measure > th) {
        return Err(StateError::new(
            "equilibrium_deg",
            format!(
                "the pose is singular: its singularity measure |sin θ2| = {measure:.3e} is at or below the threshold {th:.3e}; choose θ2 away from 0° and ±180°"
            ),
        ));
    }

    if s.force.len() > MAX_PULSES {
        return Err(StateError::new(
            "force",
            format!(
                "{} pulses; the explorer edits at most {MAX_PULSES}",
                s.force.len()
            ),
        ));
    }
    let mut segments = Vec::with_capacity(s.force.len());
    for (i, p) in s.force.iter().enumerate() {
        let key = format!("force[{i}]");
        let shape = shape_of(p, &key)?;
        let seg = ForceSegment::new(
            shape,
            p.start,
            p.duration,
            p.amplitude,
            Vector::<2>::new(p.direction[0], p.direction[1]),
        )
        .map_err(|e| core_error(&e, &key))?;
        if !(seg.end() > 0.0 && seg.start() < end_time) {
            return Err(StateError::new(
                format!("{key}.start"),
                format!(
                    "the window [{}, {}] s lies outside the run [0, {end_time}] s, so this pulse never acts; move it into the run or remove it",
                    seg.start(),
                    seg.end()
                ),
            ));
        }
        segments.push(seg);
    }

    let warnings = preflight(solver, step, steps, &gains, &segments)?;

    Ok(Setup {
        robot_kind,
        arm,
        equilibrium,
        gains,
        force: ForceProfile::new(segments),
        solver,
        step,
        end_time,
        steps,
        output_interval,
        stride,
        singularity_threshold: th,
        warnings,
    })
}

/// Growth of the fastest mode over the run above which a step is refused (as `impmap check`
/// refuses it without `--allow-unstable`).
pub const GROWTH_LIMIT: f64 = 1e3;

/// Shortest pulse, in steps, that is not warned about.
pub const MIN_PULSE_STEPS: f64 = 4.0;

/// The scenario reader's run-time checks (`impmap check`): a step that would let the fastest
/// impedance mode grow more than [`GROWTH_LIMIT`]-fold is refused, a smaller excess and a pulse
/// shorter than [`MIN_PULSE_STEPS`] steps are warnings.
fn preflight(
    solver: Solver,
    step: f64,
    steps: u64,
    gains: &CartesianGains<2>,
    segments: &[ForceSegment<2>],
) -> Result<Vec<String>, StateError> {
    let mut warnings = Vec::new();
    let s = impmap::integrate::stability::check(solver, step, gains);
    if !s.is_stable() {
        let growth = s.growth_over(steps);
        let (re, im) = s.limiting_mode;
        let limit = if s.step_limit > 1e-9 {
            format!(
                "h ≤ {:.3e} s (the stiffest mode λ = {re:.3e} ± {:.3e}i 1/s)",
                s.step_limit,
                im.abs()
            )
        } else {
            format!(
                "which has no stable step for the undamped mode λ = {re:.3e} ± {:.3e}i 1/s; add damping or choose ode3, ode4 or ode5",
                im.abs()
            )
        };
        let text = format!(
            "h = {step} s is beyond the linear stability limit of {} for these gains, {limit}: each step amplifies that mode {:.3}-fold, {growth:.2e}-fold over the {steps} steps",
            solver.name(),
            s.amplification
        );
        if growth > GROWTH_LIMIT {
            return Err(StateError::new("step", format!("{text}; the run would diverge")));
        }
        warnings.push(text);
    }
    for (i, seg) in segments.iter().enumerate() {
        let duration = seg.end() - seg.start();
        if duration < MIN_PULSE_STEPS * step {
            warnings.push(format!(
                "pulse {}: {duration} s is {:.2} steps of h = {step} s; a pulse shorter than {MIN_PULSE_STEPS} steps is sampled coarsely or missed",
                i + 1,
                duration / step
            ));
        }
    }
    Ok(warnings)
}
