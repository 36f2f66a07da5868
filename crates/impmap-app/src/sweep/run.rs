//! Running sweep cells: each cell is one full comparison (CIC and the scenario's joint
//! models, [`impmap::sim::Comparison`]) on the summary-only path — the per-step error
//! statistics of the core, no samples, no files — and the cells run in parallel on a rayon
//! pool, all borrowing the sweep's one robot model.
//!
//! Results are kept by cell index, so they are the same whatever the number of threads or
//! the order the cells finish in.

use super::spec::{Cell, Sweep};
use crate::error::{AppError, AppResult};
use crate::record::FailureRecord;
use crate::run::model_failure_record;
use impmap::force::ForceProfile;
use impmap::robot::PlanarArm;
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

/// Runs one cell to the scenario's end time and summarises it.
///
/// # Errors
/// As [`comparison`].
pub fn run_cell(sweep: &Sweep, cell: &Cell) -> AppResult<CellResult> {
    let mut sim = comparison(sweep, &sweep.base.robot, cell)?;
    let steps = sweep.steps_of(cell.step);
    for _ in 0..steps {
        sim.step();
    }
    let left = sim.cic_left_workspace();
    // At rest, or settling no slower than twice the reference (which is still settling).
    let rest = sweep.rest_speed.max(2.0 * sim.cic_state().vel.norm());
    let cic_failure = sim.cic_failure().map(|f| FailureRecord {
        time: f.time,
        reason: f.error.to_string(),
    });
    let models = sim
        .lanes()
        .iter()
        .map(|lane| {
            let st = lane.stats();
            let failure = lane.failure().map(|f| model_failure_record(f, left));
            let speed = (lane.kinematics().j * lane.state().vel).norm();
            ModelCell {
                max_error: st.max_error_norm,
                final_error: st.final_error_norm,
                equilibrium: failure.is_none() && cic_failure.is_none() && speed <= rest,
                failure,
                min_singularity: st.min_singularity_measure,
            }
        })
        .collect();
    Ok(CellResult {
        cic_peak_displacement: sim.cic_peak_displacement(),
        cic_left_workspace: left,
        cic_failure,
        models,
    })
}

/// Model-steps of `cell`: its integration steps times (methods + 1, for CIC).
#[must_use]
pub fn model_steps(sweep: &Sweep, cell: &Cell) -> u64 {
    sweep.steps_of(cell.step) * (sweep.base.methods.len() as u64 + 1)
}

/// Runs `cells` in parallel on the current rayon pool and returns their results in the order
/// of `cells`; `None` for a cell not started because `stop` was set. `done` is called with
/// the number of cells finished so far, from any thread.
///
/// # Errors
/// The first error of a cell, in cell order.
pub fn run_cells(
    sweep: &Sweep,
    cells: &[Cell],
    stop: &AtomicBool,
    done: &(dyn Fn(u64) + Sync),
) -> AppResult<Vec<Option<CellResult>>> {
    let finished = AtomicU64::new(0);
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
    use crate::scenario::ScenarioForce;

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
            let one = crate::run::run(&scn).unwrap();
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
}
