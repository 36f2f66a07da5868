//! The figures of a URDF scenario run, described from the record's run-time sizes `(N, M)`:
//!
//! - `force`: the wrench over time (force, and moment for a pose task);
//! - `paths`: the tip paths of CIC and every model in the xy, xz and yz projections, with the
//!   arm drawn at `θ₀` beneath them (xy only for a planar task);
//! - `errors`: each model's position error `|p − p_CIC|` and, for a pose task, rotation error
//!   `|log(R R_CICᵀ)^∨|` against time, as `log₁₀` because they span decades (LDMM sits at
//!   round-off, SMM and CCT at millimetres);
//! - `joints`: every joint's trajectory `θᵢ(t)`, one panel per joint;
//! - `<method>_<mass|damping|stiffness>`: the joint matrices over time — every element as
//!   small multiples up to 3×3, and beyond that (a 6×6 or 7×7 matrix, 49 curves) the diagonal
//!   elements and the Frobenius norm in one readable panel.

use super::run::ChainOutcome;
use crate::error::AppResult;
use crate::record::RunRecord;
use crate::render::draw::{self, Body, FigureData, Line, Panel, Stroke};
use crate::render::figure::{
    failure_markers, matrix_figure, model_stroke, time_line, time_panel, write_figure_data, Figure,
    MatrixKind, CIC_STROKE,
};
use plotters::style::RGBColor;
use std::path::Path;

/// Colour-blind-safe colours (Okabe–Ito) for per-joint and per-axis lines.
const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(230, 159, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(213, 94, 0),
    RGBColor(120, 120, 120),
];

/// Floor of the `log₁₀` error plots: errors at or below it (exact zeros) are drawn there.
const LOG_FLOOR: f64 = 1e-17;

fn palette(i: usize) -> Stroke {
    Stroke {
        color: PALETTE[i % PALETTE.len()],
        width: 2,
        dashed: false,
    }
}

/// Renders every figure of `out` into `dir`.
///
/// # Errors
/// Any write or drawing error.
pub fn write_figures(out: &ChainOutcome, dir: &Path) -> AppResult<Vec<Figure>> {
    write_figure_data(&figure_set(out), dir)
}

fn time_range(rec: &RunRecord) -> (f64, f64) {
    match (rec.t.first(), rec.t.last()) {
        (Some(&a), Some(&b)) if a.is_finite() && b.is_finite() && b > a => (a, b),
        _ => (0.0, 1.0),
    }
}

fn legend(rec: &RunRecord, with_cic: bool) -> Vec<(String, Stroke)> {
    let mut l = Vec::new();
    if with_cic {
        l.push(("CIC".to_string(), CIC_STROKE));
    }
    l.extend(
        rec.models
            .iter()
            .map(|m| (m.method.label().to_string(), model_stroke(m.method))),
    );
    l
}

