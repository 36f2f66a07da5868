//! Figures of a planar sweep, as SVG and PNG (plotters, the embedded DejaVu Sans):
//!
//! - `heatmap_<method>`: over the workspace (base frame, metres, equal aspect), each pose's
//!   worst max position error against CIC over the other axes, on a log colour scale, with the
//!   reachable annulus `|l₁ − l₂| ≤ |X| ≤ l₁ + l₂` drawn, iso-lines at the sweep's thresholds
//!   (marching squares on the pose grid, in log₁₀ of the error) and the poses where the model
//!   failed or lost its equilibrium in some cell crossed out;
//! - `amplitude`: max position error against the force amplitude on log–log axes, at up to
//!   four poses, with a `∝ A²` guide and the amplitude from which each model fails.
//!
//! Each file is written whole or not at all.

use super::run::CellResult;
use super::spec::{Cell, Pose, PoseGrid, Sweep};
use crate::error::{AppError, AppResult};
use crate::io::output::{write_atomic, write_atomic_with};
use crate::render::figure::{model_color, Figure};
use impmap::mapping::Method;
use impmap::robot::SerialChain;
use impmap::Vector;
use plotters::coord::combinators::IntoLogRange;
use plotters::coord::Shift;
use plotters::element::{Circle, DashedPathElement, PathElement, Polygon, Text};
use plotters::prelude::{
    BitMapBackend, ChartBuilder, DrawingArea, DrawingBackend, IntoDrawingArea, IntoFont, RGBColor, SVGBackend,
};
use plotters::style::{Color, ShapeStyle, TextStyle, BLACK, WHITE};
use std::path::Path;

const FONT: &str = "sans-serif";
/// Heat map size [px].
const HEAT_SIZE: (u32, u32) = (860, 700);
/// Amplitude figure size [px].
const AMP_SIZE: (u32, u32) = (900, 600);
/// Width of the colour-bar strip [px].
const BAR_STRIP: u32 = 150;
const BOUNDARY: RGBColor = RGBColor(120, 120, 120);
const FAILED_FILL: RGBColor = RGBColor(225, 225, 225);

/// One pose's value in a heat map.
#[derive(Debug, Clone, Copy)]
struct PoseValue {
    /// Worst max error [m] over the cells where the model ran to the end (NaN: none did).
    error: f64,
    /// The model failed or lost its equilibrium in some cell of this pose.
    failed: bool,
}

/// A polygon [m] with its fill and whether its pose failed.
type HeatCell = (Vec<(f64, f64)>, RGBColor, bool);
/// A straight segment between two points [m].
type Segment = ((f64, f64), (f64, f64));
/// A labelled line: label, colour, dashed, points (A [N], error [m]).
type AmpLine = (String, RGBColor, bool, Vec<(f64, f64)>);

/// A heat map, prepared.
struct HeatMap {
    title: String,
    /// The reachable annulus `(inner, outer)` [m] of a planar arm, drawn with the base.
    reach: Option<(f64, f64)>,
    /// The plotted ranges `(x, y)` [m].
    view: ((f64, f64), (f64, f64)),
    /// The axis labels.
    axes: (String, String),
    /// Per cell: polygon corners [m] and colour (or failed).
    cells: Vec<HeatCell>,
    /// Iso-lines: (threshold [m], segments [m]).
    iso: Vec<(f64, Vec<Segment>)>,
    /// Colour scale in log₁₀ of the error.
    scale: (f64, f64),
    base: (f64, f64),
}

/// The error-versus-amplitude figure, prepared.
struct AmplitudeFigure {
    title: String,
    /// (label, colour, dashed, points (A [N], error [m])).
    lines: Vec<AmpLine>,
    /// (label, colour, A [N]) of failure onsets.
    fails: Vec<(String, RGBColor, f64)>,
    x_range: (f64, f64),
    y_range: (f64, f64),
}

enum SweepFigure {
    Heat(HeatMap),
    Amplitude(AmplitudeFigure),
}

