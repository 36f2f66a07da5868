//! Drawing of prepared figure data on any plotters backend (SVG string or RGB bitmap).
//!
//! Everything here works in plain `f64` data coordinates prepared by the parent module;
//! nothing reads the run record directly, so the same description renders identically to
//! both backends.

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::{Circle, DashedPathElement, EmptyElement, PathElement, Text};
use plotters::prelude::{
    Cartesian2d, ChartBuilder, ChartContext, DrawingArea, DrawingBackend, IntoFont, RGBColor,
};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{ShapeStyle, TextStyle, BLACK, WHITE};

/// Font family every text uses; registered from the embedded DejaVu Sans by the parent module.
pub const FONT: &str = "sans-serif";
/// Figure title font size [px].
const TITLE_SIZE: u32 = 22;
/// Axis description font size [px].
const DESC_SIZE: u32 = 16;
/// Tick label font size [px].
const TICK_SIZE: u32 = 13;
/// Legend font size [px].
const LEGEND_SIZE: u32 = 15;
/// Most tick labels on a time axis, on an ordinate, and on a workspace view's axes.
const X_LABELS: usize = 9;
const Y_LABELS: usize = 7;
const VIEW_LABELS: usize = 7;
/// Height of the legend strip below the title [px].
const LEGEND_HEIGHT: u32 = 28;
/// Grid colours.
const GRID_BOLD: RGBColor = RGBColor(205, 205, 205);
const GRID_LIGHT: RGBColor = RGBColor(236, 236, 236);
/// Colour of the reachable-workspace boundary.
const BOUNDARY: RGBColor = RGBColor(150, 150, 150);
/// Top margin of a workspace view, room for its caption [px].
const VIEW_TOP: u32 = 32;
/// Colour of the arm's links and joints: light, so the paths drawn over it stay visible.
pub const ARM: RGBColor = RGBColor(204, 204, 212);
/// Width of the arm's links [px].
pub const ARM_WIDTH: u32 = 6;

/// Result of drawing: plotters' error rendered to text (the backends' error types differ).
pub type DrawResult = Result<(), String>;

fn de<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// How a line is stroked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stroke {
    /// Colour.
    pub color: RGBColor,
    /// Width [px].
    pub width: u32,
    /// Dashed instead of solid.
    pub dashed: bool,
}

/// One polyline of a panel, in data coordinates.
#[derive(Debug, Clone)]
pub struct Line {
    /// Legend label (`None`: not in the legend).
    pub label: Option<String>,
    /// Stroke.
    pub stroke: Stroke,
    /// Points `(x, y)` in data units; non-finite points are skipped.
    pub points: Vec<(f64, f64)>,
}

/// A vertical marker at an abscissa with a label (a model's failure time).
#[derive(Debug, Clone)]
pub struct Marker {
    /// Abscissa in data units (time [s]).
    pub at: f64,
    /// Colour of line and label.
    pub color: RGBColor,
    /// Label text.
    pub label: String,
}

/// One x–y chart.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Small caption above the chart (subplots of a grid), or `None`.
    pub caption: Option<String>,
    /// Abscissa range (time span of the run).
    pub x_range: (f64, f64),
    /// Abscissa description with unit.
    pub x_desc: String,
    /// Ordinate description with unit.
    pub y_desc: String,
    /// The lines, drawn in order (later on top).
    pub lines: Vec<Line>,
    /// Vertical markers.
    pub markers: Vec<Marker>,
}

/// The workspace figure: the arm at its equilibrium pose, the reachable boundary and the paths.
#[derive(Debug, Clone)]
pub struct Workspace {
    /// Link lengths `l₁ … l_N` of the planar chain [m].
    pub link_lengths: Vec<f64>,
    /// Positions of the base, every joint and the end-effector at `θ₀` [m].
    pub arm: Vec<(f64, f64)>,
    /// End-effector paths [m].
    pub paths: Vec<Line>,
}

impl Workspace {
    /// Outer reach `Σ lᵢ` [m].
    #[must_use]
    pub fn reach(&self) -> f64 {
        self.link_lengths
            .iter()
            .copied()
            .reduce(|a, b| a + b)
            .unwrap_or(0.0)
    }