/// Describes every figure, in output order.
#[must_use]
pub fn figure_set(out: &ChainOutcome) -> Vec<FigureData> {
    let rec = &out.record;
    let t = &rec.t;
    let tr = time_range(rec);
    let m = rec.task_dim;
    let pose = m == 6;
    let markers = failure_markers(rec.models.iter());
    let mut figs = Vec::new();

    // The wrench.
    let groups: Vec<(usize, usize, &str)> = if pose {
        vec![(0, 3, "force [N]"), (3, 6, "moment [N·m]")]
    } else {
        vec![(0, m, "force [N]")]
    };
    let mut force_legend = Vec::new();
    let panels: Vec<Panel> = groups
        .iter()
        .map(|&(a, b, desc)| {
            let lines = (a..b)
                .map(|k| {
                    let name = force_name(k, pose);
                    force_legend.push((name.clone(), palette(k)));
                    time_line(t, t.len(), |i| rec.force(i)[k], &name, palette(k))
                })
                .collect();
            time_panel(None, tr, desc.to_string(), lines, Vec::new())
        })
        .collect();
    figs.push(FigureData {
        name: "force".into(),
        title: if pose {
            "External wrench on the tip (base axes)".into()
        } else {
            "External force on the tip (base axes)".into()
        },
        legend: force_legend,
        body: grid_or_single(1, panels),
    });

    // Tip paths in the projections, the arm at θ₀ beneath them.
    let projections: Vec<(usize, usize)> = if m >= 3 {
        vec![(0, 1), (0, 2), (1, 2)]
    } else {
        vec![(0, 1)]
    };
    let names = ["x", "y", "z"];
    let arm_stroke = Stroke {
        color: draw::ARM,
        width: draw::ARM_WIDTH,
        dashed: false,
    };
    // Top row: the whole arm with the paths; bottom row: a zoom on the paths alone.
    let zoom: Vec<Panel> = projections
        .iter()
        .map(|&(a, b)| {
            let mut lines = vec![projected(&rec.cic_x, m, a, b, "CIC", CIC_STROKE)];
            lines.extend(
                rec.models
                    .iter()
                    .map(|mr| projected(&mr.series.x, m, a, b, mr.method.label(), model_stroke(mr.method))),
            );
            Panel {
                caption: Some(format!("{}{}, zoom on the paths", names[a], names[b])),
                x_range: x_range(&lines),
                x_desc: format!("{} [m]", names[a]),
                y_desc: format!("{} [m]", names[b]),
                lines,
                markers: Vec::new(),
            }
        })
        .collect();
    let mut panels: Vec<Panel> = projections
        .iter()
        .map(|&(a, b)| {
            let mut lines = vec![Line {
                label: None,
                stroke: arm_stroke,
                points: out.arm.iter().map(|p| (p[a], p[b])).collect(),
            }];
            lines.push(projected(&rec.cic_x, m, a, b, "CIC", CIC_STROKE));
            lines.extend(
                rec.models
                    .iter()
                    .map(|mr| projected(&mr.series.x, m, a, b, mr.method.label(), model_stroke(mr.method))),
            );
            let x_range = x_range(&lines);
            Panel {
                caption: Some(format!("{}{} projection", names[a], names[b])),
                x_range,
                x_desc: format!("{} [m]", names[a]),
                y_desc: format!("{} [m]", names[b]),
                lines,
                markers: Vec::new(),
            }
        })
        .collect();
    panels.extend(zoom);
    let mut path_legend = legend(rec, true);
    path_legend.push(("arm at θ₀".into(), arm_stroke));
    figs.push(FigureData {
        name: "paths".into(),
        title: "Tip paths, base frame".into(),
        legend: path_legend,
        body: grid_or_single(2, panels),
    });

    // Errors against CIC, log scale.
    let mut panels = vec![error_panel(
        rec,
        tr,
        &markers,
        "log₁₀ |p − p_CIC| [m]",
        |e| e[..m.min(3)].iter().map(|v| v * v).sum::<f64>().sqrt(),
    )];
    if pose {
        panels.push(error_panel(
            rec,
            tr,
            &markers,
            "log₁₀ |log(R R_CICᵀ)| [rad]",
            |e| e[3..6].iter().map(|v| v * v).sum::<f64>().sqrt(),
        ));
    }
    figs.push(FigureData {
        name: "errors".into(),
        title: if pose {
            "Position and rotation error against CIC".into()
        } else {
            "Position error against CIC".into()
        },
        legend: legend(rec, false),
        body: grid_or_single(1, panels),
    });

    // Joint trajectories.
    let n = rec.n_joints;
    let panels: Vec<Panel> = (0..n)
        .map(|j| {
            let lines = rec
                .models
                .iter()
                .map(|mr| {
                    let s = &mr.series;
                    time_line(
                        t,
                        s.len(),
                        |i| s.q(i)[j],
                        mr.method.label(),
                        model_stroke(mr.method),
                    )
                })
                .collect();
            time_panel(
                Some(format!("θ{}", j + 1)),
                tr,
                format!("θ{} [rad]", j + 1),
                lines,
                markers.clone(),
            )
        })
        .collect();
    let cols = n.clamp(1, 4);
    figs.push(FigureData {
        name: "joints".into(),
        title: "Joint trajectories".into(),
        legend: legend(rec, false),
        body: grid_or_single(n.div_ceil(cols), panels),
    });

    // The joint matrices of every model.
    for mr in &rec.models {
        let own = failure_markers(std::iter::once(mr));
        for kind in MatrixKind::ALL {
            let s = &mr.series;
            let shape = s.shape(kind);
            let values = s.matrices(kind);
            let width = shape.0 * shape.1;
            if width <= 9 {
                figs.push(matrix_figure(
                    mr.method,
                    kind,
                    shape,
                    t,
                    s.len(),
                    |i, k| values[i * width + k],
                    tr,
                    &own,
                ));
                continue;
            }
            let (symbol, unit) = kind.symbol_unit(mr.method);
            let diag = shape.0.min(shape.1);
            let mut lines: Vec<Line> = (0..diag)
                .map(|d| {
                    time_line(
                        t,
                        s.len(),
                        |i| values[i * width + d * shape.1 + d],
                        &format!("({},{})", d + 1, d + 1),
                        palette(d),
                    )
                })
                .collect();
            let mut norm_stroke = CIC_STROKE;
            norm_stroke.width = 2;
            norm_stroke.dashed = true;
            lines.push(time_line(
                t,
                s.len(),
                |i| {
                    values[i * width..(i + 1) * width]
                        .iter()
                        .map(|v| v * v)
                        .sum::<f64>()
                        .sqrt()
                },
                "‖·‖F",
                norm_stroke,
            ));
            let legend = lines
                .iter()
                .map(|l| (l.label.clone().unwrap_or_default(), l.stroke))
                .collect();
            figs.push(FigureData {
                name: format!("{}_{}", mr.method.name(), kind.name()),
                title: format!(
                    "{} ({}×{}: diagonal and Frobenius norm)",
                    kind.title(mr.method),
                    shape.0,
                    shape.1
                ),
                legend,
                body: Body::Single(time_panel(
                    None,
                    tr,
                    format!("{symbol} [{unit}]"),
                    lines,
                    own.clone(),
                )),
            });
        }
    }
    figs
}