/// Viridis, sampled at five stops and interpolated linearly; `t` in `[0, 1]`.
fn viridis(t: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let x = t * 4.0;
    let i = (x.floor() as usize).min(3);
    let f = x - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |p: f64, q: f64| (p + (q - p) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The per-pose values of model `k`.
fn pose_values(
    poses: &[Pose],
    cells: &[Cell],
    results: &[Option<CellResult>],
    k: usize,
) -> Vec<Option<PoseValue>> {
    let mut out: Vec<Option<PoseValue>> = vec![None; poses.len()];
    for (c, r) in cells.iter().zip(results) {
        let Some(r) = r else { continue };
        let m = &r.models[k];
        let v = out[c.pose].get_or_insert(PoseValue {
            error: f64::NAN,
            failed: false,
        });
        if m.failure.is_none() {
            v.error = if v.error.is_nan() {
                m.max_error
            } else {
                v.error.max(m.max_error)
            };
        }
        v.failed |= m.failure.is_some() || !m.equilibrium;
    }
    out
}

/// The map from fractional grid indices `(u, v)` to the workspace [m].
fn grid_point(sweep: &Sweep, u: f64, v: f64) -> (f64, f64) {
    let lerp = |vals: &[f64], t: f64| {
        if vals.len() < 2 {
            return vals.first().copied().unwrap_or(0.0);
        }
        let d = vals[1] - vals[0];
        vals[0] + d * t
    };
    match &sweep.grid {
        PoseGrid::Cartesian { x, y, .. } => (lerp(&x.values, u), lerp(&y.values, v)),
        PoseGrid::Joints { q1, q2 } => {
            let q = Vector::<2>::new(lerp(&q1.values, u), lerp(&q2.values, v));
            let x = sweep.base.robot.forward_kinematics(&q);
            (x[0], x[1])
        }
        PoseGrid::Fixed => (0.0, 0.0),
    }
}

/// Iso-line segments at `level` of the grid `z` (`cols × rows`, row-major, NaN = no value),
/// in fractional grid indices (marching squares; saddles resolved by the centre's mean).
fn iso_segments(z: &[f64], cols: usize, rows: usize, level: f64) -> Vec<((f64, f64), (f64, f64))> {
    let mut out = Vec::new();
    let at = |i: usize, j: usize| z[j * cols + i];
    for j in 0..rows.saturating_sub(1) {
        for i in 0..cols.saturating_sub(1) {
            let c = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
            if c.iter().any(|v| !v.is_finite()) {
                continue;
            }
            let p = [
                (i as f64, j as f64),
                ((i + 1) as f64, j as f64),
                ((i + 1) as f64, (j + 1) as f64),
                (i as f64, (j + 1) as f64),
            ];
            // Edges: bottom (0-1), right (1-2), top (2-3), left (3-0).
            let mut cross: [Option<(f64, f64)>; 4] = [None; 4];
            for (e, slot) in cross.iter_mut().enumerate() {
                let (a, b) = (e, (e + 1) % 4);
                if (c[a] >= level) != (c[b] >= level) {
                    let t = (level - c[a]) / (c[b] - c[a]);
                    *slot = Some((p[a].0 + (p[b].0 - p[a].0) * t, p[a].1 + (p[b].1 - p[a].1) * t));
                }
            }
            let pts: Vec<(f64, f64)> = cross.iter().flatten().copied().collect();
            match pts.len() {
                2 => out.push((pts[0], pts[1])),
                4 => {
                    let centre = c.iter().sum::<f64>() / 4.0;
                    let (b, r, t, l) = (pts[0], pts[1], pts[2], pts[3]);
                    if (centre >= level) == (c[0] >= level) {
                        out.push((b, r));
                        out.push((t, l));
                    } else {
                        out.push((b, l));
                        out.push((r, t));
                    }
                }
                _ => {}
            }
        }
    }
    out
}

fn heat_map(
    sweep: &Sweep,
    poses: &[Pose],
    cells: &[Cell],
    results: &[Option<CellResult>],
    k: usize,
    method: Method,
) -> HeatMap {
    let (cols, rows) = sweep.grid.shape();
    let vals = pose_values(poses, cells, results, k);
    let logs: Vec<f64> = vals
        .iter()
        .map(|v| match v {
            Some(v) if v.error.is_finite() => v.error.max(1e-300).log10(),
            _ => f64::NAN,
        })
        .collect();
    let finite: Vec<f64> = logs.iter().copied().filter(|v| v.is_finite()).collect();
    let (mut lo, mut hi) = finite
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        (lo, hi) = (-6.0, -1.0);
    }
    if hi - lo < 0.5 {
        let mid = 0.5 * (lo + hi);
        (lo, hi) = (mid - 0.25, mid + 0.25);
    }
    let joints = matches!(sweep.grid, PoseGrid::Joints { .. });
    let mut out_cells = Vec::new();
    for (p, v) in poses.iter().zip(&vals) {
        let Some(v) = v else { continue };
        let (u, w) = (p.at.0 as f64, p.at.1 as f64);
        let ring: Vec<(f64, f64)> = if joints {
            [
                (-0.5, -0.5),
                (0.0, -0.5),
                (0.5, -0.5),
                (0.5, 0.0),
                (0.5, 0.5),
                (0.0, 0.5),
                (-0.5, 0.5),
                (-0.5, 0.0),
            ]
            .iter()
            .map(|(a, b)| grid_point(sweep, u + a, w + b))
            .collect()
        } else {
            [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)]
                .iter()
                .map(|(a, b)| grid_point(sweep, u + a, w + b))
                .collect()
        };
        let l = logs[p.index];
        let color = if l.is_finite() {
            viridis((l - lo) / (hi - lo))
        } else {
            FAILED_FILL
        };
        out_cells.push((ring, color, v.failed));
    }
    // Iso-lines over every pose with a value (the cells where the model ran to the end).
    let z = logs.clone();
    let iso = sweep
        .thresholds
        .iter()
        .map(|&t| {
            let segs = iso_segments(&z, cols, rows, t.log10())
                .into_iter()
                .map(|(a, b)| (grid_point(sweep, a.0, a.1), grid_point(sweep, b.0, b.1)))
                .collect();
            (t, segs)
        })
        .collect();
    let over = over_text(sweep);
    HeatMap {
        title: format!("{}: max position error vs CIC{over}", method.label()),
        reach: Some((sweep.base.robot.inner_reach(), sweep.base.robot.reach())),
        view: {
            let r = sweep.base.robot.reach() * 1.06;
            ((-r, r), (-r, r))
        },
        axes: ("x [m]".into(), "y [m]".into()),
        cells: out_cells,
        iso,
        scale: (lo, hi),
        base: (0.0, 0.0),
    }
}

