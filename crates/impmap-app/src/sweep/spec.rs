//! Sweep files: a planar scenario (the format of `scenarios/*.toml`, read by the scenario
//! reader with its located errors) plus a `[sweep]` table of axes, and the cells they span.
//!
//! The scenario part is read by [`Scenario::parse`] on the file's text with the `[sweep]`
//! tables blanked out line for line, so every scenario error keeps its file, line and key;
//! the `[sweep]` table is then read with its own located errors (`sweep.x`, `sweep.steps`).
//!
//! Axes (all optional; an absent axis keeps the scenario's own value):
//! - the equilibrium pose: `pose = "cartesian"` with `x`, `y` = `[from, to, count]` [m] and
//!   `elbow = "positive" | "negative"` (exact inverse kinematics; targets outside the reachable
//!   annulus, or where the arm would be singular, are skipped and counted), or
//!   `pose = "joints"` with `q1`, `q2` = `[from, to, count]` in `unit` (`"deg"` or `"rad"`);
//! - `amplitudes` [N]: every force segment's peak magnitude;
//! - `directions` [deg from +x, counter-clockwise]: every force segment's direction;
//! - `gains_scale` (dimensionless `s > 0`): `K_x → s K_x`, `D_x → √s D_x`, `M_x` kept (the
//!   damping ratio is kept, the static deflection scales as `1/s`);
//! - `steps` [s]: the solver step `h`.
//!
//! Cells are the product of the axes, pose outermost, then amplitude, direction, gains scale
//! and step (the last varies fastest); [`Sweep::cells`] numbers the runnable ones from 0.

use crate::error::{AppError, AppResult};
use crate::io::toml_util::{Layout, Locator};
use crate::simulate::scenario::{Scenario, ScenarioForce};
use impmap::control::ik::Elbow;
use impmap::force::{ForceProfile, ForceSegment};
use impmap::robot::SerialChain;
use impmap::{CartesianGains, CartesianImpedance, Vector};
use serde::Deserialize;
use std::path::Path;
use toml::Spanned;

/// Most points of one grid axis.
pub const MAX_AXIS_POINTS: usize = 1000;
/// Most cells of one sweep.
pub const MAX_CELLS: usize = 1_000_000;
/// Default speed [m/s] below which a model that ran to the end counts as at rest.
pub const DEFAULT_REST_SPEED: f64 = 1e-3;
/// Default error thresholds of the iso-lines [m]: 1 mm and 1 cm.
pub const DEFAULT_THRESHOLDS: [f64; 2] = [1e-3, 1e-2];

pub(crate) type SList = Spanned<Vec<Spanned<f64>>>;

#[derive(Debug, Deserialize)]
struct RawFile {
    sweep: Option<RawSweep>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    pose: Option<Spanned<String>>,
    x: Option<SList>,
    y: Option<SList>,
    elbow: Option<Spanned<String>>,
    q1: Option<SList>,
    q2: Option<SList>,
    unit: Option<Spanned<String>>,
    amplitudes: Option<SList>,
    directions: Option<SList>,
    gains_scale: Option<SList>,
    steps: Option<SList>,
    thresholds: Option<SList>,
    rest_speed: Option<Spanned<f64>>,
}

/// A grid axis: `count` evenly spaced values from `from` to `to` (both included).
#[derive(Debug, Clone, PartialEq)]
pub struct GridAxis {
    /// The values, in the axis' unit (m for Cartesian axes, rad for joint axes).
    pub values: Vec<f64>,
}

/// The equilibrium poses of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub enum PoseGrid {
    /// The scenario's own `[equilibrium]` only.
    Fixed,
    /// A grid of tip positions `(x, y)` [m] in the base frame, converted by exact IK on the
    /// given elbow branch; `x` varies fastest.
    Cartesian {
        /// Abscissas [m].
        x: GridAxis,
        /// Ordinates [m].
        y: GridAxis,
        /// The elbow branch of the inverse kinematics.
        elbow: Elbow,
    },
    /// A grid of joint positions `(θ₁, θ₂)` [rad]; `θ₁` varies fastest.
    Joints {
        /// `θ₁` values [rad].
        q1: GridAxis,
        /// `θ₂` values [rad].
        q2: GridAxis,
    },
}