    /// Inner reach `max(0, l_max − Σ of the others)` [m] (`|l₁ − l₂|` for two links).
    #[must_use]
    pub fn inner_reach(&self) -> f64 {
        let Some((k, &longest)) = self
            .link_lengths
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
        else {
            return 0.0;
        };
        let others = self
            .link_lengths
            .iter()
            .enumerate()
            .filter(|&(i, _)| i != k)
            .map(|(_, &l)| l)
            .reduce(|a, b| a + b)
            .unwrap_or(0.0);
        (longest - others).max(0.0)
    }

    /// The end-effector at `θ₀` [m].
    #[must_use]
    pub fn tip(&self) -> (f64, f64) {
        self.arm.last().copied().unwrap_or((0.0, 0.0))
    }
}

/// What a figure shows below its title and legend.
#[derive(Debug, Clone)]
pub enum Body {
    /// One chart.
    Single(Panel),
    /// Charts on a grid of `rows × cols`, filled row by row.
    Grid {
        /// Number of rows.
        rows: usize,
        /// Number of columns.
        cols: usize,
        /// The charts.
        panels: Vec<Panel>,
    },
    /// The workspace: full view on the left, zoom on the paths on the right.
    Workspace(Workspace),
}

/// A complete figure description.
#[derive(Debug, Clone)]
pub struct FigureData {
    /// File stem.
    pub name: String,
    /// Title drawn on top.
    pub title: String,
    /// Legend entries drawn in a strip under the title (empty: no strip).
    pub legend: Vec<(String, Stroke)>,
    /// Content.
    pub body: Body,
}

/// Draws `fig` on `root` (which is filled white first).
///
/// # Errors
/// The backend's error, as text.
pub fn draw_figure<DB: DrawingBackend>(fig: &FigureData, root: &DrawingArea<DB, Shift>) -> DrawResult {
    root.fill(&WHITE).map_err(de)?;
    let title_style = TextStyle::from((FONT, TITLE_SIZE).into_font()).color(&BLACK);
    let mut area = root.titled(&fig.title, title_style).map_err(de)?;
    if !fig.legend.is_empty() {
        let (strip, rest) = area.split_vertically(LEGEND_HEIGHT);
        draw_legend(&strip, &fig.legend)?;
        area = rest;
    }
    match &fig.body {
        Body::Single(panel) => draw_panel(&area, panel),
        Body::Grid { rows, cols, panels } => {
            let cells = area.split_evenly((*rows, *cols));
            for (cell, panel) in cells.iter().zip(panels) {
                draw_panel(cell, panel)?;
            }
            Ok(())
        }
        Body::Workspace(ws) => draw_workspace(&area, ws),
    }
}

/// Draws legend entries centred in a horizontal strip.
fn draw_legend<DB: DrawingBackend>(
    strip: &DrawingArea<DB, Shift>,
    entries: &[(String, Stroke)],
) -> DrawResult {
    const SAMPLE: i32 = 32;
    const GAP: i32 = 6;
    const SPACING: i32 = 26;
    let style = TextStyle::from((FONT, LEGEND_SIZE).into_font())
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    let mut widths = Vec::with_capacity(entries.len());
    for (label, _) in entries {
        let (w, _) = strip.estimate_text_size(label, &style).map_err(de)?;
        widths.push(w as i32);
    }
    let total: i32 =
        widths.iter().map(|w| SAMPLE + GAP + w).sum::<i32>() + SPACING * (entries.len() as i32 - 1).max(0);
    let (w, h) = strip.dim_in_pixel();
    let mut x = ((w as i32 - total) / 2).max(4);
    let y = h as i32 / 2;
    for ((label, stroke), tw) in entries.iter().zip(widths) {
        let style_line = ShapeStyle::from(&stroke.color).stroke_width(stroke.width.max(2));
        if stroke.dashed {
            for k in 0..3 {
                let x0 = x + k * 12;
                strip
                    .draw(&PathElement::new(vec![(x0, y), (x0 + 8, y)], style_line))
                    .map_err(de)?;
            }
        } else {
            strip
                .draw(&PathElement::new(vec![(x, y), (x + SAMPLE, y)], style_line))
                .map_err(de)?;
        }
        strip
            .draw(&Text::new(label.clone(), (x + SAMPLE + GAP, y), style.clone()))
            .map_err(de)?;
        x += SAMPLE + GAP + tw + SPACING;
    }
    Ok(())
}