/// "worst over 8 directions, 20 N" and the like, for titles.
fn over_text(sweep: &Sweep) -> String {
    let mut parts = Vec::new();
    if let Some(d) = &sweep.directions {
        if d.len() > 1 {
            parts.push(format!("{} directions", d.len()));
        }
    }
    if let Some(a) = &sweep.amplitudes {
        if a.len() > 1 {
            parts.push(format!("{} amplitudes", a.len()));
        } else if let Some(a) = a.first() {
            parts.push(format!("{a} N"));
        }
    }
    if sweep.gains_scale.len() > 1 {
        parts.push(format!("{} gain scales", sweep.gains_scale.len()));
    }
    if sweep.steps.len() > 1 {
        parts.push(format!("{} steps", sweep.steps.len()));
    }
    if parts.is_empty() {
        String::new()
    } else {
        format!(" (worst over {})", parts.join(", "))
    }
}

fn amplitude_figure(
    sweep: &Sweep,
    poses: &[Pose],
    cells: &[Cell],
    results: &[Option<CellResult>],
) -> Option<AmplitudeFigure> {
    let amps = sweep.amplitudes.as_ref().filter(|a| a.len() >= 2)?;
    let used: Vec<usize> = {
        let mut u: Vec<usize> = cells.iter().map(|c| c.pose).collect();
        u.dedup();
        u
    };
    let chosen: Vec<usize> = if used.len() <= 4 {
        used
    } else {
        let x0 = sweep.base.robot.forward_kinematics(&sweep.base.equilibrium);
        let nearest = used
            .iter()
            .copied()
            .min_by(|&a, &b| (poses[a].x - x0).norm().total_cmp(&(poses[b].x - x0).norm()))?;
        vec![nearest]
    };
    // One series per chosen pose, and per direction when there are at most four of them.
    let nd = sweep.directions.as_ref().map_or(1, Vec::len);
    let series: Vec<(usize, Option<usize>)> = if nd > 1 && nd <= 4 {
        chosen
            .iter()
            .flat_map(|&p| (0..nd).map(move |d| (p, Some(d))))
            .collect()
    } else {
        chosen.iter().map(|&p| (p, None)).collect()
    };
    let mut lines = Vec::new();
    let mut fails = Vec::new();
    let (mut ylo, mut yhi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (k, &method) in sweep.base.methods.iter().enumerate() {
        for (n, &(p, dir)) in series.iter().enumerate() {
            // Per amplitude: worst error over the other axes, and whether any cell failed.
            let mut per: Vec<(f64, bool)> = vec![(f64::NAN, false); amps.len()];
            for (c, r) in cells.iter().zip(results) {
                let Some(r) = r else { continue };
                if c.pose != p || dir.is_some_and(|d| d != c.direction) {
                    continue;
                }
                let m = &r.models[k];
                let e = &mut per[c.amplitude];
                if m.failure.is_some() || !m.equilibrium {
                    e.1 = true;
                } else {
                    e.0 = if e.0.is_nan() {
                        m.max_error
                    } else {
                        e.0.max(m.max_error)
                    };
                }
            }
            let pts: Vec<(f64, f64)> = amps
                .iter()
                .zip(&per)
                .filter(|(&a, &(e, f))| a > 0.0 && e > 0.0 && e.is_finite() && !f)
                .map(|(&a, &(e, _))| (a, e))
                .collect();
            for &(_, e) in &pts {
                ylo = ylo.min(e);
                yhi = yhi.max(e);
            }
            let mut at = if chosen.len() > 1 {
                format!(" at ({:.2}, {:.2}) m", poses[p].x[0], poses[p].x[1])
            } else {
                String::new()
            };
            if let (Some(d), Some(dirs)) = (dir, &sweep.directions) {
                at.push_str(&format!(", push at {}°", short_number(dirs[d])));
            }
            if let Some((i, _)) = amps.iter().zip(&per).enumerate().find(|(_, (_, &(_, f)))| f) {
                fails.push((
                    format!(
                        "{} fails or loses equilibrium from {} N{at}",
                        method.label(),
                        short_number(amps[i])
                    ),
                    model_color(method),
                    amps[i],
                ));
            }
            lines.push((
                format!("{}{at}", method.label()),
                model_color(method),
                n % 2 == 1,
                pts,
            ));
        }
    }
    if !ylo.is_finite() {
        (ylo, yhi) = (1e-6, 1e-2);
    }
    // The A² guide through the smallest-amplitude point of the first joint model.
    if let Some(&(a0, e0)) = lines.first().and_then(|l| l.3.first()) {
        let guide: Vec<(f64, f64)> = amps
            .iter()
            .filter(|&&a| a > 0.0)
            .map(|&a| (a, e0 * (a / a0).powi(2)))
            .filter(|&(_, e)| e <= yhi * 4.0)
            .collect();
        lines.push(("∝ A² (guide)".to_string(), RGBColor(140, 140, 140), true, guide));
    }
    let pos: Vec<f64> = amps.iter().copied().filter(|&a| a > 0.0).collect();
    let (xlo, xhi) = pos.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
        (a.min(v), b.max(v))
    });
    if !xlo.is_finite() || xhi <= xlo {
        return None;
    }
    Some(AmplitudeFigure {
        title: format!(
            "Max position error vs force amplitude{}",
            if series.iter().any(|s| s.1.is_some()) {
                String::new()
            } else {
                over_text_no_amp(sweep)
            }
        ),
        lines,
        fails,
        x_range: (xlo / 1.2, xhi * 1.2),
        y_range: (ylo / 3.0, yhi * 3.0),
    })
}

