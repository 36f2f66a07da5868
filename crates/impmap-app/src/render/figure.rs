//! The figure engine's shared half: figure sizes and the per-model styles (colours, strokes,
//! the CIC reference's), the line, panel and matrix-grid builders every pipeline's figures are
//! made of, and the rendering of described figures ([`FigureData`]) to SVG and PNG files, in
//! parallel, each written whole or not at all.
//!
//! Text is drawn with DejaVu Sans embedded in the binary (plotters' `ab_glyph` backend), so PNGs
//! render the same on a machine without any system font. Colours are fixed per model: CIC
//! black, SMM blue, CCT red, LDMM green (dashed, since it lies on top of CIC).
//!
//! Every file is written whole or not at all: SVGs through [`write_atomic`], PNGs encoded into
//! a temporary file in the destination folder and renamed into place.

use super::draw::{self, Body, FigureData, Line, Marker, Panel, Stroke};
use crate::error::{AppError, AppResult};
use crate::io::output::{write_atomic, write_atomic_with};
use crate::record::ModelRecord;
use impmap::mapping::Method;
use plotters::prelude::{BitMapBackend, IntoDrawingArea, RGBColor, SVGBackend};
use plotters::style::{FontStyle, BLACK};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

/// Size of every figure, `(width, height)` [px], except grids of more than 3×3 panels.
pub const FIGURE_SIZE: (u32, u32) = (900, 600);
/// Least size of one panel of a grid larger than 3×3 [px]; such figures grow to fit.
const GRID_CELL: (u32, u32) = (300, 190);

/// The pixel size of `fig`: [`FIGURE_SIZE`], enlarged for a grid of more than 3 rows or
/// columns (a 7×7 matrix) so every panel keeps at least [`GRID_CELL`].
pub(crate) fn figure_size(fig: &FigureData) -> (u32, u32) {
    match fig.body {
        Body::Grid { rows, cols, .. } if rows > 3 || cols > 3 => {
            let grow = |n: usize, cell: u32, least: u32| {
                (n as u32).saturating_mul(cell).saturating_add(80).max(least)
            };
            (
                grow(cols, GRID_CELL.0, FIGURE_SIZE.0),
                grow(rows, GRID_CELL.1, FIGURE_SIZE.1),
            )
        }
        _ => FIGURE_SIZE,
    }
}
/// At most this many points are drawn per line; longer series are decimated evenly
/// (the last sample is always kept, so a failed model's series ends where it stopped).
pub const MAX_POINTS_PER_LINE: usize = 2000;
/// Number of threads the figures are rendered on.
const RENDER_THREADS: usize = 2;

/// One written figure.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Figure {
    /// File stem, e.g. `"paths"` or `"ldmm_damping"`.
    pub name: String,
    /// Human-readable title, as drawn on the figure.
    pub title: String,
    /// Path of the SVG file.
    pub svg: PathBuf,
    /// Path of the PNG file.
    pub png: PathBuf,
}

/// Renders prepared figure descriptions into `dir` (created if missing) as `<name>.svg` and
/// `<name>.png`, [`FIGURE_SIZE`] pixels each, on two threads; returns them in the given order.
///
/// # Errors
/// As [`write_figures`].
pub(crate) fn write_figure_data(figures: &[FigureData], dir: &Path) -> AppResult<Vec<Figure>> {
    register_embedded_font()?;
    std::fs::create_dir_all(dir).map_err(|source| AppError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let next = AtomicUsize::new(0);
    let rendered: Vec<Vec<(usize, AppResult<Figure>)>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..RENDER_THREADS)
            .map(|_| {
                s.spawn(|| {
                    let mut done = Vec::new();
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(fig) = figures.get(i) else { break };
                        done.push((i, render(fig, dir)));
                    }
                    done
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_default())
            .collect()
    });
    let mut slots: Vec<Option<AppResult<Figure>>> = figures.iter().map(|_| None).collect();
    for (i, result) in rendered.into_iter().flatten() {
        slots[i] = Some(result);
    }
    slots
        .into_iter()
        .zip(figures)
        .map(|(slot, fig)| {
            slot.unwrap_or_else(|| {
                Err(AppError::Plot {
                    name: fig.name.clone(),
                    message: "the rendering thread stopped unexpectedly".to_string(),
                })
            })
        })
        .collect()
}