/// Range of the finite ordinates of `lines`, padded by 5 % (a constant series gets ±5 % of its
/// magnitude, an all-zero or empty one ±1).
pub fn y_range(lines: &[Line]) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for &(x, y) in lines.iter().flat_map(|l| &l.points) {
        if x.is_finite() && y.is_finite() {
            lo = lo.min(y);
            hi = hi.max(y);
        }
    }
    padded(lo, hi)
}

/// `[lo, hi]` padded by 5 %, widened when (numerically) empty.
fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let mag = lo.abs().max(hi.abs());
    let span = hi - lo;
    if span <= 1e-9 * mag || span == 0.0 {
        let half = if mag > 0.0 { 0.05 * mag } else { 1.0 };
        let mid = 0.5 * (lo + hi);
        return (mid - half, mid + half);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// The tick step plotters uses on a `span` with at most `n` labels: the smallest of
/// `{1, 2, 5} × 10ᵏ` that gives no more than `n` ticks.
fn tick_step(span: f64, n: usize) -> f64 {
    if !(span.is_finite() && span > 0.0) {
        return 1.0;
    }
    let n = n.max(2) as f64;
    let p = 10f64.powf((span / n).log10().floor());
    [1.0, 2.0, 5.0, 10.0, 20.0]
        .iter()
        .map(|m| m * p)
        .find(|&step| (span / step).floor() + 1.0 <= n)
        .unwrap_or(20.0 * p)
}

/// Width of one character of a tick label, as a fraction of the font size (the sans-serif
/// digits and the point are at most this wide).
const TICK_CHAR_WIDTH: f64 = 0.6;

/// The most labels, up to `n`, that an abscissa over `range` can carry on `width_px` pixels
/// without two labels touching: each label (formatted as [`tick_formatter`] formats it) needs
/// its width plus one character of space. A narrow view of a zoomed range (long labels such as
/// `0.4185`) gets fewer, wider-spaced ticks; a wide one keeps `n`.
pub fn fitting_labels(range: (f64, f64), n: usize, width_px: u32) -> usize {
    let mut n = n.max(2);
    while n > 2 && labels_width(range, n) > f64::from(width_px) {
        n -= 1;
    }
    n
}

/// The estimated width [px] of the labels of an axis over `range` with at most `n` labels: the
/// ticks plotters places, formatted by [`tick_formatter`], each with one character of space.
fn labels_width(range: (f64, f64), n: usize) -> f64 {
    use plotters::coord::ranged1d::Ranged;
    if !(range.0.is_finite() && range.1.is_finite()) {
        return 0.0;
    }
    let ticks = RangedCoordf64::from(range.0..range.1).key_points(n);
    let fmt = tick_formatter(range.0, range.1, n);
    let widest = ticks.iter().map(|t| fmt(t).chars().count()).max().unwrap_or(0);
    ticks.len() as f64 * (widest as f64 + 1.0) * TICK_CHAR_WIDTH * f64::from(TICK_SIZE)
}

/// Tick label formatter for an axis spanning `[lo, hi]` with at most `n` labels: decimals
/// matched to the tick step, or scientific notation for very small or very large magnitudes.
/// A value the chosen precision would misstate gets one more digit.
pub fn tick_formatter(lo: f64, hi: f64, n: usize) -> impl Fn(&f64) -> String {
    let step = tick_step((hi - lo).abs(), n);
    let mag = lo.abs().max(hi.abs());
    let sci = mag > 0.0 && !(1e-2..1e5).contains(&mag);
    let decimals = (-(step.log10().floor()) as i64).clamp(0, 12) as usize;
    let sci_digits = (mag.log10().floor() - step.log10().floor()).clamp(0.0, 6.0) as usize;
    move |v: &f64| {
        let v = if v.abs() < 1e-6 * step { 0.0 } else { *v };
        if v == 0.0 {
            return "0".to_string();
        }
        let (mut d, max_d) = if sci { (sci_digits, 12) } else { (decimals, 15) };
        loop {
            let s = if sci {
                format!("{v:.d$e}")
            } else {
                format!("{v:.d$}")
            };
            let exact = s.parse::<f64>().is_ok_and(|back| (back - v).abs() <= 1e-3 * step);
            if exact || d >= max_d {
                return s;
            }
            d += 1;
        }
    }
}

/// Stride that keeps at most `max_points` of `n` samples.
pub fn stride(n: usize, max_points: usize) -> usize {
    n.div_ceil(max_points.max(1)).max(1)
}

/// Indices `0, s, 2s, …` of `n` samples with stride `s`, always ending with `n − 1`.
pub fn sample_indices(n: usize, s: usize) -> impl Iterator<Item = usize> {
    let s = s.max(1);
    let last_on_grid = n > 0 && (n - 1).is_multiple_of(s);
    (0..n).step_by(s).chain((n > 0 && !last_on_grid).then(|| n - 1))
}

/// Draws one chart on `area`.
fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, panel: &Panel) -> DrawResult {
    let (x0, x1) = if panel.x_range.1 > panel.x_range.0 {
        panel.x_range
    } else {
        padded(panel.x_range.0, panel.x_range.1)
    };
    let (y0, y1) = y_range(&panel.lines);
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(10)
        .margin_right(22)
        .x_label_area_size(46)
        .y_label_area_size(84);
    if let Some(caption) = &panel.caption {
        builder.caption(caption, (FONT, DESC_SIZE).into_font());
    }
    let mut chart = builder.build_cartesian_2d(x0..x1, y0..y1).map_err(de)?;
    draw_mesh(
        &mut chart,
        ((x0, x1), X_LABELS),
        ((y0, y1), Y_LABELS),
        &panel.x_desc,
        &panel.y_desc,
    )?;
    for line in &panel.lines {
        for run in finite_runs(&line.points) {
            let style = ShapeStyle::from(&line.stroke.color).stroke_width(line.stroke.width);
            if line.stroke.dashed {
                chart
                    .draw_series(std::iter::once(DashedPathElement::new(run, 9, 6, style)))
                    .map_err(de)?;
            } else {
                chart
                    .draw_series(std::iter::once(PathElement::new(run, style)))
                    .map_err(de)?;
            }
        }
    }
    for (k, m) in panel.markers.iter().enumerate() {
        let style = ShapeStyle::from(&m.color).stroke_width(2);
        chart
            .draw_series(std::iter::once(DashedPathElement::new(
                vec![(m.at, y0), (m.at, y1)],
                7,
                5,
                style,
            )))
            .map_err(de)?;
        let right_half = m.at > 0.5 * (x0 + x1);
        let (hpos, dx) = if right_half {
            (HPos::Right, -6)
        } else {
            (HPos::Left, 6)
        };
        let text = TextStyle::from((FONT, TICK_SIZE + 1).into_font())
            .color(&m.color)
            .pos(Pos::new(hpos, VPos::Top));
        let dy = 6 + 18 * k as i32;
        chart
            .plotting_area()
            .draw(&(EmptyElement::at((m.at, y1)) + Text::new(m.label.clone(), (dx, dy), text)))
            .map_err(de)?;
    }
    Ok(())
}