fn over_text_no_amp(sweep: &Sweep) -> String {
    match &sweep.directions {
        Some(d) if d.len() > 1 => format!(" (worst over {} directions)", d.len()),
        _ => String::new(),
    }
}

fn de<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Tick values [m] of a colour bar spanning `10^lo … 10^hi`: the powers of ten inside it, or
/// the 1-2-5 values when fewer than two powers fall inside; at most ten.
fn bar_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let (e0, e1) = (lo.floor() as i32 - 1, hi.ceil() as i32 + 1);
    let inside = |v: f64| (lo - 1e-9..=hi + 1e-9).contains(&v.log10());
    let powers: Vec<f64> = (e0..=e1).map(|e| 10f64.powi(e)).filter(|&v| inside(v)).collect();
    let mut ticks = if powers.len() >= 2 {
        powers
    } else {
        (e0..=e1)
            .flat_map(|e| [1.0, 2.0, 5.0].map(|m| m * 10f64.powi(e)))
            .filter(|&v| inside(v))
            .collect()
    };
    let every = ticks.len().div_ceil(10).max(1);
    ticks = ticks.into_iter().step_by(every).collect();
    ticks
}

/// `v` with at most two decimals and no trailing zeros (`36.87`, `0.5`, `20`).
fn short_number(v: f64) -> String {
    let t = format!("{v:.2}");
    t.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// A threshold [m] as a short label (`1 mm`, `5e-4 m`).
pub(crate) fn length_label(t: f64) -> String {
    let mm = t * 1e3;
    if (1e-2..1e4).contains(&mm) {
        let digits = if mm >= 10.0 {
            1
        } else if mm >= 1.0 {
            2
        } else {
            3
        };
        let text = format!("{mm:.digits$}");
        let text = if text.contains('.') {
            text.trim_end_matches('0').trim_end_matches('.')
        } else {
            &text
        };
        format!("{text} mm")
    } else {
        format!("{t:e} m")
    }
}

fn draw_heat<DB: DrawingBackend>(h: &HeatMap, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
    root.fill(&WHITE).map_err(de)?;
    let (w, _) = root.dim_in_pixel();
    let (left, right) = root.split_horizontally(w.saturating_sub(BAR_STRIP));
    let ((x0, x1), (y0, y1)) = h.view;
    let mut chart = ChartBuilder::on(&left)
        .margin(12)
        .caption(&h.title, (FONT, 19).into_font())
        .x_label_area_size(42)
        .y_label_area_size(58)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(de)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(h.axes.0.as_str())
        .y_desc(h.axes.1.as_str())
        .axis_desc_style((FONT, 16).into_font())
        .label_style((FONT, 13).into_font())
        .draw()
        .map_err(de)?;
    chart
        .draw_series(
            h.cells
                .iter()
                .map(|(ring, color, _)| Polygon::new(ring.clone(), color.filled())),
        )
        .map_err(de)?;
    // Poses where the model failed or lost its equilibrium in some cell: a cross at the
    // centre, a third of the cell wide.
    let cross = ShapeStyle::from(&BLACK).stroke_width(2);
    for (ring, _, failed) in &h.cells {
        if *failed && ring.len() >= 4 {
            let n = ring.len();
            let c = ring
                .iter()
                .fold((0.0, 0.0), |a, p| (a.0 + p.0 / n as f64, a.1 + p.1 / n as f64));
            let part = |p: (f64, f64)| (c.0 + (p.0 - c.0) / 3.0, c.1 + (p.1 - c.1) / 3.0);
            chart
                .draw_series([
                    PathElement::new(vec![part(ring[0]), part(ring[n / 2])], cross),
                    PathElement::new(vec![part(ring[n / 4]), part(ring[3 * n / 4])], cross),
                ])
                .map_err(de)?;
        }
    }
    // The reachable annulus.
    let circle = |rad: f64| -> Vec<(f64, f64)> {
        (0..=180)
            .map(|i| {
                let a = i as f64 / 180.0 * std::f64::consts::TAU;
                (rad * a.cos(), rad * a.sin())
            })
            .collect()
    };
    let bstyle = ShapeStyle::from(&BOUNDARY).stroke_width(2);
    if let Some((inner, outer)) = h.reach {
        chart
            .draw_series(std::iter::once(PathElement::new(circle(outer), bstyle)))
            .map_err(de)?
            .label("reachable workspace")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], bstyle));
        if inner > 0.0 {
            chart
                .draw_series(std::iter::once(PathElement::new(circle(inner), bstyle)))
                .map_err(de)?;
        }
        chart
            .draw_series(std::iter::once(Circle::new(h.base, 4, BLACK.filled())))
            .map_err(de)?;
    }
    for (n, (t, segs)) in h.iso.iter().enumerate() {
        let style = ShapeStyle::from(&if n == 0 { WHITE } else { BLACK }).stroke_width(2);
        let label = format!("error = {}", length_label(*t));
        let mut first = true;
        for &(a, b) in segs {
            let s = chart
                .draw_series(std::iter::once(PathElement::new(vec![a, b], style)))
                .map_err(de)?;
            if first {
                s.label(label.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], style));
                first = false;
            }
        }
    }
    if h.cells.iter().any(|c| c.2) {
        chart
            .draw_series(std::iter::once(Text::new("", (0.0, 0.0), (FONT, 1).into_font())))
            .map_err(de)?
            .label("failed or lost equilibrium (some direction)")
            .legend(move |(x, y)| {
                plotters::element::EmptyElement::at((x, y))
                    + PathElement::new(vec![(6, -5), (16, 5)], cross)
                    + PathElement::new(vec![(6, 5), (16, -5)], cross)
            });
    }
    chart
        .configure_series_labels()
        .label_font((FONT, 13).into_font())
        .background_style(RGBColor(250, 250, 250).mix(0.9))
        .border_style(BLACK)
        .position(plotters::chart::SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(de)?;
    // Colour bar.
    let (lo, hi) = h.scale;
    let (_, bh) = right.dim_in_pixel();
    let (top, bottom) = (60i32, bh as i32 - 60);
    let x0 = 20i32;
    let steps = (bottom - top).max(1);
    for i in 0..steps {
        let t = 1.0 - f64::from(i) / f64::from(steps);
        right
            .draw(&plotters::element::Rectangle::new(
                [(x0, top + i), (x0 + 24, top + i + 1)],
                viridis(t).filled(),
            ))
            .map_err(de)?;
    }
    right
        .draw(&plotters::element::Rectangle::new(
            [(x0, top), (x0 + 24, bottom)],
            ShapeStyle::from(&BLACK).stroke_width(1),
        ))
        .map_err(de)?;
    let text = TextStyle::from((FONT, 13).into_font()).color(&BLACK);
    right
        .draw(&Text::new("max error", (x0 - 6, top - 30), text.clone()))
        .map_err(de)?;
    for v in bar_ticks(lo, hi) {
        let t = (v.log10() - lo) / (hi - lo);
        let y = bottom - (t * f64::from(bottom - top)).round() as i32;
        right
            .draw(&PathElement::new(
                vec![(x0 + 24, y), (x0 + 30, y)],
                ShapeStyle::from(&BLACK),
            ))
            .map_err(de)?;
        right
            .draw(&Text::new(length_label(v), (x0 + 34, y - 7), text.clone()))
            .map_err(de)?;
    }
    Ok(())
}