impl PoseGrid {
    /// `(columns, rows)` of the grid: `(1, 1)` for [`PoseGrid::Fixed`].
    #[must_use]
    pub fn shape(&self) -> (usize, usize) {
        match self {
            PoseGrid::Fixed => (1, 1),
            PoseGrid::Cartesian { x, y, .. } => (x.values.len(), y.values.len()),
            PoseGrid::Joints { q1, q2 } => (q1.values.len(), q2.values.len()),
        }
    }

    /// The grid's name in outputs: `fixed`, `cartesian` or `joints`.
    #[must_use]
    pub const fn name(&self) -> &'static str {
        match self {
            PoseGrid::Fixed => "fixed",
            PoseGrid::Cartesian { .. } => "cartesian",
            PoseGrid::Joints { .. } => "joints",
        }
    }
}

/// One point of the pose grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Index in the grid, `row · columns + column`.
    pub index: usize,
    /// `(column, row)` in the grid.
    pub at: (usize, usize),
    /// Grid coordinates: `(x, y)` [m] of a Cartesian grid, `(θ₁, θ₂)` [rad] of a joint grid,
    /// the scenario's `θ₀` [rad] for a fixed pose.
    pub coords: (f64, f64),
    /// The equilibrium joint positions `θ₀` [rad], `None` when the pose is skipped (outside
    /// the reachable workspace, or singular).
    pub q: Option<Vector<2>>,
    /// The tip position `X₀` [m] (base frame): of `q`, or the grid target when skipped.
    pub x: Vector<2>,
}

/// One runnable cell: a pose and a value of every other axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    /// Index among the runnable cells (`0..`), the row order of `sweep.csv`.
    pub index: usize,
    /// The pose ([`Pose::index`]).
    pub pose: usize,
    /// Equilibrium joint positions `θ₀` [rad].
    pub q: Vector<2>,
    /// Equilibrium tip position `X₀` [m].
    pub x: Vector<2>,
    /// Index into [`Sweep::amplitudes`] (0 when that axis is absent).
    pub amplitude: usize,
    /// Index into [`Sweep::directions`] (0 when absent).
    pub direction: usize,
    /// Index into [`Sweep::gains_scale`].
    pub gains_scale: usize,
    /// Index into [`Sweep::steps`].
    pub step: usize,
}

/// A validated sweep file.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The sweep's name (the scenario's `name`, else the file stem).
    pub name: String,
    /// Where it came from, as shown in messages.
    pub file: String,
    /// The file's full text (scenario and `[sweep]`).
    pub toml: String,
    /// The scenario part, validated; its equilibrium, force and step are the defaults of the
    /// axes.
    pub base: Scenario,
    /// The equilibrium poses.
    pub grid: PoseGrid,
    /// Peak force magnitudes [N]; `None` keeps each segment's own.
    pub amplitudes: Option<Vec<f64>>,
    /// Force directions [deg from +x]; `None` keeps each segment's own.
    pub directions: Option<Vec<f64>>,
    /// Gain scales `s` (at least one; `[1]` when absent).
    pub gains_scale: Vec<f64>,
    /// Solver steps `h` [s] (at least one; the scenario's when absent).
    pub steps: Vec<f64>,
    /// Error thresholds of the iso-lines [m], ascending.
    pub thresholds: Vec<f64>,
    /// Task speed [m/s] at the end below which a model that ran to the end is at rest.
    pub rest_speed: f64,
}

