//! Figures of the experiment, as SVG and PNG, like the paper's figures 23–35:
//!
//! - `force`: each run's force — the processed component along the push `u` that the
//!   controller used, and the raw reading across it (along `n ⟂ u`) that axis selection
//!   dropped (figs. 23–25);
//! - `paths`: each run's end-effector path and its CIC twin's, with the arm at `θ₀` (figs.
//!   26–28);
//! - `error_x`, `error_y`: each run's actual error against its twin, `X(θ) − X_twin` (figs.
//!   34–35);
//! - `error_sources`: per run, the norm of the actual error beside that of the command-level
//!   error `X(θ_cmd) − X_twin`: for LDMM the command matches the twin and the whole error is
//!   the position controller's tracking;
//! - `<method>_<stiffness|damping|mass>`: the four elements of each run's `K_θ` (LDMM:
//!   `K'_θ`), `D_θ`, `M_θ` over time (figs. 29–33).
//!
//! Drawing, fonts, decimation and atomic writes are those of the simulation's figures
//! ([`crate::render`]).

use super::run::RunSeries;
use crate::error::AppResult;
use crate::render::draw::{Body, FigureData, Line, Marker, Stroke, Workspace};
use crate::render::figure::{
    arm_pose, failure_marker, matrix_figure, model_color, model_stroke, path_line, time_line, time_panel,
    write_figure_data, Figure, MatrixKind,
};
use impmap::mapping::Method;
use plotters::prelude::RGBColor;
use std::path::Path;

/// One run with what the figures need beside its series.
pub struct FigureRun<'a> {
    /// The method.
    pub method: Method,
    /// The run.
    pub series: &'a RunSeries,
    /// `[M, D, K]` row-major at every sample.
    pub impedance: &'a [[[f64; 4]; 3]],
}

/// Stroke of the CIC twins: thin, dashed, black, drawn over the runs.
const TWIN_STROKE: Stroke = Stroke {
    color: RGBColor(20, 20, 20),
    width: 1,
    dashed: true,
};