fn draw_amplitude<DB: DrawingBackend>(
    a: &AmplitudeFigure,
    root: &DrawingArea<DB, Shift>,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(de)?;
    let mut chart = ChartBuilder::on(root)
        .margin(14)
        .caption(&a.title, (FONT, 20).into_font())
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d(
            (a.x_range.0..a.x_range.1).log_scale(),
            (a.y_range.0..a.y_range.1).log_scale(),
        )
        .map_err(de)?;
    chart
        .configure_mesh()
        .x_desc("force amplitude A [N]")
        .y_desc("max ‖X_model − X_CIC‖ [m]")
        .axis_desc_style((FONT, 16).into_font())
        .label_style((FONT, 13).into_font())
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .x_label_formatter(&|v| short_number(*v))
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(210, 210, 210))
        .draw()
        .map_err(de)?;
    for (label, color, dashed, pts) in &a.lines {
        let style = ShapeStyle::from(color).stroke_width(2);
        if pts.is_empty() {
            continue;
        }
        let s = if *dashed {
            chart
                .draw_series(std::iter::once(DashedPathElement::new(pts.clone(), 8, 5, style)))
                .map_err(de)?
        } else {
            chart
                .draw_series(std::iter::once(PathElement::new(pts.clone(), style)))
                .map_err(de)?
        };
        s.label(label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], style));
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
            .map_err(de)?;
    }
    for (label, color, at) in &a.fails {
        let style = ShapeStyle::from(color).stroke_width(1);
        chart
            .draw_series(std::iter::once(DashedPathElement::new(
                vec![(*at, a.y_range.0), (*at, a.y_range.1)],
                4,
                4,
                style,
            )))
            .map_err(de)?
            .label(label.clone())
            .legend(move |(x, y)| DashedPathElement::new(vec![(x, y), (x + 22, y)], 4, 4, style));
    }
    chart
        .configure_series_labels()
        .label_font((FONT, 13).into_font())
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .position(plotters::chart::SeriesLabelPosition::MiddleRight)
        .draw()
        .map_err(de)?;
    Ok(())
}