/// The text `src` with every line of the `[sweep]` tables (`[sweep]`, `[sweep.*]`,
/// `[[sweep.*]]`) replaced by an empty line, so the rest keeps its line numbers. The tables are
/// found by the parser's spans ([`Layout`]); a text that is not valid TOML is returned as it is,
/// for the parser to report.
pub(crate) fn without_sweep_tables(src: &str) -> String {
    let Some(layout) = Layout::of(src) else {
        return src.to_string();
    };
    let headers: Vec<(usize, bool)> = layout
        .headers()
        .map(|(span, names)| (span.start, names.first().is_some_and(|n| n == "sweep")))
        .collect();
    let mut out = String::with_capacity(src.len());
    let mut at = 0;
    for line in src.split_inclusive('\n') {
        let end = at + line.len();
        let inside = headers
            .iter()
            .take_while(|(start, _)| *start < end)
            .last()
            .is_some_and(|(_, sweep)| *sweep);
        if inside {
            if line.ends_with('\n') {
                out.push('\n');
            }
        } else {
            out.push_str(line);
        }
        at = end;
    }
    out
}

impl Sweep {
    /// Reads and validates the sweep file at `path`.
    ///
    /// # Errors
    /// [`AppError::Io`] when it cannot be read; see [`Sweep::parse`].
    pub fn load(path: &Path) -> AppResult<Self> {
        crate::io::toml_util::load_named(path, Self::parse, |s| &mut s.name)
    }

    /// Parses and validates sweep text `src`; `file` labels messages.
    ///
    /// # Errors
    /// [`AppError::Scenario`] naming file, line and key, for the scenario part as for
    /// `impmap simulate` and for the `[sweep]` table (`sweep.x`, `sweep.steps`, …); a sweep
    /// without `[sweep]`, with a force log, with an axis of bad values or more than
    /// [`MAX_CELLS`] cells, or with a step beyond the solver's stability limit (see
    /// [`crate::verdict::preflight`]) unless `allow_unstable`.
    pub fn parse(src: &str, file: &str, base_dir: Option<&Path>) -> AppResult<Self> {
        Self::parse_with(src, file, base_dir, false)
    }

    /// [`Sweep::parse`] with the stability refusal waived when `allow_unstable`.
    ///
    /// # Errors
    /// As [`Sweep::parse`].
    pub fn parse_with(
        src: &str,
        file: &str,
        base_dir: Option<&Path>,
        allow_unstable: bool,
    ) -> AppResult<Self> {
        let base = Scenario::parse(&without_sweep_tables(src), file, base_dir)?;
        let loc = Locator { src, file };
        let raw: RawFile = toml::from_str(src).map_err(|e| loc.toml_error(&e))?;
        let Some(raw) = raw.sweep else {
            return Err(AppError::Scenario {
                file: file.to_string(),
                line: 1,
                key: "sweep".into(),
                message: "a sweep file needs a [sweep] table of axes (pose grid, amplitudes, directions, gains_scale, steps); without it, run the file with `impmap simulate`".into(),
            });
        };
        if let ScenarioForce::Log { .. } = base.force {
            return Err(loc.table_err(
                "force",
                "a sweep varies the force's segments; give [[force.segments]] instead of csv",
            ));
        }
        let grid = pose_grid(&loc, &raw)?;
        let amplitudes = raw
            .amplitudes
            .as_ref()
            .map(|l| {
                list(
                    &loc,
                    l,
                    "sweep.amplitudes",
                    "peak forces [N], each finite and >= 0",
                    |v| v >= 0.0,
                )
            })
            .transpose()?;
        let directions = raw
            .directions
            .as_ref()
            .map(|l| {
                list(
                    &loc,
                    l,
                    "sweep.directions",
                    "angles [deg] from +x, each finite",
                    |_| true,
                )
            })
            .transpose()?;
        let gains_scale = gains_scale_axis(&loc, raw.gains_scale.as_ref())?;
        let steps = steps_axis(&loc, raw.steps.as_ref(), base.end_time, base.step)?;
        let thresholds = thresholds_axis(&loc, raw.thresholds.as_ref())?;
        let rest_speed = rest_speed(&loc, raw.rest_speed.as_ref())?;
        let sweep = Sweep {
            name: base.name.clone(),
            file: file.to_string(),
            toml: src.to_string(),
            grid,
            amplitudes,
            directions,
            gains_scale,
            steps,
            thresholds,
            rest_speed,
            base,
        };
        let (cols, rows) = sweep.grid.shape();
        let total = [
            cols,
            rows,
            sweep.amplitudes.as_ref().map_or(1, Vec::len),
            sweep.directions.as_ref().map_or(1, Vec::len),
            sweep.gains_scale.len(),
            sweep.steps.len(),
        ]
        .iter()
        .try_fold(1usize, |a, &b| a.checked_mul(b))
        .unwrap_or(usize::MAX);
        if total > MAX_CELLS {
            return Err(loc.table_err(
                "sweep",
                format!("the axes span {total} cells; at most {MAX_CELLS} fit one sweep (split the axes over several sweep files)"),
            ));
        }
        sweep.check_stability(&loc, &raw, allow_unstable)?;
        Ok(sweep)
    }

