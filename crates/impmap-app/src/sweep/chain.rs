//! Sweeps of a URDF arm's pose task: a URDF scenario (the format of `scenarios/ur5-pose.toml`,
//! read by [`ChainScenario::parse`] with its located errors) plus a `[sweep]` table of axes.
//! Every cell runs CIC on SE(3) and the scenario's joint models side by side
//! ([`PoseComparison`]) on the summary-only path, sharing the one compiled chain.
//!
//! Axes (all optional; an absent axis keeps the scenario's own value):
//! - the equilibrium: `pose = "cartesian"` with `x`, `y`, `z` = `[from, to, count]` [m], a grid
//!   of tip positions in the base frame at the orientation of the scenario's `[equilibrium]`
//!   pose. Each target is converted to joint positions by damped least squares
//!   ([`DampedLeastSquares`]), seeded with the solution of an already solved neighbour of the
//!   grid (targets are solved outward from the one nearest the scenario's own tip position,
//!   which is seeded with the scenario's `θ₀`), so neighbouring cells stay on one branch.
//!   A target the solver cannot reach, outside a joint's URDF limits, or singular for the task
//!   is *unreachable*: its cells are skipped, counted and listed in `summary.json`, never fatal;
//! - `amplitudes` [N] and `directions` (3-D vectors, base axes, normalised): every force pulse
//!   with a non-zero force gets the force `A u` (its moment kept; pure moment pulses are kept);
//! - `gains_scale` (`s > 0`): `K_x → s K_x`, `D_x → √s D_x`, `M_x` kept, for the 6×6 gains;
//! - `steps` [s]: the solver step `h`;
//! - `thresholds` [m] and `rest_speed` [m/s], as for planar sweeps.
//!
//! Cells are the product of the axes, pose outermost (`x` fastest, then `y`, then `z`), then
//! amplitude, direction, gains scale and step.

use super::spec::{self, without_sweep_tables, GridAxis, SList, MAX_CELLS};
use super::table::{num, opt, Row};
use super::Job;
use crate::error::{AppError, AppResult};
use crate::io::toml_util::Locator;
use crate::record::FailureRecord;
use crate::render::figure::Figure;
use crate::simulate::chain::scenario::{ChainScenario, TaskGains, TaskKind, WrenchPulse};
use impmap::control::ik::{DampedLeastSquares, InverseKinematics};
use impmap::force::{ForceProfile, ForceSegment};
use impmap::robot::{Chain, JointKind, Pose};
use impmap::sim::pose::{PoseComparison, PoseComparisonConfig};
use impmap::{with_chain, CartesianGains, Vector};
use rayon::prelude::*;
use serde::Deserialize;
use serde_json::{json, Value};
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use toml::Spanned;

/// Iteration budget of the inverse kinematics of a grid target (a neighbour's solution one
/// grid spacing away is the seed, so a reachable target converges in a few iterations).
pub const IK_ITERATIONS: usize = 200;
/// Tolerance [m or rad] on the largest component of the pose error `x ⊖ X(θ)` of a solved
/// target.
pub const IK_TOLERANCE: f64 = 1e-10;

#[derive(Debug, Deserialize)]
struct RawFile {
    sweep: Option<RawChainSweep>,
}

type SVecs = Spanned<Vec<Spanned<Vec<Spanned<f64>>>>>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawChainSweep {
    pose: Option<Spanned<String>>,
    x: Option<SList>,
    y: Option<SList>,
    z: Option<SList>,
    amplitudes: Option<SList>,
    directions: Option<SVecs>,
    gains_scale: Option<SList>,
    steps: Option<SList>,
    thresholds: Option<SList>,
    rest_speed: Option<Spanned<f64>>,
}

/// The equilibrium poses of a URDF sweep.
#[derive(Debug, Clone, PartialEq)]
pub enum TipGrid {
    /// The scenario's own `[equilibrium]` only.
    Fixed,
    /// A grid of tip positions [m] in the base frame at the scenario's orientation.
    Cartesian {
        /// Abscissas [m].
        x: GridAxis,
        /// Ordinates [m].
        y: GridAxis,
        /// Heights [m].
        z: GridAxis,
    },
}

impl TipGrid {
    /// `(x, y, z)` point counts: `(1, 1, 1)` for [`TipGrid::Fixed`].
    #[must_use]
    pub fn shape(&self) -> (usize, usize, usize) {
        match self {
            TipGrid::Fixed => (1, 1, 1),
            TipGrid::Cartesian { x, y, z } => (x.values.len(), y.values.len(), z.values.len()),
        }
    }
}

/// One point of the tip grid.
#[derive(Debug, Clone, PartialEq)]
pub struct TipPose {
    /// Index in the grid, `(k · ny + j) · nx + i`.
    pub index: usize,
    /// `(i, j, k)`: indices along `x`, `y`, `z`.
    pub at: (usize, usize, usize),
    /// The target tip position [m] (base frame).
    pub target: [f64; 3],
    /// The equilibrium joint positions `θ₀` [rad, or m for prismatic joints], `N` of them;
    /// `None` when the target is unreachable.
    pub q: Option<Vec<f64>>,
    /// Why the target is unreachable (`None` when it is reachable).
    pub unreachable: Option<String>,
}

/// One runnable cell of a URDF sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainCell {
    /// Index among the runnable cells (`0..`), the row order of `sweep.csv`.
    pub index: usize,
    /// The pose ([`TipPose::index`]).
    pub pose: usize,
    /// Equilibrium joint positions `θ₀` [rad, or m], `N` of them.
    pub q: Vec<f64>,
    /// The target tip position [m].
    pub target: [f64; 3],
    /// Index into [`ChainSweep::amplitudes`] (0 when that axis is absent).
    pub amplitude: usize,
    /// Index into [`ChainSweep::directions`] (0 when absent).
    pub direction: usize,
    /// Index into [`ChainSweep::gains_scale`].
    pub gains_scale: usize,
    /// Index into [`ChainSweep::steps`].
    pub step: usize,
}