/// Splits a polyline into runs of consecutive finite points (at least two points each).
fn finite_runs(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut cur = Vec::new();
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            cur.push((x, y));
        } else if !cur.is_empty() {
            runs.push(std::mem::take(&mut cur));
        }
    }
    runs.push(cur);
    runs.retain(|r| r.len() >= 2);
    runs
}

/// An axis-aligned window `[x0, x1] × [y0, y1]` in data units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    /// Abscissa range.
    pub x: (f64, f64),
    /// Ordinate range.
    pub y: (f64, f64),
}

/// Widens `w` about its centre so that one data unit spans the same number of pixels on both
/// axes of a plotting area of `px = (width, height)` pixels.
pub fn equal_aspect(w: Window, px: (u32, u32)) -> Window {
    let (pw, ph) = (f64::from(px.0.max(1)), f64::from(px.1.max(1)));
    let (dx, dy) = (w.x.1 - w.x.0, w.y.1 - w.y.0);
    let scale = (dx / pw).max(dy / ph);
    let (cx, cy) = (0.5 * (w.x.0 + w.x.1), 0.5 * (w.y.0 + w.y.1));
    let (hx, hy) = (0.5 * scale * pw, 0.5 * scale * ph);
    Window {
        x: (cx - hx, cx + hx),
        y: (cy - hy, cy + hy),
    }
}