    /// Refuses a (step, gains scale) pair whose run would diverge, at `sweep.steps` (or
    /// `simulation.step` when the steps are the scenario's).
    fn check_stability(&self, loc: &Locator, raw: &RawSweep, allow_unstable: bool) -> AppResult<()> {
        check_stability(
            &Stability {
                loc,
                file: &self.file,
                solver: self.base.solver,
                end_time: self.base.end_time,
                step_line: self.base.step_line,
                steps: &self.steps,
                steps_key: raw.steps.as_ref(),
                scales: &self.gains_scale,
            },
            |g| self.gains(g),
            allow_unstable,
        )
    }

    /// The gains of gains-scale index `g`: `K_x → s K_x`, `D_x → √s D_x`, `M_x` kept.
    ///
    /// # Errors
    /// [`AppError::Core`] if the scaled gains are refused (not for validated scales).
    pub fn gains(&self, g: usize) -> AppResult<CartesianGains<2>> {
        scale_gains(&self.base.gains, self.gains_scale.get(g).copied().unwrap_or(1.0))
    }

    /// Every point of the pose grid, skipped ones included, in index order.
    #[must_use]
    pub fn poses(&self) -> Vec<Pose> {
        let robot = &self.base.robot;
        let threshold = self.base.singularity_threshold;
        let usable = |q: Vector<2>| {
            let m = robot.singularity_measure(&robot.jacobian(&q));
            (m > threshold && q.iter().all(|v| v.is_finite())).then_some(q)
        };
        match &self.grid {
            PoseGrid::Fixed => {
                let q = self.base.equilibrium;
                vec![Pose {
                    index: 0,
                    at: (0, 0),
                    coords: (q[0], q[1]),
                    q: Some(q),
                    x: robot.forward_kinematics(&q),
                }]
            }
            PoseGrid::Cartesian { x, y, elbow } => {
                let mut out = Vec::with_capacity(x.values.len() * y.values.len());
                for (j, &py) in y.values.iter().enumerate() {
                    for (i, &px) in x.values.iter().enumerate() {
                        let target = Vector::<2>::new(px, py);
                        let q = robot
                            .inverse_kinematics_elbow(&target, *elbow)
                            .ok()
                            .and_then(usable);
                        out.push(Pose {
                            index: out.len(),
                            at: (i, j),
                            coords: (px, py),
                            q,
                            x: q.map_or(target, |q| robot.forward_kinematics(&q)),
                        });
                    }
                }
                out
            }
            PoseGrid::Joints { q1, q2 } => {
                let mut out = Vec::with_capacity(q1.values.len() * q2.values.len());
                for (j, &b) in q2.values.iter().enumerate() {
                    for (i, &a) in q1.values.iter().enumerate() {
                        let q = Vector::<2>::new(a, b);
                        out.push(Pose {
                            index: out.len(),
                            at: (i, j),
                            coords: (a, b),
                            q: usable(q),
                            x: robot.forward_kinematics(&q),
                        });
                    }
                }
                out
            }
        }
    }

    /// Number of values of the non-pose axes together (cells per pose).
    #[must_use]
    pub fn cells_per_pose(&self) -> usize {
        self.amplitudes.as_ref().map_or(1, Vec::len)
            * self.directions.as_ref().map_or(1, Vec::len)
            * self.gains_scale.len()
            * self.steps.len()
    }