/// What one joint model of one URDF cell gave, over every integration step.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainModelCell {
    /// `max |p − p_CIC|` [m].
    pub max_error: f64,
    /// `max |log(R R_CICᵀ)^∨|` [rad].
    pub max_rotation_error: f64,
    /// `|p − p_CIC|` at the last completed step [m].
    pub final_error: f64,
    /// `|log(R R_CICᵀ)^∨|` at the last completed step [rad].
    pub final_rotation_error: f64,
    /// When and why the model stopped, if it did.
    pub failure: Option<FailureRecord>,
    /// Smallest singularity measure seen (dimensionless, 1 at `θ₀`).
    pub min_singularity: f64,
    /// The model ran to the end, the reference did too, and the model's tip speed `‖J_p θ̇‖`
    /// at the end is at most `max(rest_speed, 2 |ṗ_CIC|)` [m/s] (the reference's speed from
    /// its last step).
    pub equilibrium: bool,
}

/// What one URDF cell gave: the reference and every joint model, in the scenario's order.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainCellResult {
    /// `max |p_CIC − p₀|` over every step [m].
    pub cic_peak_displacement: f64,
    /// `max |log(R_CIC R₀ᵀ)^∨|` over every step [rad].
    pub cic_peak_rotation: f64,
    /// When the CIC reference first left the arm's reach [s], if it did.
    pub cic_left_workspace: Option<f64>,
    /// When and why the CIC reference stopped, if it did.
    pub cic_failure: Option<FailureRecord>,
    /// The joint models.
    pub models: Vec<ChainModelCell>,
}

/// A validated URDF sweep file.
#[derive(Debug, Clone)]
pub struct ChainSweep {
    /// The sweep's name (the scenario's `name`, else the file stem).
    pub name: String,
    /// Where it came from, as shown in messages.
    pub file: String,
    /// The file's full text.
    pub toml: String,
    /// The scenario part, validated (a pose task); its equilibrium, force, gains and step are
    /// the defaults of the axes.
    pub base: ChainScenario,
    /// The tip grid.
    pub grid: TipGrid,
    /// Every grid point with its joint solution, in index order (computed once, when read).
    pub poses: Vec<TipPose>,
    /// Peak force magnitudes [N]; `None` keeps each pulse's own.
    pub amplitudes: Option<Vec<f64>>,
    /// Unit force directions (base axes); `None` keeps each pulse's own.
    pub directions: Option<Vec<[f64; 3]>>,
    /// Gain scales `s` (at least one).
    pub gains_scale: Vec<f64>,
    /// Solver steps `h` [s] (at least one).
    pub steps: Vec<f64>,
    /// Error thresholds of the iso-lines [m], ascending.
    pub thresholds: Vec<f64>,
    /// Tip speed [m/s] at the end below which a model that ran to the end is at rest.
    pub rest_speed: f64,
}

impl ChainSweep {
    /// Reads and validates the URDF sweep file at `path`; the URDF is resolved against the
    /// file's folder. A step beyond the stability limit is refused unless `allow_unstable`.
    ///
    /// # Errors
    /// [`AppError::Io`] when it cannot be read; the located errors of [`ChainSweep::parse_with`].
    pub fn load(path: &Path, allow_unstable: bool) -> AppResult<Self> {
        crate::io::toml_util::load_named(
            path,
            |src, label, dir| Self::parse_with(src, label, dir, allow_unstable),
            |s| &mut s.name,
        )
    }