/// Registers DejaVu Sans (regular and bold) as plotters' `sans-serif` family, once per process.
pub(crate) fn register_embedded_font() -> AppResult<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(draw::FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
            && plotters::style::register_font(draw::FONT, FontStyle::Bold, dejavu::sans::bold()).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(AppError::Plot {
            name: "font".to_string(),
            message: "the embedded DejaVu Sans font could not be parsed".to_string(),
        })
    }
}

/// Renders one figure to its SVG and PNG files in `dir`.
fn render(fig: &FigureData, dir: &Path) -> AppResult<Figure> {
    let plot_err = |message: String| AppError::Plot {
        name: fig.name.clone(),
        message,
    };
    let svg_path = dir.join(format!("{}.svg", fig.name));
    let png_path = dir.join(format!("{}.png", fig.name));

    let svg = render_svg(fig).map_err(plot_err)?;
    write_atomic(&svg_path, svg.as_bytes())?;

    // plotters encodes PNGs only to a path (chosen by extension): encode into a temporary
    // `.png` next to the destination, then rename it into place.
    write_atomic_with(&png_path, ".png", |tmp| {
        let root = BitMapBackend::new(tmp.path(), figure_size(fig)).into_drawing_area();
        draw::draw_figure(fig, &root).map_err(plot_err)?;
        root.present().map_err(|e| plot_err(e.to_string()))
    })?;

    Ok(Figure {
        name: fig.name.clone(),
        title: fig.title.clone(),
        svg: svg_path,
        png: png_path,
    })
}

/// Renders one figure to an SVG document.
pub(crate) fn render_svg(fig: &FigureData) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, figure_size(fig)).into_drawing_area();
        draw::draw_figure(fig, &root)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// Colour of a joint model in every figure.
pub(crate) fn model_color(method: Method) -> RGBColor {
    match method {
        Method::Smm => RGBColor(31, 100, 200),
        Method::Cct => RGBColor(214, 39, 40),
        Method::Ldmm => RGBColor(30, 160, 60),
    }
}

/// Stroke of a joint model's lines.
pub(crate) fn model_stroke(method: Method) -> Stroke {
    Stroke {
        color: model_color(method),
        width: 2,
        dashed: method == Method::Ldmm,
    }
}

/// Stroke of CIC's lines: thick black, drawn first so the models show on top.
pub(crate) const CIC_STROKE: Stroke = Stroke {
    color: BLACK,
    width: 3,
    dashed: false,
};

/// A time series `value(i)` over the first `n` samples of `t`, decimated to
/// [`MAX_POINTS_PER_LINE`].
pub(crate) fn time_line(
    t: &[f64],
    n: usize,
    value: impl Fn(usize) -> f64,
    label: &str,
    stroke: Stroke,
) -> Line {
    let n = n.min(t.len());
    let step = draw::stride(n, MAX_POINTS_PER_LINE);
    Line {
        label: Some(label.to_string()),
        stroke,
        points: draw::sample_indices(n, step).map(|i| (t[i], value(i))).collect(),
    }
}

/// The `x`–`y` path of the positions in `x`, `dim ≥ 2` task coordinates per sample (the first
/// two are drawn), decimated to [`MAX_POINTS_PER_LINE`].
pub(crate) fn path_line(x: &[f64], dim: usize, label: &str, stroke: Stroke) -> Line {
    let n = x.len() / dim.max(1);
    let step = draw::stride(n, MAX_POINTS_PER_LINE);
    Line {
        label: Some(label.to_string()),
        stroke,
        points: draw::sample_indices(n, step)
            .map(|i| (x[i * dim], x[i * dim + 1]))
            .collect(),
    }
}

/// Failure markers of the given models.
pub(crate) fn failure_markers<'a>(models: impl Iterator<Item = &'a ModelRecord>) -> Vec<Marker> {
    models
        .filter_map(|m| m.failure.as_ref().map(|f| failure_marker(m.method, f.time)))
        .collect()
}

/// The marker of `method` stopping at `time` [s].
pub(crate) fn failure_marker(method: Method, time: f64) -> Marker {
    Marker {
        at: time,
        color: model_color(method),
        label: format!("{} stops at t = {time:.3} s", method.label()),
    }
}

/// A panel over time: `t_range` [s] on the x axis (`t [s]`), `y_desc` on the y axis.
pub(crate) fn time_panel(
    caption: Option<String>,
    t_range: (f64, f64),
    y_desc: String,
    lines: Vec<Line>,
    markers: Vec<Marker>,
) -> Panel {
    Panel {
        caption,
        x_range: t_range,
        x_desc: "t [s]".to_string(),
        y_desc,
        lines,
        markers,
    }
}

