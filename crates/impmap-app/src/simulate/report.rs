//! The one-page HTML report of a simulation run: the scenario, the summary table, the peak CIC
//! displacement, the timing and every figure, in one self-contained file (the figures' SVGs
//! are inlined, so nothing else is needed to view it).

use crate::error::AppResult;
use crate::io::output::write_atomic;
use crate::record::{FailureRecord, RunRecord};
use crate::render::figure::Figure;
pub use crate::render::html::REPORT_FILE;
use crate::render::html::*;
use crate::simulate::summary::Summary;
use std::fmt::Write as _;
use std::path::Path;

/// Writes `report.html` into `dir`, atomically.
///
/// - `rec`: the run (name, robot, equilibrium pose, models in order);
/// - `figures`: the figures written by [`crate::simulate::figures::write_figures`]; each SVG is read back and
///   inlined under its title;
/// - `summary`: the run's summary; its provenance, setup, per-model errors and windows, the CIC
///   peak displacement and the timing are tabulated;
/// - `summary_json`: the text of `summary.json`, included verbatim at the end;
/// - `scenario_toml`: the scenario's source text, shown escaped.
///
/// # Errors
/// [`AppError::Io`] when a figure cannot be read or the report cannot be written.
pub fn write_report(
    rec: &RunRecord,
    figures: &[Figure],
    summary: &Summary,
    summary_json: &str,
    scenario_toml: &str,
    dir: &Path,
) -> AppResult<()> {
    let svgs = read_svgs(figures)?;
    let html = render_html(rec, figures, &svgs, summary, summary_json, scenario_toml);
    write_atomic(&dir.join(REPORT_FILE), html.as_bytes())
}

/// Builds the page.
fn render_html(
    rec: &RunRecord,
    figures: &[Figure],
    svgs: &[String],
    summary: &Summary,
    summary_json: &str,
    scenario: &str,
) -> String {
    let mut h = String::with_capacity(svgs.iter().map(String::len).sum::<usize>() + 16_384);
    let name = escape(&rec.name);
    open_page(
        &mut h,
        &format!("impmap report: {name}"),
        &format!("impmap run: {name}"),
    );
    let g = &summary.gains;
    let links: Vec<String> = rec
        .link_lengths
        .iter()
        .enumerate()
        .map(|(i, &l)| format!("l{} = {} m", subscript(i + 1), short(l)))
        .collect();
    let joined = |v: &[f64], f: fn(f64) -> f64, sep: &str| {
        v.iter().map(|&a| short(f(a))).collect::<Vec<_>>().join(sep)
    };
    let _ = writeln!(
        h,
        "<p class=\"sub\">Planar {}R arm, {}; equilibrium θ₀ = ({}°), \
         X₀ = ({} m); M_x = {} kg, D_x = {} N·s/m, K_x = {} N/m; {} with h = {} s, \
         {} steps; {} output samples over t ∈ [{} s, {} s]{}.</p>",
        rec.n_joints,
        links.join(", "),
        joined(&rec.q0, f64::to_degrees, "°, "),
        joined(&rec.x0, |x| x, " m, "),
        matrix_text(&g.mass),
        matrix_text(&g.damping),
        matrix_text(&g.stiffness),
        escape(&summary.solver),
        short(summary.step),
        summary.steps,
        rec.rows,
        short(rec.t.first().copied().unwrap_or(0.0)),
        short(rec.t.last().copied().unwrap_or(0.0)),
        thinned(rec),
    );
    provenance_line(&mut h, &summary.provenance);
    figure_nav(&mut h, figures);

    h.push_str("<h2>Summary</h2>\n");
    summary_table(&mut h, rec, summary);
    windows_table(&mut h, rec, summary);
    h.push_str("<table>\n");
    for (label, v, unit) in [
        (
            "CIC peak displacement max |X − X₀|",
            summary.cic.peak_displacement,
            "m",
        ),
        ("Integration time", summary.timing.integration_seconds, "s"),
        ("Total time", summary.timing.total_seconds, "s"),
    ] {
        let _ = writeln!(h, "<tr><td>{label}</td><td>{} {unit}</td></tr>", num(v));
    }
    if let Some(f) = &summary.cic.failure {
        let _ = writeln!(
            h,
            "<tr><td>CIC reference</td><td class=\"fail\">{}</td></tr>",
            failure_text(f)
        );
    }
    if let Some(t) = summary.cic.left_workspace_at {
        let _ = writeln!(
            h,
            "<tr><td>CIC reference</td><td class=\"fail\">{}</td></tr>",
            left_workspace_text(t)
        );
    }
    h.push_str("</table>\n");

    close_page(&mut h, "Scenario", scenario, figures, svgs, summary_json);
    h
}

