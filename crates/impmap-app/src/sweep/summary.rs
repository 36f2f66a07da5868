//! `summary.json` of a sweep: the input, the axes, the cell counts and, for each joint model,
//! its worst and median cells (by max position error), how many cells it failed in or lost
//! its equilibrium in, and how many exceed each threshold. Nothing in it depends on the run's
//! date, duration or thread count, so equal sweeps give byte-equal summaries.

use super::run::CellResult;
use super::spec::{Cell, PoseGrid, Sweep};
use impmap::control::ik::Elbow;
use impmap::mapping::Method;
use serde_json::{json, Value};

/// The JSON of one cell and one model's result in it.
fn cell_json(sweep: &Sweep, cell: &Cell, r: &CellResult, k: usize) -> Value {
    let m = &r.models[k];
    json!({
        "cell": cell.index,
        "pose": cell.pose,
        "q_deg": [cell.q[0].to_degrees(), cell.q[1].to_degrees()],
        "x": [cell.x[0], cell.x[1]],
        "amplitude": sweep.amplitude_of(cell),
        "direction_deg": sweep.direction_of(cell),
        "gains_scale": sweep.gains_scale[cell.gains_scale],
        "step": sweep.steps[cell.step],
        "max_error": m.max_error,
        "final_error": m.final_error,
        "failure": m.failure.as_ref().map(|f| json!({"time": f.time, "reason": f.reason})),
        "min_singularity": m.min_singularity,
        "equilibrium": m.equilibrium,
    })
}

/// One joint model's numbers in one cell that rank and count it.
pub(crate) struct Rank {
    /// Max position error [m].
    pub(crate) max_error: f64,
    /// The model failed.
    pub(crate) failed: bool,
    /// The model kept a static equilibrium.
    pub(crate) equilibrium: bool,
}

/// For each joint model `methods[k]`: its worst and median cells by max position error (ties
/// by cell index), the cells it failed or lost its equilibrium in, and the cells over each
/// threshold; `done` are the finished cells with their results.
pub(crate) fn models_json<C, R>(
    methods: &[Method],
    thresholds: &[f64],
    done: &[(&C, &R)],
    index: impl Fn(&C) -> usize,
    rank: impl Fn(&R, usize) -> Rank,
    cell_json: impl Fn(&C, &R, usize) -> Value,
) -> serde_json::Map<String, Value> {
    let mut models = serde_json::Map::new();
    for (k, method) in methods.iter().enumerate() {
        let mut order: Vec<&(&C, &R)> = done.iter().collect();
        order.sort_by(|a, b| {
            rank(a.1, k)
                .max_error
                .total_cmp(&rank(b.1, k).max_error)
                .then(index(a.0).cmp(&index(b.0)))
        });
        let worst = order.last().map(|(c, r)| cell_json(c, r, k));
        let median = order
            .get(order.len().saturating_sub(1) / 2)
            .map(|(c, r)| cell_json(c, r, k));
        let failed = done.iter().filter(|(_, r)| rank(r, k).failed).count();
        let lost = done.iter().filter(|(_, r)| !rank(r, k).equilibrium).count();
        let over: Vec<Value> = thresholds
            .iter()
            .map(|&t| {
                json!({
                    "threshold": t,
                    "cells": done.iter().filter(|(_, r)| rank(r, k).max_error > t).count(),
                })
            })
            .collect();
        models.insert(
            method.name().to_string(),
            json!({
                "worst": worst,
                "median": median,
                "failed_cells": failed,
                "no_equilibrium_cells": lost,
                "cells_over_threshold": over,
            }),
        );
    }
    models
}

/// The summary of the finished cells `results` (by cell index) of `sweep`, whose file text has
/// SHA-256 `sha256`; `skipped` cells lay outside the workspace; `shard` is `Some((index,
/// count))` for a shard's own summary.
#[must_use]
pub fn build(
    sweep: &Sweep,
    sha256: &str,
    cells: &[Cell],
    results: &[Option<CellResult>],
    skipped: usize,
    shard: Option<(usize, usize)>,
) -> Value {
    let done: Vec<(&Cell, &CellResult)> = cells
        .iter()
        .zip(results)
        .filter_map(|(c, r)| r.as_ref().map(|r| (c, r)))
        .collect();
    let base = &sweep.base;
    let models = models_json(
        &base.methods,
        &sweep.thresholds,
        &done,
        |c| c.index,
        |r, k| Rank {
            max_error: r.models[k].max_error,
            failed: r.models[k].failure.is_some(),
            equilibrium: r.models[k].equilibrium,
        },
        |c, r, k| cell_json(sweep, c, r, k),
    );
    let grid = match &sweep.grid {
        PoseGrid::Fixed => {
            json!({"kind": "fixed", "q_deg": [base.equilibrium[0].to_degrees(), base.equilibrium[1].to_degrees()]})
        }
        PoseGrid::Cartesian { x, y, elbow } => json!({
            "kind": "cartesian",
            "x": x.values,
            "y": y.values,
            "elbow": match elbow { Elbow::Positive => "positive", Elbow::Negative => "negative" },
        }),
        PoseGrid::Joints { q1, q2 } => json!({
            "kind": "joints",
            "q1_deg": q1.values.iter().map(|v| v.to_degrees()).collect::<Vec<_>>(),
            "q2_deg": q2.values.iter().map(|v| v.to_degrees()).collect::<Vec<_>>(),
        }),
    };
    let model_steps: u64 = done.iter().map(|(c, _)| super::run::model_steps(sweep, c)).sum();
    let mut v = json!({
        "command": "sweep",
        "impmap_version": crate::io::provenance::VERSION,
        "input": {"file": sweep.file, "sha256": sha256, "bytes": sweep.toml.len()},
        "name": sweep.name,
        "description": base.description,
        "robot": {"kind": base.robot_kind.name(), "link_lengths": base.robot.link_lengths()},
        "methods": base.methods.iter().map(|m| m.name()).collect::<Vec<_>>(),
        "solver": base.solver.to_string(),
        "end_time": base.end_time,
        "rest_speed": sweep.rest_speed,
        "thresholds": sweep.thresholds,
        "axes": {
            "pose": grid,
            "amplitudes": sweep.amplitudes,
            "directions_deg": sweep.directions,
            "gains_scale": sweep.gains_scale,
            "steps": sweep.steps,
        },
        "cells": {
            "runnable": cells.len(),
            "done": done.len(),
            "skipped_outside_workspace": skipped,
            "model_steps": model_steps,
        },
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