    /// Parses and validates URDF sweep text `src`; `file` labels messages, `base_dir` resolves
    /// the URDF path.
    ///
    /// # Errors
    /// [`AppError::Scenario`] naming file, line and key: the scenario's errors as for `impmap
    /// simulate`; a task other than `pose`; the `[sweep]` table's (`sweep.x`, `sweep.directions`,
    /// …); more than [`MAX_CELLS`] cells; a step beyond the stability limit unless
    /// `allow_unstable`.
    pub fn parse_with(
        src: &str,
        file: &str,
        base_dir: Option<&Path>,
        allow_unstable: bool,
    ) -> AppResult<Self> {
        let base = ChainScenario::parse(&without_sweep_tables(src), file, base_dir)?;
        let loc = Locator { src, file };
        let raw: RawFile = toml::from_str(src).map_err(|e| loc.toml_error(&e))?;
        let Some(raw) = raw.sweep else {
            return Err(AppError::Scenario {
                file: file.to_string(),
                line: 1,
                key: "sweep".into(),
                message: "a sweep file needs a [sweep] table of axes (tip grid, amplitudes, directions, gains_scale, steps); without it, run the file with `impmap simulate`".into(),
            });
        };
        if base.task != TaskKind::Pose {
            return Err(loc.table_err(
                "task",
                format!(
                    "a sweep of a URDF arm runs the pose task; this scenario's task is `{}` (set kind = \"pose\")",
                    base.task.name()
                ),
            ));
        }
        let grid = tip_grid(&loc, &raw)?;
        let amplitudes = raw
            .amplitudes
            .as_ref()
            .map(|l| {
                spec::list(
                    &loc,
                    l,
                    "sweep.amplitudes",
                    "peak forces [N], each finite and >= 0",
                    |v| v >= 0.0,
                )
            })
            .transpose()?;
        let directions = raw.directions.as_ref().map(|l| directions(&loc, l)).transpose()?;
        if (amplitudes.is_some() || directions.is_some()) && !base.pulses.iter().any(has_force) {
            let key = if raw.amplitudes.is_some() {
                "sweep.amplitudes"
            } else {
                "sweep.directions"
            };
            let span = raw
                .amplitudes
                .as_ref()
                .map(Spanned::span)
                .or_else(|| raw.directions.as_ref().map(Spanned::span))
                .unwrap_or(0..0);
            return Err(loc.err(
                span,
                key,
                "no force pulse of the scenario has a force to vary (give a pulse a non-zero `force`)",
            ));
        }
        let gains_scale = spec::gains_scale_axis(&loc, raw.gains_scale.as_ref())?;
        let steps = spec::steps_axis(&loc, raw.steps.as_ref(), base.end_time, base.step)?;
        let thresholds = spec::thresholds_axis(&loc, raw.thresholds.as_ref())?;
        let rest_speed = spec::rest_speed(&loc, raw.rest_speed.as_ref())?;
        let (nx, ny, nz) = grid.shape();
        let total = [
            nx,
            ny,
            nz,
            amplitudes.as_ref().map_or(1, Vec::len),
            directions.as_ref().map_or(1, Vec::len),
            gains_scale.len(),
            steps.len(),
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
        let mut sweep = ChainSweep {
            name: base.name.clone(),
            file: file.to_string(),
            toml: src.to_string(),
            grid,
            poses: Vec::new(),
            amplitudes,
            directions,
            gains_scale,
            steps,
            thresholds,
            rest_speed,
            base,
        };
        spec::check_stability(
            &spec::Stability {
                loc: &loc,
                file: &sweep.file,
                solver: sweep.base.solver,
                end_time: sweep.base.end_time,
                step_line: sweep.base.step_line,
                steps: &sweep.steps,
                steps_key: raw.steps.as_ref(),
                scales: &sweep.gains_scale,
            },
            |g| sweep.gains(g),
            allow_unstable,
        )?;
        sweep.poses = with_chain!(&sweep.base.chain, c, N => solve_poses::<N>(&sweep, c));
        Ok(sweep)
    }

    /// The 6×6 gains of gains-scale index `g`: `K_x → s K_x`, `D_x → √s D_x`, `M_x` kept.
    ///
    /// # Errors
    /// [`AppError::Core`] if the scaled gains are refused (not for validated scales).
    pub fn gains(&self, g: usize) -> AppResult<CartesianGains<6>> {
        let TaskGains::Pose(base) = &self.base.gains else {
            return Err(AppError::Usage("a URDF sweep runs the pose task".into()));
        };
        spec::scale_gains(base, self.gains_scale.get(g).copied().unwrap_or(1.0))
    }

    /// The force pulses of `cell`: each pulse with a non-zero force gets the force `A u` of
    /// the cell's amplitude `A` [N] and direction `u` (each the pulse's own when its axis is
    /// absent); moments are kept.
    #[must_use]
    pub fn pulses(&self, cell: &ChainCell) -> Vec<WrenchPulse> {
        self.base
            .pulses
            .iter()
            .map(|p| {
                if !has_force(p) {
                    return *p;
                }
                let f = Vector::<3>::new(p.wrench[0], p.wrench[1], p.wrench[2]);
                let a = self
                    .amplitudes
                    .as_ref()
                    .map_or_else(|| f.norm(), |v| v[cell.amplitude]);
                let u = self.directions.as_ref().map_or_else(
                    || {
                        let n = f.norm();
                        [f[0] / n, f[1] / n, f[2] / n]
                    },
                    |v| v[cell.direction],
                );
                let mut w = p.wrench;
                for i in 0..3 {
                    w[i] = a * u[i];
                }
                WrenchPulse { wrench: w, ..*p }
            })
            .collect()
    }

    /// The force profile `[f; m]` ([N], [N·m], base axes, at the tip) of `cell`, built from
    /// [`ChainSweep::pulses`] exactly as a URDF scenario builds its own.
    ///
    /// # Errors
    /// [`AppError::Core`] if a pulse is refused (a zero wrench).
    pub fn force(&self, cell: &ChainCell) -> AppResult<ForceProfile<6>> {
        let mut segs = Vec::with_capacity(self.base.pulses.len());
        for p in self.pulses(cell) {
            let w = Vector::<6>::from_fn(|i, _| p.wrench[i]);
            segs.push(ForceSegment::new(p.shape, p.start, p.duration, w.norm(), w)?);
        }
        Ok(ForceProfile::new(segs))
    }

    /// The peak force [N] of `cell` (the first forced pulse's, when the axis is absent).
    #[must_use]
    pub fn amplitude_of(&self, cell: &ChainCell) -> f64 {
        self.pulses(cell).iter().find(|p| has_force(p)).map_or(0.0, |p| {
            Vector::<3>::new(p.wrench[0], p.wrench[1], p.wrench[2]).norm()
        })
    }

    /// The unit force direction of `cell` (the first forced pulse's; zero when none).
    #[must_use]
    pub fn direction_of(&self, cell: &ChainCell) -> [f64; 3] {
        if let Some(v) = &self.directions {
            return v[cell.direction];
        }
        self.base
            .pulses
            .iter()
            .find(|p| has_force(p))
            .map_or([0.0; 3], |p| {
                let f = Vector::<3>::new(p.wrench[0], p.wrench[1], p.wrench[2]);
                let n = f.norm();
                [f[0] / n, f[1] / n, f[2] / n]
            })
    }

    /// Integration steps of a cell with step index `s`: `round(end_time / h)`.
    #[must_use]
    pub fn steps_of(&self, s: usize) -> u64 {
        (self.base.end_time / self.steps[s]).round() as u64
    }

    /// Number of values of the non-pose axes together (cells per pose).
    #[must_use]
    pub fn cells_per_pose(&self) -> usize {
        self.amplitudes.as_ref().map_or(1, Vec::len)
            * self.directions.as_ref().map_or(1, Vec::len)
            * self.gains_scale.len()
            * self.steps.len()
    }

    /// The scenario of `cell`: the sweep's scenario with the cell's equilibrium (the chain's
    /// singularity measure normalised there), force pulses, gains and step — what `impmap
    /// simulate` would run for it.
    ///
    /// # Errors
    /// As [`ChainSweep::gains`]; [`AppError::Core`] for a singular equilibrium.
    pub fn scenario_of(&self, cell: &ChainCell) -> AppResult<ChainScenario> {
        let mut scn = self.base.clone();
        scn.chain = scn.chain.with_reference(&cell.q)?;
        scn.equilibrium.clone_from(&cell.q);
        scn.pulses = self.pulses(cell);
        scn.gains = TaskGains::Pose(self.gains(cell.gains_scale)?);
        scn.step = self.steps[cell.step];
        Ok(scn)
    }

    /// Runs one cell to the scenario's end time on the summary-only path.
    ///
    /// # Errors
    /// [`AppError::Core`] if the core refuses the configuration (not for a validated sweep).
    pub fn run_cell(&self, cell: &ChainCell) -> AppResult<ChainCellResult> {
        with_chain!(&self.base.chain, c, N => run_cell_n::<N>(self, c, cell))
    }
}

/// Whether pulse `p` has a non-zero force part.
fn has_force(p: &WrenchPulse) -> bool {
    p.wrench[..3].iter().any(|v| *v != 0.0)
}

/// `sweep.directions`: non-empty list of finite, non-zero 3-vectors, normalised.
fn directions(loc: &Locator, l: &SVecs) -> AppResult<Vec<[f64; 3]>> {
    let key = "sweep.directions";
    let what = "a list of 3-D force directions [[ux, uy, uz], …] in base axes, each finite and non-zero";
    if l.get_ref().is_empty() {
        return Err(loc.err(l.span(), key, format!("is empty; expected {what}")));
    }
    if l.get_ref().len() > spec::MAX_AXIS_POINTS {
        return Err(loc.err(
            l.span(),
            key,
            format!(
                "has {} values; at most {}",
                l.get_ref().len(),
                spec::MAX_AXIS_POINTS
            ),
        ));
    }
    l.get_ref()
        .iter()
        .map(|d| {
            let v: Vec<f64> = d.get_ref().iter().map(|x| *x.get_ref()).collect();
            let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            if v.len() != 3 || !v.iter().all(|x| x.is_finite()) || n == 0.0 || !n.is_finite() {
                return Err(loc.err(d.span(), key, format!("{v:?} is not valid; expected {what}")));
            }
            Ok([v[0] / n, v[1] / n, v[2] / n])
        })
        .collect()
}

/// The tip grid of `[sweep]`.
fn tip_grid(loc: &Locator, raw: &RawChainSweep) -> AppResult<TipGrid> {
    let axes = [(&raw.x, "sweep.x"), (&raw.y, "sweep.y"), (&raw.z, "sweep.z")];
    match raw.pose.as_ref().map(|p| (p.get_ref().as_str(), p.span())) {
        None => {
            for (l, k) in axes {
                if let Some(l) = l {
                    return Err(loc.err(l.span(), k, "needs pose = \"cartesian\" (x, y, z)"));
                }
            }
            Ok(TipGrid::Fixed)
        }
        Some(("cartesian", span)) => {
            let why = "pose = \"cartesian\" needs x, y and z = [from, to, count] [m] (a count of 1 holds a coordinate)";
            let mut got = Vec::with_capacity(3);
            for (l, k) in axes {
                let l = l.as_ref().ok_or_else(|| loc.err(span.clone(), k, why))?;
                got.push(spec::axis(loc, l, k, "m", 1.0)?);
            }
            let z = got.pop().unwrap_or(GridAxis { values: vec![0.0] });
            let y = got.pop().unwrap_or(GridAxis { values: vec![0.0] });
            let x = got.pop().unwrap_or(GridAxis { values: vec![0.0] });
            Ok(TipGrid::Cartesian { x, y, z })
        }
        Some((other, span)) => Err(loc.err(
            span,
            "sweep.pose",
            format!("unknown pose grid `{other}`; a URDF sweep takes pose = \"cartesian\" (x, y, z in metres, at the orientation of [equilibrium])"),
        )),
    }
}

/// Why `q` cannot be an equilibrium of `sweep` on `c`: outside a joint's URDF limits, or
/// singular for the pose task (`None` when it can).
fn unusable<const N: usize>(c: &Chain<N>, q: &Vector<N>) -> Option<String> {
    for (i, (l, kind)) in c.joint_limits().iter().zip(c.joint_kinds()).enumerate() {
        if !(q[i] >= l.lower - 1e-12 && q[i] <= l.upper + 1e-12) {
            let unit = if *kind == JointKind::Revolute { "rad" } else { "m" };
            return Some(format!(
                "joint `{}` would be at {:.6} {unit}, outside its URDF limits [{:.6}, {:.6}]",
                c.joint_names()[i],
                q[i],
                l.lower,
                l.upper
            ));
        }
    }
    // As for a scenario's own equilibrium, the singularity measure of a cell is normalised
    // at its θ₀ (so the threshold is a fraction of that pose's dexterity); a pose where that
    // is impossible is singular.
    match c.clone().with_reference(q) {
        Ok(_) => None,
        Err(e) => Some(format!(
            "singular for the pose task: {}",
            crate::io::toml_util::core_reason(&e)
        )),
    }
}

/// Every point of the tip grid with its joint solution, solved outward from the point
/// nearest the scenario's tip (seeded with `θ₀`), each later point seeded with the solution
/// of its nearest solved grid neighbour (or `θ₀` when none is solved). Deterministic.
fn solve_poses<const N: usize>(sweep: &ChainSweep, c: &Chain<N>) -> Vec<TipPose> {
    let q0 = Vector::<N>::from_column_slice(&sweep.base.equilibrium);
    let TipGrid::Cartesian { x, y, z } = &sweep.grid else {
        let p = c.pose(&q0).position;
        return vec![TipPose {
            index: 0,
            at: (0, 0, 0),
            target: [p[0], p[1], p[2]],
            q: Some(sweep.base.equilibrium.clone()),
            unreachable: None,
        }];
    };
    let home: Pose = c.pose(&q0);
    let (nx, ny, nz) = (x.values.len(), y.values.len(), z.values.len());
    let n = nx * ny * nz;
    let at = |idx: usize| (idx % nx, (idx / nx) % ny, idx / (nx * ny));
    let target = |idx: usize| {
        let (i, j, k) = at(idx);
        [x.values[i], y.values[j], z.values[k]]
    };
    let dist2 = |a: [f64; 3]| (0..3).map(|d| (a[d] - home.position[d]).powi(2)).sum::<f64>();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| dist2(target(a)).total_cmp(&dist2(target(b))).then(a.cmp(&b)));
    let mut ik = DampedLeastSquares::new(c);
    ik.max_iterations = IK_ITERATIONS;
    ik.tolerance = IK_TOLERANCE;
    let mut solved: Vec<Option<Vector<N>>> = vec![None; n];
    let mut out: Vec<Option<TipPose>> = vec![None; n];
    for &idx in &order {
        let (i, j, k) = at(idx);
        let t = target(idx);
        // The nearest solved neighbour (one step along one axis), in a fixed axis order.
        let mut seed = None;
        let mut best = f64::INFINITY;
        for (di, dj, dk) in [(1, 0, 0), (0, 1, 0), (0, 0, 1)] {
            for s in [-1isize, 1] {
                let (a, b, cc) = (i as isize + s * di, j as isize + s * dj, k as isize + s * dk);
                if a < 0 || b < 0 || cc < 0 || a >= nx as isize || b >= ny as isize || cc >= nz as isize {
                    continue;
                }
                let nb = (cc as usize * ny + b as usize) * nx + a as usize;
                if let Some(q) = solved[nb] {
                    let nt = target(nb);
                    let d = (0..3).map(|m| (nt[m] - t[m]).powi(2)).sum::<f64>();
                    if d < best {
                        best = d;
                        seed = Some(q);
                    }
                }
            }
        }
        let goal = Pose {
            position: Vector::<3>::new(t[0], t[1], t[2]),
            rotation: home.rotation,
        };
        let seed = seed.unwrap_or(q0);
        let (q, why) = match InverseKinematics::<N, 6, Pose>::inverse_kinematics(&ik, &goal, &seed) {
            Ok(q) => match unusable(c, &q) {
                None => (Some(q), None),
                Some(why) => (None, Some(why)),
            },
            Err(e) => (
                None,
                Some(format!("no joint solution at the fixed orientation: {e}")),
            ),
        };
        solved[idx] = q;
        out[idx] = Some(TipPose {
            index: idx,
            at: (i, j, k),
            target: t,
            q: q.map(|q| q.iter().copied().collect()),
            unreachable: why,
        });
    }
    out.into_iter().flatten().collect()
}