/// Clips the segment `a → b` to `w` (Liang–Barsky); `None` when it lies outside.
pub fn clip_segment(a: (f64, f64), b: (f64, f64), w: &Window) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0 = 0.0_f64;
    let mut t1 = 1.0_f64;
    for (p, q) in [
        (-dx, a.0 - w.x.0),
        (dx, w.x.1 - a.0),
        (-dy, a.1 - w.y.0),
        (dy, w.y.1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    Some(((a.0 + t0 * dx, a.1 + t0 * dy), (a.0 + t1 * dx, a.1 + t1 * dy)))
}

/// Clips a polyline to `w`, returning the visible pieces (plotters clamps rather than clips
/// points outside the plotting area, which would draw false lines along the border).
pub fn clip_polyline(points: &[(f64, f64)], w: &Window) -> Vec<Vec<(f64, f64)>> {
    let mut pieces: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for seg in points.windows(2) {
        let (a, b) = (seg[0], seg[1]);
        let finite = a.0.is_finite() && a.1.is_finite() && b.0.is_finite() && b.1.is_finite();
        match clip_segment(a, b, w).filter(|_| finite) {
            Some((ca, cb)) => {
                if cur.last() != Some(&ca) {
                    if cur.len() >= 2 {
                        pieces.push(std::mem::take(&mut cur));
                    }
                    cur.clear();
                    cur.push(ca);
                }
                cur.push(cb);
                if cb != b {
                    pieces.push(std::mem::take(&mut cur));
                }
            }
            None => {
                if cur.len() >= 2 {
                    pieces.push(std::mem::take(&mut cur));
                }
                cur.clear();
            }
        }
    }
    if cur.len() >= 2 {
        pieces.push(cur);
    }
    pieces
}

/// Points of a circle of radius `r` about the origin.
fn circle_points(r: f64) -> Vec<(f64, f64)> {
    (0..=360)
        .map(|k| {
            let a = f64::from(k).to_radians();
            (r * a.cos(), r * a.sin())
        })
        .collect()
}

/// Bounding window of the finite points of `lines` and `extra`.
fn bounds<'a>(points: impl Iterator<Item = &'a (f64, f64)>) -> Option<Window> {
    let mut w = Window {
        x: (f64::INFINITY, f64::NEG_INFINITY),
        y: (f64::INFINITY, f64::NEG_INFINITY),
    };
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            w.x = (w.x.0.min(x), w.x.1.max(x));
            w.y = (w.y.0.min(y), w.y.1.max(y));
        }
    }
    (w.x.0 <= w.x.1).then_some(w)
}

/// The window of the zoomed panel: the paths and the equilibrium end-effector position,
/// padded by 12 % of the larger span (at least 1.5 % of the reach `l₁ + l₂`).
pub fn zoom_window(ws: &Workspace) -> Window {
    let reach = ws.reach();
    let ee = ws.tip();
    let b = bounds(
        ws.paths
            .iter()
            .flat_map(|l| &l.points)
            .chain(std::iter::once(&ee)),
    )
    .unwrap_or(Window {
        x: (ee.0, ee.0),
        y: (ee.1, ee.1),
    });
    let span = (b.x.1 - b.x.0).max(b.y.1 - b.y.0);
    let pad = (0.12 * span).max(0.015 * reach.abs()).max(1e-6);
    Window {
        x: (b.x.0 - pad, b.x.1 + pad),
        y: (b.y.0 - pad, b.y.1 + pad),
    }
}