/// Base, every joint and the tip of the planar chain with `link_lengths` [m] at joint angles
/// `q0` [rad] (the first `link_lengths.len()` of them), base frame [m].
pub(crate) fn arm_pose(link_lengths: &[f64], q0: &[f64]) -> Vec<(f64, f64)> {
    let mut points = vec![(0.0, 0.0)];
    let mut angle: Option<f64> = None;
    let mut at: Option<(f64, f64)> = None;
    for (&l, &q) in link_lengths.iter().zip(q0) {
        let a = angle.map_or(q, |a| a + q);
        let (dx, dy) = (l * a.cos(), l * a.sin());
        let p = at.map_or((dx, dy), |(x, y)| (x + dx, y + dy));
        points.push(p);
        (angle, at) = (Some(a), Some(p));
    }
    points
}

/// The figure `<method>_<kind>`: every element of one `rows × cols` joint matrix over time, as
/// a grid of small multiples, `value(i, k)` being element `k` (row-major) at sample `i` of
/// `t`, for the first `n` samples.
#[allow(clippy::too_many_arguments)]
pub(crate) fn matrix_figure(
    method: Method,
    kind: MatrixKind,
    (rows, cols): (usize, usize),
    t: &[f64],
    n: usize,
    value: impl Fn(usize, usize) -> f64,
    t_range: (f64, f64),
    markers: &[Marker],
) -> FigureData {
    let (symbol, unit) = kind.symbol_unit(method);
    let panels = (0..rows * cols)
        .map(|k| {
            let element = format!("{symbol}({},{})", k / cols + 1, k % cols + 1);
            let mut line = time_line(t, n, |i| value(i, k), "", model_stroke(method));
            line.label = None;
            line.stroke.dashed = false;
            time_panel(
                Some(element.clone()),
                t_range,
                format!("{element} [{unit}]"),
                vec![line],
                markers.to_vec(),
            )
        })
        .collect();
    FigureData {
        name: format!("{}_{}", method.name(), kind.name()),
        title: kind.title(method),
        legend: Vec::new(),
        body: Body::Grid { rows, cols, panels },
    }
}

pub(crate) use crate::record::MatrixKind;

impl MatrixKind {
    pub(crate) const ALL: [MatrixKind; 3] = [MatrixKind::Stiffness, MatrixKind::Damping, MatrixKind::Mass];

    pub(crate) fn name(self) -> &'static str {
        match self {
            MatrixKind::Stiffness => "stiffness",
            MatrixKind::Damping => "damping",
            MatrixKind::Mass => "mass",
        }
    }

    /// Symbol and unit of the matrix under `method`.
    pub(crate) fn symbol_unit(self, method: Method) -> (&'static str, &'static str) {
        match (self, method) {
            (MatrixKind::Stiffness, Method::Ldmm) => ("K'_θ", "N"),
            (MatrixKind::Stiffness, _) => ("K_θ", "N·m/rad"),
            (MatrixKind::Damping, _) => ("D_θ", "N·m·s/rad"),
            (MatrixKind::Mass, _) => ("M_θ", "kg·m²"),
        }
    }

    /// Title of the figure, with the mapping's formula.
    pub(crate) fn title(self, method: Method) -> String {
        let what = match (self, method) {
            (MatrixKind::Stiffness, Method::Smm) => "joint stiffness K_θ = JᵀK_xJ",
            (MatrixKind::Stiffness, Method::Cct) => "joint stiffness K_θ = JᵀK_xJ + K_g(θ, F)",
            (MatrixKind::Stiffness, Method::Ldmm) => "quasi-stiffness K'_θ = JᵀK_x",
            (MatrixKind::Damping, Method::Ldmm) => "joint damping D_θ = JᵀD_xJ + JᵀM_x dJ/dt",
            (MatrixKind::Damping, _) => "joint damping D_θ = JᵀD_xJ",
            (MatrixKind::Mass, _) => "joint inertia M_θ = JᵀM_xJ",
        };
        format!("{}: {what}", method.label())
    }
}

pub(crate) fn fx_stroke() -> Stroke {
    Stroke {
        color: RGBColor(31, 100, 200),
        width: 2,
        dashed: false,
    }
}

pub(crate) fn fy_stroke() -> Stroke {
    Stroke {
        color: RGBColor(230, 120, 20),
        width: 2,
        dashed: false,
    }
}