fn force_name(k: usize, pose: bool) -> String {
    let axes = ["x", "y", "z"];
    if pose && k >= 3 {
        format!("M{}", axes[k - 3])
    } else {
        format!("F{}", axes[k % 3])
    }
}

/// One panel per cell on `rows` rows (filled row by row), or the panel alone.
fn grid_or_single(rows: usize, mut panels: Vec<Panel>) -> Body {
    if panels.len() == 1 {
        return Body::Single(panels.remove(0));
    }
    let rows = rows.max(1);
    Body::Grid {
        rows,
        cols: panels.len().div_ceil(rows),
        panels,
    }
}

/// The `(a, b)` projection of the task coordinates in `x` (`dim` per sample), decimated.
fn projected(x: &[f64], dim: usize, a: usize, b: usize, label: &str, stroke: Stroke) -> Line {
    let n = x.len() / dim.max(1);
    let step = draw::stride(n, crate::render::figure::MAX_POINTS_PER_LINE);
    Line {
        label: Some(label.to_string()),
        stroke,
        points: draw::sample_indices(n, step)
            .map(|i| (x[i * dim + a], x[i * dim + b]))
            .collect(),
    }
}

/// The padded range of the finite abscissae of `lines`.
fn x_range(lines: &[Line]) -> (f64, f64) {
    let flipped: Vec<Line> = lines
        .iter()
        .map(|l| Line {
            label: None,
            stroke: l.stroke,
            points: l.points.iter().map(|&(x, y)| (y, x)).collect(),
        })
        .collect();
    draw::y_range(&flipped)
}

fn error_panel(
    rec: &RunRecord,
    tr: (f64, f64),
    markers: &[draw::Marker],
    desc: &str,
    norm: impl Fn(&[f64]) -> f64,
) -> Panel {
    let lines = rec
        .models
        .iter()
        .map(|mr| {
            let s = &mr.series;
            time_line(
                &rec.t,
                s.len(),
                |i| {
                    let e = norm(s.error(i));
                    if e.is_finite() {
                        e.max(LOG_FLOOR).log10()
                    } else {
                        f64::NAN
                    }
                },
                mr.method.label(),
                model_stroke(mr.method),
            )
        })
        .collect();
    time_panel(None, tr, desc.to_string(), lines, markers.to_vec())
}