    /// The runnable cells, numbered from 0 in axis order (pose outermost, step fastest), and
    /// the number of cells skipped with their pose.
    #[must_use]
    pub fn cells(&self) -> (Vec<Cell>, usize) {
        let (na, nd) = (
            self.amplitudes.as_ref().map_or(1, Vec::len),
            self.directions.as_ref().map_or(1, Vec::len),
        );
        let mut cells = Vec::new();
        let mut skipped = 0;
        for pose in self.poses() {
            let Some(q) = pose.q else {
                skipped += self.cells_per_pose();
                continue;
            };
            for a in 0..na {
                for d in 0..nd {
                    for g in 0..self.gains_scale.len() {
                        for s in 0..self.steps.len() {
                            cells.push(Cell {
                                index: cells.len(),
                                pose: pose.index,
                                q,
                                x: pose.x,
                                amplitude: a,
                                direction: d,
                                gains_scale: g,
                                step: s,
                            });
                        }
                    }
                }
            }
        }
        (cells, skipped)
    }

    /// The force of `cell`: the scenario's segments with the cell's amplitude and direction.
    ///
    /// # Errors
    /// [`AppError::Core`] if a segment is refused (not for validated axes).
    pub fn force(&self, cell: &Cell) -> AppResult<ForceProfile<2>> {
        let ScenarioForce::Segments(p) = &self.base.force else {
            return Err(AppError::Usage("a sweep needs [[force.segments]]".into()));
        };
        let mut segs = Vec::with_capacity(p.segments().len());
        for s in p.segments() {
            let a = self
                .amplitudes
                .as_ref()
                .map_or(s.amplitude(), |v| v[cell.amplitude]);
            let u = self.directions.as_ref().map_or(*s.direction(), |v| {
                let r = v[cell.direction].to_radians();
                Vector::<2>::new(r.cos(), r.sin())
            });
            segs.push(ForceSegment::new(s.shape(), s.start(), s.duration(), a, u)?);
        }
        Ok(ForceProfile::new(segs))
    }

    /// The peak amplitude [N] of `cell` (the first segment's, when the axis is absent).
    #[must_use]
    pub fn amplitude_of(&self, cell: &Cell) -> f64 {
        match (&self.amplitudes, &self.base.force) {
            (Some(v), _) => v[cell.amplitude],
            (None, ScenarioForce::Segments(p)) => p.segments().first().map_or(0.0, |s| s.amplitude()),
            _ => 0.0,
        }
    }

    /// The force direction [deg from +x] of `cell` (the first segment's, when absent).
    #[must_use]
    pub fn direction_of(&self, cell: &Cell) -> f64 {
        match (&self.directions, &self.base.force) {
            (Some(v), _) => v[cell.direction],
            (None, ScenarioForce::Segments(p)) => p
                .segments()
                .first()
                .map_or(0.0, |s| s.direction()[1].atan2(s.direction()[0]).to_degrees()),
            _ => 0.0,
        }
    }

    /// Integration steps of a cell with step index `s`: `round(end_time / h)`.
    #[must_use]
    pub fn steps_of(&self, s: usize) -> u64 {
        (self.base.end_time / self.steps[s]).round() as u64
    }
}

/// `gains` with `K_x → s K_x`, `D_x → √s D_x`, `M_x` kept (`gains` itself for `s = 1`).
///
/// # Errors
/// [`AppError::Core`] if the scaled gains are refused (not for scales `s > 0`).
pub(crate) fn scale_gains<const M: usize>(gains: &CartesianGains<M>, s: f64) -> AppResult<CartesianGains<M>> {
    if s == 1.0 {
        return Ok(*gains);
    }
    let imp = gains.impedance();
    Ok(CartesianGains::new(CartesianImpedance {
        mass: imp.mass,
        damping: imp.damping * s.sqrt(),
        stiffness: imp.stiffness * s,
    })?)
}