fn draw<DB: DrawingBackend>(f: &SweepFigure, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
    match f {
        SweepFigure::Heat(h) => draw_heat(h, root),
        SweepFigure::Amplitude(a) => draw_amplitude(a, root),
    }
}

fn render(name: &str, title: &str, fig: &SweepFigure, size: (u32, u32), dir: &Path) -> AppResult<Figure> {
    let plot_err = |message: String| AppError::Plot {
        name: name.to_string(),
        message,
    };
    let svg_path = dir.join(format!("{name}.svg"));
    let png_path = dir.join(format!("{name}.png"));
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        draw(fig, &root).map_err(plot_err)?;
        root.present().map_err(|e| plot_err(e.to_string()))?;
    }
    write_atomic(&svg_path, svg.as_bytes())?;
    write_atomic_with(&png_path, ".png", |tmp| {
        let root = BitMapBackend::new(tmp.path(), size).into_drawing_area();
        draw(fig, &root).map_err(plot_err)?;
        root.present().map_err(|e| plot_err(e.to_string()))
    })?;
    Ok(Figure {
        name: name.to_string(),
        title: title.to_string(),
        svg: svg_path,
        png: png_path,
    })
}

/// A heat map over a rectangular grid of one plane, for sweeps whose poses are not those of
/// a planar arm (a slice of a URDF arm's tip grid).
pub(crate) struct GridHeat<'a> {
    /// File stem of the figure.
    pub(crate) name: String,
    /// Title.
    pub(crate) title: String,
    /// Abscissas of the grid [m], at least two, ascending.
    pub(crate) xs: &'a [f64],
    /// Ordinates of the grid [m], at least two, ascending.
    pub(crate) ys: &'a [f64],
    /// Per grid point, `xs` fastest: `(worst max error [m], failed or lost its equilibrium
    /// in some cell)`, the error NaN where the model never ran to the end; `None` where the
    /// point has no cell (unreachable).
    pub(crate) values: Vec<Option<(f64, bool)>>,
    /// Iso-line thresholds [m].
    pub(crate) thresholds: &'a [f64],
    /// Axis labels.
    pub(crate) axes: (String, String),
}