/// Runs `cell` on `c`: the comparison `impmap simulate` builds for the cell's scenario,
/// stepped to the end without sampling.
fn run_cell_n<const N: usize>(
    sweep: &ChainSweep,
    c: &Chain<N>,
    cell: &ChainCell,
) -> AppResult<ChainCellResult> {
    let base = &sweep.base;
    let ns = match &base.nullspace {
        Some(spec) => Some(spec.gains::<N>()?),
        None => None,
    };
    if cell.q.len() != N {
        return Err(AppError::Usage(format!(
            "cell {}: {} joint positions for a chain of {N} joints",
            cell.index,
            cell.q.len()
        )));
    }
    let h = sweep.steps[cell.step];
    let q0 = Vector::<N>::from_column_slice(&cell.q);
    // The compiled chain is shared; each cell runs a copy normalised at its own θ₀, as
    // `impmap simulate` normalises the chain of a scenario at its equilibrium.
    let c = &c.clone().with_reference(&q0)?;
    let cfg = PoseComparisonConfig {
        robot: c,
        gains: sweep.gains(cell.gains_scale)?,
        equilibrium: q0,
        methods: base.methods.clone(),
        solver: base.solver,
        step: h,
        singularity_threshold: base.singularity_threshold,
        windows: base.windows(),
        nullspace: ns,
    };
    let mut sim = PoseComparison::new(cfg, sweep.force(cell)?)?;
    let steps = sweep.steps_of(cell.step);
    for _ in 1..steps {
        sim.step();
    }
    let before = sim.cic_pose().position;
    if steps > 0 {
        sim.step();
    }
    let cic_speed = (sim.cic_pose().position - before).norm() / h;
    let rest = sweep.rest_speed.max(2.0 * cic_speed);
    let left = sim.cic_left_workspace();
    let cic_failure = sim.cic_failure().map(|f| FailureRecord {
        time: f.time,
        reason: f.error.to_string(),
    });
    let models = sim
        .lanes()
        .iter()
        .map(|lane| {
            let s = lane.stats();
            let failure = lane
                .failure()
                .map(|f| crate::simulate::run::model_failure_record(f, left));
            let st = lane.state();
            let twist = c.jacobian6(&st.pos) * st.vel;
            let speed = twist.fixed_rows::<3>(0).norm();
            ChainModelCell {
                max_error: s.max_position_error,
                max_rotation_error: s.max_rotation_error,
                final_error: s.final_position_error,
                final_rotation_error: s.final_rotation_error,
                equilibrium: failure.is_none() && cic_failure.is_none() && speed <= rest,
                failure,
                min_singularity: s.min_singularity_measure,
            }
        })
        .collect();
    Ok(ChainCellResult {
        cic_peak_displacement: sim.cic_peak_displacement(),
        cic_peak_rotation: sim.cic_peak_rotation(),
        cic_left_workspace: left,
        cic_failure,
        models,
    })
}

