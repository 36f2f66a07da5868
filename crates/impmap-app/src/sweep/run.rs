//! Running sweep cells: each cell is one full comparison (CIC and the scenario's joint
//! models, [`impmap::sim::Comparison`]) on the summary-only path — the per-step error
//! statistics of the core, no samples, no files — and the cells run in parallel on a rayon
//! pool, all borrowing the sweep's one robot model.
//!
//! By default the cells run on the batched engine ([`impmap::sim::batch`], four cells per
//! AVX2 register) where the processor has AVX2, and on the scalar engine otherwise
//! ([`Engine`]); a batched cell equals the scalar engine's bit for bit. Results
//! are kept by cell index, so they are the same whatever the number of threads or the order
//! the cells finish in.

use super::spec::{Cell, Sweep};
use crate::error::{AppError, AppResult};
use crate::record::FailureRecord;
use crate::simulate::run::model_failure_record;
use impmap::force::ForceProfile;
use impmap::robot::PlanarArm;
use impmap::sim::batch::{Batch, BatchCell, BatchConfig, CellOutcome, Isa, LaneOutcome, LANES};
use impmap::sim::lanes::LaneComparison;
use impmap::sim::{Comparison, ComparisonConfig};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// What one joint model of one cell gave.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelCell {
    /// `max ‖X_model − X_CIC‖` over every integration step [m].
    pub max_error: f64,
    /// `‖X_model − X_CIC‖` at the last completed step [m].
    pub final_error: f64,
    /// When and why the model stopped, if it did.
    pub failure: Option<FailureRecord>,
    /// Smallest singularity measure `|sin θ₂|` seen (dimensionless).
    pub min_singularity: f64,
    /// Whether the model kept a static equilibrium: it ran to the end (a model that loses its
    /// equilibrium under the load runs into the singularity and stops there), the reference
    /// did too, and its tip then is at rest or settling like the reference: `‖J θ̇‖ ≤
    /// max(rest_speed, 2 ‖Ẋ_CIC‖)` at the end.
    pub equilibrium: bool,
}

/// What one cell gave: the reference and every joint model, in the scenario's method order.
#[derive(Debug, Clone, PartialEq)]
pub struct CellResult {
    /// `max ‖X_CIC − X₀‖` over every step [m].
    pub cic_peak_displacement: f64,
    /// When the CIC reference first left the reachable workspace [s], if it did.
    pub cic_left_workspace: Option<f64>,
    /// When and why the CIC reference stopped, if it did.
    pub cic_failure: Option<FailureRecord>,
    /// The joint models.
    pub models: Vec<ModelCell>,
}

/// The comparison of `cell`, built as a single-scenario run builds it, sharing `robot`.
///
/// # Errors
/// [`AppError::Core`] if the core refuses the configuration (not for a validated sweep).
pub fn comparison<'r>(
    sweep: &Sweep,
    robot: &'r PlanarArm<2>,
    cell: &Cell,
) -> AppResult<Comparison<&'r PlanarArm<2>, ForceProfile<2>, 2, 2>> {
    let base = &sweep.base;
    let cfg = ComparisonConfig {
        robot,
        gains: sweep.gains(cell.gains_scale)?,
        equilibrium: cell.q,
        methods: base.methods.clone(),
        solver: base.solver,
        step: sweep.steps[cell.step],
        singularity_threshold: base.singularity_threshold,
        windows: base.windows(),
    };
    Ok(Comparison::new(cfg, sweep.force(cell)?)?)
}

/// Runs one cell to the scenario's end time on the scalar engine (one `Comparison`) and
/// summarises it.
///
/// # Errors
/// As [`comparison`].
pub fn run_cell(sweep: &Sweep, cell: &Cell) -> AppResult<CellResult> {
    let mut sim = comparison(sweep, &sweep.base.robot, cell)?;
    let steps = sweep.steps_of(cell.step);
    for _ in 0..steps {
        sim.step();
    }
    let outcome = CellOutcome {
        cic_state: *sim.cic_state(),
        cic_failure: sim.cic_failure().cloned(),
        cic_peak_displacement: sim.cic_peak_displacement(),
        cic_left_workspace: sim.cic_left_workspace(),
        models: sim
            .lanes()
            .iter()
            .map(|lane| LaneOutcome {
                method: lane.method(),
                state: *lane.state(),
                failure: lane.failure().cloned(),
                stats: lane.stats().clone(),
                task_velocity: lane.kinematics().j * lane.state().vel,
            })
            .collect(),
    };
    Ok(summarise(sweep, &outcome))
}