/// Renders `g` into `dir` as SVG and PNG, with the colour scale, iso-lines and failure marks
/// of the planar heat maps.
///
/// # Errors
/// [`AppError::Io`] when a file cannot be written, [`AppError::Plot`] when rendering fails.
pub(crate) fn write_grid_heat(g: &GridHeat<'_>, dir: &Path) -> AppResult<Figure> {
    crate::render::figure::register_embedded_font()?;
    let (cols, rows) = (g.xs.len(), g.ys.len());
    let spacing = |v: &[f64]| if v.len() >= 2 { v[1] - v[0] } else { 0.1 };
    let (dx, dy) = (spacing(g.xs), spacing(g.ys));
    let at = |u: f64, v: f64| (g.xs[0] + dx * u, g.ys[0] + dy * v);
    let logs: Vec<f64> = g
        .values
        .iter()
        .map(|v| match v {
            Some((e, _)) if e.is_finite() => e.max(1e-300).log10(),
            _ => f64::NAN,
        })
        .collect();
    let (mut lo, mut hi) = logs
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        (lo, hi) = (-6.0, -1.0);
    }
    if hi - lo < 0.5 {
        let mid = 0.5 * (lo + hi);
        (lo, hi) = (mid - 0.25, mid + 0.25);
    }
    let mut cells = Vec::new();
    for (n, v) in g.values.iter().enumerate() {
        let Some((_, failed)) = v else { continue };
        let (u, w) = ((n % cols) as f64, (n / cols) as f64);
        let ring = [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)]
            .iter()
            .map(|(a, b)| at(u + a, w + b))
            .collect();
        let l = logs[n];
        let color = if l.is_finite() {
            viridis((l - lo) / (hi - lo))
        } else {
            FAILED_FILL
        };
        cells.push((ring, color, *failed));
    }
    let iso = g
        .thresholds
        .iter()
        .map(|&t| {
            let segs = iso_segments(&logs, cols, rows, t.log10())
                .into_iter()
                .map(|(a, b)| (at(a.0, a.1), at(b.0, b.1)))
                .collect();
            (t, segs)
        })
        .collect();
    let pad = |a: f64, b: f64, d: f64| (a.min(b) - 0.5 * d.abs(), a.max(b) + 0.5 * d.abs());
    let h = HeatMap {
        title: g.title.clone(),
        reach: None,
        view: (pad(g.xs[0], g.xs[cols - 1], dx), pad(g.ys[0], g.ys[rows - 1], dy)),
        axes: g.axes.clone(),
        cells,
        iso,
        scale: (lo, hi),
        base: (0.0, 0.0),
    };
    render(&g.name, &g.title, &SweepFigure::Heat(h), HEAT_SIZE, dir)
}