/// The columns of each joint model, after its `<name>_` prefix.
const MODEL: [&str; 8] = [
    "max_error",
    "max_rotation_error",
    "final_error",
    "final_rotation_error",
    "failure_time",
    "failure_reason",
    "min_singularity",
    "equilibrium",
];
/// The reference's columns.
const CIC: [&str; 5] = [
    "cic_peak_displacement",
    "cic_peak_rotation",
    "cic_left_workspace",
    "cic_failure_time",
    "cic_failure_reason",
];

impl ChainSweep {
    /// Number of parameter columns: `cell, pose, x, y, z`, one per joint, then `amplitude,
    /// dir_x, dir_y, dir_z, gains_scale, step`.
    fn params(&self) -> usize {
        5 + self.base.dof() + 6
    }
}

impl Job for ChainSweep {
    type Cell = ChainCell;
    type Result = ChainCellResult;

    fn name(&self) -> &str {
        &self.name
    }

    fn text(&self) -> &str {
        &self.toml
    }

    fn cells(&self) -> (Vec<ChainCell>, usize) {
        let (na, nd) = (
            self.amplitudes.as_ref().map_or(1, Vec::len),
            self.directions.as_ref().map_or(1, Vec::len),
        );
        let mut cells = Vec::new();
        let mut skipped = 0;
        for pose in &self.poses {
            let Some(q) = &pose.q else {
                skipped += self.cells_per_pose();
                continue;
            };
            for a in 0..na {
                for d in 0..nd {
                    for g in 0..self.gains_scale.len() {
                        for s in 0..self.steps.len() {
                            cells.push(ChainCell {
                                index: cells.len(),
                                pose: pose.index,
                                q: q.clone(),
                                target: pose.target,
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

    fn cell_index(cell: &ChainCell) -> usize {
        cell.index
    }

    fn model_steps(&self, cell: &ChainCell) -> u64 {
        self.steps_of(cell.step) * (self.base.methods.len() as u64 + 1)
    }

    fn run_cells(
        &self,
        cells: &[ChainCell],
        stop: &AtomicBool,
        done: &(dyn Fn(u64) + Sync),
    ) -> AppResult<Vec<Option<ChainCellResult>>> {
        let finished = AtomicU64::new(0);
        let out: Vec<AppResult<Option<ChainCellResult>>> = cells
            .par_iter()
            .with_max_len(1)
            .map(|cell| {
                if stop.load(Ordering::Relaxed) {
                    return Ok(None);
                }
                let r = self.run_cell(cell)?;
                done(finished.fetch_add(1, Ordering::Relaxed) + 1);
                Ok(Some(r))
            })
            .collect();
        out.into_iter().collect()
    }

    fn header(&self) -> Vec<String> {
        let mut h: Vec<String> = ["cell", "pose", "x", "y", "z"]
            .iter()
            .map(|s| (*s).to_string())
            .collect();
        h.extend((1..=self.base.dof()).map(|i| format!("q{i}")));
        h.extend(
            ["amplitude", "dir_x", "dir_y", "dir_z", "gains_scale", "step"]
                .iter()
                .chain(&CIC)
                .map(|s| (*s).to_string()),
        );
        for m in &self.base.methods {
            h.extend(MODEL.iter().map(|c| format!("{}_{c}", m.name())));
        }
        h
    }

    fn row(&self, cell: &ChainCell, r: &ChainCellResult) -> Vec<String> {
        let u = self.direction_of(cell);
        let mut out = vec![cell.index.to_string(), cell.pose.to_string()];
        out.extend(cell.target.iter().map(|v| num(*v)));
        out.extend(cell.q.iter().map(|v| num(*v)));
        out.extend([
            num(self.amplitude_of(cell)),
            num(u[0]),
            num(u[1]),
            num(u[2]),
            num(self.gains_scale[cell.gains_scale]),
            num(self.steps[cell.step]),
            num(r.cic_peak_displacement),
            num(r.cic_peak_rotation),
            opt(r.cic_left_workspace),
            opt(r.cic_failure.as_ref().map(|f| f.time)),
            r.cic_failure
                .as_ref()
                .map_or_else(String::new, |f| f.reason.clone()),
        ]);
        for m in &r.models {
            out.extend([
                num(m.max_error),
                num(m.max_rotation_error),
                num(m.final_error),
                num(m.final_rotation_error),
                opt(m.failure.as_ref().map(|f| f.time)),
                m.failure.as_ref().map_or_else(String::new, |f| f.reason.clone()),
                num(m.min_singularity),
                if m.equilibrium { "yes" } else { "no" }.to_string(),
            ]);
        }
        out
    }

    fn parse_row(&self, row: &Row<'_>) -> AppResult<ChainCellResult> {
        let base = self.params();
        let mut models = Vec::with_capacity(self.base.methods.len());
        for k in 0..self.base.methods.len() {
            let c = base + CIC.len() + k * MODEL.len();
            models.push(ChainModelCell {
                max_error: row.num(c)?,
                max_rotation_error: row.num(c + 1)?,
                final_error: row.num(c + 2)?,
                final_rotation_error: row.num(c + 3)?,
                failure: row.failure(c + 4)?,
                min_singularity: row.num(c + 6)?,
                equilibrium: row.yes_no(c + 7)?,
            });
        }
        Ok(ChainCellResult {
            cic_peak_displacement: row.num(base)?,
            cic_peak_rotation: row.num(base + 1)?,
            cic_left_workspace: row.opt(base + 2)?,
            cic_failure: row.failure(base + 3)?,
            models,
        })
    }

    fn summary(
        &self,
        sha: &str,
        cells: &[ChainCell],
        results: &[Option<ChainCellResult>],
        skipped: usize,
        shard: Option<(usize, usize)>,
    ) -> Value {
        summary(self, sha, cells, results, skipped, shard)
    }

    fn figures(
        &self,
        cells: &[ChainCell],
        results: &[Option<ChainCellResult>],
        dir: &Path,
    ) -> AppResult<Vec<Figure>> {
        figures(self, cells, results, dir)
    }

    fn failures(r: &ChainCellResult) -> (bool, bool) {
        (
            r.cic_failure.is_some(),
            r.models.iter().any(|m| m.failure.is_some()),
        )
    }

    fn skipped_what(&self) -> &'static str {
        "at unreachable tip targets"
    }
}

/// The JSON of one cell and one model's result in it.
fn cell_json(sweep: &ChainSweep, cell: &ChainCell, r: &ChainCellResult, k: usize) -> Value {
    let m = &r.models[k];
    json!({
        "cell": cell.index,
        "pose": cell.pose,
        "target": cell.target,
        "q": cell.q,
        "amplitude": sweep.amplitude_of(cell),
        "direction": sweep.direction_of(cell),
        "gains_scale": sweep.gains_scale[cell.gains_scale],
        "step": sweep.steps[cell.step],
        "max_error": m.max_error,
        "max_rotation_error": m.max_rotation_error,
        "final_error": m.final_error,
        "final_rotation_error": m.final_rotation_error,
        "failure": m.failure.as_ref().map(|f| json!({"time": f.time, "reason": f.reason})),
        "min_singularity": m.min_singularity,
        "equilibrium": m.equilibrium,
    })
}

/// `summary.json` of a URDF sweep: as a planar sweep's (worst and median cells of each model
/// by max position error, failure and threshold counts), with each model's worst rotation
/// error and the list of unreachable tip targets with the reason.
fn summary(
    sweep: &ChainSweep,
    sha256: &str,
    cells: &[ChainCell],
    results: &[Option<ChainCellResult>],
    skipped: usize,
    shard: Option<(usize, usize)>,
) -> Value {
    let done: Vec<(&ChainCell, &ChainCellResult)> = cells
        .iter()
        .zip(results)
        .filter_map(|(c, r)| r.as_ref().map(|r| (c, r)))
        .collect();
    let base = &sweep.base;
    let mut models = super::summary::models_json(
        &base.methods,
        &sweep.thresholds,
        &done,
        |c| c.index,
        |r, k| super::summary::Rank {
            max_error: r.models[k].max_error,
            failed: r.models[k].failure.is_some(),
            equilibrium: r.models[k].equilibrium,
        },
        |c, r, k| cell_json(sweep, c, r, k),
    );
    for (k, m) in base.methods.iter().enumerate() {
        let worst_rot = done
            .iter()
            .map(|(_, r)| r.models[k].max_rotation_error)
            .fold(None, |a: Option<f64>, v| Some(a.map_or(v, |a| a.max(v))));
        if let Some(Value::Object(o)) = models.get_mut(m.name()) {
            o.insert("worst_max_rotation_error".into(), json!(worst_rot));
        }
    }
    let grid = match &sweep.grid {
        TipGrid::Fixed => json!({"kind": "fixed", "q": base.equilibrium}),
        TipGrid::Cartesian { x, y, z } => json!({
            "kind": "cartesian",
            "x": x.values,
            "y": y.values,
            "z": z.values,
        }),
    };
    let unreachable: Vec<Value> = sweep
        .poses
        .iter()
        .filter_map(|p| {
            p.unreachable
                .as_ref()
                .map(|why| json!({"pose": p.index, "target": p.target, "reason": why}))
        })
        .collect();
    let model_steps: u64 = done.iter().map(|(c, _)| sweep.model_steps(c)).sum();
    let mut v = json!({
        "command": "sweep",
        "impmap_version": crate::io::provenance::VERSION,
        "input": {"file": sweep.file, "sha256": sha256, "bytes": sweep.toml.len()},
        "name": sweep.name,
        "description": base.description,
        "robot": {
            "urdf": base.urdf_record,
            "base": base.base,
            "tip": base.tip,
            "joints": with_chain!(&base.chain, c, _N => c.joint_names().to_vec()),
            "task": base.task.name(),
        },
        "methods": base.methods.iter().map(|m| m.name()).collect::<Vec<_>>(),
        "solver": base.solver.to_string(),
        "end_time": base.end_time,
        "rest_speed": sweep.rest_speed,
        "thresholds": sweep.thresholds,
        "axes": {
            "pose": grid,
            "amplitudes": sweep.amplitudes,
            "directions": sweep.directions,
            "gains_scale": sweep.gains_scale,
            "steps": sweep.steps,
        },
        "cells": {
            "runnable": cells.len(),
            "done": done.len(),
            "skipped_unreachable": skipped,
            "model_steps": model_steps,
        },
        "unreachable": unreachable,
        "cic": {
            "failed_cells": done.iter().filter(|(_, r)| r.cic_failure.is_some()).count(),
            "left_workspace_cells": done.iter().filter(|(_, r)| r.cic_left_workspace.is_some()).count(),
        },
        "models": models,
    });
    if let (Some((i, n)), Some(obj)) = (shard, v.as_object_mut()) {
        obj.insert("shard".into(), json!({"index": i, "count": n}));
    }
    v
}

/// The figures of a URDF sweep: for each joint model and each height `z` of the tip grid, a
/// heat map over the `(x, y)` slice of each target's worst max position error over the other
/// axes (`heatmap_<method>_z<k>`), when the slice has at least 2 × 2 points. Unreachable
/// targets are left blank.
fn figures(
    sweep: &ChainSweep,
    cells: &[ChainCell],
    results: &[Option<ChainCellResult>],
    dir: &Path,
) -> AppResult<Vec<Figure>> {
    let TipGrid::Cartesian { x, y, z } = &sweep.grid else {
        return Ok(Vec::new());
    };
    let (nx, ny) = (x.values.len(), y.values.len());
    if nx < 2 || ny < 2 {
        return Ok(Vec::new());
    }
    let mut out = Vec::new();
    for (k, m) in sweep.base.methods.iter().enumerate() {
        // Per pose: (worst max error over the cells that ran to the end, failed somewhere).
        let mut vals: Vec<Option<(f64, bool)>> = vec![None; sweep.poses.len()];
        for (c, r) in cells.iter().zip(results) {
            let Some(r) = r else { continue };
            let mc = &r.models[k];
            let v = vals[c.pose].get_or_insert((f64::NAN, false));
            if mc.failure.is_none() {
                v.0 = if v.0.is_nan() {
                    mc.max_error
                } else {
                    v.0.max(mc.max_error)
                };
            }
            v.1 |= mc.failure.is_some() || !mc.equilibrium;
        }
        for (kz, zv) in z.values.iter().enumerate() {
            let slice = vals[kz * nx * ny..(kz + 1) * nx * ny].to_vec();
            let g = crate::sweep::figures::GridHeat {
                name: format!("heatmap_{}_z{kz}", m.name()),
                title: format!(
                    "{}: max position error vs CIC, tip at z = {} m{}",
                    m.label(),
                    num(*zv),
                    over_text(sweep)
                ),
                xs: &x.values,
                ys: &y.values,
                values: slice,
                thresholds: &sweep.thresholds,
                axes: ("x [m]".into(), "y [m]".into()),
            };
            out.push(crate::sweep::figures::write_grid_heat(&g, dir)?);
        }
    }
    Ok(out)
}

/// ", worst over 4 directions, 2 loads" and the like, for titles.
fn over_text(sweep: &ChainSweep) -> String {
    let mut parts = Vec::new();
    for (n, what) in [
        (sweep.amplitudes.as_ref().map_or(1, Vec::len), "loads"),
        (sweep.directions.as_ref().map_or(1, Vec::len), "directions"),
        (sweep.gains_scale.len(), "gain scales"),
        (sweep.steps.len(), "steps"),
    ] {
        if n > 1 {
            parts.push(format!("{n} {what}"));
        }
    }
    if parts.is_empty() {
        String::new()
    } else {
        format!(", worst over {}", parts.join(", "))
    }
}

/// What `impmap check` says about a valid URDF sweep: its axes, cell counts, unreachable
/// targets and an estimate of the run time on one core.
#[must_use]
pub fn check_summary(sweep: &ChainSweep) -> String {
    let (cells, skipped) = sweep.cells();
    let steps: u64 = cells.iter().map(|c| sweep.model_steps(c)).sum();
    let (nx, ny, nz) = sweep.grid.shape();
    let unreachable = sweep.poses.iter().filter(|p| p.q.is_none()).count();
    format!(
        "OK: {}: sweep `{}`: {} joints of {} to `{}`, pose task; tip grid {nx}×{ny}×{nz} ({unreachable} unreachable), {} amplitude(s), {} direction(s), {} gain scale(s), {} step(s): {} cells to run, {skipped} skipped; {} model-steps, ≈ {:.1} s on one core\n",
        sweep.file,
        sweep.name,
        sweep.base.dof(),
        sweep.base.urdf.display(),
        sweep.base.tip,
        sweep.amplitudes.as_ref().map_or(1, Vec::len),
        sweep.directions.as_ref().map_or(1, Vec::len),
        sweep.gains_scale.len(),
        sweep.steps.len(),
        cells.len(),
        steps,
        steps as f64 * crate::progress::CHAIN_MODEL_STEP
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use impmap::robot::SerialChain;

    /// A small UR5 sweep: 0.3 s at h = 1e-3 s of a 0.2 s sin² push, with the `[sweep]`
    /// table `sweep`.
    fn text(sweep: &str) -> String {
        let shipped = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/sweep-ur5.toml"),
        )
        .unwrap();
        let scenario = shipped.split("\n[sweep]").next().unwrap();
        scenario
            .replace("duration = 1.0", "duration = 0.2")
            .replace("end_time = 2.0", "end_time = 0.3")
            + "\n[sweep]\n"
            + sweep
    }

    fn parse(sweep: &str) -> ChainSweep {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        ChainSweep::parse_with(&text(sweep), "t.toml", Some(&dir), false).unwrap()
    }

    /// A cell's numbers are those of the single-scenario run (`chain::run::run`, which
    /// `impmap simulate` uses) of the cell's scenario, to the bit — over poses from the
    /// inverse kinematics, loads, directions, gain scales and steps.
    #[test]
    fn a_cell_is_the_single_scenario_run() {
        let sweep = parse(
            "pose = \"cartesian\"\nx = [0.35, 0.5, 2]\ny = [0.1, 0.1, 1]\nz = [0.3, 0.3, 1]\namplitudes = [20.0, 90.0]\ndirections = [[0.0, 1.0, 0.0], [1.0, 0.0, -1.0]]\ngains_scale = [1.0, 2.0]\nsteps = [1e-3, 2e-3]",
        );
        let (cells, skipped) = sweep.cells();
        assert_eq!((cells.len(), skipped), (2 * 2 * 2 * 2 * 2, 0));
        for cell in cells.iter().step_by(3) {
            let r = sweep.run_cell(cell).unwrap();
            let one = crate::simulate::chain::run::run(&sweep.scenario_of(cell).unwrap()).unwrap();
            assert_eq!(r.cic_peak_displacement, one.cic_peak_displacement);
            assert_eq!(Some(r.cic_peak_rotation), one.cic_peak_rotation);
            assert_eq!(r.models.len(), one.models.len());
            for (m, o) in r.models.iter().zip(&one.models) {
                assert_eq!(m.max_error, o.max_position_error, "{}", o.method);
                assert_eq!(Some(m.max_rotation_error), o.max_rotation_error, "{}", o.method);
                assert_eq!(m.final_error, o.final_position_error, "{}", o.method);
                assert_eq!(
                    Some(m.final_rotation_error),
                    o.final_rotation_error,
                    "{}",
                    o.method
                );
                assert_eq!(m.min_singularity, o.min_singularity_measure, "{}", o.method);
                assert_eq!(m.failure, o.failure, "{}", o.method);
            }
        }
    }

    /// Every reachable target is reached at the fixed orientation; a target beyond the arm's
    /// reach is reported unreachable with the solver's reason, and its cells are skipped.
    #[test]
    fn targets_are_reached_or_reported() {
        let sweep = parse("pose = \"cartesian\"\nx = [0.3, 1.8, 2]\ny = [0.1, 0.2, 2]\nz = [0.4, 0.4, 1]\namplitudes = [10.0, 20.0]");
        let impmap::robot::AnyChain::J6(c) = &sweep.base.chain else {
            panic!("the UR5 has six joints");
        };
        let q0 = Vector::<6>::from_column_slice(&sweep.base.equilibrium);
        let home = c.pose(&q0);
        let mut reached = 0;
        for p in &sweep.poses {
            match &p.q {
                Some(q) => {
                    let x = c.pose(&Vector::<6>::from_column_slice(q));
                    let e = SerialChain::<6, 6>::task_error(
                        c,
                        &Pose {
                            position: Vector::<3>::new(p.target[0], p.target[1], p.target[2]),
                            rotation: home.rotation,
                        },
                        &x,
                    );
                    assert!(e.amax() <= IK_TOLERANCE, "pose {}: {e}", p.index);
                    assert!(p.unreachable.is_none());
                    reached += 1;
                }
                None => {
                    // 1.8 m is beyond the UR5's reach (under 1 m).
                    assert_eq!(p.target[0], 1.8, "pose {} unreachable", p.index);
                    assert!(p.unreachable.as_ref().unwrap().contains("did not converge"));
                }
            }
        }
        // x = 0.3 at both y is reachable; 1.8 is not.
        assert_eq!(reached, 2);
        let (cells, skipped) = sweep.cells();
        assert_eq!((cells.len(), skipped), (2 * 2, 2 * 2));
        assert!(cells.iter().all(|c| sweep.poses[c.pose].q.is_some()));
    }

    /// A row of `sweep.csv` reads back into the result it was written from.
    #[test]
    fn rows_read_back_exactly() {
        let sweep = parse("amplitudes = [40.0, 200.0]\ndirections = [[0.0, 0.0, 1.0]]");
        let (cells, _) = sweep.cells();
        let stop = AtomicBool::new(false);
        let results = sweep.run_cells(&cells, &stop, &|_| {}).unwrap();
        let csv = crate::sweep::table::render(&sweep, &cells, &results, None).unwrap();
        let back = crate::sweep::table::read(
            &sweep,
            &cells,
            std::str::from_utf8(&csv).unwrap(),
            "sweep.csv",
            None,
        )
        .unwrap();
        assert_eq!(back, results);
    }

    /// Amplitude and direction replace the force of pulses with a force and keep the moment
    /// pulses as they are.
    #[test]
    fn the_load_axes_set_the_force_only() {
        let src = text("amplitudes = [5.0]\ndirections = [[3.0, 0.0, 4.0]]").replace(
            "[simulation]",
            "[[force.segments]]\nshape = \"sin2\"\nstart = 0.2\nduration = 0.05\nforce = [0.0, 0.0, 0.0]\nmoment = [1.0, 0.0, 0.0]\n\n[simulation]",
        );
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        let sweep = ChainSweep::parse_with(&src, "t.toml", Some(&dir), false).unwrap();
        let (cells, _) = sweep.cells();
        let p = sweep.pulses(&cells[0]);
        assert_eq!(p[0].wrench, [3.0, 0.0, 4.0, 0.0, 0.0, 0.0]);
        assert_eq!(p[1], sweep.base.pulses[1]);
        assert_eq!(sweep.amplitude_of(&cells[0]), 5.0);
    }
}