/// `diag(a, b, …)` for a diagonal matrix given by its rows, `[[a, b], [c, d]]` otherwise.
fn matrix_text(m: &[Vec<f64>]) -> String {
    let diagonal = m
        .iter()
        .enumerate()
        .all(|(i, r)| r.iter().enumerate().all(|(j, &v)| i == j || v == 0.0));
    if diagonal {
        let d: Vec<String> = m.iter().enumerate().map(|(i, r)| short(r[i])).collect();
        format!("diag({})", d.join(", "))
    } else {
        let r: Vec<String> = m
            .iter()
            .map(|r| format!("[{}]", r.iter().map(|&v| short(v)).collect::<Vec<_>>().join(", ")))
            .collect();
        format!("[{}]", r.join(", "))
    }
}

/// `n` in Unicode subscript digits (`12` → `₁₂`).
fn subscript(n: usize) -> String {
    n.to_string()
        .chars()
        .map(|c| char::from_u32(0x2080 + c.to_digit(10).unwrap_or(0)).unwrap_or(c))
        .collect()
}

/// The labels of the run's models in its order, then any other entry of the summary.
fn labels(rec: &RunRecord, summary: &Summary) -> Vec<String> {
    let mut labels: Vec<String> = rec.models.iter().map(|m| m.method.label().to_string()).collect();
    for k in summary.models.keys() {
        if !labels.contains(k) {
            labels.push(k.clone());
        }
    }
    labels
}

