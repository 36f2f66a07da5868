//! The paper's figure set of a simulation run, as SVG and PNG (spec §5, figures 5–21):
//!
//! - `force`: the external force `F(t)` [N] (paper fig. 5);
//! - `paths`: end-effector paths in the workspace with the arm at `θ₀` and the reachable
//!   boundary `|l₁ − l₂| ≤ |X| ≤ l₁ + l₂` (fig. 6), equal aspect ratio, whole workspace and a
//!   zoom on the paths side by side;
//! - `x`, `y`: end-effector coordinates of CIC and every joint model over time (figs. 7–8);
//! - `error_x`, `error_y`: `X_model − X_CIC` of every joint model (figs. 9–10);
//! - `<method>_<stiffness|damping|mass>`: the four elements of `K_θ` (LDMM: `K'_θ = JᵀK_x`),
//!   `D_θ` and `M_θ` of each method over time, one subplot per element (figs. 11–21).
//!
//! The figures are described here from the run's record and drawn by the shared engine
//! ([`crate::render`]).

use crate::error::AppResult;
use crate::record::RunRecord;
use crate::render::draw::{self, Body, FigureData, Stroke, Workspace};
use crate::render::figure::*;
use plotters::prelude::RGBColor;
use std::path::Path;

/// Renders the paper's figure set of `rec` into `dir` (created if missing) as
/// `<name>.svg` and `<name>.png`, [`FIGURE_SIZE`] pixels each (larger matrix grids grow, see
/// [`figure_size`]), on two threads.
///
/// Returns the figures in a fixed order: force, paths, x, y, error_x, error_y, then for each
/// model in the record's order its stiffness, damping and mass.
///
/// # Errors
/// [`AppError::Io`] when a file cannot be written, [`AppError::Plot`] when rendering fails
/// (including when the embedded font cannot be loaded).
pub fn write_figures(rec: &RunRecord, dir: &Path) -> AppResult<Vec<Figure>> {
    write_figure_data(&figure_set(rec), dir)
}

/// Time span of the run [s].
fn time_range(rec: &RunRecord) -> (f64, f64) {
    match (rec.t.first(), rec.t.last()) {
        (Some(&a), Some(&b)) if a.is_finite() && b.is_finite() => (a, b),
        _ => (0.0, 1.0),
    }
}

/// Legend entries: CIC (when `with_cic`) and every model.
fn model_legend(rec: &RunRecord, with_cic: bool) -> Vec<(String, Stroke)> {
    let mut legend = Vec::new();
    if with_cic {
        legend.push(("CIC".to_string(), CIC_STROKE));
    }
    for m in &rec.models {
        legend.push((m.method.label().to_string(), model_stroke(m.method)));
    }
    legend
}