/// `sweep.gains_scale`: scales `> 0`, `[1]` when absent.
pub(crate) fn gains_scale_axis(loc: &Locator, l: Option<&SList>) -> AppResult<Vec<f64>> {
    match l {
        Some(l) => list(loc, l, "sweep.gains_scale", "gain scales, each > 0", |v| v > 0.0),
        None => Ok(vec![1.0]),
    }
}

/// `sweep.steps`: solver steps `0 < h ≤ end_time` with at most 1e9 steps each, the
/// scenario's `default` when absent.
pub(crate) fn steps_axis(
    loc: &Locator,
    l: Option<&SList>,
    end_time: f64,
    default: f64,
) -> AppResult<Vec<f64>> {
    let Some(l) = l else {
        return Ok(vec![default]);
    };
    let v = list(loc, l, "sweep.steps", "solver steps [s], each > 0", |v| v > 0.0)?;
    for (s, h) in l.get_ref().iter().zip(&v) {
        let n = end_time / h;
        if n > crate::io::toml_util::MAX_STEPS || *h > end_time {
            return Err(loc.err(
                s.span(),
                "sweep.steps",
                format!("h = {h} s gives {n:.3e} steps over the run's {end_time} s; choose 0 < h <= end_time with at most 1e9 steps"),
            ));
        }
    }
    Ok(v)
}

/// `sweep.thresholds`: ascending, distinct, each `> 0` [m]; 1 mm and 1 cm when absent.
pub(crate) fn thresholds_axis(loc: &Locator, l: Option<&SList>) -> AppResult<Vec<f64>> {
    let Some(l) = l else {
        return Ok(DEFAULT_THRESHOLDS.to_vec());
    };
    let mut v = list(
        loc,
        l,
        "sweep.thresholds",
        "error thresholds [m], each > 0",
        |v| v > 0.0,
    )?;
    v.sort_by(f64::total_cmp);
    v.dedup();
    Ok(v)
}

/// `sweep.rest_speed` [m/s] `> 0`, [`DEFAULT_REST_SPEED`] when absent.
pub(crate) fn rest_speed(loc: &Locator, v: Option<&Spanned<f64>>) -> AppResult<f64> {
    match v {
        Some(v) => crate::io::toml_util::positive(loc, v, "sweep.rest_speed", "a speed [m/s] > 0"),
        None => Ok(DEFAULT_REST_SPEED),
    }
}

/// What the stability check of a sweep's (step, gains scale) pairs needs.
pub(crate) struct Stability<'a> {
    pub(crate) loc: &'a Locator<'a>,
    pub(crate) file: &'a str,
    pub(crate) solver: impmap::integrate::Solver,
    pub(crate) end_time: f64,
    /// Line of `simulation.step`.
    pub(crate) step_line: usize,
    pub(crate) steps: &'a [f64],
    /// The `sweep.steps` list, when given.
    pub(crate) steps_key: Option<&'a SList>,
    pub(crate) scales: &'a [f64],
}

/// Refuses a (step, gains scale) pair whose run would diverge (unless `allow_unstable`), at
/// `sweep.steps` (or `simulation.step` when the steps are the scenario's); `gains(g)` are
/// the gains of scale index `g`.
pub(crate) fn check_stability<const M: usize>(
    st: &Stability<'_>,
    gains: impl Fn(usize) -> AppResult<CartesianGains<M>>,
    allow_unstable: bool,
) -> AppResult<()> {
    for (k, &h) in st.steps.iter().enumerate() {
        for (g, scale) in st.scales.iter().enumerate() {
            let gains = gains(g)?;
            let step_line = st
                .steps_key
                .map_or(st.step_line, |l| st.loc.line(l.get_ref()[k].span().start));
            let p = crate::verdict::Preflight {
                file: st.file,
                step_line,
                solver: st.solver,
                step: h,
                steps: (st.end_time / h).round() as u64,
                stability: impmap::integrate::stability::check(st.solver, h, &gains),
                pulses: Vec::new(),
                log_interval: None,
            };
            crate::verdict::preflight(&p, allow_unstable).map_err(|e| match e {
                AppError::Scenario {
                    file,
                    line,
                    key,
                    message,
                } => AppError::Scenario {
                    file,
                    line,
                    key: if st.steps_key.is_some() {
                        "sweep.steps".into()
                    } else {
                        key
                    },
                    message: format!("{message} (gains scale {scale})"),
                },
                other => other,
            })?;
        }
    }
    Ok(())
}