/// The window around `want` that has equal aspect ratio on the plotting area a workspace view
/// gets on `area` (measured on a probe chart, which draws nothing).
fn aspect_window<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, want: Window) -> Result<Window, String> {
    let probe = chart_builder(area, VIEW_TOP)
        .build_cartesian_2d(0.0..1.0, 0.0..1.0)
        .map_err(de)?;
    let px = probe.plotting_area().dim_in_pixel();
    Ok(equal_aspect(want, px))
}

/// Chart layout of the workspace views; `top` leaves room for the view's caption [px].
/// The grid, axes, tick labels and axis descriptions of a chart over `x = ((x0, x1), ticks)`
/// and `y` likewise, in the figures' common style.
fn draw_mesh<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    x: ((f64, f64), usize),
    y: ((f64, f64), usize),
    x_desc: &str,
    y_desc: &str,
) -> DrawResult {
    let nx = fitting_labels(x.0, x.1, chart.plotting_area().dim_in_pixel().0);
    let fx = tick_formatter(x.0 .0, x.0 .1, nx);
    let fy = tick_formatter(y.0 .0, y.0 .1, y.1);
    chart
        .configure_mesh()
        .x_labels(nx)
        .y_labels(y.1)
        .max_light_lines(4)
        .bold_line_style(GRID_BOLD)
        .light_line_style(GRID_LIGHT)
        .axis_style(BLACK)
        .x_desc(x_desc)
        .y_desc(y_desc)
        .axis_desc_style((FONT, DESC_SIZE).into_font())
        .label_style((FONT, TICK_SIZE).into_font())
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .draw()
        .map_err(de)
}

fn chart_builder<'a, 'b, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    top: u32,
) -> ChartBuilder<'a, 'b, DB> {
    let mut b = ChartBuilder::on(area);
    b.margin(10)
        .margin_top(top)
        .margin_right(18)
        .x_label_area_size(46)
        .y_label_area_size(70);
    b
}

/// Draws the workspace figure: full reachable workspace on the left, zoom on the paths on
/// the right, both with equal aspect ratio.
fn draw_workspace<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, ws: &Workspace) -> DrawResult {
    let (w, _) = area.dim_in_pixel();
    let (left, right) = area.split_horizontally((w as f64 * 0.45) as u32);
    let reach = ws.reach().abs().max(1e-9);
    let full = Window {
        x: (-1.08 * reach, 1.08 * reach),
        y: (-1.08 * reach, 1.08 * reach),
    };
    let zoom = zoom_window(ws);
    let zoom_used = aspect_window(&right, zoom)?;
    draw_view(
        &left,
        ws,
        aspect_window(&left, full)?,
        "whole workspace",
        Some(zoom_used),
    )?;
    draw_view(&right, ws, zoom_used, "zoom on the paths", None)
}