/// A cell's row from what its comparison ended with (scalar or batched, the same fields).
fn summarise(sweep: &Sweep, o: &CellOutcome) -> CellResult {
    let left = o.cic_left_workspace;
    // At rest, or settling no slower than twice the reference (which is still settling).
    let rest = sweep.rest_speed.max(2.0 * o.cic_state.vel.norm());
    let cic_failure = o.cic_failure.as_ref().map(|f| FailureRecord {
        time: f.time,
        reason: f.error.to_string(),
    });
    let models = o
        .models
        .iter()
        .map(|lane| {
            let st = &lane.stats;
            let failure = lane.failure.as_ref().map(|f| model_failure_record(f, left));
            let speed = lane.task_velocity.norm();
            ModelCell {
                max_error: st.max_error_norm,
                final_error: st.final_error_norm,
                equilibrium: failure.is_none() && cic_failure.is_none() && speed <= rest,
                failure,
                min_singularity: st.min_singularity_measure,
            }
        })
        .collect();
    CellResult {
        cic_peak_displacement: o.cic_peak_displacement,
        cic_left_workspace: left,
        cic_failure,
        models,
    }
}

/// Which engine runs the cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Engine {
    /// One `Comparison` per cell.
    Scalar,
    /// [`impmap::sim::batch`]: cells of the same solver step, in cell order, four at a time,
    /// with the step loop compiled for the given instruction set (the portable loop where the
    /// processor lacks it). Its cells equal the scalar engine's bit for bit.
    Batched(Isa),
}

impl Default for Engine {
    /// The batched engine's AVX2 loop where the processor has AVX2; the scalar engine
    /// otherwise (the batched portable loop is the safe fallback, but not faster than it).
    fn default() -> Self {
        if Isa::Avx2.available() {
            Engine::Batched(Isa::Avx2)
        } else {
            Engine::Scalar
        }
    }
}

/// A batch of at most this many cells runs each cell on the lane engine
/// ([`impmap::sim::lanes`], one pass of the step loop for all its joint models) instead of
/// side by side (one pass per joint model, the spare lanes repeating a cell): with three
/// joint models, one or two cells take fewer passes so. The results are the same bits.
const LANE_ENGINE_UP_TO: usize = 2;

/// Runs the cells `batch` (indices into `cells`, all of one solver step, at most
/// [`LANES`]) side by side, or one after another on the lane engine when they are at most
/// [`LANE_ENGINE_UP_TO`] and there are more joint models than cells.
fn run_batch(sweep: &Sweep, cells: &[Cell], batch: &[usize], isa: Isa) -> AppResult<Vec<CellResult>> {
    let first = &cells[batch[0]];
    let base = &sweep.base;
    let cfg = BatchConfig {
        methods: base.methods.clone(),
        solver: base.solver,
        step: sweep.steps[first.step],
        steps: sweep.steps_of(first.step),
        singularity_threshold: base.singularity_threshold,
        windows: base.windows(),
    };
    let forces = batch
        .iter()
        .map(|&i| sweep.force(&cells[i]))
        .collect::<AppResult<Vec<_>>>()?;
    let lanes = batch
        .iter()
        .zip(&forces)
        .map(|(&i, force)| {
            Ok(BatchCell {
                robot: base.robot,
                gains: sweep.gains(cells[i].gains_scale)?,
                equilibrium: cells[i].q,
                force,
            })
        })
        .collect::<AppResult<Vec<_>>>()?;
    if lanes.len() <= LANE_ENGINE_UP_TO && cfg.methods.len() > lanes.len() {
        return lanes
            .iter()
            .map(|&cell| {
                let mut l = LaneComparison::new(&cfg, cell)?;
                l.run(isa);
                Ok(summarise(sweep, &l.outcome()))
            })
            .collect();
    }
    let mut b = Batch::new(&cfg, &lanes)?;
    b.run(isa);
    Ok(b.outcomes().iter().map(|o| summarise(sweep, o)).collect())
}

/// The batches of `cells`: their indices grouped by solver step in cell order, then cut into
/// runs of [`LANES`]. The grouping depends on the cells alone, never on the thread count.
#[must_use]
pub fn batches(cells: &[Cell]) -> Vec<Vec<usize>> {
    let mut steps: Vec<usize> = cells.iter().map(|c| c.step).collect();
    steps.sort_unstable();
    steps.dedup();
    let mut out = Vec::new();
    for s in steps {
        let of: Vec<usize> = (0..cells.len()).filter(|&i| cells[i].step == s).collect();
        out.extend(of.chunks(LANES).map(<[usize]>::to_vec));
    }
    out
}