/// A list of finite numbers, each satisfying `ok`, at least one.
pub(crate) fn list(
    loc: &Locator,
    l: &SList,
    key: &str,
    what: &str,
    ok: impl Fn(f64) -> bool,
) -> AppResult<Vec<f64>> {
    if l.get_ref().is_empty() {
        return Err(loc.err(l.span(), key, format!("is empty; expected {what}")));
    }
    if l.get_ref().len() > MAX_AXIS_POINTS {
        return Err(loc.err(
            l.span(),
            key,
            format!("has {} values; at most {MAX_AXIS_POINTS}", l.get_ref().len()),
        ));
    }
    l.get_ref()
        .iter()
        .map(|v| {
            let x = *v.get_ref();
            if x.is_finite() && ok(x) {
                Ok(x)
            } else {
                Err(loc.err(v.span(), key, format!("{x} is not valid; expected {what}")))
            }
        })
        .collect()
}

/// A grid axis `[from, to, count]`, in `scale` units per given unit.
pub(crate) fn axis(loc: &Locator, l: &SList, key: &str, unit: &str, scale: f64) -> AppResult<GridAxis> {
    let v = l.get_ref();
    let what =
        format!("[from, to, count]: two finite bounds [{unit}] and a whole count in 1..={MAX_AXIS_POINTS}");
    if v.len() != 3 {
        return Err(loc.err(l.span(), key, format!("has {} values; expected {what}", v.len())));
    }
    let (from, to, n) = (*v[0].get_ref(), *v[1].get_ref(), *v[2].get_ref());
    for s in &v[..2] {
        if !s.get_ref().is_finite() {
            return Err(loc.err(
                s.span(),
                key,
                format!("{} is not finite; expected {what}", s.get_ref()),
            ));
        }
    }
    if !(n.fract() == 0.0 && (1.0..=MAX_AXIS_POINTS as f64).contains(&n)) {
        return Err(loc.err(
            v[2].span(),
            key,
            format!("count {n} is not valid; expected {what}"),
        ));
    }
    let n = n as usize;
    if n == 1 && from != to {
        return Err(loc.err(
            v[2].span(),
            key,
            format!("a count of 1 needs from = to (here {from} and {to}); expected {what}"),
        ));
    }
    let values = (0..n)
        .map(|i| {
            let t = if n == 1 { 0.0 } else { i as f64 / (n - 1) as f64 };
            (from + (to - from) * t) * scale
        })
        .collect();
    Ok(GridAxis { values })
}

/// The list `l`, or an error at `span` (the `pose` key) naming `key`.
fn need<'a>(
    loc: &Locator,
    l: &'a Option<SList>,
    span: &std::ops::Range<usize>,
    key: &str,
    why: &str,
) -> AppResult<&'a SList> {
    l.as_ref()
        .ok_or_else(|| loc.err(span.clone(), key, why.to_string()))
}