/// Draws one view of the workspace in `win` (already of equal aspect ratio for `area`),
/// optionally outlining the window `outline`.
fn draw_view<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    ws: &Workspace,
    win: Window,
    caption: &str,
    outline: Option<Window>,
) -> DrawResult {
    let mut chart = chart_builder(area, VIEW_TOP)
        .build_cartesian_2d(win.x.0..win.x.1, win.y.0..win.y.1)
        .map_err(de)?;
    draw_mesh(
        &mut chart,
        (win.x, VIEW_LABELS),
        (win.y, VIEW_LABELS),
        "x [m]",
        "y [m]",
    )?;
    // Caption centred above the plotting area.
    let plot = chart.plotting_area();
    let (pw, _) = plot.dim_in_pixel();
    let cap = TextStyle::from((FONT, DESC_SIZE).into_font())
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Bottom));
    plot.draw(
        &(EmptyElement::at((win.x.0, win.y.1)) + Text::new(caption.to_string(), (pw as i32 / 2, -8), cap)),
    )
    .map_err(de)?;

    let polyline = |pts: &[(f64, f64)], style: ShapeStyle, dashed: bool| -> DrawResult {
        for piece in clip_polyline(pts, &win) {
            if dashed {
                plot.draw(&DashedPathElement::new(piece, 9, 6, style))
                    .map_err(de)?;
            } else {
                plot.draw(&PathElement::new(piece, style)).map_err(de)?;
            }
        }
        Ok(())
    };
    let inside = |p: (f64, f64)| p.0 >= win.x.0 && p.0 <= win.x.1 && p.1 >= win.y.0 && p.1 <= win.y.1;

    // The arm at θ₀ first, light, beneath everything else: links, joints as dots.
    polyline(&ws.arm, ShapeStyle::from(&ARM).stroke_width(ARM_WIDTH), false)?;
    for (k, &p) in ws.arm.iter().enumerate() {
        if inside(p) {
            let r = if k == 0 { 7 } else { 5 };
            plot.draw(&Circle::new(p, r, ShapeStyle::from(&ARM).filled()))
                .map_err(de)?;
        }
    }
    // Reachable boundary: |l₁ − l₂| ≤ |X| ≤ l₁ + l₂ (for N links: the longest less the
    // others, and their sum).
    let boundary = ShapeStyle::from(&BOUNDARY).stroke_width(1);
    polyline(&circle_points(ws.reach()), boundary, true)?;
    let inner = ws.inner_reach();
    if inner > 1e-12 {
        polyline(&circle_points(inner), boundary, true)?;
    }
    if let Some(o) = outline {
        let r = [
            (o.x.0, o.y.0),
            (o.x.1, o.y.0),
            (o.x.1, o.y.1),
            (o.x.0, o.y.1),
            (o.x.0, o.y.0),
        ];
        polyline(
            &r,
            ShapeStyle::from(&RGBColor(90, 90, 200)).stroke_width(1),
            false,
        )?;
    }
    // The paths over the arm, in order (the last on top).
    for line in &ws.paths {
        let style = ShapeStyle::from(&line.stroke.color).stroke_width(line.stroke.width);
        polyline(&line.points, style, line.stroke.dashed)?;
    }
    // Equilibrium end-effector position on top.
    let ee = ws.tip();
    if inside(ee) {
        plot.draw(&Circle::new(ee, 4, ShapeStyle::from(&WHITE).filled()))
            .map_err(de)?;
        plot.draw(&Circle::new(ee, 4, ShapeStyle::from(&BLACK).stroke_width(1)))
            .map_err(de)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wide_axis_keeps_its_labels() {
        assert_eq!(fitting_labels((-0.15, 0.45), VIEW_LABELS, 600), VIEW_LABELS);
        assert_eq!(fitting_labels((0.0, 20.0), X_LABELS, 700), X_LABELS);
    }

    #[test]
    fn a_narrow_zoomed_axis_gets_as_many_labels_as_fit() {
        // The Panda experiment's zoom: x from 0.4155 m to 0.4295 m on about 190 px.
        let (range, width) = ((0.4155, 0.4295), 190);
        let n = fitting_labels(range, VIEW_LABELS, width);
        assert!(n < VIEW_LABELS, "{n}");
        assert!(
            labels_width(range, n) <= f64::from(width),
            "{n} labels do not fit"
        );
        // The most that fit: one more would not.
        assert!(
            labels_width(range, n + 1) > f64::from(width),
            "{} labels would fit",
            n + 1
        );
        // The labels themselves: plotters' ticks, at least two of them.
        use plotters::coord::ranged1d::Ranged;
        assert!(RangedCoordf64::from(range.0..range.1).key_points(n).len() >= 2);
    }

    #[test]
    fn equal_aspect_gives_same_scale_on_both_axes_and_contains_the_window() {
        let w = Window {
            x: (0.1, 0.5),
            y: (-0.2, 0.0),
        };
        for px in [(400, 300), (300, 500), (640, 480)] {
            let e = equal_aspect(w, px);
            let sx = (e.x.1 - e.x.0) / f64::from(px.0);
            let sy = (e.y.1 - e.y.0) / f64::from(px.1);
            assert!((sx - sy).abs() < 1e-12 * sx, "{px:?}: {sx} vs {sy}");
            assert!(e.x.0 <= w.x.0 && e.x.1 >= w.x.1 && e.y.0 <= w.y.0 && e.y.1 >= w.y.1);
            // Tight along one axis.
            let tight_x = ((e.x.1 - e.x.0) - 0.4).abs() < 1e-12;
            let tight_y = ((e.y.1 - e.y.0) - 0.2).abs() < 1e-12;
            assert!(tight_x || tight_y);
        }
    }

    #[test]
    fn clipping_keeps_the_visible_part_only() {
        let w = Window {
            x: (0.0, 1.0),
            y: (0.0, 1.0),
        };
        let (a, b) = clip_segment((-1.0, 0.5), (2.0, 0.5), &w).expect("crosses");
        assert!((a.0 - 0.0).abs() < 1e-15 && (b.0 - 1.0).abs() < 1e-15);
        assert!(clip_segment((-1.0, 2.0), (2.0, 2.0), &w).is_none());
        let (a, b) = clip_segment((0.5, -1.0), (0.5, 0.25), &w).expect("enters");
        assert_eq!((a, b), ((0.5, 0.0), (0.5, 0.25)));
        // In, out, in again: two pieces.
        let pieces = clip_polyline(&[(0.2, 0.2), (0.8, 0.2), (0.8, 1.5), (0.2, 1.5), (0.2, 0.8)], &w);
        assert_eq!(pieces.len(), 2);
        assert_eq!(pieces[0].first(), Some(&(0.2, 0.2)));
        assert_eq!(pieces[0].last(), Some(&(0.8, 1.0)));
        assert_eq!(pieces[1].first(), Some(&(0.2, 1.0)));
        assert_eq!(pieces[1].last(), Some(&(0.2, 0.8)));
    }

    #[test]
    fn decimation_keeps_first_and_last_sample() {
        let idx: Vec<usize> = sample_indices(10, stride(10, 4)).collect();
        assert_eq!(idx, vec![0, 3, 6, 9]);
        let idx: Vec<usize> = sample_indices(11, stride(11, 4)).collect();
        assert_eq!(idx, vec![0, 3, 6, 9, 10]);
        assert_eq!(sample_indices(0, 1).count(), 0);
        assert_eq!(sample_indices(5, stride(5, 2000)).count(), 5);
    }

    #[test]
    fn ranges_and_ticks_are_sensible() {
        let line = |pts: Vec<(f64, f64)>| Line {
            label: None,
            stroke: Stroke {
                color: BLACK,
                width: 1,
                dashed: false,
            },
            points: pts,
        };
        assert_eq!(y_range(&[line(vec![(0.0, 0.0), (1.0, 10.0)])]), (-0.5, 10.5));
        // A constant series is centred with ±5 % of its magnitude.
        let (lo, hi) = y_range(&[line(vec![(0.0, 30.0), (1.0, 30.0), (2.0, f64::NAN)])]);
        assert!((lo - 28.5).abs() < 1e-12 && (hi - 31.5).abs() < 1e-12);
        assert_eq!(y_range(&[line(vec![])]), (-1.0, 1.0));
        // Integer steps print without decimals, 0.05 steps with two.
        let f = tick_formatter(0.0, 20.0, 9);
        assert_eq!(f(&5.0), "5");
        let f = tick_formatter(4.2, 9.2, 7);
        assert_eq!(f(&8.0), "8");
        let f = tick_formatter(-0.2, 0.4, 7);
        assert_eq!(f(&0.1), "0.1");
        assert_eq!(f(&1e-17), "0");
        let f = tick_formatter(0.0, 0.3, 7);
        assert_eq!(f(&0.1), "0.10");
        assert_eq!(f(&0.15), "0.15");
        // A value finer than the expected step still prints exactly.
        let f = tick_formatter(0.0, 20.0, 9);
        assert_eq!(f(&2.5), "2.5");
        // Small magnitudes in scientific notation.
        let f = tick_formatter(-2e-3, 1e-3, 7);
        assert_eq!(f(&-1.5e-3), "-1.5e-3");
        assert_eq!(f(&1e-3), "1.0e-3");
    }
}