/// Model-steps of `cell`: its integration steps times (methods + 1, for CIC).
#[must_use]
pub fn model_steps(sweep: &Sweep, cell: &Cell) -> u64 {
    sweep.steps_of(cell.step) * (sweep.base.methods.len() as u64 + 1)
}

/// Runs `cells` in parallel on the current rayon pool with the default [`Engine`] and returns
/// their results in the order of `cells`; `None` for a cell not started because `stop` was
/// set. `done` is called with the number of cells finished so far, from any thread.
///
/// # Errors
/// The first error of a cell, in cell order.
pub fn run_cells(
    sweep: &Sweep,
    cells: &[Cell],
    stop: &AtomicBool,
    done: &(dyn Fn(u64) + Sync),
) -> AppResult<Vec<Option<CellResult>>> {
    run_cells_with(sweep, cells, stop, done, Engine::default())
}

/// [`run_cells`] on `engine`. The results are the same on every engine.
///
/// # Errors
/// As [`run_cells`].
pub fn run_cells_with(
    sweep: &Sweep,
    cells: &[Cell],
    stop: &AtomicBool,
    done: &(dyn Fn(u64) + Sync),
    engine: Engine,
) -> AppResult<Vec<Option<CellResult>>> {
    let finished = AtomicU64::new(0);
    match engine {
        Engine::Scalar => {
            let out: Vec<AppResult<Option<CellResult>>> = cells
                .par_iter()
                .with_max_len(1)
                .map(|cell| {
                    if stop.load(Ordering::Relaxed) {
                        return Ok(None);
                    }
                    let r = run_cell(sweep, cell)?;
                    done(finished.fetch_add(1, Ordering::Relaxed) + 1);
                    Ok(Some(r))
                })
                .collect();
            out.into_iter().collect()
        }
        Engine::Batched(isa) => {
            let batches = batches(cells);
            let out: Vec<AppResult<Option<Vec<CellResult>>>> = batches
                .par_iter()
                .with_max_len(1)
                .map(|batch| {
                    if stop.load(Ordering::Relaxed) {
                        return Ok(None);
                    }
                    let r = run_batch(sweep, cells, batch, isa)?;
                    let n = batch.len() as u64;
                    done(finished.fetch_add(n, Ordering::Relaxed) + n);
                    Ok(Some(r))
                })
                .collect();
            let mut results: Vec<Option<CellResult>> = vec![None; cells.len()];
            let mut first_error = None;
            for (batch, r) in batches.iter().zip(out) {
                match r {
                    Ok(Some(rs)) => {
                        for (&i, r) in batch.iter().zip(rs) {
                            results[i] = Some(r);
                        }
                    }
                    Ok(None) => {}
                    // The error of the batch holding the earliest cell.
                    Err(e) => {
                        if first_error.as_ref().is_none_or(|(at, _)| batch[0] < *at) {
                            first_error = Some((batch[0], e));
                        }
                    }
                }
            }
            match first_error {
                Some((_, e)) => Err(e),
                None => Ok(results),
            }
        }
    }
}