/// Describes every figure of the set, in output order.
fn figure_set(rec: &RunRecord) -> Vec<FigureData> {
    let t = &rec.t;
    let t_range = time_range(rec);
    let mut figs = Vec::new();

    // Force (fig. 5).
    let n_force = rec.t.len();
    let force_lines = vec![
        time_line(t, n_force, |i| rec.force(i)[0], "Fx", fx_stroke()),
        time_line(t, n_force, |i| rec.force(i)[1], "Fy", fy_stroke()),
    ];
    figs.push(FigureData {
        name: "force".to_string(),
        title: "External force on the end-effector".to_string(),
        legend: vec![("Fx".to_string(), fx_stroke()), ("Fy".to_string(), fy_stroke())],
        body: Body::Single(time_panel(
            None,
            t_range,
            "F [N]".to_string(),
            force_lines,
            Vec::new(),
        )),
    });

    // Paths in the workspace (fig. 6).
    let dim = rec.task_dim;
    let mut paths = vec![path_line(&rec.cic_x, dim, "CIC", CIC_STROKE)];
    paths.extend(
        rec.models
            .iter()
            .map(|m| path_line(&m.series.x, dim, m.method.label(), model_stroke(m.method))),
    );
    let mut legend = model_legend(rec, true);
    legend.push((
        "arm at θ₀".to_string(),
        Stroke {
            color: draw::ARM,
            width: draw::ARM_WIDTH,
            dashed: false,
        },
    ));
    legend.push((
        "reach |l₁ − l₂| ≤ |X| ≤ l₁ + l₂".to_string(),
        Stroke {
            color: RGBColor(150, 150, 150),
            width: 2,
            dashed: true,
        },
    ));
    figs.push(FigureData {
        name: "paths".to_string(),
        title: "End-effector paths in the workspace".to_string(),
        legend,
        body: Body::Workspace(Workspace {
            link_lengths: rec.link_lengths.clone(),
            arm: arm_pose(&rec.link_lengths, &rec.q0),
            paths,
        }),
    });

    // x(t), y(t) (figs. 7–8) and errors against CIC (figs. 9–10).
    let markers = failure_markers(rec.models.iter());
    for (axis, coord) in [(0, "x"), (1, "y")] {
        let mut lines = vec![time_line(
            t,
            rec.t.len(),
            |i| rec.cic_x(i)[axis],
            "CIC",
            CIC_STROKE,
        )];
        lines.extend(rec.models.iter().map(|m| {
            let s = &m.series;
            time_line(
                t,
                s.len(),
                |i| s.x(i)[axis],
                m.method.label(),
                model_stroke(m.method),
            )
        }));
        figs.push(FigureData {
            name: coord.to_string(),
            title: format!("End-effector {coord}(t)"),
            legend: model_legend(rec, true),
            body: Body::Single(time_panel(
                None,
                t_range,
                format!("{coord} [m]"),
                lines,
                markers.clone(),
            )),
        });
    }
    for (axis, coord) in [(0, "x"), (1, "y")] {
        let lines = rec
            .models
            .iter()
            .map(|m| {
                let s = &m.series;
                time_line(
                    t,
                    s.len(),
                    |i| s.error(i)[axis],
                    m.method.label(),
                    model_stroke(m.method),
                )
            })
            .collect();
        figs.push(FigureData {
            name: format!("error_{coord}"),
            title: format!("Error against CIC in {coord}"),
            legend: model_legend(rec, false),
            body: Body::Single(time_panel(
                None,
                t_range,
                format!("e_{coord} = {coord} − {coord}_CIC [m]"),
                lines,
                markers.clone(),
            )),
        });
    }

    // Matrix elements over time (figs. 11–21).
    for m in &rec.models {
        let own_marker = failure_markers(std::iter::once(m));
        for kind in MatrixKind::ALL {
            let s = &m.series;
            let shape = s.shape(kind);
            let values = s.matrices(kind);
            let width = shape.0 * shape.1;
            figs.push(matrix_figure(
                m.method,
                kind,
                shape,
                t,
                s.len(),
                |i, k| values[i * width + k],
                t_range,
                &own_marker,
            ));
        }
    }
    figs
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::record::{FailureRecord, ModelSeries};
    use impmap::mapping::Method;
    use impmap::mapping::{JointImpedance, JointStiffness};
    use impmap::{Matrix, Vector};
    use plotters::prelude::{BitMapBackend, IntoDrawingArea};

    /// A synthetic run: 10 s at 1 ms (10 001 samples), CIC on a circle arc, SMM offset from it,
    /// CCT stopping at 4 s, LDMM equal to CIC.
    pub(crate) fn synthetic_record() -> RunRecord {
        let n = 10_001;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
        let q0 = [0.0, std::f64::consts::FRAC_PI_2];
        let x0 = [0.4, 0.3];
        let cic = |s: f64| {
            let a = 0.2 * s;
            Vector::<2>::new(x0[0] + 0.1 * (a.cos() - 1.0), x0[1] - 0.1 * a.sin())
        };
        let methods = [Method::Smm, Method::Cct, Method::Ldmm];
        let mut rec = RunRecord::new("synthetic", vec![0.4, 0.3], &q0, &x0, &methods, n);
        for &s in &t {
            let f = Vector::<2>::new(20.0 * (0.3 * s).sin().powi(2), -10.0 * (0.5 * s).sin());
            rec.push_reference(s, &f, &cic(s));
        }
        let mat = |scale: f64, s: f64| {
            Matrix::<2, 2>::new(
                scale * (1.0 + 0.1 * s.sin()),
                0.5 * scale,
                0.4 * scale * s.cos(),
                scale,
            )
        };
        for (m, (len, offset)) in rec.models.iter_mut().zip([(n, 2e-3), (4001, -3e-3), (n, 0.0)]) {
            for &s in &t[..len] {
                let c = cic(s);
                let x = Vector::<2>::new(c[0] + offset * s, c[1] - 0.5 * offset * s);
                let stiffness = if m.method == Method::Ldmm {
                    JointStiffness::Quasi(mat(30.0, s))
                } else {
                    JointStiffness::Joint(mat(30.0, s))
                };
                let imp = JointImpedance {
                    mass: mat(2.5, s),
                    damping: mat(25.0, s),
                    stiffness,
                };
                m.series.push(
                    &Vector::<2>::new(0.0, 1.5),
                    &Vector::<2>::zeros(),
                    &x,
                    &(x - c),
                    1.0,
                    &imp,
                );
            }
        }
        rec.models[1].failure = Some(FailureRecord {
            time: 4.0,
            reason: "singularity measure below threshold".to_string(),
        });
        rec
    }

    fn expected_names() -> Vec<String> {
        let mut names: Vec<String> = ["force", "paths", "x", "y", "error_x", "error_y"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        for m in ["smm", "cct", "ldmm"] {
            for k in ["stiffness", "damping", "mass"] {
                names.push(format!("{m}_{k}"));
            }
        }
        names
    }

    /// Width and height from a PNG's IHDR chunk, after checking the signature.
    fn png_size(bytes: &[u8]) -> (u32, u32) {
        assert!(bytes.len() > 24, "PNG too short");
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
        assert_eq!(&bytes[12..16], b"IHDR", "first chunk is IHDR");
        let w = u32::from_be_bytes([bytes[16], bytes[17], bytes[18], bytes[19]]);
        let h = u32::from_be_bytes([bytes[20], bytes[21], bytes[22], bytes[23]]);
        (w, h)
    }

    #[test]
    fn writes_every_figure_as_svg_and_png() {
        let rec = synthetic_record();
        let dir = tempfile::tempdir().expect("tempdir");
        let figures = write_figures(&rec, dir.path()).expect("figures");
        let names: Vec<String> = figures.iter().map(|f| f.name.clone()).collect();
        assert_eq!(names, expected_names());
        for f in &figures {
            assert_eq!(f.svg, dir.path().join(format!("{}.svg", f.name)));
            assert_eq!(f.png, dir.path().join(format!("{}.png", f.name)));
            let png = std::fs::read(&f.png).expect("png");
            assert_eq!(png_size(&png), FIGURE_SIZE, "{}", f.name);
            let svg = std::fs::read_to_string(&f.svg).expect("svg");
            assert!(svg.starts_with("<svg"), "{}", f.name);
            assert!(svg.trim_end().ends_with("</svg>"), "{}", f.name);
            assert!(svg.contains(&f.title.replace('\'', "&apos;")), "{} title", f.name);
        }
        // Nothing but the figures is left in the folder (no temporary files).
        let mut present: Vec<String> = std::fs::read_dir(dir.path())
            .expect("read_dir")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        present.sort();
        let mut wanted: Vec<String> = expected_names()
            .iter()
            .flat_map(|n| [format!("{n}.svg"), format!("{n}.png")])
            .collect();
        wanted.sort();
        assert_eq!(present, wanted);
    }

    #[test]
    fn a_model_that_failed_at_once_and_non_finite_samples_still_render() {
        let mut rec = synthetic_record();
        rec.models[1].series = ModelSeries::new(Method::Cct, 2, 2, 0);
        rec.models[1].failure = Some(FailureRecord {
            time: 0.0,
            reason: "singular at start".to_string(),
        });
        // A run of non-finite samples longer than the decimation stride, so some are drawn.
        for i in 600..620 {
            let s = &mut rec.models[0].series;
            s.x[2 * i..2 * i + 2].copy_from_slice(&[f64::NAN, f64::INFINITY]);
            s.error[2 * i..2 * i + 2].fill(f64::NAN);
            s.stiffness[4 * i..4 * i + 4].fill(f64::NAN);
        }
        let dir = tempfile::tempdir().expect("tempdir");
        let figures = write_figures(&rec, dir.path()).expect("figures");
        assert_eq!(figures.len(), expected_names().len());
        let svg = std::fs::read_to_string(dir.path().join("error_y.svg")).expect("svg");
        assert!(svg.contains("CCT stops at t = 0.000 s"));
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
    }

    #[test]
    fn svgs_carry_axis_labels_with_units_and_failure_markers() {
        register_embedded_font().expect("font");
        let rec = synthetic_record();
        let svg = |name: &str| {
            let fig = figure_set(&rec).into_iter().find(|f| f.name == name).expect(name);
            render_svg(&fig).expect("svg")
        };
        let force = svg("force");
        for label in ["t [s]", "F [N]", "Fx", "Fy"] {
            assert!(force.contains(label), "force: {label}");
        }
        let paths = svg("paths");
        for label in ["x [m]", "y [m]", "CIC", "SMM", "CCT", "LDMM", "arm at θ₀"] {
            assert!(paths.contains(label), "paths: {label}");
        }
        assert!(svg("x").contains("x [m]"));
        assert!(svg("y").contains("y [m]"));
        let ex = svg("error_x");
        assert!(ex.contains("e_x = x − x_CIC [m]"));
        assert!(ex.contains("CCT stops at t = 4.000 s"));
        assert!(!ex.contains("SMM stops"), "SMM did not fail");
        assert!(svg("smm_stiffness").contains("K_θ(1,2) [N·m/rad]"));
        assert!(svg("cct_damping").contains("D_θ(2,1) [N·m·s/rad]"));
        assert!(svg("ldmm_mass").contains("M_θ(2,2) [kg·m²]"));
        assert!(svg("ldmm_stiffness").contains("K&apos;_θ(1,1) [N]"));
    }

    #[test]
    fn long_series_are_decimated() {
        register_embedded_font().expect("font");
        let rec = synthetic_record();
        let fig = figure_set(&rec).into_iter().find(|f| f.name == "x").expect("x");
        let svg = render_svg(&fig).expect("svg");
        let mut counts = Vec::new();
        for chunk in svg.split("<polyline").skip(1) {
            let points = chunk
                .split("points=\"")
                .nth(1)
                .and_then(|p| p.split('"').next())
                .unwrap_or("");
            counts.push(points.split_whitespace().count());
        }
        let longest = counts.iter().copied().max().unwrap_or(0);
        // 10 001 samples in the record; the longest drawn line must be cut to the limit.
        assert!(
            longest > MAX_POINTS_PER_LINE / 2,
            "longest line has {longest} points"
        );
        assert!(
            longest <= MAX_POINTS_PER_LINE + 1,
            "longest line has {longest} points"
        );
    }

    /// Renders `fig` to an RGB buffer.
    fn raster(fig: &FigureData) -> Vec<u8> {
        let (w, h) = FIGURE_SIZE;
        let mut buf = vec![0u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, FIGURE_SIZE).into_drawing_area();
            draw::draw_figure(fig, &root).expect("draw");
            root.present().expect("present");
        }
        buf
    }

    /// Number of non-white pixels in the rectangle `[x0, x1) × [y0, y1)`.
    fn ink(buf: &[u8], (x0, x1): (u32, u32), (y0, y1): (u32, u32)) -> usize {
        let w = FIGURE_SIZE.0;
        let mut n = 0;
        for y in y0..y1 {
            for x in x0..x1 {
                let i = ((y * w + x) * 3) as usize;
                if buf[i] < 200 || buf[i + 1] < 200 || buf[i + 2] < 200 {
                    n += 1;
                }
            }
        }
        n
    }

    #[test]
    fn png_text_renders_with_the_embedded_font() {
        register_embedded_font().expect("font");
        let rec = synthetic_record();
        let with_text = figure_set(&rec)
            .into_iter()
            .find(|f| f.name == "force")
            .expect("force");
        let mut blank = with_text.clone();
        blank.title = String::new();
        blank.legend.clear();
        if let Body::Single(p) = &mut blank.body {
            p.y_desc = String::new();
        }
        let a = raster(&with_text);
        let b = raster(&blank);
        // Title region (top band, centre) and the rotated y-axis description (left strip).
        let title = ((250, 650), (0, 30));
        let y_desc = ((0, 30), (150, 450));
        assert!(
            ink(&a, title.0, title.1) > 200,
            "title drawn: {}",
            ink(&a, title.0, title.1)
        );
        assert_eq!(ink(&b, title.0, title.1), 0, "no title, no ink");
        assert!(
            ink(&a, y_desc.0, y_desc.1) > 30,
            "y label drawn: {}",
            ink(&a, y_desc.0, y_desc.1)
        );
        assert_eq!(ink(&b, y_desc.0, y_desc.1), 0, "no y label, no ink");
    }
}