/// The pose grid of `[sweep]`.
fn pose_grid(loc: &Locator, raw: &RawSweep) -> AppResult<PoseGrid> {
    let forbid =
        |present: bool, span: Option<std::ops::Range<usize>>, key: &str, why: &str| -> AppResult<()> {
            match (present, span) {
                (true, Some(s)) => Err(loc.err(s, key, why.to_string())),
                _ => Ok(()),
            }
        };
    let span_of = |l: &Option<SList>| l.as_ref().map(Spanned::span);
    match raw.pose.as_ref().map(|p| (p.get_ref().as_str(), p.span())) {
        None => {
            for (l, k) in [(&raw.x, "sweep.x"), (&raw.y, "sweep.y"), (&raw.q1, "sweep.q1"), (&raw.q2, "sweep.q2")] {
                forbid(l.is_some(), span_of(l), k, "needs pose = \"cartesian\" (x, y) or pose = \"joints\" (q1, q2)")?;
            }
            Ok(PoseGrid::Fixed)
        }
        Some(("cartesian", span)) => {
            for (l, k) in [(&raw.q1, "sweep.q1"), (&raw.q2, "sweep.q2")] {
                forbid(l.is_some(), span_of(l), k, "belongs to pose = \"joints\"; a Cartesian grid takes x and y")?;
            }
            if let Some(u) = &raw.unit {
                return Err(loc.err(u.span(), "sweep.unit", "belongs to pose = \"joints\"; x and y are in metres"));
            }
            let why = "pose = \"cartesian\" needs x = [from, to, count] and y = [from, to, count] [m]";
            let x = axis(loc, need(loc, &raw.x, &span, "sweep.x", why)?, "sweep.x", "m", 1.0)?;
            let y = axis(loc, need(loc, &raw.y, &span, "sweep.y", why)?, "sweep.y", "m", 1.0)?;
            let elbow = match raw.elbow.as_ref().map(|e| (e.get_ref().as_str(), e.span())) {
                None | Some(("positive", _)) => Elbow::Positive,
                Some(("negative", _)) => Elbow::Negative,
                Some((other, s)) => {
                    return Err(loc.err(
                        s,
                        "sweep.elbow",
                        format!("unknown elbow branch `{other}`; valid: \"positive\" (sin θ2 > 0, the paper's pose) or \"negative\""),
                    ))
                }
            };
            Ok(PoseGrid::Cartesian { x, y, elbow })
        }
        Some(("joints", span)) => {
            for (l, k) in [(&raw.x, "sweep.x"), (&raw.y, "sweep.y")] {
                forbid(l.is_some(), span_of(l), k, "belongs to pose = \"cartesian\"; a joint grid takes q1 and q2")?;
            }
            if let Some(e) = &raw.elbow {
                return Err(loc.err(e.span(), "sweep.elbow", "belongs to pose = \"cartesian\"; a joint grid fixes the elbow by q2"));
            }
            let scale = match raw.unit.as_ref().map(|u| (u.get_ref().as_str(), u.span())) {
                Some(("deg", _)) => std::f64::consts::PI / 180.0,
                Some(("rad", _)) => 1.0,
                Some((other, s)) => {
                    return Err(loc.err(s, "sweep.unit", format!("unknown unit `{other}`; valid units: \"deg\", \"rad\"")))
                }
                None => {
                    return Err(loc.err(span, "sweep.unit", "pose = \"joints\" needs unit = \"deg\" or \"rad\" for q1 and q2"))
                }
            };
            let unit = if scale == 1.0 { "rad" } else { "deg" };
            let why = "pose = \"joints\" needs q1 = [from, to, count] and q2 = [from, to, count]";
            let q1 = axis(loc, need(loc, &raw.q1, &span, "sweep.q1", why)?, "sweep.q1", unit, scale)?;
            let q2 = axis(loc, need(loc, &raw.q2, &span, "sweep.q2", why)?, "sweep.q2", unit, scale)?;
            Ok(PoseGrid::Joints { q1, q2 })
        }
        Some((other, span)) => Err(loc.err(
            span,
            "sweep.pose",
            format!("unknown pose grid `{other}`; valid: \"cartesian\" (x, y in metres, exact IK) or \"joints\" (q1, q2 in unit)"),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blanking_keeps_line_numbers_and_array_lines() {
        let src = "a = 1\n[sweep]\namplitudes = [\n[1],\n]\n[gains]\nb = 2\n[sweep.x]\nc = 3\n";
        let out = without_sweep_tables(src);
        assert_eq!(out.lines().count(), src.lines().count());
        assert_eq!(out, "a = 1\n\n\n\n\n[gains]\nb = 2\n\n\n");
    }
}