/// A rayon pool of `threads` threads (`None`: rayon's default, all cores or
/// `RAYON_NUM_THREADS`).
///
/// # Errors
/// [`AppError::Usage`] when the pool cannot be built.
pub fn pool(threads: Option<usize>) -> AppResult<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        b = b.num_threads(n);
    }
    b.build()
        .map_err(|e| AppError::Usage(format!("cannot start the worker threads: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulate::scenario::ScenarioForce;

    const SWEEP: &str = r#"
[robot]
kind = "fum-scara"
[equilibrium]
unit = "deg"
joints = [20.0, 75.0]
[gains]
mass = [10.0, 10.0]
damping = [100.0, 100.0]
stiffness = [100.0, 100.0]
[force]
[[force.segments]]
shape = "sin2"
start = 0.0
duration = 0.8
amplitude = 1.0
direction = [1.0, 0.0]
[simulation]
step = 1e-3
end_time = 1.0
[sweep]
amplitudes = [7.0, 35.0]
directions = [200.0]
"#;

    /// A cell's numbers are those of the single-scenario run (`run::run`, which `impmap
    /// simulate` uses) of the same scenario with the cell's force, to the bit.
    #[test]
    fn a_cell_is_the_single_scenario_run() {
        let sweep = Sweep::parse(SWEEP, "t.toml", None).unwrap();
        let (cells, skipped) = sweep.cells();
        assert_eq!((cells.len(), skipped), (2, 0));
        for cell in &cells {
            let r = run_cell(&sweep, cell).unwrap();
            let mut scn = sweep.base.clone();
            scn.force = ScenarioForce::Segments(sweep.force(cell).unwrap());
            let one = crate::simulate::run::run(&scn).unwrap();
            assert_eq!(r.cic_peak_displacement, one.cic_peak_displacement);
            assert_eq!(r.models.len(), one.models.len());
            for (m, o) in r.models.iter().zip(&one.models) {
                assert_eq!(m.max_error, o.stats.max_error_norm, "{}", o.method);
                assert_eq!(m.final_error, o.stats.final_error_norm, "{}", o.method);
                assert_eq!(m.min_singularity, o.stats.min_singularity_measure, "{}", o.method);
                assert_eq!(
                    m.failure.as_ref().map(|f| f.time),
                    o.failure.as_ref().map(|f| f.time)
                );
            }
        }
    }

    /// The batched engine (both instruction-set paths) gives every cell exactly the scalar
    /// engine's result, over poses, loads that make SMM and CCT fail, gain scales and two
    /// solver steps (which form separate batches), with ragged batches.
    #[test]
    fn batched_cells_equal_scalar_cells() {
        let src = SWEEP.replace(
            "amplitudes = [7.0, 35.0]\ndirections = [200.0]",
            "pose = \"joints\"\nunit = \"rad\"\nq1 = [-0.5, 0.5, 3]\nq2 = [0.6, 1.5, 2]\namplitudes = [7.0, 35.0]\ndirections = [30.0, 200.0]\ngains_scale = [1.0, 3.0]\nsteps = [1e-3, 2.5e-3]",
        );
        let sweep = Sweep::parse(&src, "t.toml", None).unwrap();
        let (cells, _) = sweep.cells();
        assert_eq!(cells.len(), 3 * 2 * 2 * 2 * 2 * 2);
        let stop = AtomicBool::new(false);
        let scalar = run_cells_with(&sweep, &cells, &stop, &|_| {}, Engine::Scalar).unwrap();
        let failed = scalar
            .iter()
            .flatten()
            .flat_map(|r| &r.models)
            .filter(|m| m.failure.is_some())
            .count();
        assert!(failed > 0, "some model must fail in this grid");
        for isa in [Isa::Portable, Isa::Avx2] {
            let got = run_cells_with(&sweep, &cells, &stop, &|_| {}, Engine::Batched(isa)).unwrap();
            assert_eq!(got, scalar, "{}", isa.name());
        }
        // Ragged: every subset size 1..=6 of the first cells (1, 2, 5 and 6 end in a batch
        // of one or two cells, which runs on the lane engine), on both paths.
        for isa in [Isa::Portable, Isa::Avx2] {
            for n in 1..=6 {
                let got = run_cells_with(&sweep, &cells[..n], &stop, &|_| {}, Engine::Batched(isa)).unwrap();
                assert_eq!(got, scalar[..n], "{n} cells on {}", isa.name());
            }
        }
        // Cells that fail mid-run are among those of the lane engine.
        let failing: Vec<Cell> = cells
            .iter()
            .zip(&scalar)
            .filter(|(_, r)| r.as_ref().unwrap().models.iter().any(|m| m.failure.is_some()))
            .map(|(c, _)| *c)
            .take(2)
            .collect();
        assert_eq!(failing.len(), 2);
        let want = run_cells_with(&sweep, &failing, &stop, &|_| {}, Engine::Scalar).unwrap();
        for isa in [Isa::Portable, Isa::Avx2] {
            let got = run_cells_with(&sweep, &failing, &stop, &|_| {}, Engine::Batched(isa)).unwrap();
            assert_eq!(got, want, "{}", isa.name());
        }
    }

    /// Batches group cells of one step in cell order, four at a time, and cover every cell once.
    #[test]
    fn batches_follow_cell_order() {
        let src = SWEEP.replace(
            "directions = [200.0]",
            "directions = [200.0, 10.0, 20.0]\nsteps = [1e-3, 2e-3]",
        );
        let sweep = Sweep::parse(&src, "t.toml", None).unwrap();
        let (cells, _) = sweep.cells();
        let b = batches(&cells);
        let mut seen: Vec<usize> = b.iter().flatten().copied().collect();
        for batch in &b {
            assert!(batch.len() <= LANES && !batch.is_empty());
            assert!(batch.windows(2).all(|w| w[0] < w[1]));
            assert!(batch.iter().all(|&i| cells[i].step == cells[batch[0]].step));
        }
        seen.sort_unstable();
        assert_eq!(seen, (0..cells.len()).collect::<Vec<_>>());
    }
}