fn failure_markers(runs: &[FigureRun<'_>]) -> Vec<Marker> {
    runs.iter()
        .filter_map(|r| {
            r.series
                .failure
                .as_ref()
                .map(|f| failure_marker(r.method, f.time))
        })
        .collect()
}

fn legend(runs: &[FigureRun<'_>]) -> Vec<(String, Stroke)> {
    runs.iter()
        .map(|r| (r.method.label().to_string(), model_stroke(r.method)))
        .collect()
}

/// Describes every figure, in output order.
#[must_use]
pub fn figure_set(
    runs: &[FigureRun<'_>],
    link_lengths: [f64; 2],
    q0: [f64; 2],
    push: [f64; 2],
    end_time: f64,
) -> Vec<FigureData> {
    let t_range = (0.0, end_time.max(1e-9));
    let markers = failure_markers(runs);
    let mut figs = Vec::new();

    // Forces.
    let line = |r: &FigureRun<'_>, f: &dyn Fn(usize) -> f64| {
        time_line(
            &r.series.t,
            r.series.len(),
            f,
            r.method.label(),
            model_stroke(r.method),
        )
    };
    let (u, n) = (push, [-push[1], push[0]]);
    let dot = |a: [f64; 2], b: [f64; 2]| a[0] * b[0] + a[1] * b[1];
    let along: Vec<Line> = runs
        .iter()
        .map(|r| {
            let s = r.series;
            line(r, &|i| dot(s.force[i], u))
        })
        .collect();
    let across: Vec<Line> = runs
        .iter()
        .map(|r| {
            let s = r.series;
            line(r, &|i| dot(s.force_raw[i], n))
        })
        .collect();
    figs.push(FigureData {
        name: "force".to_string(),
        title: "Measured force of each run".to_string(),
        legend: legend(runs),
        body: Body::Grid {
            rows: 2,
            cols: 1,
            panels: vec![
                time_panel(
                    Some(
                        "along the push: processed force (bias removed, filtered), the controller's input"
                            .into(),
                    ),
                    t_range,
                    "f·u [N]".into(),
                    along,
                    markers.clone(),
                ),
                time_panel(
                    Some(
                        "across the push: raw reading (bias, noise, hand), dropped by axis selection".into(),
                    ),
                    t_range,
                    "w·n [N]".into(),
                    across,
                    markers.clone(),
                ),
            ],
        },
    });

    // Paths.
    // The runs first, then the twins on top: thin and dashed, so both stay visible where a
    // run follows its twin.
    let mut paths = Vec::new();
    for r in runs {
        let mut l = path_line(
            r.series.x.as_flattened(),
            2,
            r.method.label(),
            model_stroke(r.method),
        );
        l.stroke.dashed = false;
        paths.push(l);
    }
    for r in runs {
        paths.push(path_line(
            r.series.x_twin.as_flattened(),
            2,
            "CIC twin",
            TWIN_STROKE,
        ));
    }
    let mut leg: Vec<(String, Stroke)> = runs
        .iter()
        .map(|r| {
            let mut s = model_stroke(r.method);
            s.dashed = false;
            (r.method.label().to_string(), s)
        })
        .collect();
    leg.push(("its CIC twin".to_string(), TWIN_STROKE));
    figs.push(FigureData {
        name: "paths".to_string(),
        title: "End-effector paths of each run and of its CIC twin".to_string(),
        legend: leg,
        body: Body::Workspace(Workspace {
            link_lengths: link_lengths.to_vec(),
            arm: arm_pose(&link_lengths, &q0),
            paths,
        }),
    });

    // Errors against the twin (figs. 34–35).
    for (axis, coord) in [(0, "x"), (1, "y")] {
        let lines = runs
            .iter()
            .map(|r| {
                let s = r.series;
                line(r, &|i| s.error(i)[axis])
            })
            .collect();
        figs.push(FigureData {
            name: format!("error_{coord}"),
            title: format!("Position error against the run's CIC twin in {coord}"),
            legend: legend(runs),
            body: Body::Single(time_panel(
                None,
                t_range,
                format!("e_{coord} = {coord} − {coord}_twin [m]"),
                lines,
                markers.clone(),
            )),
        });
    }

    // Where the error comes from.
    let actual_stroke = |m: Method| Stroke {
        color: model_color(m),
        width: 2,
        dashed: false,
    };
    let command_stroke = Stroke {
        color: RGBColor(20, 20, 20),
        width: 1,
        dashed: true,
    };
    let panels = runs
        .iter()
        .map(|r| {
            let s = r.series;
            let n = |e: [f64; 2]| e[0].hypot(e[1]);
            time_panel(
                Some(format!(
                    "{}: actual |X(θ) − X_twin| and command |X(θ_cmd) − X_twin|",
                    r.method.label()
                )),
                t_range,
                "[m]".into(),
                vec![
                    time_line(
                        &s.t,
                        s.len(),
                        |i| n(s.error(i)),
                        "actual",
                        actual_stroke(r.method),
                    ),
                    time_line(
                        &s.t,
                        s.len(),
                        |i| n(s.command_error(i)),
                        "command",
                        command_stroke,
                    ),
                ],
                markers.clone(),
            )
        })
        .collect();
    figs.push(FigureData {
        name: "error_sources".to_string(),
        title: "Mapping error (command) and tracking (actual − command) against the twin".to_string(),
        legend: vec![
            (
                "actual (mapping + position control)".to_string(),
                Stroke {
                    color: RGBColor(90, 90, 90),
                    width: 2,
                    dashed: false,
                },
            ),
            ("command (mapping alone)".to_string(), command_stroke),
        ],
        body: Body::Grid {
            rows: runs.len().max(1),
            cols: 1,
            panels,
        },
    });

    // Matrix elements over time.
    for r in runs {
        let own_marker = failure_markers(std::slice::from_ref(r));
        for kind in MatrixKind::ALL {
            let slot = match kind {
                MatrixKind::Mass => 0,
                MatrixKind::Damping => 1,
                MatrixKind::Stiffness => 2,
            };
            let imp = r.impedance;
            figs.push(matrix_figure(
                r.method,
                kind,
                (2, 2),
                &r.series.t,
                imp.len(),
                |i, k| imp[i][slot][k],
                t_range,
                &own_marker,
            ));
        }
    }
    figs
}

/// Renders the figure set into `dir`.
///
/// # Errors
/// As [`crate::simulate::figures::write_figures`].
pub fn write(
    runs: &[FigureRun<'_>],
    link_lengths: [f64; 2],
    q0: [f64; 2],
    push: [f64; 2],
    end_time: f64,
    dir: &Path,
) -> AppResult<Vec<Figure>> {
    write_figure_data(&figure_set(runs, link_lengths, q0, push, end_time), dir)
}