/// Renders the sweep's figures into `dir`: a heat map per joint model when the pose grid has
/// at least 2 × 2 points, and the amplitude figure when there are at least two amplitudes.
///
/// # Errors
/// [`AppError::Io`] when a file cannot be written, [`AppError::Plot`] when rendering fails.
pub fn write_figures(
    sweep: &Sweep,
    cells: &[Cell],
    results: &[Option<CellResult>],
    dir: &Path,
) -> AppResult<Vec<Figure>> {
    crate::render::figure::register_embedded_font()?;
    let poses = sweep.poses();
    let mut out = Vec::new();
    let (cols, rows) = sweep.grid.shape();
    if cols >= 2 && rows >= 2 {
        for (k, &m) in sweep.base.methods.iter().enumerate() {
            let h = heat_map(sweep, &poses, cells, results, k, m);
            let title = h.title.clone();
            out.push(render(
                &format!("heatmap_{}", m.name()),
                &title,
                &SweepFigure::Heat(h),
                HEAT_SIZE,
                dir,
            )?);
        }
    }
    if let Some(a) = amplitude_figure(sweep, &poses, cells, results) {
        let title = a.title.clone();
        out.push(render(
            "amplitude",
            &title,
            &SweepFigure::Amplitude(a),
            AMP_SIZE,
            dir,
        )?);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plane z = u over a 3 × 2 grid crosses 0.5 along the vertical line u = 0.5.
    #[test]
    fn iso_lines_interpolate_linearly() {
        let z = [0.0, 1.0, 2.0, 0.0, 1.0, 2.0];
        let segs = iso_segments(&z, 3, 2, 0.5);
        assert_eq!(segs.len(), 1);
        let ((a, b), (c, d)) = segs[0];
        assert!((a - 0.5).abs() < 1e-15 && (c - 0.5).abs() < 1e-15, "{segs:?}");
        assert!((b - d).abs() == 1.0);
        // A missing corner removes the square.
        let z = [0.0, f64::NAN, 2.0, 0.0, 1.0, 2.0];
        assert!(iso_segments(&z, 3, 2, 0.5).is_empty());
    }

    #[test]
    fn viridis_ends() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
    }
}