/// The table of methods × error maxima, final error, minimum singularity measure and failure.
fn summary_table(h: &mut String, rec: &RunRecord, summary: &Summary) {
    h.push_str(
        "<table>\n<tr><th>method</th><th>max |e| [m]</th><th>max |e<sub>x</sub>| [m]</th>\
         <th>max |e<sub>y</sub>| [m]</th><th>final |e| [m]</th><th>min singularity</th>\
         <th>failure</th></tr>\n",
    );
    for label in labels(rec, summary) {
        let _ = write!(h, "<tr><td>{}</td>", escape(&label));
        let Some(m) = summary.models.get(&label) else {
            h.push_str(&"<td>–</td>".repeat(6));
            h.push_str("</tr>\n");
            continue;
        };
        for v in [
            m.max_error_norm,
            m.max_error_x,
            m.max_error_y,
            m.final_error_norm,
            m.min_singularity_measure,
        ] {
            let _ = write!(h, "<td>{}</td>", sci(v));
        }
        match &m.failure {
            None => h.push_str("<td class=\"ok\">none</td>"),
            Some(f) => {
                let _ = write!(h, "<td class=\"fail\">{}</td>", failure_text(f));
            }
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n");
}

/// The maxima of `‖e‖` per force window, one column per window of the first model that has
/// them; nothing when no model has windows.
fn windows_table(h: &mut String, rec: &RunRecord, summary: &Summary) {
    let labels = labels(rec, summary);
    let Some(header) = labels
        .iter()
        .filter_map(|l| summary.models.get(l))
        .map(|m| &m.windows)
        .find(|w| !w.is_empty())
    else {
        return;
    };
    h.push_str("<table>\n<tr><th>max |e| per force window [m]</th>");
    for w in header {
        let _ = write!(h, "<th>t ∈ [{}, {}] s</th>", short(w.start), short(w.end));
    }
    h.push_str("</tr>\n");
    for label in &labels {
        let Some(m) = summary.models.get(label) else {
            continue;
        };
        let _ = write!(h, "<tr><td>{}</td>", escape(label));
        for k in 0..header.len() {
            let v = m.windows.get(k).map(|w| w.max_error_norm);
            let _ = write!(h, "<td>{}</td>", v.map_or_else(|| "–".to_string(), sci));
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n");
}

/// `at t = … s: reason` of a failure, escaped.
fn failure_text(f: &FailureRecord) -> String {
    format!("at t = {} s: {}", num(f.time), escape(&f.reason))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::provenance::{InputRecord, Provenance};
    use crate::simulate::figures::tests::synthetic_record;
    use crate::simulate::figures::write_figures;
    use crate::simulate::summary::{CicSummary, GainsSummary, ModelSummary, TimingSummary, WindowSummary};
    use std::collections::BTreeMap;

    fn model(
        norm: f64,
        x: f64,
        y: f64,
        fin: f64,
        sing: f64,
        failure: Option<FailureRecord>,
        windows: Vec<WindowSummary>,
    ) -> ModelSummary {
        ModelSummary {
            max_error_norm: norm,
            max_error_x: x,
            max_error_y: y,
            windows,
            final_error_norm: fin,
            min_singularity_measure: sing,
            failure,
            comparable: true,
        }
    }

    fn window(start: f64, end: f64, n: f64) -> WindowSummary {
        WindowSummary {
            start,
            end,
            max_error_norm: n,
            max_error_x: n,
            max_error_y: n,
        }
    }

    /// A summary with no models.
    fn empty_summary() -> Summary {
        let diag = |a: f64| vec![vec![a, 0.0], vec![0.0, a]];
        Summary {
            provenance: Provenance::now(
                "simulate",
                InputRecord {
                    kind: "scenario".into(),
                    file: "a.toml".into(),
                    text: String::new(),
                    log: None,
                },
            ),
            scenario: "synthetic".into(),
            robot: "fum-scara".into(),
            link_lengths: vec![0.4, 0.3],
            gains: GainsSummary {
                mass: diag(25.0),
                damping: diag(125.0),
                stiffness: diag(50.0),
            },
            solver: "ode3".into(),
            step: 1e-4,
            steps: 200_000,
            end_time: 20.0,
            output_interval: 0.01,
            samples: 2001,
            cic: CicSummary {
                peak_displacement: 0.19996,
                failure: None,
                left_workspace_at: None,
            },
            models: BTreeMap::new(),
            timing: TimingSummary {
                integration_seconds: 0.0625,
                total_seconds: 0.75,
            },
        }
    }

    fn summary() -> Summary {
        let mut s = empty_summary();
        s.models.insert(
            "SMM".into(),
            model(
                0.001234,
                0.0009876,
                0.0005,
                2.5e-7,
                0.8125,
                None,
                vec![window(0.0, 10.0, 0.001234), window(10.0, 20.0, 0.000321)],
            ),
        );
        s.models.insert(
            "CCT".into(),
            model(
                0.0421,
                0.03,
                0.02,
                0.0421,
                0.000731,
                Some(FailureRecord {
                    time: 4.0,
                    reason: "singularity <measure> below 1e-3".into(),
                }),
                Vec::new(),
            ),
        );
        s
    }

    #[test]
    fn report_holds_scenario_table_and_every_figure() {
        let rec = synthetic_record();
        let dir = tempfile::tempdir().expect("tempdir");
        let figures = write_figures(&rec, dir.path()).expect("figures");
        let toml = "name = \"a & b\"\n[force]\nkind = \"<sin2>\"\n";
        write_report(&rec, &figures, &summary(), "{\"models\": {}}", toml, dir.path()).expect("report");
        let html = std::fs::read_to_string(dir.path().join(REPORT_FILE)).expect("html");

        assert!(html.starts_with("<!DOCTYPE html>"));
        assert!(html.trim_end().ends_with("</html>"));
        // Scenario, escaped.
        assert!(html.contains("name = &quot;a &amp; b&quot;"));
        assert!(html.contains("kind = &quot;&lt;sin2&gt;&quot;"));
        assert!(!html.contains("<sin2>"));
        // Every figure: title as caption and its SVG inlined.
        assert_eq!(html.matches("<figure id=").count(), figures.len());
        assert_eq!(html.matches("<svg").count(), figures.len());
        for f in &figures {
            assert!(
                html.contains(&format!("<figcaption>{}</figcaption>", escape(&f.title))),
                "{}",
                f.name
            );
        }
        // Summary numbers.
        for s in [
            "1.234e-3", "9.876e-4", "5.000e-4", "2.500e-7", "8.125e-1", "4.210e-2", "7.310e-4",
        ] {
            assert!(html.contains(&format!("<td>{s}</td>")), "{s}");
        }
        assert!(html.contains("at t = 4.000 s: singularity &lt;measure&gt; below 1e-3"));
        assert!(html.contains("0.2000 m"), "peak displacement");
        assert!(
            html.contains("<th>t ∈ [0, 10] s</th><th>t ∈ [10, 20] s</th>"),
            "window header"
        );
        assert!(
            html.contains("<tr><td>SMM</td><td>1.234e-3</td><td>3.210e-4</td></tr>"),
            "windows"
        );
        assert!(
            html.contains("l₁ = 0.4 m, l₂ = 0.3 m; equilibrium θ₀ = (0°, 90°)"),
            "robot line"
        );
        assert!(html.contains("0.06250 s") && html.contains("0.7500 s"), "timing");
        // LDMM is in the run but not in the summary: its cells show as missing.
        let ldmm_row = html.split("<tr><td>LDMM</td>").nth(1).expect("LDMM row");
        let ldmm_row = ldmm_row.split("</tr>").next().expect("row end");
        assert!(ldmm_row.starts_with("<td>–</td><td>–</td>"), "{ldmm_row}");
        // Setup and provenance in the header; summary.json verbatim.
        assert!(html.contains("M_x = diag(25, 25) kg, D_x = diag(125, 125) N·s/m, K_x = diag(50, 50) N/m; ode3 with h = 0.0001 s"));
        assert!(html.contains(&format!("impmap {}", crate::io::provenance::VERSION)));
        assert!(html.contains("{&quot;models&quot;: {}}"));
        assert!(html.contains("white-space: pre-wrap"));
        // Self-contained: no external references.
        assert!(!html.contains("src=\"") && !html.contains("<link"));
        // Only the figures and the report in the folder (written atomically, no leftovers).
        let n = std::fs::read_dir(dir.path()).expect("dir").count();
        assert_eq!(n, 2 * figures.len() + 1);
    }

    #[test]
    fn tolerates_an_empty_summary() {
        let rec = synthetic_record();
        let dir = tempfile::tempdir().expect("tempdir");
        write_report(&rec, &[], &empty_summary(), "{}", "", dir.path()).expect("report");
        let html = std::fs::read_to_string(dir.path().join(REPORT_FILE)).expect("html");
        for m in ["SMM", "CCT", "LDMM"] {
            assert!(html.contains(&format!("<tr><td>{m}</td><td>–</td>")), "{m}");
        }
    }

    #[test]
    fn number_formats() {
        assert_eq!(sci(0.001234), "1.234e-3");
        assert_eq!(sci(0.0), "0");
        assert_eq!(num(0.19996), "0.2000");
        assert_eq!(num(0.4), "0.4000");
        assert_eq!(num(90.0), "90.00");
        assert_eq!(num(12346.0), "1.235e4");
        assert_eq!(num(2e-5), "2.000e-5");
        assert_eq!(short(0.4), "0.4");
        assert_eq!(short(std::f64::consts::FRAC_PI_2.to_degrees()), "90");
        assert_eq!(short(1.234567), "1.23457");
        assert_eq!(short(-1e-7), "-0.0000001");
        assert_eq!(short(20.0), "20");
        assert_eq!(strip_xml_prolog("<?xml version=\"1.0\"?>\n<svg/>"), "<svg/>");
    }
}
